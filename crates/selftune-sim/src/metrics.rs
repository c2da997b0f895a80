//! Performance metrics computed from traces.
//!
//! Every function takes sample times `t_k` and values, and a start time
//! `from` (for a disturbance at 5 s, `from = 5.0`); samples before it are
//! ignored. With the error `e_k = y_k − w_k`:
//!
//! - **peak deviation** `max |e_k|` (and its sign and time); the
//!   **overshoot** of a step response `max(0, (y_peak − y_∞)/(y_∞ − y_0))`;
//! - **settling time** into a band `|e| ≤ δ`, the band absolute (`δ` in the
//!   output's unit) or relative (`δ = fraction·|scale|`, for example 10 % of the
//!   open-loop deviation): the time from `from` to the first sample after
//!   which the error stays inside for good; `None` if it is outside at the end;
//! - **rise time** from 10 % to 90 % of a step (linear interpolation between samples);
//! - **IAE** `∫|e|dt` and **ISE** `∫e²dt` by the trapezoidal rule;
//! - **peak** and **steady** control (the mean over a final window) and the
//!   control's **total variation** `Σ|u_k − u_{k−1}|`;
//! - the **fallback share**: of the samples after the loop closed (the
//!   controller no longer [warming up](Health::WARMING_UP)), the share the law
//!   spent in [fallback](Health::FALLBACK) — a [`FallbackSummary`]. Above
//!   [`STALL_SHARE`] the run is *stalled*: the law held or fell back instead
//!   of controlling, typically because nothing excited the estimator.

use selftune_core::Health;

use crate::Trace;

/// The share of the closed-loop samples spent in fallback above which a run
/// is reported as stalled ([`FallbackSummary::is_stalled`]): one half.
pub const STALL_SHARE: f64 = 0.5;

/// How many samples after the loop closed the controller spent in fallback.
///
/// A sample counts as closed-loop once the controller's [`Health`] no longer
/// reports [`WARMING_UP`](Health::WARMING_UP); it counts as fallback when the
/// health reports [`FALLBACK`](Health::FALLBACK) (the law held its input or
/// returned `u*` instead of dividing by a near-zero gain). An open-loop run
/// has no closed-loop samples.
///
/// # Examples
///
/// ```
/// use selftune_core::Health;
/// use selftune_sim::metrics::FallbackSummary;
///
/// let health = [Health::WARMING_UP, Health::FALLBACK, Health::FALLBACK, Health::NONE];
/// let s = FallbackSummary::from_health(&health);
/// assert_eq!((s.closed_samples, s.fallback_samples), (3, 2));
/// assert!(s.is_stalled()); // 2 of 3 > one half
/// assert_eq!(
///     s.to_string(),
///     "the law was in fallback for 2 of the 3 samples after the loop closed (67 %)"
/// );
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct FallbackSummary {
    /// The samples after the loop closed (not warming up).
    pub closed_samples: usize,
    /// Of those, the samples with [`Health::FALLBACK`].
    pub fallback_samples: usize,
}

impl FallbackSummary {
    /// Counts a trace's health column.
    pub fn from_health(health: &[Health]) -> Self {
        let mut s = Self::default();
        for &h in health {
            s.count(h);
        }
        s
    }

    /// Counts one sample's health.
    #[inline]
    pub fn count(&mut self, health: Health) {
        if !health.contains(Health::WARMING_UP) {
            self.closed_samples += 1;
            if health.contains(Health::FALLBACK) {
                self.fallback_samples += 1;
            }
        }
    }

    /// `fallback_samples / closed_samples`; `None` with no closed-loop sample.
    pub fn share(&self) -> Option<f64> {
        (self.closed_samples > 0).then(|| self.fallback_samples as f64 / self.closed_samples as f64)
    }

    /// Whether the law spent more than [`STALL_SHARE`] of the closed-loop
    /// samples in fallback.
    pub fn is_stalled(&self) -> bool {
        self.share().is_some_and(|s| s > STALL_SHARE)
    }
}

