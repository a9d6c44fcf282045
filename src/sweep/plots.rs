//! The sweep's plots, drawn with plotters into PNG (its bitmap backend, encoded by the
//! `image` crate) and SVG: error against time (log-log, one line per series, the
//! reference's own noise floor dashed) and the per-stage time of each run (stacked bars).
//!
//! Error against time is how variants are compared fairly (e.g. Hachisuka et al. 2008,
//! Fig. 7; rustlight's equal-time comparisons): a method is better only if it reaches a
//! lower error in the same time.
use super::records::{Metric, RunRecord};
use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// The embedded font (DejaVu Sans, Bitstream Vera licence, see assets/fonts/): plots
/// draw the same text on every machine, no system font lookup.
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
static FONT_ONCE: std::sync::Once = std::sync::Once::new();

fn register_font() {
    FONT_ONCE.call_once(|| {
        // The bytes are a valid TTF (checked by the tests); on failure text is missing.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// One line of the error-against-time plot.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub label: String,
    /// (seconds, error by the plotted metric), sorted by time.
    pub points: Vec<(f64, f64)>,
}

/// Groups the runs into lines. If some override takes several numeric values across
/// the runs (a parameter range, e.g. `photons.count`), it is the axis the lines run
/// along and each line is one combination of the other overrides; otherwise there is one
/// line per shading variant. Runs of different scenes never share a line (their labels
/// start with the scene's name when the sweep has several). A progressive run (`sppm`,
/// with an `error_curve`) is a line of its own through its passes, at the seconds of the
/// stages before shading plus the shading seconds of each pass (for the metrics its passes
/// were measured by: RMSE and relMSE; for FLIP and SSIM it is one point). Runs without a
/// value of `metric` are left out.
pub fn error_series(runs: &[RunRecord], metric: Metric) -> Vec<Series> {
    let measured = |r: &RunRecord| r.report.error.as_ref().and_then(|e| metric.of(e)).is_some();
    let scenes: std::collections::BTreeSet<&str> = runs.iter().filter(|r| measured(r)).map(|r| r.report.scene.as_str()).collect();
    let scene_prefix = |r: &RunRecord| if scenes.len() > 1 { format!("{}: ", scene_name(&r.report.scene)) } else { String::new() };
    let per_pass = |r: &RunRecord| r.report.error_curve.len() > 1 && r.report.error_curve.iter().all(|c| metric.of_pass(c).is_some());
    let (curves, single): (Vec<&RunRecord>, Vec<&RunRecord>) = runs.iter().filter(|r| measured(r)).partition(|r| per_pass(r));
    let mut out = grouped_series(&single, metric, &scene_prefix);
    for r in curves {
        let before_shading = r.stage_seconds() - r.seconds_of("shade");
        let mut points: Vec<(f64, f64)> =
            r.report.error_curve.iter().filter_map(|c| Some(((before_shading + c.seconds).max(1e-6), metric.of_pass(c)?.max(1e-12)))).collect();
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        out.push(Series { label: format!("{}{} (per pass)", scene_prefix(r), r.dir_name), points });
    }
    out
}

/// A scene path's file stem, for labels.
fn scene_name(path: &str) -> String {
    Path::new(path).file_stem().map_or_else(|| path.to_string(), |s| s.to_string_lossy().into_owned())
}

/// [`error_series`] for the runs that are one point each.
fn grouped_series(runs: &[&RunRecord], metric: Metric, scene_prefix: &dyn Fn(&RunRecord) -> String) -> Vec<Series> {
    let keys: Vec<String> = {
        let mut k: Vec<String> = Vec::new();
        for r in runs {
            for s in &r.set {
                if let Some((p, _)) = s.split_once('=') {
                    if !k.iter().any(|x| x == p.trim()) {
                        k.push(p.trim().to_string());
                    }
                }
            }
        }
        k
    };
    let numeric_axis = keys.iter().find(|k| {
        let vals: Vec<Option<&str>> = runs.iter().map(|r| r.override_value(k)).collect();
        let distinct: std::collections::HashSet<_> = vals.iter().flatten().collect();
        vals.iter().all(|v| v.is_some_and(|v| v.parse::<f64>().is_ok())) && distinct.len() > 1
    });
    let label_of = |r: &RunRecord| -> String {
        match numeric_axis {
            Some(axis) => {
                let parts: Vec<String> = keys.iter().filter(|k| *k != axis).filter_map(|k| r.override_value(k).map(|v| format!("{k}={v}"))).collect();
                if parts.is_empty() { r.variant("shade").unwrap_or("run").to_string() } else { parts.join(" ") }
            }
            None => r.variant("shade").unwrap_or("run").to_string(),
        }
    };
    let mut out: Vec<Series> = Vec::new();
    for r in runs {
        let Some(v) = r.report.error.as_ref().and_then(|e| metric.of(e)) else { continue };
        let label = format!("{}{}", scene_prefix(r), label_of(r));
        let p = (r.stage_seconds().max(1e-6), v.max(1e-12));
        match out.iter_mut().find(|s| s.label == label) {
            Some(s) => s.points.push(p),
            None => out.push(Series { label, points: vec![p] }),
        }
    }
    for s in &mut out {
        s.points.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    out
}

/// A tick label with three significant digits and no trailing zeros.
fn tick(v: f64) -> String {
    if !(v > 0.0) || !v.is_finite() {
        return format!("{v}");
    }
    if !(1e-4..1e5).contains(&v) {
        return format!("{v:.1e}");
    }
    let decimals = (2 - v.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
}

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing a plot: {e:?}")
}

/// Log range around `lo..hi` with some room, never empty, and holding a power of ten:
/// plotters puts a log axis's labels at the powers of ten in range and steps above them,
/// so a range inside one decade (FLIP 0.15–0.6, times 0.02–0.05 s) had no label at all;
/// its start is then moved down to the decade's power of ten.
fn log_range(lo: f64, hi: f64) -> std::ops::Range<f64> {
    let (lo, hi) = if lo < hi { (lo, hi) } else { (lo * 0.5, lo * 2.0) };
    let (a, b) = (lo / 1.5, hi * 1.5);
    let decade = 10f64.powf(a.log10().floor());
    // A hair below the power of ten: plotters finds it as 10^ceil(ln a / ln 10), and
    // ln 0.01 / ln 10 is -1.9999999999999996.
    let a = if decade * 10.0 > b { decade * (1.0 - 1e-9) } else { a };
    a..b
}

/// `error_vs_time.png` and `.svg`: `metric` against seconds, log-log, with one dashed
/// noise floor per `(reference, value)` in `noise_floors` (in the metric's units).
pub fn error_vs_time(series: &[Series], noise_floors: &[(String, f64)], title: &str, metric: Metric, png: &Path, svg: &Path) -> Result<()> {
    let y_desc = format!("{} against the reference", metric.label());
    let floor_name = metric.label();
    let pts: Vec<(f64, f64)> = series.iter().flat_map(|s| s.points.iter().copied()).collect();
    if pts.is_empty() {
        anyhow::bail!("no run has an error measurement to plot");
    }
    let (x0, x1) = pts.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (mut y0, mut y1) = pts.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    for &(_, n) in noise_floors.iter().filter(|f| f.1 > 0.0) {
        y0 = y0.min(n);
        y1 = y1.max(n);
    }
    let (xr, yr) = (log_range(x0, x1), log_range(y0, y1));
    macro_rules! draw_fn {
        () => {
            |root| -> Result<()> {
                root.fill(&WHITE).map_err(err)?;
                let mut chart = ChartBuilder::on(&root)
                    .caption(title, ("sans-serif", 22))
                    .margin(12)
                    .x_label_area_size(44)
                    .y_label_area_size(70)
                    .build_cartesian_2d(xr.clone().log_scale(), yr.clone().log_scale())
                    .map_err(err)?;
                chart
                    .configure_mesh()
                    .light_line_style(WHITE.mix(0.0))
                    .x_label_formatter(&|v| tick(*v))
                    .y_label_formatter(&|v| tick(*v))
                    .x_desc("seconds (all stages, without scene load)")
                    .y_desc(y_desc.as_str())
                    .draw()
                    .map_err(err)?;
                for (i, s) in series.iter().enumerate() {
                    let c = Palette99::pick(i).to_rgba();
                    chart
                        .draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(2)))
                        .map_err(err)?
                        .label(s.label.as_str())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
                    chart.draw_series(s.points.iter().map(|&p| Circle::new(p, 4, c.filled()))).map_err(err)?;
                }
                for (k, (name, n)) in noise_floors.iter().filter(|f| f.1 > 0.0).enumerate() {
                    let n = *n;
                    let style = BLACK.mix(0.6 - 0.15 * (k % 3) as f64).stroke_width(1);
                    let label = if noise_floors.len() > 1 {
                        format!("{name} reference noise ({floor_name} {n:.4})")
                    } else {
                        format!("reference noise ({floor_name} {n:.4})")
                    };
                    chart
                        .draw_series(DashedLineSeries::new([(xr.start, n), (xr.end, n)], 8, 6, style))
                        .map_err(err)?
                        .label(label)
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
                }
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK.mix(0.4))
                    .position(SeriesLabelPosition::UpperRight)
                    .draw()
                    .map_err(err)?;
                root.present().map_err(err)?;
                Ok(())
            }
        };
    }
    both_impl(png, svg, (900, 600), draw_fn!(), draw_fn!())
}

