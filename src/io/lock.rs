//! The owner of a folder: a run, a resume, a sweep or a merge holds `.rltui.lock` inside the
//! folder it writes for as long as it writes there, and a second process is refused with the
//! owner's pid instead of mixing its files with the first one's.
//!
//! Why `flock` (through `File::try_lock`) and not "create the file exclusively": the kernel
//! lets go of the lock when its holder dies, by `kill -9` or a power cut alike, so a lock left
//! behind by a dead process is stale by construction and the next taker simply takes it. The
//! file is removed when its owner lets go; a taker that locked a file its owner had removed
//! (it opened it just before) sees that the path now names another file, and tries again.

use std::fs::{self, File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::os::unix::fs::{DirBuilderExt, MetadataExt, OpenOptionsExt};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

/// The lock file's name inside the folder it guards.
pub const LOCK_FILE: &str = ".rltui.lock";

/// A held folder. Dropping it lets go (and removes the file).
#[derive(Debug)]
pub struct FolderLock {
    path: PathBuf,
    file: File,
    /// Whether taking the lock made the folder (a refusal after that removes it again).
    created: bool,
}

impl FolderLock {
    /// Makes `dir` if it is missing and takes it, or says which process holds it.
    pub fn take(dir: &Path) -> Result<FolderLock> {
        let created = match fs::DirBuilder::new().mode(0o755).create(dir) {
            Ok(()) => true,
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => false,
            Err(_) => {
                super::safe_fs::make_dirs(dir)
                    .with_context(|| format!("cannot create the folder {}", dir.display()))?;
                true
            }
        };
        if !fs::metadata(dir).is_ok_and(|m| m.is_dir()) {
            bail!(
                "{} is not a folder; choose a folder path for --out",
                dir.display()
            );
        }
        // A folder someone else made (or can write into) is never written into: they could
        // have planted links in it, or swap its files (issue 41).
        if let Err(e) = super::safe_fs::check_own_folder(dir, "--out") {
            if created {
                let _ = fs::remove_dir(dir);
            }
            return Err(e);
        }
        let path = dir.join(LOCK_FILE);
        for _ in 0..100 {
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                // Never through a link: the lock is the folder's own file.
                .custom_flags(libc::O_NOFOLLOW)
                .open(&path)
                .map_err(|e| {
                    if e.raw_os_error() == Some(libc::ELOOP) {
                        anyhow::anyhow!(
                            "{} is a symbolic link, and a folder's lock must be its own file; \
                             remove the link (rm {}) and run again",
                            path.display(),
                            path.display()
                        )
                    } else {
                        anyhow::anyhow!("cannot create {}: {e}", path.display())
                    }
                })?;
            match file.try_lock() {
                Ok(()) => {}
                Err(fs::TryLockError::WouldBlock) => {
                    let mut text = String::new();
                    let _ = file.read_to_string(&mut text);
                    let owner = match text.trim().parse::<u32>() {
                        Ok(pid) => format!("another rltui process (pid {pid})"),
                        Err(_) => "another rltui process".to_string(),
                    };
                    bail!(
                        "{} is in use by {owner}; wait for it to finish, stop it, or choose \
                         another folder",
                        dir.display()
                    );
                }
                Err(fs::TryLockError::Error(e)) => {
                    return Err(e).with_context(|| format!("cannot lock {}", path.display()));
                }
            }
            // The file locked must still be the one the path names: an owner that let go
            // removed it, and a third process may have made a new one meanwhile.
            let held = file
                .metadata()
                .with_context(|| format!("cannot read {}", path.display()))?;
            let same = fs::symlink_metadata(&path)
                .is_ok_and(|now| now.ino() == held.ino() && now.dev() == held.dev());
            if !same {
                continue;
            }
            // The pid only names the owner in a refusal: a disk too full for it is no
            // reason to refuse (the run's own files will say so if it is).
            let _ = file
                .set_len(0)
                .and_then(|()| file.seek(SeekFrom::Start(0)))
                .and_then(|_| writeln!(file, "{}", std::process::id()));
            return Ok(FolderLock {
                path,
                file,
                created,
            });
        }
        bail!(
            "cannot lock {}: it keeps changing under this process",
            path.display()
        )
    }

    /// Takes a run folder that must exist already (one to resume); a missing one is not made.
    pub fn existing(dir: &Path) -> Result<FolderLock> {
        Self::existing_as(dir, "the run folder to resume (it holds checkpoint.json)")
    }

    /// [`Self::existing`] for a folder of another kind: `what` says which to give
    /// ("the sweep folder to finish (it holds sweep.toml)").
    pub fn existing_as(dir: &Path, what: &str) -> Result<FolderLock> {
        if !dir.is_dir() {
            bail!("{} is not a folder; give {what}", dir.display());
        }
        Self::take(dir)
    }

    /// Whether taking the lock made the folder.
    pub fn created(&self) -> bool {
        self.created
    }

    /// Lets go after a refusal: the folder goes too if taking the lock made it and nothing
    /// else was put in it.
    pub fn abandon(self) {
        let dir = self.path.parent().map(Path::to_path_buf);
        let created = self.created;
        drop(self);
        if let (true, Some(dir)) = (created, dir) {
            let _ = fs::remove_dir(dir);
        }
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        // Removed while still held, so no one can lock this file and think it current.
        let _ = fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_folder_is_refused_with_its_owner_and_free_again_once_let_go() {
        let dir = std::env::temp_dir().join(format!("rltui-lock-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let first = FolderLock::take(&dir).unwrap();
        assert!(first.created());
        let err = FolderLock::take(&dir).unwrap_err().to_string();
        assert!(
            err.contains(&format!("pid {}", std::process::id())),
            "{err}"
        );
        drop(first);
        assert!(!dir.join(LOCK_FILE).exists());
        let again = FolderLock::take(&dir).unwrap();
        assert!(!again.created());
        again.abandon();
        assert!(dir.exists(), "a folder the lock did not make stays");
        fs::remove_dir_all(&dir).unwrap();
    }
}
