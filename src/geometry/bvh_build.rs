//! Construction of the BVH: binned SAH splits (Wald 2007, "On fast Construction of
//! SAH-based Bounding Volume Hierarchies"), built top-down in parallel with `rayon::join`
//! and written straight into a depth-first node array (pbrt-v4 `LinearBVHNode` layout).
//!
//! Each subtree is emitted as a contiguous run of nodes whose interior nodes store the
//! offset of their second child *relative to themselves*, so that independently built
//! subtrees can be concatenated without fix-ups; one final pass turns the offsets absolute.
use super::Aabb;
use super::bvh::LinearBvhNode;
use glam::Vec3;

/// Most bins per axis [`BuildOptions::bins`] may ask for.
pub const MAX_BINS: usize = 64;
/// Leaves hold at most this many primitives (the SAH decides below it;
/// [`BuildOptions::max_leaf`], 4 by default, lowers it).
pub const MAX_LEAF: usize = 8;

/// Choices of the build, for the benchmark and tests to compare trees (docs/bvh.md);
/// [`BuildOptions::default`] is what `Bvh::build` uses: leaves of at most 4 primitives
/// (one block: 1.05x on the incoherent torus bench against 8, with 28% fewer lanes tested
/// per ray) and the SAH-optimal 8-wide collapse. Every choice gives the same query
/// results, bit for bit (ties go by scene index, not leaf order).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BuildOptions {
    /// Bins per axis of the binned SAH, 2..=64 (`MAX_BINS`). 16 is where Wald 2007 found
    /// binned SAH as good as the full sweep.
    pub bins: usize,
    /// Cost of a binary traversal step relative to one leaf-block test (SAH `C_trav`).
    pub traversal_cost: f64,
    /// Most primitives in a binary leaf, 1..=8 (`MAX_LEAF`).
    pub max_leaf: usize,
    /// How the 8-wide tree is collapsed from the binary one.
    pub collapse8: Collapse8,
}

/// How [`BuildOptions`] collapses the binary tree into the 8-wide one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Collapse8 {
    /// SAH-optimal, with these costs (`bvh8_collapse_sah.rs`).
    Sah(super::bvh::CollapseCosts),
    /// Greedy: open the largest interior child until eight children
    /// (`bvh8_collapse_greedy.rs`).
    #[cfg(feature = "bvh-experiments")]
    Greedy,
}

impl Default for BuildOptions {
    fn default() -> BuildOptions {
        BuildOptions { bins: 16, traversal_cost: 1.0, max_leaf: 4, collapse8: Collapse8::Sah(super::bvh::CollapseCosts::default()) }
    }
}

/// [`BuildOptions`] clamped to what the builder supports.
#[derive(Clone, Copy)]
struct Opts {
    bins: usize,
    traversal_cost: f64,
    max_leaf: usize,
}
/// Leaves are tested four primitives at a time ([`super::tri4::Tri4`]): the SAH counts a
/// leaf's cost in blocks, `⌈n/4⌉` (Embree's block-size SAH), so leaves fill their blocks
/// instead of splitting down to one or two primitives.
const BLOCK: usize = 4;

#[inline]
fn blocks(n: usize) -> f64 {
    n.div_ceil(BLOCK) as f64
}
/// Subtrees larger than this are built on two rayon tasks.
const PARALLEL_MIN: usize = 4096;
/// Past this depth, splits are object medians, which halve the count: with the SAH above,
/// depth stays below `FORCE_MEDIAN_DEPTH + log2(n)` < [`super::bvh::STACK_SIZE`].
const FORCE_MEDIAN_DEPTH: usize = 30;

/// A primitive reference during the build.
#[derive(Clone, Copy, Debug)]
pub struct BuildPrim {
    pub bounds: Aabb,
    pub centroid: Vec3,
    /// Index into the caller's primitive list.
    pub index: u32,
}

/// Builds the node array over `items`, reordering them into leaf order; leaves index into
/// the reordered `items`. Returns the nodes (absolute second-child offsets) and the depth.
pub fn build_nodes(items: &mut [BuildPrim], options: &BuildOptions) -> (Vec<LinearBvhNode>, usize) {
    let mut nodes = Vec::with_capacity(2 * items.len());
    if items.is_empty() {
        return (nodes, 0);
    }
    let tc = options.traversal_cost;
    let o = Opts {
        bins: options.bins.clamp(2, MAX_BINS),
        traversal_cost: if tc.is_finite() && tc >= 0.0 { tc } else { 1.0 },
        max_leaf: options.max_leaf.clamp(1, MAX_LEAF),
    };
    let depth = build_rec(items, 0, 0, &mut nodes, o);
    for (i, n) in nodes.iter_mut().enumerate() {
        if n.n_prims == 0 {
            n.offset += i as u32;
        }
    }
    (nodes, depth)
}

fn leaf(bounds: &Aabb, first: u32, n: usize) -> LinearBvhNode {
    LinearBvhNode::new(bounds, first, n as u16, 0)
}

