//! RON scene text through the scene dispatch (`scene::load::load_scene_bytes` on a `.ron`
//! path), then the scene build.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;
mod common;

fuzz_target!(|data: &[u8]| {
    let file = Path::new("/nonexistent-fuzz-dir/fuzz.ron");
    let result = photonlab::scene::load::load_scene_bytes(data, file);
    // A `mesh(obj: ...)` names a file that does not exist: its error is about that file.
    let mesh_error = result.as_ref().err().is_some_and(|e| format!("{e:#}").contains("mesh `"));
    if mesh_error {
        return;
    }
    if let Some(desc) = common::check(result, file, data) {
        let _ = photonlab::scene::Scene::build(desc);
    }
});
