//! Caustic photons emitted toward the specular objects only: Jensen's projection maps
//! (Jensen 1996, "Global illumination using photon maps", §3.1; Jensen 2001 §5.1.4),
//! with the map replaced by bounding spheres of the specular geometry.
//!
//! Why: the caustic map only keeps L S+ D paths, so every caustic photon whose first hit
//! is diffuse is traced and thrown away. On the seed's reflective ring 516 of 50,000
//! cosine-emitted caustic photons reached the ring; the rest cost their rays and left
//! the caustic map so sparse that its gather radius blurred the caustic.
//!
//! Sampling: from the light point x, each target sphere i (centre c, radius r) subtends a
//! cone of solid angle Ω_i = 2π(1 − cos θ_i), sin θ_i = r / |c − x| (the whole sphere of
//! directions, 4π, when x is inside it). A target is picked with probability Ω_i / ΣΩ and a
//! direction uniformly inside its cone, so the direction's pdf is the mixture
//! p(ω) = Σ_i (Ω_i/ΣΩ)·[ω ∈ cone_i]/Ω_i = m(ω) / ΣΩ, with m(ω) the number of cones that
//! hold ω. The photon then carries Φ = L_e · A · cos θ / (p_sel · n · p(ω)) (cosine
//! emission has p = cos θ/π, which gives the usual L_e·π·A/(p_sel·n)); directions below
//! the emitter are dropped. Every direction whose first hit is specular lies in some
//! cone, so the caustic map's expected power is exactly that of cosine emission: only
//! its variance and cost change.

use glam::Vec3;
use std::f32::consts::PI;

use crate::geometry::{Ray, Shape, offset_ray_origin, shapes::bounds};
use crate::material::delta_light::DeltaKind;
use crate::material::light_sources::Source;
use crate::render::photon_trace::Emission;
use crate::sampling::{Frame, Rng};
use crate::scene::Scene;

/// At most this many target spheres: specular geometry beyond it is grouped (each
/// sphere bounds one group), so an emission tests a bounded number of cones.
pub const MAX_TARGETS: usize = 16;

/// Bounding spheres of a scene's specular primitives.
#[derive(Clone, Debug, Default)]
pub struct ProjectionMap {
    pub spheres: Vec<(Vec3, f32)>,
}

impl ProjectionMap {
    /// Spheres around the primitives with a specular lobe (mirror or glossy), grouped
    /// into at most [`MAX_TARGETS`] by median splits of their box centres.
    pub fn new(scene: &Scene) -> ProjectionMap {
        let boxes: Vec<(Vec3, Vec3)> = scene
            .bvh
            .prims()
            .iter()
            .filter(|p| scene.materials.get(p.material as usize).is_some_and(crate::scene::build::is_specular))
            .map(|p| match p.shape {
                Shape::Sphere { center, radius } => (center - Vec3::splat(radius.abs()), center + Vec3::splat(radius.abs())),
                _ => {
                    let b = bounds(&p.shape);
                    (b.min, b.max)
                }
            })
            .filter(|(lo, hi)| lo.is_finite() && hi.is_finite())
            .collect();
        ProjectionMap::from_boxes(boxes)
    }

