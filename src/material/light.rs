//! Area lights: the emissive triangles of the scene, chosen in proportion to their power
//! and sampled uniformly by area (pbrt-v4 §12.2, `DiffuseAreaLight`, one-sided).
use crate::geometry::{Primitive, Shape};
use crate::sampling::spherical_triangle::{self, SphericalTriangle};
use crate::sampling::uniform_triangle;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

use super::luminance;

/// Light triangles subtending less than this solid angle (sr) from the shading point are
/// sampled by area, not by solid angle ([`Lights::sample_from`]). Why: a triangle within
/// a cone of half-angle θ seen head-on has 1/r² varying by cos²θ across it; at 0.1 sr
/// (θ ≈ 10°) that is 3 %, so area sampling is as quiet and skips the spherical
/// triangle's trigonometry (the ring's light, ~0.02 sr from the scene, stays on area
/// sampling). At least the f32 precision bound `spherical_triangle::MIN_SOLID_ANGLE`.
pub const SOLID_ANGLE_SAMPLING_MIN: f32 = 0.1;
const _: () = assert!(SOLID_ANGLE_SAMPLING_MIN >= spherical_triangle::MIN_SOLID_ANGLE);

#[derive(Clone, Copy, Debug)]
pub struct LightTriangle {
    pub p0: Vec3,
    pub e1: Vec3,
    pub e2: Vec3,
    /// Unit normal: the side that emits.
    pub n: Vec3,
    pub area: f32,
    /// Centre and radius of a sphere holding the triangle (its centroid and farthest
    /// vertex), for [`Lights::sample_from`]'s cheap far-away test.
    pub centroid: Vec3,
    pub radius: f32,
    /// Emitted radiance.
    pub le: Vec3,
    /// Index of the primitive in BVH order.
    pub prim: u32,
    /// Index of the light source (a seed `f` quad gives two triangles of one source; we
    /// count each emissive material group as one light id for per-light statistics).
    pub light_id: u16,
}

impl LightTriangle {
    /// Does the triangle certainly subtend less than `max_sr` from `p`? Bounded by its
    /// bounding sphere's cone, π r² / (d² − r²); false from inside the sphere.
    #[inline]
    pub fn subtends_less_than(&self, p: Vec3, max_sr: f32) -> bool {
        let (d2, r2) = ((p - self.centroid).length_squared(), self.radius * self.radius);
        d2 > r2 && PI * r2 < max_sr * (d2 - r2)
    }
}

#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    pub p: Vec3,
    pub n: Vec3,
    pub le: Vec3,
    /// Area density of this point, including the choice of triangle (1/m²).
    pub pdf_area: f32,
    pub tri: u32,
    pub light_id: u16,
}

#[derive(Clone, Debug, Default)]
pub struct Lights {
    pub tris: Vec<LightTriangle>,
    /// Cumulative selection probabilities (last = 1).
    cdf: Vec<f32>,
    /// For every BVH primitive: its index into `tris`, or u32::MAX.
    prim_to_tri: Vec<u32>,
    /// Total emitted power Φ = Σ π·A·Le (one-sided Lambertian emitters), RGB.
    pub total_power: Vec3,
    /// Number of distinct light ids.
    pub num_lights: usize,
    /// Sample every triangle by area, never by solid angle (`light_sampling: area`).
    pub area_only: bool,
    /// Shading points estimate direct light by the ratio estimator (closed-form
    /// unshadowed light times the shadow rays' visible fraction; `direct_light: ratio`,
    /// [`crate::render::direct_light_ratio`]).
    pub ratio: bool,
    /// The triangles merged back into the planar polygons (split quads) they came from,
    /// for the closed form of the ratio estimator ([`super::light_polygon`]).
    pub polygons: Vec<super::light_polygon::LightPolygon>,
}

