//! Photon-map kd-trees: build time and k = 50 nearest-neighbour throughput on photons
//! lying on surfaces (the six faces of a box plus a sphere), next to kiddo 6.3's
//! `ImmutableKdTree` on the same points and queries in the same run.
//!
//! A plain timed `main` (harness = false) so the whole run stays well under a minute on
//! a shared 2-core machine: `cargo bench --bench kdtree`. `KDTREE_QUERIES=N` changes the
//! query count (default 100 000).
use std::hint::black_box;
use std::num::NonZero;
use std::time::Instant;

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use photonlab::photon_map::synthetic::{self, Rng};
use photonlab::photon_map::{KnnHeap, MapPhoton, PhotonFilter, PhotonTree, QueryStats};
use photonlab::systems::photon_tree::{hash_grid, left_balanced, median, midpoint};
use rayon::prelude::*;

const K: usize = 50;

fn best_of<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..runs {
        let t = Instant::now();
        let r = f();
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(r);
    }
    (best, out.expect("runs >= 1"))
}

type Builder = fn(Vec<MapPhoton>) -> Box<dyn PhotonTree>;

/// `KDTREE_LEAF=N` overrides the bucket trees' leaf size (default: their `Params`).
fn leaf_size(default: usize) -> usize {
    std::env::var("KDTREE_LEAF").ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}

fn builders() -> Vec<(&'static str, Builder)> {
    vec![
        ("midpoint", |p| {
            let leaf_size = leaf_size(midpoint::Params::default().leaf_size);
            Box::new(midpoint::build(p, &midpoint::Params { leaf_size }))
        }),
        ("median", |p| {
            let leaf_size = leaf_size(median::Params::default().leaf_size);
            Box::new(median::build(p, &median::Params { leaf_size }))
        }),
        ("left_balanced", |p| Box::new(left_balanced::build(p, &Default::default()))),
        // `KDTREE_CELL=S` overrides the hash grid's cell size (default: automatic).
        ("hash_grid", |p| {
            let cell_size = std::env::var("KDTREE_CELL").ok().and_then(|s| s.parse().ok()).unwrap_or(0.0);
            Box::new(hash_grid::build(p, &hash_grid::Params { cell_size }))
        }),
    ]
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool")
}

/// Queries/s of our kNN over `queries` on `threads` threads, and a checksum.
fn ours_qps(tree: &dyn PhotonTree, queries: &[glam::Vec3], threads: usize, max_r2: f32) -> (f64, f64, QueryStats) {
    pool(threads).install(|| {
        let (t, (sum, stats)) = best_of(1, || {
            queries
                .par_chunks(4096)
                .map_init(KnnHeap::new, |heap, chunk| {
                    let mut stats = QueryStats::default();
                    let mut sum = 0.0f64;
                    for &q in chunk {
                        tree.knn(q, K, max_r2, &PhotonFilter::ALL, heap, &mut stats);
                        sum += heap.max_dist2().max(0.0) as f64;
                    }
                    (sum, stats)
                })
                .reduce(
                    || (0.0, QueryStats::default()),
                    |mut a, b| {
                        a.0 += b.0;
                        a.1 += b.1;
                        a
                    },
                )
        });
        (queries.len() as f64 / t, sum, stats)
    })
}

/// Radius queries/s (`for_each_within`) over `queries` on `threads` threads, and the
/// photons found per query (a checksum: every structure must find the same).
fn within_qps(tree: &dyn PhotonTree, queries: &[glam::Vec3], threads: usize, r: f32) -> (f64, f64, QueryStats) {
    pool(threads).install(|| {
        let (t, (found, stats)) = best_of(1, || {
            queries
                .par_chunks(4096)
                .map(|chunk| {
                    let mut stats = QueryStats::default();
                    let mut found = 0u64;
                    for &q in chunk {
                        tree.for_each_within(q, r * r, &mut stats, &mut |_, _| found += 1);
                    }
                    (found, stats)
                })
                .reduce(
                    || (0, QueryStats::default()),
                    |mut a, b| {
                        a.0 += b.0;
                        a.1 += b.1;
                        a
                    },
                )
        });
        (queries.len() as f64 / t, found as f64 / queries.len() as f64, stats)
    })
}

fn kiddo_qps(tree: &ImmutableKdTree<f32, 3>, queries: &[[f32; 3]], threads: usize, max_r2: Option<f32>) -> (f64, f64) {
    let k = NonZero::new(K).expect("K > 0");
    pool(threads).install(|| {
        let (t, sum) = best_of(1, || {
            queries
                .par_chunks(4096)
                .map(|chunk| {
                    let mut sum = 0.0f64;
                    for q in chunk {
                        let found = match max_r2 {
                            None => tree.query(q).nearest_n::<SquaredEuclidean<f32>>(k).execute(),
                            Some(r2) => tree.query(q).nearest_n::<SquaredEuclidean<f32>>(k).within(r2).execute(),
                        };
                        sum += found.iter().fold(0.0f32, |m, n| m.max(n.distance)) as f64;
                    }
                    sum
                })
                .sum::<f64>()
        });
        (queries.len() as f64 / t, sum)
    })
}

