//! The suites every registered variant is enrolled in, from the registry's own lists (so a
//! new variant is checked the moment its registry line exists): every `photon_tree`
//! variant against brute force, every `gather` variant against brute force and a known
//! density, and every configuration of the extreme-case suite at 1 and 2 threads (the
//! same image, bit for bit). Each suite checks every variant before it fails, and its
//! message names each variant that failed; it prints the variants it checked.
mod common;
use common::extreme::{budget, variants};
use common::{experiment, render, seed_scene};
use photonlab::experiment::Stages;
use photonlab::photon_map::conformance;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Runs `check` on every variant of `slot`; fails naming each variant that failed.
fn for_every_variant(slot: &str, check: impl Fn(&str, &Stages)) {
    let mut failed = Vec::new();
    for &name in Stages::variants_of(slot).unwrap_or_else(|| panic!("no slot `{slot}`")) {
        let mut stages = Stages::default();
        stages.set(slot, None, name).unwrap_or_else(|e| panic!("{slot}={name}: {e:#}"));
        match catch_unwind(AssertUnwindSafe(|| check(name, &stages))) {
            Ok(()) => eprintln!("conformance: {slot} `{name}` passed"),
            Err(e) => {
                let msg = e.downcast_ref::<String>().cloned().or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string())).unwrap_or_default();
                eprintln!("conformance: {slot} `{name}` FAILED: {msg}");
                failed.push(format!("{slot} `{name}`: {msg}"));
            }
        }
    }
    assert!(failed.is_empty(), "{} variant(s) failed the {slot} conformance suite:\n{}", failed.len(), failed.join("\n"));
}

#[test]
fn every_photon_tree_variant_agrees_with_brute_force() {
    for_every_variant("photon_tree", |name, stages| {
        let tree = stages.photon_tree.system().as_tree().unwrap_or_else(|| panic!("photon_tree variant `{name}` does not build a tree (as_tree is None)"));
        for (what, photons) in conformance::distributions() {
            let built = tree.build_tree(photons);
            conformance::check_all(built.as_ref(), what);
        }
        conformance::check_prunes(tree.build_tree(photonlab::photon_map::synthetic::uniform(50_000, 9)).as_ref());
    });
}

#[test]
fn every_gather_variant_selects_its_disc_and_estimates_the_density() {
    for_every_variant("gather", |name, stages| {
        let g = stages.gather.system().as_gatherer().unwrap_or_else(|| panic!("gather variant `{name}` is not a gatherer (as_gatherer is None)"));
        conformance::check_gatherer(g, name);
    });
}

/// Every configuration renders the same image on 1 and 2 threads: every random decision
/// comes from a stream keyed by what is sampled, and reductions are ordered.
#[test]
fn every_configuration_is_the_same_on_one_and_two_threads() {
    let scene_file = seed_scene("cornell_box_reflective_sphere.obj");
    let mut failed = Vec::new();
    for v in variants(&budget(3000, 1, 1.0)) {
        let mut exp = experiment(&scene_file, 16, 16, &v.stages, &v.extra);
        if let Some(reason) = v.sits_out(photonlab::ecs::Suite::ThreadDeterminism) {
            eprintln!("conformance: {} sits out: {reason}", v.name);
            continue;
        }
        exp.threads = 1;
        let one = render(&exp);
        exp.threads = 2;
        let two = render(&exp);
        let same = one.film.pixels.iter().zip(&two.film.pixels).all(|(a, b)| a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits));
        eprintln!("conformance: {} {}", v.name, if same { "same on 1 and 2 threads" } else { "DIFFERS between 1 and 2 threads" });
        if !same {
            failed.push(v.name.clone());
        }
    }
    assert!(failed.is_empty(), "images differ between 1 and 2 threads for: {}", failed.join(", "));
}

/// Every registered variant but `off` is rendered by some configuration of the
/// extreme-case suite (so the furnace, scale, geometry and thread tests render it; a
/// slot's default is in every configuration); the list is printed.
#[test]
fn registry_lists_every_variant_in_the_suites() {
    let configs = variants(&budget(1000, 1, 1.0));
    for v in &configs {
        eprintln!("configuration {}", v.name);
    }
    for &slot in Stages::SLOTS {
        for &name in Stages::variants_of(slot).unwrap_or(&[]) {
            if name != "off" {
                let rendered = configs.iter().any(|c| c.config.slots().iter().any(|s| s.slot == slot && s.variant == name));
                assert!(rendered, "{slot} `{name}` has no configuration in the suites");
            }
        }
    }
}
