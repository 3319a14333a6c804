//! Finding the runs under the folders `rltui watch` is given, as TensorBoard's `--logdir`
//! does: every folder holding event files is a run (its files read in name order, which is
//! the order they were started), every Stable-Baselines3 monitor file is a run, and an rltui
//! run folder is one run (read from its `tb/` event files where it wrote them, else from its
//! `metrics.csv`).

use std::path::{Path, PathBuf};

use super::event_log::is_event_file;
use super::monitor_log::is_monitor_file;

/// Entries a walk looks at before it stops (`rltui watch /` must not take minutes).
pub const MAX_ENTRIES: usize = 200_000;

/// A run found, and where its files are.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Found {
    /// A folder of TensorBoard event files, and those files (sorted by name).
    Events { dir: PathBuf, files: Vec<PathBuf> },
    /// A Stable-Baselines3 monitor file.
    Monitor(PathBuf),
    /// An rltui run folder without event files: followed through its `metrics.csv`.
    Rltui(PathBuf),
}

impl Found {
    /// The folder or file the run is known by.
    pub fn path(&self) -> &Path {
        match self {
            Found::Events { dir, .. } => dir,
            Found::Monitor(p) | Found::Rltui(p) => p,
        }
    }
}

/// What a walk found, and whether it stopped at [`MAX_ENTRIES`].
#[derive(Debug, Default)]
pub struct Walk {
    pub runs: Vec<Found>,
    pub truncated: bool,
}

/// Whether `dir` is an rltui run folder (its config is written first).
pub fn is_rltui_run(dir: &Path) -> bool {
    dir.join("config.toml").is_file() || dir.join(crate::external::PROGRAM_FILE).is_file()
}

/// The runs under `roots` (depth first, folders in name order). Symbolic links to folders
/// are not followed (no loops); hidden folders are skipped.
pub fn walk(roots: &[PathBuf]) -> Walk {
    let mut out = Walk::default();
    let mut seen = 0usize;
    for root in roots {
        if root.is_file() {
            if root
                .file_name()
                .is_some_and(|n| is_monitor_file(&n.to_string_lossy()))
            {
                out.runs.push(Found::Monitor(root.clone()));
            } else if root
                .file_name()
                .is_some_and(|n| is_event_file(&n.to_string_lossy()))
            {
                let dir = root.parent().unwrap_or(Path::new(".")).to_path_buf();
                out.runs.push(Found::Events {
                    dir,
                    files: vec![root.clone()],
                });
            }
            continue;
        }
        let mut stack = vec![root.clone()];
        while let Some(dir) = stack.pop() {
            if seen >= MAX_ENTRIES {
                out.truncated = true;
                return out;
            }
            let Ok(read) = std::fs::read_dir(&dir) else {
                continue;
            };
            let mut files = Vec::new();
            let mut subdirs = Vec::new();
            for entry in read.flatten() {
                seen += 1;
                let Ok(kind) = entry.file_type() else {
                    continue;
                };
                let name = entry.file_name().to_string_lossy().into_owned();
                if kind.is_dir() {
                    if !name.starts_with('.') {
                        subdirs.push(entry.path());
                    }
                } else {
                    files.push((name, entry.path()));
                }
                if seen >= MAX_ENTRIES {
                    break;
                }
            }
            files.sort();
            subdirs.sort();
            if files
                .iter()
                .any(|(n, _)| n == "config.toml" || n == crate::external::PROGRAM_FILE)
            {
                // An rltui run: its event files if it wrote them, else its metrics.
                let tb = dir.join(crate::io::TB_DIR);
                let events = event_files(&tb);
                out.runs.push(if events.is_empty() {
                    Found::Rltui(dir)
                } else {
                    Found::Events {
                        dir: tb,
                        files: events,
                    }
                });
                continue;
            }
            let events: Vec<PathBuf> = files
                .iter()
                .filter(|(n, _)| is_event_file(n))
                .map(|(_, p)| p.clone())
                .collect();
            if !events.is_empty() {
                out.runs.push(Found::Events {
                    dir: dir.clone(),
                    files: events,
                });
            }
            for (n, p) in &files {
                if is_monitor_file(n) {
                    out.runs.push(Found::Monitor(p.clone()));
                }
            }
            // Popped in name order.
            stack.extend(subdirs.into_iter().rev());
        }
    }
    out
}

fn event_files(dir: &Path) -> Vec<PathBuf> {
    let Ok(read) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = read
        .flatten()
        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
        .filter(|e| is_event_file(&e.file_name().to_string_lossy()))
        .map(|e| e.path())
        .collect();
    files.sort();
    files
}

/// A run's name: its path under the root it was found in (the root itself as given), with
/// the root in front when several were given.
pub fn run_name(found: &Found, roots: &[PathBuf]) -> String {
    let path = found.path();
    let path = match found {
        // An rltui run is known by its folder, not its tb/.
        Found::Events { dir, .. }
            if dir.ends_with(crate::io::TB_DIR) && dir.parent().is_some_and(is_rltui_run) =>
        {
            dir.parent().unwrap_or(dir)
        }
        _ => path,
    };
    let root = roots.iter().find(|r| path.starts_with(r));
    let Some(root) = root else {
        return path.display().to_string();
    };
    let rel = path.strip_prefix(root).unwrap_or(path);
    let rel = rel.display().to_string();
    match (rel.is_empty(), roots.len() > 1) {
        (true, _) => root.display().to_string(),
        (false, false) => rel,
        (false, true) => format!("{}/{rel}", root.display()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_are_found_as_tensorboard_finds_them() {
        let root = std::env::temp_dir().join(format!("rltui-discover-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let mk = |p: &str| {
            let p = root.join(p);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(&p, b"").unwrap();
        };
        mk("ppo/seed0/events.out.tfevents.2.host");
        mk("ppo/seed0/events.out.tfevents.1.host");
        mk("ppo/seed1/events.out.tfevents.1.host");
        mk("sb3/0.monitor.csv");
        mk("sb3/notes.txt");
        mk("rl/run1/config.toml");
        mk("rl/run1/metrics.csv");
        mk("rl/run2/config.toml");
        mk("rl/run2/tb/events.out.tfevents.5.host.rltui");
        mk(".hidden/events.out.tfevents.1.host");
        let w = walk(std::slice::from_ref(&root));
        assert!(!w.truncated);
        let names: Vec<String> = w
            .runs
            .iter()
            .map(|f| run_name(f, std::slice::from_ref(&root)))
            .collect();
        assert_eq!(
            names,
            [
                "ppo/seed0",
                "ppo/seed1",
                "rl/run1",
                "rl/run2",
                "sb3/0.monitor.csv"
            ]
        );
        let Found::Events { files, .. } = &w.runs[0] else {
            panic!("{:?}", w.runs[0])
        };
        assert!(
            files[0].ends_with("events.out.tfevents.1.host"),
            "in name order"
        );
        assert_eq!(w.runs[2], Found::Rltui(root.join("rl/run1")));
        assert!(matches!(&w.runs[3], Found::Events { dir, .. } if dir.ends_with("run2/tb")));
        let one = walk(&[root.join("ppo/seed1")]);
        assert_eq!(
            run_name(&one.runs[0], &[root.join("ppo/seed1")]),
            root.join("ppo/seed1").display().to_string()
        );
        let _ = std::fs::remove_dir_all(&root);
    }
}
