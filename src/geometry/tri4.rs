//! Four triangles in structure-of-arrays form, tested against one ray at once with the
//! watertight test of Woop, Benthin & Wald (JCGT 2(1), 2013) — the 4-wide leaf layout of
//! Embree-style wide BVHs (Wald et al. 2014, "Embree: A Kernel Framework for Efficient CPU
//! Ray Tracing", §4.2).
//!
//! Each lane runs exactly the operations of the scalar [`intersect_triangle`], in the same
//! order, on `glam::Vec4` (SSE2 on x86_64, part of its baseline, so no CPU detection is
//! needed; plain `f32` elsewhere). Rust never contracts `a * b + c` into an FMA, so a lane's
//! `t` is bit-identical to the scalar one. The rare lanes where an edge function is exactly
//! zero (the ray passes through an edge or vertex) are re-run through the scalar test, which
//! breaks the tie in f64 (paper §4.2): watertightness is the scalar code's.
//!
//! Lanes that hold no triangle (padding, or a sphere / cylinder / annulus sharing the leaf)
//! have NaN vertices, which no comparison accepts; the BVH tests those shapes separately.
use super::triangle::{TriangleHit, WatertightRay, intersect_triangle};
use glam::{Vec3, Vec4};

/// Four triangles of one leaf, `v[3·vertex + axis]` holding that coordinate for the four
/// lanes. Lane `l` is primitive `first + l` of [`super::Bvh::prims`]. 160 bytes.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
pub struct Tri4 {
    pub v: [Vec4; 9],
    /// Primitive index of lane 0.
    pub first: u32,
    /// Number of lanes in use (1..=4).
    pub lanes: u32,
    /// Bit `l`: lane `l` is a triangle.
    pub tri_mask: u32,
    /// Bit `l`: lane `l` is a two-sided triangle.
    pub two_sided: u32,
}

const _: () = assert!(std::mem::size_of::<Tri4>() == 160);

impl Tri4 {
    /// An empty block for primitives `first..`; fill lanes with [`Tri4::set_triangle`] and
    /// [`Tri4::set_other`].
    pub fn new(first: u32) -> Tri4 {
        Tri4 { v: [Vec4::NAN; 9], first, lanes: 0, tri_mask: 0, two_sided: 0 }
    }

    pub fn set_triangle(&mut self, lane: usize, p: &[Vec3; 3], two_sided: bool) {
        for (j, v) in p.iter().enumerate() {
            for k in 0..3 {
                self.v[3 * j + k][lane] = v[k];
            }
        }
        self.tri_mask |= 1 << lane;
        self.two_sided |= (two_sided as u32) << lane;
        self.lanes = self.lanes.max(lane as u32 + 1);
    }

    /// A lane holding a non-triangle shape: vertices stay NaN, the caller tests it.
    pub fn set_other(&mut self, lane: usize) {
        self.lanes = self.lanes.max(lane as u32 + 1);
    }

    /// Bits of the lanes that are not triangles but real shapes.
    #[inline(always)]
    pub fn other_mask(&self) -> u32 {
        ((1u32 << self.lanes) - 1) & !self.tri_mask
    }

    /// The vertices of lane `l`.
    pub fn triangle(&self, l: usize) -> [Vec3; 3] {
        std::array::from_fn(|j| Vec3::new(self.v[3 * j][l], self.v[3 * j + 1][l], self.v[3 * j + 2][l]))
    }

