//! BVH closest-hit throughput of the queries the renderer runs, on a ~100k-triangle torus:
//! coherent pinhole-camera rays and incoherent random rays, on 1 thread and on all threads;
//! `Bvh::closest_hit` per ray (`wide`) and the ray stream `Bvh::closest_hits` (`stream`) on
//! the 4-wide SSE path, then both on the 8-wide AVX2 path (`wide8`, `stream8`, each
//! compared with its 4-wide counterpart).
//!
//! `cargo bench --bench bvh` (~1 min). First prints a table (`common::table`: rows run in
//! alternation, medians and per-round ratios); `BVH_CASES` and `BVH_LAYOUTS` restrict it.
//! Then criterion measures the four rows; `-- nomatch` skips it. The layouts these were
//! chosen against are in `benches/bvh_layouts.rs` (`--features bvh-experiments`).
//!
//! `BVH_TORUS=N`: an N × N torus (2·N² triangles) instead of 224 × 224 (100 352).
//! `BVH_TWO_SIDED=1`: two-sided triangles (a back-face hit counts), the semantics of
//! Embree's default build, for `scripts/embree/run.py`'s comparison. `BVH_DUMP=DIR`: write
//! the torus and both ray sets as raw little-endian f32 for `scripts/embree/run.py`, then
//! stop.
mod common;
use common::bvh_input::{camera_rays, random_rays, torus};
use common::table::{Row, anon_huge_kb, count_hits, pick_rows, pools, trace_chunks};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use photonlab::geometry::{Bvh, Ray, TraversalStats, WidePath};
use std::time::{Duration, Instant};

const ROWS: [Row; 4] = [
    Row { name: "wide", base: None },
    Row { name: "stream", base: Some("wide") },
    Row { name: "wide8", base: Some("wide") },
    Row { name: "stream8", base: Some("stream") },
];

/// The tree on the 4-wide SSE path (`sse`) and on the 8-wide AVX2 path (`avx2`).
struct Trees {
    sse: Bvh,
    avx2: Bvh,
}

fn trace(trees: &Trees, row: &str, rays: &[Ray]) -> (usize, TraversalStats) {
    let (bvh, stream) = match row {
        "wide" => (&trees.sse, false),
        "stream" => (&trees.sse, true),
        "wide8" => (&trees.avx2, false),
        "stream8" => (&trees.avx2, true),
        _ => unreachable!("row {row}"),
    };
    trace_chunks(rays, |chunk, st| {
        if stream {
            let mut out = Vec::with_capacity(chunk.len());
            bvh.closest_hits(chunk, f32::INFINITY, st, &mut out);
            count_hits(&out)
        } else {
            chunk.iter().filter(|r| bvh.closest_hit(r, f32::INFINITY, st).is_some()).count()
        }
    })
}

fn bench(c: &mut Criterion) {
    let side = std::env::var("BVH_TORUS").ok().and_then(|v| v.parse().ok()).unwrap_or(224usize);
    let mut prims = torus(side, side);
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
    println!("torus: {n_tris} triangles, BVH build {:.1} ms (all threads), {:.1} MB", build.as_secs_f64() * 1e3, bvh.memory_bytes() as f64 / 1e6);
    let trees = Trees { sse: bvh.clone().with_path(WidePath::Sse4), avx2: bvh.with_path(WidePath::Avx2x8) };
    if trees.avx2.path() != WidePath::Avx2x8 {
        println!("no AVX2 on this CPU: the wide8/stream8 rows run the 4-wide SSE path");
    }
    println!("{} kB of this process on transparent huge pages (AnonHugePages)", anon_huge_kb().map_or("?".to_string(), |k| k.to_string()));
    let cases = [("coherent", camera_rays(512, 512)), ("incoherent", random_rays(1 << 18, b.min, b.max))];
    if let Ok(dir) = std::env::var("BVH_DUMP") {
        common::bvh_input::dump(std::path::Path::new(&dir), &prims, &cases).unwrap_or_else(|e| panic!("BVH_DUMP={dir}: {e}"));
        println!("wrote {dir}/torus.f32 and {dir}/{{coherent,incoherent}}.f32");
        return;
    }
    let pools = pools();
    let rows = pick_rows(&ROWS, &["wide", "stream", "wide8", "stream8"]);
    common::table::run(&cases, &pools, &rows, |row, rays| trace(&trees, row, rays));
    let mut group = c.benchmark_group("bvh_closest_hit");
    for (name, rays) in &cases {
        group.throughput(Throughput::Elements(rays.len() as u64));
        for (threads, pool) in &pools {
            for row in &ROWS {
                let id = format!("{}/{name}/{threads}t", row.name);
                group.bench_function(id, |bch| bch.iter(|| pool.install(|| trace(&trees, row.name, rays)).0));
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
