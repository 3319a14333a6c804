//! `rltui sweep ... --slurm N`: a whole sweep as a Slurm study, printed as one bash script that
//! submits an array of N shards and, chained after them with `afterok`, their merge. A person
//! submits a study with two commands (print it, `bash` it) instead of writing sbatch files.
//!
//! Why the shard's job script looks the way it does:
//! - rltui runs under `srun`, as a job step, so Slurm's signals reach it: `--signal=TERM@120`
//!   (the time limit's warning) and `scancel --signal=TERM` both go to a job's steps, and never to
//!   a batch shell's children. `--cpus-per-task` is given to `srun` again because since Slurm
//!   22.05 a step no longer inherits it from the allocation.
//! - A shard stopped by SIGTERM closes its runs with their checkpoints and exits 143. If the job
//!   is still running then (it was only signalled, not cancelled), the script puts it back in the
//!   queue with `scontrol requeue`: run again, the same command goes on where it stopped. A job
//!   that merely failed with 143 would count as failed for ever in its array's `afterok`
//!   dependency, and the merge would never run; a requeued one does not. A task preempted by
//!   Slurm is requeued by Slurm itself (`--requeue` makes it eligible); `scancel JOB` cancels for
//!   good, and the script sees the job is no longer running and leaves it so.
//! - The merge is cancelled (`--kill-on-invalid-dep=yes`) rather than left pending for ever when
//!   a shard fails for a reason a rerun would not mend.

use std::fmt::Write as _;
use std::path::Path;

/// Seconds before a job's time limit at which Slurm warns it with SIGTERM: ample for a run to
/// write its checkpoint and for the task to requeue itself.
pub const GRACE_S: u64 = 120;

/// What a study script needs to know; the command that prints it fills it in.
#[derive(Clone, Debug)]
pub struct Study<'a> {
    /// The sweep's name, for the jobs' names.
    pub name: &'a str,
    /// Runs in the whole grid (said in the script's header).
    pub runs: usize,
    /// Array tasks, one shard each.
    pub shards: u64,
    /// CPUs per task, which are also the task's runs at a time.
    pub cpus: u64,
    /// The rltui binary the jobs run.
    pub rltui: &'a Path,
    /// The folder the jobs run in (relative paths below are relative to it).
    pub workdir: &'a Path,
    /// The study's folder: shards in `OUT/shardK`, the merged sweep in `OUT/all`.
    pub out: &'a Path,
    /// The sweep's own arguments (`--preset`, `--set`, `--vary`, `--seeds`, ...), without
    /// `--jobs`, `--shard` and `--out`, which each task adds.
    pub sweep_args: &'a [String],
}

/// The heredoc's delimiter: no line of the job script it holds can be it, since no word a
/// user gave may hold a line break (see [`refuse_control`]).
const END: &str = "RLTUI_SHARD_SCRIPT_END";

/// Refuses, in one line naming it and its fix, a word with a control character: a line break
/// would end a comment or the heredoc early and run what follows; the other control
/// characters have no business in a path either.
fn refuse_control(what: &str, word: &str) -> anyhow::Result<()> {
    if let Some(c) = word.chars().find(|c| c.is_control()) {
        anyhow::bail!(
            "{what} {:?} holds the control character {:?}, which a Slurm script cannot carry \
             safely; choose a name without line breaks or control characters",
            word,
            c
        );
    }
    Ok(())
}

/// The study as a bash script, or a one-line refusal where a name, a path or an argument
/// holds a control character (a line break in `--out` would otherwise run as a command).
pub fn script(s: &Study) -> anyhow::Result<String> {
    refuse_control("the sweep's name", s.name)?;
    refuse_control("the rltui binary's path", &s.rltui.to_string_lossy())?;
    refuse_control("the working folder", &s.workdir.to_string_lossy())?;
    refuse_control("--out", &s.out.to_string_lossy())?;
    for a in s.sweep_args {
        refuse_control("the sweep argument", a)?;
    }
    let text = script_text(s);
    debug_assert_eq!(
        text.lines().filter(|l| *l == END).count(),
        1,
        "the heredoc's end is forged"
    );
    Ok(text)
}

