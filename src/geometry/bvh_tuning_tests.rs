//! Tests of the `bvh-experiments` feature: every combination of the traversal refinements
//! of [`tuning`] (the lane-kept `Hit`, the quantised 8-wide nodes, the deferred `Hit` of
//! the 8-wide stream, the ray/output prefetch, the 8-lane leaf-pair test) gives, bit for
//! bit, the hits and counters of the default queries and of brute force, on both paths,
//! for single rays and streams.
use super::test_scenes::{bits, brute_closest, scenes};
use super::*;
use crate::geometry::test_util::{Rng, random_prim};
use glam::Vec3;

/// The BVH as built and forced to the 4-wide SSE path.
fn both_paths(prims: Vec<Primitive>) -> [Bvh; 2] {
    let bvh = Bvh::build(prims);
    [bvh.clone().with_path(WidePath::Avx2x8), bvh.with_path(WidePath::Sse4)]
}

/// The `Hit` built from the winning lane's kept result equals, bit for bit, the one built
/// by re-running the scalar test and brute force's, and the quantised nodes give the same
/// hits as the exact ones, on single rays and streams, on both paths.
#[test]
fn lane_hit_and_quantised_nodes_match_previous_paths() {
    // out[0]: lane hit + quantised nodes, [1]: neither (the scalar test re-run), [2]: lane
    // hit on exact nodes, [3]: quantised nodes with the re-run scalar test.
    const BOTH: u32 = tuning::BEST | tuning::QUANT8;
    const RERUN: u32 = tuning::BEST & !tuning::LANE_HIT;
    const LANE: u32 = tuning::BEST;
    const QUANT: u32 = RERUN | tuning::QUANT8;
    let (mut hits, mut ties) = (0, 0);
    for (prims, rays) in scenes() {
        for bvh in both_paths(prims) {
            for stream in [false, true] {
                let mut st = [TraversalStats::default(); 4];
                let mut out: [Vec<Option<Hit>>; 4] = Default::default();
                bvh.closest_hits_tuned::<BOTH>(&rays, f32::INFINITY, &mut st[0], &mut out[0], stream);
                bvh.closest_hits_tuned::<RERUN>(&rays, f32::INFINITY, &mut st[1], &mut out[1], stream);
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

/// Combinations of the stream refinements (the deferred triangle `Hit`, the ray/output
/// prefetch) and the 8-lane leaf-pair test against the single-ray refinements alone
/// (`tuning::SINGLE_RAY`) and brute force: the same `Hit` bits (including exact ties and f64 tie-break lanes, which
/// `scenes` provides) and the same node and primitive-test counters; batches shorter than,
/// equal to and longer than `DEFER_BATCH`, with `t_max` limits that end rays early.
#[test]
fn stream_refinements_and_leaf_pairs_match_brute_force() {
    const V: [u32; 6] = [
        tuning::SINGLE_RAY,
        tuning::SINGLE_RAY | tuning::DEFER_HIT,
        tuning::BEST,
        tuning::BEST | tuning::PAIR8,
        tuning::SINGLE_RAY | tuning::PAIR8,
        tuning::ALL & !tuning::QUANT8,
    ];
    let run = |bvh: &Bvh, v: usize, rays: &[Ray], t_max: f32, stream: bool, st: &mut TraversalStats, out: &mut Vec<Option<Hit>>| match v {
        0 => bvh.closest_hits_tuned::<{ V[0] }>(rays, t_max, st, out, stream),
        1 => bvh.closest_hits_tuned::<{ V[1] }>(rays, t_max, st, out, stream),
        2 => bvh.closest_hits_tuned::<{ V[2] }>(rays, t_max, st, out, stream),
        3 => bvh.closest_hits_tuned::<{ V[3] }>(rays, t_max, st, out, stream),
        4 => bvh.closest_hits_tuned::<{ V[4] }>(rays, t_max, st, out, stream),
        _ => bvh.closest_hits_tuned::<{ V[5] }>(rays, t_max, st, out, stream),
    };
    let mut rng = Rng(0x5e55);
    let (mut hits, mut cases) = (0, 0);
    for (prims, rays) in scenes() {
        let bvh = Bvh::build(prims);
        for bvh in [bvh.clone().with_path(WidePath::Avx2x8), bvh.with_path(WidePath::Sse4)] {
            for (batch, t_max) in
                [(rays.len(), f32::INFINITY), (DEFER_BATCH - 1, 6.0), (DEFER_BATCH, f32::INFINITY), (DEFER_BATCH + 1, 0.5), (33, -1.0), (0, 1.0)]
            {
                let start = rng.u() as usize % (rays.len() - batch.min(rays.len()) + 1);
                let rays = &rays[start..start + batch.min(rays.len())];
                let want: Vec<_> = rays.iter().map(|r| bits(&brute_closest(&bvh, r, t_max))).collect();
                let mut first: Option<(u64, u64)> = None;
                for stream in [false, true] {
                    for v in 0..V.len() {
                        let (mut st, mut out) = (TraversalStats::default(), Vec::new());
                        run(&bvh, v, rays, t_max, stream, &mut st, &mut out);
                        let got: Vec<_> = out.iter().map(bits).collect();
                        assert_eq!(got, want, "variant {v} stream {stream} batch {batch} path {:?}", bvh.path());
                        let counters = (st.nodes_visited, st.prim_tests);
                        assert_eq!(*first.get_or_insert(counters), counters, "variant {v} stream {stream} batch {batch}");
                        cases += 1;
                    }
                }
                hits += want.iter().filter(|h| h.is_some()).count();
            }
        }
    }
    assert!(hits > 4000 && cases > 200, "hits {hits} cases {cases}");
}
