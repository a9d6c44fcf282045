//! The BVH benches' inputs: the 100k-triangle torus, coherent camera rays and incoherent
//! random rays, the dump of the inputs for `scripts/embree`, and for `bvh_layouts` the
//! `BVH_V1..4` tree specifications and the 8-wide tree statistics it prints.
use glam::{Vec2, Vec3};
#[cfg(feature = "bvh-experiments")]
use photonlab::geometry::Bvh;
#[cfg(feature = "bvh-experiments")]
use photonlab::geometry::bvh::{BuildOptions, Collapse8, CollapseCosts};
use photonlab::geometry::{Primitive, Ray, Shape};
use std::f32::consts::TAU;

/// Torus around +y, major radius 1, minor 0.35, `nu × nv × 2` one-sided outward triangles.
pub fn torus(nu: usize, nv: usize) -> Vec<Primitive> {
    let (big_r, small_r) = (1.0f32, 0.35f32);
    let pos = |i: usize, j: usize| {
        let (u, v) = (TAU * (i % nu) as f32 / nu as f32, TAU * (j % nv) as f32 / nv as f32);
        let ring = big_r + small_r * v.cos();
        Vec3::new(ring * u.cos(), small_r * v.sin(), ring * u.sin())
    };
    let mut prims = Vec::with_capacity(2 * nu * nv);
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (pos(i, j), pos(i + 1, j), pos(i + 1, j + 1), pos(i, j + 1));
            for mut p in [[a, b, c], [a, c, d]] {
                // Face outward: normal along the direction from the tube's centre line.
                let centre = (p[0] + p[1] + p[2]) / 3.0;
                let spine = Vec3::new(centre.x, 0.0, centre.z).normalize() * big_r;
                let n = (p[1] - p[0]).cross(p[2] - p[1]);
                if n.dot(centre - spine) < 0.0 {
                    p.swap(1, 2);
                }
                prims.push(Primitive { shape: Shape::Triangle { p, uv: [Vec2::ZERO; 3], two_sided: false }, material: 0 });
            }
        }
    }
    prims
}

pub fn camera_rays(w: usize, h: usize) -> Vec<Ray> {
    let eye = Vec3::new(0.0, 1.6, 3.2);
    let fwd = (Vec3::ZERO - eye).normalize();
    let right = fwd.cross(Vec3::Y).normalize();
    let up = right.cross(fwd);
    let half = (40f32.to_radians() * 0.5).tan();
    let mut rays = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            let sx = (2.0 * (x as f32 + 0.5) / w as f32 - 1.0) * half;
            let sy = (1.0 - 2.0 * (y as f32 + 0.5) / h as f32) * half;
            rays.push(Ray::new(eye, (fwd + right * sx + up * sy).normalize()));
        }
    }
    rays
}

pub fn random_rays(n: usize, lo: Vec3, hi: Vec3) -> Vec<Ray> {
    let mut s = 0x2545_f491_4f6c_dd1du64;
    let mut f = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..n)
        .map(|_| {
            let o = lo + (hi - lo) * Vec3::new(f(), f(), f());
            let d = loop {
                let v = Vec3::new(f(), f(), f()) * 2.0 - Vec3::ONE;
                if v.length_squared() > 1e-4 && v.length_squared() <= 1.0 {
                    break v.normalize();
                }
            };
            Ray::new(o, d)
        })
        .collect()
}

