//! Tests of session 4 round 2 (docs/bvh.md): the winner's `Hit` built from its leaf lane
//! instead of a re-run scalar test, and the quantised 8-wide nodes, against the previous
//! code paths and brute force, bit for bit.
use super::*;
use crate::geometry::Shape;
use crate::geometry::shapes::intersect;
use crate::geometry::test_util::{Rng, random_prim};
use glam::{Vec2, Vec3};

/// Every field of a hit as bits, so `-0.0` vs `+0.0` or a last-bit difference fails.
type HitBits = (u32, [u32; 3], [u32; 3], bool, [u32; 2], u32, u32);

fn bits(h: &Option<Hit>) -> Option<HitBits> {
    h.map(|h| {
        (h.t.to_bits(), h.p.to_array().map(f32::to_bits), h.ng.to_array().map(f32::to_bits), h.front, h.uv.to_array().map(f32::to_bits), h.material, h.prim)
    })
}

fn brute_closest(prims: &[Primitive], ray: &Ray, t_max: f32) -> Option<Hit> {
    let mut best: Option<Hit> = None;
    for (i, p) in prims.iter().enumerate() {
        if let Some(h) = intersect(p, i as u32, ray, t_max)
            && best.is_none_or(|b| h.t < b.t)
        {
            best = Some(h);
        }
    }
    best
}

/// Scenes with every shape kind, a closed tessellated sphere and a triangle grid hit
/// through its shared vertices and edges (exact ties, f64 tie-break lanes), with rays.
fn scenes() -> Vec<(Vec<Primitive>, Vec<Ray>)> {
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

/// The BVH as built and forced to the 4-wide SSE path.
fn both_paths(prims: Vec<Primitive>) -> [Bvh; 2] {
    let bvh = Bvh::build(prims);
    [bvh.clone().with_path(WidePath::Avx2x8), bvh.with_path(WidePath::Sse4)]
}

/// The `Hit` built from the winning lane's kept result equals, bit for bit, the one built
/// by re-running the scalar test (the previous finalisation) and brute force's, on single
/// rays and streams, on both paths.
#[test]
fn lane_hit_equals_rerun_scalar_test() {
    const OLD: u32 = tuning::BEST & !tuning::LANE_HIT;
    let (mut hits, mut ties) = (0, 0);
    for (prims, rays) in scenes() {
        for bvh in both_paths(prims) {
            for stream in [false, true] {
                let (mut st, mut new, mut old) = (TraversalStats::default(), Vec::new(), Vec::new());
                bvh.closest_hits_tuned::<{ tuning::BEST }>(&rays, f32::INFINITY, &mut st, &mut new, stream);
                bvh.closest_hits_tuned::<OLD>(&rays, f32::INFINITY, &mut st, &mut old, stream);
                for (k, r) in rays.iter().enumerate() {
                    assert_eq!(bits(&new[k]), bits(&old[k]), "ray {k} stream {stream}");
                    assert_eq!(bits(&new[k]), bits(&brute_closest(bvh.prims(), r, f32::INFINITY)), "ray {k}");
                    let single = bvh.closest_hit(r, f32::INFINITY, &mut st);
                    assert_eq!(bits(&single), bits(&new[k]));
                    hits += new[k].is_some() as usize;
                    // Rays exactly through a grid vertex or edge: the f64 tie-break lanes.
                    ties += (r.d == Vec3::NEG_Y && new[k].is_some_and(|h| h.uv.x.fract() != 0.0 || h.p.x.rem_euclid(0.25) == 0.0)) as usize;
                }
            }
        }
    }
    assert!(hits > 4000 && ties > 100, "hits {hits} ties {ties}");
}
