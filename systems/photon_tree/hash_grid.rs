//! `hash_grid`: the photons in a uniform grid of cubic cells hashed into an
//! open-addressing table (Teschner et al. 2003, "Optimized Spatial Hashing for Collision
//! Detection of Deformable Objects"; the structure pbrt-v4's SPPM integrator builds
//! over its visible points, §"Stochastic Progressive Photon Mapping"), next to the
//! kd-trees so the framework can say which structure answers which query fastest.
//!
//! Layout, chosen like the kd-trees' for streaming gathers:
//! - photons are sorted by cell, each occupied cell owning one contiguous run, so a
//!   cell scan is a linear read with no index indirection;
//! - the table holds only occupied cells, keyed by their packed integer coordinates
//!   (21 bits per axis), so distinct cells never share a slot and no query can meet a
//!   photon twice: queries stay exact without deduplication.
//!
//! A radius query visits the cells overlapping the query's bounding cube; a kNN query
//! visits rings of cells of growing Chebyshev distance around the query's cell and stops
//! when the nearest point of the next ring is farther than the k-th photon found. Both
//! fall back to a scan of the occupied cells (with the cell-to-query distance pruning)
//! when the cells they would look up outnumber the occupied ones, so no query costs more
//! than a pass over the table.
use glam::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::photon_map::photon::drop_non_finite;
use crate::photon_map::tree::dist2;
use crate::photon_map::{Bounds, KnnHeap, MapPhoton, PhotonArray, PhotonFilter, PhotonTree, QueryStats};
use crate::sampling::rng::mix64;

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Edge of a grid cell in scene units; 0 = automatic: about [`TARGET_PER_CELL`]
    /// photons per occupied cell, from the photon count and the area of the photons'
    /// bounding box (photons lie on surfaces), corrected once by the measured occupancy.
    pub cell_size: f32,
}

impl Default for Params {
    fn default() -> Self {
        Params { cell_size: 0.0 }
    }
}

/// Photons per occupied cell the automatic cell size aims at (benches/kdtree.rs).
pub const TARGET_PER_CELL: f64 = 16.0;
/// Bits of each packed cell coordinate.
const AXIS_BITS: u32 = 21;
const MAX_CELLS_PER_AXIS: i64 = (1 << AXIS_BITS) - 1;
const EMPTY_KEY: u64 = u64::MAX;

/// One slot of the open-addressing table: an occupied cell and its photon run.
#[derive(Clone, Copy, Debug)]
struct Slot {
    key: u64,
    start: u32,
    count: u32,
}

#[derive(Clone, Debug)]
pub struct HashGrid {
    photons: PhotonArray,
    slots: Vec<Slot>,
    /// Table slots (`slots.len()`), kept for the index computation.
    cap: usize,
    /// Occupied cells (table entries in use).
    cells: usize,
    origin: Vec3,
    cell_size: f32,
    inv: f32,
    dims: [i64; 3],
}

