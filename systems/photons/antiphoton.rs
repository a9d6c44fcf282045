//! `antiphoton`: visibility-free photon casting with negative photons (Dachsbacher et al.
//! 2007's antiradiance applied to photon maps; the seed's §3.5 idea). Every surface a light
//! ray crosses gets +Φ, every one after the first also −Φ; see
//! `crate::render::antiphoton_trace`. Antiphotons are `Photon` entities with negative
//! power and the `ShadowPhoton` marker (an antiphoton is a shadow photon with power).
//! The caustic map, if any, is cast the standard way (its paths need the first hit only).
//! With a `shadow_test` on, the deposits behind first hits serve as its shadow photons,
//! so no separate shadow-photon pass is needed (the seed's "natural extension").
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ecs::{
    Capabilities, Caustic, CausticPath, Counters, Direct, Global, LightId, Photon, PlanContext, RunSettings, SceneRes, ShadowPhoton, StageErrors, StageSystem, SuiteBudget,
};
use crate::render::photon_casting;
use crate::render::antiphoton_trace::{Deposit, cast_antiphoton_pass};
use crate::render::photon_trace::{PassKind, cast_pass};

#[derive(Clone, Debug, Serialize, Deserialize, Resource)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Light rays for the global map (each may deposit several photons and antiphotons).
    pub count: u64,
    /// Photons for the caustic map (standard casting; 0 = none).
    pub caustic_count: u64,
    pub max_bounces: u32,
    pub store_direct: bool,
    /// Caustic photons toward the specular objects only (projection maps,
    /// `render::projection_map`).
    pub caustic_projection: bool,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            count: photon_casting::DEFAULT_GLOBAL_PHOTONS,
            caustic_count: photon_casting::DEFAULT_CAUSTIC_PHOTONS,
            max_bounces: photon_casting::DEFAULT_MAX_BOUNCES,
            store_direct: true,
            caustic_projection: true,
        }
    }
}

impl Params {
    /// The caustic pass these parameters ask for (cast the standard way).
    fn caustic_pass(&self) -> PassKind {
        if self.caustic_projection { PassKind::CausticProjected } else { PassKind::Caustic }
    }
}

impl StageSystem for Params {
    fn capabilities(&self, _scene: &crate::scene::Scene) -> Capabilities {
        Capabilities { stores_shadow_photons: true, ..Default::default() }
    }
    fn skip_reason(&self, ctx: &PlanContext) -> Option<String> {
        photon_casting::skip_reason(ctx)
    }
    fn partial_skips(&self, ctx: &PlanContext) -> Vec<(String, String)> {
        photon_casting::partial_skips(self.caustic_count, ctx)
    }
    fn set_budget(&mut self, budget: &SuiteBudget) {
        (self.count, self.caustic_count) = (budget.photons, budget.caustic_photons);
    }
    fn install(&self, world: &mut World, schedule: &mut Schedule) {
        let mut p = self.clone();
        if !world.resource::<SceneRes>().0.features.caustic_reachable {
            p.caustic_count = 0;
        }
        world.insert_resource(p);
        schedule.add_systems(cast_antiphotons);
    }
}

