//! Dielectric interfaces: smooth (Fresnel reflection + Snell refraction), thin sheets
//! (a window pane: reflection and straight-through transmission with the sheet's
//! inter-reflections summed), and rough (Walter et al. 2007 with GGX; pbrt-v4 §9.7).
//!
//! All in the local frame whose z axis is the normal on the side `wo` comes from, so
//! `wo.z > 0`; `eta` is η_t / η_i for light crossing from `wo`'s side to the other
//! (1.5 entering glass from air, 1/1.5 leaving it).
//!
//! **Which quantity a path carries** (Veach 1997 §5.2): radiance (camera paths) is
//! compressed by the solid angle refraction squeezes it into, so a transmitted camera-path
//! weight is divided by η² (pbrt-v4 `TransportMode::Radiance`); importance (photon power)
//! is not, since a photon's flux crosses the interface unchanged but for Fresnel.
use super::fresnel;
use super::microfacet::Ggx;
use glam::{Vec2, Vec3};

/// Which quantity a path carries (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Transport {
    /// Camera paths: radiance, scaled by 1/η² on refraction.
    Radiance,
    /// Photon paths: power, not scaled.
    Importance,
}

impl Transport {
    /// The factor a refraction with index ratio `eta` (η_t / η_i along the path) applies.
    #[inline]
    pub fn refraction_scale(self, eta: f32) -> f32 {
        match self {
            Transport::Radiance => 1.0 / (eta * eta),
            Transport::Importance => 1.0,
        }
    }
}

/// One sampled direction of a lobe, in the local frame.
#[derive(Clone, Copy, Debug)]
pub struct LocalSample {
    pub wi: Vec3,
    /// f · |cos θi| / pdf.
    pub weight: Vec3,
    /// Solid-angle pdf (for a delta lobe: the discrete probability of the choice).
    pub pdf: f32,
    pub delta: bool,
}

/// The interface's tints (1 for physical glass).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tints {
    pub reflect: Vec3,
    pub transmit: Vec3,
}

/// Smooth dielectric: reflection with probability F, refraction with 1 − F; the weights
/// are then the tints (the Fresnel factor and the pdf cancel), transmitted radiance / η².
pub fn sample_smooth(wo: Vec3, eta: f32, tints: &Tints, u: f32, mode: Transport) -> Option<LocalSample> {
    let r = fresnel::dielectric(wo.z, eta);
    if u < r {
        let wi = Vec3::new(-wo.x, -wo.y, wo.z);
        return Some(LocalSample { wi, weight: tints.reflect, pdf: r, delta: true });
    }
    let (wt, etap) = fresnel::refract(wo, Vec3::Z, eta)?;
    Some(LocalSample { wi: wt, weight: tints.transmit * mode.refraction_scale(etap), pdf: 1.0 - r, delta: true })
}

/// The reflectance of a thin sheet of index ratio `eta` at `cos_o`, summing the light that
/// bounces inside it: R' = R + T² R / (1 − R²) with T = 1 − R (no absorption), and the
/// transmittance 1 − R'.
pub fn thin_reflectance(cos_o: f32, eta: f32) -> f32 {
    let r = fresnel::dielectric(cos_o, eta);
    if r >= 1.0 {
        return 1.0;
    }
    let t = 1.0 - r;
    r + t * t * r / (1.0 - r * r)
}

/// Thin dielectric: reflection with probability R', straight transmission (ωi = −ωo)
/// with 1 − R'; the sheet's two faces undo each other's refraction, so no η² either.
pub fn sample_thin(wo: Vec3, eta: f32, tints: &Tints, u: f32) -> Option<LocalSample> {
    let r = thin_reflectance(wo.z, eta);
    if u < r {
        return Some(LocalSample { wi: Vec3::new(-wo.x, -wo.y, wo.z), weight: tints.reflect, pdf: r, delta: true });
    }
    Some(LocalSample { wi: -wo, weight: tints.transmit, pdf: 1.0 - r, delta: true })
}

