//! The checks every `photon_tree` and `gather` variant must pass (the enrolled suite in
//! `tests/conformance.rs` runs them on every registered variant): a tree's queries agree
//! with brute force on the distributions of [`synthetic`](super::synthetic), and prune;
//! a gather's photons are exactly those inside the disc its estimate divides by, and its
//! density estimate of uniformly lit photons is the irradiance they carry.
use glam::Vec3;

use super::synthetic::{self, Rng};
use super::{KnnHeap, MapPhoton, PhotonArray, PhotonFilter, PhotonTree, QueryStats, brute};

/// The distributions each tree is tested on, with a name for failure messages.
pub fn distributions() -> Vec<(&'static str, Vec<MapPhoton>)> {
    vec![
        ("uniform", synthetic::uniform(5000, 1)),
        ("clustered", synthetic::clustered(5000, 4, 2)),
        ("coincident", synthetic::coincident(10_000, Vec3::new(0.3, 0.3, 0.3))),
        ("line", synthetic::on_line(3000, 3)),
        ("plane", synthetic::on_plane(3000, 4)),
        ("surfaces", synthetic::on_surfaces(5000, 5)),
        ("empty", Vec::new()),
        ("single", synthetic::uniform(1, 6)),
    ]
}

/// Query points: photons themselves (r = 0 must find them), near them and at random.
fn queries(photons: &PhotonArray, rng: &mut Rng) -> Vec<Vec3> {
    let mut q = Vec::new();
    for i in 0..12 {
        if !photons.is_empty() {
            let p = photons.photon(rng.below(photons.len())).position();
            q.push(p);
            q.push(p + (rng.vec3() - 0.5) * 0.01 * (i as f32));
        }
        q.push(rng.vec3() * 1.2 - 0.1);
    }
    q
}

/// Radius queries return the same set as brute force, for radii from 0 up.
pub fn check_within(tree: &dyn PhotonTree, what: &str) {
    let photons = tree.photons();
    let mut rng = Rng::new(11);
    let mut stats = QueryStats::default();
    for q in queries(photons, &mut rng) {
        for r in [0.0f32, 1e-3, 0.01, 0.05, 0.2] {
            let r2 = r * r;
            let mut got = Vec::new();
            tree.for_each_within(q, r2, &mut stats, &mut |i, d2| got.push((i, d2)));
            got.sort_by_key(|&(i, _)| i);
            let want = brute::within(photons, q, r2);
            assert_eq!(got, want, "{}/{what}: within r={r} of {q}", tree.name());
        }
    }
}

/// kNN returns the same multiset of distances as brute force, for k from 1 past n,
/// with and without radius limit and filter.
pub fn check_knn(tree: &dyn PhotonTree, what: &str) {
    let photons = tree.photons();
    let mut rng = Rng::new(12);
    let mut heap = KnnHeap::new();
    let mut stats = QueryStats::default();
    let filters = [
        PhotonFilter::ALL,
        PhotonFilter::ALL.with_flags(MapPhoton::FLAG_SHADOW, MapPhoton::FLAG_SHADOW),
        PhotonFilter::ALL.with_normal(Vec3::Y, 0.7).with_light(1),
    ];
    for q in queries(photons, &mut rng) {
        for k in [1usize, 8, 50, photons.len() + 3] {
            for max_r2 in [0.0f32, 1e-4, 0.01, f32::INFINITY] {
                for filter in &filters {
                    tree.knn(q, k, max_r2, filter, &mut heap, &mut stats);
                    let mut got: Vec<f32> = heap.as_slice().iter().map(|n| n.dist2).collect();
                    got.sort_by(f32::total_cmp);
                    let want = brute::knn_dist2(photons, q, k, max_r2, filter);
                    assert_eq!(got, want, "{}/{what}: knn k={k} r2={max_r2} {filter:?} at {q}", tree.name());
                    for n in heap.as_slice() {
                        let p = photons.photon(n.index as usize);
                        assert!(filter.accepts(&p));
                        assert!(filter.accepts_payload(&photons.payloads()[n.index as usize]));
                        assert_eq!(p.position().distance_squared(q), n.dist2);
                    }
                }
            }
        }
    }
}

/// Both checks.
pub fn check_all(tree: &dyn PhotonTree, what: &str) {
    check_within(tree, what);
    check_knn(tree, what);
}

