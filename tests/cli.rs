//! The command line end to end: run directories, report keys, traces, errors.
mod common;
use common::repo;
use std::path::Path;
use std::process::Command;

fn photonlab(args: &[&str], cwd: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_photonlab")).args(args).current_dir(cwd).output().unwrap()
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("photonlab-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn run_writes_a_complete_run_directory() {
    let out = tmp("run");
    let exp = repo().join("experiments/cornell_mirror.ron");
    let o = photonlab(
        &[
            "run",
            exp.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--name",
            "r1",
            "--threads",
            "2",
            "--seed",
            "7",
            // Enough rows (~0.1 s of work) that the second worker joins in even when
            // the machine is busy: at 32x32, 2 spp one worker sometimes did every row.
            "--size",
            "64",
            "64",
            "--shade",
            "path",
            "--spp",
            "8",
            "--quiet",
        ],
        &repo(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dir = out.join("r1");
    for f in ["image.exr", "image.png", "experiment.ron", "report.json", "trace.json"] {
        assert!(dir.join(f).exists(), "missing {f}");
    }
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    for key in ["experiment", "scene", "seed", "threads", "resolution", "stages", "skipped", "counters", "memory_bytes", "total_seconds", "image", "error"] {
        assert!(report.get(key).is_some(), "report.json lacks {key}");
    }
    assert_eq!(report["seed"], 7);
    assert_eq!(report["threads"], 2);
    assert_eq!(report["resolution"], serde_json::json!([64, 64]));
    assert!(report["counters"]["camera_rays"].as_u64().unwrap() >= 64 * 64 * 8);
    assert!(report["counters"]["shadow_rays"].as_u64().unwrap() > 0);
    assert!(report["error"]["rmse"].as_f64().unwrap() > 0.0, "the experiment names a reference");
    assert_eq!(report["image"]["nan_pixels"], 0);
    let stages: Vec<&str> = report["stages"].as_array().unwrap().iter().map(|s| s["stage"].as_str().unwrap()).collect();
    assert!(stages.contains(&"shade") && stages.contains(&"camera_hits"), "{stages:?}");
    // The photon stage is left out for the path tracer, with its reason.
    assert!(report["skipped"].as_array().unwrap().iter().any(|s| s["stage"] == "photons"));

    // The trace is Chrome JSON with stage spans and work on more than one thread.
    let trace: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("trace.json")).unwrap()).unwrap();
    let events = trace.as_array().unwrap();
    assert_trace_well_formed(events);
    // One `stage` span for every stage the report times (its kind is the slice's category).
    let traced: std::collections::HashSet<String> =
        events.iter().filter(|e| e["cat"] == "stage" && e["ph"] == "B").filter_map(|e| e["args"]["name"].as_str()).map(str::to_string).collect();
    for s in &stages {
        assert!(traced.contains(*s), "no stage span for {s}: {traced:?}");
    }
    assert!(span_threads(events, "row") >= 2, "rows ran on one thread");

    // A photon-mapping run: its casting chunks are spans on more than one worker too.
    let mut args = vec!["run", exp.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend("--name photons --threads 2 --size 16 16 --set photons.count=60000 --set shade=photon_direct_vis(spp:1) --quiet".split(' '));
    let o = photonlab(&args, &repo());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let trace: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("photons/trace.json")).unwrap()).unwrap();
    let events = trace.as_array().unwrap();
    assert_trace_well_formed(events);
    assert!(span_threads(events, "photon_chunk") >= 2, "photon chunks ran on one thread");

    // --name is one directory name inside --out.
    for bad in ["../escaped", "/tmp/abs", "a/b"] {
        let o = photonlab(&["run", exp.to_str().unwrap(), "--out", out.to_str().unwrap(), "--name", bad, "--size", "8", "8", "--quiet"], &repo());
        assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("one directory name"), "{bad}");
    }
    assert!(!out.parent().unwrap().join("escaped").exists());
    // --name never overwrites.
    let again = photonlab(&["run", exp.to_str().unwrap(), "--out", out.to_str().unwrap(), "--name", "r1", "--size", "8", "8", "--quiet"], &repo());
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("already exists"));
}

#[test]
fn bad_experiment_fails_cleanly_and_writes_nothing() {
    let out = tmp("bad");
    let bad = out.join("bad.ron");
    std::fs::write(&bad, "(\n  scene: \"x.obj\",\n  stages: (shade: nope()),\n)").unwrap();
    let runs = out.join("runs");
    let o = photonlab(&["run", bad.to_str().unwrap(), "--out", runs.to_str().unwrap()], &repo());
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bad.ron:3:") && err.contains("nope") && err.contains("path"), "{err}");
    assert!(!runs.exists(), "a failed parse must write nothing");
    let o = photonlab(
        &["run", repo().join("experiments/cornell_mirror.ron").to_str().unwrap(), "--set", "shade.bogus=1", "--out", runs.to_str().unwrap()],
        &repo(),
    );
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("bogus"));
    assert!(!runs.exists());
}

