//! Tests of session 5 (docs/bvh.md): the deferred triangle `Hit` of the 8-wide stream
//! (`tuning::DEFER_HIT`), the ray/output prefetch (`tuning::PREFETCH_IO`) and the 8-lane
//! leaf-pair test (`tuning::PAIR8`, `tri8`) give, bit for bit, the hits and the counters of
//! the session 4 paths and brute force's, on both paths, for single rays and streams.
use super::final_tests::{bits, brute_closest, scenes};
use super::*;
use crate::geometry::test_util::Rng;

/// Every tuning combination of this session against the session 4 one (`tuning::S4`) and
/// brute force: the same `Hit` bits (including exact ties and f64 tie-break lanes, which
/// `scenes` provides) and the same node and primitive-test counters; batches shorter than,
/// equal to and longer than `DEFER_BATCH`, with `t_max` limits that end rays early.
#[test]
fn session5_paths_match_session4_and_brute_force() {
    const V: [u32; 6] =
        [tuning::S4, tuning::S4 | tuning::DEFER_HIT, tuning::BEST, tuning::BEST | tuning::PAIR8, tuning::S4 | tuning::PAIR8, tuning::ALL & !tuning::QUANT8];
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
