//! Every input a fuzzer (`fuzz/`, see the README) made panic, hang or allocate without bound,
//! fed again to the loader it broke, in the same framing as its fuzz target. Each must now be
//! refused (or read) quietly. Add a file under `tests/fixtures/fuzz/<target>/` for each new
//! finding.

use std::path::Path;

use rltui::config::{Overrides, Source, load};
use rltui::io::table_file::{Format, decode};
use rltui::train::checkpoint::Checkpoint;

fn inputs(target: &str) -> Vec<(String, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/fuzz")
        .join(target);
    let mut all: Vec<(String, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().to_string(),
                std::fs::read(&p).unwrap(),
            )
        })
        .filter(|(name, _)| !name.starts_with('.'))
        .collect();
    all.sort();
    all
}

#[test]
fn config_inputs_that_broke_the_loader_are_refused() {
    for (name, data) in inputs("config") {
        let Ok(text) = std::str::from_utf8(&data) else {
            continue;
        };
        let (sets, file) = text.split_once("\n\n").unwrap_or(("", text));
        let overrides = Overrides {
            sets: sets.lines().map(str::to_string).collect(),
            ..Default::default()
        };
        let loaded = load(
            Source::Text {
                text: file,
                origin: "fuzz",
            },
            &overrides,
        );
        if let Err(e) = loaded {
            let e = e.to_string();
            assert!(!e.is_empty() && !e.contains('\n'), "{name}: {e}");
        }
    }
}

#[test]
fn table_inputs_that_broke_the_readers_are_refused() {
    for (name, data) in inputs("table") {
        let Some((&pick, bytes)) = data.split_first() else {
            continue;
        };
        let format = [Format::Npy, Format::Csv, Format::Json][pick as usize % 3];
        assert!(decode(bytes, format).is_err(), "{name} was read");
    }
}

#[test]
fn checkpoint_inputs_that_broke_the_loader_are_refused() {
    for (name, data) in inputs("checkpoint") {
        let read = Checkpoint::decode(&data, Path::new("checkpoint.json"));
        assert!(read.is_err(), "{name} was read");
    }
}

/// The event-file reader `rltui watch` uses, in its fuzz target's framing (a form byte, two
/// bytes of where to cut, the file); this folder also keeps hand-made edge cases (a length
/// with a good checksum claiming 2^60 bytes, a tensor shape nesting a bad length).
#[test]
fn event_file_inputs_are_read_quietly_and_alike_in_two_pieces() {
    use rltui::io::tfrecord::push_record;
    use rltui::watch::event_log::{Damage, ingest};
    use rltui::watch::series::Tags;
    for (name, data) in inputs("event_file") {
        let Some((&[form, c0, c1], rest)) = data.split_first_chunk::<3>() else {
            continue;
        };
        let file = if form % 2 == 0 {
            rest.to_vec()
        } else {
            let mut out = Vec::new();
            for record in rest.split(|&b| b == 0xFF) {
                push_record(&mut out, record);
            }
            out
        };
        let cut = usize::from(u16::from_le_bytes([c0, c1])) % (file.len() + 1);
        let (mut whole, mut dw) = (Tags::new(), Damage::default());
        let all = ingest(&file, &mut whole, &mut dw);
        assert!(all.consumed <= file.len(), "{name}");
        let (mut parts, mut dp) = (Tags::new(), Damage::default());
        let first = ingest(&file[..cut], &mut parts, &mut dp);
        if dp.unframed_at.is_none() {
            ingest(&file[first.consumed..], &mut parts, &mut dp);
        }
        assert_eq!(whole.len(), parts.len(), "{name}");
        assert_eq!(dw.bad_checksums, dp.bad_checksums, "{name}");
    }
}
