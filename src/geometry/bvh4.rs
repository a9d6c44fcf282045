//! The 4-wide BVH the ray queries run on: each node holds the boxes of up to four children
//! in structure-of-arrays form and tests the ray against all four at once (Wald, Benthin &
//! Boulos 2008, "Getting Rid of Packets"; Dammertz et al. 2008, "Shallow Bounding Volume
//! Hierarchies for Fast SIMD Ray Tracing of Incoherent Rays"; the layout of Embree's BVH4).
//!
//! Why: incoherent rays on a 100k-triangle mesh spent most of their time waiting for node
//! and triangle loads of the binary tree (one 32-byte node per box test, a dependent load
//! per level). A 4-wide node is 128 bytes — two cache lines — read with one dependent load
//! and tested with one SIMD slab test; the tree has half the levels and a quarter of the
//! nodes, and leaves hold their triangles in [`Tri4`] blocks, vertices side by side.
//!
//! The tree is the binary SAH tree collapsed (see `bvh4_build`), so it partitions the
//! primitives exactly like the binary one. Traversal visits hit children near to far (by
//! entry distance) and skips stacked subtrees whose entry lies beyond the closest hit.
use super::Ray;
use super::aabb::gamma;
use super::huge_pages::PageBuf;
use super::tri4::Tri4;
use glam::{Vec3, Vec4};
use std::mem::MaybeUninit;

/// Child kind of an interior node in [`Bvh4Node::count`]; any other value is a leaf of that
/// many [`Tri4`] blocks (0: an empty slot, whose box is empty).
pub const INTERIOR: u32 = u32::MAX;

/// Far-distance enlargement of the slab test, as in `Aabb::intersect_range`
/// (pbrt-v4 `IntersectP`): rounding never rejects a box the exact ray touches.
const FAR_SCALE: f32 = 1.0 + 2.0 * gamma(3);

/// Traversal stack entries: at most 3 per level (a node pushes all hit children but one),
/// and the wide tree is no deeper than the binary one (< [`super::bvh::STACK_SIZE`]).
const STACK4: usize = 3 * super::bvh::STACK_SIZE + 1;

/// A 4-wide node: `b[2·axis]` are the children's minima on that axis, `b[2·axis + 1]` the
/// maxima, lane `i` for child `i`. Unused slots have an empty box (`+∞ … −∞`), which no ray
/// hits. 128 bytes, aligned to a cache-line pair.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct Bvh4Node {
    pub b: [Vec4; 6],
    /// Interior child: its node index. Leaf: its first [`Tri4`] block.
    pub child: [u32; 4],
    /// [`INTERIOR`], or the leaf's number of blocks.
    pub count: [u32; 4],
}

const _: () = assert!(std::mem::size_of::<Bvh4Node>() == 128);

impl Bvh4Node {
    pub fn empty() -> Bvh4Node {
        let (lo, hi) = (Vec4::splat(f32::INFINITY), Vec4::splat(f32::NEG_INFINITY));
        Bvh4Node { b: [lo, hi, lo, hi, lo, hi], child: [0; 4], count: [0; 4] }
    }

    pub fn set_bounds(&mut self, i: usize, min: Vec3, max: Vec3) {
        for a in 0..3 {
            self.b[2 * a][i] = min[a];
            self.b[2 * a + 1][i] = max[a];
        }
    }

    /// Child `i`'s box (for the tests).
    #[cfg(test)]
    pub fn bounds(&self, i: usize) -> super::Aabb {
        let v = |k: usize| Vec3::new(self.b[k][i], self.b[k + 2][i], self.b[k + 4][i]);
        super::Aabb { min: v(0), max: v(1) }
    }

    /// The slab test of `Aabb::intersect_range` on all four children at once:
    /// entry distances and the mask of children whose range within `[0, t_max]` is not empty.
    /// `max`/`min` keep the old bound when the new one is NaN (a ray lying in a slab plane),
    /// as the scalar test does: `_mm_max_ps(a, b)` returns `b` unless `a > b`.
    #[inline(always)]
    fn intersect(&self, r: &BoxRay, t_max: f32) -> (Vec4, u32) {
        let mut t0 = Vec4::ZERO;
        let mut t1 = Vec4::splat(t_max);
        for a in 0..3 {
            let near = (self.b[r.near[a]] - r.o[a]) * r.inv_d[a];
            let far = (self.b[r.near[a] ^ 1] - r.o[a]) * r.inv_d[a] * FAR_SCALE;
            t0 = near.max(t0);
            t1 = far.min(t1);
        }
        (t0, t0.cmple(t1).bitmask())
    }
}

