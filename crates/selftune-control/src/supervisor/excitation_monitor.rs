//! The excitation monitor: the project's one excitation measure
//! ([`selftune_kernels::persistent_excitation`]) over a window of the regressors, with a
//! threshold and an evaluation period, and the regulator's policy on it.

use alloc::vec;
use alloc::vec::Vec;
use selftune_core::Scalar;
use selftune_kernels::persistent_excitation::{self as excitation, ExcitationWindow, Window};

use crate::ControlConfigError;

/// A windowed measure of how well the data excite a model of `n`
/// parameters: the core's [`ExcitationWindow`] (`R_t = λ_w R_{t−1} + φ_t φ_tᵀ`,
/// an exponential window of `window` samples, `λ_w = 1 − 1/window`) and its
/// [`excitation_measure`](selftune_kernels::persistent_excitation::excitation_measure)
/// `m`, evaluated every `every` samples (the update of `R` is `n(n+1)/2`
/// multiply–adds per sample, the measure about `n³/2`). `m ≤ 1/κ₂ ≤ n·m` of
/// the unit-diagonal scaled `R` (see [`selftune_kernels::persistent_excitation`]).
///
/// Poor excitation is a measure below the threshold. Before the first
/// evaluation (the first `every` samples, and again after a reset) there is
/// no measure yet, and the data are not called poor. Allocated once; an
/// update does not allocate.
///
/// # Examples
///
/// ```
/// use selftune_control::supervisor::ExcitationMonitor;
///
/// let mut m = ExcitationMonitor::new(2, 100, 1e-3, 1)?;
/// for t in 0..200 {
///     m.update(&[1.0, 1.0]); // the same direction every sample
/// }
/// assert!(m.is_poor());
/// for t in 0..200 {
///     let s = if t % 3 == 0 { 1.0 } else { -1.0 };
///     m.update(&[1.0, s]);
/// }
/// assert!(!m.is_poor());
/// # Ok::<(), selftune_control::ControlConfigError>(())
/// ```
#[derive(Debug, Clone)]
pub struct ExcitationMonitor<T = f64> {
    window: ExcitationWindow<T, Vec<T>>,
    threshold: T,
    every: usize,
    count: usize,
    measure: T,
    evaluated: bool,
}

impl<T: Scalar> ExcitationMonitor<T> {
    /// A monitor of `n` parameters over a window of `window` samples, poor
    /// below `threshold`, evaluated every `every` samples.
    ///
    /// # Errors
    ///
    /// [`ControlConfigError::OutOfRange`] for `n = 0`, `window < 2`, `every = 0`
    /// or a threshold outside `[0, 1]`.
    pub fn new(
        n: usize,
        window: usize,
        threshold: T,
        every: usize,
    ) -> Result<Self, ControlConfigError> {
        let out = |field: &'static str, range: &'static str, value: f64| {
            Err(ControlConfigError::OutOfRange {
                field,
                range,
                value,
            })
        };
        if n == 0 {
            return out("n", "[1, ∞)", 0.0);
        }
        if window < 2 {
            return out("window", "[2, ∞)", window as f64);
        }
        if every == 0 {
            return out("every", "[1, ∞)", 0.0);
        }
        if !(threshold >= T::zero() && threshold <= T::one()) {
            return out(
                "threshold",
                "[0, 1]",
                threshold.to_f64().unwrap_or(f64::NAN),
            );
        }
        let storage = vec![T::zero(); ExcitationWindow::<T, Vec<T>>::storage_len(n)];
        let window = ExcitationWindow::new(n, Window::Samples(window), storage).map_err(|_| {
            ControlConfigError::OutOfRange {
                field: "n",
                range: "[1, ∞)",
                value: n as f64,
            }
        })?;
        Ok(Self {
            window,
            threshold,
            every,
            count: 0,
            measure: T::zero(),
            evaluated: false,
        })
    }

