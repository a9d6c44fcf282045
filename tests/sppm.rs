//! Stochastic progressive photon mapping against the path-traced reference, the white
//! furnace and final gathering; and the pictures of the photon map.
mod common;
use common::*;
use photonlab::scene::Scene;

fn cornell_ref(name: &str) -> String {
    format!("reference: {:?}", repo().join("refs").join(format!("{name}_ref.exr")).display().to_string())
}

/// The error falls (within noise) over passes 1, 4, 16, 64, ends well below the first
/// pass, and below final gathering with as many photons in one map.
#[test]
fn error_falls_over_passes_and_beats_final_gather() {
    let scene = seed_scene("cornell_box_diffuse_sphere.obj");
    let per_pass = 4000u64;
    let exp = experiment(&scene, 32, 32, &format!("shade: sppm(passes: 64, photons_per_pass: {per_pass})"), &cornell_ref("cornell_box_diffuse_sphere"));
    let out = render(&exp);
    let curve = &out.report.error_curve;
    println!("sppm error curve: {curve:?}");
    let at = |pass: u32| curve.iter().find(|p| p.pass == pass).unwrap_or_else(|| panic!("no error at pass {pass}: {curve:?}")).rmse;
    let passes: Vec<u32> = curve.iter().map(|p| p.pass).collect();
    assert_eq!(passes, vec![1, 2, 4, 8, 16, 32, 64]);
    let (e1, e4, e16, e64) = (at(1), at(4), at(16), at(64));
    assert!(e4 < e1 * 1.02 && e16 < e4 * 1.02 && e64 < e16 * 1.02, "RMSE not falling: {curve:?}");
    assert!(e64 < 0.6 * e1, "RMSE fell too little: {e1} -> {e64}");
    // The final image is the pass-64 snapshot, and the report's error is its error.
    let final_err = out.report.error.as_ref().expect("reference set").rmse;
    let mean_pct = out.report.error.as_ref().expect("reference set").mean_bias_pct;
    println!("sppm image mean vs reference: {mean_pct:?} %");
    assert!(mean_pct.iter().all(|&p| p.abs() < 5.0), "image mean off the reference by {mean_pct:?} %");
    assert!((final_err - e64).abs() < 1e-9, "{final_err} vs {e64}");
    assert_eq!(out.report.counters.get("photons_emitted_sppm"), Some(&(64 * per_pass)));
    assert!(out.report.skipped.iter().any(|s| s.stage == "photons" && s.reason.contains("sppm")), "{:?}", out.report.skipped);
    for (name, img) in &out.debug_images {
        assert_eq!((img.width, img.height), (32, 32), "{name}");
    }
    assert_eq!(out.debug_images.iter().filter(|(n, _)| n.starts_with("sppm_pass_")).count(), 7);
    // Final gathering with the whole photon budget in one map.
    let fg = experiment(
        &scene,
        32,
        32,
        &format!("photons: standard(count: {}, caustic_count: 0), shade: final_gather()", 64 * per_pass),
        &cornell_ref("cornell_box_diffuse_sphere"),
    );
    let fg_err = render(&fg).report.error.expect("reference set").rmse;
    println!("final_gather RMSE at {} photons: {fg_err}", 64 * per_pass);
    assert!(e64 < fg_err, "sppm RMSE {e64} not below final_gather {fg_err} at {} photons", 64 * per_pass);
}

/// Inside a closed diffuse sphere of albedo ρ emitting Le everywhere the radiance is
/// Le / (1 − ρ): emission + direct light come from the camera pass, every further
/// bounce from the photons.
#[test]
fn white_furnace() {
    let (rho, le) = (0.5f32, 1.0f32);
    let exp = experiment("unused.obj", 16, 16, "shade: sppm(passes: 8, photons_per_pass: 20000)", "");
    let out = render_scene(&exp, Scene::build(furnace(rho, le)));
    let want = le / (1.0 - rho);
    let mean = out.film.mean();
    for c in 0..3 {
        assert!(((mean[c] - want) / want).abs() < 0.03, "channel {c} = {} want {want}", mean[c]);
    }
    assert_eq!(out.film.count_nan_inf(), (0, 0));
}

