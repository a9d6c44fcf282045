//! What photon-mapping shaders read at a diffuse point: the caustic map, the global map,
//! and how to gather from them.
use super::photon_maps::{GatherRes, Kernel, PhotonMaps, flags, radiance_estimate};
use crate::ecs::RayCounters;
use crate::photon_map::{GatherScratch, PhotonFilter};
use glam::Vec3;

/// Borrowed view of the maps for one shading pass.
pub struct PhotonLookup<'a> {
    /// `None` when the photon stages were left out (the estimates are then zero).
    pub maps: Option<&'a PhotonMaps>,
    pub gather: Option<&'a GatherRes>,
    pub kernel: Kernel,
    /// Does the global map hold photons that came straight from a light?
    pub global_has_direct: bool,
}

impl PhotonLookup<'_> {
    /// Caustic radiance (L S+ D paths) reflected by the diffuse lobe `kd` at `p`.
    pub fn caustic(&self, p: Vec3, n: Vec3, kd: Vec3, scratch: &mut GatherScratch, c: &mut RayCounters) -> Vec3 {
        match (self.maps.and_then(|m| m.caustic.as_ref()), self.gather) {
            (Some(t), Some(g)) => radiance_estimate(t.as_ref(), g.0.as_ref(), p, n, kd, PhotonFilter::ALL, self.kernel, scratch, c),
            _ => Vec3::ZERO,
        }
    }

    /// Global-map radiance. `with_direct = false` leaves out photons that came straight
    /// from a light (when direct light is computed with shadow rays instead).
    pub fn global(&self, p: Vec3, n: Vec3, kd: Vec3, with_direct: bool, scratch: &mut GatherScratch, c: &mut RayCounters) -> Vec3 {
        // Precomputed radiance photons answer with one nearest-entry lookup (Christensen
        // 1999); where no entry is close enough, the full estimate below runs.
        if let Some(rc) = self.maps.and_then(|m| m.radiance.as_deref())
            && let Some(l) = rc.radiance(p, n, kd, with_direct, &mut scratch.heap, c)
        {
            return l;
        }
        let filter = if with_direct { PhotonFilter::ALL } else { PhotonFilter::ALL.with_flags(flags::DIRECT, 0) };
        match (self.maps.and_then(|m| m.global.as_ref()), self.gather) {
            (Some(t), Some(g)) => radiance_estimate(t.as_ref(), g.0.as_ref(), p, n, kd, filter, self.kernel, scratch, c),
            _ => Vec3::ZERO,
        }
    }
}