    /// Adds the regressor `φ_t` (a non-finite one is skipped); re-evaluates
    /// the measure every `every` calls. Returns [`is_poor`](Self::is_poor).
    ///
    /// # Panics
    ///
    /// If `phi.len()` is not `n`.
    #[track_caller]
    pub fn update(&mut self, phi: &[T]) -> bool {
        self.window.add(phi);
        self.count += 1;
        if self.count >= self.every {
            self.count = 0;
            self.measure = self.window.measure();
            self.evaluated = true;
        }
        self.is_poor()
    }

    /// The last measure `m` (`m ≤ 1/κ₂ ≤ n·m` of the scaled windowed
    /// information matrix; `0` before the first evaluation).
    pub fn measure(&self) -> T {
        self.measure
    }

    /// Whether the measure has been evaluated since construction or reset.
    pub fn is_evaluated(&self) -> bool {
        self.evaluated
    }

    /// Whether the last measure is below the threshold (`false` before the
    /// first evaluation: no measure is not a poor one).
    pub fn is_poor(&self) -> bool {
        self.evaluated && self.measure < self.threshold
    }

    /// Forgets the data (as at construction).
    pub fn reset(&mut self) {
        self.window.reset();
        self.count = 0;
        self.measure = T::zero();
        self.evaluated = false;
    }
}

/// The default evaluation period of an [`ExcitationPolicy`]'s monitor, samples.
pub const DEFAULT_EVERY: usize = 10;

/// What a self-tuning regulator does while its [`ExcitationMonitor`] finds
/// the data poorly exciting.
///
/// Under exponential forgetting `P` grows like `λ^{−t}` along the
/// directions the data do not excite (covariance wind-up, and then a burst
/// when excitation returns). `Pause` stops it by not updating; `BoundForgetting`
/// keeps updating with the forgetting factor raised to its bound (default 1:
/// no forgetting, so `P` cannot grow: with `λ = 1` every update makes `P`
/// smaller or leaves it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum OnPoorExcitation {
    /// Keep adapting (only the health says so). The default: the paper's
    /// loops adapt throughout, and an estimator with a guard (the RLS
    /// excitation-dependent forgetting) bounds its own covariance.
    #[default]
    Continue,
    /// Skip the estimator's update while excitation is poor (the estimate
    /// and its covariance are kept: no covariance wind-up under forgetting).
    Pause,
    /// Keep adapting with the estimator's forgetting factor raised to the
    /// policy's [`forgetting_bound`](ExcitationPolicy::forgetting_bound)
    /// (`λ ← max(λ, bound)`) while excitation is poor; the factor is
    /// restored when it clears ([`Health::FORGETTING_BOUNDED`](selftune_core::Health::FORGETTING_BOUNDED)
    /// meanwhile). It needs an estimator with a changeable forgetting factor
    /// ([`Forgetting`](selftune_core::Forgetting)), so it is selected only by
    /// [`SelfTuningRegulatorBuilder::excitation_bounding_forgetting`](crate::SelfTuningRegulatorBuilder::excitation_bounding_forgetting),
    /// which exists only for such an estimator: the token cannot be made elsewhere.
    BoundForgetting(ForgettingToken),
}

/// The proof that [`OnPoorExcitation::BoundForgetting`] was selected for an
/// estimator with a changeable forgetting factor (made only by
/// [`SelfTuningRegulatorBuilder::excitation_bounding_forgetting`](crate::SelfTuningRegulatorBuilder::excitation_bounding_forgetting)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ForgettingToken(pub(crate) ());

