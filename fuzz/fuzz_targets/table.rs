//! The Q-table readers (`.npy`, `.csv`, `.json`): the first byte picks the format, the rest
//! is the file. Any input may be refused, none may panic or ask for unbounded memory.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rltui::io::table_file::{Format, decode};

fuzz_target!(|data: &[u8]| {
    let Some((&pick, bytes)) = data.split_first() else {
        return;
    };
    let format = match pick % 3 {
        0 => Format::Npy,
        1 => Format::Csv,
        _ => Format::Json,
    };
    let _ = decode(bytes, format);
});
