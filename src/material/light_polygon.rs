//! Emitting triangles merged into the planar polygons they came from, for the closed-form
//! direct light ([`crate::render::polygon_irradiance`]).
//!
//! Why: Lambert's formula sums one term per boundary edge. A quad light split into two
//! triangles has the diagonal twice, traversed in opposite directions, so its two terms
//! cancel exactly in the sum: the quad's four edges give the same integral as the
//! triangles' six, with four vertex normalisations instead of six and one horizon clip
//! instead of two. The seed's scenes describe their lights as `f` quads, which the loader
//! splits; the Cornell box's light is the whole front wall, one quad, and its closed form
//! runs at every shading point.
//!
//! Triangles pair up when they share an edge (two vertices equal within a relative
//! 1e-6), lie in one plane facing the same way, belong to the same light with the same
//! radiance, and the quad they make is convex (so that clipping it to a receiver's
//! horizon with one plane still gives one convex polygon, at most five vertices). Every
//! other triangle stays a polygon of its own.
use super::light::LightTriangle;
use glam::Vec3;

/// A planar convex emitter of one light: a triangle, or two triangles of a split quad.
#[derive(Clone, Copy, Debug)]
pub struct LightPolygon {
    /// Vertices in order around the boundary; the first `len` are used.
    pub v: [Vec3; 4],
    pub len: usize,
    /// Unit normal of the emitting side.
    pub n: Vec3,
    pub le: Vec3,
    pub light_id: u16,
    /// The triangles (indices into `Lights::tris`) it is made of; `tris[1]` is
    /// `usize::MAX` for a single triangle.
    pub tris: [usize; 2],
    /// Share of the polygon's area in `tris[0]` (1 for a single triangle).
    pub first_area_fraction: f32,
}

impl LightPolygon {
    /// The boundary vertices.
    pub fn vertices(&self) -> &[Vec3] {
        &self.v[..self.len]
    }

    fn single(i: usize, t: &LightTriangle) -> LightPolygon {
        let v = [t.p0, t.p0 + t.e1, t.p0 + t.e2, Vec3::ZERO];
        LightPolygon { v, len: 3, n: t.n, le: t.le, light_id: t.light_id, tris: [i, usize::MAX], first_area_fraction: 1.0 }
    }
}

/// The polygons of `tris`, in the order of their first triangle.
pub fn merge_into_polygons(tris: &[LightTriangle]) -> Vec<LightPolygon> {
    let mut used = vec![false; tris.len()];
    let mut out = Vec::with_capacity(tris.len());
    for i in 0..tris.len() {
        if used[i] {
            continue;
        }
        used[i] = true;
        let partner = (i + 1..tris.len()).filter(|&j| !used[j]).find_map(|j| quad_of(&tris[i], &tris[j]).map(|q| (j, q)));
        out.push(match partner {
            Some((j, v)) => {
                used[j] = true;
                let (a, b) = (&tris[i], &tris[j]);
                LightPolygon { v, len: 4, n: a.n, le: a.le, light_id: a.light_id, tris: [i, j], first_area_fraction: a.area / (a.area + b.area) }
            }
            None => LightPolygon::single(i, &tris[i]),
        });
    }
    out
}

/// The convex quad that triangles `a` and `b` make, if they share an edge and a plane
/// (see the module doc), with its vertices in `a`'s winding.
fn quad_of(a: &LightTriangle, b: &LightTriangle) -> Option<[Vec3; 4]> {
    if a.light_id != b.light_id || a.le != b.le || a.n.dot(b.n) < 1.0 - 1e-6 {
        return None;
    }
    let va = [a.p0, a.p0 + a.e1, a.p0 + a.e2];
    let vb = [b.p0, b.p0 + b.e1, b.p0 + b.e2];
    let scale = va.iter().chain(&vb).map(|v| v.abs().max_element()).fold(0.0f32, f32::max).max(f32::MIN_POSITIVE);
    let tol = 1e-6 * scale;
    if (b.p0 - a.p0).dot(a.n).abs() > tol {
        return None;
    }
    let same = |x: Vec3, y: Vec3| (x - y).abs().max_element() <= tol;
    // The edge (va[k], va[k+1]) that b also has, and b's vertex off it.
    for k in 0..3 {
        let (p, q) = (va[k], va[(k + 1) % 3]);
        let on_edge: Vec<usize> = (0..3).filter(|&m| same(vb[m], p) || same(vb[m], q)).collect();
        if on_edge.len() != 2 {
            continue;
        }
        let Some(off) = (0..3).find(|m| !on_edge.contains(m)) else { continue };
        // a's vertices from q round to p, then b's far vertex between p and q.
        let quad = [q, va[(k + 2) % 3], p, vb[off]];
        return is_convex(&quad, a.n).then_some(quad);
    }
    None
}

