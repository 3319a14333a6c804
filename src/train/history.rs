//! The return curve at the chart's resolution: a bounded number of windows that merge pairwise
//! when full, so a ten-million-episode run takes the same memory as a short one and its curve
//! still starts at episode 1. The worker keeps one per episode and sends what changed
//! ([`CurveUpdate`]); the screen mirrors it.

use super::stats::{Chunk, LossSum};

/// Points the worker's curve keeps at most: between half and all of it, always more than a
/// chart on the widest terminal has columns.
pub const CURVE_POINTS: usize = 1024;

/// What changed in the worker's curve since the last update: the points from index `from` on
/// (the last of them may still be filling).
#[derive(Clone, Debug, PartialEq)]
pub struct CurveUpdate {
    pub from: usize,
    pub points: Vec<Point>,
    /// Episodes per point.
    pub window: u64,
}

/// One window of episodes: min, mean and max of the return, and the schedules at its end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    /// Episodes finished at the window's end.
    pub episode: u64,
    pub count: u64,
    pub sum: f64,
    pub min: f64,
    pub max: f64,
    pub epsilon: f64,
    pub alpha: f64,
    /// Sum and count of the loss values reported in the window (model agents).
    pub loss_sum: f64,
    pub loss_n: u64,
}

impl Point {
    pub fn mean(&self) -> f64 {
        self.sum / self.count.max(1) as f64
    }

    /// The window's mean loss, if any was reported.
    pub fn loss(&self) -> Option<f64> {
        (self.loss_n > 0).then(|| self.loss_sum / self.loss_n as f64)
    }

