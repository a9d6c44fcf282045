//! Parallel loops over rows of pixels, with thread-local counters summed at the end (no
//! atomics or locks in the hot loop, so counts do not depend on the thread count).
use super::resources::Counters;
use indicatif::ProgressBar;
use rayon::prelude::*;
use std::ops::{Add, AddAssign};

/// Declares [`RayCounters`] from one list of `field => "report name"` lines: the struct,
/// its sum, and [`RayCounters::record`]. A new counter is one line here.
macro_rules! ray_counters {
    ( $( $(#[$doc:meta])* $field:ident => $name:literal ),+ $(,)? ) => {
        /// Per-worker counts of the work a parallel loop did.
        #[derive(Default, Clone, Copy, Debug, PartialEq, Eq)]
        pub struct RayCounters { $( $(#[$doc])* pub $field: u64, )+ }

        impl Add for RayCounters {
            type Output = RayCounters;
            fn add(self, o: RayCounters) -> RayCounters {
                RayCounters { $( $field: self.$field + o.$field, )+ }
            }
        }

        impl RayCounters {
            /// Every counter with its name in the report.
            pub fn named(&self) -> [(&'static str, u64); [$($name),+].len()] {
                [ $( ($name, self.$field), )+ ]
            }
        }
    };
}

ray_counters! {
    camera_rays => "camera_rays",
    shadow_rays => "shadow_rays",
    /// Rays after the first bounce (path continuation, mirror recursion, gather rays).
    secondary_rays => "secondary_rays",
    bvh_nodes_visited => "bvh_nodes_visited",
    prim_tests => "bvh_prim_tests",
    gather_queries => "gather_queries",
    tree_nodes_visited => "tree_nodes_visited",
    photons_tested => "photons_tested",
    /// Radiance estimates that came out negative (signed photons) and were clamped to 0.
    clamped_estimates => "clamped_estimates",
    /// Camera samples whose radiance came out NaN or infinite and were dropped.
    nonfinite_samples => "nonfinite_samples",
    /// Shadow-photon classes of (shading point, light) pairs (`shadow_test`).
    points_lit_by_photons => "points_lit_by_photons",
    points_shadowed_by_photons => "points_shadowed_by_photons",
    points_in_penumbra => "points_in_penumbra",
}

impl AddAssign for RayCounters {
    fn add_assign(&mut self, o: RayCounters) {
        *self = *self + o;
    }
}

impl RayCounters {
    /// Adds every non-zero count to the run's named counters (the ray counts always,
    /// so that a report says "0 shadow rays" rather than nothing).
    pub fn record(&self, c: &mut Counters) {
        for (name, v) in self.named() {
            if v > 0 || name == "camera_rays" || name == "shadow_rays" {
                c.add(name, v);
            }
        }
    }
}

/// Joins the per-chunk results of a parallel pass (in chunk order, so the result does not
/// depend on the thread count) and sums their counters.
pub fn concat_parts<T>(parts: Vec<(Vec<T>, RayCounters)>) -> (Vec<T>, RayCounters) {
    let mut all = Vec::with_capacity(parts.iter().map(|p| p.0.len()).sum());
    let mut counters = RayCounters::default();
    for (v, c) in parts {
        all.extend(v);
        counters += c;
    }
    (all, counters)
}

/// Runs `f` on each row (`width` items) in parallel on the current rayon pool, one
/// tracing span per row, and returns the summed counters.
pub fn par_rows<T, F>(items: &mut [T], width: usize, stage: &'static str, progress: Option<&ProgressBar>, f: F) -> RayCounters
where
    T: Send,
    F: Fn(usize, &mut [T], &mut RayCounters) + Sync,
{
    par_row_iter(items.par_chunks_mut(width.max(1)), stage, progress, f)
}

/// Rows per rayon task in [`par_row_iter`]: a few hundred µs of work, so the split costs
/// nothing measurable and the last task of a stage is short.
const ROWS_PER_TASK: usize = 4;

/// [`par_rows`] over any indexed parallel iterator of rows (e.g. several component
/// columns' row chunks zipped together): `f(y, row, counters)`.
pub fn par_row_iter<I, F>(rows: I, stage: &'static str, progress: Option<&ProgressBar>, f: F) -> RayCounters
where
    I: IndexedParallelIterator,
    F: Fn(usize, I::Item, &mut RayCounters) + Sync,
{
    // At most ROWS_PER_TASK rows per task. Why: rayon's adaptive split cuts 500 rows
    // into ~4 pieces on 2 threads and splits further only when a piece is stolen, so a
    // thread that finished early found nothing left to steal while the other ran its
    // last quarter (camera_hits on the ring: 41 ms and 50 ms busy, 12 ms idle).
    rows.enumerate()
        .with_max_len(ROWS_PER_TASK)
        .map(|(y, row)| {
            let _span = tracing::info_span!("row", stage, y).entered();
            let mut c = RayCounters::default();
            // A cancelled run skips its remaining rows; the pipeline then stops after this stage.
            if super::cancel::requested() {
                return c;
            }
            f(y, row, &mut c);
            if let Some(p) = progress {
                p.inc(1);
            }
            c
        })
        .reduce(RayCounters::default, |a, b| a + b)
}

/// Are `pixels` the whole `width` × `height` film in row-major order? The setup stage
/// spawns them so, into one archetype table; then the component columns themselves can
/// be split into rows, with no gathered array of references (which cost a serial pass and
/// ~50 B per pixel of fresh memory before any parallel work could start).
pub fn is_row_major(pixels: &[super::components::Pixel], width: u32, height: u32) -> bool {
    pixels.len() == width as usize * height as usize
        && pixels.par_iter().enumerate().all(|(i, p)| p.y as usize == i / width.max(1) as usize && p.x as usize == i % width.max(1) as usize)
}

/// A progress bar for a long loop of `len` steps, or `None` when progress is off.
pub fn progress_bar(enabled: bool, len: u64, label: &'static str) -> Option<ProgressBar> {
    if !enabled {
        return None;
    }
    let pb = ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template("{prefix:>12} [{bar:40}] {pos}/{len} {elapsed_precise} eta {eta}") {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_prefix(label);
    Some(pb)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ecs::Pixel;

    #[test]
    fn row_major_means_every_pixel_once_in_order() {
        let (w, h) = (5u32, 3u32);
        let mut px: Vec<Pixel> = (0..h).flat_map(|y| (0..w).map(move |x| Pixel { y, x })).collect();
        assert!(is_row_major(&px, w, h));
        assert!(!is_row_major(&px, h, w), "same count, other shape");
        assert!(!is_row_major(&px[1..], w, h), "a pixel missing");
        px.swap(3, 7);
        assert!(!is_row_major(&px, w, h), "two pixels swapped");
    }

    #[test]
    fn row_iter_visits_each_row_once_and_sums_counters() {
        let mut rows = vec![0u32; 12];
        let c = par_row_iter(rows.par_chunks_mut(4), "test", None, |y, row, c| {
            row.fill(y as u32 + 1);
            c.camera_rays += row.len() as u64;
        });
        assert_eq!(rows, [1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3]);
        assert_eq!(c.camera_rays, 12);
    }
}
