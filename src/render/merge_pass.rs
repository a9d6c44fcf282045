//! What both photon-merging rules share: the similarity test (seed paper §3.3, after
//! Ward et al. 1988's validity test for cached irradiance), the working copy of the
//! global map they edit in photon order, and the write back into the
//! [`PhotonStore`]'s global array (kept photons updated in place, merged ones removed).
//!
//! The seed merged *while casting*: each new global photon looked for kept photons near
//! it before being stored. Casting here is parallel and deterministic, so the merge is a
//! separate sequential pass over the stored photons in store order (the order the
//! casting batches drained them in, which does not depend on the thread count). Each
//! photon is tested against the photons kept before it, exactly as a sequential caster
//! would have done, so for the same photon order the result is the same; the decision
//! for a photon never depends on photons after it.
//!
//! Only photons of the same class merge: same light and both direct or both indirect.
//! The shaders filter the global map by those (the indirect-only estimate, the shadow
//! photons' per-light direct test), so each filtered subset keeps its own total power.
//! Caustic photons (seed: "the caustics would be compromised"), shadow photons (no
//! power) and antiphotons (negative power) are never merged and never receive power.
use crate::ecs::{Counters, MemoryUsage, Photon};
use crate::photon_map::MapPhoton;
use crate::render::photon_store::PhotonStore;
use bevy_ecs::prelude::*;
use glam::{DVec3, Vec3};

/// When a kept photon counts as a similar neighbour of a new one.
#[derive(Clone, Copy, Debug)]
pub struct Similarity {
    /// Merge radius (scene units).
    pub radius: f32,
    /// Similar kept photons needed within the radius before a new photon is merged.
    pub min_neighbors: usize,
    /// Minimum cosine between the two surface normals.
    pub min_cos: f32,
    /// Largest ratio between the two photons' mean powers (≥ 1).
    pub max_power_ratio: f32,
}

impl Similarity {
    pub fn new(radius: f32, min_neighbors: usize, max_normal_angle_deg: f32, max_power_ratio: f32) -> Similarity {
        Similarity {
            radius: radius.max(0.0),
            min_neighbors: min_neighbors.max(1),
            min_cos: max_normal_angle_deg.clamp(0.0, 180.0).to_radians().cos(),
            max_power_ratio: max_power_ratio.max(1.0),
        }
    }

    /// Is `kept` (whose reference mean power per photon is `kept_ref`) a similar
    /// neighbour of `new` at squared distance `d2`?
    #[inline]
    pub fn accepts(&self, kept: &WorkPhoton, kept_ref: f64, new: &WorkPhoton, d2: f32) -> bool {
        if kept.class != new.class || d2 > self.radius * self.radius || kept.normal.dot(new.normal) < self.min_cos {
            return false;
        }
        let (a, b) = (kept_ref, new.cast_mean as f64);
        let (lo, hi) = (a.min(b), a.max(b));
        lo > 0.0 && hi <= lo * self.max_power_ratio as f64
    }
}

/// A global photon as a merge rule edits it. Power is accumulated in f64 so that
/// thousands of small additions into one photon lose nothing measurable.
#[derive(Clone, Copy, Debug)]
pub struct WorkPhoton {
    pub position: Vec3,
    pub normal: Vec3,
    pub direction: Vec3,
    pub power: DVec3,
    /// Mean of the RGB power the photon was cast with (the similarity reference).
    pub cast_mean: f32,
    /// Light id and direct/indirect: only photons of one class merge.
    pub class: u32,
    /// Photons this entry now stands for (1 unless averaged into).
    pub count: u32,
    /// False once the photon has been merged away.
    pub alive: bool,
}

impl WorkPhoton {
    /// A store photon (its light and `DIRECT` flag give the class).
    pub fn from_map(p: &MapPhoton) -> WorkPhoton {
        let power = p.power();
        let photon = Photon { position: p.position(), direction: p.dir(), power, normal: p.normal(), bounce: p.bounce };
        WorkPhoton::new(&photon, p.light, p.has(MapPhoton::FLAG_DIRECT))
    }

    pub fn new(p: &Photon, light: u16, direct: bool) -> WorkPhoton {
        WorkPhoton {
            position: p.position,
            normal: p.normal,
            direction: p.direction,
            power: p.power.as_dvec3(),
            cast_mean: p.power.element_sum() / 3.0,
            class: light as u32 | (direct as u32) << 16,
            count: 1,
            alive: true,
        }
    }
}

/// What a merge rule did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MergeStats {
    pub merged: u64,
    pub kept: u64,
    /// Kept photons whose distance to a new photon was computed.
    pub tested: u64,
    /// Peak bytes of the spatial index.
    pub grid_bytes: u64,
}

