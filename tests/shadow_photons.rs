//! Shadow photons (Jensen & Christensen 1995; seed §3.2): spawning, per-light
//! classification, the shadow rays saved and the error kept. Small images, few photons.
mod common;

use common::{experiment, render, render_scene, repo};
use photonlab::ecs::{Hit, Pixel, RunSettings};
use photonlab::film::read_exr;
use photonlab::metrics::compare;
use photonlab::render::photon_maps::{GatherRes, PhotonMaps};
use photonlab::render::shadow_classify::{LightClass, MAX_CLASSIFIED_LIGHTS, ShadowClassifier, ShadowTest};
use photonlab::render::shadow_photon_cast as shadow_photons;
use photonlab::run::{load_scene, plan};
use photonlab::systems::shadow_photons::{all_hits, recursive};

/// Photon mapping with shadow rays at the first diffuse hit, `test` choosing the shadow
/// test (`off`, `full`, `no_direct()`), everything else fixed.
fn stages(test: &str, count: u32) -> String {
    format!(
        "photons: standard(count: {count}, caustic_count: 0, store_direct: false), gather: knn(k: 50, max_radius: 1.0), \
         shade: photon_direct_vis(spp: 2, shadow_samples: 4), shadow_photons: all_hits(), shadow_test: {test}"
    )
}

fn counter(o: &photonlab::run::RunOutcome, name: &str) -> u64 {
    o.report.counters.get(name).copied().unwrap_or(0)
}

#[test]
fn no_occluder_is_never_shadowed_and_casts_almost_no_shadow_rays() {
    // The bare Cornell box: one-sided walls facing in, the light is the front wall. No
    // light ray crosses a second surface, so there is nothing to cast a shadow.
    let scene = "../scenes/cornell_box.obj";
    let off = render(&experiment(scene, 32, 32, &stages("off()", 20_000), ""));
    // The plan sees that nothing can occlude (docs/needs.md) and leaves the
    // shadow photons and the test out: the image is that of `off`, bit for bit.
    let exp = experiment(scene, 32, 32, &stages("full()", 20_000), "");
    let skipped = render(&exp);
    assert!(skipped.report.skipped.iter().any(|s| s.stage == "shadow_photons" && s.reason.contains("no surface can shadow another")));
    assert_eq!(skipped.film, off.film);
    // Forced back in through the scene's feature flag, the test finds no shadow photon.
    let mut forced = photonlab::scene::Scene::build(photonlab::scene::load_scene(&exp.scene).unwrap());
    forced.features.has_occluder = true;
    let full = render_scene(&exp, forced);
    assert_eq!(counter(&full, "shadow_photons_stored"), 0);
    assert!(counter(&full, "shadow_test_direct_photons_stored") > 10_000);
    assert_eq!(counter(&full, "points_shadowed_by_photons"), 0, "{:?}", full.report.counters);
    let lit = counter(&full, "points_lit_by_photons");
    let pen = counter(&full, "points_in_penumbra");
    assert!(lit > 50 * pen.max(1), "lit {lit}, penumbra {pen}");
    let (rays_full, rays_off) = (counter(&full, "shadow_rays"), counter(&off, "shadow_rays"));
    // `off` casts one ray per light sample (32·32 pixels · 2 spp · 4 samples = 8192, a few
    // fewer where a point faces away from the light) plus one per cosine sample whose line
    // meets the light; `full` casts almost none.
    assert!(rays_off > 7_500 && rays_full * 100 <= rays_off, "full {rays_full} vs off {rays_off}");
    // Lit points take their samples as visible: the image is the same where nothing occludes.
    let m = compare(&full.film, &off.film).unwrap();
    assert!(m.relmse < 1e-6, "{m:?}");
}

