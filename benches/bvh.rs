//! BVH closest-hit throughput on a ~100k-triangle torus: coherent pinhole-camera rays and
//! incoherent random rays, on 1 thread and on all threads: the binary traversal
//! ([`Bvh::binary_reference`]), then the 4-wide BVH with each refinement of docs/bvh.md
//! added in turn, ending with `Bvh::closest_hit` and the ray stream `Bvh::closest_hits`
//! on the 4-wide SSE path, then both on the 8-wide AVX2 path (`wide8`, `stream8`, each
//! compared with its 4-wide counterpart).
//!
//! `cargo bench --bench bvh` (~2 min). First prints a table: for each case the layouts are
//! run in alternation, `ROUNDS` times each, and the medians of rays/s (wall) and of rays per
//! CPU-second (process CPU time: the per-core figure on a shared machine) are printed, with
//! each row's gain over the row before (median of per-round ratios). `BVH_CASES` and
//! `BVH_LAYOUTS` restrict the table (see `bench`). Then criterion measures binary, `wide`
//! (`closest_hit`) and `stream` (`closest_hits`); `-- nomatch` skips it.
mod common;
use common::bvh_input::{camera_rays, random_rays, torus, variant_options, wide8_stats};
use common::cpu_seconds;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use photonlab::geometry::bvh_binary::BinaryBvh;
use photonlab::geometry::{Bvh, Ray, TraversalStats, WidePath};
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// Alternating rounds per case and layout in the table; each round traces the ray set at
/// least once and for at least `ROUND_TIME`.
const ROUNDS: usize = 7;
const ROUND_TIME: Duration = Duration::from_millis(250);

/// Which traversal to measure: the binary tree, then the wide tree with the refinements of
/// `photonlab::geometry::tuning` added one step at a time (each row of the table is compared
/// with the row before it in the same rounds).
#[derive(Clone, Copy, PartialEq, Debug)]
enum Layout {
    Binary,
    /// The 4-wide tree as first measured (stacked interior children prefetched).
    Wide4,
    /// + every accepted child prefetched, leaf blocks included.
    PrefetchChildren,
    /// + the winner's primitive prefetched.
    PrefetchPrim,
    /// + nodes, blocks and primitives on 2 MiB pages (= `Bvh::closest_hit` on `Bvh::build`).
    HugePages,
    /// + `STREAM_WIDTH` rays interleaved per thread (`Bvh::closest_hits` on chunks of 1024).
    Stream,
    /// `+stream` with 4 and 16 rays in flight instead of `STREAM_WIDTH` (not steps: only
    /// `BVH_LAYOUTS=+stream,stream4,stream16` shows them).
    Stream4,
    Stream16,
    /// The 8-wide AVX2 tree (`WidePath::Avx2x8`, what `Bvh::closest_hit` runs on an AVX2
    /// CPU); compared with `+hugepages`, the same single-ray query on the 4-wide tree.
    Wide8,
    /// `Bvh::closest_hits` on the 8-wide tree; compared with `+stream`.
    Stream8,
    /// `stream8` with 4 and 16 rays in flight (`BVH_LAYOUTS=stream8,stream8w4,stream8w16`).
    Stream8W4,
    Stream8W16,
    /// `wide8` / `stream8` with the other prefetch policy of `bvh8::Walk8::step` (next
    /// node only for single rays, every entered child for streams).
    Wide8Pf,
    Stream8Pf,
    /// `wide8` / `stream8` as in round 1 of session 4: the winner's `Hit` built by re-running
    /// the scalar triangle test (without `tuning::LANE_HIT`).
    Wide8R1,
    Stream8R1,
    /// `wide8` / `stream8` on the quantised 8-wide nodes (`tuning::QUANT8`, `bvh8q`).
    Wide8Q,
    Stream8Q,
    /// Session 5 (docs/bvh.md), all through `Bvh::closest_hits_tuned`: the stream with the
    /// tuning bits of the end of session 4 (`tuning::S4`), + the deferred triangle `Hit`
    /// (`tuning::DEFER_HIT`), + the ray/output prefetch (`tuning::PREFETCH_IO`: = `BEST`),
    /// + leaves as block pairs in one 8-lane test (`tuning::PAIR8`, not in `BEST`).
    Stream8S4,
    Stream8D,
    Stream8IO,
    Stream8P,
    /// Single rays (`closest_hit`) with `tuning::S4`, and with `S4 | PAIR8`.
    Wide8S4,
    Wide8P,
    /// `stream8` with 6 and 12 rays in flight.
    Stream8W6,
    Stream8W12,
    /// Session 6: `stream8` / `wide8` on the trees built with the options of `BVH_V1` ..
    /// `BVH_V4` (see `variant_options`; compared with `stream8` / `wide8`).
    Stream8V(usize),
    Wide8V(usize),
    /// `stream8v*` with `tuning::PAIR8` (a leaf's blocks tested in pairs).
    Stream8PV(usize),
}

