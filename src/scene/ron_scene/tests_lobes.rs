//! Tests of the RON format's glass, metals and lights: each form accepted with its
//! defaults, and each bad value refused at its line and column.
use std::path::{Path, PathBuf};

use glam::{Mat3, Vec3};

use super::*;
use crate::scene::desc::LightDesc;
use crate::scene::surface::{ConductorDesc, DielectricDesc, Surface, conductor_preset};

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

const HEAD: &str = "(camera: (position: (0, 0, 5), look_at: (0, 0, 0), fov: 30),\n";
const SHAPES: &str = " shapes: [ quad(corner: (0, 0, 0), u: (1, 0, 0), v: (0, 1, 0), material: \"m\", two_sided: true) ],\n";

/// A scene with one material `m` (and a quad using it) and the given lights.
fn scene(material: &str, lights: &str) -> String {
    format!("{HEAD} materials: {{ \"m\": {material} }},\n{SHAPES} lights: [{lights}],\n)")
}

fn parse(text: &str) -> Result<SceneDesc> {
    parse_ron_scene(text, Path::new("t.ron"), &dir())
}

fn error_of(text: &str) -> (usize, usize, String) {
    let err = match parse(text) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e,
    };
    let pe = err.downcast_ref::<ParseError>().unwrap_or_else(|| panic!("not a ParseError: {err:#}"));
    (pe.line, pe.column, pe.message.clone())
}

#[test]
fn dielectrics_and_conductors_with_their_defaults() {
    let m = |material: &str| parse(&scene(material, "")).unwrap().materials[0].clone();
    let glass = m("(dielectric: (ior: 1.5))");
    assert_eq!(glass.surface, Surface::Dielectric(DielectricDesc::default()));
    assert_eq!((glass.diffuse, glass.front_only), (Albedo::Constant(Vec3::ZERO), false));
    let water = m("(dielectric: (ior: 1.33, ext_ior: 1.1, transmittance: (0.9, 0.95, 1)))");
    assert_eq!(
        water.surface,
        Surface::Dielectric(DielectricDesc { ior: 1.33, ext_ior: 1.1, reflectance: Vec3::ONE, transmittance: Vec3::new(0.9, 0.95, 1.0) })
    );
    let frosted = m("(dielectric: (roughness: 0.2))");
    assert_eq!(frosted.surface, Surface::RoughDielectric { dielectric: DielectricDesc::default(), alpha: 0.2 });
    let pane = m("(thin_dielectric: (reflectance: (0.5, 0.5, 0.5)))");
    assert_eq!(pane.surface, Surface::ThinDielectric(DielectricDesc { reflectance: Vec3::splat(0.5), ..DielectricDesc::default() }));
    let (eta, k) = conductor_preset("Au").unwrap();
    let gold = m("(conductor: (preset: \"Au\", roughness: 0.15), one_sided: true)");
    assert_eq!(gold.surface, Surface::Conductor(ConductorDesc { eta, k, alpha: 0.15, reflectance: Vec3::ONE }));
    assert!(gold.front_only);
    let custom = m("(conductor: (eta: (0.2, 0.9, 1.1), k: (3.9, 2.5, 2.1), reflectance: (0.8, 0.8, 0.8)))");
    assert_eq!(
        custom.surface,
        Surface::Conductor(ConductorDesc { eta: Vec3::new(0.2, 0.9, 1.1), k: Vec3::new(3.9, 2.5, 2.1), alpha: 0.0, reflectance: Vec3::splat(0.8) })
    );
    // Neither a preset nor eta/k: a perfect mirror, Mitsuba's `none`.
    assert_eq!(m("(conductor: ())").surface, Surface::Conductor(ConductorDesc::default()));
    // The seed's lobe is untouched.
    let seed = m("(diffuse: (0.2, 0.2, 0.2), reflective: (0.5, 0.5, 0.5), roughness: 0.1)");
    assert_eq!((seed.surface, seed.reflective, seed.roughness, seed.front_only), (Surface::Seed, Vec3::splat(0.5), 0.1, false));
}

/// `diffuse` + `conductor` keeps both lobes; past 1 in sum it is kept with a warning that
/// names the material's place.
#[test]
fn diffuse_plus_conductor_sums_and_warns_past_one() {
    let s = parse(&scene("(diffuse: (0.3, 0.3, 0.3), conductor: (preset: \"Cu\", reflectance: (0.5, 0.5, 0.5)))", "")).unwrap();
    assert_eq!(s.materials[0].diffuse, Albedo::Constant(Vec3::splat(0.3)));
    assert!(matches!(s.materials[0].surface, Surface::Conductor(c) if c.reflectance == Vec3::splat(0.5)));
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let s = parse(&scene("(diffuse: (0.6, 0.3, 0.3), conductor: (preset: \"Cu\"))", "")).unwrap();
    assert_eq!(s.materials[0].diffuse, Albedo::Constant(Vec3::new(0.6, 0.3, 0.3)), "kept as written");
    assert!(s.warnings.iter().any(|w| w.contains("t.ron:2:") && w.contains("exceeds 1")), "{:?}", s.warnings);
}

