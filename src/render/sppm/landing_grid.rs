//! The hash grid over one pass's photon landings that each visible point gathers from:
//! SPPM with the roles of [`super::grid`] swapped. Hachisuka & Jensen 2009 (§4.2) and
//! pbrt-v4 hash the visible points and let every photon look itself up; that pays off
//! when photons land often, but a pass whose photons mostly escape or land where no
//! pixel looks (the reflective ring: 1.5 % of 30 000 photons land after a bounce) builds
//! a table of 250 000 points for a few thousand lookups. Here the landings are hashed
//! instead, and each pixel, as soon as its camera path finds its visible point, reads
//! the landings around it. So the photon pass runs first (its photons do not depend on
//! the camera paths), and the camera pass, the gather and the per-pixel update are one
//! parallel loop, with no per-pixel visible-point, flux or count arrays and no serial
//! scatter.
//!
//! Every landing within a point's radius is visited once and **in landing order** (the
//! order the photon pass made them, which does not depend on the thread count), so the
//! sums are those of the visible-point grid bit for bit (tested in
//! `systems/shade/sppm.rs`).
//!
//! Cells are twice the largest pixel radius `r_max`, as in the visible-point grid. Two
//! layouts:
//! - **spread** (few landings): a landing is listed in every cell that the box
//!   `q ± r_max` overlaps (at most 2×2×2, distinct buckets once), so a point reads the
//!   one bucket of its own cell, already in landing order;
//! - **compact** (many landings): a landing is listed once, in its own cell, and a point
//!   reads the (at most 2×2×2) cells its box `p ± r` overlaps, putting the matches of
//!   several buckets back in landing order with a small sort.
use glam::Vec3;

use super::grid::Cells;

/// What a visible point needs of a photon landing (a [`Landing`](crate::render::photon_trace::Landing)
/// without its bookkeeping), 48 bytes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SppmLanding {
    pub position: Vec3,
    /// Direction of travel (into the surface).
    pub direction: Vec3,
    /// Geometric normal facing the incoming photon.
    pub normal: Vec3,
    pub power: Vec3,
}

pub struct LandingGrid {
    cells: Cells,
    r_max: f32,
    /// Bounds of every landing's `r_max` box: points outside find nothing.
    lo: Vec3,
    hi: Vec3,
    spread: bool,
    starts: Vec<u32>,
    /// `(position, landing index)`, bucket by bucket, each bucket in landing order.
    entries: Vec<(Vec3, u32)>,
}

impl LandingGrid {
    /// A grid over `landings` for points of radius at most `r_max`; `spread` picks the
    /// layout (see the module notes).
    pub fn build(landings: &[SppmLanding], r_max: f32, spread: bool) -> LandingGrid {
        let r_max = if r_max.is_finite() { r_max.max(0.0) } else { 0.0 };
        let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
        for l in landings {
            lo = lo.min(l.position);
            hi = hi.max(l.position);
        }
        let n = landings.len();
        let (lo, hi) = if n > 0 { (lo - Vec3::splat(r_max), hi + Vec3::splat(r_max)) } else { (Vec3::ZERO, Vec3::ZERO) };
        let cap = (if spread { 4 * n } else { n }).next_power_of_two().max(2);
        let cells = Cells::new(lo, hi, r_max, cap);
        let reach = if spread { r_max } else { 0.0 };
        // Counting sort by bucket; landings in order, so each bucket is in landing order.
        let mut starts = vec![0u32; cap + 1];
        for l in landings {
            cells.for_each_bucket(l.position, reach, |h| starts[h + 1] += 1);
        }
        for i in 0..cap {
            starts[i + 1] += starts[i];
        }
        let mut entries = vec![(Vec3::ZERO, 0u32); starts[cap] as usize];
        let mut fill = starts[..cap].to_vec();
        for (i, l) in landings.iter().enumerate() {
            cells.for_each_bucket(l.position, reach, |h| {
                entries[fill[h] as usize] = (l.position, i as u32);
                fill[h] += 1;
            });
        }
        LandingGrid { cells, r_max, lo, hi, spread, starts, entries }
    }

