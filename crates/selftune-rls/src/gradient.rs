//! Normalized gradient (normalized LMS) estimation.
//!
//! ```text
//! θ̂ ← θ̂ + γ φ ε / (b + φᵀφ)
//! ```
//!
//! with adaptation gain `γ ∈ (0, 2)` and normalization bias `b ≥ 0` (MATLAB's
//! `EstimationMethod = 'NormalizedGradient'`, `AdaptationGain`,
//! `NormalizationBias`). No covariance, `O(n)` per step; the error
//! `y − φᵀθ` contracts by `1 − γ φᵀφ/(b + φᵀφ)` each step, so `0 < γ < 2` is
//! needed for stability (Åström & Wittenmark, *Adaptive Control*, §5.3;
//! Goodwin & Sin, *Adaptive Filtering, Prediction and Control*, ch. 3). Slow
//! on poorly conditioned regressors; robust and cheap.

use alloc::vec;
use alloc::vec::Vec;
use selftune_core::{Diagnostics, Estimator, EstimatorFlags, Freeze, Scalar};

use crate::build_checks::{check_nonneg, resolve_theta0};
use crate::defaults;
use crate::kernel::{self, dot, from_f64};
use crate::projection::ParameterSet;
use crate::{BuildError, RlsError};

/// Builds a [`NormalizedGradient`]; see [`NormalizedGradient::builder`].
///
/// Defaults (MATLAB's): `γ` = [`defaults::GRADIENT_GAIN`] (1), `b` =
/// [`defaults::GRADIENT_NORMALIZATION_BIAS`] (`f64::EPSILON`, rounded to `T`),
/// `θ₀ = 0`; see the [table of defaults](crate::defaults).
#[derive(Debug, Clone)]
#[must_use]
pub struct NormalizedGradientBuilder<T: Scalar = f64> {
    n: usize,
    gain: T,
    bias: T,
    theta0: crate::build_checks::Theta0<T>,
    projection: Option<ParameterSet<T>>,
}

impl<T: Scalar> NormalizedGradientBuilder<T> {
    /// The adaptation gain `γ ∈ (0, 2)`.
    pub fn adaptation_gain(mut self, gain: T) -> Self {
        self.gain = gain;
        self
    }
    /// The normalization bias `b ≥ 0` (keeps the step bounded for small `φ`).
    pub fn normalization_bias(mut self, bias: T) -> Self {
        self.bias = bias;
        self
    }
    /// The initial estimate `θ₀`.
    pub fn initial_parameters(mut self, theta0: &[T]) -> Self {
        self.theta0 = Some(Ok(theta0.to_vec()));
        self
    }

    crate::build_checks::initial_polynomials_setter!();
    /// Projects `θ̂` onto `set` after every update (none by default), as
    /// [`RlsBuilder::projection`](crate::RlsBuilder::projection): `θ₀` must
    /// lie in the set, a step the projection changed is flagged
    /// [`PROJECTED`](selftune_core::EstimatorFlags::PROJECTED).
    pub fn projection(mut self, set: ParameterSet<T>) -> Self {
        self.projection = Some(set);
        self
    }

    /// Validates and builds.
    ///
    /// # Errors
    ///
    /// [`BuildError::ZeroParameters`]; [`BuildError::InvalidOption`] for
    /// `γ ∉ (0, 2)` or `b < 0`; [`BuildError::NonFinite`] /
    /// [`BuildError::LengthMismatch`] for bad values or a `θ₀` of the wrong length.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_rls::{NormalizedGradient, BuildError};
    ///
    /// assert!(NormalizedGradient::<f64>::builder(3).adaptation_gain(0.5).build().is_ok());
    /// let bad = NormalizedGradient::<f64>::builder(3).adaptation_gain(2.0).build();
    /// assert!(matches!(bad, Err(BuildError::InvalidOption { .. })));
    /// ```
    pub fn build(self) -> Result<NormalizedGradient<T>, BuildError> {
        if self.n == 0 {
            return Err(BuildError::ZeroParameters);
        }
        if !self.gain.is_finite() {
            return Err(BuildError::NonFinite {
                field: "adaptation_gain",
            });
        }
        let two = T::one() + T::one();
        if !(self.gain > T::zero() && self.gain < two) {
            return Err(BuildError::InvalidOption {
                field: "adaptation_gain",
                reason: "must lie in (0, 2) for a stable update",
            });
        }
        check_nonneg(self.bias, "normalization_bias")?;
        let theta0 = resolve_theta0(self.theta0.as_ref(), self.n)?;
        if let Some(set) = &self.projection {
            set.validate(self.n, &theta0)?;
        }
        let prev = vec![T::zero(); if self.projection.is_some() { self.n } else { 0 }];
        Ok(NormalizedGradient {
            projection: self.projection,
            prev,
            gain: self.gain,
            bias: self.bias,
            theta0: theta0.clone(),
            theta: theta0,
            samples: 0,
            adapting: true,
            diag: Diagnostics::new(),
        })
    }
}

