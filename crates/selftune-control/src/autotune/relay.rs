//! The relay experiment (Åström & Hägglund 1984): a relay with hysteresis in
//! the loop makes most processes oscillate at the frequency where their phase
//! is `−π + arcsin(ε/a)`.
//!
//! ```text
//! u_t = u₀ + β + d   while high;  switches low  when e_t = w_t − y_t < −ε
//! u_t = u₀ + β − d   while low;   switches high when e_t > ε
//! ```
//!
//! Between two switches is a half-period `h_i`; the experiment ends when the
//! last `N` half-periods (even `N`) give `N − 1` full periods `h_i + h_{i+1}`
//! and amplitudes `(max y − min y)/2` that agree within the relative
//! `tolerance` (the periods also within one sample, their quantization).
//! Then `Tu = 2 Σh / N`, `a` is the mean amplitude, and the describing
//! function of the relay gives the Nyquist point
//!
//! ```text
//! G(iω) ≈ −(π / 4d) (√(a² − ε²) + iε),   ω = 2π / Tu,   Ku = 4d / (π a).
//! ```
//!
//! **The bias.** With `β ≠ 0` the two levels are `d ± β` away from `u₀ + β`;
//! the describing function above uses `d`, the mean of the two, which is
//! exact for the fundamental of a square wave whose duty cycle is 50 % and
//! approximate otherwise (the error grows like `(β/d)²`; keep `|β| ≤ d/2`, the
//! builder refuses more). Over whole periods of the periodic response the
//! means are exact: `K = mean(y − y₀) / mean(u − u₀)`, the static gain,
//! with `y₀` the output at the start (the process must be at rest there).
//!
//! A negative `d` is a reverse-acting process: the relay's direction.
//!
//! **The static-gain step.** When the relay has cancelled its bias
//! (`|mean(u − u₀)| ≤` [`defaults::FIT_INTEGRATING_MEAN_INPUT`]` · |d|`) the
//! means cannot tell an integrator from a self-regulating process whose
//! large gain keeps the mean input small. The experiment then holds
//! `u = u₀ + Δu`, `Δu =` [`defaults::GAIN_STEP_FRACTION`]` · d`, and reads
//! the output's means `m_j` over windows of one relay period `Tu`. From the
//! third window on, with `δ_j = m_j − m_{j−1}` and `q = δ_j/δ_{j−1}`, the
//! Aitken extrapolation `y∞ = m_j + δ_j q/(1 − q)` (exact for a first-order
//! approach) is the final value; the step has **settled** when
//! `0 ≤ q < 1` and the correction `|δ_j q/(1 − q)|` is at most `tolerance ·
//! |y∞ − y₀|`. Then `K = (y∞ − y₀)/Δu` is the static gain
//! ([`RelayResult::step_gain`]) and the input held before the test is
//! restored. An integrator ramps (`q ≈ 1`) and never settles: after
//! [`defaults::GAIN_STEP_MAX_PERIODS`] periods, or as soon as `|y − w|`
//! leaves the band (the held input restored at once, no refusal: the drift
//! is the integrator's evidence), the step ends without a gain and the
//! process is integrating. The step is not counted in `max_duration`; it is
//! not run around a controller.
//!
//! **Around the controller in the loop** ([`RelayBuilder::around`]; Schei,
//! *A method for closed loop automatic tuning of PID controllers*,
//! Automatica 28(3), 1992; Åström & Hägglund, *Advanced PID Control*, §6).
//! The relay moves the set point of the PID `C` already in the loop instead
//! of the process input, so the process is never left uncontrolled:
//!
//! ```text
//! r_t = w_t + β ± d        (the relay, on e_t = w_t − y_t, as above; d > 0, output units)
//! u_t = C(r_t, y_t)        (the existing PID, started bumplessly from u₀)
//! ```
//!
//! The relay then sees the closed loop `T = C G/(1 + C G)` from `r` to `y`,
//! which oscillates where `arg T(iω) = −π + arcsin(ε/a)`; its describing
//! function gives `T(iω) ≈ −(π/4d)(√(a² − ε²) + iε)` (the
//! [`loop_point`](RelayResult::loop_point)), and the process point is
//! recovered as `G(iω) = T/(C(iω)(1 − T))` with `C(iω)` the continuous PID
//! at that frequency ([`nyquist_point`](RelayResult::nyquist_point); the
//! PID's sampling is ignored: at ≥ 20 samples a period its phase error is
//! below `ωTs/2 ≤ 9°` for the integral only, and far less in practice — see
//! the tests). The static gain is read from the means as in the open loop.
//! When the experiment ends (done or refused) the PID keeps running on the
//! plain set point `w`.

