//! The BSDF at one surface point: a Lambertian lobe plus one other lobe, the seed's
//! mirror / normalised Phong lobe, a smooth, thin or rough dielectric, or a smooth or
//! rough conductor (`super::dielectric`, `super::conductor`).
//!
//! Every shader treats the two parts differently: the Lambertian lobe is what next-event
//! estimation and the photon maps estimate (photons are stored on it), the other lobe is
//! followed by sampling (a photon passes through it without being stored: delta and
//! glossy lobes continue the path). [`Bsdf::sample`] samples either, chosen by the lobes'
//! albedo; [`Bsdf::eval_glossy`] evaluates the non-delta part for multiple importance
//! sampling.
use super::conductor::Conductor;
use super::dielectric::{self, LocalSample, Tints, Transport};
use super::microfacet::Ggx;
use crate::sampling::{Frame, cosine_hemisphere};
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

use super::luminance;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lobe {
    Diffuse,
    /// A Dirac delta (mirror, smooth glass, smooth metal): never sampled by next-event
    /// estimation.
    Specular,
    /// A non-delta lobe around the mirror or refracted direction (Phong, GGX).
    Glossy,
}

/// The lobe a material adds to its Lambertian part.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpecularLobe {
    /// The seed's: `ks`·δ(mirror), or normalised Phong of exponent `exponent`.
    Seed,
    /// A smooth dielectric; `eta` is η_t / η_i for light entering from the hit side.
    Dielectric { eta: f32, tints: Tints },
    /// A thin dielectric sheet.
    ThinDielectric { eta: f32, tints: Tints },
    /// A rough dielectric.
    RoughDielectric { eta: f32, ggx: Ggx, tints: Tints },
    /// A smooth or rough conductor.
    Conductor(Conductor),
}

#[derive(Clone, Copy, Debug)]
pub struct Bsdf {
    /// Lambertian albedo (already texture-evaluated), linear RGB.
    pub kd: Vec3,
    /// The seed lobe's reflectance; for the other surfaces, the other lobe's albedo at
    /// normal incidence, which the choice between the lobes and photon roulette use.
    pub ks: Vec3,
    /// Seed lobe: `None` perfect mirror, `Some(n)` normalised Phong exponent.
    pub exponent: Option<f32>,
    pub specular: SpecularLobe,
}

#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    pub wi: Vec3,
    /// f · |cos θi| / pdf, including the lobe-selection probability.
    pub weight: Vec3,
    /// The pdf (solid angle, including lobe selection) for non-delta lobes; for a delta
    /// lobe the probability of choosing it.
    pub pdf: f32,
    pub lobe: Lobe,
    /// `wi` leaves through the surface, to the side opposite the normal it was sampled
    /// about (the next ray starts on that side).
    pub transmitted: bool,
}

impl Bsdf {
    /// Absorbs everything (a missing material, the back of a one-sided one).
    pub const BLACK: Bsdf = Bsdf { kd: Vec3::ZERO, ks: Vec3::ZERO, exponent: None, specular: SpecularLobe::Seed };

    pub fn is_black(&self) -> bool {
        self.kd.max_element() <= 0.0 && !self.has_specular()
    }
    pub fn has_diffuse(&self) -> bool {
        self.kd.max_element() > 0.0
    }
    /// Has a lobe other than the Lambertian one.
    pub fn has_specular(&self) -> bool {
        self.ks.max_element() > 0.0
    }
    /// The other lobe is not a delta: it can be evaluated ([`Self::eval_glossy`]).
    pub fn has_glossy(&self) -> bool {
        self.has_specular()
            && match self.specular {
                SpecularLobe::Seed => self.exponent.is_some(),
                SpecularLobe::RoughDielectric { .. } => true,
                SpecularLobe::Conductor(c) => c.ggx.is_some(),
                SpecularLobe::Dielectric { .. } | SpecularLobe::ThinDielectric { .. } => false,
            }
    }

    /// Probability of choosing the diffuse lobe when sampling: proportional to the lobes'
    /// luminance, so a dim lobe is rarely sampled.
    pub fn diffuse_probability(&self) -> f32 {
        let d = luminance(self.kd).max(0.0);
        let s = luminance(self.ks).max(0.0);
        if d + s <= 0.0 {
            // Colours with zero luminance but non-zero channels cannot occur for
            // non-negative RGB; fall back to the channel sums anyway.
            let ds = self.kd.element_sum();
            let ss = self.ks.element_sum();
            return if ds + ss > 0.0 { ds / (ds + ss) } else { 0.0 };
        }
        d / (d + s)
    }

