//! The RON scene parser (`scene::ron_scene::parse_ron_scene`), then the scene build.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;
mod common;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let file = Path::new("fuzz.ron");
    let result = photonlab::scene::ron_scene::parse_ron_scene(text, file, Path::new("/nonexistent-fuzz-dir"));
    // A `mesh(obj: ...)` names a file that does not exist: its error is about that file.
    let mesh_error = result.as_ref().err().is_some_and(|e| format!("{e:#}").contains("mesh `"));
    if mesh_error {
        return;
    }
    if let Some(desc) = common::check(result, file, data) {
        let _ = photonlab::scene::Scene::build(desc);
    }
});
