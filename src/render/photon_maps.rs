//! The shading-time photon maps and density estimation over them (Jensen 2001, ch. 7).
//!
//! The photon-tree stage turns the `Photon` entities of each map into a compact tree
//! (a [`PhotonTree`] in tree order); the shading stage reads the trees through a
//! [`Gatherer`] chosen by the `gather` slot.
use crate::ecs::{Counters, MemoryUsage, RayCounters};
use crate::photon_map::{GatherScratch, Gathered, MapPhoton, PhotonFilter, PhotonTree, QueryStats};
use bevy_ecs::prelude::*;
use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::f32::consts::FRAC_1_PI;
use std::sync::Arc;

/// A photon-gathering method (the `gather` slot's variants implement it).
pub trait Gatherer: Send + Sync {
    fn gather<'s>(&self, tree: &dyn PhotonTree, q: Vec3, filter: &PhotonFilter, scratch: &'s mut GatherScratch, stats: &mut QueryStats) -> Gathered<'s>;
    /// This gatherer with its automatic radii (parameters given as 0) fixed for a map of
    /// `density` photons per unit area.
    fn resolved(&self, density: f64) -> Arc<dyn Gatherer>;
    /// The parameters in force, for the run report's notes (e.g. `k 50, max_radius 0.031`).
    fn describe(&self) -> String;
}

/// The radius of a disc holding `k` photons at `density` photons per unit area; automatic
/// search limits are a multiple of it, so they scale with the scene and the photon count
/// (a fixed default in scene units is either too small or, when a filter rejects most
/// photons, makes a query visit the whole map).
pub fn k_radius(k: usize, density: f64) -> f32 {
    if density > 0.0 { ((k.max(1) as f64 / (std::f64::consts::PI * density)).sqrt() as f32).max(f32::MIN_POSITIVE) } else { f32::MAX }
}

/// The gather method of this run.
#[derive(Resource, Clone)]
pub struct GatherRes(pub Arc<dyn Gatherer>);

/// A `photon_tree` variant: builds the tree a map is stored in. Implementing this is all a
/// tree variant does; its [`StageSystem`](crate::ecs::StageSystem) (install the builder and
/// the build system, leave itself out when no photons are cast) is shared, below.
pub trait TreeVariant: Send + Sync + 'static {
    /// The tree over `photons`, which it may reorder; photons with non-finite positions
    /// are dropped.
    fn build_tree(&self, photons: Vec<MapPhoton>) -> Box<dyn PhotonTree>;
}

impl<T: TreeVariant + Clone> crate::ecs::StageSystem for T {
    fn skip_reason(&self, ctx: &crate::ecs::PlanContext) -> Option<String> {
        photon_consumer_skip_reason(ctx)
    }
    fn install(&self, world: &mut World, schedule: &mut Schedule) {
        let variant = self.clone();
        install_tree_builder(world, schedule, TreeBuilder(Arc::new(move |photons| variant.build_tree(photons))));
    }
    fn as_tree(&self) -> Option<&dyn TreeVariant> {
        Some(self)
    }
}

/// The shared [`StageSystem`](crate::ecs::StageSystem) of a `gather` variant, whose
/// `Params` implements [`Gatherer`]: install it as the run's gather method, leave it out
/// when no photons are cast.
#[macro_export]
macro_rules! gather_variant {
    ($Params:ty) => {
        impl $crate::ecs::StageSystem for $Params {
            fn skip_reason(&self, ctx: &$crate::ecs::PlanContext) -> Option<String> {
                $crate::render::photon_maps::photon_consumer_skip_reason(ctx)
            }
            fn install(&self, world: &mut bevy_ecs::world::World, _schedule: &mut bevy_ecs::schedule::Schedule) {
                world.insert_resource($crate::render::photon_maps::GatherRes(std::sync::Arc::new(self.clone())));
            }
            fn as_gatherer(&self) -> Option<&dyn $crate::render::photon_maps::Gatherer> {
                Some(self)
            }
        }
    };
}

