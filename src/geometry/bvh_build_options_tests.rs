//! Tests of the tie rule by scene index, which makes every tree give the same hits, and of
//! the trees it allows: the SAH-optimal 8-wide collapse (`bvh8_collapse_sah`) and the other
//! build choices of [`BuildOptions`].
use super::test_scenes::{bits, brute_closest, brute_closest_scene, in_scene, scenes};
use super::tests::{check_tree, check_wide8};
use super::*;
use crate::geometry::bvh8::{REF_EMPTY, REF_INTERIOR, decode};

/// SAH collapse costs (with `bvh-experiments`, leaves of 6 blocks counted in pairs).
fn sah(node: f64, block: f64, max_leaf_blocks: u32) -> Collapse8 {
    Collapse8::Sah(CollapseCosts {
        node,
        block,
        max_leaf_blocks,
        #[cfg(feature = "bvh-experiments")]
        pairs: max_leaf_blocks == 6,
    })
}

/// The build choices compared: the default, SAH collapses with a cheap, an even and a dear
/// block test and with big leaves, more and fewer bins, small leaves, a dear binary
/// traversal step (and with `bvh-experiments` the greedy collapse over leaves of up to 8).
/// Each gives another tree (another leaf order for the binary ones).
fn variants() -> Vec<BuildOptions> {
    let d = BuildOptions::default();
    vec![
        d,
        #[cfg(feature = "bvh-experiments")]
        BuildOptions { max_leaf: 8, collapse8: Collapse8::Greedy, ..d },
        BuildOptions { max_leaf: 8, collapse8: sah(1.0, 0.5, 2), ..d },
        BuildOptions { collapse8: sah(1.0, 0.2, 6), ..d },
        BuildOptions { collapse8: sah(1.0, 2.0, 1), ..d },
        BuildOptions { bins: 32, collapse8: sah(1.0, 0.5, 3), ..d },
        BuildOptions { bins: 4, ..d },
        BuildOptions { max_leaf: 2, traversal_cost: 3.0, ..d },
        BuildOptions { bins: 64, max_leaf: 5, traversal_cost: 0.3, collapse8: sah(3.0, 1.0, 6) },
    ]
}

/// The shared test scenes, each also with its primitives in a scrambled scene order (so
/// that leaf order and scene order disagree on which of two tied triangles comes first:
/// the grid in row order is nearly in leaf order already).
fn scenes_and_scrambled() -> Vec<(Vec<Primitive>, Vec<Ray>)> {
    let mut out = Vec::new();
    for (prims, rays) in scenes() {
        let mut keyed: Vec<(u64, Primitive)> =
            prims.iter().enumerate().map(|(i, p)| ((i as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15).rotate_left(17), *p)).collect();
        keyed.sort_by_key(|k| k.0);
        out.push((keyed.into_iter().map(|k| k.1).collect(), rays.clone()));
        out.push((prims, rays));
    }
    out
}

