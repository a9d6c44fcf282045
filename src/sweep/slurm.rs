//! A Slurm job-array script for a sweep: task `I` of the array runs
//! `photonlab run SWEEP --task I` into one shared directory, and a second job that
//! depends on the array merges the runs with `photonlab report`. Sweeps are
//! embarrassingly parallel, so the batch system does the scheduling; any other one
//! (PBS arrays, GNU parallel, a shell loop) can run the same `--task` commands.
use std::path::Path;

/// Quotes a word for a POSIX shell (single quotes, `'` written as `'\''`).
pub fn sh(word: &str) -> String {
    if !word.is_empty() && word.bytes().all(|b| b.is_ascii_alphanumeric() || b"-_./=:,+@%".contains(&b)) {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', "'\\''"))
    }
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
    pub runs: usize,
    /// CPUs per task (`--cpus-per-task`); None leaves the site default.
    pub cpus: Option<usize>,
    /// Where the script is written (named in its own instructions).
    pub script_path: &'a Path,
    /// Further flags forwarded to every task (`--set`, `--size`, ...).
    pub extra_args: &'a [String],
}

/// The script text.
pub fn script(job: &SlurmJob) -> String {
    let exe = sh(&job.exe.display().to_string());
    let dir = job.out.join(job.name);
    let extra: String = job.extra_args.iter().map(|a| format!(" {}", sh(a))).collect();
    let cpus = job.cpus.map_or(String::new(), |c| format!("#SBATCH --cpus-per-task={c}\n"));
    format!(
        "#!/bin/bash\n\
         # Slurm job array for the photonlab sweep {exp} ({n} runs).\n\
         # Submit the array and a job that merges the runs when every task has ended:\n\
         #   jid=$(sbatch --parsable {script_hint}) && sbatch --dependency=afterany:$jid --wrap {report_q}\n\
         #SBATCH --job-name={jobname}\n\
         #SBATCH --array=0-{last}\n\
         {cpus}\
         #SBATCH --output={log}\n\
         set -euo pipefail\n\
         cd {workdir}\n\
         if [ -z \"${{SLURM_ARRAY_TASK_ID:-}}\" ]; then\n\
         \x20 echo 'run this script with sbatch (it is a job array)' >&2; exit 2\n\
         fi\n\
         {exe} run {exp_q} --task \"$SLURM_ARRAY_TASK_ID\" --out {out_q} --name {name_q} --quiet{extra}\n",
        exp = job.experiment.display(),
        n = job.runs,
        script_hint = sh(&job.script_path.display().to_string()),
        report_q = sh(&format!("{exe} report {}", sh(&dir.display().to_string()))),
        exe = exe,
        jobname = sh(job.name),
        last = job.runs.saturating_sub(1),
        cpus = cpus,
        log = sh(&dir.join("slurm-%A_%a.out").display().to_string()),
        workdir = sh(&job.workdir.display().to_string()),
        exp_q = sh(&job.experiment.display().to_string()),
        out_q = sh(&job.out.display().to_string()),
        name_q = sh(job.name),
        extra = extra,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn script_runs_every_task_into_one_directory() {
        let args = vec!["--set".to_string(), "shade.spp=4".to_string(), "--set".into(), "name=it's".into()];
        let job = SlurmJob {
            exe: Path::new("/opt/photonlab"),
            workdir: Path::new("/home/u/p"),
            experiment: Path::new("/home/u/p/experiments/paper/table1_kdtree.ron"),
            out: Path::new("/shared/runs"),
            name: "table1",
            runs: 12,
            cpus: Some(2),
            extra_args: &args,
            script_path: Path::new("/shared/runs/table1.sbatch"),
        };
        let s = script(&job);
        assert!(s.starts_with("#!/bin/bash\n"));
        assert!(s.contains("#SBATCH --array=0-11\n"), "{s}");
        assert!(s.contains("#SBATCH --cpus-per-task=2\n"));
        assert!(
            s.contains("/opt/photonlab run /home/u/p/experiments/paper/table1_kdtree.ron --task \"$SLURM_ARRAY_TASK_ID\" --out /shared/runs --name table1")
        );
        assert!(s.contains("--set shade.spp=4 --set 'name=it'\\''s'"), "{s}");
        assert!(s.contains("sbatch --dependency=afterany:$jid --wrap '/opt/photonlab report /shared/runs/table1'"), "{s}");
        assert_eq!(sh("a b"), "'a b'");
    }
}
