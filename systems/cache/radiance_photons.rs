//! `radiance_photons`: precomputed radiance photons (Christensen 1999, "Faster Photon Map
//! Global Illumination"). The cache stage picks a fixed fraction of the global photons
//! and spawns a [`CacheEntry`] at each; once the global tree exists the photon-tree stage
//! estimates their irradiance and builds a tree over them
//! ([`build_radiance_cache`](crate::render::radiance_cache::build_radiance_cache)); at
//! shading time every global-map read (final-gather hits, and the direct visualisation
//! of `photon_direct_vis`) takes the nearest entry with a compatible normal instead of a
//! k-nearest density estimate. See `src/render/radiance_cache.rs` for the method.
//!
//! Each photon is taken or not by a hash of its own quantised direction, surface normal
//! and bounce ([`chosen`]): a uniform subsample of fraction f of the photon density, as
//! Christensen's "every fourth", decided photon by photon. An earlier rule took every
//! k-th photon in spawn order; then one photon more or less anywhere (long photon paths
//! diverge with rounding, e.g. when the scene is scaled by 1e4) shifted every later
//! choice and gave a different entry set everywhere (tests/extreme_scale.rs found it).
use bevy_ecs::prelude::*;
use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::ecs::{CacheEntry, PlanContext, StageSystem};
use crate::photon_map::MapPhoton;
use crate::render::photon_maps::Kernel;
use crate::render::radiance_cache::RadianceCacheRequest;

#[derive(Clone, Debug, Serialize, Deserialize, Resource)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Fraction of the global photons that become radiance photons (Christensen: 1/4;
    /// smaller is faster to precompute and blurrier).
    pub fraction: f32,
    /// Largest distance from a lookup to its entry, scene units; farther lookups fall
    /// back to the full density estimate. 0 (the default): automatic, four times the
    /// mean nearest-entry distance 1/(2√ρ) at the entries' density ρ, so it shrinks as
    /// photons grow and follows the scene's scale (a fixed radius let lookups read entries
    /// across thin closed shells at any photon count: tests/extreme_geometry.rs).
    pub lookup_radius: f32,
    /// Largest angle between the lookup normal and the entry's normal, degrees.
    pub max_normal_angle_deg: f32,
    /// Kernel of the precomputed density estimate.
    pub kernel: Kernel,
    /// Also precompute entries without the direct photons, for shaders that read the
    /// global map that way (`photon_direct_vis`, `final_gather` with `gather_rays: 0`);
    /// without them those reads fall back to the full estimate. Off by default: where
    /// direct photons dominate, that estimate costs far more than the full one.
    pub indirect_entries: bool,
}

impl Default for Params {
    fn default() -> Self {
        Params { fraction: 0.125, lookup_radius: 0.0, max_normal_angle_deg: 45.0, kernel: Kernel::Box, indirect_entries: false }
    }
}

/// Is this photon a radiance photon at fraction `f`? A SplitMix64 hash of its
/// octahedral-quantised direction and normal (16 bits per coordinate: rounding moves a
/// unit vector across a cell boundary for well under 1 % of photons) and its bounce,
/// compared with f: independent of every other photon and of the spawn order.
pub fn chosen(direction: Vec3, normal: Vec3, bounce: u8, f: f64) -> bool {
    use crate::photon_map::octahedral::encode;
    chosen_codes(encode(direction), encode(normal), bounce, f)
}

