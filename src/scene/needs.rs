//! What light transport a scene can have, decided from its geometry once at build time,
//! so the schedule builder can leave out stages that would compute nothing
//! (docs/needs.md). Every test here is **conservative**: it may
//! answer "possible" for a scene that turns out not to need a stage, never "impossible"
//! for one that does, so leaving a stage out never changes the image beyond noise.
//!
//! - **Caustics** (Jensen 2001 §9.2, paths L S+ D) need a specular surface that light can
//!   reach. Faces emit from their front side only, so a specular primitive whose bounds
//!   lie entirely in the closed half-space behind every emitting triangle's plane can
//!   receive no light ray leaving a light. (Light reflected by diffuse surfaces first is
//!   L D S D: it lives in the global map, not in the caustic map.)
//! - **Shadows** (shadow photons, Jensen & Christensen 1995) need an occluder: some light
//!   ray must be able to cross a surface and hit another one behind it. When every
//!   primitive is a planar face and all faces lie on the boundary of their common convex
//!   hull (each face's plane has every vertex of the scene on one side), a straight ray
//!   from a light meets that boundary once more and leaves: no point is in anything's
//!   shadow. A convex closed box with its light is the classic case. Spheres, cylinders
//!   and annuli always count as possible occluders.
//! - **Diffuse interreflection** (light bouncing diffuse → diffuse, what a final gather
//!   estimates from the global map) needs two diffuse points that see each other. When
//!   the scene has no specular surface and every diffuse-reflecting primitive (emitters
//!   with a diffuse albedo included) is a triangle in one common plane, no diffuse
//!   point can see another: the indirect diffuse term is exactly zero.
use crate::geometry::{Primitive, Shape, shapes};
use glam::Vec3;

/// Above this many primitives the quadratic convex-position test is not run and the
/// scene is assumed to have occluders (conservative; large meshes always do in practice).
pub const MAX_PRIMS_FOR_CONVEXITY_TEST: usize = 4096;

/// The answers of the module doc's three tests.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TransportNeeds {
    /// Some specular primitive can receive light straight from a light (caustics possible).
    pub caustic_reachable: bool,
    /// Some surface may shadow another (shadow photons can exist).
    pub has_occluder: bool,
    /// Some diffuse surface may light another diffuse surface (indirect diffuse light).
    pub diffuse_interreflection: bool,
}

/// Plane of a triangle: unit normal (right-hand rule of its vertices) and offset.
fn plane(p: &[Vec3; 3]) -> Option<(Vec3, f32)> {
    let n = (p[1] - p[0]).cross(p[2] - p[1]).try_normalize()?;
    Some((n, n.dot(p[0])))
}

/// Tolerance for "on the plane", relative to the scene's extent.
fn tolerance(prims: &[Primitive]) -> f32 {
    let b = prims.iter().fold(crate::geometry::Aabb::empty(), |b, p| b.union(&shapes::bounds(&p.shape)));
    let d = b.diagonal().length();
    if d.is_finite() { 1e-5 * d.max(1e-30) } else { f32::INFINITY }
}

/// Decides the three needs. `is_emitter(prim)`, `is_specular(material)` and
/// `is_diffuse(material)` come from the scene's materials.
pub fn analyse(prims: &[Primitive], is_emitter: &dyn Fn(usize) -> bool, is_specular: &dyn Fn(u32) -> bool, is_diffuse: &dyn Fn(u32) -> bool) -> TransportNeeds {
    let eps = tolerance(prims);
    let lights: Vec<(Vec3, f32)> = (0..prims.len())
        .filter(|&i| is_emitter(i))
        .filter_map(|i| match &prims[i].shape {
            Shape::Triangle { p, .. } => plane(p),
            _ => None,
        })
        .collect();
    let caustic_reachable = prims.iter().enumerate().any(|(i, p)| {
        is_specular(p.material) && !is_emitter(i) && {
            let b = shapes::bounds(&p.shape);
            // In front of some light's plane (any corner strictly in front): reachable.
            lights.iter().any(|&(n, d)| corners(b.min, b.max).iter().any(|c| n.dot(*c) - d > eps))
        }
    });
    let any_specular = prims.iter().any(|p| is_specular(p.material));
    TransportNeeds {
        caustic_reachable,
        has_occluder: !lights.is_empty() && !faces_in_convex_position(prims, eps),
        diffuse_interreflection: !lights.is_empty() && (any_specular || !diffuse_faces_coplanar(prims, is_diffuse, eps)),
    }
}

fn corners(lo: Vec3, hi: Vec3) -> [Vec3; 8] {
    std::array::from_fn(|k| Vec3::new(if k & 1 == 0 { lo.x } else { hi.x }, if k & 2 == 0 { lo.y } else { hi.y }, if k & 4 == 0 { lo.z } else { hi.z }))
}

