//! The excitation monitor: a windowed information matrix and a cheap lower
//! bound on its inverse condition number.

use alloc::vec;
use alloc::vec::Vec;
use selftune_core::Scalar;

use crate::ControlConfigError;

/// A lower bound on `1/cond(R) = λ_min/λ_max` of a symmetric positive
/// definite `n × n` matrix `R` (row-major in `info`), without an eigen-decomposition:
///
/// `λ_min ≥ det R / (tr R/(n−1))^(n−1)` (the other eigenvalues' product is at
/// most their mean to the power `n−1`, by the AM–GM inequality) and
/// `λ_max ≤ tr R`, so the result is `det R / ((tr R/(n−1))^(n−1) · tr R)`,
/// computed in logarithms from a Cholesky factor (`n³/6` multiply–adds; the
/// factor is written to `scratch`). It is 0 when `R` is not positive definite
/// (a direction without excitation) and 1 for `n = 1` (when `R > 0`); for
/// `R = cI` it is `((n−1)/n)^(n−1)/n`, not 1 (the AM–GM slack).
///
/// # Panics
///
/// If `info` or `scratch` has fewer than `n²` elements.
///
/// # Examples
///
/// ```
/// use selftune_control::supervisor::excitation_measure;
///
/// let mut scratch = [0.0; 4];
/// // diag(1, 100): 1/cond = 0.01; the bound: 100 / (101 · 101) ≈ 0.0098.
/// let m = excitation_measure(&[1.0, 0.0, 0.0, 100.0], 2, &mut scratch);
/// assert!(m <= 0.01 && m > 0.0098);
/// // Rank one: no excitation in one direction.
/// assert!(excitation_measure(&[1.0, 1.0, 1.0, 1.0], 2, &mut scratch) < 1e-12);
/// ```
#[track_caller]
pub fn excitation_measure<T: Scalar>(info: &[T], n: usize, scratch: &mut [T]) -> T {
    assert!(
        info.len() >= n * n && scratch.len() >= n * n,
        "an n × n matrix"
    );
    if n == 0 {
        return T::zero();
    }
    let trace = (0..n).fold(T::zero(), |s, i| s + info[i * n + i]);
    if !(trace > T::zero() && trace.is_finite()) {
        return T::zero();
    }
    // Cholesky R = L Lᵀ on R/tr (scaled to avoid overflow), lower triangle in scratch.
    let l = scratch;
    let mut log_det = T::zero();
    for j in 0..n {
        let mut d = info[j * n + j] / trace;
        for k in 0..j {
            d = d - l[j * n + k] * l[j * n + k];
        }
        if d.is_nan() || d <= T::zero() {
            return T::zero();
        }
        let djj = d.sqrt();
        l[j * n + j] = djj;
        log_det = log_det + d.ln();
        for i in (j + 1)..n {
            let mut s = info[i * n + j] / trace;
            for k in 0..j {
                s = s - l[i * n + k] * l[j * n + k];
            }
            l[i * n + j] = s / djj;
        }
    }
    if n == 1 {
        return T::one();
    }
    // With R' = R/tr: det R' / (1/(n−1))^(n−1) / 1.
    let m = T::from(n - 1).unwrap_or_else(T::one);
    (log_det + m * m.ln()).exp().min(T::one())
}

