//! The command line on Mitsuba scene files: `-D` parameters and the film's size as the
//! render's default, bad files refused with their position (non-zero exit, no run
//! directory), and `reference --mitsuba` without Mitsuba saying how to install it.
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn photonlab(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_photonlab")).args(args).current_dir(cwd).output().unwrap()
}

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("photonlab-mitsuba-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const SENSOR: &str = r#"<sensor type="perspective"><float name="fov" value="40"/><film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film></sensor>"#;

#[test]
fn bad_scene_files_fail_at_their_place_and_write_nothing() {
    let dir = scratch("bad");
    let runs = dir.join("runs");
    let body = |b: &str| format!("<scene version=\"3.0.0\">\n{SENSOR}\n{b}\n</scene>\n");
    std::fs::write(dir.join("a.xml"), "<scene version=\"3.0.0\">\n  <include filename=\"b.xml\"/>\n</scene>\n").unwrap();
    std::fs::write(dir.join("b.xml"), "<scene version=\"3.0.0\">\n  <include filename=\"a.xml\"/>\n</scene>\n").unwrap();
    let cases = [
        ("malformed", "<scene version=\"3.0.0\">\n<shape type=\"cube\">\n</scene>\n".to_string(), "bad.xml:3:1: malformed XML"),
        ("unknown plugin", body("<shape type=\"teapot\"/>"), "bad.xml:3:1: unsupported shape type `teapot`"),
        (
            "missing mesh",
            body("<shape type=\"ply\"><string name=\"filename\" value=\"gone.ply\"/></shape>"),
            "bad.xml:3:50: shape `ply`: cannot open mesh file",
        ),
        ("no default", body("<shape type=\"cube\"><transform name=\"to_world\"><scale value=\"$s\"/></transform></shape>"), "bad.xml:3:61: `$s` has no value"),
        ("include cycle", body("<include filename=\"a.xml\"/>"), "b.xml:2:22: <include> cycle"),
        (
            "not a number",
            body("<shape type=\"sphere\"><point name=\"center\" x=\"1\" y=\"two\" z=\"0\"/></shape>"),
            "bad.xml:3:52: `y`: expected a number, found `two`",
        ),
    ];
    for (what, text, needle) in cases {
        std::fs::write(dir.join("bad.xml"), &text).unwrap();
        let o = photonlab(&["render", "bad.xml", "--out", runs.to_str().unwrap(), "-q"], &dir);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{what}: should fail");
        assert!(err.contains(needle), "{what}: expected `{needle}` in: {err}");
        assert!(!runs.exists(), "{what}: a run directory was written");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn defines_and_the_film_size_reach_the_render() {
    let dir = scratch("defines");
    let scene = repo().join("scenes/cbox/cbox.xml");
    let o = photonlab(
        &[
            "render",
            scene.to_str().unwrap(),
            "-D",
            "res=12",
            "-D",
            "right_sphere=white",
            "--shade",
            "path",
            "--spp",
            "1",
            "--out",
            dir.to_str().unwrap(),
            "--name",
            "r",
            "-q",
            "--no-trace",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("r/report.json")).unwrap()).unwrap();
    assert_eq!(report["resolution"], serde_json::json!([12, 12]), "the film's $res from -D is the default size");
    assert!(report["load_seconds"].as_f64().is_some_and(|s| s > 0.0));
    let exp = std::fs::read_to_string(dir.join("r/experiment.ron")).unwrap();
    assert!(exp.contains("right_sphere") && exp.contains("scene_defines"), "the experiment as run records the parameters: {exp}");
    // --size wins over the film.
    let o = photonlab(
        &[
            "render",
            scene.to_str().unwrap(),
            "--size",
            "6",
            "4",
            "--shade",
            "path",
            "--spp",
            "1",
            "--out",
            dir.to_str().unwrap(),
            "--name",
            "s",
            "-q",
            "--no-trace",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("s/report.json")).unwrap()).unwrap();
    assert_eq!(report["resolution"], serde_json::json!([6, 4]));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn mitsuba_reference_without_mitsuba_says_how_to_install_it() {
    let dir = scratch("nomitsuba");
    let scene = repo().join("scenes/cbox/cbox.xml");
    let o = Command::new(env!("CARGO_BIN_EXE_photonlab"))
        .args(["reference", scene.to_str().unwrap(), "--mitsuba", "--spp", "128", "--out", dir.to_str().unwrap()])
        .env("PHOTONLAB_PYTHON", dir.join("no-such-python"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("pip install mitsuba") && err.contains("PHOTONLAB_PYTHON"), "{err}");
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "nothing written");
    let _ = std::fs::remove_dir_all(&dir);
}
