//! `rltui watch` against hostile logs (issue 32): an event file whose record claims a terabyte
//! (its length's checksum valid) is damage, said, and never read into memory; a folder of
//! 20,000 event files is taken in linearly and keys are answered; a monitor.csv line over 4 MiB
//! is skipped and said, and the rows after it come; a NaN length is a skipped row, not a NaN
//! step; the title's step is the largest read; tag names that would turn the terminal's text
//! around are made harmless. Read as the screen reads them, and the screen itself in tmux.

mod common;

use std::path::{Path, PathBuf};

use common::temp_dir;
use common::tmux::{start_sized, tmux, wait_for};
use rltui::io::tf_event::{Event, Value, encode};
use rltui::io::tfrecord::{masked_crc, push_record};
use rltui::watch::{LogWatch, STALE_AFTER};

fn event(step: i64, values: Vec<(String, Value)>) -> Vec<u8> {
    encode(&Event {
        wall_time: 1.0e9 + step as f64,
        step,
        file_version: None,
        values,
    })
}

/// An event file's bytes: its version record, then one scalar a step.
fn event_file(points: &[(i64, &str, f64)]) -> Vec<u8> {
    let mut out = Vec::new();
    push_record(
        &mut out,
        &encode(&Event {
            wall_time: 1.0e9,
            step: 0,
            file_version: Some("brain.Event:2".into()),
            values: vec![],
        }),
    );
    for (step, tag, v) in points {
        push_record(
            &mut out,
            &event(*step, vec![(tag.to_string(), Value::Scalar(*v))]),
        );
    }
    out
}

fn read_all(root: &Path) -> LogWatch {
    let mut w = LogWatch::new(&[root.to_path_buf()], STALE_AFTER);
    for _ in 0..50 {
        w.poll();
        if w.reading == 0 {
            break;
        }
    }
    w
}

/// A record head claiming `len` bytes, its length checksum valid.
fn forged_head(len: u64) -> Vec<u8> {
    let mut head = len.to_le_bytes().to_vec();
    head.extend_from_slice(&masked_crc(&len.to_le_bytes()).to_le_bytes());
    head
}

fn forged_run(dir: &Path) -> PathBuf {
    let run = dir.join("forged");
    std::fs::create_dir_all(&run).unwrap();
    let path = run.join("events.out.tfevents.1.host");
    let mut bytes = event_file(&[(1, "charts/episodic_return", 5.0)]);
    bytes.extend_from_slice(&forged_head(1 << 40));
    std::fs::write(&path, &bytes).unwrap();
    // Sparse: 200 MB that cost no disk.
    let f = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
    f.set_len(200 << 20).unwrap();
    run
}

#[test]
fn a_record_claiming_a_terabyte_is_damage_said_and_never_read() {
    let dir = temp_dir("hostile-forged");
    let run = forged_run(&dir);
    let mut w = read_all(&run);
    let r = &w.runs[0];
    assert_eq!(r.tags["charts/episodic_return"].count(), 1);
    let said = r.skipped(false).expect("the damage is said");
    assert!(said.contains("longer than any real one"), "{said}");
    // Growing, the file is not read again past the damage.
    let f = std::fs::OpenOptions::new()
        .append(true)
        .open(run.join("events.out.tfevents.1.host"))
        .unwrap();
    use std::io::Write;
    (&f).write_all(&[0u8; 100]).unwrap();
    w.poll();
    assert_eq!(w.reading, 0);

    if common::tmux::missing() {
        return;
    }
    let s = start_sized(
        format!("rltui-forged-{}", std::process::id()),
        "",
        &format!("watch {}", run.display()),
        (120, 30),
    );
    wait_for(&s, "longer than any real one", 30);
    std::thread::sleep(std::time::Duration::from_secs(2));
    // Still there, and answering.
    tmux(&["send-keys", "-t", &s.0, "q"]);
    let end = wait_for(&s, "EXIT=", 20);
    assert!(end.contains("EXIT=0"), "{end}");
}

#[test]
fn twenty_thousand_event_files_are_taken_in_and_keys_answered() {
    let dir = temp_dir("hostile-many");
    let run = dir.join("many");
    std::fs::create_dir_all(&run).unwrap();
    let bytes = event_file(&[(1, "charts/episodic_return", 1.0)]);
    for i in 0..20_000 {
        std::fs::write(run.join(format!("events.out.tfevents.{i:05}.host")), &bytes).unwrap();
    }
    let w = read_all(&dir);
    assert_eq!(w.runs.len(), 1);
    if common::tmux::missing() {
        return;
    }
    let s = start_sized(
        format!("rltui-many-{}", std::process::id()),
        "",
        &format!("watch {}", dir.display()),
        (120, 30),
    );
    wait_for(&s, "many", 60);
    tmux(&["send-keys", "-t", &s.0, "."]);
    // Answered within seconds (it took up to 13.5 s when each file was compared with each).
    wait_for(&s, "smoothing 0.7", 5);
    tmux(&["send-keys", "-t", &s.0, "q"]);
    let end = wait_for(&s, "EXIT=", 30);
    assert!(end.contains("EXIT=0"), "{end}");
}

#[test]
fn a_monitor_line_over_4_mib_and_a_nan_length_are_skipped_and_said() {
    let dir = temp_dir("hostile-monitor");
    let run = dir.join("sb3");
    std::fs::create_dir_all(&run).unwrap();
    let mut text = String::from("#{\"t_start\": 1.0, \"env_id\": \"CartPole-v1\"}\nr,l,t\n");
    text.push_str("10.0,10,0.1\n");
    text.push_str(&"9".repeat(5 << 20));
    text.push('\n');
    text.push_str("20.0,nan,0.2\n30.0,30,0.3\n");
    std::fs::write(run.join("monitor.csv"), text).unwrap();
    let w = read_all(&dir);
    let r = &w.runs[0];
    let points = r.tags["episode/return"].points();
    assert_eq!(
        points,
        [(10.0, 10.0), (40.0, 30.0)],
        "the rows after the long line"
    );
    assert!(points.iter().all(|p| p.0.is_finite()));
    let said = r.skipped(false).expect("said");
    assert!(said.contains("1 line over 4 MiB"), "{said}");
    assert!(said.contains("1 row whose length is not a count"), "{said}");
}

#[test]
fn the_title_step_is_the_largest_read_and_hostile_names_are_harmless() {
    let dir = temp_dir("hostile-names");
    let run = dir.join("names");
    std::fs::create_dir_all(&run).unwrap();
    std::fs::write(
        run.join("events.out.tfevents.1.host"),
        event_file(&[
            (-1, "charts/episodic_return", 1.0),
            (500, "a", 2.0),
            (20, "b", 3.0),
            (7, "evil\u{202e}tag", 4.0),
            (8, "報酬/平均", 5.0),
        ]),
    )
    .unwrap();
    let w = read_all(&dir);
    let r = &w.runs[0];
    assert_eq!(r.step(), Some(500.0));
    assert!(
        r.tags.contains_key("evil\u{fffd}tag"),
        "{:?}",
        r.tags.keys()
    );
    assert!(r.tags.keys().all(|k| !k.contains('\u{202e}')));
    assert!(r.tags.contains_key("報酬/平均"));
}