#[test]
fn full_and_no_direct_keep_the_error_of_off() {
    // The reflective ring (the seed's Table 2 scene) against a path-traced reference made
    // here, and the Cornell box with the mirror sphere against the shipped reference.
    let ring = "../scenes/reflective_ring.obj";
    let ring_ref = render(&experiment(ring, 32, 32, "shade: path(spp: 256)", "")).film;
    let cornell = "../scenes/cornell_box_reflective_sphere.obj";
    let cornell_ref = read_exr(&repo().join("refs/cornell_box_reflective_sphere_ref.exr")).unwrap();
    let run = |scene: &str, reference: &photonlab::film::Film, test: &str| {
        let o = render(&experiment(scene, 32, 32, &stages(test, 40_000), ""));
        let e = compare(&o.film, reference).unwrap().relmse;
        (o, e)
    };
    let (off, e_off) = run(ring, &ring_ref, "off()");
    let (full, e_full) = run(ring, &ring_ref, "full()");
    let (nd, e_nd) = run(ring, &ring_ref, "no_direct(threshold: 0.25)");
    let (r_off, r_full, r_nd) = (counter(&off, "shadow_rays"), counter(&full, "shadow_rays"), counter(&nd, "shadow_rays"));
    eprintln!("ring relMSE off {e_off:.5} full {e_full:.5} no_direct {e_nd:.5}; shadow rays {r_off} {r_full} {r_nd}");
    assert!(e_full <= e_off * 1.01, "full {e_full} vs off {e_off}");
    assert!(e_nd <= e_off * 1.01, "no_direct {e_nd} vs off {e_off}");
    assert!(r_full * 2 < r_off && r_nd < r_off, "{r_off} {r_full} {r_nd}");
    assert!(counter(&full, "points_shadowed_by_photons") > 0, "the ring's umbra is found");
    assert_eq!(counter(&nd, "points_shadowed_by_photons"), 0, "no_direct never claims a full shadow");

    let (c_off, ec_off) = run(cornell, &cornell_ref, "off()");
    let (c_full, ec_full) = run(cornell, &cornell_ref, "full()");
    eprintln!("cornell relMSE off {ec_off:.5} full {ec_full:.5}; shadow rays {} {}", counter(&c_off, "shadow_rays"), counter(&c_full, "shadow_rays"));
    assert!(ec_full <= ec_off * 1.01, "full {ec_full} vs off {ec_off}");
    assert!(counter(&c_full, "shadow_rays") * 2 < counter(&c_off, "shadow_rays"));
    // `no_direct` at its default threshold keeps the error too (at the seed's 1/4 it
    // called the Cornell box's penumbrae lit once the power-weighted roulette kept more
    // indirect photons: +15 % relMSE; systems/shadow_test/no_direct.rs).
    let (c_nd, ec_nd) = run(cornell, &cornell_ref, "no_direct()");
    eprintln!("cornell no_direct relMSE {ec_nd:.5}; shadow rays {}", counter(&c_nd, "shadow_rays"));
    assert!(ec_nd <= ec_off * 1.01, "no_direct {ec_nd} vs off {ec_off}");
    assert!(counter(&c_nd, "shadow_rays") * 2 < counter(&c_off, "shadow_rays"));

    // The Cornell box with the diffuse sphere: the same +1 % bound for both tests.
    let diffuse = "../scenes/cornell_box_diffuse_sphere.obj";
    let diffuse_ref = read_exr(&repo().join("refs/cornell_box_diffuse_sphere_ref.exr")).unwrap();
    let (d_off, ed_off) = run(diffuse, &diffuse_ref, "off()");
    let (d_full, ed_full) = run(diffuse, &diffuse_ref, "full()");
    let (d_nd, ed_nd) = run(diffuse, &diffuse_ref, "no_direct()");
    let rays = |o: &photonlab::run::RunOutcome| counter(o, "shadow_rays");
    eprintln!("cornell diffuse relMSE off {ed_off:.5} full {ed_full:.5} no_direct {ed_nd:.5}; shadow rays {} {} {}", rays(&d_off), rays(&d_full), rays(&d_nd));
    assert!(ed_full <= ed_off * 1.01, "diffuse full {ed_full} vs off {ed_off}");
    assert!(ed_nd <= ed_off * 1.01, "diffuse no_direct {ed_nd} vs off {ed_off}");
    assert!(rays(&d_full) * 2 < rays(&d_off) && rays(&d_nd) * 2 < rays(&d_off));
}

