//! Tests of plain-OBJ loading: MTL mapping, triangulation, two-sidedness, the framing
//! camera, and error positions.
use std::path::PathBuf;

use glam::Vec3;

use super::*;
use crate::scene::load::load_scene;

/// A fresh temporary directory for one test.
fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("photonlab-obj-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const MTL: &str = "newmtl lamp\nKd 0.2 0.2 0.2\nKe 5 4 3\n\nnewmtl shiny\nKd 0.8 0.8 0.8\nKs 0.5 0.5 0.5\n\nnewmtl tex\nKd 1 1 1\nmap_Kd t.ppm\n";
const OBJ: &str = "mtllib m.mtl\no box\nv 0 0 0\nv 2 0 0\nv 2 2 0\nv 0 2 0\nv 0 0 2\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
usemtl lamp\nf 1/1 2/2 3/3 4/4\nusemtl shiny\ns 1\nf 1 2 5\nusemtl tex\nf 1 5 4\n";

#[test]
fn obj_with_mtl_loads_as_a_scene() {
    let dir = temp_dir("mtl");
    std::fs::write(dir.join("m.mtl"), MTL).unwrap();
    std::fs::write(dir.join("t.ppm"), b"P6 1 1 255\n\x80\x80\x80").unwrap();
    std::fs::write(dir.join("box.obj"), OBJ).unwrap();
    let s = load_scene(&dir.join("box.obj")).unwrap();
    assert_eq!(s.triangles.len(), 4, "the quad is triangulated");
    assert!(s.triangles.iter().all(|t| t.two_sided), "OBJ meshes are two-sided by default");
    let by_name = |n: &str| s.materials.iter().position(|m| m.name == format!("box/{n}")).unwrap();
    let lamp = &s.materials[by_name("lamp")];
    assert_eq!((lamp.diffuse.clone(), lamp.emitted), (Albedo::Constant(Vec3::splat(0.2)), Vec3::new(5.0, 4.0, 3.0)));
    // Kd 0.8 + Ks 0.5 > 1: clamped to the sum 1, keeping the ratio, with a warning.
    let shiny = &s.materials[by_name("shiny")];
    assert!(shiny.reflective.abs_diff_eq(Vec3::splat(0.5 / 1.3), 1e-6));
    assert!(s.warnings.iter().any(|w| w.contains("energy")));
    let tex = &s.materials[by_name("tex")];
    assert_eq!(tex.diffuse, Albedo::Texture(0));
    assert_eq!(s.textures[0].width, 1);
    // uv of the lamp quad's vertices come through the single index.
    let lamp_tris: Vec<_> = s.triangles.iter().filter(|t| t.material as usize == by_name("lamp")).collect();
    assert_eq!(lamp_tris.len(), 2);
    assert_eq!(lamp_tris[0].uv[1], glam::Vec2::new(1.0, 0.0));
    // The camera looks at the centre of the bounds from +z, far enough to see it all.
    let c = &s.camera;
    assert_eq!(c.look_at, Vec3::ONE);
    let radius = Vec3::splat(2.0).length() / 2.0;
    let half = 15f32.to_radians();
    assert!((c.position - c.look_at).normalize().abs_diff_eq(Vec3::Z, 1e-6));
    assert!(radius / (c.position - c.look_at).length() <= half.sin());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn obj_without_mtl_or_light_warns() {
    let dir = temp_dir("plain");
    std::fs::write(dir.join("p.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 2 0\nf 1 2 3\nf 1 3 4\n").unwrap();
    let s = load_scene(&dir.join("p.obj")).unwrap();
    assert_eq!(s.triangles.len(), 1, "the collinear face is skipped");
    assert_eq!(s.materials.len(), 1);
    assert!(s.warnings.iter().any(|w| w.contains("only the backdrop will be visible: the scene has no light source")), "{:?}", s.warnings);
    assert!(s.warnings.iter().any(|w| w.contains("degenerate")));
    // An override and a mirror through z = 0: the +z-facing face becomes the mirror
    // image of itself, facing -z (without the reversed order it would still face +z).
    let mut scene = SceneDesc::default();
    let opts = ObjOptions { transform: Affine3A::from_scale(Vec3::new(1.0, 1.0, -1.0)), material_override: Some(7), two_sided: false };
    assert_eq!(load_obj_into(&mut scene, &dir.join("p.obj"), &opts).unwrap(), 1);
    let t = &scene.triangles[0];
    assert_eq!((t.material, t.two_sided), (7, false));
    assert!((t.p[1] - t.p[0]).cross(t.p[2] - t.p[1]).normalize().abs_diff_eq(-Vec3::Z, 1e-6));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_objs_name_file_and_line() {
    let dir = temp_dir("bad");
    let cases = [
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", 4, 7, "out of"),
        ("v 0 0 0\nv 1 x 0\nv 0 1 0\nf 1 2 3\n", 2, 5, "number"),
        ("v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n", 3, 5, "finite"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", 4, 1, "face"),
        // What tobj refuses without a position: one texture coordinate, a zero weight,
        // five values, `usemtl` without a name.
        ("v 0 0 0\nvt 0.5\n", 2, 1, "`vt` needs 2"),
        ("v 0 1 0 0\n", 1, 9, "weight"),
        ("v 0 1 0 7 8\n", 1, 9, "found 5 values"),
        ("v 0 0 0\nusemtl\n", 2, 1, "without a material name"),
    ];
    for (k, (text, line, col, needle)) in cases.into_iter().enumerate() {
        let path = dir.join(format!("bad{k}.obj"));
        std::fs::write(&path, text).unwrap();
        let err = load_scene(&path).unwrap_err();
        let pe = err.downcast_ref::<ParseError>().unwrap_or_else(|| panic!("{text}: {err:#}"));
        assert_eq!((pe.line, pe.column), (line, col), "{text}: {err:#}");
        assert!(pe.message.contains(needle) && pe.file == path, "{err:#}");
    }
    let missing = dir.join("missing.obj");
    assert!(format!("{:#}", load_scene(&missing).unwrap_err()).contains("missing.obj"));
    // A missing map_Kd texture is an error at the `usemtl` line that selects it.
    std::fs::write(dir.join("m.mtl"), MTL).unwrap();
    std::fs::write(dir.join("box.obj"), OBJ).unwrap();
    let err = load_scene(&dir.join("box.obj")).unwrap_err();
    let pe = err.downcast_ref::<ParseError>().unwrap();
    assert_eq!(pe.line, 17, "{err:#}");
    assert!(pe.message.contains("t.ppm"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn problem_finder_accepts_valid_obj() {
    assert_eq!(find_obj_problem(OBJ), None);
    assert_eq!(find_obj_problem("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf -3//1 -2//1 -1//1\n"), None);
    assert!(find_obj_problem("v 0 0 0\nf 1/2 1 1\n").is_some_and(|p| p.0 == 2 && p.2.contains("texture")));
}

/// Tabs are whitespace in OBJ and MTL files: `mtllib<TAB>m.mtl` and `usemtl<TAB>lamp`
/// (tobj splits those on a space only) load the same scene as spaces do, emission included.
#[test]
fn tabs_separate_like_spaces() {
    let dir = temp_dir("tabs");
    std::fs::write(dir.join("m.mtl"), MTL.replace("newmtl ", "newmtl\t").replace("Ke ", "Ke\t")).unwrap();
    std::fs::write(dir.join("t.ppm"), b"P6 1 1 255\n\x80\x80\x80").unwrap();
    std::fs::write(dir.join("box.obj"), OBJ).unwrap();
    std::fs::write(dir.join("tabs.obj"), OBJ.replace("mtllib ", "mtllib\t").replace("usemtl ", "usemtl\t").replace("v ", "v\t")).unwrap();
    let (a, b) = (load_scene(&dir.join("box.obj")).unwrap(), load_scene(&dir.join("tabs.obj")).unwrap_or_else(|e| panic!("{e:#}")));
    assert_eq!(a.triangles, b.triangles);
    assert_eq!(a.materials.iter().map(|m| m.emitted).collect::<Vec<_>>(), b.materials.iter().map(|m| m.emitted).collect::<Vec<_>>());
    assert!(b.materials.iter().any(|m| m.emitted == Vec3::new(5.0, 4.0, 3.0)), "the lamp's Ke came through the tab");
    assert!(!b.warnings.iter().any(|w| w.contains("not loaded")), "{:?}", b.warnings);
    let _ = std::fs::remove_dir_all(&dir);
}

/// An MTL `Kd` above 1 is scaled to 1 with the energy warning (it used to be capped
/// silently).
#[test]
fn mtl_albedo_above_one_is_reported() {
    let dir = temp_dir("kd");
    std::fs::write(dir.join("m.mtl"), "newmtl hot\nKd 1.5 0.5 0.5\n").unwrap();
    std::fs::write(dir.join("k.obj"), "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl hot\nf 1 2 3\n").unwrap();
    let s = load_scene(&dir.join("k.obj")).unwrap();
    let m = s.materials.iter().find(|m| m.name.ends_with("/hot")).unwrap();
    assert_eq!(m.diffuse, Albedo::Constant(Vec3::new(1.0, 0.5, 0.5)));
    assert!(s.warnings.iter().any(|w| w.contains("hot") && w.contains("energy")), "{:?}", s.warnings);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Lines that no loader reads (tobj skips unknown keywords; `l` polylines are not
/// surfaces) are counted in a warning with their line numbers, and a polyline never
/// becomes a face (tobj read `l 1 2 4` as a triangle).
#[test]
fn skipped_lines_are_counted_and_polylines_are_not_faces() {
    let dir = temp_dir("skipped");
    let text = "# header\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvp 0.5\ncstype bezier\nf 1 2 3\nl 1 2 4\n  fo 1 2 3\np 1\nmg 1\nxyz\ns off\n";
    std::fs::write(dir.join("s.obj"), text).unwrap();
    let s = load_scene(&dir.join("s.obj")).unwrap_or_else(|e| panic!("{e:#}"));
    assert_eq!(s.triangles.len(), 1, "only `f 1 2 3` is a face");
    let want = "skipped 7 line(s) photonlab does not read (line 6 `vp`, line 7 `cstype`, line 9 `l`, line 10 `fo`, line 11 `p` and 2 more)";
    assert!(s.warnings.iter().any(|w| w.contains("s.obj") && w.contains(want)), "{:?}", s.warnings);
    let _ = std::fs::remove_dir_all(&dir);
}

/// An OBJ that yields no triangle is refused at its first skipped line (1:1 if none),
/// saying what it did hold.
#[test]
fn obj_without_a_triangle_is_not_a_scene() {
    let dir = temp_dir("empty");
    let cases = [
        (
            "hello world\nthis is not a scene\n",
            (1, 1),
            "not a scene: no vertex, face or shape found; skipped 2 line(s) photonlab does not read (line 1 `hello`, line 2 `this`)",
        ),
        ("", (1, 1), "not a scene: no vertex, face or shape found"),
        ("# only comments\n\n", (1, 1), "not a scene: no vertex, face or shape found"),
        ("# a point cloud\nv 0 0 0\n  bogus 1\nv 1 0 0\n", (3, 3), "not a scene: 2 vertices but no face (`f`)"),
        ("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", (1, 1), "not a scene: every face is degenerate"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2 3\n", (4, 1), "3 vertices but no face"),
    ];
    for (k, (text, at, needle)) in cases.into_iter().enumerate() {
        let path = dir.join(format!("e{k}.obj"));
        std::fs::write(&path, text).unwrap();
        let err = load_scene(&path).unwrap_err();
        let pe = err.downcast_ref::<ParseError>().unwrap_or_else(|| panic!("{text:?}: {err:#}"));
        assert_eq!((pe.line, pe.column), at, "{text:?}: {err:#}");
        assert!(pe.file == path && pe.message.contains(needle), "{text:?}: {err:#}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// MTL glass (`illum 4/6/7`, `Ni`, `Tf`, or `d` < 1 with `Ni`) becomes a dielectric and
/// the PBR extension's `Pm`/`Pr` a GGX conductor, each approximation named in a warning;
/// `illum 3` keeps `Ks` as the mirror.
#[test]
fn mtl_glass_and_metal_map_to_surfaces() {
    use crate::scene::surface::{ConductorDesc, DielectricDesc, Surface};
    let dir = temp_dir("mtl-surfaces");
    let mtl = "newmtl glass\nKd 0 0 0\nNi 1.45\nillum 7\nTf 0.9 1 0.8\n\n\
               newmtl window\nKd 0.5 0.5 0.5\nNi 1.52\nd 0.2\nillum 2\n\n\
               newmtl noni\nillum 4\n\n\
               newmtl gold\nKd 1 0.8 0.4\nPm 1\nPr 0.4\n\n\
               newmtl half\nKd 0.8 0.8 0.8\nPm 0.5\n\n\
               newmtl mirror\nKd 0.1 0.1 0.1\nKs 0.7 0.7 0.7\nillum 3\n\n\
               newmtl coat\nKd 0.5 0.5 0.5\nPr 0.3\n";
    std::fs::write(dir.join("m.mtl"), mtl).unwrap();
    let names = ["glass", "window", "noni", "gold", "half", "mirror", "coat"];
    let mut obj = String::from("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n");
    for n in names {
        obj.push_str(&format!("usemtl {n}\nf 1 2 3\n"));
    }
    std::fs::write(dir.join("s.obj"), obj).unwrap();
    let s = load_scene(&dir.join("s.obj")).unwrap();
    let m = |n: &str| s.materials.iter().find(|m| m.name == format!("s/{n}")).unwrap_or_else(|| panic!("{n}: {:?}", s.materials));
    let warned = |n: &str, what: &str| s.warnings.iter().any(|w| w.contains(&format!("`s/{n}`")) && w.contains(what));
    let glass = DielectricDesc { ior: 1.45, transmittance: Vec3::new(0.9, 1.0, 0.8), ..DielectricDesc::default() };
    assert_eq!(m("glass").surface, Surface::Dielectric(glass));
    assert!(!warned("glass", "dielectric"), "black Kd: nothing dropped, nothing to say: {:?}", s.warnings);
    assert_eq!(m("window").surface, Surface::Dielectric(DielectricDesc { ior: 1.52, ..DielectricDesc::default() }));
    assert_eq!(m("window").diffuse, Albedo::Constant(Vec3::ZERO));
    assert!(warned("window", "dropped"), "{:?}", s.warnings);
    assert_eq!(m("noni").surface, Surface::Dielectric(DielectricDesc::default()));
    assert!(warned("noni", "ior 1.5"), "{:?}", s.warnings);
    let gold = ConductorDesc { alpha: 0.4 * 0.4, reflectance: Vec3::new(1.0, 0.8, 0.4), ..ConductorDesc::default() };
    let Surface::Conductor(c) = m("gold").surface else { panic!("{:?}", m("gold").surface) };
    assert!((c.alpha - gold.alpha).abs() < 1e-6 && c.reflectance == gold.reflectance && (c.eta, c.k) == (gold.eta, gold.k), "{c:?}");
    assert_eq!(m("gold").diffuse, Albedo::Constant(Vec3::ZERO));
    assert!(warned("gold", "approximated as a GGX conductor"), "{:?}", s.warnings);
    assert!(matches!(m("half").surface, Surface::Conductor(c) if c.reflectance == Vec3::splat(0.4) && c.alpha == 0.0));
    assert_eq!(m("half").diffuse, Albedo::Constant(Vec3::splat(0.4)));
    assert_eq!((m("mirror").surface.clone(), m("mirror").reflective), (Surface::Seed, Vec3::splat(0.7)));
    assert_eq!(m("coat").surface, Surface::Seed);
    assert!(warned("coat", "`Pr` (roughness) without `Pm`"), "{:?}", s.warnings);
    let _ = std::fs::remove_dir_all(&dir);
}
