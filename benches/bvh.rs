//! BVH closest-hit throughput on a ~100k-triangle torus: coherent pinhole-camera rays and
//! incoherent random rays, on 1 thread and on all threads.
//!
//! `cargo bench --bench bvh` (criterion, ~30 s). Besides criterion's report, prints a
//! plain `rays/s` line per case and the build time.
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::{Vec2, Vec3};
use photonlab::geometry::{Bvh, Primitive, Ray, Shape, TraversalStats};
use rayon::prelude::*;
use std::f32::consts::TAU;
use std::time::{Duration, Instant};

/// Torus around +y, major radius 1, minor 0.35, `nu × nv × 2` one-sided outward triangles.
fn torus(nu: usize, nv: usize) -> Vec<Primitive> {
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

fn camera_rays(w: usize, h: usize) -> Vec<Ray> {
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

fn random_rays(n: usize, lo: Vec3, hi: Vec3) -> Vec<Ray> {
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

fn trace_all(bvh: &Bvh, rays: &[Ray]) -> (usize, TraversalStats) {
    rays.par_chunks(1024)
        .map(|chunk| {
            let mut st = TraversalStats::default();
            let hits = chunk.iter().filter(|r| bvh.closest_hit(r, f32::INFINITY, &mut st).is_some()).count();
            (hits, st)
        })
        .reduce(
            || (0, TraversalStats::default()),
            |a, b| {
                let st = TraversalStats { nodes_visited: a.1.nodes_visited + b.1.nodes_visited, prim_tests: a.1.prim_tests + b.1.prim_tests };
                (a.0 + b.0, st)
            },
        )
}

/// User + system CPU time of this process (Linux `/proc/self/stat`, 100 Hz ticks).
fn cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &s[s.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn bench(c: &mut Criterion) {
    let prims = torus(224, 224);
    let n_tris = prims.len();
    let t0 = Instant::now();
    let bvh = Bvh::build(prims);
    let build = t0.elapsed();
    let b = bvh.bounds();
    println!(
        "torus: {n_tris} triangles, BVH build {:.1} ms (all threads), {} nodes, depth {}, {:.1} MB",
        build.as_secs_f64() * 1e3,
        bvh.node_count(),
        bvh.depth(),
        bvh.memory_bytes() as f64 / 1e6
    );
    let cases = [("coherent", camera_rays(512, 512)), ("incoherent", random_rays(1 << 18, b.min, b.max))];
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut group = c.benchmark_group("bvh_closest_hit");
    for (name, rays) in &cases {
        group.throughput(Throughput::Elements(rays.len() as u64));
        for threads in [1, all] {
            let pool = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
                Ok(p) => p,
                Err(e) => panic!("rayon pool: {e}"),
            };
            // Plain numbers first, with per-ray traversal counters. The machine may be
            // shared: rays per CPU-second (process CPU time) is the per-core figure.
            let (t, cpu) = (Instant::now(), cpu_seconds());
            let (mut hits, mut st, mut reps) = (0, TraversalStats::default(), 0);
            while reps < 3 || t.elapsed() < Duration::from_millis(1500) {
                (hits, st) = pool.install(|| trace_all(&bvh, rays));
                reps += 1;
            }
            let dt = t.elapsed().as_secs_f64();
            let dcpu = cpu_seconds().zip(cpu).map(|(b, a)| b - a);
            let n = (rays.len() * reps) as f64;
            println!(
                "{name:>10}, {threads} thread(s): {:.2} M rays/s wall, {} ({:.0}% hit, {:.1} nodes, {:.1} prim tests per ray)",
                n / dt / 1e6,
                dcpu.map_or("?".into(), |c| format!("{:.2} M rays per CPU-second", n / c / 1e6)),
                100.0 * hits as f64 / rays.len() as f64,
                st.nodes_visited as f64 / rays.len() as f64,
                st.prim_tests as f64 / rays.len() as f64
            );
            group.bench_function(format!("{name}/{threads}t"), |bch| bch.iter(|| pool.install(|| trace_all(&bvh, rays)).0));
        }
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
