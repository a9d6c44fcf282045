//! `photonlab slurm` against a real Slurm: a single-node cluster on this machine (munged,
//! slurmctld, slurmd, each started by this test with its state, spool and logs in a
//! temporary directory, and stopped by a drop guard, also when the test fails). A tiny
//! sweep's arrays and merge job are submitted exactly as the printed `submit:` line says,
//! one run made to fail; then the same `photonlab slurm` command is run again and its line
//! submits only the failed run. Every job's state and exit code (`scontrol`), every run
//! directory, the merged `results.csv` / `report.html` and the logs' places are checked.
//!
//! It runs as root where Debian's `slurm-wlm` and `munge` are installed (`.ci/run`
//! installs them); elsewhere it says loudly that it was skipped and why.
mod common;
use common::repo;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// How long any wait on the cluster may take (daemons up, jobs done). The jobs take a few
/// seconds; this bounds a hung cluster, on a loaded machine.
const TIMEOUT: Duration = Duration::from_secs(300);

fn find_program(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path).chain(["/usr/sbin", "/sbin", "/usr/bin"].map(PathBuf::from)).map(|d| d.join(name)).find(|p| p.is_file())
}

fn run(cmd: &mut Command) -> Output {
    cmd.output().unwrap_or_else(|e| panic!("{cmd:?}: {e}"))
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Why Slurm cannot be started here, if it cannot.
fn cannot_start() -> Option<String> {
    let uid = Command::new("id").arg("-u").output().ok().map(|o| stdout(&o).trim().to_string());
    if uid.as_deref() != Some("0") {
        return Some(format!("not root (uid {}): munged and slurmd are started as root", uid.unwrap_or_default()));
    }
    let missing: Vec<&str> =
        ["munged", "slurmctld", "slurmd", "sbatch", "squeue", "scontrol", "sinfo", "scancel"].into_iter().filter(|p| find_program(p).is_none()).collect();
    (!missing.is_empty()).then(|| format!("{} not installed (Debian: apt-get install slurm-wlm munge, as .ci/run does)", missing.join(", ")))
}

/// A free TCP port on localhost (bound, then released for the daemon).
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).map(|a| a.port()).unwrap()
}

/// The daemons this test started, stopped (and their directory removed) on drop.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
    daemons: Vec<(&'static str, Child)>,
}

