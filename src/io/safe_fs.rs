//! Files and folders another local user cannot redirect.
//!
//! Why: a run folder may sit in a shared place (`/tmp/exp1`), and a user who made that
//! folder first, or who can write into it, could plant a link where rltui is about to create
//! a file and have rltui's text land in any file of the user's. So every file rltui creates
//! in a folder it writes is made new (`O_EXCL`), never through a link (`O_NOFOLLOW`), and a
//! folder made by someone else, or one others can write into, is refused before anything
//! is written there (docs/hardening.md, issue 41).

use std::fs::{self, File, OpenOptions};
use std::io;
use std::os::unix::fs::{DirBuilderExt, MetadataExt, OpenOptionsExt, PermissionsExt};
use std::path::Path;

use anyhow::{Result, bail};

/// Creates `path` as a new file for writing: an existing file, or a link planted there, is
/// an error (`AlreadyExists`), never written through.
pub fn create_new(path: &Path) -> io::Result<File> {
    OpenOptions::new()
        .write(true)
        .create_new(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
        .open(path)
}

/// A name no one can guess ahead: the temporary files of atomic writes and the socket's
/// private folder carry one.
pub fn random_suffix() -> String {
    format!("{:016x}", rand::random::<u64>())
}

/// Makes the folder `path` (and its missing parents) writable by its owner only: whatever
/// the umask, rltui's folders are never open to other users' writes.
pub fn make_dirs(path: &Path) -> io::Result<()> {
    fs::DirBuilder::new()
        .recursive(true)
        .mode(0o755)
        .create(path)
}

/// The effective user id: whose folders rltui may write into.
pub fn my_uid() -> u32 {
    // SAFETY: geteuid has no failure and touches no memory.
    unsafe { libc::geteuid() }
}

/// Who besides its owner can write into a folder: every user, or a group that is not the
/// user's own (a user's private group is no one else).
enum OthersWrite {
    Nobody,
    World,
    Group(u32),
}

fn others_write(meta: &fs::Metadata) -> OthersWrite {
    let mode = meta.permissions().mode();
    // SAFETY: getegid has no failure and touches no memory.
    let mine = unsafe { libc::getegid() };
    if mode & 0o002 != 0 {
        OthersWrite::World
    } else if mode & 0o020 != 0 && meta.gid() != mine {
        OthersWrite::Group(meta.gid())
    } else {
        OthersWrite::Nobody
    }
}

/// Why a folder is not safe to write into, if it is not: it belongs to another user, or
/// another user can write into it.
pub fn unsafe_folder(meta: &fs::Metadata) -> Option<String> {
    let mode = meta.permissions().mode() & 0o7777;
    if meta.uid() != my_uid() {
        return Some(format!("it belongs to another user (uid {})", meta.uid()));
    }
    match others_write(meta) {
        OthersWrite::Nobody => None,
        OthersWrite::World => Some(format!("every user can write into it (mode {mode:o})")),
        OthersWrite::Group(gid) => Some(format!(
            "its group (gid {gid}) can write into it (mode {mode:o})"
        )),
    }
}

/// Whether another user could swap a folder in `parent` for one of their own: they can
/// write into it and it is not sticky (`/tmp` is sticky, so only owners rename there).
pub fn swappable_parent(meta: &fs::Metadata) -> bool {
    !matches!(others_write(meta), OthersWrite::Nobody) && meta.permissions().mode() & 0o1000 == 0
}

/// Refuses to write into `dir` (which exists) unless it is the user's own: owned by the
/// user, not writable by others, and not in a folder where others could swap it away.
/// `flag` names the option the user gave it with, for the fix.
pub fn check_own_folder(dir: &Path, flag: &str) -> Result<()> {
    // Through a link, the folder it names: its own owner and mode are what count.
    if let Some(why) = unsafe_folder(&fs::metadata(dir)?) {
        bail!(
            "{} is not the user's own folder: {why}; rltui writes only into folders no other \
             user can write into, so choose another {flag} folder",
            dir.display()
        );
    }
    let abs = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
    if let Some(parent) = abs.parent()
        && let Ok(pm) = fs::metadata(parent)
        && swappable_parent(&pm)
    {
        bail!(
            "{} is in {}, which other users can write into and which is not sticky, so they \
             could swap the folder for their own; choose another {flag} folder",
            dir.display(),
            parent.display()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_new_file_is_never_made_through_a_link_or_over_a_file() {
        let dir = std::env::temp_dir().join(format!("rltui-safe-fs-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        make_dirs(&dir).unwrap();
        let victim = dir.join("victim");
        fs::write(&victim, b"mine").unwrap();
        std::os::unix::fs::symlink(&victim, dir.join("planted")).unwrap();
        assert!(create_new(&dir.join("planted")).is_err());
        assert!(create_new(&victim).is_err());
        assert_eq!(fs::read(&victim).unwrap(), b"mine");
        assert!(create_new(&dir.join("fresh")).is_ok());
        fs::set_permissions(&dir, fs::Permissions::from_mode(0o777)).unwrap();
        let err = check_own_folder(&dir, "--out").unwrap_err().to_string();
        assert!(err.contains("every user can write into it"), "{err}");
        fs::set_permissions(&dir, fs::Permissions::from_mode(0o755)).unwrap();
        check_own_folder(&dir, "--out").unwrap();
        fs::remove_dir_all(&dir).unwrap();
    }
}
