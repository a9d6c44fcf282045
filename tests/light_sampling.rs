//! Direct-light estimators end to end on the Cornell box with the mirror sphere, whose
//! light is its whole front wall: `light_sampling` (solid-angle sampling of large light
//! triangles, Arvo 1995, the default, against area sampling) and `direct_light` (the
//! MIS estimator against the ratio estimator of Heitz, Hill & McGuire 2018).
mod common;
use common::*;
use photonlab::experiment::{DirectLight, Experiment, LightSampling};

fn cornell(extra: &str) -> Experiment {
    experiment("../scenes/cornell_box_reflective_sphere.obj", 50, 50, "shade: direct(shadow_samples: 4)", extra)
}

/// Both samplers estimate the same direct light (image means within 2 %); the
/// solid-angle image is closer to a converged render of the same estimator (area
/// sampling at 256 shadow samples) than the area image at the same sample count; and
/// the setting reaches the run (the two images differ).
#[test]
fn solid_angle_and_area_sampling_agree_and_solid_angle_is_quieter() {
    let sa = render(&cornell(""));
    let area = render(&cornell("light_sampling: area"));
    assert_eq!(cornell("").light_sampling, LightSampling::SolidAngle);
    let converged = render(&experiment("../scenes/cornell_box_reflective_sphere.obj", 50, 50, "shade: direct(shadow_samples: 256)", "light_sampling: area"));
    let (m_sa, m_area, m_ref) = (sa.film.mean(), area.film.mean(), converged.film.mean());
    for (a, b) in [(m_sa, m_ref), (m_area, m_ref)] {
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() < 0.02 * b[k].max(1e-3), "means {a} vs converged {b}");
        }
    }
    assert_ne!(sa.film.pixels, area.film.pixels, "light_sampling changed nothing");
    let rmse = |f: &photonlab::film::Film| photonlab::metrics::compare(f, &converged.film).unwrap_or_else(|e| panic!("{e:#}")).rmse;
    let (e_sa, e_area) = (rmse(&sa.film), rmse(&area.film));
    eprintln!("RMSE against 256 area samples: solid angle {e_sa:.4}, area {e_area:.4}");
    assert!(e_sa < 0.8 * e_area, "solid angle {e_sa} vs area {e_area}");
}

/// `--set light_sampling=...` accepts the two names and lists them for anything else.
#[test]
fn light_sampling_override_lists_the_choices() {
    let mut exp = cornell("");
    exp.set("light_sampling=area").unwrap_or_else(|e| panic!("{e:#}"));
    assert_eq!(exp.light_sampling, LightSampling::Area);
    let err = format!("{:#}", exp.set("light_sampling=spherical").err().unwrap_or_else(|| panic!("accepted a bad value")));
    assert!(err.contains("solid_angle") && err.contains("area"), "{err}");
}

/// The ratio estimator (closed-form unshadowed light × the shadow rays' visible
/// fraction) estimates the same direct light as MIS (image means within 1 %, its bias
/// included) with far less noise: against a converged MIS render (256 samples) its
/// RMSE at 4 shadow samples is under half of MIS's. The setting reaches the run.
#[test]
fn ratio_estimator_agrees_with_mis_and_is_quieter() {
    let mis = render(&cornell(""));
    let ratio = render(&cornell("direct_light: ratio"));
    assert_eq!(cornell("").direct_light, DirectLight::Mis);
    let converged = render(&experiment("../scenes/cornell_box_reflective_sphere.obj", 50, 50, "shade: direct(shadow_samples: 256)", ""));
    let (m_mis, m_ratio, m_ref) = (mis.film.mean(), ratio.film.mean(), converged.film.mean());
    for k in 0..3 {
        assert!((m_ratio[k] - m_ref[k]).abs() < 0.01 * m_ref[k].max(1e-3), "ratio mean {m_ratio} vs converged {m_ref}");
        assert!((m_mis[k] - m_ref[k]).abs() < 0.02 * m_ref[k].max(1e-3), "MIS mean {m_mis} vs converged {m_ref}");
    }
    let rmse = |f: &photonlab::film::Film| photonlab::metrics::compare(f, &converged.film).unwrap_or_else(|e| panic!("{e:#}")).rmse;
    let (e_mis, e_ratio) = (rmse(&mis.film), rmse(&ratio.film));
    eprintln!("RMSE against 256 MIS samples: MIS {e_mis:.4}, ratio {e_ratio:.4}");
    assert!(e_ratio < 0.5 * e_mis, "ratio {e_ratio} vs MIS {e_mis}");
    // No more rays: the estimator changes what the samples are used for, not how many.
    let rays = |o: &photonlab::run::RunOutcome| o.report.counters.get("shadow_rays").copied().unwrap_or(0);
    assert!(rays(&ratio) > 0 && rays(&ratio) <= rays(&mis), "shadow rays: ratio {} MIS {}", rays(&ratio), rays(&mis));
}

