//! Numbers, rates and durations as a person reads them on a narrow screen: `300k`, `13.5M`,
//! `2:05`. A leaf: every layer may use it, it uses nothing of the crate.

/// A count abbreviated to at most five characters: `812`, `12.3k`, `300k`, `1.5M`.
pub fn count(n: u64) -> String {
    if n < 10_000 {
        return n.to_string();
    }
    let mut x = n as f64;
    for unit in ["k", "M", "G", "T", "P", "E"] {
        x /= 1e3;
        if x < 9.995 {
            return trim(format!("{x:.2}{unit}"));
        }
        if x < 99.95 {
            return trim(format!("{x:.1}{unit}"));
        }
        if x < 999.5 {
            return format!("{x:.0}{unit}");
        }
    }
    format!("{x:.0}E")
}

/// A rate (or any non-negative magnitude) in at most five characters: `0.25`, `4.0`, `812`,
/// `9.5k`, `13.5M`.
pub fn rate(x: f64) -> String {
    if !x.is_finite() || x <= 0.0 {
        return "0".into();
    }
    match x {
        x if x < 10.0 => trim(format!("{x:.2}")),
        x if x < 100.0 => trim(format!("{x:.1}")),
        x if x < 1e3 => format!("{x:.0}"),
        x if x < 1e4 => trim(format!("{:.1}k", x / 1e3)),
        x if x < 1e6 => format!("{:.0}k", x / 1e3),
        x if x < 1e7 => trim(format!("{:.2}M", x / 1e6)),
        x if x < 1e9 => trim(format!("{:.1}M", x / 1e6)),
        x => trim(format!("{:.1}G", x / 1e9)),
    }
}

/// A signed value in at most seven characters: `-143.2`, `0.982`, `-1.2e6`.
pub fn value(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else if a >= 1000.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

/// A size in bytes: `812 B`, `4.0 MiB`, `1.0 TiB`.
pub fn bytes(n: u64) -> String {
    let mut x = n as f64;
    for unit in ["B", "KiB", "MiB", "GiB", "TiB", "PiB"] {
        if x < 1024.0 || unit == "PiB" {
            return if unit == "B" {
                format!("{n} B")
            } else {
                format!("{x:.1} {unit}")
            };
        }
        x /= 1024.0;
    }
    format!("{n} B")
}

/// Seconds as `0.4 s`, `12 s`, `2:05`, `1:02:05`.
pub fn duration(secs: f64) -> String {
    if !secs.is_finite() || secs < 0.0 {
        return "-".into();
    }
    if secs < 10.0 {
        return format!("{secs:.1} s");
    }
    let s = secs.round() as u64;
    match s {
        0..=59 => format!("{s} s"),
        60..=3599 => format!("{}:{:02}", s / 60, s % 60),
        _ => format!("{}:{:02}:{:02}", s / 3600, (s / 60) % 60, s % 60),
    }
}

/// The tables' form of a rate (one decimal kept, for columns): `123.5M`, `1.2k`, `812`.
pub fn human(x: f64) -> String {
    match x {
        x if x >= 1e9 => format!("{:.2}G", x / 1e9),
        x if x >= 1e6 => format!("{:.1}M", x / 1e6),
        x if x >= 1e3 => format!("{:.1}k", x / 1e3),
        x => format!("{x:.0}"),
    }
}

/// A number short enough for a label: `-143.2`, `1.2e6`.
pub fn short(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 1.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.3}")
    }
}

/// `text` in at most `width` characters, shortened in the middle (`/home/…/runs/sweep`) so
/// that both its start and its end, the parts a person tells paths apart by, stay in view.
pub fn middle(text: &str, width: usize) -> String {
    let n = text.chars().count();
    if n <= width {
        return text.to_string();
    }
    if width == 0 {
        return String::new();
    }
    let keep = width - 1;
    let tail = keep.div_ceil(2);
    let head = keep - tail;
    let start: String = text.chars().take(head).collect();
    let end: String = text.chars().skip(n - tail).collect();
    format!("{start}…{end}")
}

/// `12.0k` → `12k`, `1.50M` → `1.5M`: no trailing zeros after the point.
fn trim(s: String) -> String {
    let split = s.find(|c: char| c.is_ascii_alphabetic()).unwrap_or(s.len());
    let (num, unit) = s.split_at(split);
    if !num.contains('.') {
        return s;
    }
    let num = num.trim_end_matches('0').trim_end_matches('.');
    format!("{num}{unit}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_fit_in_five_characters() {
        assert_eq!(count(812), "812");
        assert_eq!(count(6000), "6000");
        assert_eq!(count(12_345), "12.3k");
        assert_eq!(count(30_000), "30k");
        assert_eq!(count(300_000), "300k");
        assert_eq!(count(1_500_000), "1.5M");
        assert_eq!(count(13_500_000), "13.5M");
        for n in [0, 9_999, 10_000, 99_999, 999_999, 12_345_678, u64::MAX / 3] {
            assert!(count(n).len() <= 5, "{n}: {}", count(n));
        }
    }

    #[test]
    fn middle_keeps_both_ends() {
        assert_eq!(middle("/a/b", 10), "/a/b");
        assert_eq!(middle("/home/person/work/runs/sweep", 12), "/home…/sweep");
        assert_eq!(
            middle("/home/person/work/runs/sweep", 12).chars().count(),
            12
        );
        assert_eq!(middle("abc", 1), "…");
        assert_eq!(middle("abc", 0), "");
    }

    #[test]
    fn rates_values_and_durations() {
        assert_eq!(rate(0.25), "0.25");
        assert_eq!(rate(4.0), "4");
        assert_eq!(rate(73_000.0), "73k");
        assert_eq!(rate(9.5e6), "9.5M");
        assert_eq!(rate(13.5e6), "13.5M");
        assert_eq!(value(-143.24), "-143.2");
        assert_eq!(value(0.9823), "0.982");
        assert_eq!(value(-69.61), "-69.6");
        assert_eq!(duration(0.44), "0.4 s");
        assert_eq!(duration(125.0), "2:05");
        assert_eq!(duration(3725.0), "1:02:05");
    }
}
