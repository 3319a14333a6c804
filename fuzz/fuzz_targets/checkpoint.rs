//! The checkpoint loader `--resume` uses: bytes in, a checkpoint whose parts fit each other
//! and its run, or a refusal. None may panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rltui::train::checkpoint::Checkpoint;

fuzz_target!(|data: &[u8]| {
    let _ = Checkpoint::decode(data, std::path::Path::new("fuzz/checkpoint.json"));
});
