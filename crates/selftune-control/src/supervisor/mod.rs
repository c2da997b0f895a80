//! Supervision of a self-tuning loop (Isermann's "jacketing"): checks around
//! the estimator and the design that decide which model to trust and when to
//! hand over to a safe controller.
//!
//! The parts, each usable alone:
//!
//! - the Schur–Cohn (Jury) test of the core,
//!   [`selftune_kernels::schur_cohn::is_schur_stable`]: roots inside
//!   a radius decided from the coefficients, without a root finder;
//! - [`ModelCheck`]: a candidate model passes if `b̂₀` has the stated sign and
//!   size and every polynomial of a list (the closed loop `B + ρA` of a GMV
//!   law, a design's own closed-loop polynomial, `Ĉ` of an ARMAX model) is
//!   Schur stable inside its radius — one mechanism for all of them;
//! - [`ExcitationMonitor`]: the project's one excitation measure
//!   ([`selftune_kernels::persistent_excitation`]: a windowed information matrix and the
//!   inverse Frobenius condition number of its scaling, within a factor `n`
//!   of `1/κ₂`) with a threshold;
//! - [`Supervised`]: any adaptive [`Controller`](selftune_core::Controller) with a backup controller (the
//!   PI baseline), a performance watch, and bumpless transfer between them
//!   with hysteresis.
//!
//! `docs/control.md` ("Supervision") gives each check, its thresholds and
//! their defaults.

mod excitation_monitor;
pub mod gate;
#[cfg(test)]
mod jury;
mod supervised;
mod supervisor_config;

pub use excitation_monitor::{
    ExcitationMonitor, ExcitationPolicy, ForgettingToken, OnPoorExcitation, DEFAULT_EVERY,
};
pub use gate::{GateConfig, GateVerdict, OutlierGate, MAX_CONFIRM_OUTPUT, MAX_GATED_RUN};
pub use supervised::{Supervised, SupervisorState, SIGNAL_NAMES};
pub use supervisor_config::{OnBurst, SupervisorConfig, SupervisorCounts};

use selftune_core::Scalar;
use selftune_kernels::schur_cohn::{is_schur_stable, is_schur_stable_in};

/// Why a model was not used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ModelRejection {
    /// `b̂₀` has the wrong sign.
    B0Sign,
    /// `|b̂₀|` is below the minimum.
    B0Small,
    /// `|b̂₀|` is above the maximum.
    B0Large,
    /// The polynomial at this index of the list has a root outside its radius.
    Unstable(usize),
    /// The static gain `B̂(1)/Â(1)` has the wrong sign (or is not finite).
    GainSign,
}

impl core::fmt::Display for ModelRejection {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::B0Sign => f.write_str("b0 has the wrong sign"),
            Self::B0Small => f.write_str("|b0| is below its minimum"),
            Self::B0Large => f.write_str("|b0| is above its maximum"),
            Self::Unstable(i) => write!(f, "polynomial {i} has a root outside its radius"),
            Self::GainSign => f.write_str("the static gain has the wrong sign"),
        }
    }
}

/// The checks a new estimate must pass before it is used, and when to run
/// them.
///
/// # Examples
///
/// The closed loop of a GMV law on `A = 1 − 0.9q⁻¹`, `B = 0.5` with ρ = 0.1 is
/// `B + ρA = 0.6 − 0.09q⁻¹` (root 0.15); a wrong-signed `b̂₀` is refused:
///
/// ```
/// use selftune_control::supervisor::{ModelCheck, ModelRejection};
///
/// let check = ModelCheck::new().b0_sign(1.0).b0_min(1e-3).radius(0.95);
/// assert_eq!(check.check(0.5, &[&[0.6, -0.09]]), Ok(()));
/// assert_eq!(check.check(-0.5, &[&[0.6, -0.09]]), Err(ModelRejection::B0Sign));
/// // A closed-loop root at 0.97 is outside the radius 0.95.
/// assert_eq!(check.check(0.5, &[&[1.0, -0.97]]), Err(ModelRejection::Unstable(0)));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelCheck<T = f64> {
    b0_sign: Option<T>,
    gain_sign: Option<T>,
    b0_min: T,
    b0_max: T,
    radius: T,
    recheck: T,
}

