//! Outputs: a run never overwrites an earlier run's directory, and every file
//! is written under a temporary name and renamed, so a failure mid-write leaves no file
//! under the final name (and no stray temporary).
mod common;
use common::*;
use photonlab::film::io::write_atomically;
use photonlab::run::{RunOptions, run_to_dir};
use photonlab::trace::Tracer;
use std::path::{Path, PathBuf};

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("photonlab-outputs-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every file name in `dir`, sorted.
fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

fn small_experiment(trace: bool) -> photonlab::experiment::Experiment {
    let extra = format!("output: (trace: {trace}, debug: [\"photons\"])");
    experiment(
        &seed_scene("cornell_box_reflective_sphere.obj"),
        12,
        12,
        "photons: standard(count: 2000, caustic_count: 1000), shade: final_gather(spp: 1, gather_rays: 2)",
        &extra,
    )
}

#[test]
fn runs_never_overwrite_and_leave_no_temporaries() {
    let root = scratch("runs");
    // One Tracer per process: this is the only test here that installs it.
    let tracer = Tracer::init();
    assert!(tracer.is_some(), "no other tracer in this test binary");
    let exp = small_experiment(true);
    let (first, _) = run_to_dir(&exp, &root, Some("fixed"), tracer.as_ref(), &RunOptions::default()).unwrap();
    let names = files(&first);
    for f in ["image.exr", "image.png", "experiment.ron", "report.json", "trace.json", "photons.png"] {
        assert!(names.iter().any(|n| n == f), "{f} missing: {names:?}");
    }
    assert!(names.iter().all(|n| !n.contains(".partial") && !n.contains(".tmp")), "temporary files left: {names:?}");
    // The trace was renamed only once complete: it parses as JSON with stage spans.
    let trace: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(first.join("trace.json")).unwrap()).unwrap();
    assert!(trace.as_array().is_some_and(|a| a.iter().any(|e| e["cat"] == "stage")), "no stage span in trace.json");
    let report_before = std::fs::read(first.join("report.json")).unwrap();

    // The same name again is refused and the first run is left as it was.
    let Err(e) = run_to_dir(&exp, &root, Some("fixed"), tracer.as_ref(), &RunOptions::default()) else { panic!("a second run named `fixed` was allowed") };
    assert!(format!("{e:#}").contains("never overwrites"), "{e:#}");
    assert_eq!(std::fs::read(first.join("report.json")).unwrap(), report_before);
    assert_eq!(files(&first), names);

    // Without a name, two runs of one experiment in the same second get two directories.
    let exp = small_experiment(false);
    let (a, _) = run_to_dir(&exp, &root, None, None, &RunOptions::default()).unwrap();
    let (b, _) = run_to_dir(&exp, &root, None, None, &RunOptions::default()).unwrap();
    assert_ne!(a, b);
    assert!(a.join("report.json").exists() && b.join("report.json").exists());
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn a_failure_mid_write_leaves_no_file_under_the_final_name() {
    let dir = scratch("fail");
    let target = dir.join("image.png");
    // The writer puts half an image in the temporary file, then fails.
    let r = write_atomically(&target, |tmp| {
        std::fs::write(tmp, b"\x89PNG half")?;
        anyhow::bail!("simulated failure mid-write")
    });
    assert!(r.is_err());
    assert!(!target.exists(), "a half-written file under the final name");
    assert_eq!(files(&dir), Vec::<String>::new(), "the temporary is removed too");

    // A failed rewrite leaves the earlier complete file untouched.
    write_atomically(&target, |tmp| Ok(std::fs::write(tmp, b"complete")?)).unwrap();
    let r = write_atomically(&target, |tmp| {
        std::fs::write(tmp, b"trunc")?;
        anyhow::bail!("simulated failure")
    });
    assert!(r.is_err());
    assert_eq!(std::fs::read(&target).unwrap(), b"complete");
    assert_eq!(files(&dir), vec!["image.png".to_string()]);

    // The real image writers go through the same path: an unwritable target is an error
    // and leaves nothing behind.
    let film = photonlab::film::Film::new(4, 4);
    let missing = dir.join("no-such-dir").join("image.exr");
    assert!(photonlab::film::write_exr(&film, &missing).is_err());
    assert!(!missing.exists());
    let _ = std::fs::remove_dir_all(&dir);
}
