//! A Python for the tests of `rltui run`: a venv of the project's own, made once under
//! `target/` from `tests/python/program-requirements.txt` and the package in `python/`
//! (`pip install ./python`), and found again by every later test run. Tests run programs with
//! `PYTHONPATH=python`, so they always use the package's current source.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The repository's root.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// What the venv holds: the requirements file's text names it, so a change makes a new one.
fn venv_dir() -> PathBuf {
    let req = std::fs::read_to_string(root().join("tests/python/program-requirements.txt"))
        .unwrap_or_default();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in req.bytes() {
        h = (h ^ b as u64).wrapping_mul(0x100_0000_01b3);
    }
    root()
        .join("target")
        .join(format!("py-venv-{:08x}", h as u32))
}

fn works(python: &Path, modules: &str) -> bool {
    Command::new(python)
        .args(["-c", &format!("import {modules}")])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// A Python with Gymnasium and numpy (`RLTUI_PYTHON`, else the project's venv, made now if
/// missing); `None`, with the reason printed, where none can be had (no python3, no network
/// for pip).
pub fn gym_python() -> Option<PathBuf> {
    static FOUND: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    let found = FOUND.get_or_init(|| {
        if let Ok(p) = std::env::var("RLTUI_PYTHON") {
            let p = PathBuf::from(p);
            return if works(&p, "gymnasium, numpy") {
                Ok(p)
            } else {
                Err(format!(
                    "RLTUI_PYTHON={} cannot import gymnasium and numpy",
                    p.display()
                ))
            };
        }
        make_venv()
    });
    match found {
        Ok(p) => Some(p.clone()),
        Err(why) => {
            println!("skipped: {why}");
            None
        }
    }
}

fn make_venv() -> Result<PathBuf, String> {
    let dir = venv_dir();
    let python = dir.join("bin/python");
    if works(&python, "gymnasium, numpy, rltui") {
        return Ok(python);
    }
    if Command::new("python3").arg("-V").output().is_err() {
        return Err("python3 is not installed".into());
    }
    // Made beside, then renamed into place: another test binary making it at the same time
    // never sees half a venv.
    let tmp = dir.with_extension(format!("tmp-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let run = |cmd: &mut Command, what: &str| -> Result<(), String> {
        let out = cmd.output().map_err(|e| format!("{what}: {e}"))?;
        if out.status.success() {
            Ok(())
        } else {
            let err = String::from_utf8_lossy(&out.stderr);
            let last = err
                .lines()
                .rev()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("");
            Err(format!("{what} failed ({last})"))
        }
    };
    run(
        Command::new("python3").args(["-m", "venv"]).arg(&tmp),
        "python3 -m venv",
    )?;
    let pip = tmp.join("bin/pip");
    run(
        Command::new(&pip)
            .args(["install", "-q", "--disable-pip-version-check", "-r"])
            .arg(root().join("tests/python/program-requirements.txt")),
        "pip install gymnasium and numpy",
    )?;
    run(
        Command::new(&pip)
            .args(["install", "-q", "--disable-pip-version-check"])
            .arg(root().join("python")),
        "pip install ./python",
    )?;
    match std::fs::rename(&tmp, &dir) {
        Ok(()) => {}
        Err(_) if works(&python, "gymnasium, numpy, rltui") => {
            let _ = std::fs::remove_dir_all(&tmp);
        }
        Err(e) => return Err(format!("cannot move the venv into {}: {e}", dir.display())),
    }
    // A venv's scripts name its folder: python itself does not, so the renamed one runs.
    if works(&python, "gymnasium, numpy, rltui") {
        Ok(python)
    } else {
        Err(format!(
            "the venv in {} cannot import gymnasium",
            dir.display()
        ))
    }
}

/// A Python with Stable-Baselines3 and torch besides (`RLTUI_PYTHON_SB3`, else
/// `target/py-heavy/venv`, which a person makes as docs/protocol.md says): the heavy tests
/// run only where one is importable.
pub fn sb3_python() -> Option<PathBuf> {
    let candidates = std::env::var("RLTUI_PYTHON_SB3")
        .ok()
        .map(PathBuf::from)
        .into_iter()
        .chain([root().join("target/py-heavy/venv/bin/python")]);
    for p in candidates {
        if works(&p, "gymnasium, numpy, torch, stable_baselines3") {
            return Some(p);
        }
    }
    println!(
        "skipped: no Python with stable-baselines3 and torch (set RLTUI_PYTHON_SB3, or make \
         target/py-heavy/venv as docs/protocol.md says)"
    );
    None
}

/// Any python3 (the hostile programs need only the standard library).
pub fn plain_python() -> Option<PathBuf> {
    let p = PathBuf::from("python3");
    if works(&p, "json, socket") {
        Some(p)
    } else {
        println!("skipped: python3 is not installed");
        None
    }
}
