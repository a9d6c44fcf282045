//! Delta lights: point, spot and directional lights (pbrt-v4 §12.1, §12.4; Mitsuba 3's
//! `point`, `spot`, `directional`). Their emission is a Dirac delta in position or in
//! direction, so no ray can hit one: next-event estimation reaches each with one shadow
//! ray (no MIS), and a path tracer cannot sample a path whose last bounce before the
//! light is a delta lobe (L S+ D from a point light seen only through glass), which only
//! photons sample.
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

use crate::scene::LightDesc;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DeltaKind {
    /// Isotropic: radiant intensity I in every direction.
    Point,
    /// A cone around `axis`: I inside `beam` (radians) of it, falling linearly in angle to
    /// 0 at `cutoff` (Mitsuba 3's `spot`).
    Spot { axis: Vec3, cos_cutoff: f32, cos_beam: f32, cutoff: f32, beam: f32 },
    /// Parallel light travelling along `dir`, irradiance E on a surface facing it.
    Directional { dir: Vec3 },
}

/// One delta light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeltaLight {
    pub kind: DeltaKind,
    /// Position (point and spot lights).
    pub position: Vec3,
    /// Radiant intensity I (W/sr) of point and spot lights; irradiance E (W/m²) of a
    /// directional light.
    pub intensity: Vec3,
    /// The light's id for per-light statistics (shadow photons).
    pub light_id: u16,
}

/// Light arriving at a shading point from a delta light.
#[derive(Clone, Copy, Debug)]
pub struct DeltaIncidence {
    /// Unit direction from the point toward the light.
    pub wi: Vec3,
    /// Irradiance on a surface facing the light: I(−wi)/r² or E. The reflected radiance is
    /// f · `irradiance` · cos θi.
    pub irradiance: Vec3,
    /// Distance to the light (infinite for a directional light).
    pub dist: f32,
}

impl DeltaLight {
    /// The light of a scene description, if it is a delta light.
    pub fn from_desc(desc: &LightDesc, light_id: u16) -> Option<DeltaLight> {
        let kind_of = |kind: DeltaKind, position: Vec3, intensity: Vec3| Some(DeltaLight { kind, position, intensity, light_id });
        match desc {
            LightDesc::Point { position, intensity } => kind_of(DeltaKind::Point, *position, *intensity),
            LightDesc::Spot { position, direction, intensity, cutoff_deg, beam_width_deg } => {
                let (cutoff, beam) = (cutoff_deg.to_radians(), beam_width_deg.to_radians().min(cutoff_deg.to_radians()));
                let axis = direction.normalize_or(-Vec3::Y);
                kind_of(DeltaKind::Spot { axis, cos_cutoff: cutoff.cos(), cos_beam: beam.cos(), cutoff, beam }, *position, *intensity)
            }
            LightDesc::Directional { direction, irradiance } => {
                kind_of(DeltaKind::Directional { dir: direction.normalize_or(-Vec3::Y) }, Vec3::ZERO, *irradiance)
            }
            LightDesc::Environment { .. } | LightDesc::EnvironmentMap { .. } => None,
        }
    }

    /// The spot's angular falloff for a direction at `cos` to its axis: 1 inside the beam,
    /// (cutoff − θ)/(cutoff − beam) in the transition, 0 outside the cutoff.
    pub fn falloff(&self, cos: f32) -> f32 {
        match self.kind {
            DeltaKind::Spot { cos_cutoff, cos_beam, cutoff, beam, .. } => {
                if cos <= cos_cutoff {
                    0.0
                } else if cos >= cos_beam {
                    1.0
                } else {
                    ((cutoff - cos.clamp(-1.0, 1.0).acos()) / (cutoff - beam).max(1e-12)).clamp(0.0, 1.0)
                }
            }
            _ => 1.0,
        }
    }

