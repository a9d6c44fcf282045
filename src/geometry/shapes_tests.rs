//! Tests of `shapes`: the `Hit` contract for every shape, robustness at extreme scales and
//! for grazing rays, and self-intersection avoidance with `offset_ray_origin`.
use super::*;
use crate::geometry::offset_ray_origin;
use crate::geometry::test_util::{Rng, random_prim};
use glam::Vec2;

/// Checks the documented `Hit` contract and returns the hit's own normal.
fn check_hit(prim: &Primitive, ray: &Ray, h: &Hit, scale: f32) {
    assert!(h.t > 0.0 && h.t.is_finite());
    assert!(h.p.is_finite() && h.uv.is_finite(), "{h:?}");
    assert!((h.ng.length() - 1.0).abs() < 1e-5, "ng not unit: {h:?}");
    assert!(h.ng.dot(ray.d) <= 0.0, "ng does not face the ray: {h:?} {ray:?}");
    assert!((h.p - ray.at(h.t)).length() <= 1e-4 * scale, "p off the ray: {h:?} {ray:?}");
    assert_eq!(h.material, prim.material);
    let own = if h.front { h.ng } else { -h.ng };
    match prim.shape {
        Shape::Triangle { p, two_sided, .. } => {
            assert!(own.abs_diff_eq(triangle_normal(&p), 1e-6));
            if !two_sided {
                assert!(h.front, "one-sided triangle hit from behind");
            }
        }
        Shape::Sphere { center, radius } => {
            assert!(((h.p - center).length() - radius).abs() <= 1e-5 * scale.max(radius));
            assert!(own.abs_diff_eq((h.p - center) / radius, 1e-4));
        }
        Shape::Cylinder { axis, inward, .. } => {
            let radial = Vec3::new(h.p.x - axis.x, 0.0, h.p.z - axis.z).normalize();
            assert!(own.abs_diff_eq(if inward { -radial } else { radial }, 1e-4));
        }
        Shape::Annulus { up, axis, .. } => {
            assert_eq!(own, if up { Vec3::Y } else { Vec3::NEG_Y });
            assert_eq!(h.p.y, axis.y);
        }
    }
}

#[test]
fn hit_contract_for_all_shapes_and_scales() {
    let mut rng = Rng(0xabcdef);
    let mut hits = [0usize; 5];
    for i in 0..25000 {
        let scale = 10f32.powf(rng.range(-4.0, 4.0));
        let center = rng.cube() * scale * 3.0;
        let prim = random_prim(&mut rng, i, center, scale);
        let o = center + rng.cube() * scale * 3.0;
        let target = center + rng.cube() * scale;
        let ray = Ray::new(o, (target - o).normalize_or(Vec3::X));
        if let Some(h) = intersect(&prim, 7, &ray, f32::INFINITY) {
            assert_eq!(h.prim, 7);
            check_hit(&prim, &ray, &h, scale);
            // t_max is an open bound and hit_t agrees with intersect.
            assert!(intersect(&prim, 7, &ray, h.t).is_none());
            let wt = WatertightRay::new(ray.o, ray.d);
            assert_eq!(hit_t(&prim.shape, &ray, &wt, f32::INFINITY), Some(h.t));
            hits[i % 5] += 1;
        }
    }
    assert!(hits.iter().all(|&n| n > 150), "too few hits per shape: {hits:?}");
}