/// A windowed measure of how well the data excite a model of `n`
/// parameters: `R_t = λ_w R_{t−1} + φ_t φ_tᵀ` (an exponential window of about
/// `1/(1 − λ_w)` samples) and [`excitation_measure`] of it, evaluated every
/// `every` samples (the update of `R` is `n²` multiply–adds per sample, the
/// measure a Cholesky factorization).
///
/// Poor excitation is a measure below the threshold. Allocated once; an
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
    n: usize,
    forgetting: T,
    threshold: T,
    every: usize,
    count: usize,
    info: Vec<T>,
    scratch: Vec<T>,
    measure: T,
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
        let w = T::from(window).unwrap_or_else(T::one);
        Ok(Self {
            n,
            forgetting: T::one() - T::one() / w,
            threshold,
            every,
            count: 0,
            info: vec![T::zero(); n * n],
            scratch: vec![T::zero(); n * n],
            measure: T::zero(),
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
        assert_eq!(phi.len(), self.n, "the regressor's length");
        if phi.iter().all(|p| p.is_finite()) {
            let n = self.n;
            for i in 0..n {
                for j in 0..=i {
                    let v = self.forgetting * self.info[i * n + j] + phi[i] * phi[j];
                    self.info[i * n + j] = v;
                    self.info[j * n + i] = v;
                }
            }
        }
        self.count += 1;
        if self.count >= self.every {
            self.count = 0;
            self.measure = excitation_measure(&self.info, self.n, &mut self.scratch);
        }
        self.is_poor()
    }

    /// The last measure (a lower bound on `1/cond` of the windowed information matrix).
    pub fn measure(&self) -> T {
        self.measure
    }

    /// Whether the last measure is below the threshold.
    pub fn is_poor(&self) -> bool {
        self.measure < self.threshold
    }

    /// Forgets the data (as at construction).
    pub fn reset(&mut self) {
        self.info.iter_mut().for_each(|v| *v = T::zero());
        self.count = 0;
        self.measure = T::zero();
    }
}

/// What a self-tuning regulator does while its [`ExcitationMonitor`] finds
/// the data poorly exciting.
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
}

/// The regulator's excitation supervision: an [`ExcitationMonitor`] on the
/// estimator's regressor, what to do while it is poor, and an optional
/// probing dither. Set with
/// [`SelfTuningRegulatorBuilder::excitation`](crate::SelfTuningRegulatorBuilder::excitation);
/// validated when the regulator is built.
///
/// Defaults: a 200-sample window, poor below `1e-8`, evaluated every 10
/// samples, [`OnPoorExcitation::Continue`], no dither.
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
            window: 200,
            threshold: T::from(1e-8).unwrap_or_else(T::zero),
            every: 10,
            on_poor: OnPoorExcitation::Continue,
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

    /// Poor below this [`excitation_measure`] (in `[0, 1]`).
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
    /// for a dither amplitude that is negative or not finite, or a hold of 0.
    pub fn monitor(&self, n: usize) -> Result<ExcitationMonitor<T>, ControlConfigError> {
        if !(self.dither >= T::zero() && self.dither.is_finite()) {
            return Err(ControlConfigError::OutOfRange {
                field: "dither",
                range: "[0, ∞)",
                value: self.dither.to_f64().unwrap_or(f64::NAN),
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

    /// The bound against the eigenvalues of 2×2 matrices (closed form).
    #[test]
    fn the_measure_is_a_lower_bound_on_the_inverse_condition_number() {
        let mut scratch = [0.0; 4];
        for &(a, b, c) in &[
            (2.0f64, 0.5, 1.0),
            (1.0, 0.0, 1.0),
            (5.0, 2.0, 1.0),
            (1.0, 0.999, 1.0),
        ] {
            let m = excitation_measure(&[a, b, b, c], 2, &mut scratch);
            let mean = 0.5 * (a + c);
            let r = (0.25 * (a - c) * (a - c) + b * b).sqrt();
            let inv_cond = (mean - r) / (mean + r);
            assert!(m <= inv_cond + 1e-12 && m > 0.0, "{m} vs {inv_cond}");
            // For n = 2 the bound is λ_min λ_max / (λ_min + λ_max)²: within a factor 4.
            assert!(m >= 0.25 * inv_cond - 1e-12, "{m} vs {inv_cond}");
        }
        assert_eq!(excitation_measure(&[0.0; 4], 2, &mut scratch), 0.0);
    }

    /// A constant input on an ARX(2,2) plant flags poor excitation; a PRBS
    /// (±0.5, hold 3 samples) clears it. Threshold 1e-8 over a 200-sample
    /// window: measured 8e-17 with the constant input, 4e-6 with the PRBS.
    #[test]
    fn flags_a_constant_input_and_clears_on_a_prbs() {
        let mut m = ExcitationMonitor::new(4, 200, 1e-8, 1).unwrap();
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
}