#[cfg(not(feature = "std"))]
use num_traits::Float;
use selftune_core::{Controller, Health};

use super::certificate::pid_response;
use super::complex::Complex;
use crate::defaults;
use crate::error::{finite, non_negative, positive, ControlConfigError};
use crate::pid::{Pid, PidGains};
use crate::{Actuator, RegulatorError};

const CAP: usize = defaults::RELAY_MAX_CYCLES + 2;

/// Why a relay experiment ended without a result.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ExperimentRefusal {
    /// `|y − w|` left the safety band: the input held before the test was restored.
    #[error("the output left the band: |y − w| = {deviation} > band {band} at t = {time} s")]
    OutOfBand {
        /// `|y − w|` at the abort.
        deviation: f64,
        /// The band.
        band: f64,
        /// Time into the experiment, s.
        time: f64,
    },
    /// A relay level lies outside the actuator's range.
    #[error("the relay level {level} lies outside the actuator range [{min}, {max}]")]
    InputSaturates {
        /// The level `u₀ + β ± d`.
        level: f64,
        /// Actuator minimum.
        min: f64,
        /// Actuator maximum.
        max: f64,
    },
    /// The plant received another input than the relay's level.
    #[error("the input saturated: the relay asked {commanded}, the plant got {applied}")]
    InputSaturated {
        /// The relay's level.
        commanded: f64,
        /// The input the plant got.
        applied: f64,
    },
    /// The output reached the limit of its range.
    #[error("the output saturated at {value} (range [{min}, {max}])")]
    OutputSaturated {
        /// The output.
        value: f64,
        /// Range minimum.
        min: f64,
        /// Range maximum.
        max: f64,
    },
    /// No oscillation (fewer than three switches) within `max_duration`.
    #[error("no oscillation within {duration} s ({switches} relay switches)")]
    NoOscillation {
        /// `max_duration`, s.
        duration: f64,
        /// Switches seen.
        switches: usize,
    },
    /// The oscillation never became consistent within `max_duration`.
    #[error(
        "the oscillation stayed inconsistent for {duration} s: periods spread {period_spread:.4}, \
         amplitudes {amplitude_spread:.4} (relative; tolerance {tolerance})"
    )]
    Inconsistent {
        /// `max_duration`, s.
        duration: f64,
        /// `(max − min)/mean` of the last periods.
        period_spread: f64,
        /// `(max − min)/mean` of the last amplitudes.
        amplitude_spread: f64,
        /// The tolerance.
        tolerance: f64,
    },
    /// The oscillation is too fast for the sample time.
    #[error("{samples_per_period:.1} samples per period, fewer than {required}: sample faster")]
    TooFewSamples {
        /// `Tu / Ts`.
        samples_per_period: f64,
        /// The least accepted.
        required: f64,
    },
    /// The measurement was not finite.
    #[error("the measurement was not finite")]
    NonFiniteMeasurement,
}

/// What a finished relay experiment measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelayResult {
    /// The oscillation's amplitude `a` (half of peak to peak of `y`).
    pub amplitude: f64,
    /// The period `Tu`, s.
    pub period: f64,
    /// The relay amplitude `d` (signed) and hysteresis `ε` used.
    pub relay_amplitude: f64,
    /// The hysteresis `ε`.
    pub hysteresis: f64,
    /// The bias `β`.
    pub bias: f64,
    /// `mean(u − u₀)` over the last `N` half-periods.
    pub mean_input: f64,
    /// `mean(y − y₀)` over the same samples.
    pub mean_output: f64,
    /// The input held before the test `u₀`.
    pub input_held: f64,
    /// The experiment's duration, s.
    pub duration: f64,
    /// The gains of the PID the relay ran around (`None`: open loop).
    pub around: Option<PidGains>,
    /// `K = (y∞ − y₀)/Δu` from the static-gain step when it ran and
    /// settled (see the [module](self)).
    pub step_gain: Option<f64>,
}

