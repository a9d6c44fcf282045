//! The 8-wide BVH the ray queries run on when the CPU has AVX2: each node holds the boxes of
//! up to eight children in structure-of-arrays form, tested against one ray with one 256-bit
//! slab test (Wald et al. 2014, "Embree: A Kernel Framework for Efficient CPU Ray Tracing",
//! §4: BVH8 for AVX; Benthin et al. 2012, "Combining Single and Packet-Ray Tracing for
//! Arbitrary Ray Distributions on the Intel MIC Architecture").
//!
//! Why: with the 4-wide tree and interleaved rays (`bvh_stream`), an incoherent ray's time
//! is no longer spent waiting on loads but spread over box tests, the sort of hit
//! children, stack traffic and branches, about 10 node steps per ray (docs/bvh.md). An
//! 8-wide node halves the node steps again with the same instruction count per step: one
//! AVX2 slab test covers eight boxes.
//!
//! - **Children** are 32-bit references `index << 3 | kind` ([`ChildRef`]): kind
//!   [`REF_INTERIOR`] for a node, 1..=[`MAX_LEAF_BLOCKS`] for a leaf of that many [`Tri4`]
//!   blocks (the 4-wide tree's blocks, shared: `bvh8_build`), 0 for an empty slot.
//! - **Order**: hit children are sorted far to near in one register by a sorting network
//!   on integer keys `entry distance bits | lane` (Batcher's odd–even merge sort, 19
//!   comparators in 6 layers: no branches, unlike an insertion sort of incoherent hits),
//!   then stored to the stack eight lanes at a time; the nearest is visited next. The key
//!   drops the distance's 3 low mantissa bits, which only rounds it *down*, so popped
//!   subtrees are culled against the closest hit conservatively.
//! - **Slab test**: the same operations as `Aabb::intersect_range` (subtract, then
//!   multiply by the reciprocal; `max`/`min` keep the old bound when the new one is NaN;
//!   far distance × (1+2γ₃)). No FMA: `b·(1/d) − o·(1/d)` would round `o·(1/d)` and could
//!   reject a box the ray touches by more than the γ₃ bound covers.
//!
//! The traversal functions need AVX2 (and POPCNT, BMI1 for the hit masks) and are only
//! called after `is_x86_feature_detected!` ([`super::bvh::WidePath`]); the 4-wide SSE tree of
//! [`super::bvh4`] stays the portable fallback.
use super::aabb::gamma;
#[cfg(feature = "bvh-experiments")]
use super::bvh8q::QNode8;
use super::huge_pages::PageBuf;
use super::tri4::Tri4;
use glam::Vec3;

/// A child slot: `index << KIND_BITS | kind` (see the module doc).
pub type ChildRef = u32;
pub const KIND_BITS: u32 = 3;
pub const KIND_MASK: u32 = (1 << KIND_BITS) - 1;
/// Kind of a child that is an interior node.
pub const REF_INTERIOR: u32 = KIND_MASK;
/// Most blocks a leaf reference can hold (larger leaves are split by the builder).
pub const MAX_LEAF_BLOCKS: u32 = KIND_MASK - 1;
/// An empty slot (or an empty tree's root).
pub const REF_EMPTY: ChildRef = 0;

/// Reference to interior node `node`.
pub fn interior_ref(node: u32) -> ChildRef {
    debug_assert!(node < 1 << (32 - KIND_BITS));
    node << KIND_BITS | REF_INTERIOR
}

/// Reference to a leaf of `blocks` (1..=[`MAX_LEAF_BLOCKS`]) blocks from `first`.
pub fn leaf_ref(first: u32, blocks: u32) -> ChildRef {
    debug_assert!((1..=MAX_LEAF_BLOCKS).contains(&blocks) && first < 1 << (32 - KIND_BITS));
    first << KIND_BITS | blocks
}

/// `(index, kind)` of a reference.
#[inline(always)]
pub fn decode(r: ChildRef) -> (usize, u32) {
    ((r >> KIND_BITS) as usize, r & KIND_MASK)
}

/// Far-distance enlargement of the slab test, as in `Aabb::intersect_range`.
pub(in crate::geometry) const FAR_SCALE: f32 = 1.0 + 2.0 * gamma(3);

/// Stack entries: a node pushes at most 7, the 8-wide tree is no deeper than the binary one
/// (≤ [`super::bvh::STACK_SIZE`]), plus 8 lanes of slack for the full-width store.
const STACK8: usize = 7 * super::bvh::STACK_SIZE + 8;

