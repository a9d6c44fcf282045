//! Mitsuba's analytic shapes as triangle meshes in their object space, with Mitsuba's
//! texture coordinates (stored as photonlab's (s, t) = (u, 1 − v), see [`super::textures`])
//! and exact shading normals: the `rectangle` ([−1, 1]² at z = 0, normal +z), the `cube`
//! ([−1, 1]³, Mitsuba 3.9's 24 vertices and faces), the `disk` (unit radius at z = 0,
//! uv = (r, φ/2π)), the `cylinder` (unit radius, z from 0 to 1, open, uv = (φ/2π, z)) and
//! the `sphere` (unit, uv = (φ/2π, θ/π) with θ from +z) where photonlab's analytic
//! sphere cannot stand in (see [`super::shapes`]).
use std::f32::consts::{PI, TAU};

use glam::{Vec2, Vec3};

/// A mesh in object space. `normals` and `uvs` are per vertex or empty.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    pub faces: Vec<[u32; 3]>,
    /// Every face is flat (shading normals would equal the face normal).
    pub flat: bool,
}

/// Mitsuba uv (v = 0 on the image's top row) → photonlab (s, t).
fn st(u: f32, v: f32) -> Vec2 {
    Vec2::new(u, 1.0 - v)
}

pub fn rectangle() -> Mesh {
    let p = [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)];
    Mesh {
        positions: p.iter().map(|&(x, y)| Vec3::new(x, y, 0.0)).collect(),
        uvs: p.iter().map(|&(x, y)| st(0.5 * (x + 1.0), 0.5 * (y + 1.0))).collect(),
        faces: vec![[1, 2, 0], [1, 3, 2]],
        normals: Vec::new(),
        flat: true,
    }
}

pub fn cube() -> Mesh {
    // Mitsuba 3.9.1's `cube` (mi.traverse of a loaded cube: vertex_positions, faces).
    const P: [[f32; 3]; 24] = [
        [1., -1., -1.],
        [1., -1., 1.],
        [-1., -1., 1.],
        [-1., -1., -1.],
        [1., 1., -1.],
        [-1., 1., -1.],
        [-1., 1., 1.],
        [1., 1., 1.],
        [1., -1., -1.],
        [1., 1., -1.],
        [1., 1., 1.],
        [1., -1., 1.],
        [1., -1., 1.],
        [1., 1., 1.],
        [-1., 1., 1.],
        [-1., -1., 1.],
        [-1., -1., 1.],
        [-1., 1., 1.],
        [-1., 1., -1.],
        [-1., -1., -1.],
        [1., 1., -1.],
        [1., -1., -1.],
        [-1., -1., -1.],
        [-1., 1., -1.],
    ];
    let side_uv = [st(0.0, 1.0), st(1.0, 1.0), st(1.0, 0.0), st(0.0, 0.0)];
    let faces = (0..6u32).flat_map(|s| [[4 * s, 4 * s + 1, 4 * s + 2], [4 * s + 3, 4 * s, 4 * s + 2]]).collect();
    Mesh { positions: P.iter().map(|&p| Vec3::from(p)).collect(), uvs: (0..24).map(|i| side_uv[i % 4]).collect(), faces, normals: Vec::new(), flat: true }
}

/// The unit disk: `rings` × `segments` quads around the centre.
pub fn disk(rings: u32, segments: u32) -> Mesh {
    let mut m = Mesh { flat: true, ..Mesh::default() };
    for i in 0..=rings {
        let r = i as f32 / rings as f32;
        for j in 0..=segments {
            let phi = TAU * j as f32 / segments as f32;
            m.positions.push(Vec3::new(r * phi.cos(), r * phi.sin(), 0.0));
            m.uvs.push(st(r, j as f32 / segments as f32));
        }
    }
    let row = segments + 1;
    for i in 0..rings {
        for j in 0..segments {
            let (a, b, c, d) = (i * row + j, i * row + j + 1, (i + 1) * row + j + 1, (i + 1) * row + j);
            // Counter-clockwise seen from +z; the innermost ring's (a, c, b) has no area.
            if i > 0 {
                m.faces.push([a, c, b]);
            }
            m.faces.push([a, d, c]);
        }
    }
    m
}