/// Every turn of the boundary goes the same way about `n`, none of them straight back.
fn is_convex(v: &[Vec3; 4], n: Vec3) -> bool {
    let turns: Vec<f32> = (0..4).map(|i| (v[(i + 1) % 4] - v[i]).cross(v[(i + 2) % 4] - v[(i + 1) % 4]).dot(n)).collect();
    turns.iter().all(|&t| t > 0.0) || turns.iter().all(|&t| t < 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri(p: [Vec3; 3], light_id: u16) -> LightTriangle {
        let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
        let c = e1.cross(e2);
        let area = 0.5 * c.length();
        LightTriangle { p0: p[0], e1, e2, n: c.normalize(), area, centroid: (p[0] + p[1] + p[2]) / 3.0, radius: 1.0, le: Vec3::ONE, prim: 0, light_id }
    }

    /// A quad split along either diagonal merges into one polygon holding its four
    /// corners; the area shares add up.
    #[test]
    fn a_split_quad_merges_into_its_four_corners() {
        let c = [Vec3::new(-1.0, -1.0, 1.0), Vec3::new(1.0, -1.0, 1.0), Vec3::new(1.0, 1.0, 1.0), Vec3::new(-1.0, 1.0, 1.0)];
        for (t0, t1) in [([c[0], c[1], c[2]], [c[0], c[2], c[3]]), ([c[1], c[2], c[3]], [c[1], c[3], c[0]])] {
            let polys = merge_into_polygons(&[tri(t0, 0), tri(t1, 0)]);
            assert_eq!(polys.len(), 1);
            let p = &polys[0];
            assert_eq!((p.len, p.tris), (4, [0, 1]));
            for corner in c {
                assert!(p.vertices().iter().any(|v| (*v - corner).length() < 1e-6), "{corner} missing from {:?}", p.vertices());
            }
            assert!((p.first_area_fraction - 0.5).abs() < 1e-6);
            assert!(is_convex(&p.v, p.n));
        }
    }

    /// Triangles of different lights, planes, or facing, non-adjacent ones, and pairs that
    /// would make a non-convex quad stay apart.
    #[test]
    fn only_coplanar_adjacent_convex_pairs_of_one_light_merge() {
        let (a, b, c) = (Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0));
        let d = Vec3::new(1.0, 1.0, 0.0);
        let base = tri([a, b, c], 0);
        // Different light id.
        assert_eq!(merge_into_polygons(&[base, tri([b, d, c], 1)]).len(), 2);
        // Folded out of the plane.
        assert_eq!(merge_into_polygons(&[base, tri([b, Vec3::new(1.0, 1.0, 0.5), c], 0)]).len(), 2);
        // Facing the other way.
        assert_eq!(merge_into_polygons(&[base, tri([b, c, d], 0)]).len(), 2);
        // Sharing only a vertex.
        assert_eq!(merge_into_polygons(&[base, tri([b, Vec3::new(2.0, 0.0, 0.0), Vec3::new(2.0, 1.0, 0.0)], 0)]).len(), 2);
        // The far vertex pulled inside: a dart, not convex.
        assert_eq!(merge_into_polygons(&[base, tri([b, c, Vec3::new(0.2, 0.2, 0.0)], 0)]).len(), 2);
        // Three triangles: two pair up, one stays.
        let polys = merge_into_polygons(&[base, tri([b, d, c], 0), tri([Vec3::new(5.0, 0.0, 0.0), Vec3::new(6.0, 0.0, 0.0), Vec3::new(5.0, 1.0, 0.0)], 0)]);
        assert_eq!(polys.iter().map(|p| p.len).collect::<Vec<_>>(), vec![4, 3]);
        assert_eq!(polys[1].tris, [2, usize::MAX]);
    }
}