#[test]
fn render_takes_a_scene_file() {
    let out = tmp("render");
    let scene = repo().join("scenes/reflective_ring.obj");
    let o = photonlab(
        &["render", scene.to_str().unwrap(), "--size", "24", "24", "--shade", "direct", "--spp", "1", "--out", out.to_str().unwrap(), "--name", "ring", "-q"],
        &repo(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("ring/image.exr").exists());
}

#[test]
fn reference_smaller_than_the_image_is_refused_before_rendering() {
    let out = tmp("smallref");
    let runs = out.join("runs");
    // 600x600 against the 500x500 reference: refused from the EXR header, before any
    // stage runs (an 8x8 image against the same file is fine: it is box-filtered down).
    let t = std::time::Instant::now();
    let o = photonlab(
        &["run", repo().join("experiments/cornell_mirror.ron").to_str().unwrap(), "--size", "600", "600", "--out", runs.to_str().unwrap(), "-q"],
        &repo(),
    );
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("500x500") && err.contains("600x600") && err.contains("at least as large"), "{err}");
    // Nothing was rendered or written (the default stages at 600x600 take seconds).
    assert!(!runs.exists(), "a refused run must write nothing");
    eprintln!("refused in {:?}", t.elapsed());
}

/// Errors found after the experiment parsed (a scene that is missing or does not parse, a
/// sweep whose `set` names an unknown variant) also leave nothing behind: no run
/// directory, no half-written trace, no empty `--out` root.
#[test]
fn failed_runs_after_parsing_write_nothing() {
    let out = tmp("latefail");
    let runs = out.join("runs");
    let bad_scene = out.join("bad.obj");
    // The seed dialect with a material colour that is not a number.
    std::fs::write(&bad_scene, "material\ndiffuse 0.8 abc 0.8\nreflective 0 0 0\nemitted 0 0 0\n").unwrap();
    let cases = [
        ("missing scene", "(scene: \"nowhere.obj\", resolution: (8, 8), output: (trace: true))".to_string(), "nowhere.obj"),
        ("bad scene", "(scene: \"bad.obj\", resolution: (8, 8))".to_string(), "abc"),
        (
            "bad sweep set",
            format!(
                "(scene: {:?}, resolution: (8, 8), sweep: (runs: [(name: \"a\", set: [\"shade=nope()\"])]))",
                repo().join("scenes/reflective_ring.obj").to_string_lossy()
            ),
            "nope",
        ),
    ];
    for (what, text, needle) in cases {
        let file = out.join("late.ron");
        std::fs::write(&file, text).unwrap();
        let o = photonlab(&["run", file.to_str().unwrap(), "--out", runs.to_str().unwrap(), "-q"], &out);
        assert!(!o.status.success(), "{what}: should fail");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{what}: {err}");
        assert!(!runs.exists(), "{what}: left {:?}", std::fs::read_dir(&runs).map(|d| d.flatten().map(|e| e.path()).collect::<Vec<_>>()));
    }
    // An --out root that already existed stays, empty.
    std::fs::create_dir_all(&runs).unwrap();
    let file = out.join("late.ron");
    std::fs::write(&file, "(scene: \"nowhere.obj\", resolution: (8, 8))").unwrap();
    assert!(!photonlab(&["run", file.to_str().unwrap(), "--out", runs.to_str().unwrap(), "-q"], &out).status.success());
    assert_eq!(std::fs::read_dir(&runs).unwrap().count(), 0);
}

/// Every span that begins ends, on its own thread, in order (what Perfetto and
/// chrome://tracing need to draw nested spans per thread track).
fn assert_trace_well_formed(events: &[serde_json::Value]) {
    let mut open: std::collections::HashMap<String, Vec<String>> = Default::default();
    for e in events {
        let tid = e["tid"].to_string();
        match e["ph"].as_str() {
            Some("B") => open.entry(tid).or_default().push(e["name"].to_string()),
            Some("E") => {
                let top = open.entry(tid.clone()).or_default().pop();
                assert!(top.is_some(), "an end without a begin on thread {tid}: {e}");
            }
            _ => {}
        }
    }
    assert!(open.values().all(Vec::is_empty), "spans left open: {open:?}");
}

/// Determinism, as a user sees it: the same experiment and seed give the same
/// `image.exr`, byte for byte, with 1 and 2 threads, for the shipped photon-mapping
/// experiment (photons, radiance photons, final gathering) and for SPPM.
#[test]
fn image_exr_is_byte_identical_with_one_and_two_threads() {
    let out = tmp("determinism");
    let exp = repo().join("experiments/cornell_mirror.ron");
    for (what, shade) in [("final_gather", "final_gather(spp: 1, gather_rays: 4)"), ("sppm", "sppm(passes: 2, photons_per_pass: 20000)")] {
        let image = |threads: &str| {
            let name = format!("{what}-{threads}");
            let args = [
                "run",
                exp.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--name",
                &name,
                "--threads",
                threads,
                "--size",
                "24",
                "24",
                "--set",
                "photons.count=20000",
                "--set",
                "photons.caustic_count=10000",
                "--set",
                &format!("shade={shade}"),
                "--no-trace",
                "--quiet",
            ];
            let o = photonlab(&args, &repo());
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            std::fs::read(out.join(&name).join("image.exr")).unwrap()
        };
        let (one, two) = (image("1"), image("2"));
        assert!(one.len() > 24 * 24 * 12, "{what}: image.exr is {} bytes", one.len());
        assert!(one == two, "{what}: image.exr differs between 1 and 2 threads");
    }
}

