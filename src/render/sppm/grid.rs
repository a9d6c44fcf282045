//! The hash grid over one pass's visible points that photons look themselves up in
//! (Hachisuka & Jensen 2009, §4.2 "a spatial hash of the hit points"; pbrt-v4's SPPM
//! integrator builds the same each iteration). Cells are twice the largest radius, so a
//! visible point's sphere overlaps at most 2×2×2 cells; each point is listed in every
//! bucket those cells hash to (once per bucket, so a colliding pair of cells never lists
//! it twice), and a photon reads the one bucket of its own cell.
//!
//! Stored as compressed rows (bucket starts + point indices), built by a counting sort:
//! two allocations per pass, none per point.
use glam::Vec3;

use crate::sampling::rng::mix64;

pub struct VisiblePointGrid {
    origin: Vec3,
    inv: f32,
    /// Bounds of every point's sphere: photons outside cannot touch any point.
    lo: Vec3,
    hi: Vec3,
    mask: usize,
    starts: Vec<u32>,
    entries: Vec<u32>,
}

#[inline(always)]
fn hash(c: [i32; 3], mask: usize) -> usize {
    let key = (c[0] as u32 as u64) | ((c[1] as u32 as u64) << 21) | ((c[2] as u32 as u64) << 42);
    mix64(key) as usize & mask
}

impl VisiblePointGrid {
    /// A grid over `points` (position, radius); `None` entries are pixels without a
    /// visible point this pass.
    pub fn build(points: &[Option<(Vec3, f32)>]) -> VisiblePointGrid {
        let mut lo = Vec3::INFINITY;
        let mut hi = Vec3::NEG_INFINITY;
        let mut r_max = 0.0f32;
        let mut n = 0usize;
        for &(p, r) in points.iter().flatten() {
            lo = lo.min(p - Vec3::splat(r));
            hi = hi.max(p + Vec3::splat(r));
            r_max = r_max.max(r);
            n += 1;
        }
        let cap = (2 * n).next_power_of_two().max(2);
        let mask = cap - 1;
        // Keep the cell coordinates within i32 however small the radii get.
        let extent = (hi - lo).max_element().max(0.0);
        let cell = (2.0 * r_max).max(extent / 1.0e6).max(f32::MIN_POSITIVE);
        let inv = if n > 0 { 1.0 / cell } else { 1.0 };
        let origin = if n > 0 { lo } else { Vec3::ZERO };
        let mut grid = VisiblePointGrid { origin, inv, lo, hi, mask, starts: vec![0; cap + 1], entries: Vec::new() };
        // Count, prefix-sum, fill.
        let mut counts = vec![0u32; cap];
        for &(p, r) in points.iter().flatten() {
            grid.for_buckets(p, r, |b| counts[b] += 1);
        }
        let mut acc = 0u32;
        for (i, c) in counts.iter().enumerate() {
            grid.starts[i] = acc;
            acc += c;
        }
        grid.starts[cap] = acc;
        grid.entries = vec![0; acc as usize];
        let mut fill = grid.starts[..cap].to_vec();
        for (i, pr) in points.iter().enumerate() {
            if let Some((p, r)) = *pr {
                let entries = &mut grid.entries;
                let (origin, inv, mask) = (grid.origin, grid.inv, grid.mask);
                buckets(origin, inv, mask, p, r, |b| {
                    entries[fill[b] as usize] = i as u32;
                    fill[b] += 1;
                });
            }
        }
        grid
    }

    fn for_buckets(&self, p: Vec3, r: f32, f: impl FnMut(usize)) {
        buckets(self.origin, self.inv, self.mask, p, r, f)
    }

    /// Indices of the points whose bucket holds `p` (a superset of those whose sphere
    /// contains it: the caller tests the distance).
    #[inline]
    pub fn candidates(&self, p: Vec3) -> &[u32] {
        if p.cmplt(self.lo).any() || p.cmpgt(self.hi).any() || self.entries.is_empty() {
            return &[];
        }
        let c = (p - self.origin) * self.inv;
        let b = hash([c.x.floor() as i32, c.y.floor() as i32, c.z.floor() as i32], self.mask);
        &self.entries[self.starts[b] as usize..self.starts[b + 1] as usize]
    }

    pub fn memory_bytes(&self) -> usize {
        (self.starts.len() + self.entries.len()) * size_of::<u32>()
    }
}

/// Calls `f` once for each distinct bucket of the cells the sphere (p, r) overlaps.
#[inline]
fn buckets(origin: Vec3, inv: f32, mask: usize, p: Vec3, r: f32, mut f: impl FnMut(usize)) {
    let a = (p - Vec3::splat(r) - origin) * inv;
    let b = (p + Vec3::splat(r) - origin) * inv;
    let (lo, hi) = ([a.x.floor() as i32, a.y.floor() as i32, a.z.floor() as i32], [b.x.floor() as i32, b.y.floor() as i32, b.z.floor() as i32]);
    let mut seen = [usize::MAX; 8];
    let mut n = 0;
    for x in lo[0]..=hi[0].min(lo[0] + 1) {
        for y in lo[1]..=hi[1].min(lo[1] + 1) {
            for z in lo[2]..=hi[2].min(lo[2] + 1) {
                let h = hash([x, y, z], mask);
                if !seen[..n].contains(&h) {
                    seen[n] = h;
                    n += 1;
                    f(h);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::photon_map::synthetic::Rng;

    /// Every point whose sphere contains a probe is among the probe's candidates, once.
    #[test]
    fn candidates_cover_every_containing_sphere_once() {
        let mut rng = Rng::new(5);
        let pts: Vec<Option<(Vec3, f32)>> = (0..3000).map(|i| if i % 7 == 0 { None } else { Some((rng.vec3() * 10.0, 0.05 + 0.3 * rng.f32())) }).collect();
        let grid = VisiblePointGrid::build(&pts);
        for _ in 0..5000 {
            let q = rng.vec3() * 10.4 - 0.2;
            let cand = grid.candidates(q);
            let mut sorted = cand.to_vec();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), cand.len(), "a point is listed twice");
            for (i, pr) in pts.iter().enumerate() {
                if let Some((p, r)) = pr {
                    if p.distance_squared(q) <= r * r {
                        assert!(cand.contains(&(i as u32)), "point {i} missing at {q}");
                    }
                }
            }
        }
        assert!(VisiblePointGrid::build(&[None, None]).candidates(Vec3::ZERO).is_empty());
    }
}