/// An 8-wide node: `b[2·axis][i]` is child `i`'s minimum on that axis, `b[2·axis + 1][i]`
/// its maximum; unused slots have an empty box (`+∞ … −∞`) and [`REF_EMPTY`]. 256 bytes,
/// four cache lines (the last 32 bytes are padding).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct Bvh8Node {
    pub b: [[f32; 8]; 6],
    pub refs: [ChildRef; 8],
    _pad: [u32; 8],
}

const _: () = assert!(std::mem::size_of::<Bvh8Node>() == 256);

impl Bvh8Node {
    pub fn empty() -> Bvh8Node {
        let (lo, hi) = ([f32::INFINITY; 8], [f32::NEG_INFINITY; 8]);
        Bvh8Node { b: [lo, hi, lo, hi, lo, hi], refs: [REF_EMPTY; 8], _pad: [0; 8] }
    }

    pub fn set_child(&mut self, i: usize, b: &super::Aabb, r: ChildRef) {
        for a in 0..3 {
            self.b[2 * a][i] = b.min[a];
            self.b[2 * a + 1][i] = b.max[a];
        }
        self.refs[i] = r;
    }

    /// Child `i`'s box (for the tests and `bvh-experiments`).
    #[cfg(any(test, feature = "bvh-experiments"))]
    pub fn bounds(&self, i: usize) -> super::Aabb {
        let v = |k: usize| Vec3::new(self.b[k][i], self.b[k + 2][i], self.b[k + 4][i]);
        super::Aabb { min: v(0), max: v(1) }
    }
}

/// The 8-wide tree: nodes (root first, parents before children); its leaves index the
/// 4-wide tree's [`Tri4`] blocks.
#[derive(Clone, Debug, Default)]
pub struct Bvh8 {
    pub nodes: PageBuf<Bvh8Node>,
    /// `nodes` with quantised child boxes ([`super::bvh8q`]), same indices and references:
    /// what the queries traverse with `tuning::QUANT8`.
    #[cfg(feature = "bvh-experiments")]
    pub qnodes: PageBuf<QNode8>,
    /// A node, a single leaf, or [`REF_EMPTY`].
    pub root: ChildRef,
}

impl Bvh8 {
    /// The tree over `nodes`, root `root`; huge pages as in [`PageBuf::new`]. (With the
    /// `bvh-experiments` feature, also the nodes' quantised copies.)
    pub fn new(nodes: &[Bvh8Node], root: ChildRef, huge: bool) -> Bvh8 {
        Bvh8 {
            nodes: PageBuf::new(nodes, huge),
            #[cfg(feature = "bvh-experiments")]
            qnodes: PageBuf::new(&nodes.iter().map(QNode8::new).collect::<Vec<_>>(), huge),
            root,
        }
    }

    pub fn memory_bytes(&self) -> usize {
        #[cfg(feature = "bvh-experiments")]
        return self.nodes.capacity_bytes() + self.qnodes.capacity_bytes();
        #[cfg(not(feature = "bvh-experiments"))]
        self.nodes.capacity_bytes()
    }
}