pub fn cast_antiphotons(world: &mut World) {
    let scene = world.resource::<SceneRes>().0.clone();
    let settings = world.resource::<RunSettings>().clone();
    let p = world.resource::<Params>().clone();
    // Up to ~3 deposits per stored standard photon (a ray crossing two surfaces).
    let estimate = ((3 * p.count + p.caustic_count) as f64 * 2.5 * photon_casting::BYTES_PER_STORED_PHOTON as f64) as u64;
    if estimate > settings.memory_budget_bytes {
        world.resource_mut::<StageErrors>().0.push(format!(
            "{} antiphoton light rays would need about {:.1} MiB, over the memory budget of {:.1} MiB",
            p.count,
            estimate as f64 / 1048576.0,
            settings.memory_budget_bytes as f64 / 1048576.0
        ));
        return;
    }
    let (deposits, cg) = cast_antiphoton_pass(&scene, settings.seed, p.count, p.store_direct, p.max_bounces);
    let (caustic, cc) = if p.caustic_count > 0 {
        cast_pass(&scene, settings.seed, 1, p.caustic_count, p.caustic_pass(), p.max_bounces)
    } else {
        (Vec::new(), Default::default())
    };
    let comp = |d: &Deposit| Photon { position: d.0.position, direction: d.0.direction, power: d.0.power, normal: d.0.normal, bounce: d.0.bounce };
    let shadow_test = world.get_resource::<crate::render::shadow_classify::ShadowTest>().is_some();
    let anti = deposits.iter().filter(|d| d.0.power.min_element() < 0.0).count();
    // Shadow-only deposits (no direct photons stored) are in no radiance estimate.
    let shadow_only = if p.store_direct { 0 } else { deposits.iter().filter(|d| d.0.bounce == 0).count() };
    // Bundles by marker set (each its own archetype), in photon order within each.
    world.spawn_batch(deposits.iter().filter(|d| d.0.bounce == 0 && !d.1).map(|d| (comp(d), Global, Direct, LightId(d.0.light))).collect::<Vec<_>>());
    if p.store_direct {
        world.spawn_batch(
            deposits.iter().filter(|d| d.0.bounce == 0 && d.1).map(|d| (comp(d), Global, Direct, ShadowPhoton, LightId(d.0.light))).collect::<Vec<_>>(),
        );
    } else if shadow_test {
        // Without direct photons, the light rays' blocked crossings are shadow photons only.
        world.spawn_batch(deposits.iter().filter(|d| d.0.bounce == 0 && d.1).map(|d| (comp(d), ShadowPhoton, LightId(d.0.light))).collect::<Vec<_>>());
    }
    // After a bounce, the deposits behind a path's first hit still cancel in the estimate,
    // but they say nothing about whether a *light* is visible: they are not shadow photons
    // (Jensen & Christensen 1995 spawn shadow photons from light rays only). Marked as
    // such, they landed on every surface of a closed room and made the shadow test call
    // nearly every point a penumbra point.
    world.spawn_batch(deposits.iter().filter(|d| d.0.bounce > 0 && !d.0.specular_path).map(|d| (comp(d), Global, LightId(d.0.light))).collect::<Vec<_>>());
    world.spawn_batch(
        deposits.iter().filter(|d| d.0.bounce > 0 && d.0.specular_path).map(|d| (comp(d), Global, CausticPath, LightId(d.0.light))).collect::<Vec<_>>(),
    );
    let comp_l =
        |l: &crate::render::photon_trace::Landing| Photon { position: l.position, direction: l.direction, power: l.power, normal: l.normal, bounce: l.bounce };
    world.spawn_batch(caustic.iter().map(|l| (comp_l(l), Caustic, LightId(l.light))).collect::<Vec<_>>());
    crate::render::photon_store::drain_photon_entities(world);
    // The deposits behind first hits are shadow photons with power: with a shadow test
    // on, the photon-tree stage builds the shadow map from them (no shadow-photon pass).
    if shadow_test {
        world.insert_resource(crate::render::shadow_classify::ShadowPhotonsCast);
    }
    let mut counters = world.resource_mut::<Counters>();
    counters.add("photons_emitted_global", p.count);
    counters.add("photons_emitted_caustic", p.caustic_count);
    counters.add("photons_stored_global", (deposits.len() - anti) as u64);
    counters.add("antiphotons_stored", (anti - shadow_only) as u64);
    if shadow_only > 0 && shadow_test {
        counters.add("shadow_photons_stored", shadow_only as u64);
    }
    counters.add("photons_stored_caustic", caustic.len() as u64);
    counters.add("photon_rays", cg.secondary_rays + cc.secondary_rays);
    counters.add("bvh_nodes_visited", cg.bvh_nodes_visited + cc.bvh_nodes_visited);
}
