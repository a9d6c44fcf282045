//! Synthetic photon distributions for tests and benchmarks: uniform, clustered,
//! degenerate (coincident, collinear, coplanar) and on surfaces (the faces of a box and
//! a sphere, like photons in a real scene). Deterministic: a seeded SplitMix64.
use glam::Vec3;

use super::MapPhoton;

/// SplitMix64 (Steele, Lea, Flood 2014): tiny, fast, good enough for test data.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }
    pub fn u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn f32(&mut self) -> f32 {
        (self.u64() >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.u64() % n.max(1) as u64) as usize
    }
    pub fn vec3(&mut self) -> Vec3 {
        Vec3::new(self.f32(), self.f32(), self.f32())
    }
    /// Standard normal (Box–Muller).
    pub fn gauss(&mut self) -> f32 {
        let u = 1.0 - self.f32();
        let v = self.f32();
        (-2.0 * u.ln()).sqrt() * (std::f32::consts::TAU * v).cos()
    }
    /// Uniform on the unit sphere.
    pub fn unit_vector(&mut self) -> Vec3 {
        let z = 1.0 - 2.0 * self.f32();
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = std::f32::consts::TAU * self.f32();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }
}

/// A photon at `pos` with normal `n` and arbitrary other fields (flags cycle through
/// caustic/shadow so filters have something to select, lights through 0..4).
pub fn photon(pos: Vec3, n: Vec3, i: usize) -> MapPhoton {
    let flags = match i % 4 {
        0 => MapPhoton::FLAG_CAUSTIC,
        1 => MapPhoton::FLAG_SHADOW,
        2 => MapPhoton::FLAG_DIRECT,
        _ => 0,
    };
    MapPhoton::new(pos, -n, n, Vec3::splat(1.0 / (1 + i % 7) as f32), flags, (i % 5) as u16, (i % 3) as u8)
}

fn from_points(points: impl Iterator<Item = (Vec3, Vec3)>) -> Vec<MapPhoton> {
    points.enumerate().map(|(i, (p, n))| photon(p, n, i)).collect()
}

/// Uniform in the unit cube, random normals.
pub fn uniform(n: usize, seed: u64) -> Vec<MapPhoton> {
    let mut rng = Rng::new(seed);
    from_points((0..n).map(|_| (rng.vec3(), rng.unit_vector())))
}

/// A few tight Gaussian clusters (σ = 1e-3) scattered in the unit cube: the sparse-to-
/// dense transitions of a caustic that unbalance a midpoint tree (seed §3.1).
pub fn clustered(n: usize, clusters: usize, seed: u64) -> Vec<MapPhoton> {
    let mut rng = Rng::new(seed);
    let centers: Vec<Vec3> = (0..clusters.max(1)).map(|_| rng.vec3()).collect();
    from_points((0..n).map(|_| {
        let c = centers[rng.below(centers.len())];
        let p = c + Vec3::new(rng.gauss(), rng.gauss(), rng.gauss()) * 1e-3;
        (p, rng.unit_vector())
    }))
}

/// All `n` photons at one point.
pub fn coincident(n: usize, at: Vec3) -> Vec<MapPhoton> {
    from_points((0..n).map(|_| (at, Vec3::Y)))
}

/// On a segment (x varies only).
pub fn on_line(n: usize, seed: u64) -> Vec<MapPhoton> {
    let mut rng = Rng::new(seed);
    from_points((0..n).map(|_| (Vec3::new(rng.f32(), 0.25, 0.5), Vec3::Y)))
}

/// On the plane y = 0.5, normal +y.
pub fn on_plane(n: usize, seed: u64) -> Vec<MapPhoton> {
    let mut rng = Rng::new(seed);
    from_points((0..n).map(|_| (Vec3::new(rng.f32(), 0.5, rng.f32()), Vec3::Y)))
}

/// A point uniformly distributed by area over the inside of the six faces of the box
/// [-1,1]³ (area 24) and a sphere of radius 0.5 at the origin (area π), with its inward
/// box normal / outward sphere normal.
pub fn surface_point(rng: &mut Rng) -> (Vec3, Vec3) {
    let sphere_area = std::f32::consts::PI;
    if rng.f32() * (24.0 + sphere_area) < sphere_area {
        let n = rng.unit_vector();
        return (n * 0.5, n);
    }
    let face = rng.below(6);
    let (axis, sign) = (face / 2, if face % 2 == 0 { 1.0 } else { -1.0 });
    let mut p = Vec3::new(rng.f32() * 2.0 - 1.0, rng.f32() * 2.0 - 1.0, rng.f32() * 2.0 - 1.0);
    p[axis] = sign;
    let mut n = Vec3::ZERO;
    n[axis] = -sign;
    (p, n)
}

/// `n` photons on the box and sphere surfaces of [`surface_point`].
pub fn on_surfaces(n: usize, seed: u64) -> Vec<MapPhoton> {
    let mut rng = Rng::new(seed);
    from_points((0..n).map(|_| surface_point(&mut rng)))
}
