//! The hash grid over one pass's visible points that photons look themselves up in
//! (Hachisuka & Jensen 2009, §4.2 "a spatial hash of the hit points"; pbrt-v4's SPPM
//! integrator builds the same each iteration).
//!
//! Cells are twice the largest radius. Each visible point is listed once, in the bucket
//! of the cell holding its centre; a photon at `q` reads the buckets of the (at most)
//! 2×2×2 cells that the box `q ± r_max` overlaps, which hold every point whose sphere can
//! contain `q` (`|p − q| ≤ r ≤ r_max`). pbrt-v4 instead lists a point in every cell its
//! sphere overlaps and lets a photon read one bucket: the same candidates, but ~8 bucket
//! writes per point at build time, which made the build the largest serial step of a
//! one-pass render (250k points against 100k photons; docs/sppm.md). Distinct cells that
//! hash to the same bucket are read once.
//!
//! Stored as compressed rows (bucket starts + point indices, and beside each index the
//! point's centre and radius so that the distance test reads the bucket's own contiguous
//! memory, not the visible points scattered over the image), built by a counting sort:
//! three allocations per pass, none per point. Within a bucket, points are in index order.
use glam::Vec3;

use crate::sampling::rng::mix64;

pub struct VisiblePointGrid {
    cells: Cells,
    /// Largest radius of any point: how far from a photon a candidate's centre can be.
    r_max: f32,
    /// Bounds of every point's sphere: photons outside cannot touch any point.
    lo: Vec3,
    hi: Vec3,
    starts: Vec<u32>,
    entries: Vec<u32>,
    /// `(centre, radius)` of `entries[i]`, at the same position.
    spheres: Vec<[f32; 4]>,
}

#[inline(always)]
fn hash(c: [i32; 3], mask: usize) -> usize {
    let key = (c[0] as u32 as u64) | ((c[1] as u32 as u64) << 21) | ((c[2] as u32 as u64) << 42);
    mix64(key) as usize & mask
}

/// The hashed cells of SPPM's grids (this one and [`super::landing_grid`]): cubes of
/// twice the largest radius, so that a sphere or a box of that radius overlaps at most
/// 2×2×2 of them, each cell hashed into one of a power-of-two number of buckets.
#[derive(Clone, Copy, Debug)]
pub(super) struct Cells {
    origin: Vec3,
    inv: f32,
    mask: usize,
}

impl Cells {
    /// Cells of size 2·`r_max` from `lo`, over a box reaching to `hi`, in `buckets` (a
    /// power of two) buckets. Cells are never smaller than a millionth of the box, which
    /// keeps cell coordinates within i32 however small the radii get.
    pub(super) fn new(lo: Vec3, hi: Vec3, r_max: f32, buckets: usize) -> Cells {
        let extent = (hi - lo).max_element().max(0.0);
        let cell = (2.0 * r_max).max(extent / 1.0e6).max(f32::MIN_POSITIVE);
        Cells { origin: lo, inv: 1.0 / cell, mask: buckets - 1 }
    }

    #[inline(always)]
    fn cell(&self, p: Vec3) -> [i32; 3] {
        let c = (p - self.origin) * self.inv;
        [c.x.floor() as i32, c.y.floor() as i32, c.z.floor() as i32]
    }

    /// The bucket of the cell holding `p`.
    #[inline(always)]
    pub(super) fn bucket(&self, p: Vec3) -> usize {
        hash(self.cell(p), self.mask)
    }

    /// Calls `f` once with each distinct bucket of the cells that the box `c ± r`
    /// overlaps (`r` at most the cells' half size: at most two cells per axis; distinct
    /// cells that hash to one bucket give it once).
    #[inline(always)]
    pub(super) fn for_each_bucket(&self, c: Vec3, r: f32, mut f: impl FnMut(usize)) {
        let (a, b) = (self.cell(c - Vec3::splat(r)), self.cell(c + Vec3::splat(r)));
        let mut seen = [usize::MAX; 8];
        let mut n = 0;
        for x in a[0]..=b[0].min(a[0] + 1) {
            for y in a[1]..=b[1].min(a[1] + 1) {
                for z in a[2]..=b[2].min(a[2] + 1) {
                    let h = hash([x, y, z], self.mask);
                    if !seen[..n].contains(&h) {
                        seen[n] = h;
                        n += 1;
                        f(h);
                    }
                }
            }
        }
    }
}

impl VisiblePointGrid {
    /// A grid over `points` (position, radius); `None` entries are pixels without a
    /// visible point this pass.
    pub fn build(points: &[Option<(Vec3, f32)>]) -> VisiblePointGrid {
        Self::build_from(points.len(), |i| points[i])
    }