/// [`chosen`] on the octahedral codes themselves, as a stored photon holds them: no
/// decode and re-encode per photon. Encoding a decoded code gives the code back (tested
/// below) except on the square's folded edge, where a code and its mirror name one
/// direction (a direction with a component below ~1e-8 of the fold can be stored as
/// either); there the two rules may pick differently (1 photon of the default
/// experiment's 570k), each still a function of the photon alone.
#[inline]
pub fn chosen_codes([d0, d1]: [u16; 2], [n0, n1]: [u16; 2], bounce: u8, f: f64) -> bool {
    let key = (d0 as u64) | (d1 as u64) << 16 | (n0 as u64) << 32 | (n1 as u64) << 48;
    let mut z = key ^ (bounce as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    ((z >> 11) as f64 / (1u64 << 53) as f64) < f
}

fn select(world: &mut World) {
    let f = world.resource::<Params>().fraction.clamp(0.0, 1.0) as f64;
    let Some(store) = world.get_resource::<crate::render::photon_store::PhotonStore>() else { return };
    // In parallel; `collect` keeps the store's order.
    use rayon::prelude::*;
    let entries: Vec<CacheEntry> = store
        .global
        .par_iter()
        .filter(|p| !p.has(MapPhoton::FLAG_SHADOW))
        .filter(|p| chosen_codes(p.dir_code(), p.normal_code(), p.bounce, f))
        .map(|p| CacheEntry { position: p.position(), normal: p.normal(), irradiance: Vec3::ZERO, irradiance_indirect: Vec3::ZERO })
        .collect();
    world.spawn_batch(entries);
}

impl StageSystem for Params {
    fn skip_reason(&self, ctx: &PlanContext) -> Option<String> {
        crate::render::photon_maps::photon_consumer_skip_reason(ctx)
    }
    fn install(&self, world: &mut World, schedule: &mut Schedule) {
        world.insert_resource(self.clone());
        world.insert_resource(RadianceCacheRequest {
            kernel: self.kernel,
            lookup_radius: self.lookup_radius,
            min_cos: self.max_normal_angle_deg.clamp(0.0, 180.0).to_radians().cos(),
            indirect_entries: self.indirect_entries,
        });
        schedule.add_systems(select);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hash takes the fraction of photons asked for, over random photons, and its
    /// choice for a photon does not depend on any other photon.
    #[test]
    fn takes_the_fraction_photon_by_photon() {
        let mut rng = crate::sampling::Rng::new(5, crate::sampling::StreamKey::Other { purpose: 93, index: 0 });
        let mut unit = || {
            let (z, a) = (2.0 * rng.f32() - 1.0, std::f32::consts::TAU * rng.f32());
            let r = (1.0 - z * z).max(0.0).sqrt();
            Vec3::new(r * a.cos(), r * a.sin(), z)
        };
        let photons: Vec<(Vec3, Vec3, u8)> = (0..40_000).map(|i| (unit(), unit(), (i % 5) as u8)).collect();
        for f in [0.125, 0.25, 0.5] {
            let taken = photons.iter().filter(|(d, n, b)| chosen(*d, *n, *b, f)).count() as f64;
            let want = photons.len() as f64 * f;
            // Binomial: 4 standard deviations.
            assert!((taken - want).abs() < 4.0 * (want * (1.0 - f)).sqrt(), "f {f}: took {taken}, want {want}");
        }
        assert!(photons.iter().all(|(d, n, b)| !chosen(*d, *n, *b, 0.0) && chosen(*d, *n, *b, 1.0)));
        // The same photon, its direction nudged by rounding-sized amounts: the same choice
        // for almost all photons.
        let kept = photons.iter().filter(|(d, n, b)| chosen(*d, *n, *b, 0.25) == chosen((*d * (1.0 + 3e-7)).normalize(), *n, *b, 0.25)).count();
        assert!(kept as f64 > 0.99 * photons.len() as f64, "{kept} of {}", photons.len());
    }

    /// Hashing a stored photon's codes picks what hashing its decoded vectors picks:
    /// encode(decode(c)) = c over random unit vectors, vectors in the coordinate planes
    /// and on the axes, and the vectors of every code on the square's edges and axes;
    /// and where it is not (a component within rounding of the fold), the code and what
    /// it comes back as name the same direction.
    #[test]
    fn stored_codes_round_trip_so_the_choice_is_unchanged() {
        use crate::photon_map::octahedral::{decode, encode};
        let mut rng = crate::sampling::Rng::new(7, crate::sampling::StreamKey::Other { purpose: 94, index: 0 });
        let mut vectors: Vec<Vec3> = (0..200_000).map(|_| Vec3::new(rng.f32() - 0.5, rng.f32() - 0.5, rng.f32() - 0.5)).collect();
        for k in 0..2000 {
            let (a, b) = ((k as f32 * 0.0031).sin(), (k as f32 * 0.0031).cos());
            vectors.extend([Vec3::new(a, b, 0.0), Vec3::new(a, 0.0, b), Vec3::new(0.0, a, b)]);
        }
        for s in [-1.0, 1.0] {
            vectors.extend([Vec3::X * s, Vec3::Y * s, Vec3::Z * s]);
        }
        for a in (0..=u16::MAX).step_by(3) {
            for b in [0, 1, 32767, 32768, 65534, 65535] {
                vectors.extend([decode([a, b]), decode([b, a])]);
            }
        }
        for v in [Vec3::new(0.6, -1e-9, -0.8), Vec3::new(-1e-9, 0.6, -0.8)] {
            let c = encode(v);
            assert_ne!(encode(decode(c)), c, "the fold's edge: {v} as {c:?}");
            assert_eq!(decode(encode(decode(c))), decode(c));
        }
        for v in vectors {
            let c = encode(v);
            assert_eq!(encode(decode(c)), c, "vector {v}, code {c:?}");
            let d = decode(c);
            for (bounce, f) in [(0, 0.125), (3, 0.5)] {
                assert_eq!(chosen_codes(c, c, bounce, f), chosen(d, d, bounce, f));
            }
        }
    }
}
