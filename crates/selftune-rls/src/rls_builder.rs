//! The builder of [`Rls`]: every option is validated in [`RlsBuilder::build`].

use faer::Mat;
use selftune_core::Scalar;

use crate::build_checks::{check_nonneg, prior_setters, Prior, ResolvedPrior};
use crate::defaults;
use crate::kernel::{from_f64, trace};
use crate::options::{CovarianceReset, CovarianceUpdate, Forgetting, Guard};
use crate::projection::ParameterSet;
use crate::rls::{Rls, RlsConfig};
use crate::BuildError;

impl<T: Scalar> Rls<T> {
    /// A builder for an estimator of `n` parameters; see [`RlsBuilder`].
    pub fn builder(n: usize) -> RlsBuilder<T> {
        RlsBuilder::new(n)
    }
}

/// Builds an [`Rls`]; see [`Rls::builder`].
///
/// Defaults: `λ` = [`defaults::FORGETTING_FACTOR`] (1), `θ₀ = 0`,
/// `P₀ = α·I` with `α` = [`defaults::INITIAL_COVARIANCE_SCALE`] (10⁴),
/// [`CovarianceUpdate::Standard`], [`Forgetting::Exponential`], no guard, no
/// reset, no dead zone, excitation threshold
/// [`defaults::EXCITATION_THRESHOLD`] (10⁻⁶) on `φᵀPφ`; every default is in
/// the [table of defaults](crate::defaults).
#[derive(Debug, Clone)]
#[must_use]
pub struct RlsBuilder<T: Scalar = f64> {
    n: usize,
    pub(crate) prior: Prior<T>,
    update: CovarianceUpdate,
    forgetting: Forgetting,
    guard: Guard<T>,
    reset: CovarianceReset<T>,
    dead_zone: T,
    excitation_threshold: T,
    projection: Option<ParameterSet<T>>,
}

impl<T: Scalar> RlsBuilder<T> {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            n,
            prior: Prior::new(),
            update: CovarianceUpdate::Standard,
            forgetting: Forgetting::Exponential,
            guard: Guard::None,
            reset: CovarianceReset::Never,
            dead_zone: T::zero(),
            excitation_threshold: from_f64(defaults::EXCITATION_THRESHOLD),
            projection: None,
        }
    }

    prior_setters!(forgetting: prior);
    prior_setters!(initial_parameters: prior);
    prior_setters!(initial_covariance: prior);

    /// How the covariance update is evaluated.
    pub fn covariance_update(mut self, form: CovarianceUpdate) -> Self {
        self.update = form;
        self
    }

    /// Exponential or directional forgetting.
    pub fn forgetting(mut self, forgetting: Forgetting) -> Self {
        self.forgetting = forgetting;
        self
    }

    /// An anti-windup guard on `P`.
    pub fn guard(mut self, guard: Guard<T>) -> Self {
        self.guard = guard;
        self
    }

    /// Shorthand for [`Guard::ConstantTrace`].
    pub fn constant_trace(self, trace: T) -> Self {
        self.guard(Guard::ConstantTrace { trace })
    }

    /// Shorthand for [`Guard::TraceBound`].
    pub fn trace_bound(self, max_trace: T) -> Self {
        self.guard(Guard::TraceBound { max_trace })
    }

    /// Shorthand for [`Guard::DiagonalBounds`].
    pub fn diagonal_bounds(self, min: T, max: T) -> Self {
        self.guard(Guard::DiagonalBounds { min, max })
    }

    /// When to reset `P` to `P₀`.
    pub fn covariance_reset(mut self, reset: CovarianceReset<T>) -> Self {
        self.reset = reset;
        self
    }

    /// A dead zone: a sample whose a-priori error satisfies `|ε| ≤ width` changes
    /// nothing (`width ≥ 0`; `0`, the default, disables it). Protects the
    /// estimate from drifting on noise once the model is good.
    pub fn dead_zone(mut self, width: T) -> Self {
        self.dead_zone = width;
        self
    }

    /// The threshold on `φᵀPφ` below which a sample is flagged
    /// [`POORLY_EXCITED`](selftune_core::EstimatorFlags::POORLY_EXCITED) (`≥ 0`).
    pub fn excitation_threshold(mut self, threshold: T) -> Self {
        self.excitation_threshold = threshold;
        self
    }

    /// Projects `θ̂` onto `set` after every update (none by default): see
    /// [`projection`](crate::projection). `θ₀` must lie in the set. A step
    /// the projection changed is flagged
    /// [`PROJECTED`](selftune_core::EstimatorFlags::PROJECTED).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_core::{Estimator, EstimatorFlags};
    /// use selftune_rls::{ParameterSet, Rls};
    ///
    /// // the data say θ = 3; the prior set is the box [0, 2]
    /// let mut est = Rls::builder(1)
    ///     .initial_parameters(&[1.0])
    ///     .projection(ParameterSet::box_set(&[0.0], &[2.0]))
    ///     .build()?;
    /// est.update(&[1.0], 3.0)?;
    /// assert_eq!(est.parameters(), &[2.0]);
    /// assert!(est.diagnostics().flags.contains(EstimatorFlags::PROJECTED));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn projection(mut self, set: ParameterSet<T>) -> Self {
        self.projection = Some(set);
        self
    }

    /// Validates the configuration and builds the estimator.
    ///
    /// # Errors
    ///
    /// - [`BuildError::ZeroParameters`] if `n = 0`;
    /// - [`BuildError::InvalidForgettingFactor`] if `λ ∉ (0, 1]`,
    ///   [`BuildError::InvalidTimeConstant`] for a bad `(Ts, τ)`;
    /// - [`BuildError::LengthMismatch`] for a `θ₀` or `P₀` of the wrong length;
    /// - [`BuildError::NonFinite`], [`BuildError::NotSymmetric`],
    ///   [`BuildError::NotPositiveDefinite`] for a bad `θ₀` or `P₀`;
    /// - [`BuildError::InvalidOption`] for a guard, reset, dead zone or threshold
    ///   out of range (a bound below what `P₀` already has, a zero period, …),
    ///   or a projection set that is empty, of the wrong length or does not
    ///   contain `θ₀`.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_rls::{Rls, BuildError};
    ///
    /// let est: Rls = Rls::builder(2)
    ///     .forgetting_time_constant(0.01, 2.0) // λ = 0.995
    ///     .initial_parameters(&[0.5, 1.0])
    ///     .initial_covariance(&[2.0, 0.5, 0.5, 1.0])
    ///     .build()?;
    /// assert!((est.forgetting_factor() - 0.995).abs() < 1e-12);
    /// let bad = Rls::builder(2).initial_covariance(&[1.0, 2.0, 2.0, 1.0]).build();
    /// assert!(matches!(bad, Err(BuildError::NotPositiveDefinite { .. })));
    /// # Ok::<(), BuildError>(())
    /// ```
    pub fn build(self) -> Result<Rls<T>, BuildError> {
        let n = self.n;
        if n == 0 {
            return Err(BuildError::ZeroParameters);
        }
        let ResolvedPrior { lambda, theta0, p0 } = self.prior.resolve(n)?;
        check_nonneg(self.dead_zone, "dead_zone")?;
        check_nonneg(self.excitation_threshold, "excitation_threshold")?;
        validate_guard(&self.guard, &p0)?;
        validate_reset(&self.reset, &p0)?;
        if let Some(set) = &self.projection {
            set.validate(n, &theta0)?;
        }
        let config = RlsConfig {
            lambda,
            theta0: theta0.clone(),
            p0: p0.clone(),
            update: self.update,
            forgetting: self.forgetting,
            guard: self.guard,
            reset: self.reset,
            dead_zone: self.dead_zone,
            excitation_threshold: self.excitation_threshold,
            projection: self.projection,
        };
        Ok(Rls::from_parts(config, theta0, p0))
    }
}

