//! Seed-dialect text through the scene dispatch (`scene::load::load_scene_bytes` on a
//! `.obj` path: the seed parser when a seed-only keyword is present, tobj otherwise), then
//! the scene build.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;
mod common;

fuzz_target!(|data: &[u8]| {
    // Textures and MTL files are looked up in a directory that does not exist: a
    // `texture_file` line must be an error at its line, not a panic.
    let file = Path::new("/nonexistent-fuzz-dir/fuzz.obj");
    if let Some(desc) = common::check(photonlab::scene::load::load_scene_bytes(data, file), file, data) {
        let _ = photonlab::scene::Scene::build(desc);
    }
});
