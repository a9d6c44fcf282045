//! What a gather returns and the reusable storage it works in.
//!
//! A gather selects the photons that enter one density estimate
//! L ≈ Σ f·Φ_p / (π r²) (Jensen 2001, Eq. 7.6) and the r² that goes in the
//! denominator. Variants live in `systems/gather/`; they all fill a caller-owned
//! [`GatherScratch`] (one per thread, reused for every query), so gathering never
//! allocates after the first few calls.

use super::{KnnHeap, Neighbor};

/// Per-thread reusable buffers of a gather.
#[derive(Clone, Debug, Default)]
pub struct GatherScratch {
    /// The kNN heap (kNN gathers).
    pub heap: KnnHeap,
    /// The photons found (radius gathers).
    pub found: Vec<Neighbor>,
    /// The last nearest-entry lookup, for the next one to reuse when it can
    /// ([`super::NearestHint`]).
    pub hint: super::NearestHint,
}

impl GatherScratch {
    pub fn new() -> GatherScratch {
        GatherScratch::default()
    }
}

/// The result of one gather, borrowing the scratch it was written to.
#[derive(Clone, Copy, Debug)]
pub struct Gathered<'a> {
    /// Selected photons (indices into the tree's `photons()`), in no particular order.
    pub photons: &'a [Neighbor],
    /// Squared radius of the disc the estimate divides by.
    pub r2: f32,
}

impl Gathered<'_> {
    pub fn len(&self) -> usize {
        self.photons.len()
    }
    pub fn is_empty(&self) -> bool {
        self.photons.is_empty()
    }
}
