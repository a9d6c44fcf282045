//! Photon-map kd-trees: build time and k = 50 nearest-neighbour throughput on photons
//! lying on surfaces (the six faces of a box plus a sphere), next to kiddo 6.3's
//! `ImmutableKdTree` on the same points and queries in the same run. Every `photon_tree`
//! variant in the registry (`systems/registry.rs`) takes part, with its default parameters.
//!
//! A plain timed `main` (harness = false) so the whole run stays around two minutes on
//! a shared 2-core machine: `cargo bench --bench kdtree`. Environment:
//! `KDTREE_QUERIES=N` query count (default 50 000), `KDTREE_ROUNDS=R` alternating
//! rounds (default 5), `KDTREE_BUILD_MAX=N` largest build size (default 5 000 000),
//! `KDTREE_LEAF=N` / `KDTREE_CELL=S` the bucket trees' leaf size / the grid's cell.
//!
//! Robust to other load on the machine the way benches/bvh.rs is: the structures run
//! in alternation, round after round, and the tables give medians over rounds, both of
//! queries per wall second and per CPU second of this process (the per-core figure when
//! other processes steal time), and the median of the per-round ratios to kiddo (a
//! load change during one round hits both sides of that round's ratio alike).
mod common;
use common::cpu_seconds;
use std::hint::black_box;
use std::num::NonZero;
use std::time::Instant;

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use photonlab::experiment::Stages;
use photonlab::photon_map::synthetic::{self, Rng};
use photonlab::photon_map::{KnnHeap, PhotonFilter, PhotonTree, QueryStats};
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

/// Every `photon_tree` variant of the registry (so a new tree is benched the moment it is
/// registered), with the environment's overrides applied to the variants that have the
/// parameter: `KDTREE_LEAF=N` sets `leaf_size` (default: each variant's own),
/// `KDTREE_CELL=S` sets `cell_size` (the hash grid's cell; default automatic).
fn trees() -> Vec<(&'static str, Stages)> {
    let overrides = [("KDTREE_LEAF", "leaf_size"), ("KDTREE_CELL", "cell_size")];
    let names = Stages::variants_of("photon_tree").expect("the registry has a photon_tree slot");
    names
        .iter()
        .map(|&name| {
            let mut stages = Stages::default();
            stages.set("photon_tree", None, name).unwrap_or_else(|e| panic!("photon_tree={name}: {e:#}"));
            for (var, param) in overrides {
                let Ok(value) = std::env::var(var) else { continue };
                if stages.photon_tree.params_ron().contains(&format!("{param}:")) {
                    stages.set("photon_tree", Some(param), &value).unwrap_or_else(|e| panic!("{var}={value} for photon_tree `{name}`: {e:#}"));
                }
            }
            if stages.photon_tree.system().as_tree().is_none() {
                panic!("photon_tree variant `{name}` builds no tree (as_tree is None)");
            }
            (name, stages)
        })
        .collect()
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool")
}

