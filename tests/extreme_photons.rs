//! Photon counts and photon distributions at their extremes: coincident, collinear and
//! coplanar photons in every tree variant (bounded depth, queries equal to brute force),
//! all photons landing at one point through the whole pipeline, 0 and 1 photon in every
//! map for every variant, and more photons than the memory budget allows.
mod common;
use common::extreme::*;
use common::*;
use glam::Vec3;
use photonlab::ecs::{Counters, RunSettings};
use photonlab::photon_map::{KnnHeap, MapPhoton, PhotonFilter, PhotonTree, QueryStats, brute, synthetic};
use photonlab::run::plan;
use photonlab::scene::{CameraDesc, Projection, Scene, SceneDesc};
use photonlab::systems::photon_tree::{hash_grid, left_balanced, median, midpoint};

fn trees(photons: &[MapPhoton]) -> Vec<Box<dyn PhotonTree>> {
    vec![
        Box::new(median::build(photons.to_vec(), &median::Params::default())),
        Box::new(midpoint::build(photons.to_vec(), &midpoint::Params::default())),
        Box::new(left_balanced::build(photons.to_vec(), &left_balanced::Params::default())),
        Box::new(hash_grid::build(photons.to_vec(), &hash_grid::Params::default())),
    ]
}

/// Depth bound: a balanced tree over n photons in leaves of ≥ 1 needs ⌈log₂ n⌉ + 1
/// levels; a midpoint tree on degenerate input must stop splitting when a cell cannot be
/// split (all photons equal along every axis), not recurse to the stack limit. Every
/// variant must stay within the traversal stack ([`photonlab::photon_map::tree::MAX_DEPTH`]).
fn depth_bound(tree: &dyn PhotonTree, n: usize) -> usize {
    let log = (n.max(1) as f64).log2().ceil() as usize + 2;
    match tree.name() {
        "midpoint" => photonlab::photon_map::tree::MAX_DEPTH,
        _ => log,
    }
}

fn check_queries(tree: &dyn PhotonTree, what: &str, queries: &[Vec3]) {
    let photons = tree.photons();
    let mut heap = KnnHeap::new();
    let mut stats = QueryStats::default();
    for &q in queries {
        for r in [0.0f32, 1e-4, 0.01, 0.3] {
            let mut got = Vec::new();
            tree.for_each_within(q, r * r, &mut stats, &mut |i, d2| got.push((i, d2)));
            got.sort_by_key(|&(i, _)| i);
            assert_eq!(got, brute::within(photons, q, r * r), "{}/{what}: radius {r} at {q}", tree.name());
        }
        for k in [1usize, 50, 1000] {
            for max_r2 in [1e-4f32, f32::INFINITY] {
                tree.knn(q, k, max_r2, &PhotonFilter::ALL, &mut heap, &mut stats);
                let mut got: Vec<f32> = heap.as_slice().iter().map(|n| n.dist2).collect();
                got.sort_by(f32::total_cmp);
                assert_eq!(got, brute::knn_dist2(photons, q, k, max_r2, &PhotonFilter::ALL), "{}/{what}: knn k={k} at {q}", tree.name());
            }
        }
    }
}

/// 10⁵ photons at one point, on a line and on a plane (the conformance suite in
/// `photon_map::conformance` runs 3·10³–10⁴ of each; this is the stiff size).
#[test]
fn degenerate_photon_distributions_build_bounded_trees_with_exact_queries() {
    let n = 100_000;
    let at = Vec3::new(0.3, 0.25, 0.5);
    let cases = [("coincident", synthetic::coincident(n, at)), ("line", synthetic::on_line(n, 3)), ("plane", synthetic::on_plane(n, 4))];
    for (what, photons) in &cases {
        let queries = [at, at + Vec3::new(1e-5, 0.0, 0.0), Vec3::new(0.5, 0.25, 0.5), Vec3::new(0.7, 0.5, 0.2), Vec3::new(2.0, -1.0, 0.5)];
        for tree in trees(photons) {
            assert_eq!(tree.photons().len(), n, "{}/{what}: photons lost", tree.name());
            let bound = depth_bound(tree.as_ref(), n);
            assert!(tree.depth() <= bound, "{}/{what}: depth {} over {bound}", tree.name(), tree.depth());
            check_queries(tree.as_ref(), what, &queries);
        }
    }
}

