//! The incremental spatial index the merge rules search: a hash grid of the photons kept
//! so far (Teschner et al. 2003, "Optimized Spatial Hashing for Collision Detection").
//!
//! Photons are merged one after another in photon order, each against the photons kept
//! *before* it, so the index must accept insertions (and, for Ward's averaging, moves)
//! between queries; a kd-tree would need rebuilding. The rules make cells twice the
//! merge radius wide, so a query visits at most 2×2×2 cells: photons arrive in random
//! spatial order, so each cell lookup is a cache miss, and 8 misses with a few more
//! (contiguous) candidates each cost less than 27 with fewer. Cells keep their photons in
//! insertion order, so every query sees its candidates in the same order on every run.
use glam::Vec3;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// A hasher for packed cell coordinates: one SplitMix64 finaliser per key instead of
/// SipHash (the keys are not attacker-controlled).
#[derive(Default, Clone, Copy)]
pub struct CellHasher(u64);

impl Hasher for CellHasher {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = crate::sampling::rng::mix64(self.0 ^ b as u64);
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = crate::sampling::rng::mix64(self.0 ^ v);
    }
    fn finish(&self) -> u64 {
        self.0
    }
}

/// Cell coordinates are clamped to ±2²⁰ so three of them pack into one u64.
const COORD_LIMIT: f32 = (1 << 20) as f32;

pub struct MergeGrid {
    inv_cell: f32,
    cell_of: HashMap<u64, u32, BuildHasherDefault<CellHasher>>,
    lists: Vec<Vec<u32>>,
}

impl MergeGrid {
    /// A grid whose cells are `cell` wide (the merge radius; clamped to a positive size).
    pub fn new(cell: f32) -> MergeGrid {
        let cell = if cell.is_finite() && cell > 0.0 { cell } else { 1.0 };
        MergeGrid { inv_cell: 1.0 / cell, cell_of: HashMap::default(), lists: Vec::new() }
    }

    #[inline]
    fn coord(&self, x: f32) -> i32 {
        (x * self.inv_cell).floor().clamp(-COORD_LIMIT, COORD_LIMIT) as i32
    }

    #[inline]
    fn key(c: [i32; 3]) -> u64 {
        let f = |v: i32| (v as i64 + (1 << 20)) as u64 & 0x1F_FFFF;
        f(c[0]) << 42 | f(c[1]) << 21 | f(c[2])
    }

    fn cell(&self, p: Vec3) -> [i32; 3] {
        [self.coord(p.x), self.coord(p.y), self.coord(p.z)]
    }

    /// Adds photon `id` at `p`.
    pub fn insert(&mut self, id: u32, p: Vec3) {
        let key = Self::key(self.cell(p));
        let next = self.lists.len() as u32;
        let slot = *self.cell_of.entry(key).or_insert(next);
        if slot == next {
            self.lists.push(Vec::new());
        }
        self.lists[slot as usize].push(id);
    }

    /// Removes photon `id`, which was inserted at `p`. Keeps the order of the others.
    pub fn remove(&mut self, id: u32, p: Vec3) -> bool {
        let Some(&slot) = self.cell_of.get(&Self::key(self.cell(p))) else { return false };
        let list = &mut self.lists[slot as usize];
        match list.iter().position(|&i| i == id) {
            Some(at) => {
                list.remove(at);
                true
            }
            None => false,
        }
    }

    /// Moves photon `id` from `from` to `to` (an averaged entry whose mean moved).
    pub fn relocate(&mut self, id: u32, from: Vec3, to: Vec3) {
        if self.cell(from) != self.cell(to) && self.remove(id, from) {
            self.insert(id, to);
        }
    }

    /// Calls `f` with every photon in the cells overlapping the cube of half-width `r`
    /// around `p` (a superset of those within distance `r`), cell by cell in x, y, z
    /// order and within a cell in insertion order.
    pub fn for_each_candidate(&self, p: Vec3, r: f32, mut f: impl FnMut(u32)) {
        let (lo, hi) = (self.cell(p - Vec3::splat(r)), self.cell(p + Vec3::splat(r)));
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                for z in lo[2]..=hi[2] {
                    if let Some(&slot) = self.cell_of.get(&Self::key([x, y, z])) {
                        self.lists[slot as usize].iter().for_each(|&i| f(i));
                    }
                }
            }
        }
    }

    /// Bytes held (hash table + cell lists), for the report.
    pub fn memory_bytes(&self) -> usize {
        self.cell_of.capacity() * (size_of::<u64>() + size_of::<u32>() + 1)
            + self.lists.capacity() * size_of::<Vec<u32>>()
            + self.lists.iter().map(|l| l.capacity() * size_of::<u32>()).sum::<usize>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_every_photon_within_the_radius_like_brute_force() {
        let mut rng = crate::sampling::Rng::new(5, crate::sampling::StreamKey::Other { purpose: 90, index: 0 });
        let pts: Vec<Vec3> = (0..3000).map(|_| Vec3::new(rng.f32() * 2.0 - 1.0, rng.f32() * 2.0 - 1.0, rng.f32() * 0.1)).collect();
        let r = 0.07;
        let mut g = MergeGrid::new(r);
        for (i, &p) in pts.iter().enumerate() {
            g.insert(i as u32, p);
        }
        for q in pts.iter().step_by(37) {
            let mut got = Vec::new();
            g.for_each_candidate(*q, r, |i| {
                if pts[i as usize].distance_squared(*q) <= r * r {
                    got.push(i)
                }
            });
            got.sort_unstable();
            let want: Vec<u32> = (0..pts.len() as u32).filter(|&i| pts[i as usize].distance_squared(*q) <= r * r).collect();
            assert_eq!(got, want);
        }
        // Relocation keeps the photon findable at its new place only.
        let (from, to) = (pts[0], pts[0] + Vec3::new(0.5, 0.0, 0.0));
        g.relocate(0, from, to);
        let mut at_new = false;
        g.for_each_candidate(to, 1e-3, |i| at_new |= i == 0);
        let mut at_old = false;
        g.for_each_candidate(from, 1e-3, |i| at_old |= i == 0);
        assert!(at_new && !at_old);
        assert!(g.memory_bytes() > 3000 * 4);
    }
}
