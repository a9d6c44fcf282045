//! Tracing one photon path from the lights (Jensen 2001, §5.1–5.2): emission by power,
//! Russian roulette on the surface reflectance so stored power stays unbiased (§5.2.2).
use crate::ecs::RayCounters;
use crate::geometry::{Hit, Ray, TraversalStats, offset_ray_origin};
use crate::material::light::LightTriangle;
use crate::sampling::{Frame, Rng, cosine_hemisphere};
use crate::scene::Scene;
use glam::Vec3;
use std::f32::consts::PI;

/// Which photons a pass keeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PassKind {
    /// The global map: every photon landing on a diffuse surface after at least one
    /// bounce, and, if asked, direct photons. Pure specular paths (L S+ D) are kept and
    /// flagged (`Landing::specular_path`): Jensen's global map holds all light, and the
    /// first-hit estimate leaves them to the caustic map.
    Global { store_direct: bool },
    /// The caustic map: L S+ D paths only, ending at their first diffuse surface.
    Caustic,
    /// [`PassKind::Caustic`] with photons emitted toward the specular objects only
    /// ([`ProjectionMap`](crate::render::projection_map::ProjectionMap)): same expected
    /// map, far fewer photons wasted on diffuse first hits.
    CausticProjected,
}

impl PassKind {
    /// A caustic-map pass (L S+ D paths only).
    pub fn is_caustic(self) -> bool {
        matches!(self, PassKind::Caustic | PassKind::CausticProjected)
    }
}

/// A photon landing on a diffuse surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Landing {
    pub position: Vec3,
    /// Direction of travel (into the surface).
    pub direction: Vec3,
    pub power: Vec3,
    /// Geometric normal facing the incoming photon.
    pub normal: Vec3,
    pub bounce: u8,
    pub light: u16,
    /// The path so far was purely specular (L S* D).
    pub specular_path: bool,
}

/// An emitted photon ray with its power, before any hit.
pub struct Emission {
    pub ray: Ray,
    pub power: Vec3,
    pub light: u16,
}

/// Where a photon leaves the lights: an emitting triangle chosen by power, a point on it
/// uniform by area, and the triangle's selection probability (> 0). Shared by every
/// emission strategy, so they draw the same numbers for the same photon.
pub fn emission_point<'s>(scene: &'s Scene, rng: &mut Rng) -> Option<(&'s LightTriangle, Vec3, f32)> {
    let (tri, _) = scene.lights.choose(rng.f32())?;
    let t = &scene.lights.tris[tri];
    let (b0, b1) = crate::sampling::uniform_triangle(rng.vec2());
    let p = t.p0 + t.e1 * b1 + t.e2 * (1.0 - b0 - b1);
    let p_sel = scene.lights.select_pdf(tri);
    (p_sel > 0.0).then_some((t, p, p_sel))
}

/// Emits photon `i` of `n`: light chosen by power, point uniform by area, direction
/// cosine-distributed about the (one-sided) emitter normal. Power Φ = Le·π·A / (p_sel·n).
pub fn emit(scene: &Scene, n: u64, rng: &mut Rng) -> Option<Emission> {
    let (t, p, p_sel) = emission_point(scene, rng)?;
    let d = Frame::from_normal(t.n).to_world(cosine_hemisphere(rng.vec2())).normalize_or(t.n);
    let power = t.le * (PI * t.area / (p_sel * n as f32));
    Some(Emission { ray: Ray::new(offset_ray_origin(p, t.n), d), power, light: t.light_id })
}

/// Russian-roulette probabilities of a diffuse and a specular bounce for a photon of
/// `power` at a surface with diffuse reflectance `kd` and specular reflectance `ks`
/// (Jensen 2001 §5.2.2, Eqs. 5.9–5.10): P_d = max_c(kd_c Φ_c) / max_c Φ_c, and P_s alike;
/// the caller scales the power by reflectance / P of the lobe taken.
///
/// Weighting by the photon's own power keeps the largest channel of the scaled power
/// equal to the incoming one, so power never grows along a path. The plain mean
/// reflectance (kd_r + kd_g + kd_b) / 3 looks the same in expectation but multiplied the
/// red channel by 2.5 at each bounce off a red wall (kd ≈ (0.63, 0.07, 0.05)): paths
/// bouncing red–white–red–white carried 15x the emitted power, and a few such photons
/// made blotches of radiance 14 instead of 1 on the Cornell box's red wall (seed 7).
/// Antiphotons carry negative power: the magnitude counts.
pub fn roulette_probabilities(kd: Vec3, ks: Vec3, power: Vec3) -> (f32, f32) {
    let phi = power.abs();
    let m = phi.max_element();
    if !(m > 0.0) || !m.is_finite() {
        return (0.0, 0.0);
    }
    let pd = (kd * phi).max_element() / m;
    let ps = (ks * phi).max_element() / m;
    let total = pd + ps;
    if total > 1.0 { (pd / total, ps / total) } else { (pd.max(0.0), ps.max(0.0)) }
}

