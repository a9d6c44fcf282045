//! Helpers shared by the integration tests.
#![allow(dead_code)]
pub mod extreme;
use glam::{Vec2, Vec3};
use photonlab::experiment::Experiment;
use photonlab::run::{RunOptions, RunOutcome, execute, load_scene};
use photonlab::scene::{Albedo, CameraDesc, MaterialDesc, Projection, Scene, SceneDesc, TriangleDesc};
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// An experiment on a scene of the repo, from RON text for `stages` and extra fields.
pub fn experiment(scene: &str, w: u32, h: u32, stages: &str, extra: &str) -> Experiment {
    let output = if extra.contains("output:") { "" } else { "output: (trace: false)," };
    let text = format!("(scene: {scene:?}, resolution: ({w}, {h}), seed: 1, threads: 2, {output} stages: ({stages}), {extra})");
    Experiment::from_str(&text, &repo().join("tests/inline.ron")).unwrap_or_else(|e| panic!("{e:#}\n{text}"))
}

pub fn render(exp: &Experiment) -> RunOutcome {
    let (scene, t) = load_scene(exp).unwrap_or_else(|e| panic!("{e:#}"));
    execute(exp, scene, t, &RunOptions::default()).unwrap_or_else(|e| panic!("{e:#}"))
}

pub fn render_scene(exp: &Experiment, scene: Scene) -> RunOutcome {
    execute(exp, Arc::new(scene), 0.0, &RunOptions::default()).unwrap_or_else(|e| panic!("{e:#}"))
}

pub fn reference(name: &str) -> photonlab::film::Film {
    photonlab::film::read_exr(&repo().join("refs").join(format!("{name}_ref.exr"))).unwrap()
}

/// A closed icosphere (subdivided `levels` times) of radius `r` whose faces point
/// inward, all of one material.
pub fn icosphere_inward(r: f32, levels: u32, material: u32) -> Vec<TriangleDesc> {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut v: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut f: Vec<[usize; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut nf = Vec::new();
        let mut mid = std::collections::HashMap::new();
        let mut m = |a: usize, b: usize, v: &mut Vec<Vec3>| -> usize {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                v.push(((v[a] + v[b]) * 0.5).normalize());
                v.len() - 1
            })
        };
        for [a, b, c] in f {
            let (ab, bc, ca) = (m(a, b, &mut v), m(b, c, &mut v), m(c, a, &mut v));
            nf.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = nf;
    }
    f.iter()
        .map(|&[a, b, c]| {
            // The outward winding reversed: normals point to the centre.
            TriangleDesc { p: [v[a] * r, v[c] * r, v[b] * r], uv: [Vec2::ZERO; 3], material, two_sided: false, normals: None }
        })
        .collect()
}

/// The white furnace: a closed sphere, albedo ρ, emitting Le everywhere, camera inside.
pub fn furnace(rho: f32, le: f32) -> SceneDesc {
    SceneDesc {
        name: "furnace".into(),
        materials: vec![MaterialDesc {
            name: "wall".into(),
            diffuse: Albedo::Constant(Vec3::splat(rho)),
            reflective: Vec3::ZERO,
            roughness: 0.0,
            emitted: Vec3::splat(le),
            ..MaterialDesc::default()
        }],
        triangles: icosphere_inward(1.0, 2, 0),
        camera: CameraDesc { position: Vec3::ZERO, look_at: Vec3::new(0.3, 0.2, 1.0), up: Vec3::Y, projection: Projection::Perspective { fov_deg: 90.0 } },
        background: Vec3::new(100.0, 0.0, 0.0),
        ..Default::default()
    }
}

pub fn seed_scene(name: &str) -> String {
    repo().join("scenes").join(name).display().to_string()
}

pub fn exists(p: &Path) -> bool {
    p.exists()
}

/// Two triangles of a quad, wound so their normal points toward `inside`.
pub fn quad_facing(p: [Vec3; 4], inside: Vec3, material: u32) -> Vec<TriangleDesc> {
    let n = (p[1] - p[0]).cross(p[2] - p[1]);
    let q = if n.dot(inside - p[0]) >= 0.0 { p } else { [p[0], p[3], p[2], p[1]] };
    vec![
        TriangleDesc { p: [q[0], q[1], q[2]], uv: [Vec2::ZERO; 3], material, two_sided: false, normals: None },
        TriangleDesc { p: [q[0], q[2], q[3]], uv: [Vec2::ZERO; 3], material, two_sided: false, normals: None },
    ]
}

/// A closed cube [-1, 1]³ of one Lambertian albedo, faces pointing in; the ceiling
/// (y = 1) also emits `le`. Camera inside looking at the floor corner.
pub fn closed_box(albedo: f32, le: f32) -> SceneDesc {
    let c = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    let faces = [
        [c(-1., -1., -1.), c(1., -1., -1.), c(1., -1., 1.), c(-1., -1., 1.)],
        [c(-1., -1., -1.), c(-1., 1., -1.), c(-1., 1., 1.), c(-1., -1., 1.)],
        [c(1., -1., -1.), c(1., 1., -1.), c(1., 1., 1.), c(1., -1., 1.)],
        [c(-1., -1., -1.), c(1., -1., -1.), c(1., 1., -1.), c(-1., 1., -1.)],
        [c(-1., -1., 1.), c(1., -1., 1.), c(1., 1., 1.), c(-1., 1., 1.)],
    ];
    let mut tris: Vec<TriangleDesc> = faces.iter().flat_map(|f| quad_facing(*f, Vec3::ZERO, 0)).collect();
    tris.extend(quad_facing([c(-1., 1., -1.), c(1., 1., -1.), c(1., 1., 1.), c(-1., 1., 1.)], Vec3::ZERO, 1));
    let wall = MaterialDesc {
        name: "wall".into(),
        diffuse: Albedo::Constant(Vec3::splat(albedo)),
        reflective: Vec3::ZERO,
        roughness: 0.0,
        emitted: Vec3::ZERO,
        ..MaterialDesc::default()
    };
    let light = MaterialDesc { emitted: Vec3::splat(le), name: "light".into(), ..wall.clone() };
    SceneDesc {
        name: "closed_box".into(),
        materials: vec![wall, light],
        triangles: tris,
        camera: CameraDesc { position: c(0.0, 0.0, 0.9), look_at: c(0.0, -0.5, -1.0), up: Vec3::Y, projection: Projection::Perspective { fov_deg: 80.0 } },
        background: Vec3::ZERO,
        ..Default::default()
    }
}
