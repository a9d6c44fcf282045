//! The GGX (Trowbridge–Reitz) microfacet distribution, isotropic (Walter et al. 2007,
//! "Microfacet Models for Refraction through Rough Surfaces"; Heitz 2014, "Understanding
//! the Masking-Shadowing Function"): normal distribution D, Smith's Λ, the
//! height-correlated masking–shadowing term G₂ = 1 / (1 + Λ(ωo) + Λ(ωi)), and sampling of
//! the visible normals (Heitz 2018, "Sampling the GGX Distribution of Visible Normals").
//!
//! Directions are in the local frame of the macro-surface: z is its normal.
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// Below this α a rough lobe is treated as smooth (its D would overflow f32).
pub const SMOOTH_ALPHA: f32 = 1e-3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ggx {
    /// Roughness α (the slope scale; Mitsuba's `alpha`).
    pub alpha: f32,
}

#[inline]
fn tan2_theta(w: Vec3) -> f32 {
    let cos2 = w.z * w.z;
    (1.0 - cos2).max(0.0) / cos2
}

impl Ggx {
    pub fn new(alpha: f32) -> Ggx {
        Ggx { alpha: alpha.max(SMOOTH_ALPHA) }
    }

    /// D(ωm) = 1 / (π α² cos⁴θm (1 + tan²θm / α²)²), normalised so ∫ D cos θm dωm = 1.
    pub fn d(&self, wm: Vec3) -> f32 {
        if wm.z <= 0.0 {
            return 0.0;
        }
        let t2 = tan2_theta(wm);
        if !t2.is_finite() {
            return 0.0;
        }
        let a2 = self.alpha * self.alpha;
        let cos4 = (wm.z * wm.z) * (wm.z * wm.z);
        let e = 1.0 + t2 / a2;
        1.0 / (PI * a2 * cos4 * e * e)
    }

    /// Smith's Λ(ω) = (√(1 + α² tan²θ) − 1) / 2.
    pub fn lambda(&self, w: Vec3) -> f32 {
        let t2 = tan2_theta(w);
        if !t2.is_finite() {
            return f32::INFINITY;
        }
        0.5 * ((1.0 + self.alpha * self.alpha * t2).sqrt() - 1.0)
    }

    /// Masking G₁(ω) = 1 / (1 + Λ(ω)).
    pub fn g1(&self, w: Vec3) -> f32 {
        1.0 / (1.0 + self.lambda(w))
    }

    /// Height-correlated masking–shadowing G₂(ωo, ωi) = 1 / (1 + Λ(ωo) + Λ(ωi)).
    pub fn g2(&self, wo: Vec3, wi: Vec3) -> f32 {
        1.0 / (1.0 + self.lambda(wo) + self.lambda(wi))
    }

    /// The distribution of normals visible from ωo: D_ωo(ωm) = G₁(ωo) max(0, ωo·ωm) D(ωm)
    /// / |cos θo|; it integrates to 1 over ωm (Heitz 2014, Eq. 18).
    pub fn d_visible(&self, wo: Vec3, wm: Vec3) -> f32 {
        // ωo below the macro-surface (inside a rough dielectric) sees the mirrored
        // configuration; facets turned away from it are hidden (the max, not |·|).
        let wo = if wo.z < 0.0 { -wo } else { wo };
        if wo.z == 0.0 {
            return 0.0;
        }
        self.g1(wo) * wo.dot(wm).max(0.0) * self.d(wm) / wo.z
    }