impl RelayResult {
    /// `ω = 2π / Tu`, rad/s.
    pub fn frequency(&self) -> f64 {
        2.0 * core::f64::consts::PI / self.period
    }
    /// The process's direction: the sign of `d`, or around a controller
    /// the sign of its `kp`.
    pub fn direction(&self) -> f64 {
        match self.around {
            Some(g) => g.kp.signum(),
            None => self.relay_amplitude.signum(),
        }
    }
    /// `Ku` (signed like the [`direction`](Self::direction)): in the open
    /// loop `4d / (π a)`, the describing function's ultimate gain, exact in
    /// the limit `ε → 0`; around a controller `1/|G(iω)|` at the recovered
    /// process point (whose phase is not −180°: see
    /// [`nyquist_point`](Self::nyquist_point)).
    pub fn ultimate_gain(&self) -> f64 {
        match self.around {
            None => 4.0 * self.relay_amplitude / (core::f64::consts::PI * self.amplitude),
            Some(_) => {
                let (re, im) = self.nyquist_point();
                self.direction() / re.hypot(im)
            }
        }
    }
    /// The point of what the relay saw, `−(π/4d)(√(a² − ε²) + iε)` as
    /// `(re, im)`: `G(iω)` in the open loop, `T(iω) = CG/(1 + CG)` around a
    /// controller.
    pub fn loop_point(&self) -> (f64, f64) {
        let s = -core::f64::consts::PI / (4.0 * self.relay_amplitude);
        let a = self.amplitude;
        let e = self.hysteresis.min(a);
        (s * (a * a - e * e).sqrt(), s * e)
    }
    /// The process's Nyquist point `G(iω)` as `(re, im)`: the
    /// [`loop_point`](Self::loop_point) in the open loop; around a
    /// controller `T/(C(iω)(1 − T))` with `C` the continuous PID (default
    /// derivative filter).
    pub fn nyquist_point(&self) -> (f64, f64) {
        let (re, im) = self.loop_point();
        match self.around {
            None => (re, im),
            Some(g) => {
                let t = Complex::new(re, im);
                let c = pid_response(g, defaults::DERIVATIVE_FILTER, self.frequency());
                let p = t / (c * (Complex::from(1.0) - t));
                (p.re, p.im)
            }
        }
    }
    /// `K = mean(y − y₀)/mean(u − u₀)`; `None` when the mean input is below
    /// [`defaults::FIT_INTEGRATING_MEAN_INPUT`]` · |d|` (around a controller
    /// `· |d·kp|`, the input the set-point step asks): no gain to read.
    /// A settled static-gain step's [`step_gain`](Self::step_gain) comes first.
    pub fn static_gain(&self) -> Option<f64> {
        if self.step_gain.is_some() {
            return self.step_gain;
        }
        let scale = self.around.map_or(1.0, |g| g.kp.abs());
        let limit = defaults::FIT_INTEGRATING_MEAN_INPUT * self.relay_amplitude.abs() * scale;
        (self.mean_input.abs() > limit).then(|| self.mean_output / self.mean_input)
    }
}

/// The state of an experiment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RelayState {
    /// Running.
    Running,
    /// Finished with a result.
    Done(RelayResult),
    /// Refused; the input held before the test is applied.
    Refused(ExperimentRefusal),
}

/// The relay experiment's configuration; see [`RelayExperiment::builder`].
#[derive(Debug, Clone, Copy)]
pub struct RelayBuilder {
    amplitude: f64,
    sample_time: f64,
    bias: Option<f64>,
    hysteresis: f64,
    cycles: usize,
    tolerance: f64,
    max_duration: Option<f64>,
    band: f64,
    input_held: f64,
    actuator: Actuator<f64>,
    output_range: Option<(f64, f64)>,
    around: Option<PidGains>,
}

