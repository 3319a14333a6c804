//! Sweeps on a real Slurm cluster: one node on this machine, started by
//! `scripts/slurm_cluster.sh` (which installs Debian's Slurm and MUNGE where they are missing).
//! The README's study runs exactly as the README writes it and merges to the unsharded sweep's
//! table; a study one of whose array tasks is stopped by SIGTERM (as a preemption or a time limit
//! stops it) requeues that task, which goes on where it stopped, and ends with the table of an
//! uninterrupted sweep; a study cancelled with `scancel JOB` stays cancelled. Needs root, and
//! Slurm or a way to install it: elsewhere it skips, saying why.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use common::{stderr, stdout, table_but_wall, temp_dir};

/// The README's study, line by line as the README (and docs/sweeps.md) writes it.
const STUDY: [&str; 2] = [
    "rltui sweep --preset maze_alpha --seeds 10 --slurm 8 --out sweeps/maze_alpha > study.sh",
    "bash study.sh",
];

/// A cluster of one node whose every file is in `dir`; stopped when dropped.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
}

impl Cluster {
    /// Starts one, or says why it cannot be started here.
    fn up(dir: &Path) -> Result<Cluster, String> {
        if !cfg!(target_os = "linux") {
            return Err("Slurm's test cluster is for Linux".into());
        }
        let out = Command::new("bash")
            .arg(script())
            .arg("up")
            .arg(dir)
            .output()
            .map_err(|e| format!("bash could not run the cluster script: {e}"))?;
        let said = stderr(&out);
        match out.status.code() {
            Some(0) => Ok(Cluster {
                dir: dir.to_path_buf(),
                conf: dir.join("slurm.conf"),
            }),
            Some(77) => Err(said.trim().to_string()),
            _ => panic!(
                "the cluster script failed: {said}\n{}",
                logs(&dir.join("log"))
            ),
        }
    }

