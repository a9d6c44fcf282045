//! The cache stage on the seed's Cornell box: merging keeps every wall's photon power,
//! radiance photons keep the final-gather error and cut the gather work.
mod common;
use common::*;
use photonlab::ecs::{MemoryUsage, RunSettings};
use photonlab::metrics::compare;
use photonlab::render::photon_maps::PhotonMaps;
use photonlab::run::{load_scene, plan};
use std::collections::BTreeMap;

const PHOTONS: &str = "photons: standard(count: 40000, caustic_count: 10000)";

/// Runs the pipeline of `stages` and returns the global map's photons (position,
/// normal, power) and the memory report.
fn global_map(stages: &str) -> (Vec<([f32; 3], [f32; 3], [f64; 3])>, MemoryUsage, BTreeMap<String, u64>) {
    let exp = experiment(&seed_scene("cornell_box_diffuse_sphere.obj"), 8, 8, stages, "");
    let (scene, _) = load_scene(&exp).unwrap();
    let settings = RunSettings { width: 8, height: 8, seed: 1, threads: 2, memory_budget_bytes: 1 << 30, progress: false };
    let mut p = plan(&exp, scene, settings);
    rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap().install(|| p.run()).unwrap();
    let maps = p.world.resource::<PhotonMaps>();
    let tree = maps.global.as_ref().expect("a global map");
    let photons = tree.photons().iter().map(|ph| (ph.pos, ph.normal().to_array(), ph.power().as_dvec3().to_array())).collect();
    (photons, p.world.resource::<MemoryUsage>().clone(), p.world.resource::<photonlab::ecs::Counters>().0.clone())
}

/// Which wall of the box (axis and side) a photon lies on, or `None` for the sphere.
fn wall(pos: [f32; 3], n: [f32; 3]) -> Option<(usize, bool)> {
    (0..3).find(|&a| n[a].abs() > 0.99 && pos[a].abs() > 0.999).map(|a| (a, n[a] > 0.0))
}

fn power_by_wall(ph: &[([f32; 3], [f32; 3], [f64; 3])]) -> BTreeMap<Option<(usize, bool)>, [f64; 3]> {
    let mut m = BTreeMap::new();
    for (p, n, pow) in ph {
        let e = m.entry(wall(*p, *n)).or_insert([0.0; 3]);
        for c in 0..3 {
            e[c] += pow[c];
        }
    }
    m
}

#[test]
fn merging_conserves_each_walls_power_and_shrinks_the_map() {
    let (base, base_mem, _) = global_map(&format!("{PHOTONS}, shade: photon_direct_vis(spp: 1)"));
    let want = power_by_wall(&base);
    assert_eq!(want.len(), 7, "six walls (one the light) and the sphere hold photons: {:?}", want.keys());
    for variant in ["merge_sum(radius: 0.05, min_neighbors: 4)", "merge_average(radius: 0.05, min_neighbors: 4)"] {
        let (merged, mem, counters) = global_map(&format!("{PHOTONS}, cache: {variant}, shade: photon_direct_vis(spp: 1)"));
        let got = power_by_wall(&merged);
        assert_eq!(got.keys().collect::<Vec<_>>(), want.keys().collect::<Vec<_>>());
        for (k, w) in &want {
            for c in 0..3 {
                // f32 storage of the summed powers: a few ulps per photon.
                assert!((got[k][c] - w[c]).abs() <= 1e-5 * w[c], "{variant}: wall {k:?} channel {c}: {} vs {}", got[k][c], w[c]);
            }
        }
        let n_merged = counters["photons_merged"];
        assert!(n_merged > base.len() as u64 / 10, "{variant}: only {n_merged} of {} merged", base.len());
        assert_eq!(base.len() as u64 - n_merged, merged.len() as u64, "{variant}: every photon is kept or merged");
        assert!(counters["cache_entries"] + n_merged <= base.len() as u64);
        assert!(mem.0["photon_map_global"] < base_mem.0["photon_map_global"], "{variant}: the map must shrink");
        assert!(mem.0["merge_grid"] > 0);
    }
}

#[test]
fn radiance_photons_keep_the_final_gather_error_and_cut_gather_work() {
    let reference = reference("cornell_box_diffuse_sphere");
    let shade = "shade: final_gather(spp: 2, gather_rays: 16, shadow_samples: 2)";
    let run = |cache: &str| render(&experiment(&seed_scene("cornell_box_diffuse_sphere.obj"), 32, 32, &format!("{PHOTONS}, {cache}, {shade}"), ""));
    let off = run("cache: off()");
    let rp = run("cache: radiance_photons(fraction: 0.125)");
    let (e_off, e_rp) = (compare(&off.film, &reference).unwrap().relmse, compare(&rp.film, &reference).unwrap().relmse);
    eprintln!("relMSE: off {e_off}, radiance photons {e_rp}");
    assert!(e_rp <= e_off * 1.05, "relMSE with radiance photons {e_rp} vs off {e_off}");
    let (c_off, c_rp) = (&off.report.counters, &rp.report.counters);
    let entries = c_rp["cache_entries"];
    let stored = c_rp["tree_photons_global"];
    // Each photon is taken with probability 1/8 (a per-photon hash): binomial, 4 sigma.
    let (want, sigma) = (stored as f64 / 8.0, (stored as f64 * 0.125 * 0.875).sqrt());
    assert!((entries as f64 - want).abs() < 4.0 * sigma, "{entries} entries, want an eighth of {stored} global photons");
    assert_eq!(c_off.get("cache_entries"), None);
    // Shading work: one k = 1 lookup per gather hit instead of a k = 50 gather.
    for key in ["tree_nodes_visited", "photons_tested"] {
        let (a, b) = (c_off[key], c_rp[key]);
        eprintln!("{key}: {b} with radiance photons (+ {} precomputing) vs {a} without", c_rp[&format!("cache_{key}")]);
        assert!(b * 2 < a, "{key}: {b} with radiance photons vs {a} without");
    }
    // The precomputation is a fixed cost, one density estimate per entry whatever the
    // image size (two with `indirect_entries`); it pays off once the gather hits
    // outnumber the entries (docs/cache.md has the figures at 250x250).
    assert_eq!(c_rp["cache_gather_queries"], entries);
    assert!(rp.report.memory_bytes["radiance_cache"] > 0);
    assert_eq!(rp.film.count_nan_inf(), (0, 0));
}