/// With nothing between the surfaces and the light (the empty Cornell box), every shadow
/// ray reaches it, the ratio is 1 and each point gets the closed-form value: 1 shadow
/// sample and 16 give the same image, and its mean is the converged MIS mean's.
#[test]
fn ratio_estimator_has_no_noise_where_nothing_occludes() {
    let empty = |stages: &str, extra: &str| experiment("../scenes/cornell_box.obj", 32, 32, stages, extra);
    let one = render(&empty("shade: direct(spp: 1, shadow_samples: 1)", "direct_light: ratio"));
    let many = render(&empty("shade: direct(spp: 1, shadow_samples: 16)", "direct_light: ratio"));
    let worst = one.film.pixels.iter().zip(&many.film.pixels).map(|(a, b)| (*a - *b).abs().max_element() / b.max_element().max(1e-3)).fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "1 and 16 shadow samples differ by {worst} (relative) somewhere");
    let mis = render(&empty("shade: direct(spp: 1, shadow_samples: 1)", ""));
    let mis_worst =
        mis.film.pixels.iter().zip(&many.film.pixels).map(|(a, b)| (*a - *b).abs().max_element() / b.max_element().max(1e-3)).fold(0.0f32, f32::max);
    assert!(mis_worst > 0.05, "MIS at 1 sample should be noisy (worst pixel {mis_worst})");
    let converged = render(&empty("shade: direct(spp: 1, shadow_samples: 256)", ""));
    let (a, b) = (many.film.mean(), converged.film.mean());
    for k in 0..3 {
        assert!((a[k] - b[k]).abs() < 0.005 * b[k].max(1e-3), "closed form {a} vs converged MIS {b}");
    }
}

/// `--set direct_light=...` accepts the two names and lists them for anything else.
#[test]
fn direct_light_override_lists_the_choices() {
    let mut exp = cornell("");
    exp.set("direct_light=ratio").unwrap_or_else(|e| panic!("{e:#}"));
    assert_eq!(exp.direct_light, DirectLight::Ratio);
    let err = format!("{:#}", exp.set("direct_light=analytic").err().unwrap_or_else(|| panic!("accepted a bad value")));
    assert!(err.contains("mis") && err.contains("ratio"), "{err}");
}

