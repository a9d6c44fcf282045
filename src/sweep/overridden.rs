//! Command-line overrides that a sweep replaces. Flags (`--set`, `--threads`, `--size`,
//! ...) change the sweep's base experiment, then each run applies its own overrides, so a
//! flag that a run also sets has no effect on that run. That is by design (a sweep axis
//! must win, or every run would be the same), but silently dropping what the user typed
//! made `--set photons.count=20000` run the sweep's 10,000 and 500,000 photons with only
//! `sweep.ron` showing 20000. Each such flag is a warning naming the flag and the runs'
//! own values (an error under `--strict`), and every run it affects records it in its
//! `report.json` `warnings`.
use super::plan::PlannedRun;
use crate::experiment::{Experiment, Stages};

/// One override the command line made: the flag as typed (`--set photons.count=20000`,
/// `--threads 2`) and the `--set` assignment it amounts to (`threads=2`).
#[derive(Clone, Debug, PartialEq)]
pub struct CommandLineOverride {
    pub flag: String,
    pub assignment: String,
}

/// A command-line override that some runs' own overrides replace.
#[derive(Clone, Debug, PartialEq)]
pub struct Replaced {
    /// The flag as typed.
    pub flag: String,
    /// (run index, run name, the run's overrides that replaced it), in sweep order.
    pub runs: Vec<(usize, String, String)>,
}

fn path_of(assignment: &str) -> &str {
    assignment.split_once('=').map_or(assignment, |(p, _)| p).trim()
}

/// The command-line overrides that `runs` replace, in command-line order. A run replaces
/// one when applying it again after the run's own overrides would change the run's
/// experiment; a variant given by name alone (`--shade path`) is replaced only where the
/// run picks another variant (a run that sets one of its parameters still uses it).
/// `name` is left out: it names the sweep directory, and runs always have their own names.
pub fn replaced_overrides(command_line: &[CommandLineOverride], runs: &[(PlannedRun, Experiment)]) -> Vec<Replaced> {
    command_line
        .iter()
        .filter(|c| path_of(&c.assignment) != "name")
        .filter_map(|c| {
            let hits: Vec<(usize, String, String)> =
                runs.iter().filter(|(_, e)| replaces(c, e)).map(|(r, _)| (r.index, r.name.clone(), replaced_by(r, path_of(&c.assignment)))).collect();
            (!hits.is_empty()).then(|| Replaced { flag: c.flag.clone(), runs: hits })
        })
        .collect()
}

/// Whether the run's experiment `exp` no longer has what `c` set.
fn replaces(c: &CommandLineOverride, exp: &Experiment) -> bool {
    let (path, value) = c.assignment.split_once('=').map_or((c.assignment.as_str(), ""), |(p, v)| (p.trim(), v.trim()));
    let bare_variant = !path.contains('.') && Stages::variants_of(path).is_some() && value.chars().all(|ch| ch.is_alphanumeric() || ch == '_');
    if bare_variant {
        return exp.stages.slots().iter().find(|s| s.slot == path).is_some_and(|s| s.variant != value);
    }
    let mut again = exp.clone();
    // An override that no longer applies (a parameter of a variant the run replaced) was
    // replaced too.
    again.set(&c.assignment).map_or(true, |()| again.to_ron() != exp.to_ron())
}

/// The run's own overrides that touch `path`: the same path, its stage slot, or a
/// parameter of it.
fn replaced_by(run: &PlannedRun, path: &str) -> String {
    let slot = path.split('.').next().unwrap_or(path);
    let touching: Vec<&str> = run
        .set
        .iter()
        .filter(|s| {
            let p = path_of(s);
            p == path || p == slot || p.split('.').next() == Some(path)
        })
        .map(String::as_str)
        .collect();
    if touching.is_empty() { "its own overrides".into() } else { touching.join(", ") }
}

impl Replaced {
    /// The warning for the terminal: the flag, how many of `total` runs replace it, and
    /// the first few runs' own values.
    pub fn summary(&self, total: usize) -> String {
        const SHOWN: usize = 3;
        let first: Vec<String> = self.runs.iter().take(SHOWN).map(|(_, name, by)| format!("{name} uses {by}")).collect();
        let more = if self.runs.len() > SHOWN { format!("; and {} more", self.runs.len() - SHOWN) } else { String::new() };
        format!(
            "{} is replaced by the sweep's own overrides in {} of {total} run(s) ({}{more}): a run's own override wins (`photonlab run FILE --no-sweep` runs the base experiment once, with the flag)",
            self.flag,
            self.runs.len(),
            first.join("; ")
        )
    }

