//! A certificate that lets a k = 1 nearest-neighbour query reuse the previous query's
//! answer, exactly, when successive query points are close (the pixels of one row).
//!
//! Why: a precomputed radiance photon lookup (Christensen 1999) is one nearest-entry
//! query per shading point, and neighbouring pixels almost always find the same entry
//! (on the Cornell box an entry's Voronoi cell spans ~20 pixels). Each full query still
//! descends the tree and scans a leaf. Instead, a query asks for the two nearest entries
//! and keeps, with the answer `e`, the distance `d₂` from its point `q` to the second
//! one. For a new point `p` at `δ = |p − q|`, every entry other than `e` is at least
//! `d₂ − δ` from `p` (triangle inequality), so if `|p − e| < d₂ − δ` then `e` is `p`'s
//! nearest too: the same answer the full query gives, with no tree access. A query whose
//! search is limited to a radius `R` that found no second entry stores `d₂ = R` (every
//! other entry lies beyond `R` from `q`). The filter the queries use (here: normals within
//! an angle of the query's) must be the same for both points, so the hint also keeps the
//! normal and applies only to an identical one (a flat wall's pixels).
use glam::Vec3;

/// The previous query's answer and its certificate; one per thread (in
/// [`super::GatherScratch`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct NearestHint {
    /// Which tree (and filter family) the hint belongs to; 0 = none.
    pub key: u64,
    pub q: Vec3,
    pub n: Vec3,
    /// The nearest entry's index in the tree's photons, and its position.
    pub index: u32,
    pub at: Vec3,
    /// Distance from `q` to the second-nearest accepted entry (or the search radius).
    pub d2: f32,
}

/// Relative safety margin on the certificate, far above f32 rounding of the distances.
const MARGIN: f32 = 1e-4;

impl NearestHint {
    /// The remembered nearest entry's index if it is certainly `p`'s nearest too among
    /// the entries within `sqrt(max_r2)` (normal `n`, tree `key`).
    #[inline]
    pub fn reuse(&self, key: u64, p: Vec3, n: Vec3, max_r2: f32) -> Option<u32> {
        if self.key != key || key == 0 || self.n != n {
            return None;
        }
        let de2 = (p - self.at).length_squared();
        let bound = self.d2 - (p - self.q).length();
        (de2 <= max_r2 && bound > 0.0 && de2.sqrt() < bound * (1.0 - MARGIN)).then_some(self.index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reused exactly where the certificate holds: never for another key or normal, never
    /// once the point has moved far enough that another entry could be nearer.
    #[test]
    fn reuse_only_inside_the_certificate() {
        let h = NearestHint { key: 7, q: Vec3::ZERO, n: Vec3::Z, index: 3, at: Vec3::new(0.1, 0.0, 0.0), d2: 0.5 };
        assert_eq!(h.reuse(7, Vec3::new(0.01, 0.0, 0.0), Vec3::Z, 1.0), Some(3));
        assert_eq!(h.reuse(8, Vec3::ZERO, Vec3::Z, 1.0), None);
        assert_eq!(h.reuse(7, Vec3::ZERO, Vec3::X, 1.0), None);
        // δ = 0.25: bound 0.25, |p − e| = 0.35 ≥ bound.
        assert_eq!(h.reuse(7, Vec3::new(-0.25, 0.0, 0.0), Vec3::Z, 1.0), None);
        // Outside the lookup radius.
        assert_eq!(h.reuse(7, Vec3::new(0.01, 0.0, 0.0), Vec3::Z, 0.001), None);
        assert_eq!(NearestHint::default().reuse(0, Vec3::ZERO, Vec3::Z, 1.0), None);
    }
}