/// Builds a tree from a map's photons (the `photon_tree` slot's variants provide it).
#[derive(Resource, Clone)]
pub struct TreeBuilder(pub Arc<dyn Fn(Vec<MapPhoton>) -> Box<dyn PhotonTree> + Send + Sync>);

/// The built maps. `None`: the map was not made.
#[derive(Resource, Default, Clone)]
pub struct PhotonMaps {
    pub global: Option<Arc<dyn PhotonTree>>,
    pub caustic: Option<Arc<dyn PhotonTree>>,
    /// Shadow photons, plus the direct photons when the `full` shadow test counts them
    /// (Jensen & Christensen 1995). `None` when none were stored.
    pub shadow: Option<Arc<dyn PhotonTree>>,
    /// The shadow-photon stage ran (so an empty `shadow` map means "nothing occludes").
    pub shadow_built: bool,
    /// Number of photons emitted for each map (the estimate's powers already include 1/N).
    pub global_emitted: u64,
    pub caustic_emitted: u64,
    /// Photons per unit of scene surface area, per map (for automatic gather radii).
    pub global_density: f64,
    pub caustic_density: f64,
    /// Does the global map hold specular-path (L S+ D) photons?
    pub global_has_caustic_paths: bool,
    /// Precomputed radiance photons (the cache slot's `radiance_photons`), if made.
    pub radiance: Option<Arc<super::radiance_cache::RadianceCache>>,
}

/// Smoothing kernel of the density estimate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kernel {
    /// Constant weight over the disc: Σ Φ / (π r²) (Jensen 2001, eq. 7.6).
    #[default]
    Box,
    /// Jensen's cone filter with k = 1: w = 1 − d/r, normalised by 1 − 2/3 (eq. 7.7–7.8).
    Cone,
    /// Epanechnikov: w = 1 − d²/r², normalised by 1/2 (Silverman 1986).
    Epanechnikov,
}

impl Kernel {
    #[inline]
    fn weight(self, d2: f32, r2: f32) -> f32 {
        match self {
            Kernel::Box => 1.0,
            Kernel::Cone => (1.0 - (d2 / r2).sqrt()).max(0.0),
            Kernel::Epanechnikov => (1.0 - d2 / r2).max(0.0),
        }
    }
    #[inline]
    fn normalisation(self) -> f32 {
        match self {
            Kernel::Box => 1.0,
            Kernel::Cone => 1.0 / 3.0,
            Kernel::Epanechnikov => 0.5,
        }
    }
}

/// Photon flag bits the shading stage filters on.
pub mod flags {
    pub use crate::photon_map::MapPhoton as P;
    pub const CAUSTIC: u8 = P::FLAG_CAUSTIC;
    pub const DIRECT: u8 = P::FLAG_DIRECT;
    pub const SHADOW: u8 = P::FLAG_SHADOW;
    pub const ANTI: u8 = P::FLAG_ANTI;
}

/// Reflected radiance at a diffuse point from one map: f_d · Σ_p Φ_p w_p / (c π r²).
/// `n` faces the viewer; photons on other surfaces (normal test) and photons not matching
/// `base` are ignored. Signed photons are summed as they are (clamping is the caller's
/// job, at the very end).
#[allow(clippy::too_many_arguments)]
pub fn radiance_estimate(
    tree: &dyn PhotonTree,
    gatherer: &dyn Gatherer,
    p: Vec3,
    n: Vec3,
    kd: Vec3,
    base: PhotonFilter,
    kernel: Kernel,
    scratch: &mut GatherScratch,
    c: &mut RayCounters,
) -> Vec3 {
    if kd.max_element() <= 0.0 || tree.photons().is_empty() {
        return Vec3::ZERO;
    }
    let filter = base.with_normal(n, PhotonFilter::DEFAULT_MIN_COS);
    let mut st = QueryStats::default();
    let g = gatherer.gather(tree, p, &filter, scratch, &mut st);
    c.gather_queries += 1;
    c.tree_nodes_visited += st.nodes_visited;
    c.photons_tested += st.photons_tested;
    if g.is_empty() || !(g.r2 > 0.0) || !g.r2.is_finite() {
        return Vec3::ZERO;
    }
    let photons = tree.photons();
    let mut sum = Vec3::ZERO;
    for nb in g.photons {
        let ph = photons.photon(nb.index as usize);
        sum += ph.power() * kernel.weight(nb.dist2, g.r2);
    }
    kd * FRAC_1_PI * sum / (kernel.normalisation() * std::f32::consts::PI * g.r2)
}

