//! Stochastic progressive photon mapping (Hachisuka & Jensen 2009) as building blocks:
//! the camera pass that finds each pixel's visible point, the photon pass whose
//! landings are paired with the visible points through a per-pass hash grid over either
//! side ([`landing_grid`]: each point gathers; [`grid`]: each landing scatters), and the
//! per-pixel statistics ([`pixel`]). The `sppm` shading variant (`systems/shade/sppm.rs`) runs
//! them in turn.
//!
//! Light transport split (what each pass estimates):
//! - the camera pass adds emission and the backdrop seen along the camera path (through
//!   mirror/glossy bounces), and direct light at the visible point by
//!   [`direct_light`](crate::render::direct_light) (light + cosine sampling with MIS):
//!   Hachisuka & Jensen's "Ld" term, unbiased per pass;
//! - photons therefore carry only light that has bounced at least once (a photon's
//!   first landing is skipped; L S+ D caustic photons are kept), so nothing is counted
//!   twice.
pub mod grid;
pub mod landing_grid;
pub mod pixel;

use glam::Vec3;

use crate::ecs::RayCounters;
use crate::geometry::{Hit, Ray, TraversalStats};
use crate::photon_map::PhotonFilter;
use crate::render::direct_light;
use crate::render::photon_trace::{PassKind, emit, trace_photon};
use crate::sampling::{Rng, StreamKey};
use crate::scene::Scene;
use grid::VisiblePointGrid;
use landing_grid::{LandingGrid, SppmLanding};

/// Photon-map id of SPPM's photon streams (0 and 1 are the global and caustic maps of
/// the `standard` photon stage), so SPPM's photons are independent of theirs.
pub const PHOTON_MAP_ID: u64 = 2;

/// A pixel's visible point in one pass: the first diffuse vertex of its camera path.
#[derive(Clone, Copy, Debug)]
pub struct VisiblePoint {
    pub p: Vec3,
    /// Geometric normal facing the camera path.
    pub n: Vec3,
    /// Path throughput times the Lambertian BRDF, β·kd/π: a photon of power Φ arriving
    /// here from above the surface adds β·f·Φ to the pixel's flux.
    pub weight: Vec3,
}

/// What a camera path found.
#[derive(Clone, Copy, Debug, Default)]
pub struct CameraPoint {
    pub vp: Option<VisiblePoint>,
    /// Emission, backdrop and direct light along the path.
    pub ld: Vec3,
}

/// Follows a camera path from `ray` (whose closest hit is `hit`) through mirror and
/// glossy bounces to its first diffuse vertex. At a surface with both a diffuse and a
/// specular lobe one lobe is picked by [`Bsdf::diffuse_probability`](crate::material::Bsdf::diffuse_probability)
/// and weighted by its inverse: over passes, both lobes are estimated (pixels share
/// their statistics among all the visible points their samples find, SPPM §4).
pub fn camera_path(scene: &Scene, mut ray: Ray, mut hit: Option<Hit>, max_depth: u32, shadow_samples: u32, rng: &mut Rng, c: &mut RayCounters) -> CameraPoint {
    let mut beta = Vec3::ONE;
    let mut ld = Vec3::ZERO;
    for depth in 0..=max_depth {
        let Some(h) = hit else {
            ld += beta * scene.miss_radiance(ray.d);
            break;
        };
        ld += beta * scene.emitted(&h);
        let bsdf = scene.bsdf(&h);
        let pd = if bsdf.has_diffuse() { bsdf.diffuse_probability() } else { 0.0 };
        // Glass and metal also need the number to choose reflection or refraction; the
        // seed's lobe alone does not (and seed scenes draw the numbers they always drew).
        let seed_lobe = matches!(bsdf.specular, crate::material::SpecularLobe::Seed);
        let u_lobe = if bsdf.has_specular() && (pd > 0.0 || !seed_lobe) { rng.f32() } else { 0.0 };
        if pd > 0.0 && u_lobe < pd {
            let b = beta / pd;
            ld += b * direct_light(scene, h.p, h.ng, -ray.d, &bsdf, shadow_samples, rng, c);
            return CameraPoint { vp: Some(VisiblePoint { p: h.p, n: h.ng, weight: b * bsdf.f_diffuse() }), ld };
        }
        if !bsdf.has_specular() || depth == max_depth {
            break;
        }
        // The specular lobe, chosen with probability 1 − pd (its weight carries 1/(1 − pd)).
        let Some(s) = bsdf.sample(-ray.d, h.ng, pd.max(u_lobe), rng.vec2(), crate::material::Transport::Radiance) else { break };
        beta *= s.weight;
        if !(beta.max_element() > 0.0) || !beta.is_finite() {
            break;
        }
        ray = crate::render::specular::next_ray(&h, &s);
        c.secondary_rays += 1;
        let mut st = TraversalStats::default();
        hit = scene.bvh.closest_hit(&ray, f32::INFINITY, &mut st);
        c.bvh_nodes_visited += st.nodes_visited;
        c.prim_tests += st.prim_tests;
    }
    CameraPoint { vp: None, ld }
}

/// Photons per parallel chunk of a photon pass.
const CHUNK: u64 = 4096;