/// Builds the grid; photons with non-finite positions are dropped.
pub fn build(mut photons: Vec<MapPhoton>, params: &Params) -> HashGrid {
    drop_non_finite(&mut photons);
    assert!(photons.len() <= u32::MAX as usize, "more than 2^32 photons");
    let bounds = Bounds::of_points(photons.iter().map(MapPhoton::position));
    let extent = bounds.extent();
    let origin = if photons.is_empty() { Vec3::ZERO } else { bounds.min };
    // The cell must be large enough that every axis fits in AXIS_BITS bits.
    let min_size = extent.max_element() / (MAX_CELLS_PER_AXIS - 1) as f32;
    let fit = |s: f32| if s.is_finite() && s > 0.0 { s.max(min_size) } else { 1.0f32.max(min_size) };
    let mut cell_size = if params.cell_size > 0.0 { fit(params.cell_size) } else { fit(auto_cell_size(photons.len(), extent)) };
    let mut keyed = keys(&photons, origin, cell_size, extent);
    if params.cell_size <= 0.0 && !photons.is_empty() {
        // One correction by the measured occupancy (surface scaling: photons per cell ∝ s²).
        let occupied = count_runs(&keyed);
        let per_cell = photons.len() as f64 / occupied.max(1) as f64;
        if !(0.5..=2.0).contains(&(per_cell / TARGET_PER_CELL)) {
            cell_size = fit(cell_size * (TARGET_PER_CELL / per_cell).sqrt() as f32);
            keyed = keys(&photons, origin, cell_size, extent);
        }
    }
    let inv = 1.0 / cell_size;
    let dims = extent.to_array().map(|e| (((e * inv).floor() as i64) + 1).clamp(1, MAX_CELLS_PER_AXIS));
    let pos = keyed.par_iter().map(|&(_, i)| photons[i as usize].pos).collect();
    let rest = keyed.par_iter().map(|&(_, i)| photons[i as usize].payload()).collect();
    let sorted = PhotonArray::from_parts(pos, rest);
    let cells = count_runs(&keyed);
    // Load factor ≤ 3/4 with any table size (not a power of two: rounding up to one made
    // the table up to 4x the cells, 4.2 B per photon at 10^6 and the map 40.2 B per
    // photon, over the 40-B budget); slots are addressed by multiply-shift (Lemire 2019).
    let cap = (cells + cells / 3 + 1).max(2);
    let mut grid = HashGrid { photons: sorted, slots: vec![Slot { key: EMPTY_KEY, start: 0, count: 0 }; cap], cap, cells, origin, cell_size, inv, dims };
    let mut start = 0usize;
    while start < keyed.len() {
        let key = keyed[start].0;
        let mut end = start + 1;
        while end < keyed.len() && keyed[end].0 == key {
            end += 1;
        }
        grid.insert(Slot { key, start: start as u32, count: (end - start) as u32 });
        start = end;
    }
    grid
}

/// Cell edge for about [`TARGET_PER_CELL`] photons per occupied cell, assuming the
/// photons cover the faces of their bounding box (a closed room); a line or a point
/// falls back to the longest extent.
fn auto_cell_size(n: usize, e: Vec3) -> f32 {
    if n == 0 {
        return 1.0;
    }
    let area = 2.0 * (e.x as f64 * e.y as f64 + e.y as f64 * e.z as f64 + e.z as f64 * e.x as f64);
    let longest = e.max_element() as f64;
    let s = if area > longest * longest * 1e-6 { (TARGET_PER_CELL * area / n as f64).sqrt() } else { longest * TARGET_PER_CELL / n as f64 };
    s as f32
}

/// `(cell key, photon index)` sorted by key, ties by index: the stable order, so it does
/// not depend on the thread count, but from rayon's unstable (pattern-defeating
/// quicksort) parallel sort of the unique pairs, which needs no merge buffer and measured
/// faster than the stable merge sort (docs/kdtree.md).
fn keys(photons: &[MapPhoton], origin: Vec3, cell_size: f32, extent: Vec3) -> Vec<(u64, u32)> {
    let inv = 1.0 / cell_size;
    let dims = extent.to_array().map(|e| (((e * inv).floor() as i64) + 1).clamp(1, MAX_CELLS_PER_AXIS));
    let mut k: Vec<(u64, u32)> = photons.par_iter().enumerate().map(|(i, p)| (pack(cell_of(p.position(), origin, inv, dims)), i as u32)).collect();
    k.par_sort_unstable();
    k
}

fn count_runs(keyed: &[(u64, u32)]) -> usize {
    keyed.windows(2).filter(|w| w[0].0 != w[1].0).count() + usize::from(!keyed.is_empty())
}

/// Unclamped integer cell of a point (saturating for non-finite input).
#[inline(always)]
fn raw_cell(p: Vec3, origin: Vec3, inv: f32) -> [i64; 3] {
    let c = (p - origin) * inv;
    [c.x.floor() as i64, c.y.floor() as i64, c.z.floor() as i64]
}

