//! The TensorBoard event-file reader `rltui watch` follows other programs' logs with: any
//! bytes may be damage (counted) but none may panic, hang or allocate without bound; and
//! reading a file in two pieces (a writer caught mid-record) gives what reading it whole
//! gives.
//!
//! The first byte chooses the form: even, the rest is the file as it is (the framing and its
//! checksums fuzzed); odd, the rest is split at each 0xFF byte into records that are framed
//! with good checksums (so the event decoder behind the checksums is fuzzed too). The next
//! two bytes choose where the file is cut.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rltui::io::tfrecord::push_record;
use rltui::watch::event_log::{Damage, ingest};
use rltui::watch::series::Tags;

fn bits(tags: &Tags) -> Vec<(String, Vec<(u64, u64)>)> {
    tags.iter()
        .map(|(t, s)| {
            let p = s.points().iter().map(|p| (p.0.to_bits(), p.1.to_bits())).collect();
            (t.clone(), p)
        })
        .collect()
}

fuzz_target!(|data: &[u8]| {
    let Some((&[form, c0, c1], rest)) = data.split_first_chunk::<3>() else {
        return;
    };
    let framed;
    let file = if form % 2 == 0 {
        rest
    } else {
        let mut out = Vec::new();
        for record in rest.split(|&b| b == 0xFF) {
            push_record(&mut out, record);
        }
        framed = out;
        &framed[..]
    };
    let cut = usize::from(u16::from_le_bytes([c0, c1])) % (file.len() + 1);
    let (mut whole, mut dw) = (Tags::new(), Damage::default());
    let all = ingest(file, &mut whole, &mut dw);
    assert!(all.consumed <= file.len());
    let (mut parts, mut dp) = (Tags::new(), Damage::default());
    let first = ingest(&file[..cut], &mut parts, &mut dp);
    assert!(first.consumed <= cut);
    if dp.unframed_at.is_none() {
        // As the follower does: the rest from the first whole record's end.
        ingest(&file[first.consumed..], &mut parts, &mut dp);
    }
    assert_eq!(bits(&whole), bits(&parts));
    assert_eq!(dw.bad_checksums, dp.bad_checksums);
    assert_eq!(dw.undecodable, dp.undecodable);
});
