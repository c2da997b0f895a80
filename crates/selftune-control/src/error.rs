//! Typed errors of the control crate.

use selftune_core::{ControllerError, ControllerErrorKind};

/// A configuration was refused at construction (a builder's `build`, a
/// design's [`start`](crate::Design::start), a regulator's
/// [`set_design`](crate::SelfTuningRegulator::set_design)).
///
/// A separate type from the error of a step ([`RegulatorError`]), which a
/// loop handles at run time, and from the
/// [`AnalysisError`](crate::analysis::AnalysisError) of a model analysis.
///
/// Each variant names the field that is wrong, so a caller can show it to a
/// user unchanged.
///
/// # Examples
///
/// ```
/// use selftune_control::{Gmv, ControlConfigError};
///
/// let err = Gmv::<f64>::builder().control_penalty(-1.0).build().unwrap_err();
/// assert_eq!(err, ControlConfigError::Negative { field: "control_penalty", value: -1.0 });
/// assert_eq!(err.to_string(), "`control_penalty` must be ≥ 0, got -1");
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlConfigError {
    /// A value that must be finite is NaN or infinite.
    #[error("`{field}` must be finite")]
    NonFinite {
        /// The field's name.
        field: &'static str,
    },
    /// A value that must be non-negative is negative.
    #[error("`{field}` must be ≥ 0, got {value}")]
    Negative {
        /// The field's name.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A value that must be strictly positive is not.
    #[error("`{field}` must be > 0, got {value}")]
    NotPositive {
        /// The field's name.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A value lies outside its allowed interval.
    #[error("`{field}` must lie in {range}, got {value}")]
    OutOfRange {
        /// The field's name.
        field: &'static str,
        /// The allowed interval, as text.
        range: &'static str,
        /// The value given.
        value: f64,
    },
    /// An interval whose lower end is not below its upper end.
    #[error("`{field}`: the minimum {min} must be below the maximum {max}")]
    EmptyRange {
        /// The field's name.
        field: &'static str,
        /// The lower end.
        min: f64,
        /// The upper end.
        max: f64,
    },
    /// The estimator's parameter count does not match the model orders.
    #[error("the estimator has {found} parameters, the ARX orders need {expected}")]
    ParameterCount {
        /// `na + nb (+1)`.
        expected: usize,
        /// `estimator.n_parameters()`.
        found: usize,
    },
    /// Two options that cannot be combined.
    #[error("unsupported combination: {0}")]
    Unsupported(&'static str),
    /// A core type refused its configuration (orders, operating point).
    #[error(transparent)]
    Core(#[from] selftune_core::ConfigError),
}

/// The error the controllers of this crate ([`SelfTuningRegulator`](crate::SelfTuningRegulator),
/// [`Pi`](crate::Pi)) return from `control`.
///
/// A non-finite *measurement* is not an error (the regulator holds its last
/// applied input and reports [`Health::MEASUREMENT_REJECTED`](selftune_core::Health));
/// a non-finite *reference* is, because there is nothing sensible to track.
///
/// # Examples
///
/// ```
/// use selftune_control::RegulatorError;
/// use selftune_core::{ControllerError, ControllerErrorKind};
///
/// assert_eq!(RegulatorError::NonFiniteReference.kind(), ControllerErrorKind::NonFiniteInput);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum RegulatorError {
    /// The reference `w_t` is NaN or infinite; the state is unchanged.
    #[error("the reference is not finite")]
    NonFiniteReference,
}

impl ControllerError for RegulatorError {
    fn kind(&self) -> ControllerErrorKind {
        match self {
            RegulatorError::NonFiniteReference => ControllerErrorKind::NonFiniteInput,
        }
    }
}

/// Checks that `value` is finite.
pub(crate) fn finite(field: &'static str, value: f64) -> Result<f64, ControlConfigError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ControlConfigError::NonFinite { field })
    }
}

/// Checks that `value` is finite and ≥ 0.
pub(crate) fn non_negative(field: &'static str, value: f64) -> Result<f64, ControlConfigError> {
    finite(field, value)?;
    if value < 0.0 {
        return Err(ControlConfigError::Negative { field, value });
    }
    Ok(value)
}

/// Checks that `value` is finite and > 0.
pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, ControlConfigError> {
    finite(field, value)?;
    if value <= 0.0 {
        return Err(ControlConfigError::NotPositive { field, value });
    }
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn is_error<E: core::error::Error + core::fmt::Display>() {}

    #[test]
    fn every_error_type_is_an_error() {
        is_error::<ControlConfigError>();
        is_error::<RegulatorError>();
        is_error::<crate::analysis::AnalysisError>();
        assert_eq!(
            ControlConfigError::Unsupported("a and b").to_string(),
            "unsupported combination: a and b"
        );
        assert_eq!(
            RegulatorError::NonFiniteReference.to_string(),
            "the reference is not finite"
        );
    }
}
