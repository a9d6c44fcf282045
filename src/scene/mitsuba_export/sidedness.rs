//! One-sided faces (the seed's rule, and RON quads by default: a ray meeting a face from
//! behind passes through it) in a renderer whose geometry blocks rays from both sides.
//!
//! Mitsuba cannot nest a `null` BSDF in `twosided`, so, as
//! `scripts/vs_mitsuba/seed_to_mitsuba.py` does for the seed's scenes, the rule is
//! honoured where rays can meet such a face from behind, and the export is refused where
//! it cannot be:
//! - A ray meets the face's plane from behind only if it starts behind it. So every
//!   point rays can start from (every vertex of every surface, the extremes of spheres
//!   and rings, point and spot lights) must lie on or in front of the plane of every
//!   one-sided face. Light from infinity is refused unless it cannot arrive from behind: a
//!   directional light travelling against each face's normal, no environment light.
//!   Faces of a closed outward surface with nothing inside it are exempt: rays meet it
//!   from the front only ([`super::closed`]).
//! - Camera rays: a one-sided face the camera sees from behind (the Cornell box's light
//!   wall, with the camera outside the box) is removed from camera rays by the sensor's
//!   `near_clip` (a camera-space depth), placed just past the face's farthest vertex;
//!   refused if that would also hide geometry the camera sees inside its view.
use anyhow::{Result, bail};
use glam::Vec3;

use crate::scene::camera::Camera;
use crate::scene::desc::{LightDesc, SceneDesc, TriangleDesc};

/// More one-sided faces × ray origins than this is refused as too slow to check.
const MAX_CHECKS: usize = 200_000_000;

/// The sensor's near clip that one-sided faces need (`None`: none), after checking that
/// no other ray meets one from behind.
pub fn near_clip(desc: &SceneDesc, width: u32, height: u32) -> Result<Option<f32>> {
    let one_sided: Vec<&TriangleDesc> = desc.triangles.iter().filter(|t| !t.two_sided).collect();
    if one_sided.is_empty() {
        return Ok(None);
    }
    let name = |t: &TriangleDesc| desc.materials.get(t.material as usize).map_or("?", |m| m.name.as_str()).to_string();
    let fix = "make the faces two-sided (RON: `two_sided: true`) if rays are meant to stop there";
    let origins = ray_origins(desc);
    // Closed outward surfaces are met from the front only ([`super::closed`]).
    let closed = super::closed::closed_outward(&one_sided, &origins, desc.camera.position);
    let one_sided: Vec<&TriangleDesc> = one_sided.iter().zip(&closed).filter(|(_, c)| !**c).map(|(t, _)| *t).collect();
    if one_sided.is_empty() {
        return Ok(None);
    }
    if let Some(l) = desc.lights.iter().find(|l| l.is_environment()) {
        bail!(
            "an {} light shines on one-sided faces (material `{}`) from behind, where photonlab lets its light through and Mitsuba's geometry blocks it; {fix}",
            l.kind(),
            name(one_sided[0])
        );
    }
    let (lo, hi) = bounds(desc);
    let eps = 1e-5 * (hi - lo).length().max(1e-6);
    if one_sided.len().saturating_mul(origins.len()) > MAX_CHECKS {
        bail!("{} one-sided faces and {} ray origins are too many to check that no ray meets a face from behind; {fix}", one_sided.len(), origins.len());
    }
    for t in &one_sided {
        let n = normal(t);
        for l in &desc.lights {
            if let LightDesc::Directional { direction, .. } = l {
                if direction.dot(n) > 1e-6 {
                    bail!("the directional light travelling along {direction:?} meets one-sided faces (material `{}`) from behind; {fix}", name(t));
                }
            }
        }
        for o in &origins {
            let behind = n.dot(o.point - t.p[0]) - o.reach(n);
            if behind < -eps {
                bail!(
                    "rays from {} ({:?}) can meet the one-sided face {:?} (material `{}`) from behind, where photonlab lets them pass and Mitsuba's geometry stops them; {fix}",
                    o.what,
                    o.point,
                    t.p,
                    name(t)
                );
            }
        }
    }
    camera_clip(desc, &one_sided, width, height, eps)
}

/// A place rays can start from: a point, or a round shape's centre with how far its
/// surface reaches toward a direction.
pub struct Origin {
    pub point: Vec3,
    /// (radius, half height, is a ring) of a sphere or a vertical ring; zero for a point.
    pub extent: (f32, f32, bool),
    what: &'static str,
}

impl Origin {
    /// How far the shape reaches from `point` in direction −n (0 for a point).
    fn reach(&self, n: Vec3) -> f32 {
        match self.extent {
            (r, _, false) => r,
            (r, half_h, true) => half_h * n.y.abs() + r * (n.x * n.x + n.z * n.z).sqrt(),
        }
    }
}

