//! `standard`: photon casting as in Jensen 1996 ("Global Illumination Using Photon Maps")
//! and Jensen 2001 ch. 5: photons leave the area lights in proportion to their power,
//! cosine-distributed, bounce with Russian roulette, and are stored at diffuse surfaces
//! as `Photon` entities marked `Global` or `Caustic` (two maps, §5.3). Parallel over
//! photons (the seed's §3.4) with one random stream per photon, spawned in bulk.
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ecs::{
    Capabilities, Caustic, CausticPath, Counters, Direct, Global, GlobalPass, LightId, Notes, Photon, PlanContext, RunSettings, SceneRes, StageErrors, StageSystem, SuiteBudget,
};
use crate::render::photon_casting;
use crate::render::photon_pool::PhotonPool;
use crate::render::photon_store::collect_photon_entities;
use crate::render::photon_trace::{Landing, PassKind, cast_pass_batched};

#[derive(Clone, Debug, Serialize, Deserialize, Resource)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Photons emitted for the global map.
    pub count: u64,
    /// Photons emitted for the caustic map (0: no caustic map; caustics are then read
    /// from the global map's specular-path photons).
    pub caustic_count: u64,
    /// Bounces after which a photon path is cut (Russian roulette ends most earlier).
    pub max_bounces: u32,
    /// Store photons arriving straight from a light in the global map. Final gather needs
    /// them (gather rays read the full radiance there); shadow-ray direct lighting at the
    /// first hit does not.
    pub store_direct: bool,
    /// Emit caustic photons toward the specular objects only (projection maps, Jensen
    /// 1996; `render::projection_map`): the same expected caustic map from far fewer
    /// wasted photons. `false`: cosine emission over the whole hemisphere, as the seed did.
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
    /// The caustic pass these parameters ask for.
    pub fn caustic_pass(&self) -> PassKind {
        if self.caustic_projection { PassKind::CausticProjected } else { PassKind::Caustic }
    }
}

impl Params {
    /// `caustic_reachable`: some specular surface can be lit straight from a light
    /// ([`crate::scene::needs`]); otherwise no L S+ D path exists.
    fn caustic_enabled(&self, caustic_reachable: bool) -> bool {
        self.caustic_count > 0 && caustic_reachable
    }
}

impl StageSystem for Params {
    fn capabilities(&self, _scene: &crate::scene::Scene) -> Capabilities {
        Capabilities { global_light_rays: true, ..Default::default() }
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
        let reachable = world.resource::<SceneRes>().0.features.caustic_reachable;
        if !p.caustic_enabled(reachable) {
            p.caustic_count = 0;
        }
        world.insert_resource(GlobalPass { count: p.count, store_direct: p.store_direct });
        world.insert_resource(p);
        schedule.add_systems(cast_photons);
    }
}

pub fn cast_photons(world: &mut World) {
    let scene = world.resource::<SceneRes>().0.clone();
    let settings = world.resource::<RunSettings>().clone();
    let p = world.resource::<Params>().clone();
    let estimate = ((p.count + p.caustic_count) as f64 * photon_casting::expected_stores(&scene, p.max_bounces) * photon_casting::BYTES_PER_STORED_PHOTON as f64) as u64;
    if estimate > settings.memory_budget_bytes {
        world.resource_mut::<StageErrors>().0.push(format!(
            "{} + {} photons would need about {:.1} MiB, over the memory budget of {:.1} MiB (raise memory_budget_mib or cast fewer)",
            p.count,
            p.caustic_count,
            estimate as f64 / 1048576.0,
            settings.memory_budget_bytes as f64 / 1048576.0
        ));
        return;
    }
    // Each batch of landings becomes entities at once (one spawn_batch per marker set,
    // reusing the table rows the previous batch's drain freed), which are then drained
    // into the photon store: neither the full landing array nor all photons as entities
    // ever exist (`render::photon_store` says why).
    // The entities are reused from batch to batch (`render::photon_pool` says why).
    let mut pool = PhotonPool::new();
    let spawn = |world: &mut World, pool: &mut PhotonPool, batch: &[Vec<Landing>], caustic_pass: bool| {
        let comp = |l: &Landing| Photon { position: l.position, direction: l.direction, power: l.power, normal: l.normal, bounce: l.bounce };
        let class = |l: &Landing| -> u8 {
            if caustic_pass {
                3
            } else if l.bounce == 0 {
                0
            } else if l.specular_path {
                2
            } else {
                1
            }
        };
        let landings = batch.iter().map(Vec::len).sum::<usize>();
        let Some(first) = batch.iter().flatten().next() else { return };
        let _span = tracing::info_span!("spawn_photon_entities", photons = landings).entered();
        // Grouped by class with a counting sort into exact-size runs. (Spawning from a
        // filtered iterator, whose size bevy cannot know, left the world inconsistent
        // once despawned ids were being reused: a later despawn panicked on a stale
        // entity generation. Not narrowed down further.)
        let mut start = [0usize; 5];
        for l in batch.iter().flatten() {
            start[class(l) as usize + 1] += 1;
        }
        for c in 1..5 {
            start[c] += start[c - 1];
        }
        let mut fill = start;
        let mut order: Vec<&Landing> = vec![first; landings];
        for l in batch.iter().flatten() {
            let c = class(l) as usize;
            order[fill[c]] = l;
            fill[c] += 1;
        }
        let run = |c: usize| order[start[c]..start[c + 1]].iter().map(|l| (comp(l), LightId(l.light)));
        pool.fill(world, 0, (Global, Direct), run(0));
        pool.fill(world, 1, Global, run(1));
        pool.fill(world, 2, (Global, CausticPath), run(2));
        pool.fill(world, 3, Caustic, run(3));
        collect_photon_entities(world, false);
    };
    let (mut n_global, mut n_caustic) = (0usize, 0usize);
    let cg = cast_pass_batched(&scene, settings.seed, 0, p.count, PassKind::Global { store_direct: p.store_direct }, p.max_bounces, |b| {
        n_global += b.iter().map(Vec::len).sum::<usize>();
        spawn(world, &mut pool, b, false)
    });
    let cc = if p.caustic_count > 0 {
        cast_pass_batched(&scene, settings.seed, 1, p.caustic_count, p.caustic_pass(), p.max_bounces, |b| {
            n_caustic += b.iter().map(Vec::len).sum::<usize>();
            spawn(world, &mut pool, b, true)
        })
    } else {
        Default::default()
    };
    pool.release(world);
    let mut counters = world.resource_mut::<Counters>();
    counters.add("photons_emitted_global", p.count);
    counters.add("photons_emitted_caustic", p.caustic_count);
    counters.add("photons_stored_global", n_global as u64);
    counters.add("photons_stored_caustic", n_caustic as u64);
    counters.add("photon_rays", cg.secondary_rays + cc.secondary_rays);
    counters.add("bvh_nodes_visited", cg.bvh_nodes_visited + cc.bvh_nodes_visited);
    if p.caustic_count == 0 && scene.features.has_specular {
        world.resource_mut::<Notes>().0.push("no caustic map: caustics come from the global map's specular-path photons".into());
    }
}