/// Builds the subtree of `items` (whose first element has global index `first`) onto
/// `out`; returns its depth.
fn build_rec(items: &mut [BuildPrim], first: u32, depth: usize, out: &mut Vec<LinearBvhNode>, o: Opts) -> usize {
    let bounds = items.iter().fold(Aabb::empty(), |b, p| b.union(&p.bounds));
    let n = items.len();
    if n == 1 {
        out.push(leaf(&bounds, first, 1));
        return 1;
    }
    let cbounds = items.iter().fold(Aabb::empty(), |b, p| b.grow(p.centroid));
    let split = if depth >= FORCE_MEDIAN_DEPTH { None } else { sah_split(items, &bounds, &cbounds, o) };
    let (mid, axis) = match split {
        Some(SahChoice::Leaf) if n <= o.max_leaf => {
            out.push(leaf(&bounds, first, n));
            return 1;
        }
        Some(SahChoice::Split { axis, bin, scale, lo }) => {
            let mid = partition(items, |p| bin_of(p.centroid[axis], lo, scale, o.bins) < bin);
            (mid, axis)
        }
        // No useful SAH split (all centroids coincide, or too deep) or a forced split of a
        // big leaf: object median on the widest centroid axis. Always makes progress.
        _ => {
            if n <= o.max_leaf && cbounds.diagonal().max_element() == 0.0 {
                out.push(leaf(&bounds, first, n));
                return 1;
            }
            let axis = cbounds.largest_axis();
            let mid = n / 2;
            items.select_nth_unstable_by(mid, |a, b| a.centroid[axis].total_cmp(&b.centroid[axis]));
            (mid, axis)
        }
    };
    let (left, right) = items.split_at_mut(mid);
    let me = out.len();
    out.push(LinearBvhNode::new(&bounds, 0, 0, axis as u8));
    let first_right = first + mid as u32;
    let (dl, dr) = if n >= PARALLEL_MIN {
        let (l, r) = rayon::join(
            || {
                let mut v = Vec::with_capacity(left.len());
                let d = build_rec(left, first, depth + 1, &mut v, o);
                (v, d)
            },
            || {
                let mut v = Vec::with_capacity(right.len());
                let d = build_rec(right, first_right, depth + 1, &mut v, o);
                (v, d)
            },
        );
        out.extend_from_slice(&l.0);
        out[me].offset = (out.len() - me) as u32;
        out.extend_from_slice(&r.0);
        (l.1, r.1)
    } else {
        let dl = build_rec(left, first, depth + 1, out, o);
        out[me].offset = (out.len() - me) as u32;
        let dr = build_rec(right, first_right, depth + 1, out, o);
        (dl, dr)
    };
    1 + dl.max(dr)
}

enum SahChoice {
    Leaf,
    Split { axis: usize, bin: usize, scale: f32, lo: f32 },
}

#[inline]
fn bin_of(c: f32, lo: f32, scale: f32, bins: usize) -> usize {
    (((c - lo) * scale) as usize).min(bins - 1)
}

/// The cheapest binned SAH split over the three axes, compared with making a leaf, or
/// `None` when no axis has a usable centroid extent. Costs are in f64 so that boxes with
/// coordinates near `f32::MAX` (whose areas overflow f32) still compare correctly.
fn sah_split(items: &[BuildPrim], bounds: &Aabb, cbounds: &Aabb, o: Opts) -> Option<SahChoice> {
    let n = items.len();
    let n_bins = o.bins;
    let mut best: Option<(f64, usize, usize, f32, f32)> = None;
    for axis in 0..3 {
        let lo = cbounds.min[axis];
        let extent = cbounds.max[axis] - lo;
        if !(extent > 0.0 && extent.is_finite()) {
            continue;
        }
        // Slightly under n_bins / extent so the maximum centroid lands in the last bin.
        let scale = n_bins as f32 * (1.0 - 1e-6) / extent;
        let mut counts = [0usize; MAX_BINS];
        let mut boxes = [Aabb::empty(); MAX_BINS];
        for p in items {
            let b = bin_of(p.centroid[axis], lo, scale, n_bins);
            counts[b] += 1;
            boxes[b] = boxes[b].union(&p.bounds);
        }
        // Sweep from the right to get the area·count of every right part, then from the
        // left, evaluating the n_bins − 1 split planes (Wald 2007 §3).
        let mut right_cost = [0f64; MAX_BINS];
        let (mut rb, mut rc) = (Aabb::empty(), 0usize);
        for b in (1..n_bins).rev() {
            rb = rb.union(&boxes[b]);
            rc += counts[b];
            right_cost[b] = rb.surface_area_f64() * blocks(rc);
        }
        let (mut lb, mut lc) = (Aabb::empty(), 0usize);
        for b in 1..n_bins {
            lb = lb.union(&boxes[b - 1]);
            lc += counts[b - 1];
            if lc == 0 || lc == n {
                continue;
            }
            let cost = lb.surface_area_f64() * blocks(lc) + right_cost[b];
            if best.is_none_or(|(c, ..)| cost < c) {
                best = Some((cost, axis, b, scale, lo));
            }
        }
    }
    let (cost, axis, bin, scale, lo) = best?;
    let area = bounds.surface_area_f64();
    let split_cost = if area > 0.0 { o.traversal_cost + cost / area } else { f64::INFINITY };
    if n <= o.max_leaf && !(split_cost < blocks(n)) { Some(SahChoice::Leaf) } else { Some(SahChoice::Split { axis, bin, scale, lo }) }
}

/// In-place partition: elements satisfying `pred` first; returns their count.
fn partition(items: &mut [BuildPrim], pred: impl Fn(&BuildPrim) -> bool) -> usize {
    let mut i = 0;
    for j in 0..items.len() {
        if pred(&items[j]) {
            items.swap(i, j);
            i += 1;
        }
    }
    i
}
