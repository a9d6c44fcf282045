//! Where photons go between casting and the kd-tree build: photon entities are drained,
//! batch by batch, into contiguous compact arrays, one per map.
//!
//! Why photons do not stay entities until the tree build (issue #3, peak memory per
//! photon ≤ 128 B): a bevy 0.20 entity costs about 105 B beyond its component (entity
//! meta, archetype row, table row, two change ticks per component), measured as 159 B per
//! stored photon for the 54-B `Photon` + `LightId` entities at 8.4 M photons; and bevy never
//! returns a table's memory, so entities kept until the build coexist with the 36-B map
//! photons at the build's peak: 195 B per photon. Drained after each casting batch,
//! the entities' table rows and entity ids are reused by the next batch: the ECS holds
//! one batch (≤ a few hundred thousand photons) at a time, the store 36 B per photon,
//! and the tree build takes the store's arrays over (its gather into tree order, input
//! and output photons plus 4-B indices, is then the run's peak: 76 B per photon).
//!
//! Photons are entities for the time of their batch: the casting systems spawn them
//! with their map markers (`Global`, `Caustic`, `Direct`, `CausticPath`, `ShadowPhoton`)
//! exactly as before, and [`drain_photon_entities`] turns the markers into
//! [`MapPhoton`] flags. The stages after casting (cache, tree build) read the store.

use bevy_ecs::prelude::*;
use bevy_ecs::query::QueryFilter;

use crate::ecs::{Caustic, CausticPath, Direct, Global, LightId, MemoryUsage, Photon, ShadowPhoton};
use crate::photon_map::MapPhoton;
use crate::render::photon_maps::flags;

/// The cast photons in compact form, per map, in spawn order within each batch.
#[derive(Resource, Debug, Default)]
pub struct PhotonStore {
    /// `Global` photons (flags: `DIRECT`, `CAUSTIC` for L S+ D paths, `SHADOW` for
    /// antiphoton casting's deposits behind first hits, `ANTI`).
    pub global: Vec<MapPhoton>,
    /// `Caustic` photons (flag `CAUSTIC` always set).
    pub caustic: Vec<MapPhoton>,
    /// Photons of neither map, stored for the shadow test alone: shadow photons, and
    /// direct photons the `full` test counts when the global map keeps none.
    pub shadow_only: Vec<MapPhoton>,
    /// The most photon entities that were alive at once (one batch).
    pub peak_entities: usize,
}

impl PhotonStore {
    /// The shadow-photon map's photons: every stored photon flagged `SHADOW`, and those
    /// flagged `DIRECT` too when `with_direct` (the `full` test counts direct photons).
    pub fn shadow_map(&self, with_direct: bool) -> Vec<MapPhoton> {
        let wanted = flags::SHADOW | if with_direct { flags::DIRECT } else { 0 };
        self.global.iter().chain(&self.shadow_only).filter(|p| p.flags() & wanted != 0).copied().collect()
    }

    /// Bytes the arrays hold (their length, not capacity: the unused tail of a grown
    /// `Vec` is address space the process never touched).
    pub fn bytes(&self) -> u64 {
        ((self.global.len() + self.caustic.len() + self.shadow_only.len()) * size_of::<MapPhoton>()) as u64
    }
}

/// Bytes one photon entity's components hold (what the report calls `photon_entities`;
/// bevy's own bookkeeping per entity comes on top).
pub const ENTITY_COMPONENT_BYTES: usize = size_of::<Photon>() + size_of::<LightId>() + size_of::<Entity>();

/// Moves every photon entity into the world's [`PhotonStore`] (created if absent) and
/// despawns it. Casting systems call it after each batch they spawn.
pub fn drain_photon_entities(world: &mut World) {
    collect_photon_entities(world, true);
}

