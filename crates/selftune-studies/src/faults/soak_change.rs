//! The soak's changes measured one by one: the MISO loops of the
//! feedforward comparison ([`MisoLoop`]), the kind of a scheduled change
//! ([`ChangeKind`]), and the windows from [`PRE`] before each change to
//! [`SPAN`] after it, kept by an observer (`Observe`) and measured with
//! §8's figures ([`ChangeFigures`]). The soak's runner
//! ([`run_one`](super::soak::run_one)) fills them; the comparison
//! ([`soak_ff`](super::soak_ff)) reads them.

use std::cell::RefCell;
use std::rc::Rc;

use selftune_plants::dwig::{CONSUMER_RESISTANCE, MECHANICAL_TORQUE};
use selftune_sim::{Observer, Record};

use crate::paper::feedforward::{figures_from, Figures};
use crate::{Result, StudyError};

/// The span measured after each change, s: §8's, from its torque step (5 s)
/// to its run's end (15 s).
pub const SPAN: f64 = 10.0;
/// The time before each change the observer keeps, s: the settling time's
/// 0.1 s moving mean reads this far back.
pub const PRE: f64 = 0.1;
/// The pre-run's PRBS amplitude on the measured inputs (signal units): §8's
/// file's `disturbance_amplitude`.
pub const DISTURBANCE_AMPLITUDE: f64 = 1.8;

/// A loop with the measured torque in its model (see the [module](self)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MisoLoop {
    /// `inputs = ["u", "torque"]`, the measured-signal channel off.
    NotGiven,
    /// `inputs = ["u", "torque"]`, the torque fed forward.
    Feedforward,
    /// `inputs = ["u", "torque", "load"]`, both fed forward.
    FeedforwardLoad,
}

impl MisoLoop {
    /// Every MISO loop, in report order.
    pub const ALL: [MisoLoop; 3] = [
        MisoLoop::NotGiven,
        MisoLoop::Feedforward,
        MisoLoop::FeedforwardLoad,
    ];

    /// The name in the files.
    pub fn key(self) -> &'static str {
        match self {
            MisoLoop::NotGiven => "miso-not-given",
            MisoLoop::Feedforward => "miso-feedforward",
            MisoLoop::FeedforwardLoad => "miso-feedforward-load",
        }
    }

    /// `[estimator]`'s `inputs`, `nb` and `nk`.
    fn inputs(self) -> (&'static [&'static str], &'static [usize], &'static [usize]) {
        match self {
            MisoLoop::NotGiven | MisoLoop::Feedforward => (&["u", "torque"], &[5, 2], &[1, 0]),
            MisoLoop::FeedforwardLoad => (&["u", "torque", "load"], &[5, 2, 2], &[1, 0, 0]),
        }
    }

    /// The loop's scenario from the soak's unsupervised scenario `base`: its
    /// `nb = 5`, `nk = 1` replaced by the loop's inputs and orders, and the
    /// pre-run's PRBS on the measured inputs added.
    ///
    /// # Errors
    ///
    /// [`StudyError`] (a plan error) if `base` does not have those keys once
    /// each (a bug: the recommended loop's text changed).
    pub fn scenario_toml(self, base: &str) -> Result<String> {
        let (inputs, nb, nk) = self.inputs();
        let list = |v: &[usize]| {
            v.iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        };
        let names = inputs
            .iter()
            .map(|n| format!("\"{n}\""))
            .collect::<Vec<_>>()
            .join(", ");
        let mut s = base.to_string();
        for (old, new) in [
            (
                "nb = 5\nnk = 1\n".to_string(),
                format!(
                    "inputs = [{names}]\nnb = [{}]\nnk = [{}]\n",
                    list(nb),
                    list(nk)
                ),
            ),
            (
                "hold = 0.05\n".to_string(),
                format!("hold = 0.05\ndisturbance_amplitude = {DISTURBANCE_AMPLITUDE:?}\n"),
            ),
        ] {
            if s.matches(&old).count() != 1 {
                return Err(StudyError::plan(format!(
                    "the soak's scenario has not one `{}` to make the {} loop from",
                    old.trim_end().replace('\n', " "),
                    self.key()
                )));
            }
            s = s.replacen(&old, &new, 1);
        }
        Ok(s)
    }
}

/// The kind of a scheduled change.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChangeKind {
    /// The mechanical torque T_m.
    Torque,
    /// The consumer resistance R_c.
    Load,
}

impl ChangeKind {
    /// Both kinds, in report order.
    pub const ALL: [ChangeKind; 2] = [ChangeKind::Torque, ChangeKind::Load];