/// Session 6 variant trees (`BVH_V1` .. `BVH_V4`).
const N_VARIANTS: usize = 4;

const LAYOUTS: [Layout; 38] = [
    Layout::Binary,
    Layout::Wide4,
    Layout::PrefetchChildren,
    Layout::PrefetchPrim,
    Layout::HugePages,
    Layout::Stream,
    Layout::Wide8,
    Layout::Stream8,
    Layout::Stream4,
    Layout::Stream16,
    Layout::Stream8W4,
    Layout::Stream8W16,
    Layout::Wide8Pf,
    Layout::Stream8Pf,
    Layout::Wide8R1,
    Layout::Stream8R1,
    Layout::Wide8Q,
    Layout::Stream8Q,
    Layout::Stream8S4,
    Layout::Stream8D,
    Layout::Stream8IO,
    Layout::Stream8P,
    Layout::Wide8S4,
    Layout::Wide8P,
    Layout::Stream8W6,
    Layout::Stream8W12,
    Layout::Stream8V(0),
    Layout::Stream8V(1),
    Layout::Stream8V(2),
    Layout::Stream8V(3),
    Layout::Wide8V(0),
    Layout::Wide8V(1),
    Layout::Wide8V(2),
    Layout::Wide8V(3),
    Layout::Stream8PV(0),
    Layout::Stream8PV(1),
    Layout::Stream8PV(2),
    Layout::Stream8PV(3),
];
/// The table's default rows.
const STEPS: usize = 8;

impl Layout {
    fn name(self) -> &'static str {
        match self {
            Layout::Binary => "binary",
            Layout::Wide4 => "wide4",
            Layout::PrefetchChildren => "+prefetch",
            Layout::PrefetchPrim => "+prim",
            Layout::HugePages => "+hugepages",
            Layout::Stream => "+stream",
            Layout::Stream4 => "stream4",
            Layout::Stream16 => "stream16",
            Layout::Wide8 => "wide8",
            Layout::Stream8 => "stream8",
            Layout::Stream8W4 => "stream8w4",
            Layout::Stream8W16 => "stream8w16",
            Layout::Wide8Pf => "wide8pf",
            Layout::Stream8Pf => "stream8pf",
            Layout::Wide8R1 => "wide8r1",
            Layout::Stream8R1 => "stream8r1",
            Layout::Wide8Q => "wide8q",
            Layout::Stream8Q => "stream8q",
            Layout::Stream8S4 => "stream8s4",
            Layout::Stream8D => "stream8d",
            Layout::Stream8IO => "stream8io",
            Layout::Stream8P => "stream8p",
            Layout::Wide8S4 => "wide8s4",
            Layout::Wide8P => "wide8p",
            Layout::Stream8W6 => "stream8w6",
            Layout::Stream8W12 => "stream8w12",
            Layout::Stream8V(k) => ["stream8v1", "stream8v2", "stream8v3", "stream8v4"][k],
            Layout::Wide8V(k) => ["wide8v1", "wide8v2", "wide8v3", "wide8v4"][k],
            Layout::Stream8PV(k) => ["stream8pv1", "stream8pv2", "stream8pv3", "stream8pv4"][k],
        }
    }

    /// The row a layout's gain is measured against when both are in the table (else the
    /// row before it).
    fn base(self) -> Option<Layout> {
        match self {
            Layout::Wide8 => Some(Layout::HugePages),
            Layout::Stream8 => Some(Layout::Stream),
            Layout::Stream8V(_) => Some(Layout::Stream8),
            Layout::Wide8V(_) => Some(Layout::Wide8),
            _ => None,
        }
    }
}

