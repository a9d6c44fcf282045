//! Octahedral unit-vector encoding in 2×16 bits (Cigolle, Donow, Evangelakos, Mara,
//! McGuire, Meyer 2014, "A Survey of Efficient Representations for Independent Unit
//! Vectors", JCGT 3(2), §3.3 "oct").
//!
//! The sphere is projected onto the octahedron |x|+|y|+|z| = 1, whose lower half is
//! folded over the upper half into the square [-1,1]²; the square is quantised to
//! 16-bit snorm per axis. The survey measures ~0.0035° mean error for oct16 (Table 1),
//! far below anything a photon's direction or normal needs, at a third of the bytes of
//! three f32.

use glam::{Vec2, Vec3};

/// ±1 with +1 for 0, so the fold of the lower hemisphere is well defined on the axes.
#[inline]
fn sign_not_zero(v: Vec2) -> Vec2 {
    Vec2::new(if v.x >= 0.0 { 1.0 } else { -1.0 }, if v.y >= 0.0 { 1.0 } else { -1.0 })
}

#[inline]
fn to_snorm16(x: f32) -> u16 {
    // [-1,1] → [0,65535], rounded to nearest (the survey's "oct" rounding).
    ((x.clamp(-1.0, 1.0) * 0.5 + 0.5) * 65535.0).round() as u16
}

#[inline]
fn from_snorm16(u: u16) -> f32 {
    u as f32 * (2.0 / 65535.0) - 1.0
}

/// Encodes a unit vector (or any nonzero vector; it is normalised implicitly by the L1
/// projection). A zero or non-finite vector encodes as +z instead of producing NaN.
#[inline]
pub fn encode(v: Vec3) -> [u16; 2] {
    let l1 = v.x.abs() + v.y.abs() + v.z.abs();
    if !(l1 > 0.0 && l1.is_finite()) {
        return [to_snorm16(0.0), to_snorm16(0.0)];
    }
    let mut p = Vec2::new(v.x, v.y) / l1;
    if v.z < 0.0 {
        p = (Vec2::ONE - Vec2::new(p.y.abs(), p.x.abs())) * sign_not_zero(p);
    }
    [to_snorm16(p.x), to_snorm16(p.y)]
}

/// Decodes to a unit vector.
#[inline]
pub fn decode(e: [u16; 2]) -> Vec3 {
    let p = Vec2::new(from_snorm16(e[0]), from_snorm16(e[1]));
    let z = 1.0 - p.x.abs() - p.y.abs();
    let xy = if z < 0.0 { (Vec2::ONE - Vec2::new(p.y.abs(), p.x.abs())) * sign_not_zero(p) } else { p };
    Vec3::new(xy.x, xy.y, z).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::photon_map::synthetic::Rng;

    #[test]
    fn round_trip_error_is_tiny_everywhere() {
        let mut rng = Rng::new(7);
        let mut worst = 0.0f32;
        for _ in 0..100_000 {
            let v = rng.unit_vector();
            let d = decode(encode(v));
            assert!((d.length() - 1.0).abs() < 1e-5);
            // Chord length ≈ angle in radians (acos near 1 is too coarse in f32).
            worst = worst.max(v.distance(d));
        }
        // Quantisation step 2/65535 on the octahedron: well under 0.01°.
        assert!(worst.to_degrees() < 0.01, "worst error {}°", worst.to_degrees());
    }

    #[test]
    fn axes_and_degenerate_inputs() {
        for v in [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z] {
            assert!(decode(encode(v)).distance(v) < 1e-4, "{v}");
        }
        assert!(decode(encode(Vec3::ZERO)).distance(Vec3::Z) < 1e-4);
        assert!(decode(encode(Vec3::NAN)).is_finite());
    }
}