/// Every tree of [`variants`] on both paths, single rays, streams (and with
/// `bvh-experiments` the binary traversal), returns the hit of a brute-force loop over the scene in *scene* order (ties to
/// the lower scene index), every field's bits equal once `prim` is mapped back to the scene
/// index. On the triangle grid many rays hit two or more triangles at exactly the same `t`
/// and the trees order their leaves differently (and, scrambled, unlike the scene), so
/// this fails if ties went by leaf order (checked: it does).
#[test]
fn every_tree_gives_the_same_hits_as_scene_order_brute_force() {
    let (mut exact_ties, mut orders) = (0, std::collections::HashSet::new());
    for (prims, rays) in scenes_and_scrambled() {
        let want: Vec<_> = rays.iter().map(|r| bits(&brute_closest_scene(&prims, r, f32::INFINITY))).collect();
        for opts in variants() {
            let built = Bvh::build_with(prims.clone(), &opts);
            check_tree(&built);
            check_wide8(&built);
            orders.insert(built.scene.clone());
            let mut st = TraversalStats::default();
            #[cfg(feature = "bvh-experiments")]
            {
                let bin = built.binary_reference();
                for (k, r) in rays.iter().enumerate() {
                    let got = bin.closest_hit(r, f32::INFINITY, &mut st).map(|(t, i)| (t.to_bits(), built.scene_index(i)));
                    assert_eq!(got, want[k].map(|w| (w.0, w.6)), "binary reference, ray {k}, {opts:?}");
                }
            }
            for bvh in [built.clone().with_path(WidePath::Avx2x8), built.with_path(WidePath::Sse4)] {
                let mut out = Vec::new();
                bvh.closest_hits(&rays, f32::INFINITY, &mut st, &mut out);
                let mut all = Vec::new();
                for (k, r) in rays.iter().enumerate() {
                    let single = bvh.closest_hit(r, f32::INFINITY, &mut st);
                    assert_eq!(bits(&in_scene(&bvh, single)), want[k], "ray {k}, {opts:?}, {:?}", bvh.path());
                    assert_eq!(bits(&in_scene(&bvh, out[k])), want[k], "stream, ray {k}, {opts:?}, {:?}", bvh.path());
                    bvh.all_hits(r, f32::INFINITY, &mut st, &mut all);
                    exact_ties += (all.len() > 1 && all[0].t == all[1].t) as usize;
                }
            }
        }
    }
    // Ties happen (the grid's shared edges and vertices), and the trees differ in leaf
    // order: without the scene-index rule some of them would disagree.
    assert!(exact_ties > 1000, "{exact_ties} exact ties");
    assert!(orders.len() >= 4, "only {} distinct leaf orders", orders.len());
}

/// `all_hits` lists the same hits in the same order on every tree (ties by scene index).
#[test]
fn all_hits_do_not_depend_on_the_tree() {
    for (prims, rays) in scenes_and_scrambled() {
        let trees: Vec<Bvh> = variants().iter().map(|o| Bvh::build_with(prims.clone(), o)).collect();
        let mut st = TraversalStats::default();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for r in rays.iter().take(400) {
            trees[0].all_hits(r, f32::INFINITY, &mut st, &mut a);
            let a: Vec<_> = a.iter().map(|h| bits(&in_scene(&trees[0], Some(*h)))).collect();
            for t in &trees[1..] {
                t.all_hits(r, f32::INFINITY, &mut st, &mut b);
                let b: Vec<_> = b.iter().map(|h| bits(&in_scene(t, Some(*h)))).collect();
                assert_eq!(a, b);
            }
        }
    }
}