/// Rays leaving from `offset_ray_origin(p, ±ng)` do not hit the same surface again right
/// away: outward rays never re-hit a convex sphere, and any re-hit of a two-sided triangle
/// or annulus is a self-intersection.
#[test]
fn offset_rays_do_not_self_intersect() {
    let mut rng = Rng(99);
    let mut tested = 0;
    for i in 0..20000 {
        let scale = 10f32.powf(rng.range(-4.0, 4.0));
        let center = rng.cube() * scale * 3.0;
        let k = [1, 2, 4][i % 3];
        let prim = random_prim(&mut rng, k, center, scale);
        let o = center + rng.unit() * scale * 3.0;
        let ray = Ray::new(o, (center + rng.cube() * scale * 0.5 - o).normalize());
        let Some(h) = intersect(&prim, 0, &ray, f32::INFINITY) else {
            continue;
        };
        // Leave to the side the ray came from (reflection) ...
        let d = (rng.unit() * 0.999 + h.ng).normalize_or(h.ng);
        let d = if d.dot(h.ng) > 0.0 { d } else { h.ng };
        let r = Ray::new(offset_ray_origin(h.p, h.ng), d);
        assert!(intersect(&prim, 0, &r, f32::INFINITY).is_none(), "self-hit leaving {h:?} along {d}");
        // ... and through it (transmission): a flat surface is not met again.
        if !matches!(prim.shape, Shape::Sphere { .. }) {
            let r = Ray::new(offset_ray_origin(h.p, -h.ng), -d);
            assert!(intersect(&prim, 0, &r, f32::INFINITY).is_none(), "self-hit crossing {h:?}");
        } else {
            // Inside the sphere the far wall is hit at a sensible distance.
            let Shape::Sphere { center, radius } = prim.shape else { unreachable!() };
            let r = Ray::new(offset_ray_origin(h.p, -h.ng), ray.d);
            let far = intersect(&prim, 0, &r, f32::INFINITY);
            // Exact far root from the new origin, in f64.
            let (c, o, d) = (center.as_dvec3(), r.o.as_dvec3(), r.d.as_dvec3());
            let (rr, tc) = (radius as f64, (c - o).dot(d));
            let b2 = (c - o).reject_from(d).length_squared();
            let half = (rr * rr - b2).max(0.0).sqrt();
            if half > 1e-2 * rr {
                let f = far.expect("far wall missed");
                assert!((f.t as f64 - (tc + half)).abs() < 1e-4 * rr, "{f:?} expected {}", tc + half);
            }
        }
        tested += 1;
    }
    assert!(tested > 3000, "{tested}");
}

/// Grazing rays, rays in the plane of a face, rays starting on the surface, huge and tiny
/// coordinates: no NaN and no panic, whatever the answer.
#[test]
fn degenerate_configurations_are_nan_free() {
    let prims = [
        Shape::Triangle { p: [Vec3::ZERO, Vec3::X, Vec3::Y], uv: [Vec2::ZERO; 3], two_sided: true },
        Shape::Triangle { p: [Vec3::ZERO, Vec3::X, Vec3::X * 2.0], uv: [Vec2::ZERO; 3], two_sided: true },
        Shape::Sphere { center: Vec3::ZERO, radius: 1.0 },
        Shape::Sphere { center: Vec3::ZERO, radius: 0.0 },
        Shape::Cylinder { axis: Vec3::ZERO, radius: 1.0, y0: 0.0, y1: 1.0, inward: false },
        Shape::Cylinder { axis: Vec3::ZERO, radius: 1.0, y0: 1.0, y1: 0.0, inward: false },
        Shape::Annulus { axis: Vec3::ZERO, r_in: 0.0, r_out: 1.0, up: true },
        Shape::Annulus { axis: Vec3::ZERO, r_in: 2.0, r_out: 1.0, up: true },
    ];
    let origins = [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.5, 0.5, 0.0), Vec3::splat(1e30)];
    let dirs = [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, Vec3::new(1.0, 1.0, 0.0).normalize(), Vec3::NEG_Y];
    for (k, shape) in prims.iter().enumerate() {
        let prim = Primitive { shape: *shape, material: 0 };
        for s in [1e-30f32, 1e-4, 1.0, 1e4, 1e30] {
            let prim_s = scale_prim(&prim, s);
            for o in origins {
                for d in dirs {
                    let r = Ray::new(o * s, d);
                    if let Some(h) = intersect(&prim_s, 0, &r, f32::INFINITY) {
                        assert!(h.t.is_finite() && h.p.is_finite() && h.ng.is_finite(), "{k} {h:?}");
                        assert!(h.uv.is_finite());
                    }
                }
            }
            if s <= 1e4 {
                assert!(area(&prim_s.shape).is_finite());
            }
        }
    }
    assert_eq!(area(&prims[1]), 0.0);
    assert_eq!(area(&prims[3]), 0.0);
    assert!(bounds(&prims[3]).is_empty());
}

