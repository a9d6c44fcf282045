//! The query interface every photon-map build variant implements.
//!
//! Object safe, so a stage can hold `Box<dyn PhotonTree>` chosen by the experiment
//! file; no query allocates (the caller owns the [`KnnHeap`] and the callback's
//! storage, and traversal stacks are fixed arrays on the call stack).
use glam::Vec3;

use super::{Bounds, KnnHeap, PhotonArray, PhotonFilter};

/// Work done by queries, summed over as many queries as the caller likes.
#[derive(Default, Clone, Copy, Debug, PartialEq, Eq)]
pub struct QueryStats {
    /// Tree nodes entered.
    pub nodes_visited: u64,
    /// Photons whose distance to the query was computed.
    pub photons_tested: u64,
}

impl std::ops::AddAssign for QueryStats {
    fn add_assign(&mut self, o: QueryStats) {
        self.nodes_visited += o.nodes_visited;
        self.photons_tested += o.photons_tested;
    }
}

/// Deepest tree any variant may build; traversal stacks have this many slots.
pub const MAX_DEPTH: usize = 96;

pub trait PhotonTree: Send + Sync {
    fn name(&self) -> &'static str;

    /// The photons, in tree order: the indices queries report point into this array
    /// (positions and payloads apart, see [`PhotonArray`]).
    fn photons(&self) -> &PhotonArray;

    /// Bytes held by photons and nodes (the shading-time footprint).
    fn memory_bytes(&self) -> usize;

    /// Nodes on the longest root-to-leaf path (a single leaf has depth 1).
    fn depth(&self) -> usize;

    /// Calls `f(index, dist2)` for every photon with `|p - q|² <= r2`, in no particular
    /// order.
    fn for_each_within(&self, q: Vec3, r2: f32, stats: &mut QueryStats, f: &mut dyn FnMut(u32, f32));

    /// Leaves in `heap` (reset first) the `k` nearest photons accepted by `filter`
    /// with `dist2 <= max_r2`. Fewer than `k` if fewer qualify; among photons tied with
    /// the k-th distance, which are kept is unspecified.
    fn knn(&self, q: Vec3, k: usize, max_r2: f32, filter: &PhotonFilter, heap: &mut KnnHeap, stats: &mut QueryStats);

    /// The leaf cells as boxes (for the seed's Figure 1 debug picture).
    fn leaf_boxes(&self) -> Vec<Bounds>;

    /// Shading-time bytes per photon, nodes included.
    fn bytes_per_photon(&self) -> f64 {
        self.memory_bytes() as f64 / self.photons().len().max(1) as f64
    }
}

/// Squared distance between a photon and a query point, evaluated in one fixed order so
/// that cell lower bounds computed by [`box_dist2`] never exceed it (IEEE subtraction
/// and multiplication are monotonic; see `BucketKdTree`).
#[inline(always)]
pub(crate) fn dist2(p: &[f32; 3], q: &[f32; 3]) -> f32 {
    let dx = p[0] - q[0];
    let dy = p[1] - q[1];
    let dz = p[2] - q[2];
    dx * dx + dy * dy + dz * dz
}

/// Squared lower bound of the distance from `q` to a cell given the per-axis offsets
/// `q - plane` of the nearest bounding planes crossed so far (Arya & Mount 1993,
/// "Algorithms for fast vector quantization": incremental distance computation).
#[inline(always)]
pub(crate) fn box_dist2(off: &[f32; 3]) -> f32 {
    off[0] * off[0] + off[1] * off[1] + off[2] * off[2]
}

/// Photons whose distances a leaf scan computes in one batch before offering any to the
/// heap. The distance loop has no data-dependent branch, so the out-of-order core issues
/// the loads of all the batch's photons at once instead of stalling on one cache miss
/// after each mispredicted heap branch: `perf record -e cpu-clock` on benches/kdtree.rs
/// put ~50 % of the kNN time on the first use of a photon's position in the old
/// one-photon-at-a-time loop (docs/kdtree.md).
pub(crate) const SCAN_BATCH: usize = 32;

/// Squared distances from `q` to each of `pos` (at most [`SCAN_BATCH`]) into `out`.
#[inline(always)]
pub(crate) fn batch_dist2(pos: &[[f32; 3]], q: &[f32; 3], out: &mut [f32; SCAN_BATCH]) {
    for (d, p) in out.iter_mut().zip(pos) {
        *d = dist2(p, q);
    }
}

/// Asks the memory system for the cache lines of `pos` (a leaf's first
/// [`SCAN_BATCH`] positions at most) without waiting for them. A traversal calls it for the far
/// leaf of a node whose near child it is about to scan, so that leaf's lines are in
/// flight during the near scan instead of missing one after the other when the far
/// leaf is popped (the profile's dominant stall; docs/kdtree.md).
#[inline(always)]
pub(crate) fn prefetch(pos: &[[f32; 3]]) {
    #[cfg(target_arch = "x86_64")]
    {
        let pos = &pos[..pos.len().min(SCAN_BATCH)];
        let Some(last) = pos.last() else { return };
        let end = (last as *const [f32; 3] as usize) + size_of::<[f32; 3]>();
        let mut line = pos.as_ptr() as usize & !63;
        while line < end {
            // SAFETY: a prefetch is only a hint: it never faults, reads nothing into the
            // program and writes nothing, whatever the address (Intel SDM, PREFETCHh).
            #[allow(unused_unsafe)]
            unsafe {
                core::arch::x86_64::_mm_prefetch::<{ core::arch::x86_64::_MM_HINT_T0 }>(line as *const i8)
            };
            line += 64;
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = pos;
}

/// A pending subtree of an iterative traversal.
#[derive(Clone, Copy)]
pub(crate) struct StackEntry {
    pub node: u32,
    pub rd: f32,
    pub off: [f32; 3],
}

impl StackEntry {
    pub const ROOT: StackEntry = StackEntry { node: 0, rd: 0.0, off: [0.0; 3] };
}

/// The pending subtrees of one query: a fixed array of [`MAX_DEPTH`] + 1 slots that is
/// *not* initialised up front. Why: an initialised `[StackEntry; 97]` is a 1.9 KB
/// `memset` per query, 3 % of the Cornell box's shading time, where every lookup is a
/// k = 1 query on a small radiance-photon tree that touches ~10 nodes.
pub(crate) struct TraversalStack {
    items: [std::mem::MaybeUninit<StackEntry>; MAX_DEPTH + 1],
    len: usize,
}

impl TraversalStack {
    /// A stack holding the root.
    #[inline(always)]
    pub fn with_root() -> Self {
        let mut s = TraversalStack { items: [const { std::mem::MaybeUninit::uninit() }; MAX_DEPTH + 1], len: 0 };
        s.push(StackEntry::ROOT);
        s
    }

    /// Pushes `e`; a tree deeper than [`MAX_DEPTH`] (which the trees' constructors
    /// refuse) panics on the bounds check rather than writing past the array.
    #[inline(always)]
    pub fn push(&mut self, e: StackEntry) {
        self.items[self.len] = std::mem::MaybeUninit::new(e);
        self.len += 1;
    }

    #[inline(always)]
    pub fn pop(&mut self) -> Option<StackEntry> {
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        // SAFETY: every slot below `len` was written by `push` (slots are only ever
        // written at `len` before it grows), and `StackEntry` is `Copy`.
        Some(unsafe { self.items[self.len].assume_init_read() })
    }
}