/// The cell a stored photon belongs to: clamped into the grid, so rounding at the far
/// faces of the bounds never makes a cell outside it.
#[inline(always)]
fn cell_of(p: Vec3, origin: Vec3, inv: f32, dims: [i64; 3]) -> [i64; 3] {
    let c = raw_cell(p, origin, inv);
    [c[0].clamp(0, dims[0] - 1), c[1].clamp(0, dims[1] - 1), c[2].clamp(0, dims[2] - 1)]
}

#[inline(always)]
fn pack(c: [i64; 3]) -> u64 {
    (c[0] as u64) | ((c[1] as u64) << AXIS_BITS) | ((c[2] as u64) << (2 * AXIS_BITS))
}

#[inline(always)]
fn unpack(k: u64) -> [i64; 3] {
    let m = (1u64 << AXIS_BITS) - 1;
    [(k & m) as i64, ((k >> AXIS_BITS) & m) as i64, ((k >> (2 * AXIS_BITS)) & m) as i64]
}

impl HashGrid {
    fn insert(&mut self, slot: Slot) {
        let mut i = self.home(slot.key);
        while self.slots[i].key != EMPTY_KEY {
            i = if i + 1 == self.cap { 0 } else { i + 1 };
        }
        self.slots[i] = slot;
    }

    /// The photon run of cell `c` (empty if the cell is not occupied).
    #[inline(always)]
    fn lookup(&self, c: [i64; 3], stats: &mut QueryStats) -> (usize, usize) {
        stats.nodes_visited += 1;
        let key = pack(c);
        let mut i = self.home(key);
        loop {
            let s = self.slots[i];
            if s.key == key {
                return (s.start as usize, s.count as usize);
            }
            if s.key == EMPTY_KEY {
                return (0, 0);
            }
            i = if i + 1 == self.cap { 0 } else { i + 1 };
        }
    }

    /// The first slot probed for `key`: its hash mapped onto `0..cap` by a multiply-shift
    /// (Lemire 2019, "Fast random integer generation in an interval"), no division.
    #[inline(always)]
    fn home(&self, key: u64) -> usize {
        ((mix64(key) as u128 * self.cap as u128) >> 64) as usize
    }

    pub fn cell_size(&self) -> f32 {
        self.cell_size
    }

    pub fn occupied_cells(&self) -> usize {
        self.cells
    }

    /// Absolute slack that keeps cell-distance bounds below every float photon
    /// distance in the cell (rounding of the cell edges and of `dist2`).
    #[inline(always)]
    fn slack(&self, q: Vec3) -> f32 {
        1e-5 * (self.cell_size + q.abs().max_element() + self.origin.abs().max_element())
    }