/// `stage_times.png` and `.svg`: one horizontal bar per run, stacked by stage.
pub fn stage_times(runs: &[RunRecord], png: &Path, svg: &Path) -> Result<()> {
    let mut stages: Vec<String> = vec!["load".into()];
    for r in runs {
        for s in &r.report.stages {
            if !stages.contains(&s.stage) {
                stages.push(s.stage.clone());
            }
        }
    }
    let names: Vec<String> = runs.iter().map(|r| r.dir_name.clone()).collect();
    let bars: Vec<Vec<f64>> = runs.iter().map(|r| stages.iter().map(|s| if s == "load" { r.report.load_seconds } else { r.seconds_of(s) }).collect()).collect();
    // Room on the right for the legend.
    let xmax = bars.iter().map(|b| b.iter().sum::<f64>()).fold(0.0, f64::max).max(1e-6) * 1.3;
    let n = runs.len().max(1);
    // A segmented 0..m has m + 1 segments: one per run.
    let m = if n > 1 { n - 1 } else { n };
    let label_px = 20 + 7 * names.iter().map(|s| s.chars().count()).max().unwrap_or(8) as u32;
    let h = (120 + 28 * n as u32).clamp(300, 4000);
    macro_rules! draw_fn {
        () => {
            |root| -> Result<()> {
                root.fill(&WHITE).map_err(err)?;
                let mut chart = ChartBuilder::on(&root)
                    .caption("time per stage", ("sans-serif", 22))
                    .margin(12)
                    .x_label_area_size(40)
                    .y_label_area_size(label_px.min(520))
                    .build_cartesian_2d(0f64..xmax, (0..m).into_segmented())
                    .map_err(err)?;
                chart
                    .configure_mesh()
                    .disable_y_mesh()
                    .y_labels(n)
                    .y_label_formatter(&|v: &SegmentValue<usize>| match v {
                        SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => names.get(*i).cloned().unwrap_or_default(),
                        SegmentValue::Last => String::new(),
                    })
                    .x_desc("seconds")
                    .draw()
                    .map_err(err)?;
                for (k, stage) in stages.iter().enumerate() {
                    let c = Palette99::pick(k).to_rgba();
                    let rects = bars.iter().enumerate().filter(|(_, b)| b[k] > 0.0).map(|(i, b)| {
                        let x0: f64 = b[..k].iter().sum();
                        let mut r = Rectangle::new([(x0, SegmentValue::Exact(i)), (x0 + b[k], SegmentValue::Exact(i + 1))], c.filled());
                        r.set_margin(4, 4, 0, 0);
                        r
                    });
                    chart
                        .draw_series(rects)
                        .map_err(err)?
                        .label(stage.as_str())
                        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], c.filled()));
                }
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK.mix(0.4))
                    .position(SeriesLabelPosition::UpperRight)
                    .draw()
                    .map_err(err)?;
                root.present().map_err(err)?;
                Ok(())
            }
        };
    }
    both_impl(png, svg, (700 + label_px.min(520), h), draw_fn!(), draw_fn!())
}

