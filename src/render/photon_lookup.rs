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
    /// Caustic radiance (L S+ D paths) reflected by the diffuse lobe `kd` at `p`: from the
    /// caustic map, or, when none was made, from the global map's specular-path photons.
    pub fn caustic(&self, p: Vec3, n: Vec3, kd: Vec3, scratch: &mut GatherScratch, c: &mut RayCounters) -> Vec3 {
        let Some(g) = self.gather else { return Vec3::ZERO };
        match self.maps.map(|m| (&m.caustic, &m.global)) {
            Some((Some(t), _)) => radiance_estimate(t.as_ref(), g.0.as_ref(), p, n, kd, PhotonFilter::ALL, self.kernel, scratch, c),
            Some((None, Some(t))) => {
                radiance_estimate(t.as_ref(), g.0.as_ref(), p, n, kd, PhotonFilter::ALL.with_flags(flags::CAUSTIC, flags::CAUSTIC), self.kernel, scratch, c)
            }
            _ => Vec3::ZERO,
        }
    }

    /// Global-map radiance: all of it (what a gather ray sees), or with `first_hit` only
    /// the part that shadow rays and [`Self::caustic`] do not already give: photons that
    /// came straight from a light and specular-path (L S+ D) photons are left out.
    pub fn global(&self, p: Vec3, n: Vec3, kd: Vec3, first_hit: bool, scratch: &mut GatherScratch, c: &mut RayCounters) -> Vec3 {
        let filter = if first_hit { PhotonFilter::ALL.with_flags(flags::DIRECT | flags::CAUSTIC, 0) } else { PhotonFilter::ALL };
        match (self.maps.and_then(|m| m.global.as_ref()), self.gather) {
            (Some(t), Some(g)) => radiance_estimate(t.as_ref(), g.0.as_ref(), p, n, kd, filter, self.kernel, scratch, c),
            _ => Vec3::ZERO,
        }
    }
}
