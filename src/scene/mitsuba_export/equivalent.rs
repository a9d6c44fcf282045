//! Whether two scene descriptions describe the same scene, up to float tolerance and the
//! differences in how formats spell one thing: a seed mirror and a `none` conductor of the
//! same tint, a perspective camera across the smaller side and one with
//! `fov_axis="smaller"`, a flat face with or without its own normal as shading normals,
//! material names and order, triangle order and which vertex a face starts at (its
//! orientation is kept). For the round trips of export and for twin scenes in two formats.
use glam::{Vec2, Vec3};

use crate::scene::desc::{Albedo, FovAxis, LightDesc, MaterialDesc, Projection, SceneDesc, Texture, TriangleDesc};
use crate::scene::surface::{ConductorDesc, Surface};

/// How strictly to compare.
#[derive(Clone, Copy, Debug)]
pub struct Tolerance {
    /// Relative tolerance of every number (absolute below 1).
    pub rel: f32,
    /// Compare whether faces are one-sided for rays (off for exports, which make every face
    /// two-sided after checking that no ray meets one from behind).
    pub sidedness: bool,
}

/// The differences found (empty: equivalent), at most a few per kind.
pub fn differences(a: &SceneDesc, b: &SceneDesc, tol: Tolerance) -> Vec<String> {
    let mut out = Vec::new();
    let close = |x: f32, y: f32| (x - y).abs() <= tol.rel * x.abs().max(y.abs()).max(1.0);
    let close3 = |x: Vec3, y: Vec3| (0..3).all(|i| close(x[i], y[i]));
    camera(a, b, &close, &close3, &mut out);
    if !close3(a.background, b.background) {
        out.push(format!("background {:?} vs {:?}", a.background, b.background));
    }
    if a.lights.len() != b.lights.len() {
        out.push(format!("{} lights vs {}", a.lights.len(), b.lights.len()));
    }
    for (i, (la, lb)) in a.lights.iter().zip(&b.lights).enumerate() {
        if !light_eq(la, lb, &close, &close3) {
            out.push(format!("light {i}: {} vs {}", brief(la), brief(lb)));
        }
    }
    // Triangles: canonical records, sorted, compared pairwise.
    let (ta, tb) = (tri_recs(a), tri_recs(b));
    if ta.len() != tb.len() {
        out.push(format!("{} triangles vs {}", ta.len(), tb.len()));
    }
    let mut bad = 0;
    for (x, y) in ta.iter().zip(&tb) {
        let same_geometry = (0..3).all(|k| close3(x.p[k], y.p[k])) && (!tol.sidedness || x.two_sided == y.two_sided);
        let same_shading = match (x.normals, y.normals) {
            (None, None) => true,
            (Some(n), Some(m)) => (0..3).all(|k| close3(n[k], m[k])),
            _ => false,
        };
        let uv_ok = !x.textured || (0..3).all(|k| close(x.uv[k].x, y.uv[k].x) && close(x.uv[k].y, y.uv[k].y));
        let mat_ok = material_eq(x.material, &x.textures, y.material, &y.textures, true, &close, &close3);
        if !(same_geometry && same_shading && uv_ok && mat_ok) {
            bad += 1;
            if bad <= 3 {
                out.push(format!("triangle {:?} ({}) vs {:?} ({})", x.p, x.material.name, y.p, y.material.name));
            }
        }
    }
    if bad > 3 {
        out.push(format!("... {bad} triangles differ"));
    }
    let (sa, sb) = (sorted_spheres(a), sorted_spheres(b));
    if sa.len() != sb.len() {
        out.push(format!("{} spheres vs {}", sa.len(), sb.len()));
    }
    for (x, y) in sa.iter().zip(&sb) {
        let (mx, my) = (&a.materials[x.material as usize], &b.materials[y.material as usize]);
        if !(close3(x.center, y.center) && close(x.radius, y.radius) && material_eq(mx, &a.textures, my, &b.textures, false, &close, &close3)) {
            out.push(format!("sphere {:?} r {} ({}) vs {:?} r {} ({})", x.center, x.radius, mx.name, y.center, y.radius, my.name));
        }
    }
    if a.rings != b.rings {
        out.push(format!("rings {:?} vs {:?}", a.rings, b.rings));
    }
    out
}

/// The scene's triangles as canonical records, sorted.
fn tri_recs(s: &SceneDesc) -> Vec<TriRec<'_>> {
    let mut v: Vec<TriRec> = s.triangles.iter().map(|t| TriRec::new(s, t)).collect();
    v.sort_by(|x, y| x.sort_key().partial_cmp(&y.sort_key()).unwrap_or(std::cmp::Ordering::Equal));
    v
}

