//! Which photons a gather may count.
//!
//! A density estimate at a surface point must ignore photons stored on other surfaces
//! close by (a thin wall's back side, the inside of a corner): Jensen (2001, §7.2)
//! rejects photons whose stored normal disagrees with the query normal. The shadow-
//! photon test (Jensen & Christensen 1995; seed §3.2) counts only shadow or direct
//! photons of one light. Both are plain data here, not a closure, so the tree's hot
//! loop tests them inline (no indirect call per photon, no allocation), and the test
//! runs only for photons already inside the search radius.

use glam::Vec3;

use super::photon::MapPhoton;
use super::photon_array::PhotonPayload;

/// Keep a photon iff `flags & flags_mask == flags_value`, its light matches `light`
/// (if set) and `dot(photon normal, normal) >= min_cos` (if `normal` is set).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhotonFilter {
    pub flags_mask: u8,
    pub flags_value: u8,
    pub light: Option<u16>,
    /// Query normal (unit) and the minimum cosine to the photon's normal.
    pub normal: Option<(Vec3, f32)>,
}

impl Default for PhotonFilter {
    fn default() -> Self {
        PhotonFilter::ALL
    }
}

impl PhotonFilter {
    /// Accepts every photon.
    pub const ALL: PhotonFilter = PhotonFilter { flags_mask: 0, flags_value: 0, light: None, normal: None };

    /// The usual normal test threshold: photons whose normal is more than ~45° off are
    /// on another surface.
    pub const DEFAULT_MIN_COS: f32 = 0.7;

    /// Only photons with `flags & mask == value`.
    pub fn with_flags(mut self, mask: u8, value: u8) -> Self {
        self.flags_mask = mask;
        self.flags_value = value & mask;
        self
    }

    /// Only photons emitted by `light`.
    pub fn with_light(mut self, light: u16) -> Self {
        self.light = Some(light);
        self
    }

    /// Only photons whose normal has `dot >= min_cos` with `normal`.
    pub fn with_normal(mut self, normal: Vec3, min_cos: f32) -> Self {
        self.normal = Some((normal, min_cos));
        self
    }

    #[inline]
    pub fn is_all(&self) -> bool {
        self.flags_mask == 0 && self.light.is_none() && self.normal.is_none()
    }

    #[inline]
    pub fn accepts(&self, p: &MapPhoton) -> bool {
        self.accepts_payload(&p.payload())
    }

    /// [`PhotonFilter::accepts`] on the payload alone (a tree's leaf scan reads only the
    /// payloads of photons inside the radius; see `PhotonArray`). Cheapest test first:
    /// the flags and light are integer compares, the normal needs a decode.
    #[inline(always)]
    pub fn accepts_payload(&self, p: &PhotonPayload) -> bool {
        if p.flags() & self.flags_mask != self.flags_value {
            return false;
        }
        if let Some(l) = self.light
            && p.light() != l
        {
            return false;
        }
        if let Some((n, min_cos)) = self.normal
            && p.normal().dot(n) < min_cos
        {
            return false;
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_criterion_rejects() {
        let p = MapPhoton::new(Vec3::ZERO, -Vec3::Y, Vec3::Y, Vec3::ONE, MapPhoton::FLAG_SHADOW, 3, 1);
        assert!(PhotonFilter::ALL.accepts(&p));
        let shadow = PhotonFilter::ALL.with_flags(MapPhoton::FLAG_SHADOW, MapPhoton::FLAG_SHADOW);
        assert!(shadow.accepts(&p));
        assert!(!PhotonFilter::ALL.with_flags(MapPhoton::FLAG_SHADOW, 0).accepts(&p));
        assert!(shadow.with_light(3).accepts(&p));
        assert!(!shadow.with_light(2).accepts(&p));
        assert!(PhotonFilter::ALL.with_normal(Vec3::Y, 0.7).accepts(&p));
        assert!(!PhotonFilter::ALL.with_normal(Vec3::X, 0.7).accepts(&p));
        assert!(!PhotonFilter::ALL.with_normal(-Vec3::Y, 0.7).accepts(&p));
        assert!(!shadow.is_all() && PhotonFilter::default().is_all());
    }

    #[test]
    fn payload_test_agrees_with_the_whole_photon_test() {
        let filters = [
            PhotonFilter::ALL,
            PhotonFilter::ALL.with_flags(MapPhoton::FLAG_SHADOW, MapPhoton::FLAG_SHADOW),
            PhotonFilter::ALL.with_flags(MapPhoton::FLAG_SHADOW | MapPhoton::FLAG_DIRECT, MapPhoton::FLAG_DIRECT).with_light(2),
            PhotonFilter::ALL.with_normal(Vec3::Y, 0.7).with_light(3),
        ];
        let (mut kept, mut total) = (0, 0);
        for flags in 0..16u8 {
            for light in [2u16, 3] {
                for n in [Vec3::Y, Vec3::X, Vec3::new(0.2, 0.9, 0.1).normalize()] {
                    let mut p = MapPhoton::new(Vec3::ONE, -n, n, Vec3::ONE, flags, light, 0);
                    p.set_tree_axis(2); // tree-internal bits must not matter
                    for f in &filters {
                        assert_eq!(f.accepts(&p), f.accepts_payload(&p.payload()), "{f:?} {flags} {light} {n}");
                        kept += usize::from(f.accepts(&p));
                        total += 1;
                    }
                }
            }
        }
        assert!(kept > 0 && kept < total, "{kept} of {total}");
    }
}