impl RelayBuilder {
    /// Runs the relay around a PID with these gains already in the loop (a
    /// closed-loop experiment; see the [module](self)): `d > 0` is then in
    /// output units, the relay's step of the PID's set point. The PID has
    /// the default derivative filter and the [`actuator`](Self::actuator).
    pub fn around(mut self, gains: PidGains) -> Self {
        self.around = Some(gains);
        self
    }
    /// The bias `β` (default `d ·` [`defaults::RELAY_BIAS_FRACTION`]).
    pub fn bias(mut self, bias: f64) -> Self {
        self.bias = Some(bias);
        self
    }
    /// The hysteresis `ε ≥ 0` in output units (default 0).
    pub fn hysteresis(mut self, eps: f64) -> Self {
        self.hysteresis = eps;
        self
    }
    /// The half-periods `N` that must agree (even, 4 to 32; default 6).
    pub fn cycles(mut self, n: usize) -> Self {
        self.cycles = n;
        self
    }
    /// The relative agreement (default 0.02).
    pub fn tolerance(mut self, tol: f64) -> Self {
        self.tolerance = tol;
        self
    }
    /// The longest experiment, s (default `1000 Ts`).
    pub fn max_duration(mut self, t: f64) -> Self {
        self.max_duration = Some(t);
        self
    }
    /// The safety band on `|y − w|` (default ∞).
    pub fn band(mut self, band: f64) -> Self {
        self.band = band;
        self
    }
    /// The input held before the test `u₀` (default 0): the relay's centre,
    /// and the input restored on an abort.
    pub fn input_held(mut self, u0: f64) -> Self {
        self.input_held = u0;
        self
    }
    /// The actuator (default unlimited): a relay level outside it is refused.
    pub fn actuator(mut self, actuator: Actuator<f64>) -> Self {
        self.actuator = actuator;
        self
    }
    /// The output's range: reaching either end is refused as saturation.
    pub fn output_range(mut self, min: f64, max: f64) -> Self {
        self.output_range = Some((min, max));
        self
    }

    /// The relay's bias (default [`defaults::RELAY_BIAS_FRACTION`]·d),
    /// within `|β| ≤ |d|/2`, and the experiment's shape: `hysteresis`,
    /// `cycles`.
    fn checked_bias(&self, d: f64) -> Result<f64, ControlConfigError> {
        let bias = finite(
            "relay_bias",
            self.bias.unwrap_or(d * defaults::RELAY_BIAS_FRACTION),
        )?;
        if bias.abs() > 0.5 * d.abs() {
            return Err(ControlConfigError::OutOfRange {
                field: "relay_bias",
                range: "[−|d|/2, |d|/2]",
                value: bias,
            });
        }
        non_negative("hysteresis", self.hysteresis)?;
        if self.cycles % 2 != 0 || !(4..=defaults::RELAY_MAX_CYCLES).contains(&self.cycles) {
            return Err(ControlConfigError::OutOfRange {
                field: "cycles",
                range: "even, 4 to 32",
                value: self.cycles as f64,
            });
        }
        Ok(bias)
    }

    /// The stopping and safety limits: `tolerance`, `max_duration` (default
    /// 1000 samples, returned), `band`, `input_held`, `output_range`.
    fn checked_limits(&self, ts: f64) -> Result<f64, ControlConfigError> {
        positive("tolerance", self.tolerance)?;
        let max_duration = positive("max_duration", self.max_duration.unwrap_or(1000.0 * ts))?;
        if self.band.is_nan() || self.band <= 0.0 {
            return Err(ControlConfigError::NotPositive {
                field: "band",
                value: self.band,
            });
        }
        finite("input_held", self.input_held)?;
        if let Some((lo, hi)) = self.output_range {
            if lo.is_nan() || hi.is_nan() || lo >= hi {
                return Err(ControlConfigError::EmptyRange {
                    field: "output_range",
                    min: lo,
                    max: hi,
                });
            }
        }
        Ok(max_duration)
    }

    /// The controller the relay runs around (a closed-loop experiment), if
    /// any: its gains checked and built.
    fn inner_controller(&self, d: f64, ts: f64) -> Result<Option<Pid>, ControlConfigError> {
        let Some(g) = self.around else {
            return Ok(None);
        };
        if d < 0.0 {
            return Err(ControlConfigError::OutOfRange {
                field: "relay_amplitude",
                range: "(0, ∞) around a controller (set-point units)",
                value: d,
            });
        }
        if !g.kp.is_finite() || g.kp == 0.0 {
            return Err(ControlConfigError::OutOfRange {
                field: "around_kp",
                range: "(−∞, 0) ∪ (0, ∞)",
                value: g.kp,
            });
        }
        if g.ti.is_nan() || g.ti <= 0.0 {
            return Err(ControlConfigError::NotPositive {
                field: "around_ti",
                value: g.ti,
            });
        }
        non_negative("around_td", g.td)?;
        Ok(Some(Pid::builder(g, ts).actuator(self.actuator).build()?))
    }

