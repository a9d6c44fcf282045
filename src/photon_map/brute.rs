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