impl<T: Scalar> Default for ModelCheck<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Scalar> ModelCheck<T> {
    /// No sign, `b0_min = 0`, `b0_max = ∞`, radius 1 (stable), re-check when
    /// `θ̂` moved by more than `1e-3` (2-norm) since the last check.
    pub fn new() -> Self {
        Self {
            b0_sign: None,
            gain_sign: None,
            b0_min: T::zero(),
            b0_max: T::infinity(),
            radius: T::one(),
            recheck: T::from(1e-3).unwrap_or_else(T::zero),
        }
    }

    /// `b̂₀` must have the sign of `sign` (`0` or NaN: no sign check).
    #[must_use]
    pub fn b0_sign(mut self, sign: T) -> Self {
        self.b0_sign = (sign != T::zero() && sign.is_finite()).then_some(sign.signum());
        self
    }

    /// The static gain `B̂(1)/Â(1)` of the model must have the sign of
    /// `sign` (`0` or NaN: no check). The regulator computes it from the
    /// estimator's `Â` (in an incremental model `Ā = (1 − q⁻¹)Â` has
    /// `Ā(1) = 0`, and `Â(1) = −Σ k ā_k`); see [`check_gain`](Self::check_gain).
    #[must_use]
    pub fn gain_sign(mut self, sign: T) -> Self {
        self.gain_sign = (sign != T::zero() && sign.is_finite()).then_some(sign.signum());
        self
    }

    /// The static gain's check: `B̂(1)·Â(1)` (the sign of `B̂(1)/Â(1)`
    /// without the division) against [`gain_sign`](Self::gain_sign).
    ///
    /// # Errors
    ///
    /// [`ModelRejection::GainSign`] for the wrong sign, a zero or a
    /// non-finite product.
    pub fn check_gain(&self, b_at_1: T, a_at_1: T) -> Result<(), ModelRejection> {
        let Some(s) = self.gain_sign else {
            return Ok(());
        };
        // a NaN product fails too
        if b_at_1 * a_at_1 * s > T::zero() {
            Ok(())
        } else {
            Err(ModelRejection::GainSign)
        }
    }

    /// Whether a static-gain sign is required.
    pub fn requires_gain_sign(&self) -> bool {
        self.gain_sign.is_some()
    }

    /// `|b̂₀| ≥ min` (a non-finite or negative value is taken as 0).
    #[must_use]
    pub fn b0_min(mut self, min: T) -> Self {
        self.b0_min = if min.is_finite() && min > T::zero() {
            min
        } else {
            T::zero()
        };
        self
    }

    /// `|b̂₀| ≤ max`: a bound on the input's one-step gain (a NaN or
    /// non-positive value is taken as no bound, `+∞`). A `b̂₀` far above the
    /// plant's makes a GMV or MV law's gain (`∝ b̂₀/(b̂₀² + ρ)`) far too small
    /// and its `u*` far too close; an estimate that drifts there during poor
    /// excitation is refused like one below `b0_min`. Below `b0_min` it
    /// leaves no room: a `max < min` refuses every `b̂₀`.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::supervisor::{ModelCheck, ModelRejection};
    ///
    /// let check = ModelCheck::new().b0_min(0.1).b0_max(2.0);
    /// assert_eq!(check.check(1.5, &[]), Ok(()));
    /// assert_eq!(check.check(-2.5, &[]), Err(ModelRejection::B0Large));
    /// assert_eq!(check.check(0.05, &[]), Err(ModelRejection::B0Small));
    /// assert_eq!(ModelCheck::new().b0_max(f64::NAN).check(1e300, &[]), Ok(()));
    /// ```
    #[must_use]
    pub fn b0_max(mut self, max: T) -> Self {
        self.b0_max = if max > T::zero() { max } else { T::infinity() };
        self
    }