/// Casts `n` photons (pass `pass`) and returns, in photon order, every landing after the
/// first bounce (direct light is the camera pass's; L S+ D caustic landings are kept), and
/// the pass's ray counts. Chunks run in parallel and are joined in chunk order, so the
/// list is the same for any thread count. The photons do not depend on the camera paths,
/// so a pass may cast them before or after its camera pass.
pub fn cast_landings(scene: &Scene, seed: u64, pass: u64, n: u64, max_bounces: u32) -> (Vec<SppmLanding>, RayCounters) {
    use rayon::prelude::*;
    let kind = PassKind::Global { store_direct: false };
    let parts: Vec<(Vec<SppmLanding>, RayCounters)> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|ci| {
            let _span = tracing::info_span!("photon_chunk", map = PHOTON_MAP_ID, chunk = ci, pass).entered();
            let mut out = Vec::new();
            let mut c = RayCounters::default();
            for i in ci * CHUNK..((ci + 1) * CHUNK).min(n) {
                let mut rng = Rng::new(seed, StreamKey::Photon { map: PHOTON_MAP_ID, pass, index: i });
                let Some(e) = emit(scene, n, &mut rng) else { continue };
                trace_photon(scene, e, kind, max_bounces, &mut rng, &mut c, &mut |l| {
                    out.push(SppmLanding { position: l.position, direction: l.direction, normal: l.normal, power: l.power });
                });
            }
            (out, c)
        })
        .collect();
    crate::ecs::rows::concat_parts(parts)
}

/// Does a photon landing `l` count for visible point `vp`, once it is within the
/// point's radius? It must arrive from above the point's surface (the BRDF is zero
/// otherwise) and have landed on a surface facing the same way (the framework's normal
/// test, [`PhotonFilter::DEFAULT_MIN_COS`]).
#[inline(always)]
pub fn landing_counts(vp: &VisiblePoint, l: &SppmLanding) -> bool {
    // Written as the negation of the rejection test, so a NaN counts as it always has.
    !(vp.n.dot(-l.direction) <= 0.0 || vp.n.dot(l.normal) < PhotonFilter::DEFAULT_MIN_COS)
}

/// The scatter side (Hachisuka & Jensen 2009; pbrt-v4): every landing looks itself up in
/// `grid`, a hash grid over this pass's visible points `vps`, and adds to `phi[i]` /
/// `m[i]` the weighted flux and count of each point `i` it counts for. Chunks of
/// landings run in parallel and record their contributions; the sums are then made in
/// landing order, so the result is the same for any thread count, with no locks or
/// atomics in the parallel part. Returns the number of contributions.
pub fn scatter_landings(grid: &VisiblePointGrid, vps: &[Option<VisiblePoint>], landings: &[SppmLanding], phi: &mut [Vec3], m: &mut [u32]) -> u64 {
    use rayon::prelude::*;
    let parts: Vec<Vec<(u32, Vec3)>> = landings
        .par_chunks(CHUNK as usize)
        .map(|chunk| {
            let mut out = Vec::new();
            for l in chunk {
                grid.for_each_within(l.position, |vi| {
                    if let Some(vp) = &vps[vi as usize]
                        && landing_counts(vp, l)
                    {
                        out.push((vi, vp.weight * l.power));
                    }
                });
            }
            out
        })
        .collect();
    let mut contributions = 0u64;
    for contribs in parts {
        contributions += contribs.len() as u64;
        for (vi, f) in contribs {
            phi[vi as usize] += f;
            m[vi as usize] += 1;
        }
    }
    contributions
}

/// The gather side ([`landing_grid`]): the weighted flux and count of the landings that
/// count for `vp` within `radius`, summed in landing order (so equal, bit for bit, to
/// what [`scatter_landings`] gives the same point). Counts the query in
/// `c.gather_queries`.
#[inline]
pub fn gather_landings(
    grid: &LandingGrid,
    landings: &[SppmLanding],
    vp: &VisiblePoint,
    radius: f32,
    scratch: &mut Vec<u32>,
    c: &mut RayCounters,
) -> (Vec3, u32) {
    let (mut phi, mut m) = (Vec3::ZERO, 0u32);
    c.gather_queries += 1;
    grid.for_each_within(vp.p, radius, scratch, |i| {
        let l = &landings[i as usize];
        if landing_counts(vp, l) {
            phi += vp.weight * l.power;
            m += 1;
        }
    });
    (phi, m)
}

/// Photons per gather in the first pass that the automatic initial radius aims at.
pub const AUTO_PHOTONS_PER_GATHER: f64 = 8.0;

/// The automatic initial radius: the disc that holds about
/// [`AUTO_PHOTONS_PER_GATHER`] photons of one pass if the pass's photons spread evenly
/// over the scene's surface area, capped at a tenth of the scene's bounding diagonal.
pub fn auto_initial_radius(scene: &Scene, photons_per_pass: u64) -> f32 {
    let area: f64 = scene.bvh.prims().iter().map(|p| crate::geometry::shapes::area(&p.shape) as f64).filter(|a| a.is_finite()).sum();
    let b = scene.bvh.bounds();
    let diag = (b.max - b.min).length();
    let diag = if diag.is_finite() && diag > 0.0 { diag } else { 1.0 };
    let r = (AUTO_PHOTONS_PER_GATHER * area / (std::f64::consts::PI * photons_per_pass.max(1) as f64)).sqrt() as f32;
    if r.is_finite() && r > 0.0 { r.min(0.1 * diag) } else { 0.01 * diag }
}