/// The photon's next bounce by Russian roulette over the lobes ([`roulette_probabilities`]):
/// `(wi, power scale, took the diffuse lobe)`, or `None` when the photon is absorbed.
/// Draws one number for the roulette, then the lobe's direction.
pub fn roulette_scatter(bsdf: crate::material::Bsdf, ng: Vec3, wo: Vec3, power: Vec3, rng: &mut Rng) -> Option<(Vec3, Vec3, bool)> {
    let (pd, ps) = roulette_probabilities(bsdf.kd, bsdf.ks, power);
    let u = rng.f32();
    if u < pd {
        let wi = Frame::from_normal(ng).to_world(cosine_hemisphere(rng.vec2())).normalize_or(ng);
        Some((wi, bsdf.kd / pd, true))
    } else if u < pd + ps {
        let spec = crate::material::Bsdf { kd: Vec3::ZERO, ..bsdf };
        // The specular-only BSDF picks its lobe with probability 1, so `weight` is its
        // reflectance-weighted throughput; the roulette probability replaces the lobe's
        // own mean reflectance.
        spec.sample(wo, ng, 0.5, rng.vec2()).map(|s| (s.wi, s.weight / ps, false))
    } else {
        None
    }
}

/// A photon path between two bounces: what its next bounce needs.
#[derive(Clone, Copy, Debug)]
pub struct PhotonPath {
    pub ray: Ray,
    pub power: Vec3,
    pub light: u16,
    /// Every bounce so far was specular (L S* so far).
    pub specular_path: bool,
    /// Bounces before the next hit (0 = the emitted ray).
    pub bounce: u32,
}

impl From<Emission> for PhotonPath {
    fn from(e: Emission) -> PhotonPath {
        PhotonPath { ray: e.ray, power: e.power, light: e.light, specular_path: true, bounce: 0 }
    }
}

/// One bounce of `path` at its ray's closest `hit`: stores the landing the pass keeps, and
/// returns whether the path goes on (then `path` holds its next ray and power).
pub fn bounce_at(
    scene: &Scene,
    path: &mut PhotonPath,
    hit: Option<Hit>,
    kind: PassKind,
    max_bounces: u32,
    rng: &mut Rng,
    store: &mut impl FnMut(Landing),
) -> bool {
    let Some(h) = hit else { return false };
    let bsdf = scene.bsdf(&h);
    let bounce = path.bounce;
    if bsdf.has_diffuse() {
        let landing = Landing {
            position: h.p,
            direction: path.ray.d,
            power: path.power,
            normal: h.ng,
            bounce: bounce.min(255) as u8,
            light: path.light,
            specular_path: path.specular_path,
        };
        match kind {
            PassKind::Caustic | PassKind::CausticProjected => {
                // The diffuse part of the surface receives the caustic; a specular
                // part may still carry the photon on (chosen by roulette below).
                if bounce > 0 && path.specular_path {
                    store(landing);
                }
            }
            PassKind::Global { store_direct } => {
                if bounce > 0 || store_direct {
                    store(landing);
                }
            }
        }
    }
    if bounce >= max_bounces {
        return false;
    }
    let Some((wi, scale, diffuse)) = roulette_scatter(bsdf, h.ng, -path.ray.d, path.power, rng) else { return false };
    if diffuse {
        if kind.is_caustic() {
            return false; // caustic paths end at their first diffuse bounce
        }
        path.specular_path = false;
    }
    path.power *= scale;
    if !(path.power.max_element() > 0.0) || !path.power.is_finite() {
        return false;
    }
    path.ray = Ray::new(offset_ray_origin(h.p, h.ng), wi);
    path.bounce += 1;
    true
}