/// A one-pass run keeps no snapshot (it would be the final image again) and still
/// reports its error; two passes keep both snapshots.
#[test]
fn one_pass_writes_no_duplicate_snapshot() {
    let scene = seed_scene("cornell_box_diffuse_sphere.obj");
    let snaps = |passes: u32| {
        let exp = experiment(&scene, 16, 16, &format!("shade: sppm(passes: {passes}, photons_per_pass: 2000)"), &cornell_ref("cornell_box_diffuse_sphere"));
        let out = render(&exp);
        assert!(out.report.error.is_some());
        let names: Vec<String> = out.debug_images.iter().map(|(n, _)| n.clone()).filter(|n| n.starts_with("sppm_pass_")).collect();
        (names, out.report.error_curve.len())
    };
    assert_eq!(snaps(1), (vec![], 0));
    assert_eq!(snaps(2), (vec!["sppm_pass_0001".to_string(), "sppm_pass_0002".to_string()], 2));
}

#[test]
fn bit_identical_across_thread_counts() {
    let mut a = experiment(&seed_scene("cornell_box_reflective_sphere.obj"), 16, 16, "shade: sppm(passes: 3, photons_per_pass: 3000)", "");
    let mut b = a.clone();
    a.threads = 1;
    b.threads = 2;
    let (fa, fb) = (render(&a).film, render(&b).film);
    assert!(fa.pixels.iter().zip(&fb.pixels).all(|(x, y)| x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits)));
}

/// Hashing the landings (`grid: photons`, each visible point gathers) and hashing the
/// visible points (`grid: visible_points`, each landing scatters) pair the same photons
/// with the same points in the same order: the images are equal bit for bit, over passes
/// whose radii shrink, in both layouts of the landing grid (the ring's few landings are
/// spread over the cells they reach; the Cornell box's many are listed once), and the
/// default (`auto`) is the photon side.
#[test]
fn both_grid_sides_give_the_same_image_bit_for_bit() {
    let bits = |f: &photonlab::film::Film| f.pixels.iter().flat_map(|p| p.to_array().map(f32::to_bits)).collect::<Vec<u32>>();
    for (scene, photons, many_landings) in [("cornell_box_reflective_sphere.obj", 3000, true), ("reflective_ring.obj", 1500, false)] {
        let (w, h) = (32u32, 24u32);
        let run = |grid: &str| {
            let exp = experiment(&seed_scene(scene), w, h, &format!("shade: sppm(passes: 3, photons_per_pass: {photons}{grid})"), "");
            render(&exp)
        };
        let (gather, scatter, auto) = (run(", grid: photons"), run(", grid: visible_points"), run(""));
        assert_eq!(bits(&gather.film), bits(&scatter.film), "{scene}: the two sides differ");
        assert_eq!(bits(&gather.film), bits(&auto.film), "{scene}: auto is not the photon side");
        let counter = |o: &photonlab::run::RunOutcome, c: &str| o.report.counters.get(c).copied().unwrap_or(0);
        for c in ["sppm_photon_landings", "sppm_photon_contributions", "shadow_rays"] {
            assert_eq!(counter(&gather, c), counter(&scatter, c), "{scene}: {c}");
        }
        let (landings, contributions) = (counter(&gather, "sppm_photon_landings"), counter(&gather, "sppm_photon_contributions"));
        assert!(contributions > 0, "{scene}: no photon reached a visible point");
        // The landing grid's layout rule: spread while 8 entries per landing fit in one per pixel.
        assert_eq!(8 * landings / 3 > (w * h) as u64, many_landings, "{scene}: {landings} landings in 3 passes");
        // The photon side keeps no per-pixel visible points, flux or counts.
        let mem = |o: &photonlab::run::RunOutcome| o.report.memory_bytes.get("sppm_pixels").copied().unwrap_or(0);
        assert!(mem(&gather) * 2 < mem(&scatter), "{scene}: {} vs {} bytes", mem(&gather), mem(&scatter));
    }
}

