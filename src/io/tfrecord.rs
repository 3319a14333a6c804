//! TFRecord framing, the container of TensorBoard's event files: each record is its length
//! (u64, little-endian), a masked CRC-32C of those 8 bytes, the data, and a masked CRC-32C of
//! the data. Written here against TensorFlow's published format (`record_writer.cc`) rather
//! than through a protobuf stack: the framing is 40 lines, and the reader must say what it
//! skipped in a file another program is still writing, which a generic reader does not.

/// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78): the CPU's instruction where it has
/// one (SSE 4.2: eight bytes a step, so a metrics row's event costs tens of instructions, not
/// a thousand), else a table.
pub fn crc32c(data: &[u8]) -> u32 {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("sse4.2") {
            // SAFETY: the CPU has SSE 4.2, checked just above.
            return unsafe { crc32c_sse42(data) };
        }
    }
    crc32c_table(data)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "sse4.2")]
unsafe fn crc32c_sse42(data: &[u8]) -> u32 {
    use std::arch::x86_64::{_mm_crc32_u8, _mm_crc32_u64};
    let mut crc = !0u64;
    let mut chunks = data.chunks_exact(8);
    for c in &mut chunks {
        crc = _mm_crc32_u64(crc, u64::from_le_bytes(c.try_into().expect("8 bytes")));
    }
    let mut crc = crc as u32;
    for &b in chunks.remainder() {
        crc = _mm_crc32_u8(crc, b);
    }
    !crc
}

fn crc32c_table(data: &[u8]) -> u32 {
    const TABLE: [u32; 256] = {
        let mut table = [0u32; 256];
        let mut i = 0;
        while i < 256 {
            let mut c = i as u32;
            let mut k = 0;
            while k < 8 {
                c = if c & 1 != 0 {
                    (c >> 1) ^ 0x82F6_3B78
                } else {
                    c >> 1
                };
                k += 1;
            }
            table[i] = c;
            i += 1;
        }
        table
    };
    let mut crc = !0u32;
    for &b in data {
        crc = TABLE[((crc ^ u32::from(b)) & 0xff) as usize] ^ (crc >> 8);
    }
    !crc
}

/// TensorFlow's mask over a CRC, so a CRC of data holding CRCs stays strong.
pub fn masked_crc(data: &[u8]) -> u32 {
    let crc = crc32c(data);
    (crc.rotate_right(15)).wrapping_add(0xa282_ead8)
}

/// Appends one record holding `data` to `out`.
pub fn push_record(out: &mut Vec<u8>, data: &[u8]) {
    let len = (data.len() as u64).to_le_bytes();
    out.extend_from_slice(&len);
    out.extend_from_slice(&masked_crc(&len).to_le_bytes());
    out.extend_from_slice(data);
    out.extend_from_slice(&masked_crc(data).to_le_bytes());
}

/// Frames the data that `buf` holds from `start + 12` on as one record in place: `start`
/// must be where 12 bytes were left for the length and its checksum. Saves the copy of the
/// data [`push_record`] makes.
pub fn frame_in_place(buf: &mut Vec<u8>, start: usize) {
    let len = ((buf.len() - start - 12) as u64).to_le_bytes();
    buf[start..start + 8].copy_from_slice(&len);
    buf[start + 8..start + 12].copy_from_slice(&masked_crc(&len).to_le_bytes());
    let crc = masked_crc(&buf[start + 12..]);
    buf.extend_from_slice(&crc.to_le_bytes());
}

/// What reading a file's records met besides whole records.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Skipped {
    /// Records whose data failed its checksum (dropped; reading went on after them).
    pub bad_checksums: usize,
    /// Bytes at the end that are not a whole record yet (a file still being written, or cut).
    pub torn_tail: usize,
    /// Where a length failed its checksum, or said more than [`MAX_RECORD`]: nothing after
    /// it can be framed, so reading stops.
    pub unframed_at: Option<usize>,
    /// The length a record at `unframed_at` claimed, where it was longer than any real one.
    pub oversized: Option<u64>,
}

/// The longest record a reader takes: TensorBoard's largest events (images, histograms) are a
/// few megabytes; a length past this is damage (or a forged file), not a record to wait for,
/// and waiting for it would hold memory the size of the claim.
pub const MAX_RECORD: u64 = 32 << 20;

