//! The stand-in a kd-tree build moves around instead of the photon: its position and
//! its index in the input, 16 bytes against the photon's 36.
//!
//! A median or left-balanced build runs one selection per tree level over all photons
//! (O(n log n) element moves), and a midpoint build one partition per level; each move
//! of a 36-byte photon touches more than half a cache line. Building on 16-byte
//! points (four to a line) and permuting the photons once at the end, in parallel,
//! moves less than half the bytes — the same reason pbrt-v4's BVH builder sorts
//! `BVHPrimitive` records (bounds + index) rather than the primitives themselves.
//!
//! The selections compare only `pos`, exactly as they compared the photons' `pos`
//! before, and `select_nth_unstable_by` is deterministic in the comparison results, so
//! a build on points leaves the photons in the same order as the same build on photons
//! (the builders' tests check this against a photon-moving reference).
use rayon::prelude::*;

use super::{Bounds, MapPhoton, PhotonArray};

#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(16))]
pub struct BuildPoint {
    pub pos: [f32; 3],
    /// Index of the photon in the builder's input.
    pub index: u32,
}

/// Slices at least this long are scanned in parallel.
const PARALLEL_MIN: usize = 64 * 1024;

/// The photons' points in input order. Panics if there are 2³² photons or more (the
/// builders assert this first).
pub fn points_of(photons: &[MapPhoton]) -> Vec<BuildPoint> {
    assert!(photons.len() <= u32::MAX as usize, "more than 2^32 photons");
    photons.par_iter().with_min_len(4096).enumerate().map(|(i, p)| BuildPoint { pos: p.pos, index: i as u32 }).collect()
}

/// Bounds of the points, in parallel for long slices (min/max are exact, so the result
/// does not depend on the split).
pub fn bounds(points: &[BuildPoint]) -> Bounds {
    if points.len() < PARALLEL_MIN {
        return bounds_seq(points);
    }
    points.par_chunks(PARALLEL_MIN / 4).map(bounds_seq).reduce(|| Bounds::EMPTY, |a, b| Bounds::new(a.min.min(b.min), a.max.max(b.max)))
}

/// Sequential [`bounds`] with the running min/max in SIMD registers (`Vec3A`: one
/// `minps`/`maxps` per point instead of three scalar ones each).
fn bounds_seq(points: &[BuildPoint]) -> Bounds {
    let (mut lo, mut hi) = (glam::Vec3A::INFINITY, glam::Vec3A::NEG_INFINITY);
    for p in points {
        let v = glam::Vec3A::from_array(p.pos);
        lo = lo.min(v);
        hi = hi.max(v);
    }
    Bounds::new(lo.into(), hi.into())
}

/// The photons in the order of `order` (`out[j] = photons[order[j].index]`), split
/// into a [`PhotonArray`]: the positions are copied from the points themselves (a
/// sequential read), only the 24-byte payloads are gathered (in parallel).
///
/// Takes both by value so that the peak memory is input photons + indices + output
/// (76 B per photon): the indices and positions are taken out of the 16-byte points
/// and the points dropped before the payloads are allocated, the input dropped right
/// after. (An in-place cycle-following permutation would need no output array, but it
/// is one dependent chain of random reads, ~100 ns per photon here.)
pub fn permute(photons: Vec<MapPhoton>, order: Vec<BuildPoint>) -> PhotonArray {
    let (index, pos): (Vec<u32>, Vec<[f32; 3]>) = order.par_iter().with_min_len(4096).map(|b| (b.index, b.pos)).unzip();
    drop(order);
    let rest = index.par_iter().with_min_len(4096).map(|&i| photons[i as usize].payload()).collect();
    PhotonArray::from_parts(pos, rest)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::photon_map::synthetic;

    #[test]
    fn bounds_and_permute_match_direct_computation() {
        let photons = synthetic::on_surfaces(200_000, 3);
        let mut points = points_of(&photons);
        assert_eq!(size_of::<BuildPoint>(), 16);
        assert_eq!(bounds(&points), Bounds::of_points(photons.iter().map(MapPhoton::position)));
        assert_eq!(bounds(&points[..100]), Bounds::of_points(photons[..100].iter().map(MapPhoton::position)));
        points.reverse();
        let permuted = permute(photons.clone(), points);
        let mut want = photons.clone();
        want.reverse();
        assert_eq!(permuted.to_vec(), want);
    }
}
