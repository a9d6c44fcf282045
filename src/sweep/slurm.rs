//! A Slurm job-array script for a sweep: task `I` of an array runs
//! `photonlab run SWEEP --task I` into one shared directory, and a job that depends on the
//! arrays merges the runs with `photonlab report`. Sweeps are embarrassingly parallel, so
//! the batch system does the scheduling; any other one (PBS arrays, GNU parallel, a shell
//! loop) can run the same `--task` commands.
//!
//! CPUs: runs are grouped by their `threads`, one array per group with
//! `--cpus-per-task` = that count, all submitted with the same script (`sbatch`'s
//! `--array` and `--cpus-per-task` on its command line override the script's). Asking
//! every task for the largest count (what one array must do) made the 1-thread runs of
//! `table4_threads.ron` hold two cores each, so on a 2-core node they ran one at a time;
//! asking for fewer would put two threads on one core and skew the thread-scaling times.
//! Runs with `threads: 0` ("every core": under Slurm, the cores it lets the task use) ask
//! for the site's default. `photonlab slurm --cpus-per-task N` puts every run in one
//! array of N CPUs instead.
//!
//! Logs: the array's `slurm-<job>_<task>.out` and the merge job's
//! `slurm-report-<job>.out` go into the sweep directory (a job without `--output` writes
//! into the directory it was submitted from).
use std::collections::BTreeMap;
use std::path::Path;

/// Quotes a word for a POSIX shell (single quotes, `'` written as `'\''`).
pub fn sh(word: &str) -> String {
    if !word.is_empty() && word.bytes().all(|b| b.is_ascii_alphanumeric() || b"-_./=:,+@%".contains(&b)) {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', "'\\''"))
    }
}

/// One job array: the run indices it runs and the CPUs each task asks for (`None`: the
/// site's default).
#[derive(Clone, Debug, PartialEq)]
pub struct ArrayGroup {
    pub indices: Vec<usize>,
    pub cpus: Option<usize>,
}

/// The arrays for runs given as (index, threads): one per thread count, in increasing
/// order (threads 0 first, with the site's CPUs), or all in one of `cpus` CPUs each.
pub fn array_groups(runs: &[(usize, usize)], cpus: Option<usize>) -> Vec<ArrayGroup> {
    if runs.is_empty() {
        return Vec::new();
    }
    if let Some(c) = cpus {
        return vec![ArrayGroup { indices: runs.iter().map(|r| r.0).collect(), cpus: Some(c) }];
    }
    let mut by_threads: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for &(i, t) in runs {
        by_threads.entry(t).or_default().push(i);
    }
    by_threads.into_iter().map(|(t, indices)| ArrayGroup { indices, cpus: (t > 0).then_some(t) }).collect()
}

/// Indices as `sbatch --array` takes them: ascending runs as ranges, `0-3,5,7-9`.
pub fn index_list(indices: &[usize]) -> String {
    let mut sorted = indices.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    let mut parts: Vec<String> = Vec::new();
    let mut k = 0;
    while k < sorted.len() {
        let start = sorted[k];
        while k + 1 < sorted.len() && sorted[k + 1] == sorted[k] + 1 {
            k += 1;
        }
        parts.push(if sorted[k] == start { start.to_string() } else { format!("{start}-{}", sorted[k]) });
        k += 1;
    }
    parts.join(",")
}

/// What the script needs.
pub struct SlurmJob<'a> {
    /// The photonlab binary (absolute).
    pub exe: &'a Path,
    /// Working directory of the tasks (absolute).
    pub workdir: &'a Path,
    /// The sweep experiment file (absolute).
    pub experiment: &'a Path,
    /// Parent of the sweep directory (absolute, shared between nodes).
    pub out: &'a Path,
    /// The sweep directory's name under `out`.
    pub name: &'a str,
    /// Runs in the sweep.
    pub runs: usize,
    /// The arrays to submit (the runs not finished yet), see [`array_groups`].
    pub groups: &'a [ArrayGroup],
    /// Where the script is written (named in its own instructions).
    pub script_path: &'a Path,
    /// Further flags forwarded to every task (`--set`, `--size`, ...).
    pub extra_args: &'a [String],
}