fn main() {
    let n_queries: usize = std::env::var("KDTREE_QUERIES").ok().and_then(|s| s.parse().ok()).unwrap_or(100_000);
    let all = synthetic::on_surfaces(1_000_000, 1);
    let mut rng = Rng::new(2);
    let queries: Vec<glam::Vec3> = (0..n_queries).map(|_| synthetic::surface_point(&mut rng).0).collect();
    let queries_arr: Vec<[f32; 3]> = queries.iter().map(|q| q.to_array()).collect();
    println!("photons on box faces + sphere; {} queries, k = {K}; {} threads available", n_queries, rayon::current_num_threads());

    println!("\n## build (best of runs, default rayon pool)");
    println!("{:<14} {:>9} {:>10} {:>7} {:>8}", "tree", "photons", "ms", "depth", "B/photon");
    let mut big: Vec<Box<dyn PhotonTree>> = Vec::new();
    for (name, build) in builders() {
        for n in [10_000usize, 100_000, 1_000_000] {
            let runs = if n < 1_000_000 { 3 } else { 1 };
            let (t, tree) = best_of(runs, || build(all[..n].to_vec()));
            println!("{name:<14} {n:>9} {:>10.2} {:>7} {:>8.2}", t * 1e3, tree.depth(), tree.bytes_per_photon());
            if n == 1_000_000 {
                big.push(tree);
            }
        }
    }
    let points: Vec<[f32; 3]> = all.iter().map(|p| p.pos).collect();
    for n in [10_000usize, 100_000, 1_000_000] {
        let runs = if n < 1_000_000 { 3 } else { 1 };
        let (t, _) = best_of(runs, || ImmutableKdTree::<f32, 3>::new_from_slice(&points[..n]).expect("kiddo build"));
        let (tp, _) = best_of(runs, || ImmutableKdTree::<f32, 3>::new_from_slice_parallel(&points[..n]).expect("kiddo build"));
        println!("{:<14} {n:>9} {:>10.2}   (parallel: {:.2} ms)", "kiddo", t * 1e3, tp * 1e3);
    }
    let kiddo = ImmutableKdTree::<f32, 3>::new_from_slice(&points).expect("kiddo build");

    // Rounds interleave kiddo and our trees so load changes on the shared machine hit
    // both alike; each reports its best round.
    for (label, max_r2) in [("unbounded", None), ("max_radius 0.05", Some(0.05f32 * 0.05))] {
        println!("\n## k = {K} nearest, 1e6 photons, {label}: queries/s (x = vs kiddo on as many threads)");
        for threads in [1usize, 2] {
            let mut kiddo_best = (0.0f64, 0.0f64);
            let mut ours_best = vec![(0.0f64, 0.0f64, QueryStats::default()); big.len()];
            for _round in 0..2 {
                let (kq, ksum) = kiddo_qps(&kiddo, &queries_arr, threads, max_r2);
                kiddo_best = (kiddo_best.0.max(kq), ksum);
                for (tree, best) in big.iter().zip(&mut ours_best) {
                    let r = ours_qps(tree.as_ref(), &queries, threads, max_r2.unwrap_or(f32::INFINITY));
                    if r.0 > best.0 {
                        *best = r;
                    }
                }
            }
            let (kq, ksum) = kiddo_best;
            println!("{:<14} {threads} thr {:>10.0}", "kiddo", kq);
            for (tree, &(q, sum, stats)) in big.iter().zip(&ours_best) {
                let agree = ((sum - ksum) / ksum.max(1e-30)).abs() < 1e-4;
                println!(
                    "{:<14} {threads} thr {:>10.0}  x{:.2}  {:.0} nodes, {:.0} photons tested/query{}",
                    tree.name(),
                    q,
                    q / kq,
                    stats.nodes_visited as f64 / n_queries as f64,
                    stats.photons_tested as f64 / n_queries as f64,
                    if agree { "" } else { "  (k-th distances DIFFER from kiddo)" }
                );
            }
        }
    }
    for r in [0.01f32, 0.03] {
        println!("\n## radius queries r = {r}, 1e6 photons: queries/s");
        for threads in [1usize, 2] {
            let mut best = vec![(0.0f64, 0.0f64, QueryStats::default()); big.len()];
            for _round in 0..2 {
                for (tree, b) in big.iter().zip(&mut best) {
                    let res = within_qps(tree.as_ref(), &queries, threads, r);
                    if res.0 > b.0 {
                        *b = res;
                    }
                }
            }
            for (tree, &(q, found, stats)) in big.iter().zip(&best) {
                println!(
                    "{:<14} {threads} thr {:>10.0}  {:.1} found, {:.0} nodes, {:.0} photons tested/query",
                    tree.name(),
                    q,
                    found,
                    stats.nodes_visited as f64 / n_queries as f64,
                    stats.photons_tested as f64 / n_queries as f64
                );
            }
        }
    }
    black_box(&big);
}