    /// Groups boxes into at most [`MAX_TARGETS`] bounding spheres.
    pub fn from_boxes(mut boxes: Vec<(Vec3, Vec3)>) -> ProjectionMap {
        let mut groups: Vec<&mut [(Vec3, Vec3)]> = vec![&mut boxes[..]];
        // Split the largest group at the median of its centres along their longest axis.
        while groups.len() < MAX_TARGETS {
            let Some((gi, _)) = groups.iter().enumerate().filter(|(_, g)| g.len() > 1).max_by_key(|(_, g)| g.len()) else { break };
            let g = groups.swap_remove(gi);
            let (lo, hi) = g.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), b| {
                let c = (b.0 + b.1) * 0.5;
                (lo.min(c), hi.max(c))
            });
            let axis = (hi - lo).max_position();
            let mid = g.len() / 2;
            g.select_nth_unstable_by(mid, |a, b| (a.0[axis] + a.1[axis]).total_cmp(&(b.0[axis] + b.1[axis])));
            let (a, b) = g.split_at_mut(mid);
            groups.push(a);
            groups.push(b);
        }
        let spheres = groups
            .iter()
            .filter(|g| !g.is_empty())
            .map(|g| {
                let (lo, hi) = g.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), b| (lo.min(b.0), hi.max(b.1)));
                let c = (lo + hi) * 0.5;
                // A little slack so that rounding never leaves a surface point outside.
                (c, (hi - c).length() * (1.0 + 1e-4) + f32::MIN_POSITIVE)
            })
            .collect();
        ProjectionMap { spheres }
    }

    pub fn is_empty(&self) -> bool {
        self.spheres.is_empty()
    }

    /// Emits caustic photon `i` of `n` toward the targets (see the module docs): the light
    /// and point from [`emission_point`](crate::render::photon_trace::emission_point) as
    /// for cosine emission, the direction from the
    /// cone mixture. `None` when no target is visible from the point's front side.
    ///
    /// With other lights than triangles, the light is chosen by power first; a point or
    /// spot light aims at the targets from its position too (Φ = I·falloff / (p·n·p(ω))),
    /// while directional lights and the environment, whose photons start on a disc
    /// outside the scene, emit as for the global map (the same expected caustic map, with
    /// more photons spent).
    pub fn emit(&self, scene: &Scene, n: u64, rng: &mut Rng) -> Option<Emission> {
        let mut count = n as f32;
        if scene.sources.has_choice() {
            let (source, p) = scene.sources.choose(rng.f32())?;
            count *= p;
            match source {
                Source::Area => {}
                Source::Delta(d) if !matches!(d.kind, DeltaKind::Directional { .. }) => {
                    let (u_pick, u_dir) = (rng.f32(), rng.vec2());
                    let (dir, pdf) = self.sample_direction(d.position, u_pick, u_dir)?;
                    let f = match d.kind {
                        DeltaKind::Spot { axis, .. } => d.falloff(dir.dot(axis)),
                        _ => 1.0,
                    };
                    let power = d.intensity * (f / (count * pdf));
                    return (power.is_finite() && power.max_element() > 0.0).then(|| Emission { ray: Ray::new(d.position, dir), power, light: d.light_id });
                }
                other => return crate::render::photon_trace::emit_source(scene, other, count, rng),
            }
        }
        let (t, x, p_sel) = crate::render::photon_trace::emission_point(scene, rng)?;
        let (u_pick, u_dir) = (rng.f32(), rng.vec2());
        let (d, pdf) = self.sample_direction(x, u_pick, u_dir)?;
        let cos = d.dot(t.n);
        if !(cos > 0.0) {
            return None;
        }
        let power = t.le * (t.area * cos / (p_sel * count * pdf));
        power.is_finite().then(|| Emission { ray: Ray::new(offset_ray_origin(x, t.n), d), power, light: t.light_id })
    }

    /// A direction from `x` toward one of the targets and its pdf (per steradian).
    pub fn sample_direction(&self, x: Vec3, u_pick: f32, u_dir: glam::Vec2) -> Option<(Vec3, f32)> {
        let mut cones = [(Vec3::ZERO, 0.0f32, 0.0f32); MAX_TARGETS];
        let mut total = 0.0f32;
        for (k, &(c, r)) in self.spheres.iter().enumerate().take(MAX_TARGETS) {
            cones[k] = cone(x, c, r);
            total += cones[k].2;
        }
        if !(total > 0.0) || !total.is_finite() {
            return None;
        }
        let count = self.spheres.len().min(MAX_TARGETS);
        let mut pick = count - 1;
        let mut acc = 0.0;
        for (k, cone) in cones[..count].iter().enumerate() {
            acc += cone.2;
            if u_pick * total < acc {
                pick = k;
                break;
            }
        }
        let (axis, _, omega) = cones[pick];
        // Uniform in the cone: cos θ uniform in [cos θ_max, 1].
        let cos_t = 1.0 - u_dir.x * (omega / (2.0 * PI));
        let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
        let phi = 2.0 * PI * u_dir.y;
        let d = Frame::from_normal(axis).to_world(Vec3::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t)).normalize_or(axis);
        // m(ω): the picked cone holds ω by construction (rounding must not drop it).
        let m = 1 + cones[..count].iter().enumerate().filter(|&(k, c)| k != pick && c.2 > 0.0 && d.dot(c.0) >= c.1).count();
        Some((d, m as f32 / total))
    }
}