#[test]
fn cache_variants_do_not_depend_on_the_thread_count() {
    for cache in ["merge_sum(radius: 0.05, min_neighbors: 4)", "merge_average(radius: 0.05, min_neighbors: 4)", "radiance_photons()"] {
        let stages = format!("photons: standard(count: 10000, caustic_count: 2000), cache: {cache}, shade: final_gather(spp: 1, gather_rays: 4)");
        let mut a = experiment(&seed_scene("cornell_box_reflective_sphere.obj"), 16, 16, &stages, "");
        let mut b = a.clone();
        a.threads = 1;
        b.threads = 2;
        let (ra, rb) = (render(&a), render(&b));
        assert!(ra.film.pixels == rb.film.pixels, "{cache}: images differ between 1 and 2 threads");
        assert_eq!(ra.report.counters.get("cache_entries"), rb.report.counters.get("cache_entries"));
        assert!(ra.report.counters["cache_entries"] > 0);
    }
}

/// With indirect-only entries, the precompute makes only the entries the shading variant
/// reads: `photon_direct_vis` reads first-hit (indirect) values, so one estimate per
/// entry; `final_gather` also reads full values at its gather hits, so two.
#[test]
fn radiance_photons_precompute_only_what_the_shader_reads() {
    let cache = "cache: radiance_photons(indirect_entries: true)";
    for (shade, per_entry) in [("photon_direct_vis(spp: 1)", 1), ("final_gather(spp: 1, gather_rays: 4)", 2)] {
        let (_, mem, counters) = global_map(&format!("{PHOTONS}, {cache}, shade: {shade}"));
        let entries = counters["cache_entries"];
        assert!(entries > 1000, "{shade}: {entries} entries");
        assert_eq!(counters["cache_gather_queries"], per_entry * entries, "{shade}");
        assert!(mem.0["radiance_cache"] > 0, "{shade}");
    }
}

/// Without a caustic map, the indirect-only radiance photons also hold the global map's
/// caustic-path photons, so `photon_direct_vis` reads both first-hit terms with one
/// nearest-entry lookup: the image keeps the error of the per-pixel estimates (caustic
/// from the global map's specular-path photons + indirect) against the converged
/// reference, and the mirror sphere's caustic is in it (the image is brighter than with
/// the indirect photons alone) while the shading tests a fraction of the photons.
#[test]
fn radiance_photons_carry_the_caustic_paths_when_there_is_no_caustic_map() {
    let reference = reference("cornell_box_reflective_sphere");
    let photons = "photons: standard(count: 40000, caustic_count: 0)";
    let run = |cache: &str, terms: &str| {
        let shade = format!("shade: photon_direct_vis(spp: 4, shadow_samples: 4, terms: {terms})");
        render(&experiment(&seed_scene("cornell_box_reflective_sphere.obj"), 32, 32, &format!("{photons}, {cache}, {shade}"), "direct_light: ratio"))
    };
    let full = run("cache: off()", "all");
    let folded = run("cache: radiance_photons(indirect_entries: true)", "all");
    assert!(folded.report.notes.iter().any(|n| n.contains("caustic-path photons")), "{:?}", folded.report.notes);
    let (e_full, e_folded) = (compare(&full.film, &reference).unwrap().relmse, compare(&folded.film, &reference).unwrap().relmse);
    eprintln!("relMSE: per-pixel estimates {e_full}, folded radiance photons {e_folded}");
    assert!(e_folded <= e_full * 1.1, "relMSE with folded entries {e_folded} vs per-pixel estimates {e_full}");
    let (m_full, m_folded) = (full.film.mean(), folded.film.mean());
    for k in 0..3 {
        assert!((m_folded[k] - m_full[k]).abs() < 0.02 * m_full[k], "means: folded {m_folded} vs per-pixel {m_full}");
    }
    // The caustic term is really in the folded lookups: the per-pixel caustic estimate
    // alone has a share of the image (3-9 % of the photon terms), and the folded photon
    // terms equal caustic + indirect.
    let caustic = run("cache: off()", "caustic").film.mean();
    let global = run("cache: off()", "global").film.mean();
    assert!(caustic[0] > 0.005 * m_full[0], "caustic share {caustic} of {m_full}");
    let rp = |terms: &str| run("cache: radiance_photons(indirect_entries: true)", terms).film.mean();
    let photon_terms = m_folded - rp("direct") - rp("emitted");
    for k in 0..3 {
        let want = caustic[k] + global[k];
        // Within half the caustic term: leaving it out would miss by all of it.
        assert!((photon_terms[k] - want).abs() < 0.5 * caustic[k], "photon terms {photon_terms} vs caustic {caustic} + global {global}");
    }
    let (a, b) = (full.report.counters["photons_tested"], folded.report.counters["photons_tested"]);
    assert!(b * 3 < a, "photons tested: folded {b} vs per-pixel {a}");
}
