//! Fresnel equations and Snell's law (Born & Wolf, *Principles of Optics*, §1.5; pbrt-v4
//! §9.3): the reflectance of a smooth interface between dielectrics, and between a
//! dielectric and a conductor of complex index η + iκ, for unpolarised light.
use glam::Vec3;

/// Unpolarised reflectance of a dielectric interface, for light arriving at `cos_i` to the
/// normal on the side the normal points to, with relative index `eta` = η_inside /
/// η_outside. A negative `cos_i` is light arriving from inside (the index is inverted).
/// Total internal reflection gives 1. Exact: the mean of the s- and p-polarised
/// reflectances, r_s = (η_i cos θ_i − η_t cos θ_t) / (η_i cos θ_i + η_t cos θ_t) and
/// r_p = (η_t cos θ_i − η_i cos θ_t) / (η_t cos θ_i + η_i cos θ_t).
pub fn dielectric(cos_i: f32, eta: f32) -> f32 {
    let (mut cos_i, mut eta) = (cos_i.clamp(-1.0, 1.0), eta);
    if cos_i < 0.0 {
        eta = 1.0 / eta;
        cos_i = -cos_i;
    }
    let sin2_i = (1.0 - cos_i * cos_i).max(0.0);
    let sin2_t = sin2_i / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).max(0.0).sqrt();
    let r_parl = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    0.5 * (r_parl * r_parl + r_perp * r_perp)
}

/// Unpolarised reflectance of a conductor of index `eta` + i`k` (relative to the outside
/// medium) for light at `cos_i` (≥ 0) to the normal, per RGB channel (pbrt-v4 §9.3.6,
/// `FrComplex`: the dielectric formulas with a complex transmitted cosine).
pub fn conductor(cos_i: f32, eta: Vec3, k: Vec3) -> Vec3 {
    Vec3::new(conductor_channel(cos_i, eta.x, k.x), conductor_channel(cos_i, eta.y, k.y), conductor_channel(cos_i, eta.z, k.z))
}

fn conductor_channel(cos_i: f32, eta: f32, k: f32) -> f32 {
    // In f64: with κ in the hundreds (a near-perfect mirror) the complex terms cancel.
    let cos_i = (cos_i as f64).clamp(0.0, 1.0);
    let (eta, k) = (eta as f64, k as f64);
    if eta == 0.0 && k == 0.0 {
        return 1.0; // index 0: Mitsuba's `none`, a perfect mirror
    }
    let sin2_i = 1.0 - cos_i * cos_i;
    // η² = (eta + ik)², sin²θt = sin²θi / η², cosθt = sqrt(1 − sin²θt), all complex.
    let eta2 = C(eta * eta - k * k, 2.0 * eta * k);
    let sin2_t = C(sin2_i, 0.0).div(eta2);
    let cos_t = C(1.0 - sin2_t.0, -sin2_t.1).sqrt();
    let e = C(eta, k);
    let ci = C(cos_i, 0.0);
    let r_parl = e.mul(ci).sub(cos_t).div(e.mul(ci).add(cos_t));
    let r_perp = ci.sub(e.mul(cos_t)).div(ci.add(e.mul(cos_t)));
    (0.5 * (r_parl.norm() + r_perp.norm())).clamp(0.0, 1.0) as f32
}

/// A complex number (re, im), only what the conductor formula needs.
#[derive(Clone, Copy)]
struct C(f64, f64);

impl C {
    fn add(self, o: C) -> C {
        C(self.0 + o.0, self.1 + o.1)
    }
    fn sub(self, o: C) -> C {
        C(self.0 - o.0, self.1 - o.1)
    }
    fn mul(self, o: C) -> C {
        C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
    }
    fn div(self, o: C) -> C {
        let d = o.0 * o.0 + o.1 * o.1;
        if d == 0.0 {
            return C(0.0, 0.0);
        }
        C((self.0 * o.0 + self.1 * o.1) / d, (self.1 * o.0 - self.0 * o.1) / d)
    }
    /// |z|².
    fn norm(self) -> f64 {
        self.0 * self.0 + self.1 * self.1
    }
    /// The principal square root.
    fn sqrt(self) -> C {
        let r = self.norm().sqrt();
        let re = (0.5 * (r + self.0)).max(0.0).sqrt();
        let im = (0.5 * (r - self.0)).max(0.0).sqrt();
        C(re, if self.1 < 0.0 { -im } else { im })
    }
}

/// The refracted direction of `wo` (unit, pointing away from the surface on the side of
/// `n`'s sign it lies on) through an interface with normal `n` (unit) and relative index
/// `eta` = η_inside / η_outside (inside = opposite to `n`), and the index ratio η_t / η_i
/// along the path: `None` on total internal reflection. Snell's law, η_i sin θ_i =
/// η_t sin θ_t, in vector form (pbrt-v4 §9.3.2).
pub fn refract(wo: Vec3, n: Vec3, eta: f32) -> Option<(Vec3, f32)> {
    let mut cos_i = n.dot(wo);
    let (mut n, mut eta) = (n, eta);
    if cos_i < 0.0 {
        // Leaving the inside: the interface seen from the other side.
        eta = 1.0 / eta;
        cos_i = -cos_i;
        n = -n;
    }
    let sin2_i = (1.0 - cos_i * cos_i).max(0.0);
    let sin2_t = sin2_i / (eta * eta);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).max(0.0).sqrt();
    let wt = (-wo / eta + (cos_i / eta - cos_t) * n).normalize_or(-n);
    Some((wt, eta))
}