/// The command line that submits every array of `job` and, depending on all of them, the
/// job that merges the runs, quoted for a POSIX shell; `None` when no run is left.
pub fn submit_line(job: &SlurmJob) -> Option<String> {
    if job.groups.is_empty() {
        return None;
    }
    let script = sh(&job.script_path.display().to_string());
    let dir = job.out.join(job.name);
    let mut parts = Vec::new();
    let mut ids = Vec::new();
    for (k, g) in job.groups.iter().enumerate() {
        let var = if job.groups.len() == 1 { "jid".to_string() } else { format!("jid{k}") };
        let cpus = g.cpus.map_or(String::new(), |c| format!(" --cpus-per-task={c}"));
        parts.push(format!("{var}=$(sbatch --parsable --array={}{cpus} {script})", index_list(&g.indices)));
        // `--parsable` prints `id;cluster` on a multi-cluster site: the id is before `;`.
        ids.push(format!("${{{var}%%;*}}"));
    }
    let report = sh(&format!("{} report {}", sh(&job.exe.display().to_string()), sh(&dir.display().to_string())));
    let output = sh(&format!("--output={}", dir.join("slurm-report-%j.out").display()));
    let merge_name = sh(&format!("--job-name={}-report", job.name));
    parts.push(format!("sbatch --dependency=afterany:{} {merge_name} {output} --wrap {report}", ids.join(":")));
    Some(parts.join(" && "))
}