/// The regulator's excitation supervision: an [`ExcitationMonitor`] on the
/// estimator's regressor, what to do while it is poor, and an optional
/// probing dither. Set with
/// [`SelfTuningRegulatorBuilder::excitation`](crate::SelfTuningRegulatorBuilder::excitation);
/// validated when the regulator is built.
///
/// Defaults: a [`DEFAULT_WINDOW`](excitation::DEFAULT_WINDOW) `= 200`-sample
/// window, poor below [`DEFAULT_THRESHOLD`](excitation::DEFAULT_THRESHOLD)
/// `= 1e-4` (the project's one measure and threshold, as `selftune
/// identify`'s report), evaluated every 10 samples,
/// [`OnPoorExcitation::Continue`], a forgetting bound of 1 (used only by
/// [`OnPoorExcitation::BoundForgetting`]), no dither.
///
/// # Examples
///
/// ```
/// use selftune_control::supervisor::{ExcitationPolicy, OnPoorExcitation};
///
/// let p = ExcitationPolicy::new()
///     .on_poor(OnPoorExcitation::Pause)
///     .dither(0.5, 3);
/// assert_eq!(p.dither_amplitude(), 0.5);
/// assert_eq!(p.window_samples(), 200);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExcitationPolicy<T = f64> {
    window: usize,
    threshold: T,
    every: usize,
    on_poor: OnPoorExcitation,
    forgetting_bound: T,
    dither: T,
    dither_hold: u32,
}

impl<T: Scalar> Default for ExcitationPolicy<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Scalar> ExcitationPolicy<T> {
    /// The defaults (see the type).
    pub fn new() -> Self {
        Self {
            window: excitation::DEFAULT_WINDOW,
            threshold: T::from(excitation::DEFAULT_THRESHOLD).unwrap_or_else(T::zero),
            every: DEFAULT_EVERY,
            on_poor: OnPoorExcitation::Continue,
            forgetting_bound: T::one(),
            dither: T::zero(),
            dither_hold: 1,
        }
    }

    /// The monitor's window (samples; at least 2).
    #[must_use]
    pub fn window(mut self, samples: usize) -> Self {
        self.window = samples;
        self
    }

    /// Poor below this [`excitation_measure`](selftune_kernels::persistent_excitation::excitation_measure) (in `[0, 1]`).
    #[must_use]
    pub fn threshold(mut self, threshold: T) -> Self {
        self.threshold = threshold;
        self
    }

    /// The measure is re-evaluated every `samples` samples (at least 1).
    #[must_use]
    pub fn every(mut self, samples: usize) -> Self {
        self.every = samples;
        self
    }

    /// What to do while excitation is poor.
    #[must_use]
    pub fn on_poor(mut self, action: OnPoorExcitation) -> Self {
        self.on_poor = action;
        self
    }

    /// [`OnPoorExcitation::BoundForgetting`] with `λ ← max(λ, bound)`
    /// (the regulator builder's
    /// [`excitation_bounding_forgetting`](crate::SelfTuningRegulatorBuilder::excitation_bounding_forgetting)).
    pub(crate) fn bounding_forgetting(mut self, bound: T) -> Self {
        self.on_poor = OnPoorExcitation::BoundForgetting(ForgettingToken(()));
        self.forgetting_bound = bound;
        self
    }

    /// The forgetting factor [`OnPoorExcitation::BoundForgetting`] raises
    /// the estimator's to while excitation is poor (default 1).
    pub fn forgetting_bound(&self) -> T {
        self.forgetting_bound
    }

    /// While excitation is poor, add `±amplitude` (input units, a PRBS that
    /// holds each level `hold` samples) to the command, before the actuator
    /// limits (0: no dither, the default).
    #[must_use]
    pub fn dither(mut self, amplitude: T, hold: u32) -> Self {
        self.dither = amplitude;
        self.dither_hold = hold;
        self
    }

    /// The window, samples.
    pub fn window_samples(&self) -> usize {
        self.window
    }

    /// The evaluation period, samples (the first evaluation is at the
    /// `every`-th sample after construction or reset).
    pub fn evaluation_period(&self) -> usize {
        self.every
    }

    /// The dither's amplitude (0: none).
    pub fn dither_amplitude(&self) -> T {
        self.dither
    }

    /// What to do while excitation is poor.
    pub fn action(&self) -> OnPoorExcitation {
        self.on_poor
    }