/// Rough dielectric (Walter et al. 2007): a visible microfacet normal ωm is drawn (Heitz
/// 2018), then reflection about it with probability F(ωo·ωm) or refraction through it.
/// Weight G₂/G₁ times the tint (and 1/η² for transmitted radiance).
pub fn sample_rough(wo: Vec3, eta: f32, ggx: &Ggx, tints: &Tints, u_choice: f32, u: Vec2, mode: Transport) -> Option<LocalSample> {
    let wm = ggx.sample_visible_normal(wo, u);
    let cos_om = wo.dot(wm);
    if cos_om <= 0.0 {
        return None;
    }
    let f = fresnel::dielectric(cos_om, eta);
    if u_choice < f {
        let wi = fresnel::reflect(wo, wm);
        if wi.z <= 0.0 {
            return None;
        }
        let pdf = ggx.d_visible(wo, wm) / (4.0 * cos_om) * f;
        let weight = tints.reflect * (ggx.g2(wo, wi) / ggx.g1(wo));
        return (pdf > 0.0 && weight.is_finite()).then_some(LocalSample { wi, weight, pdf, delta: false });
    }
    let (wi, etap) = fresnel::refract(wo, wm, eta)?;
    if wi.z >= 0.0 {
        return None;
    }
    let (_, pdf) = eval_rough(wo, wi, eta, ggx, tints, mode);
    let weight = tints.transmit * (ggx.g2(wo, wi) / ggx.g1(wo)) * mode.refraction_scale(etap);
    (pdf > 0.0 && weight.is_finite()).then_some(LocalSample { wi, weight, pdf, delta: false })
}