/// Traces one photon path, calling `store` for each landing the pass keeps.
pub fn trace_photon(scene: &Scene, emission: Emission, kind: PassKind, max_bounces: u32, rng: &mut Rng, c: &mut RayCounters, store: &mut impl FnMut(Landing)) {
    trace_path(scene, PhotonPath::from(emission), kind, max_bounces, rng, c, store)
}

/// [`trace_photon`] from a path state.
fn trace_path(scene: &Scene, mut path: PhotonPath, kind: PassKind, max_bounces: u32, rng: &mut Rng, c: &mut RayCounters, store: &mut impl FnMut(Landing)) {
    loop {
        let mut st = TraversalStats::default();
        let hit = scene.bvh.closest_hit(&path.ray, f32::INFINITY, &mut st);
        c.secondary_rays += 1;
        c.bvh_nodes_visited += st.nodes_visited;
        c.prim_tests += st.prim_tests;
        if !bounce_at(scene, &mut path, hit, kind, max_bounces, rng, store) {
            return;
        }
    }
}

/// Traces a chunk of photon paths bounce by bounce (a wavefront): each bounce's rays go to
/// the BVH together through [`Bvh::closest_hits`](crate::geometry::Bvh::closest_hits),
/// which keeps several incoherent traversals in flight so their cache misses overlap
/// (docs/bvh.md). Each path keeps its own random stream and runs the same
/// [`bounce_at`] as [`trace_photon`]; the landings are put back in photon order (a
/// stable sort by photon, whose own landings come bounce by bounce), so `out` receives
/// exactly what tracing the photons one by one gives.
pub fn trace_wavefront(scene: &Scene, mut paths: Vec<(PhotonPath, Rng, u32)>, kind: PassKind, max_bounces: u32, c: &mut RayCounters, out: &mut Vec<Landing>) {
    let mut tagged: Vec<(u32, Landing)> = Vec::with_capacity(paths.len());
    let mut rays: Vec<Ray> = Vec::with_capacity(paths.len());
    let mut hits: Vec<Option<Hit>> = Vec::with_capacity(paths.len());
    while !paths.is_empty() {
        rays.clear();
        rays.extend(paths.iter().map(|p| p.0.ray));
        let mut st = TraversalStats::default();
        scene.bvh.closest_hits(&rays, f32::INFINITY, &mut st, &mut hits);
        c.secondary_rays += rays.len() as u64;
        c.bvh_nodes_visited += st.nodes_visited;
        c.prim_tests += st.prim_tests;
        // Keep the paths that go on, in order, at the front.
        let mut kept = 0;
        for j in 0..paths.len() {
            let (path, rng, index) = &mut paths[j];
            let index = *index;
            if bounce_at(scene, path, hits[j], kind, max_bounces, rng, &mut |l| tagged.push((index, l))) {
                paths.swap(kept, j);
                kept += 1;
            }
        }
        paths.truncate(kept);
    }
    tagged.sort_by_key(|t| t.0);
    out.extend(tagged.into_iter().map(|t| t.1));
}

/// Casts `n` photons of one pass in parallel on the current rayon pool. Photon `i` uses
/// its own random stream, and the landings come back in photon order, so the result is
/// the same for any thread count.
pub fn cast_pass(scene: &Scene, seed: u64, map: u64, n: u64, kind: PassKind, max_bounces: u32) -> (Vec<Landing>, RayCounters) {
    let mut all = Vec::new();
    let counters = cast_pass_batched(scene, seed, map, n, kind, max_bounces, |batch| batch.iter().for_each(|part| all.extend_from_slice(part)));
    (all, counters)
}

/// Scenes whose BVH holds at least this many bytes trace photons as a wavefront
/// ([`trace_wavefront`]). Its batched traversal overlaps cache misses, which pays once the
/// BVH outgrows a core's 2 MiB L2 (incoherent rays 1.34–1.43x, docs/bvh.md); on the
/// seed's scenes (a few KB of BVH, always cached) the batching only costs: Cornell box
/// photon casting measured 0.50 → 0.55–0.60 s with it. With a 100k-triangle torus in the
/// Cornell box (23 MB of BVH), 10⁶ photons: 2.05–2.08 s one by one, 1.90–2.15 s (median
/// 1.90) as a wavefront — most photon rays there still hit the box's few walls.
pub const WAVEFRONT_MIN_BVH_BYTES: usize = 2 << 20;