impl Cluster {
    fn start() -> Cluster {
        let dir = std::env::temp_dir().join(format!("photonlab-slurm-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        for d in ["munge", "munge-socket", "state", "spool", "log"] {
            std::fs::create_dir_all(dir.join(d)).unwrap();
        }
        let mut c = Cluster { conf: dir.join("slurm.conf"), dir, daemons: Vec::new() };
        c.start_munge();
        let host = stdout(&run(Command::new("hostname").arg("-s"))).trim().to_string();
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let d = c.dir.display();
        let conf = format!(
            "ClusterName=photonlab-test\nSlurmctldHost={host}(127.0.0.1)\nSlurmctldPort={}\nSlurmdPort={}\n\
             AuthType=auth/munge\nCredType=cred/munge\nAuthInfo=socket={d}/munge-socket/munge.socket\n\
             SlurmUser=root\nSlurmdUser=root\nStateSaveLocation={d}/state\nSlurmdSpoolDir={d}/spool\n\
             SlurmctldPidFile={d}/slurmctld.pid\nSlurmdPidFile={d}/slurmd.pid\n\
             SlurmctldLogFile={d}/log/slurmctld.log\nSlurmdLogFile={d}/log/slurmd.log\n\
             ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nSelectType=select/cons_tres\nSelectTypeParameters=CR_Core\n\
             JobAcctGatherType=jobacct_gather/none\nAccountingStorageType=accounting_storage/none\nJobCompType=jobcomp/none\n\
             MpiDefault=none\nMailProg=/bin/true\nReturnToService=2\nSchedulerType=sched/builtin\nSchedulerParameters=sched_interval=1\n\
             MinJobAge=3600\nInactiveLimit=0\nKillWait=5\n\
             NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} State=UNKNOWN\nPartitionName=local Nodes={host} Default=YES MaxTime=INFINITE State=UP\n",
            free_port(),
            free_port(),
        );
        std::fs::write(&c.conf, conf).unwrap();
        let conf = c.conf.clone();
        c.spawn("slurmctld", Command::new(find_program("slurmctld").unwrap()).arg("-D").arg("-f").arg(&conf));
        c.spawn("slurmd", Command::new(find_program("slurmd").unwrap()).arg("-D").arg("-f").arg(&conf).arg("-N").arg(&host));
        c.wait_for("the node to be idle", |c| stdout(&run(c.slurm("sinfo").args(["-h", "-o", "%t"]))).trim() == "idle");
        c
    }

    fn start_munge(&mut self) {
        use std::io::Read;
        use std::os::unix::fs::OpenOptionsExt;
        let mut key = vec![0u8; 1024];
        std::fs::File::open("/dev/urandom").and_then(|mut f| f.read_exact(&mut key)).unwrap();
        let key_file = self.dir.join("munge/munge.key");
        std::fs::OpenOptions::new().write(true).create_new(true).mode(0o400).open(&key_file).and_then(|mut f| std::io::Write::write_all(&mut f, &key)).unwrap();
        let d = self.dir.clone();
        self.spawn(
            "munged",
            Command::new(find_program("munged").unwrap())
                .args(["--foreground", "--force"])
                .arg(format!("--key-file={}", key_file.display()))
                .arg(format!("--socket={}", d.join("munge-socket/munge.socket").display()))
                .arg(format!("--pid-file={}", d.join("munge/munged.pid").display()))
                .arg(format!("--log-file={}", d.join("log/munged.log").display()))
                .arg(format!("--seed-file={}", d.join("munge/munged.seed").display())),
        );
        let socket = d.join("munge-socket/munge.socket");
        self.wait_for("munged's socket", |_| socket.exists());
    }

    fn spawn(&mut self, name: &'static str, cmd: &mut Command) {
        let log = std::fs::File::create(self.dir.join("log").join(format!("{name}.out"))).unwrap();
        let child = cmd
            .env("SLURM_CONF", &self.conf)
            .stdin(Stdio::null())
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .spawn()
            .unwrap_or_else(|e| panic!("starting {name}: {e}"));
        self.daemons.push((name, child));
    }

    /// A Slurm client command talking to this cluster.
    fn slurm(&self, program: &str) -> Command {
        let mut c = Command::new(find_program(program).unwrap_or_else(|| PathBuf::from(program)));
        c.env("SLURM_CONF", &self.conf);
        c
    }

    /// Polls `ready` until it holds; past [`TIMEOUT`], fails with the daemons' logs.
    fn wait_for(&self, what: &str, ready: impl Fn(&Cluster) -> bool) {
        let t0 = Instant::now();
        while !ready(self) {
            assert!(t0.elapsed() < TIMEOUT, "waited {TIMEOUT:?} for {what}\n{}", self.logs());
            std::thread::sleep(Duration::from_millis(250));
        }
    }

    fn wait_for_empty_queue(&self) {
        self.wait_for("every job to end", |c| stdout(&run(c.slurm("squeue").args(["-h", "-o", "%i"]))).trim().is_empty());
    }

    fn logs(&self) -> String {
        let mut out = String::new();
        for e in std::fs::read_dir(self.dir.join("log")).into_iter().flatten().flatten() {
            let text = std::fs::read_to_string(e.path()).unwrap_or_default();
            let tail: Vec<&str> = text.lines().rev().take(15).collect();
            out += &format!("--- {} (last lines)\n{}\n", e.path().display(), tail.into_iter().rev().collect::<Vec<_>>().join("\n"));
        }
        out
    }

    /// Every job the controller knows: one map of `scontrol -o show job` fields per job.
    fn jobs(&self) -> Vec<HashMap<String, String>> {
        let text = stdout(&run(self.slurm("scontrol").args(["-o", "show", "job"])));
        text.lines().map(|l| l.split_whitespace().filter_map(|kv| kv.split_once('=')).map(|(k, v)| (k.to_string(), v.to_string())).collect()).collect()
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        // Jobs first (a failing test may leave some queued), then the daemons, newest
        // first, politely and then not.
        let _ = self.slurm("scancel").arg("--user=root").status();
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(15) && self.slurm("squeue").args(["-h", "-o", "%i"]).output().is_ok_and(|o| !o.stdout.is_empty()) {
            std::thread::sleep(Duration::from_millis(250));
        }
        for (_, child) in self.daemons.iter_mut().rev() {
            let _ = Command::new("kill").arg("-TERM").arg(child.id().to_string()).status();
            let t0 = Instant::now();
            while t0.elapsed() < Duration::from_secs(10) && child.try_wait().is_ok_and(|s| s.is_none()) {
                std::thread::sleep(Duration::from_millis(100));
            }
            let _ = child.kill();
            let _ = child.wait();
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn photonlab(args: &[&str], cwd: &Path) -> Output {
    run(Command::new(env!("CARGO_BIN_EXE_photonlab")).args(args).current_dir(cwd))
}

/// The job array's (index, state, exit code) and the merge jobs' (state, exit code).
fn job_states(jobs: &[HashMap<String, String>]) -> (Vec<(usize, String, String)>, Vec<(String, String)>) {
    let field = |j: &HashMap<String, String>, k: &str| j.get(k).cloned().unwrap_or_default();
    let mut tasks: Vec<(usize, String, String)> =
        jobs.iter().filter_map(|j| Some((j.get("ArrayTaskId")?.parse().ok()?, field(j, "JobState"), field(j, "ExitCode")))).collect();
    tasks.sort();
    let merges = jobs.iter().filter(|j| field(j, "JobName") == "tiny-report").map(|j| (field(j, "JobState"), field(j, "ExitCode"))).collect();
    (tasks, merges)
}

#[test]
fn a_sweep_runs_on_a_real_slurm_and_resumes_after_a_failure() {
    if let Some(why) = cannot_start() {
        eprintln!("SKIPPED slurm_real: {why}; the job array was not tested against a real Slurm");
        return;
    }
    let t0 = Instant::now();
    let cluster = Cluster::start();
    let started = t0.elapsed();
    let work = cluster.dir.join("work");
    // A space and a quote in the shared directory: the printed line must be quoted.
    let shared = cluster.dir.join("shared dir's");
    std::fs::create_dir_all(&work).unwrap();
    let two = std::thread::available_parallelism().map_or(1, |n| n.get()).min(2);
    let sweep = work.join("tiny.ron");
    std::fs::write(
        &sweep,
        format!(
            "(\n  name: \"tiny\",\n  scene: {:?},\n  resolution: (16, 16),\n  output: (trace: false),\n  stages: (shade: photon_direct_vis(spp: 1, shadow_samples: 1), photons: standard(count: 1000, caustic_count: 0)),\n  sweep: (grid: [(\"photons.count\", [\"1000\", \"2000\"]), (\"threads\", [\"1\", \"{two}\"])]),\n)\n",
            repo().join("scenes/reflective_ring.obj")
        ),
    )
    .unwrap();
    let exp = photonlab::experiment::Experiment::load(&sweep).unwrap();
    let names: Vec<String> = photonlab::sweep::runner::plan_runs(&exp, &sweep).unwrap().into_iter().map(|(r, _)| r.name).collect();
    let sweep_dir = shared.join("tiny");
    // Run 1 fails: its directory holds a file that is not this sweep's.
    std::fs::create_dir_all(sweep_dir.join(&names[1])).unwrap();
    std::fs::write(sweep_dir.join(&names[1]).join("blocker.txt"), "not a run").unwrap();

    // `--set photons.count=3000` is replaced by every run's own count: a warning, and each
    // run's report says so.
    let args = ["slurm", sweep.to_str().unwrap(), "--out", shared.to_str().unwrap(), "--set", "photons.count=3000"];
    let submit = |cluster: &Cluster| -> String {
        let o = photonlab(&args, &work);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stderr).contains("--set photons.count=3000 is replaced by the sweep's own overrides in 4 of 4 run(s)"));
        let line = stdout(&o).lines().find_map(|l| l.strip_prefix("submit: ").map(str::to_string)).expect("a submit line");
        // Submitted exactly as printed, from the working directory.
        let s = run(Command::new("bash").arg("-c").arg(&line).current_dir(&work).env("SLURM_CONF", &cluster.conf));
        assert!(s.status.success(), "{line}\n{}\n{}", String::from_utf8_lossy(&s.stderr), cluster.logs());
        cluster.wait_for_empty_queue();
        stdout(&o)
    };
    let first = submit(&cluster);
    assert!(first.contains("--array=0,2 --cpus-per-task=1 ") || two == 1, "one array per thread count: {first}");
    let (tasks, merges) = job_states(&cluster.jobs());
    let want: Vec<(usize, String, String)> =
        (0..4).map(|i| if i == 1 { (1, "FAILED".into(), "1:0".into()) } else { (i, "COMPLETED".into(), "0:0".into()) }).collect();
    assert_eq!(tasks, want, "array tasks (index, state, exit code)\n{}", cluster.logs());
    assert_eq!(merges, [("COMPLETED".to_string(), "0:0".to_string())], "the merge job ran after the failed task too");
    for (i, n) in names.iter().enumerate() {
        assert_eq!(sweep_dir.join(n).join("report.json").is_file(), i != 1, "{n}");
    }
    let csv = std::fs::read_to_string(sweep_dir.join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3, "header + three finished runs:\n{csv}");
    assert!(std::fs::read_to_string(sweep_dir.join("report.html")).unwrap().contains("1 not finished"));

    // The failure fixed, the same command again: its line submits run 1 alone.
    std::fs::remove_dir_all(sweep_dir.join(&names[1])).unwrap();
    let second = submit(&cluster);
    assert!(second.contains("3 of 4 runs are finished"), "{second}");
    let line = second.lines().find_map(|l| l.strip_prefix("submit: ")).unwrap();
    assert!(line.contains("--array=1 ") && !line.contains("--array=0"), "{line}");
    let (tasks, merges) = job_states(&cluster.jobs());
    assert_eq!(tasks.iter().filter(|t| t.0 == 1 && t.1 == "COMPLETED" && t.2 == "0:0").count(), 1, "{tasks:?}");
    assert_eq!(merges.len(), 2);
    assert!(merges.iter().all(|m| m.0 == "COMPLETED" && m.1 == "0:0"), "{merges:?}");
    let csv = std::fs::read_to_string(sweep_dir.join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 4, "{csv}");
    for n in &names {
        let d = sweep_dir.join(n);
        assert!(d.join("image.exr").is_file() && d.join("image.png").is_file(), "{n}");
        let report = std::fs::read_to_string(d.join("report.json")).unwrap();
        assert!(report.contains("--set photons.count=3000 (command line) was replaced by this run's own override photons.count="), "{n}: {report}");
    }
    // Every log is in the sweep directory: one per array task (4 + the resubmitted one)
    // and one per merge job; none where the jobs were submitted from.
    let logs: Vec<String> =
        std::fs::read_dir(&sweep_dir).unwrap().flatten().map(|e| e.file_name().to_string_lossy().into_owned()).filter(|n| n.starts_with("slurm-")).collect();
    assert_eq!(logs.iter().filter(|n| n.starts_with("slurm-report-")).count(), 2, "{logs:?}");
    assert_eq!(logs.len(), 2 + 5, "{logs:?}");
    let stray: Vec<_> = std::fs::read_dir(&work).unwrap().flatten().filter(|e| e.file_name().to_string_lossy().starts_with("slurm-")).collect();
    assert!(stray.is_empty(), "logs in the submit directory: {stray:?}");
    eprintln!("slurm_real: cluster up in {:.1} s, whole test {:.1} s", started.as_secs_f64(), t0.elapsed().as_secs_f64());
}