/// Where the ratio estimator is biased: a floor under a square light with a
/// square occluder between them, seen from above so that most of the image is umbra and
/// penumbra. Its image mean is within 4 % of a converged MIS render (128 samples) at 2
/// shadow samples (4 spp) and within 1.2 % at 8 (the bias falls), its per-pixel error
/// at 2 samples is no larger than MIS's;
/// no pixel is brighter than the unshadowed closed form.
#[test]
fn ratio_estimator_in_a_wide_penumbra() {
    use glam::Vec3;
    use photonlab::scene::{Albedo, CameraDesc, MaterialDesc, Projection, Scene, SceneDesc};
    let c = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    let grey = |name: &str, a: f32, le: f32| MaterialDesc {
        name: name.into(),
        diffuse: Albedo::Constant(Vec3::splat(a)),
        reflective: Vec3::ZERO,
        roughness: 0.0,
        emitted: Vec3::splat(le),
        ..MaterialDesc::default()
    };
    let scene = |with_occluder: bool| {
        let mut tris = quad_facing([c(-2., 0., -2.), c(2., 0., -2.), c(2., 0., 2.), c(-2., 0., 2.)], c(0., 1., 0.), 0);
        tris.extend(quad_facing([c(-0.5, 2., -0.5), c(0.5, 2., -0.5), c(0.5, 2., 0.5), c(-0.5, 2., 0.5)], c(0., 0., 0.), 1));
        if with_occluder {
            // Two-sided in effect: both windings, so it blocks from below and above.
            let sq = [c(-0.4, 1., -0.4), c(0.4, 1., -0.4), c(0.4, 1., 0.4), c(-0.4, 1., 0.4)];
            tris.extend(quad_facing(sq, c(0., 0., 0.), 0));
            tris.extend(quad_facing(sq, c(0., 2., 0.), 0));
        }
        Scene::build(SceneDesc {
            name: "penumbra".into(),
            materials: vec![grey("floor", 0.5, 0.0), grey("light", 0.5, 5.0)],
            triangles: tris,
            camera: CameraDesc { position: c(0.0, 0.9, 0.0), look_at: c(0.0, 0.0, 0.0), up: Vec3::Z, projection: Projection::Perspective { fov_deg: 90.0 } },
            ..Default::default()
        })
    };
    let run = |samples: u32, extra: &str, occluder: bool| {
        render_scene(&experiment("unused.obj", 48, 48, &format!("shade: direct(spp: 4, shadow_samples: {samples})"), extra), scene(occluder))
    };
    let converged = run(128, "", true);
    let (mis, ratio) = (run(2, "", true), run(2, "direct_light: ratio", true));
    let unshadowed = run(1, "direct_light: ratio", false);
    let (m_ref, m_ratio) = (converged.film.mean(), ratio.film.mean());
    let dark = converged.film.pixels.iter().zip(&unshadowed.film.pixels).filter(|(a, b)| a.x < 0.9 * b.x).count();
    assert!(dark * 2 > converged.film.pixels.len(), "only {dark} pixels in shadow: the test needs a wide penumbra");
    // The ratio of sums is biased for finitely many samples (self-normalised importance
    // sampling: the light samples' density is not proportional to the unshadowed
    // contribution), and the bias falls like 1/N. Measured over seeds 1-5: -2.5 % at 2
    // samples, -0.5 % at 8; MIS's own image mean scatters by ±1.5 % at 2 samples.
    let m_ratio8 = run(8, "direct_light: ratio", true).film.mean();
    let (b2, b8) = ((m_ratio.x - m_ref.x) / m_ref.x, (m_ratio8.x - m_ref.x) / m_ref.x);
    assert!(b2.abs() < 0.04, "ratio mean at 2 samples {m_ratio} vs converged MIS {m_ref}");
    assert!(b8.abs() < 0.012 && b8.abs() < b2.abs(), "ratio mean at 8 samples {m_ratio8} (at 2: {m_ratio}) vs converged MIS {m_ref}: the bias must fall");
    assert!((mis.film.mean().x - m_ref.x).abs() < 0.03 * m_ref.x, "MIS mean {} vs converged {m_ref}", mis.film.mean());
    let rmse = |f: &photonlab::film::Film| photonlab::metrics::compare(f, &converged.film).unwrap_or_else(|e| panic!("{e:#}")).rmse;
    let (e_mis, e_ratio) = (rmse(&mis.film), rmse(&ratio.film));
    eprintln!("wide penumbra: RMSE MIS {e_mis:.4}, ratio {e_ratio:.4}; means ratio {m_ratio} converged {m_ref}; {dark} shadowed pixels");
    assert!(e_ratio <= e_mis, "ratio {e_ratio} vs MIS {e_mis}");
    for (r, u) in ratio.film.pixels.iter().zip(&unshadowed.film.pixels) {
        assert!(r.x <= u.x * (1.0 + 1e-5) + 1e-6, "a shadowed pixel {r} over its unshadowed closed form {u}");
    }
}

