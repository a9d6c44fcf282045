//! Area lights: the emissive triangles of the scene, chosen in proportion to their power
//! and sampled uniformly by area (pbrt-v4 §12.2, `DiffuseAreaLight`, one-sided).
use crate::geometry::{Primitive, Shape};
use crate::sampling::uniform_triangle;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

use super::luminance;

#[derive(Clone, Copy, Debug)]
pub struct LightTriangle {
    pub p0: Vec3,
    pub e1: Vec3,
    pub e2: Vec3,
    /// Unit normal: the side that emits.
    pub n: Vec3,
    pub area: f32,
    /// Emitted radiance.
    pub le: Vec3,
    /// Index of the primitive in BVH order.
    pub prim: u32,
    /// Index of the light source (a seed `f` quad gives two triangles of one source; we
    /// count each emissive material group as one light id for per-light statistics).
    pub light_id: u16,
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
                tris.push(LightTriangle { p0: p[0], e1, e2, n: c / (2.0 * area), area, le, prim: i as u32, light_id: light_id(i) });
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
        Lights { tris, cdf, prim_to_tri, total_power, num_lights }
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
        let t = &self.tris[i];
        let (b0, b1) = uniform_triangle(u);
        // p = p0 + b1·e1 + b2·e2 with b2 = 1 − b0 − b1 (any barycentric labelling is uniform).
        let p = t.p0 + t.e1 * b1 + t.e2 * (1.0 - b0 - b1);
        Some(LightSample { p, n: t.n, le: t.le, pdf_area: self.select_pdf(i) / t.area, tri: i as u32, light_id: t.light_id })
    }

    /// Area density of the lights at a point of primitive `prim` (0 if not emissive).
    pub fn pdf_area_of_prim(&self, prim: u32) -> f32 {
        match self.prim_to_tri.get(prim as usize) {
            Some(&i) if i != u32::MAX => self.select_pdf(i as usize) / self.tris[i as usize].area,
            _ => 0.0,
        }
    }

    pub fn tri_of_prim(&self, prim: u32) -> Option<&LightTriangle> {
        match self.prim_to_tri.get(prim as usize) {
            Some(&i) if i != u32::MAX => self.tris.get(i as usize),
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
}