    /// [`Self::build`] over `count` points given by `point(i)`, so that callers whose
    /// points live in other arrays (SPPM's visible points and per-pixel radii) need not
    /// gather them into one image-sized array first.
    pub fn build_from(count: usize, point: impl Fn(usize) -> Option<(Vec3, f32)> + Sync) -> VisiblePointGrid {
        use rayon::prelude::*;
        // Bounds, largest radius and count: a parallel reduction (exact: min/max/count).
        let (lo, hi, r_max, n) = (0..count)
            .into_par_iter()
            .map(&point)
            .fold(
                || (Vec3::INFINITY, Vec3::NEG_INFINITY, 0.0f32, 0usize),
                |(lo, hi, rm, n), pr| match pr {
                    Some((p, r)) => (lo.min(p - Vec3::splat(r)), hi.max(p + Vec3::splat(r)), rm.max(r), n + 1),
                    None => (lo, hi, rm, n),
                },
            )
            .reduce(|| (Vec3::INFINITY, Vec3::NEG_INFINITY, 0.0f32, 0usize), |a, b| (a.0.min(b.0), a.1.max(b.1), a.2.max(b.2), a.3 + b.3));
        let cap = n.next_power_of_two().max(2);
        let cells = Cells::new(lo, hi, r_max, cap);
        // Each point's bucket, hashed in parallel (u32::MAX: no point); then the counting
        // sort's count, prefix sum and fill, serial but without hashing. `cap` ≤ 2^31 as
        // long as there are fewer than 2^31 points (pixels), so buckets fit in u32.
        let bucket: Vec<u32> = (0..count).into_par_iter().map(|i| point(i).map_or(u32::MAX, |(p, _)| cells.bucket(p) as u32)).collect();
        let mut starts = vec![0u32; cap + 1];
        for &b in bucket.iter().filter(|&&b| b != u32::MAX) {
            starts[b as usize + 1] += 1;
        }
        for i in 0..cap {
            starts[i + 1] += starts[i];
        }
        // Made (and so first touched) in parallel: the scatter below is serial, and on a
        // VM where fresh memory costs ~1 ms per MB its page faults were most of it.
        let mut entries: Vec<u32> = (0..n).into_par_iter().map(|_| 0).collect();
        let mut spheres: Vec<[f32; 4]> = (0..n).into_par_iter().map(|_| [0.0; 4]).collect();
        let mut fill = starts[..cap].to_vec();
        for (i, &b) in bucket.iter().enumerate() {
            if b == u32::MAX {
                continue;
            }
            if let Some((p, r)) = point(i) {
                let f = &mut fill[b as usize];
                entries[*f as usize] = i as u32;
                spheres[*f as usize] = [p.x, p.y, p.z, r];
                *f += 1;
            }
        }
        VisiblePointGrid { cells, r_max, lo, hi, starts, entries, spheres }
    }

    /// Calls `f` with the index of every point whose sphere contains `p`
    /// (`|centre − p|² ≤ r²`), each once.
    #[inline]
    pub fn for_each_within(&self, p: Vec3, mut f: impl FnMut(u32)) {
        if p.cmplt(self.lo).any() || p.cmpgt(self.hi).any() || self.entries.is_empty() {
            return;
        }
        self.cells.for_each_bucket(p, self.r_max, |h| {
            let range = self.starts[h] as usize..self.starts[h + 1] as usize;
            for (&i, s) in self.entries[range.clone()].iter().zip(&self.spheres[range]) {
                if (Vec3::new(s[0], s[1], s[2]) - p).length_squared() <= s[3] * s[3] {
                    f(i);
                }
            }
        });
    }

    pub fn memory_bytes(&self) -> usize {
        (self.starts.len() + self.entries.len()) * size_of::<u32>() + self.spheres.len() * size_of::<[f32; 4]>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::photon_map::synthetic::Rng;

    /// A probe finds exactly the points whose sphere contains it, each once.
    #[test]
    fn probes_find_exactly_the_spheres_containing_them() {
        let mut rng = Rng::new(5);
        let pts: Vec<Option<(Vec3, f32)>> = (0..3000).map(|i| if i % 7 == 0 { None } else { Some((rng.vec3() * 10.0, 0.05 + 0.3 * rng.f32())) }).collect();
        let grid = VisiblePointGrid::build(&pts);
        let mut hits = 0;
        for k in 0..6000 {
            // Uniform probes, and probes just off the centres (where spheres pile up).
            let q = match pts[k % pts.len()] {
                Some((p, r)) if k % 2 == 1 => p + (rng.vec3() - 0.5) * r,
                _ => rng.vec3() * 10.4 - 0.2,
            };
            let mut found = Vec::new();
            grid.for_each_within(q, |i| found.push(i));
            found.sort_unstable();
            let brute: Vec<u32> =
                pts.iter().enumerate().filter_map(|(i, pr)| pr.filter(|&(p, r)| (p - q).length_squared() <= r * r).map(|_| i as u32)).collect();
            assert_eq!(found, brute, "probe {q}");
            hits += brute.len();
        }
        assert!(hits > 3000, "the probes should find many points ({hits})");
        let mut none = 0;
        VisiblePointGrid::build(&[None, None]).for_each_within(Vec3::ZERO, |_| none += 1);
        assert_eq!(none, 0);
    }
}