    /// The watertight test on all four lanes for `t ∈ (0, t_max)` and `t ≤ t_best` (the hit
    /// distances and the bit mask of lanes that hit, equal lane by lane to
    /// [`intersect_triangle`] with the same limits), keeping what the scalar test returns
    /// besides `t` — the barycentrics `u·(1/det), v·(1/det), w·(1/det)` and the side (`det > 0`) — so the
    /// winner's [`super::Hit`] is built without re-running the test (`tuning::LANE_HIT`,
    /// docs/bvh.md). Each lane's values are those of [`intersect_triangle`], bit for bit: the
    /// same products of the same operands (unused outputs are dead code for the callers
    /// that only need `t`).
    #[inline(always)]
    pub fn intersect_bary(&self, r: &Tri4Ray, t_max: f32, t_best: f32) -> Tri4Hits {
        let v = &self.v;
        let (ox, oy, oz) = (r.o[r.wt.kx], r.o[r.wt.ky], r.o[r.wt.kz]);
        let (kx, ky, kz) = (r.wt.kx, r.wt.ky, r.wt.kz);
        let shear = |j: usize| {
            let z = v[3 * j + kz] - oz;
            ((v[3 * j + kx] - ox) - r.sx * z, (v[3 * j + ky] - oy) - r.sy * z, z)
        };
        let (ax, ay, az) = shear(0);
        let (bx, by, bz) = shear(1);
        let (cx, cy, cz) = shear(2);
        let u = cx * by - cy * bx;
        let vv = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        let zero = Vec4::ZERO;
        let tie = (u.cmpeq(zero) | vv.cmpeq(zero) | w.cmpeq(zero)).bitmask();
        let front = (u.cmpge(zero) & vv.cmpge(zero) & w.cmpge(zero)).bitmask();
        let back = (u.cmple(zero) & vv.cmple(zero) & w.cmple(zero)).bitmask() & self.two_sided;
        // No lane inside its edges and none on an edge: the block misses, whatever `t`
        // would be (the mask below would be 0). Most block tests of incoherent rays end
        // here, before the division (Embree's intersectors exit the same way).
        if (front | back) & !tie == 0 && tie & self.tri_mask == 0 {
            return Tri4Hits { t: zero, b: [zero; 3], front: 0, mask: 0 };
        }
        let det = u + vv + w;
        let tz = u * (r.sz * az) + vv * (r.sz * bz) + w * (r.sz * cz);
        let inv_det = Vec4::ONE / det;
        let t = tz * inv_det;
        let t_ok = (det.cmpne(zero) & t.cmpgt(zero) & t.cmplt(Vec4::splat(t_max)) & t.cmple(Vec4::splat(t_best))).bitmask();
        let mut h = Tri4Hits { t, b: [u * inv_det, vv * inv_det, w * inv_det], front: det.cmpgt(zero).bitmask(), mask: (front | back) & t_ok & !tie };
        // Edge functions exactly zero: the scalar test redoes them in f64 (rare).
        let mut ties = tie & self.tri_mask;
        while ties != 0 {
            let l = ties.trailing_zeros() as usize;
            ties &= ties - 1;
            let two = self.two_sided >> l & 1 == 1;
            if let Some(s) = intersect_triangle(&self.triangle(l), two, &r.wt, t_max)
                && s.t <= t_best
            {
                h.t[l] = s.t;
                for k in 0..3 {
                    h.b[k][l] = s.b[k];
                }
                h.front = h.front & !(1 << l) | (s.front as u32) << l;
                h.mask |= 1 << l;
            }
        }
        h
    }
}

/// What [`Tri4::intersect_bary`] finds: per lane the distance, barycentrics and side of the
/// scalar [`intersect_triangle`], and the mask of lanes that hit (only those lanes' values
/// mean anything).
#[derive(Clone, Copy, Debug)]
pub struct Tri4Hits {
    pub t: Vec4,
    pub b: [Vec4; 3],
    /// Bit `l`: lane `l` hit its front side (`det > 0`).
    pub front: u32,
    pub mask: u32,
}

impl Tri4Hits {
    /// Lane `l` as the scalar test's [`TriangleHit`].
    #[inline(always)]
    pub fn lane(&self, l: usize) -> TriangleHit {
        TriangleHit { t: self.t[l], b: [self.b[0][l], self.b[1][l], self.b[2][l]], front: self.front >> l & 1 == 1 }
    }
}

/// A ray prepared for [`Tri4::intersect_bary`]: the scalar watertight constants and their
/// four-lane splats.
#[derive(Clone, Copy, Debug)]
pub struct Tri4Ray {
    pub wt: WatertightRay,
    pub o: [Vec4; 3],
    pub sx: Vec4,
    pub sy: Vec4,
    pub sz: Vec4,
}

