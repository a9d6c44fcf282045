//! Quantised 8-wide nodes: the child boxes of a [`Bvh8Node`] stored as 8-bit steps from a
//! per-node origin with a per-axis power-of-two step, so a node is 128 bytes (2 cache
//! lines) instead of 256 (Ylitie, Karras & Laine 2017, "Efficient Incoherent Ray Traversal
//! on GPUs Using Compressed Wide BVHs", §3.1; Embree's compressed `QBVH8`).
//!
//! Why it was tried: with interleaved rays the 8-wide traversal is limited by the lines it
//! fetches (each ray ~7 nodes × 4 lines + ~2.5 leaf blocks × 3 lines, docs/bvh.md), and
//! halving the node lines cuts the largest part of that. Measured no faster on the torus
//! bench (the decode costs what the lines save), so the queries do not use it; built only
//! with the `bvh-experiments` feature (`tuning::QUANT8`, `benches/bvh_layouts.rs`).
//!
//! **Conservative**: a child's quantised box contains its exact box. The decoded bound is
//! `origin + q · step`, evaluated in f32 as multiply then add (the product is exact, a
//! power of two times an integer ≤ 255; the sum rounds), the builder evaluates that same
//! expression and moves `q` down (minima) or up (maxima) until the decoded value is on the
//! outside. The slab test then runs on the decoded boxes with the exact-box arithmetic of
//! [`super::Aabb::intersect_range`], which is monotone in the box: a box that contains
//! another is entered whenever the other is, no later. Boxes only prune; the leaf tests
//! decide `t`, so results are unchanged bit for bit (only more nodes may be visited).
use super::Aabb;
use super::bvh8::{Bvh8Node, ChildRef, REF_EMPTY};
use glam::Vec3;

/// Largest quantised coordinate.
const Q_MAX: u32 = 255;

/// An 8-wide node with quantised child boxes: `q[2·axis][i]` is child `i`'s minimum on that
/// axis in steps of `step[axis]` from `origin[axis]`, `q[2·axis + 1][i]` its maximum. The
/// slab test reads line 0 (steps, origin) and line 1 (step sizes, references).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct QNode8 {
    pub q: [[u8; 8]; 6],
    pub origin: [f32; 3],
    _pad0: u32,
    /// Powers of two (`2^e`, `e` in the normal range).
    pub step: [f32; 3],
    _pad1: u32,
    /// As [`Bvh8Node::refs`]; empty slots ([`REF_EMPTY`]) have all-zero steps and are
    /// masked out by the slab test.
    pub refs: [ChildRef; 8],
    _pad2: [u32; 4],
}

const _: () = assert!(std::mem::size_of::<QNode8>() == 128);

/// The decoded bound `origin + q · step`, exactly as the AVX2 slab test computes it.
#[inline(always)]
pub fn decode(origin: f32, step: f32, q: u8) -> f32 {
    origin + q as f32 * step
}

impl QNode8 {
    /// Quantises `n`'s child boxes, rounding each outward (see the module doc).
    pub fn new(n: &Bvh8Node) -> QNode8 {
        let used: Vec<usize> = (0..8).filter(|&i| n.refs[i] != REF_EMPTY).collect();
        let mut q = QNode8 { q: [[0; 8]; 6], origin: [0.0; 3], _pad0: 0, step: [1.0; 3], _pad1: 0, refs: n.refs, _pad2: [0; 4] };
        for a in 0..3 {
            let lo = used.iter().map(|&i| n.b[2 * a][i]).fold(f32::INFINITY, f32::min);
            let hi = used.iter().map(|&i| n.b[2 * a + 1][i]).fold(f32::NEG_INFINITY, f32::max);
            if used.is_empty() {
                continue;
            }
            let (origin, step) = (lo, step_for(lo, hi));
            q.origin[a] = origin;
            q.step[a] = step;
            for &i in &used {
                q.q[2 * a][i] = round_down(origin, step, n.b[2 * a][i]);
                q.q[2 * a + 1][i] = round_up(origin, step, n.b[2 * a + 1][i]);
            }
        }
        q
    }

    /// Child `i`'s decoded (quantised) box.
    pub fn bounds(&self, i: usize) -> Aabb {
        let v = |k: usize| Vec3::from_array(std::array::from_fn(|a| decode(self.origin[a], self.step[a], self.q[2 * a + k][i])));
        Aabb { min: v(0), max: v(1) }
    }
}

/// The smallest power of two `s` (at least the smallest normal f32) with
/// `decode(lo, s, 255) ≥ hi`; `hi ≥ lo`, both finite.
fn step_for(lo: f32, hi: f32) -> f32 {
    let extent = (hi as f64 - lo as f64) / Q_MAX as f64;
    let mut e = if extent > 0.0 { extent.log2().ceil() as i32 } else { -126 };
    e = e.clamp(-126, 127);
    // The sum rounds: grow the step until the top value reaches `hi` (one or two rounds at
    // most; `2^127 · 255` overflows to +∞, which bounds everything).
    while e < 127 && decode(lo, f32::from_bits(((e + 127) as u32) << 23), Q_MAX as u8) < hi {
        e += 1;
    }
    f32::from_bits(((e + 127) as u32) << 23)
}