pub(crate) fn validate_guard<T: Scalar>(guard: &Guard<T>, p0: &Mat<T>) -> Result<(), BuildError> {
    let tr0 = trace(p0);
    match *guard {
        Guard::None => Ok(()),
        Guard::ConstantTrace { trace } => {
            if !trace.is_finite() {
                return Err(BuildError::NonFinite {
                    field: "constant_trace",
                });
            }
            if trace <= T::zero() {
                return Err(BuildError::InvalidOption {
                    field: "constant_trace",
                    reason: "must be positive",
                });
            }
            Ok(())
        }
        Guard::TraceBound { max_trace } => {
            if !max_trace.is_finite() {
                return Err(BuildError::NonFinite {
                    field: "trace_bound",
                });
            }
            if max_trace < tr0 {
                return Err(BuildError::InvalidOption {
                    field: "trace_bound",
                    reason: "must be at least trace(P0)",
                });
            }
            Ok(())
        }
        Guard::DiagonalBounds { min, max } => {
            if !min.is_finite() || !max.is_finite() {
                return Err(BuildError::NonFinite {
                    field: "diagonal_bounds",
                });
            }
            if min < T::zero() || max <= min {
                return Err(BuildError::InvalidOption {
                    field: "diagonal_bounds",
                    reason: "need 0 <= min < max",
                });
            }
            if (0..p0.ncols()).any(|i| p0.col_as_slice(i)[i] > max) {
                return Err(BuildError::InvalidOption {
                    field: "diagonal_bounds",
                    reason: "max must be at least every diagonal element of P0",
                });
            }
            Ok(())
        }
    }
}

pub(crate) fn validate_reset<T: Scalar>(
    reset: &CovarianceReset<T>,
    p0: &Mat<T>,
) -> Result<(), BuildError> {
    match *reset {
        CovarianceReset::Never => Ok(()),
        CovarianceReset::Every { samples } => {
            if samples == 0 {
                return Err(BuildError::InvalidOption {
                    field: "covariance_reset",
                    reason: "the period must be at least one sample",
                });
            }
            Ok(())
        }
        CovarianceReset::WhenTraceBelow { min_trace } => {
            if !min_trace.is_finite() {
                return Err(BuildError::NonFinite {
                    field: "covariance_reset",
                });
            }
            if min_trace <= T::zero() || min_trace >= trace(p0) {
                return Err(BuildError::InvalidOption {
                    field: "covariance_reset",
                    reason: "need 0 < min_trace < trace(P0)",
                });
            }
            Ok(())
        }
    }
}
