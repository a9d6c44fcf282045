//! The registry: every stage slot, its stage, its default and its variants. This is the
//! only place that knows every variant; adding one is one line here.
use crate::systems::*;

crate::define_stages! {
    /// Photon casting into the global and caustic maps.
    photons: PhotonsVariant in Photons = standard {
        standard => photons::standard::Params,
        off => crate::ecs::Off,
    },
    /// Primary rays and their closest hits.
    camera_hits: CameraHitsVariant in CameraHits = pinhole {
        pinhole => camera_hits::pinhole::Params,
    },
    /// How each pixel's radiance is estimated.
    shade: ShadeVariant in Shade = path {
        direct => shade::direct::Params,
        path => shade::path::Params,
    },
}
