//! The measured torque as feedforward (issue 30 §4): the paper's +10 %
//! torque step at 5 s on the recommended loop, adaptive, with and without
//! the torque fed forward, over the plan's seeds.
//!
//! Three loops, each the scenario file of the repository that `selftune run`
//! runs, with the plan's seed:
//!
//! - **recommended** — `examples/scenarios/table1_recommended_case3.toml`
//!   (ARX(4, 5, 1), the seed's model, the torque unknown);
//! - **MISO, torque not given** — `examples/scenarios/dwig_torque_feedforward.toml`
//!   (`A Δy = B Δu + D ΔT_m + e`, nb = [5, 2], nk = [1, 0], the pre-run's PRBS
//!   on the torque) with the measured-signal channel off: the law holds `v`
//!   at its first value, so D̂ is known but nothing is fed forward;
//! - **MISO, feedforward** — the same file with the channel on.
//!
//! The second and the third differ only in whether the law is given `T_m`:
//! their paired difference is the feedforward's own effect; the first and
//! the second differ in the model and the pre-run. Each run is measured from
//! the step on: the peak of `|y − w|`, the ISE `Σ (y − w)² T_s`, and the
//! settling time — the last time the 0.1 s moving mean of `y − w` is
//! outside [`SETTLE_BAND`] (the noise alone reaches about 0.09 V sample by
//! sample, the step's peak is about 0.15 V).
//!
//! The verdict: feedforward lowers the peak when the mean paired difference
//! (feedforward − torque not given) is below zero by more than two standard
//! errors and by at least [`MIN_EFFECT`]; it is worth its channel against the
//! recommended loop when the same holds for feedforward − recommended.

use std::fmt::Write as _;

use selftune_sim::scenario::Scenario;
use selftune_sim::sweep::par_map;

use super::exec::RunStats;
use super::setup::Plan;
use crate::{Result, StudyError};

/// The recommended loop's scenario file.
pub const RECOMMENDED: &str =
    include_str!("../../../../examples/scenarios/table1_recommended_case3.toml");
/// The feedforward loop's scenario file.
pub const FEEDFORWARD: &str =
    include_str!("../../../../examples/scenarios/dwig_torque_feedforward.toml");
/// The torque step's time, s (both files).
pub const STEP: f64 = 5.0;
/// The band on the 0.1 s moving mean of `y − w` for the settling time, V.
pub const SETTLE_BAND: f64 = 0.05;
/// The smallest mean lowering of the peak that counts, V.
pub const MIN_EFFECT: f64 = 0.002;

/// The three loops, in report order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FfLoop {
    /// The recommended ARX(4, 5, 1) loop.
    Recommended,
    /// The MISO loop without the measured torque.
    NotGiven,
    /// The MISO loop with feedforward.
    Feedforward,
}

impl FfLoop {
    /// Every loop, in report order.
    pub const ALL: [FfLoop; 3] = [FfLoop::Recommended, FfLoop::NotGiven, FfLoop::Feedforward];

    /// The row label.
    pub fn label(self) -> &'static str {
        match self {
            FfLoop::Recommended => "recommended, ARX(4, 5, 1)",
            FfLoop::NotGiven => "MISO, torque not given",
            FfLoop::Feedforward => "MISO, torque fed forward",
        }
    }
}

/// One run's figures from the step on: `[peak, ISE, settling time]`.
pub type Figures = [f64; 3];

/// The runs: one row of figures per seed, per loop of [`FfLoop::ALL`].
#[derive(Debug, Clone, PartialEq)]
pub struct FfRuns {
    /// `(loop, figures in seed order)`.
    pub runs: Vec<(FfLoop, Vec<Figures>)>,
}

/// The figures of one run's trace (see the [module](self)), from [`STEP`] on.
fn figures(time: &[f64], measurement: &[f64], reference: &[f64]) -> Option<Figures> {
    figures_from(time, measurement, reference, STEP)
}

