//! Visibility-free photon casting with antiphotons (after Dachsbacher et al. 2007,
//! "Implicit Visibility and Antiradiance for Interactive Global Illumination"; the seed
//! paper's §3.5, planned and never built).
//!
//! A light ray is intersected with every surface it crosses (the BVH's `all_hits`: every
//! leaf the ray reaches is tested on its own, with no closest-hit pruning). Every diffuse
//! surface crossed receives a photon of +Φ, and every one but the first also an antiphoton
//! of −Φ, so light that "went through" an occluder cancels exactly, and each surface's
//! deposits are independent of the others. The first hit is found by sorting the hits of
//! this one ray (no global visibility query). Paths continue from the first hit only (the
//! other continuations would cancel exactly and are not traced).
use super::photon_trace::{Emission, Landing, emit};
use crate::ecs::RayCounters;
use crate::geometry::{Hit, TraversalStats};
use crate::sampling::Rng;
use crate::scene::Scene;

/// A deposit: a landing (an antiphoton has negative power) and whether it lies behind the
/// ray's first hit. Both the +Φ and the −Φ deposit behind the first hit are shadow
/// photons for the shadow test: together they say "this light is blocked here".
pub type Deposit = (Landing, bool);

/// Traces one photon path, depositing photons and antiphotons through `store`.
pub fn trace_antiphoton(
    scene: &Scene,
    emission: Emission,
    store_direct: bool,
    max_bounces: u32,
    hits: &mut Vec<Hit>,
    rng: &mut Rng,
    c: &mut RayCounters,
    store: &mut impl FnMut(Deposit),
) {
    let Emission { mut ray, mut power, light } = emission;
    let mut specular_path = true;
    for bounce in 0..=max_bounces {
        let mut st = TraversalStats::default();
        scene.bvh.all_hits(&ray, f32::INFINITY, &mut st, hits);
        c.secondary_rays += 1;
        c.bvh_nodes_visited += st.nodes_visited;
        c.prim_tests += st.prim_tests;
        let Some(first) = hits.first().copied() else { return };
        let keep = bounce > 0 || store_direct;
        if keep {
            for (i, h) in hits.iter().enumerate() {
                if !scene.bsdf(h).has_diffuse() {
                    continue;
                }
                let landing = Landing { position: h.p, direction: ray.d, power, normal: h.ng, bounce: bounce.min(255) as u8, light, specular_path };
                store((landing, i > 0));
                if i > 0 {
                    store((Landing { power: -power, ..landing }, true));
                }
            }
        } else {
            // Direct photons are not stored (`store_direct: false`, the `no_direct` shadow
            // test's memory saving), but where the light ray is blocked is still the shadow
            // information: one antiphoton per diffuse surface behind the first hit, which
            // the casting system keeps as a shadow photon only (not in the global map).
            for h in hits.iter().skip(1).filter(|h| scene.bsdf(h).has_diffuse()) {
                store((Landing { position: h.p, direction: ray.d, power: -power, normal: h.ng, bounce: 0, light, specular_path }, true));
            }
        }
        if bounce == max_bounces {
            return;
        }
        // Continue from the first hit with the same Russian roulette as standard casting.
        let h = first;
        let bsdf = scene.bsdf(&h);
        let Some(scatter) = super::photon_trace::roulette_scatter(bsdf, h.ng, -ray.d, power, rng) else { return };
        if scatter.diffuse {
            specular_path = false;
        }
        power *= scatter.scale;
        if !(power.max_element() > 0.0) || !power.is_finite() {
            return;
        }
        ray = scatter.ray_from(&h);
    }
}

/// Casts `n` photons with antiphotons in parallel (photon `i` has its own random stream;
/// deposits come back in photon order, independent of the thread count).
pub fn cast_antiphoton_pass(scene: &Scene, seed: u64, n: u64, store_direct: bool, max_bounces: u32) -> (Vec<Deposit>, RayCounters) {
    use rayon::prelude::*;
    const CHUNK: u64 = 8192;
    let parts: Vec<(Vec<Deposit>, RayCounters)> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|ci| {
            let _span = tracing::info_span!("antiphoton_chunk", chunk = ci).entered();
            let (mut out, mut c, mut hits) = (Vec::with_capacity(CHUNK as usize * 3), RayCounters::default(), Vec::with_capacity(16));
            for i in ci * CHUNK..((ci + 1) * CHUNK).min(n) {
                // The same streams as standard casting's global pass, so the two variants
                // emit the very same light rays.
                let mut rng = Rng::new(seed, crate::sampling::StreamKey::Photon { map: 0, pass: 0, index: i });
                if let Some(e) = emit(scene, n, &mut rng) {
                    trace_antiphoton(scene, e, store_direct, max_bounces, &mut hits, &mut rng, &mut c, &mut |d| out.push(d));
                }
            }
            (out, c)
        })
        .collect();
    crate::ecs::rows::concat_parts(parts)
}
