//! The compact shading-time photon: what a photon map stores per photon once tracing
//! is done. 36 bytes, so a 10⁶-photon map with its nodes stays under 40 MB and a
//! leaf's photons sit in a few cache lines during a gather.
//!
//! Layout (all 4-byte aligned, no padding):
//! `pos: [f32;3]` 12 B · `power: [f32;3]` 12 B (signed: antiphotons carry negative
//! power, so no unsigned shared-exponent format) · `dir`, `normal`: octahedral 2×u16
//! each, 8 B (Cigolle et al. 2014, see [`octahedral`](super::octahedral)) ·
//! `light: u16` · `flags: u8` · `bounce: u8`.

use glam::Vec3;

use super::octahedral;
use super::photon_array::PhotonPayload;

#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct MapPhoton {
    pub pos: [f32; 3],
    pub power: [f32; 3],
    dir: [u16; 2],
    normal: [u16; 2],
    pub light: u16,
    /// Bit field, see the `FLAG_*` constants. Bits 6–7 are reserved for trees that keep
    /// a split axis in the photon (Jensen's left-balanced tree); [`MapPhoton::flags`]
    /// hides them.
    flags: u8,
    pub bounce: u8,
}

impl MapPhoton {
    /// Set for caustic-map photons; clear for the global map.
    pub const FLAG_CAUSTIC: u8 = 1 << 0;
    /// A direct-illumination photon (first hit from the light).
    pub const FLAG_DIRECT: u8 = 1 << 1;
    /// A shadow photon (Jensen & Christensen 1995): no power, marks occluded points.
    pub const FLAG_SHADOW: u8 = 1 << 2;
    /// An antiphoton: its power is negative.
    pub const FLAG_ANTI: u8 = 1 << 3;
    /// The flag bits a caller may set.
    pub const USER_FLAGS: u8 = 0b0011_1111;
    const AXIS_SHIFT: u32 = 6;

    /// `dir` is the direction the photon travelled in (towards the surface), `normal`
    /// the surface normal at `pos`; both are normalised by the encoding. Bits of
    /// `flags` outside [`Self::USER_FLAGS`] are ignored.
    pub fn new(pos: Vec3, dir: Vec3, normal: Vec3, power: Vec3, flags: u8, light: u16, bounce: u8) -> MapPhoton {
        MapPhoton {
            pos: pos.to_array(),
            power: power.to_array(),
            dir: octahedral::encode(dir),
            normal: octahedral::encode(normal),
            light,
            flags: flags & Self::USER_FLAGS,
            bounce,
        }
    }

    #[inline]
    pub fn position(&self) -> Vec3 {
        Vec3::from_array(self.pos)
    }
    #[inline]
    pub fn power(&self) -> Vec3 {
        Vec3::from_array(self.power)
    }
    /// Unit direction of travel (pointing into the surface).
    #[inline]
    pub fn dir(&self) -> Vec3 {
        octahedral::decode(self.dir)
    }
    /// The direction's octahedral code, as stored.
    #[inline]
    pub fn dir_code(&self) -> [u16; 2] {
        self.dir
    }
    /// The normal's octahedral code, as stored.
    #[inline]
    pub fn normal_code(&self) -> [u16; 2] {
        self.normal
    }
    /// Unit surface normal at the photon.
    #[inline]
    pub fn normal(&self) -> Vec3 {
        octahedral::decode(self.normal)
    }
    /// The caller's flags (`FLAG_*`), without tree-internal bits.
    #[inline]
    pub fn flags(&self) -> u8 {
        self.flags & Self::USER_FLAGS
    }
    #[inline]
    pub fn has(&self, flag: u8) -> bool {
        self.flags & flag != 0
    }
    pub fn set_flags(&mut self, flags: u8) {
        self.flags = (self.flags & !Self::USER_FLAGS) | (flags & Self::USER_FLAGS);
    }

    /// Everything but the position (see [`PhotonArray`](super::photon_array::PhotonArray)).
    #[inline(always)]
    pub fn payload(&self) -> PhotonPayload {
        PhotonPayload { power: self.power, dir: self.dir, normal: self.normal, light: self.light, flags: self.flags, bounce: self.bounce }
    }

    /// The photon at `pos` with payload `rest` (the inverse of [`MapPhoton::payload`]).
    #[inline(always)]
    pub fn join(pos: [f32; 3], rest: &PhotonPayload) -> MapPhoton {
        MapPhoton { pos, power: rest.power, dir: rest.dir, normal: rest.normal, light: rest.light, flags: rest.flags, bounce: rest.bounce }
    }

    /// Split axis (0..=2) a heap-ordered tree stored in this photon; meaningful only for
    /// the tree's interior nodes.
    #[inline]
    pub(crate) fn tree_axis(&self) -> usize {
        (self.flags >> Self::AXIS_SHIFT) as usize
    }
    #[inline]
    pub(crate) fn set_tree_axis(&mut self, axis: usize) {
        self.flags = self.flags() | ((axis as u8 & 3) << Self::AXIS_SHIFT);
    }
}

/// Removes photons with a non-finite position (a tracing bug upstream) before a build:
/// no query can find them, and a NaN split plane would hide the valid photons beside
/// it. Returns how many were dropped, for the run report.
pub fn drop_non_finite(photons: &mut Vec<MapPhoton>) -> usize {
    use rayon::prelude::*;
    // The common case has none: a parallel read-only check spares the sequential
    // `retain` pass over every photon.
    if photons.par_iter().with_min_len(4096).all(|p| p.position().is_finite()) {
        return 0;
    }
    let before = photons.len();
    photons.retain(|p| p.position().is_finite());
    before - photons.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn is_at_most_36_bytes() {
        assert!(size_of::<MapPhoton>() <= 36, "{}", size_of::<MapPhoton>());
        assert_eq!(align_of::<MapPhoton>(), 4);
    }

    #[test]
    fn accessors_round_trip_and_keep_sign() {
        let n = Vec3::new(0.3, -0.9, 0.1).normalize();
        let d = Vec3::new(-1.0, -2.0, 0.5).normalize();
        let mut p = MapPhoton::new(Vec3::new(1.0, 2.0, 3.0), d, n, Vec3::new(-0.5, 0.25, -1e-3), MapPhoton::FLAG_ANTI | MapPhoton::FLAG_CAUSTIC | 0xC0, 513, 7);
        assert_eq!(p.position(), Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(p.power(), Vec3::new(-0.5, 0.25, -1e-3));
        assert!(p.normal().distance(n) < 1e-4);
        assert!(p.dir().distance(d) < 1e-4);
        assert_eq!(p.flags(), MapPhoton::FLAG_ANTI | MapPhoton::FLAG_CAUSTIC);
        assert_eq!((p.light, p.bounce), (513, 7));
        assert_eq!(p.tree_axis(), 0);
        p.set_tree_axis(2);
        assert_eq!(p.tree_axis(), 2);
        assert_eq!(p.flags(), MapPhoton::FLAG_ANTI | MapPhoton::FLAG_CAUSTIC);
        p.set_flags(MapPhoton::FLAG_SHADOW);
        assert_eq!((p.flags(), p.tree_axis()), (MapPhoton::FLAG_SHADOW, 2));
    }
}