impl Tri4Ray {
    #[inline]
    pub fn new(wt: WatertightRay) -> Tri4Ray {
        Tri4Ray {
            wt,
            o: [Vec4::splat(wt.o.x), Vec4::splat(wt.o.y), Vec4::splat(wt.o.z)],
            sx: Vec4::splat(wt.sx),
            sy: Vec4::splat(wt.sy),
            sz: Vec4::splat(wt.sz),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::test_util::Rng;

    /// Every lane agrees with the scalar test to the bit (hit or miss, and `t`), including
    /// rays aimed exactly at shared vertices and edges, where the f64 tie-break runs.
    #[test]
    fn lanes_equal_scalar_test() {
        let mut rng = Rng(0x7714);
        let (mut hits, mut ties) = (0, 0);
        for i in 0..20000 {
            let base = rng.cube() * 2.0;
            let mut tris = [[Vec3::ZERO; 3]; 4];
            for t in tris.iter_mut() {
                *t = [base + rng.cube(), base + rng.cube(), base + rng.cube()];
            }
            // Share a vertex and an edge between lanes, on a grid so ties happen.
            tris[1][0] = tris[0][0];
            tris[2][0] = tris[0][1];
            tris[2][1] = tris[0][0];
            if i % 4 == 0 {
                for t in tris.iter_mut() {
                    for v in t.iter_mut() {
                        *v = (*v * 4.0).round() / 4.0;
                    }
                }
            }
            let two_sided = rng.f() < 0.5;
            let mut block = Tri4::new(0);
            for (l, t) in tris.iter().enumerate() {
                block.set_triangle(l, t, two_sided ^ (l == 3));
            }
            // Every third ray runs along an axis from a grid point straight at a shared
            // (grid) vertex: its edge functions are exactly zero there.
            let (o, d) = if i % 4 == 0 && i % 3 == 0 {
                let axis = [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z][rng.u() as usize % 6];
                (tris[0][0] + axis * 4.0, -axis)
            } else {
                let o = base + rng.unit() * 4.0;
                let target = if i % 3 == 0 { tris[0][0] } else { tris[rng.u() as usize % 4][0] * 0.5 + tris[0][1] * 0.5 };
                (o, (target - o).normalize_or(Vec3::X))
            };
            let wt = WatertightRay::new(o, d);
            let t_max = if i % 5 == 0 { rng.range(0.0, 6.0) } else { f32::INFINITY };
            let t_best = if i % 7 == 0 { rng.range(0.0, 6.0) } else { f32::INFINITY };
            let full = block.intersect_bary(&Tri4Ray::new(wt), t_max, t_best);
            let (t, mask) = (full.t, full.mask);
            for l in 0..4 {
                let want = intersect_triangle(&tris[l], two_sided ^ (l == 3), &wt, t_max).filter(|h| h.t <= t_best);
                let got = (mask >> l & 1 == 1).then_some(t[l]);
                assert_eq!(got.map(f32::to_bits), want.map(|h| h.t.to_bits()), "lane {l} case {i}");
                // The kept barycentrics and side are the scalar test's, to the bit.
                let bits = |h: TriangleHit| (h.t.to_bits(), h.b.map(f32::to_bits), h.front);
                assert_eq!((full.mask >> l & 1 == 1).then(|| bits(full.lane(l))), want.map(bits), "lane {l} case {i}");
                hits += got.is_some() as usize;
            }
            ties += tris.iter().any(|t| has_zero_edge_function(t, &wt)) as usize;
        }
        assert!(hits > 10000 && ties > 100, "hits {hits} ties {ties}");
    }

    /// Whether the scalar test would take its f64 tie-break for this triangle.
    fn has_zero_edge_function(p: &[Vec3; 3], wt: &WatertightRay) -> bool {
        let s = |v: Vec3| {
            let a = (v - wt.o).to_array();
            (a[wt.kx] - wt.sx * a[wt.kz], a[wt.ky] - wt.sy * a[wt.kz])
        };
        let ((ax, ay), (bx, by), (cx, cy)) = (s(p[0]), s(p[1]), s(p[2]));
        cx * by - cy * bx == 0.0 || ax * cy - ay * cx == 0.0 || bx * ay - by * ax == 0.0
    }

    #[test]
    fn padding_and_other_lanes_never_hit() {
        let mut block = Tri4::new(5);
        let p = [Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, -1.0, 0.0), Vec3::new(0.0, 1.0, 0.0)];
        block.set_triangle(0, &p, false);
        block.set_other(1);
        assert_eq!((block.lanes, block.other_mask()), (2, 0b10));
        let wt = WatertightRay::new(Vec3::new(0.0, 0.0, 1.0), -Vec3::Z);
        let h = block.intersect_bary(&Tri4Ray::new(wt), f32::INFINITY, f32::INFINITY);
        assert_eq!((h.mask, h.t[0]), (1, 1.0));
        assert_eq!(block.triangle(0), p);
    }
}
