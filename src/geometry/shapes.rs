//! Ray–shape intersection for every [`Shape`], bounds and areas.
//!
//! Intersection is split in two, as in pbrt-v4's `Intersect` vs `InteractionFromIntersection`:
//! [`hit_t`] finds only the distance (what BVH traversal needs for every candidate) and
//! [`intersect_with`] also builds the full [`Hit`] (done once per ray for the winner). Both
//! run exactly the same arithmetic, so a BVH and a brute-force loop over [`intersect_with`]
//! agree to the bit.
use super::quadrics::{annulus_surface, annulus_t, cylinder_roots, cylinder_surface, cylinder_t, cylinder_y_ok, sphere_roots, sphere_surface, sphere_t};
use super::triangle::{TriangleHit, WatertightRay, interpolate, intersect_triangle, is_degenerate, triangle_area, triangle_cross_f64};
use super::{Aabb, Hit, Primitive, Ray, Shape};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

#[cfg(test)]
pub use super::triangle::triangle_normal;

/// Distance to the closest hit with `shape` for `t ∈ (0, t_max)`, without building the
/// [`Hit`]. `wt` must be `WatertightRay::new(ray.o, ray.d)` (passed in so that a BVH
/// computes it once per ray).
#[inline]
pub fn hit_t(shape: &Shape, ray: &Ray, wt: &WatertightRay, t_max: f32) -> Option<f32> {
    match *shape {
        Shape::Triangle { ref p, two_sided, .. } => {
            if is_degenerate(p) {
                return None;
            }
            intersect_triangle(p, two_sided, wt, t_max).map(|h| h.t)
        }
        Shape::Sphere { center, radius } => sphere_t(center, radius, ray.o, ray.d, t_max),
        Shape::Cylinder { axis, radius, y0, y1, .. } => cylinder_t(axis, radius, y0, y1, ray.o, ray.d, t_max),
        Shape::Annulus { axis, r_in, r_out, .. } => annulus_t(axis, r_in, r_out, ray.o, ray.d, t_max),
    }
}

/// [`intersect_with`] with the ray's watertight constants computed here: the tests'
/// brute-force reference.
#[cfg(test)]
pub fn intersect(prim: &Primitive, prim_index: u32, ray: &Ray, t_max: f32) -> Option<Hit> {
    let wt = WatertightRay::new(ray.o, ray.d);
    intersect_with(prim, prim_index, ray, &wt, t_max)
}

/// Closest intersection of `prim` with `ray` for `t ∈ (0, t_max)`, with every field of
/// [`Hit`] filled as `geometry/mod.rs` documents: `ng` is the unit geometric normal turned
/// to face the ray, `front` whether the ray met the side the shape's own normal points to,
/// `prim = prim_index`. One-sided triangles are missed from behind; everything else is
/// two-sided. Degenerate or invalid shapes are never hit. `wt` holds the ray's watertight
/// constants (computed once per ray).
#[inline]
pub fn intersect_with(prim: &Primitive, prim_index: u32, ray: &Ray, wt: &WatertightRay, t_max: f32) -> Option<Hit> {
    match prim.shape {
        Shape::Triangle { ref p, ref uv, two_sided } => {
            if is_degenerate(p) {
                return None;
            }
            let h = intersect_triangle(p, two_sided, wt, t_max)?;
            Some(triangle_surface(p, uv, prim.material, prim_index, h))
        }
        _ => {
            let t = hit_t(&prim.shape, ray, wt, t_max)?;
            Some(quadric_hit(prim, prim_index, ray, t))
        }
    }
}

/// The [`Hit`] of a triangle from its watertight-test result `h` (the scalar
/// [`intersect_triangle`]'s, or a `Tri4` lane's, which is the same to the bit). `p` must not
/// be degenerate (callers have checked, so the normal skips `triangle_normal`'s check).
#[inline]
fn triangle_surface(p: &[Vec3; 3], uv: &[Vec2; 3], material: u32, prim_index: u32, h: TriangleHit) -> Hit {
    let (pos, uv) = interpolate(p, uv, h.b);
    // The orientation of the watertight test decides the side, so `front` agrees with
    // one-sided culling even for grazing rays where `d · n` rounds to 0.
    let n = triangle_cross_f64(p).normalize().as_vec3();
    let ng = if h.front { n } else { -n };
    Hit { t: h.t, p: pos, ng, front: h.front, uv, material, prim: prim_index }
}

/// The [`Hit`] of triangle `prim` from a leaf test's result `h` (BVH finalisation, without
/// re-running the test); `None` when `prim` is not a triangle. `prim` must not be
/// degenerate: a BVH keeps degenerate shapes out of its tree, so its lanes never hit one.
#[inline]
pub fn triangle_hit(prim: &Primitive, prim_index: u32, h: TriangleHit) -> Option<Hit> {
    match prim.shape {
        Shape::Triangle { ref p, ref uv, .. } => {
            debug_assert!(!is_degenerate(p));
            Some(triangle_surface(p, uv, prim.material, prim_index, h))
        }
        _ => None,
    }
}