/// A light 1e-3 wide facing down 1e-6 above a black-backed floor in an open scene: every
/// stored photon lands within 1e-3 of one point (bounced photons escape), through the
/// whole pipeline, for every variant: finite, non-negative, and the spot is lit.
#[test]
fn all_photons_at_one_point_through_the_pipeline() {
    let c = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    let mut tris = quad_facing([c(-1., 0., -1.), c(1., 0., -1.), c(1., 0., 1.), c(-1., 0., 1.)], c(0., 1., 0.), 0);
    let (h, e) = (1e-6f32, 5e-4f32);
    tris.extend(quad_facing([c(-e, h, -e), c(e, h, -e), c(e, h, e), c(-e, h, e)], c(0., -1., 0.), 1));
    let desc = SceneDesc {
        name: "spot".into(),
        materials: vec![grey("floor", 0.5, 0.0), grey("light", 0.0, 1e6)],
        triangles: tris,
        camera: CameraDesc { position: c(0., 0.05, 0.05), look_at: c(0., 0., 0.), up: Vec3::Y, projection: Projection::Perspective { fov_deg: 40.0 } },
        ..Default::default()
    };
    for v in all_variants(2000, 1, 0.001) {
        let out = render_scene(&experiment("unused.obj", 12, 12, &v.stages, &v.extra), Scene::build(desc.clone()));
        assert_sane(&out, &v.name);
    }
}

/// 0 and 1 photon in each map (global, caustic, sppm pass), every variant, on the seed's
/// Cornell box with the mirror sphere (so the caustic map exists): finite, non-negative
/// images, the emitted count reported as asked; `sppm` with 0 photons per pass renders direct light.
#[test]
fn zero_and_one_photon_every_variant() {
    let scene = seed_scene("cornell_box_reflective_sphere.obj");
    for (global, caustic) in [(0u64, 0u64), (1, 0), (0, 1), (1, 1)] {
        let budget = photonlab::ecs::SuiteBudget { photons: global, caustic_photons: caustic, spp: 1, scale: 1.0 };
        for v in variants(&budget).into_iter().filter(|v| v.photon_based) {
            let exp = experiment(&scene, 12, 12, &v.stages, &v.extra);
            let out = render(&exp);
            assert_sane(&out, &format!("{} with {global} + {caustic} photons", v.name));
            if !v.casts_own_photons {
                assert_eq!(counter(&out, "photons_emitted_global"), global, "{}: {:?}", v.name, out.report.counters);
            } else if global == 0 {
                // No photon per pass: no landing, and the image is the camera paths' direct
                // light, so it is not black (the box's light reaches the walls).
                assert_eq!(counter(&out, "sppm_photon_landings"), 0);
                assert!(out.film.mean().max_element() > 0.0, "sppm with 0 photons rendered black");
            }
        }
    }
}

/// More photons than `memory_budget_mib` allows: the run is refused before any photon is
/// traced, and the message gives the estimated memory and the budget. (`sppm` keeps one
/// pass's landings at a time, so its budget is per pass.)
#[test]
fn over_budget_is_refused_before_casting() {
    let scene_path = seed_scene("cornell_box_reflective_sphere.obj");
    for (kind, stages) in [
        ("standard", "photons: standard(count: 50000000, caustic_count: 0), shade: photon_direct_vis(spp: 1)"),
        ("antiphoton", "photons: antiphoton(count: 50000000, caustic_count: 0), shade: photon_direct_vis(spp: 1)"),
        ("sppm", "shade: sppm(passes: 2, photons_per_pass: 50000000)"),
    ] {
        let exp = experiment(&scene_path, 8, 8, stages, "memory_budget_mib: 64,");
        let (scene, _) = photonlab::run::load_scene(&exp).unwrap_or_else(|e| panic!("{e:#}"));
        let settings = RunSettings { width: 8, height: 8, seed: 1, threads: 2, memory_budget_bytes: 64 << 20, progress: false };
        let mut p = plan(&exp, scene, settings);
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap_or_else(|e| panic!("{e}"));
        let t0 = std::time::Instant::now();
        let err = match pool.install(|| p.run()) {
            Ok(_) => panic!("{kind}: 5·10⁷ photons ran within a 64 MiB budget"),
            Err(e) => format!("{e:#}"),
        };
        eprintln!("{kind}: refused in {:.3} s: {err}", t0.elapsed().as_secs_f64());
        assert!(err.contains("MiB") && err.contains("64.0 MiB"), "{kind}: the message should give the estimate and the budget: {err}");
        // The estimate: at least 36 B (a compact map photon) per emitted photon.
        let estimate: f64 = err.split("about ").nth(1).and_then(|s| s.split(' ').next()).and_then(|s| s.parse().ok()).unwrap_or(0.0);
        assert!(estimate >= 5e7 * 36.0 / 1048576.0, "{kind}: estimate {estimate} MiB is too low: {err}");
        let counters = &p.world.resource::<Counters>().0;
        for c in ["photon_rays", "photons_stored_global", "sppm_photon_landings"] {
            assert_eq!(counters.get(c).copied().unwrap_or(0), 0, "{kind}: photons were traced before refusing: {counters:?}");
        }
        // And through `execute`, as the CLI runs it: an error, no image.
        assert!(photonlab::run::execute(&exp, photonlab::run::load_scene(&exp).unwrap_or_else(|e| panic!("{e:#}")).0, 0.0, &Default::default()).is_err());
    }
}
