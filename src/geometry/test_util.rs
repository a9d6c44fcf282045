//! Test utilities shared by the geometry tests: a reproducible RNG and random shapes.
use super::{Primitive, Shape};
use glam::{Vec2, Vec3};

/// xorshift64: tiny, reproducible, no extra crate.
pub struct Rng(pub u64);

impl Rng {
    pub fn u(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    /// Uniform in [0, 1).
    pub fn f(&mut self) -> f32 {
        (self.u() >> 40) as f32 / (1u64 << 24) as f32
    }
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f()
    }
    /// Uniform in the cube [-1, 1]³.
    pub fn cube(&mut self) -> Vec3 {
        Vec3::new(self.f(), self.f(), self.f()) * 2.0 - Vec3::ONE
    }
    /// Uniform on the unit sphere.
    pub fn unit(&mut self) -> Vec3 {
        loop {
            let v = self.cube();
            let l2 = v.length_squared();
            if l2 > 1e-4 && l2 <= 1.0 {
                return v / l2.sqrt();
            }
        }
    }
}

/// A random shape of kind `k % 5` (one-sided triangle, two-sided triangle, sphere,
/// cylinder, annulus) of size ~`size` near `center`.
pub fn random_prim(rng: &mut Rng, k: usize, center: Vec3, size: f32) -> Primitive {
    let shape = match k % 5 {
        0 | 1 => Shape::Triangle {
            p: [center + rng.cube() * size, center + rng.cube() * size, center + rng.cube() * size],
            uv: [Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(0.0, 1.0)],
            two_sided: k % 5 == 1,
        },
        2 => Shape::Sphere { center, radius: size * rng.range(0.2, 1.0) },
        3 => {
            let h = size * rng.range(0.1, 1.0);
            Shape::Cylinder { axis: center, radius: size * rng.range(0.2, 1.0), y0: center.y - h, y1: center.y + h, inward: rng.f() < 0.5 }
        }
        _ => {
            let r_out = size * rng.range(0.3, 1.0);
            Shape::Annulus { axis: center, r_in: r_out * rng.range(0.0, 0.9), r_out, up: rng.f() < 0.5 }
        }
    };
    Primitive { shape, material: k as u32 }
}
