//! The Mitsuba 3 XML loader (`scene::mitsuba::parse_mitsuba`), then the scene build. The
//! input is written to `fuzz.xml` in a directory of its own (the loader reads files: its
//! includes, meshes and textures are looked up beside it, and there are none).
#![no_main]
use libfuzzer_sys::fuzz_target;
mod common;

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("photonlab-fuzz-mitsuba-{}", std::process::id()));
    if std::fs::create_dir_all(&dir).is_err() {
        return;
    }
    let file = dir.join("fuzz.xml");
    if std::fs::write(&file, data).is_err() {
        return;
    }
    let result = photonlab::scene::mitsuba::parse_mitsuba(&file, &[]);
    if let Some(desc) = common::check(result, &file, data) {
        let _ = photonlab::scene::Scene::build(desc);
    }
});
