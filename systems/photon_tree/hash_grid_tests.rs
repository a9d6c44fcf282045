//! Tests of the hash grid (`hash_grid.rs`): memory per photon, agreement with brute force
//! and with the kd-tree, the automatic cell size, and determinism across thread counts.
use super::*;
use crate::photon_map::{conformance, synthetic};
use crate::systems::photon_tree::median;

#[test]
fn automatic_grid_stays_within_40_bytes_per_photon() {
    // The shading-time budget of 40 B per photon. With the automatic cell size a cell holds ≥ 8
    // photons on average and the table ≤ 4/3 slot per cell: ≤ 36 + 16·(4/3)/8 B.
    for (what, photons) in [
        ("surfaces 20k", synthetic::on_surfaces(20_000, 2)),
        ("surfaces 300k", synthetic::on_surfaces(300_000, 3)),
        ("uniform 100k", synthetic::uniform(100_000, 4)),
    ] {
        let grid = build(photons, &Params::default());
        let b = grid.bytes_per_photon();
        assert!(b <= 38.7, "{what}: {b:.2} B per photon");
        assert!(grid.cells * 4 <= grid.slots.len() * 3 + 4, "{what}: load factor above 3/4");
    }
}

#[test]
fn agrees_with_brute_force() {
    for cell_size in [0.0f32, 0.003, 0.05, 0.4, 5.0] {
        for (what, photons) in conformance::distributions() {
            let grid = build(photons, &Params { cell_size });
            conformance::check_all(&grid, &format!("{what} cell {cell_size}"));
        }
    }
    conformance::check_prunes(&build(synthetic::uniform(50_000, 9), &Params::default()));
}

/// The same neighbours as the median kd-tree on surface photons (indices differ, as
/// each structure stores its own order, so compare positions and distances).
#[test]
fn agrees_with_kd_tree() {
    let photons = synthetic::on_surfaces(30_000, 7);
    let grid = build(photons.clone(), &Params::default());
    let tree = median::build(photons, &Default::default());
    let mut rng = synthetic::Rng::new(3);
    let (mut s1, mut s2) = (QueryStats::default(), QueryStats::default());
    for _ in 0..300 {
        let (q, _) = synthetic::surface_point(&mut rng);
        for r in [0.01f32, 0.05] {
            let (mut a, mut b) = (Vec::new(), Vec::new());
            grid.for_each_within(q, r * r, &mut s1, &mut |i, d| a.push((grid.photons().positions()[i as usize].map(f32::to_bits), d.to_bits())));
            tree.for_each_within(q, r * r, &mut s2, &mut |i, d| b.push((tree.photons().positions()[i as usize].map(f32::to_bits), d.to_bits())));
            a.sort();
            b.sort();
            assert_eq!(a, b, "within {r} of {q}");
        }
    }
}

#[test]
fn auto_cell_size_aims_at_the_target_occupancy() {
    let grid = build(synthetic::on_surfaces(200_000, 2), &Params::default());
    let per_cell = grid.photons().len() as f64 / grid.occupied_cells() as f64;
    assert!((TARGET_PER_CELL / 2.0..=TARGET_PER_CELL * 2.0).contains(&per_cell), "{per_cell} photons per cell");
    assert_eq!(grid.leaf_boxes().len(), grid.occupied_cells());
    assert_eq!(grid.depth(), 1);
    // Every photon lies in its cell's box.
    let mut n = 0;
    for s in grid.slots.iter().filter(|s| s.key != EMPTY_KEY) {
        let b = grid.cell_box(unpack(s.key));
        for p in &grid.photons().positions()[s.start as usize..(s.start + s.count) as usize] {
            let p = Vec3::from_array(*p);
            assert!(b.dist2(p) <= (1e-5 * grid.cell_size()).powi(2), "{p:?} outside {b:?}");
            n += 1;
        }
    }
    assert_eq!(n, 200_000);
}

#[test]
fn build_is_deterministic_across_thread_counts() {
    let photons = synthetic::on_surfaces(100_000, 4);
    let a = build(photons.clone(), &Params::default());
    let b = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| build(photons, &Params::default()));
    assert_eq!(a.photons(), b.photons());
}