/// The scene's spheres sorted by centre.
fn sorted_spheres(s: &SceneDesc) -> Vec<&crate::scene::desc::SphereDesc> {
    let mut v: Vec<_> = s.spheres.iter().collect();
    v.sort_by(|x, y| x.center.to_array().partial_cmp(&y.center.to_array()).unwrap_or(std::cmp::Ordering::Equal));
    v
}

fn camera(a: &SceneDesc, b: &SceneDesc, close: &dyn Fn(f32, f32) -> bool, close3: &dyn Fn(Vec3, Vec3) -> bool, out: &mut Vec<String>) {
    let (ca, cb) = (&a.camera, &b.camera);
    let frame = |c: &crate::scene::desc::CameraDesc| {
        let f = (c.look_at - c.position).normalize();
        let right = f.cross(c.up).normalize();
        (f, right.cross(f))
    };
    let view = |p: &Projection| match *p {
        Projection::Perspective { fov_deg } => Some((fov_deg, FovAxis::Smaller)),
        Projection::PerspectiveAxis { fov_deg, fov_axis, .. } => Some((fov_deg, fov_axis)),
        Projection::Orthographic { .. } => None,
    };
    let (fa, fb) = (frame(ca), frame(cb));
    let same_view = match (view(&ca.projection), view(&cb.projection)) {
        (Some((x, ax)), Some((y, ay))) => close(x, y) && ax == ay,
        _ => ca.projection == cb.projection,
    };
    if !(close3(ca.position, cb.position) && close3(fa.0, fb.0) && close3(fa.1, fb.1) && same_view) {
        out.push(format!("camera {ca:?} vs {cb:?}"));
    }
}

/// A triangle with its material, canonical: the cyclic vertex order starts at the
/// smallest vertex (orientation kept), shading normals equal to the face normal dropped.
struct TriRec<'a> {
    p: [Vec3; 3],
    uv: [Vec2; 3],
    normals: Option<[Vec3; 3]>,
    two_sided: bool,
    material: &'a MaterialDesc,
    textures: &'a [Texture],
    textured: bool,
}