#[test]
fn recursive_and_all_hits_store_the_same_shadow_photons() {
    let exp = experiment("../scenes/reflective_ring.obj", 16, 16, &stages("full()", 1), "");
    let (scene, _) = load_scene(&exp).unwrap();
    let n = 20_000;
    let (a, ca) = shadow_photons::cast(&scene, 7, n, true, &recursive::Params {});
    let (b, cb) = shadow_photons::cast(&scene, 7, n, true, &all_hits::Params {});
    let shadows = |v: &[shadow_photons::Stored]| v.iter().filter(|s| !s.direct).map(|s| (s.photon.position, s.light)).collect::<Vec<_>>();
    let (sa, sb) = (shadows(&a), shadows(&b));
    assert!(sa.len() > 500, "the ring shadows the floor: {} shadow photons", sa.len());
    assert_eq!(sa.len(), sb.len());
    assert_eq!(a.iter().filter(|s| s.direct).count(), b.iter().filter(|s| s.direct).count());
    // Same multiset of positions: match each recursive photon with an unused all-hits one
    // within tolerance (both lists are in photon order, so the match is found nearby).
    // Tolerance: a ray nearly tangent to the ring's cylinder walls has two close roots,
    // computed from different origins by the two variants; their error is ~sqrt(ε)·R
    // (~1e-3 for R = 4), far below the photon spacing.
    const TOL: f32 = 5e-3;
    let mut used = vec![false; sb.len()];
    let mut unmatched = Vec::new();
    for (i, (p, l)) in sa.iter().enumerate() {
        let lo = i.saturating_sub(64);
        let hi = (i + 64).min(sb.len());
        let j = (lo..hi).chain(0..sb.len()).find(|&j| !used[j] && sb[j].1 == *l && sb[j].0.distance(*p) < TOL);
        match j {
            Some(j) => used[j] = true,
            None => unmatched.push(*p),
        }
    }
    let leftover: Vec<_> = sb.iter().zip(&used).filter(|(_, u)| !**u).map(|(s, _)| s.0).collect();
    for p in unmatched.iter().take(5) {
        let nearest = leftover.iter().map(|q| q.distance(*p)).fold(f32::INFINITY, f32::min);
        eprintln!("recursive photon at {p} (radius {}) unmatched; nearest unmatched all_hits photon {nearest}", (p.x * p.x + p.z * p.z).sqrt());
    }
    for q in leftover.iter().take(5) {
        eprintln!("all_hits photon at {q} (radius {}) unmatched", (q.x * q.x + q.z * q.z).sqrt());
    }
    assert!(unmatched.is_empty(), "{} of {} recursive shadow photons have no all_hits twin", unmatched.len(), sa.len());
    // One traversal per light ray against one per surface crossed (plus the miss).
    assert_eq!(cb.secondary_rays, n);
    assert!(ca.secondary_rays > cb.secondary_rays + sa.len() as u64, "{} vs {}", ca.secondary_rays, cb.secondary_rays);
    assert!(ca.bvh_nodes_visited > cb.bvh_nodes_visited, "{} vs {}", ca.bvh_nodes_visited, cb.bvh_nodes_visited);

    // The pipeline reports the same stored count and fewer traversals with all_hits.
    let o_rec = render(&experiment("../scenes/reflective_ring.obj", 16, 16, &stages("full()", 20_000).replace("all_hits()", "recursive()"), ""));
    let o_all = render(&experiment("../scenes/reflective_ring.obj", 16, 16, &stages("full()", 20_000), ""));
    assert_eq!(counter(&o_rec, "shadow_photons_stored"), counter(&o_all, "shadow_photons_stored"));
    assert!(counter(&o_all, "shadow_photon_bvh_traversals") < counter(&o_rec, "shadow_photon_bvh_traversals"));
    assert!(compare(&o_rec.film, &o_all.film).unwrap().relmse < 1e-4);
}