/// A ray prepared for 4-wide slab tests (Williams et al. 2005): splatted origin and
/// reciprocal direction, and per axis the index of the near plane's row in [`Bvh4Node::b`].
struct BoxRay {
    o: [Vec4; 3],
    inv_d: [Vec4; 3],
    near: [usize; 3],
}

impl BoxRay {
    #[inline(always)]
    fn new(ray: &Ray) -> BoxRay {
        let inv = Vec3::ONE / ray.d;
        let near = std::array::from_fn(|a| 2 * a + inv[a].is_sign_negative() as usize);
        BoxRay { o: [0, 1, 2].map(|a| Vec4::splat(ray.o[a])), inv_d: [0, 1, 2].map(|a| Vec4::splat(inv[a])), near }
    }
}

/// A subtree to visit: a child slot's `(child, count)` and the ray's entry distance into it.
#[derive(Clone, Copy)]
struct Entry {
    child: u32,
    count: u32,
    t: f32,
}

/// The wide tree: nodes (root first, parents before children) and leaf blocks.
#[derive(Clone, Debug, Default)]
pub struct Bvh4 {
    pub nodes: PageBuf<Bvh4Node>,
    pub blocks: PageBuf<Tri4>,
    /// `(child, count)` of the root: a node, a single leaf, or `(0, 0)` for an empty tree.
    pub root: (u32, u32),
}

impl Bvh4 {
    pub fn memory_bytes(&self) -> usize {
        self.nodes.capacity_bytes() + self.blocks.capacity_bytes()
    }

    /// Depth-first traversal of the nodes the ray enters within `[0, t_cur]`.
    /// `leaf(blocks, t_cur)` tests a leaf, may shrink `t_cur` (closest hit), and returns true
    /// to stop (any hit). With `ORDERED`, hit children are visited near to far and stacked
    /// subtrees entered beyond `t_cur` are skipped. Returns the number of nodes visited:
    /// wide nodes box-tested, or 1 when the whole tree is one leaf (as the binary tree
    /// counts its single leaf node). `TUNE` holds bits of [`super::bvh::tuning`].
    #[inline(always)]
    pub fn traverse<const ORDERED: bool, const TUNE: u32>(&self, ray: &Ray, t_cur: f32, mut leaf: impl FnMut(&[Tri4], &mut f32) -> bool) -> u64 {
        let mut w = Walk::idle();
        if w.start(self, ray, t_cur) {
            while w.step::<ORDERED, TUNE>(self, &mut leaf) {}
        }
        w.visited
    }
}

/// One ray's depth-first traversal of a [`Bvh4`], advanced one node or leaf at a time by
/// [`Walk::step`]: [`Bvh4::traverse`] runs one walk to the end, the ray streams of
/// `bvh_stream` interleave several so that one ray's cache misses overlap the others' work.
pub struct Walk {
    r: BoxRay,
    stack: [MaybeUninit<Entry>; STACK4],
    sp: usize,
    /// The node or leaf the next step visits.
    child: u32,
    count: u32,
    /// The far end of the ray's range still searched.
    pub t_cur: f32,
    /// Nodes visited so far (as [`Bvh4::traverse`] counts them).
    pub visited: u64,
}

impl Walk {
    /// A walk with nothing to do; [`Walk::start`] gives it a ray. The stack is left
    /// uninitialised (no 2 KB memset per ray).
    pub fn idle() -> Walk {
        let r = BoxRay { o: [Vec4::ZERO; 3], inv_d: [Vec4::ZERO; 3], near: [0, 2, 4] };
        Walk { r, stack: [const { MaybeUninit::uninit() }; STACK4], sp: 0, child: 0, count: 0, t_cur: 0.0, visited: 0 }
    }

    /// Restarts the walk at the root for `ray` within `[0, t_cur]`; false when there is
    /// nothing to search (`t_cur ≤ 0` or NaN).
    #[inline(always)]
    pub fn start(&mut self, tree: &Bvh4, ray: &Ray, t_cur: f32) -> bool {
        self.visited = 0;
        self.sp = 0;
        if !(t_cur > 0.0) {
            return false;
        }
        self.r = BoxRay::new(ray);
        self.t_cur = t_cur;
        (self.child, self.count) = tree.root;
        self.visited = (self.count != INTERIOR && self.count > 0) as u64;
        true
    }