impl<'a> TriRec<'a> {
    fn new(s: &'a SceneDesc, t: &TriangleDesc) -> TriRec<'a> {
        let first = (0..3).min_by(|&i, &j| t.p[i].to_array().partial_cmp(&t.p[j].to_array()).unwrap_or(std::cmp::Ordering::Equal)).unwrap_or(0);
        let rot = |k: usize| (first + k) % 3;
        let n = (t.p[1] - t.p[0]).cross(t.p[2] - t.p[1]).normalize_or_zero();
        let normals = t.normals.filter(|ns| !ns.iter().all(|m| m.abs_diff_eq(n, 1e-5))).map(|ns| [ns[rot(0)], ns[rot(1)], ns[rot(2)]]);
        let material = &s.materials[t.material as usize];
        TriRec {
            p: [t.p[rot(0)], t.p[rot(1)], t.p[rot(2)]],
            uv: [t.uv[rot(0)], t.uv[rot(1)], t.uv[rot(2)]],
            normals,
            two_sided: t.two_sided,
            material,
            textures: &s.textures,
            textured: matches!(material.diffuse, Albedo::Texture(_)),
        }
    }

    /// Coarse coordinates to sort by (so that float noise does not reorder).
    fn sort_key(&self) -> [i64; 9] {
        let q = |x: f32| (x as f64 * 1e3).round() as i64;
        let p = self.p;
        [q(p[0].x), q(p[0].y), q(p[0].z), q(p[1].x), q(p[1].y), q(p[1].z), q(p[2].x), q(p[2].y), q(p[2].z)]
    }
}

/// The lobe as one form: the seed's smooth mirror as the `none` conductor it equals.
fn canonical_surface(m: &MaterialDesc) -> Surface {
    match &m.surface {
        Surface::Seed if m.reflective.max_element() > 0.0 && m.roughness == 0.0 => {
            Surface::Conductor(ConductorDesc { reflectance: m.reflective, ..ConductorDesc::default() })
        }
        s => s.clone(),
    }
}

fn material_eq(
    a: &MaterialDesc,
    ta: &[Texture],
    b: &MaterialDesc,
    tb: &[Texture],
    emission: bool,
    close: &dyn Fn(f32, f32) -> bool,
    close3: &dyn Fn(Vec3, Vec3) -> bool,
) -> bool {
    let albedo = match (&a.diffuse, &b.diffuse) {
        (Albedo::Constant(x), Albedo::Constant(y)) => close3(*x, *y),
        (Albedo::Texture(i), Albedo::Texture(j)) => match (ta.get(*i as usize), tb.get(*j as usize)) {
            (Some(x), Some(y)) => texture_eq(x, y, close, close3),
            _ => false,
        },
        _ => false,
    };
    let surface = match (canonical_surface(a), canonical_surface(b)) {
        (Surface::Seed, Surface::Seed) => {
            (a.reflective.max_element() <= 0.0 && b.reflective.max_element() <= 0.0) || (close3(a.reflective, b.reflective) && close(a.roughness, b.roughness))
        }
        (Surface::Conductor(x), Surface::Conductor(y)) => {
            close3(x.eta, y.eta) && close3(x.k, y.k) && close(x.alpha, y.alpha) && close3(x.reflectance, y.reflectance)
        }
        (Surface::Dielectric(x), Surface::Dielectric(y)) | (Surface::ThinDielectric(x), Surface::ThinDielectric(y)) => dielectric_eq(&x, &y, close, close3),
        (Surface::RoughDielectric { dielectric: x, alpha: ax }, Surface::RoughDielectric { dielectric: y, alpha: ay }) => {
            dielectric_eq(&x, &y, close, close3) && close(ax, ay)
        }
        _ => false,
    };
    albedo && surface && a.front_only == b.front_only && (!emission || close3(a.emitted, b.emitted))
}

fn dielectric_eq(
    x: &crate::scene::surface::DielectricDesc,
    y: &crate::scene::surface::DielectricDesc,
    close: &dyn Fn(f32, f32) -> bool,
    close3: &dyn Fn(Vec3, Vec3) -> bool,
) -> bool {
    close(x.ior, y.ior) && close(x.ext_ior, y.ext_ior) && close3(x.reflectance, y.reflectance) && close3(x.transmittance, y.transmittance)
}

fn texture_eq(x: &Texture, y: &Texture, close: &dyn Fn(f32, f32) -> bool, close3: &dyn Fn(Vec3, Vec3) -> bool) -> bool {
    let uv = match (x.sampling.uv_transform, y.sampling.uv_transform) {
        (None, None) => true,
        (Some(p), Some(q)) => p.iter().zip(q).all(|(a, b)| close(*a, b)),
        _ => false,
    };
    (x.width, x.height) == (y.width, y.height)
        && x.sampling.filter == y.sampling.filter
        && x.sampling.wrap == y.sampling.wrap
        && uv
        && x.texels.iter().zip(&y.texels).all(|(a, b)| close3(*a, *b))
}

fn light_eq(a: &LightDesc, b: &LightDesc, close: &dyn Fn(f32, f32) -> bool, close3: &dyn Fn(Vec3, Vec3) -> bool) -> bool {
    match (a, b) {
        (LightDesc::Point { position: p, intensity: i }, LightDesc::Point { position: q, intensity: j }) => close3(*p, *q) && close3(*i, *j),
        (
            LightDesc::Spot { position: p, direction: d, intensity: i, cutoff_deg: c, beam_width_deg: w },
            LightDesc::Spot { position: q, direction: e, intensity: j, cutoff_deg: c2, beam_width_deg: w2 },
        ) => close3(*p, *q) && close3(d.normalize(), e.normalize()) && close3(*i, *j) && close(*c, *c2) && close(*w, *w2),
        (LightDesc::Directional { direction: d, irradiance: i }, LightDesc::Directional { direction: e, irradiance: j }) => {
            close3(d.normalize(), e.normalize()) && close3(*i, *j)
        }
        (LightDesc::Environment { radiance: r }, LightDesc::Environment { radiance: s }) => close3(*r, *s),
        (LightDesc::EnvironmentMap { image: x, scale: s, to_world: m, .. }, LightDesc::EnvironmentMap { image: y, scale: t, to_world: n, .. }) => {
            close(*s, *t)
                && (0..3).all(|c| close3(m.col(c), n.col(c)))
                && (x.width, x.height) == (y.width, y.height)
                && x.texels.iter().zip(&y.texels).all(|(a, b)| close3(*a, *b))
        }
        _ => false,
    }
}

fn brief(l: &LightDesc) -> String {
    match l {
        LightDesc::EnvironmentMap { scale, to_world, image, .. } => format!("environment map {}x{} scale {scale} {to_world:?}", image.width, image.height),
        other => format!("{other:?}"),
    }
}
