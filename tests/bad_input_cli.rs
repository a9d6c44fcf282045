//! Files that are not scenes, warnings and `--strict`, as a user meets them on the command
//! line: every refusal exits non-zero with the file's line and column and leaves the
//! output directory's parent as it was (empty here); warnings reach the terminal and
//! `report.json` `warnings`, and under `--strict` they are errors before any directory is
//! made.
mod common;
use common::repo;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn photonlab(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_photonlab")).args(args).current_dir(cwd).output().unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("photonlab-badcli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Entries of `dir` (which must exist).
fn entries(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir).unwrap().flatten().map(|e| e.path()).collect()
}

/// A lit plain OBJ (a floor and an emitting quad, MTL beside it) with `extra` lines.
fn lit_obj(dir: &Path, name: &str, extra: &str) -> PathBuf {
    std::fs::write(dir.join("lit.mtl"), "newmtl floor\nKd 0.5 0.5 0.5\nnewmtl lamp\nKd 0 0 0\nKe 5 5 5\n").unwrap();
    let text = format!(
        "mtllib lit.mtl\nv -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nv -0.2 1 -0.2\nv 0.2 1 -0.2\nv 0.2 1 0.2\nv -0.2 1 0.2\n\
         usemtl floor\nf 1 4 3 2\nusemtl lamp\nf 5 6 7 8\n{extra}"
    );
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn render_refuses_what_is_not_a_scene_and_writes_nothing() {
    let dir = tmp("render");
    let runs = dir.join("runs");
    std::fs::create_dir_all(&runs).unwrap();
    let ring = std::fs::read(repo().join("scenes/reflective_ring.obj")).unwrap();
    let files: Vec<(&str, Vec<u8>, &str)> = vec![
        ("junk.txt", b"hello world\nthis is not a scene\n".to_vec(), "junk.txt:1:1: not a scene: photonlab does not read `.txt` files"),
        ("junk.obj", b"hello world\nthis is not a scene\n".to_vec(), "junk.obj:1:1: not a scene: no vertex, face or shape found"),
        ("empty.obj", Vec::new(), "empty.obj:1:1: not a scene: no vertex, face or shape found"),
        ("some_mitsuba_scene.xml", b"<scene version=\"3.0.0\">\n</scene>\n".to_vec(), "some_mitsuba_scene.xml:1:1: the scene has no <sensor>"),
        ("ring.ply", ring, "ring.ply:1:1: PLY meshes are not scenes of their own"),
        ("misspelt.obj", b"materail\ndifuse 1 1 1\n".to_vec(), "misspelt.obj:1:1: not a scene: no vertex, face or shape found; skipped 2 line(s)"),
    ];
    for (name, bytes, want) in files {
        let f = dir.join(name);
        std::fs::write(&f, bytes).unwrap();
        let o = photonlab(&["render", f.to_str().unwrap(), "--size", "8", "8", "--out", runs.to_str().unwrap(), "-q"], &dir);
        assert!(!o.status.success(), "{name} rendered");
        assert!(stderr(&o).contains(&format!("{}", dir.join(want).display())), "{name}: {}", stderr(&o));
        assert!(entries(&runs).is_empty(), "{name} left {:?}", entries(&runs));
    }
}

/// An experiment whose `scene` is not a scene fails at load with the experiment's own
/// position of the field and the loader's message; a sweep fails so before any run starts,
/// at the run's `"scene=..."` entry. Nothing is left in the output parent.
#[test]
fn experiments_name_the_scene_field_of_a_file_that_is_not_a_scene() {
    let dir = tmp("experiment");
    let runs = dir.join("runs");
    std::fs::create_dir_all(&runs).unwrap();
    std::fs::write(dir.join("junk.obj"), "hello world\n").unwrap();
    let ring = repo().join("scenes/reflective_ring.obj");
    let cases = [
        ("single.ron", "(\n  name: \"single\",\n  scene: \"junk.obj\",\n  resolution: (8, 8),\n)\n".to_string(), "single.ron:3:3: scene `"),
        (
            "sweep.ron",
            format!(
                "(\n  scene: {ring:?},\n  resolution: (8, 8),\n  stages: (shade: direct(spp: 1)),\n  sweep: (runs: [\n    (name: \"fine\"),\n    (name: \"bad\", set: [\"scene=junk.obj\"]),\n  ]),\n)\n"
            ),
            "sweep.ron:7:25: scene `",
        ),
    ];
    for (name, text, want) in cases {
        let f = dir.join(name);
        std::fs::write(&f, text).unwrap();
        let o = photonlab(&["run", f.to_str().unwrap(), "--out", runs.to_str().unwrap()], &dir);
        let err = stderr(&o);
        assert!(!o.status.success(), "{name}: ran");
        assert!(err.contains(&format!("{}", dir.join(want).display())), "{name}: {err}");
        assert!(err.contains("junk.obj:1:1: not a scene: no vertex, face or shape found"), "{name}: {err}");
        assert!(!String::from_utf8_lossy(&o.stdout).contains("[1/2]"), "{name}: a run started");
        assert!(entries(&runs).is_empty(), "{name} left {:?}", entries(&runs));
    }
}

/// Warnings go to the terminal and to `report.json`; `--strict` makes them errors before
/// any directory exists.
#[test]
fn warnings_reach_the_terminal_and_the_report_and_strict_refuses_them() {
    let dir = tmp("warnings");
    let runs = dir.join("runs");
    std::fs::create_dir_all(&runs).unwrap();
    let skipped = lit_obj(&dir, "skipped.obj", "hello there\ncstype bezier\n");
    let unlit = dir.join("unlit.obj");
    std::fs::write(&unlit, "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nf 1 3 2\n").unwrap();
    let cases = [
        (&skipped, "skipped 2 line(s) photonlab does not read (line 14 `hello`, line 15 `cstype`)"),
        (&unlit, "only the backdrop will be visible: the scene has no light source"),
    ];
    for (scene, want) in cases {
        let stem = scene.file_stem().unwrap().to_str().unwrap();
        let base =
            ["render", scene.to_str().unwrap(), "--size", "8", "8", "--spp", "1", "--shade", "direct", "--out", runs.to_str().unwrap(), "-q", "--no-trace"];
        let strict = photonlab(&[&base[..], &["--strict", "--name", "strict"]].concat(), &dir);
        assert!(!strict.status.success(), "{stem}: --strict ran");
        assert!(stderr(&strict).contains("--strict: ") && stderr(&strict).contains(want), "{stem}: {}", stderr(&strict));
        assert!(entries(&runs).is_empty(), "{stem}: --strict left {:?}", entries(&runs));
        let o = photonlab(&[&base[..], &["--name", stem]].concat(), &dir);
        assert!(o.status.success(), "{stem}: {}", stderr(&o));
        assert!(stderr(&o).lines().any(|l| l.starts_with("warning: ") && l.contains(want)), "{stem}: {}", stderr(&o));
        let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(runs.join(stem).join("report.json")).unwrap()).unwrap();
        let warnings: Vec<&str> = report["warnings"].as_array().unwrap().iter().filter_map(|w| w.as_str()).collect();
        assert!(warnings.iter().any(|w| w.contains(want)), "{stem}: {warnings:?}");
        std::fs::remove_dir_all(runs.join(stem)).unwrap();
    }
    // A scene with a light and no skipped line has no such warning.
    let clean = lit_obj(&dir, "clean.obj", "");
    let o = photonlab(
        &["render", clean.to_str().unwrap(), "--size", "8", "8", "--spp", "1", "--shade", "direct", "--out", runs.to_str().unwrap(), "-q", "--no-trace"],
        &dir,
    );
    assert!(o.status.success() && !stderr(&o).contains("no light source") && !stderr(&o).contains("skipped"), "{}", stderr(&o));
}

/// A camera that looks away from every surface: the render warns that only the backdrop
/// will be visible (the image is the backdrop alone).
#[test]
fn a_camera_looking_away_is_warned_about() {
    let dir = tmp("away");
    let text = std::fs::read_to_string(repo().join("scenes/cornell_mirror.ron")).unwrap();
    let scene = dir.join("away.ron");
    let looking_at = "camera: (position: (0, 0, 5), look_at: (0, 0, 0)";
    assert!(text.contains(looking_at), "the RON Cornell box's camera moved");
    std::fs::write(&scene, text.replace(looking_at, "camera: (position: (0, 0, 100), look_at: (0, 0, 200)")).unwrap();
    let o = photonlab(
        &[
            "render",
            scene.to_str().unwrap(),
            "--size",
            "8",
            "8",
            "--spp",
            "1",
            "--shade",
            "direct",
            "--out",
            dir.join("runs").to_str().unwrap(),
            "-q",
            "--no-trace",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("only the backdrop will be visible: no camera ray meets a surface"), "{}", stderr(&o));
}
