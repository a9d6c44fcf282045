//! BVH tests: queries against brute force over all primitives, tree invariants, and the
//! degenerate inputs (empty scene, one primitive, everything at one point, huge
//! coordinates).
use super::*;
use crate::geometry::test_util::{Rng, random_prim};
use crate::geometry::{Shape, triangle::WatertightRay};
use glam::{Vec2, Vec3};

use super::test_scenes::brute_closest;

fn brute_all(bvh: &Bvh, ray: &Ray, t_max: f32) -> Vec<Hit> {
    let wt = WatertightRay::new(ray.o, ray.d);
    let mut out = Vec::new();
    for (i, p) in bvh.prims().iter().enumerate() {
        shapes::intersect_all(p, i as u32, ray, &wt, t_max, &mut out);
    }
    bvh.sort_hits(&mut out);
    out
}

/// Checks every node: children inside parents, leaves cover their primitives, each
/// primitive in exactly one leaf.
pub(super) fn check_tree(bvh: &Bvh) {
    let nodes = bvh.nodes();
    let mut seen = vec![0u32; bvh.prims().len()];
    let mut stack = vec![(0usize, 1usize)];
    let mut max_depth = 0;
    while let Some((i, depth)) = stack.pop() {
        max_depth = max_depth.max(depth);
        let n = &nodes[i];
        if n.n_prims > 0 {
            assert!(n.n_prims as usize <= crate::geometry::bvh_build::MAX_LEAF || n.n_prims as usize == bvh.prims().len());
            for k in n.offset as usize..(n.offset + n.n_prims as u32) as usize {
                seen[k] += 1;
                let b = shapes::bounds(&bvh.prims()[k].shape);
                assert!(n.bounds().union(&b) == n.bounds(), "leaf does not bound its prim");
            }
        } else {
            for c in [i + 1, n.offset as usize] {
                assert!(c > i && c < nodes.len());
                assert!(n.bounds().union(&nodes[c].bounds()) == n.bounds());
                stack.push((c, depth + 1));
            }
        }
    }
    assert_eq!(max_depth, bvh.depth());
    assert!(max_depth <= STACK_SIZE);
    let in_tree = bvh.in_tree;
    assert!(seen[..in_tree].iter().all(|&s| s == 1), "a primitive is not in exactly one leaf");
    assert!(seen[in_tree..].iter().all(|&s| s == 0));
}

/// The BVH on every traversal path: as built (8-wide AVX2 on a CPU that has it) and on the
/// 4-wide SSE fallback, forced.
fn on_both_paths(bvh: Bvh) -> [Bvh; 2] {
    let avx2 = WidePath::Avx2x8.supported();
    let default_path = if avx2 && std::env::var("PHOTONLAB_BVH").is_err() { WidePath::Avx2x8 } else { bvh.path() };
    assert_eq!(bvh.path(), default_path, "the build picks the 8-wide path where AVX2 exists");
    let sse = bvh.clone().with_path(WidePath::Sse4);
    assert_eq!(sse.path(), WidePath::Sse4);
    [bvh.with_path(WidePath::Avx2x8), sse]
}

fn random_scene(rng: &mut Rng, n: usize) -> Vec<Primitive> {
    (0..n)
        .map(|i| {
            let c = rng.cube() * 10.0;
            let size = 10f32.powf(rng.range(-1.0, 0.3));
            random_prim(rng, i, c, size)
        })
        .collect()
}

