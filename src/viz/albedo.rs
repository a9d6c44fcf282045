//! The `albedo` debug picture: the diffuse reflectance each pixel sees, followed through
//! mirrors and glossy lobes (Σ over the specular chain of throughput × k_d), from the
//! camera hits the run traced.
//!
//! Two uses. It is the albedo buffer denoisers and AOV-based comparisons want. And it
//! prices an ambient term: a Whitted-style ray tracer such as the seed's adds
//! `k_a · k_d` at every shading point it visits along the mirror chain, so the image it
//! makes is the true one plus `k_a · albedo` (plus its other errors). The RMS of
//! `0.1 · albedo` is therefore the error the seed's 0.1 ambient term alone adds to an
//! otherwise perfect image; the run's notes give it beside the run's own RMSE.
use glam::Vec3;
use rayon::prelude::*;

use crate::film::Film;
use crate::geometry::{Hit, Ray};
use crate::render::specular::specular_bounce;
use crate::sampling::{Rng, StreamKey};
use crate::scene::Scene;

/// Mirror/glossy bounces followed (as the shaders' default `max_depth`).
const MAX_DEPTH: u32 = 16;

/// The seed's ambient coefficient (its paper's ray tracer, inherited from a class
/// assignment: `ambient = 0.1 · k_d`).
pub const SEED_AMBIENT: f32 = 0.1;

/// `StreamKey::Other` purpose of the glossy-lobe samples along the chain.
const ALBEDO_STREAM: u64 = 0xa1bed0;

/// Albedo per pixel (row-major), from each pixel's camera ray and first hit.
pub fn albedo_film(scene: &Scene, hits: &[(Ray, Option<Hit>)], width: u32, height: u32, seed: u64) -> Film {
    let pixels: Vec<Vec3> = hits
        .par_iter()
        .enumerate()
        .map(|(i, (ray, hit))| {
            // Its own stream: the picture never shifts the render's random numbers.
            let mut rng = Rng::new(seed, StreamKey::Other { purpose: ALBEDO_STREAM, index: i as u64 });
            chain_albedo(scene, *ray, *hit, &mut rng)
        })
        .collect();
    Film { width, height, pixels }
}

/// Σ β_i · k_d,i along the specular chain that starts with `ray` hitting `hit`.
fn chain_albedo(scene: &Scene, mut ray: Ray, mut hit: Option<Hit>, rng: &mut Rng) -> Vec3 {
    let (mut a, mut beta) = (Vec3::ZERO, Vec3::ONE);
    for depth in 0..=MAX_DEPTH {
        let Some(h) = hit else { break };
        let bsdf = scene.bsdf(&h);
        a += beta * bsdf.kd;
        if !bsdf.has_specular() || depth == MAX_DEPTH {
            break;
        }
        let Some(next) = specular_bounce(&ray, &h, &bsdf, &mut beta, rng) else { break };
        ray = next;
        hit = scene.bvh.closest_hit(&ray, f32::INFINITY, &mut Default::default());
    }
    if a.is_finite() { a } else { Vec3::ZERO }
}

/// RMS over pixels and channels of `k · albedo`: the RMSE that adding an ambient term
/// `k · k_d` to a perfect image gives (the same sum as `metrics::error::compare`).
pub fn ambient_rmse(albedo: &Film, k: f32) -> f64 {
    let n = (albedo.pixels.len() * 3).max(1) as f64;
    let s: f64 = albedo.pixels.iter().map(|p| (0..3).map(|c| (k as f64 * p[c] as f64).powi(2)).sum::<f64>()).sum();
    (s / n).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::error::compare;

    /// The ambient RMSE is exactly the RMSE of reference + k·albedo against the reference.
    #[test]
    fn ambient_rmse_is_the_error_an_ambient_term_adds() {
        let mut albedo = Film::new(3, 2);
        let mut reference = Film::new(3, 2);
        for (i, (a, r)) in albedo.pixels.iter_mut().zip(&mut reference.pixels).enumerate() {
            *a = Vec3::new(0.1 * i as f32, 0.8, 0.05 * (i * i) as f32);
            *r = Vec3::new(0.3, 0.01 * i as f32, 2.0);
        }
        let mut with_ambient = reference.clone();
        for (p, a) in with_ambient.pixels.iter_mut().zip(&albedo.pixels) {
            *p += SEED_AMBIENT * *a;
        }
        let m = compare(&with_ambient, &reference).unwrap();
        assert!((ambient_rmse(&albedo, SEED_AMBIENT) - m.rmse).abs() < 1e-6, "{} vs {}", ambient_rmse(&albedo, SEED_AMBIENT), m.rmse);
        assert_eq!(ambient_rmse(&Film::new(0, 0), 0.1), 0.0);
    }
}
