//! The swappable algorithm systems and their registry: every stage slot, the stage it
//! runs in, its default and its variants. This is the only place that knows every
//! variant. A variant is one file, `systems/<slot>/<variant>.rs`, whose `Params` (its
//! parameters, with serde defaults) implements [`StageSystem`](crate::ecs::StageSystem),
//! and one line here; the macro declares the module, the experiment syntax, `--set`,
//! `photonlab stages`, and the lists the shared test suites iterate.

crate::define_stages! {
    /// Photon casting from the lights into the global and caustic maps.
    photons: PhotonsVariant in Photons = standard {
        standard,
        antiphoton,
        off = crate::ecs::Off,
    },
    /// Shadow photons along the global pass's light rays (Jensen & Christensen 1995).
    shadow_photons: ShadowPhotonsVariant in ShadowPhotons = all_hits {
        recursive,
        all_hits,
        off = crate::ecs::Off,
    },
    /// Shadow-photon classification of shading points, per light, before shadow rays.
    shadow_test: ShadowTestVariant in Shade = off {
        full,
        no_direct,
        off = crate::ecs::Off,
    },
    /// Between casting and the tree: merging photons of the global map (the seed's §3.3,
    /// Ward 1988), or precomputed radiance photons (Christensen 1999).
    cache: CacheVariant in Cache = off {
        off = crate::ecs::Off,
        merge_sum,
        merge_average,
        radiance_photons,
    },
    /// The tree each photon map is stored in for shading (each variant takes the photons
    /// by value and stores them in its own order).
    photon_tree: PhotonTreeVariant in PhotonTree = median {
        midpoint,
        median,
        left_balanced,
        hash_grid,
    },
    /// How photons are selected for a density estimate.
    gather: GatherVariant in Shade = knn {
        knn,
        radius_grow,
        fixed_radius,
    },
    /// Primary rays and their closest hits.
    camera_hits: CameraHitsVariant in CameraHits = pinhole {
        pinhole,
    },
    /// How each pixel's radiance is estimated.
    shade: ShadeVariant in Shade = final_gather {
        direct,
        path,
        photon_direct_vis,
        final_gather,
        sppm,
    },
}