/// The mirror direction of `wo` about `n`.
#[inline]
pub fn reflect(wo: Vec3, n: Vec3) -> Vec3 {
    2.0 * wo.dot(n) * n - wo
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Normal incidence: ((η−1)/(η+1))²; grazing: 1; Brewster's angle: r_p = 0, so the
    /// unpolarised reflectance is r_s²/2 = ½ ((cos θi − η cos θt)/(cos θi + η cos θt))².
    #[test]
    fn dielectric_fresnel_matches_closed_forms() {
        for eta in [1.33f32, 1.5, 2.4] {
            let f0 = ((eta - 1.0) / (eta + 1.0)).powi(2);
            assert!((dielectric(1.0, eta) - f0).abs() < 1e-6, "{eta}");
            assert!((dielectric(1e-6, eta) - 1.0).abs() < 1e-3);
            let brewster = eta.atan();
            let (ci, si) = (brewster.cos(), brewster.sin());
            let ct = (1.0 - (si / eta).powi(2)).sqrt();
            let rs = (ci - eta * ct) / (ci + eta * ct);
            assert!((dielectric(ci, eta) - 0.5 * rs * rs).abs() < 1e-6, "{eta}: Brewster");
            // Reciprocity of the interface: the same reflectance from inside at the
            // refracted angle.
            for theta in [0.1f32, 0.5, 0.9, 1.2] {
                let (ci, si) = (theta.cos(), theta.sin());
                let ct = (1.0 - (si / eta).powi(2)).sqrt();
                assert!((dielectric(ci, eta) - dielectric(-ct, eta)).abs() < 1e-5, "{eta} {theta}");
            }
        }
        // Total internal reflection beyond the critical angle, seen from inside.
        let crit = (1.0f32 / 1.5).asin();
        assert_eq!(dielectric(-(crit + 0.01).cos(), 1.5), 1.0);
        assert!(dielectric(-(crit - 0.01).cos(), 1.5) < 1.0);
        // Index 1: no interface, no reflection.
        assert!(dielectric(0.3, 1.0) < 1e-7);
    }

    /// κ = 0 is a dielectric; κ → ∞ a perfect mirror; gold at normal incidence is
    /// ((η−1)² + κ²)/((η+1)² + κ²).
    #[test]
    fn conductor_fresnel_matches_closed_forms() {
        for cos in [1.0f32, 0.7, 0.3, 0.05] {
            let d = dielectric(cos, 1.5);
            let c = conductor(cos, Vec3::splat(1.5), Vec3::ZERO);
            assert!((c.x - d).abs() < 1e-5, "{cos}: {} vs {d}", c.x);
            assert!(conductor(cos, Vec3::splat(0.2), Vec3::splat(1e4)).min_element() > 0.999);
        }
        let (eta, k) = (Vec3::new(0.143, 0.375, 1.442), Vec3::new(3.983, 2.386, 1.603));
        let want = ((eta - 1.0) * (eta - 1.0) + k * k) / ((eta + 1.0) * (eta + 1.0) + k * k);
        assert!((conductor(1.0, eta, k) - want).abs().max_element() < 1e-5);
        assert_eq!(conductor(0.5, Vec3::ZERO, Vec3::ZERO), Vec3::ONE);
    }

    /// Snell's law at several angles, both ways, and total internal reflection.
    #[test]
    fn refraction_obeys_snell() {
        let n = Vec3::Z;
        for eta in [1.33f32, 1.5] {
            for theta in [0.0f32, 0.3, 0.8, 1.4] {
                let wo = Vec3::new(theta.sin(), 0.0, theta.cos());
                let (wt, e) = refract(wo, n, eta).unwrap();
                assert!((e - eta).abs() < 1e-6);
                assert!(wt.z < 0.0 && (wt.length() - 1.0).abs() < 1e-5);
                let sin_t = (wt.x * wt.x + wt.y * wt.y).sqrt();
                assert!((theta.sin() - eta * sin_t).abs() < 1e-5, "Snell {eta} {theta}");
                assert!(wt.x <= 0.0, "the refracted ray continues across the normal");
                // Reversible: `wt`, seen from the inside, refracts back to `wo`.
                let (back, e2) = refract(wt, n, eta).unwrap();
                assert!((back - wo).length() < 1e-4 && (e2 - 1.0 / eta).abs() < 1e-6, "{back} vs {wo}");
            }
        }
        let crit = (1.0f32 / 1.5).asin();
        let inside = Vec3::new((crit + 0.05).sin(), 0.0, -(crit + 0.05).cos());
        assert!(refract(inside, n, 1.5).is_none());
    }
}
