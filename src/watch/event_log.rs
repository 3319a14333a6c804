//! Reading TensorBoard event files another program is writing (PyTorch's `SummaryWriter`,
//! tensorboardX, TensorFlow 2, rltui): each poll reads only the bytes appended since the
//! last, takes the whole records, and keeps count of what it had to skip.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

use super::series::Tags;
use super::tail::{Tail, read_tail};
use crate::io::tf_event::{self, Value};
use crate::io::tfrecord::read_records;

/// The most a file is read in one go: a poll over a large log returns to the screen between
/// pieces instead of holding it while gigabytes are read.
pub const READ_PIECE: u64 = 4 << 20;

/// What was skipped in a file, so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Damage {
    /// Records whose data did not match their checksum.
    pub bad_checksums: u64,
    /// Whole records that were not an event (not protobuf).
    pub undecodable: u64,
    /// Where the framing broke (a length whose checksum failed, or one longer than any real
    /// record): nothing after it is read.
    pub unframed_at: Option<u64>,
    /// The length the record at `unframed_at` claimed, where it was longer than any real one.
    pub oversized: Option<u64>,
}

impl Damage {
    pub fn any(&self) -> bool {
        self.bad_checksums > 0 || self.undecodable > 0 || self.unframed_at.is_some()
    }
}

/// What reading a piece of an event file gave.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Ingested {
    /// Bytes taken (whole records; a record cut at the end waits for the rest).
    pub consumed: usize,
    pub events: u64,
    pub scalars: u64,
}

/// Reads the whole records of `bytes` (an event file's bytes from a record boundary) into
/// `tags`, every scalar at its step; what is damaged is counted in `damage`. `Text` values
/// are not scalars and are left out. The watch screen and the fuzz target both call this.
pub fn ingest(bytes: &[u8], tags: &mut Tags, damage: &mut Damage) -> Ingested {
    let (records, next, skipped) = read_records(bytes, 0);
    let mut out = Ingested {
        consumed: next,
        ..Default::default()
    };
    damage.bad_checksums += skipped.bad_checksums as u64;
    if let Some(at) = skipped.unframed_at {
        damage.unframed_at = Some(at as u64);
        damage.oversized = skipped.oversized;
    }
    for r in records {
        let Some(event) = tf_event::decode(r) else {
            damage.undecodable += 1;
            continue;
        };
        out.events += 1;
        for (tag, v) in event.values {
            if let Value::Scalar(x) = v {
                out.scalars += 1;
                tags.entry(super::series::displayable(&tag))
                    .or_default()
                    .push(event.step as f64, x);
            }
        }
    }
    out
}

/// Whether `name` is a TensorBoard event file's (`events.out.tfevents.<time>.<host>...`, as
/// TensorBoard's own loader matches it).
pub fn is_event_file(name: &str) -> bool {
    name.contains("tfevents")
}

/// One event file being followed.
#[derive(Debug)]
pub struct EventFile {
    pub path: PathBuf,
    /// Bytes read (up to the last whole record).
    offset: u64,
    pub damage: Damage,
    /// Bytes past the last whole record: a record being written, or one cut for good.
    pub pending: u64,
    /// The bytes the pending record takes whole, once its head is read: the file is not read
    /// again until it holds them (a slowly written record is not read again every poll).
    need: u64,
    pub modified: Option<SystemTime>,
    pub events: u64,
    /// The last read failed (the file went, or cannot be opened): why.
    pub error: Option<String>,
}

impl EventFile {
    pub fn new(path: &Path) -> EventFile {
        EventFile {
            path: path.to_path_buf(),
            offset: 0,
            damage: Damage::default(),
            pending: 0,
            need: 0,
            modified: None,
            events: 0,
            error: None,
        }
    }

    /// Reads what was appended, a piece of [`READ_PIECE`] bytes at a time; says whether more
    /// is waiting. A file cut shorter than what was
    /// read (rewritten from the start) is read again from its start into fresh tags.
    pub fn poll(&mut self, tags: &mut Tags) -> Poll {
        // A record longer than a piece is read whole once the file holds it all (records
        // are at most `MAX_RECORD`), never before; past broken framing nothing is read (but
        // a rewritten file is noticed).
        let (offset, need) = (self.offset, self.need);
        let unframed = self.damage.unframed_at.is_some();
        let want = |len: u64| {
            let piece = (len - offset).min(READ_PIECE.max(need));
            if unframed { 0 } else { piece }
        };
        // Nothing is read until the file has more than the bytes already judged: the pending
        // record's whole length where its head was read.
        let waits = self.pending.max(need.saturating_sub(1));
        let (modified, tail) = read_tail(&self.path, offset, waits, want);
        self.modified = modified;
        let (bytes, len) = match tail {
            Tail::Unreadable(e) => {
                self.error = Some(e);
                return Poll::Idle;
            }
            Tail::Shorter => {
                *self = EventFile::new(&self.path);
                return Poll::Rewritten;
            }
            Tail::Same => return Poll::Idle,
            Tail::Grown { .. } if unframed => return Poll::Idle,
            Tail::Grown { bytes, len } => (bytes, len),
        };
        self.error = None;
        let got = ingest(&bytes, tags, &mut self.damage);
        if let Some(at) = self.damage.unframed_at.as_mut() {
            *at += self.offset;
        }
        self.offset += got.consumed as u64;
        self.events += got.events;
        self.pending = bytes.len().saturating_sub(got.consumed) as u64;
        self.need = crate::io::tfrecord::record_size(&bytes[got.consumed.min(bytes.len())..])
            .filter(|_| self.pending > 0)
            .unwrap_or(0);
        if self.offset + self.pending < len {
            Poll::More
        } else if got.events > 0 {
            Poll::Read
        } else {
            Poll::Idle
        }
    }