fn ray_origins(desc: &SceneDesc) -> Vec<Origin> {
    let mut out: Vec<Origin> = desc.triangles.iter().flat_map(|t| t.p).map(|p| Origin { point: p, extent: (0.0, 0.0, false), what: "a surface" }).collect();
    out.extend(desc.spheres.iter().map(|s| Origin { point: s.center, extent: (s.radius, 0.0, false), what: "a sphere" }));
    out.extend(desc.rings.iter().map(|r| Origin { point: r.center, extent: (r.r_out, r.height * 0.5, true), what: "a ring" }));
    for l in &desc.lights {
        if let LightDesc::Point { position, .. } | LightDesc::Spot { position, .. } = l {
            out.push(Origin { point: *position, extent: (0.0, 0.0, false), what: "a light" });
        }
    }
    out
}

fn normal(t: &TriangleDesc) -> Vec3 {
    (t.p[1] - t.p[0]).cross(t.p[2] - t.p[1]).normalize_or_zero()
}

fn bounds(desc: &SceneDesc) -> (Vec3, Vec3) {
    let mut lo = desc.camera.position;
    let mut hi = lo;
    for p in desc.triangles.iter().flat_map(|t| t.p) {
        (lo, hi) = (lo.min(p), hi.max(p));
    }
    for s in &desc.spheres {
        (lo, hi) = (lo.min(s.center - s.radius), hi.max(s.center + s.radius));
    }
    (lo, hi)
}

/// Samples of a triangle (a barycentric grid with its vertices and edges) to test what the
/// camera sees of it.
fn samples(t: &TriangleDesc) -> impl Iterator<Item = Vec3> + '_ {
    const N: usize = 8;
    (0..=N).flat_map(move |i| {
        (0..=N - i).map(move |j| {
            let (a, b) = (i as f32 / N as f32, j as f32 / N as f32);
            t.p[0] * (1.0 - a - b) + t.p[1] * a + t.p[2] * b
        })
    })
}

/// The near clip removing the one-sided faces the camera sees from behind, checked not to
/// remove anything else the camera sees.
fn camera_clip(desc: &SceneDesc, one_sided: &[&TriangleDesc], width: u32, height: u32, eps: f32) -> Result<Option<f32>> {
    let cam = Camera::new(&desc.camera, width, height);
    let eye = desc.camera.position;
    let forward = (desc.camera.look_at - eye).normalize_or_zero();
    let depth = |p: Vec3| (p - eye).dot(forward);
    let in_view = |p: Vec3| cam.project(p).is_some_and(|f| (0.0..=width as f32).contains(&f.x) && (0.0..=height as f32).contains(&f.y));
    let seen_from_behind = |t: &TriangleDesc| !t.two_sided && normal(t).dot(eye - t.p[0]) < 0.0;
    let mut clip = 0.0f32;
    for t in one_sided.iter().filter(|t| seen_from_behind(t)) {
        let far = t.p.iter().map(|&p| depth(p)).fold(f32::MIN, f32::max);
        if far > 0.0 && (samples(t).any(in_view) || corner_rays_hit(&cam, t, width, height)) {
            clip = clip.max(far);
        }
    }
    if clip == 0.0 {
        return Ok(None);
    }
    let clip = clip + eps;
    for t in desc.triangles.iter().filter(|t| !seen_from_behind(t)) {
        if let Some(p) = samples(t).find(|&p| in_view(p) && depth(p) > 0.0 && depth(p) < clip - 2.0 * eps) {
            bail!(
                "the near clip at depth {clip} that hides the one-sided faces the camera sees from behind would also hide a face it sees at {p:?} (depth {}); make the faces two-sided or move the camera",
                depth(p)
            );
        }
    }
    for s in &desc.spheres {
        if depth(s.center) - s.radius < clip - 2.0 * eps && depth(s.center) + s.radius > 0.0 {
            bail!("the near clip at depth {clip} that hides the one-sided faces the camera sees from behind would cut the sphere at {:?}", s.center);
        }
    }
    Ok(Some(clip))
}

/// Whether a camera ray through an image corner or the centre meets triangle `t` (a face
/// larger than the view shows none of its samples inside it).
fn corner_rays_hit(cam: &Camera, t: &TriangleDesc, width: u32, height: u32) -> bool {
    let pixels = [(0, 0), (width - 1, 0), (0, height - 1), (width - 1, height - 1), (width / 2, height / 2)];
    pixels.iter().any(|&(x, y)| {
        let ray = cam.generate_ray(x, y, glam::Vec2::splat(0.5));
        let (e1, e2) = (t.p[1] - t.p[0], t.p[2] - t.p[0]);
        let pv = ray.d.cross(e2);
        let det = e1.dot(pv);
        if det.abs() < 1e-12 {
            return false;
        }
        let s = ray.o - t.p[0];
        let u = s.dot(pv) / det;
        let q = s.cross(e1);
        let v = ray.d.dot(q) / det;
        u >= 0.0 && v >= 0.0 && u + v <= 1.0 && e2.dot(q) / det > 0.0
    })
}
