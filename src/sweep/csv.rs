//! `results.csv`: one row per run, for spreadsheets and scripts (RFC 4180 quoting).
//!
//! Columns: `index, name, overrides, experiment, scene, seed, threads, width, height`,
//! `variant.<slot>` and `params.<slot>` for every slot, `seconds.load`,
//! `seconds.<stage>` for every stage that ran in any run, `stage_seconds` (all stages),
//! `total_seconds` (load + stages), `counter.<name>`, `memory.<name>`, `memory_bytes`,
//! `rmse, relmse, flip, ssim, mean_abs_pct_r, mean_abs_pct_g, mean_abs_pct_b, nan_pixels`
//! (`flip`: mean LDR-FLIP, `ssim`: SSIM of the PNGs' luma; see `metrics::flip`,
//! `metrics::ssim`). A value a run does not have is empty.
use super::records::RunRecord;

/// Quotes a field when it holds a comma, quote or line break.
pub fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_string() }
}

/// Union of names in first-seen order.
fn union<'a>(lists: impl Iterator<Item = Vec<&'a str>>) -> Vec<&'a str> {
    let mut out: Vec<&str> = Vec::new();
    for l in lists {
        for n in l {
            if !out.contains(&n) {
                out.push(n);
            }
        }
    }
    out
}

/// The column names and rows (as strings), shared by the CSV and the HTML table.
pub fn table(runs: &[RunRecord]) -> (Vec<String>, Vec<Vec<String>>) {
    let slots = union(runs.iter().map(|r| r.report.plan.iter().map(|p| p.slot.as_str()).collect()));
    let stages = union(runs.iter().map(|r| r.report.stages.iter().map(|s| s.stage.as_str()).collect()));
    let mut counters = union(runs.iter().map(|r| r.report.counters.keys().map(String::as_str).collect()));
    counters.sort_unstable();
    let mut memory = union(runs.iter().map(|r| r.report.memory_bytes.keys().map(String::as_str).collect()));
    memory.sort_unstable();
    let mut header: Vec<String> = ["index", "name", "overrides", "experiment", "scene", "seed", "threads", "width", "height"].map(String::from).to_vec();
    header.extend(slots.iter().map(|s| format!("variant.{s}")));
    header.extend(slots.iter().map(|s| format!("params.{s}")));
    header.push("seconds.load".into());
    header.extend(stages.iter().map(|s| format!("seconds.{s}")));
    header.extend(["stage_seconds", "total_seconds"].map(String::from));
    header.extend(counters.iter().map(|c| format!("counter.{c}")));
    header.extend(memory.iter().map(|m| format!("memory.{m}")));
    header.extend(["memory_bytes", "rmse", "relmse", "flip", "ssim", "mean_abs_pct_r", "mean_abs_pct_g", "mean_abs_pct_b", "nan_pixels"].map(String::from));
    let rows = runs
        .iter()
        .map(|r| {
            let rep = &r.report;
            let mut row = vec![
                r.index.map_or(String::new(), |i| i.to_string()),
                r.dir_name.clone(),
                r.set.join("; "),
                rep.experiment.clone(),
                rep.scene.clone(),
                rep.seed.to_string(),
                rep.threads.to_string(),
                rep.resolution[0].to_string(),
                rep.resolution[1].to_string(),
            ];
            let plan = |s: &str| rep.plan.iter().find(|p| p.slot == s);
            row.extend(slots.iter().map(|s| plan(s).map_or(String::new(), |p| p.variant.clone())));
            row.extend(slots.iter().map(|s| plan(s).map_or(String::new(), |p| p.params.clone())));
            row.push(format!("{:.6}", rep.load_seconds));
            row.extend(stages.iter().map(|s| if rep.stages.iter().any(|x| x.stage == *s) { format!("{:.6}", r.seconds_of(s)) } else { String::new() }));
            row.push(format!("{:.6}", r.stage_seconds()));
            row.push(format!("{:.6}", rep.total_seconds));
            row.extend(counters.iter().map(|c| rep.counters.get(*c).map_or(String::new(), |v| v.to_string())));
            row.extend(memory.iter().map(|m| rep.memory_bytes.get(*m).map_or(String::new(), |v| v.to_string())));
            row.push(rep.memory_bytes.values().sum::<u64>().to_string());
            match &rep.error {
                Some(e) => {
                    row.extend([e.rmse, e.relmse].map(|v| format!("{v:.8e}")));
                    row.extend([e.flip, e.ssim].map(|v| v.map_or(String::new(), |v| format!("{v:.8}"))));
                    row.extend(e.mean_abs_pct.map(|v| format!("{v:.6}")));
                }
                None => row.extend(std::iter::repeat_n(String::new(), 7)),
            }
            row.push(rep.image.nan_pixels.to_string());
            row
        })
        .collect();
    (header, rows)
}

/// The CSV text.
pub fn to_csv(runs: &[RunRecord]) -> String {
    let (header, rows) = table(runs);
    let mut s = header.iter().map(|h| field(h)).collect::<Vec<_>>().join(",");
    s.push('\n');
    for row in rows {
        s.push_str(&row.iter().map(|v| field(v)).collect::<Vec<_>>().join(","));
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoting_follows_rfc_4180() {
        assert_eq!(field("plain"), "plain");
        assert_eq!(field("a,b"), "\"a,b\"");
        assert_eq!(field("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(field("two\nlines"), "\"two\nlines\"");
    }
}
