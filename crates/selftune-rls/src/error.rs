//! The one error type of every estimator in this crate.

use selftune_core::{ConfigError, EstimatorError, EstimatorErrorKind};

/// Why an estimator refused a configuration, a sample or a batch problem.
///
/// Every estimator of this crate ([`Rls`](crate::Rls), [`UdRls`](crate::UdRls),
/// [`KalmanEstimator`](crate::KalmanEstimator),
/// [`NormalizedGradient`](crate::NormalizedGradient)) and the [`batch`](crate::batch)
/// functions return this one type, so a runner can hold
/// `Box<dyn Estimator<f64, Error = RlsError>>`. Values are reported as `f64`
/// whatever the estimator's scalar.
///
/// # Examples
///
/// ```
/// use selftune_core::{EstimatorError, EstimatorErrorKind};
/// use selftune_rls::{Rls, RlsError};
///
/// let err = Rls::<f64>::builder(3).forgetting_factor(1.5).build().unwrap_err();
/// assert!(matches!(err, RlsError::InvalidForgettingFactor { .. }));
/// assert_eq!(err.kind(), EstimatorErrorKind::Other);
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RlsError {
    /// The model has no parameters (`n = 0`).
    #[error("the number of parameters must be at least 1")]
    ZeroParameters,
    /// The forgetting factor is outside `(0, 1]`.
    #[error("the forgetting factor must lie in (0, 1], got {value}")]
    InvalidForgettingFactor {
        /// The value given.
        value: f64,
    },
    /// A sample time or time constant is not positive and finite, or `Ts ≥ τ`.
    #[error(
        "invalid time constant: Ts = {sample_time}, tau = {time_constant} (need 0 < Ts < tau)"
    )]
    InvalidTimeConstant {
        /// The sample time given.
        sample_time: f64,
        /// The time constant given.
        time_constant: f64,
    },
    /// A slice has the wrong length.
    #[error("`{field}` has length {found}, expected {expected}")]
    LengthMismatch {
        /// The field's name.
        field: &'static str,
        /// The length expected.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A configuration value is NaN or infinite.
    #[error("`{field}` must be finite")]
    NonFinite {
        /// The field's name.
        field: &'static str,
    },
    /// A matrix that must be symmetric positive definite is not.
    #[error("`{field}` must be symmetric positive definite")]
    NotPositiveDefinite {
        /// The field's name.
        field: &'static str,
    },
    /// A matrix that must be symmetric is not (beyond rounding).
    #[error("`{field}` must be symmetric")]
    NotSymmetric {
        /// The field's name.
        field: &'static str,
    },
    /// An option is out of its range.
    #[error("invalid `{field}`: {reason}")]
    InvalidOption {
        /// The option's name.
        field: &'static str,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A regressor of the wrong length was passed to `update`; the state is unchanged.
    #[error("the regressor has length {found}, expected {expected}")]
    DimensionMismatch {
        /// The number of parameters.
        expected: usize,
        /// The regressor's length.
        found: usize,
    },
    /// `φ` or `y` held a NaN or an infinity; the state is unchanged.
    #[error("the sample holds a NaN or an infinity; it was rejected")]
    NonFiniteSample,
    /// The update would have produced a non-finite or indefinite state; it was not applied.
    #[error("numerical failure: {reason}; the update was not applied")]
    NumericalFailure {
        /// What failed.
        reason: &'static str,
    },
    /// A batch problem has fewer usable rows than it needs.
    #[error("the batch problem has {rows} usable rows, needs at least {needed}")]
    NotEnoughRows {
        /// The rows available.
        rows: usize,
        /// The rows needed.
        needed: usize,
    },
    /// The regression matrix of a batch problem is (numerically) rank deficient.
    #[error("the regressors are rank deficient (condition number {condition_number:e})")]
    RankDeficient {
        /// `σ_max / σ_min` of the regression matrix (may be infinite).
        condition_number: f64,
    },
    /// A core type refused its configuration.
    #[error(transparent)]
    Config(#[from] ConfigError),
}

impl EstimatorError for RlsError {
    fn kind(&self) -> EstimatorErrorKind {
        match self {
            RlsError::NonFiniteSample => EstimatorErrorKind::NonFiniteSample,
            RlsError::DimensionMismatch { .. } | RlsError::LengthMismatch { .. } => {
                EstimatorErrorKind::DimensionMismatch
            }
            RlsError::NumericalFailure { .. } => EstimatorErrorKind::NumericalFailure,
            _ => EstimatorErrorKind::Other,
        }
    }
}