/// The [`Hit`] of a sphere, cylinder or annulus at a distance `t` known to be on it.
fn quadric_hit(prim: &Primitive, prim_index: u32, ray: &Ray, t: f32) -> Hit {
    let (p, own_n, uv) = match prim.shape {
        Shape::Sphere { center, radius } => sphere_surface(center, radius, ray.o, ray.d, t),
        Shape::Cylinder { axis, radius, y0, y1, inward } => cylinder_surface(axis, radius, y0, y1, inward, ray.o, ray.d, t),
        Shape::Annulus { axis, r_in, r_out, up } => annulus_surface(axis, r_in, r_out, up, ray.o, ray.d, t),
        Shape::Triangle { .. } => (ray.at(t), Vec3::Z, Vec2::ZERO), // not reached: triangles handled above
    };
    let front = own_n.dot(ray.d) < 0.0;
    let ng = if front { own_n } else { -own_n };
    Hit { t, p, ng, front, uv, material: prim.material, prim: prim_index }
}

/// Pushes onto `out` **every** intersection of `prim` with the ray for `t ∈ (0, t_max)`:
/// up to two for a sphere or cylinder wall (entry and exit), one for a flat shape. Used by
/// all-hits queries (shadow photons, antiphotons), where the exit point is a surface too.
pub fn intersect_all(prim: &Primitive, prim_index: u32, ray: &Ray, wt: &WatertightRay, t_max: f32, out: &mut Vec<Hit>) {
    let in_range = |t: f32| t > 0.0 && t < t_max;
    match prim.shape {
        Shape::Sphere { center, radius } => {
            if let Some((t0, t1)) = sphere_roots(center, radius, ray.o, ray.d) {
                for t in [t0, t1] {
                    if in_range(t) {
                        out.push(quadric_hit(prim, prim_index, ray, t));
                    }
                }
            }
        }
        Shape::Cylinder { axis, radius, y0, y1, .. } => {
            if let Some((t0, t1)) = cylinder_roots(axis, radius, y0, y1, ray.o, ray.d) {
                for t in [t0, t1] {
                    if in_range(t) && cylinder_y_ok(y0, y1, ray.o, ray.d, t) {
                        out.push(quadric_hit(prim, prim_index, ray, t));
                    }
                }
            }
        }
        _ => out.extend(intersect_with(prim, prim_index, ray, wt, t_max)),
    }
}

/// True when the shape can never be hit (degenerate triangle, non-positive radius, empty
/// ranges, NaN): such shapes get no place in a BVH.
pub fn is_degenerate_shape(shape: &Shape) -> bool {
    match *shape {
        Shape::Triangle { ref p, .. } => is_degenerate(p),
        Shape::Sphere { center, radius } => !(center.is_finite() && radius > 0.0 && radius.is_finite()),
        Shape::Cylinder { axis, radius, y0, y1, .. } => {
            !(axis.is_finite() && radius > 0.0 && radius.is_finite() && y0 <= y1 && y0.is_finite() && y1.is_finite())
        }
        Shape::Annulus { axis, r_in, r_out, .. } => !(axis.is_finite() && r_in >= 0.0 && r_in <= r_out && r_out > 0.0 && r_out.is_finite()),
    }
}

/// World-space bounds of the shape (empty for an invalid shape).
pub fn bounds(shape: &Shape) -> Aabb {
    if is_degenerate_shape(shape) && !matches!(shape, Shape::Triangle { .. }) {
        return Aabb::empty();
    }
    match *shape {
        Shape::Triangle { p, .. } => Aabb::from_point(p[0]).grow(p[1]).grow(p[2]),
        Shape::Sphere { center, radius } => Aabb { min: center - radius, max: center + radius },
        Shape::Cylinder { axis, radius, y0, y1, .. } => {
            Aabb { min: Vec3::new(axis.x - radius, y0, axis.z - radius), max: Vec3::new(axis.x + radius, y1, axis.z + radius) }
        }
        Shape::Annulus { axis, r_out, .. } => {
            Aabb { min: Vec3::new(axis.x - r_out, axis.y, axis.z - r_out), max: Vec3::new(axis.x + r_out, axis.y, axis.z + r_out) }
        }
    }
}

/// Surface area (one side). Zero for invalid shapes.
pub fn area(shape: &Shape) -> f32 {
    if is_degenerate_shape(shape) {
        return 0.0;
    }
    match *shape {
        Shape::Triangle { ref p, .. } => triangle_area(p),
        Shape::Sphere { radius, .. } => 4.0 * PI * radius * radius,
        Shape::Cylinder { radius, y0, y1, .. } => 2.0 * PI * radius * (y1 - y0),
        Shape::Annulus { r_in, r_out, .. } => PI * (r_out * r_out - r_in * r_in),
    }
}

#[cfg(test)]
#[path = "shapes_tests.rs"]
mod tests;