#[test]
fn queries_match_brute_force_on_random_scenes() {
    let mut rng = Rng(0x5eed);
    let mut hits = 0;
    let mut multi = 0;
    let mut out = Vec::new();
    let mut stats = TraversalStats::default();
    for scene in 0..4 {
        let n = [1, 7, 300, 2500][scene];
        let built = Bvh::build(random_scene(&mut rng, n));
        check_tree(&built);
        check_wide8(&built);
        let paths = on_both_paths(built);
        for k in 0..3000 {
            let bvh = &paths[k % 2];
            let o = rng.cube() * 12.0;
            let ray = Ray::new(o, rng.unit());
            let t_max = if rng.f() < 0.3 { rng.range(0.0, 20.0) } else { f32::INFINITY };
            let got = bvh.closest_hit(&ray, t_max, &mut stats);
            assert_eq!(got, brute_closest(&paths[0], &ray, t_max), "closest, scene {scene}");
            assert_eq!(bvh.any_hit(&ray, t_max, &mut stats), got.is_some(), "any");
            bvh.all_hits(&ray, t_max, &mut stats, &mut out);
            assert_eq!(out, brute_all(&paths[0], &ray, t_max), "all hits");
            if let Some(h) = got {
                assert_eq!(out.first().map(|f| f.t), Some(h.t));
                hits += 1;
            }
            multi += (out.len() > 1) as usize;
        }
    }
    assert!(stats.nodes_visited > 0 && stats.prim_tests > 0);
    assert!(hits > 1200 && multi > 600, "hits {hits} multi {multi}");
}

#[test]
fn closed_mesh_is_watertight_and_one_sided() {
    // An outward-facing one-sided octahedron: rays from inside see nothing (all faces
    // back-facing), rays from outside aimed at it always hit the front.
    let v = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
    let mut prims = Vec::new();
    for (a, b, c) in [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)] {
        let p = [v[a], v[b], v[c]];
        let mut tri = [p[0], p[1], p[2]];
        if shapes::triangle_normal(&p).dot(p[0] + p[1] + p[2]) < 0.0 {
            tri.swap(1, 2);
        }
        prims.push(Primitive { shape: Shape::Triangle { p: tri, uv: [Vec2::ZERO; 3], two_sided: false }, material: 0 });
    }
    let paths = on_both_paths(Bvh::build(prims));
    let mut rng = Rng(8);
    let mut st = TraversalStats::default();
    for k in 0..10000 {
        let bvh = &paths[k % 2];
        let inside = Ray::new(rng.cube() * 0.3, rng.unit());
        assert!(bvh.closest_hit(&inside, f32::INFINITY, &mut st).is_none());
        let o = rng.unit() * 5.0;
        let target = rng.cube() * 0.3;
        let h = bvh.closest_hit(&Ray::new(o, (target - o).normalize()), f32::INFINITY, &mut st);
        assert!(h.is_some_and(|h| h.front), "ray slipped into the mesh");
    }
}

#[test]
fn empty_and_single_scenes() {
    let mut st = TraversalStats::default();
    let ray = Ray::new(Vec3::ZERO, Vec3::Z);
    for empty in on_both_paths(Bvh::build(Vec::new())) {
        assert!(empty.bounds().is_empty() && empty.node_count() == 0);
        assert!(empty.closest_hit(&ray, f32::INFINITY, &mut st).is_none());
        assert!(!empty.any_hit(&ray, f32::INFINITY, &mut st));
        let mut out = vec![];
        empty.all_hits(&ray, f32::INFINITY, &mut st, &mut out);
        assert!(out.is_empty());
    }

    for one in on_both_paths(Bvh::build(vec![Primitive { shape: Shape::Sphere { center: Vec3::Z * 3.0, radius: 1.0 }, material: 4 }])) {
        let mut out = vec![];
        assert_eq!(one.node_count(), 1);
        let h = one.closest_hit(&ray, f32::INFINITY, &mut st).map(|h| (h.t, h.material, h.front));
        assert_eq!(h, Some((2.0, 4, true)));
        one.all_hits(&ray, f32::INFINITY, &mut st, &mut out);
        assert_eq!(out.iter().map(|h| (h.t, h.front)).collect::<Vec<_>>(), vec![(2.0, true), (4.0, false)]);
        assert!(!one.any_hit(&ray, 2.0, &mut st));
        assert!(one.memory_bytes() >= 32);
    }

    // Only degenerate primitives: kept in prims, never hit.
    let dead = Primitive { shape: Shape::Sphere { center: Vec3::Z, radius: 0.0 }, material: 0 };
    for d in on_both_paths(Bvh::build(vec![dead; 3])) {
        assert_eq!(d.prims().len(), 3);
        assert!(d.closest_hit(&ray, f32::INFINITY, &mut st).is_none() && d.bounds().is_empty());
    }
}

