//! How the program reaches rltui, so that no other local user can be in between.
//!
//! Why two ways: the program inherits one end of a connected socket pair (`RLTUI_FD`), which
//! no one else can reach or impersonate, so nothing can race it; a program that cannot
//! inherit a descriptor (a wrapper that closes them) connects through a path instead
//! (`RLTUI_SOCKET`). That path is bound inside a folder made private (0700) *before* the
//! bind, so the moment between the bind and the socket's own mode never exists, and a
//! connection through it is taken only from a process of the same user in the program's own
//! process tree (`SO_PEERCRED`). Where the run folder is too deep for a socket path, the
//! private folder goes in the temporary directory, but never in one that other users can
//! write without its sticky bit (they could rename the folder away and put their own in its
//! place).

use std::fs;
use std::os::fd::{AsRawFd, OwnedFd};
use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::io::safe_fs;

/// The socket's file name in its private folder.
pub const SOCKET_FILE: &str = "rltui.sock";
/// The private folder's name inside the run folder.
pub const SOCKET_DIR: &str = ".socket";
/// Unix socket paths hold at most 108 bytes (`sun_path`).
const MAX_SOCKET_PATH: usize = 100;

/// The ways in, made before the program starts.
pub struct Transport {
    /// rltui's end of the pair the program inherits.
    pub pair: UnixStream,
    /// The program's end: given to the child (its number in `RLTUI_FD`), closed here after.
    pub child_end: OwnedFd,
    /// The listener behind `RLTUI_SOCKET`, and its path; `None` where no safe place was found
    /// (the reason in `no_path`).
    pub listener: Option<(UnixListener, PathBuf)>,
    pub no_path: Option<String>,
    /// The private folder the socket sits in, removed at the end.
    pub private_dir: Option<PathBuf>,
}

impl Transport {
    /// Removes the socket and its private folder (the pair closes with its owners).
    pub fn cleanup(path: Option<&Path>, private_dir: Option<&Path>) {
        if let Some(p) = path {
            let _ = fs::remove_file(p);
        }
        if let Some(d) = private_dir {
            let _ = fs::remove_dir(d);
        }
    }
}

/// Makes the pair and, where it can be made safely, the path.
pub fn open(run: &Path) -> Result<Transport> {
    let (pair, child) = UnixStream::pair().context("cannot make rltui's connection")?;
    let child_end: OwnedFd = child.into();
    let (listener, no_path, private_dir) = match private_folder(run) {
        Ok(dir) => {
            let path = dir.join(SOCKET_FILE);
            match UnixListener::bind(&path) {
                Ok(l) => {
                    // Belt and braces: the folder already keeps everyone else out.
                    let _ = fs::set_permissions(&path, fs::Permissions::from_mode(0o600));
                    (Some((l, path)), None, Some(dir))
                }
                Err(e) => {
                    // The folder made for it goes too.
                    let _ = fs::remove_dir(&dir);
                    (
                        None,
                        Some(format!(
                            "cannot open rltui's socket {}: {e}",
                            path.display()
                        )),
                        None,
                    )
                }
            }
        }
        Err(e) => (None, Some(format!("{e:#}")), None),
    };
    Ok(Transport {
        pair,
        child_end,
        listener,
        no_path,
        private_dir,
    })
}

/// A new folder of the user's alone (0700, made so: never one found there) for the socket:
/// in the run folder, or (too deep) in the temporary directory under a random name.
fn private_folder(run: &Path) -> Result<PathBuf> {
    let abs = std::path::absolute(run).unwrap_or_else(|_| run.to_path_buf());
    let inside = abs.join(SOCKET_DIR);
    if inside.join(SOCKET_FILE).as_os_str().len() <= MAX_SOCKET_PATH {
        return make_private(&inside);
    }
    let tmp = std::env::temp_dir();
    let meta = fs::metadata(&tmp)
        .with_context(|| format!("cannot use the temporary directory {}", tmp.display()))?;
    if meta.uid() != safe_fs::my_uid() && meta.uid() != 0 {
        bail!(
            "the run folder is too deep for a socket path, and the temporary directory {} \
             belongs to another user (uid {}); set TMPDIR to a folder of your own, or choose \
             a shorter --out",
            tmp.display(),
            meta.uid()
        );
    }
    if safe_fs::swappable_parent(&meta) {
        bail!(
            "the run folder is too deep for a socket path, and the temporary directory {} \
             lets other users write without its sticky bit (they could swap rltui's folder \
             for theirs); set TMPDIR to a folder of your own, or choose a shorter --out",
            tmp.display()
        );
    }
    for _ in 0..8 {
        let dir = tmp.join(format!("rltui-{}", safe_fs::random_suffix()));
        if dir.join(SOCKET_FILE).as_os_str().len() > MAX_SOCKET_PATH {
            bail!(
                "the run folder is too deep for a socket path, and so is the temporary \
                 directory {}; set TMPDIR to a short folder of your own, or choose a shorter --out",
                tmp.display()
            );
        }
        match make_private(&dir) {
            Ok(d) => return Ok(d),
            Err(e)
                if e.downcast_ref::<std::io::Error>()
                    .is_some_and(|e| e.kind() == std::io::ErrorKind::AlreadyExists) => {}
            Err(e) => return Err(e),
        }
    }
    bail!("cannot make a private folder in {}", tmp.display())
}