/// The largest `q` with `decode(origin, step, q) ≤ v` (0 always qualifies: `v ≥ origin`).
fn round_down(origin: f32, step: f32, v: f32) -> u8 {
    let mut q = (((v as f64 - origin as f64) / step as f64).floor()).clamp(0.0, Q_MAX as f64) as u32;
    while q > 0 && decode(origin, step, q as u8) > v {
        q -= 1;
    }
    q as u8
}

/// The smallest `q` with `decode(origin, step, q) ≥ v` (255 always qualifies, `step_for`).
fn round_up(origin: f32, step: f32, v: f32) -> u8 {
    let mut q = (((v as f64 - origin as f64) / step as f64).ceil()).clamp(0.0, Q_MAX as f64) as u32;
    while q < Q_MAX && decode(origin, step, q as u8) < v {
        q += 1;
    }
    q as u8
}

#[cfg(target_arch = "x86_64")]
pub(in crate::geometry) use avx2::slab8q;

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::QNode8;
    use crate::geometry::bvh8::{BoxRay8, FAR_SCALE};
    use std::arch::x86_64::*;

    /// The 8-wide slab test on a quantised node's decoded boxes ([`super::decode`]:
    /// `origin + q · step`, multiply then add, as the builder checked them), with empty
    /// slots masked out by their reference.
    #[inline]
    #[target_feature(enable = "avx2,bmi1,popcnt")]
    pub(in crate::geometry) fn slab8q(node: &QNode8, r: &BoxRay8, t_max: f32) -> (__m256, __m256) {
        let mut t0 = _mm256_setzero_ps();
        let mut t1 = _mm256_set1_ps(t_max);
        let scale = _mm256_set1_ps(FAR_SCALE);
        let bound = |k: usize, a: usize| {
            // SAFETY: a row is 8 bytes inside the node; unaligned 64-bit load.
            let q = unsafe { _mm_loadl_epi64(node.q[k].as_ptr().cast()) };
            let qf = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(q));
            _mm256_add_ps(_mm256_set1_ps(node.origin[a]), _mm256_mul_ps(qf, _mm256_set1_ps(node.step[a])))
        };
        for a in 0..3 {
            let near = _mm256_mul_ps(_mm256_sub_ps(bound(r.near[a], a), r.o[a]), r.inv_d[a]);
            let far = _mm256_mul_ps(_mm256_mul_ps(_mm256_sub_ps(bound(r.near[a] ^ 1, a), r.o[a]), r.inv_d[a]), scale);
            t0 = _mm256_max_ps(near, t0);
            t1 = _mm256_min_ps(far, t1);
        }
        // SAFETY: `refs` is 8 u32 inside the node.
        let refs = unsafe { _mm256_loadu_si256(node.refs.as_ptr().cast()) };
        let empty = _mm256_castsi256_ps(_mm256_cmpeq_epi32(refs, _mm256_setzero_si256()));
        (t0, _mm256_andnot_ps(empty, _mm256_cmp_ps::<_CMP_LE_OQ>(t0, t1)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::bvh8::leaf_ref;
    use crate::geometry::test_util::Rng;

    /// Every quantised box contains its exact box and is tight to within two steps per
    /// side, for boxes of all scales and offsets, including flat and huge ones.
    #[test]
    fn quantised_boxes_contain_exact_ones() {
        let mut rng = Rng(0x9b0c);
        let mut tight = 0;
        for case in 0..3000 {
            let scale = 10f32.powf(rng.range(-6.0, 34.0));
            let centre = rng.cube() * scale * [0.0, 1.0, 1000.0][case % 3];
            let mut n = Bvh8Node::empty();
            let kids = 1 + case % 8;
            for i in 0..kids {
                let (a, b) = (centre + rng.cube() * scale, centre + rng.cube() * scale);
                let mut bx = Aabb { min: a.min(b), max: a.max(b) };
                if i == 1 {
                    bx.max.y = bx.min.y; // flat
                }
                n.set_child(i, &bx, leaf_ref(i as u32, 1));
            }
            let q = QNode8::new(&n);
            assert_eq!(q.refs, n.refs);
            for i in 0..kids {
                let (exact, quant) = (n.bounds(i), q.bounds(i));
                assert!(quant.min.cmple(exact.min).all() && quant.max.cmpge(exact.max).all(), "case {case} child {i}: {quant:?} ⊉ {exact:?}");
                let step = Vec3::from_array(q.step);
                let slack = (exact.min - quant.min).max(quant.max - exact.max);
                tight += slack.cmple(step * 2.0).all() as usize;
            }
            for i in kids..8 {
                assert_eq!(q.refs[i], REF_EMPTY);
            }
        }
        assert!(tight > 13000, "quantised boxes not tight: {tight}");
    }
}
