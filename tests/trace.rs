//! `trace.json` as a reader of Perfetto sees it: slices named by what they are, each
//! stage of `report.json` on the thread that ran it and inside the run's slice, rows and
//! photon chunks on two worker threads inside their stage, plain arguments, and the run's
//! experiment, scene and plan in the metadata.
mod common;
use common::repo;
use serde_json::Value;
use std::collections::{HashMap, HashSet};

/// A slice: a `B` event and its matching `E` on the same thread.
#[derive(Debug, Clone)]
struct Slice {
    name: String,
    cat: String,
    tid: i64,
    start: f64,
    end: f64,
    /// Index of the enclosing slice on the same thread.
    parent: Option<usize>,
    args: Value,
}

/// Pairs each thread's `B` and `E` events as a stack (what Perfetto does with them);
/// panics on an `E` without a `B` or a slice left open.
fn slices(events: &[Value]) -> Vec<Slice> {
    let mut out: Vec<Slice> = Vec::new();
    let mut open: HashMap<i64, Vec<usize>> = HashMap::new();
    for e in events {
        let tid = e["tid"].as_i64().unwrap_or(-1);
        match e["ph"].as_str() {
            Some("B") => {
                let stack = open.entry(tid).or_default();
                out.push(Slice {
                    name: e["name"].as_str().unwrap().to_string(),
                    cat: e["cat"].as_str().unwrap_or("").to_string(),
                    tid,
                    start: e["ts"].as_f64().unwrap(),
                    end: f64::NAN,
                    parent: stack.last().copied(),
                    args: e["args"].clone(),
                });
                stack.push(out.len() - 1);
            }
            Some("E") => {
                let i = open.entry(tid).or_default().pop().unwrap_or_else(|| panic!("an end without a begin on thread {tid}: {e}"));
                assert_eq!(out[i].name, e["name"].as_str().unwrap(), "B and E of one slice carry one name");
                out[i].end = e["ts"].as_f64().unwrap();
            }
            _ => {}
        }
    }
    assert!(open.values().all(Vec::is_empty), "slices left open");
    out
}

fn within(inner: &Slice, outer: &Slice) -> bool {
    inner.start >= outer.start && inner.end <= outer.end
}