    /// Visits the current node (box test, children stacked) or leaf (`leaf` as in
    /// [`Bvh4::traverse`]) and moves to the next one; false when the walk is over.
    #[inline(always)]
    pub fn step<const ORDERED: bool, const TUNE: u32>(&mut self, tree: &Bvh4, leaf: &mut impl FnMut(&[Tri4], &mut f32) -> bool) -> bool {
        // With PREFETCH_CHILDREN, every child the ray enters is prefetched as soon as the
        // node's box test is done — leaf blocks as well as nodes, the child visited next as
        // well as the stacked ones — so the (mostly cache-missing) loads of siblings overlap
        // (memory-level parallelism). Without it only stacked interior children are
        // prefetched (the layout measured first in docs/bvh.md).
        let prefetch_all = TUNE & super::bvh::tuning::PREFETCH_CHILDREN != 0;
        if self.count == INTERIOR {
            let node = &tree.nodes[self.child as usize];
            self.visited += 1;
            let (t0, mut mask) = node.intersect(&self.r, self.t_cur);
            if prefetch_all {
                let mut m = mask;
                while m != 0 {
                    let i = m.trailing_zeros() as usize;
                    m &= m - 1;
                    tree.prefetch_child(node.child[i], node.count[i]);
                }
            }
            if mask != 0 {
                let i = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                if mask == 0 {
                    (self.child, self.count) = (node.child[i], node.count[i]);
                    return true;
                }
                // Two to four children hit: visit the nearest next, stack the others far
                // to near (insertion sort of at most four entries).
                let mut hits = [Entry { child: node.child[i], count: node.count[i], t: t0[i] }; 4];
                let mut n = 1;
                while mask != 0 {
                    let i = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    let e = Entry { child: node.child[i], count: node.count[i], t: t0[i] };
                    let mut k = n;
                    if ORDERED {
                        while k > 0 && hits[k - 1].t < e.t {
                            hits[k] = hits[k - 1];
                            k -= 1;
                        }
                    }
                    hits[k] = e;
                    n += 1;
                }
                // `hits` is sorted far to near: stack all but the last, visit the last.
                for e in &hits[..n - 1] {
                    if !prefetch_all && e.count == INTERIOR {
                        prefetch(&tree.nodes[e.child as usize]);
                    }
                    self.stack[self.sp].write(*e);
                    self.sp += 1;
                }
                (self.child, self.count) = (hits[n - 1].child, hits[n - 1].count);
                return true;
            }
        } else {
            let first = self.child as usize;
            if leaf(&tree.blocks[first..first + self.count as usize], &mut self.t_cur) {
                return false;
            }
        }
        // Pop the next subtree the ray can still reach.
        while self.sp > 0 {
            self.sp -= 1;
            // SAFETY: entries below `sp` were all written by the pushes above.
            let e = unsafe { self.stack[self.sp].assume_init() };
            if !ORDERED || e.t <= self.t_cur {
                (self.child, self.count) = (e.child, e.count);
                return true;
            }
        }
        false
    }
}

impl Bvh4 {
    /// Prefetch a child slot's data: both lines of a node, or the first leaf block (its
    /// three lines) and the start of the second.
    #[inline(always)]
    fn prefetch_child(&self, child: u32, count: u32) {
        if count == INTERIOR {
            if let Some(n) = self.nodes.get(child as usize) {
                prefetch(n);
            }
        } else if let Some(b) = self.blocks.get(child as usize) {
            prefetch_bytes(b, &[0, 64, size_of::<Tri4>() - 1]);
            if count > 1
                && let Some(b) = self.blocks.get(child as usize + 1)
            {
                prefetch_bytes(b, &[0, 64, size_of::<Tri4>() - 1]);
            }
        }
    }
}

/// Prefetch the cache lines holding the given byte offsets of `*x` into all cache levels.
#[inline(always)]
pub fn prefetch_bytes<T>(x: &T, offsets: &[usize]) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let p = (x as *const T).cast::<i8>();
        for &o in offsets {
            debug_assert!(o < size_of::<T>());
            // SAFETY: SSE is part of the x86_64 baseline; a prefetch never faults and
            // reads no memory architecturally; `o` lies inside `*x`.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(o)) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (x, offsets);
}

/// Ask for both cache lines of a stacked node while the nearer subtree is traversed.
#[inline(always)]
fn prefetch(n: &Bvh4Node) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let p = (n as *const Bvh4Node).cast::<i8>();
        // SAFETY: SSE is part of the x86_64 baseline; a prefetch never faults and reads no
        // memory architecturally, and both addresses lie inside the 128-byte node.
        unsafe {
            _mm_prefetch::<_MM_HINT_T0>(p);
            _mm_prefetch::<_MM_HINT_T0>(p.add(64));
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = n;
}