    /// Light from this light at `p`, or `None` where it sends none (outside a spot's cone).
    pub fn incidence(&self, p: Vec3) -> Option<DeltaIncidence> {
        match self.kind {
            DeltaKind::Directional { dir } => Some(DeltaIncidence { wi: -dir, irradiance: self.intensity, dist: f32::INFINITY }),
            DeltaKind::Point | DeltaKind::Spot { .. } => {
                let d = self.position - p;
                let dist2 = d.length_squared();
                if !(dist2 > 0.0) || !dist2.is_finite() {
                    return None;
                }
                let dist = dist2.sqrt();
                let wi = d / dist;
                let f = match self.kind {
                    DeltaKind::Spot { axis, .. } => self.falloff((-wi).dot(axis)),
                    _ => 1.0,
                };
                (f > 0.0).then_some(DeltaIncidence { wi, irradiance: self.intensity * (f / dist2), dist })
            }
        }
    }

    /// Emitted power: 4π I (point), 2π I ∫ falloff(θ) sin θ dθ (spot), E π R² through the
    /// scene's bounding disc of radius `scene_radius` (directional).
    pub fn power(&self, scene_radius: f32) -> Vec3 {
        match self.kind {
            DeltaKind::Point => self.intensity * (4.0 * PI),
            DeltaKind::Spot { cutoff, .. } => {
                // ∫_0^cutoff falloff sin θ dθ by the midpoint rule (the falloff is a ramp).
                let n = 512;
                let h = cutoff / n as f32;
                let s: f32 = (0..n).map(|i| (i as f32 + 0.5) * h).map(|t| self.falloff(t.cos()) * t.sin() * h).sum();
                self.intensity * (2.0 * PI * s)
            }
            DeltaKind::Directional { .. } => self.intensity * (PI * scene_radius * scene_radius),
        }
    }