#[test]
fn trace_names_slices_and_nests_every_stage_of_the_report() {
    let out = std::env::temp_dir().join(format!("photonlab-trace-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let (w, h) = (32usize, 32usize);
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_photonlab"))
        .args(["run", "experiments/default.ron", "--out", out.to_str().unwrap(), "--name", "t", "--threads", "2", "--size", "32", "32"])
        .args(["--set", "photons.count=60000", "--set", "shade.spp=4", "--quiet"])
        .current_dir(repo())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dir = out.join("t");
    let report: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    let trace: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("trace.json")).unwrap()).unwrap();
    let events = trace.as_array().expect("a JSON array of events");
    let all = slices(events);

    // The metadata: the process is named after the run, with experiment, scene and plan.
    let meta = events.iter().find(|e| e["ph"] == "M" && e["name"] == "process_name").expect("a process_name metadata event");
    assert_eq!(meta["args"]["experiment"], report["experiment"]);
    assert_eq!(meta["args"]["scene"], report["scene"]);
    assert!(meta["args"]["name"].as_str().unwrap().contains(report["experiment"].as_str().unwrap()));
    let plan = meta["args"]["plan"].as_str().unwrap();
    for p in report["plan"].as_array().unwrap() {
        let slot = format!("{}: {}", p["slot"].as_str().unwrap(), p["variant"].as_str().unwrap());
        assert!(plan.contains(&slot), "the trace's plan lacks {slot}: {plan}");
    }
    let thread_names: HashMap<i64, String> = events
        .iter()
        .filter(|e| e["ph"] == "M" && e["name"] == "thread_name")
        .map(|e| (e["tid"].as_i64().unwrap(), e["args"]["name"].as_str().unwrap_or("").to_string()))
        .collect();

    // The run's slice, on the main thread, holds everything else of the run.
    let runs: Vec<&Slice> = all.iter().filter(|s| s.cat == "run").collect();
    assert_eq!(runs.len(), 1, "one run slice");
    let run = runs[0];
    assert_eq!(run.name, format!("run: {}", report["experiment"].as_str().unwrap()));
    assert_eq!(thread_names.get(&run.tid).map(String::as_str), Some("main"));
    assert_eq!(run.args["threads"], 2);

    // Every stage the report times: a slice named `stage: system`, on a worker of the
    // run's pool (which runs the stages), inside the run's slice, with bevy's system
    // slice nested in it on the same thread.
    let stages: Vec<&Slice> = all.iter().filter(|s| s.cat == "stage").collect();
    assert!(stages.iter().all(|s| s.name != "stage"), "no slice is named just `stage`");
    for st in report["stages"].as_array().unwrap() {
        let (stage, system) = (st["stage"].as_str().unwrap(), st["system"].as_str().unwrap());
        let s = stages.iter().find(|s| s.name == format!("{stage}: {system}")).unwrap_or_else(|| panic!("no slice for stage {stage}"));
        assert!(s.name.contains(stage));
        assert_eq!(s.args["name"], stage, "arguments are plain strings");
        assert!(thread_names.get(&s.tid).is_some_and(|n| n.starts_with("photonlab-worker")), "{stage} ran on {:?}", thread_names.get(&s.tid));
        assert!(within(s, run), "{stage} outside the run's slice");
        let idx = all.iter().position(|x| std::ptr::eq(x, *s)).unwrap();
        let nested = all.iter().filter(|x| x.tid == s.tid && within(x, s) && x.cat == "system").count();
        assert!(nested >= 1, "no system slice inside {stage}");
        assert!(all.iter().filter(|x| x.parent == Some(idx)).all(|x| within(x, s)), "a child of {stage} outlives it");
    }
    // The scene is loaded before the run's directory, and so its trace, exists (a file
    // that is not a scene writes nothing): its time is report.json's `load_seconds`.
    assert!(report["load_seconds"].as_f64().is_some_and(|s| s >= 0.0));

    // Worker slices: rows (`row 17`) and photon chunks (`photon_chunk 3`), each inside its
    // stage's time, together on both threads of the pool.
    let mut worker_threads: HashSet<i64> = HashSet::new();
    for (kind, stage) in [("row", "shade"), ("row", "camera_hits"), ("photon_chunk", "photons")] {
        let parent = stages.iter().find(|s| s.name.starts_with(&format!("{stage}: "))).unwrap();
        let ks: Vec<&Slice> = all.iter().filter(|s| s.cat == kind && (kind != "row" || s.args["stage"] == stage)).collect();
        assert!(!ks.is_empty(), "no {kind} slices in {stage}");
        for s in &ks {
            assert!(within(s, parent), "{} outside {}", s.name, parent.name);
            assert!(thread_names.get(&s.tid).is_some_and(|n| n.starts_with("photonlab-worker")), "{} ran on {:?}", s.name, thread_names.get(&s.tid));
            let number = s.name.strip_prefix(&format!("{kind} ")).unwrap_or_else(|| panic!("{kind} slice named {}", s.name));
            assert!(number.parse::<u64>().is_ok(), "{}", s.name);
            worker_threads.insert(s.tid);
        }
    }
    assert!(worker_threads.len() >= 2, "worker slices on {} thread(s)", worker_threads.len());
    let rows_in_shade = all.iter().filter(|s| s.cat == "row" && s.args["stage"] == "shade").count();
    assert_eq!(rows_in_shade, h, "one row slice per image row");

    // No argument is quoted twice, and per-pixel work is never a slice.
    for e in events.iter().filter(|e| e["ph"] != "M") {
        for (k, v) in e["args"].as_object().into_iter().flatten() {
            if let Some(s) = v.as_str() {
                assert!(!(s.starts_with('"') && s.ends_with('"')), "argument {k} of {} quoted twice: {s}", e["name"]);
            }
        }
    }
    assert!(all.len() < w * h / 2, "{} slices for {} pixels: a span per pixel?", all.len(), w * h);
    std::fs::remove_dir_all(&out).ok();
}
