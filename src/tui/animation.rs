//! The environment panel's state: a greedy episode played frame by frame, renewed every few
//! seconds while training runs (so it always shows a recent table) and looped once the run
//! has ended (then it is the final policy's), or, at a watching pace, the training episode
//! itself as the worker sends it step by step.

use crate::env::View;
use crate::train::{LiveStep, Replay};

/// Ticks per second of the render loop.
pub const TICKS_PER_S: u64 = 30;
/// Animation speeds a person picks with `[` and `]`, frames per second.
pub const SPEEDS: [u64; 6] = [2, 5, 10, 15, 30, 60];
/// While training runs a replay is played within this many ticks (faster than the chosen
/// speed if it must), so the next one, of a newer table, follows soon.
const RUNNING_PLAY_TICKS: u64 = 5 * TICKS_PER_S / 2;
/// A replay older than this (in ticks) is replaced while training runs.
const MAX_AGE: u64 = 4 * TICKS_PER_S;
/// The pause at a replay's last frame before the next one (or, finished, the loop).
const HOLD: u64 = TICKS_PER_S;

#[derive(Debug, Default)]
pub struct Animation {
    pub replay: Replay,
    pub frame: usize,
    /// Index into [`SPEEDS`].
    pub speed: usize,
    /// The latest step of the training episode, at a watching pace.
    pub live: Option<LiveStep>,
    /// Ticks since the frame last moved.
    clock: u64,
    /// The tick the replay arrived at, and the tick its last frame was reached at.
    received: u64,
    ended_at: Option<u64>,
    /// A replay was asked for and has not come yet.
    pub pending: bool,
}

impl Animation {
    pub fn new() -> Animation {
        Animation {
            speed: 3,
            ..Animation::default()
        }
    }

    pub fn receive(&mut self, replay: Replay, now: u64) {
        self.replay = replay;
        self.frame = 0;
        self.clock = 0;
        self.received = now;
        self.ended_at = None;
        self.pending = false;
    }

    pub fn frames(&self) -> &[View] {
        &self.replay.frames
    }

    /// The frame shown now.
    pub fn current(&self) -> Option<&View> {
        let frames = self.frames();
        frames.get(self.frame.min(frames.len().saturating_sub(1)))
    }

    /// Frames per second the replay plays at: the chosen speed, or faster while training
    /// runs and the episode is long.
    pub fn fps(&self, running: bool) -> u64 {
        let chosen = SPEEDS[self.speed];
        if !running {
            return chosen;
        }
        let needed = (self.frames().len() as u64 * TICKS_PER_S).div_ceil(RUNNING_PLAY_TICKS);
        chosen.max(needed)
    }

    pub fn slower(&mut self) -> u64 {
        self.speed = self.speed.saturating_sub(1);
        SPEEDS[self.speed]
    }

    pub fn faster(&mut self) -> u64 {
        self.speed = (self.speed + 1).min(SPEEDS.len() - 1);
        SPEEDS[self.speed]
    }

    /// Advances one tick; returns whether a new replay should be asked for (while training
    /// runs: the last one has ended or is too old). A finished run's replay loops.
    pub fn tick(&mut self, now: u64, running: bool) -> bool {
        let fps = self.fps(running);
        let per_frame = (TICKS_PER_S / fps).max(1);
        let step = (fps / TICKS_PER_S).max(1) as usize;
        let n = self.frames().len();
        self.clock += 1;
        if self.clock >= per_frame && n > 0 {
            self.clock = 0;
            if self.frame + 1 < n {
                self.frame = (self.frame + step).min(n - 1);
            }
        }
        let at_end = n == 0 || self.frame + 1 >= n;
        if at_end && self.ended_at.is_none() {
            self.ended_at = Some(now);
        }
        let held = self.ended_at.is_some_and(|t| now.saturating_sub(t) >= HOLD);
        if !running {
            if held && n > 1 && self.replay.final_policy {
                self.frame = 0;
                self.ended_at = None;
            }
            return false;
        }
        let old = now.saturating_sub(self.received) >= MAX_AGE;
        let wanted = (held || old || n == 0) && !self.pending;
        if wanted {
            self.pending = true;
        }
        wanted
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn car() -> View {
        View::MountainCar {
            position: -0.5,
            velocity: 0.0,
            min: -1.2,
            max: 0.6,
            goal: 0.5,
        }
    }

    fn replay(n: usize, final_policy: bool) -> Replay {
        Replay {
            frames: vec![car(); n],
            episode: 10,
            final_policy,
            ret: -1.0,
            success: false,
        }
    }

    #[test]
    fn a_running_replay_is_renewed_within_a_few_seconds() {
        let mut a = Animation::new();
        a.receive(replay(500, false), 0);
        let asked = (1..=MAX_AGE + 1).find(|&t| a.tick(t, true));
        assert!(asked.is_some_and(|t| t <= MAX_AGE + 1), "{asked:?}");
        assert!(a.pending);
        assert!(!a.tick(MAX_AGE + 2, true), "asked once");
    }

    #[test]
    fn a_final_replay_plays_at_the_chosen_speed_and_loops() {
        let mut a = Animation::new();
        a.receive(replay(5, true), 0);
        let mut looped = false;
        for t in 1..200 {
            assert!(!a.tick(t, false), "a finished run asks nothing");
            if a.frame == 0 && t > 20 {
                looped = true;
            }
        }
        assert!(looped);
        assert_eq!(a.fps(false), SPEEDS[3]);
    }
}