/// Draws into `png` and `svg` (both `w`×`h`): one closure per backend, as a closure
/// cannot be generic over the backend (the callers expand the same body twice).
fn both_impl(
    png: &Path,
    svg: &Path,
    (w, h): (u32, u32),
    draw_png: impl FnOnce(DrawingArea<BitMapBackend, Shift>) -> Result<()>,
    draw_svg: impl FnOnce(DrawingArea<SVGBackend, Shift>) -> Result<()>,
) -> Result<()> {
    register_font();
    let mut buf = vec![0u8; w as usize * h as usize * 3];
    draw_png(BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area())?;
    let img = image::RgbImage::from_raw(w, h, buf).ok_or_else(|| anyhow!("plot buffer size"))?;
    crate::film::io::write_atomically(png, |tmp| Ok(img.save_with_format(tmp, image::ImageFormat::Png)?))?;
    let mut text = String::new();
    draw_svg(SVGBackend::with_string(&mut text, (w, h)).into_drawing_area())?;
    crate::film::io::write_atomically(svg, |tmp| Ok(std::fs::write(tmp, &text)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run record of `scene` shaded by `shade` in `seconds`, with `rmse`, and an error
    /// curve of `(shading seconds, rmse)` points.
    fn record(name: &str, scene: &str, shade: &str, seconds: f64, rmse: f64, curve: &[(f64, f64)]) -> RunRecord {
        let curve: Vec<serde_json::Value> =
            curve.iter().enumerate().map(|(i, &(s, e))| serde_json::json!({"pass": i + 1, "photons": 0, "seconds": s, "rmse": e, "relmse": 0.0})).collect();
        let report = serde_json::json!({
            "experiment": name, "scene": scene, "seed": 1, "threads": 2, "resolution": [8, 8], "load_seconds": 0.5,
            "stages": [{"stage": "setup", "system": "pixels", "seconds": 1.0}, {"stage": "shade", "system": shade, "seconds": seconds - 1.0}],
            "skipped": [], "plan": [{"slot": "shade", "stage": "Shade", "variant": shade, "params": "()"}],
            "counters": {}, "memory_bytes": {}, "total_seconds": seconds + 0.5,
            "image": {"mean_rgb": [0.0, 0.0, 0.0], "nan_pixels": 0, "inf_pixels": 0},
            "error": {"reference": "r.exr", "rmse": rmse, "relmse": 0.0, "mean_abs_pct": [0.0, 0.0, 0.0], "flip": rmse * 2.0, "ssim": 1.0 - rmse / 2.0},
            "warnings": [], "notes": [], "error_curve": curve,
        });
        let report = serde_json::from_value(report).unwrap();
        RunRecord { dir_name: name.into(), dir: std::path::PathBuf::from(name), index: None, set: vec![], report }
    }

    /// Runs of two scenes never share a line, and a progressive run is a line through its
    /// passes, placed after the stages that ran before shading.
    #[test]
    fn series_split_by_scene_and_follow_error_curves() {
        let runs = vec![
            record("a", "scenes/box.obj", "final_gather", 2.0, 0.1, &[]),
            record("b", "scenes/box.obj", "final_gather", 4.0, 0.05, &[]),
            record("c", "scenes/ring.obj", "final_gather", 3.0, 0.2, &[]),
            record("d", "scenes/ring.obj", "sppm", 9.0, 0.03, &[(1.0, 0.3), (3.0, 0.1), (8.0, 0.03)]),
        ];
        let series = error_series(&runs, Metric::Rmse);
        let labels: Vec<&str> = series.iter().map(|s| s.label.as_str()).collect();
        assert_eq!(labels, ["box: final_gather", "ring: final_gather", "ring: d (per pass)"]);
        assert_eq!(series[0].points, [(2.0, 0.1), (4.0, 0.05)]);
        assert_eq!(series[1].points, [(3.0, 0.2)]);
        // 1 s of setup before shading, then the passes' shading seconds.
        assert_eq!(series[2].points, [(2.0, 0.3), (4.0, 0.1), (9.0, 0.03)]);
        // One scene: no prefix.
        let one = error_series(&runs[..2], Metric::Rmse);
        assert_eq!(one.iter().map(|s| s.label.as_str()).collect::<Vec<_>>(), ["final_gather"]);
    }

    /// Any metric can be plotted: FLIP and 1 − SSIM are read from each run's report, and a
    /// progressive run, whose passes were measured by RMSE only, is one point for them.
    #[test]
    fn series_follow_the_chosen_metric() {
        let runs =
            vec![record("a", "scenes/box.obj", "final_gather", 2.0, 0.1, &[]), record("d", "scenes/box.obj", "sppm", 9.0, 0.04, &[(1.0, 0.3), (8.0, 0.04)])];
        let flip = error_series(&runs, Metric::Flip);
        assert_eq!(flip.iter().map(|s| s.label.as_str()).collect::<Vec<_>>(), ["final_gather", "sppm"]);
        assert_eq!(flip[0].points, [(2.0, 0.2)]);
        assert_eq!(flip[1].points, [(9.0, 0.08)]);
        let ssim = error_series(&runs, Metric::Ssim);
        assert!((ssim[0].points[0].1 - 0.05).abs() < 1e-12, "{:?}", ssim[0].points);
        assert_eq!(error_series(&runs, Metric::Rmse)[1].label, "d (per pass)");
        // An older report without FLIP is left out of the FLIP plot.
        let mut old = record("o", "scenes/box.obj", "path", 3.0, 0.1, &[]);
        old.report.error.as_mut().unwrap().flip = None;
        assert!(error_series(&[old], Metric::Flip).is_empty());
    }

    /// Every log axis holds a power of ten, so it gets labels.
    #[test]
    fn log_ranges_hold_a_power_of_ten() {
        for (lo, hi) in [(0.15, 0.6), (0.018, 0.048), (0.3, 0.3), (2.0, 900.0), (1e-5, 3e-5)] {
            let r = log_range(lo, hi);
            assert!(r.start <= lo && r.end >= hi, "{r:?}");
            // As plotters finds its first label: 10^ceil(ln start / ln 10).
            let first = 10f64.powf((r.start.ln() / 10f64.ln()).ceil());
            assert!(first <= r.end, "{lo}..{hi}: {r:?} holds no power of ten for plotters");
        }
        assert!((log_range(0.2, 0.6).start - 0.1).abs() < 1e-9, "{:?}", log_range(0.2, 0.6));
    }

    #[test]
    fn font_is_a_valid_ttf() {
        assert!(plotters::style::register_font("photonlab-test", FontStyle::Normal, FONT).is_ok());
    }

    #[test]
    fn plots_are_drawn_with_text_and_lines() {
        let dir = std::env::temp_dir().join(format!("photonlab-plots-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let series = vec![
            Series { label: "knn".into(), points: vec![(0.1, 0.2), (1.0, 0.05)] },
            Series { label: "radius_grow".into(), points: vec![(0.2, 0.3), (2.0, 0.04)] },
        ];
        let (png, svg) = (dir.join("e.png"), dir.join("e.svg"));
        error_vs_time(&series, &[("a".into(), 0.01), ("b".into(), 0.02)], "test", Metric::Rmse, &png, &svg).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(
            text.contains("knn") && text.contains("radius_grow") && text.contains("a reference noise") && text.contains("b reference noise"),
            "legend in the SVG"
        );
        let img = image::open(&png).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (900, 600));
        // Not blank: the lines' colours are there besides white and black.
        let coloured = img.pixels().filter(|p| p.0.iter().max().unwrap() - p.0.iter().min().unwrap() > 60).count();
        assert!(coloured > 200, "{coloured} coloured pixels");
        assert!(error_vs_time(&[], &[], "empty", Metric::Rmse, &png, &svg).is_err());
        assert_eq!((tick(0.30000000004), tick(0.01), tick(25.0), tick(1234.6)), ("0.3".into(), "0.01".into(), "25".into(), "1235".into()));
        std::fs::remove_dir_all(&dir).ok();
    }
}