impl Lights {
    /// Collects the emissive triangles of `prims`, visited in `order` (indices into
    /// `prims`; the scene's own order, so that the light list and its CDF — and with
    /// them which triangle a light sample picks — do not depend on how a BVH ordered its
    /// primitives). `emitted(material)` gives each material's radiance; `light_id(prim)`
    /// groups triangles into light sources.
    pub fn build(prims: &[Primitive], order: &[usize], emitted: impl Fn(u32) -> Vec3, light_id: impl Fn(usize) -> u16) -> Lights {
        let mut tris = Vec::new();
        let mut prim_to_tri = vec![u32::MAX; prims.len()];
        for (i, prim) in order.iter().filter_map(|&i| Some((i, prims.get(i)?))) {
            let le = emitted(prim.material);
            if le.max_element() <= 0.0 {
                continue;
            }
            if let Shape::Triangle { p, .. } = prim.shape {
                let e1 = p[1] - p[0];
                let e2 = p[2] - p[0];
                let c = (p[1] - p[0]).cross(p[2] - p[1]);
                let area = 0.5 * c.length();
                if !(area > 0.0) || !area.is_finite() {
                    continue;
                }
                prim_to_tri[i] = tris.len() as u32;
                let centroid = (p[0] + p[1] + p[2]) / 3.0;
                let radius = p.iter().map(|v| (*v - centroid).length()).fold(0.0, f32::max);
                tris.push(LightTriangle { p0: p[0], e1, e2, n: c / (2.0 * area), area, centroid, radius, le, prim: i as u32, light_id: light_id(i) });
            }
        }
        let weights: Vec<f32> = tris.iter().map(|t| PI * t.area * luminance(t.le).max(1e-20)).collect();
        let total: f64 = weights.iter().map(|&w| w as f64).sum();
        let mut cdf = Vec::with_capacity(tris.len());
        let mut acc = 0.0f64;
        for w in &weights {
            acc += *w as f64;
            cdf.push((acc / total) as f32);
        }
        if let Some(last) = cdf.last_mut() {
            *last = 1.0;
        }
        let total_power = tris.iter().map(|t| PI * t.area * t.le).fold(Vec3::ZERO, |a, b| a + b);
        let num_lights = tris.iter().map(|t| t.light_id as usize + 1).max().unwrap_or(0);
        let polygons = super::light_polygon::merge_into_polygons(&tris);
        Lights { tris, cdf, prim_to_tri, total_power, num_lights, area_only: false, ratio: false, polygons }
    }

    pub fn is_empty(&self) -> bool {
        self.tris.is_empty()
    }

    /// Probability of choosing triangle `i`.
    pub fn select_pdf(&self, i: usize) -> f32 {
        let hi = self.cdf.get(i).copied().unwrap_or(0.0);
        let lo = if i == 0 { 0.0 } else { self.cdf.get(i - 1).copied().unwrap_or(0.0) };
        hi - lo
    }

    /// Chooses a triangle by power with `u_sel` and returns the rescaled remainder of
    /// `u_sel` in [0,1) (so one number can serve twice, keeping stratification).
    pub fn choose(&self, u_sel: f32) -> Option<(usize, f32)> {
        if self.tris.is_empty() {
            return None;
        }
        let i = self.cdf.partition_point(|&c| c <= u_sel).min(self.tris.len() - 1);
        let lo = if i == 0 { 0.0 } else { self.cdf[i - 1] };
        let p = self.cdf[i] - lo;
        let rest = if p > 0.0 { ((u_sel - lo) / p).clamp(0.0, 0.999_999_94) } else { 0.0 };
        Some((i, rest))
    }

    /// A point on the lights, uniform by area within the chosen triangle.
    pub fn sample(&self, u_sel: f32, u: Vec2) -> Option<LightSample> {
        let (i, _) = self.choose(u_sel)?;
        Some(self.sample_area(i, self.select_pdf(i), u))
    }

    /// A point uniform by area on triangle `i`, which was chosen with probability `sel`.
    fn sample_area(&self, i: usize, sel: f32, u: Vec2) -> LightSample {
        let t = &self.tris[i];
        let (b0, b1) = uniform_triangle(u);
        // p = p0 + b1·e1 + b2·e2 with b2 = 1 − b0 − b1 (any barycentric labelling is uniform).
        let p = t.p0 + t.e1 * b1 + t.e2 * (1.0 - b0 - b1);
        LightSample { p, n: t.n, le: t.le, pdf_area: sel / t.area, tri: i as u32, light_id: t.light_id }
    }