    /// The diffuse part f_d = kd/π (what next-event estimation integrates).
    #[inline]
    pub fn f_diffuse(&self) -> Vec3 {
        self.kd * FRAC_1_PI
    }

    /// The other lobe alone (the diffuse part dropped): what the shaders follow by
    /// sampling once they have estimated the diffuse part themselves.
    pub fn specular_part(&self) -> Bsdf {
        Bsdf { kd: Vec3::ZERO, ..*self }
    }

    /// Samples a lobe, then a direction in it. `n` is the geometric normal facing `wo`
    /// (both unit; `wo` points away from the surface). Returns `None` when the path is
    /// absorbed (black BSDF, or a sample below the surface). `u_lobe` chooses the lobe
    /// and, rescaled, the reflection or transmission of a dielectric.
    pub fn sample(&self, wo: Vec3, n: Vec3, u_lobe: f32, u: Vec2, mode: Transport) -> Option<BsdfSample> {
        let pd = self.diffuse_probability();
        if pd <= 0.0 && !self.has_specular() {
            return None;
        }
        if u_lobe < pd {
            let frame = Frame::from_normal(n);
            let local = cosine_hemisphere(u);
            let wi = frame.to_world(local).normalize_or(n);
            let cos = local.z.max(0.0);
            // f·cos/pdf = (kd/π)·cos / (pd·cos/π) = kd / pd
            return Some(BsdfSample { wi, weight: self.kd / pd, pdf: pd * cos * FRAC_1_PI, lobe: Lobe::Diffuse, transmitted: false });
        }
        let ps = 1.0 - pd;
        if let SpecularLobe::Seed = self.specular {
            return self.sample_seed(wo, n, ps, u);
        }
        // The remainder of u_lobe past the diffuse choice, back in [0, 1).
        let u_choice = ((u_lobe - pd) / ps).clamp(0.0, 0.999_999_94);
        let frame = Frame::from_normal(n);
        let wo_local = frame.to_local(wo);
        let s: LocalSample = match &self.specular {
            SpecularLobe::Seed => unreachable!("handled above"),
            SpecularLobe::Dielectric { eta, tints } => dielectric::sample_smooth(wo_local, *eta, tints, u_choice, mode)?,
            SpecularLobe::ThinDielectric { eta, tints } => dielectric::sample_thin(wo_local, *eta, tints, u_choice)?,
            SpecularLobe::RoughDielectric { eta, ggx, tints } => dielectric::sample_rough(wo_local, *eta, ggx, tints, u_choice, u, mode)?,
            SpecularLobe::Conductor(c) => c.sample(wo_local, u)?,
        };
        let wi = frame.to_world(s.wi).normalize_or(n);
        let lobe = if s.delta { Lobe::Specular } else { Lobe::Glossy };
        let weight = s.weight / ps;
        (weight.is_finite() && weight.min_element() >= 0.0).then_some(BsdfSample { wi, weight, pdf: s.pdf * ps, lobe, transmitted: s.wi.z < 0.0 })
    }

    /// The seed's mirror or Phong lobe, chosen with probability `ps`.
    fn sample_seed(&self, wo: Vec3, n: Vec3, ps: f32, u: Vec2) -> Option<BsdfSample> {
        let cos_o = n.dot(wo);
        let mirror = (2.0 * cos_o * n - wo).normalize_or(n);
        match self.exponent {
            None => Some(BsdfSample { wi: mirror, weight: self.ks / ps, pdf: ps, lobe: Lobe::Specular, transmitted: false }),
            Some(e) => {
                // Normalised Phong: f = ks (e+2)/(2π) cos^e α, sampled with
                // pdf = (e+1)/(2π) cos^e α around the mirror direction (Lafortune &
                // Willems 1994), so weight = ks (e+2)/(e+1) cos θi.
                let cos_a = u.x.powf(1.0 / (e + 1.0));
                let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
                let phi = 2.0 * std::f32::consts::PI * u.y;
                let local = Vec3::new(sin_a * phi.cos(), sin_a * phi.sin(), cos_a);
                let wi = Frame::from_normal(mirror).to_world(local).normalize_or(mirror);
                let cos_i = wi.dot(n);
                if cos_i <= 0.0 {
                    return None; // below the surface: this energy is lost (documented)
                }
                let pdf = ps * (e + 1.0) * 0.5 * FRAC_1_PI * cos_a.powf(e);
                Some(BsdfSample { wi, weight: self.ks * ((e + 2.0) / (e + 1.0) * cos_i / ps), pdf, lobe: Lobe::Glossy, transmitted: false })
            }
        }
    }

