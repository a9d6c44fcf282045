//! The BVH benches' comparison table: every row (a traversal) traced in alternation,
//! `ROUNDS` times per case, printing medians of rays per second (wall) and per CPU-second,
//! counters per ray, and each row's gain over its base row as the median of per-round
//! ratios (rows measured side by side, so a busy machine slows both alike).
use super::cpu_seconds;
use photonlab::geometry::{Ray, TraversalStats};
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// Alternating rounds per case and row; each round traces the ray set at least once and
/// for at least `ROUND_TIME`.
pub const ROUNDS: usize = 7;
pub const ROUND_TIME: Duration = Duration::from_millis(250);

/// One row: its name and the row its gain is measured against (default: the row above).
#[derive(Clone, Debug)]
pub struct Row {
    pub name: &'static str,
    pub base: Option<&'static str>,
}

/// Hits and counters of `query` over `rays`, in chunks of 1024 rays on the current pool.
pub fn trace_chunks(rays: &[Ray], query: impl Fn(&[Ray], &mut TraversalStats) -> usize + Sync) -> (usize, TraversalStats) {
    rays.par_chunks(1024)
        .map(|chunk| {
            let mut st = TraversalStats::default();
            (query(chunk, &mut st), st)
        })
        .reduce(
            || (0, TraversalStats::default()),
            |a, b| (a.0 + b.0, TraversalStats { nodes_visited: a.1.nodes_visited + b.1.nodes_visited, prim_tests: a.1.prim_tests + b.1.prim_tests }),
        )
}

/// The hits found among `out`.
pub fn count_hits<T>(out: &[Option<T>]) -> usize {
    out.iter().filter(|h| h.is_some()).count()
}

pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Rayon pools of 1 thread and of every core.
pub fn pools() -> Vec<(usize, rayon::ThreadPool)> {
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    [1, all]
        .into_iter()
        .map(|threads| match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
            Ok(p) => (threads, p),
            Err(e) => panic!("rayon pool: {e}"),
        })
        .collect()
}

/// The rows named in `BVH_LAYOUTS` (comma-separated, in that order), else `default`.
pub fn pick_rows(all: &[Row], default: &[&str]) -> Vec<Row> {
    let pick = std::env::var("BVH_LAYOUTS").unwrap_or_default();
    let names: Vec<&str> = if pick.is_empty() { default.to_vec() } else { pick.split(',').collect() };
    let rows: Vec<Row> = names.iter().filter_map(|n| all.iter().find(|r| r.name == *n).cloned()).collect();
    let known: Vec<&str> = all.iter().map(|r| r.name).collect();
    assert!(!rows.is_empty(), "BVH_LAYOUTS={pick}: none of {known:?}");
    rows
}

/// Prints the table for every case (`BVH_CASES=incoherent`, `1t`, `incoherent/1t`, ...
/// restricts it, e.g. to profile one case with `perf record`); `trace(row, rays)` traces
/// one row. Panics when two rows disagree on the number of hits.
pub fn run(cases: &[(&str, Vec<Ray>)], pools: &[(usize, rayon::ThreadPool)], rows: &[Row], trace: impl Fn(&str, &[Ray]) -> (usize, TraversalStats) + Sync) {
    println!("medians of {ROUNDS} alternating rounds; M rays/s wall | M rays per CPU-second; counters per ray");
    let only = std::env::var("BVH_CASES").unwrap_or_default();
    for (name, rays) in cases {
        for (threads, pool) in pools {
            if !only.is_empty() && !only.split(',').any(|f| f == *name || f == format!("{threads}t") || f == format!("{name}/{threads}t")) {
                continue;
            }
            let n_rows = rows.len();
            let mut wall = vec![vec![]; n_rows];
            let mut per_cpu = vec![vec![]; n_rows];
            let mut last = vec![(0, TraversalStats::default()); n_rows];
            for _ in 0..ROUNDS {
                for (k, row) in rows.iter().enumerate() {
                    let (t, cpu) = (Instant::now(), cpu_seconds());
                    let mut reps = 0;
                    while reps < 1 || t.elapsed() < ROUND_TIME {
                        last[k] = pool.install(|| trace(row.name, rays));
                        reps += 1;
                    }
                    let n = (rays.len() * reps) as f64;
                    wall[k].push(n / t.elapsed().as_secs_f64() / 1e6);
                    if let Some(c) = cpu_seconds().zip(cpu).map(|(b, a)| b - a).filter(|&c| c > 0.0) {
                        per_cpu[k].push(n / c / 1e6);
                    }
                }
            }
            for (k, row) in rows.iter().enumerate() {
                assert_eq!(last[k].0, last[0].0, "{} and {} disagree on the number of hits", row.name, rows[0].name);
                let st = last[k].1;
                let cpu = if per_cpu[k].is_empty() { "?".to_string() } else { format!("{:.2}", median(per_cpu[k].clone())) };
                let base = row.base.and_then(|b| rows.iter().position(|r| r.name == b)).or(k.checked_sub(1));
                let step = match base {
                    None => String::new(),
                    Some(j) => {
                        let ratio: Vec<f64> = wall[k].iter().zip(&wall[j]).map(|(w, b)| w / b).collect();
                        format!("  {:.2}x vs {}", median(ratio), rows[j].name)
                    }
                };
                println!(
                    "{name:>10} {threads}t {:>10}: {:6.2} | {cpu:>6} M rays/s  ({:.0}% hit, {:.1} nodes, {:.1} prim tests){step}",
                    row.name,
                    median(wall[k].clone()),
                    100.0 * last[k].0 as f64 / rays.len() as f64,
                    st.nodes_visited as f64 / rays.len() as f64,
                    st.prim_tests as f64 / rays.len() as f64
                );
            }
        }
    }
}

/// `AnonHugePages` of `/proc/self/smaps_rollup` (Linux), in kB.
pub fn anon_huge_kb() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/smaps_rollup").ok()?;
    let line = s.lines().find(|l| l.starts_with("AnonHugePages:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}