#[cfg(all(target_arch = "x86_64", feature = "bvh-experiments"))]
pub(in crate::geometry) use avx2::BoxRay8;
#[cfg(target_arch = "x86_64")]
pub use avx2::Walk8;

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::*;
    use crate::geometry::Ray;
    use crate::geometry::bvh4::prefetch_bytes;
    use std::arch::x86_64::*;
    use std::mem::MaybeUninit;

    /// A ray prepared for 8-wide slab tests: splatted origin and reciprocal direction, and
    /// per axis the row of [`Bvh8Node::b`] holding the near planes (Williams et al. 2005).
    #[derive(Clone, Copy)]
    pub(in crate::geometry) struct BoxRay8 {
        pub(in crate::geometry) o: [__m256; 3],
        pub(in crate::geometry) inv_d: [__m256; 3],
        pub(in crate::geometry) near: [usize; 3],
    }

    #[inline]
    #[target_feature(enable = "avx2,bmi1,popcnt")]
    fn row(node: &Bvh8Node, k: usize) -> __m256 {
        // SAFETY: a row is 8 f32 inside the node; unaligned load, so no alignment needed.
        unsafe { _mm256_loadu_ps(node.b[k].as_ptr()) }
    }

    /// Entry distances and the lanes (all bits set) whose range within `[0, t_max]` is not
    /// empty: `Aabb::intersect_range` on eight boxes. `_mm256_max_ps(a, b)`
    /// returns `b` unless `a > b`, so a NaN bound (a ray in a slab plane) keeps the old one.
    #[inline]
    #[target_feature(enable = "avx2,bmi1,popcnt")]
    fn slab8(node: &Bvh8Node, r: &BoxRay8, t_max: f32) -> (__m256, __m256) {
        let mut t0 = _mm256_setzero_ps();
        let mut t1 = _mm256_set1_ps(t_max);
        let scale = _mm256_set1_ps(FAR_SCALE);
        for a in 0..3 {
            let near = _mm256_mul_ps(_mm256_sub_ps(row(node, r.near[a]), r.o[a]), r.inv_d[a]);
            let far = _mm256_mul_ps(_mm256_mul_ps(_mm256_sub_ps(row(node, r.near[a] ^ 1), r.o[a]), r.inv_d[a]), scale);
            t0 = _mm256_max_ps(near, t0);
            t1 = _mm256_min_ps(far, t1);
        }
        (t0, _mm256_cmp_ps::<_CMP_LE_OQ>(t0, t1))
    }

    /// The slab test of interior node `idx`: entry distances, hit lanes and the children's
    /// references; on the node's quantised copy with `tuning::QUANT8` in `TUNE`.
    #[inline]
    #[target_feature(enable = "avx2,bmi1,popcnt")]
    fn node_test<'a, const TUNE: u32>(tree: &'a Bvh8, idx: usize, r: &BoxRay8, t_max: f32) -> (__m256, __m256, &'a [ChildRef; 8]) {
        #[cfg(feature = "bvh-experiments")]
        if TUNE & crate::geometry::bvh::tuning::QUANT8 != 0 {
            let node = &tree.qnodes[idx];
            let (t0, hit) = crate::geometry::bvh8q::slab8q(node, r, t_max);
            return (t0, hit, &node.refs);
        }
        let node = &tree.nodes[idx];
        let (t0, hit) = slab8(node, r, t_max);
        (t0, hit, &node.refs)
    }

    /// One compare-exchange layer of the sorting network: `p` holds each lane's partner;
    /// lanes in `MAX` keep the larger key (descending order), the others the smaller.
    #[inline]
    #[target_feature(enable = "avx2,bmi1,popcnt")]
    fn layer<const MAX: i32>(v: __m256i, p: __m256i) -> __m256i {
        _mm256_blend_epi32::<MAX>(_mm256_min_epu32(v, p), _mm256_max_epu32(v, p))
    }

    /// Sorts eight unsigned keys in descending order: Batcher's odd–even merge sort for 8
    /// inputs (Knuth, TAOCP vol. 3 §5.3.4), 19 comparators in 6 layers. The in-lane layers
    /// use the 1-cycle `vpshufd`, the others `vpermd`.
    #[inline]
    #[target_feature(enable = "avx2,bmi1,popcnt")]
    pub(in crate::geometry) fn sort8_desc(v: __m256i) -> __m256i {
        let v = layer::<0x55>(v, _mm256_shuffle_epi32::<0xB1>(v)); // (0,1)(2,3)(4,5)(6,7)
        let v = layer::<0x33>(v, _mm256_shuffle_epi32::<0x4E>(v)); // (0,2)(1,3)(4,6)(5,7)
        let v = layer::<0x22>(v, _mm256_shuffle_epi32::<0xD8>(v)); // (1,2)(5,6)
        let v = layer::<0x0F>(v, _mm256_permute4x64_epi64::<0x4E>(v)); // (0,4)(1,5)(2,6)(3,7)
        let v = layer::<0x0C>(v, _mm256_permutevar8x32_epi32(v, _mm256_setr_epi32(0, 1, 4, 5, 2, 3, 6, 7))); // (2,4)(3,5)
        layer::<0x2A>(v, _mm256_permutevar8x32_epi32(v, _mm256_setr_epi32(0, 2, 1, 4, 3, 6, 5, 7))) // (1,2)(3,4)(5,6)
    }

    /// One ray's depth-first traversal of a [`Bvh8`], advanced one node or leaf at a time by
    /// [`Walk8::step`] (the 8-wide [`crate::geometry::bvh4::Walk`]): single-ray queries run
    /// one walk to the end, `Bvh::closest_hits` interleaves several.
    pub struct Walk8 {
        r: BoxRay8,
        /// The stack in SoA form, so eight sorted entries are two vector stores.
        refs: [MaybeUninit<ChildRef>; STACK8],
        ts: [MaybeUninit<f32>; STACK8],
        sp: usize,
        /// The node or leaf the next step visits.
        cur: ChildRef,
        /// The far end of the ray's range still searched.
        pub t_cur: f32,
        /// 8-wide nodes box-tested so far (1 when the whole tree is one leaf).
        pub visited: u64,
    }

    impl Walk8 {
        /// A walk with nothing to do; the stack is left uninitialised (no memset per ray).
        #[inline]
        #[target_feature(enable = "avx2,bmi1,popcnt")]
        pub fn idle() -> Walk8 {
            let z = _mm256_setzero_ps();
            let r = BoxRay8 { o: [z; 3], inv_d: [z; 3], near: [0, 2, 4] };
            Walk8 { r, refs: [MaybeUninit::uninit(); STACK8], ts: [MaybeUninit::uninit(); STACK8], sp: 0, cur: REF_EMPTY, t_cur: 0.0, visited: 0 }
        }

        /// Restarts the walk at the root for `ray` within `[0, t_cur]`; false when there is
        /// nothing to search (empty tree, `t_cur ≤ 0` or NaN).
        #[inline]
        #[target_feature(enable = "avx2,bmi1,popcnt")]
        pub fn start(&mut self, tree: &Bvh8, ray: &Ray, t_cur: f32) -> bool {
            self.visited = 0;
            self.sp = 0;
            if !(t_cur > 0.0) || tree.root == REF_EMPTY {
                return false;
            }
            let inv = Vec3::ONE / ray.d;
            self.r = BoxRay8 {
                o: [0, 1, 2].map(|a| _mm256_set1_ps(ray.o[a])),
                inv_d: [0, 1, 2].map(|a| _mm256_set1_ps(inv[a])),
                near: std::array::from_fn(|a| 2 * a + inv[a].is_sign_negative() as usize),
            };
            self.t_cur = t_cur;
            self.cur = tree.root;
            self.visited = (decode(tree.root).1 != REF_INTERIOR) as u64;
            true
        }

        /// Visits the current node (box test, hit children sorted and stacked) or leaf
        /// (`leaf(blocks, t_cur)` tests it, may shrink `t_cur`, returns true to stop) and
        /// moves to the next one; false when the walk is over. Hit children are visited near
        /// to far; stacked subtrees entered beyond `t_cur` are skipped.
        ///
        /// Prefetching: with `NEXT_ONLY` false, every child the ray enters is prefetched
        /// right after the box test (as `bvh4::Walk`); with `NEXT_ONLY` true, only the node or
        /// leaf this walk visits next, at the end of the step — in a ray stream that is
        /// `W − 1` other rays' steps ahead of its use, and subtrees later culled on pop are
        /// never fetched. Both give the same results; docs/bvh.md measures them.
        ///
        /// With `tuning::QUANT8` in `TUNE` (`bvh-experiments` feature), the node boxes come
        /// from the quantised nodes (2 lines a node) instead of [`Bvh8::nodes`] (4 lines);
        /// same hits.
        #[inline]
        #[target_feature(enable = "avx2,bmi1,popcnt")]
        pub fn step<const NEXT_ONLY: bool, const TUNE: u32>(&mut self, tree: &Bvh8, blocks: &[Tri4], leaf: &mut impl FnMut(&[Tri4], &mut f32) -> bool) -> bool {
            let (idx, kind) = decode(self.cur);
            if kind == REF_INTERIOR {
                self.visited += 1;
                let (t0, hit, node_refs) = node_test::<TUNE>(tree, idx, &self.r, self.t_cur);
                let mask = _mm256_movemask_ps(hit) as u32;
                // Ask for every child the ray enters now, so their (mostly missing) loads
                // overlap (as `bvh4::Walk` with PREFETCH_CHILDREN).
                let mut m = if NEXT_ONLY { 0 } else { mask };
                while m != 0 {
                    let i = m.trailing_zeros() as usize;
                    m &= m - 1;
                    prefetch_ref::<TUNE>(tree, blocks, node_refs[i]);
                }
                match mask.count_ones() {
                    0 => {}
                    1 => {
                        self.cur = node_refs[mask.trailing_zeros() as usize];
                        if NEXT_ONLY {
                            prefetch_ref::<TUNE>(tree, blocks, self.cur);
                        }
                        return true;
                    }
                    n => {
                        let n = n as usize;
                        // Keys: distance bits (t0 ≥ +0, so the sign bit is free) with the
                        // lane in the 3 low bits and the top bit set; misses are 0 and sort
                        // last. Sorted far to near, lanes 0..n are the hits.
                        let lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
                        let top = _mm256_set1_epi32(i32::MIN);
                        let dist = _mm256_and_si256(_mm256_castps_si256(t0), _mm256_set1_epi32(0x7FFF_FFF8));
                        let key = _mm256_and_si256(_mm256_or_si256(_mm256_or_si256(dist, top), lane), _mm256_castps_si256(hit));
                        let s = sort8_desc(key);
                        // SAFETY: `refs` is 8 u32 inside the node.
                        let refs = unsafe { _mm256_loadu_si256(node_refs.as_ptr().cast()) };
                        let sorted = _mm256_permutevar8x32_epi32(refs, _mm256_and_si256(s, _mm256_set1_epi32(7)));
                        let ts = _mm256_and_si256(s, _mm256_set1_epi32(0x7FFF_FFF8));
                        let sp = self.sp;
                        let (dst_r, dst_t) = (&mut self.refs[sp..sp + 8], &mut self.ts[sp..sp + 8]);
                        // SAFETY: both slices hold 8 elements (bounds-checked above); stores
                        // are unaligned. The entries above the n − 1 pushed ones are scratch.
                        unsafe {
                            _mm256_storeu_si256(dst_r.as_mut_ptr().cast(), sorted);
                            _mm256_storeu_si256(dst_t.as_mut_ptr().cast(), ts);
                        }
                        // SAFETY: just written.
                        self.cur = unsafe { self.refs[sp + n - 1].assume_init() };
                        self.sp = sp + n - 1;
                        if NEXT_ONLY {
                            prefetch_ref::<TUNE>(tree, blocks, self.cur);
                        }
                        return true;
                    }
                }
            } else if kind != 0 && leaf(&blocks[idx..idx + kind as usize], &mut self.t_cur) {
                return false;
            }
            // Pop the next subtree the ray can still reach.
            while self.sp > 0 {
                self.sp -= 1;
                // SAFETY: entries below `sp` were written by the pushes above.
                let (r, t) = unsafe { (self.refs[self.sp].assume_init(), self.ts[self.sp].assume_init()) };
                if t <= self.t_cur {
                    self.cur = r;
                    if NEXT_ONLY {
                        prefetch_ref::<TUNE>(tree, blocks, self.cur);
                    }
                    return true;
                }
            }
            false
        }
    }

    /// Prefetch a child's data: the node's four lines (its two quantised lines with
    /// `tuning::QUANT8` in `TUNE`), or the leaf's first two blocks (three lines each).
    #[inline(always)]
    fn prefetch_ref<const TUNE: u32>(tree: &Bvh8, blocks: &[Tri4], r: ChildRef) {
        let (idx, kind) = decode(r);
        if kind == REF_INTERIOR {
            #[cfg(feature = "bvh-experiments")]
            if TUNE & crate::geometry::bvh::tuning::QUANT8 != 0 {
                if let Some(n) = tree.qnodes.get(idx) {
                    prefetch_bytes(n, &[0, 64]);
                }
                return;
            }
            if let Some(n) = tree.nodes.get(idx) {
                prefetch_bytes(n, &[0, 64, 128, 192]);
            }
        } else if let Some(b) = blocks.get(idx) {
            prefetch_bytes(b, &[0, 64, size_of::<Tri4>() - 1]);
            if kind > 1
                && let Some(b) = blocks.get(idx + 1)
            {
                prefetch_bytes(b, &[0, 64, size_of::<Tri4>() - 1]);
            }
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::avx2::sort8_desc;
    use std::arch::x86_64::*;

    /// The sorting network sorts every 0/1 input (which by the 0–1 principle proves it
    /// sorts everything, Knuth §5.3.4) and random keys with duplicates.
    #[test]
    fn network_sorts_descending() {
        if !crate::geometry::WidePath::Avx2x8.supported() {
            eprintln!("network_sorts_descending: not run, this CPU lacks AVX2, BMI1 or POPCNT");
            return;
        }
        let sort = |k: [u32; 8]| -> [u32; 8] {
            // SAFETY: AVX2, BMI1 and POPCNT were detected above; [u32; 8] and __m256i have the same size.
            unsafe { std::mem::transmute(sort8_desc(std::mem::transmute::<[u32; 8], __m256i>(k))) }
        };
        let mut cases: Vec<[u32; 8]> = (0..256u32).map(|m| std::array::from_fn(|i| m >> i & 1)).collect();
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..2000 {
            cases.push(std::array::from_fn(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                [0, 1, u32::MAX, 0x8000_0000, (s >> 32) as u32, (s >> 61) as u32][(s % 6) as usize]
            }));
        }
        for k in cases {
            let mut want = k;
            want.sort_unstable_by(|a, b| b.cmp(a));
            assert_eq!(sort(k), want, "{k:?}");
        }
    }
}