    fn merge(&mut self, later: &Point) {
        self.episode = later.episode;
        self.count += later.count;
        self.sum += later.sum;
        self.min = self.min.min(later.min);
        self.max = self.max.max(later.max);
        self.epsilon = later.epsilon;
        self.alpha = later.alpha;
        self.loss_sum += later.loss_sum;
        self.loss_n += later.loss_n;
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct History {
    points: Vec<Point>,
    /// Episodes per point; doubles whenever the points are merged.
    window: u64,
    cap: usize,
    /// The first point changed since the last [`History::take_update`].
    dirty_from: usize,
}

impl History {
    /// At most `cap` points (even), starting at `window` episodes each.
    pub fn new(cap: usize, window: u64) -> Self {
        History {
            points: Vec::with_capacity(cap),
            window: window.max(1),
            cap: cap.max(2) & !1,
            dirty_from: 0,
        }
    }

    /// Episodes per point.
    pub fn window(&self) -> u64 {
        self.window
    }

    /// One finished episode: the worker's path, once per episode.
    #[inline]
    pub fn push_episode(
        &mut self,
        episode: u64,
        ret: f64,
        epsilon: f64,
        alpha: f64,
        loss: LossSum,
    ) {
        if let Some(last) = self.points.last_mut()
            && last.count < self.window
        {
            last.episode = episode;
            last.count += 1;
            last.sum += ret;
            last.min = last.min.min(ret);
            last.max = last.max.max(ret);
            last.epsilon = epsilon;
            last.alpha = alpha;
            last.loss_sum += loss.sum;
            last.loss_n += loss.count;
            self.dirty_from = self.dirty_from.min(self.points.len() - 1);
            return;
        }
        self.points.push(Point {
            episode,
            count: 1,
            sum: ret,
            min: ret,
            max: ret,
            epsilon,
            alpha,
            loss_sum: loss.sum,
            loss_n: loss.count,
        });
        self.dirty_from = self.dirty_from.min(self.points.len() - 1);
        if self.points.len() > self.cap {
            self.halve();
        }
    }

    /// The points changed since the last call, if any.
    pub fn take_update(&mut self) -> Option<CurveUpdate> {
        if self.dirty_from >= self.points.len() {
            return None;
        }
        let from = self.dirty_from;
        self.dirty_from = self.points.len();
        Some(CurveUpdate {
            from,
            points: self.points[from..].to_vec(),
            window: self.window,
        })
    }

    /// The points from `from` on go with the next update again (the last one did not arrive).
    pub fn resend_from(&mut self, from: usize) {
        self.dirty_from = self.dirty_from.min(from);
    }

    /// Every point to be sent again (a screen that attached later, a resumed run).
    pub fn mark_all(&mut self) {
        self.dirty_from = 0;
    }

    /// Mirrors the worker's curve.
    pub fn apply(&mut self, update: CurveUpdate) {
        self.points.truncate(update.from);
        self.points.extend(update.points);
        self.window = update.window;
    }

    pub fn points(&self) -> &[Point] {
        &self.points
    }

    /// Adds the episodes of a progress chunk ending at `episode`.
    pub fn push(
        &mut self,
        episode: u64,
        chunk: &Chunk,
        epsilon: f64,
        alpha: f64,
        loss: Option<f64>,
    ) {
        if chunk.episodes == 0 {
            return;
        }
        let p = Point {
            episode,
            count: chunk.episodes,
            sum: chunk.ret_sum,
            min: chunk.ret_min,
            max: chunk.ret_max,
            epsilon,
            alpha,
            loss_sum: loss.filter(|l| l.is_finite()).unwrap_or(0.0),
            loss_n: loss.filter(|l| l.is_finite()).is_some() as u64,
        };
        match self.points.last_mut() {
            Some(last) if last.count < self.window => last.merge(&p),
            _ => self.points.push(p),
        }
        self.dirty_from = self.dirty_from.min(self.points.len() - 1);
        if self.points.len() > self.cap {
            self.halve();
        }
    }

    fn halve(&mut self) {
        let merged: Vec<Point> = self
            .points
            .chunks(2)
            .map(|pair| {
                let mut p = pair[0];
                if let Some(q) = pair.get(1) {
                    p.merge(q);
                }
                p
            })
            .collect();
        self.points = merged;
        self.window *= 2;
        self.dirty_from = 0;
    }

    /// TensorBoard's smoothing: an exponential moving average of the means, debiased so the
    /// first points are not pulled toward zero.
    pub fn smoothed(&self, weight: f64) -> Vec<f64> {
        let mut num = 0.0;
        let mut den = 0.0;
        self.points
            .iter()
            .map(|p| {
                num = num * weight + (1.0 - weight) * p.mean();
                den = den * weight + (1.0 - weight);
                if den > 0.0 { num / den } else { p.mean() }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chunk(n: u64, ret: f64) -> Chunk {
        let mut c = Chunk::default();
        for _ in 0..n {
            c.push(ret, 10, false);
        }
        c
    }

    #[test]
    fn stays_bounded_and_keeps_every_episode() {
        let mut h = History::new(8, 1);
        for e in 1..=1000u64 {
            h.push(e, &chunk(1, e as f64), 0.5, 0.1, None);
        }
        assert!(h.points().len() <= 8);
        assert_eq!(h.points().iter().map(|p| p.count).sum::<u64>(), 1000);
        assert_eq!(h.points().last().unwrap().episode, 1000);
        assert_eq!(h.points()[0].min, 1.0);
    }

    #[test]
    fn a_mirror_fed_with_updates_equals_the_curve() {
        let mut worker = History::new(16, 1);
        let mut screen = History::new(16, 1);
        for e in 1..=1000u64 {
            worker.push_episode(e, -(e as f64), 0.5, 0.1, LossSum::default());
            if e % 7 == 0 {
                screen.apply(worker.take_update().unwrap());
            }
        }
        screen.apply(worker.take_update().unwrap());
        assert_eq!(screen.points(), worker.points());
        assert!(worker.take_update().is_none());
        assert_eq!(worker.points()[0].episode, worker.window());
        assert_eq!(worker.points().iter().map(|p| p.count).sum::<u64>(), 1000);
    }

    #[test]
    fn smoothing_is_debiased_and_weight_zero_is_raw() {
        let mut h = History::new(16, 1);
        for (e, r) in [(1, -200.0), (2, -100.0), (3, -150.0)] {
            h.push(e, &chunk(1, r), 0.0, 0.0, None);
        }
        let s = h.smoothed(0.6);
        assert_eq!(s[0], -200.0);
        assert!(s[1] > -200.0 && s[1] < -100.0);
        assert_eq!(h.smoothed(0.0), vec![-200.0, -100.0, -150.0]);
    }
}