/// The figures of a trace from the time `start` on (see the [module](self)):
/// the peak of `|y − w|`, the ISE `Σ (y − w)² T_s` and the settling time
/// (the last time at or after `start` the 0.1 s moving mean of `y − w` is
/// outside [`SETTLE_BAND`], minus `start`; 0 when it never is). The moving
/// mean reads the samples before `start` where the trace has them. `None`
/// when the trace has fewer than two samples or none at or after `start`.
/// The soak's feedforward comparison measures each of its changes with it.
pub(crate) fn figures_from(
    time: &[f64],
    measurement: &[f64],
    reference: &[f64],
    start: f64,
) -> Option<Figures> {
    let e: Vec<f64> = measurement
        .iter()
        .zip(reference)
        .map(|(y, w)| y - w)
        .collect();
    let from = time.iter().position(|&t| t >= start - 1e-9)?;
    let ts = time.get(1)? - time[0];
    let w = (0.1 / ts).round().max(1.0) as usize;
    let peak = e[from..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let ise = e[from..].iter().map(|v| v * v * ts).sum::<f64>();
    let mut settled = start;
    for k in from.max(w - 1)..e.len() {
        let mean = e[k + 1 - w..=k].iter().sum::<f64>() / w as f64;
        if mean.abs() > SETTLE_BAND {
            settled = time[k];
        }
    }
    Some([peak, ise, settled - start])
}

/// Runs the three loops over the plan's seeds.
///
/// # Errors
///
/// If a scenario does not read, its pre-run or run fails, or a run ends early.
pub fn run(plan: &Plan, stats: &RunStats) -> Result<FfRuns> {
    let jobs: Vec<(FfLoop, u64)> = FfLoop::ALL
        .iter()
        .flat_map(|&l| plan.seeds.iter().map(move |&s| (l, s)))
        .collect();
    let results = par_map(
        &jobs,
        |&(l, seed)| -> Result<Figures> {
            let text = if l == FfLoop::Recommended {
                RECOMMENDED
            } else {
                FEEDFORWARD
            };
            let what = format!("feedforward study, {} (seed {seed})", l.label());
            let s = Scenario::from_toml(text)
                .map_err(|e| StudyError::scenario("feedforward study", e))?
                .with_seed(seed);
            let id = s.identify().map_err(|e| StudyError::run(&what, e))?;
            let mut sim = s
                .simulation(id.as_ref())
                .map_err(|e| StudyError::run(&what, e))?;
            if l == FfLoop::NotGiven {
                sim = sim.measured_signals(std::iter::empty::<String>());
            }
            let result = stats
                .time(|| sim.run())
                .map_err(|e| StudyError::run(&what, e))?;
            if !result.termination.is_finished() {
                return Err(StudyError::run(&what, &result.termination));
            }
            let t = &result.trace;
            figures(&t.time, &t.measurement, &t.reference)
                .ok_or_else(|| StudyError::run(&what, "the trace does not reach the step"))
        },
        &|| {},
    );
    let mut runs: Vec<(FfLoop, Vec<Figures>)> =
        FfLoop::ALL.iter().map(|&l| (l, Vec::new())).collect();
    for ((l, _), r) in jobs.iter().zip(results) {
        if let Some(entry) = runs.iter_mut().find(|x| x.0 == *l) {
            entry.1.push(r?);
        }
    }
    Ok(FfRuns { runs })
}

/// The mean and the sample standard deviation.
fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, v.sqrt())
}

/// The mean paired difference `a − b` of figure `j` and its standard error.
pub fn paired(a: &[Figures], b: &[Figures], j: usize) -> (f64, f64) {
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x[j] - y[j]).collect();
    let (m, sd) = mean_sd(&d);
    (m, sd / (d.len() as f64).sqrt())
}

/// Whether a mean paired difference of the peak `(d, se)` is a lowering:
/// below zero by more than two standard errors and by at least [`MIN_EFFECT`].
pub fn lowers(d: f64, se: f64) -> bool {
    d < -2.0 * se && d < -MIN_EFFECT
}

impl FfRuns {
    fn of(&self, l: FfLoop) -> &[Figures] {
        self.runs
            .iter()
            .find(|x| x.0 == l)
            .map_or(&[][..], |x| &x.1[..])
    }

    /// The verdict line, computed from the paired differences.
    pub fn verdict(&self) -> String {
        let ff = self.of(FfLoop::Feedforward);
        let (d_own, se_own) = paired(ff, self.of(FfLoop::NotGiven), 0);
        let (d_rec, se_rec) = paired(ff, self.of(FfLoop::Recommended), 0);
        let own = if lowers(d_own, se_own) {
            format!(
                "feeding the measured torque forward lowers the peak by {:.1} mV ({:.1} standard errors) against the same MISO loop without it",
                -1e3 * d_own,
                -d_own / se_own
            )
        } else {
            format!(
                "feeding the measured torque forward does not lower the peak measurably against the same MISO loop without it ({:+.1} mV, {:+.1} standard errors; the rule asks for 2 SE and {:.0} mV)",
                1e3 * d_own,
                d_own / se_own.max(1e-300),
                1e3 * MIN_EFFECT
            )
        };
        let rec = if lowers(d_rec, se_rec) {
            format!(
                "the MISO loop with feedforward lowers the recommended loop's peak by {:.1} mV ({:.1} SE)",
                -1e3 * d_rec,
                -d_rec / se_rec
            )
        } else {
            format!(
                "the MISO loop with feedforward does not lower the recommended loop's peak measurably ({:+.1} mV, {:+.1} SE)",
                1e3 * d_rec,
                d_rec / se_rec.max(1e-300)
            )
        };
        format!("**Verdict:** {own}; {rec}.")
    }
}