/// `--no-sweep` runs a sweep file's base experiment once, with the command line's `--set`
/// (the Table 2/3 scripts set one cell that way); without it every run's own `set` wins.
#[test]
fn no_sweep_runs_one_cell_of_a_sweep_file() {
    let out = tmp("nosweep");
    let exp = repo().join("experiments/paper/table3_irradiance_cache.ron");
    let args = |extra: &[&str]| {
        let mut a = vec![
            "run",
            exp.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--size",
            "8",
            "8",
            "--set",
            "photons.count=2000",
            "--set",
            "photons.caustic_count=500",
        ];
        a.extend_from_slice(extra);
        a.extend_from_slice(&["--no-trace", "--quiet"]);
        a.into_iter().map(String::from).collect::<Vec<String>>()
    };
    let run = |extra: &[&str]| {
        let a = args(extra);
        photonlab(&a.iter().map(String::as_str).collect::<Vec<_>>(), &repo())
    };
    let o = run(&["--no-sweep", "--name", "cell", "--set", "cache=merge_average(radius: 0.03, min_neighbors: 8)"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("cell/report.json")).unwrap()).unwrap();
    let cache = report["plan"].as_array().unwrap().iter().find(|p| p["slot"] == "cache").unwrap()["variant"].clone();
    assert_eq!(cache, "merge_average", "the command line's --set reached the run");
    assert!(report["error"]["rmse"].as_f64().is_some(), "the base experiment's ring reference is used");
    assert!(!out.join("cell/000-off").exists() && !out.join("cell/sweep.json").exists(), "no sweep ran");
    assert!(!run(&["--no-sweep", "--task", "0"]).status.success(), "--no-sweep and --task conflict");
}

/// The scene built into the binary stands in only for the default experiment's own scene
/// (so `photonlab` runs its default anywhere), and says so in the report; any other
/// missing path is an error, even one with the same file name.
#[test]
fn embedded_scene_only_for_the_default_experiment() {
    let out = tmp("embedded");
    let o = photonlab(
        &[
            "render",
            "/nonexistent/dir/cornell_box_reflective_sphere.obj",
            "--size",
            "4",
            "4",
            "--spp",
            "1",
            "--shade",
            "direct",
            "--out",
            out.to_str().unwrap(),
            "-q",
        ],
        &out,
    );
    assert!(!o.status.success(), "a wrong path rendered something");
    assert!(String::from_utf8_lossy(&o.stderr).contains("not found"), "{}", String::from_utf8_lossy(&o.stderr));
    // The default experiment from a directory without the repository's files.
    let o = photonlab(&["--size", "8", "8", "--shade", "direct", "--spp", "1", "--out", out.to_str().unwrap(), "--name", "d", "--no-trace", "-q"], &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report = std::fs::read_to_string(out.join("d/report.json")).unwrap();
    assert!(report.contains("built into the binary"), "{report}");
}

/// A display image (PNG) is refused as a reference: read as linear radiance it gave a
/// plausible-looking, wrong error (a run against its own PNG reported RMSE 0.44).
#[test]
fn png_reference_is_refused() {
    let out = tmp("pngref");
    let exp = repo().join("experiments/cornell_mirror.ron");
    let png = repo().join("refs/reflective_ring_photonlab_path.png");
    let o = photonlab(
        &["run", exp.to_str().unwrap(), "--size", "8", "8", "--reference", png.to_str().unwrap(), "--out", out.join("runs").to_str().unwrap(), "-q"],
        &repo(),
    );
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("not an OpenEXR file"), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!out.join("runs").exists());
}

/// How many threads ran spans of kind `name` (the slice category; the slice is named `row 7`).
fn span_threads(events: &[serde_json::Value], name: &str) -> usize {
    events.iter().filter(|e| e["cat"] == name).map(|e| e["tid"].to_string()).collect::<std::collections::HashSet<_>>().len()
}

/// Run flags given before a command that takes none are an error, not silently ignored
/// (`photonlab --out X compare a b` wrote to runs/).
#[test]
fn run_flags_before_other_commands_are_refused() {
    let out = tmp("flags");
    for args in [vec!["--out", "X", "compare", "a.exr", "b.exr"], vec!["--seed", "3", "stages"], vec!["--size", "8", "8", "report", "somewhere"]] {
        let o = photonlab(&args, &out);
        assert!(!o.status.success(), "{args:?}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("not apply to this command"), "{args:?}");
    }
    assert!(!out.join("runs").exists() && !out.join("X").exists());
    let o = photonlab(&["stages"], &out);
    assert!(o.status.success());
    // `stages` lists the experiment-wide choices too, so `direct_light` can be found.
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("direct_light") && text.contains("mis | ratio") && text.contains("light_sampling"), "{text}");
}