#[test]
fn lights_of_every_kind() {
    let lights = "point(position: (0, 3, 0), intensity: (10, 10, 10)),
        spot(position: (0, 3, 0), look_at: (0, 0, 0), intensity: (50, 40, 30)),
        spot(position: (0, 3, 0), look_at: (3, 3, 0), intensity: (1, 1, 1), cutoff: 30, beam_width: 10),
        directional(direction: (0, -2, 0), irradiance: (2, 2, 2)),
        environment(radiance: (0.1, 0.2, 0.3)),
        environment(map: \"sky_textures/sky.exr\", scale: 2.0, transform: (rotate_y_deg: 90))";
    let s = parse(&scene("(diffuse: (0.5, 0.5, 0.5))", lights)).unwrap();
    assert_eq!(s.lights.len(), 6);
    assert_eq!(s.lights[0], LightDesc::Point { position: Vec3::new(0.0, 3.0, 0.0), intensity: Vec3::splat(10.0) });
    // Mitsuba's defaults: cutoff 20°, beam width ¾ of it.
    assert_eq!(
        s.lights[1],
        LightDesc::Spot {
            position: Vec3::new(0.0, 3.0, 0.0),
            direction: -Vec3::Y,
            intensity: Vec3::new(50.0, 40.0, 30.0),
            cutoff_deg: 20.0,
            beam_width_deg: 15.0
        }
    );
    assert!(matches!(s.lights[2], LightDesc::Spot { direction, cutoff_deg: 30.0, beam_width_deg: 10.0, .. } if direction == Vec3::X));
    assert_eq!(s.lights[3], LightDesc::Directional { direction: -Vec3::Y, irradiance: Vec3::splat(2.0) });
    assert_eq!(s.lights[4], LightDesc::Environment { radiance: Vec3::new(0.1, 0.2, 0.3) });
    let LightDesc::EnvironmentMap { image, scale, to_world, source } = &s.lights[5] else { panic!("{:?}", s.lights[5].kind()) };
    assert_eq!(*scale, 2.0);
    assert!(image.width > 0 && image.texels.iter().all(|t| t.is_finite()));
    assert!(to_world.abs_diff_eq(Mat3::from_rotation_y(90f32.to_radians()), 1e-6));
    assert!(source.ends_with("sky.exr"));
    // With an environment light the default backdrop is black (rays that miss see the
    // environment); without one it stays the seed's white.
    assert_eq!(s.background, Vec3::ZERO);
    assert_eq!(parse(&scene("(diffuse: (0.5, 0.5, 0.5))", "point(position: (0, 1, 0), intensity: (1, 1, 1))")).unwrap().background, Vec3::ONE);
}

/// Every refusal, at the line and column of the field at fault.
#[test]
fn bad_lobes_and_lights_are_refused_at_their_place() {
    let mat = |m: &str| scene(m, "");
    let light = |l: &str| format!("{HEAD} materials: {{ \"m\": (diffuse: (1, 1, 1)) }},\n{SHAPES} lights: [\n  {l},\n])");
    // Materials are on line 2 (the lobe at column 20); lights on line 5.
    let cases: Vec<(String, usize, usize, &str)> = vec![
        (mat("(dielectric: (ior: 0))"), 2, 34, "`ior` must be a finite number > 0"),
        (mat("(dielectric: (ior: -1.5))"), 2, 34, "> 0"),
        (mat("(dielectric: (ext_ior: NaN))"), 2, 34, "`ext_ior`"),
        (mat("(dielectric: (roughness: -0.1))"), 2, 34, "roughness"),
        (mat("(dielectric: (ior: 1.5, sharpness: 2))"), 2, 44, "sharpness"),
        (mat("(thin_dielectric: (roughness: 0.1))"), 2, 39, "roughness"),
        (mat("(thin_dielectric: (transmittance: (1, -1, 1)))"), 2, 39, "transmittance"),
        (mat("(diffuse: (0.5, 0.5, 0.5), dielectric: ())"), 2, 21, "plastic"),
        (mat("(texture: \"wood.ppm\", thin_dielectric: ())"), 2, 21, "plastic"),
        (mat("(dielectric: (), one_sided: true)"), 2, 37, "both sides"),
        (mat("(reflective: (0.5, 0.5, 0.5), conductor: ())"), 2, 50, "at most one"),
        (mat("(dielectric: (), thin_dielectric: ())"), 2, 37, "at most one"),
        (mat("(roughness: 0.2, conductor: (preset: \"Au\"))"), 2, 21, "inside it"),
        (mat("(conductor: (preset: \"Gold\"))"), 2, 33, "known: none, a-C, Ag, Al, Au"),
        (mat("(conductor: (preset: \"Au\", eta: (1, 1, 1), k: (1, 1, 1)))"), 2, 33, "not both"),
        (mat("(conductor: (eta: (1, 1, 1)))"), 2, 33, "needs `k`"),
        (mat("(conductor: (eta: (1, 1, 1), k: (1, NaN, 1)))"), 2, 49, "`k`"),
        (mat("(conductor: (preset: \"Au\", roughness: NaN))"), 2, 47, "roughness"),
        (light("point(position: (0, 1, 0), intensity: (-1, 1, 1))"), 5, 30, "intensity"),
        (light("point(position: (0, NaN, 0), intensity: (1, 1, 1))"), 5, 9, "position"),
        (light("point(position: (0, 1, 0))"), 5, 28, "intensity"),
        (light("point(position: (0, 1, 0), intensity: (1, 1, 1), radius: 1)"), 5, 52, "radius"),
        (light("spot(position: (0, 1, 0), look_at: (0, 1, 0), intensity: (1, 1, 1))"), 5, 29, "look_at"),
        (light("spot(position: (0, 1, 0), look_at: (0, 0, 0), intensity: (1, 1, 1), cutoff: 0)"), 5, 71, "cutoff"),
        (light("spot(position: (0, 1, 0), look_at: (0, 0, 0), intensity: (1, 1, 1), cutoff: 10, beam_width: 20)"), 5, 83, "beam_width"),
        (light("directional(direction: (0, 0, 0), irradiance: (1, 1, 1))"), 5, 15, "non-zero"),
        (light("directional(direction: (0, -1, 0), irradiance: (1, NaN, 1))"), 5, 38, "irradiance"),
        (light("environment(radiance: (1, 1, 1), map: \"sky_textures/sky.exr\")"), 5, 36, "not both"),
        (light("environment()"), 5, 3, "needs `radiance:"),
        (light("environment(radiance: (1, 1, 1), scale: 2)"), 5, 36, "applies to an environment `map`"),
        (light("environment(map: \"missing.exr\")"), 5, 15, "cannot read"),
        (light("environment(map: \"wood.ppm\")"), 5, 15, "not an OpenEXR file"),
        (light("environment(map: \"sky_textures/sky.exr\", scale: -1)"), 5, 44, "scale"),
        (light("environment(map: \"sky_textures/sky.exr\", transform: (translate: (1, 0, 0)))"), 5, 56, "translate"),
        (light("lamp(position: (0, 1, 0))"), 5, 3, "lamp"),
    ];
    let mut wrong = Vec::new();
    for (text, line, col, needle) in &cases {
        let (l, c, msg) = error_of(text);
        if (l, c) != (*line, *col) || !msg.contains(needle) {
            wrong.push(format!("{text}\n-> {l}:{c}: {msg} (expected {line}:{col}, `{needle}`)"));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n\n"));
}

/// An environment map that is an EXR in name but does not decode, or holds NaN, is refused
/// at its `map` field.
#[test]
fn broken_or_nan_maps_are_refused() {
    let tmp = std::env::temp_dir().join(format!("photonlab-ron-envmap-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    std::fs::write(tmp.join("cut.exr"), [0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0, b'x']).unwrap();
    let nan = crate::film::Film { width: 2, height: 1, pixels: vec![Vec3::ONE, Vec3::new(f32::NAN, 0.0, 0.0)] };
    crate::film::write_exr(&nan, &tmp.join("nan.exr")).unwrap();
    for (map, needle) in [("cut.exr", "does not decode"), ("nan.exr", "finite")] {
        let text = format!("{HEAD} materials: {{ \"m\": (diffuse: (1, 1, 1)) }},\n{SHAPES} lights: [ environment(map: \"{map}\") ])");
        let err = parse_ron_scene(&text, Path::new("t.ron"), &tmp).unwrap_err();
        let pe = err.downcast_ref::<ParseError>().unwrap();
        assert_eq!((pe.line, pe.column), (4, 24), "{map}: {pe}");
        assert!(pe.message.contains(needle), "{map}: {pe}");
    }
    let _ = std::fs::remove_dir_all(&tmp);
}

/// Glass on one-sided faces is accepted with a warning (rays from inside would pass).
#[test]
fn one_sided_glass_warns() {
    let text = format!("{HEAD} materials: {{ \"g\": (dielectric: ()) }},\n shapes: [ quad(corner: (0, 0, 0), u: (1, 0, 0), v: (0, 1, 0), material: \"g\") ])");
    let s = parse(&text).unwrap();
    assert!(s.warnings.iter().any(|w| w.contains("`g`") && w.contains("two_sided: true")), "{:?}", s.warnings);
    assert!(parse(&scene("(dielectric: ())", "")).unwrap().warnings.is_empty());
}
