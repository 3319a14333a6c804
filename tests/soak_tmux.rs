//! The screen left running under a stream of random keys, resizes, pause storms, parameters
//! pushed to their limits and repeated saves, the way a long session treats it. It must not
//! crash, its memory must stay flat, and the run folder must be whole at the end.
//!
//! `RLTUI_SOAK_SECS` sets the length (CI runs the default minute; the README gives the
//! ten-minute figures); `RLTUI_SOAK_SEED` replays one stream. Skipped where tmux is missing.

mod common;

use std::time::{Duration, Instant};

use common::tmux::{alternate_on, screen, start, tmux, wait_for};

/// xorshift64*: the stream is reproducible from the seed the test prints.
struct Stream(u64);

impl Stream {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

/// Resident memory of `pid` in KiB.
fn rss_kib(pid: &str) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status
        .lines()
        .find(|l| l.starts_with("VmRSS:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

/// Every key the screen takes except the two that leave (`q` and Esc).
const KEYS: &[&str] = &[
    "Space", "n", "Up", "Down", "Left", "Right", "-", "+", "=", "s", "e", "r", "[", "]", "Tab",
    "a", "b", ",", ".", "?", "h", "0", "5", "x", "BSpace",
];

#[test]
fn the_screen_survives_a_long_stream_of_random_input() {
    if common::tmux::missing() {
        return;
    }
    let secs: u64 = std::env::var("RLTUI_SOAK_SECS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(60);
    let seed: u64 = std::env::var("RLTUI_SOAK_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .unwrap()
                .as_nanos() as u64
                | 1
        });
    println!("soak: {secs} s, RLTUI_SOAK_SEED={seed}");
    let run = common::temp_dir("soak").join("run");
    let s = start(
        format!("rltui-soak-{}", std::process::id()),
        &format!(
            "--preset mountaincar_q --episodes 2000000000 --out {}",
            run.display()
        ),
    );
    wait_for(&s, "RUNNING", 30);
    let pid = String::from_utf8(
        std::process::Command::new("pgrep")
            .args([
                "-f",
                &format!("^{} .*--out {}", env!("CARGO_BIN_EXE_rltui"), run.display()),
            ])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap()
    .trim()
    .to_string();
    assert!(
        !pid.is_empty() && !pid.contains('\n'),
        "one rltui process: {pid:?}"
    );

    let mut rng = Stream(seed);
    let send = |keys: &[&str]| {
        let mut args = vec!["send-keys", "-t", &s.0];
        args.extend_from_slice(keys);
        tmux(&args);
    };
    let began = Instant::now();
    let mut samples: Vec<(f64, u64)> = Vec::new();
    let mut last_sample = Instant::now() - Duration::from_secs(1);
    let (mut keys_sent, mut resizes, mut storms, mut saves, mut limits) = (0, 0, 0, 0, 0);
    while began.elapsed() < Duration::from_secs(secs) {
        match rng.below(100) {
            0..=59 => {
                send(&[KEYS[rng.below(KEYS.len() as u64) as usize]]);
                keys_sent += 1;
            }
            60..=69 => {
                let (w, h) = (20 + rng.below(220), 5 + rng.below(70));
                tmux(&[
                    "resize-window",
                    "-t",
                    &s.0,
                    "-x",
                    &w.to_string(),
                    "-y",
                    &h.to_string(),
                ]);
                resizes += 1;
            }
            70..=77 => {
                send(&["Space"; 25]);
                storms += 1;
                keys_sent += 25;
            }
            78..=85 => {
                // A parameter held at one end: far past its limit, either way.
                let row = ["Up", "Down"][rng.below(2) as usize];
                let way = ["Right", "Left"][rng.below(2) as usize];
                send(&[row; 3]);
                send(&[way; 40]);
                limits += 1;
                keys_sent += 43;
            }
            86..=91 => {
                send(&["s"; 5]);
                saves += 5;
                keys_sent += 5;
            }
            _ => {
                // A typed value, half of them nonsense.
                let value = ["0.5", "2", "abc", "-1", "0.05", "1e9"][rng.below(6) as usize];
                send(&["Enter"]);
                send(&["-l", value]);
                send(&["Enter"]);
                keys_sent += 3;
            }
        }
        std::thread::sleep(Duration::from_millis(5 + rng.below(40)));
        if last_sample.elapsed() >= Duration::from_secs(1) {
            let rss = rss_kib(&pid).unwrap_or_else(|| {
                panic!(
                    "rltui is gone after {:.0} s (seed {seed}):\n{}",
                    began.elapsed().as_secs_f64(),
                    screen(&s)
                )
            });
            samples.push((began.elapsed().as_secs_f64(), rss));
            last_sample = Instant::now();
        }
    }
    // Back to a known state: a normal size, unpaused or not, then leave.
    tmux(&["resize-window", "-t", &s.0, "-x", "110", "-y", "32"]);
    std::thread::sleep(Duration::from_millis(500));
    send(&["Escape"]);
    std::thread::sleep(Duration::from_millis(300));
    if !screen(&s).contains("EXIT=") {
        send(&["q"]);
    }
    let text = wait_for(&s, "EXIT=", 60);
    assert!(text.contains("EXIT=0"), "{text}");
    assert!(!alternate_on(&s), "the terminal was not given back");

    let warm: Vec<u64> = samples
        .iter()
        .filter(|(t, _)| *t >= 5.0)
        .map(|(_, r)| *r)
        .collect();
    let (first, peak, last) = (
        *warm.first().expect("samples after warm-up"),
        *warm.iter().max().unwrap(),
        *warm.last().unwrap(),
    );
    println!(
        "soak: {keys_sent} keys, {resizes} resizes, {storms} pause storms, {limits} runs to a \
         limit, {saves} saves; RSS (KiB) after 5 s {first}, peak {peak}, end {last}"
    );
    assert!(
        peak <= first + 32 * 1024 && last <= first + 16 * 1024,
        "memory grew: {first} -> peak {peak}, end {last} KiB"
    );

    // The run folder: whole files, a summary, a table numpy can read, a checkpoint to go on.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["stopped"], "quit");
    for file in ["metrics.csv", "events.csv"] {
        let text = std::fs::read_to_string(run.join(file)).unwrap();
        assert!(text.ends_with('\n'), "{file} ends mid-line");
        let fields = text.lines().next().unwrap().split(',').count();
        for l in text.lines().filter(|l| !l.contains('"')) {
            assert_eq!(l.split(',').count(), fields, "{file}: torn row {l:?}");
        }
    }
    let t = rltui::io::table_file::read(&run.join("qtable.npy")).unwrap();
    assert_eq!(t.shape, vec![20, 20, 3]);
    assert!(t.values.iter().all(|v| v.is_finite()));
    rltui::train::checkpoint::Checkpoint::load(&run).expect("a checkpoint to resume from");
}
