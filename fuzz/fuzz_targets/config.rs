//! The TOML config loader with `--set` overrides: the input's lines up to the first blank one
//! are `key=value` overrides, the rest is the file. Any input may be refused, none may panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rltui::config::{Overrides, Source, load};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (sets, file) = text.split_once("\n\n").unwrap_or(("", text));
    let overrides = Overrides {
        sets: sets.lines().map(str::to_string).collect(),
        ..Default::default()
    };
    let _ = load(Source::Text { text: file, origin: "fuzz" }, &overrides);
});