/// The three pictures are written with the image's size, and the photon picture
/// accounts for every stored photon (drawn or off-screen).
#[test]
fn pictures_of_the_photon_map() {
    let mut exp = experiment(
        &seed_scene("cornell_box_reflective_sphere.obj"),
        40,
        30,
        "photons: standard(count: 6000, caustic_count: 3000), shade: photon_direct_vis(spp: 1)",
        "",
    );
    exp.output.debug = ["photons", "kdtree", "radius"].map(String::from).to_vec();
    let dir = std::env::temp_dir().join(format!("photonlab-sppm-pictures-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (run_dir, out) = photonlab::run::run_to_dir(&exp, &dir, Some("run"), None, &Default::default()).unwrap_or_else(|e| panic!("{e:#}"));
    for name in ["photons", "kdtree", "radius"] {
        let (_, img) = out.debug_images.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no {name} picture"));
        assert_eq!((img.width, img.height), (40, 30));
        assert!(img.pixels.iter().any(|p| p.max_element() > 0.0), "{name} is black");
        let png = image::open(run_dir.join(format!("{name}.png"))).unwrap_or_else(|e| panic!("{name}.png: {e}"));
        assert_eq!((png.width(), png.height()), (40, 30));
    }
    let c = &out.report.counters;
    let stored = c["tree_photons_global"] + c["tree_photons_caustic"];
    assert!(c["tree_photons_caustic"] > 0);
    assert_eq!(c["debug_photons_drawn"] + c["debug_photons_offscreen"], stored);
    // The camera looks into the box: most photons are in view.
    assert!(c["debug_photons_drawn"] * 2 > stored, "{c:?}");
    assert!(c["debug_kdtree_cells"] > 10);
    let _ = std::fs::remove_dir_all(&dir);
}

/// sppm's radius picture shows its final per-pixel radius, smaller than the first one.
#[test]
fn sppm_radius_picture() {
    let mut exp = experiment(&seed_scene("cornell_box_diffuse_sphere.obj"), 24, 24, "shade: sppm(passes: 6, photons_per_pass: 3000, initial_radius: 40.0)", "");
    exp.output.debug = vec!["radius".to_string()];
    let out = render(&exp);
    let (_, img) = out.debug_images.iter().find(|(n, _)| n == "radius").expect("radius picture");
    assert_eq!((img.width, img.height), (24, 24));
    let note = out.report.notes.iter().find(|n| n.contains("sppm final per-pixel radius")).expect("radius note");
    let r_max: f32 = note.split("red = ").nth(1).and_then(|s| s.split(' ').next()).and_then(|s| s.parse().ok()).unwrap_or_else(|| panic!("{note}"));
    assert!(r_max < 40.0 && r_max > 40.0 * (2.0f32 / 3.0).powi(6).sqrt() * 0.99, "{note}");
}

/// The time budget (`seconds`): passes stop once it is spent (checked after each
/// pass, so at least one pass runs), `passes` caps them, and the passes a budget reached
/// give bit for bit the image of that many fixed passes (the same per-pass streams).
#[test]
fn time_budget_stops_passes_and_matches_fixed_passes() {
    let scene = seed_scene("cornell_box_reflective_sphere.obj");
    let sppm = |params: &str| render(&experiment(&scene, 16, 16, &format!("shade: sppm({params}, photons_per_pass: 2000)"), ""));
    let passes = |o: &photonlab::run::RunOutcome| o.report.counters["sppm_passes"];
    assert_eq!(passes(&sppm("passes: 0, seconds: 1e-9")), 1, "a budget already spent still runs one pass");
    assert_eq!(passes(&sppm("passes: 3, seconds: 1e6")), 3, "passes caps a budget that is not spent");
    let timed = sppm("passes: 0, seconds: 0.2");
    let k = passes(&timed);
    assert!(k >= 1);
    let fixed = sppm(&format!("passes: {k}"));
    assert_eq!(timed.film, fixed.film, "{k} passes by the budget == passes: {k}");
    // Neither passes nor a budget: refused, not an endless loop.
    let exp = experiment(&scene, 16, 16, "shade: sppm(passes: 0, seconds: 0)", "");
    let (loaded, load_seconds) = photonlab::run::load_scene(&exp).unwrap();
    assert!(photonlab::run::execute(&exp, loaded, load_seconds, &Default::default()).is_err());
}