impl core::fmt::Display for FallbackSummary {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "the law was in fallback for {} of the {} samples after the loop closed ({:.0} %)",
            self.fallback_samples,
            self.closed_samples,
            100.0 * self.share().unwrap_or(0.0)
        )
    }
}

fn start(time: &[f64], from: f64) -> usize {
    time.partition_point(|&t| t < from - 1e-12)
}

/// The largest deviation from a target.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Peak {
    /// When it happened (s).
    pub time: f64,
    /// The signed deviation `y − target` there.
    pub deviation: f64,
}

/// `max |y_k − target_k|` for `t_k ≥ from`; `None` with no sample there.
///
/// # Examples
///
/// ```
/// use selftune_sim::metrics::peak_deviation;
///
/// let t = [0.0, 1.0, 2.0, 3.0];
/// let y = [0.0, 1.5, -2.0, 0.5];
/// let p = peak_deviation(&t, &y, &[0.0; 4], 0.0).unwrap();
/// assert_eq!((p.time, p.deviation), (2.0, -2.0));
/// ```
///
/// # Panics
///
/// If the slices' lengths differ.
pub fn peak_deviation(time: &[f64], y: &[f64], target: &[f64], from: f64) -> Option<Peak> {
    assert!(time.len() == y.len() && y.len() == target.len());
    let k0 = start(time, from);
    (k0..time.len())
        .map(|k| Peak {
            time: time[k],
            deviation: y[k] - target[k],
        })
        .fold(None, |best: Option<Peak>, p| match best {
            Some(b) if b.deviation.abs() >= p.deviation.abs() => Some(b),
            _ => Some(p),
        })
}

/// The overshoot of a step response from `initial` to `final_value`, as a
/// fraction of the step: `max(0, (peak − final)/(final − initial))` where the
/// peak is the extremum in the step's direction for `t ≥ from`.
///
/// Returns `None` for a zero step or no sample.
///
/// # Examples
///
/// ```
/// use selftune_sim::metrics::step_overshoot;
///
/// let t = [0.0, 1.0, 2.0, 3.0];
/// let y = [0.0, 1.2, 0.95, 1.0];
/// assert!((step_overshoot(&t, &y, 0.0, 1.0, 0.0).unwrap() - 0.2).abs() < 1e-12);
/// ```
pub fn step_overshoot(
    time: &[f64],
    y: &[f64],
    initial: f64,
    final_value: f64,
    from: f64,
) -> Option<f64> {
    let step = final_value - initial;
    if step == 0.0 || !step.is_finite() {
        return None;
    }
    let k0 = start(time, from);
    let sign = step.signum();
    let peak = y[k0.min(y.len())..]
        .iter()
        .map(|v| sign * v)
        .fold(f64::NEG_INFINITY, f64::max);
    if peak == f64::NEG_INFINITY {
        return None;
    }
    Some(((peak - sign * final_value) / step.abs()).max(0.0))
}

/// A settling band `|y − target| ≤ δ`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "snake_case"))]
pub enum Band {
    /// `δ` in the output's unit.
    Absolute {
        /// The half-width δ.
        half_width: f64,
    },
    /// `δ = fraction·|scale|` (for example 10 % of the open-loop deviation).
    Relative {
        /// The fraction.
        fraction: f64,
        /// What it is a fraction of.
        scale: f64,
    },
}

impl Band {
    /// The half-width δ.
    pub fn half_width(&self) -> f64 {
        match *self {
            Band::Absolute { half_width } => half_width.abs(),
            Band::Relative { fraction, scale } => (fraction * scale).abs(),
        }
    }
}