    /// Lower bound of the distance² from `q` to any photon in cell `c`.
    #[inline(always)]
    fn cell_lower_bound2(&self, q: Vec3, c: [i64; 3], slack: f32) -> f32 {
        let lo = self.origin + Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32) * self.cell_size;
        let hi = lo + Vec3::splat(self.cell_size);
        let d = (lo - q).max(q - hi).max(Vec3::ZERO).length();
        let d = (d * (1.0 - 1e-5) - slack).max(0.0);
        d * d
    }

    fn cell_box(&self, c: [i64; 3]) -> Bounds {
        let lo = self.origin + Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32) * self.cell_size;
        Bounds::new(lo, lo + Vec3::splat(self.cell_size))
    }

    #[inline(always)]
    fn scan_knn<const FILTERED: bool>(&self, run: (usize, usize), q: &[f32; 3], filter: &PhotonFilter, heap: &mut KnnHeap, stats: &mut QueryStats) {
        let (first, count) = run;
        stats.photons_tested += count as u64;
        let rest = self.photons.payloads();
        for (j, p) in self.photons.positions()[first..first + count].iter().enumerate() {
            let d2 = dist2(p, q);
            if d2 <= heap.bound() && (!FILTERED || filter.accepts_payload(&rest[first + j])) {
                heap.push(d2, (first + j) as u32);
            }
        }
    }

    /// Offers the photons of every occupied cell outside the block `[blo, bhi]` (cell
    /// coordinates; an empty block when `blo > bhi`) whose cell may hold a candidate.
    fn knn_scan_rest<const FILTERED: bool>(&self, q: Vec3, blo: [i64; 3], bhi: [i64; 3], filter: &PhotonFilter, heap: &mut KnnHeap, stats: &mut QueryStats) {
        let qa = q.to_array();
        let slack = self.slack(q);
        for s in &self.slots {
            if s.key == EMPTY_KEY {
                continue;
            }
            let c = unpack(s.key);
            if (0..3).all(|a| c[a] >= blo[a] && c[a] <= bhi[a]) {
                continue;
            }
            stats.nodes_visited += 1;
            if self.cell_lower_bound2(q, c, slack) > heap.bound() {
                continue;
            }
            self.scan_knn::<FILTERED>((s.start as usize, s.count as usize), &qa, filter, heap, stats);
        }
    }

    fn knn_impl<const FILTERED: bool>(&self, q: Vec3, filter: &PhotonFilter, heap: &mut KnnHeap, stats: &mut QueryStats) {
        let qa = q.to_array();
        let slack = self.slack(q);
        // The query's cell, kept within a range where cell arithmetic cannot overflow;
        // a query that far away still works through the fallback scan.
        let lim = 1i64 << (AXIS_BITS + 2);
        let raw = raw_cell(q, self.origin, self.inv);
        let c = [raw[0].clamp(-lim, lim), raw[1].clamp(-lim, lim), raw[2].clamp(-lim, lim)];
        let last = [self.dims[0] - 1, self.dims[1] - 1, self.dims[2] - 1];
        // First ring that reaches the grid.
        let d0 = (0..3).map(|a| (-c[a]).max(c[a] - last[a]).max(0)).max().unwrap_or(0);
        let mut d = d0;
        loop {
            // Stop when nothing at Chebyshev distance >= d can beat the k-th photon.
            if d > 0 {
                let lo = self.origin + Vec3::new((c[0] - d + 1) as f32, (c[1] - d + 1) as f32, (c[2] - d + 1) as f32) * self.cell_size;
                let hi = self.origin + Vec3::new((c[0] + d) as f32, (c[1] + d) as f32, (c[2] + d) as f32) * self.cell_size;
                let gap = (q - lo).min(hi - q).min_element();
                let gap = (gap * (1.0 - 1e-5) - slack).max(0.0);
                if gap * gap > heap.bound() {
                    return;
                }
            }
            let blo = [(c[0] - d).max(0), (c[1] - d).max(0), (c[2] - d).max(0)];
            let bhi = [(c[0] + d).min(last[0]), (c[1] + d).min(last[1]), (c[2] + d).min(last[2])];
            if (0..3).any(|a| blo[a] > bhi[a]) {
                return; // the query is beyond the grid on some axis and d0 did not reach it
            }
            let block_cells: i64 = (0..3).map(|a| bhi[a] - blo[a] + 1).product();
            if block_cells as f64 > 2.0 * self.cells as f64 + 27.0 {
                // Rings are getting dearer than the table: scan what is left.
                let prev_lo = if d > d0 { [c[0] - d + 1, c[1] - d + 1, c[2] - d + 1] } else { [1, 1, 1] };
                let prev_hi = if d > d0 { [c[0] + d - 1, c[1] + d - 1, c[2] + d - 1] } else { [0, 0, 0] };
                self.knn_scan_rest::<FILTERED>(q, prev_lo, prev_hi, filter, heap, stats);
                return;
            }
            for x in blo[0]..=bhi[0] {
                for y in blo[1]..=bhi[1] {
                    let on_shell_xy = (x - c[0]).abs() == d || (y - c[1]).abs() == d;
                    let visit = |z: i64, heap: &mut KnnHeap, stats: &mut QueryStats| {
                        let cell = [x, y, z];
                        if self.cell_lower_bound2(q, cell, slack) > heap.bound() {
                            return;
                        }
                        let run = self.lookup(cell, stats);
                        self.scan_knn::<FILTERED>(run, &qa, filter, heap, stats);
                    };
                    if on_shell_xy {
                        for z in blo[2]..=bhi[2] {
                            visit(z, heap, stats);
                        }
                    } else {
                        // d > 0 here: only the two z faces of the shell.
                        for z in [c[2] - d, c[2] + d] {
                            if z >= blo[2] && z <= bhi[2] {
                                visit(z, heap, stats);
                            }
                        }
                    }
                }
            }
            if (0..3).all(|a| c[a] - d <= 0 && c[a] + d >= last[a]) {
                return; // the block covers the whole grid
            }
            d += 1;
        }
    }
}