    /// A Slurm client command that talks to this cluster.
    fn cmd(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    fn run(&self, program: &str, args: &[&str]) -> Output {
        self.cmd(program).args(args).output().unwrap()
    }

    /// The ids of the jobs still queued or running (array tasks as `JOB_TASK`).
    fn queue(&self) -> Vec<String> {
        let mut tries = 0;
        loop {
            let out = self.run("squeue", &["-h", "-o", "%i %T"]);
            if out.status.success() {
                return stdout(&out).lines().map(str::to_string).collect();
            }
            // A busy controller can time out; an empty answer must never stand in for it.
            tries += 1;
            assert!(tries < 20, "squeue keeps failing: {}", stderr(&out));
            std::thread::sleep(Duration::from_millis(500));
        }
    }

    /// One field of `scontrol show job`, such as `JobState` or `Restarts`.
    fn field(&self, job: &str, name: &str) -> String {
        let text = stdout(&self.run("scontrol", &["show", "job", job]));
        text.split_whitespace()
            .find_map(|w| w.strip_prefix(&format!("{name}=")).map(str::to_string))
            .unwrap_or_default()
    }

    /// Waits for the queue to empty, or fails with what the cluster shows.
    fn wait_empty(&self, study: &Path, what: &str) {
        let start = Instant::now();
        while !self.queue().is_empty() {
            if start.elapsed() > Duration::from_secs(600) {
                panic!(
                    "{what}: the queue did not empty in 10 minutes: {:?}\n{}",
                    self.queue(),
                    self.report(study)
                );
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    /// The queue, the jobs' own output files in `study` and the daemons' logs.
    fn report(&self, study: &Path) -> String {
        format!(
            "queue: {:?}\n{}\n{}",
            self.queue(),
            logs(study),
            logs(&self.dir.join("log"))
        )
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new("bash")
            .arg(script())
            .arg("down")
            .arg(&self.dir)
            .output();
    }
}

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/slurm_cluster.sh")
}

/// The last lines of every `.out` and `.log` file in `dir`.
fn logs(dir: &Path) -> String {
    let mut text = String::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return text;
    };
    let mut paths: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
    paths.sort();
    for p in paths {
        if matches!(p.extension().and_then(|e| e.to_str()), Some("out" | "log")) {
            let body = std::fs::read_to_string(&p).unwrap_or_default();
            let tail: Vec<&str> = body.lines().rev().take(15).collect();
            text += &format!("== {}\n", p.display());
            for l in tail.iter().rev() {
                text += &format!("{l}\n");
            }
        }
    }
    text
}

/// A shell in `dir` with the test's rltui first on PATH, talking to the cluster.
fn shell(cluster: &Cluster, dir: &Path, script: &str) -> Output {
    let bin = Path::new(env!("CARGO_BIN_EXE_rltui")).parent().unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    cluster
        .cmd("bash")
        .args(["-euo", "pipefail", "-c", script])
        .current_dir(dir)
        .env("PATH", path)
        .output()
        .unwrap()
}

/// Prints the study of `sweep` in three shards into `work/study` and submits it; returns that
/// folder and what the submission said.
fn submit(cluster: &Cluster, work: &Path, sweep: &str) -> (PathBuf, String) {
    std::fs::create_dir_all(work).unwrap();
    let out = shell(
        cluster,
        work,
        &format!("rltui sweep {sweep} --slurm 3 --out study > study.sh\nbash study.sh"),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    (work.join("study"), stdout(&out))
}

/// The same sweep, unsharded, on this machine: the table a study must give.
fn unsharded(dir: &Path, args: &[&str]) -> Vec<String> {
    let mut all = vec!["sweep", "--headless", "--out", dir.to_str().unwrap()];
    all.extend_from_slice(args);
    let out = common::rltui(&all);
    assert!(out.status.success(), "{}", stderr(&out));
    table_but_wall(dir)
}

/// Whether array task `job` is between its shard's first finished run and its last (of three).
fn mid_shard(study: &Path, job: &str) -> bool {
    (1..3).contains(&finished_runs(
        &study.join(format!("shard{}", task_of(job))),
    ))
}

/// Finished runs in a shard folder: those with a summary (before any stop, only a run that
/// ended writes one).
fn finished_runs(shard: &Path) -> usize {
    std::fs::read_dir(shard.join("runs")).map_or(0, |d| {
        d.flatten()
            .filter(|e| e.path().join("summary.json").exists())
            .count()
    })
}

#[test]
fn sweeps_run_on_slurm_as_the_readme_says_and_survive_preemption() {
    // The README's study is what the docs say, whether or not a cluster can start here.
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let docs =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/sweeps.md"))
            .unwrap();
    for line in STUDY {
        assert!(readme.contains(line), "the README no longer says {line:?}");
        assert!(
            docs.contains(line),
            "docs/sweeps.md no longer says {line:?}"
        );
    }
    let root = temp_dir("slurm");
    let cluster = match Cluster::up(&root.join("cluster")) {
        Ok(c) => c,
        // CI runs as root on a machine that reaches Debian's packages: a cluster that cannot
        // start there is a failure, not a reason to skip.
        Err(why) if std::env::var_os("CI").is_some() && unsafe { libc::geteuid() } == 0 => {
            panic!("the Slurm cluster did not start in CI: {why}")
        }
        Err(why) => {
            eprintln!("skipping the Slurm test: {why}");
            return;
        }
    };

    let work = root.join("readme");
    std::fs::create_dir_all(&work).unwrap();
    let out = shell(&cluster, &work, &STUDY.join("\n"));
    assert!(out.status.success(), "{}", stderr(&out));
    let said = stdout(&out);
    assert!(said.contains("submitted 8 shards as job"), "{said}");
    let script = std::fs::read_to_string(work.join("study.sh")).unwrap();
    for part in ["--requeue", "--signal=TERM@", "--dependency=afterok:"] {
        assert!(script.contains(part), "no {part} in\n{script}");
    }
    let study = work.join("sweeps/maze_alpha");
    cluster.wait_empty(&study, "the README's study");
    let merged = study.join("all");
    assert!(
        merged.join("sweep.csv").exists(),
        "the merge job left no table\n{}",
        cluster.report(&study)
    );
    let expected = unsharded(
        &root.join("plain"),
        &["--preset", "maze_alpha", "--seeds", "10"],
    );
    assert_eq!(expected.len(), 1 + 90, "90 runs and a header");
    assert_eq!(table_but_wall(&merged), expected);

    // 2. A study whose running task is stopped by SIGTERM, as a preemption stops it: long runs,
    // three to a shard, so a task can be caught between its first run and its last.
    let sweep = "--preset maze_alpha --seeds 1 --set train.steps=3000000";
    let (study, _) = submit(&cluster, &root.join("preempted"), sweep);
    // One task signalled by hand (it requeues itself), one requeued by Slurm as a preemption
    // requeues it (SIGTERM to the whole job, then back in the queue).
    let signalled = preempt_one(&cluster, &study, Stop::Signal, &[]);
    let requeued = preempt_one(
        &cluster,
        &study,
        Stop::Requeue,
        std::slice::from_ref(&signalled),
    );
    cluster.wait_empty(&study, "the preempted study");
    for job in [&signalled, &requeued] {
        assert_eq!(
            cluster.field(job, "Restarts"),
            "1",
            "task {job} was not requeued once\n{}",
            cluster.report(&study)
        );
        let log = task_log(&study, job);
        assert!(log.contains("stopped by SIGTERM"), "{job}:\n{log}");
        assert!(
            log.contains("holds this sweep, unfinished; going on with it"),
            "{job}:\n{log}"
        );
    }
    let args: Vec<&str> = sweep.split(' ').collect();
    let expected = unsharded(&root.join("plain-preempted"), &args);
    assert_eq!(expected.len(), 1 + 9);
    assert_eq!(
        table_but_wall(&study.join("all")),
        expected,
        "{}",
        cluster.report(&study)
    );

    // 3. `scancel JOB` cancels for good: no task puts itself back, the merge never runs.
    let (study, said) = submit(&cluster, &root.join("cancelled"), sweep);
    let array = said
        .split_whitespace()
        .skip_while(|w| *w != "job")
        .nth(1)
        .expect("the array's job id")
        .to_string();
    let start = Instant::now();
    // Cancelled mid-shard, when a task would requeue itself were it only signalled.
    while !cluster.queue().iter().any(|l| {
        l.strip_suffix(" RUNNING")
            .is_some_and(|job| mid_shard(&study, job))
    }) {
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "{}",
            cluster.report(&study)
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = cluster.run("scancel", &[&array]);
    assert!(out.status.success(), "scancel: {}", stderr(&out));
    cluster.wait_empty(&study, "the cancelled study");
    for task in 1..=3 {
        let job = format!("{array}_{task}");
        assert_eq!(
            cluster.field(&job, "JobState"),
            "CANCELLED",
            "{job}\n{}",
            cluster.report(&study)
        );
        assert_eq!(
            cluster.field(&job, "Restarts"),
            "0",
            "{job}\n{}",
            cluster.report(&study)
        );
    }
    assert!(!study.join("all").exists(), "{}", cluster.report(&study));
    assert!(
        (1..=3).any(|t| task_log(&study, &format!("{array}_{t}")).contains("stopped by SIGTERM")),
        "no task was cancelled mid-shard\n{}",
        cluster.report(&study)
    );
}

fn task_of(job: &str) -> &str {
    job.rsplit('_').next().unwrap_or(job)
}

/// What an array task's output file (`slurm-JOB_TASK.out`) holds.
fn task_log(study: &Path, job: &str) -> String {
    let path = study.join(format!("slurm-{job}.out"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// How a running task is stopped.
#[derive(Clone, Copy, Debug)]
enum Stop {
    /// `scancel --signal=TERM JOB_TASK`: the task closes its runs and requeues itself.
    Signal,
    /// `scontrol requeue JOB_TASK`: what Slurm does to a job it preempts.
    Requeue,
}

/// Stops an array task that has finished a run and is in the middle of the next, and returns
/// its id once Slurm has put it back in the queue. A task that ended just before the stop came
/// is passed over for the next; so are those in `skip`.
fn preempt_one(cluster: &Cluster, study: &Path, how: Stop, skip: &[String]) -> String {
    let start = Instant::now();
    let mut tried: Vec<String> = skip.to_vec();
    loop {
        assert!(
            start.elapsed() < Duration::from_secs(600),
            "no task could be stopped mid-shard in 10 minutes ({how:?})\n{}",
            cluster.report(study)
        );
        let queue = cluster.queue();
        let candidates: Vec<&str> = queue
            .iter()
            .filter_map(|l| l.split(' ').next())
            .filter(|job| job.contains('_') && !tried.iter().any(|t| t == job))
            .collect();
        if candidates.is_empty() {
            panic!(
                "every task ended before it could be stopped ({how:?}; tried {tried:?})\n{}",
                cluster.report(study)
            );
        }
        let running = queue.iter().find_map(|l| {
            let (job, state) = l.split_once(' ')?;
            (state == "RUNNING" && candidates.contains(&job) && mid_shard(study, job))
                .then(|| job.to_string())
        });
        let Some(job) = running else {
            std::thread::sleep(Duration::from_millis(20));
            continue;
        };
        let out = match how {
            Stop::Signal => cluster.run("scancel", &["--signal=TERM", &job]),
            Stop::Requeue => cluster.run("scontrol", &["requeue", &job]),
        };
        assert!(out.status.success(), "{how:?} {job}: {}", stderr(&out));
        tried.push(job.clone());
        // Wait for the task to end or to be back in the queue.
        let waited = Instant::now();
        while cluster.field(&job, "JobState") == "RUNNING"
            && waited.elapsed() < Duration::from_secs(120)
        {
            std::thread::sleep(Duration::from_millis(50));
        }
        if cluster.field(&job, "Restarts") == "1" {
            return job;
        }
    }
}
