//! The registry: every stage slot, its stage, its default and its variants. This is the
//! only place that knows every variant; adding one is one line here.
use crate::systems::*;

crate::define_stages! {
    /// Photon casting into the global and caustic maps.
    photons: PhotonsVariant in Photons = standard {
        standard => photons::standard::Params,
        antiphoton => photons::antiphoton::Params,
        off => crate::ecs::Off,
    },
    /// Shadow photons along the global pass's light rays (Jensen & Christensen 1995).
    shadow_photons: ShadowPhotonsVariant in ShadowPhotons = all_hits {
        recursive => shadow_photons::recursive::Params,
        all_hits => shadow_photons::all_hits::Params,
        off => crate::ecs::Off,
    },
    /// Shadow-photon classification of shading points, per light, before shadow rays.
    shadow_test: ShadowTestVariant in Shade = off {
        full => shadow_test::full::Params,
        no_direct => shadow_test::no_direct::Params,
        off => crate::ecs::Off,
    },
    /// Merging photons of the global map, or precomputed radiance photons (issue 5).
    cache: CacheVariant in Cache = off {
        off => crate::ecs::Off,
        merge_sum => cache::merge_sum::Params,
        merge_average => cache::merge_average::Params,
        radiance_photons => cache::radiance_photons::Params,
    },
    /// The kd-tree each photon map is stored in for shading.
    photon_tree: PhotonTreeVariant in PhotonTree = median {
        midpoint => photon_tree::midpoint::Params,
        median => photon_tree::median::Params,
        left_balanced => photon_tree::left_balanced::Params,
        hash_grid => photon_tree::hash_grid::Params,
    },
    /// How photons are selected for a density estimate.
    gather: GatherVariant in Shade = knn {
        knn => gather::knn::Params,
        radius_grow => gather::radius_grow::Params,
    },
    /// Primary rays and their closest hits.
    camera_hits: CameraHitsVariant in CameraHits = pinhole {
        pinhole => camera_hits::pinhole::Params,
    },
    /// How each pixel's radiance is estimated.
    shade: ShadeVariant in Shade = final_gather {
        direct => shade::direct::Params,
        path => shade::path::Params,
        photon_direct_vis => shade::photon_direct_vis::Params,
        final_gather => shade::final_gather::Params,
        sppm => shade::sppm::Params,
    },
}