    /// A photon leaving the light: origin, unit direction and power per unit selection
    /// probability and photon count (the caller divides by both). Point: uniform on the
    /// sphere; spot: uniform in its cone, weighted by the falloff; directional: a point
    /// uniform on the disc of radius `radius` about `center` that faces the light, one
    /// radius up-light of the centre (pbrt-v4 `DistantLight::SampleLe`).
    pub fn emit(&self, u: Vec2, center: Vec3, radius: f32) -> Option<(Vec3, Vec3, Vec3)> {
        match self.kind {
            DeltaKind::Point => {
                let d = crate::sampling::uniform_sphere(u);
                Some((self.position, d, self.intensity * (4.0 * PI)))
            }
            DeltaKind::Spot { axis, cos_cutoff, .. } => {
                let cos = 1.0 - u.x * (1.0 - cos_cutoff);
                let sin = (1.0 - cos * cos).max(0.0).sqrt();
                let phi = 2.0 * PI * u.y;
                let local = Vec3::new(sin * phi.cos(), sin * phi.sin(), cos);
                let d = crate::sampling::Frame::from_normal(axis).to_world(local).normalize_or(axis);
                let solid_angle = 2.0 * PI * (1.0 - cos_cutoff);
                let f = self.falloff(cos);
                (f > 0.0).then_some((self.position, d, self.intensity * (f * solid_angle)))
            }
            DeltaKind::Directional { dir } => {
                let disc = crate::sampling::concentric_disk(u) * radius;
                let frame = crate::sampling::Frame::from_normal(dir);
                let o = center - dir * radius + frame.to_world(Vec3::new(disc.x, disc.y, 0.0));
                Some((o, dir, self.intensity * (PI * radius * radius)))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spot(cutoff: f32, beam: f32) -> DeltaLight {
        let desc = LightDesc::Spot { position: Vec3::ZERO, direction: -Vec3::Y, intensity: Vec3::ONE, cutoff_deg: cutoff, beam_width_deg: beam };
        DeltaLight::from_desc(&desc, 0).unwrap()
    }

    /// Inverse-square falloff on a plane: E(r) = I cos θ / d² with d the distance.
    #[test]
    fn point_light_falls_off_with_the_square_of_distance() {
        let l = DeltaLight::from_desc(&LightDesc::Point { position: Vec3::new(0.0, 2.0, 0.0), intensity: Vec3::splat(3.0) }, 0).unwrap();
        for x in [0.0f32, 1.0, 3.0] {
            let p = Vec3::new(x, 0.0, 0.0);
            let i = l.incidence(p).unwrap();
            let d2 = 4.0 + x * x;
            assert!((i.irradiance.x - 3.0 / d2).abs() < 1e-6, "x {x}");
            assert!((i.dist - d2.sqrt()).abs() < 1e-5 && (i.wi.length() - 1.0).abs() < 1e-6);
        }
        assert!((l.power(1.0).x - 12.0 * PI).abs() < 1e-4);
    }

    /// A spot's cone edge: full intensity inside the beam, none past the cutoff, linear in
    /// angle between; its power matches the closed form of that ramp.
    #[test]
    fn spot_cone_edge_and_power() {
        let l = spot(30.0, 20.0);
        for (deg, want) in [(0.0f32, 1.0f32), (19.9, 1.0), (25.0, 0.5), (29.9, 0.01), (30.1, 0.0), (90.0, 0.0)] {
            assert!((l.falloff(deg.to_radians().cos()) - want).abs() < 2e-3, "{deg}°: {}", l.falloff(deg.to_radians().cos()));
        }
        let p = Vec3::new(0.0, -1.0, 0.0);
        assert!((l.incidence(p).unwrap().irradiance.x - 1.0).abs() < 1e-6);
        assert!(l.incidence(Vec3::new(1.0, -1.0, 0.0)).is_none(), "45° is outside a 30° cutoff");
        // ∫ falloff sin θ dθ: ∫_0^b sin + ∫_b^c (c − θ)/(c − b) sin dθ, the second by parts
        // [(c − b) cos b − (sin c − sin b)] / (c − b).
        let (b, c) = (20f64.to_radians(), 30f64.to_radians());
        let ramp = b.cos() - (c.sin() - b.sin()) / (c - b);
        let want = 2.0 * std::f64::consts::PI * ((1.0 - b.cos()) + ramp);
        assert!((l.power(1.0).x as f64 - want).abs() < 1e-4 * want, "{} vs {want}", l.power(1.0).x);
        // The photons' mean power is the light's power.
        let mut rng = crate::sampling::Rng::new(1, crate::sampling::StreamKey::Other { purpose: 44, index: 0 });
        let n = 200_000;
        let mean: f64 = (0..n).filter_map(|_| l.emit(rng.vec2(), Vec3::ZERO, 1.0)).map(|e| e.2.x as f64).sum::<f64>() / n as f64;
        assert!((mean - want).abs() < 0.01 * want, "photon power {mean} vs {want}");
    }

    /// A directional light's photons cross the scene's bounding disc, all parallel.
    #[test]
    fn directional_photons_cover_the_bounding_disc() {
        let dir = Vec3::new(0.3, -1.0, 0.2).normalize();
        let l = DeltaLight::from_desc(&LightDesc::Directional { direction: dir, irradiance: Vec3::splat(2.0) }, 0).unwrap();
        let c = Vec3::new(1.0, 2.0, 3.0);
        let mut rng = crate::sampling::Rng::new(2, crate::sampling::StreamKey::Other { purpose: 45, index: 0 });
        for _ in 0..1000 {
            let (o, d, power) = l.emit(rng.vec2(), c, 4.0).unwrap();
            assert!((d - dir).length() < 1e-6);
            assert!(((o - c).dot(dir) + 4.0).abs() < 1e-3, "one radius up-light");
            let off_axis = (o - c) - dir * (o - c).dot(dir);
            assert!(off_axis.length() <= 4.0 + 1e-3);
            assert!((power.x - 2.0 * PI * 16.0).abs() < 1e-3);
        }
        let i = l.incidence(Vec3::ZERO).unwrap();
        assert!((i.wi + dir).length() < 1e-6 && i.irradiance == Vec3::splat(2.0) && i.dist.is_infinite());
    }
}
