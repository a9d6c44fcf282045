//! Precomputed radiance photons (Christensen 1999, "Faster Photon Map Global
//! Illumination", JGT 4(3)).
//!
//! A final gather reads the global map wherever each gather ray lands: with N gather
//! rays per pixel that is N full k-nearest density estimates per pixel, most of them on
//! nearly the same few points of a wall. Christensen estimates the irradiance once, at a
//! fraction of the photon positions (his §2: "every fourth photon" is typical; here a
//! parameter), stores it with the photon's normal, and answers a gather-ray lookup with
//! the *nearest* precomputed point whose normal agrees (his §3): one k = 1 query in a
//! tree of N/8 points instead of a k = 50 query in a tree of N photons. The estimate is
//! piecewise constant over the Voronoi cells of the entries, which a final gather
//! averages away (the cells are seen only through many gather rays).
//!
//! The entries keep irradiance, not radiance: the diffuse albedo is applied at lookup
//! (L = ρ/π · E), so a textured floor keeps its texture at the gather hit.
//!
//! Flow: the cache stage's `radiance_photons` variant picks the entries' positions
//! (spawning [`CacheEntry`] entities); [`build_radiance_cache`] runs in the photon-tree
//! stage right after the global tree exists, estimates each entry's irradiance with the
//! run's gather, builds compact trees over them with the run's tree builder (a
//! [`MapPhoton`] whose `power` holds the irradiance) and puts the result in
//! [`PhotonMaps::radiance`], which [`PhotonLookup::global`](super::photon_lookup::PhotonLookup::global) consults first.
use super::photon_maps::{GatherRes, Kernel, PhotonMaps, TreeBuilder, flags, radiance_estimate};
use crate::ecs::{CacheEntry, Counters, MemoryUsage, Notes, RayCounters};
use crate::photon_map::{KnnHeap, MapPhoton, NearestHint, PhotonFilter, PhotonTree, QueryStats};
use bevy_ecs::prelude::*;
use glam::Vec3;
use rayon::prelude::*;
use std::f32::consts::{FRAC_1_PI, PI};
use std::sync::Arc;
use std::time::Instant;

/// What the `radiance_photons` variant asks the photon-tree stage to precompute.
#[derive(Resource, Clone, Debug)]
pub struct RadianceCacheRequest {
    /// Density-estimation kernel of the precomputed irradiance.
    pub kernel: Kernel,
    /// Largest distance from a lookup to its entry; farther lookups fall back to the
    /// full density estimate.
    pub lookup_radius: f32,
    /// Minimum cosine between the lookup normal and the entry's normal.
    pub min_cos: f32,
    /// Also precompute the indirect-only irradiance (for shaders that read the global
    /// map without its direct photons).
    pub indirect_entries: bool,
}

/// The precomputed entries, ready for shading.
pub struct RadianceCache {
    /// Entries whose irradiance counts every global photon (direct ones included).
    /// `None` when the shading variant never reads the full value and the indirect-only
    /// entries are made (see [`ShaderReads`](crate::ecs::ShaderReads)).
    pub all: Option<Arc<dyn PhotonTree>>,
    /// Entries whose irradiance counts indirect photons only; `None` when not asked for,
    /// or when the global map holds no direct photons (then it would equal `all`).
    pub indirect: Option<Arc<dyn PhotonTree>>,
    /// Does the global map hold direct photons? If so and `indirect` is `None`, an
    /// indirect-only lookup is not answered from `all` (it would count direct light
    /// twice) but left to the full estimate.
    pub has_direct: bool,
    /// The indirect-only entries also count the global map's specular-path (caustic)
    /// photons: made when no caustic map exists, so one lookup answers both first-hit
    /// terms ([`super::photon_lookup::PhotonLookup::first_hit`]).
    pub indirect_has_caustics: bool,
    pub max_r2: f32,
    pub min_cos: f32,
    /// Distinguishes this cache's trees in a thread's [`NearestHint`] (unique per cache
    /// in the process, so a hint never outlives its trees' meaning).
    pub id: u64,
}

/// Ids of radiance caches, for [`RadianceCache::id`] (0 is never issued).
static NEXT_CACHE_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