    /// The non-delta lobe's value f(ωo, ωi) (no cosine) and its pdf as [`Self::sample`]
    /// draws it (including the lobe choice), for a light sample's MIS weight; zero for
    /// delta lobes. `n` faces `wo`; `wi` may lie on either side (rough glass).
    pub fn eval_glossy(&self, wo: Vec3, wi: Vec3, n: Vec3, mode: Transport) -> (Vec3, f32) {
        if !self.has_glossy() {
            return (Vec3::ZERO, 0.0);
        }
        let ps = 1.0 - self.diffuse_probability();
        let (f, pdf) = match &self.specular {
            SpecularLobe::Seed => {
                let Some(e) = self.exponent else { return (Vec3::ZERO, 0.0) };
                if wi.dot(n) <= 0.0 {
                    return (Vec3::ZERO, 0.0);
                }
                let mirror = (2.0 * n.dot(wo) * n - wo).normalize_or(n);
                let cos_a = mirror.dot(wi).max(0.0);
                let lobe = cos_a.powf(e) * 0.5 * FRAC_1_PI;
                (self.ks * ((e + 2.0) * lobe), (e + 1.0) * lobe)
            }
            SpecularLobe::RoughDielectric { eta, ggx, tints } => {
                let frame = Frame::from_normal(n);
                dielectric::eval_rough(frame.to_local(wo), frame.to_local(wi), *eta, ggx, tints, mode)
            }
            SpecularLobe::Conductor(c) => {
                let frame = Frame::from_normal(n);
                c.eval(frame.to_local(wo), frame.to_local(wi))
            }
            SpecularLobe::Dielectric { .. } | SpecularLobe::ThinDielectric { .. } => (Vec3::ZERO, 0.0),
        };
        (f, pdf * ps)
    }
}

/// The lobe of a scene material, resolved for one hit: `front` says whether the hit is on
/// the side the surface normal points to (a dielectric is entered from there).
pub fn resolve_surface(desc: &crate::scene::Surface, front: bool) -> (SpecularLobe, Vec3) {
    use crate::scene::Surface as S;
    let oriented = |ior: f32, ext: f32| if front { ior / ext } else { ext / ior };
    let tint = |d: &crate::scene::surface::DielectricDesc| Tints { reflect: d.reflectance, transmit: d.transmittance };
    // The albedo hint: the larger tint (R + T = 1 before tints).
    let hint = |t: &Tints| Vec3::splat(t.reflect.max(t.transmit).max_element());
    match desc {
        S::Seed => (SpecularLobe::Seed, Vec3::ZERO),
        S::Dielectric(d) => {
            let t = tint(d);
            (SpecularLobe::Dielectric { eta: oriented(d.ior, d.ext_ior), tints: t }, hint(&t))
        }
        S::ThinDielectric(d) => {
            let t = tint(d);
            (SpecularLobe::ThinDielectric { eta: d.ior / d.ext_ior, tints: t }, hint(&t))
        }
        S::RoughDielectric { dielectric: d, alpha } => {
            let t = tint(d);
            let eta = oriented(d.ior, d.ext_ior);
            if *alpha < super::microfacet::SMOOTH_ALPHA {
                return (SpecularLobe::Dielectric { eta, tints: t }, hint(&t));
            }
            (SpecularLobe::RoughDielectric { eta, ggx: Ggx::new(*alpha), tints: t }, hint(&t))
        }
        S::Conductor(c) => {
            let ggx = (c.alpha >= super::microfacet::SMOOTH_ALPHA).then(|| Ggx::new(c.alpha));
            let cond = Conductor { eta: c.eta, k: c.k, tint: c.reflectance, ggx };
            (SpecularLobe::Conductor(cond), cond.fresnel(1.0))
        }
    }
}