    /// A point on the lights to shade `p` with: the triangle chosen by power with `u_sel`,
    /// then a point uniform in the solid angle the triangle subtends from `p` (Arvo 1995,
    /// `sampling::spherical_triangle`) when `p` is on its emitting side and that angle is
    /// between [`SOLID_ANGLE_SAMPLING_MIN`] and `MAX_SOLID_ANGLE`, else uniform by area as
    /// [`Lights::sample`]. `pdf_area` is the point's area density either way (for the
    /// solid-angle case P·cos θl / (r²·Ω)), so every estimator written against area
    /// sampling stays correct; [`Lights::pdf_solid_angle_from`] gives the matching density
    /// for directions found by BSDF sampling (MIS).
    ///
    /// Why: next to a large light (the Cornell box's emitting front wall meets the side
    /// walls) area sampling's 1/r² weight dominates the noise of direct light.
    pub fn sample_from(&self, p: Vec3, u_sel: f32, u: Vec2) -> Option<LightSample> {
        let (i, _) = self.choose(u_sel)?;
        self.sample_triangle_from(i, self.select_pdf(i), p, u)
    }

    /// [`Lights::sample_from`] with the triangle already chosen: triangle `i`, picked with
    /// probability `sel` (which `pdf_area` includes).
    pub fn sample_triangle_from(&self, i: usize, sel: f32, p: Vec3, u: Vec2) -> Option<LightSample> {
        let t = self.tris.get(i)?;
        let Some(st) = self.spherical(t, p) else { return Some(self.sample_area(i, sel, u)) };
        let omega = st.solid_angle;
        let w = st.sample(u)?;
        // Where the direction meets the triangle's plane.
        let denom = w.dot(t.n);
        let dist = (t.p0 - p).dot(t.n) / denom;
        if !(dist > 0.0) || !dist.is_finite() {
            return None;
        }
        let x = p + w * dist;
        let pdf_area = sel * denom.abs() / (dist * dist * omega);
        (pdf_area > 0.0 && pdf_area.is_finite()).then_some(LightSample { p: x, n: t.n, le: t.le, pdf_area, tri: i as u32, light_id: t.light_id })
    }

    /// Solid-angle density with which [`Lights::sample_from`]`(p, ..)` produces the
    /// direction from `p` to the point `x` of primitive `prim` (0 if not emissive).
    pub fn pdf_solid_angle_from(&self, prim: u32, p: Vec3, x: Vec3) -> f32 {
        let Some(i) = self.tri_index(prim) else { return 0.0 };
        let t = &self.tris[i];
        let sel = self.select_pdf(i);
        if let Some(st) = self.spherical(t, p) {
            return sel / st.solid_angle;
        }
        let d = x - p;
        let dist2 = d.length_squared();
        let cos_l = t.n.dot(d).abs() / dist2.sqrt();
        if !(cos_l > 0.0) {
            return 0.0;
        }
        sel / t.area * dist2 / cos_l
    }

    /// `t` as seen from `p` when [`Lights::sample_from`] samples it by solid angle: `p`
    /// in front of its emitting side and the angle within the sampler's range. A bound
    /// first: the triangle lies in the sphere of radius `t.radius` around its centroid,
    /// which subtends at most π·r²/(d² − r²) sr (≥ the cap 2π(1 − √(1 − r²/d²))), so
    /// most far triangles are sent to area sampling without the spherical formulas.
    fn spherical(&self, t: &LightTriangle, p: Vec3) -> Option<SphericalTriangle> {
        if self.area_only || !((p - t.p0).dot(t.n) > 0.0) {
            return None;
        }
        if t.subtends_less_than(p, SOLID_ANGLE_SAMPLING_MIN) {
            return None;
        }
        let st = SphericalTriangle::new(p, [t.p0, t.p0 + t.e1, t.p0 + t.e2])?;
        (SOLID_ANGLE_SAMPLING_MIN..=spherical_triangle::MAX_SOLID_ANGLE).contains(&st.solid_angle).then_some(st)
    }

