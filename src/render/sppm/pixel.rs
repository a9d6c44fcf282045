//! The per-pixel statistics of stochastic progressive photon mapping and their update
//! after each photon pass (Hachisuka, Ogaki & Jensen 2008, "Progressive Photon Mapping",
//! Eq. 5–10; Hachisuka & Jensen 2009, "Stochastic Progressive Photon Mapping", §4: the
//! statistics are shared by every visible point a pixel's jittered samples find).
use glam::Vec3;

/// What a pixel keeps across passes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelStats {
    /// Current gather radius R_i.
    pub radius: f32,
    /// Accumulated photon count N_i (after the α reduction, so not an integer).
    pub n: f32,
    /// Accumulated, radius-corrected reflected flux τ_i (Eq. 10), per pass of photons
    /// normalised to one pass (photon powers carry 1/photons_per_pass).
    pub tau: Vec3,
    /// Sum over passes of the radiance found along the camera path without photons:
    /// emission, backdrop and direct light at the visible point.
    pub ld: Vec3,
    /// The pixel has had a visible point in some pass.
    pub seen: bool,
}

impl PixelStats {
    pub fn new(radius: f32) -> PixelStats {
        PixelStats { radius, n: 0.0, tau: Vec3::ZERO, ld: Vec3::ZERO, seen: false }
    }

    /// Folds in one photon pass that found `m` photons with weighted flux `phi`
    /// (Σ β·f·Φ_p). With α ∈ (0, 1) only a fraction α of the new photons is kept, so
    /// N grows by α·M while the radius shrinks to keep the density estimate's photons:
    /// R' = R·sqrt((N + αM)/(N + M)), τ' = (τ + Φ)·R'²/R².
    pub fn update(&mut self, m: u32, phi: Vec3, alpha: f32) {
        if m == 0 {
            return;
        }
        let m = m as f32;
        let n_new = self.n + alpha * m;
        let ratio = n_new / (self.n + m);
        let r_new = self.radius * ratio.sqrt();
        self.tau = (self.tau + phi) * ratio;
        self.n = n_new;
        self.radius = r_new;
    }

    /// The pixel's radiance after `passes` passes: L = Ld/K + τ/(K·π·R²).
    pub fn radiance(&self, passes: u32) -> Vec3 {
        let k = passes.max(1) as f32;
        let indirect = if self.radius > 0.0 { self.tau / (k * std::f32::consts::PI * self.radius * self.radius) } else { Vec3::ZERO };
        self.ld / k + indirect
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A uniform flux density E (flux per area per pass) seen through shrinking radii:
    /// every pass finds M = E·πR² photons' worth of flux, and the estimate stays E/π·π…
    /// i.e. τ/(KπR²) equals the per-pass density whatever the radius schedule.
    #[test]
    fn constant_density_is_estimated_exactly() {
        let e = 3.0f32; // flux per unit area per pass
        let mut s = PixelStats::new(0.5);
        for k in 1..=200u32 {
            let area = std::f32::consts::PI * s.radius * s.radius;
            // photon count proportional to area: 1000 photons per unit area
            let m = (1000.0 * area).round().max(1.0) as u32;
            let phi = Vec3::splat(e * m as f32 / 1000.0);
            s.update(m, phi, 2.0 / 3.0);
            let l = s.radiance(k);
            assert!((l.x - e).abs() < 0.05 * e, "pass {k}: {l} vs {e}");
        }
        assert!(s.radius < 0.5 * 0.5, "radius did not shrink: {}", s.radius);
    }

    /// The radius shrinks like N^(-(1-α)/2)... check the exact ratio of one update.
    #[test]
    fn one_update_matches_the_paper() {
        let mut s = PixelStats { radius: 2.0, n: 10.0, tau: Vec3::splat(4.0), ld: Vec3::ZERO, seen: true };
        s.update(6, Vec3::splat(2.0), 0.5);
        // N' = 10 + 3 = 13; R'² = 4 · 13/16; τ' = 6 · 13/16
        assert!((s.n - 13.0).abs() < 1e-6);
        assert!((s.radius * s.radius - 4.0 * 13.0 / 16.0).abs() < 1e-5);
        assert!((s.tau.x - 6.0 * 13.0 / 16.0).abs() < 1e-5);
        let before = s;
        s.update(0, Vec3::ONE, 0.5);
        assert_eq!(s, before, "a pass without photons changes nothing");
    }
}