/// The photon-tree stage's system: moves each map's photons out of the
/// [`PhotonStore`](crate::render::photon_store::PhotonStore) the casting systems drained
/// their photon entities into, and builds the chosen tree over them (the shadow map, when
/// asked for, is a copy: its photons are picked from the global and shadow-only arrays).
pub fn build_photon_maps(world: &mut World) {
    let Some(builder) = world.get_resource::<TreeBuilder>().cloned() else { return };
    let store = world.remove_resource::<crate::render::photon_store::PhotonStore>().unwrap_or_default();
    let shadow = shadow_map(world, &store);
    let crate::render::photon_store::PhotonStore { global, caustic, .. } = store;
    let (ng, nc) = (global.len(), caustic.len());
    let ns = shadow.as_ref().map_or(0, |v| v.len());
    let mut maps = world.remove_resource::<PhotonMaps>().unwrap_or_default();
    let build = |v: Vec<MapPhoton>, name: &str| -> Option<Arc<dyn PhotonTree>> {
        if v.is_empty() {
            return None;
        }
        let _span = tracing::info_span!("build_tree", map = name, photons = v.len()).entered();
        Some(Arc::from((builder.0)(v)))
    };
    let area = world.resource::<crate::ecs::SceneRes>().0.features.surface_area.max(1e-30);
    maps.global_density = ng as f64 / area;
    maps.caustic_density = nc as f64 / area;
    maps.global_has_caustic_paths = global.iter().any(|p| p.flags() & flags::CAUSTIC != 0);
    // The two maps are built side by side: each build is parallel inside, but its top
    // levels and its final permutation are not, and the caustic map is often small.
    (maps.global, maps.caustic) = rayon::join(|| build(global, "global"), || build(caustic, "caustic"));
    if let Some(t) = &maps.caustic {
        // Never a wider automatic disc than the global map's: where a specular surface
        // scatters its caustic thinly over the walls (the Cornell box's mirror sphere:
        // local density 690 photons per unit area against the global map's 13,900), the
        // caustic estimate would otherwise average over 4.5x the global map's radius,
        // and each of the per-pixel lookups test ~200 photons for a term that is no
        // sharper than the indirect one it is added to.
        maps.caustic_density = local_density(t.as_ref()).unwrap_or(maps.caustic_density).max(maps.global_density);
    }
    if let Some(g) = world.get_resource::<GatherRes>() {
        let note = |name: &str, built: bool, density: f64| {
            built.then(|| format!("gather on the {name} map: {} (automatic values from {density:.4e} photons per unit area)", g.0.resolved(density).describe()))
        };
        let notes: Vec<String> = [note("global", maps.global.is_some(), maps.global_density), note("caustic", maps.caustic.is_some(), maps.caustic_density)]
            .into_iter()
            .flatten()
            .collect();
        if let Some(mut n) = world.get_resource_mut::<crate::ecs::Notes>() {
            n.0.extend(notes);
        }
    }
    if let Some(shadow) = shadow {
        maps.shadow = build(shadow, "shadow");
        maps.shadow_built = true;
    }
    let (gm, cm) = (maps.global.as_ref().map_or(0, |t| t.memory_bytes()), maps.caustic.as_ref().map_or(0, |t| t.memory_bytes()));
    let sm = maps.shadow_built.then(|| maps.shadow.as_ref().map_or(0, |t| t.memory_bytes()));
    world.insert_resource(maps);
    let mut memory = world.resource_mut::<MemoryUsage>();
    memory.set("photon_map_global", gm as u64);
    memory.set("photon_map_caustic", cm as u64);
    memory.set("photon_maps", (gm + cm + sm.unwrap_or(0)) as u64);
    if let Some(t) = sm {
        memory.set("photon_map_shadow", t as u64);
    }
    let mut counters = world.resource_mut::<Counters>();
    counters.add("tree_photons_global", ng as u64);
    counters.add("tree_photons_caustic", nc as u64);
    if ns > 0 {
        counters.add("tree_photons_shadow", ns as u64);
    }
}