/// A merge rule: edits `work` in place (marking merged photons dead).
pub type MergeRule = fn(&mut [WorkPhoton], &Similarity) -> MergeStats;

/// The cache stage's system for a merge rule: copies the mergeable global photons (not
/// shadow photons, not antiphotons, finite) out of the photon store, runs `rule` over
/// them in store order, writes the kept ones back and drops the merged ones.
pub fn run_merge(world: &mut World, sim: Similarity, rule: MergeRule, name: &'static str) {
    let Some(mut store) = world.remove_resource::<PhotonStore>() else { return };
    let mergeable = |p: &MapPhoton| !p.has(MapPhoton::FLAG_SHADOW) && p.power().min_element() >= 0.0 && p.power().is_finite() && p.position().is_finite();
    let mut work: Vec<WorkPhoton> = store.global.iter().filter(|p| mergeable(p)).map(WorkPhoton::from_map).collect();
    let stats = {
        let _span = tracing::info_span!("merge", rule = name, photons = work.len()).entered();
        rule(&mut work, &sim)
    };
    let mut merged = work.iter();
    store.global.retain_mut(|p| {
        if !mergeable(p) {
            return true;
        }
        let Some(w) = merged.next() else { return true };
        if w.alive {
            *p = MapPhoton::new(w.position, w.direction, w.normal, w.power.as_vec3(), p.flags(), p.light, p.bounce);
        }
        w.alive
    });
    let remaining = store.global.len() + store.caustic.len() + store.shadow_only.len();
    world.insert_resource(store);
    let mut counters = world.resource_mut::<Counters>();
    counters.add("photons_merged", stats.merged);
    counters.add("cache_entries", stats.kept);
    counters.add("cache_photons_tested", stats.tested);
    let mut memory = world.resource_mut::<MemoryUsage>();
    memory.set("merge_grid", stats.grid_bytes);
    memory.set("photon_store_after_cache", (remaining * size_of::<MapPhoton>()) as u64);
}

/// Installs `rule` as the cache stage's system with the similarity `sim` (what every
/// merge variant's `StageSystem::install` does).
pub fn install_rule(schedule: &mut Schedule, sim: Similarity, rule: MergeRule, name: &'static str) {
    schedule.add_systems(move |world: &mut World| run_merge(world, sim, rule, name));
}

/// Total power per class, in f64 (what merging must conserve).
pub fn power_by_class(work: &[WorkPhoton]) -> std::collections::BTreeMap<u32, DVec3> {
    let mut m = std::collections::BTreeMap::new();
    for w in work.iter().filter(|w| w.alive) {
        *m.entry(w.class).or_insert(DVec3::ZERO) += w.power;
    }
    m
}

#[cfg(test)]
pub(crate) mod test_util {
    use super::*;

    /// `n` photons of roughly equal power (±20 %) on each of two perpendicular unit
    /// squares meeting at the edge x = 0 (floor z = 0, normal +z; wall x = 0, normal +x),
    /// half direct and half indirect.
    /// An indirect photon of light 0 at `position` on a +z-facing surface.
    pub fn photon_at(position: Vec3, power: Vec3) -> WorkPhoton {
        WorkPhoton::new(&Photon { position, direction: -Vec3::Z, power, normal: Vec3::Z, bounce: 1 }, 0, false)
    }

    pub fn corner(n: usize, seed: u64) -> Vec<WorkPhoton> {
        let mut rng = crate::sampling::Rng::new(seed, crate::sampling::StreamKey::Other { purpose: 91, index: 0 });
        (0..2 * n)
            .map(|i| {
                let (a, b) = (rng.f32(), rng.f32());
                let (pos, normal) = if i % 2 == 0 { (Vec3::new(a * 0.3, b, 0.0), Vec3::Z) } else { (Vec3::new(0.0, b, a * 0.3), Vec3::X) };
                let power = Vec3::new(1.0, 0.8, 0.6) * (0.8 + 0.4 * rng.f32()) * 1e-3;
                let p = Photon { position: pos, direction: -normal, power, normal, bounce: 1 };
                WorkPhoton::new(&p, 0, i % 4 < 2)
            })
            .collect()
    }

    /// Total power on the floor and on the wall, per class.
    pub fn power_by_surface(work: &[WorkPhoton]) -> std::collections::BTreeMap<(u32, bool), DVec3> {
        let mut m = std::collections::BTreeMap::new();
        for w in work.iter().filter(|w| w.alive) {
            *m.entry((w.class, w.normal.z > 0.5)).or_insert(DVec3::ZERO) += w.power;
        }
        m
    }

    pub fn assert_close(a: DVec3, b: DVec3, what: &str) {
        assert!((a - b).abs().max_element() <= 1e-9 * b.abs().max_element().max(1e-30), "{what}: {a} vs {b}");
    }
}
