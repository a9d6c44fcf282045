//! Plain OBJ + MTL through the scene dispatch (`scene::load_scene` on a `.obj` file: tobj
//! unless a seed-only keyword makes it the seed dialect). The input is split at
//! its first NUL byte: the OBJ text before it, the MTL text (file `m.mtl`, which the
//! OBJ may name with `mtllib m.mtl`) after it. Files go to a per-process directory.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
mod common;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("photonlab-fuzz-obj-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&d);
    d
}

fuzz_target!(|data: &[u8]| {
    let (obj, mtl) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &b""[..]),
    };
    let d = dir();
    let (obj_path, mtl_path) = (d.join("f.obj"), d.join("m.mtl"));
    if std::fs::write(&obj_path, obj).is_err() || std::fs::write(&mtl_path, mtl).is_err() {
        return;
    }
    let result = photonlab::scene::load_scene(&obj_path);
    let names_mtl = result.as_ref().err().is_some_and(|e| format!("{e:#}").contains(&*mtl_path.to_string_lossy()));
    let (file, input) = if names_mtl { (mtl_path, mtl) } else { (obj_path, obj) };
    if let Some(desc) = common::check(result, &file, input) {
        let _ = photonlab::scene::Scene::build(desc);
    }
});