    /// Validates and builds.
    ///
    /// # Errors
    ///
    /// [`ControlConfigError`] naming `relay_amplitude` (zero or not finite),
    /// `relay_bias` (`|β| > |d|/2`), `hysteresis`, `cycles` (odd or outside
    /// 4–32), `tolerance`, `max_duration`, `band`, `sample_time`,
    /// `input_held` or `output_range`; for [`around`](Self::around),
    /// `relay_amplitude` (not positive: the relay steps the set point of a
    /// direct-acting closed loop), `around_kp` (zero or not finite),
    /// `around_ti` (not positive) or `around_td` (negative or not finite).
    pub fn build(self) -> Result<RelayExperiment, ControlConfigError> {
        let d = finite("relay_amplitude", self.amplitude)?;
        if d == 0.0 {
            return Err(ControlConfigError::OutOfRange {
                field: "relay_amplitude",
                range: "(−∞, 0) ∪ (0, ∞)",
                value: d,
            });
        }
        let ts = positive("sample_time", self.sample_time)?;
        let bias = self.checked_bias(d)?;
        let max_duration = self.checked_limits(ts)?;
        let inner = self.inner_controller(d, ts)?;
        Ok(RelayExperiment {
            inner,
            cfg: RelayBuilder {
                bias: Some(bias),
                max_duration: Some(max_duration),
                ..self
            },
            state: RelayState::Running,
            k: 0,
            y0: f64::NAN,
            high: true,
            switches: 0,
            last_switch: 0,
            cur: HalfPeriod::EMPTY,
            ring: [HalfPeriod::EMPTY; CAP],
            command: self.input_held,
            health: Health::NONE,
            gain_step: None,
        })
    }
}

#[derive(Debug, Clone, Copy)]
struct HalfPeriod {
    samples: usize,
    max: f64,
    min: f64,
    sum_u: f64,
    sum_y: f64,
}

impl HalfPeriod {
    const EMPTY: Self = Self {
        samples: 0,
        max: f64::NEG_INFINITY,
        min: f64::INFINITY,
        sum_u: 0.0,
        sum_y: 0.0,
    };
}

/// A relay experiment behind [`Controller`]: see the [module](self).
///
/// # Examples
///
/// A biased relay on `y_{t+1} = 0.9 y_t + 0.1 u_{t−20}` (a sampled first
/// order with twenty samples of dead time):
///
/// ```
/// use selftune_control::autotune::{RelayExperiment, RelayState};
/// use selftune_core::Controller;
///
/// let mut relay = RelayExperiment::builder(1.0, 0.1).bias(0.2).build()?;
/// let (mut y, mut u_past) = (0.0, [0.0; 20]);
/// while relay.state() == RelayState::Running {
///     let u = relay.control(0.0, y)?;
///     relay.applied(u);
///     y = 0.9 * y + 0.1 * u_past[0];
///     u_past.rotate_left(1);
///     u_past[19] = u;
/// }
/// let RelayState::Done(r) = relay.state() else { panic!("{:?}", relay.state()) };
/// assert!((r.static_gain().unwrap() - 1.0).abs() < 0.05);
/// assert!(r.period > 4.0 && r.period < 8.0, "{}", r.period);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct RelayExperiment {
    cfg: RelayBuilder,
    /// The PID the relay runs around (closed-loop experiment).
    inner: Option<Pid>,
    state: RelayState,
    k: usize,
    y0: f64,
    high: bool,
    switches: usize,
    last_switch: usize,
    cur: HalfPeriod,
    /// The last completed half-periods, `ring[i % CAP]` for the `i`-th.
    ring: [HalfPeriod; CAP],
    command: f64,
    health: Health,
    /// The static-gain step under way: the relay's result waiting for it.
    gain_step: Option<GainStep>,
}

#[derive(Debug, Clone, Copy)]
struct GainStep {
    result: RelayResult,
    du: f64,
    window: usize,
    n: usize,
    sum: f64,
    windows: usize,
    means: [f64; 3],
}

impl RelayExperiment {
    /// A builder for relay amplitude `d` (signed: negative for a
    /// reverse-acting process) at sample time `Ts` (s).
    pub fn builder(relay_amplitude: f64, sample_time: f64) -> RelayBuilder {
        RelayBuilder {
            amplitude: relay_amplitude,
            sample_time,
            bias: None,
            hysteresis: 0.0,
            cycles: defaults::RELAY_CYCLES,
            tolerance: defaults::RELAY_TOLERANCE,
            max_duration: None,
            band: f64::INFINITY,
            input_held: 0.0,
            actuator: Actuator::unlimited(),
            output_range: None,
            around: None,
        }
    }