#[test]
fn two_lights_save_shadow_rays_per_light() {
    let scene_path = "../scenes/two_lights.obj";
    let (w, h) = (40, 40);
    let exp_full = experiment(scene_path, w, h, &stages("full()", 40_000), "");
    let off = render(&experiment(scene_path, w, h, &stages("off()", 40_000), ""));
    let full = render(&exp_full);
    let (r_off, r_full) = (counter(&off, "shadow_rays"), counter(&full, "shadow_rays"));

    // Classify every camera hit again with the run's maps and count the points a test
    // over all lights together (the seed's) would have to shade with shadow rays: every
    // point that is not lit by all lights nor shadowed from all.
    let (scene, _) = load_scene(&exp_full).unwrap();
    let settings = RunSettings { width: w, height: h, seed: 1, threads: 2, memory_budget_bytes: 1 << 30, progress: false };
    let mut p = plan(&exp_full, scene.clone(), settings);
    p.run().unwrap();
    let world = &mut p.world;
    let hits: Vec<photonlab::geometry::Hit> = world.query::<(&Pixel, &Hit)>().iter(world).filter_map(|(_, h)| h.hit).collect();
    let maps = world.resource::<PhotonMaps>();
    let gather = world.resource::<GatherRes>();
    let test = world.resource::<ShadowTest>();
    let classifier = ShadowClassifier::new(Some(test), Some(maps), Some(gather), scene.lights.num_lights);
    assert_eq!(scene.lights.num_lights, 2);
    let (mut points, mut joint_penumbra, mut mixed) = (0u32, 0u32, 0u32);
    let mut c = Default::default();
    for h in &hits {
        if !scene.bsdf(h).has_diffuse() {
            continue;
        }
        let mut classes = [LightClass::Penumbra; MAX_CLASSIFIED_LIGHTS];
        classifier.classify(h.p, h.ng, &mut c, &mut classes);
        points += 1;
        let (a, b) = (classes[0], classes[1]);
        if !(a == LightClass::Lit && b == LightClass::Lit) && !(a == LightClass::Shadowed && b == LightClass::Shadowed) {
            joint_penumbra += 1;
        }
        if a != b && (a == LightClass::Lit || b == LightClass::Lit) {
            mixed += 1;
        }
    }
    eprintln!("points {points}, joint penumbra {joint_penumbra}, lit by one light only {mixed}; shadow rays full {r_full} off {r_off}");
    assert!(mixed * 20 > points, "the sphere's two shadows are lit by the other light: {mixed} of {points}");
    // Per-light classification casts fewer rays than even a perfect joint test would.
    assert!((r_full as f64) < r_off as f64 * joint_penumbra as f64 / points as f64, "{r_full} vs {r_off} × {joint_penumbra}/{points}");
    let classified = counter(&full, "points_lit_by_photons") + counter(&full, "points_shadowed_by_photons") + counter(&full, "points_in_penumbra");
    // Two classes (one per light) per diffuse shading point: at least every diffuse
    // camera hit counted above, more where mirror bounces shade too.
    assert_eq!(classified % 2, 0, "two classes per shading point");
    assert!(classified >= 2 * points as u64, "{classified} classes for {points} diffuse camera hits");
    assert!(counter(&full, "points_shadowed_by_photons") > 0);
}

#[test]
fn shadow_rays_picture_marks_the_penumbra_only() {
    let mut exp = experiment("../scenes/cornell_box_reflective_sphere.obj", 32, 32, &stages("full()", 20_000), "");
    exp.output.debug = vec!["shadow_rays".into()];
    let o = render(&exp);
    let (name, img) = o.debug_images.iter().find(|(n, _)| n == "shadow_rays").expect("the shadow_rays picture");
    assert_eq!((name.as_str(), img.width, img.height), ("shadow_rays", 32, 32));
    let blue = img.pixels.iter().filter(|p| p.z > 0.6 && p.z > p.x + 0.3).count();
    assert!(blue > 0 && blue < img.pixels.len() / 2, "{blue} blue pixels of {}", img.pixels.len());
}

