//! The bytes a file another program writes has gained since it was last read: one `stat` a
//! poll while it has not grown (so a folder of thousands stays cheap), a bounded piece when it
//! has.

use std::io::{Read, Seek, SeekFrom};
use std::path::Path;
use std::time::SystemTime;

/// What a file holds past `offset`.
#[derive(Debug)]
pub enum Tail {
    /// It cannot be read now (gone, or no permission): why.
    Unreadable(String),
    /// It is shorter than what was read: rewritten from its start.
    Shorter,
    /// Nothing past what was read and what waits (`pending`).
    Same,
    /// Up to `want` bytes from `offset` on, and the file's length.
    Grown { bytes: Vec<u8>, len: u64 },
}

/// Reads `path` from `offset`, at most `want(len)` bytes (given the file's length), unless the
/// file holds no more than `offset + pending` (nothing new, or not yet what is waited for). Also gives the file's modification time.
pub fn read_tail(
    path: &Path,
    offset: u64,
    pending: u64,
    want: impl FnOnce(u64) -> u64,
) -> (Option<SystemTime>, Tail) {
    let meta = match std::fs::metadata(path) {
        Ok(m) => m,
        Err(e) => {
            return (
                None,
                Tail::Unreadable(format!("cannot read {}: {e}", path.display())),
            );
        }
    };
    let modified = meta.modified().ok();
    let len = meta.len();
    if len < offset {
        return (modified, Tail::Shorter);
    }
    if len <= offset + pending {
        return (modified, Tail::Same);
    }
    let read = std::fs::File::open(path).and_then(|mut file| {
        let n = want(len);
        // Memory for what is there, not for what a length claims: the read grows the buffer.
        let mut bytes = Vec::with_capacity(n.min(len - offset).min(1 << 20) as usize);
        file.seek(SeekFrom::Start(offset))?;
        file.take(n).read_to_end(&mut bytes)?;
        Ok(bytes)
    });
    match read {
        Ok(bytes) => (modified, Tail::Grown { bytes, len }),
        Err(e) => (
            modified,
            Tail::Unreadable(format!("cannot read {}: {e}", path.display())),
        ),
    }
}