/// The settling time into `band` after `from` (s, counted from `from`):
/// the time of the first sample after which `|y − target|` stays inside the
/// band to the end. `Some(0.0)` if it never leaves; `None` if it is outside at
/// the last sample (not settled).
///
/// # Examples
///
/// ```
/// use selftune_sim::metrics::{settling_time, Band};
///
/// let t = [0.0, 1.0, 2.0, 3.0, 4.0];
/// let y = [0.0, 3.0, 0.5, 1.5, 0.2];
/// let band = Band::Absolute { half_width: 1.0 };
/// assert_eq!(settling_time(&t, &y, &[0.0; 5], band, 0.0), Some(4.0));
/// assert_eq!(settling_time(&t, &y, &[0.0; 5], band, 0.0).map(|s| s), Some(4.0));
/// let late = [0.0, 0.0, 0.0, 0.0, 2.0];
/// assert_eq!(settling_time(&t, &late, &[0.0; 5], band, 0.0), None);
/// ```
///
/// # Panics
///
/// If the slices' lengths differ.
pub fn settling_time(
    time: &[f64],
    y: &[f64],
    target: &[f64],
    band: Band,
    from: f64,
) -> Option<f64> {
    assert!(time.len() == y.len() && y.len() == target.len());
    let k0 = start(time, from);
    if k0 >= time.len() {
        return None;
    }
    let delta = band.half_width();
    // a NaN error is outside the band
    let inside = |k: usize| (y[k] - target[k]).abs() <= delta;
    match (k0..time.len()).rev().find(|&k| !inside(k)) {
        None => Some(0.0),
        Some(k) if k + 1 == time.len() => None,
        Some(k) => Some(time[k + 1] - from),
    }
}

/// The time to go from `lo` to `hi` of a step from `initial` to
/// `final_value` (fractions, usually 0.1 and 0.9), interpolating linearly
/// between samples; `None` if either level is never reached.
///
/// # Examples
///
/// ```
/// use selftune_sim::metrics::rise_time;
///
/// let t: Vec<f64> = (0..=10).map(|k| k as f64).collect();
/// let y: Vec<f64> = t.iter().map(|&t| (t / 10.0).min(1.0)).collect(); // a ramp to 1 at 10 s
/// let r = rise_time(&t, &y, 0.0, 1.0, 0.0, 0.1, 0.9).unwrap();
/// assert!((r - 8.0).abs() < 1e-12);
/// ```
pub fn rise_time(
    time: &[f64],
    y: &[f64],
    initial: f64,
    final_value: f64,
    from: f64,
    lo: f64,
    hi: f64,
) -> Option<f64> {
    let step = final_value - initial;
    if step == 0.0 || !step.is_finite() {
        return None;
    }
    let k0 = start(time, from);
    let crossing = |level: f64| -> Option<f64> {
        let target = initial + level * step;
        let s = step.signum();
        let mut prev: Option<usize> = None;
        for k in k0..y.len() {
            if s * (y[k] - target) >= 0.0 {
                return Some(match prev {
                    Some(j) if y[k] != y[j] => {
                        time[j] + (time[k] - time[j]) * (target - y[j]) / (y[k] - y[j])
                    }
                    _ => time[k],
                });
            }
            prev = Some(k);
        }
        None
    };
    Some(crossing(hi)? - crossing(lo)?)
}

fn trapezoid(time: &[f64], v: &[f64], from: f64, f: impl Fn(f64) -> f64) -> f64 {
    let k0 = start(time, from);
    (k0 + 1..time.len())
        .map(|k| 0.5 * (f(v[k]) + f(v[k - 1])) * (time[k] - time[k - 1]))
        .sum()
}

/// The integral of the absolute error `∫|e| dt` over `t ≥ from` (trapezoidal rule).
///
/// # Examples
///
/// ```
/// use selftune_sim::metrics::iae;
///
/// let t = [0.0, 1.0, 2.0, 3.0];
/// assert_eq!(iae(&t, &[2.0, -2.0, 2.0, 2.0], 0.0), 6.0); // the rule is applied to |e|
/// assert_eq!(iae(&t, &[2.0; 4], 1.0), 4.0);
/// ```
pub fn iae(time: &[f64], error: &[f64], from: f64) -> f64 {
    trapezoid(time, error, from, f64::abs)
}