/// The open unit cylinder along z from 0 to 1, outward normals.
pub fn cylinder(segments: u32) -> Mesh {
    let mut m = Mesh::default();
    for j in 0..=segments {
        let phi = TAU * j as f32 / segments as f32;
        let n = Vec3::new(phi.cos(), phi.sin(), 0.0);
        for z in [0.0, 1.0] {
            m.positions.push(n + Vec3::Z * z);
            m.normals.push(n);
            m.uvs.push(st(j as f32 / segments as f32, z));
        }
    }
    for j in 0..segments {
        let (a, b, c, d) = (2 * j, 2 * j + 2, 2 * j + 3, 2 * j + 1);
        m.faces.push([a, b, c]);
        m.faces.push([a, c, d]);
    }
    m
}

/// The unit sphere in `rings` bands of `segments`, outward normals.
pub fn sphere(rings: u32, segments: u32) -> Mesh {
    let mut m = Mesh::default();
    for i in 0..=rings {
        let theta = PI * i as f32 / rings as f32;
        for j in 0..=segments {
            let phi = TAU * j as f32 / segments as f32;
            let n = Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
            m.positions.push(n);
            m.normals.push(n);
            m.uvs.push(st(j as f32 / segments as f32, i as f32 / rings as f32));
        }
    }
    let row = segments + 1;
    for i in 0..rings {
        for j in 0..segments {
            let (a, b, c, d) = (i * row + j, (i + 1) * row + j, (i + 1) * row + j + 1, i * row + j + 1);
            if i > 0 {
                m.faces.push([a, b, d]);
            }
            if i + 1 < rings {
                m.faces.push([b, c, d]);
            }
        }
    }
    m
}

/// The area of a mesh (for the tessellation warnings: an inscribed mesh is smaller).
pub fn area(m: &Mesh) -> f32 {
    m.faces
        .iter()
        .map(|f| 0.5 * (m.positions[f[1] as usize] - m.positions[f[0] as usize]).cross(m.positions[f[2] as usize] - m.positions[f[0] as usize]).length())
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outward(m: &Mesh, centre: impl Fn(Vec3) -> Vec3) {
        for f in &m.faces {
            let [a, b, c] = f.map(|i| m.positions[i as usize]);
            let n = (b - a).cross(c - a);
            let mid = (a + b + c) / 3.0;
            assert!(n.dot(mid - centre(mid)) > 0.0, "face {f:?} points inward");
        }
    }

    #[test]
    fn tessellations_face_outward_and_close_in_on_the_area() {
        let s = sphere(48, 96);
        outward(&s, |_| Vec3::ZERO);
        assert!((area(&s) / (4.0 * PI) - 1.0).abs() < 2e-3, "{}", area(&s));
        let c = cylinder(256);
        outward(&c, |p| Vec3::new(0.0, 0.0, p.z));
        assert!((area(&c) / TAU - 1.0).abs() < 1e-3);
        let d = disk(16, 256);
        assert!(d.faces.iter().all(|f| {
            let [a, b, c] = f.map(|i| d.positions[i as usize]);
            (b - a).cross(c - a).z > 0.0
        }));
        assert!((area(&d) / PI - 1.0).abs() < 1e-3);
        outward(&cube(), |_| Vec3::ZERO);
        assert!((area(&cube()) - 24.0).abs() < 1e-5);
        assert!(
            (area(&rectangle()) - 4.0).abs() < 1e-6
                && rectangle().faces.iter().all(|f| {
                    let r = rectangle();
                    let [a, b, c] = f.map(|i| r.positions[i as usize]);
                    (b - a).cross(c - a).z > 0.0
                })
        );
    }
}
