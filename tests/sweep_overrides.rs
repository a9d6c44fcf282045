//! Command-line overrides that a sweep's runs replace (a warning naming both, recorded in
//! each run's report, an error under `--strict` before any directory exists), and what
//! `photonlab slurm` prints and writes: the submit line exactly as the script's header
//! gives it, shell-quoted; the merge job's log beside the array's; one array per thread
//! count; finished runs left out on a second call. The real Slurm is in
//! `tests/slurm_real.rs`.
mod common;
use common::repo;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn photonlab(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_photonlab")).args(args).current_dir(cwd).output().unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("photonlab-overrides-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn text(o: &Output) -> (String, String) {
    (String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

/// Four runs: photons 1000 / 2000 crossed with threads 1 / 2, 8x8, on the ring.
fn write_sweep(dir: &Path) -> PathBuf {
    let scene = repo().join("scenes/reflective_ring.obj");
    let f = dir.join("grid.ron");
    std::fs::write(
        &f,
        format!(
            "(\n  name: \"grid\",\n  scene: {scene:?},\n  resolution: (8, 8),\n  output: (trace: false),\n  stages: (shade: photon_direct_vis(spp: 1, shadow_samples: 1), photons: standard(count: 1000, caustic_count: 0)),\n  sweep: (grid: [(\"photons.count\", [\"1000\", \"2000\"]), (\"threads\", [\"1\", \"2\"])]),\n)\n"
        ),
    )
    .unwrap();
    f
}

#[test]
fn a_set_that_the_sweep_replaces_is_a_warning_each_run_records_and_strict_refuses() {
    let dir = tmp("run");
    let runs = dir.join("runs");
    std::fs::create_dir_all(&runs).unwrap();
    let f = write_sweep(&dir);
    let args = ["run", f.to_str().unwrap(), "--out", runs.to_str().unwrap(), "--name", "s", "--set", "photons.count=2000", "--seed", "3", "-q"];
    let o = photonlab(&[&args[..], &["--strict"]].concat(), &dir);
    let (_, err) = text(&o);
    assert!(!o.status.success(), "--strict ran a sweep that drops a --set");
    assert!(
        err.contains("--strict: 1 warning(s)") && err.contains("--set photons.count=2000 is replaced by the sweep's own overrides in 2 of 4 run(s)"),
        "{err}"
    );
    assert_eq!(std::fs::read_dir(&runs).unwrap().count(), 0, "--strict made a directory");
    let o = photonlab(&args, &dir);
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let warning = "warning: --set photons.count=2000 is replaced by the sweep's own overrides in 2 of 4 run(s) (000-photons.count-1000_threads-1 uses photons.count=1000; 001-photons.count-1000_threads-2 uses photons.count=1000)";
    assert!(err.contains(warning), "{err}");
    assert!(!err.contains("--seed 3"), "no run sets the seed: {err}");
    for (run, replaced) in [("000-photons.count-1000_threads-1", true), ("001-photons.count-1000_threads-2", true), ("002-photons.count-2000_threads-1", false)]
    {
        let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(runs.join("s").join(run).join("report.json")).unwrap()).unwrap();
        let w: Vec<&str> = report["warnings"].as_array().unwrap().iter().filter_map(|w| w.as_str()).collect();
        let want = "--set photons.count=2000 (command line) was replaced by this run's own override photons.count=1000: the run used the sweep's value";
        assert_eq!(w.contains(&want), replaced, "{run}: {w:?}");
        // The value the run used is the sweep's, as the warning says.
        let photons = report["plan"].as_array().unwrap().iter().find(|p| p["slot"] == "photons").unwrap()["params"].as_str().unwrap().to_string();
        assert!(photons.contains(if replaced { "count:1000" } else { "count:2000" }), "{run}: {photons}");
    }
}

/// `photonlab slurm`: the override warning (and `--strict` refusing it before writing), the
/// submit line as the header gives it, the merge job's `--output`, one array per thread
/// count, and a second call after some runs finished submitting only the others.
#[test]
fn slurm_prints_the_quoted_submit_line_and_groups_runs_by_threads() {
    let dir = tmp("slurm");
    let f = write_sweep(&dir);
    let out = dir.join("shared dir's");
    let base = ["slurm", f.to_str().unwrap(), "--out", out.to_str().unwrap()];
    let o = photonlab(&[&base[..], &["--set", "threads=4", "--strict"]].concat(), &dir);
    assert!(!o.status.success() && text(&o).1.contains("--set threads=4 is replaced by the sweep's own overrides in 4 of 4 run(s)"), "{:?}", text(&o));
    assert!(!out.exists(), "--strict wrote the script or its directory");

    let o = photonlab(&base, &dir);
    let (stdout, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let script = std::fs::read_to_string(out.join("grid.sbatch")).unwrap();
    let submit = stdout.lines().find_map(|l| l.strip_prefix("submit: ")).expect("a submit line").to_string();
    assert!(script.contains(&format!("#   {submit}\n")), "the printed line is the header's:\n{submit}\n{script}");
    let dir_q = "'".to_string() + &out.join("grid").display().to_string().replace('\'', r"'\''");
    assert!(submit.contains(&format!("--array=0,2 --cpus-per-task=1 '{}.sbatch'", out.join("grid").display().to_string().replace('\'', r"'\''"))), "{submit}");
    assert!(submit.contains("--array=1,3 --cpus-per-task=2 "), "{submit}");
    let dir_escaped = out.join("grid").display().to_string().replace('\'', r"'\''");
    assert!(submit.contains(&format!("'--output={dir_escaped}/slurm-report-%j.out'")), "the merge job logs beside the array: {submit}");
    assert!(!script.contains("#SBATCH --array"), "two arrays: the script has no single --array: {script}");
    assert!(script.contains(&format!("#SBATCH --output={dir_q}/slurm-%A_%a.out'")), "{script}");

    // Two runs finish (as tasks of the array would), then the same command again.
    for t in ["0", "3"] {
        let o = photonlab(&["run", f.to_str().unwrap(), "--task", t, "--out", out.to_str().unwrap(), "-q"], &dir);
        assert!(o.status.success(), "{:?}", text(&o));
    }
    let o = photonlab(&base, &dir);
    let (stdout, _) = text(&o);
    assert!(stdout.contains("2 of 4 runs are finished") && stdout.contains("the submit line covers the 2 others"), "{stdout}");
    let submit = stdout.lines().find_map(|l| l.strip_prefix("submit: ")).unwrap();
    assert!(submit.contains("--array=2 --cpus-per-task=1 ") && submit.contains("--array=1 --cpus-per-task=2 "), "{submit}");
    // `report` names the indices still to run.
    let o = photonlab(&["report", out.join("grid").to_str().unwrap()], &dir);
    assert!(text(&o).0.contains("their array indices: 1-2"), "{:?}", text(&o));
    // One array of N CPUs when asked.
    let o = photonlab(&[&base[..], &["--cpus-per-task", "3"]].concat(), &dir);
    let submit = text(&o).0.lines().find_map(|l| l.strip_prefix("submit: ").map(str::to_string)).unwrap();
    assert!(submit.starts_with("jid=$(sbatch --parsable --array=1-2 --cpus-per-task=3 "), "{submit}");
    assert!(!photonlab(&[&base[..], &["--cpus-per-task", "0"]].concat(), &dir).status.success(), "0 CPUs is refused");
}