#[test]
fn coincident_primitives_and_huge_coordinates() {
    let mut st = TraversalStats::default();
    // 1000 identical spheres: no SAH split exists, the median fallback must still bound
    // the leaves and the depth.
    let s = Primitive { shape: Shape::Sphere { center: Vec3::new(1.0, 2.0, 3.0), radius: 0.5 }, material: 0 };
    let built = Bvh::build(vec![s; 1000]);
    check_tree(&built);
    check_wide8(&built);
    for bvh in on_both_paths(built) {
        let ray = Ray::new(Vec3::new(1.0, 2.0, -10.0), Vec3::Z);
        // All tie: the first in scene order wins (whatever its place in the leaf order).
        assert_eq!(bvh.closest_hit(&ray, f32::INFINITY, &mut st).map(|h| (h.t, bvh.scene_index(h.prim))), Some((12.5, 0)));
        let mut out = vec![];
        bvh.all_hits(&ray, f32::INFINITY, &mut st, &mut out);
        assert_eq!(out.len(), 2000);
    }

    // Huge coordinates: centroids and SAH areas must not overflow to NaN.
    let mut rng = Rng(21);
    let big = 1e37f32;
    let prims: Vec<Primitive> = (0..500).map(|i| random_prim(&mut rng, i, Vec3::ZERO, 1.0)).collect();
    let prims: Vec<Primitive> = prims
        .into_iter()
        .enumerate()
        .map(|(i, p)| {
            let off = rng.cube() * big * 2.0;
            let shape = match p.shape {
                Shape::Triangle { p, uv, two_sided } => Shape::Triangle { p: p.map(|v| v * big * 0.1 + off), uv, two_sided },
                _ => Shape::Sphere { center: off, radius: big * 0.05 * (1 + i % 3) as f32 },
            };
            Primitive { shape, material: 0 }
        })
        .collect();
    let built = Bvh::build(prims);
    check_tree(&built);
    check_wide8(&built);
    let paths = on_both_paths(built);
    for k in 0..1000 {
        let bvh = &paths[k % 2];
        let ray = Ray::new(rng.cube() * big, rng.unit());
        let got = bvh.closest_hit(&ray, f32::INFINITY, &mut st);
        assert_eq!(got, brute_closest(&bvh, &ray, f32::INFINITY));
        if let Some(h) = got {
            assert!(h.p.is_finite() && h.ng.is_finite());
        }
    }
}

/// Axis-aligned geometry hit by axis-aligned rays lying in node bounding planes (the
/// `0 · ∞` case of the slab test): a Cornell-box-like set of quads.
#[test]
fn axis_aligned_rays_in_box_planes() {
    let mut prims = Vec::new();
    let quad = |a: Vec3, b: Vec3, c: Vec3, d: Vec3, prims: &mut Vec<Primitive>| {
        for t in [[a, b, c], [a, c, d]] {
            prims.push(Primitive { shape: Shape::Triangle { p: t, uv: [Vec2::ZERO; 3], two_sided: true }, material: 0 });
        }
    };
    for i in 0..20 {
        let x = i as f32 * 0.1;
        quad(Vec3::new(x, 0.0, 0.0), Vec3::new(x + 0.1, 0.0, 0.0), Vec3::new(x + 0.1, 0.0, 1.0), Vec3::new(x, 0.0, 1.0), &mut prims);
    }
    let mut st = TraversalStats::default();
    for bvh in on_both_paths(Bvh::build(prims)) {
        for i in 0..=40 {
            let x = i as f32 * 0.05;
            // Straight down onto the floor strip, origins exactly on node boundary planes.
            for o in [Vec3::new(x, 1.0, 0.5), Vec3::new(x, 1.0, 0.0), Vec3::new(x, 1.0, 1.0)] {
                let ray = Ray::new(o, Vec3::NEG_Y);
                let got = bvh.closest_hit(&ray, f32::INFINITY, &mut st);
                assert_eq!(got, brute_closest(&bvh, &ray, f32::INFINITY), "o={o}");
                assert!(got.is_some(), "missed the floor at {o}");
            }
        }
    }
}

#[test]
fn build_is_deterministic_and_parallel_safe() {
    let mut rng = Rng(1);
    let prims = random_scene(&mut rng, 20000);
    let a = Bvh::build(prims.clone());
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    let b = pool.install(|| Bvh::build(prims));
    assert_eq!(a.nodes(), b.nodes());
    assert_eq!(a.prims(), b.prims());
    check_tree(&a);
}