/// A grey 4x4 floor at y = 0 (material 0) under the emitting triangles `light` (material
/// 1, emission `le`), seen from `eye` toward the origin with up vector `up`.
fn floor_under_light(name: &str, light: Vec<photonlab::scene::TriangleDesc>, le: f32, (eye, up): (glam::Vec3, glam::Vec3)) -> photonlab::scene::SceneDesc {
    use glam::Vec3;
    use photonlab::scene::{CameraDesc, Projection, SceneDesc};
    let c = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    let mut tris = quad_facing([c(-2., 0., -2.), c(2., 0., -2.), c(2., 0., 2.), c(-2., 0., 2.)], c(0., 1., 0.), 0);
    tris.extend(light);
    SceneDesc {
        name: name.into(),
        materials: vec![common::extreme::grey("floor", 0.5, 0.0), common::extreme::grey("light", 0.5, le)],
        triangles: tris,
        camera: CameraDesc { position: eye, look_at: Vec3::ZERO, up, projection: Projection::Perspective { fov_deg: 60.0 } },
        ..Default::default()
    }
}

/// `direct_light: ratio` on a light of more emitting triangles than its closed form
/// takes (an 80-face sphere light) runs MIS and says so in the report; on the Cornell
/// box (2 light triangles) it says nothing.
#[test]
fn ratio_estimator_reports_when_it_falls_back_to_mis() {
    use glam::Vec3;
    use photonlab::scene::Scene;
    let light = common::extreme::icosphere_outward(Vec3::new(0.0, 1.0, 0.0), 0.3, 1, 1);
    let desc = floor_under_light("sphere light", light, 3.0, (Vec3::new(0.0, 2.0, 3.0), Vec3::Y));
    let exp = experiment("unused.obj", 8, 8, "shade: direct(spp: 1, shadow_samples: 1)", "direct_light: ratio");
    let out = render_scene(&exp, Scene::build(desc));
    assert!(out.report.notes.iter().any(|n| n.contains("direct_light: ratio needs at most 64") && n.contains("has 80")), "{:?}", out.report.notes);
    assert!(out.film.mean().x > 0.0);
    let cornell = render(&cornell("direct_light: ratio"));
    assert!(!cornell.report.notes.iter().any(|n| n.contains("direct_light")), "{:?}", cornell.report.notes);
}

