//! The scalars of a log another program writes (a TensorBoard event file, a `monitor.csv`):
//! per tag, its points in step order, bounded in memory, and TensorBoard's smoothing of them.

use std::collections::BTreeMap;

/// Points a tag keeps before it halves (every other one is dropped, and from then on every
/// other new one): a log of millions of steps costs a bounded few hundred kilobytes a tag,
/// and the curve keeps its shape. TensorBoard itself keeps a sample of 1,000.
pub const MAX_POINTS: usize = 10_000;

/// One tag's points, `(step, value)`, sorted by step (equal steps in the order read).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    points: Vec<(f64, f64)>,
    /// The newest point read, kept whether or not the thinning stored it.
    last: Option<(f64, f64)>,
    /// Every how many new points one is stored (doubles each halving).
    keep_every: u64,
    seen: u64,
    /// The largest finite step read (whatever order the steps came in, thinned or not).
    max_step: Option<f64>,
}

impl Series {
    pub fn push(&mut self, step: f64, value: f64) {
        self.keep_every = self.keep_every.max(1);
        self.seen += 1;
        self.last = Some((step, value));
        if step.is_finite() {
            self.max_step = Some(self.max_step.map_or(step, |m| m.max(step)));
        }
        if !self.seen.is_multiple_of(self.keep_every) {
            return;
        }
        match self.points.last() {
            Some(&(s, _)) if step < s => {
                // A writer that went back (a restarted run): kept in step order.
                let at = self.points.partition_point(|p| p.0 <= step);
                self.points.insert(at, (step, value));
            }
            _ => self.points.push((step, value)),
        }
        if self.points.len() >= MAX_POINTS {
            let mut i = 0;
            self.points.retain(|_| {
                i += 1;
                i % 2 == 0
            });
            self.keep_every *= 2;
        }
    }

    /// The stored points, with the newest read at the end where thinning left it out.
    pub fn points(&self) -> Vec<(f64, f64)> {
        self.view().into_owned()
    }

    /// [`Series::points`] without a copy unless the newest point must be added: what the
    /// screen draws from.
    pub fn view(&self) -> std::borrow::Cow<'_, [(f64, f64)]> {
        let stored = self.points.as_slice();
        match self.last {
            Some(last)
                if stored.last() != Some(&last) && stored.last().is_none_or(|p| p.0 <= last.0) =>
            {
                let mut out = stored.to_vec();
                out.push(last);
                std::borrow::Cow::Owned(out)
            }
            _ => std::borrow::Cow::Borrowed(stored),
        }
    }

    pub fn last(&self) -> Option<(f64, f64)> {
        self.last
    }

    /// The largest finite step read.
    pub fn max_step(&self) -> Option<f64> {
        self.max_step
    }

    /// Points read (stored or not).
    pub fn count(&self) -> u64 {
        self.seen
    }

    pub fn is_empty(&self) -> bool {
        self.seen == 0
    }
}

/// A run's tags, by name.
pub type Tags = BTreeMap<String, Series>;

/// A name another program wrote (a tag, a column), fit for the terminal: control characters
/// and the bidirectional controls (U+202E turns the rest of a line around) become U+FFFD.
pub fn displayable(name: &str) -> String {
    let hostile = |c: char| {
        c.is_control()
            || matches!(c, '\u{200e}' | '\u{200f}' | '\u{061c}')
            || ('\u{202a}'..='\u{202e}').contains(&c)
            || ('\u{2066}'..='\u{2069}').contains(&c)
    };
    if !name.chars().any(hostile) {
        return name.to_string();
    }
    name.chars()
        .map(|c| if hostile(c) { '\u{fffd}' } else { c })
        .collect()
}

/// TensorBoard's smoothing: an exponential moving average with weight `w` (0 is the raw
/// curve), debiased so the first points are not pulled toward zero; non-finite values are
/// passed through without entering the average, as TensorBoard does.
pub fn ema(ys: &[f64], w: f64) -> Vec<f64> {
    let (mut num, mut den) = (0.0, 0.0);
    ys.iter()
        .map(|&y| {
            if !y.is_finite() {
                return y;
            }
            num = num * w + (1.0 - w) * y;
            den = den * w + (1.0 - w);
            if den > 0.0 { num / den } else { y }
        })
        .collect()
}

/// Smoothing weights the `,` and `.` keys step through, as on the training screen, on to
/// TensorBoard's heavier ones for logs of thousands of points.
pub const SMOOTHING_STEPS: [f64; 13] = [
    0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.99, 0.999,
];