    /// Does every light triangle subtend less than `max_sr` from `p`
    /// ([`LightTriangle::subtends_less_than`])? False when there are none or more than 32
    /// (the loop would cost more than it saves).
    pub fn all_small_from(&self, p: Vec3, max_sr: f32) -> bool {
        !self.tris.is_empty() && self.tris.len() <= 32 && self.tris.iter().all(|t| t.subtends_less_than(p, max_sr))
    }

    /// The light triangle of primitive `prim`, if it emits.
    pub fn tri_of_prim(&self, prim: u32) -> Option<&LightTriangle> {
        self.tri_index(prim).map(|i| &self.tris[i])
    }

    /// Index into `tris` of primitive `prim`, if it emits.
    fn tri_index(&self, prim: u32) -> Option<usize> {
        match self.prim_to_tri.get(prim as usize) {
            Some(&i) if (i as usize) < self.tris.len() => Some(i as usize),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    fn tri(x: f32, material: u32) -> Primitive {
        let p = [Vec3::new(x, 0.0, 0.0), Vec3::new(x + 1.0, 0.0, 0.0), Vec3::new(x, 0.0, 1.0 + x)];
        Primitive { shape: Shape::Triangle { p, uv: [Vec2::ZERO; 3], two_sided: false }, material }
    }

    /// The same primitives stored in another (BVH) order, visited in scene order, give the
    /// same light list and CDF: only each triangle's BVH index differs.
    /// The small-light bound: far from the quad light every triangle is small, close to
    /// it (or inside a triangle's bounding sphere) not; no lights is never "all small".
    #[test]
    fn all_small_from_bounds_the_solid_angle() {
        let lights = quad_light();
        let t = &lights.tris[0];
        let far = t.centroid + t.n * 100.0;
        assert!(lights.all_small_from(far, 0.05));
        assert!(!lights.all_small_from(t.centroid + t.n * 0.01, 0.05));
        assert!(!lights.all_small_from(t.centroid, 0.05));
        let none = Lights::build(&[], &[], |_| Vec3::ZERO, |_| 0);
        assert!(!none.all_small_from(far, 0.05));
    }

    #[test]
    fn light_list_follows_the_given_order_not_the_storage_order() {
        let scene: Vec<Primitive> = (0..6).map(|i| tri(i as f32, if i % 3 == 0 { 0 } else { 1 })).collect();
        let emitted = |m: u32| if m == 1 { Vec3::new(1.0 + m as f32, 2.0, 3.0) } else { Vec3::ZERO };
        let storage = [4usize, 1, 5, 0, 2, 3]; // storage[j] = scene index of stored primitive j
        let stored: Vec<Primitive> = storage.iter().map(|&s| scene[s]).collect();
        let mut order: Vec<usize> = (0..6).collect();
        order.sort_by_key(|&j| storage[j]);
        let a = Lights::build(&scene, &(0..6).collect::<Vec<_>>(), emitted, |i| i as u16);
        let b = Lights::build(&stored, &order, emitted, |j| storage[j] as u16);
        assert_eq!(a.tris.len(), 4);
        assert_eq!(a.cdf, b.cdf);
        for (x, y) in a.tris.iter().zip(&b.tris) {
            assert_eq!((x.p0, x.e1, x.e2, x.le, x.light_id), (y.p0, y.e1, y.e2, y.le, y.light_id));
            assert_eq!(storage[y.prim as usize], x.prim as usize);
        }
    }

    /// A 2 × 2 quad light at y = 1 facing down (two triangles), radiance 1.
    fn quad_light() -> Lights {
        let (a, b, c, d) = (Vec3::new(-1.0, 1.0, -1.0), Vec3::new(1.0, 1.0, -1.0), Vec3::new(1.0, 1.0, 1.0), Vec3::new(-1.0, 1.0, 1.0));
        let mk = |p: [Vec3; 3]| Primitive { shape: Shape::Triangle { p, uv: [Vec2::ZERO; 3], two_sided: false }, material: 1 };
        let prims = vec![mk([a, b, c]), mk([a, c, d])];
        let mut l = Lights::build(&prims, &[0, 1], |m| Vec3::splat(m as f32), |_| 0);
        if l.tris[0].n.y > 0.0 {
            let flipped: Vec<Primitive> = prims
                .iter()
                .map(|q| match q.shape {
                    Shape::Triangle { p, uv, two_sided } => Primitive { shape: Shape::Triangle { p: [p[0], p[2], p[1]], uv, two_sided }, material: 1 },
                    _ => *q,
                })
                .collect();
            l = Lights::build(&flipped, &[0, 1], |m| Vec3::splat(m as f32), |_| 0);
        }
        assert!(l.tris.iter().all(|t| t.n.y < -0.99));
        l
    }

    /// Irradiance at `p` (normal +y) from a uniform Lambertian polygon of radiance 1
    /// (Lambert 1760; the edge-sum form of Arvo 1995, "Applications of irradiance tensors"):
    /// E = ½ |Σ θ_i · (n · ĝ_i)|, θ_i the angle each edge subtends, ĝ_i its plane's normal.
    fn lambert_irradiance(p: Vec3, poly: &[Vec3]) -> f64 {
        let mut sum = 0.0f64;
        for i in 0..poly.len() {
            let a = (poly[i] - p).as_dvec3().normalize();
            let b = (poly[(i + 1) % poly.len()] - p).as_dvec3().normalize();
            let g = a.cross(b).normalize();
            sum += a.dot(b).clamp(-1.0, 1.0).acos() * g.y;
        }
        0.5 * sum.abs()
    }

    /// Direct irradiance from the quad by `sample_from` (solid angle up close, area far
    /// away) agrees with Lambert's formula within 4σ, and next to the light its variance
    /// is several times below area sampling's; `pdf_area` and `pdf_solid_angle_from` agree
    /// on every sample (the MIS weights of a light sample and a BSDF sample of the same
    /// direction then sum to one).
    #[test]
    fn solid_angle_sampling_is_unbiased_and_quieter_near_the_light() {
        let l = quad_light();
        let poly = [Vec3::new(-1.0, 1.0, -1.0), Vec3::new(1.0, 1.0, -1.0), Vec3::new(1.0, 1.0, 1.0), Vec3::new(-1.0, 1.0, 1.0)];
        for (p, quieter) in [(Vec3::new(0.7, 0.95, 0.2), true), (Vec3::new(0.1, 0.2, -0.3), false), (Vec3::new(30.0, -40.0, 10.0), false)] {
            let want = lambert_irradiance(p, &poly);
            let n = 40_000;
            let mut rng = crate::sampling::Rng::new(3, crate::sampling::StreamKey::Other { purpose: 9, index: 0 });
            let mut stats = |area: bool| {
                let (mut s1, mut s2) = (0.0f64, 0.0f64);
                for k in 0..n {
                    let u_sel = (k as f32 + rng.f32()) / n as f32;
                    let u = rng.vec2();
                    let Some(ls) = (if area { l.sample(u_sel, u) } else { l.sample_from(p, u_sel, u) }) else { continue };
                    let d = ls.p - p;
                    let (r2, wi) = (d.length_squared(), d.normalize());
                    let (cos_s, cos_l) = (wi.y.max(0.0), (-ls.n.dot(wi)).max(0.0));
                    let x = (cos_s * cos_l / (r2 * ls.pdf_area)) as f64;
                    if !area && cos_l > 0.0 {
                        let pdf_w = l.pdf_solid_angle_from(ls.tri, p, ls.p) as f64;
                        let want_w = (ls.pdf_area * r2 / cos_l) as f64;
                        assert!((pdf_w - want_w).abs() <= 1e-3 * want_w, "{p}: pdf {pdf_w} vs {want_w}");
                    }
                    s1 += x;
                    s2 += x * x;
                }
                let mean = s1 / n as f64;
                (mean, (s2 / n as f64 - mean * mean).max(0.0))
            };
            let (m_sa, v_sa) = stats(false);
            let (m_a, v_a) = stats(true);
            for (m, v, name) in [(m_sa, v_sa, "solid angle"), (m_a, v_a, "area")] {
                assert!((m - want).abs() < 4.0 * (v / n as f64).sqrt() + 1e-4 * want, "{p} {name}: E {m} want {want}");
            }
            if quieter {
                assert!(v_sa * 4.0 < v_a, "{p}: variance {v_sa} (solid angle) vs {v_a} (area)");
            }
        }
    }
}