/// The wide tree: every in-tree primitive in exactly one block lane with its own vertices,
/// parents before children, every child box inside the parent's box, depth within the
/// stack bound.
fn check_wide(bvh: &Bvh) {
    use crate::geometry::bvh4::INTERIOR;
    let w = bvh.wide();
    let mut seen = vec![0u32; bvh.in_tree()];
    let mut check_leaf = |first: u32, count: u32, bounds: Aabb| {
        for b in &w.blocks[first as usize..(first + count) as usize] {
            assert!(b.lanes >= 1 && b.lanes <= 4);
            for l in 0..b.lanes as usize {
                let i = b.first as usize + l;
                seen[i] += 1;
                let pb = shapes::bounds(&bvh.prims()[i].shape);
                assert!(bounds.union(&pb) == bounds, "leaf box does not bound its prim");
                match bvh.prims()[i].shape {
                    Shape::Triangle { p, two_sided, .. } => {
                        assert_eq!(b.triangle(l), p);
                        assert_eq!((b.tri_mask >> l & 1, b.two_sided >> l & 1), (1, two_sided as u32));
                    }
                    _ => assert_eq!(b.other_mask() >> l & 1, 1),
                }
            }
        }
    };
    match w.root {
        (_, 0) => assert_eq!(bvh.in_tree(), 0),
        (first, count) if count != INTERIOR => check_leaf(first, count, bvh.bounds()),
        _ => {
            let mut stack = vec![(0usize, bvh.bounds(), 1usize)];
            while let Some((i, parent, depth)) = stack.pop() {
                assert!(depth <= STACK_SIZE);
                let n = &w.nodes[i];
                for slot in 0..4 {
                    let b = n.bounds(slot);
                    if b.is_empty() {
                        assert_eq!(n.count[slot], 0, "empty slot with content");
                        continue;
                    }
                    assert!(parent.union(&b) == parent, "child box outside parent");
                    if n.count[slot] == INTERIOR {
                        assert!(n.child[slot] as usize > i);
                        stack.push((n.child[slot] as usize, b, depth + 1));
                    } else {
                        check_leaf(n.child[slot], n.count[slot], b);
                    }
                }
            }
        }
    }
    assert!(seen.iter().all(|&s| s == 1), "a primitive is not in exactly one block lane");
}

#[test]
fn wide_tree_covers_every_primitive_once() {
    let mut rng = Rng(0x4444);
    for n in [1, 2, 5, 9, 300, 5000] {
        let bvh = Bvh::build(random_scene(&mut rng, n));
        check_tree(&bvh);
        check_wide(&bvh);
        check_wide8(&bvh);
        assert!(bvh.wide().nodes.len() <= bvh.node_count() / 2 + 1);
        assert!(bvh.wide8().nodes.len() <= bvh.wide().nodes.len());
    }
}

/// The 8-wide tree: every in-tree primitive in exactly one lane of the blocks its leaves
/// reference, parents before children, every child box inside the parent's box, empty
/// slots empty, depth within the stack bound.
pub(super) fn check_wide8(bvh: &Bvh) {
    use crate::geometry::bvh8::{REF_EMPTY, REF_INTERIOR, decode};
    let (w, blocks) = (bvh.wide8(), &bvh.wide().blocks);
    let mut seen = vec![0u32; bvh.in_tree()];
    let mut check_leaf = |first: usize, count: usize, bounds: Aabb| {
        for b in &blocks[first..first + count] {
            assert!(b.lanes >= 1 && b.lanes <= 4);
            for l in 0..b.lanes as usize {
                let i = b.first as usize + l;
                seen[i] += 1;
                let pb = shapes::bounds(&bvh.prims()[i].shape);
                assert!(bounds.union(&pb) == bounds, "8-wide leaf box does not bound its prim");
                if let Shape::Triangle { p, .. } = bvh.prims()[i].shape {
                    assert_eq!(b.triangle(l), p);
                }
            }
        }
    };
    let mut stack = vec![(w.root, bvh.bounds(), 1usize, 0usize)];
    while let Some((r, parent, depth, parent_index)) = stack.pop() {
        assert!(depth <= STACK_SIZE);
        let (i, kind) = decode(r);
        match kind {
            0 => assert!(r == REF_EMPTY && bvh.in_tree() == 0),
            REF_INTERIOR => {
                assert!(depth == 1 || i > parent_index, "child node before its parent");
                let n = &w.nodes[i];
                for slot in 0..8 {
                    let b = n.bounds(slot);
                    if b.is_empty() {
                        assert_eq!(n.refs[slot], REF_EMPTY, "empty slot with content");
                        continue;
                    }
                    assert!(parent.union(&b) == parent, "8-wide child box outside parent");
                    stack.push((n.refs[slot], b, depth + 1, i));
                }
            }
            k => check_leaf(i, k as usize, parent),
        }
    }
    assert!(seen.iter().all(|&s| s == 1), "a primitive is not in exactly one lane of the 8-wide tree");
}

