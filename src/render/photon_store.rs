//! Where photons go between casting and the kd-tree build: photon entities are drained,
//! batch by batch, into contiguous compact arrays, one per map.
//!
//! Why photons do not stay entities until the tree build (to keep peak memory per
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
//! with their map markers (`Global`, `Caustic`, `Direct`, `CausticPath`, `ShadowPhoton`),
//! and [`drain_photon_entities`] turns the markers into
//! [`MapPhoton`] flags. The stages after casting (cache, tree build) read the store.

use bevy_ecs::prelude::*;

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
    drain_in_marker_order(world, &mut store, &mut entities);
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

/// The marker sets a photon entity can carry, as a class number (bit per marker).
fn marker_class(global: bool, caustic: bool, direct: bool, caustic_path: bool, shadow: bool) -> usize {
    global as usize | (caustic as usize) << 1 | (direct as usize) << 2 | (caustic_path as usize) << 3 | (shadow as usize) << 4
}

/// Copies every photon entity into `store`, ordered by marker set and, within a set, in
/// spawn order, and lists the entities in `entities`.
///
/// Why the explicit order: a query over several archetypes visits them in the order of a
/// hash table keyed by archetype id, and every resource of bevy 0.20 is an entity with an
/// archetype of its own, so inserting one more resource anywhere in a run reordered the
/// photon arrays (and moved the last bits of every estimate). Ordered by marker set the
/// store depends only on the photons cast.
fn drain_in_marker_order(world: &mut World, store: &mut PhotonStore, entities: &mut Vec<Entity>) {
    let mut q = world.query::<(Entity, &Photon, Option<&LightId>, Has<Global>, Has<Caustic>, Has<Direct>, Has<CausticPath>, Has<ShadowPhoton>)>();
    let mut classes: Vec<Vec<(Entity, MapPhoton)>> = vec![Vec::new(); 32];
    for (e, p, l, global, caustic, direct, caustic_path, shadow) in q.iter(world) {
        let mut f = 0;
        if caustic || caustic_path {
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
        let photon = MapPhoton::new(p.position, p.direction, p.normal, p.power, f, l.map_or(0, |l| l.0), p.bounce);
        classes[marker_class(global, caustic, direct, caustic_path, shadow)].push((e, photon));
    }
    for (class, photons) in classes.into_iter().enumerate() {
        let out = if class & 1 != 0 {
            &mut store.global
        } else if class & 2 != 0 {
            &mut store.caustic
        } else {
            &mut store.shadow_only
        };
        for (e, p) in photons {
            out.push(p);
            entities.push(e);
        }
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

    /// The store's order depends on the photons alone: the same spawns, after any number
    /// of unrelated resources (each an archetype of its own in bevy 0.20, which reorders
    /// a multi-archetype query), drain to the same arrays.
    #[test]
    fn store_order_does_not_depend_on_other_resources() {
        #[derive(Resource)]
        struct Unrelated<const N: usize>;
        let drained = |extra: usize| {
            let mut world = World::new();
            world.insert_resource(MemoryUsage::default());
            if extra > 0 {
                world.insert_resource(Unrelated::<0>);
            }
            if extra > 1 {
                world.insert_resource(Unrelated::<1>);
                world.insert_resource(Unrelated::<2>);
            }
            for i in 0..40 {
                let x = i as f32;
                match i % 5 {
                    0 => world.spawn((photon(x, 1.0), Global, Direct, LightId(0))),
                    1 => world.spawn((photon(x, 1.0), Global, LightId(0))),
                    2 => world.spawn((photon(x, 1.0), Global, CausticPath, LightId(0))),
                    3 => world.spawn((photon(x, -1.0), Global, Direct, ShadowPhoton, LightId(0))),
                    _ => world.spawn((photon(x, 1.0), Caustic, LightId(0))),
                };
            }
            drain_photon_entities(&mut world);
            let s = world.resource::<PhotonStore>();
            (s.global.clone(), s.caustic.clone())
        };
        let want = drained(0);
        assert_eq!(drained(1), want);
        assert_eq!(drained(3), want);
    }
}
