//! The BVH layouts and traversal choices the default queries were chosen against, measured
//! side by side on the `bvh` bench's torus and rays: the binary traversal, then the 4-wide
//! tree with each refinement of `photonlab::geometry::bvh::tuning` added in turn, ending with
//! `Bvh::closest_hit` and `Bvh::closest_hits` on the 4-wide SSE path and both on the
//! 8-wide AVX2 path; then, on request (`BVH_LAYOUTS`), the alternatives that lost
//! (quantised nodes, leaf pairs, the other prefetch policy, other stream widths, other
//! trees). docs/bvh.md quotes its figures.
//!
//! `cargo bench --features bvh-experiments --bench bvh_layouts` (~1 min for the default
//! rows). `BVH_LAYOUTS=stream8,stream8q` picks (and orders) rows, `BVH_CASES` cases,
//! `BVH_TORUS=N` the mesh (as in `benches/bvh.rs`); `BVH_V1` .. `BVH_V4` the variant trees
//! (`common::bvh_input::variant_options`). Each row's gain is against the row above it,
//! or against the row named as its base below.
mod common;
use common::bvh_input::{camera_rays, random_rays, torus, variant_options, wide8_stats};
use common::table::{Row, anon_huge_kb, count_hits, pick_rows, pools, trace_chunks};
use photonlab::geometry::bvh::tuning::*;
use photonlab::geometry::bvh_binary::BinaryBvh;
use photonlab::geometry::{Bvh, Ray, TraversalStats, WidePath};
use std::time::Instant;

const fn row(name: &'static str, base: Option<&'static str>) -> Row {
    Row { name, base }
}

/// Every row. Names: `wide4` … `+stream` are the 4-wide steps; `wide8` / `stream8` the
/// 8-wide queries (`Bvh::closest_hit` / `closest_hits` on an AVX2 CPU).
const ROWS: [Row; 33] = [
    // The binary traversal (pbrt-v4's layout).
    row("binary", None),
    // The 4-wide tree with no refinement (only stacked interior children prefetched).
    row("wide4", None),
    // + every accepted child prefetched, leaf blocks included (`PREFETCH_CHILDREN`).
    row("+prefetch", None),
    // + the winner's primitive prefetched (`PREFETCH_PRIM`).
    row("+prim", None),
    // + nodes, blocks and primitives on 2 MiB pages (= `Bvh::closest_hit` on the SSE path).
    row("+hugepages", None),
    // + `STREAM_WIDTH` rays interleaved per thread (`Bvh::closest_hits`).
    row("+stream", None),
    // The 8-wide tree, single rays and the stream.
    row("wide8", Some("+hugepages")),
    row("stream8", Some("+stream")),
    // The 4-wide and 8-wide streams with other widths than `STREAM_WIDTH`.
    row("stream4", Some("+stream")),
    row("stream16", Some("+stream")),
    row("stream8w4", Some("stream8")),
    row("stream8w6", Some("stream8")),
    row("stream8w12", Some("stream8")),
    row("stream8w16", Some("stream8")),
    // The other prefetch policy of `bvh8::Walk8::step` (next node only for single rays,
    // every entered child for streams, the reverse of the default).
    row("wide8pf", Some("wide8")),
    row("stream8pf", Some("stream8")),
    // The winner's `Hit` built by re-running the scalar triangle test (no `LANE_HIT`).
    row("wide8rerun", Some("wide8")),
    row("stream8rerun", Some("stream8")),
    // The quantised 8-wide nodes (`QUANT8`, `bvh8q`).
    row("wide8q", Some("wide8")),
    row("stream8q", Some("stream8")),
    // The 8-wide stream with the single-ray refinements only, + the deferred triangle
    // `Hit` (`DEFER_HIT`), + the ray/output prefetch (`PREFETCH_IO`: = `stream8`).
    row("stream8single", None),
    row("+defer", None),
    row("+io", None),
    // Leaves as block pairs in one 8-lane test (`PAIR8`, `tri8`).
    row("wide8pair", Some("wide8")),
    row("stream8pair", Some("stream8")),
    // `stream8` / `wide8` on the trees of `BVH_V1` .. `BVH_V4` (`variant_options`).
    row("stream8v1", Some("stream8")),
    row("stream8v2", Some("stream8")),
    row("stream8v3", Some("stream8")),
    row("stream8v4", Some("stream8")),
    row("wide8v1", Some("wide8")),
    row("wide8v2", Some("wide8")),
    row("wide8v3", Some("wide8")),
    row("wide8v4", Some("wide8")),
];

/// The table's default rows.
const DEFAULT_ROWS: [&str; 8] = ["binary", "wide4", "+prefetch", "+prim", "+hugepages", "+stream", "wide8", "stream8"];

/// Variant trees (`BVH_V1` .. `BVH_V4`).
const N_VARIANTS: usize = 4;

/// The trees measured: `sse` as `Bvh::build` makes it but forced to the 4-wide SSE path,
/// `small` its copy on 4 KiB pages, `avx2` on the 8-wide AVX2 path, the binary traversal,
/// and the variant trees on the 8-wide path (empty unless a row needs them).
struct Trees<'a> {
    sse: &'a Bvh,
    avx2: &'a Bvh,
    small: &'a Bvh,
    bin: &'a BinaryBvh<'a>,
    variants: &'a [Bvh],
}

/// Hits of `Bvh::closest_hits_tuned::<TUNE>` on `chunk` (the stream, or one ray at a time).
fn tuned<const TUNE: u32>(bvh: &Bvh, chunk: &[Ray], st: &mut TraversalStats, stream: bool) -> usize {
    let mut out = Vec::with_capacity(chunk.len());
    bvh.closest_hits_tuned::<TUNE>(chunk, f32::INFINITY, st, &mut out, stream);
    count_hits(&out)
}