fn scale_prim(prim: &Primitive, s: f32) -> Primitive {
    let shape = match prim.shape {
        Shape::Triangle { p, uv, two_sided } => Shape::Triangle { p: p.map(|v| v * s), uv, two_sided },
        Shape::Sphere { center, radius } => Shape::Sphere { center: center * s, radius: radius * s },
        Shape::Cylinder { axis, radius, y0, y1, inward } => Shape::Cylinder { axis: axis * s, radius: radius * s, y0: y0 * s, y1: y1 * s, inward },
        Shape::Annulus { axis, r_in, r_out, up } => Shape::Annulus { axis: axis * s, r_in: r_in * s, r_out: r_out * s, up },
    };
    Primitive { shape, material: prim.material }
}

#[test]
fn triangle_one_sided_and_uv() {
    let p = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)];
    let uv = [Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(0.0, 1.0)];
    let one = Primitive { shape: Shape::Triangle { p, uv, two_sided: false }, material: 3 };
    let two = Primitive { shape: Shape::Triangle { p, uv, two_sided: true }, material: 3 };
    let front = Ray::new(Vec3::new(0.25, 0.5, 1.0), -Vec3::Z);
    let back = Ray::new(Vec3::new(0.25, 0.5, -1.0), Vec3::Z);
    let h = intersect(&one, 0, &front, 10.0).expect("front hit");
    assert!(h.front && h.ng == Vec3::Z && (h.t - 1.0).abs() < 1e-6);
    assert!(h.uv.abs_diff_eq(Vec2::new(0.25, 0.5), 1e-6), "uv follows barycentrics: {:?}", h.uv);
    assert!(intersect(&one, 0, &back, 10.0).is_none());
    let hb = intersect(&two, 0, &back, 10.0).expect("two-sided back hit");
    assert!(!hb.front && hb.ng == Vec3::NEG_Z);
    // Random rays: a one-sided triangle is hit exactly when d · n < 0 and the two-sided
    // one says so.
    let mut rng = Rng(3);
    for _ in 0..5000 {
        let o = rng.cube() * 2.0;
        let d = rng.unit();
        let h2 = intersect(&two, 0, &Ray::new(o, d), f32::INFINITY);
        let h1 = intersect(&one, 0, &Ray::new(o, d), f32::INFINITY);
        match h2 {
            Some(h) if h.front => assert_eq!(h1, Some(h)),
            _ => assert!(h1.is_none()),
        }
        if let Some(h) = h1 {
            assert!(d.dot(triangle_normal(&p)) < 0.0, "{h:?}");
        }
    }
}

#[test]
fn bounds_contain_hits_and_areas() {
    let mut rng = Rng(11);
    for i in 0..5000 {
        let c = rng.cube() * 2.0;
        let prim = random_prim(&mut rng, i, c, 1.0);
        let b = bounds(&prim.shape);
        let o = rng.cube() * 4.0;
        let r = Ray::new(o, rng.unit());
        if let Some(h) = intersect(&prim, 0, &r, f32::INFINITY) {
            let slack = Aabb { min: b.min - 1e-5, max: b.max + 1e-5 };
            assert!(slack.contains(h.p), "{h:?} outside {b:?}");
        }
    }
    let s = Shape::Sphere { center: Vec3::ZERO, radius: 2.0 };
    assert!((area(&s) - 16.0 * PI).abs() < 1e-4);
    let c = Shape::Cylinder { axis: Vec3::ZERO, radius: 2.0, y0: -1.0, y1: 2.0, inward: true };
    assert!((area(&c) - 12.0 * PI).abs() < 1e-4);
    let a = Shape::Annulus { axis: Vec3::ZERO, r_in: 1.0, r_out: 2.0, up: false };
    assert!((area(&a) - 3.0 * PI).abs() < 1e-4);
}