/// `ratio_filter` (Heitz et al. 2018 §5): at one shadow sample, filtering the visible
/// fraction over 2 pixels each way brings the direct light much closer to the
/// converged ratio estimate (64 shadow samples, same camera rays) without moving the
/// image mean; with MIS direct light it is ignored, and the report says so.
#[test]
fn ratio_filter_removes_visibility_noise_without_bias() {
    let pdv = |ss: u32, filter: u32, extra: &str| {
        let shade = format!("shade: photon_direct_vis(spp: 1, shadow_samples: {ss}, terms: direct, ratio_filter: {filter})");
        render(&experiment("../scenes/cornell_box_reflective_sphere.obj", 64, 64, &shade, extra))
    };
    let ratio = "direct_light: ratio, light_sampling: area";
    let converged = pdv(64, 0, ratio);
    let (raw, filtered) = (pdv(1, 0, ratio), pdv(1, 2, ratio));
    let rmse = |f: &photonlab::film::Film| photonlab::metrics::compare(f, &converged.film).unwrap_or_else(|e| panic!("{e:#}")).rmse;
    let (e_raw, e_filtered) = (rmse(&raw.film), rmse(&filtered.film));
    eprintln!("direct light, 1 shadow sample, RMSE against 64: unfiltered {e_raw:.4}, filtered {e_filtered:.4}");
    assert!(e_filtered < 0.6 * e_raw, "filtered {e_filtered} vs unfiltered {e_raw}");
    let (m, m_ref) = (filtered.film.mean(), converged.film.mean());
    for k in 0..3 {
        assert!((m[k] - m_ref[k]).abs() < 0.01 * m_ref[k], "filtered mean {m} vs converged {m_ref}");
    }
    assert_eq!(filtered.film.count_nan_inf(), (0, 0));
    // Rays at one pixel in two (interleaved), the filter filling in: still far below the
    // raw single ray, with half its rays and the same mean.
    let interleaved = render(&experiment(
        "../scenes/cornell_box_reflective_sphere.obj",
        64,
        64,
        "shade: photon_direct_vis(spp: 1, shadow_samples: 1, terms: direct, ratio_filter: 3, shadow_ray_stride: 2)",
        ratio,
    ));
    let e_interleaved = rmse(&interleaved.film);
    let rays = |o: &photonlab::run::RunOutcome| o.report.counters.get("shadow_rays").copied().unwrap_or(0);
    eprintln!("interleaved (stride 2, radius 3): RMSE {e_interleaved:.4}, {} rays against {}", rays(&interleaved), rays(&filtered));
    assert!(e_interleaved < 0.6 * e_raw, "interleaved {e_interleaved} vs unfiltered {e_raw}");
    assert!(2 * rays(&interleaved) <= rays(&filtered) + 64, "{} vs {}", rays(&interleaved), rays(&filtered));
    let m = interleaved.film.mean();
    for k in 0..3 {
        assert!((m[k] - m_ref[k]).abs() < 0.01 * m_ref[k], "interleaved mean {m} vs converged {m_ref}");
    }
    // MIS: the filter is a no-op, with a note.
    let (mis, mis_filtered) = (pdv(1, 0, ""), pdv(1, 2, ""));
    assert_eq!(mis.film.pixels, mis_filtered.film.pixels);
    assert!(mis_filtered.report.notes.iter().any(|n| n.contains("ratio_filter 2 ignored")), "{:?}", mis_filtered.report.notes);
    assert!(!filtered.report.notes.iter().any(|n| n.contains("ratio_filter")), "{:?}", filtered.report.notes);
}

/// A small light (~0.01 sr from the floor): MIS direct light takes light samples alone
/// there (no cosine samples, no cosine rays), and still agrees with the exact closed
/// form (the ratio estimator with nothing in the way) within 1 % of the image mean.
#[test]
fn small_lights_are_sampled_by_light_samples_alone() {
    use glam::Vec3;
    use photonlab::scene::Scene;
    let c = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    let light = quad_facing([c(-0.1, 2., -0.1), c(0.1, 2., -0.1), c(0.1, 2., 0.1), c(-0.1, 2., 0.1)], c(0., 0., 0.), 1);
    // Looking straight down from below the light: the floor fills the view.
    let desc = floor_under_light("small light", light, 50.0, (c(0.0, 1.5, 0.0), Vec3::Z));
    let shade = "shade: direct(spp: 1, shadow_samples: 4)";
    let mis = render_scene(&experiment("unused.obj", 24, 24, shade, ""), Scene::build(desc.clone()));
    let exact = render_scene(&experiment("unused.obj", 24, 24, shade, "direct_light: ratio"), Scene::build(desc));
    // Four light rays per pixel, not one more.
    assert_eq!(mis.report.counters.get("shadow_rays").copied(), Some(4 * 24 * 24), "cosine samples were traced");
    let (m, m_ref) = (mis.film.mean(), exact.film.mean());
    assert!(m_ref.x > 0.0);
    for k in 0..3 {
        assert!((m[k] - m_ref[k]).abs() < 0.01 * m_ref[k], "MIS mean {m} vs closed form {m_ref}");
    }
}
