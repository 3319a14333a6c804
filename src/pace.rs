//! How fast a watched run trains: as fast as it can (`max`), so many episodes a second, or so
//! many environment steps a second. Training is fast enough that a preset ends before a person
//! looks, so the screen stretches it; the worker only ever *waits* between steps or episodes to
//! keep the pace, so what a run learns never depends on it. Headless runs are never paced.

use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

/// The slowest pace: a few environment steps a second.
pub const MIN_STEPS_PER_S: f64 = 2.0;
/// At or below this many steps a second the screen shows the training episode itself, step by
/// step, instead of greedy replays.
pub const WATCH_STEPS_PER_S: f64 = 40.0;
/// Faster than this many steps a second a pace is kept per episode.
const STEP_CEILING: f64 = 1024.0;
/// Faster than this many episodes a second a pace is `max`.
const EPISODE_CEILING: f64 = 1e6;
/// One key press changes the pace by this factor.
pub const FACTOR: f64 = 4.0;
/// The default pace stretches a run's budget to about this long.
pub const DEFAULT_SECONDS: f64 = 30.0;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pace {
    /// No pacing at all.
    Max,
    EpisodesPerS(f64),
    StepsPerS(f64),
}

impl Pace {
    /// The pace that stretches a budget of `episodes` (or `steps`) to about 30 seconds.
    pub fn for_budget(episodes: Option<u64>, steps: Option<u64>) -> Pace {
        match (episodes, steps) {
            (Some(e), _) if e > 0 => Pace::EpisodesPerS(e as f64 / DEFAULT_SECONDS),
            (None, Some(s)) if s > 0 => {
                Pace::StepsPerS((s as f64 / DEFAULT_SECONDS).max(MIN_STEPS_PER_S))
            }
            _ => Pace::Max,
        }
    }

    /// One step faster (x4); a step pace above a thousand steps a second becomes an episode
    /// pace, using `mean_len` steps per episode.
    pub fn faster(self, mean_len: f64) -> Pace {
        let len = mean_len.max(1.0);
        match self {
            Pace::Max => Pace::Max,
            Pace::EpisodesPerS(e) if e * FACTOR > EPISODE_CEILING => Pace::Max,
            Pace::EpisodesPerS(e) => Pace::EpisodesPerS(e * FACTOR),
            Pace::StepsPerS(s) if s * FACTOR > STEP_CEILING => Pace::EpisodesPerS(s * FACTOR / len),
            Pace::StepsPerS(s) => Pace::StepsPerS(s * FACTOR),
        }
    }

    /// One step slower (/4), down to a few steps a second. From `max` it starts at a quarter of
    /// the rate training reaches (`episodes_per_s`).
    pub fn slower(self, mean_len: f64, episodes_per_s: f64) -> Pace {
        let len = mean_len.max(1.0);
        let from_episodes = |e: f64| {
            if e * len < STEP_CEILING {
                Pace::StepsPerS((e * len).max(MIN_STEPS_PER_S))
            } else {
                Pace::EpisodesPerS(e)
            }
        };
        match self {
            Pace::Max => from_episodes((episodes_per_s / FACTOR).max(1.0)),
            Pace::EpisodesPerS(e) => from_episodes(e / FACTOR),
            Pace::StepsPerS(s) => Pace::StepsPerS((s / FACTOR).max(MIN_STEPS_PER_S)),
        }
    }

    /// Whether the screen shows the training episode itself at this pace.
    pub fn shows_training(self) -> bool {
        matches!(self, Pace::StepsPerS(s) if s <= WATCH_STEPS_PER_S)
    }

    /// At most this many steps run between two waits (a step pace waits about 50 times a
    /// second, one step at a time at a watching pace).
    pub fn stretch(self) -> Option<u64> {
        match self {
            Pace::StepsPerS(s) => Some(((s / 50.0).floor() as u64).max(1)),
            _ => None,
        }
    }

    /// `max`, `200 ep/s`, `8 steps/s`.
    pub fn label(self) -> String {
        match self {
            Pace::Max => "max".into(),
            Pace::EpisodesPerS(e) => format!("{} ep/s", crate::fmt::rate(e)),
            Pace::StepsPerS(s) => format!("{} steps/s", crate::fmt::rate(s)),
        }
    }
}

impl std::str::FromStr for Pace {
    type Err = String;

    /// `max`, or episodes per second (`--pace 200`), or `8steps` for steps per second.
    fn from_str(s: &str) -> Result<Pace, String> {
        let t = s.trim();
        if t.eq_ignore_ascii_case("max") {
            return Ok(Pace::Max);
        }
        let (num, steps) = match t.strip_suffix("steps") {
            Some(n) => (n.trim(), true),
            None => (t, false),
        };
        match num.parse::<f64>() {
            Ok(v) if v.is_finite() && v > 0.0 && steps => {
                Ok(Pace::StepsPerS(v.max(MIN_STEPS_PER_S)))
            }
            Ok(v) if v.is_finite() && v > 0.0 => Ok(Pace::EpisodesPerS(v)),
            _ => Err(format!(
                "the pace `{s}` is not `max`, a number of episodes per second such as 200, \
                 or steps per second such as 8steps"
            )),
        }
    }
}

