//! FLIP and SSIM against independent implementations, on the image pairs in
//! tests/fixtures/flip/ (see its README.md): NVIDIA's reference FLIP as the PyPI package
//! `flip-evaluator` 1.7 computes it, and scikit-image 0.26's `structural_similarity` with
//! Wang et al.'s parameters, both pinned in `expected.json` by `make_expected.py`.
mod common;
use photonlab::metrics::{flip, perceptual, ssim};
use std::path::PathBuf;

fn fixtures() -> PathBuf {
    common::repo().join("tests/fixtures/flip")
}

fn png(name: &str) -> image::RgbImage {
    image::open(fixtures().join(name)).unwrap_or_else(|e| panic!("{name}: {e}")).to_rgb8()
}

fn expected() -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(fixtures().join("expected.json")).unwrap();
    serde_json::from_str::<serde_json::Value>(&text).unwrap().as_array().unwrap().clone()
}

#[test]
fn flip_matches_nvidias_reference_implementation() {
    let cases = expected();
    assert!(cases.len() >= 5, "identical, noise, blur, colour shift and a render");
    for c in &cases {
        let (r, t) = (c["reference"].as_str().unwrap(), c["test"].as_str().unwrap());
        let want = c["flip"].as_f64().unwrap();
        let got = flip::flip_srgb8(&png(t), &png(r)).unwrap().mean;
        eprintln!("FLIP {t} vs {r}: {got:.6} (flip-evaluator {want:.6})");
        if r == t {
            assert_eq!(got, 0.0, "an image against itself");
        }
        assert!((got - want).abs() < 1e-3, "{t} vs {r}: FLIP {got}, the reference implementation {want}");
    }
}

#[test]
fn ssim_matches_scikit_image() {
    for c in &expected() {
        let (r, t) = (c["reference"].as_str().unwrap(), c["test"].as_str().unwrap());
        let want = c["ssim"].as_f64().unwrap();
        let (a, b) = (png(t), png(r));
        let (w, h) = a.dimensions();
        let got = ssim::ssim(&ssim::luma(&a), &ssim::luma(&b), w as usize, h as usize).unwrap();
        eprintln!("SSIM {t} vs {r}: {got:.9} (scikit-image {want:.9})");
        assert!((got - want).abs() < 1e-6, "{t} vs {r}: SSIM {got}, scikit-image {want}");
    }
}

/// On linear images, both metrics see what `image.png` shows: a film and its reference
/// measured through `perceptual::measure` give the figures of their tone-mapped PNGs,
/// and a larger reference is box-filtered down first. Also prints what FLIP costs on a
/// 500x500 image (the shipped reference against a darker copy).
#[test]
fn films_are_measured_as_their_pngs_and_flip_cost_is_printed() {
    let reference = photonlab::film::read_exr(&common::repo().join("refs/cornell_box_reflective_sphere_ref.exr")).unwrap();
    let mut darker = reference.clone();
    darker.pixels.iter_mut().for_each(|p| *p *= 0.8);
    let t0 = std::time::Instant::now();
    let m = perceptual::measure(&darker, &reference, 0.0).unwrap();
    eprintln!("FLIP + SSIM of {}x{}: {:.3} s (FLIP {:.4}, SSIM {:.4})", darker.width, darker.height, t0.elapsed().as_secs_f64(), m.flip.mean, m.ssim.unwrap());
    let t0 = std::time::Instant::now();
    let (a8, r8) = (photonlab::film::io::to_srgb8(&darker, 0.0), photonlab::film::io::to_srgb8(&reference, 0.0));
    let f = flip::flip_srgb8(&a8, &r8).unwrap();
    eprintln!("FLIP alone, 500x500, one thread: {:.3} s", t0.elapsed().as_secs_f64());
    assert_eq!(f.mean, m.flip.mean);
    assert_eq!(m.ssim, ssim::ssim(&ssim::luma(&a8), &ssim::luma(&r8), 500, 500));
    assert!(m.flip.mean > 0.01 && m.ssim.unwrap() < 1.0);
    // A 64x64 film against the 500x500 reference: the reference is box-filtered down.
    let small = reference.resample(64, 64);
    let same = perceptual::measure(&small, &reference, 0.0).unwrap();
    assert_eq!(same.flip.mean, 0.0);
    assert!((same.ssim.unwrap() - 1.0).abs() < 1e-12);
    assert!(perceptual::measure(&reference, &small, 0.0).is_err(), "a smaller reference is refused");
}