/// The next weight from `w`, up (`.`) or down (`,`).
pub fn step_smoothing(w: f64, up: bool) -> f64 {
    let steps = SMOOTHING_STEPS;
    if up {
        steps.iter().copied().find(|&s| s > w + 1e-9).unwrap_or(w)
    } else {
        steps
            .iter()
            .rev()
            .copied()
            .find(|&s| s < w - 1e-9)
            .unwrap_or(0.0)
    }
}

/// `points` cut to at most `n`, evenly, keeping the last.
pub fn thin(points: &[(f64, f64)], n: usize) -> Vec<(f64, f64)> {
    let step = points.len().div_ceil(n.max(1)).max(1);
    points
        .iter()
        .enumerate()
        .filter(|(i, _)| i % step == 0 || i + 1 == points.len())
        .map(|(_, p)| *p)
        .collect()
}

/// A run's return: the episode return under the names CleanRL, Stable-Baselines3, a monitor
/// file and rltui write, else any tag naming a return or a reward.
pub fn return_tag<'a>(tags: impl Iterator<Item = &'a String> + Clone) -> Option<&'a String> {
    const KNOWN: [&str; 5] = [
        "charts/episodic_return",
        "rollout/ep_rew_mean",
        "episode/return",
        "eval/mean_reward",
        "train/episode_reward",
    ];
    for k in KNOWN {
        if let Some(t) = tags.clone().find(|t| *t == k) {
            return Some(t);
        }
    }
    let lower = |t: &&String| {
        let t = t.to_ascii_lowercase();
        t.contains("return") || t.contains("reward")
    };
    tags.clone().find(lower)
}

#[cfg(test)]
mod name_tests {
    #[test]
    fn hostile_characters_are_replaced() {
        assert_eq!(super::displayable("charts/return"), "charts/return");
        assert_eq!(super::displayable("a\u{202e}b"), "a\u{fffd}b");
        assert_eq!(super::displayable("a\x1b[2Jb"), "a\u{fffd}[2Jb");
        assert_eq!(super::displayable("報酬/平均"), "報酬/平均");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_stay_in_step_order_and_bounded() {
        let mut s = Series::default();
        for i in 0..50_000 {
            s.push(i as f64, (i % 7) as f64);
        }
        let p = s.points();
        assert!(p.len() < MAX_POINTS + 1, "{}", p.len());
        assert!(p.len() > MAX_POINTS / 4);
        assert!(p.windows(2).all(|w| w[0].0 <= w[1].0));
        assert_eq!(p.last(), Some(&(49_999.0, (49_999 % 7) as f64)));
        assert_eq!(s.count(), 50_000);
        let mut back = Series::default();
        for step in [1.0, 5.0, 3.0, 5.0] {
            back.push(step, step);
        }
        assert_eq!(
            back.points(),
            [(1.0, 1.0), (3.0, 3.0), (5.0, 5.0), (5.0, 5.0)]
        );
    }

    #[test]
    fn smoothing_is_tensorboards() {
        // TensorBoard 2.x's vz_line_chart: debiased EMA; weight 0 is the raw curve.
        assert_eq!(ema(&[1.0, 2.0, 3.0], 0.0), [1.0, 2.0, 3.0]);
        let s = ema(&[10.0, 0.0], 0.6);
        assert_eq!(s[0], 10.0, "debiased: the first point is itself");
        assert!((s[1] - 0.6 * 0.4 * 10.0 / (1.0 - 0.36)).abs() < 1e-12);
        let nan = ema(&[1.0, f64::NAN, 3.0], 0.5);
        assert!(nan[1].is_nan() && (nan[2] - (0.25 + 1.5) / 0.75).abs() < 1e-12);
        assert_eq!(step_smoothing(0.6, true), 0.7);
        assert_eq!(step_smoothing(0.9, true), 0.95);
        assert_eq!(step_smoothing(0.999, true), 0.999);
        assert_eq!(step_smoothing(0.95, false), 0.9);
        assert_eq!(step_smoothing(0.0, false), 0.0);
    }

    #[test]
    fn the_return_tag_is_found_by_its_usual_names() {
        let tags =
            |names: &[&str]| -> Vec<String> { names.iter().map(|s| s.to_string()).collect() };
        let a = tags(&[
            "charts/epsilon",
            "charts/episodic_return",
            "rollout/ep_rew_mean",
        ]);
        assert_eq!(return_tag(a.iter()).unwrap(), "charts/episodic_return");
        let b = tags(&["loss", "Train/Reward"]);
        assert_eq!(return_tag(b.iter()).unwrap(), "Train/Reward");
        let c = tags(&["loss", "q"]);
        assert_eq!(return_tag(c.iter()), None);
        assert_eq!(return_tag(Vec::<String>::new().iter()), None);
    }
}