    /// Every byte the file had at the last poll was read (but a record being written).
    pub fn offset(&self) -> u64 {
        self.offset
    }
}

/// What one poll of a file did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Poll {
    /// Nothing new.
    Idle,
    /// Records were read, and the file is read to its end.
    Read,
    /// More is waiting (a large file read over several polls).
    More,
    /// The file is shorter than what was read: the run's tags start again.
    Rewritten,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::tf_event::{Event, encode};
    use crate::io::tfrecord::push_record;

    fn scalar_event(step: i64, tag: &str, v: f32) -> Vec<u8> {
        encode(&Event {
            wall_time: 1.0,
            step,
            file_version: None,
            values: vec![(tag.into(), Value::Scalar(f64::from(v)))],
        })
    }

    #[test]
    fn a_file_is_read_as_it_grows_and_its_damage_counted() {
        let dir = std::env::temp_dir().join(format!("rltui-evlog-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("events.out.tfevents.1.host");
        let mut bytes = Vec::new();
        for step in 0..3 {
            push_record(&mut bytes, &scalar_event(step, "loss", step as f32 / 2.0));
        }
        let mut torn = Vec::new();
        push_record(&mut torn, &scalar_event(3, "loss", 1.5));
        let mut on_disk = bytes.clone();
        on_disk.extend_from_slice(&torn[..torn.len() - 3]);
        std::fs::write(&path, &on_disk).unwrap();
        let mut tags = Tags::new();
        let mut f = EventFile::new(&path);
        assert_eq!(f.poll(&mut tags), Poll::Read);
        assert_eq!(tags["loss"].points(), [(0.0, 0.0), (1.0, 0.5), (2.0, 1.0)]);
        assert_eq!(f.pending, torn.len() as u64 - 3, "the torn record waits");
        assert_eq!(f.poll(&mut tags), Poll::Idle);
        // The writer finishes the record, then writes one with a bad checksum and a good one.
        on_disk.extend_from_slice(&torn[torn.len() - 3..]);
        let mut bad = Vec::new();
        push_record(&mut bad, &scalar_event(4, "loss", 9.0));
        let n = bad.len();
        bad[n - 5] ^= 1;
        on_disk.extend_from_slice(&bad);
        push_record(&mut on_disk, &scalar_event(5, "loss", 2.5));
        push_record(&mut on_disk, b"\xff\xff not an event");
        std::fs::write(&path, &on_disk).unwrap();
        assert_eq!(f.poll(&mut tags), Poll::Read);
        assert_eq!(tags["loss"].count(), 5);
        assert_eq!(tags["loss"].last(), Some((5.0, 2.5)));
        assert_eq!((f.damage.bad_checksums, f.damage.undecodable), (1, 1));
        assert_eq!(f.pending, 0);
        // Garbage where a length should be: the rest is not read, and it is said where.
        let at = on_disk.len() as u64;
        on_disk.extend_from_slice(&[0xAB; 40]);
        std::fs::write(&path, &on_disk).unwrap();
        assert_eq!(f.poll(&mut tags), Poll::Idle);
        assert_eq!(f.damage.unframed_at, Some(at));
        std::fs::write(&path, &bytes[..10]).unwrap();
        assert_eq!(f.poll(&mut tags), Poll::Rewritten);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn reading_in_two_pieces_is_reading_at_once() {
        let mut bytes = Vec::new();
        for step in 0..20 {
            push_record(&mut bytes, &scalar_event(step, "r", step as f32));
        }
        let (mut all, mut d) = (Tags::new(), Damage::default());
        let whole = ingest(&bytes, &mut all, &mut d);
        assert_eq!((whole.consumed, whole.events), (bytes.len(), 20));
        for cut in [0, 1, 11, 12, 50, bytes.len() - 1] {
            let (mut parts, mut d) = (Tags::new(), Damage::default());
            let first = ingest(&bytes[..cut], &mut parts, &mut d);
            ingest(&bytes[first.consumed..], &mut parts, &mut d);
            assert_eq!(parts, all, "cut at {cut}");
        }
    }
}