/// The trees measured: `huge` as `Bvh::build` makes it but forced to the 4-wide SSE path,
/// `small` its copy on 4 KiB pages, `wide8` on the 8-wide AVX2 path.
struct Trees<'a> {
    huge: &'a Bvh,
    wide8: &'a Bvh,
    small: &'a Bvh,
    bin: &'a BinaryBvh<'a>,
    /// The session 6 variant trees, on the 8-wide path.
    variants: &'a [Bvh],
}

fn trace_all(trees: &Trees, layout: Layout, rays: &[Ray]) -> (usize, TraversalStats) {
    let Trees { huge, wide8, small: bvh, bin, variants } = trees;
    use photonlab::geometry::tuning::*;
    rays.par_chunks(1024)
        .map(|chunk| {
            let mut st = TraversalStats::default();
            let st_ref = &mut st;
            let hits = match layout {
                Layout::Binary => chunk.iter().filter(|r| bin.closest_hit(r, f32::INFINITY, st_ref).is_some()).count(),
                Layout::Wide4 => chunk.iter().filter(|r| bvh.closest_hit_tuned::<0>(r, f32::INFINITY, st_ref).is_some()).count(),
                Layout::PrefetchChildren => chunk.iter().filter(|r| bvh.closest_hit_tuned::<PREFETCH_CHILDREN>(r, f32::INFINITY, st_ref).is_some()).count(),
                Layout::PrefetchPrim => {
                    chunk.iter().filter(|r| bvh.closest_hit_tuned::<{ PREFETCH_CHILDREN | PREFETCH_PRIM }>(r, f32::INFINITY, st_ref).is_some()).count()
                }
                Layout::HugePages => chunk.iter().filter(|r| huge.closest_hit(r, f32::INFINITY, st_ref).is_some()).count(),
                Layout::Wide8 => chunk.iter().filter(|r| wide8.closest_hit(r, f32::INFINITY, st_ref).is_some()).count(),
                Layout::Stream8 | Layout::Stream8W4 | Layout::Stream8W6 | Layout::Stream8W12 | Layout::Stream8W16 => {
                    let mut out = Vec::with_capacity(chunk.len());
                    match layout {
                        Layout::Stream8W4 => wide8.closest_hits_width::<4>(chunk, f32::INFINITY, st_ref, &mut out),
                        Layout::Stream8W6 => wide8.closest_hits_width::<6>(chunk, f32::INFINITY, st_ref, &mut out),
                        Layout::Stream8W12 => wide8.closest_hits_width::<12>(chunk, f32::INFINITY, st_ref, &mut out),
                        Layout::Stream8W16 => wide8.closest_hits_width::<16>(chunk, f32::INFINITY, st_ref, &mut out),
                        _ => wide8.closest_hits(chunk, f32::INFINITY, st_ref, &mut out),
                    }
                    out.iter().filter(|h| h.is_some()).count()
                }
                Layout::Wide8Pf | Layout::Stream8Pf => {
                    let mut out = Vec::with_capacity(chunk.len());
                    wide8.closest_hits_other_prefetch(chunk, f32::INFINITY, st_ref, &mut out, layout == Layout::Stream8Pf);
                    out.iter().filter(|h| h.is_some()).count()
                }
                Layout::Wide8R1 | Layout::Stream8R1 => {
                    let mut out = Vec::with_capacity(chunk.len());
                    const R1: u32 = BEST & !LANE_HIT;
                    wide8.closest_hits_tuned::<R1>(chunk, f32::INFINITY, st_ref, &mut out, layout == Layout::Stream8R1);
                    out.iter().filter(|h| h.is_some()).count()
                }
                Layout::Wide8Q | Layout::Stream8Q => {
                    let mut out = Vec::with_capacity(chunk.len());
                    wide8.closest_hits_tuned::<{ S4 | QUANT8 }>(chunk, f32::INFINITY, st_ref, &mut out, layout == Layout::Stream8Q);
                    out.iter().filter(|h| h.is_some()).count()
                }
                Layout::Stream8V(k) => {
                    let mut out = Vec::with_capacity(chunk.len());
                    variants[k].closest_hits(chunk, f32::INFINITY, st_ref, &mut out);
                    out.iter().filter(|h| h.is_some()).count()
                }
                Layout::Stream8PV(k) => tuned::<{ BEST | PAIR8 }>(&variants[k], chunk, st_ref, true),
                Layout::Wide8V(k) => chunk.iter().filter(|r| variants[k].closest_hit(r, f32::INFINITY, st_ref).is_some()).count(),
                Layout::Stream8S4 => tuned::<S4>(wide8, chunk, st_ref, true),
                Layout::Stream8D => tuned::<{ S4 | DEFER_HIT }>(wide8, chunk, st_ref, true),
                Layout::Stream8IO => tuned::<{ S4 | DEFER_HIT | PREFETCH_IO }>(wide8, chunk, st_ref, true),
                Layout::Stream8P => tuned::<{ BEST | PAIR8 }>(wide8, chunk, st_ref, true),
                Layout::Wide8S4 => tuned::<S4>(wide8, chunk, st_ref, false),
                Layout::Wide8P => tuned::<{ S4 | PAIR8 }>(wide8, chunk, st_ref, false),
                Layout::Stream | Layout::Stream4 | Layout::Stream16 => {
                    let mut out = Vec::with_capacity(chunk.len());
                    match layout {
                        Layout::Stream4 => huge.closest_hits_width::<4>(chunk, f32::INFINITY, st_ref, &mut out),
                        Layout::Stream16 => huge.closest_hits_width::<16>(chunk, f32::INFINITY, st_ref, &mut out),
                        _ => huge.closest_hits(chunk, f32::INFINITY, st_ref, &mut out),
                    }
                    out.iter().filter(|h| h.is_some()).count()
                }
            };
            (hits, st)
        })
        .reduce(
            || (0, TraversalStats::default()),
            |a, b| {
                let st = TraversalStats { nodes_visited: a.1.nodes_visited + b.1.nodes_visited, prim_tests: a.1.prim_tests + b.1.prim_tests };
                (a.0 + b.0, st)
            },
        )
}

