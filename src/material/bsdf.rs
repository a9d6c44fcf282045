//! The seed's BRDF at one point: Lambertian + mirror (or glossy Phong) lobes.
use crate::sampling::{Frame, cosine_hemisphere};
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

use super::luminance;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lobe {
    Diffuse,
    /// A perfect mirror: a Dirac delta, never sampled by next-event estimation.
    Specular,
    /// A normalised Phong lobe around the mirror direction.
    Glossy,
}

#[derive(Clone, Copy, Debug)]
pub struct Bsdf {
    /// Lambertian albedo (already texture-evaluated), linear RGB.
    pub kd: Vec3,
    /// Mirror / glossy reflectance.
    pub ks: Vec3,
    /// `None`: perfect mirror. `Some(n)`: normalised Phong exponent.
    pub exponent: Option<f32>,
}

#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    pub wi: Vec3,
    /// f · |cos θi| / pdf, including the lobe-selection probability.
    pub weight: Vec3,
    /// The pdf (solid angle, including lobe selection) for non-delta lobes; for the
    /// mirror it is the selection probability only.
    pub pdf: f32,
    pub lobe: Lobe,
}

impl Bsdf {
    pub fn is_black(&self) -> bool {
        self.kd.max_element() <= 0.0 && self.ks.max_element() <= 0.0
    }
    pub fn has_diffuse(&self) -> bool {
        self.kd.max_element() > 0.0
    }
    pub fn has_specular(&self) -> bool {
        self.ks.max_element() > 0.0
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

    /// Samples a lobe, then a direction in it. `n` is the geometric normal facing `wo`
    /// (both unit; `wo` points away from the surface). Returns `None` when the path is
    /// absorbed (black BSDF, or a glossy sample below the surface).
    pub fn sample(&self, wo: Vec3, n: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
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
            return Some(BsdfSample { wi, weight: self.kd / pd, pdf: pd * cos * FRAC_1_PI, lobe: Lobe::Diffuse });
        }
        let ps = 1.0 - pd;
        let cos_o = n.dot(wo);
        let mirror = (2.0 * cos_o * n - wo).normalize_or(n);
        match self.exponent {
            None => Some(BsdfSample { wi: mirror, weight: self.ks / ps, pdf: ps, lobe: Lobe::Specular }),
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
                Some(BsdfSample { wi, weight: self.ks * ((e + 2.0) / (e + 1.0) * cos_i / ps), pdf, lobe: Lobe::Glossy })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::{Rng, StreamKey};

    /// The mean sampled weight is the directional albedo: kd + ks for a mirror mix.
    #[test]
    fn sampled_albedo_of_diffuse_mirror_mix() {
        let b = Bsdf { kd: Vec3::new(0.3, 0.2, 0.1), ks: Vec3::splat(0.5), exponent: None };
        let n = Vec3::Y;
        let wo = Vec3::new(0.3, 0.8, 0.1).normalize();
        let mut r = Rng::new(1, StreamKey::Other { purpose: 9, index: 0 });
        let mut acc = Vec3::ZERO;
        let m = 200_000;
        for _ in 0..m {
            if let Some(s) = b.sample(wo, n, r.f32(), r.vec2()) {
                assert!(s.wi.dot(n) >= -1e-6);
                acc += s.weight;
            }
        }
        let mean = acc / m as f32;
        let want = b.kd + b.ks;
        assert!((mean - want).abs().max_element() < 0.01, "{mean} vs {want}");
    }

    #[test]
    fn glossy_albedo_at_normal_incidence_is_close_to_ks() {
        let b = Bsdf { kd: Vec3::ZERO, ks: Vec3::splat(0.8), exponent: Some(200.0) };
        let n = Vec3::Z;
        let mut r = Rng::new(1, StreamKey::Other { purpose: 9, index: 1 });
        let m = 100_000;
        let mut acc = 0.0;
        for _ in 0..m {
            if let Some(s) = b.sample(Vec3::Z, n, r.f32(), r.vec2()) {
                acc += s.weight.x;
            }
        }
        let mean = acc / m as f32;
        // (e+2)/(e+1) E[cos θi] with a narrow lobe: ≈ ks within 1 %.
        assert!((mean - 0.8).abs() < 0.01, "{mean}");
    }
}
