//! The refinements of the closest-hit traversal, as bits of a const generic parameter, so
//! that each can be switched off and measured against the default in the same run
//! (`cargo bench --features bvh-experiments --bench bvh_layouts`, docs/bvh.md). The
//! queries use [`BEST`]; every combination returns the same hits, bit for bit.

/// Prefetch every child a node's box test accepts (nodes and leaf blocks), so the mostly
/// missing loads of siblings overlap.
pub const PREFETCH_CHILDREN: u32 = 1;
/// Prefetch the `Primitive` of each new closest hit, read once after the traversal.
pub const PREFETCH_PRIM: u32 = 2;
/// Build the winner's [`crate::geometry::Hit`] from the distance, barycentrics and side
/// its leaf test already found, instead of re-running the scalar triangle test.
pub const LANE_HIT: u32 = 4;
/// On the 8-wide path, traverse the quantised nodes (`bvh8q`, 2 cache lines a node
/// instead of 4); the 4-wide path ignores it. No faster on the torus bench (docs/bvh.md),
/// so not in [`BEST`].
#[cfg(feature = "bvh-experiments")]
pub const QUANT8: u32 = 8;
/// In the 8-wide ray stream, build a triangle winner's [`crate::geometry::Hit`] later, in
/// a batch of [`super::DEFER_BATCH`] finished rays, so the winner's `Primitive` (prefetched
/// when the hit was found) has arrived by then. Single-ray queries and the 4-wide path
/// ignore it.
pub const DEFER_HIT: u32 = 16;
/// On the 8-wide path, test a leaf's blocks two at a time with one 8-lane AVX2 test
/// reduced to its closest lane (`tri8`), instead of block by block and lane by lane.
/// Within noise of the block-by-block test (docs/bvh.md), so not in [`BEST`].
#[cfg(feature = "bvh-experiments")]
pub const PAIR8: u32 = 32;
/// In the 8-wide ray stream, prefetch the input ray and output slot a few rays ahead
/// (a profile showed both missing).
pub const PREFETCH_IO: u32 = 64;
/// The refinements a single-ray query uses ([`DEFER_HIT`] and [`PREFETCH_IO`] concern the
/// 8-wide ray stream only).
pub const SINGLE_RAY: u32 = PREFETCH_CHILDREN | PREFETCH_PRIM | LANE_HIT;
/// What [`super::Bvh::closest_hit`] and [`super::Bvh::closest_hits`] use.
pub const BEST: u32 = SINGLE_RAY | DEFER_HIT | PREFETCH_IO;
/// Every bit this build knows.
#[cfg(not(feature = "bvh-experiments"))]
pub const ALL: u32 = BEST;
/// Every bit this build knows.
#[cfg(feature = "bvh-experiments")]
pub const ALL: u32 = BEST | QUANT8 | PAIR8;
