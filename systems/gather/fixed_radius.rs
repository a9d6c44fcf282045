//! `fixed_radius`: every accepted photon within a fixed distance of the query, the
//! estimate dividing by that disc, π r² (the density estimate of Jensen 2001, Eq. 7.6,
//! with the disc chosen up front instead of by the k-th neighbour; the estimator each
//! pass of progressive photon mapping starts from, Hachisuka et al. 2008).
//!
//! Against `knn`: the disc does not adapt to the local photon density, so the estimate's
//! bias (blur) is the same everywhere and its noise grows where photons are sparse; with
//! k nearest photons the noise is the same everywhere and the blur grows instead. One
//! traversal, no heap. This file and its registry line are the worked example of
//! docs/new_variant.md.
use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::photon_map::{GatherScratch, Gathered, Neighbor, PhotonFilter, PhotonTree, QueryStats};

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Radius of the disc, scene units; 0 = automatic: the radius of a disc holding
    /// `expected` photons at the map's mean density.
    pub radius: f32,
    /// Photons the automatic disc holds on average.
    pub expected: usize,
}

impl Default for Params {
    fn default() -> Self {
        Params { radius: 0.0, expected: 50 }
    }
}

/// Every photon `filter` accepts within `params.radius` of `q`.
pub fn gather<'s>(tree: &dyn PhotonTree, q: Vec3, filter: &PhotonFilter, params: &Params, scratch: &'s mut GatherScratch, stats: &mut QueryStats) -> Gathered<'s> {
    let r2 = params.radius.max(0.0).powi(2);
    let photons = tree.photons();
    let found = &mut scratch.found;
    found.clear();
    tree.for_each_within(q, r2, stats, &mut |index, dist2| {
        if filter.is_all() || filter.accepts(&photons.photon(index as usize)) {
            found.push(Neighbor { dist2, index });
        }
    });
    Gathered { photons: found, r2 }
}

impl crate::render::photon_maps::Gatherer for Params {
    fn gather<'s>(&self, tree: &dyn PhotonTree, q: Vec3, filter: &PhotonFilter, scratch: &'s mut GatherScratch, stats: &mut QueryStats) -> Gathered<'s> {
        gather(tree, q, filter, self, scratch, stats)
    }
    fn resolved(&self, density: f64) -> std::sync::Arc<dyn crate::render::photon_maps::Gatherer> {
        let mut p = self.clone();
        if !(p.radius > 0.0) {
            p.radius = crate::render::photon_maps::k_radius(p.expected, density);
        }
        std::sync::Arc::new(p)
    }
    fn describe(&self) -> String {
        format!("fixed_radius {:.4}", self.radius)
    }
}

crate::gather_variant!(Params);