/// Writes the section.
pub fn section(r: &FfRuns, seeds: usize, s: &mut String) {
    let _ = writeln!(
        s,
        "\n## 8. The measured torque fed forward\n\n\
         The paper's +10 % torque step at {STEP} s, adaptive, over {seeds} seeds, on three loops, each a scenario file of the \
         repository (`selftune run FILE` runs it): the recommended loop `examples/scenarios/table1_recommended_case3.toml`; \
         `examples/scenarios/dwig_torque_feedforward.toml` (the model A Δy = B Δu + D ΔT_m + e, nb = [5, 2], nk = [1, 0], the \
         identification pre-run with a ±1.8 N·m PRBS on the torque so that D̂ is known before the step) with the measured torque \
         withheld from the law; and the same file with it given (GMV with feedforward: the predictable part of D̂v cancelled, v \
         held over the horizon, B̂ not inverted). Figures from the step on: peak |y − w|; ISE Σ(y − w)²Ts; settling, the last \
         time the 0.1 s moving mean of y − w is outside ±{SETTLE_BAND} V after the step. Mean ± standard deviation over the seeds.\n\n\
         | loop | peak \\|y − w\\| (V) | ISE (V²·s) | settling (s) |\n|---|---|---|---|"
    );
    for (l, f) in &r.runs {
        let col = |j: usize| mean_sd(&f.iter().map(|x| x[j]).collect::<Vec<_>>());
        let ((p, ps), (i, is), (t, ts)) = (col(0), col(1), col(2));
        let _ = writeln!(
            s,
            "| {} | {p:.4} ± {ps:.4} | {i:.5} ± {is:.5} | {t:.3} ± {ts:.3} |",
            l.label()
        );
    }
    let _ = writeln!(
        s,
        "\nPaired over the seeds (mean difference, its standard error):\n"
    );
    for (name, a, b) in [
        (
            "fed forward − not given",
            FfLoop::Feedforward,
            FfLoop::NotGiven,
        ),
        (
            "fed forward − recommended",
            FfLoop::Feedforward,
            FfLoop::Recommended,
        ),
        (
            "not given − recommended",
            FfLoop::NotGiven,
            FfLoop::Recommended,
        ),
    ] {
        let (dp, sp) = paired(r.of(a), r.of(b), 0);
        let (di, si) = paired(r.of(a), r.of(b), 1);
        let _ = writeln!(
            s,
            "- {name}: peak {:+.1} mV ± {:.1}, ISE {:+.2e} ± {:.1e} V²·s",
            1e3 * dp,
            1e3 * sp,
            di,
            si
        );
    }
    let _ = writeln!(s, "\n{}", r.verdict());
}

#[cfg(test)]
mod tests {
    use super::*;

    fn runs(ff_peak: f64) -> FfRuns {
        let row = |p: f64, k: usize| [p + 1e-3 * (k % 3) as f64, 0.01, 0.0];
        FfRuns {
            runs: vec![
                (FfLoop::Recommended, (0..20).map(|k| row(0.15, k)).collect()),
                (FfLoop::NotGiven, (0..20).map(|k| row(0.12, k)).collect()),
                (
                    FfLoop::Feedforward,
                    (0..20).map(|k| row(ff_peak + 1e-4 * k as f64, k)).collect(),
                ),
            ],
        }
    }

    /// The verdict follows the numbers: a 10 mV lowering is one, an equal
    /// peak is not, and the recommended comparison flips on its own.
    #[test]
    fn the_verdict_flips_with_the_numbers() {
        let v = runs(0.11).verdict();
        assert!(v.contains("forward lowers the peak by"), "{v}");
        assert!(v.contains("lowers the recommended loop's peak"), "{v}");
        let v = runs(0.12).verdict();
        assert!(
            v.contains("does not lower the peak measurably against the same"),
            "{v}"
        );
        let v = runs(0.16).verdict();
        assert!(
            v.contains("does not lower the recommended loop's peak"),
            "{v}"
        );
    }

    /// The figures of a hand-made trace: a 0.3 V error for 0.2 s after the
    /// step at 5 s, zero otherwise (Ts = 0.01 s).
    #[test]
    fn the_figures_of_a_known_trace() {
        let time: Vec<f64> = (0..1000).map(|k| k as f64 * 0.01).collect();
        let y: Vec<f64> = time
            .iter()
            .map(|&t| {
                if (5.0..5.2 - 1e-9).contains(&t) {
                    0.3
                } else {
                    0.0
                }
            })
            .collect();
        let w = vec![0.0; 1000];
        let [peak, ise, settle] = figures(&time, &y, &w).unwrap();
        assert!((peak - 0.3).abs() < 1e-12);
        // 20 samples of 0.09 V² × 0.01 s
        assert!((ise - 20.0 * 0.09 * 0.01).abs() < 1e-12, "{ise}");
        // the 10-sample mean is above 0.05 V while the window holds two
        // samples of 0.3 V or more: the last such window ends at 5.27 s
        assert!((settle - 0.27).abs() < 1e-9, "{settle}");
    }
}
