//! The terminal-voltage sensor: instantaneous, or the one-cycle moving RMS of
//! a real transducer.
//!
//! The moving RMS is `y = √(mean of (3/2)·Rc²·|i1|² over the last 1/f1)`,
//! the mean taken over the plant's internal steps, each sample weighted by the
//! length of its step (so the window is exactly one cycle, 20 ms at 50 Hz, even
//! when a hold interval is not a multiple of the internal step: the oldest
//! sample is weighted by the part of its step still inside the window).
//! At start, and whenever the state is set, the window is filled with the
//! value of the state it starts from.

use serde::{Deserialize, Serialize};

use crate::error::Error;

/// Which terminal-voltage measurement the plant reports as its controlled output.
///
/// # Examples
///
/// ```
/// use selftune_plants::Sensor;
///
/// let s: Sensor = serde_json::from_str(r#""moving-rms""#).unwrap();
/// assert_eq!(s, Sensor::MovingRms);
/// assert_eq!(Sensor::default(), Sensor::Instantaneous);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Sensor {
    /// √(3/2)·|u1_dq| at the end of the last internal step.
    #[default]
    Instantaneous,
    /// The one-cycle (1/f1) RMS over the internal steps.
    MovingRms,
}

/// The most entries the moving-RMS window holds: 10⁷ (two `f64` buffers of
/// 80 MB each), so one supply period in internal steps of half the plant's
/// step is at most this many (at 50 Hz: a plant step of at least 4 ns).
///
/// A smaller step is refused with [`Error::StepTooSmall`] before anything is
/// allocated. It equals `selftune_sim::budget::SIZE_LIMIT`, the budget of
/// every other user-controlled size.
pub const MAX_RMS_WINDOW: usize = 10_000_000;

/// The smallest internal step whose window of `period` fits [`MAX_RMS_WINDOW`].
fn smallest_step(period: f64) -> f64 {
    2.0 * period / MAX_RMS_WINDOW as f64
}

/// A time-weighted ring buffer of squared voltages spanning one period.
#[derive(Debug, Clone)]
pub(crate) struct RmsWindow {
    period: f64,
    values: Vec<f64>,
    weights: Vec<f64>,
    /// Index of the oldest sample.
    tail: usize,
    len: usize,
    sum_wv: f64,
    sum_w: f64,
    /// Pushes since the sums were last recomputed.
    since_refresh: usize,
    /// The shortest step the buffers are sized for.
    min_step: f64,
    /// `period·(1 − 1e-12)`: a sample is dropped once the rest of the window
    /// spans this much (the slack keeps the rounding of the running sums from
    /// deciding whether the oldest of equal steps is dropped or trimmed to ~0).
    drop_at: f64,
}

impl RmsWindow {
    /// A window of `period` seconds sized for internal steps of at least `h / 2`.
    ///
    /// # Errors
    ///
    /// [`Error::StepTooSmall`] if one period holds more than
    /// [`MAX_RMS_WINDOW`] steps of `h / 2`.
    pub(crate) fn new(period: f64, h: f64, value_sq: f64) -> Result<Self, Error> {
        let cap = Self::capacity_for(period, h / 2.0).ok_or(Error::StepTooSmall {
            value: h,
            smallest: smallest_step(period),
        })?;
        let mut w = Self {
            min_step: h / 2.0,
            drop_at: period * (1.0 - 1e-12),
            period,
            values: vec![0.0; cap],
            weights: vec![0.0; cap],
            tail: 0,
            len: 0,
            sum_wv: 0.0,
            sum_w: 0.0,
            since_refresh: 0,
        };
        w.fill(value_sq);
        Ok(w)
    }

    /// The entries a window of `period` needs for steps of `h`, or `None`
    /// above [`MAX_RMS_WINDOW`] (or for a ratio that is not finite).
    fn capacity_for(period: f64, h: f64) -> Option<usize> {
        let n = (period / h).ceil();
        if n.is_finite() && n >= 0.0 && n <= MAX_RMS_WINDOW as f64 {
            Some(n as usize + 3)
        } else {
            None
        }
    }

    /// Makes room for steps of length `h` (allocates only when `h` is smaller
    /// than any step the window was sized for).
    ///
    /// # Errors
    ///
    /// The smallest step that fits, if one period holds more than
    /// [`MAX_RMS_WINDOW`] steps of `h`; the window is left unchanged.
    #[inline]
    pub(crate) fn reserve_for(&mut self, h: f64) -> Result<(), f64> {
        if h >= self.min_step {
            return Ok(());
        }
        let cap = Self::capacity_for(self.period, h).ok_or(self.period / MAX_RMS_WINDOW as f64)?;
        self.min_step = h;
        if cap > self.values.len() {
            let fill = self.mean_sq();
            self.values = vec![0.0; cap];
            self.weights = vec![0.0; cap];
            self.fill(fill);
        }
        Ok(())
    }