/// The script text.
pub fn script(job: &SlurmJob) -> String {
    let exe = sh(&job.exe.display().to_string());
    let dir = job.out.join(job.name);
    let extra: String = job.extra_args.iter().map(|a| format!(" {}", sh(a))).collect();
    let submit = submit_line(job).map_or_else(|| "#   (every run is finished: photonlab report merges them)\n".to_string(), |l| format!("#   {l}\n"));
    // With one array its indices and CPUs are the script's own; with several (one per
    // thread count) only the submit line knows them, and a bare `sbatch` is refused.
    let directives = match job.groups {
        [g] => {
            let cpus = g.cpus.map_or(String::new(), |c| format!("#SBATCH --cpus-per-task={c}\n"));
            format!("#SBATCH --array={}\n{cpus}", index_list(&g.indices))
        }
        _ => "# One array per thread count (--array and --cpus-per-task are on the submit line above).\n".to_string(),
    };
    format!(
        "#!/bin/bash\n\
         # Slurm job array for the photonlab sweep {exp} ({n} runs).\n\
         # Submit the array(s) and a job that merges the runs when every task has ended:\n\
         {submit}\
         #SBATCH --job-name={jobname}\n\
         {directives}\
         #SBATCH --output={log}\n\
         set -euo pipefail\n\
         cd {workdir}\n\
         if [ -z \"${{SLURM_ARRAY_TASK_ID:-}}\" ]; then\n\
         \x20 echo 'submit this script with the sbatch line in its header (it is a job array)' >&2; exit 2\n\
         fi\n\
         {exe} run {exp_q} --task \"$SLURM_ARRAY_TASK_ID\" --out {out_q} --name {name_q} --quiet{extra}\n",
        exp = job.experiment.display(),
        n = job.runs,
        jobname = sh(job.name),
        log = sh(&dir.join("slurm-%A_%a.out").display().to_string()),
        workdir = sh(&job.workdir.display().to_string()),
        exp_q = sh(&job.experiment.display().to_string()),
        out_q = sh(&job.out.display().to_string()),
        name_q = sh(job.name),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job<'a>(groups: &'a [ArrayGroup], args: &'a [String], out: &'a Path) -> SlurmJob<'a> {
        SlurmJob {
            exe: Path::new("/opt/photonlab"),
            workdir: Path::new("/home/u/p"),
            experiment: Path::new("/home/u/p/experiments/paper/table1_kdtree.ron"),
            out,
            name: "table1",
            runs: 12,
            groups,
            extra_args: args,
            script_path: Path::new("/shared/runs/table1.sbatch"),
        }
    }

    #[test]
    fn script_runs_every_task_into_one_directory() {
        let args = vec!["--set".to_string(), "shade.spp=4".to_string(), "--set".into(), "name=it's".into()];
        let groups = array_groups(&(0..12).map(|i| (i, 2)).collect::<Vec<_>>(), None);
        let s = script(&job(&groups, &args, Path::new("/shared/runs")));
        assert!(s.starts_with("#!/bin/bash\n"));
        assert!(s.contains("#SBATCH --array=0-11\n"), "{s}");
        assert!(s.contains("#SBATCH --cpus-per-task=2\n"));
        assert!(s.contains("#SBATCH --output=/shared/runs/table1/slurm-%A_%a.out\n"), "{s}");
        assert!(
            s.contains("/opt/photonlab run /home/u/p/experiments/paper/table1_kdtree.ron --task \"$SLURM_ARRAY_TASK_ID\" --out /shared/runs --name table1")
        );
        assert!(s.contains("--set shade.spp=4 --set 'name=it'\\''s'"), "{s}");
        let line = submit_line(&job(&groups, &args, Path::new("/shared/runs"))).unwrap();
        assert_eq!(
            line,
            "jid=$(sbatch --parsable --array=0-11 --cpus-per-task=2 /shared/runs/table1.sbatch) && sbatch --dependency=afterany:${jid%%;*} \
             --job-name=table1-report --output=/shared/runs/table1/slurm-report-%j.out --wrap '/opt/photonlab report /shared/runs/table1'"
        );
        assert!(s.contains(&format!("#   {line}\n")), "the header gives the same line: {s}");
        assert_eq!(sh("a b"), "'a b'");
    }

    /// Runs of different thread counts go into one array each, with their own CPUs; a
    /// directory with a space and a quote stays one word everywhere.
    #[test]
    fn runs_are_grouped_by_thread_count_and_paths_are_quoted() {
        let runs = [(0, 1), (1, 2), (2, 1), (3, 2), (4, 0), (5, 1)];
        let groups = array_groups(&runs, None);
        assert_eq!(
            groups,
            [
                ArrayGroup { indices: vec![4], cpus: None },
                ArrayGroup { indices: vec![0, 2, 5], cpus: Some(1) },
                ArrayGroup { indices: vec![1, 3], cpus: Some(2) }
            ]
        );
        assert_eq!(array_groups(&runs, Some(3)), [ArrayGroup { indices: vec![0, 1, 2, 3, 4, 5], cpus: Some(3) }]);
        assert!(array_groups(&[], None).is_empty());
        let out = Path::new("/shared/it's here");
        let j = job(&groups, &[], out);
        let line = submit_line(&j).unwrap();
        assert!(
            line.starts_with("jid0=$(sbatch --parsable --array=4 /shared/runs/table1.sbatch) && jid1=$(sbatch --parsable --array=0,2,5 --cpus-per-task=1"),
            "{line}"
        );
        assert!(line.contains("--dependency=afterany:${jid0%%;*}:${jid1%%;*}:${jid2%%;*} "), "{line}");
        assert!(line.contains(r"'--output=/shared/it'\''s here/table1/slurm-report-%j.out'"), "{line}");
        // Through a shell, with `sbatch` a function that prints its arguments: each path
        // arrives as one word, and the merge job's command splits into the binary,
        // `report` and the directory.
        let fake = format!(r#"sbatch() {{ if [ "$1" = --parsable ]; then echo '42;c'; else printf '%s\n' "$@"; fi; }}; {line}"#);
        let o = std::process::Command::new("bash").arg("-c").arg(&fake).output().unwrap();
        let words: Vec<String> = String::from_utf8_lossy(&o.stdout).lines().map(str::to_string).collect();
        let wrap = r"/opt/photonlab report '/shared/it'\''s here/table1'";
        assert_eq!(
            words,
            ["--dependency=afterany:42:42:42", "--job-name=table1-report", "--output=/shared/it's here/table1/slurm-report-%j.out", "--wrap", wrap],
            "{line}"
        );
        let o = std::process::Command::new("bash").arg("-c").arg(format!(r#"set -- {wrap}; printf '%s\n' "$@""#)).output().unwrap();
        assert_eq!(String::from_utf8_lossy(&o.stdout), "/opt/photonlab\nreport\n/shared/it's here/table1\n");
        let s = script(&j);
        assert!(!s.contains("#SBATCH --array") && s.contains("One array per thread count"), "{s}");
        assert!(submit_line(&job(&[], &[], out)).is_none());
    }

    #[test]
    fn index_lists_are_ranges() {
        assert_eq!(index_list(&[5, 0, 1, 2, 3, 7, 8, 9, 3]), "0-3,5,7-9");
        assert_eq!(index_list(&[4]), "4");
        assert_eq!(index_list(&[]), "");
    }
}
