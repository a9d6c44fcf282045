//! What photon-mapping shaders read at a diffuse point: the caustic map, the global map,
//! and how to gather from them.
use super::photon_maps::{GatherRes, Gatherer, Kernel, PhotonMaps, flags, radiance_estimate};
use crate::ecs::RayCounters;
use crate::photon_map::{GatherScratch, PhotonFilter, PhotonTree};
use glam::Vec3;
use std::sync::Arc;

/// A map with the gatherer resolved for its density.
struct MapView {
    tree: Arc<dyn PhotonTree>,
    gather: Arc<dyn Gatherer>,
}

/// The maps of one shading pass.
pub struct PhotonLookup {
    global: Option<MapView>,
    caustic: Option<MapView>,
    global_has_caustic_paths: bool,
    /// Precomputed radiance photons (the `cache` slot's `radiance_photons`), if made.
    radiance: Option<Arc<super::radiance_cache::RadianceCache>>,
    pub kernel: Kernel,
    /// Does the global map hold photons that came straight from a light?
    pub global_has_direct: bool,
}

impl PhotonLookup {
    /// `maps`/`gather` are `None` when the photon stages were left out (every estimate is
    /// then zero).
    pub fn new(maps: Option<&PhotonMaps>, gather: Option<&GatherRes>, kernel: Kernel) -> PhotonLookup {
        let view =
            |t: &Option<Arc<dyn PhotonTree>>, density: f64| -> Option<MapView> { Some(MapView { tree: t.clone()?, gather: gather?.0.resolved(density) }) };
        let global = maps.and_then(|m| view(&m.global, m.global_density));
        let caustic = maps.and_then(|m| view(&m.caustic, m.caustic_density));
        let global_has_direct = global.as_ref().is_some_and(|g| g.tree.photons().iter().any(|p| p.flags() & flags::DIRECT != 0));
        let radiance = maps.and_then(|m| m.radiance.clone());
        PhotonLookup { global, caustic, global_has_caustic_paths: maps.is_some_and(|m| m.global_has_caustic_paths), radiance, kernel, global_has_direct }
    }

    fn estimate(&self, v: &MapView, p: Vec3, n: Vec3, kd: Vec3, filter: PhotonFilter, scratch: &mut GatherScratch, c: &mut RayCounters) -> Vec3 {
        radiance_estimate(v.tree.as_ref(), v.gather.as_ref(), p, n, kd, filter, self.kernel, scratch, c)
    }

    /// Caustic radiance (L S+ D paths) reflected by the diffuse lobe `kd` at `p`: from the
    /// caustic map, or, when none was made, from the global map's specular-path photons.
    pub fn caustic(&self, p: Vec3, n: Vec3, kd: Vec3, scratch: &mut GatherScratch, c: &mut RayCounters) -> Vec3 {
        match (&self.caustic, &self.global) {
            (Some(v), _) => self.estimate(v, p, n, kd, PhotonFilter::ALL, scratch, c),
            (None, Some(g)) if self.global_has_caustic_paths => {
                self.estimate(g, p, n, kd, PhotonFilter::ALL.with_flags(flags::CAUSTIC, flags::CAUSTIC), scratch, c)
            }
            _ => Vec3::ZERO,
        }
    }

    /// What the photon maps add at a first diffuse hit whose direct light comes from
    /// shadow rays: [`Self::caustic`] + [`Self::global`] with `first_hit`. When the
    /// radiance photons' indirect entries hold the caustic-path photons too (no caustic
    /// map; see [`super::radiance_cache::RadianceCache::indirect_has_caustics`]), one
    /// nearest-entry lookup answers both (reusing the thread's previous lookup when it
    /// certainly has the same answer, `scratch.hint`); where no entry is near, both are
    /// estimated from the maps as usual.
    pub fn first_hit(&self, p: Vec3, n: Vec3, kd: Vec3, scratch: &mut GatherScratch, c: &mut RayCounters) -> Vec3 {
        if let Some(rc) = self.radiance.as_deref()
            && rc.indirect_has_caustics
            && let Some(l) = rc.radiance_hinted(p, n, kd, false, &mut scratch.heap, Some(&mut scratch.hint), c)
        {
            return l;
        }
        self.caustic(p, n, kd, scratch, c) + self.global_estimate(p, n, kd, true, scratch, c)
    }

    /// Global-map radiance: all of it (what a gather ray sees), or with `first_hit` only
    /// the part that shadow rays and [`Self::caustic`] do not already give: photons that
    /// came straight from a light and specular-path (L S+ D) photons are left out.
    pub fn global(&self, p: Vec3, n: Vec3, kd: Vec3, first_hit: bool, scratch: &mut GatherScratch, c: &mut RayCounters) -> Vec3 {
        // Precomputed radiance photons answer with one nearest-entry lookup (Christensen
        // 1999); where no entry is close enough, the full estimate below runs.
        if let Some(rc) = self.radiance.as_deref()
            && !(first_hit && rc.indirect_has_caustics)
            && let Some(l) = rc.radiance(p, n, kd, !first_hit, &mut scratch.heap, c)
        {
            return l;
        }
        self.global_estimate(p, n, kd, first_hit, scratch, c)
    }

    /// [`Self::global`] from the map itself, without the radiance photons.
    fn global_estimate(&self, p: Vec3, n: Vec3, kd: Vec3, first_hit: bool, scratch: &mut GatherScratch, c: &mut RayCounters) -> Vec3 {
        let Some(g) = &self.global else { return Vec3::ZERO };
        let filter = if first_hit { PhotonFilter::ALL.with_flags(flags::DIRECT | flags::CAUSTIC, 0) } else { PhotonFilter::ALL };
        self.estimate(g, p, n, kd, filter, scratch, c)
    }
}