/// The cone of directions from `x` to the sphere (c, r): (axis, cos θ_max, solid angle).
/// The whole sphere of directions when `x` is inside; nothing for a degenerate sphere.
fn cone(x: Vec3, c: Vec3, r: f32) -> (Vec3, f32, f32) {
    let v = c - x;
    let d2 = v.length_squared();
    if !(r > 0.0) || !d2.is_finite() {
        return (Vec3::Z, 1.0, 0.0);
    }
    if d2 <= r * r {
        return (Vec3::Z, -1.0, 4.0 * PI);
    }
    let sin2 = (r * r / d2).min(1.0);
    let cos_max = (1.0 - sin2).max(0.0).sqrt();
    // 1 − cos θ = sin²θ / (1 + cos θ): no cancellation for small, far targets.
    let one_minus_cos = sin2 / (1.0 + cos_max);
    (v / d2.sqrt(), cos_max, 2.0 * PI * one_minus_cos)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::{StreamKey, cosine_hemisphere};

    /// Does the ray from x along the unit d hit any of the spheres (radii × `slack`)?
    fn hits(spheres: &[(Vec3, f32)], x: Vec3, d: Vec3, slack: f32) -> bool {
        spheres.iter().any(|&(c, r)| {
            let (v, r) = (c - x, r * slack);
            let t = v.dot(d);
            (t > 0.0 && v.length_squared() - t * t <= r * r) || v.length_squared() <= r * r
        })
    }

    /// The cosine-weighted fraction of the hemisphere above x whose rays hit a target
    /// is the same estimated by cosine sampling and by the cone mixture weighted by
    /// (cos θ/π)/p(ω): the projection changes variance, not expectation.
    #[test]
    fn cone_mixture_is_unbiased_for_directions_that_hit_a_target() {
        let map = ProjectionMap { spheres: vec![(Vec3::new(0.3, 0.1, 1.0), 0.4), (Vec3::new(0.5, 0.0, 1.2), 0.3), (Vec3::new(-2.0, 0.0, 0.5), 0.2)] };
        let x = Vec3::ZERO;
        let frame = Frame::from_normal(Vec3::Z);
        let n = 400_000;
        let mut rng = Rng::new(3, StreamKey::Other { purpose: 77, index: 0 });
        let (mut cos_est, mut proj_est, mut proj_sq) = (0.0f64, 0.0f64, 0.0f64);
        for _ in 0..n {
            let d = frame.to_world(cosine_hemisphere(rng.vec2()));
            cos_est += hits(&map.spheres, x, d, 1.0) as u32 as f64;
            let (d, pdf) = map.sample_direction(x, rng.f32(), rng.vec2()).unwrap();
            assert!(pdf > 0.0 && pdf.is_finite() && (d.length() - 1.0).abs() < 1e-4);
            let w = if d.z > 0.0 { (d.z / PI / pdf) as f64 } else { 0.0 };
            assert!(hits(&map.spheres, x, d, 1.0 + 1e-3), "a sampled direction misses every target");
            proj_est += w;
            proj_sq += w * w;
        }
        let (a, b) = (cos_est / n as f64, proj_est / n as f64);
        let sigma = ((a * (1.0 - a)) / n as f64 + (proj_sq / n as f64 - b * b) / n as f64).sqrt();
        assert!(a > 0.05, "targets cover {a} of the cosine hemisphere");
        assert!((a - b).abs() < 4.0 * sigma, "cosine {a} vs projected {b} (σ {sigma})");
    }

    #[test]
    fn groups_many_boxes_into_bounded_spheres_that_contain_them() {
        let boxes: Vec<(Vec3, Vec3)> = (0..1000)
            .map(|i| {
                let c = Vec3::new((i % 10) as f32, ((i / 10) % 10) as f32, (i / 100) as f32);
                (c - 0.1, c + 0.1)
            })
            .collect();
        let map = ProjectionMap::from_boxes(boxes.clone());
        assert_eq!(map.spheres.len(), MAX_TARGETS);
        for (lo, hi) in boxes {
            for corner in [lo, hi] {
                assert!(map.spheres.iter().any(|&(c, r)| c.distance(corner) <= r), "{corner} outside every sphere");
            }
        }
        assert!(ProjectionMap::from_boxes(Vec::new()).is_empty());
        // Inside a sphere: the whole sphere of directions, pdf 1/(4π) for one target.
        let one = ProjectionMap { spheres: vec![(Vec3::ZERO, 1.0)] };
        let (_, pdf) = one.sample_direction(Vec3::new(0.2, 0.0, 0.0), 0.5, glam::Vec2::new(0.3, 0.7)).unwrap();
        assert!((pdf - 1.0 / (4.0 * PI)).abs() < 1e-6);
        // A far, tiny target: finite positive pdf, the direction toward it.
        let far = ProjectionMap { spheres: vec![(Vec3::new(0.0, 0.0, 1e6), 1e-3)] };
        let (d, pdf) = far.sample_direction(Vec3::ZERO, 0.5, glam::Vec2::new(0.5, 0.5)).unwrap();
        assert!(pdf.is_finite() && pdf > 1e12 && d.z > 0.999_999);
    }
}