/// Hits of `Bvh::closest_hits_tuned::<TUNE>` on `chunk` (the stream, or one ray at a time).
fn tuned<const TUNE: u32>(bvh: &Bvh, chunk: &[Ray], st: &mut TraversalStats, stream: bool) -> usize {
    let mut out = Vec::with_capacity(chunk.len());
    bvh.closest_hits_tuned::<TUNE>(chunk, f32::INFINITY, st, &mut out, stream);
    out.iter().filter(|h| h.is_some()).count()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// `AnonHugePages` of `/proc/self/smaps_rollup` (Linux), in kB.
fn anon_huge_kb() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/smaps_rollup").ok()?;
    let line = s.lines().find(|l| l.starts_with("AnonHugePages:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn bench(c: &mut Criterion) {
    // `BVH_TORUS=N`: an N × N torus (2·N² triangles) instead of 224 × 224 (100 352), e.g. to
    // see layouts whose nodes no longer fit the L2 cache.
    let side = std::env::var("BVH_TORUS").ok().and_then(|v| v.parse().ok()).unwrap_or(224usize);
    let mut prims = torus(side, side);
    // `BVH_TWO_SIDED=1`: two-sided triangles (a back-face hit counts), the semantics of
    // Embree's default build, for scripts/embree/run.py's comparison.
    if std::env::var("BVH_TWO_SIDED").is_ok_and(|v| v == "1") {
        for p in &mut prims {
            if let photonlab::geometry::Shape::Triangle { two_sided, .. } = &mut p.shape {
                *two_sided = true;
            }
        }
        println!("two-sided triangles");
    }
    let n_tris = prims.len();
    let t0 = Instant::now();
    let bvh = Bvh::build(prims.clone());
    let build = t0.elapsed();
    let b = bvh.bounds();
    println!(
        "torus: {n_tris} triangles, BVH build {:.1} ms (all threads), {} nodes, depth {}, {:.1} MB",
        build.as_secs_f64() * 1e3,
        bvh.node_count(),
        bvh.depth(),
        bvh.memory_bytes() as f64 / 1e6
    );
    println!("{}", wide8_stats(&bvh));
    // Session 6 variant trees: built only when a row needs them.
    let pick = std::env::var("BVH_LAYOUTS").unwrap_or_default();
    let variants: Vec<Bvh> = (0..N_VARIANTS)
        .map(|k| {
            let names = [Layout::Stream8V(k).name(), Layout::Wide8V(k).name(), Layout::Stream8PV(k).name()];
            if !pick.split(',').any(|n| names.contains(&n)) {
                return Bvh::default();
            }
            let (spec, o) = variant_options(k);
            let t0 = Instant::now();
            let v = Bvh::build_with(prims.clone(), &o);
            println!(
                "v{} ({spec}): build {:.1} ms, {} binary nodes, depth {}; {}",
                k + 1,
                t0.elapsed().as_secs_f64() * 1e3,
                v.node_count(),
                v.depth(),
                wide8_stats(&v)
            );
            v.with_path(WidePath::Avx2x8)
        })
        .collect();
    let bin = bvh.binary_reference();
    let small = bvh.on_small_pages().with_path(WidePath::Sse4);
    let sse = bvh.clone().with_path(WidePath::Sse4);
    let wide8 = bvh.clone().with_path(WidePath::Avx2x8);
    if wide8.path() != WidePath::Avx2x8 {
        println!("no AVX2 on this CPU: the wide8/stream8 rows run the 4-wide SSE path");
    }
    let trees = Trees { huge: &sse, wide8: &wide8, small: &small, bin: &bin, variants: &variants };
    println!("{} kB of this process on transparent huge pages (AnonHugePages)", anon_huge_kb().map_or("?".to_string(), |k| k.to_string()));
    let cases = [("coherent", camera_rays(512, 512)), ("incoherent", random_rays(1 << 18, b.min, b.max))];
    // `BVH_DUMP=DIR`: write the torus and both ray sets as raw little-endian f32 for
    // scripts/embree/run.py (the same inputs traced by Embree), then stop.
    if let Ok(dir) = std::env::var("BVH_DUMP") {
        common::bvh_input::dump(std::path::Path::new(&dir), &prims, &cases).unwrap_or_else(|e| panic!("BVH_DUMP={dir}: {e}"));
        println!("wrote {dir}/torus.f32 and {dir}/{{coherent,incoherent}}.f32");
        return;
    }
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    let pools: Vec<(usize, rayon::ThreadPool)> = [1, all]
        .into_iter()
        .map(|threads| match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
            Ok(p) => (threads, p),
            Err(e) => panic!("rayon pool: {e}"),
        })
        .collect();
    println!("medians of {ROUNDS} alternating rounds; M rays/s wall | M rays per CPU-second; counters per ray");
    // `BVH_CASES=incoherent` (or `coherent`, `1t`, `incoherent/1t`, ...) restricts the table,
    // e.g. for profiling one case with `perf record`.
    let only = std::env::var("BVH_CASES").unwrap_or_default();
    // `BVH_LAYOUTS=wide4,+prim` restricts (and orders) the layouts compared.
    let layouts: Vec<Layout> =
        if pick.is_empty() { LAYOUTS[..STEPS].to_vec() } else { pick.split(',').filter_map(|n| LAYOUTS.into_iter().find(|l| l.name() == n)).collect() };
    assert!(!layouts.is_empty(), "BVH_LAYOUTS={pick}: none of {:?}", LAYOUTS.map(Layout::name));
    for (name, rays) in &cases {
        for (threads, pool) in &pools {
            if !only.is_empty() && !only.split(',').any(|f| f == *name || f == format!("{threads}t") || f == format!("{name}/{threads}t")) {
                continue;
            }
            let n_layouts = layouts.len();
            let mut wall = vec![vec![]; n_layouts];
            let mut per_cpu = vec![vec![]; n_layouts];
            let mut last = vec![(0, TraversalStats::default()); n_layouts];
            for _ in 0..ROUNDS {
                for (k, &layout) in layouts.iter().enumerate() {
                    let (t, cpu) = (Instant::now(), cpu_seconds());
                    let mut reps = 0;
                    while reps < 1 || t.elapsed() < ROUND_TIME {
                        last[k] = pool.install(|| trace_all(&trees, layout, rays));
                        reps += 1;
                    }
                    let n = (rays.len() * reps) as f64;
                    wall[k].push(n / t.elapsed().as_secs_f64() / 1e6);
                    if let Some(c) = cpu_seconds().zip(cpu).map(|(b, a)| b - a).filter(|&c| c > 0.0) {
                        per_cpu[k].push(n / c / 1e6);
                    }
                }
            }
            for (k, layout) in layouts.iter().enumerate() {
                assert_eq!(last[k].0, last[0].0, "{} and {} disagree on the number of hits", layout.name(), layouts[0].name());
                let st = last[k].1;
                let cpu = if per_cpu[k].is_empty() { "?".to_string() } else { format!("{:.2}", median(per_cpu[k].clone())) };
                let base = layout.base().and_then(|b| layouts.iter().position(|&l| l == b)).or(k.checked_sub(1));
                let step = match base {
                    None => String::new(),
                    Some(j) => {
                        let ratio: Vec<f64> = wall[k].iter().zip(&wall[j]).map(|(w, b)| w / b).collect();
                        format!("  {:.2}x vs {}", median(ratio), layouts[j].name())
                    }
                };
                println!(
                    "{name:>10} {threads}t {:>10}: {:6.2} | {cpu:>6} M rays/s  ({:.0}% hit, {:.1} nodes, {:.1} prim tests){step}",
                    layout.name(),
                    median(wall[k].clone()),
                    100.0 * last[k].0 as f64 / rays.len() as f64,
                    st.nodes_visited as f64 / rays.len() as f64,
                    st.prim_tests as f64 / rays.len() as f64
                );
            }
        }
    }
    let mut group = c.benchmark_group("bvh_closest_hit");
    for (name, rays) in &cases {
        group.throughput(Throughput::Elements(rays.len() as u64));
        for (threads, pool) in &pools {
            for (id, layout) in
                [("binary", Layout::Binary), ("wide", Layout::HugePages), ("stream", Layout::Stream), ("wide8", Layout::Wide8), ("stream8", Layout::Stream8)]
            {
                let id = format!("{id}/{name}/{threads}t");
                group.bench_function(id, |bch| bch.iter(|| pool.install(|| trace_all(&trees, layout, rays)).0));
            }
        }
    }
    group.finish();
}
criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
