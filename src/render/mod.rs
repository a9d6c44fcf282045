//! Light-transport building blocks shared by the shading variants: camera samples,
//! next-event estimation, the per-pixel sample loop.
pub mod antiphoton_trace;
pub mod direct_light;
pub mod direct_light_ratio;
pub mod merge_grid;
pub mod merge_pass;
pub mod photon_casting;
pub mod photon_lookup;
pub mod photon_maps;
pub mod photon_pool;
pub mod photon_store;
pub mod photon_trace;
pub mod pixel_loop;
pub mod polygon_irradiance;
pub mod projection_map;
pub mod radiance_cache;
pub mod ratio_filter;
pub mod shadow_classify;
pub mod shadow_photon_cast;
pub mod shadow_rays_image;
pub mod specular;
pub mod sppm;

pub use direct_light::direct_light_tested;
pub use direct_light::{direct_light, direct_light_mis};
pub use pixel_loop::{PixelSample, camera_sample, shade_pixels, shade_pixels_with};