    /// The monitor of `n` regressors.
    ///
    /// # Errors
    ///
    /// [`ControlConfigError::OutOfRange`] as [`ExcitationMonitor::new`], or
    /// for a dither amplitude that is negative or not finite, a hold of 0,
    /// or a forgetting bound outside `(0, 1]`.
    pub fn monitor(&self, n: usize) -> Result<ExcitationMonitor<T>, ControlConfigError> {
        if !(self.dither >= T::zero() && self.dither.is_finite()) {
            return Err(ControlConfigError::OutOfRange {
                field: "dither",
                range: "[0, ∞)",
                value: self.dither.to_f64().unwrap_or(f64::NAN),
            });
        }
        if !(self.forgetting_bound > T::zero() && self.forgetting_bound <= T::one()) {
            return Err(ControlConfigError::OutOfRange {
                field: "forgetting_bound",
                range: "(0, 1]",
                value: self.forgetting_bound.to_f64().unwrap_or(f64::NAN),
            });
        }
        if self.dither_hold == 0 {
            return Err(ControlConfigError::OutOfRange {
                field: "dither_hold",
                range: "[1, ∞)",
                value: 0.0,
            });
        }
        ExcitationMonitor::new(n, self.window, self.threshold, self.every)
    }

    /// The dither's hold, samples.
    pub fn dither_hold(&self) -> u32 {
        self.dither_hold
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A constant input on an ARX(2,2) plant flags poor excitation; a PRBS
    /// (±0.5, hold 3 samples) clears it. Threshold 1e-4 (the default) over a
    /// 200-sample window: measured 8.3e-7 with the constant input (the start's
    /// transient, forgotten as 0.995ᵗ, is what is left), 2.9e-3 with the PRBS.
    /// (With the former AM–GM measure and threshold 1e-8: 8e-17 and 4e-6.)
    #[test]
    fn flags_a_constant_input_and_clears_on_a_prbs() {
        let mut m = ExcitationMonitor::new(4, 200, 1e-4, 1).unwrap();
        let (mut y, mut u) = ([0.0f64; 3], [0.0f64; 3]);
        let mut lfsr = 0b1_0110_1101_u16;
        let mut noise = 0.0f64;
        let mut step = |u_now: f64, y: &mut [f64; 3], u: &mut [f64; 3]| {
            noise = (noise * 1.618 + 0.37).fract();
            u.rotate_right(1);
            u[0] = u_now;
            y.rotate_right(1);
            y[0] = 1.5 * y[1] - 0.7 * y[2] + 0.5 * u[1] + 0.3 * u[2] + 1e-4 * (noise - 0.5);
            [-y[1], -y[2], u[1], u[2]]
        };
        for _ in 0..1000 {
            let phi = step(1.0, &mut y, &mut u);
            m.update(&phi);
        }
        let constant = m.measure();
        assert!(m.is_poor(), "constant input: {constant}");
        for k in 0..1000 {
            if k % 3 == 0 {
                let bit = ((lfsr >> 8) ^ (lfsr >> 4)) & 1;
                lfsr = (lfsr << 1 | bit) & 0x1ff;
            }
            let phi = step(1.0 + if lfsr & 1 == 1 { 0.5 } else { -0.5 }, &mut y, &mut u);
            m.update(&phi);
        }
        assert!(!m.is_poor(), "PRBS: {} (constant: {constant})", m.measure());
    }

    /// Before its first evaluation (the first `every` samples, and again
    /// after a reset) the monitor has no measure and does not call the data
    /// poor, even for data that are: a constant regressor is poor from the
    /// `every`-th sample on.
    #[test]
    fn no_poor_verdict_before_the_first_evaluation() {
        let mut m = ExcitationMonitor::new(2, 50, 1e-4, 10).unwrap();
        for round in 0..2 {
            for k in 1..=30 {
                let poor = m.update(&[1.0, 1.0]);
                assert_eq!(poor, k >= 10, "round {round}, sample {k}");
                assert_eq!(m.is_evaluated(), k >= 10);
            }
            m.reset();
            assert!(!m.is_poor() && !m.is_evaluated());
        }
    }
}
