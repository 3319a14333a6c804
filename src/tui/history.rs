//! The return curve as the screen keeps it: a bounded number of windows that merge pairwise
//! when full, so a ten-million-episode run takes the same memory as a short one.

use crate::train::stats::Chunk;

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
}

impl History {
    /// At most `cap` points (even), starting at `window` episodes each.
    pub fn new(cap: usize, window: u64) -> Self {
        History {
            points: Vec::with_capacity(cap),
            window: window.max(1),
            cap: cap.max(2) & !1,
        }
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