/// A fresh [`RadianceCache::id`].
pub fn next_cache_id() -> u64 {
    NEXT_CACHE_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

impl RadianceCache {
    /// Bytes of the entry trees (entries + nodes).
    pub fn memory_bytes(&self) -> usize {
        self.all.as_ref().map_or(0, |t| t.memory_bytes()) + self.indirect.as_ref().map_or(0, |t| t.memory_bytes())
    }

    /// Entries per tree.
    pub fn len(&self) -> usize {
        self.all.as_ref().or(self.indirect.as_ref()).map_or(0, |t| t.photons().len())
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Reflected diffuse radiance ρ/π · E at `p` (normal `n`, facing the viewer) from the
    /// nearest entry with a compatible normal (Christensen 1999, §3); `None` when no
    /// entry lies within the lookup radius (the caller then estimates in full).
    /// `with_direct = false` reads the indirect-only irradiance.
    pub fn radiance(&self, p: Vec3, n: Vec3, kd: Vec3, with_direct: bool, heap: &mut KnnHeap, c: &mut RayCounters) -> Option<Vec3> {
        self.radiance_hinted(p, n, kd, with_direct, heap, None, c)
    }

    /// [`Self::radiance`] for a run of nearby lookups (the pixels of a row): with a
    /// `hint`, the previous lookup's entry is returned without a tree query whenever it
    /// is certainly the nearest again ([`NearestHint`]; the same entry the query would
    /// find), and a query that has to run finds the two nearest entries to renew the
    /// hint.
    #[allow(clippy::too_many_arguments)]
    pub fn radiance_hinted(
        &self,
        p: Vec3,
        n: Vec3,
        kd: Vec3,
        with_direct: bool,
        heap: &mut KnnHeap,
        hint: Option<&mut NearestHint>,
        c: &mut RayCounters,
    ) -> Option<Vec3> {
        if kd.max_element() <= 0.0 {
            return Some(Vec3::ZERO);
        }
        let (tree, which) = match (with_direct, &self.indirect) {
            (true, _) => (self.all.as_ref()?, 1),
            (false, Some(t)) => (t, 2),
            (false, None) if !self.has_direct => (self.all.as_ref()?, 1),
            (false, None) => return None,
        };
        let key = self.id * 4 + which;
        c.gather_queries += 1;
        if let Some(i) = hint.as_deref().and_then(|h| h.reuse(key, p, n, self.max_r2)) {
            return Some(kd * FRAC_1_PI * tree.photons().get(i as usize)?.power());
        }
        let filter = PhotonFilter::ALL.with_normal(n, self.min_cos);
        let mut st = QueryStats::default();
        tree.knn(p, if hint.is_some() { 2 } else { 1 }, self.max_r2, &filter, heap, &mut st);
        c.tree_nodes_visited += st.nodes_visited;
        c.photons_tested += st.photons_tested;
        let found = heap.as_slice();
        let nb = *found.iter().min_by(|a, b| a.dist2.total_cmp(&b.dist2))?;
        let e = tree.photons().get(nb.index as usize)?;
        if let Some(h) = hint {
            let second = found.iter().filter(|x| x.index != nb.index).map(|x| x.dist2).fold(f32::INFINITY, f32::min);
            let d2 = if second.is_finite() { second.sqrt() } else { self.max_r2.sqrt() };
            *h = NearestHint { key, q: p, n, index: nb.index, at: e.position(), d2 };
        }
        Some(kd * FRAC_1_PI * e.power())
    }
}

/// Irradiance E = Σ Φ w / (c π r²) at `p` from the global map (the density estimate of
/// Jensen 2001, Eq. 7.6, without the BRDF): `radiance_estimate` with ρ = π.
fn irradiance(tree: &dyn PhotonTree, res: &GatherRes, p: Vec3, n: Vec3, base: PhotonFilter, kernel: Kernel, c: &mut RayCounters) -> Vec3 {
    thread_local!(static SCRATCH: std::cell::RefCell<crate::photon_map::GatherScratch> = Default::default());
    SCRATCH.with(|s| radiance_estimate(tree, res.0.as_ref(), p, n, Vec3::splat(PI), base, kernel, &mut s.borrow_mut(), c))
}

/// The global map's photons without the `left_out` flags, for a tree of their own; `None`
/// when no photon carries one (direct photons not stored, caustic paths folded in): the
/// subset is then the whole map, whose tree already exists.
fn indirect_subset(global: &dyn PhotonTree, left_out: u8) -> Option<Vec<MapPhoton>> {
    let photons = global.photons();
    photons.iter().any(|p| p.flags() & left_out != 0).then(|| photons.iter().filter(|p| p.flags() & left_out == 0).collect())
}

/// The photon-tree stage's second system (after `build_photon_maps`): turns the
/// [`CacheEntry`] positions the cache stage chose into a [`RadianceCache`]. Does nothing
/// unless the `radiance_photons` variant asked for it.
pub fn build_radiance_cache(world: &mut World) {
    let Some(req) = world.get_resource::<RadianceCacheRequest>().cloned() else { return };
    let t0 = Instant::now();
    let mut q = world.query::<(Entity, &CacheEntry)>();
    let (ents, mut entries): (Vec<Entity>, Vec<CacheEntry>) = q.iter(world).map(|(e, c)| (e, *c)).unzip();
    for e in ents {
        world.despawn(e);
    }
    let global = world.get_resource::<PhotonMaps>().and_then(|m| m.global.clone());
    let gather = world.get_resource::<GatherRes>().cloned();
    let builder = world.get_resource::<TreeBuilder>().cloned();
    let (Some(global), Some(gather), Some(builder)) = (global, gather, builder) else {
        world.resource_mut::<Notes>().0.push("radiance_photons: no global map or no gather method, so no radiance photons were made".into());
        return;
    };
    // The first-hit value leaves out what shadow rays and the caustic estimate give
    // (direct and specular-path photons), as `PhotonLookup::global` does.
    let has_direct = global.photons().iter().any(|p| p.has(flags::DIRECT) || p.has(flags::CAUSTIC));
    // The indirect-only estimate is costly where direct photons dominate (the kNN must
    // skip them all to find k indirect ones: on the open ring scene it tested 30x more
    // photons than the full one), so it is made only when asked for.
    let indirect_too = has_direct && req.indirect_entries;
    // Without a caustic map the caustic term comes from the global map's specular-path
    // photons, by a k-nearest estimate at every shading point. Why fold them into the
    // indirect entries instead: the same photons then cost one nearest-entry lookup
    // (Christensen's argument, applied to the L S+ D photons the global map stores at its
    // own density; the Cornell box's mirror-sphere caustic is as smooth as its indirect
    // light). A scene with a sharp caustic keeps its caustic map (`caustic_count` > 0).
    let caustic_map = world.get_resource::<PhotonMaps>().is_some_and(|m| m.caustic.is_some());
    let has_caustic_paths = world.get_resource::<PhotonMaps>().is_some_and(|m| m.global_has_caustic_paths);
    let indirect_has_caustics = indirect_too && !caustic_map && has_caustic_paths;
    let left_out = if indirect_has_caustics { flags::DIRECT } else { flags::DIRECT | flags::CAUSTIC };
    let indirect_only = PhotonFilter::ALL.with_flags(left_out, 0);
    // With indirect-only entries made, the full ones are needed only if the shading
    // variant reads full global-map values (final-gather hits); `photon_direct_vis`
    // reads first-hit values alone, so half the precompute would be thrown away.
    let full_too = !indirect_too || world.get_resource::<crate::ecs::ShaderReads>().is_none_or(|r| !r.0.global_first_hit_only);
    let density = world.get_resource::<PhotonMaps>().map_or(0.0, |m| m.global_density);
    let gather = GatherRes(gather.0.resolved(density));
    let kernel = req.kernel;
    // The indirect-only estimates search a tree of the indirect photons alone. Why: on
    // the filtered full map the kNN had to test and skip every direct photon near the
    // entry to find k indirect ones (most of a closed scene's stored photons are direct:
    // the Cornell box at the seed's settings tested ~200 photons per indirect estimate).
    // The same photons pass the same filter, so each estimate has the same k nearest
    // photons and radius; only the order of the sum over them may differ (last bits).
    let indirect_tree: Option<Arc<dyn PhotonTree>> = indirect_too.then(|| indirect_subset(global.as_ref(), left_out)).flatten().map(|subset| {
        let _span = tracing::info_span!("indirect_photon_tree").entered();
        Arc::from((builder.0)(subset))
    });
    let indirect_source: &dyn PhotonTree = indirect_tree.as_deref().unwrap_or(global.as_ref());
    let counts = {
        let _span = tracing::info_span!("radiance_photons", entries = entries.len()).entered();
        entries
            .par_iter_mut()
            .with_min_len(256)
            .map(|e| {
                let mut c = RayCounters::default();
                if full_too {
                    e.irradiance = irradiance(global.as_ref(), &gather, e.position, e.normal, PhotonFilter::ALL, kernel, &mut c);
                }
                e.irradiance_indirect =
                    if indirect_too { irradiance(indirect_source, &gather, e.position, e.normal, indirect_only, kernel, &mut c) } else { e.irradiance };
                c
            })
            .reduce(RayCounters::default, |a, b| a + b)
    };
    drop(indirect_tree);
    let to_photons = |f: fn(&CacheEntry) -> Vec3| -> Vec<MapPhoton> {
        entries.iter().filter(|e| f(e).is_finite()).map(|e| MapPhoton::new(e.position, -e.normal, e.normal, f(e), 0, 0, 0)).collect()
    };
    let all: Option<Arc<dyn PhotonTree>> = full_too.then(|| Arc::from((builder.0)(to_photons(|e| e.irradiance))));
    let indirect: Option<Arc<dyn PhotonTree>> = indirect_too.then(|| Arc::from((builder.0)(to_photons(|e| e.irradiance_indirect))));
    let lookup_radius = if req.lookup_radius > 0.0 {
        req.lookup_radius
    } else {
        // Four mean nearest-neighbour distances of a Poisson process of density ρ on the
        // surfaces (1/(2√ρ)): an entry lies that close to almost every point (the chance
        // of none is e^(−4π) ≈ 3e-6), and the radius falls like 1/√n with photons.
        let area = world.resource::<crate::ecs::SceneRes>().0.features.surface_area.max(1e-30);
        let density = all.as_ref().or(indirect.as_ref()).map_or(0, |t| t.photons().len()) as f64 / area;
        if density > 0.0 { (4.0 * 0.5 / density.sqrt()) as f32 } else { 0.0 }
    };
    let cache =
        RadianceCache { all, indirect, has_direct, indirect_has_caustics, max_r2: lookup_radius.max(0.0).powi(2), min_cos: req.min_cos, id: next_cache_id() };
    let (n, bytes) = (cache.len() as u64, cache.memory_bytes() as u64);
    if let Some(mut maps) = world.get_resource_mut::<PhotonMaps>() {
        maps.radiance = Some(Arc::new(cache));
    }
    world.resource_mut::<MemoryUsage>().set("radiance_cache", bytes);
    let mut counters = world.resource_mut::<Counters>();
    counters.add("cache_entries", n);
    counters.add("cache_gather_queries", counts.gather_queries);
    counters.add("cache_tree_nodes_visited", counts.tree_nodes_visited);
    counters.add("cache_photons_tested", counts.photons_tested);
    counters.add("cache_precompute_us", t0.elapsed().as_micros() as u64);
    world.resource_mut::<Notes>().0.push(format!(
        "radiance_photons: {n} entries precomputed in {:.3} s (timed inside the photon_tree stage, also as counter cache_precompute_us){}",
        t0.elapsed().as_secs_f64(),
        if indirect_has_caustics { "; no caustic map, so the indirect entries also hold the global map's caustic-path photons" } else { "" }
    ));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::systems::gather::knn;
    use crate::systems::photon_tree::median;

    /// Photons of equal power spread uniformly over the unit square (z = 0, normal +z):
    /// the irradiance is total power / area everywhere inside.
    fn uniform_square(n: usize, power: f32) -> Vec<MapPhoton> {
        let mut rng = crate::sampling::Rng::new(3, crate::sampling::StreamKey::Other { purpose: 77, index: 0 });
        (0..n).map(|_| MapPhoton::new(Vec3::new(rng.f32(), rng.f32(), 0.0), -Vec3::Z, Vec3::Z, Vec3::splat(power), 0, 0, 1)).collect()
    }

    #[test]
    fn nearest_entry_returns_albedo_times_irradiance_and_respects_normals() {
        // Two entries on a floor and one on a wall right beside the query.
        let e = [
            MapPhoton::new(Vec3::new(0.5, 0.5, 0.0), -Vec3::Z, Vec3::Z, Vec3::new(2.0, 4.0, 6.0), 0, 0, 0),
            MapPhoton::new(Vec3::new(0.9, 0.5, 0.0), -Vec3::Z, Vec3::Z, Vec3::new(9.0, 9.0, 9.0), 0, 0, 0),
            MapPhoton::new(Vec3::new(0.52, 0.5, 0.0), -Vec3::X, Vec3::X, Vec3::new(100.0, 100.0, 100.0), 0, 0, 0),
        ];
        let tree: Arc<dyn PhotonTree> = Arc::new(median::build(e.to_vec(), &Default::default()));
        let mut cache = RadianceCache {
            all: Some(tree),
            indirect: None,
            has_direct: false,
            indirect_has_caustics: false,
            max_r2: 0.2 * 0.2,
            min_cos: 0.7,
            id: next_cache_id(),
        };
        let (mut heap, mut c) = (KnnHeap::new(), RayCounters::default());
        let kd = Vec3::new(0.5, 0.25, 1.0);
        let l = cache.radiance(Vec3::new(0.53, 0.5, 0.0), Vec3::Z, kd, true, &mut heap, &mut c).unwrap();
        assert!((l - kd * FRAC_1_PI * Vec3::new(2.0, 4.0, 6.0)).abs().max_element() < 1e-6, "{l}");
        assert_eq!(c.gather_queries, 1);
        assert!(c.photons_tested >= 1);
        // Nothing within the lookup radius: the caller must estimate in full.
        assert!(cache.radiance(Vec3::new(0.5, 0.0, 2.0), Vec3::Z, kd, true, &mut heap, &mut c).is_none());
        // Only the wall entry faces +x.
        let w = cache.radiance(Vec3::new(0.53, 0.5, 0.0), Vec3::X, Vec3::ONE, false, &mut heap, &mut c).unwrap();
        assert!((w - Vec3::splat(100.0 * FRAC_1_PI)).abs().max_element() < 1e-4, "{w}");
        // With direct photons in the map and no indirect-only entries, an indirect-only
        // lookup is left to the full estimate.
        cache.has_direct = true;
        assert!(cache.radiance(Vec3::new(0.53, 0.5, 0.0), Vec3::X, Vec3::ONE, false, &mut heap, &mut c).is_none());
        assert!(cache.radiance(Vec3::new(0.53, 0.5, 0.0), Vec3::X, Vec3::ONE, true, &mut heap, &mut c).is_some());
        // Indirect-only entries alone (the shader reads no full values): full lookups are
        // left to the full estimate, indirect ones answered.
        cache.indirect = cache.all.take();
        assert!(cache.radiance(Vec3::new(0.53, 0.5, 0.0), Vec3::X, Vec3::ONE, true, &mut heap, &mut c).is_none());
        assert!(cache.radiance(Vec3::new(0.53, 0.5, 0.0), Vec3::X, Vec3::ONE, false, &mut heap, &mut c).is_some());
        assert_eq!(cache.len(), 3);
    }

    /// Hinted lookups along scanlines (and jumps between them, normals switching
    /// between a floor and a wall) return exactly what unhinted ones return, and skip
    /// most of the tree queries.
    #[test]
    fn hinted_lookups_equal_plain_ones_and_skip_queries() {
        let mut rng = crate::sampling::Rng::new(5, crate::sampling::StreamKey::Other { purpose: 79, index: 0 });
        let entries: Vec<MapPhoton> = (0..2000)
            .map(|i| {
                let (n, p) = if i % 4 == 0 { (Vec3::X, Vec3::new(0.0, rng.f32(), rng.f32())) } else { (Vec3::Z, Vec3::new(rng.f32(), rng.f32(), 0.0)) };
                MapPhoton::new(p, -n, n, Vec3::splat(i as f32), 0, 0, 0)
            })
            .collect();
        let tree: Arc<dyn PhotonTree> = Arc::new(median::build(entries, &Default::default()));
        let cache = RadianceCache {
            all: Some(tree),
            indirect: None,
            has_direct: false,
            indirect_has_caustics: false,
            max_r2: 0.05 * 0.05,
            min_cos: 0.7,
            id: next_cache_id(),
        };
        let (mut heap, mut plain, mut hinted) = (KnnHeap::new(), RayCounters::default(), RayCounters::default());
        let mut hint = NearestHint::default();
        let mut answered = 0;
        for row in 0..40 {
            let y = row as f32 / 40.0;
            for x in 0..400 {
                let (p, n) = if x % 97 < 80 { (Vec3::new(x as f32 / 400.0, y, 0.0), Vec3::Z) } else { (Vec3::new(0.001, y, x as f32 / 400.0), Vec3::X) };
                let a = cache.radiance(p, n, Vec3::ONE, true, &mut heap, &mut plain);
                let b = cache.radiance_hinted(p, n, Vec3::ONE, true, &mut heap, Some(&mut hint), &mut hinted);
                assert_eq!(a.map(|v| v.to_array().map(f32::to_bits)), b.map(|v| v.to_array().map(f32::to_bits)), "row {row} x {x}");
                answered += a.is_some() as u32;
            }
        }
        assert!(answered > 10_000, "{answered}");
        assert!(
            3 * hinted.tree_nodes_visited < 2 * plain.tree_nodes_visited,
            "hinted {} vs plain {} nodes",
            hinted.tree_nodes_visited,
            plain.tree_nodes_visited
        );
    }

    #[test]
    fn precomputed_irradiance_matches_the_analytic_value() {
        let (n, power) = (40_000, 1e-3);
        let tree = median::build(uniform_square(n, power), &Default::default());
        let res = GatherRes(Arc::new(knn::Params { k: 100, max_radius: 0.2 }));
        let want = n as f32 * power; // W over 1 m²
        let mut c = RayCounters::default();
        for p in [Vec3::new(0.5, 0.5, 0.0), Vec3::new(0.3, 0.7, 0.0), Vec3::new(0.6, 0.25, 0.0)] {
            let e = irradiance(&tree, &res, p, Vec3::Z, PhotonFilter::ALL, Kernel::Box, &mut c);
            for ch in 0..3 {
                assert!((e[ch] - want).abs() < 0.15 * want, "E = {e} want {want}");
            }
        }
        assert_eq!(c.gather_queries, 3);
    }

    /// No copy of the map is made when nothing would be left out of it.
    #[test]
    fn indirect_subset_is_none_when_it_would_be_the_whole_map() {
        let mut photons = uniform_square(1000, 1e-3);
        let tree = median::build(photons.clone(), &Default::default());
        assert!(indirect_subset(&tree, flags::DIRECT).is_none());
        photons[7].set_flags(flags::DIRECT);
        photons[9].set_flags(flags::CAUSTIC);
        let tree = median::build(photons, &Default::default());
        assert_eq!(indirect_subset(&tree, flags::DIRECT).map(|s| s.len()), Some(999));
        assert_eq!(indirect_subset(&tree, flags::DIRECT | flags::CAUSTIC).map(|s| s.len()), Some(998));
    }

    /// The indirect-only estimate on a tree of the indirect photons alone equals the
    /// filtered estimate on the whole map (same neighbours, same radius) and tests fewer
    /// photons: what `build_radiance_cache` relies on.
    #[test]
    fn indirect_subset_tree_gives_the_filtered_estimate() {
        let mut photons = uniform_square(30_000, 1e-3);
        for (i, p) in photons.iter_mut().enumerate() {
            // Three in four direct, one in 16 on a caustic path: like a closed scene.
            let f = if i % 4 != 0 {
                flags::DIRECT
            } else if i % 16 == 4 {
                flags::CAUSTIC
            } else {
                0
            };
            p.set_flags(f);
            p.power = [1e-3 * (1 + i % 7) as f32; 3];
        }
        let subset: Vec<MapPhoton> = photons.iter().copied().filter(|p| !p.has(flags::DIRECT) && !p.has(flags::CAUSTIC)).collect();
        let full = median::build(photons, &Default::default());
        let part = median::build(subset, &Default::default());
        let res = GatherRes(Arc::new(knn::Params { k: 50, max_radius: 0.1 }));
        let only = PhotonFilter::ALL.with_flags(flags::DIRECT | flags::CAUSTIC, 0);
        let (mut a, mut b) = (RayCounters::default(), RayCounters::default());
        let mut rng = crate::sampling::Rng::new(9, crate::sampling::StreamKey::Other { purpose: 78, index: 0 });
        for _ in 0..200 {
            let p = Vec3::new(rng.f32(), rng.f32(), 0.0);
            let x = irradiance(&full, &res, p, Vec3::Z, only, Kernel::Box, &mut a);
            let y = irradiance(&part, &res, p, Vec3::Z, only, Kernel::Box, &mut b);
            assert!(x.max_element() > 0.0);
            assert!((x - y).abs().max_element() <= 1e-5 * x.max_element(), "{p}: {x} vs {y}");
        }
        assert!(2 * b.photons_tested < a.photons_tested, "subset tree tested {} photons, full map {}", b.photons_tested, a.photons_tested);
    }
}
