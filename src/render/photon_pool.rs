//! Photon entities reused from one casting batch to the next.
//!
//! Why: each batch of landings becomes `Photon` entities and is then drained into the
//! [`PhotonStore`](super::photon_store::PhotonStore) (that module says why photons do not
//! stay entities). Spawning and despawning every photon costs bevy about 150–400 ns per
//! entity (entity allocation, a table row per archetype, a removed-component message per
//! component on despawn, and the first touch of fresh table memory): on the Cornell box
//! at the seed's settings, 390k photons spent ~250 ms there, on the main thread, while the
//! other core cast alone. A pool keeps each marker set's entities alive between batches
//! and overwrites their `Photon` and `LightId` in place (~20–30 ns each); only the growth
//! beyond the largest batch is spawned, only the shrinkage despawned.
//!
//! Order: a class's entities sit in their archetype's table in the order they were
//! spawned, the pool writes item `i` into its `i`-th entity, spawns extra items after
//! them and despawns surplus from the end (last row first), so a query visits the batch
//! in exactly the order a fresh spawn would have: the store, the trees and the image are
//! bit for bit those of spawning per batch.
use bevy_ecs::bundle::{Bundle, DynamicBundle, NoBundleEffect};
use bevy_ecs::prelude::*;

use crate::ecs::{LightId, Photon};

/// Live photon entities per marker set ("class"), reused across batches.
#[derive(Debug, Default)]
pub struct PhotonPool {
    classes: Vec<Vec<Entity>>,
}

impl PhotonPool {
    pub fn new() -> Self {
        Self::default()
    }

    /// Makes class `class`'s entities hold exactly `items` (each with `markers`), reusing
    /// the entities it held for the previous batch. A class must always be filled with
    /// the same marker bundle.
    pub fn fill<M: Bundle + Clone>(&mut self, world: &mut World, class: usize, markers: M, items: impl ExactSizeIterator<Item = (Photon, LightId)>)
    where
        <(Photon, LightId, M) as DynamicBundle>::Effect: NoBundleEffect,
    {
        if self.classes.len() <= class {
            self.classes.resize_with(class + 1, Vec::new);
        }
        let pool = &mut self.classes[class];
        let n = items.len();
        // Surplus first, last row first: bevy's swap-remove then moves no other entity.
        while pool.len() > n {
            if let Some(e) = pool.pop() {
                world.despawn(e);
            }
        }
        let mut items = items;
        let mut q = world.query::<(&mut Photon, &mut LightId)>();
        let mut reused = q.iter_many_mut(world, pool.iter());
        // Every pooled entity holds both components (the pool spawned it with them).
        while let Some(Ok((mut p, mut l))) = reused.fetch_next() {
            let Some((photon, light)) = items.next() else { break };
            *p = photon;
            *l = light;
        }
        pool.extend(world.spawn_batch(items.map(|(p, l)| (p, l, markers.clone()))));
    }

    /// Entities alive in the pool.
    pub fn len(&self) -> usize {
        self.classes.iter().map(Vec::len).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Despawns every pooled entity (after the last batch, so that later drains do not
    /// see them again).
    pub fn release(&mut self, world: &mut World) {
        for pool in &mut self.classes {
            for e in pool.drain(..).rev() {
                world.despawn(e);
            }
        }
        world.clear_trackers();
        world.clear_trackers();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ecs::{Caustic, Direct, Global, MemoryUsage};
    use crate::render::photon_store::{PhotonStore, collect_photon_entities, drain_photon_entities};
    use glam::Vec3;

    fn photon(x: f32) -> (Photon, LightId) {
        (Photon { position: Vec3::new(x, 0.0, 0.0), direction: -Vec3::Z, power: Vec3::ONE, normal: Vec3::Z, bounce: 1 }, LightId(x as u16))
    }

    fn batch(xs: std::ops::Range<u32>) -> impl ExactSizeIterator<Item = (Photon, LightId)> {
        xs.map(|x| photon(x as f32))
    }

    /// Growing, shrinking and emptying batches through the pool give the store exactly
    /// the photons, in exactly the order, that spawning and despawning per batch gives.
    #[test]
    fn pooled_batches_store_what_fresh_spawns_store() {
        let batches: [(u32, u32); 6] = [(0, 50), (100, 180), (200, 230), (300, 300), (400, 470), (500, 510)];
        let fresh = {
            let mut w = World::new();
            w.insert_resource(MemoryUsage::default());
            for &(a, b) in &batches {
                w.spawn_batch(batch(a..b).map(|(p, l)| (p, l, Global, Direct)));
                w.spawn_batch(batch(a + 1000..b + 1000 - (b - a) / 3).map(|(p, l)| (p, l, Caustic)));
                drain_photon_entities(&mut w);
            }
            w.remove_resource::<PhotonStore>().unwrap()
        };
        let mut w = World::new();
        w.insert_resource(MemoryUsage::default());
        let mut pool = PhotonPool::new();
        for &(a, b) in &batches {
            pool.fill(&mut w, 0, (Global, Direct), batch(a..b));
            pool.fill(&mut w, 1, Caustic, batch(a + 1000..b + 1000 - (b - a) / 3));
            assert_eq!(pool.len() as u32, (b - a) + (b - a) - (b - a) / 3);
            collect_photon_entities(&mut w, false);
        }
        pool.release(&mut w);
        assert!(pool.is_empty());
        assert_eq!(w.query::<&Photon>().iter(&w).count(), 0);
        let pooled = w.remove_resource::<PhotonStore>().unwrap();
        let key = |s: &PhotonStore| (s.global.clone(), s.caustic.clone(), s.shadow_only.clone());
        assert_eq!(key(&pooled), key(&fresh));
        assert_eq!(pooled.global.len(), 50 + 80 + 30 + 70 + 10);
    }
}