    /// A normal distributed as [`Self::d_visible`] for ωo (Heitz 2018, listing 1): the
    /// view direction is stretched to the unit-roughness configuration, where the visible
    /// normals are a disc projected on a hemisphere, sampled there and unstretched.
    pub fn sample_visible_normal(&self, wo: Vec3, u: Vec2) -> Vec3 {
        let wo = if wo.z < 0.0 { -wo } else { wo };
        let vh = Vec3::new(self.alpha * wo.x, self.alpha * wo.y, wo.z).normalize_or(Vec3::Z);
        let len2 = vh.x * vh.x + vh.y * vh.y;
        let t1 = if len2 > 0.0 { Vec3::new(-vh.y, vh.x, 0.0) / len2.sqrt() } else { Vec3::X };
        let t2 = vh.cross(t1);
        let r = u.x.sqrt();
        let phi = 2.0 * PI * u.y;
        let p1 = r * phi.cos();
        let s = 0.5 * (1.0 + vh.z);
        let p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * r * phi.sin();
        let nh = p1 * t1 + p2 * t2 + (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt() * vh;
        Vec3::new(self.alpha * nh.x, self.alpha * nh.y, nh.z.max(1e-6)).normalize_or(Vec3::Z)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// ∫ f(ω) dω over the sphere, for integrands peaked about the +z axis.
    pub fn integrate_sphere(f: impl Fn(Vec3) -> f64, n: usize) -> f64 {
        integrate_sphere_about(Vec3::Z, f, n)
    }

    /// ∫ f(ω) dω over the sphere by the midpoint rule in (t, φ) with cos θ = 1 − 2t³ about
    /// `axis`: the rings crowd toward the axis (dz = 6t² dt), so a lobe of width α² in
    /// cos θ around it gets many of them, while the far side keeps a coarser grid.
    pub fn integrate_sphere_about(axis: Vec3, f: impl Fn(Vec3) -> f64, n: usize) -> f64 {
        let frame = crate::sampling::Frame::from_normal(axis.normalize());
        let mut sum = 0.0;
        for i in 0..n {
            let t = (i as f64 + 0.5) / n as f64;
            let z = 1.0 - 2.0 * t * t * t;
            let jac = 6.0 * t * t / n as f64;
            let s = (1.0 - z * z).max(0.0).sqrt();
            let mut ring = 0.0;
            for j in 0..2 * n {
                let phi = std::f64::consts::PI * (j as f64 + 0.5) / n as f64;
                let local = Vec3::new((s * phi.cos()) as f32, (s * phi.sin()) as f32, z as f32);
                ring += f(frame.to_world(local));
            }
            sum += ring * jac;
        }
        sum * (std::f64::consts::PI / n as f64)
    }

    #[test]
    fn normals_are_normalised_and_visible_normals_integrate_to_one() {
        for alpha in [0.05f32, 0.2, 0.5, 1.0] {
            let g = Ggx::new(alpha);
            // Fine in cos θ near the pole for small α.
            let n = if alpha < 0.1 { 1500 } else { 800 };
            let proj = integrate_sphere(|m| (g.d(m) * m.z.max(0.0)) as f64, n);
            assert!((proj - 1.0).abs() < 0.01, "α {alpha}: ∫ D cos = {proj}");
            for theta in [0.0f32, 0.7, 1.3] {
                let wo = Vec3::new(theta.sin(), 0.0, theta.cos());
                let vis = integrate_sphere(|m| g.d_visible(wo, m) as f64, n);
                assert!((vis - 1.0).abs() < 0.01, "α {alpha} θo {theta}: ∫ D_ωo = {vis}");
            }
        }
    }

    /// Heitz's sampler draws normals distributed as D_ωo: the mean of any test function
    /// over samples equals its integral against D_ωo (here cos θm and the x component,
    /// which a sampler ignoring the view direction gets wrong).
    #[test]
    fn visible_normal_samples_follow_their_density() {
        let mut rng = crate::sampling::Rng::new(5, crate::sampling::StreamKey::Other { purpose: 40, index: 0 });
        for alpha in [0.1f32, 0.4, 0.9] {
            let g = Ggx::new(alpha);
            for theta in [0.2f32, 1.0, 1.45] {
                let wo = Vec3::new(theta.sin(), 0.0, theta.cos());
                let m = 200_000;
                let (mut ez, mut ex) = (0.0f64, 0.0f64);
                for _ in 0..m {
                    let wm = g.sample_visible_normal(wo, rng.vec2());
                    assert!(wm.z > 0.0 && wo.dot(wm) >= -1e-4, "a visible normal faces the viewer");
                    ez += wm.z as f64;
                    ex += wm.x as f64;
                }
                let want_z = integrate_sphere(|w| (g.d_visible(wo, w) * w.z) as f64, 1500);
                let want_x = integrate_sphere(|w| (g.d_visible(wo, w) * w.x) as f64, 1500);
                assert!((ez / m as f64 - want_z).abs() < 0.005, "α {alpha} θ {theta}: E[z] {} vs {want_z}", ez / m as f64);
                assert!((ex / m as f64 - want_x).abs() < 0.005, "α {alpha} θ {theta}: E[x] {} vs {want_x}", ex / m as f64);
            }
        }
    }

    /// G₂ is symmetric, ≤ G₁ of either side, 1 at normal incidence.
    #[test]
    fn masking_shadowing_is_bounded_and_symmetric() {
        let g = Ggx::new(0.3);
        let a = Vec3::new(0.6, 0.0, 0.8);
        let b = Vec3::new(-0.3, 0.5, 0.81).normalize();
        assert!((g.g2(a, b) - g.g2(b, a)).abs() < 1e-6);
        assert!(g.g2(a, b) <= g.g1(a).min(g.g1(b)) + 1e-7);
        assert!((g.g1(Vec3::Z) - 1.0).abs() < 1e-7);
        assert!(g.g1(Vec3::new(1.0, 0.0, 1e-4).normalize()) < 0.05);
    }
}