/// The integral of the squared error `∫e² dt` over `t ≥ from` (trapezoidal rule).
///
/// # Examples
///
/// ```
/// use selftune_sim::metrics::ise;
///
/// let t = [0.0, 1.0, 2.0];
/// assert_eq!(ise(&t, &[3.0, 3.0, 3.0], 0.0), 18.0);
/// ```
pub fn ise(time: &[f64], error: &[f64], from: f64) -> f64 {
    trapezoid(time, error, from, |e| e * e)
}

/// The largest value for `t ≥ from` (`None` with no sample there).
pub fn peak(time: &[f64], u: &[f64], from: f64) -> Option<f64> {
    let k0 = start(time, from);
    u.get(k0..)
        .filter(|s| !s.is_empty())
        .map(|s| s.iter().copied().fold(f64::NEG_INFINITY, f64::max))
}

/// The mean over the last `window` seconds (at least the last sample).
///
/// # Examples
///
/// ```
/// use selftune_sim::metrics::steady_value;
///
/// let t = [0.0, 1.0, 2.0, 3.0];
/// assert_eq!(steady_value(&t, &[9.0, 9.0, 1.0, 3.0], 1.0), Some(2.0));
/// ```
pub fn steady_value(time: &[f64], u: &[f64], window: f64) -> Option<f64> {
    let last = *time.last()?;
    let k0 = start(time, last - window).min(time.len() - 1);
    let s = &u[k0..];
    Some(s.iter().sum::<f64>() / s.len() as f64)
}

/// The total variation `Σ |u_k − u_{k−1}|` over `t ≥ from`.
///
/// # Examples
///
/// ```
/// use selftune_sim::metrics::total_variation;
///
/// let t = [0.0, 1.0, 2.0, 3.0];
/// assert_eq!(total_variation(&t, &[0.0, 2.0, 1.0, 1.0], 0.0), 3.0);
/// ```
pub fn total_variation(time: &[f64], u: &[f64], from: f64) -> f64 {
    let k0 = start(time, from);
    (k0 + 1..u.len()).map(|k| (u[k] - u[k - 1]).abs()).sum()
}

/// What [`LoopMetrics::compute`] measures and against what.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct MetricsConfig {
    /// The start of the evaluation window (s), usually the disturbance time.
    pub from: f64,
    /// The absolute settling band (output unit); 1.0 by default.
    pub band_absolute: f64,
    /// The relative settling band as a fraction of `open_loop_deviation`; 0.1 by default.
    pub band_fraction: f64,
    /// The open-loop deviation the disturbance causes (for relative figures), if known.
    pub open_loop_deviation: Option<f64>,
    /// The window of the steady values at the end of the run (s); 1.0 by default.
    pub steady_window: f64,
}

impl Default for MetricsConfig {
    fn default() -> Self {
        Self {
            from: 0.0,
            band_absolute: 1.0,
            band_fraction: 0.1,
            open_loop_deviation: None,
            steady_window: 1.0,
        }
    }
}

