//! Tests of session 4 round 2 (docs/bvh.md): the winner's `Hit` built from its leaf lane
//! instead of a re-run scalar test, and the quantised 8-wide nodes, against the previous
//! code paths and brute force, bit for bit.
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

/// The BVH as built and forced to the 4-wide SSE path.
fn both_paths(prims: Vec<Primitive>) -> [Bvh; 2] {
    let bvh = Bvh::build(prims);
    [bvh.clone().with_path(WidePath::Avx2x8), bvh.with_path(WidePath::Sse4)]
}

/// The `Hit` built from the winning lane's kept result equals, bit for bit, the one built
/// by re-running the scalar test (the previous finalisation) and brute force's, and the
/// quantised nodes give the same hits as the exact ones, on single rays and streams, on
/// both paths.
#[test]
fn lane_hit_and_quantised_nodes_match_previous_paths() {
    // out[0]: lane hit + quantised nodes, [1]: round 1 (neither), [2]: lane hit on exact
    // nodes, [3]: quantised nodes with the re-run scalar test.
    const BOTH: u32 = tuning::BEST | tuning::QUANT8;
    const R1: u32 = tuning::BEST & !tuning::LANE_HIT;
    const LANE: u32 = tuning::BEST;
    const QUANT: u32 = R1 | tuning::QUANT8;
    let (mut hits, mut ties) = (0, 0);
    for (prims, rays) in scenes() {
        for bvh in both_paths(prims) {
            for stream in [false, true] {
                let mut st = [TraversalStats::default(); 4];
                let mut out: [Vec<Option<Hit>>; 4] = Default::default();
                bvh.closest_hits_tuned::<BOTH>(&rays, f32::INFINITY, &mut st[0], &mut out[0], stream);
                bvh.closest_hits_tuned::<R1>(&rays, f32::INFINITY, &mut st[1], &mut out[1], stream);
                bvh.closest_hits_tuned::<LANE>(&rays, f32::INFINITY, &mut st[2], &mut out[2], stream);
                bvh.closest_hits_tuned::<QUANT>(&rays, f32::INFINITY, &mut st[3], &mut out[3], stream);
                // Quantised boxes only grow: never fewer nodes visited than with exact ones.
                assert!(st[0].nodes_visited >= st[2].nodes_visited && st[3].nodes_visited >= st[1].nodes_visited);
                assert!(st[0].nodes_visited <= st[2].nodes_visited * 5 / 4 + 8, "{} vs {}", st[0].nodes_visited, st[2].nodes_visited);
                for (k, r) in rays.iter().enumerate() {
                    let want = bits(&brute_closest(&bvh, r, f32::INFINITY));
                    for (v, o) in out.iter().enumerate() {
                        assert_eq!(bits(&o[k]), want, "ray {k} stream {stream} variant {v}");
                    }
                    assert_eq!(bits(&bvh.closest_hit(r, f32::INFINITY, &mut st[0])), want);
                    hits += out[0][k].is_some() as usize;
                    // Rays exactly through a grid vertex or edge: the f64 tie-break lanes.
                    ties += (r.d == Vec3::NEG_Y && out[0][k].is_some_and(|h| h.p.x.rem_euclid(0.25) == 0.0 || h.p.z.rem_euclid(0.25) == 0.0)) as usize;
                }
            }
        }
    }
    assert!(hits > 4000 && ties > 100, "hits {hits} ties {ties}");
}

/// Every quantised child box of the 8-wide tree contains the child's exact box, on random
/// scenes of every shape kind, a huge-coordinate scene and a flat grid.
#[test]
fn quantised_tree_boxes_contain_exact_boxes() {
    let mut checked = 0;
    let mut rng = Rng(0x0b0c);
    let huge: Vec<Primitive> = (0..300)
        .map(|i| {
            let c = rng.cube() * 1e37;
            random_prim(&mut rng, i, c, 1e36)
        })
        .collect();
    for prims in scenes().into_iter().map(|s| s.0).chain([huge]) {
        let bvh = Bvh::build(prims);
        let w = bvh.wide8();
        assert_eq!(w.nodes.len(), w.qnodes.len());
        for (n, q) in w.nodes.iter().zip(w.qnodes.iter()) {
            assert_eq!(n.refs, q.refs);
            for i in (0..8).filter(|&i| n.refs[i] != super::super::bvh8::REF_EMPTY) {
                let (exact, quant) = (n.bounds(i), q.bounds(i));
                assert!(quant.min.cmple(exact.min).all() && quant.max.cmpge(exact.max).all(), "{quant:?} does not contain {exact:?}");
                checked += 1;
            }
        }
    }
    assert!(checked > 500, "{checked}");
}