    /// Where the experiment is.
    pub fn state(&self) -> RelayState {
        self.state
    }

    /// The input held before the test `u₀`.
    pub fn input_held(&self) -> f64 {
        self.cfg.input_held
    }

    /// The sample time, s.
    pub fn sample_time(&self) -> f64 {
        self.cfg.sample_time
    }

    /// The longest experiment, s.
    pub fn max_duration(&self) -> f64 {
        self.cfg.max_duration.unwrap_or(f64::INFINITY)
    }

    /// The relay's level: the process input, or around a controller the
    /// offset of its set point from `w`.
    fn level(&self, high: bool) -> f64 {
        let d = self.cfg.amplitude;
        let centre = if self.inner.is_some() {
            0.0
        } else {
            self.cfg.input_held
        };
        let base = centre + self.cfg.bias.unwrap_or(0.0);
        if high {
            base + d
        } else {
            base - d
        }
    }

    fn refuse(&mut self, why: ExperimentRefusal) -> f64 {
        self.state = RelayState::Refused(why);
        self.command = self.cfg.input_held;
        self.command
    }

    /// The input after the experiment: the held input, or around a
    /// controller the controller on the plain set point.
    fn after(&mut self, w: f64, y: f64) -> f64 {
        if let Some(pid) = self.inner.as_mut() {
            if let Ok(u) = pid.control(w, y) {
                self.command = u;
            }
        }
        self.command
    }

    /// One sample of the static-gain step: returns its input, or ends it.
    fn gain_step_sample(&mut self, w: f64, y: f64) -> f64 {
        let Some(mut g) = self.gain_step else {
            return self.command;
        };
        let u0 = self.cfg.input_held;
        let finish = |s: &mut Self, result: RelayResult| {
            s.gain_step = None;
            s.state = RelayState::Done(result);
            s.command = u0;
            u0
        };
        let mut result = g.result;
        result.duration += (g.windows * g.window + g.n) as f64 * self.cfg.sample_time;
        if let Some((lo, hi)) = self.cfg.output_range {
            if y <= lo || y >= hi {
                self.gain_step = None;
                return self.refuse(ExperimentRefusal::OutputSaturated {
                    value: y,
                    min: lo,
                    max: hi,
                });
            }
        }
        if (y - w).abs() > self.cfg.band || g.windows >= defaults::GAIN_STEP_MAX_PERIODS {
            return finish(self, result); // not settled: an integrator
        }
        g.sum += y;
        g.n += 1;
        if g.n == g.window {
            let m = g.sum / g.window as f64;
            g.means = [g.means[1], g.means[2], m];
            g.windows += 1;
            g.n = 0;
            g.sum = 0.0;
            // Skip the first window (the oscillation's end), then Aitken.
            if g.windows >= 4 {
                let (d1, d2) = (g.means[1] - g.means[0], g.means[2] - g.means[1]);
                let q = d2 / d1;
                if d1 != 0.0 && (0.0..1.0).contains(&q) {
                    let correction = d2 * q / (1.0 - q);
                    let y_inf = m + correction;
                    if correction.abs() <= self.cfg.tolerance * (y_inf - self.y0).abs() {
                        result.step_gain = Some((y_inf - self.y0) / g.du);
                        return finish(self, result);
                    }
                }
            }
        }
        self.gain_step = Some(g);
        u0 + g.du
    }

    /// One sample of the running experiment: returns the relay's level.
    fn step(&mut self, w: f64, y: f64) -> f64 {
        if self.gain_step.is_some() {
            return self.gain_step_sample(w, y);
        }
        let time = self.k as f64 * self.cfg.sample_time;
        if self.k == 0 {
            if let Some(u) = self.start(w, y) {
                return u;
            }
        }
        if let Some(u) = self.check_safety(w, y, time) {
            return u;
        }
        // The relay, with the direction of d folded into the error.
        let e = (w - y) * self.cfg.amplitude.signum();
        let eps = self.cfg.hysteresis;
        let switch = (self.high && e < -eps) || (!self.high && e > eps);
        if switch {
            if let Some(u) = self.switch(w, y, time) {
                return u;
            }
        }
        if time >= self.max_duration() {
            return self.give_up();
        }
        let level = self.level(self.high);
        let u = match self.inner.as_mut() {
            None => level,
            Some(pid) => pid.control(w + level, y).unwrap_or(self.cfg.input_held),
        };
        self.cur.max = self.cur.max.max(y);
        self.cur.min = self.cur.min.min(y);
        self.cur.sum_u += u - self.cfg.input_held;
        self.cur.sum_y += y - self.y0;
        u
    }