/// Antiphoton casting feeds the shadow test: with `shadow_test: full`
/// its deposits behind the light rays' first hits play the shadow photons' part, so the
/// same image is made with fewer shadow rays, within the +1 % relMSE bound the shadow test
/// keeps with shadow photons. On the ring, whose small light casts an umbra, points are
/// found fully shadowed too. (Only a light path's own first hit counts: counting deposits
/// behind the first hit of a *bounced* path made every point a penumbra point, and saved
/// 3 % of the rays.)
#[test]
fn antiphotons_drive_the_shadow_test() {
    for (scene, reference, umbra) in [
        ("../scenes/cornell_box_reflective_sphere.obj", "refs/cornell_box_reflective_sphere_ref.exr", false),
        ("../scenes/reflective_ring.obj", "refs/reflective_ring_photonlab_path.exr", true),
    ] {
        let reference = read_exr(&repo().join(reference)).unwrap();
        let run = |test: &str| {
            let s = format!(
                "photons: antiphoton(count: 40000, caustic_count: 0), gather: knn(k: 50, max_radius: 1.0), \
                 shade: photon_direct_vis(spp: 2, shadow_samples: 4), shadow_test: {test}"
            );
            let o = render(&experiment(scene, 32, 32, &s, ""));
            let e = compare(&o.film, &reference).unwrap().relmse;
            (o, e)
        };
        let (off, e_off) = run("off()");
        let (full, e_full) = run("full()");
        let (r_off, r_full) = (counter(&off, "shadow_rays"), counter(&full, "shadow_rays"));
        let class = |k: &str| counter(&full, &format!("points_{k}"));
        eprintln!(
            "{scene}, antiphoton casting: relMSE off {e_off:.5} full {e_full:.5}; shadow rays {r_off} {r_full}; lit {} shadowed {} penumbra {}",
            class("lit_by_photons"),
            class("shadowed_by_photons"),
            class("in_penumbra")
        );
        assert!(counter(&full, "antiphotons_stored") > 0);
        assert!(r_full * 2 < r_off, "{scene}: the antiphotons' shadow information saves shadow rays: {r_full} vs {r_off}");
        assert!(class("lit_by_photons") > 0 && class("in_penumbra") > 0, "{scene}");
        assert_eq!(class("shadowed_by_photons") > 0, umbra, "{scene}: points in a full shadow");
        assert!(e_full <= e_off * 1.01, "{scene}: full {e_full} vs off {e_off}");
        // Without direct photons (the seed's memory saving), the light rays' blocked
        // crossings are kept as shadow photons only, and `no_direct` reads them.
        let s = "photons: antiphoton(count: 40000, caustic_count: 0, store_direct: false), gather: knn(k: 50, max_radius: 1.0), \
                 shade: photon_direct_vis(spp: 2, shadow_samples: 4), shadow_test: no_direct()";
        let nd = render(&experiment(scene, 32, 32, s, ""));
        let e_nd = compare(&nd.film, &reference).unwrap().relmse;
        eprintln!("{scene}, antiphotons without direct photons: no_direct relMSE {e_nd:.5}, shadow rays {}", counter(&nd, "shadow_rays"));
        assert!(counter(&nd, "shadow_photons_stored") > 0, "{scene}: {:?}", nd.report.counters);
        assert!(counter(&nd, "shadow_rays") < r_off && counter(&nd, "points_lit_by_photons") > 0, "{scene}");
        assert!(e_nd <= e_off * 1.01, "{scene}: no_direct {e_nd} vs off {e_off}");
    }
}

/// The shadow test under the ratio estimator (`direct_light: ratio`): a point the shadow
/// photons call lit takes the closed-form unshadowed light with no ray, so the test
/// saves rays as it does under MIS, and the error stays within +1 % of the ratio
/// estimator's without the test (the bound the shadow test keeps; on both Cornell boxes).
#[test]
fn the_shadow_test_under_the_ratio_estimator() {
    for (scene, reference) in [
        ("../scenes/cornell_box_reflective_sphere.obj", "refs/cornell_box_reflective_sphere_ref.exr"),
        ("../scenes/cornell_box_diffuse_sphere.obj", "refs/cornell_box_diffuse_sphere_ref.exr"),
    ] {
        let reference = read_exr(&repo().join(reference)).unwrap();
        let run = |test: &str| {
            let s = format!(
                "photons: standard(count: 40000, caustic_count: 0), shadow_photons: all_hits(), gather: knn(k: 50, max_radius: 1.0), \
                 shade: photon_direct_vis(spp: 2, shadow_samples: 4), shadow_test: {test}"
            );
            let o = render(&experiment(scene, 32, 32, &s, "direct_light: ratio"));
            let e = compare(&o.film, &reference).unwrap().relmse;
            (o, e)
        };
        let (off, e_off) = run("off()");
        let (full, e_full) = run("full()");
        let (r_off, r_full) = (counter(&off, "shadow_rays"), counter(&full, "shadow_rays"));
        eprintln!(
            "{scene}, ratio estimator: relMSE off {e_off:.5} full {e_full:.5}; shadow rays {r_off} {r_full}; lit {}",
            counter(&full, "points_lit_by_photons")
        );
        assert!(counter(&full, "points_lit_by_photons") > 0, "{scene}");
        assert!(r_full * 2 < r_off, "{scene}: lit points need no ray: {r_full} vs {r_off}");
        assert!(e_full <= e_off * 1.01, "{scene}: full {e_full} vs off {e_off}");
    }
}
