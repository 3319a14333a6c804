//! Gymnasium's `utils.colorize`, so ANSI frames match the Python ones character for character.

/// Gymnasium's colour numbers (`gray` 30 .. `crimson` 38).
#[derive(Clone, Copy)]
pub enum Color {
    Red = 31,
    Green = 32,
    Yellow = 33,
    Blue = 34,
    Magenta = 35,
}

pub fn colorize(text: &str, color: Color, bold: bool, highlight: bool) -> String {
    let mut num = color as u8;
    if highlight {
        num += 10;
    }
    let attrs = if bold {
        format!("{num};1")
    } else {
        num.to_string()
    };
    format!("\x1b[{attrs}m{text}\x1b[0m")
}