    /// The first sample: the output at rest, the inner controller's bumpless
    /// start, the relay's levels against the actuator (a refusal's command
    /// if one saturates) and the relay's first direction.
    fn start(&mut self, w: f64, y: f64) -> Option<f64> {
        self.y0 = y;
        if let Some(pid) = self.inner.as_mut() {
            pid.initialize_bumpless(w, y, self.cfg.input_held);
        }
        for high in [true, false] {
            if self.inner.is_some() {
                break; // set-point levels: the PID's actuator clamps its input
            }
            let level = self.level(high);
            if self.cfg.actuator.clamp(level) != level {
                return Some(self.refuse(ExperimentRefusal::InputSaturates {
                    level,
                    min: self.cfg.actuator.min(),
                    max: self.cfg.actuator.max(),
                }));
            }
        }
        self.high = w - y >= 0.0;
        None
    }

    /// The safety band `|y − w| ≤ band` and the output range: a refusal's
    /// command when either is left.
    fn check_safety(&mut self, w: f64, y: f64, time: f64) -> Option<f64> {
        if (y - w).abs() > self.cfg.band {
            return Some(self.refuse(ExperimentRefusal::OutOfBand {
                deviation: (y - w).abs(),
                band: self.cfg.band,
                time,
            }));
        }
        if let Some((lo, hi)) = self.cfg.output_range {
            if y <= lo || y >= hi {
                return Some(self.refuse(ExperimentRefusal::OutputSaturated {
                    value: y,
                    min: lo,
                    max: hi,
                }));
            }
        }
        None
    }

    /// A relay switch: the half-period just ended goes into the ring, and
    /// when the last ones agree the experiment ends (the held input's
    /// command) or goes on to the static-gain step.
    fn switch(&mut self, w: f64, y: f64, time: f64) -> Option<f64> {
        self.high = !self.high;
        if self.switches > 0 {
            self.cur.samples = self.k - self.last_switch;
            self.ring[(self.switches - 1) % CAP] = self.cur;
            if let Some(done) = self.check(time) {
                if self.inner.is_none() && done.static_gain().is_none() {
                    let ts = self.cfg.sample_time;
                    self.gain_step = Some(GainStep {
                        result: done,
                        du: defaults::GAIN_STEP_FRACTION * self.cfg.amplitude,
                        window: num_traits::Float::round(done.period / ts).max(1.0) as usize,
                        n: 0,
                        sum: 0.0,
                        windows: 0,
                        means: [0.0; 3],
                    });
                    return Some(self.gain_step_sample(w, y));
                }
                self.state = RelayState::Done(done);
                self.command = self.cfg.input_held;
                return Some(self.command);
            }
        }
        self.switches += 1;
        self.last_switch = self.k;
        self.cur = HalfPeriod::EMPTY;
        None
    }

    fn give_up(&mut self) -> f64 {
        let duration = self.max_duration();
        let complete = self.switches.saturating_sub(1);
        let why = if self.switches < 3 {
            ExperimentRefusal::NoOscillation {
                duration,
                switches: self.switches,
            }
        } else {
            let n = complete.min(self.cfg.cycles);
            let (p, a) = self.spreads(complete, n);
            ExperimentRefusal::Inconsistent {
                duration,
                period_spread: p.0,
                amplitude_spread: a.0,
                tolerance: self.cfg.tolerance,
            }
        };
        self.refuse(why)
    }