    /// Calls `f` with the index of every landing `q` with `|p − q|² ≤ r²`, each once and
    /// in landing order. `r` must not exceed the grid's `r_max`. `scratch` is reused
    /// between calls (the compact layout sorts matches from several buckets in it).
    #[inline]
    pub fn for_each_within(&self, p: Vec3, r: f32, scratch: &mut Vec<u32>, mut f: impl FnMut(u32)) {
        if self.entries.is_empty() || p.cmplt(self.lo).any() || p.cmpgt(self.hi).any() {
            return;
        }
        let r = r.min(self.r_max);
        let r2 = r * r;
        if self.spread {
            let h = self.cells.bucket(p);
            for &(q, i) in &self.entries[self.starts[h] as usize..self.starts[h + 1] as usize] {
                if (p - q).length_squared() <= r2 {
                    f(i);
                }
            }
            return;
        }
        scratch.clear();
        let mut buckets = 0;
        self.cells.for_each_bucket(p, r, |h| {
            buckets += 1;
            for &(q, i) in &self.entries[self.starts[h] as usize..self.starts[h + 1] as usize] {
                if (p - q).length_squared() <= r2 {
                    scratch.push(i);
                }
            }
        });
        if buckets > 1 {
            scratch.sort_unstable();
        }
        scratch.iter().for_each(|&i| f(i));
    }

    pub fn memory_bytes(&self) -> usize {
        self.starts.len() * size_of::<u32>() + self.entries.len() * size_of::<(Vec3, u32)>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::photon_map::synthetic::Rng;

    fn landing(p: Vec3) -> SppmLanding {
        SppmLanding { position: p, direction: -Vec3::Y, normal: Vec3::Y, power: Vec3::ONE }
    }

    /// Both layouts find exactly the landings within the radius, each once, in order,
    /// for probes anywhere and probes among clustered landings (where cells collide).
    #[test]
    fn probes_find_exactly_the_landings_within_their_radius_in_order() {
        let mut rng = Rng::new(9);
        let mut ls: Vec<SppmLanding> = (0..2000).map(|_| landing(rng.vec3() * 10.0)).collect();
        // A cluster of coincident and near-coincident landings.
        ls.extend((0..300).map(|k| landing(Vec3::splat(5.0) + Vec3::splat((k % 3) as f32 * 1e-4))));
        let r_max = 0.4;
        for spread in [true, false] {
            let grid = LandingGrid::build(&ls, r_max, spread);
            let mut scratch = Vec::new();
            let mut found_any = 0;
            for k in 0..4000 {
                let r = 0.05 + (r_max - 0.05) * rng.f32();
                let p = if k % 2 == 0 { ls[k % ls.len()].position + (rng.vec3() - 0.5) * r } else { rng.vec3() * 10.8 - 0.4 };
                let mut found = Vec::new();
                grid.for_each_within(p, r, &mut scratch, |i| found.push(i));
                let brute: Vec<u32> = (0..ls.len() as u32).filter(|&i| (p - ls[i as usize].position).length_squared() <= r * r).collect();
                assert_eq!(found, brute, "spread {spread}, probe {p}, radius {r}");
                found_any += found.len();
            }
            assert!(found_any > 4000, "the probes should find many landings ({found_any})");
        }
    }

    /// No landings, or landings with a zero or non-finite radius bound: nothing is found
    /// and nothing panics.
    #[test]
    fn empty_and_degenerate_grids_find_nothing() {
        let mut scratch = Vec::new();
        for spread in [true, false] {
            let mut n = 0;
            LandingGrid::build(&[], 1.0, spread).for_each_within(Vec3::ZERO, 1.0, &mut scratch, |_| n += 1);
            assert_eq!(n, 0);
            let one = [landing(Vec3::ONE)];
            for r_max in [0.0, f32::NAN, f32::INFINITY] {
                let g = LandingGrid::build(&one, r_max, spread);
                g.for_each_within(Vec3::ZERO, 0.5, &mut scratch, |_| n += 1);
                assert_eq!(n, 0, "r_max {r_max}");
                // A point exactly on the landing with radius 0 still finds it (|p − q|² = 0 ≤ 0).
                g.for_each_within(Vec3::ONE, 0.0, &mut scratch, |_| n += 1);
                assert_eq!(n, 1, "r_max {r_max}");
                n = 0;
            }
        }
    }
}