/// Photons per parallel chunk (one random stream each, so chunking never changes results).
/// Small enough that a batch splits into several chunks: the thread that ran the previous
/// batch's `sink` then joins the tracing for the rest of the batch instead of waiting at
/// the batch's join for one long chunk (8192-photon chunks, two per batch, left the
/// second thread ~17 % idle in the ring's 3M-photon casting; 2048 × 8: ~10 %).
const CHUNK: u64 = 2048;
/// Smaller casts get smaller chunks (down to [`MIN_CHUNK`]), so that they too run in
/// several batches: the photon pool is sized by the first batch and reused by the rest,
/// and a spawn costs ~10x an overwrite plus the first touch of its table memory. With
/// 2048-photon chunks a 20k-photon Cornell cast was two batches, the first spawning ~80 %
/// of the entities.
const MIN_CHUNK: u64 = 256;

/// Photons per chunk for a cast of `n`: about 1/64 of it, between [`MIN_CHUNK`] and
/// [`CHUNK`] (8 batches of 8 chunks).
fn chunk_size(n: u64) -> u64 {
    (n / 64).clamp(MIN_CHUNK, CHUNK)
}
/// Chunks traced in parallel before their landings go to the sink: bounds the landings
/// (two batches: one traced, one being stored) and photon entities (one batch) alive at
/// once, whatever `n` is: 8 chunks × 2048 photons × up to ~4 stores per photon (closed
/// Cornell box) ≈ 65k landings of 56 B, and as many pooled entities
/// (`render::photon_pool`), which the next batch reuses. Small batches keep the pool, and
/// with it the bevy tables first touched, small; the sink of one batch runs on one thread
/// while the other traces the next batch's first chunk.
const CHUNKS_PER_BATCH: u64 = 8;

/// [`cast_pass`] that hands the landings to `sink` batch by batch, in photon order, instead
/// of returning them all: the caller can move each batch into its own storage (the ECS
/// world) and the full landing array never exists. This is what keeps peak memory per
/// photon near the ECS's own cost (≤ 128 B per stored photon). A batch is its chunks' landing lists, in
/// chunk order: joining them into one array first was a serial copy per batch into
/// ~3 MB of fresh memory (a big block is its own mapping, returned to the kernel when
/// freed), which held the Cornell box's 2-thread casting at ~1.8x.
///
/// `sink` runs on the calling thread while the pool traces the next batch
/// (`rayon::join`): the ECS insertion is serial, and run after the tracing it held 2-thread
/// casting well under 2x (it was ~25 % of casting's CPU time on the ring). The batches
/// still reach `sink` in order and hold the same photons whatever the thread count.
pub fn cast_pass_batched(
    scene: &Scene,
    seed: u64,
    map: u64,
    n: u64,
    kind: PassKind,
    max_bounces: u32,
    mut sink: impl FnMut(&[Vec<Landing>]) + Send,
) -> RayCounters {
    use rayon::prelude::*;
    let chunk = chunk_size(n);
    let chunks = n.div_ceil(chunk);
    let projection = (kind == PassKind::CausticProjected).then(|| crate::render::projection_map::ProjectionMap::new(scene));
    let wavefront = scene.bvh.memory_bytes() >= WAVEFRONT_MIN_BVH_BYTES;
    let trace_batch = |first: u64| -> (Vec<Vec<Landing>>, RayCounters) {
        let parts: Vec<(Vec<Landing>, RayCounters)> = (first..(first + CHUNKS_PER_BATCH).min(chunks))
            .into_par_iter()
            .map(|ci| {
                let _span = tracing::info_span!("photon_chunk", map, chunk = ci).entered();
                let mut out = Vec::with_capacity(chunk as usize);
                let mut c = RayCounters::default();
                let paths: Vec<(PhotonPath, Rng, u32)> = (ci * chunk..((ci + 1) * chunk).min(n))
                    .filter_map(|i| {
                        let mut rng = Rng::new(seed, crate::sampling::StreamKey::Photon { map, pass: 0, index: i });
                        let e = match &projection {
                            Some(targets) => targets.emit(scene, n, &mut rng),
                            None => emit(scene, n, &mut rng),
                        };
                        e.map(|e| (PhotonPath::from(e), rng, (i - ci * chunk) as u32))
                    })
                    .collect();
                if wavefront {
                    trace_wavefront(scene, paths, kind, max_bounces, &mut c, &mut out);
                } else {
                    for (path, mut rng, _) in paths {
                        trace_path(scene, path, kind, max_bounces, &mut rng, &mut c, &mut |l| out.push(l));
                    }
                }
                (out, c)
            })
            .collect();
        let counters = parts.iter().fold(RayCounters::default(), |a, p| a + p.1);
        (parts.into_iter().map(|p| p.0).collect(), counters)
    };
    let mut counters = RayCounters::default();
    let mut pending: Option<Vec<Vec<Landing>>> = None;
    for first in (0..chunks).step_by(CHUNKS_PER_BATCH as usize) {
        // A cancelled run casts no further batch (the pipeline stops after this stage).
        if crate::ecs::cancel::requested() {
            break;
        }
        let (_, (batch, c)) = rayon::join(
            || {
                if let Some(b) = pending.take() {
                    sink(&b);
                }
            },
            || trace_batch(first),
        );
        counters += c;
        pending = Some(batch);
    }
    if let Some(b) = pending {
        sink(&b);
    }
    counters
}

