//! Conductors: a smooth Fresnel mirror of complex index η + iκ, or a GGX microfacet
//! conductor (Walter et al. 2007; Heitz 2014's height-correlated masking–shadowing;
//! visible-normal sampling of Heitz 2018), in the local frame with z the normal on `wo`'s
//! side. A rough conductor's single-scattering lobe loses the energy of light that
//! would scatter between microfacets more than once (a few % at α = 0.5).
use super::dielectric::LocalSample;
use super::fresnel;
use super::microfacet::Ggx;
use glam::{Vec2, Vec3};

/// A conductor at one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conductor {
    pub eta: Vec3,
    pub k: Vec3,
    /// Multiplies the Fresnel reflectance.
    pub tint: Vec3,
    /// `None`: smooth (a delta lobe).
    pub ggx: Option<Ggx>,
}

impl Conductor {
    /// The reflectance at `cos` to the normal.
    pub fn fresnel(&self, cos: f32) -> Vec3 {
        self.tint * fresnel::conductor(cos, self.eta, self.k)
    }

    pub fn sample(&self, wo: Vec3, u: Vec2) -> Option<LocalSample> {
        let Some(ggx) = &self.ggx else {
            let wi = Vec3::new(-wo.x, -wo.y, wo.z);
            return Some(LocalSample { wi, weight: self.fresnel(wo.z), pdf: 1.0, delta: true });
        };
        let wm = ggx.sample_visible_normal(wo, u);
        let cos_om = wo.dot(wm);
        let wi = fresnel::reflect(wo, wm);
        if wi.z <= 0.0 || cos_om <= 0.0 {
            return None;
        }
        let pdf = ggx.d_visible(wo, wm) / (4.0 * cos_om);
        let weight = self.fresnel(cos_om) * (ggx.g2(wo, wi) / ggx.g1(wo));
        (pdf > 0.0 && weight.is_finite()).then_some(LocalSample { wi, weight, pdf, delta: false })
    }

    /// (f, pdf) of the rough lobe: f = D G₂ F / (4 cos θo cos θi), pdf = D_ωo(ωm) / (4 ωo·ωm).
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> (Vec3, f32) {
        let Some(ggx) = &self.ggx else { return (Vec3::ZERO, 0.0) };
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return (Vec3::ZERO, 0.0);
        }
        let wm = (wo + wi).normalize_or(Vec3::Z);
        let cos_om = wo.dot(wm);
        if cos_om <= 0.0 {
            return (Vec3::ZERO, 0.0);
        }
        let f = self.fresnel(cos_om) * (ggx.d(wm) * ggx.g2(wo, wi) / (4.0 * wo.z * wi.z));
        (f, ggx.d_visible(wo, wm) / (4.0 * cos_om))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::microfacet::tests::integrate_sphere_about;
    use crate::sampling::{Rng, StreamKey};

    fn mirror(alpha: f32) -> Conductor {
        Conductor { eta: Vec3::ZERO, k: Vec3::ONE, tint: Vec3::ONE, ggx: (alpha > 0.0).then(|| Ggx::new(alpha)) }
    }

    /// The pdf integrates to 1 over the hemisphere, f is reciprocal, the sampled weights
    /// are f·cos/pdf, and a rough conductor of F = 1 reflects all but what single
    /// scattering loses (its albedo ∫ f cos dωi is the mean sampled weight, ≤ 1, ≥ 0.9
    /// for α ≤ 0.2).
    #[test]
    fn rough_conductor_is_normalised_reciprocal_and_near_white() {
        let mut rng = Rng::new(3, StreamKey::Other { purpose: 43, index: 0 });
        for alpha in [0.05f32, 0.2, 0.5] {
            let c = mirror(alpha);
            for theta in [0.0f32, 0.6, 1.2] {
                let wo = Vec3::new(theta.sin(), 0.0, theta.cos());
                let n = if alpha < 0.1 { 1500 } else { 600 };
                let axis = Vec3::new(-wo.x, -wo.y, wo.z); // the mirror direction
                // The pdf's mass is what the sampler keeps: GGX's long tail sends some
                // reflections below the surface (3.8 % of the normals at α = 0.2 tilt past
                // 45°, P(tan²θm > 1) = α²/(1 + α²)), which are absorbed.
                let total = integrate_sphere_about(axis, |wi| c.eval(wo, wi).1 as f64, n);
                let m_kept = 20_000;
                let kept = (0..m_kept).filter(|_| c.sample(wo, rng.vec2()).is_some()).count() as f64 / m_kept as f64;
                assert!((total - kept).abs() < 0.01, "α {alpha} θ {theta}: ∫ pdf {total}, sampler keeps {kept}");
                let albedo = integrate_sphere_about(axis, |wi| (c.eval(wo, wi).0.x * wi.z.max(0.0)) as f64, n);
                let (mut mean, m) = (0.0f64, 50_000);
                for _ in 0..m {
                    if let Some(s) = c.sample(wo, rng.vec2()) {
                        mean += s.weight.x as f64;
                        let (f, pdf) = c.eval(wo, s.wi);
                        assert!((pdf - s.pdf).abs() <= 1e-3 * pdf, "pdf {} vs {pdf}", s.pdf);
                        assert!((f.x * s.wi.z / pdf - s.weight.x).abs() <= 1e-3 * s.weight.x.max(1e-3));
                    }
                }
                mean /= m as f64;
                assert!((mean - albedo).abs() < 0.01, "α {alpha} θ {theta}: sampled albedo {mean} vs ∫ f cos {albedo}");
                // Single scattering loses what would bounce again among the facets (Heitz
                // et al. 2016): little at α ≤ 0.2, about a third at α = 0.5.
                let floor = if alpha > 0.3 {
                    0.6
                } else if theta > 1.0 {
                    0.85
                } else {
                    0.9
                };
                assert!(albedo <= 1.001 && albedo > floor, "α {alpha} θ {theta}: albedo {albedo}");
            }
            let (a, b) = (Vec3::new(0.3, 0.2, 0.93).normalize(), Vec3::new(-0.5, 0.1, 0.86).normalize());
            assert!((c.eval(a, b).0 - c.eval(b, a).0).abs().max_element() < 1e-5 * c.eval(a, b).0.max_element());
        }
    }

    /// Smooth: the mirror direction, weight F(cos θo) (gold against its closed form at
    /// normal incidence is in `fresnel`'s tests).
    #[test]
    fn smooth_conductor_is_a_fresnel_mirror() {
        let gold = Conductor { eta: Vec3::new(0.143, 0.375, 1.442), k: Vec3::new(3.983, 2.386, 1.603), tint: Vec3::ONE, ggx: None };
        let wo = Vec3::new(0.6, 0.0, 0.8);
        let s = gold.sample(wo, Vec2::ZERO).unwrap();
        assert!(s.delta && (s.wi - Vec3::new(-0.6, 0.0, 0.8)).length() < 1e-6);
        assert_eq!(s.weight, fresnel::conductor(0.8, gold.eta, gold.k));
        assert!(s.weight.x > s.weight.z, "gold reflects red more than blue");
    }
}
