//! Adding a variant is one new file and one registry line, and the shared suites pick it
//! up: in a scratch copy of the crate, a new `gather` variant (`k_nearest_demo`) and a
//! deliberately broken one (`drops_photons`, which gathers nothing) are added, each as a
//! file under `systems/gather/` and a line in `systems/registry.rs`, and nothing else.
//! The copy's `photonlab stages` lists both, `--set gather=k_nearest_demo` renders, and its
//! conformance suite passes the new variant and fails naming the broken one.
//!
//! The copy builds with this build's compiled dependencies (copied, so the copy compiles
//! photonlab alone) at opt-level 0, and runs the gather suite and the registry listing.
use std::path::{Path, PathBuf};
use std::process::Command;

const GOOD: &str = r#"//! A throw-away gather for the extension test: the `k` nearest photons.
use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::photon_map::{GatherScratch, Gathered, PhotonFilter, PhotonTree, QueryStats};

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    pub k: usize,
}

impl Default for Params {
    fn default() -> Self {
        Params { k: 50 }
    }
}

impl crate::render::photon_maps::Gatherer for Params {
    fn gather<'s>(&self, tree: &dyn PhotonTree, q: Vec3, filter: &PhotonFilter, scratch: &'s mut GatherScratch, stats: &mut QueryStats) -> Gathered<'s> {
        tree.knn(q, self.k, f32::INFINITY, filter, &mut scratch.heap, stats);
        let r2 = if scratch.heap.is_full() { scratch.heap.max_dist2() } else { 0.0 };
        Gathered { photons: scratch.heap.as_slice(), r2 }
    }
    fn resolved(&self, _density: f64) -> std::sync::Arc<dyn crate::render::photon_maps::Gatherer> {
        std::sync::Arc::new(self.clone())
    }
    fn describe(&self) -> String {
        format!("k_nearest_demo k {}", self.k)
    }
}

crate::gather_variant!(Params);
"#;

/// The broken one: claims a disc but returns no photon in it.
fn broken() -> String {
    GOOD.replace("A throw-away gather for the extension test: the `k` nearest photons.", "A deliberately broken gather: it drops every photon.")
        .replace("Gathered { photons: scratch.heap.as_slice(), r2 }", "Gathered { photons: &scratch.heap.as_slice()[..0], r2 }")
        .replace("k_nearest_demo k", "drops_photons k")
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let (src, dst) = (e.path(), to.join(e.file_name()));
        if e.file_type().unwrap().is_dir() {
            copy_dir(&src, &dst);
        } else {
            std::fs::copy(&src, &dst).unwrap();
        }
    }
}

/// This build's target profile directory (`target/debug`), from the test's own path.
fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.parent().and_then(Path::parent).unwrap().to_path_buf()
}

/// Copies the compiled dependencies (not photonlab's own artifacts) with their
/// timestamps, so that cargo in the copy finds them fresh.
fn seed_target(to: &Path) {
    let from = profile_dir();
    for sub in ["deps", "build", ".fingerprint"] {
        let (src, dst) = (from.join(sub), to.join(sub));
        std::fs::create_dir_all(&dst).unwrap();
        let ours = |name: &str| name.starts_with("photonlab") || name.starts_with("libphotonlab");
        for e in std::fs::read_dir(&src).unwrap().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let lib = name.starts_with("lib") || sub != "deps";
            if ours(&name) || !lib {
                continue;
            }
            let status = Command::new("cp").args(["-a"]).arg(e.path()).arg(&dst).status().unwrap();
            assert!(status.success(), "copying {}", e.path().display());
        }
    }
}

#[test]
fn a_new_variant_is_one_file_and_one_registry_line_and_the_suites_pick_it_up() {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let scratch = profile_dir().join("new-variant-scratch");
    let _ = std::fs::remove_dir_all(&scratch);
    // The crate as it is (sources, the files they embed, scenes), without build outputs.
    for e in std::fs::read_dir(&repo).unwrap().flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if ["target", ".git", "runs", "tests", "python", "fuzz"].contains(&name.as_str()) {
            continue;
        }
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &scratch.join(&name));
        } else {
            std::fs::copy(e.path(), scratch.join(&name)).unwrap();
        }
    }
    std::fs::create_dir_all(scratch.join("tests")).unwrap();
    copy_dir(&repo.join("tests/common"), &scratch.join("tests/common"));
    std::fs::copy(repo.join("tests/conformance.rs"), scratch.join("tests/conformance.rs")).unwrap();

    // The whole change: two files, two registry lines.
    std::fs::write(scratch.join("systems/gather/k_nearest_demo.rs"), GOOD).unwrap();
    std::fs::write(scratch.join("systems/gather/drops_photons.rs"), broken()).unwrap();
    let registry = std::fs::read_to_string(repo.join("systems/registry.rs")).unwrap();
    let edited = registry.replacen("        knn,\n", "        knn,\n        k_nearest_demo,\n        drops_photons,\n", 1);
    std::fs::write(scratch.join("systems/registry.rs"), &edited).unwrap();
    let (old, new): (Vec<&str>, Vec<&str>) = (registry.lines().collect(), edited.lines().collect());
    assert_eq!(new.len(), old.len() + 2, "the registry gains exactly two lines");
    assert!(old.iter().all(|l| new.contains(l)), "no registry line changes");

    let target = scratch.join("target");
    seed_target(&target.join("debug"));
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(&cargo)
        .args(["test", "--test", "conformance", "--", "every_gather_variant", "registry_lists", "--nocapture", "--test-threads", "1"])
        .current_dir(&scratch)
        .env("CARGO_TARGET_DIR", &target)
        .env("CARGO_PROFILE_DEV_OPT_LEVEL", "0")
        .output()
        .unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(!out.status.success(), "the broken gather must fail the suite:\n{text}");
    assert!(text.contains("gather `k_nearest_demo` passed"), "the new gather is checked and passes:\n{text}");
    assert!(text.contains("gather `drops_photons` FAILED"), "the broken gather is named:\n{text}");
    assert!(text.contains("failed the gather conformance suite") && text.contains("gather `drops_photons`:"), "the failure names it:\n{text}");
    assert!(text.contains("configuration gather=k_nearest_demo/"), "the extreme-case configurations include it:\n{text}");

    let bin = target.join("debug/photonlab");
    let stages = Command::new(&bin).arg("stages").output().unwrap();
    let listing = String::from_utf8_lossy(&stages.stdout);
    assert!(listing.contains("k_nearest_demo") && listing.contains("drops_photons"), "`photonlab stages` lists both:\n{listing}");
    let runs = scratch.join("runs");
    let render = Command::new(&bin)
        .args(["render", "scenes/cornell_box_reflective_sphere.obj", "--size", "16", "16", "--no-trace", "--quiet", "--set", "gather=k_nearest_demo"])
        .arg("--out")
        .arg(&runs)
        .current_dir(&scratch)
        .output()
        .unwrap();
    assert!(render.status.success(), "render with --set gather=k_nearest_demo: {}", String::from_utf8_lossy(&render.stderr));
    let report = std::fs::read_dir(&runs).unwrap().flatten().next().map(|d| std::fs::read_to_string(d.path().join("report.json")).unwrap()).unwrap();
    assert!(report.contains("\"k_nearest_demo\""), "the report's plan names the new gather");
    let _ = std::fs::remove_dir_all(&scratch);
}