/// Whether every primitive is a planar face whose plane has every vertex of the scene on
/// one side (the faces bound their convex hull).
fn faces_in_convex_position(prims: &[Primitive], eps: f32) -> bool {
    if prims.len() > MAX_PRIMS_FOR_CONVEXITY_TEST {
        return false;
    }
    let mut planes = Vec::with_capacity(prims.len());
    let mut verts = Vec::with_capacity(3 * prims.len());
    for p in prims {
        let Shape::Triangle { p, .. } = &p.shape else { return false };
        let Some(pl) = plane(p) else { return false };
        planes.push(pl);
        verts.extend_from_slice(p);
    }
    planes.iter().all(|&(n, d)| {
        let (mut front, mut back) = (false, false);
        for v in &verts {
            let s = n.dot(*v) - d;
            front |= s > eps;
            back |= s < -eps;
        }
        !(front && back)
    })
}

/// Whether every diffuse-reflecting primitive is a triangle and all lie in one plane.
fn diffuse_faces_coplanar(prims: &[Primitive], is_diffuse: &dyn Fn(u32) -> bool, eps: f32) -> bool {
    let mut reference: Option<(Vec3, f32)> = None;
    for p in prims.iter().filter(|p| is_diffuse(p.material)) {
        let Shape::Triangle { p, .. } = &p.shape else { return false };
        let Some(pl) = plane(p) else { return false };
        let (n, d) = *reference.get_or_insert(pl);
        if p.iter().any(|v| (n.dot(*v) - d).abs() > eps) {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    fn tri(p: [Vec3; 3], material: u32) -> Primitive {
        Primitive { shape: Shape::Triangle { p, uv: [Vec2::ZERO; 3], two_sided: false }, material }
    }
    /// A quad as two triangles, corner + u + v, front side u × v.
    fn quad(c: Vec3, u: Vec3, v: Vec3, m: u32) -> [Primitive; 2] {
        [tri([c, c + u, c + u + v], m), tri([c, c + u + v, c + v], m)]
    }
    // Materials: 0 light, 1 diffuse, 2 mirror.
    fn run(prims: &[Primitive]) -> TransportNeeds {
        analyse(prims, &|i| prims[i].material == 0, &|m| m == 2, &|m| m == 1)
    }
    /// The light: a quad at y = 1 facing down (-y).
    fn light() -> [Primitive; 2] {
        quad(Vec3::new(-0.5, 1.0, -0.5), Vec3::X, Vec3::Z, 0)
    }

    #[test]
    fn a_plane_under_a_light_needs_nothing() {
        let mut s: Vec<Primitive> = light().into();
        s.extend(quad(Vec3::new(-2.0, 0.0, -2.0), Vec3::new(0.0, 0.0, 4.0), Vec3::new(4.0, 0.0, 0.0), 1));
        assert_eq!(run(&s), TransportNeeds { caustic_reachable: false, has_occluder: false, diffuse_interreflection: false });
    }

    #[test]
    fn a_sphere_in_front_of_the_light_needs_everything() {
        let mut s: Vec<Primitive> = light().into();
        s.extend(quad(Vec3::new(-2.0, 0.0, -2.0), Vec3::new(0.0, 0.0, 4.0), Vec3::new(4.0, 0.0, 0.0), 1));
        s.push(Primitive { shape: Shape::Sphere { center: Vec3::new(0.0, 0.5, 0.0), radius: 0.2 }, material: 2 });
        assert_eq!(run(&s), TransportNeeds { caustic_reachable: true, has_occluder: true, diffuse_interreflection: true });
    }

    #[test]
    fn a_mirror_behind_the_light_is_unreachable() {
        let mut s: Vec<Primitive> = light().into();
        s.extend(quad(Vec3::new(-2.0, 0.0, -2.0), Vec3::new(0.0, 0.0, 4.0), Vec3::new(4.0, 0.0, 0.0), 1));
        s.push(Primitive { shape: Shape::Sphere { center: Vec3::new(0.0, 2.0, 0.0), radius: 0.5 }, material: 2 });
        let n = run(&s);
        assert!(!n.caustic_reachable && n.has_occluder && n.diffuse_interreflection, "{n:?}");
    }

    #[test]
    fn a_closed_convex_box_has_no_occluder_but_interreflects() {
        // The unit cube with every face pointing inward; the ceiling's inner half emits.
        let (o, x, y, z) = (Vec3::splat(-1.0), Vec3::X * 2.0, Vec3::Y * 2.0, Vec3::Z * 2.0);
        let mut s = Vec::new();
        s.extend(quad(o, x, y, 1)); // back z=-1, facing +z
        s.extend(quad(o, z, x, 1)); // floor, facing +y
        s.extend(quad(o, y, z, 1)); // left, facing +x
        s.extend(quad(o + x, z, y, 1)); // right, facing -x
        s.extend(quad(o + z, y, x, 1)); // front, facing -z
        s.extend(quad(o + y, x, z, 0)); // ceiling = light, facing -y
        let n = run(&s);
        assert!(!n.has_occluder && n.diffuse_interreflection && !n.caustic_reachable, "{n:?}");
        // A box inside the box is an occluder.
        s.extend(quad(Vec3::new(-0.2, -1.0, -0.2), Vec3::new(0.4, 0.0, 0.0), Vec3::new(0.0, 0.4, 0.0), 1));
        assert!(run(&s).has_occluder);
    }

    #[test]
    fn no_light_no_transport() {
        let s: Vec<Primitive> = quad(Vec3::ZERO, Vec3::X, Vec3::Y, 2).into();
        assert_eq!(run(&s), TransportNeeds::default());
    }
}