    /// Fills the window with one constant squared value.
    pub(crate) fn fill(&mut self, value_sq: f64) {
        self.tail = 0;
        self.len = 1;
        self.values[0] = value_sq;
        self.weights[0] = self.period;
        self.sum_wv = value_sq * self.period;
        self.sum_w = self.period;
        self.since_refresh = 0;
    }

    /// Appends a sample held for `h` seconds and drops what left the window.
    /// The caller guarantees `reserve_for(h)` was called.
    #[inline]
    pub(crate) fn push(&mut self, value_sq: f64, h: f64) {
        let cap = self.values.len();
        let mut head = self.tail + self.len;
        if head >= cap {
            head -= cap;
        }
        self.values[head] = value_sq;
        self.weights[head] = h;
        self.len += 1;
        self.sum_wv += value_sq * h;
        self.sum_w += h;
        // Drop samples entirely outside the window (with equal steps spanning
        // the period: exactly one per push).
        while self.len > 1 && self.sum_w - self.weights[self.tail] >= self.drop_at {
            let w_old = self.weights[self.tail];
            self.sum_w -= w_old;
            self.sum_wv -= w_old * self.values[self.tail];
            self.tail += 1;
            if self.tail == cap {
                self.tail = 0;
            }
            self.len -= 1;
        }
        // Trim the oldest sample to the part still inside the window
        // (branch-free: the excess is zero when the window is not full).
        let excess = (self.sum_w - self.period).max(0.0);
        self.weights[self.tail] -= excess;
        self.sum_wv -= excess * self.values[self.tail];
        self.sum_w = self.sum_w.min(self.period);
        self.since_refresh += 1;
        if self.since_refresh >= cap {
            self.refresh();
        }
    }

    /// Recomputes the running sums (bounds their rounding drift).
    fn refresh(&mut self) {
        let cap = self.values.len();
        let (mut s_wv, mut s_w) = (0.0, 0.0);
        for k in 0..self.len {
            let i = (self.tail + k) % cap;
            s_wv += self.weights[i] * self.values[i];
            s_w += self.weights[i];
        }
        self.sum_wv = s_wv;
        self.sum_w = s_w;
        self.since_refresh = 0;
    }

    /// The mean squared value over the window.
    #[inline]
    pub(crate) fn mean_sq(&self) -> f64 {
        (self.sum_wv / self.sum_w).max(0.0)
    }

    /// The RMS value over the window.
    #[inline]
    pub(crate) fn rms(&self) -> f64 {
        self.mean_sq().sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn window_spans_one_period_exactly() {
        let mut w = RmsWindow::new(0.02, 1e-3, 4.0).unwrap();
        assert_relative_eq!(w.rms(), 2.0);
        // 10 ms of 1.0: half the window.
        for _ in 0..10 {
            w.push(1.0, 1e-3);
        }
        assert_relative_eq!(w.mean_sq(), 2.5, epsilon = 1e-12);
        // Uneven steps: 7 steps of 3e-3 → the window holds only 1.0.
        w.reserve_for(3e-3).unwrap();
        // A step that would need more than the limit is refused, the window unchanged.
        let before = w.values.len();
        assert_eq!(w.reserve_for(1e-12), Err(0.02 / 1e7));
        assert_eq!(w.values.len(), before);
        for _ in 0..7 {
            w.push(1.0, 3e-3);
        }
        assert_relative_eq!(w.mean_sq(), 1.0, epsilon = 1e-12);
        // A 1.5e-3 step of 9.0, then compare with the hand-computed mean.
        w.push(9.0, 1.5e-3);
        assert_relative_eq!(
            w.mean_sq(),
            (9.0 * 1.5e-3 + 1.0 * 18.5e-3) / 0.02,
            epsilon = 1e-12
        );
    }

    #[test]
    fn long_runs_do_not_drift() {
        let mut w = RmsWindow::new(0.02, 5e-5, 1.0).unwrap();
        for k in 0..200_000 {
            w.push(2e5 + (k as f64 * 0.01).sin() * 1e5, 5e-5);
        }
        let mut exact = 0.0;
        for k in (200_000 - 400)..200_000 {
            exact += 2e5 + (k as f64 * 0.01).sin() * 1e5;
        }
        assert_relative_eq!(w.mean_sq(), exact / 400.0, max_relative = 1e-9);
    }
}