/// The metrics of one run, as written to `metrics.json`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[non_exhaustive]
pub struct LoopMetrics {
    /// The configuration used.
    pub config: MetricsConfig,
    /// The signed peak deviation `y − w` after `from` (output unit).
    pub peak_deviation: Option<f64>,
    /// When it happened (s).
    pub peak_time: Option<f64>,
    /// `|peak deviation| / |open-loop deviation|`, if the latter is given.
    pub relative_peak: Option<f64>,
    /// The largest `y − w` after `from`, floored at zero (output unit).
    pub overshoot: f64,
    /// The settling time into `|y − w| ≤ band_absolute` (s after `from`).
    pub settling_time_absolute: Option<f64>,
    /// The settling time into `|y − w| ≤ band_fraction·|open-loop deviation|`.
    pub settling_time_relative: Option<f64>,
    /// `∫|y − w| dt` after `from`.
    pub iae: f64,
    /// `∫(y − w)² dt` after `from`.
    pub ise: f64,
    /// The largest input after `from`.
    pub peak_input: Option<f64>,
    /// The smallest input after `from`.
    pub min_input: Option<f64>,
    /// The mean input over the final window.
    pub steady_input: Option<f64>,
    /// The mean output over the final window.
    pub steady_output: Option<f64>,
    /// The input's total variation after `from`.
    pub input_total_variation: f64,
    /// The largest `trace(P)` after `from`, if the estimator has a covariance.
    pub max_trace_p: Option<f64>,
    /// The share of the samples after the loop closed (over the whole run,
    /// not only after `from`) that the law spent in fallback; `None` with no
    /// closed-loop sample. Above [`STALL_SHARE`] the run stalled: see
    /// [`FallbackSummary`]. [`compute`](Self::compute) counts the trace's
    /// health column; [`of_run`](Self::of_run) takes the runner's count (which
    /// knows an open-loop run: `None`).
    pub fallback_share: Option<f64>,
    /// What the supervisor decided, for a [supervised](Trace::supervised)
    /// run only (absent from `metrics.json` otherwise).
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub supervisor: Option<SupervisorSummary>,
}

/// The supervisor's decisions over a run, counted from the trace's health
/// (`supervisor` in `metrics.json`).
///
/// # Examples
///
/// ```
/// use selftune_core::Health;
/// use selftune_sim::metrics::SupervisorSummary;
///
/// let b = Health::BACKUP | Health::FALLBACK;
/// let h = [Health::NONE, b, b, Health::MODEL_REJECTED, Health::ADAPTATION_PAUSED, Health::FORGETTING_BOUNDED];
/// let s = SupervisorSummary::from_health(&h, 0.01);
/// assert_eq!((s.switches, s.backup_samples, s.models_rejected, s.adaptation_paused), (2, 2, 1, 1));
/// assert_eq!(s.forgetting_bounded, 1);
/// assert!((s.backup_time - 0.02).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[non_exhaustive]
pub struct SupervisorSummary {
    /// Switches between the adaptive law and the backup (both directions).
    pub switches: u64,
    /// Samples with the backup acting ([`Health::BACKUP`]).
    pub backup_samples: u64,
    /// The time in the backup, s.
    pub backup_time: f64,
    /// Samples on which the design did not get the estimate: it failed the
    /// model check ([`Health::MODEL_REJECTED`]).
    pub models_rejected: u64,
    /// Samples with adaptation paused ([`Health::ADAPTATION_PAUSED`]).
    pub adaptation_paused: u64,
    /// Samples adapted with the forgetting factor raised to the policy's
    /// bound ([`Health::FORGETTING_BOUNDED`]).
    pub forgetting_bounded: u64,
    /// Samples the excitation monitor found poor ([`Health::POORLY_EXCITED`]).
    pub poorly_excited: u64,
    /// Samples with the probing dither on ([`Health::PROBING`]).
    pub probing: u64,
}

impl SupervisorSummary {
    /// Counts a run's health column (sample time `sample_time`, s); the run
    /// starts on the adaptive law.
    pub fn from_health(health: &[Health], sample_time: f64) -> Self {
        let mut s = Self::default();
        let mut previous = false;
        // a supervised loop starts on the adaptive law: a backup at the
        // first sample is a switch
        for h in health {
            let backup = h.contains(Health::BACKUP);
            if backup != previous {
                s.switches += 1;
            }
            previous = backup;
            let count = |flag: Health| u64::from(h.contains(flag));
            s.backup_samples += u64::from(backup);
            s.models_rejected += count(Health::MODEL_REJECTED);
            s.adaptation_paused += count(Health::ADAPTATION_PAUSED);
            s.forgetting_bounded += count(Health::FORGETTING_BOUNDED);
            s.poorly_excited += count(Health::POORLY_EXCITED);
            s.probing += count(Health::PROBING);
        }
        s.backup_time = s.backup_samples as f64 * sample_time;
        s
    }
}