/// Our kNN over `queries` in `pool`: the sum of k-th distances (a checksum) and the
/// work counters.
fn ours_sum(tree: &dyn PhotonTree, queries: &[glam::Vec3], pool: &rayon::ThreadPool, max_r2: f32) -> (f64, QueryStats) {
    pool.install(|| {
        queries
            .par_chunks(2048)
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

/// kiddo's `nearest_n` (optionally `within`) over `queries` in `pool`: the same checksum.
fn kiddo_sum(tree: &ImmutableKdTree<f32, 3>, queries: &[[f32; 3]], pool: &rayon::ThreadPool, max_r2: Option<f32>) -> f64 {
    let k = NonZero::new(K).expect("K > 0");
    pool.install(|| {
        queries
            .par_chunks(2048)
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
    })
}

fn median_of(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// Runs `f` once and returns (its result, wall seconds, CPU seconds if measurable).
fn timed<T>(f: impl FnOnce() -> T) -> (T, f64, Option<f64>) {
    let (t, c) = (Instant::now(), cpu_seconds());
    let r = f();
    let wall = t.elapsed().as_secs_f64();
    let cpu = cpu_seconds().zip(c).map(|(b, a)| b - a).filter(|&c| c > 0.0);
    (r, wall, cpu)
}

/// Build rounds for `n` photons: more for small (fast, noisy) builds, one at 5·10⁶.
fn build_rounds(n: usize, rounds: usize) -> usize {
    if n <= 100_000 {
        rounds.max(5)
    } else if n <= 1_000_000 {
        rounds.min(3)
    } else {
        1
    }
}

fn env_usize(name: &str, default: usize) -> usize {
    std::env::var(name).ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}

/// One contender of the kNN table.
enum Contender<'a> {
    Kiddo(&'a ImmutableKdTree<f32, 3>),
    Ours(&'a dyn PhotonTree),
}

fn main() {
    let n_queries = env_usize("KDTREE_QUERIES", 50_000);
    let rounds = env_usize("KDTREE_ROUNDS", 5).max(1);
    let build_max = env_usize("KDTREE_BUILD_MAX", 5_000_000);
    let sizes: Vec<usize> = [10_000usize, 100_000, 1_000_000, 5_000_000].into_iter().filter(|&n| n <= build_max.max(1_000_000)).collect();
    let n_max = *sizes.last().expect("sizes");
    let all = synthetic::on_surfaces(n_max, 1);
    let mut rng = Rng::new(2);
    let queries: Vec<glam::Vec3> = (0..n_queries).map(|_| synthetic::surface_point(&mut rng).0).collect();
    let queries_arr: Vec<[f32; 3]> = queries.iter().map(|q| q.to_array()).collect();
    println!("photons on box faces + sphere; {n_queries} queries, k = {K}; {} threads available; {rounds} rounds", rayon::current_num_threads());
    let pools = [(1usize, pool(1)), (2, pool(2))];

    println!("\n## build: median over alternating 1-thread / 2-thread rounds (wall ms); ns/(n log2 n) must stay flat");
    println!("{:<14} {:>9} {:>9} {:>9} {:>8} {:>10} {:>6} {:>8}", "tree", "photons", "1 thr ms", "2 thr ms", "speedup", "ns/nlog2n", "depth", "B/photon");
    let mut big: Vec<Box<dyn PhotonTree>> = Vec::new();
    for (name, stages) in trees() {
        let Some(variant) = stages.photon_tree.system().as_tree() else { continue };
        let build = |photons| variant.build_tree(photons);
        for &n in &sizes {
            let r = build_rounds(n, rounds);
            let (mut t1, mut t2) = (vec![], vec![]);
            let mut last = None;
            for _ in 0..r {
                let input = all[..n].to_vec();
                let (tree, w, _) = timed(|| pools[0].1.install(|| build(input)));
                t1.push(w);
                drop(tree);
                let input = all[..n].to_vec();
                let (tree, w, _) = timed(|| pools[1].1.install(|| build(input)));
                t2.push(w);
                last = Some(tree);
            }
            let tree = last.expect("rounds >= 1");
            let (m1, m2) = (median_of(t1), median_of(t2));
            let per = m1 * 1e9 / (n as f64 * (n as f64).log2());
            println!(
                "{name:<14} {n:>9} {:>9.2} {:>9.2} {:>7.2}x {per:>10.2} {:>6} {:>8.2}",
                m1 * 1e3,
                m2 * 1e3,
                m1 / m2,
                tree.depth(),
                tree.bytes_per_photon()
            );
            if n == 1_000_000 {
                big.push(tree);
            }
        }
    }
    let points: Vec<[f32; 3]> = all.iter().map(|p| p.pos).collect();
    for &n in &sizes {
        let r = build_rounds(n, rounds);
        let (mut t1, mut t2) = (vec![], vec![]);
        for _ in 0..r {
            let (_, w, _) = timed(|| pools[0].1.install(|| ImmutableKdTree::<f32, 3>::new_from_slice(&points[..n]).expect("kiddo build")));
            t1.push(w);
            let (_, w, _) = timed(|| pools[1].1.install(|| ImmutableKdTree::<f32, 3>::new_from_slice_parallel(&points[..n]).expect("kiddo build")));
            t2.push(w);
        }
        let (m1, m2) = (median_of(t1), median_of(t2));
        println!(
            "{:<14} {n:>9} {:>9.2} {:>9.2} {:>7.2}x {:>10.2}   (2 thr: new_from_slice_parallel)",
            "kiddo",
            m1 * 1e3,
            m2 * 1e3,
            m1 / m2,
            m1 * 1e9 / (n as f64 * (n as f64).log2())
        );
    }
    let kiddo = ImmutableKdTree::<f32, 3>::new_from_slice(&points[..1_000_000]).expect("kiddo build");
    drop(points);
    drop(all);

    for (label, max_r2) in [("unbounded", None), ("max_radius 0.05", Some(0.05f32 * 0.05))] {
        println!("\n## k = {K} nearest, 1e6 photons, {label}: medians of {rounds} alternating rounds");
        println!("{:<14} {:>4} {:>10} {:>10} {:>9} {:>9}  per query", "", "thr", "q/s wall", "q/s CPU", "x wall", "x CPU");
        for (threads, pool) in &pools {
            let mut contenders = vec![("kiddo", Contender::Kiddo(&kiddo))];
            contenders.extend(big.iter().map(|t| (t.name(), Contender::Ours(t.as_ref()))));
            let (mut wall, mut cpu) = (vec![vec![]; contenders.len()], vec![vec![]; contenders.len()]);
            let mut sums = vec![0.0f64; contenders.len()];
            let mut stats = vec![QueryStats::default(); contenders.len()];
            for _ in 0..rounds {
                for (c, (_, who)) in contenders.iter().enumerate() {
                    let ((sum, st), w, cp) = timed(|| match who {
                        Contender::Kiddo(t) => (kiddo_sum(t, &queries_arr, pool, max_r2), QueryStats::default()),
                        Contender::Ours(t) => ours_sum(*t, &queries, pool, max_r2.unwrap_or(f32::INFINITY)),
                    });
                    wall[c].push(n_queries as f64 / w);
                    cpu[c].push(cp.map_or(f64::NAN, |cp| n_queries as f64 / cp));
                    sums[c] = sum;
                    stats[c] = st;
                }
            }
            for (c, (name, _)) in contenders.iter().enumerate() {
                let ratio = |v: &[Vec<f64>]| median_of(v[c].iter().zip(&v[0]).map(|(a, b)| a / b).collect());
                let agree = ((sums[c] - sums[0]) / sums[0].max(1e-30)).abs() < 1e-4;
                println!(
                    "{name:<14} {threads:>4} {:>10.0} {:>10.0} {:>8.2}x {:>8.2}x  {:.0} nodes, {:.0} photons tested{}",
                    median_of(wall[c].clone()),
                    median_of(cpu[c].clone()),
                    ratio(&wall),
                    ratio(&cpu),
                    stats[c].nodes_visited as f64 / n_queries as f64,
                    stats[c].photons_tested as f64 / n_queries as f64,
                    if agree { "" } else { "  (k-th distances DIFFER from kiddo)" }
                );
            }
        }
    }
    for r in [0.01f32, 0.03] {
        println!("\n## radius queries r = {r}, 1e6 photons: queries/s (best of 2)");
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