    /// The relative spreads `(max − min)/mean` and means of the full periods
    /// (in samples) and amplitudes formed by the last `n` of `complete`
    /// half-periods.
    fn spreads(&self, complete: usize, n: usize) -> ((f64, f64), (f64, f64)) {
        let mut pm = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
        let mut am = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
        let count = n.saturating_sub(1).max(1);
        for i in (complete - n + 1)..complete {
            let (h0, h1) = (self.ring[(i - 1) % CAP], self.ring[i % CAP]);
            let p = (h0.samples + h1.samples) as f64;
            let a = 0.5 * (h0.max.max(h1.max) - h0.min.min(h1.min));
            pm = (pm.0.min(p), pm.1.max(p), pm.2 + p / count as f64);
            am = (am.0.min(a), am.1.max(a), am.2 + a / count as f64);
        }
        (((pm.1 - pm.0) / pm.2, pm.2), ((am.1 - am.0) / am.2, am.2))
    }

    /// After a completed half-period: the result if the last `N` agree.
    fn check(&mut self, time: f64) -> Option<RelayResult> {
        let complete = self.switches; // half-periods completed so far
        let n = self.cfg.cycles;
        if complete < n + 1 {
            return None; // the first half-period is a transient: skip it
        }
        let ((p_spread, p_mean), (a_spread, a_mean)) = self.spreads(complete, n);
        let tol = self.cfg.tolerance;
        // The amplitude of a sampled sine is read low by up to 1 − cos(π/m)
        // for m samples a period: allow that on top of the tolerance.
        let a_quant = 1.0 - (core::f64::consts::PI / p_mean).cos();
        if p_spread > tol + 1.0 / p_mean || a_spread > tol + a_quant {
            return None;
        }
        let ts = self.cfg.sample_time;
        let (mut samples, mut su, mut sy) = (0usize, 0.0, 0.0);
        for i in (complete - n)..complete {
            let h = self.ring[i % CAP];
            samples += h.samples;
            su += h.sum_u;
            sy += h.sum_y;
        }
        let period = 2.0 * samples as f64 * ts / n as f64;
        if period / ts < defaults::RELAY_MIN_SAMPLES_PER_PERIOD {
            self.state = RelayState::Refused(ExperimentRefusal::TooFewSamples {
                samples_per_period: period / ts,
                required: defaults::RELAY_MIN_SAMPLES_PER_PERIOD,
            });
            return None;
        }
        Some(RelayResult {
            amplitude: a_mean,
            period,
            relay_amplitude: self.cfg.amplitude,
            hysteresis: self.cfg.hysteresis,
            bias: self.cfg.bias.unwrap_or(0.0),
            mean_input: su / samples as f64,
            mean_output: sy / samples as f64,
            input_held: self.cfg.input_held,
            duration: time,
            around: self.cfg.around,
            step_gain: None,
        })
    }
}

impl Controller<f64> for RelayExperiment {
    type Error = RegulatorError;

    /// The relay's level while running; the input held before the test once
    /// done or refused.
    ///
    /// # Errors
    ///
    /// [`RegulatorError::NonFiniteReference`] for a non-finite reference. A
    /// non-finite measurement refuses the experiment
    /// ([`ExperimentRefusal::NonFiniteMeasurement`]).
    fn control(&mut self, reference: f64, measurement: f64) -> Result<f64, RegulatorError> {
        if !reference.is_finite() {
            return Err(RegulatorError::NonFiniteReference);
        }
        self.health = Health::NONE;
        if self.state != RelayState::Running {
            return Ok(self.after(reference, measurement));
        }
        if !measurement.is_finite() {
            self.health.insert(Health::MEASUREMENT_REJECTED);
            return Ok(self.refuse(ExperimentRefusal::NonFiniteMeasurement));
        }
        let u = self.step(reference, measurement);
        if self.state != RelayState::Running {
            // Restore the held input (TooFewSamples is set inside `check`),
            // or around a controller hand the loop back to it.
            self.command = self.cfg.input_held;
            return Ok(self.after(reference, measurement));
        }
        self.command = u;
        self.k += 1;
        Ok(u)
    }

    fn applied(&mut self, u: f64) {
        if let Some(pid) = self.inner.as_mut() {
            pid.applied(u);
        }
        // Injected input noise below 1 % of |d| is not saturation.
        let slack = 0.01 * self.cfg.amplitude.abs();
        if self.state == RelayState::Running && self.k > 0 && (u - self.command).abs() > slack {
            let commanded = self.command;
            self.refuse(ExperimentRefusal::InputSaturated {
                commanded,
                applied: u,
            });
        }
    }

    fn reset(&mut self) {
        if let Ok(fresh) = self.cfg.build() {
            *self = fresh;
        }
    }

    fn health(&self) -> Health {
        self.health
    }
}