/// The shadow-photon map's photons, if the shadow-photon stage ran: shadow photons, and
/// the direct photons (of the global map or stored for the test alone) when the `full`
/// test counts them.
fn shadow_map(world: &World, store: &crate::render::photon_store::PhotonStore) -> Option<Vec<MapPhoton>> {
    world.get_resource::<crate::render::shadow_classify::ShadowPhotonsCast>()?;
    let with_direct = world.get_resource::<crate::render::shadow_classify::ShadowTest>().is_some_and(|t| t.needs_direct_photons());
    Some(store.shadow_map(with_direct))
}

/// Neighbours whose distance measures the local photon density in [`local_density`].
const LOCAL_DENSITY_K: usize = 16;
/// Photons sampled by [`local_density`].
const LOCAL_DENSITY_SAMPLES: usize = 256;

/// The photon density where the map's photons are: the median, over an even sample of the
/// map's photons, of K / (π r_K²) with r_K the distance to the K-th nearest photon.
///
/// Why: the automatic gather radius is a multiple of the radius holding k photons at the
/// map's density. For the global map photons are spread over every surface and the mean
/// density (photons / scene area) is right; caustic photons crowd into a few small
/// patches, so the mean density is far too low and the automatic radius far too large:
/// every lookup outside a caustic then searched a wide ball and blurred the caustic's
/// edge out to it. The median of the photons' own density is the density inside the
/// caustics. `None` for fewer than K + 1 photons.
pub fn local_density(tree: &dyn PhotonTree) -> Option<f64> {
    let photons = tree.photons();
    if photons.len() <= LOCAL_DENSITY_K {
        return None;
    }
    let stride = (photons.len() / LOCAL_DENSITY_SAMPLES).max(1);
    let mut heap = crate::photon_map::KnnHeap::new();
    let mut stats = crate::photon_map::QueryStats::default();
    let mut d: Vec<f64> = photons
        .iter()
        .step_by(stride)
        .filter_map(|p| {
            // K + 1: the sample photon itself is its own nearest neighbour.
            tree.knn(p.position(), LOCAL_DENSITY_K + 1, f32::INFINITY, &PhotonFilter::ALL, &mut heap, &mut stats);
            let r2 = heap.as_slice().iter().map(|n| n.dist2).fold(0.0f32, f32::max) as f64;
            (heap.len() > LOCAL_DENSITY_K && r2 > 0.0).then(|| LOCAL_DENSITY_K as f64 / (std::f64::consts::PI * r2))
        })
        .collect();
    if d.is_empty() {
        return None;
    }
    let mid = d.len() / 2;
    let (_, m, _) = d.select_nth_unstable_by(mid, f64::total_cmp);
    Some(*m)
}

/// Why a photon-map consumer (tree build, gather) has nothing to do, if it has not.
pub fn photon_consumer_skip_reason(ctx: &crate::ecs::PlanContext) -> Option<String> {
    if ctx.is_skipped("photons") {
        return Some("no photons are cast (the photons stage is left out)".into());
    }
    None
}