/// Normalized-gradient estimation; see the [module docs](crate::gradient).
///
/// # Examples
///
/// ```
/// use selftune_core::Estimator;
/// use selftune_rls::NormalizedGradient;
///
/// let mut est = NormalizedGradient::<f64>::builder(2).adaptation_gain(1.0).build()?;
/// for t in 0..500 {
///     let phi = [1.0, if t % 3 == 0 { 1.0 } else { -0.5 }];
///     est.update(&phi, 2.0 * phi[0] - phi[1])?;
/// }
/// assert!((est.parameters()[0] - 2.0).abs() < 1e-6);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct NormalizedGradient<T: Scalar = f64> {
    gain: T,
    bias: T,
    theta0: Vec<T>,
    theta: Vec<T>,
    samples: u64,
    adapting: bool,
    diag: Diagnostics<T>,
    projection: Option<ParameterSet<T>>,
    /// Scratch: `θ̂` before a projected step (empty without a projection).
    prev: Vec<T>,
}

impl<T: Scalar> NormalizedGradient<T> {
    /// A builder for `n` parameters; see [`NormalizedGradientBuilder`].
    pub fn builder(n: usize) -> NormalizedGradientBuilder<T> {
        NormalizedGradientBuilder {
            n,
            gain: from_f64(defaults::GRADIENT_GAIN),
            bias: from_f64(defaults::GRADIENT_NORMALIZATION_BIAS),
            theta0: None,
            projection: None,
        }
    }

    /// The adaptation gain `γ`.
    pub fn adaptation_gain(&self) -> T {
        self.gain
    }

    /// The normalization bias `b`.
    pub fn normalization_bias(&self) -> T {
        self.bias
    }
}

impl<T: Scalar> Estimator<T> for NormalizedGradient<T> {
    type Error = RlsError;

    /// One normalized-gradient step. A sample with `b + φᵀφ = 0` (`φ = 0`,
    /// `b = 0`) carries no information and changes nothing (flagged poorly
    /// excited).
    ///
    /// # Errors
    ///
    /// [`RlsError::DimensionMismatch`], [`RlsError::NonFiniteSample`]; the
    /// state is then unchanged.
    fn update(&mut self, phi: &[T], y: T) -> Result<T, RlsError> {
        kernel::check_sample(self.theta.len(), phi, y)?;
        let eps = y - dot(&self.theta, phi);
        let d = &mut self.diag;
        d.a_priori_error = eps;
        if !self.adapting {
            d.a_posteriori_error = eps;
            d.delta_theta_norm = T::zero();
            d.flags = EstimatorFlags::FROZEN;
            return Ok(eps);
        }
        let pp = dot(phi, phi);
        let denom = self.bias + pp;
        let mut flags = EstimatorFlags::NONE;
        let mut step2 = T::zero();
        if denom > T::zero() && denom.is_finite() {
            let c = self.gain * eps / denom;
            if self.projection.is_some() {
                self.prev.copy_from_slice(&self.theta);
            }
            for (t, &p) in self.theta.iter_mut().zip(phi) {
                let dt = c * p;
                *t = *t + dt;
                step2 = step2 + dt * dt;
            }
            if let Some(set) = &self.projection {
                let moved;
                (moved, step2) = set.after_step(&mut self.theta, &self.prev, step2);
                if moved {
                    flags |= EstimatorFlags::PROJECTED;
                }
            }
        } else {
            flags |= EstimatorFlags::POORLY_EXCITED;
        }
        self.samples += 1;
        let d = &mut self.diag;
        d.samples = self.samples;
        d.a_posteriori_error = y - dot(&self.theta, phi);
        d.delta_theta_norm = step2.sqrt();
        d.excitation = Some(pp);
        d.flags = flags;
        Ok(eps)
    }

    fn parameters(&self) -> &[T] {
        &self.theta
    }

    fn reset(&mut self) {
        self.theta.copy_from_slice(&self.theta0);
        self.samples = 0;
        self.diag = Diagnostics::new();
    }

    fn diagnostics(&self) -> Diagnostics<T> {
        self.diag
    }
}

impl<T: Scalar> Freeze<T> for NormalizedGradient<T> {
    fn set_adaptation(&mut self, enabled: bool) {
        self.adapting = enabled;
    }

    fn adaptation_enabled(&self) -> bool {
        self.adapting
    }
}
