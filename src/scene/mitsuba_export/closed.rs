//! Closed surfaces of one-sided faces: a ray can meet such a surface's back only from
//! inside it. When the surface is a closed, consistently oriented 2-manifold with its
//! normals pointing out (positive enclosed volume) and nothing a ray starts from lies
//! within its bounding box (no camera, light or other surface inside), every ray that
//! reaches it meets a front face first. Mitsuba's geometry, which blocks rays from both
//! sides, then gives the same image as photonlab's one-sided rule: the seed's closed
//! mirror bunny (`scenes/bunny_1k_test.obj`) is such a surface.
use std::collections::HashMap;

use glam::Vec3;

use super::sidedness::Origin;
use crate::scene::desc::TriangleDesc;

type Key = [u32; 3];

fn key(p: Vec3) -> Key {
    p.to_array().map(f32::to_bits)
}

/// For each of `faces`, whether it belongs to a closed outward surface with none of
/// `origins` (nor `eye`) inside its bounding box, other than the surface's own vertices.
pub fn closed_outward(faces: &[&TriangleDesc], origins: &[Origin], eye: Vec3) -> Vec<bool> {
    let n = faces.len();
    // Directed edges (vertex positions, bit for bit) and how often each occurs.
    let mut edges: HashMap<(Key, Key), (usize, u32)> = HashMap::new();
    for (i, t) in faces.iter().enumerate() {
        for k in 0..3 {
            edges.entry((key(t.p[k]), key(t.p[(k + 1) % 3]))).or_insert((i, 0)).1 += 1;
        }
    }
    // Faces joined across each edge with its reverse (union-find with path halving).
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    let mut manifold = vec![true; n];
    for (i, t) in faces.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (key(t.p[k]), key(t.p[(k + 1) % 3]));
            match (edges.get(&(a, b)), edges.get(&(b, a))) {
                (Some(&(_, 1)), Some(&(j, 1))) => {
                    let (ri, rj) = (root(&mut parent, i), root(&mut parent, j));
                    parent[ri] = rj;
                }
                _ => manifold[i] = false,
            }
        }
    }
    let roots: Vec<usize> = (0..n).map(|i| root(&mut parent, i)).collect();
    let mut ok: HashMap<usize, bool> = HashMap::new();
    for (i, &r) in roots.iter().enumerate() {
        *ok.entry(r).or_insert(true) &= manifold[i];
    }
    let mut closed = vec![false; n];
    for (&r, _) in ok.iter().filter(|(_, good)| **good) {
        let members: Vec<&TriangleDesc> = roots.iter().zip(faces).filter(|(q, _)| **q == r).map(|(_, t)| *t).collect();
        // Enclosed volume by the divergence theorem: positive when the normals point out.
        let volume: f32 = members.iter().map(|t| t.p[0].dot(t.p[1].cross(t.p[2])) / 6.0).sum();
        let (lo, hi) = members.iter().flat_map(|t| t.p).fold((Vec3::MAX, Vec3::MIN), |(lo, hi), p| (lo.min(p), hi.max(p)));
        let own: std::collections::HashSet<Key> = members.iter().flat_map(|t| t.p).map(key).collect();
        let outside = |p: Vec3, reach: f32| (p - p.clamp(lo, hi)).length() > reach;
        let clear = outside(eye, 0.0) && origins.iter().filter(|o| !own.contains(&key(o.point))).all(|o| outside(o.point, o.extent.0.max(o.extent.1)));
        if volume > 0.0 && clear {
            for (i, &q) in roots.iter().enumerate() {
                closed[i] |= q == r;
            }
        }
    }
    closed
}