/// Copies every photon entity into the world's [`PhotonStore`]; despawns them when
/// `despawn` (a [`PhotonPool`](super::photon_pool::PhotonPool) keeps its entities for the
/// next batch and despawns them itself).
pub fn collect_photon_entities(world: &mut World, despawn: bool) {
    let _span = tracing::info_span!("drain_photon_entities", despawn).entered();
    let mut store = world.remove_resource::<PhotonStore>().unwrap_or_default();
    let mut entities = Vec::new();
    drain_into::<With<Global>>(world, 0, &mut store.global, &mut entities);
    drain_into::<With<Caustic>>(world, flags::CAUSTIC, &mut store.caustic, &mut entities);
    drain_into::<(With<Photon>, Without<Global>, Without<Caustic>)>(world, 0, &mut store.shadow_only, &mut entities);
    store.peak_entities = store.peak_entities.max(entities.len());
    // Last row first: each despawn then removes its table's (and archetype's) last row,
    // so bevy's swap-remove moves no other entity into the hole and updates no other
    // entity's location.
    if despawn {
        for e in entities.iter().rev() {
            world.despawn(*e);
        }
        // Despawning records a removed-component message per component; two updates free
        // the double buffer's older half, so the messages of one batch are all that is
        // ever held (at 5 M photons they had cost 73 B per photon).
        world.clear_trackers();
        world.clear_trackers();
    }
    let mut memory = world.resource_mut::<MemoryUsage>();
    memory.set("photon_entities", (store.peak_entities * ENTITY_COMPONENT_BYTES) as u64);
    memory.set("photon_store", store.bytes());
    world.insert_resource(store);
}

fn drain_into<F: QueryFilter>(world: &mut World, extra: u8, out: &mut Vec<MapPhoton>, entities: &mut Vec<Entity>) {
    let mut q = world.query_filtered::<(Entity, &Photon, Option<&LightId>, Has<Direct>, Has<ShadowPhoton>, Has<CausticPath>), F>();
    for (e, p, l, direct, shadow, caustic_path) in q.iter(world) {
        let mut f = extra;
        if caustic_path {
            f |= flags::CAUSTIC;
        }
        if direct {
            f |= flags::DIRECT;
        }
        if shadow {
            f |= flags::SHADOW;
        }
        if p.power.min_element() < 0.0 {
            f |= flags::ANTI;
        }
        out.push(MapPhoton::new(p.position, p.direction, p.normal, p.power, f, l.map_or(0, |l| l.0), p.bounce));
        entities.push(e);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn photon(x: f32, power: f32) -> Photon {
        Photon { position: Vec3::new(x, 0.0, 0.0), direction: -Vec3::Z, power: Vec3::splat(power), normal: Vec3::Z, bounce: 1 }
    }

    /// Every entity lands in exactly one array with its markers as flags, and none is
    /// left in the world.
    #[test]
    fn drains_every_photon_into_its_map_with_its_flags() {
        let mut world = World::new();
        world.insert_resource(MemoryUsage::default());
        world.spawn((photon(1.0, 1.0), Global, Direct, LightId(3)));
        world.spawn((photon(2.0, 1.0), Global, CausticPath, LightId(1)));
        world.spawn((photon(3.0, -1.0), Global, ShadowPhoton, LightId(0)));
        world.spawn((photon(4.0, 1.0), Caustic, LightId(2)));
        world.spawn((photon(5.0, 0.0), ShadowPhoton, LightId(0)));
        world.spawn((photon(6.0, 1.0), Direct, LightId(0)));
        drain_photon_entities(&mut world);
        world.spawn((photon(7.0, 1.0), Global, LightId(0)));
        drain_photon_entities(&mut world);
        assert_eq!(world.query::<&Photon>().iter(&world).count(), 0);
        let s = world.resource::<PhotonStore>();
        let xs = |v: &[MapPhoton]| v.iter().map(|p| p.position().x).collect::<Vec<_>>();
        let mut g = xs(&s.global);
        g.sort_by(f32::total_cmp);
        assert_eq!(g, vec![1.0, 2.0, 3.0, 7.0]);
        assert_eq!(xs(&s.caustic), vec![4.0]);
        assert_eq!(xs(&s.shadow_only).len(), 2);
        let by_x = |x: f32| s.global.iter().chain(&s.caustic).chain(&s.shadow_only).find(|p| p.position().x == x).map(|p| (p.flags(), p.light));
        assert_eq!(by_x(1.0), Some((flags::DIRECT, 3)));
        assert_eq!(by_x(2.0), Some((flags::CAUSTIC, 1)));
        assert_eq!(by_x(3.0), Some((flags::SHADOW | flags::ANTI, 0)));
        assert_eq!(by_x(4.0), Some((flags::CAUSTIC, 2)));
        assert_eq!(by_x(5.0), Some((flags::SHADOW, 0)));
        assert_eq!(by_x(6.0), Some((flags::DIRECT, 0)));
        assert_eq!(s.peak_entities, 6);
        let shadow: Vec<f32> = s.shadow_map(false).iter().map(|p| p.position().x).collect();
        assert_eq!(shadow.len(), 2);
        assert_eq!(s.shadow_map(true).len(), 4);
    }
}