impl PhotonTree for HashGrid {
    fn name(&self) -> &'static str {
        "hash_grid"
    }

    fn photons(&self) -> &PhotonArray {
        &self.photons
    }

    fn memory_bytes(&self) -> usize {
        self.photons.memory_bytes() + self.slots.len() * size_of::<Slot>()
    }

    fn depth(&self) -> usize {
        usize::from(!self.photons.is_empty())
    }

    fn for_each_within(&self, q: Vec3, r2: f32, stats: &mut QueryStats, f: &mut dyn FnMut(u32, f32)) {
        if self.photons.is_empty() || !(r2 >= 0.0) {
            return;
        }
        let qa = q.to_array();
        let r = r2.sqrt();
        let pad = r * (1.0 + 1e-5) + self.slack(q);
        let lo = raw_cell(q - Vec3::splat(pad), self.origin, self.inv);
        let hi = raw_cell(q + Vec3::splat(pad), self.origin, self.inv);
        let lo = [lo[0].max(0), lo[1].max(0), lo[2].max(0)];
        let hi = [hi[0].min(self.dims[0] - 1), hi[1].min(self.dims[1] - 1), hi[2].min(self.dims[2] - 1)];
        if (0..3).any(|a| lo[a] > hi[a]) {
            return;
        }
        let mut scan = |(first, count): (usize, usize), stats: &mut QueryStats| {
            stats.photons_tested += count as u64;
            for (j, p) in self.photons.positions()[first..first + count].iter().enumerate() {
                let d2 = dist2(p, &qa);
                if d2 <= r2 {
                    f((first + j) as u32, d2);
                }
            }
        };
        let block: i64 = (0..3).map(|a| hi[a] - lo[a] + 1).product();
        if block as f64 > self.cells as f64 {
            for s in self.slots.iter().filter(|s| s.key != EMPTY_KEY) {
                let c = unpack(s.key);
                if (0..3).all(|a| c[a] >= lo[a] && c[a] <= hi[a]) {
                    stats.nodes_visited += 1;
                    scan((s.start as usize, s.count as usize), stats);
                }
            }
            return;
        }
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                for z in lo[2]..=hi[2] {
                    let run = self.lookup([x, y, z], stats);
                    scan(run, stats);
                }
            }
        }
    }

    fn knn(&self, q: Vec3, k: usize, max_r2: f32, filter: &PhotonFilter, heap: &mut KnnHeap, stats: &mut QueryStats) {
        heap.reset(k, max_r2);
        if self.photons.is_empty() || k == 0 || !(max_r2 >= 0.0) {
            return;
        }
        if filter.is_all() { self.knn_impl::<false>(q, filter, heap, stats) } else { self.knn_impl::<true>(q, filter, heap, stats) }
    }

    fn leaf_boxes(&self) -> Vec<Bounds> {
        self.slots.iter().filter(|s| s.key != EMPTY_KEY).map(|s| self.cell_box(unpack(s.key))).collect()
    }
}

impl crate::render::photon_maps::TreeVariant for Params {
    fn build_tree(&self, photons: Vec<MapPhoton>) -> Box<dyn crate::photon_map::PhotonTree> {
        Box::new(build(photons, self))
    }
}

#[cfg(test)]
#[path = "hash_grid_tests.rs"]
mod tests;