/// Build options of variant tree `k` from `BVH_V{k+1}`, comma-separated `key=value`:
/// `bins=32`, `tc=1.0` (binary SAH traversal cost), `leaf=8` (most primitives per binary
/// leaf), `sah=NODE:BLOCK:MAXBLOCKS` (the SAH-optimal 8-wide collapse with these costs) or
/// `greedy`, `pairs` (the collapse counts leaf blocks in pairs, as `tuning::PAIR8` tests
/// them; after `sah`). Unset: v1 `leaf=8,greedy` (leaves of up to 8 primitives, greedy
/// collapse), v2 `greedy` (the default binary tree, greedy collapse), v3
/// `leaf=8,sah=1:0.5:2`, v4 `bins=32`; anything unset in a spec is as in `Bvh::build`
/// (`BuildOptions::default`).
#[cfg(feature = "bvh-experiments")]
pub fn variant_options(k: usize) -> (String, BuildOptions) {
    let spec = std::env::var(format!("BVH_V{}", k + 1)).unwrap_or_else(|_| ["leaf=8,greedy", "greedy", "leaf=8,sah=1:0.5:2", "bins=32"][k].to_string());
    let mut o = BuildOptions::default();
    for kv in spec.split(',').filter(|s| !s.is_empty()) {
        let (key, val) = kv.split_once('=').unwrap_or((kv, ""));
        let num = |v: &str| v.parse::<f64>().unwrap_or_else(|e| panic!("BVH_V{}: {kv}: {e}", k + 1));
        match key {
            "bins" => o.bins = num(val) as usize,
            "tc" => o.traversal_cost = num(val),
            "leaf" => o.max_leaf = num(val) as usize,
            "greedy" => o.collapse8 = Collapse8::Greedy,
            "pairs" => {
                if let Collapse8::Sah(c) = &mut o.collapse8 {
                    c.pairs = true;
                }
            }
            "sah" => {
                let p: Vec<f64> = val.split(':').map(num).collect();
                let d = CollapseCosts::default();
                o.collapse8 = Collapse8::Sah(CollapseCosts {
                    node: p.first().copied().unwrap_or(d.node),
                    block: p.get(1).copied().unwrap_or(d.block),
                    max_leaf_blocks: p.get(2).map_or(d.max_leaf_blocks, |&b| b as u32),
                    pairs: false,
                });
            }
            _ => panic!("BVH_V{}: unknown key {key} (bins, tc, leaf, sah, greedy)", k + 1),
        }
    }
    (spec, o)
}

/// Node and slot statistics of a tree's 8-wide nodes.
#[cfg(feature = "bvh-experiments")]
pub fn wide8_stats(bvh: &Bvh) -> String {
    let mut by_kind = [0usize; 8];
    for n in bvh.wide8().nodes.iter() {
        for &r in &n.refs {
            by_kind[(r & 7) as usize] += 1;
        }
    }
    let blocks = &bvh.wide().blocks;
    let lanes: usize = blocks.iter().map(|b| b.lanes as usize).sum();
    let slots = 8 * bvh.wide8().nodes.len();
    format!(
        "8-wide: {} nodes, leaf references by blocks (1..6) {:?}, {} empty slots ({:.0}%); {} blocks, {:.2} lanes per block",
        bvh.wide8().nodes.len(),
        &by_kind[1..7],
        by_kind[0],
        100.0 * by_kind[0] as f64 / slots.max(1) as f64,
        blocks.len(),
        lanes as f64 / blocks.len().max(1) as f64
    )
}

/// Write the triangles (`torus.f32`: 9 floats each) and each ray set (`NAME.f32`: origin
/// and direction, 6 floats each) as raw little-endian f32, for `scripts/embree/run.py`.
pub fn dump(dir: &std::path::Path, prims: &[Primitive], cases: &[(&str, Vec<Ray>)]) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let mut tris = Vec::with_capacity(prims.len() * 36);
    for p in prims {
        if let Shape::Triangle { p, .. } = &p.shape {
            for v in p {
                for c in v.to_array() {
                    tris.extend_from_slice(&c.to_le_bytes());
                }
            }
        }
    }
    std::fs::write(dir.join("torus.f32"), tris)?;
    for (name, rays) in cases {
        let mut b = Vec::with_capacity(rays.len() * 24);
        for r in rays {
            for c in r.o.to_array().into_iter().chain(r.d.to_array()) {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        std::fs::write(dir.join(format!("{name}.f32")), b)?;
    }
    Ok(())
}