/// A pace as a config holds it: `pace = "max"`, `pace = 200` (episodes a second) or
/// `pace = "8steps"`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "PaceText", into = "PaceText")]
pub struct PaceSetting(pub Pace);

#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum PaceText {
    Rate(f64),
    Word(String),
}

impl TryFrom<PaceText> for PaceSetting {
    type Error = String;
    fn try_from(t: PaceText) -> Result<Self, String> {
        match t {
            PaceText::Rate(r) => format!("{r}").parse().map(PaceSetting),
            PaceText::Word(w) => w.parse().map(PaceSetting),
        }
    }
}

impl From<PaceSetting> for PaceText {
    fn from(p: PaceSetting) -> PaceText {
        match p.0 {
            Pace::Max => PaceText::Word("max".into()),
            Pace::EpisodesPerS(e) => PaceText::Rate(e),
            Pace::StepsPerS(s) => PaceText::Word(format!("{s}steps")),
        }
    }
}

/// Keeps a pace on a virtual clock: each unit of work (an episode, or a step) moves the clock
/// on by the pace's interval, and the worker waits while the clock is ahead of real time. A
/// stretch that fell behind (a slow episode) is not made up for by a burst afterwards beyond
/// a quarter of a second.
#[derive(Clone, Debug)]
pub struct Pacer {
    pace: Pace,
    due: Instant,
}

/// How far behind the virtual clock may fall before it is pulled forward.
const SLACK: Duration = Duration::from_millis(250);

impl Pacer {
    pub fn new(pace: Pace) -> Pacer {
        Pacer {
            pace,
            due: Instant::now(),
        }
    }

    pub fn pace(&self) -> Pace {
        self.pace
    }

    /// A new pace, kept from now on.
    pub fn set(&mut self, pace: Pace) {
        self.pace = pace;
        self.restart();
    }

    /// After a pause: the clock starts again from now.
    pub fn restart(&mut self) {
        self.due = Instant::now();
    }

    /// Counts `episodes` finished and `steps` taken; returns how long to wait now.
    pub fn account(&mut self, episodes: u64, steps: u64) -> Option<Duration> {
        let per = match self.pace {
            Pace::Max => return None,
            Pace::EpisodesPerS(e) => episodes as f64 / e,
            Pace::StepsPerS(s) => steps as f64 / s,
        };
        let now = Instant::now();
        let floor = now.checked_sub(SLACK).unwrap_or(now);
        if self.due < floor {
            self.due = floor;
        }
        self.due += Duration::from_secs_f64(per.clamp(0.0, 3600.0));
        // Waits shorter than a millisecond are left to accumulate: sleeping is coarser.
        let ahead = self.due.saturating_duration_since(now);
        (ahead >= Duration::from_millis(1)).then_some(ahead)
    }

    /// The time still to wait (after commands arrived during a wait).
    pub fn remaining(&self) -> Duration {
        self.due.saturating_duration_since(Instant::now())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_budget_takes_about_thirty_seconds() {
        assert_eq!(
            Pace::for_budget(Some(6000), None),
            Pace::EpisodesPerS(200.0)
        );
        assert_eq!(
            Pace::for_budget(None, Some(60_000)),
            Pace::StepsPerS(2000.0)
        );
        assert_eq!(Pace::for_budget(None, None), Pace::Max);
    }

    #[test]
    fn keys_walk_from_max_down_to_a_few_steps_and_back() {
        let mut p = Pace::Max;
        let mut seen = vec![p];
        for _ in 0..20 {
            p = p.slower(150.0, 60_000.0);
            seen.push(p);
        }
        assert_eq!(p, Pace::StepsPerS(MIN_STEPS_PER_S));
        assert!(seen.iter().any(|p| p.shows_training()));
        assert!(matches!(seen[1], Pace::EpisodesPerS(e) if e == 15_000.0));
        for _ in 0..30 {
            p = p.faster(150.0);
        }
        assert_eq!(p, Pace::Max);
    }

    #[test]
    fn text_forms() {
        assert_eq!("max".parse::<Pace>(), Ok(Pace::Max));
        assert_eq!("200".parse::<Pace>(), Ok(Pace::EpisodesPerS(200.0)));
        assert_eq!("8steps".parse::<Pace>(), Ok(Pace::StepsPerS(8.0)));
        assert!("fast".parse::<Pace>().is_err());
        assert!("-3".parse::<Pace>().is_err());
        assert_eq!(Pace::EpisodesPerS(200.0).label(), "200 ep/s");
    }

    #[test]
    fn the_pacer_waits_for_the_virtual_clock() {
        let mut p = Pacer::new(Pace::EpisodesPerS(10.0));
        let w = p.account(1, 100).expect("a tenth of a second ahead");
        assert!(w > Duration::from_millis(50) && w <= Duration::from_millis(100));
        let mut m = Pacer::new(Pace::Max);
        assert_eq!(m.account(1000, 1), None);
        assert_eq!(Pace::StepsPerS(8.0).stretch(), Some(1));
        assert_eq!(Pace::StepsPerS(5000.0).stretch(), Some(100));
    }
}