fn script_text(s: &Study) -> String {
    let job = job_name(s.name);
    let rltui = quote_path(s.rltui);
    let workdir = quote_path(s.workdir);
    let out = quote_path(s.out);
    // The header's comment names them quoted, as the commands do.
    let merged = quote(&format!("{}/all", s.out.display()));
    let name = quote(s.name);
    let n = s.shards;
    let mut t = String::new();
    let _ = writeln!(t, "#!/bin/bash");
    let _ = writeln!(
        t,
        "# A Slurm study printed by `rltui sweep --slurm {n}`: the sweep {name}, {runs} runs in {n} array\n\
         # task(s) of {cpus} CPU(s) each, then their merge into {merged}.\n\
         # Submit it with `bash` (it runs sbatch twice and says the job ids); follow it with `squeue --me`.\n\
         #\n\
         # A task stopped by SIGTERM (`scancel --signal=TERM JOB_TASK`, or its time limit's warning {GRACE_S} s\n\
         # ahead) closes its runs and puts itself back in the queue; run again, it goes on where it\n\
         # stopped. A preempted task is requeued by Slurm and goes on the same way. `scancel JOB` cancels.",
        runs = s.runs,
        cpus = s.cpus,
    );
    let _ = writeln!(t, "set -euo pipefail");
    let _ = writeln!(t, "cd {workdir}");
    let _ = writeln!(t, "mkdir -p {out}");
    let _ = writeln!(
        t,
        "shards=$(sbatch --parsable --chdir={workdir} --output={out}/slurm-%A_%a.out <<'{END}'"
    );
    let _ = writeln!(t, "#!/bin/bash");
    let _ = writeln!(t, "#SBATCH --job-name={job}");
    let _ = writeln!(t, "#SBATCH --array=1-{n}");
    let _ = writeln!(t, "#SBATCH --cpus-per-task={}", s.cpus);
    let _ = writeln!(t, "#SBATCH --requeue");
    let _ = writeln!(t, "#SBATCH --signal=TERM@{GRACE_S}");
    let _ = writeln!(t, "#SBATCH --open-mode=append");
    let args: Vec<String> = s.sweep_args.iter().map(|a| quote(a)).collect();
    let _ = writeln!(
        t,
        "srun --cpus-per-task=\"$SLURM_CPUS_PER_TASK\" {rltui} sweep {} --jobs \"$SLURM_CPUS_PER_TASK\" \\\n    \
         --shard \"$SLURM_ARRAY_TASK_ID/{n}\" --out {out}/shard\"$SLURM_ARRAY_TASK_ID\" && exit 0",
        args.join(" ")
    );
    let _ = writeln!(t, "code=$?");
    let _ = writeln!(
        t,
        "# Stopped but not cancelled: back in the queue, to go on from the runs' checkpoints."
    );
    let _ = writeln!(
        t,
        "if [ \"$code\" = 143 ] && scontrol show job \"$SLURM_JOB_ID\" | grep -q 'JobState=RUNNING'; then\n    \
         scontrol requeue \"$SLURM_JOB_ID\"\nfi\nexit \"$code\""
    );
    let _ = writeln!(t, "{END}");
    let _ = writeln!(t, ")");
    let wrap = format!("{rltui} sweep merge {out}/shard* --out {out}/all");
    let _ = writeln!(
        t,
        "merge=$(sbatch --parsable --job-name={job}-merge --dependency=afterok:\"${{shards%%;*}}\" \\\n    \
         --kill-on-invalid-dep=yes --chdir={workdir} --output={out}/merge-%j.out \\\n    \
         --wrap={})",
        quote(&wrap)
    );
    let _ = writeln!(
        t,
        "echo \"rltui: submitted {n} {} as job $shards and their merge as job $merge; the table will be in\" {out}/all/sweep.csv",
        if n == 1 { "shard" } else { "shards" }
    );
    t
}