/// The bytes a whole record whose 12-byte head starts `head` takes, where the head is whole,
/// its length's checksum holds and the length is one a reader takes.
pub fn record_size(head: &[u8]) -> Option<u64> {
    let len_bytes = head.get(..8)?;
    let len_crc = u32::from_le_bytes(head.get(8..12)?.try_into().ok()?);
    if masked_crc(len_bytes) != len_crc {
        return None;
    }
    let len = u64::from_le_bytes(len_bytes.try_into().ok()?);
    (len <= MAX_RECORD).then_some(len + 16)
}

/// The whole records of `bytes` from `start`, and where the next read should begin (the
/// start of a torn tail, so a growing file is read on from there).
pub fn read_records(bytes: &[u8], start: usize) -> (Vec<&[u8]>, usize, Skipped) {
    let mut records = Vec::new();
    let mut skipped = Skipped::default();
    let mut at = start.min(bytes.len());
    loop {
        let rest = &bytes[at..];
        if rest.len() < 12 {
            skipped.torn_tail = rest.len();
            break;
        }
        let len_bytes = &rest[..8];
        let len_crc = u32::from_le_bytes([rest[8], rest[9], rest[10], rest[11]]);
        if masked_crc(len_bytes) != len_crc {
            skipped.unframed_at = Some(at);
            break;
        }
        let len = u64::from_le_bytes(len_bytes.try_into().expect("8 bytes"));
        if len > MAX_RECORD {
            skipped.unframed_at = Some(at);
            skipped.oversized = Some(len);
            break;
        }
        let Some(total) = usize::try_from(len).ok().and_then(|l| l.checked_add(16)) else {
            skipped.unframed_at = Some(at);
            break;
        };
        if rest.len() < total {
            skipped.torn_tail = rest.len();
            break;
        }
        let data = &rest[12..total - 4];
        let data_crc = u32::from_le_bytes(rest[total - 4..total].try_into().expect("4 bytes"));
        if masked_crc(data) == data_crc {
            records.push(data);
        } else {
            skipped.bad_checksums += 1;
        }
        at += total;
    }
    let next = if skipped.unframed_at.is_some() {
        bytes.len()
    } else {
        bytes.len() - skipped.torn_tail
    };
    (records, next, skipped)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32c_matches_its_check_value() {
        // The standard check value of CRC-32C.
        assert_eq!(crc32c(b"123456789"), 0xE306_9283);
        assert_eq!(crc32c(b""), 0);
        let long: Vec<u8> = (0..1000u32).map(|i| (i * 7 + 3) as u8).collect();
        for n in [1, 7, 8, 9, 63, 1000] {
            assert_eq!(crc32c(&long[..n]), crc32c_table(&long[..n]), "{n} bytes");
        }
    }

    #[test]
    fn records_read_back_and_a_torn_or_damaged_one_is_reported() {
        let mut file = Vec::new();
        push_record(&mut file, b"first");
        push_record(&mut file, b"");
        push_record(&mut file, b"third record");
        let (records, next, skipped) = read_records(&file, 0);
        assert_eq!(records, [&b"first"[..], b"", b"third record"]);
        let mut in_place = vec![0u8; 12];
        in_place.extend_from_slice(b"first");
        frame_in_place(&mut in_place, 0);
        assert_eq!(in_place[..], file[..in_place.len()]);
        assert_eq!((next, skipped), (file.len(), Skipped::default()));
        // A record cut mid-way: the whole ones, and the next read starts at the cut one.
        let cut = &file[..file.len() - 3];
        let (records, next, skipped) = read_records(cut, 0);
        assert_eq!(records.len(), 2);
        assert_eq!(skipped.torn_tail, 12 + 12 + 4 - 3);
        assert_eq!(next, cut.len() - skipped.torn_tail);
        let (records, _, _) = read_records(&file, next);
        assert_eq!(records, [&b"third record"[..]]);
        // A flipped data byte: that record is dropped and counted, the rest read.
        let mut bad = file.clone();
        bad[12] ^= 1;
        let (records, _, skipped) = read_records(&bad, 0);
        assert_eq!(records.len(), 2);
        assert_eq!(skipped.bad_checksums, 1);
        // A flipped length byte: nothing after it can be framed.
        let mut bad = file.clone();
        bad[0] ^= 1;
        let (records, next, skipped) = read_records(&bad, 0);
        assert!(records.is_empty());
        assert_eq!((skipped.unframed_at, next), (Some(0), bad.len()));
    }
}
