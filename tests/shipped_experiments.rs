//! Every experiment file the repository ships parses, every run of its sweep applies its
//! overrides, and every scene and reference it names exists and loads: a renamed scene,
//! a mistyped `--set` path in a sweep or a stale variant name fails here, not in front of
//! a user.
mod common;
use common::repo;
use photonlab::experiment::Experiment;
use photonlab::sweep::plan::{expand, run_experiment};
use std::path::{Path, PathBuf};

fn ron_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())).map(|e| e.unwrap().path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            ron_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "ron") {
            out.push(p);
        }
    }
}

fn check(exp: &Experiment, what: &str) {
    assert!(exp.scene.is_file(), "{what}: scene {} missing", exp.scene.display());
    photonlab::run::load_scene(exp).unwrap_or_else(|e| panic!("{what}: {e:#}"));
    if let Some(r) = &exp.reference {
        assert!(r.is_file(), "{what}: reference {} missing", r.display());
    }
}

#[test]
fn every_shipped_experiment_and_sweep_run_loads() {
    let mut files = Vec::new();
    ron_files(&repo().join("experiments"), &mut files);
    assert!(files.len() >= 15, "{} experiment files", files.len());
    let mut runs = 0;
    for f in &files {
        let exp = Experiment::load(f).unwrap_or_else(|e| panic!("{}: {e:#}", f.display()));
        check(&exp, &f.display().to_string());
        if let Some(sweep) = &exp.sweep {
            for run in expand(sweep) {
                let r = run_experiment(&exp, f, &run).unwrap_or_else(|e| panic!("{}: {e:#}", f.display()));
                check(&r, &format!("{} run {}", f.display(), run.name));
                runs += 1;
            }
        }
    }
    // vs_seed.ron and vs_mitsuba.ron alone hold 24 runs.
    assert!(runs >= 24, "{runs} sweep runs");
}
