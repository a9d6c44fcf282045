//! A leaf's two [`Tri4`] blocks tested as one 8-lane AVX2 watertight test, reduced in
//! registers to the leaf's closest hit ("Tri8" lanes over the existing block array: Wald
//! et al. 2014, "Embree: A Kernel Framework for Efficient CPU Ray Tracing", §4.2, test 8
//! triangles per AVX instruction; the reduction is Embree's `select_min`).
//!
//! Why it was tried: the 8-wide tree's leaves hold up to 8 primitives in one or two
//! blocks; testing them block by block costs two 4-wide tests and a branchy loop over each
//! block's hit lanes (one closure call per hit), where one 8-wide test and a branch-free
//! minimum do. Measured within noise of the block-by-block test on the torus bench
//! (docs/bvh.md), so the queries do not use it; built only with the `bvh-experiments`
//! feature (`tuning::PAIR8`, `benches/bvh_layouts.rs`).
//!
//! **Bit-identical**: lane `l` runs exactly the operations of [`Tri4::intersect_bary`] (and so
//! of the scalar [`intersect_triangle`]) in the same order, on 256-bit registers; Rust never
//! contracts into FMA, so `t`, barycentrics and side are the same bits. Lanes whose edge
//! function is exactly zero are re-run through the scalar test (its f64 tie-break), as in
//! `Tri4`. The reduction returns the smallest `(t, key(lane))`, which is what taking the
//! lanes one by one under the BVH's tie rule (`t < best`, or equal `t` and lower scene
//! index, the caller's `key`) keeps.
#[cfg(target_arch = "x86_64")]
pub use avx2::closest_in_pair;

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use crate::geometry::tri4::{Tri4, Tri4Ray};
    use crate::geometry::triangle::{TriangleHit, intersect_triangle};
    use std::arch::x86_64::*;

    /// The closest triangle hit with `t ∈ (0, t_max)`, `t ≤ t_best` among the lanes of `lo`
    /// (lanes 0–3) and, when `hi_used`, `hi` (lanes 4–7; pass `hi = lo` otherwise): the
    /// lane and the scalar test's result for it, ties in `t` to the lane of lowest `key`
    /// (the BVH's scene index: leaf order need not be scene order), read only on a tie.
    /// Non-triangle lanes never hit (NaN vertices); the caller tests those shapes.
    #[inline]
    #[target_feature(enable = "avx2,bmi1,popcnt")]
    pub fn closest_in_pair(lo: &Tri4, hi: &Tri4, hi_used: bool, r: &Tri4Ray, t_max: f32, t_best: f32, key: impl Fn(u32) -> u32) -> Option<(u32, TriangleHit)> {
        // SAFETY: each row is 4 f32 inside its block; unaligned 128-bit loads.
        let row = |k: usize| unsafe { _mm256_loadu2_m128(hi.v[k].as_ref().as_ptr(), lo.v[k].as_ref().as_ptr()) };
        let (kx, ky, kz) = (r.wt.kx, r.wt.ky, r.wt.kz);
        let o = r.wt.o.to_array();
        let (ox, oy, oz) = (_mm256_set1_ps(o[kx]), _mm256_set1_ps(o[ky]), _mm256_set1_ps(o[kz]));
        let (sx, sy, sz) = (_mm256_set1_ps(r.wt.sx), _mm256_set1_ps(r.wt.sy), _mm256_set1_ps(r.wt.sz));
        // As `Tri4::intersect_bary`: `x' = (v[kx] − o[kx]) − Sx·(v[kz] − o[kz])`, ...
        let shear = |j: usize| {
            let z = _mm256_sub_ps(row(3 * j + kz), oz);
            let x = _mm256_sub_ps(_mm256_sub_ps(row(3 * j + kx), ox), _mm256_mul_ps(sx, z));
            let y = _mm256_sub_ps(_mm256_sub_ps(row(3 * j + ky), oy), _mm256_mul_ps(sy, z));
            (x, y, z)
        };
        let (ax, ay, az) = shear(0);
        let (bx, by, bz) = shear(1);
        let (cx, cy, cz) = shear(2);
        let u = _mm256_sub_ps(_mm256_mul_ps(cx, by), _mm256_mul_ps(cy, bx));
        let vv = _mm256_sub_ps(_mm256_mul_ps(ax, cy), _mm256_mul_ps(ay, cx));
        let w = _mm256_sub_ps(_mm256_mul_ps(bx, ay), _mm256_mul_ps(by, ax));
        let zero = _mm256_setzero_ps();
        let bits = |m: __m256| _mm256_movemask_ps(m) as u32;
        let eq0 = |a: __m256| _mm256_cmp_ps::<_CMP_EQ_OQ>(a, zero);
        let ge0 = |a: __m256| _mm256_cmp_ps::<_CMP_GE_OQ>(a, zero);
        let le0 = |a: __m256| _mm256_cmp_ps::<_CMP_LE_OQ>(a, zero);
        let tri_mask = lo.tri_mask | if hi_used { hi.tri_mask << 4 } else { 0 };
        let two_sided = lo.two_sided | hi.two_sided << 4;
        let tie = bits(_mm256_or_ps(_mm256_or_ps(eq0(u), eq0(vv)), eq0(w)));
        let front = bits(_mm256_and_ps(_mm256_and_ps(ge0(u), ge0(vv)), ge0(w)));
        let back = bits(_mm256_and_ps(_mm256_and_ps(le0(u), le0(vv)), le0(w))) & two_sided;
        let det = _mm256_add_ps(_mm256_add_ps(u, vv), w);
        let tz = _mm256_add_ps(
            _mm256_add_ps(_mm256_mul_ps(u, _mm256_mul_ps(sz, az)), _mm256_mul_ps(vv, _mm256_mul_ps(sz, bz))),
            _mm256_mul_ps(w, _mm256_mul_ps(sz, cz)),
        );
        let inv_det = _mm256_div_ps(_mm256_set1_ps(1.0), det);
        let mut t = _mm256_mul_ps(tz, inv_det);
        // `det != 0` is unordered-true on NaN, as glam's `cmpne`; NaN `t` fails the rest.
        let t_ok = _mm256_and_ps(
            _mm256_and_ps(_mm256_cmp_ps::<_CMP_NEQ_UQ>(det, zero), _mm256_cmp_ps::<_CMP_GT_OQ>(t, zero)),
            _mm256_and_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(t, _mm256_set1_ps(t_max)), _mm256_cmp_ps::<_CMP_LE_OQ>(t, _mm256_set1_ps(t_best))),
        );
        let mut b = [_mm256_mul_ps(u, inv_det), _mm256_mul_ps(vv, inv_det), _mm256_mul_ps(w, inv_det)];
        let mut side = bits(_mm256_cmp_ps::<_CMP_GT_OQ>(det, zero));
        let mut mask = (front | back) & bits(t_ok) & !tie & tri_mask;
        // Edge functions exactly zero: the scalar test redoes them in f64 (rare).
        let ties = tie & tri_mask;
        if ties != 0 {
            // SAFETY: [f32; 8] and __m256 have the same size.
            let (mut ta, mut ba): ([f32; 8], [[f32; 8]; 3]) = unsafe { (std::mem::transmute(t), std::mem::transmute(b)) };
            let mut m = ties;
            while m != 0 {
                let l = m.trailing_zeros() as usize;
                m &= m - 1;
                let (blk, bl) = if l < 4 { (lo, l) } else { (hi, l - 4) };
                let two = blk.two_sided >> bl & 1 == 1;
                if let Some(s) = intersect_triangle(&blk.triangle(bl), two, &r.wt, t_max)
                    && s.t <= t_best
                {
                    ta[l] = s.t;
                    for k in 0..3 {
                        ba[k][l] = s.b[k];
                    }
                    side = side & !(1 << l) | (s.front as u32) << l;
                    mask |= 1 << l;
                }
            }
            // SAFETY: as above.
            (t, b) = unsafe { (std::mem::transmute(ta), std::mem::transmute(ba)) };
        }
        if mask == 0 {
            return None;
        }
        // The smallest hit distance, then its lowest lane (Embree's `select_min`).
        let lane_bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
        let hit = _mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(mask as i32), lane_bit), lane_bit));
        let tm = _mm256_blendv_ps(_mm256_set1_ps(f32::INFINITY), t, hit);
        let m1 = _mm256_min_ps(tm, _mm256_permute2f128_ps::<1>(tm, tm));
        let m2 = _mm256_min_ps(m1, _mm256_permute_ps::<0b0100_1110>(m1));
        let m3 = _mm256_min_ps(m2, _mm256_permute_ps::<0b1011_0001>(m2));
        let nearest = bits(_mm256_cmp_ps::<_CMP_EQ_OQ>(tm, m3)) & mask;
        let mut l = nearest.trailing_zeros();
        if nearest & (nearest - 1) != 0 {
            // An exact tie between lanes (rare): the lowest key wins.
            let mut m = nearest & (nearest - 1);
            while m != 0 {
                let k = m.trailing_zeros();
                m &= m - 1;
                if key(k) < key(l) {
                    l = k;
                }
            }
        }
        let pick = |v: __m256| _mm256_cvtss_f32(_mm256_permutevar8x32_ps(v, _mm256_set1_epi32(l as i32)));
        Some((l, TriangleHit { t: pick(t), b: b.map(pick), front: side >> l & 1 == 1 }))
    }
}

