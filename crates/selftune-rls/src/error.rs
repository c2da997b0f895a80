//! The error types of this crate: one for a configuration ([`BuildError`],
//! returned by every builder's `build`), one for a step ([`RlsError`], the
//! `Estimator::Error` of every estimator here), one for a batch problem
//! ([`BatchError`]).

use alloc::vec::Vec;
use selftune_core::{EstimatorError, EstimatorErrorKind, Scalar};

/// Why a builder refused a configuration.
///
/// Returned by the `build` of every builder of this crate
/// ([`RlsBuilder`](crate::RlsBuilder), [`UdRlsBuilder`](crate::UdRlsBuilder),
/// [`KalmanBuilder`](crate::KalmanBuilder),
/// [`NormalizedGradientBuilder`](crate::NormalizedGradientBuilder),
/// [`WindowRlsBuilder`](crate::WindowRlsBuilder),
/// [`ElsBuilder`](crate::ElsBuilder), [`RmlBuilder`](crate::RmlBuilder),
/// [`OeBuilder`](crate::OeBuilder), [`BjBuilder`](crate::BjBuilder), and the
/// order types [`OeOrders`](crate::OeOrders), [`BjOrders`](crate::BjOrders)). Values
/// are reported as `f64` whatever the estimator's scalar.
///
/// # Examples
///
/// ```
/// use selftune_core::{EstimatorError, EstimatorErrorKind};
/// use selftune_rls::{BuildError, Rls};
///
/// let err = Rls::<f64>::builder(3).forgetting_factor(1.5).build().unwrap_err();
/// assert!(matches!(err, BuildError::InvalidForgettingFactor { .. }));
/// assert_eq!(err.to_string(), "the forgetting factor must lie in (0, 1], got 1.5");
/// assert_eq!(err.kind(), EstimatorErrorKind::Other);
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BuildError {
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
    /// A matrix that must be symmetric positive definite (or, for `R1`,
    /// semi-definite) is not.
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
    /// A finite-history window shorter than `n + 1` samples.
    #[error("the window length must be at least {minimum} samples (n + 1), got {window_length}")]
    InvalidWindowLength {
        /// The window length given.
        window_length: usize,
        /// The smallest accepted, `n + 1`.
        minimum: usize,
    },
    /// A finite-history window of `L × n` values overflows or cannot be
    /// allocated.
    #[error(
        "a window of {window_length} samples of {n_parameters} parameters is too large to allocate"
    )]
    WindowTooLarge {
        /// The window length given.
        window_length: usize,
        /// The number of parameters.
        n_parameters: usize,
    },
    /// A factorization needed to validate a matrix did not converge.
    #[error("`{field}` could not be checked: {reason}")]
    NumericalFailure {
        /// The field's name.
        field: &'static str,
        /// What failed.
        reason: &'static str,
    },
}

impl EstimatorError for BuildError {
    fn kind(&self) -> EstimatorErrorKind {
        match self {
            BuildError::LengthMismatch { .. } => EstimatorErrorKind::DimensionMismatch,
            _ => EstimatorErrorKind::Other,
        }
    }
}

/// Why an estimator refused a sample (the state is then unchanged).
///
/// The `Estimator::Error` of every estimator of this crate
/// ([`Rls`](crate::Rls), [`UdRls`](crate::UdRls),
/// [`KalmanEstimator`](crate::KalmanEstimator),
/// [`NormalizedGradient`](crate::NormalizedGradient),
/// [`WindowRls`](crate::WindowRls), [`Els`](crate::Els), [`Rml`](crate::Rml),
/// [`Oe`](crate::Oe), [`Bj`](crate::Bj)), so a runner can hold
/// `Box<dyn Estimator<f64, Error = RlsError>>`.
///
/// # Examples
///
/// ```
/// use selftune_core::{Estimator, EstimatorError, EstimatorErrorKind};
/// use selftune_rls::{Rls, RlsError};
///
/// let mut est = Rls::builder(2).build()?;
/// let err = est.update(&[1.0, f64::NAN], 0.0).unwrap_err();
/// assert_eq!(err, RlsError::NonFiniteSample);
/// assert_eq!(err.kind(), EstimatorErrorKind::NonFiniteSample);
/// # Ok::<(), selftune_rls::BuildError>(())
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RlsError {
    /// A regressor of the wrong length was passed to `update`.
    #[error("the regressor has length {found}, expected {expected}")]
    DimensionMismatch {
        /// The number of parameters.
        expected: usize,
        /// The regressor's length.
        found: usize,
    },
    /// `φ` or `y` held a NaN or an infinity.
    #[error("the sample holds a NaN or an infinity; it was rejected")]
    NonFiniteSample,
    /// The update would have produced a non-finite or indefinite state, or an
    /// eigensolver did not converge.
    #[error("numerical failure: {reason}; the update was not applied")]
    NumericalFailure {
        /// What failed.
        reason: &'static str,
    },
    /// [`set_forgetting_factor`](selftune_core::Forgetting::set_forgetting_factor)
    /// was given a factor outside `(0, 1]`; the factor is unchanged.
    #[error("the forgetting factor must lie in (0, 1], got {value}")]
    InvalidForgettingFactor {
        /// The value given.
        value: f64,
    },
}