/// f(ωo, ωi) |cos θi| is not included: returns (f, pdf) of the rough dielectric for a
/// pair of directions, ωi on either side (pbrt-v4 `DielectricBxDF::f` / `PDF`, with the
/// generalized half vector ωm ∝ η ωi + ωo for refraction, back-facing microfacets
/// discarded).
pub fn eval_rough(wo: Vec3, wi: Vec3, eta: f32, ggx: &Ggx, tints: &Tints, mode: Transport) -> (Vec3, f32) {
    let (cos_o, cos_i) = (wo.z, wi.z);
    if cos_o <= 0.0 || cos_i == 0.0 {
        return (Vec3::ZERO, 0.0);
    }
    let reflect = cos_i > 0.0;
    let etap = if reflect { 1.0 } else { eta };
    let wm = wi * etap + wo;
    if wm.length_squared() == 0.0 {
        return (Vec3::ZERO, 0.0);
    }
    let mut wm = wm.normalize();
    if wm.z < 0.0 {
        wm = -wm;
    }
    let (dot_o, dot_i) = (wo.dot(wm), wi.dot(wm));
    if dot_o * cos_o < 0.0 || dot_i * cos_i < 0.0 {
        return (Vec3::ZERO, 0.0); // the microfacet faces away from one of the directions
    }
    let f = fresnel::dielectric(dot_o, eta);
    let (d, g) = (ggx.d(wm), ggx.g2(wo, wi));
    if reflect {
        let value = tints.reflect * (d * g * f / (4.0 * cos_o * cos_i));
        let pdf = ggx.d_visible(wo, wm) / (4.0 * dot_o.abs()) * f;
        return (value, pdf);
    }
    let denom = (dot_i + dot_o / etap) * (dot_i + dot_o / etap);
    if denom == 0.0 {
        return (Vec3::ZERO, 0.0);
    }
    let value = tints.transmit * ((1.0 - f) * d * g * (dot_i * dot_o / (cos_i * cos_o * denom)).abs() * mode.refraction_scale(etap));
    let pdf = ggx.d_visible(wo, wm) * (dot_i.abs() / denom) * (1.0 - f);
    (value, pdf)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::microfacet::tests::integrate_sphere_about;
    use crate::sampling::{Rng, StreamKey};

    const WHITE: Tints = Tints { reflect: Vec3::ONE, transmit: Vec3::ONE };

    /// A smooth interface conserves energy: in importance mode the mean weight over the
    /// R/T choice is exactly 1 (R + T); in radiance mode the transmitted part carries
    /// 1/η².
    #[test]
    fn smooth_dielectric_conserves_energy() {
        let mut rng = Rng::new(1, StreamKey::Other { purpose: 41, index: 0 });
        for eta in [1.5f32, 1.0 / 1.5] {
            for theta in [0.1f32, 0.7, 1.2] {
                let wo = Vec3::new(theta.sin(), 0.0, theta.cos());
                let (mut imp, mut rad) = (0.0f64, 0.0f64);
                let n = 100_000;
                let r = fresnel::dielectric(wo.z, eta) as f64;
                for _ in 0..n {
                    let u = rng.f32();
                    imp += sample_smooth(wo, eta, &WHITE, u, Transport::Importance).map_or(0.0, |s| s.weight.x as f64);
                    rad += sample_smooth(wo, eta, &WHITE, u, Transport::Radiance).map_or(0.0, |s| s.weight.x as f64);
                }
                assert!((imp / n as f64 - 1.0).abs() < 1e-6, "eta {eta} θ {theta}: {}", imp / n as f64);
                let t = fresnel::refract(wo, Vec3::Z, eta).map_or(0.0, |(_, e)| (1.0 - r) / (e * e) as f64);
                assert!((rad / n as f64 - (r + t)).abs() < 0.01, "eta {eta} θ {theta}: {} vs {}", rad / n as f64, r + t);
            }
        }
    }

    /// The thin sheet's summed reflectance: R' ∈ [R, 1], 2R/(1+R) exactly, and its
    /// transmission goes straight through.
    #[test]
    fn thin_sheet_sums_its_inter_reflections() {
        for cos in [1.0f32, 0.5, 0.1] {
            let r = fresnel::dielectric(cos, 1.5);
            let rt = thin_reflectance(cos, 1.5);
            assert!((rt - 2.0 * r / (1.0 + r)).abs() < 1e-6 && rt >= r);
        }
        let wo = Vec3::new(0.3, 0.1, 0.9).normalize();
        let s = sample_thin(wo, 1.5, &WHITE, 0.999).unwrap();
        assert!((s.wi + wo).length() < 1e-6 && s.weight == Vec3::ONE);
    }

    /// Rough dielectric: pdf integrates to 1 over the sphere (less what the sampler's
    /// rejected directions lose, a few % at most), reflection is reciprocal, and the
    /// sampled weights match f·|cos|/pdf from `eval_rough`.
    #[test]
    fn rough_dielectric_pdf_and_weights_agree() {
        let mut rng = Rng::new(2, StreamKey::Other { purpose: 42, index: 0 });
        for alpha in [0.1f32, 0.4] {
            let ggx = Ggx::new(alpha);
            for eta in [1.5f32, 1.0 / 1.5] {
                for theta in [0.3f32, 1.0] {
                    let wo = Vec3::new(theta.sin(), 0.0, theta.cos());
                    // The two lobes separately, each on a grid crowded about its own centre.
                    let pdf = |wi: Vec3| eval_rough(wo, wi, eta, &ggx, &WHITE, Transport::Importance).1 as f64;
                    let up = integrate_sphere_about(Vec3::new(-wo.x, -wo.y, wo.z), |wi| if wi.z > 0.0 { pdf(wi) } else { 0.0 }, 800);
                    let axis_t = crate::material::fresnel::refract(wo, Vec3::Z, eta).map_or(-Vec3::Z, |r| r.0);
                    let down = integrate_sphere_about(axis_t, |wi| if wi.z < 0.0 { pdf(wi) } else { 0.0 }, 800);
                    // What the sampler rejects (a reflection below the surface, a
                    // refraction above it) is its only loss; measured by the sampler itself.
                    let (mut valid, m) = (0usize, 20_000);
                    for _ in 0..m {
                        valid += sample_rough(wo, eta, &ggx, &WHITE, rng.f32(), rng.vec2(), Transport::Importance).is_some() as usize;
                    }
                    let kept = valid as f64 / m as f64;
                    let total = up + down;
                    assert!((total - kept).abs() < 0.02, "α {alpha} η {eta} θ {theta}: ∫ pdf = {total}, sampler keeps {kept}");
                    for _ in 0..2000 {
                        let Some(s) = sample_rough(wo, eta, &ggx, &WHITE, rng.f32(), rng.vec2(), Transport::Radiance) else { continue };
                        let (f, pdf) = eval_rough(wo, s.wi, eta, &ggx, &WHITE, Transport::Radiance);
                        assert!((pdf - s.pdf).abs() <= 2e-3 * pdf.max(1e-3), "pdf {} vs {pdf}", s.pdf);
                        let want = f * s.wi.z.abs() / pdf;
                        assert!((want - s.weight).abs().max_element() <= 2e-3 * want.max_element().max(1e-3), "weight {} vs {want}", s.weight);
                    }
                }
            }
            let (a, b) = (Vec3::new(0.4, 0.1, 0.9).normalize(), Vec3::new(-0.6, 0.2, 0.77).normalize());
            let (fab, fba) = (eval_rough(a, b, 1.5, &ggx, &WHITE, Transport::Radiance).0, eval_rough(b, a, 1.5, &ggx, &WHITE, Transport::Radiance).0);
            assert!((fab - fba).abs().max_element() < 1e-5 * fab.max_element(), "reflection is reciprocal: {fab} vs {fba}");
        }
    }
}