impl LoopMetrics {
    /// Computes the metrics of a trace (the error is `output − reference`).
    ///
    /// # Examples
    ///
    /// On an empty trace every optional figure is `None`:
    ///
    /// ```
    /// use selftune_sim::{LoopMetrics, MetricsConfig, Trace};
    ///
    /// let m = LoopMetrics::compute(&Trace::default(), MetricsConfig::default());
    /// assert_eq!((m.peak_deviation, m.fallback_share), (None, None));
    /// assert_eq!(m.ise, 0.0);
    /// ```
    pub fn compute(trace: &Trace, config: MetricsConfig) -> Self {
        Self::with_fallback(trace, config, FallbackSummary::from_health(&trace.health))
    }

    /// The metrics of a run: [`compute`](Self::compute) on its trace, with
    /// the fallback share the runner counted ([`SimResult::fallback`](crate::SimResult::fallback)).
    pub fn of_run(result: &crate::SimResult, config: MetricsConfig) -> Self {
        Self::with_fallback(&result.trace, config, result.fallback)
    }

    fn with_fallback(trace: &Trace, config: MetricsConfig, fallback: FallbackSummary) -> Self {
        let t = &trace.time;
        let from = config.from;
        let error: Vec<f64> = trace
            .output
            .iter()
            .zip(&trace.reference)
            .map(|(y, w)| y - w)
            .collect();
        let zero = vec![0.0; error.len()];
        let peak_dev = peak_deviation(t, &error, &zero, from);
        let k0 = start(t, from);
        let overshoot = error[k0.min(error.len())..]
            .iter()
            .copied()
            .fold(0.0, f64::max);
        let rel_band = config.open_loop_deviation.map(|d| Band::Relative {
            fraction: config.band_fraction,
            scale: d,
        });
        let neg: Vec<f64> = trace.input.iter().map(|u| -u).collect();
        let max_trace_p = trace.trace_p[k0.min(trace.trace_p.len())..]
            .iter()
            .flatten()
            .copied()
            .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))));
        Self {
            config,
            peak_deviation: peak_dev.map(|p| p.deviation),
            peak_time: peak_dev.map(|p| p.time),
            relative_peak: match (peak_dev, config.open_loop_deviation) {
                (Some(p), Some(d)) if d != 0.0 => Some(p.deviation.abs() / d.abs()),
                _ => None,
            },
            overshoot,
            settling_time_absolute: settling_time(
                t,
                &error,
                &zero,
                Band::Absolute {
                    half_width: config.band_absolute,
                },
                from,
            ),
            settling_time_relative: rel_band.and_then(|b| settling_time(t, &error, &zero, b, from)),
            iae: iae(t, &error, from),
            ise: ise(t, &error, from),
            peak_input: peak(t, &trace.input, from),
            min_input: peak(t, &neg, from).map(|v| -v),
            steady_input: steady_value(t, &trace.input, config.steady_window),
            steady_output: steady_value(t, &trace.output, config.steady_window),
            input_total_variation: total_variation(t, &trace.input, from),
            max_trace_p,
            fallback_share: fallback.share(),
            supervisor: trace.supervised.then(|| {
                let ts = match t[..] {
                    [t0, t1, ..] => t1 - t0,
                    _ => 0.0,
                };
                SupervisorSummary::from_health(&trace.health, ts)
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn grid(dt: f64, end: f64) -> Vec<f64> {
        (0..=((end / dt).round() as usize))
            .map(|k| k as f64 * dt)
            .collect()
    }

    /// A first-order step response y = 1 − e^{−t/τ}: every figure is known in closed form.
    #[test]
    fn first_order_step_has_known_figures() {
        let tau = 0.5;
        let t = grid(1e-3, 10.0);
        let y: Vec<f64> = t.iter().map(|&t| 1.0 - (-t / tau).exp()).collect();
        let e: Vec<f64> = y.iter().map(|y| y - 1.0).collect();
        // 10–90 % rise time τ·ln 9
        let r = rise_time(&t, &y, 0.0, 1.0, 0.0, 0.1, 0.9).unwrap();
        assert_relative_eq!(r, tau * 9f64.ln(), epsilon = 1e-6);
        // no overshoot
        assert_eq!(step_overshoot(&t, &y, 0.0, 1.0, 0.0), Some(0.0));
        // 2 % settling: τ·ln 50 (to the next sample)
        let s = settling_time(
            &t,
            &y,
            &vec![1.0; t.len()],
            Band::Relative {
                fraction: 0.02,
                scale: 1.0,
            },
            0.0,
        )
        .unwrap();
        assert!((s - tau * 50f64.ln()).abs() <= 1e-3 + 1e-9, "{s}");
        // IAE = τ(1 − e^{−T/τ}), ISE = τ/2 (1 − e^{−2T/τ})
        assert_relative_eq!(
            iae(&t, &e, 0.0),
            tau * (1.0 - (-20f64).exp()),
            epsilon = 1e-6
        );
        assert_relative_eq!(ise(&t, &e, 0.0), tau / 2.0, epsilon = 1e-6);
    }

    /// An underdamped second-order step response: the overshoot is e^{−ζπ/√(1−ζ²)}.
    #[test]
    fn second_order_overshoot_matches_theory() {
        let (zeta, wn) = (0.3f64, 2.0f64);
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let phi = (1.0 - zeta * zeta).sqrt().atan2(zeta);
        let t = grid(1e-3, 20.0);
        let y: Vec<f64> = t
            .iter()
            .map(|&t| {
                1.0 - (-zeta * wn * t).exp() * (wd * t + phi).sin() / (1.0 - zeta * zeta).sqrt()
            })
            .collect();
        let expected = (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp();
        let os = step_overshoot(&t, &y, 0.0, 1.0, 0.0).unwrap();
        assert_relative_eq!(os, expected, epsilon = 1e-5);
        // the peak time π/ω_d
        let p = peak_deviation(&t, &y, &vec![1.0; t.len()], 1.2).unwrap();
        assert_relative_eq!(p.time, std::f64::consts::PI / wd, epsilon = 1e-3);
        assert_relative_eq!(p.deviation, expected, epsilon = 1e-5);
    }

    #[test]
    fn control_figures_on_a_square_wave() {
        let t = grid(1.0, 9.0);
        let u: Vec<f64> = (0..10)
            .map(|k| if k % 2 == 0 { 1.0 } else { 3.0 })
            .collect();
        assert_eq!(total_variation(&t, &u, 0.0), 18.0);
        assert_eq!(total_variation(&t, &u, 5.0), 8.0);
        assert_eq!(peak(&t, &u, 0.0), Some(3.0));
        assert_eq!(peak(&t, &u, 100.0), None);
        assert_eq!(steady_value(&t, &u, 3.0), Some(2.0));
    }

    #[test]
    fn settling_handles_edge_cases() {
        let t = grid(1.0, 4.0);
        let inside = [0.1; 5];
        let w = [0.0; 5];
        let b = Band::Absolute { half_width: 0.5 };
        assert_eq!(settling_time(&t, &inside, &w, b, 0.0), Some(0.0));
        assert_eq!(settling_time(&t, &inside, &w, b, 10.0), None);
        let nan = [0.0, f64::NAN, 0.0, 0.0, 0.0];
        assert_eq!(settling_time(&t, &nan, &w, b, 0.0), Some(2.0));
        assert_eq!(
            Band::Relative {
                fraction: 0.1,
                scale: -2.0
            }
            .half_width(),
            0.2
        );
    }
}
