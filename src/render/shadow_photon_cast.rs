//! Shadow-photon spawning (Jensen & Christensen 1995; seed §3.2): the global photon
//! pass's light rays are followed past their first hit, and every later surface they
//! cross gets a zero-power *shadow photon* carrying the id of its light. The first hit
//! is the direct photon; the `full` shadow test needs those too, so when the global map
//! does not keep them (`photons.store_direct = false`) they are stored here, for the
//! shadow test's map only.
//!
//! The `shadow_photons` variants differ only in how they find the surfaces along a light
//! ray ([`HitsAlongRay`]); this module casts and stores. Every variant re-emits photon `i`
//! from its own random stream (the stream of the global pass, `StreamKey::Photon { map:
//! 0, .. }`), so they follow exactly the light rays whose first hits are the global
//! map's direct photons, whatever the thread count.

use bevy_ecs::prelude::*;
use glam::Vec3;

use crate::ecs::{Counters, Direct, GlobalPass, LightId, MemoryUsage, Photon, PlanContext, RayCounters, RunSettings, SceneRes, ShadowPhoton, StageErrors};
use crate::geometry::{Hit, Ray};
use crate::render::photon_trace::emit;
use crate::render::shadow_classify::{ShadowPhotonsCast, ShadowTest};
use crate::sampling::{Rng, StreamKey};
use crate::scene::Scene;

/// Surfaces a light ray may cross before the rest are ignored (a guard against
/// pathological geometry; the shipped scenes stay far below it).
pub const MAX_HITS_PER_RAY: usize = 64;

/// How a variant finds the surfaces along a light ray: fills `out` with the hits in order
/// of distance, the first being the direct photon's. Counts its BVH traversals (shadow
/// photon rays) in `c.secondary_rays` and their nodes in `c.bvh_nodes_visited`.
pub trait HitsAlongRay: Send + Sync {
    fn hits(&self, scene: &Scene, ray: &Ray, c: &mut RayCounters, out: &mut Vec<Hit>);
}

/// A photon this stage stores.
#[derive(Clone, Copy, Debug)]
pub struct Stored {
    pub photon: Photon,
    pub light: u16,
    /// The first hit (a direct photon, stored only for the `full` test).
    pub direct: bool,
}

/// Why a `shadow_photons` variant has nothing to do, if it has not: asked of the chosen
/// photon, shadow-test and shading variants' capabilities.
pub fn skip_reason(ctx: &PlanContext) -> Option<String> {
    if ctx.is_skipped("photons") {
        return Some("no photons are cast (the photons stage is left out)".into());
    }
    let photons = ctx.caps("photons");
    if photons.stores_shadow_photons {
        return Some(format!("photons variant `{}` already stores shadow photons while it casts", ctx.name_of("photons")));
    }
    if !photons.global_light_rays {
        return Some(format!("photons variant `{}` casts no global pass whose light rays shadow photons could follow", ctx.name_of("photons")));
    }
    if !ctx.caps("shadow_test").reads_shadow_photons {
        return Some(format!("shadow_test `{}` reads no shadow photons", ctx.name_of("shadow_test")));
    }
    if !ctx.scene.features.has_occluder {
        return Some("no surface can shadow another (every face bounds the scene's convex hull): no shadow photons to cast".into());
    }
    if !ctx.caps("shade").consults_shadow_test {
        return Some(format!("shade variant `{}` does not consult the shadow test", ctx.name_of("shade")));
    }
    None
}

/// Follows every light ray of the global pass and returns what to store, in photon order.
pub fn cast(scene: &Scene, seed: u64, n: u64, keep_direct: bool, method: &dyn HitsAlongRay) -> (Vec<Stored>, RayCounters) {
    use rayon::prelude::*;
    const CHUNK: u64 = 8192;
    let parts: Vec<(Vec<Stored>, RayCounters)> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|ci| {
            let _span = tracing::info_span!("photon_chunk", map = "shadow", chunk = ci).entered();
            let mut out = Vec::new();
            let mut hits = Vec::with_capacity(8);
            let mut c = RayCounters::default();
            for i in ci * CHUNK..((ci + 1) * CHUNK).min(n) {
                let mut rng = Rng::new(seed, StreamKey::Photon { map: 0, pass: 0, index: i });
                let Some(e) = emit(scene, n, &mut rng) else { continue };
                method.hits(scene, &e.ray, &mut c, &mut hits);
                for (k, h) in hits.iter().enumerate() {
                    if !scene.bsdf(h).has_diffuse() {
                        continue; // only diffuse points are shaded with shadow rays
                    }
                    let direct = k == 0;
                    if direct && !keep_direct {
                        continue;
                    }
                    let power = if direct { e.power } else { Vec3::ZERO };
                    let photon = Photon { position: h.p, direction: e.ray.d, power, normal: h.ng, bounce: 0 };
                    out.push(Stored { photon, light: e.light, direct });
                }
            }
            (out, c)
        })
        .collect();
    crate::ecs::rows::concat_parts(parts)
}

/// The stage's system for a variant: casts, spawns `ShadowPhoton` (and, for `full`
/// without `store_direct`, `Direct`) entities, and records the counts.
pub fn run(world: &mut World, method: &dyn HitsAlongRay) {
    let scene = world.resource::<SceneRes>().0.clone();
    let settings = world.resource::<RunSettings>().clone();
    let Some(photons) = world.get_resource::<GlobalPass>().copied() else {
        world.resource_mut::<StageErrors>().0.push("shadow photons need a photons stage that casts a global pass".into());
        return;
    };
    let full = world.get_resource::<ShadowTest>().is_some_and(|t| t.needs_direct_photons());
    let keep_direct = full && !photons.store_direct;
    let (stored, c) = cast(&scene, settings.seed, photons.count, keep_direct, method);
    let (direct, shadow): (Vec<Stored>, Vec<Stored>) = stored.into_iter().partition(|s| s.direct);
    world.spawn_batch(shadow.iter().map(|s| (s.photon, ShadowPhoton, LightId(s.light))).collect::<Vec<_>>());
    world.spawn_batch(direct.iter().map(|s| (s.photon, Direct, LightId(s.light))).collect::<Vec<_>>());
    world.insert_resource(ShadowPhotonsCast);
    let entity_bytes = crate::render::photon_store::ENTITY_COMPONENT_BYTES;
    world.resource_mut::<MemoryUsage>().set("shadow_photon_entities", ((shadow.len() + direct.len()) * entity_bytes) as u64);
    crate::render::photon_store::drain_photon_entities(world);
    let mut counters = world.resource_mut::<Counters>();
    counters.add("shadow_photons_stored", shadow.len() as u64);
    counters.add("shadow_test_direct_photons_stored", direct.len() as u64);
    counters.add("shadow_photon_bvh_traversals", c.secondary_rays);
    counters.add("shadow_photon_bvh_nodes_visited", c.bvh_nodes_visited);
    counters.add("shadow_photon_prim_tests", c.prim_tests);
}
