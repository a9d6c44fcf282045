//! The seed dialect parser (`scene::seed::parse_seed`), then the scene build.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;
mod common;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let file = Path::new("fuzz.obj");
    // Textures are looked up in a directory that does not exist: a `texture_file` line
    // must be an error at its line, not a panic.
    if let Some(desc) = common::check(photonlab::scene::seed::parse_seed(text, file, Path::new("/nonexistent-fuzz-dir")), file, data) {
        let _ = photonlab::scene::Scene::build(desc);
    }
});