/// The SAH collapse's tree: every slot filled or empty as encoded, leaves within
/// `max_leaf_blocks` unless a binary leaf is bigger, nodes not deeper than the binary tree,
/// under 20% empty slots on a torus (and with `bvh-experiments` under half the greedy
/// collapse's); hits equal to brute force (in BVH order, `brute_closest`) with `t_max`
/// limits.
#[test]
fn sah_collapse_fills_slots_and_matches_brute_force() {
    let mut rng = crate::geometry::test_util::Rng(0x5a11);
    let (nu, nv) = (60, 40);
    let pos = |i: usize, j: usize| {
        let (u, v) = (std::f32::consts::TAU * (i % nu) as f32 / nu as f32, std::f32::consts::TAU * (j % nv) as f32 / nv as f32);
        let ring = 1.0 + 0.35 * v.cos();
        glam::Vec3::new(ring * u.cos(), 0.35 * v.sin(), ring * u.sin())
    };
    let mut torus = Vec::new();
    for i in 0..nu {
        for j in 0..nv {
            for p in [[pos(i, j), pos(i + 1, j), pos(i + 1, j + 1)], [pos(i, j), pos(i + 1, j + 1), pos(i, j + 1)]] {
                torus.push(Primitive { shape: crate::geometry::Shape::Triangle { p, uv: [glam::Vec2::ZERO; 3], two_sided: false }, material: 0 });
            }
        }
    }
    let empty_slots = |b: &Bvh| b.wide8().nodes.iter().flat_map(|n| n.refs).filter(|&r| r == REF_EMPTY).count();
    let base = BuildOptions { max_leaf: 8, ..BuildOptions::default() };
    #[cfg(feature = "bvh-experiments")]
    let greedy = Bvh::build_with(torus.clone(), &BuildOptions { collapse8: Collapse8::Greedy, ..base });
    for (max_leaf_blocks, collapse8) in [(2, sah(1.0, 0.5, 2)), (6, sah(1.0, 0.2, 6))] {
        let sah = Bvh::build_with(torus.clone(), &BuildOptions { collapse8, ..base });
        check_wide8(&sah);
        let slots = 8 * sah.wide8().nodes.len();
        assert!(empty_slots(&sah) * 100 < slots * 20, "{} of {slots} slots empty", empty_slots(&sah));
        #[cfg(feature = "bvh-experiments")]
        {
            // Same binary tree, same primitive order: only the 8-wide nodes differ.
            assert_eq!(sah.scene, greedy.scene);
            assert!(empty_slots(&sah) < empty_slots(&greedy) / 2, "{} vs greedy {}", empty_slots(&sah), empty_slots(&greedy));
        }
        let mut depth = 0;
        let mut stack = vec![(sah.wide8().root, 1usize)];
        while let Some((r, d)) = stack.pop() {
            let (i, kind) = decode(r);
            depth = depth.max(d);
            if kind == REF_INTERIOR {
                let n = &sah.wide8().nodes[i];
                assert!(n.refs.iter().filter(|&&r| r != REF_EMPTY).count() >= 2, "a node with fewer than two children");
                stack.extend(n.refs.iter().filter(|&&r| r != REF_EMPTY).map(|&r| (r, d + 1)));
            } else if kind != 0 {
                assert!(kind <= max_leaf_blocks.max(2), "leaf of {kind} blocks");
            }
        }
        assert!(depth <= sah.depth() && depth <= STACK_SIZE, "8-wide depth {depth}, binary {}", sah.depth());
        for bvh in [sah.clone().with_path(WidePath::Avx2x8), sah.with_path(WidePath::Sse4)] {
            let mut st = TraversalStats::default();
            for k in 0..2000 {
                let o = if k % 2 == 0 { rng.cube() * 1.4 } else { rng.unit() * 3.0 };
                let r = Ray::new(o, rng.unit());
                let t_max = if k % 3 == 0 { rng.range(0.0, 3.0) } else { f32::INFINITY };
                assert_eq!(bits(&bvh.closest_hit(&r, t_max, &mut st)), bits(&brute_closest(&bvh, &r, t_max)), "ray {k}");
                assert_eq!(bvh.any_hit(&r, t_max, &mut st), bvh.closest_hit(&r, t_max, &mut st).is_some());
            }
        }
    }
}

/// Degenerate inputs through the SAH collapse: empty scene, one primitive, everything at
/// one point (a leaf bigger than a reference's blocks is split over slots).
#[test]
fn sah_collapse_degenerate_scenes() {
    use crate::geometry::Shape;
    let opts = BuildOptions { collapse8: Collapse8::Sah(CollapseCosts::default()), ..BuildOptions::default() };
    let tri = |o: glam::Vec3| Primitive {
        shape: Shape::Triangle { p: [o, o + glam::Vec3::X, o + glam::Vec3::Y], uv: [glam::Vec2::ZERO; 3], two_sided: true },
        material: 0,
    };
    let empty = Bvh::build_with(Vec::new(), &opts);
    assert_eq!(empty.wide8().root, REF_EMPTY);
    let ray = Ray::new(glam::Vec3::new(0.25, 0.25, 1.0), glam::Vec3::NEG_Z);
    let mut st = TraversalStats::default();
    for n in [1usize, 9, 100] {
        let bvh = Bvh::build_with((0..n).map(|_| tri(glam::Vec3::ZERO)).collect(), &opts).with_path(WidePath::Avx2x8);
        check_wide8(&bvh);
        let h = bvh.closest_hit(&ray, f32::INFINITY, &mut st);
        assert_eq!(bits(&h), bits(&brute_closest(&bvh, &ray, f32::INFINITY)));
        // All `n` triangles tie: the first of the scene wins.
        assert_eq!(h.map(|h| bvh.scene_index(h.prim)), Some(0));
    }
}
