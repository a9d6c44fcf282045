//! A tree's photons as two parallel arrays (structure of arrays): the positions, which
//! every query reads for every photon of every leaf it visits, and the rest of each
//! photon ([`PhotonPayload`]: power, direction, normal, light, flags, bounce), which a
//! query reads only for photons inside the search radius when a filter needs it, and a
//! shading estimate only for the photons found.
//!
//! Why: with whole 36-byte [`MapPhoton`]s a 32-photon leaf spans 18 cache lines of
//! which a distance test uses a third; `perf record -e cpu-clock` put about half the
//! kNN time on those position loads (docs/kdtree.md). Dense 12-byte positions put the
//! same leaf in 6 lines. The split costs nothing in memory — 12 + 24 = 36 bytes per
//! photon, as whole photons take — which keeps the shading-time map under 40 B per photon
//! (a 12-byte copy beside whole photons would take 48). It is the
//! layout of kiddo's leaves (per-axis point arrays beside a separate item array) and
//! of pbrt-v4's SoA containers.
//!
//! Index `i` of both arrays is the photon a query reports as index `i`.

use glam::Vec3;

use super::MapPhoton;

/// Everything of a [`MapPhoton`] but its position: 24 bytes, the same fields and
/// encodings (signed `f32` power so antiphotons stay exact; octahedral unit vectors).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct PhotonPayload {
    pub(super) power: [f32; 3],
    pub(super) dir: [u16; 2],
    pub(super) normal: [u16; 2],
    pub(super) light: u16,
    pub(super) flags: u8,
    pub(super) bounce: u8,
}

impl PhotonPayload {
    /// The caller's flags (`MapPhoton::FLAG_*`), without tree-internal bits.
    #[inline(always)]
    pub fn flags(&self) -> u8 {
        self.flags & MapPhoton::USER_FLAGS
    }
    #[inline(always)]
    pub fn light(&self) -> u16 {
        self.light
    }
    #[inline(always)]
    pub fn power(&self) -> Vec3 {
        Vec3::from_array(self.power)
    }
    /// Unit surface normal at the photon.
    #[inline(always)]
    pub fn normal(&self) -> Vec3 {
        super::octahedral::decode(self.normal)
    }
}

/// A tree's photons in tree order: positions and payloads in parallel arrays.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PhotonArray {
    pos: Vec<[f32; 3]>,
    rest: Vec<PhotonPayload>,
}

impl PhotonArray {
    /// From parallel arrays (a builder that produced positions and payloads apart).
    pub fn from_parts(pos: Vec<[f32; 3]>, rest: Vec<PhotonPayload>) -> PhotonArray {
        assert_eq!(pos.len(), rest.len(), "photon arrays of different lengths");
        PhotonArray { pos, rest }
    }

    /// Splits whole photons, keeping their order (in parallel for big arrays).
    pub fn from_photons(photons: &[MapPhoton]) -> PhotonArray {
        use rayon::prelude::*;
        let pos = photons.par_iter().with_min_len(4096).map(|p| p.pos).collect();
        let rest = photons.par_iter().with_min_len(4096).map(MapPhoton::payload).collect();
        PhotonArray { pos, rest }
    }

    #[inline(always)]
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    #[inline(always)]
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// The positions, densely packed (what the leaf scans read).
    #[inline(always)]
    pub fn positions(&self) -> &[[f32; 3]] {
        &self.pos
    }

    /// The payloads, index for index with [`PhotonArray::positions`].
    #[inline(always)]
    pub fn payloads(&self) -> &[PhotonPayload] {
        &self.rest
    }

    /// Photon `i` reassembled. Panics if `i >= len()`, like slice indexing.
    #[inline(always)]
    pub fn photon(&self, i: usize) -> MapPhoton {
        MapPhoton::join(self.pos[i], &self.rest[i])
    }

    /// Photon `i` reassembled, or `None` past the end.
    #[inline]
    pub fn get(&self, i: usize) -> Option<MapPhoton> {
        Some(MapPhoton::join(*self.pos.get(i)?, self.rest.get(i)?))
    }

    /// The photons reassembled, in order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = MapPhoton> + DoubleEndedIterator + Clone + '_ {
        self.pos.iter().zip(&self.rest).map(|(&p, r)| MapPhoton::join(p, r))
    }

    /// All photons as whole [`MapPhoton`]s (tests, debug pictures).
    pub fn to_vec(&self) -> Vec<MapPhoton> {
        self.iter().collect()
    }

    /// Bytes of both arrays' elements.
    pub fn memory_bytes(&self) -> usize {
        self.len() * (size_of::<[f32; 3]>() + size_of::<PhotonPayload>())
    }
}

impl<'a> IntoIterator for &'a PhotonArray {
    type Item = MapPhoton;
    type IntoIter =
        std::iter::Map<std::iter::Zip<std::slice::Iter<'a, [f32; 3]>, std::slice::Iter<'a, PhotonPayload>>, fn((&'a [f32; 3], &'a PhotonPayload)) -> MapPhoton>;
    fn into_iter(self) -> Self::IntoIter {
        self.pos.iter().zip(&self.rest).map(|(&p, r)| MapPhoton::join(p, r))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::photon_map::synthetic;

    #[test]
    fn split_and_join_round_trip_in_36_bytes() {
        assert_eq!(size_of::<PhotonPayload>(), 24);
        assert_eq!(size_of::<[f32; 3]>() + size_of::<PhotonPayload>(), size_of::<MapPhoton>());
        let mut photons = synthetic::on_surfaces(10_000, 5);
        photons[3].set_flags(MapPhoton::FLAG_ANTI | MapPhoton::FLAG_SHADOW);
        let a = PhotonArray::from_photons(&photons);
        assert_eq!(a.len(), photons.len());
        assert_eq!(a.to_vec(), photons);
        assert_eq!((&a).into_iter().collect::<Vec<_>>(), photons);
        for (i, p) in photons.iter().enumerate().step_by(97) {
            assert_eq!(a.photon(i), *p);
            assert_eq!(a.get(i), Some(*p));
            assert_eq!(a.positions()[i], p.pos);
            assert_eq!(a.payloads()[i].flags(), p.flags());
            assert_eq!(a.payloads()[i].power(), p.power());
            assert_eq!(a.payloads()[i].normal(), p.normal());
            assert_eq!(a.payloads()[i].light(), p.light);
        }
        assert_eq!(a.get(photons.len()), None);
        assert_eq!(a.memory_bytes(), photons.len() * 36);
    }
}
