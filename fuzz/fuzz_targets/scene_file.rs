//! The scene dispatch itself (`scene::load::load_scene_bytes`): the input's first byte
//! picks the file name's extension (known, unsupported, unknown, none), the rest is the
//! file. Every answer is a scene or an error at a line:column of the input, whatever the
//! extension says.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;
mod common;

const NAMES: [&str; 8] = ["f.obj", "f.OBJ", "f.ron", "f.xml", "f.ply", "f.txt", "f", "f.obj.bak"];

fuzz_target!(|data: &[u8]| {
    let Some((&pick, rest)) = data.split_first() else { return };
    let file = Path::new("/nonexistent-fuzz-dir").join(NAMES[pick as usize % NAMES.len()]);
    let result = photonlab::scene::load::load_scene_bytes(rest, &file);
    if result.as_ref().err().is_some_and(|e| format!("{e:#}").contains("mesh `")) {
        return;
    }
    if let Some(desc) = common::check(result, &file, rest) {
        let _ = photonlab::scene::Scene::build(desc);
    }
});
