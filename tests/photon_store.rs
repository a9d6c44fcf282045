//! Photons are entities for one casting batch only: the ECS never holds the whole photon
//! set, and the store hands every stored photon to the trees (none lost, none duplicated).
mod common;
use common::*;
use photonlab::ecs::{Counters, MemoryUsage, Photon, RunSettings};
use photonlab::render::photon_maps::PhotonMaps;
use photonlab::run::{load_scene, plan};

/// 300k emitted photons: five casting batches (65,536 light paths each).
const EMITTED: u64 = 300_000;

#[test]
fn the_ecs_holds_one_batch_and_the_trees_get_every_photon() {
    let exp = experiment(
        &seed_scene("cornell_box_reflective_sphere.obj"),
        8,
        8,
        &format!("photons: standard(count: {EMITTED}, caustic_count: 20000), shade: photon_direct_vis(spp: 1)"),
        "",
    );
    let (scene, _) = load_scene(&exp).unwrap();
    let settings = RunSettings { width: 8, height: 8, seed: 1, threads: 2, memory_budget_bytes: 1 << 31, progress: false };
    let mut p = plan(&exp, scene, settings);
    rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap().install(|| p.run()).unwrap();
    let world = &mut p.world;
    assert_eq!(world.query::<&Photon>().iter(world).count(), 0, "photon entities left after the run");
    let counters = world.resource::<Counters>().0.clone();
    let maps = world.resource::<PhotonMaps>();
    let (ng, nc) = (maps.global.as_ref().map_or(0, |t| t.photons().len()), maps.caustic.as_ref().map_or(0, |t| t.photons().len()));
    assert_eq!(ng as u64, counters["photons_stored_global"]);
    assert_eq!(nc as u64, counters["photons_stored_caustic"]);
    // Every photon of the map is one of a stored photon's kind: finite, with a power.
    let global = maps.global.as_ref().unwrap();
    assert!(global.photons().iter().all(|p| p.position().is_finite() && p.power().max_element() > 0.0));
    // The entities alive at once: one batch's, a third or so of the global photons.
    let mem = world.resource::<MemoryUsage>().0.clone();
    let per_entity = photonlab::render::photon_store::ENTITY_COMPONENT_BYTES as u64;
    let peak_entities = mem["photon_entities"] / per_entity;
    assert!(peak_entities > 0 && peak_entities * 2 < ng as u64, "{peak_entities} photon entities at once of {ng} stored");
}