/// Both wide traversals find brute force's closest hit on a tessellated sphere (a closed
/// mesh, many rays through shared edges), and the 8-wide tree visits fewer nodes than the
/// 4-wide one (with `bvh-experiments`: the binary traversal finds the same distances and
/// visits more nodes than either).
#[test]
fn wide_traversals_agree_on_a_closed_mesh() {
    let (nu, nv) = (40, 20);
    let pos = |i: usize, j: usize| {
        let (u, v) = (std::f32::consts::TAU * (i % nu) as f32 / nu as f32, std::f32::consts::PI * j as f32 / nv as f32);
        Vec3::new(u.cos() * v.sin(), v.cos(), u.sin() * v.sin())
    };
    let mut prims = Vec::new();
    for i in 0..nu {
        for j in 0..nv {
            for p in [[pos(i, j), pos(i + 1, j), pos(i + 1, j + 1)], [pos(i, j), pos(i + 1, j + 1), pos(i, j + 1)]] {
                prims.push(Primitive { shape: Shape::Triangle { p, uv: [Vec2::ZERO; 3], two_sided: true }, material: 0 });
            }
        }
    }
    let built = Bvh::build(prims);
    check_wide(&built);
    check_wide8(&built);
    let paths = on_both_paths(built);
    #[cfg(feature = "bvh-experiments")]
    let bin = paths[1].binary_reference();
    let (mut st8, mut st4) = (TraversalStats::default(), TraversalStats::default());
    for (p, bvh) in paths.iter().enumerate() {
        let mut rng = Rng(31);
        let mut st = TraversalStats::default();
        #[cfg(feature = "bvh-experiments")]
        let mut st_bin = TraversalStats::default();
        for k in 0..4000 {
            let o = if k % 2 == 0 { rng.cube() * 0.5 } else { rng.unit() * 3.0 };
            let ray = Ray::new(o, if k % 2 == 0 { rng.unit() } else { (rng.cube() * 0.5 - o).normalize() });
            let wide = bvh.closest_hit(&ray, f32::INFINITY, &mut st);
            #[cfg(feature = "bvh-experiments")]
            {
                let binary = bin.closest_hit(&ray, f32::INFINITY, &mut st_bin);
                assert_eq!(wide.map(|h| h.t.to_bits()), binary.map(|b| b.0.to_bits()), "ray {k}");
            }
            // A closed two-sided mesh: every ray from inside, or aimed inside, hits it.
            assert!(wide.is_some(), "ray {k} leaked through the mesh");
            assert_eq!(wide, brute_closest(bvh, &ray, f32::INFINITY));
        }
        // The wide tree visits fewer nodes (each of them a 4- or 8-box test).
        #[cfg(feature = "bvh-experiments")]
        assert!(st.nodes_visited < st_bin.nodes_visited, "{} vs {}", st.nodes_visited, st_bin.nodes_visited);
        if p == 0 { st8 = st } else { st4 = st }
    }
    // Same rays: the 8-wide tree visits fewer nodes than the 4-wide one.
    if paths[0].path() == WidePath::Avx2x8 {
        assert!(st8.nodes_visited < st4.nodes_visited, "{} vs {}", st8.nodes_visited, st4.nodes_visited);
    } else {
        eprintln!("wide_traversals_agree_on_a_closed_mesh: no AVX2 on this CPU, the 8-wide node count is not compared");
    }
}