/// A Slurm job name from a sweep's name: letters, digits, `_`, `-` and `.` only.
fn job_name(name: &str) -> String {
    let clean: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "_-.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("rltui-{clean}")
}

fn quote_path(p: &Path) -> String {
    quote(&p.to_string_lossy())
}

/// One word for the shell: as it is where every character is plain, else in single quotes.
pub fn quote(word: &str) -> String {
    let plain = !word.is_empty()
        && word
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-./=,:+@%".contains(c));
    if plain {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoting_keeps_plain_words_and_wraps_the_rest() {
        assert_eq!(quote("agent.alpha=0.1,0.2"), "agent.alpha=0.1,0.2");
        assert_eq!(quote("my runs"), "'my runs'");
        assert_eq!(quote("it's"), r"'it'\''s'");
        assert_eq!(quote(""), "''");
        assert_eq!(quote("$HOME"), "'$HOME'");
    }

    #[test]
    fn the_script_arrays_the_shards_and_chains_the_merge() {
        let args = vec!["--preset".to_string(), "maze_alpha".into()];
        let s = script_text(&Study {
            name: "maze alpha",
            runs: 90,
            shards: 8,
            cpus: 2,
            rltui: Path::new("/opt/bin/rltui"),
            workdir: Path::new("/home/me/study one"),
            out: Path::new("sweeps/ma"),
            sweep_args: &args,
        });
        assert!(s.starts_with("#!/bin/bash\n"), "{s}");
        assert!(s.contains("the sweep 'maze alpha', 90 runs"), "{s}");
        for line in [
            "#SBATCH --job-name=rltui-maze_alpha",
            "#SBATCH --array=1-8",
            "#SBATCH --cpus-per-task=2",
            "#SBATCH --requeue",
            "#SBATCH --signal=TERM@120",
            "cd '/home/me/study one'",
            "--shard \"$SLURM_ARRAY_TASK_ID/8\" --out sweeps/ma/shard\"$SLURM_ARRAY_TASK_ID\"",
            "srun --cpus-per-task=\"$SLURM_CPUS_PER_TASK\" /opt/bin/rltui sweep --preset maze_alpha --jobs",
            "--dependency=afterok:\"${shards%%;*}\"",
            "--wrap='/opt/bin/rltui sweep merge sweeps/ma/shard* --out sweeps/ma/all'",
        ] {
            assert!(s.contains(line), "no {line:?} in\n{s}");
        }
    }
}

#[cfg(test)]
mod hostile {
    use super::*;

    #[test]
    fn a_line_break_anywhere_is_refused() {
        let args = vec!["--preset".to_string(), "maze_alpha".into()];
        let study = |name, out: &'static str, args: &'static [String]| {
            script(&Study {
                name,
                runs: 2,
                shards: 2,
                cpus: 1,
                rltui: Path::new("/bin/rltui"),
                workdir: Path::new("/w"),
                out: Path::new(out),
                sweep_args: args,
            })
        };
        let plain: &'static [String] = Box::leak(args.into_boxed_slice());
        assert!(study("maze_alpha", "nl/x", plain).is_ok());
        for out in [
            "nl/x\ntouch PWNED\n#",
            "a\nSHARD\ntouch PWNED",
            "a\rb",
            "a\u{1b}[2J",
        ] {
            let e = study("maze_alpha", out, plain).unwrap_err().to_string();
            assert!(
                e.contains("--out") && e.contains("control character"),
                "{e}"
            );
        }
        let e = study("cfg x\n$(touch PWNED)", "o", plain)
            .unwrap_err()
            .to_string();
        assert!(e.contains("sweep's name"), "{e}");
        let bad: &'static [String] =
            Box::leak(vec!["--set".to_string(), "a=\nb".into()].into_boxed_slice());
        assert!(study("n", "o", bad).is_err());
    }
}