/// `mkdir(dir, 0700)`, then a check that what is there is that folder: a directory, the
/// user's, open to no one else.
fn make_private(dir: &Path) -> Result<PathBuf> {
    fs::DirBuilder::new().mode(0o700).create(dir)?;
    let meta = fs::symlink_metadata(dir)?;
    if !meta.is_dir() || meta.uid() != safe_fs::my_uid() || meta.permissions().mode() & 0o077 != 0 {
        bail!(
            "{} is not the private folder rltui just made; remove it and run again",
            dir.display()
        );
    }
    Ok(dir.to_path_buf())
}

/// Who is at the other end of a Unix socket.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Peer {
    pub pid: i32,
    pub uid: u32,
}

/// The peer's credentials as the kernel recorded them at `connect()`.
pub fn peer(stream: &UnixStream) -> Option<Peer> {
    let mut cred = libc::ucred {
        pid: 0,
        uid: 0,
        gid: 0,
    };
    let mut len = std::mem::size_of::<libc::ucred>() as libc::socklen_t;
    // SAFETY: `cred` is a valid ucred and `len` its size; the kernel writes at most that.
    let ok = unsafe {
        libc::getsockopt(
            stream.as_raw_fd(),
            libc::SOL_SOCKET,
            libc::SO_PEERCRED,
            (&mut cred as *mut libc::ucred).cast(),
            &mut len,
        )
    } == 0;
    ok.then_some(Peer {
        pid: cred.pid,
        uid: cred.uid,
    })
}

/// Why a connection through the path is refused, if it is: another user, or a process
/// outside the program's tree.
pub fn stranger(stream: &UnixStream) -> Option<String> {
    let me = std::process::id() as i32;
    match peer(stream) {
        None => Some("a connection whose sender the kernel cannot name".into()),
        Some(p) if p.uid != safe_fs::my_uid() => Some(format!(
            "a connection from another user (uid {}, pid {})",
            p.uid, p.pid
        )),
        Some(p) if !super::reaper::descends_from(p.pid, me) => Some(format!(
            "a connection from pid {}, which is not the program or one of its children",
            p.pid
        )),
        Some(_) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_socket_folder_is_private_and_deep_runs_go_to_the_temporary_directory() {
        let base = std::env::temp_dir().join(format!("rltui-transport-{}", std::process::id()));
        let _ = fs::remove_dir_all(&base);
        safe_fs::make_dirs(&base).unwrap();
        let t = open(&base).unwrap();
        let (_, path) = t.listener.as_ref().unwrap();
        assert_eq!(path, &base.join(SOCKET_DIR).join(SOCKET_FILE));
        let mode = fs::metadata(base.join(SOCKET_DIR))
            .unwrap()
            .permissions()
            .mode();
        assert_eq!(mode & 0o777, 0o700);
        Transport::cleanup(Some(path), t.private_dir.as_deref());
        assert!(!base.join(SOCKET_DIR).exists());
        let deep = base.join("d".repeat(120));
        safe_fs::make_dirs(&deep).unwrap();
        let t = open(&deep).unwrap();
        let (_, path) = t.listener.as_ref().unwrap();
        assert!(path.as_os_str().len() <= MAX_SOCKET_PATH && !path.starts_with(&deep));
        Transport::cleanup(Some(path), t.private_dir.as_deref());
        fs::remove_dir_all(&base).unwrap();
    }

    #[test]
    fn a_socket_pair_names_this_process_and_its_tree() {
        let (a, _b) = UnixStream::pair().unwrap();
        let p = peer(&a).unwrap();
        assert_eq!(p.pid, std::process::id() as i32);
        assert_eq!(p.uid, safe_fs::my_uid());
        // This test process descends from its parent, and not the other way round.
        let parent = super::super::reaper::parent_of(p.pid).unwrap();
        assert!(super::super::reaper::descends_from(p.pid, parent));
        assert!(!super::super::reaper::descends_from(parent, p.pid));
    }
}
