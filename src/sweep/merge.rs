//! `rltui sweep merge`: shard folders of one sweep joined into one sweep folder, as if it had
//! run in one place.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use super::table::{RunRow, read_runs};
use super::{Manifest, RUNS_CSV, prepare, write_tables};

fn copy_dir(from: &Path, to: &Path) -> Result<()> {
    crate::io::safe_fs::make_dirs(to).with_context(|| format!("cannot create {}", to.display()))?;
    for entry in
        std::fs::read_dir(from).with_context(|| format!("cannot read {}", from.display()))?
    {
        let entry = entry?;
        if entry.file_name() == crate::io::LOCK_FILE {
            continue;
        }
        let target = to.join(entry.file_name());
        if entry.file_type()?.is_dir() {
            copy_dir(&entry.path(), &target)?;
        } else {
            copy_file(&entry.path(), &target).with_context(|| {
                format!(
                    "cannot copy {} to {}",
                    entry.path().display(),
                    target.display()
                )
            })?;
        }
    }
    Ok(())
}

/// Copies a file to `target`, made new and never through a link: a merge into again replaces
/// the file (or a link planted in its place) instead of writing through it.
fn copy_file(from: &Path, target: &Path) -> std::io::Result<()> {
    if std::fs::symlink_metadata(target).is_ok() {
        std::fs::remove_file(target)?;
    }
    let mut src = std::fs::File::open(from)?;
    let mut dst = crate::io::safe_fs::create_new(target)?;
    std::io::copy(&mut src, &mut dst)?;
    Ok(())
}

/// Joins the shards in `dirs` into `out`: they must be shards of the same sweep which
/// together hold every run once. An `out` that holds this merge already (whole or in part) is
/// merged into again; one that holds anything else is refused.
pub fn merge(dirs: &[&Path], out: &Path) -> Result<super::Finished> {
    let started = std::time::Instant::now();
    if dirs.is_empty() {
        bail!("give the shard folders to merge: rltui sweep merge DIR... --out DIR");
    }
    let manifests: Vec<Manifest> = dirs
        .iter()
        .map(|d| Manifest::read(d))
        .collect::<Result<_>>()?;
    // An output inside a shard (or a shard inside the output) would be copied into itself.
    let absolute = |p: &Path| -> PathBuf {
        let p = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
        p.canonicalize().unwrap_or(p)
    };
    let out_abs = absolute(out);
    for d in dirs {
        let d_abs = absolute(d);
        if out_abs.starts_with(&d_abs) || d_abs.starts_with(&out_abs) {
            bail!(
                "--out {} is inside the shard {} (or holds it): the merge would copy itself; \
                 choose a folder outside every shard",
                out.display(),
                d.display()
            );
        }
    }
    let spec = manifests[0].sweep.clone();
    for (m, d) in manifests.iter().zip(dirs) {
        if m.sweep != spec {
            bail!(
                "{} holds a different sweep than {} (its base, keys, values or seeds differ); merge shards of one sweep",
                d.display(),
                dirs[0].display()
            );
        }
    }
    let mut rows: Vec<RunRow> = Vec::new();
    for d in dirs {
        let shard_rows = read_runs(&d.join(RUNS_CSV), &spec).with_context(|| {
            format!(
                "{} has no finished sweep table; is that shard done?",
                d.display()
            )
        })?;
        rows.extend(shard_rows);
    }
    rows.sort_by_key(|r| r.index);
    let total = spec.run_count();
    for pair in rows.windows(2) {
        if pair[0].index == pair[1].index {
            bail!(
                "run {} is in two of the folders; give each shard once",
                pair[0].run_dir
            );
        }
    }
    if rows.len() != total {
        let have: std::collections::HashSet<usize> = rows.iter().map(|r| r.index).collect();
        let missing: Vec<usize> = (0..total).filter(|i| !have.contains(i)).collect();
        let shard_hint = manifests[0]
            .shard
            .map(|s| {
                let ks: std::collections::BTreeSet<usize> =
                    missing.iter().map(|i| i % s.n + 1).collect();
                let ks: Vec<String> = ks.iter().map(|k| format!("{k}/{}", s.n)).collect();
                format!(" (shards {})", ks.join(", "))
            })
            .unwrap_or_default();
        bail!(
            "the folders hold {} of the sweep's {total} runs; {} are missing{shard_hint}",
            rows.len(),
            missing.len()
        );
    }
    let manifest = Manifest {
        sweep: spec.clone(),
        shard: None,
    };
    let _lock = match super::held(&manifest, out) {
        super::Held::Other => prepare(&manifest, out)?,
        // This merge, run again (a requeued merge job, or one stopped mid-copy): done again over
        // the same files, which gives the same folder.
        super::Held::Unfinished | super::Held::Finished => {
            crate::io::FolderLock::existing_as(out, "the merged sweep's folder")?
        }
    };
    for d in dirs {
        let runs = d.join("runs");
        if runs.is_dir() {
            copy_dir(&runs, &out.join("runs"))?;
        }
    }
    let points = write_tables(&spec, out, &rows)?;
    Ok(super::Finished {
        dir: out.to_path_buf(),
        rows,
        points,
        wall_s: started.elapsed().as_secs_f64(),
    })
}
