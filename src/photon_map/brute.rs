//! Brute-force reference queries: the ground truth tree tests compare against.
//! O(n) per query and allocating; never for rendering.
use glam::Vec3;

use super::tree::dist2;
use super::{PhotonArray, PhotonFilter};

/// `(index, dist2)` of every photon with `dist2 <= r2`, sorted by index.
pub fn within(photons: &PhotonArray, q: Vec3, r2: f32) -> Vec<(u32, f32)> {
    let q = q.to_array();
    photons
        .positions()
        .iter()
        .enumerate()
        .filter_map(|(i, p)| {
            let d2 = dist2(p, &q);
            (d2 <= r2).then_some((i as u32, d2))
        })
        .collect()
}

/// The squared distances of the `k` nearest photons accepted by `filter` with
/// `dist2 <= max_r2`, ascending.
pub fn knn_dist2(photons: &PhotonArray, q: Vec3, k: usize, max_r2: f32, filter: &PhotonFilter) -> Vec<f32> {
    let q = q.to_array();
    let mut d: Vec<f32> = photons.iter().filter(|p| filter.accepts(p)).map(|p| dist2(&p.pos, &q)).filter(|&d2| d2 <= max_r2).collect();
    d.sort_by(f32::total_cmp);
    d.truncate(k);
    d
}

/// A "tree" that scans every photon: the reference a gather method is checked on, so that
/// its check does not depend on any tree variant.
pub struct BruteTree {
    photons: PhotonArray,
}

impl BruteTree {
    pub fn new(photons: &[super::MapPhoton]) -> BruteTree {
        BruteTree { photons: PhotonArray::from_photons(photons) }
    }
}

impl super::PhotonTree for BruteTree {
    fn name(&self) -> &'static str {
        "brute force"
    }
    fn photons(&self) -> &PhotonArray {
        &self.photons
    }
    fn memory_bytes(&self) -> usize {
        self.photons.memory_bytes()
    }
    fn depth(&self) -> usize {
        1
    }
    fn for_each_within(&self, q: Vec3, r2: f32, stats: &mut super::QueryStats, f: &mut dyn FnMut(u32, f32)) {
        stats.photons_tested += self.photons.len() as u64;
        for (i, d2) in within(&self.photons, q, r2) {
            f(i, d2);
        }
    }
    fn knn(&self, q: Vec3, k: usize, max_r2: f32, filter: &PhotonFilter, heap: &mut super::KnnHeap, stats: &mut super::QueryStats) {
        heap.reset(k, max_r2);
        stats.photons_tested += self.photons.len() as u64;
        let qa = q.to_array();
        for (i, p) in self.photons.iter().enumerate() {
            let d2 = dist2(&p.pos, &qa);
            if d2 <= heap.bound() && filter.accepts(&p) {
                heap.push(d2, i as u32);
            }
        }
    }
    fn leaf_boxes(&self) -> Vec<super::Bounds> {
        Vec::new()
    }
}