/// A small query on a big uniform tree must not test most photons (the tree prunes).
pub fn check_prunes(tree: &dyn PhotonTree) {
    let mut heap = KnnHeap::new();
    let mut stats = QueryStats::default();
    tree.knn(Vec3::splat(0.5), 8, f32::INFINITY, &PhotonFilter::ALL, &mut heap, &mut stats);
    let n = tree.photons().len() as u64;
    assert!(stats.photons_tested * 20 < n, "{}: tested {} of {n}", tree.name(), stats.photons_tested);
    let mut stats = QueryStats::default();
    tree.for_each_within(Vec3::splat(0.5), 1e-4, &mut stats, &mut |_, _| {});
    assert!(stats.photons_tested * 20 < n, "{}: tested {} of {n}", tree.name(), stats.photons_tested);
}

/// A gather method against brute force and against a known density, on a [`BruteTree`]
/// (so that no tree variant is involved):
/// - *the disc is honest*: every photon the gather returns passes the filter and lies
///   within the returned radius, and every accepted photon strictly inside that radius is
///   returned (the estimate Σ Φ / (π r²) counts what lies in its disc);
/// - *the density is right*: photons of equal power on a unit square, Φ = 1/n each
///   (irradiance E = 1), estimate E within 5 % on average over interior query points, so
///   a gather that returns nothing, or divides by the wrong disc, fails. (The k-nearest
///   estimate k / (π r_k²) is biased up by k / (k − 1), Silverman 1986 §5.2: k ≥ 21
///   passes.)
///
/// [`BruteTree`]: super::brute::BruteTree
pub fn check_gatherer(gatherer: &dyn crate::render::photon_maps::Gatherer, name: &str) {
    use super::GatherScratch;
    let n = 20_000usize;
    let mut rng = Rng::new(21);
    let photons: Vec<MapPhoton> = (0..n)
        .map(|i| {
            let p = Vec3::new(rng.f32(), rng.f32(), 0.0);
            MapPhoton::new(p, -Vec3::Z, Vec3::Z, Vec3::splat(1.0 / n as f32), if i % 7 == 0 { MapPhoton::FLAG_DIRECT } else { 0 }, (i % 3) as u16, 1)
        })
        .collect();
    let tree = super::brute::BruteTree::new(&photons);
    let density = n as f64; // photons per unit area
    let gatherer = gatherer.resolved(density);
    let mut scratch = GatherScratch::new();
    let mut stats = QueryStats::default();
    let filters = [PhotonFilter::ALL, PhotonFilter::ALL.with_normal(Vec3::Z, 0.7).with_flags(MapPhoton::FLAG_DIRECT, 0)];
    let (mut sum, mut count) = (0.0f64, 0usize);
    for _ in 0..400 {
        let q = Vec3::new(0.2 + 0.6 * rng.f32(), 0.2 + 0.6 * rng.f32(), 0.0);
        for (fi, filter) in filters.iter().enumerate() {
            let g = gatherer.gather(&tree, q, filter, &mut scratch, &mut stats);
            let arr = tree.photons();
            for nb in g.photons {
                let p = arr.photon(nb.index as usize);
                assert!(filter.accepts(&p), "gather `{name}`: returned a photon its filter rejects at {q}");
                assert!(nb.dist2 <= g.r2, "gather `{name}`: returned a photon at d² {} outside its disc r² {} at {q}", nb.dist2, g.r2);
            }
            let mut got: Vec<u32> = g.photons.iter().filter(|nb| nb.dist2 < g.r2).map(|nb| nb.index).collect();
            got.sort_unstable();
            let want: Vec<u32> =
                brute::within(arr, q, g.r2).into_iter().filter(|&(j, d2)| d2 < g.r2 && filter.accepts(&arr.photon(j as usize))).map(|(j, _)| j).collect();
            assert_eq!(
                got.len(),
                want.len(),
                "gather `{name}`: {} photons strictly inside its disc r² {} at {q}, brute force finds {}",
                got.len(),
                g.r2,
                want.len()
            );
            assert_eq!(got, want, "gather `{name}`: not the photons inside its disc at {q}");
            if fi == 0 {
                let e = if g.r2 > 0.0 {
                    g.photons.iter().map(|nb| arr.photon(nb.index as usize).power().x as f64).sum::<f64>() / (std::f64::consts::PI * g.r2 as f64)
                } else {
                    0.0
                };
                sum += e;
                count += 1;
            }
        }
    }
    let mean = sum / count.max(1) as f64;
    assert!((mean - 1.0).abs() < 0.05, "gather `{name}`: mean density estimate of irradiance 1 is {mean:.4}");
}
