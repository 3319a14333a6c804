//! The float columns of `metrics.csv`, written as fast as the rows arrive.
//!
//! Why: a short run writes a row per episode, and formatting its nine floats was most of what
//! an episode cost besides its steps. Most cells repeat the row before (alpha, a floored
//! epsilon), the cell before (a one-episode row's return, lowest and highest return, and on
//! CartPole its length) or hold whole numbers (CartPole's returns, every success rate of a
//! one-episode row); all are written without the shortest-float search, as the same text.

/// Whole numbers below this are written as an integer and `.0`, which is what the shortest
/// form is for them (from 1e16 it switches to exponent form).
const WHOLE_LIMIT: f64 = 1e15;

/// Per column, the last value written and its text.
#[derive(Default)]
pub struct FloatCells {
    last: Vec<(u64, String)>,
    floats: zmij::Buffer,
}

impl FloatCells {
    /// Appends column `col`'s text for `v` to `line`: the shortest text that reads back as `v`.
    pub fn push(&mut self, line: &mut String, col: usize, v: f64) {
        if self.last.len() <= col {
            self.last
                .resize_with(col + 1, || (f64::NAN.to_bits() ^ 1, String::new()));
        }
        if col > 0 && self.last[col - 1].0 == v.to_bits() && self.last[col].0 != v.to_bits() {
            // The cell before holds the same value: its text, without formatting again.
            let (before, this) = self.last.split_at_mut(col);
            let (bits, text) = &mut this[0];
            *bits = v.to_bits();
            text.clone_from(&before[col - 1].1);
        }
        let (bits, text) = &mut self.last[col];
        if *bits != v.to_bits() {
            *bits = v.to_bits();
            text.clear();
            let whole = v as i64;
            // `v as i64` is 0 for NaN and saturates for huge values; neither reads back as v.
            // -0.0 must keep its sign.
            if whole as f64 == v && v.abs() < WHOLE_LIMIT && !(v == 0.0 && v.is_sign_negative()) {
                text.push_str(itoa::Buffer::new().format(whole));
                text.push_str(".0");
            } else {
                text.push_str(self.floats.format(v));
            }
        }
        line.push_str(text);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_the_shortest_float_form_whatever_came_before() {
        let mut cells = FloatCells::default();
        let mut values = vec![
            0.0,
            -0.0,
            1.0,
            -5.0,
            500.0,
            -200.0,
            0.5,
            0.01,
            1e15 - 1.0,
            1e15,
            -1e15,
            1e16,
            9007199254740993.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            123456789.0,
            -0.1,
        ];
        let mut x = 0.3f64;
        for _ in 0..500 {
            x = (x * 3.7 + 0.11) % 7.0;
            values.push((x * 1000.0).round() - 3000.0);
            values.push(x);
        }
        for (i, &v) in values.iter().chain(values.iter().rev()).enumerate() {
            for col in [0, 1, 3] {
                let mut line = String::new();
                cells.push(&mut line, col, v);
                let want = zmij::Buffer::new().format(v).to_string();
                assert_eq!(line, want, "value {v:?} at {i}");
            }
        }
    }
}