    /// The radius every polynomial's roots must lie inside (a non-positive
    /// or non-finite value is taken as 1).
    #[must_use]
    pub fn radius(mut self, radius: T) -> Self {
        self.radius = if radius.is_finite() && radius > T::zero() {
            radius
        } else {
            T::one()
        };
        self
    }

    /// The movement of `θ̂` (2-norm since the last check) that triggers a new
    /// check (`0`: every sample `θ̂` moved at all; `+∞`: only the first
    /// sample, or a non-finite `θ̂`; NaN or negative is taken as 0).
    #[must_use]
    pub fn recheck(mut self, moved: T) -> Self {
        self.recheck = if moved >= T::zero() { moved } else { T::zero() };
        self
    }

    /// The re-check threshold.
    pub fn recheck_threshold(&self) -> T {
        self.recheck
    }

    /// Checks a candidate: `b̂₀` and each polynomial (coefficients in `q⁻¹`,
    /// leading first) of `polynomials`, with the core's Schur–Cohn test
    /// [`is_schur_stable`].
    ///
    /// # Errors
    ///
    /// The first [`ModelRejection`] found (a non-finite `b̂₀` fails the sign
    /// or size check).
    ///
    /// # Panics
    ///
    /// If a polynomial has more than
    /// [`MAX_DEGREE`](selftune_kernels::schur_cohn::MAX_DEGREE)` + 1` coefficients.
    pub fn check(&self, b0: T, polynomials: &[&[T]]) -> Result<(), ModelRejection> {
        self.check_b0(b0)?;
        for (i, p) in polynomials.iter().enumerate() {
            if !is_schur_stable(p, self.radius) {
                return Err(ModelRejection::Unstable(i));
            }
        }
        Ok(())
    }

    /// [`check`](Self::check) with a caller-provided scratch buffer for the
    /// Schur–Cohn recursion ([`is_schur_stable_in`]), for any degree and
    /// without the stack buffer of [`is_schur_stable`].
    ///
    /// # Errors
    ///
    /// The first [`ModelRejection`] found, as [`check`](Self::check).
    ///
    /// # Panics
    ///
    /// If `scratch` is shorter than a polynomial.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::supervisor::{ModelCheck, ModelRejection};
    ///
    /// let check = ModelCheck::new().radius(0.95);
    /// let mut scratch = [0.0; 2];
    /// assert_eq!(check.check_in(0.5, &[&[0.6, -0.09]], &mut scratch), Ok(()));
    /// assert_eq!(
    ///     check.check_in(0.5, &[&[1.0, -0.97]], &mut scratch),
    ///     Err(ModelRejection::Unstable(0))
    /// );
    /// ```
    #[track_caller]
    pub fn check_in(
        &self,
        b0: T,
        polynomials: &[&[T]],
        scratch: &mut [T],
    ) -> Result<(), ModelRejection> {
        self.check_b0(b0)?;
        for (i, p) in polynomials.iter().enumerate() {
            if !is_schur_stable_in(p, self.radius, scratch) {
                return Err(ModelRejection::Unstable(i));
            }
        }
        Ok(())
    }

    /// The sign and size of `b̂₀`.
    fn check_b0(&self, b0: T) -> Result<(), ModelRejection> {
        if let Some(s) = self.b0_sign {
            if b0.is_nan() || b0 * s <= T::zero() {
                return Err(ModelRejection::B0Sign);
            }
        }
        if b0.is_nan() || b0.abs() < self.b0_min {
            return Err(ModelRejection::B0Small);
        }
        if b0.abs() > self.b0_max {
            return Err(ModelRejection::B0Large);
        }
        Ok(())
    }

    /// The radius every polynomial's roots must lie inside.
    pub fn radius_limit(&self) -> T {
        self.radius
    }
}