#[cfg(test)]
mod tests {
    use super::{CHUNK, MIN_CHUNK, chunk_size, roulette_probabilities};

    /// A small cast still runs in several batches (so the photon pool is reused), a big
    /// one in full-size chunks; every photon lands in exactly one chunk.
    #[test]
    fn chunks_shrink_for_small_casts() {
        let batches = |n: u64| n.div_ceil(chunk_size(n)).div_ceil(super::CHUNKS_PER_BATCH);
        assert!(batches(20_000) >= 8, "{}", batches(20_000));
        assert_eq!(chunk_size(10_000_000), CHUNK);
        assert_eq!(chunk_size(100), MIN_CHUNK);
        for n in [1u64, 255, 20_000, 131_073] {
            assert!(n.div_ceil(chunk_size(n)) * chunk_size(n) >= n);
        }
    }
    use glam::Vec3;

    #[test]
    fn roulette_follows_the_photons_power() {
        // Grey surface: P_d is its reflectance whatever the photon's colour.
        let (pd, ps) = roulette_probabilities(Vec3::splat(0.5), Vec3::ZERO, Vec3::new(1.0, 0.2, 0.1));
        assert!((pd - 0.5).abs() < 1e-6 && ps == 0.0);
        // Mirror + diffuse summing above 1: normalised.
        let (pd, ps) = roulette_probabilities(Vec3::splat(0.6), Vec3::splat(0.6), Vec3::ONE);
        assert!((pd - 0.5).abs() < 1e-6 && (ps - 0.5).abs() < 1e-6);
        // Zero, NaN or negative (antiphoton) power: finite probabilities in [0, 1].
        for p in [Vec3::ZERO, Vec3::NAN, Vec3::new(-1.0, -0.5, -0.2)] {
            let (pd, ps) = roulette_probabilities(Vec3::splat(0.7), Vec3::splat(0.1), p);
            assert!(pd.is_finite() && ps.is_finite() && (0.0..=1.0).contains(&(pd + ps)), "{p}: {pd} {ps}");
        }
    }

    /// Bouncing between coloured walls never grows the photon's largest channel (the bug
    /// the mean-reflectance roulette had: red power x2.5 per bounce off a red wall).
    #[test]
    fn power_never_grows_along_a_path() {
        let walls = [Vec3::new(0.63, 0.065, 0.05), Vec3::splat(0.73), Vec3::new(0.05, 0.05, 0.6), Vec3::new(0.14, 0.45, 0.09)];
        for start in [Vec3::ONE, Vec3::new(1.0, 0.8, 0.6)] {
            let mut power = start;
            for bounce in 0..64 {
                let kd = walls[bounce % walls.len()];
                let (pd, _) = roulette_probabilities(kd, Vec3::ZERO, power);
                power *= kd / pd;
                assert!(power.max_element() <= start.max_element() * (1.0 + 1e-5), "bounce {bounce}: {power}");
                assert!(power.min_element() >= 0.0 && power.is_finite());
            }
        }
    }
}