    /// The warning for run `index`'s report, if the run replaced the flag.
    pub fn run_warning(&self, index: usize) -> Option<String> {
        self.runs
            .iter()
            .find(|r| r.0 == index)
            .map(|(_, _, by)| format!("{} (command line) was replaced by this run's own override {by}: the run used the sweep's value", self.flag))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::{Sweep, SweepRun};
    use crate::sweep::plan::{expand, run_experiment};
    use std::path::Path;

    fn runs(base: &Experiment) -> Vec<(PlannedRun, Experiment)> {
        expand(base.sweep.as_ref().unwrap()).into_iter().map(|r| (r.clone(), run_experiment(base, Path::new("e.ron"), &r).unwrap())).collect()
    }

    fn cli(flag: &str, assignment: &str) -> CommandLineOverride {
        CommandLineOverride { flag: flag.into(), assignment: assignment.into() }
    }

    #[test]
    fn overrides_a_run_replaces_are_found_with_the_runs_values() {
        let mut base = Experiment::from_str("(scene: \"x.obj\", threads: 1)", Path::new("e.ron")).unwrap();
        base.sweep = Some(Sweep {
            runs: vec![
                SweepRun { name: Some("pdv".into()), set: vec!["shade=photon_direct_vis(spp: 2)".into()] },
                SweepRun { name: Some("path".into()), set: vec!["shade=path".into()] },
            ],
            grid: vec![("photons.count".into(), vec!["10000".into(), "20000".into()]), ("threads".into(), vec!["1".into(), "2".into()])],
        });
        let flags = [
            cli("--set photons.count=20000", "photons.count=20000"),
            cli("--threads 2", "threads=2"),
            cli("--spp 4", "shade.spp=4"),
            cli("--shade path", "shade=path"),
            cli("--seed 7", "seed=7"),
            cli("--set name=x", "name=x"),
        ];
        for f in &flags {
            base.set(&f.assignment).unwrap();
        }
        let runs = runs(&base);
        assert_eq!(runs.len(), 8);
        let found = replaced_overrides(&flags, &runs);
        let by_flag = |f: &str| found.iter().find(|r| r.flag == f);
        // photons.count: replaced where the grid gives 10000, not where it gives 20000.
        let photons = by_flag("--set photons.count=20000").unwrap();
        assert_eq!(photons.runs.iter().map(|r| r.0).collect::<Vec<_>>(), [0, 1, 4, 5]);
        assert_eq!(photons.runs[0].2, "photons.count=10000");
        // threads: replaced where the grid gives 1.
        assert_eq!(by_flag("--threads 2").unwrap().runs.iter().map(|r| r.0).collect::<Vec<_>>(), [0, 2, 4, 6]);
        // Picking a variant resets its parameters: every run replaces --spp 4.
        let spp = by_flag("--spp 4").unwrap();
        assert_eq!(spp.runs.len(), 8);
        assert!(spp.runs[0].2.starts_with("shade=photon_direct_vis"), "{:?}", spp.runs[0]);
        // --shade path is replaced only by the runs that pick another variant.
        assert_eq!(by_flag("--shade path").unwrap().runs.iter().map(|r| r.1.as_str()).collect::<Vec<_>>()[0], "000-pdv_photons.count-10000_threads-1");
        assert_eq!(by_flag("--shade path").unwrap().runs.len(), 4);
        // Neither the seed (no run sets it) nor the name.
        assert!(by_flag("--seed 7").is_none() && by_flag("--set name=x").is_none());
        let s = photons.summary(runs.len());
        assert!(s.starts_with("--set photons.count=20000 is replaced by the sweep's own overrides in 4 of 8 run(s) (000-pdv_photons.count-10000_threads-1 uses photons.count=10000;"), "{s}");
        assert!(s.contains("and 1 more"), "{s}");
        assert_eq!(
            photons.run_warning(4).unwrap(),
            "--set photons.count=20000 (command line) was replaced by this run's own override photons.count=10000: the run used the sweep's value"
        );
        assert_eq!(photons.run_warning(2), None);
    }
}