/// What every `photon_tree` variant installs: its builder and the build system.
pub fn install_tree_builder(world: &mut World, schedule: &mut Schedule, builder: TreeBuilder) {
    world.insert_resource(builder);
    schedule.add_systems(build_photon_maps);
    // Radiance photons need the global tree; the system does nothing unless asked for.
    schedule.add_systems(super::radiance_cache::build_radiance_cache.after(build_photon_maps));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::systems::photon_tree::median;

    /// `n` photons uniform on a disc of radius `r` in the plane z = 0.
    fn disc(n: usize, r: f32, seed: u64) -> Vec<MapPhoton> {
        let mut rng = crate::sampling::Rng::new(seed, crate::sampling::StreamKey::Other { purpose: 91, index: 0 });
        (0..n)
            .map(|_| {
                let (a, b) = (rng.f32().sqrt() * r, rng.f32() * std::f32::consts::TAU);
                MapPhoton::new(Vec3::new(a * b.cos(), a * b.sin(), 0.0), -Vec3::Z, Vec3::Z, Vec3::ONE, 0, 0, 1)
            })
            .collect()
    }

    /// Every kernel is normalised (Jensen 2001 eqs. 7.6–7.8; Silverman 1986): photons of
    /// uniform irradiance E = 1 on a plane give the Lambertian estimate (kd/π)·E with the
    /// box, the cone and the Epanechnikov kernel alike (a wrong normalisation would be off
    /// by its 3x or 2x factor), averaged over query points to beat the estimates' noise.
    #[test]
    fn every_kernel_estimates_uniform_irradiance() {
        let (n, r) = (400_000usize, 1.0f32);
        let phi = std::f32::consts::PI * r * r / n as f32;
        let photons: Vec<MapPhoton> = disc(n, r, 3).into_iter().map(|p| MapPhoton::new(p.position(), -Vec3::Z, Vec3::Z, Vec3::splat(phi), 0, 0, 1)).collect();
        let tree = median::build(photons, &Default::default());
        let knn = crate::systems::gather::knn::Params { k: 400, max_radius: 1.0 };
        let mut rng = crate::sampling::Rng::new(7, crate::sampling::StreamKey::Other { purpose: 92, index: 0 });
        let queries: Vec<Vec3> = (0..300).map(|_| Vec3::new(rng.f32() - 0.5, rng.f32() - 0.5, 0.0)).collect();
        let (mut scratch, mut c) = (GatherScratch::new(), RayCounters::default());
        let want = std::f32::consts::FRAC_1_PI;
        for kernel in [Kernel::Box, Kernel::Cone, Kernel::Epanechnikov] {
            let sum: f32 =
                queries.iter().map(|&q| radiance_estimate(&tree, &knn, q, Vec3::Z, Vec3::ONE, PhotonFilter::ALL, kernel, &mut scratch, &mut c).x).sum();
            let got = sum / queries.len() as f32;
            assert!((got / want - 1.0).abs() < 0.02, "{kernel:?}: mean estimate {got} vs (kd/π)·E = {want}");
        }
    }

    #[test]
    fn local_density_is_the_density_where_the_photons_are() {
        // 20k photons on a disc of area π·0.1²: density n / area whatever the scene's size.
        let (n, r) = (20_000usize, 0.1f32);
        let tree = median::build(disc(n, r, 1), &Default::default());
        let expected = n as f64 / (std::f64::consts::PI * (r as f64).powi(2));
        let got = local_density(&tree).expect("enough photons");
        assert!((got / expected - 1.0).abs() < 0.25, "local density {got:.0} vs {expected:.0}");
        // Too few photons: no estimate; all at one point: no estimate (r = 0), no NaN.
        assert_eq!(local_density(&median::build(disc(LOCAL_DENSITY_K, r, 2), &Default::default())), None);
        let same = vec![MapPhoton::new(Vec3::ONE, -Vec3::Z, Vec3::Z, Vec3::ONE, 0, 0, 1); 100];
        assert_eq!(local_density(&median::build(same, &Default::default())), None);
    }
}
