//! Every seed scene renders with every shading variant without NaN or Inf, and bad scene
//! files are errors with a location, never panics.
mod common;
use common::*;
use std::process::Command;

const SCENES: [&str; 5] =
    ["cornell_box.obj", "cornell_box_diffuse_sphere.obj", "cornell_box_reflective_sphere.obj", "reflective_ring.obj", "bunny_1k_test.obj"];

#[test]
fn every_seed_scene_renders_finite_with_every_shader() {
    let shaders = [
        "shade: path(spp: 2)",
        "shade: direct(spp: 1, shadow_samples: 2)",
        "photons: standard(count: 5000, caustic_count: 5000), shade: photon_direct_vis(spp: 1)",
        "photons: standard(count: 5000, caustic_count: 5000), shade: final_gather(spp: 1, gather_rays: 4)",
    ];
    for scene in SCENES {
        for shade in shaders {
            let out = render(&experiment(&seed_scene(scene), 64, 64, shade, ""));
            assert_eq!(out.film.count_nan_inf(), (0, 0), "{scene} with {shade}");
            assert_eq!(out.report.image.nan_pixels + out.report.image.inf_pixels, 0);
            // Every scene is lit: a black image would mean a broken loader or camera.
            assert!(out.film.mean().max_element() > 1e-3, "{scene} with {shade} is black");
        }
    }
}

fn run_scene(text: &str, name: &str) -> (bool, String) {
    let dir = std::env::temp_dir().join(format!("photonlab-badscene-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(name);
    std::fs::write(&file, text).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_photonlab"))
        .args(["render", file.to_str().unwrap(), "--size", "8", "8", "--shade", "direct", "--out", dir.join("runs").to_str().unwrap(), "-q"])
        .output()
        .unwrap();
    (o.status.success(), String::from_utf8_lossy(&o.stderr).into_owned())
}

#[test]
fn bad_scene_files_fail_with_their_location() {
    let good = std::fs::read_to_string(repo().join("scenes/cornell_box.obj")).unwrap();
    let cases: Vec<(&str, String, &str)> = vec![
        ("unknown_keyword.obj", good.replacen("v -1 -1 -1", "vertex -1 -1 -1", 1), ":26:1:"),
        ("index.obj", good.replacen("f 5 7 8 6", "f 5 7 8 60", 1), ":35:"),
        ("truncated.obj", good[..good.find("up").unwrap()].to_string(), ".obj:"),
        ("texture.obj", good.replacen("diffuse 0.84 0.84 0.84", "texture_file missing.ppm", 1), "missing.ppm"),
        ("nan.obj", good.replacen("v 1 -1 -1", "v 1 NaN -1", 1), ":27:"),
        (
            "bad.ron",
            "(camera: (position: (0, 0, 5), look_at: (0, 0, 0), up: (0, 1, 0), fov: 30), shapes: [sphere(center: (0,0,0) radius: 1)])".into(),
            ".ron:1:",
        ),
    ];
    for (name, text, want) in cases {
        let (ok, err) = run_scene(&text, name);
        assert!(!ok, "{name} was accepted");
        assert!(err.contains(want), "{name}: error does not point at {want}: {err}");
        assert!(!err.contains("panicked"), "{name} panicked: {err}");
    }
}
