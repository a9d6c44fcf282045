//! What the BVH tests share: hits compared bit for bit, brute-force closest hits (in BVH
//! and in scene order), and scenes with every shape kind and with exact ties.
use super::*;
use crate::geometry::Shape;
use crate::geometry::shapes::intersect;
use crate::geometry::test_util::{Rng, random_prim};
use glam::{Vec2, Vec3};

/// Every field of a hit as bits, so `-0.0` vs `+0.0` or a last-bit difference fails.
pub(super) type HitBits = (u32, [u32; 3], [u32; 3], bool, [u32; 2], u32, u32);

pub(super) fn bits(h: &Option<Hit>) -> Option<HitBits> {
    h.map(|h| {
        (h.t.to_bits(), h.p.to_array().map(f32::to_bits), h.ng.to_array().map(f32::to_bits), h.front, h.uv.to_array().map(f32::to_bits), h.material, h.prim)
    })
}

/// The closest hit over all of `bvh`'s primitives by brute force, ties in `t` to the lower
/// scene index (the BVH's tie rule), `prim` in BVH order as the queries return it.
pub(super) fn brute_closest(bvh: &Bvh, ray: &Ray, t_max: f32) -> Option<Hit> {
    let mut best: Option<Hit> = None;
    for (i, p) in bvh.prims().iter().enumerate() {
        if let Some(h) = intersect(p, i as u32, ray, t_max)
            && best.is_none_or(|b| h.t < b.t || (h.t == b.t && bvh.scene_index(h.prim) < bvh.scene_index(b.prim)))
        {
            best = Some(h);
        }
    }
    best
}

/// The closest hit over `scene` (the list given to `Bvh::build`) in scene order, ties in
/// `t` to the lower index: `prim` is the scene index. Needs nothing of a BVH.
pub(super) fn brute_closest_scene(scene: &[Primitive], ray: &Ray, t_max: f32) -> Option<Hit> {
    let mut best: Option<Hit> = None;
    for (i, p) in scene.iter().enumerate() {
        if let Some(h) = intersect(p, i as u32, ray, t_max)
            && best.is_none_or(|b| h.t < b.t)
        {
            best = Some(h);
        }
    }
    best
}

/// `h` with its `prim` turned from BVH order into the scene index.
pub(super) fn in_scene(bvh: &Bvh, h: Option<Hit>) -> Option<Hit> {
    h.map(|h| Hit { prim: bvh.scene_index(h.prim), ..h })
}

/// Scenes with every shape kind, a closed tessellated sphere and a triangle grid hit
/// through its shared vertices and edges (exact ties, f64 tie-break lanes), with rays.
pub(super) fn scenes() -> Vec<(Vec<Primitive>, Vec<Ray>)> {
    let mut rng = Rng(0xf1a1);
    let mut out = Vec::new();
    for n in [1usize, 40, 2500] {
        let prims = (0..n)
            .map(|i| {
                let c = rng.cube() * 10.0;
                let size = 10f32.powf(rng.range(-1.0, 0.3));
                random_prim(&mut rng, i, c, size)
            })
            .collect();
        let rays = (0..1500).map(|_| Ray::new(rng.cube() * 12.0, rng.unit())).collect();
        out.push((prims, rays));
    }
    let (nu, nv) = (40, 20);
    let pos = |i: usize, j: usize| {
        let (u, v) = (std::f32::consts::TAU * (i % nu) as f32 / nu as f32, std::f32::consts::PI * j as f32 / nv as f32);
        Vec3::new(u.cos() * v.sin(), v.cos(), u.sin() * v.sin())
    };
    let mut sphere = Vec::new();
    for i in 0..nu {
        for j in 0..nv {
            for p in [[pos(i, j), pos(i + 1, j), pos(i + 1, j + 1)], [pos(i, j), pos(i + 1, j + 1), pos(i, j + 1)]] {
                let uv = [Vec2::new(i as f32, j as f32), Vec2::new(0.5, 0.25), Vec2::new(0.125, 1.0)];
                sphere.push(Primitive { shape: Shape::Triangle { p, uv, two_sided: (i + j) % 3 != 0 }, material: (i % 5) as u32 });
            }
        }
    }
    let rays = (0..2000).map(|_| Ray::new(rng.unit() * 3.0, (rng.cube() * 0.5 - rng.unit() * 3.0).normalize_or(Vec3::X))).collect();
    out.push((sphere, rays));
    let n = 24;
    let mut grid = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let v = |a: usize, b: usize| Vec3::new(a as f32 * 0.25, 0.0, b as f32 * 0.25);
            let (a, b, c, d) = (v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1));
            for p in [[a, b, c], [a, c, d]] {
                grid.push(Primitive { shape: Shape::Triangle { p, uv: [Vec2::X, Vec2::Y, Vec2::ONE], two_sided: true }, material: 0 });
            }
        }
    }
    let rays =
        (0..=4 * n).flat_map(|i| (0..=4 * n).step_by(3).map(move |j| Ray::new(Vec3::new(i as f32 * 0.0625, 2.0, j as f32 * 0.0625), Vec3::NEG_Y))).collect();
    out.push((grid, rays));
    out
}