impl RlsError {
    /// `Ok` for a forgetting factor in `(0, 1]`.
    pub(crate) fn check_forgetting<T: Scalar>(lambda: T) -> Result<(), RlsError> {
        if lambda > T::zero() && lambda <= T::one() {
            Ok(())
        } else {
            Err(RlsError::InvalidForgettingFactor {
                value: lambda.to_f64().unwrap_or(f64::NAN),
            })
        }
    }
}

impl EstimatorError for RlsError {
    fn kind(&self) -> EstimatorErrorKind {
        match self {
            RlsError::NonFiniteSample => EstimatorErrorKind::NonFiniteSample,
            RlsError::DimensionMismatch { .. } => EstimatorErrorKind::DimensionMismatch,
            RlsError::NumericalFailure { .. } => EstimatorErrorKind::NumericalFailure,
            RlsError::InvalidForgettingFactor { .. } => EstimatorErrorKind::Other,
        }
    }
}

/// Why a [`batch`](crate::batch) problem could not be solved.
///
/// # Examples
///
/// ```
/// use selftune_rls::{batch, BatchError};
///
/// let err = batch::least_squares(&[1.0, 2.0], 2, &[1.0]).unwrap_err();
/// assert_eq!(err, BatchError::NotEnoughRows { rows: 1, needed: 3 });
/// assert_eq!(err.to_string(), "the batch problem has 1 usable rows, needs at least 3");
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BatchError {
    /// An input (`Φ`, `y`, `θ₀`, `P₀`, `λ`, the operating point) is invalid,
    /// described as for a builder.
    #[error(transparent)]
    Input(#[from] BuildError),
    /// The problem has fewer usable rows than it needs.
    #[error("the batch problem has {rows} usable rows, needs at least {needed}")]
    NotEnoughRows {
        /// The rows available.
        rows: usize,
        /// The rows needed.
        needed: usize,
    },
    /// The regression matrix is numerically rank deficient
    /// ([`batch::numerical_rank`](crate::batch::numerical_rank)).
    #[error(
        "the regressors are rank deficient: numerical rank {rank} of {columns} (singular values \
         of the column-scaled regressor matrix {}; tolerance max(N, n)·ε·σ_max = {tolerance:.3e})",
        list(singular_values)
    )]
    RankDeficient {
        /// The numerical rank.
        rank: usize,
        /// The number of columns (parameters).
        columns: usize,
        /// The singular values of the column-scaled regression matrix, nonincreasing.
        singular_values: Vec<f64>,
        /// The tolerance they were compared with, `max(N, n)·ε·σ_max`.
        tolerance: f64,
    },
    /// The singular value decomposition did not converge.
    #[error("numerical failure: {reason}")]
    NumericalFailure {
        /// What failed.
        reason: &'static str,
    },
}

/// `[a, b, …]` with four significant digits.
fn list(values: &[f64]) -> alloc::string::String {
    let items: Vec<alloc::string::String> =
        values.iter().map(|v| alloc::format!("{v:.3e}")).collect();
    alloc::format!("[{}]", items.join(", "))
}

impl EstimatorError for BatchError {
    fn kind(&self) -> EstimatorErrorKind {
        match self {
            BatchError::Input(e) => e.kind(),
            BatchError::NumericalFailure { .. } => EstimatorErrorKind::NumericalFailure,
            _ => EstimatorErrorKind::Other,
        }
    }
}
