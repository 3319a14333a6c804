//! `rltui sweep --slurm N` fed hostile paths and names (issue 32): a study script is bash, so
//! no byte of a user's `--out`, `--config` name or argument may leave its quoting. A line break
//! is refused in one line (exit 2, nothing printed on stdout); spaces, quotes, `$()` and
//! backticks are carried inert. Each script that is printed is run with bash against a stub
//! `sbatch` (it reads its job script and answers a job id), in a folder where a command that
//! escaped would leave a file named PWNED.

mod common;

use std::path::Path;
use std::process::{Command, Stdio};

use common::{rltui, stderr, temp_dir};

/// A folder with `sbatch` and `scontrol` stubs: sbatch saves what it was given and says 42.
fn stub_bin(dir: &Path) -> std::path::PathBuf {
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let sbatch = bin.join("sbatch");
    std::fs::write(
        &sbatch,
        "#!/bin/sh\nprintf '%s\\n' \"$@\" >> \"$STUB_LOG\"\nif [ ! -t 0 ]; then cat >> \"$STUB_LOG\"; fi\necho 42\n",
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&sbatch, std::fs::Permissions::from_mode(0o755)).unwrap();
    bin
}

/// Prints the study for `out` (and `extra` arguments) in `dir`, runs it with bash against the
/// stubs, and says whether it was refused (with rltui's one line) or ran.
fn study(dir: &Path, out: &str, extra: &[&str]) -> Result<(), String> {
    let mut args = vec!["sweep", "--seeds", "1", "--slurm", "2", "--out", out];
    args.extend_from_slice(extra);
    if !extra.contains(&"--config") {
        args.extend_from_slice(&["--preset", "maze_alpha"]);
    }
    let printed = Command::new(env!("CARGO_BIN_EXE_rltui"))
        .args(&args)
        .current_dir(dir)
        .output()
        .unwrap();
    if !printed.status.success() {
        let err = stderr(&printed);
        assert_eq!(printed.status.code(), Some(2), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(
            printed.stdout.is_empty(),
            "a refused study prints no script"
        );
        return Err(err);
    }
    let script = dir.join("study.sh");
    std::fs::write(&script, &printed.stdout).unwrap();
    let path = format!(
        "{}:{}",
        stub_bin(dir).display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let ran = Command::new("bash")
        .arg(&script)
        .current_dir(dir)
        .env("PATH", path)
        .env("STUB_LOG", dir.join("sbatch.log"))
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(
        ran.status.success(),
        "bash study.sh: {}",
        String::from_utf8_lossy(&ran.stderr)
    );
    Ok(())
}

#[test]
fn no_path_or_name_runs_a_command_when_the_study_is_submitted() {
    if Command::new("bash").arg("-c").arg("true").output().is_err() {
        println!("skipping: no bash on this machine");
        return;
    }
    let dir = temp_dir("slurm-hostile");
    // A line break in --out, one that forges the job script's end, a carriage return, an
    // escape sequence: refused, in one line that names --out.
    for out in [
        "nl/x\ntouch PWNED\n#",
        "a\nSHARD\ntouch PWNED\n",
        "a\nRLTUI_SHARD_SCRIPT_END\ntouch PWNED\n",
        "a\rb",
        "a\u{1b}[2Jb",
    ] {
        let err = study(&dir, out, &[]).unwrap_err();
        assert!(
            err.contains("--out") && err.contains("control character"),
            "{err}"
        );
    }
    // A --config whose file name holds a line break names the sweep: refused too.
    let cfg = dir.join("cfg x\n$(touch PWNED).toml");
    std::fs::write(&cfg, include_str!("../presets/maze_q.toml")).unwrap();
    let err = study(
        &dir,
        "cfg-out",
        &[
            "--config",
            cfg.to_str().unwrap(),
            "--vary",
            "agent.alpha=0.1,0.2",
        ],
    )
    .unwrap_err();
    assert!(err.contains("control character"), "{err}");
    // Spaces, quotes, $() and backticks are carried inert, and the script runs.
    for out in [
        "my runs/a b",
        "q'uote\"d",
        "$(touch PWNED)",
        "`touch PWNED`",
        "semi;touch PWNED",
        "SHARD",
    ] {
        study(&dir, out, &[]).unwrap_or_else(|e| panic!("{out:?} refused: {e}"));
        assert!(dir.join(out).is_dir(), "the script made {out:?}");
    }
    assert!(
        !dir.join("PWNED").exists() && !dir.join("cfg-out").join("PWNED").exists(),
        "a path ran a command"
    );
    let log = std::fs::read_to_string(dir.join("sbatch.log")).unwrap();
    assert!(log.contains("#SBATCH --array=1-2"), "{log}");
    // The same refusal without a script: a plain run's --out is not a script.
    let out = rltui(&[
        "sweep",
        "--preset",
        "maze_alpha",
        "--seeds",
        "1",
        "--slurm",
        "2",
        "--out",
        "x\ny",
    ]);
    assert_eq!(out.status.code(), Some(2));
}
