//! Every light of a scene besides its emissive triangles — delta lights and an
//! environment — and the choice among all of them by emitted power (photon emission:
//! Jensen 2001 §5.1, "photons are emitted from each light in proportion to its power").
//!
//! Light ids: the area lights keep theirs (0 .. `area_lights`), delta light `i` is
//! `area_lights + i`, the environment the next one, so per-light statistics (shadow
//! photons) cover every kind. A scene with emissive triangles only has no choice to make
//! here: photon emission then draws exactly the numbers it drew before other lights
//! existed.
use glam::Vec3;

use super::delta_light::DeltaLight;
use super::environment::Environment;
use super::luminance;
use crate::scene::LightDesc;

/// One light source as the emission choice sees it.
#[derive(Clone, Copy, Debug)]
pub enum Source<'a> {
    /// All the emissive triangles together (the triangle is chosen by [`super::Lights`]).
    Area,
    Delta(&'a DeltaLight),
    Environment(&'a Environment),
}

/// The delta lights and environment of a scene, with the power-proportional choice over
/// them and the area lights.
#[derive(Clone, Debug, Default)]
pub struct LightSources {
    pub deltas: Vec<DeltaLight>,
    pub environment: Option<Environment>,
    /// The scene's bounding sphere: photons from lights at infinity (directional,
    /// environment) are emitted from a disc of this radius facing the scene
    /// (pbrt-v4 §12.4–12.5).
    pub center: Vec3,
    pub radius: f32,
    /// Number of area light ids (the first delta light's id).
    pub area_lights: usize,
    /// Cumulative choice probabilities over [area, deltas.., environment] (entries for
    /// absent kinds are repeated, so they have probability 0); empty when there is no
    /// light but the area lights.
    cdf: Vec<f32>,
}

impl LightSources {
    /// The non-triangle lights of `lights` (descriptions), for a scene whose geometry fits
    /// in the sphere (`center`, `radius`) and whose area lights emit `area_power` in
    /// `area_lights` groups.
    pub fn build(lights: &[LightDesc], center: Vec3, radius: f32, area_power: Vec3, area_lights: usize) -> LightSources {
        let radius = if radius.is_finite() && radius > 0.0 { radius } else { 1.0 };
        let mut deltas = Vec::new();
        let mut environment: Option<Environment> = None;
        for l in lights {
            if let Some(d) = DeltaLight::from_desc(l, (area_lights + deltas.len()) as u16) {
                deltas.push(d);
            } else if environment.is_none() {
                environment = Environment::from_desc(l);
            }
        }
        let mut s = LightSources { deltas, environment, center, radius, area_lights, cdf: Vec::new() };
        if s.deltas.is_empty() && s.environment.is_none() {
            return s;
        }
        let mut weights = vec![luminance(area_power).max(0.0)];
        weights.extend(s.deltas.iter().map(|d| luminance(d.power(radius)).max(0.0)));
        weights.push(s.environment.as_ref().map_or(0.0, |e| luminance(e.power(radius)).max(0.0)));
        let total: f64 = weights.iter().map(|&w| w as f64).sum();
        if !(total > 0.0) || !total.is_finite() {
            return s;
        }
        let mut acc = 0.0f64;
        s.cdf = weights
            .iter()
            .map(|&w| {
                acc += w as f64;
                (acc / total) as f32
            })
            .collect();
        if let Some(last) = s.cdf.last_mut() {
            *last = 1.0;
        }
        s
    }

    /// Only emissive triangles light the scene.
    pub fn area_only(&self) -> bool {
        self.deltas.is_empty() && self.environment.is_none()
    }

    /// Whether any light but the area lights emits (a mixed choice is made).
    pub fn has_choice(&self) -> bool {
        !self.cdf.is_empty()
    }

    /// The environment's id.
    pub fn environment_id(&self) -> u16 {
        (self.area_lights + self.deltas.len()) as u16
    }

    /// Number of light ids of every kind.
    pub fn count(&self) -> usize {
        self.area_lights + self.deltas.len() + self.environment.is_some() as usize
    }

    /// A source chosen by power with `u`, and its probability (> 0). `None` when nothing
    /// but area lights exist (the caller chooses among triangles) or nothing emits.
    pub fn choose(&self, u: f32) -> Option<(Source<'_>, f32)> {
        let i = self.cdf.partition_point(|&c| c <= u).min(self.cdf.len().checked_sub(1)?);
        let lo = if i == 0 { 0.0 } else { self.cdf[i - 1] };
        let p = self.cdf[i] - lo;
        if !(p > 0.0) {
            return None;
        }
        let source = if i == 0 {
            Source::Area
        } else if let Some(d) = self.deltas.get(i - 1) {
            Source::Delta(d)
        } else {
            Source::Environment(self.environment.as_ref()?)
        };
        Some((source, p))
    }

    /// Probability that [`Self::choose`] picks the area lights (1 when they are alone).
    pub fn area_probability(&self) -> f32 {
        self.cdf.first().copied().unwrap_or(1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn choice_is_proportional_to_power() {
        let lights = [LightDesc::Point { position: Vec3::ZERO, intensity: Vec3::ONE }, LightDesc::Environment { radiance: Vec3::splat(0.5) }];
        let area = Vec3::splat(4.0 * std::f32::consts::PI);
        let s = LightSources::build(&lights, Vec3::ZERO, 1.0, area, 1);
        // Point: 4π; environment: π r² · 4π · 0.5 = 2π²; area: 4π.
        let (pa, pp, pe) = (4.0 * std::f32::consts::PI, 4.0 * std::f32::consts::PI, 2.0 * std::f32::consts::PI.powi(2));
        let total = pa + pp + pe;
        let m = 100_000;
        let mut counts = [0usize; 3];
        for i in 0..m {
            let (src, p) = s.choose((i as f32 + 0.5) / m as f32).unwrap();
            let k = match src {
                Source::Area => 0,
                Source::Delta(d) => {
                    assert_eq!(d.light_id, 1);
                    1
                }
                Source::Environment(_) => 2,
            };
            let want = [pa, pp, pe][k] / total;
            assert!((p - want).abs() < 1e-5, "{p} vs {want}");
            counts[k] += 1;
        }
        for (k, want) in [pa, pp, pe].iter().enumerate() {
            let got = counts[k] as f32 / m as f32;
            assert!((got - want / total).abs() < 1e-3, "{k}: {got}");
        }
        assert_eq!(s.environment_id(), 2);
        assert_eq!(s.count(), 3);
    }

    #[test]
    fn area_lights_alone_make_no_choice() {
        let s = LightSources::build(&[], Vec3::ZERO, 1.0, Vec3::ONE, 2);
        assert!(s.area_only() && !s.has_choice());
        assert!(s.choose(0.3).is_none());
        assert_eq!(s.area_probability(), 1.0);
    }
}