    /// The kind of a change of `signal`, `None` for another signal.
    pub fn of(signal: &str) -> Option<ChangeKind> {
        match signal {
            MECHANICAL_TORQUE => Some(ChangeKind::Torque),
            CONSUMER_RESISTANCE => Some(ChangeKind::Load),
            _ => None,
        }
    }

    /// The name in the report.
    pub fn label(self) -> &'static str {
        match self {
            ChangeKind::Torque => "torque",
            ChangeKind::Load => "load",
        }
    }
}

/// One scheduled change of a run and its figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChangeFigures {
    /// The change's time, s.
    pub time: f64,
    /// The signal changed.
    pub signal: &'static str,
    /// Its new value (N·m or Ω).
    pub value: f64,
    /// `[peak |y − w| (V), ISE (V²·s), settling (s)]` over [`SPAN`] from the
    /// change (see the [module](self)); `None` if not measured or the run
    /// did not reach the span's end.
    pub figures: Option<Figures>,
}

/// The samples of each change's span, measured when the span is over.
#[derive(Debug, Clone)]
pub(super) struct Windows {
    changes: Vec<f64>,
    ts: f64,
    next: usize,
    time: Vec<f64>,
    y: Vec<f64>,
    w: Vec<f64>,
    out: Vec<Option<Figures>>,
}

impl Windows {
    /// The spans of the changes at `changes` (s, increasing), sampled every `ts`.
    pub(super) fn new(changes: Vec<f64>, ts: f64) -> Self {
        let n = ((SPAN + PRE) / ts).ceil() as usize + 2;
        Windows {
            out: Vec::with_capacity(changes.len()),
            changes,
            ts,
            next: 0,
            time: Vec::with_capacity(n),
            y: Vec::with_capacity(n),
            w: Vec::with_capacity(n),
        }
    }

    /// One sample: its time, the measurement and the reference.
    fn sample(&mut self, t: f64, y: f64, w: f64) {
        while self.next < self.changes.len() && t > self.changes[self.next] + SPAN + 1e-9 {
            self.close();
        }
        if self.next < self.changes.len() && t >= self.changes[self.next] - PRE - 1e-9 {
            self.time.push(t);
            self.y.push(y);
            self.w.push(w);
        }
    }

    /// Measures the current change's span (`None` if the samples do not
    /// reach its end) and moves on to the next change.
    fn close(&mut self) {
        let c = self.changes[self.next];
        let reached = self
            .time
            .last()
            .is_some_and(|&t| t >= c + SPAN - 0.5 * self.ts);
        self.out.push(if reached {
            figures_from(&self.time, &self.y, &self.w, c)
        } else {
            None
        });
        self.time.clear();
        self.y.clear();
        self.w.clear();
        self.next += 1;
    }

    /// The figures of every change, in order (after the run).
    pub(super) fn finish(&mut self) -> Vec<Option<Figures>> {
        while self.next < self.changes.len() {
            self.close();
        }
        std::mem::take(&mut self.out)
    }
}

/// The observer feeding [`Windows`].
pub(super) struct Observe(pub(super) Rc<RefCell<Windows>>);

impl Observer for Observe {
    fn observe(&mut self, r: &Record<'_>) {
        self.0
            .borrow_mut()
            .sample(r.time, r.measurement, r.reference);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The spans of a hand-made run at 0.01 s: a 0.3 V error for 0.2 s after
    /// a change at 20 s, one at 40 s with 0.1 V for 1 s, and a change at 55 s
    /// the run (to 60 s) does not span: §8's figures of each span, `None` for
    /// the last.
    #[test]
    fn the_spans_of_a_known_run() {
        let mut win = Windows::new(vec![20.0, 40.0, 55.0], 0.01);
        for k in 0..=6000 {
            let t = k as f64 * 0.01;
            let y = if (20.0..20.2 - 1e-9).contains(&t) {
                0.3
            } else if (40.0..41.0 - 1e-9).contains(&t) {
                0.1
            } else {
                0.0
            };
            win.sample(t, 230.0 + y, 230.0);
        }
        let f = win.finish();
        assert_eq!(f.len(), 3);
        let [p, ise, settle] = f[0].unwrap();
        assert!((p - 0.3).abs() < 1e-9 && (ise - 20.0 * 0.09 * 0.01).abs() < 1e-9);
        assert!((settle - 0.27).abs() < 1e-9, "{settle}");
        let [p, ise, settle] = f[1].unwrap();
        assert!((p - 0.1).abs() < 1e-9 && (ise - 100.0 * 0.01 * 0.01).abs() < 1e-9);
        // the 10-sample mean is above 0.05 V while it holds 6 samples of 0.1 V
        // or more: the last such window ends at 41.03 s
        assert!((settle - 1.03).abs() < 1e-9, "{settle}");
        assert_eq!(f[2], None);
    }
}