/// Rays straight down onto a grid of two-sided triangles, through shared vertices and
/// edges: several triangles are hit at exactly the same `t`, and the BVH must return the
/// same one (the lowest index) as brute force, whatever order it visits leaves in; and no
/// ray falls through the grid.
#[test]
fn ties_go_to_the_lowest_primitive_like_brute_force() {
    let mut prims = Vec::new();
    let n = 24;
    for i in 0..n {
        for j in 0..n {
            let v = |a: usize, b: usize| Vec3::new(a as f32 * 0.25, 0.0, b as f32 * 0.25);
            let (a, b, c, d) = (v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1));
            for p in [[a, b, c], [a, c, d]] {
                prims.push(Primitive { shape: Shape::Triangle { p, uv: [Vec2::ZERO; 3], two_sided: true }, material: 0 });
            }
        }
    }
    let mut st = TraversalStats::default();
    let mut ties = 0;
    for bvh in on_both_paths(Bvh::build(prims)) {
        for i in 0..=4 * n {
            for j in (0..=4 * n).step_by(3) {
                let o = Vec3::new(i as f32 * 0.0625, 2.0, j as f32 * 0.0625);
                let ray = Ray::new(o, Vec3::NEG_Y);
                let got = bvh.closest_hit(&ray, f32::INFINITY, &mut st);
                assert!(got.is_some(), "fell through at {o}");
                assert_eq!(got, brute_closest(&bvh, &ray, f32::INFINITY), "o={o}");
                let mut all = vec![];
                bvh.all_hits(&ray, f32::INFINITY, &mut st, &mut all);
                ties += (all.len() > 1) as usize;
            }
        }
    }
    assert!(ties > 200, "too few ties to test anything: {ties}");
}

/// The interleaved ray stream returns exactly the hits (and counters) of one `closest_hit`
/// per ray, and brute force's, on random scenes of every shape kind, for batches shorter
/// and longer than the stream width, with limits that end some rays before they start.
#[test]
fn stream_matches_single_rays_and_brute_force() {
    let mut rng = Rng(0x57e4);
    let mut out = Vec::new();
    let mut hits = 0;
    for (scene, &n) in [0usize, 1, 40, 2500].iter().enumerate() {
        for bvh in on_both_paths(Bvh::build(random_scene(&mut rng, n))) {
            for (j, batch) in [0usize, 1, 3, STREAM_WIDTH, 1000, 1001].into_iter().enumerate() {
                let rays: Vec<Ray> = (0..batch).map(|_| Ray::new(rng.cube() * 12.0, rng.unit())).collect();
                let t_max = [f32::INFINITY, 6.0, 0.0, -1.0, f32::INFINITY, 6.0][j];
                let (mut st1, mut st2) = (TraversalStats::default(), TraversalStats::default());
                let single: Vec<Option<Hit>> = rays.iter().map(|r| bvh.closest_hit(r, t_max, &mut st1)).collect();
                bvh.closest_hits(&rays, t_max, &mut st2, &mut out);
                assert_eq!(out, single, "scene {scene} batch {batch}");
                assert_eq!((st1.nodes_visited, st1.prim_tests), (st2.nodes_visited, st2.prim_tests), "scene {scene} batch {batch}");
                // The other prefetch policy of the 8-wide walk (bench rows wide8pf, stream8pf).
                #[cfg(feature = "bvh-experiments")]
                for stream in [false, true] {
                    let (mut st3, mut other) = (TraversalStats::default(), Vec::new());
                    bvh.closest_hits_other_prefetch(&rays, t_max, &mut st3, &mut other, stream);
                    assert_eq!(other, single, "scene {scene} batch {batch} stream {stream}");
                    assert_eq!(st3.nodes_visited, st1.nodes_visited);
                }
                for (r, h) in rays.iter().zip(&out) {
                    assert_eq!(*h, brute_closest(&bvh, r, t_max));
                    hits += h.is_some() as usize;
                }
            }
        }
    }
    assert!(hits > 200, "hits {hits}");
}