#[cfg(target_arch = "x86_64")]
impl crate::geometry::bvh::Closest {
    /// [`crate::geometry::bvh::Closest::leaf`] with the leaf's blocks two at a time through
    /// one 8-lane test reduced to its closest lane ([`closest_in_pair`]), then the same update
    /// under the same tie rule (so the same winner): the 8-wide traversal's leaf test with
    /// `tuning::PAIR8`. Only for the AVX2 traversals (see `bvh_avx2.rs` `leaf8`).
    #[inline(always)]
    pub(in crate::geometry) fn leaf_pairs<const TUNE: u32>(
        &mut self,
        bvh: &crate::geometry::Bvh,
        blocks: &[crate::geometry::tri4::Tri4],
        ray: &crate::geometry::Ray,
        t_max: f32,
        t_cur: &mut f32,
    ) {
        use crate::geometry::shapes;
        for pair in blocks.chunks(2) {
            let lo = &pair[0];
            let (hi, hi_used) = match pair.get(1) {
                Some(hi) => (hi, true),
                None => (lo, false),
            };
            self.tests += (lo.lanes + if hi_used { hi.lanes } else { 0 }) as u64;
            // SAFETY: only reached on `WidePath::Avx2x8` (the callers are the AVX2
            // traversals of `bvh_avx2.rs`), where AVX2, BMI1 and POPCNT were detected.
            let key = |l: u32| bvh.scene_index(if l < 4 { lo.first + l } else { hi.first + l - 4 });
            if let Some((l, h)) = unsafe { closest_in_pair(lo, hi, hi_used, &self.r4, t_max, self.t_best, key) } {
                let i = if l < 4 { lo.first + l } else { hi.first + l - 4 };
                self.offer::<TUNE>(bvh, i, h.t, Some(h));
            }
            for b in &pair[..1 + hi_used as usize] {
                let mut other = b.other_mask();
                while other != 0 {
                    let i = b.first + other.trailing_zeros();
                    other &= other - 1;
                    if let Some(t) = shapes::hit_t(&bvh.prims()[i as usize].shape, ray, &self.r4.wt, t_max)
                        && t <= self.t_best
                    {
                        self.offer::<TUNE>(bvh, i, t, None);
                    }
                }
            }
        }
        *t_cur = self.t_best;
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::geometry::WidePath;
    use crate::geometry::test_util::Rng;
    use crate::geometry::tri4::{Tri4, Tri4Ray};
    use crate::geometry::triangle::{TriangleHit, WatertightRay, intersect_triangle};
    use glam::Vec3;

    /// The pair test returns, to the bit, what the scalar test on every lane reduced under
    /// the BVH's tie rule returns: on random blocks sharing vertices and edges (grid-snapped
    /// cases with axis-aligned rays through shared vertices take the f64 path), with padding
    /// lanes, one or two blocks, and `t_max`, `t_best` limits.
    #[test]
    fn pair_equals_scalar_lanes() {
        if !WidePath::Avx2x8.supported() {
            eprintln!("pair_equals_scalar_lanes: not run, this CPU lacks AVX2, BMI1 or POPCNT");
            return;
        }
        let mut rng = Rng(0x7718);
        let (mut hits, mut ties, mut equal_t) = (0, 0, 0);
        for i in 0..20000 {
            let base = rng.cube() * 2.0;
            let mut tris = [[Vec3::ZERO; 3]; 8];
            for t in tris.iter_mut() {
                *t = [base + rng.cube(), base + rng.cube(), base + rng.cube()];
            }
            // Shared vertices and edges, across the two blocks too; every 8th case two
            // lanes hold the same triangle (equal `t`: the lower tie key must win).
            tris[1][0] = tris[0][0];
            tris[2][0] = tris[0][1];
            tris[2][1] = tris[0][0];
            tris[5][0] = tris[0][0];
            tris[6] = [tris[1][1], tris[0][0], tris[1][2]];
            if i % 8 == 1 {
                tris[7] = tris[2];
            }
            if i % 4 == 0 {
                for t in tris.iter_mut() {
                    for v in t.iter_mut() {
                        *v = (*v * 4.0).round() / 4.0;
                    }
                }
            }
            let two_sided = |l: usize| (rng_bit(i, l)) ^ (l % 3 == 0);
            let (n_lo, n_hi) = (1 + (i % 4), if i % 3 == 0 { 0 } else { 1 + (i / 3) % 4 });
            let mut lo = Tri4::new(0);
            let mut hi = Tri4::new(4);
            for l in 0..n_lo {
                lo.set_triangle(l, &tris[l], two_sided(l));
            }
            for l in 0..n_hi {
                hi.set_triangle(l, &tris[4 + l], two_sided(4 + l));
            }
            if i % 11 == 0 && n_lo < 4 {
                lo.set_other(n_lo); // a non-triangle lane: never hit here
            }
            let (o, d) = if i % 4 == 0 && i % 3 == 0 {
                let axis = [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z][rng.u() as usize % 6];
                (tris[0][0] + axis * 4.0, -axis)
            } else {
                let o = base + rng.unit() * 4.0;
                let target = if i % 3 == 0 { tris[0][0] } else { tris[rng.u() as usize % 8][0] * 0.5 + tris[0][1] * 0.5 };
                (o, (target - o).normalize_or(Vec3::X))
            };
            let wt = WatertightRay::new(o, d);
            let t_max = if i % 5 == 0 { rng.range(0.0, 6.0) } else { f32::INFINITY };
            let t_best = if i % 7 == 0 { rng.range(0.0, 6.0) } else { f32::INFINITY };
            // Tie keys (scene indices) of the lanes: in lane order, or reversed (a leaf whose
            // order is not scene order), or scrambled.
            let rank: [u32; 8] = match i % 3 {
                0 => [0, 1, 2, 3, 4, 5, 6, 7],
                1 => [7, 6, 5, 4, 3, 2, 1, 0],
                _ => [5, 2, 7, 0, 3, 6, 1, 4],
            };
            // The reference: lanes one by one, equal t to the lower rank.
            let mut want: Option<(u32, TriangleHit)> = None;
            let lanes = (0..n_lo).map(|l| (l, &tris[l])).chain((0..n_hi).map(|l| (4 + l, &tris[4 + l])));
            for (l, tri) in lanes {
                if let Some(h) = intersect_triangle(tri, two_sided(l), &wt, t_max).filter(|h| h.t <= t_best)
                    && want.is_none_or(|(bl, b)| h.t < b.t || (h.t == b.t && rank[l] < rank[bl as usize]))
                {
                    equal_t += want.is_some_and(|(_, b)| h.t == b.t) as usize;
                    want = Some((l as u32, h));
                }
            }
            let got = if n_hi > 0 {
                // SAFETY: AVX2, BMI1 and POPCNT were detected above.
                unsafe { closest_in_pair(&lo, &hi, true, &Tri4Ray::new(wt), t_max, t_best, |l| rank[l as usize]) }
            } else {
                // SAFETY: as above.
                unsafe { closest_in_pair(&lo, &lo, false, &Tri4Ray::new(wt), t_max, t_best, |l| rank[l as usize]) }
            };
            let key = |h: Option<(u32, TriangleHit)>| h.map(|(l, h)| (l, h.t.to_bits(), h.b.map(f32::to_bits), h.front));
            assert_eq!(key(got), key(want), "case {i}");
            hits += got.is_some() as usize;
            ties += tris.iter().any(|t| zero_edge(t, &wt)) as usize;
        }
        assert!(hits > 8000 && ties > 100 && equal_t > 100, "hits {hits} ties {ties} equal {equal_t}");
    }

    fn rng_bit(i: usize, l: usize) -> bool {
        (i.wrapping_mul(0x9e37_79b9) >> (l + 3)) & 1 == 1
    }

    /// Whether the scalar test would take its f64 tie-break for this triangle.
    fn zero_edge(p: &[Vec3; 3], wt: &WatertightRay) -> bool {
        let s = |v: Vec3| {
            let a = (v - wt.o).to_array();
            (a[wt.kx] - wt.sx * a[wt.kz], a[wt.ky] - wt.sy * a[wt.kz])
        };
        let ((ax, ay), (bx, by), (cx, cy)) = (s(p[0]), s(p[1]), s(p[2]));
        cx * by - cy * bx == 0.0 || ax * cy - ay * cx == 0.0 || bx * ay - by * ax == 0.0
    }
}