/// Hits of `Bvh::closest_hits_width::<W>` on `chunk`.
fn width<const W: usize>(bvh: &Bvh, chunk: &[Ray], st: &mut TraversalStats) -> usize {
    let mut out = Vec::with_capacity(chunk.len());
    bvh.closest_hits_width::<W>(chunk, f32::INFINITY, st, &mut out);
    count_hits(&out)
}

fn single(bvh: &Bvh, chunk: &[Ray], st: &mut TraversalStats) -> usize {
    chunk.iter().filter(|r| bvh.closest_hit(r, f32::INFINITY, st).is_some()).count()
}

fn stream(bvh: &Bvh, chunk: &[Ray], st: &mut TraversalStats) -> usize {
    let mut out = Vec::with_capacity(chunk.len());
    bvh.closest_hits(chunk, f32::INFINITY, st, &mut out);
    count_hits(&out)
}

fn trace(trees: &Trees, row: &str, rays: &[Ray]) -> (usize, TraversalStats) {
    let Trees { sse, avx2, small, bin, variants } = trees;
    let variant = |name: &str| name.chars().last().and_then(|c| c.to_digit(10)).map_or(0, |d| d as usize - 1);
    trace_chunks(rays, |chunk, st| match row {
        "binary" => chunk.iter().filter(|r| bin.closest_hit(r, f32::INFINITY, st).is_some()).count(),
        "wide4" => chunk.iter().filter(|r| small.closest_hit_tuned::<0>(r, f32::INFINITY, st).is_some()).count(),
        "+prefetch" => chunk.iter().filter(|r| small.closest_hit_tuned::<PREFETCH_CHILDREN>(r, f32::INFINITY, st).is_some()).count(),
        "+prim" => chunk.iter().filter(|r| small.closest_hit_tuned::<{ PREFETCH_CHILDREN | PREFETCH_PRIM }>(r, f32::INFINITY, st).is_some()).count(),
        "+hugepages" => single(sse, chunk, st),
        "+stream" => stream(sse, chunk, st),
        "wide8" => single(avx2, chunk, st),
        "stream8" => stream(avx2, chunk, st),
        "stream4" => width::<4>(sse, chunk, st),
        "stream16" => width::<16>(sse, chunk, st),
        "stream8w4" => width::<4>(avx2, chunk, st),
        "stream8w6" => width::<6>(avx2, chunk, st),
        "stream8w12" => width::<12>(avx2, chunk, st),
        "stream8w16" => width::<16>(avx2, chunk, st),
        "wide8pf" | "stream8pf" => {
            let mut out = Vec::with_capacity(chunk.len());
            avx2.closest_hits_other_prefetch(chunk, f32::INFINITY, st, &mut out, row == "stream8pf");
            count_hits(&out)
        }
        "wide8rerun" | "stream8rerun" => tuned::<{ BEST & !LANE_HIT }>(avx2, chunk, st, row == "stream8rerun"),
        "wide8q" | "stream8q" => tuned::<{ SINGLE_RAY | QUANT8 }>(avx2, chunk, st, row == "stream8q"),
        "stream8single" => tuned::<SINGLE_RAY>(avx2, chunk, st, true),
        "+defer" => tuned::<{ SINGLE_RAY | DEFER_HIT }>(avx2, chunk, st, true),
        "+io" => tuned::<{ SINGLE_RAY | DEFER_HIT | PREFETCH_IO }>(avx2, chunk, st, true),
        "wide8pair" => tuned::<{ SINGLE_RAY | PAIR8 }>(avx2, chunk, st, false),
        "stream8pair" => tuned::<{ BEST | PAIR8 }>(avx2, chunk, st, true),
        r if r.starts_with("stream8v") => stream(&variants[variant(r)], chunk, st),
        r if r.starts_with("wide8v") => single(&variants[variant(r)], chunk, st),
        _ => unreachable!("row {row}"),
    })
}

fn main() {
    let side = std::env::var("BVH_TORUS").ok().and_then(|v| v.parse().ok()).unwrap_or(224usize);
    let prims = torus(side, side);
    let t0 = Instant::now();
    let bvh = Bvh::build(prims.clone());
    println!(
        "torus: {} triangles, BVH build {:.1} ms (all threads), {} nodes, depth {}, {:.1} MB",
        prims.len(),
        t0.elapsed().as_secs_f64() * 1e3,
        bvh.node_count(),
        bvh.depth(),
        bvh.memory_bytes() as f64 / 1e6
    );
    println!("{}", wide8_stats(&bvh));
    let rows = pick_rows(&ROWS, &DEFAULT_ROWS);
    let variants: Vec<Bvh> = (0..N_VARIANTS)
        .map(|k| {
            if !rows.iter().any(|r| r.name == format!("stream8v{}", k + 1) || r.name == format!("wide8v{}", k + 1)) {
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
    let avx2 = bvh.clone().with_path(WidePath::Avx2x8);
    if avx2.path() != WidePath::Avx2x8 {
        println!("no AVX2 on this CPU: the 8-wide rows run the 4-wide SSE path");
    }
    let trees = Trees { sse: &sse, avx2: &avx2, small: &small, bin: &bin, variants: &variants };
    println!("{} kB of this process on transparent huge pages (AnonHugePages)", anon_huge_kb().map_or("?".to_string(), |k| k.to_string()));
    let b = bvh.bounds();
    let cases = [("coherent", camera_rays(512, 512)), ("incoherent", random_rays(1 << 18, b.min, b.max))];
    common::table::run(&cases, &pools(), &rows, |row, rays| trace(&trees, row, rays));
}
