//! The error of the model types: [`ConfigError`], a refused order, operating
//! point or parameter slice. (The traits' own errors are associated types of
//! the traits in `selftune-core`.)

use core::fmt;

/// A configuration of a model type was refused at construction.
///
/// Each variant names the field that is wrong and why, so a caller can show
/// it to a user unchanged.
///
/// # Examples
///
/// ```
/// use selftune_model::{ArxOrders, ConfigError};
///
/// let err = ArxOrders::new(0, 5, 1).unwrap_err();
/// assert_eq!(err, ConfigError::ZeroOrder { field: "na" });
/// assert_eq!(err.to_string(), "`na` must be at least 1");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ConfigError {
    /// An order (`na`, `nb`) is zero.
    ZeroOrder {
        /// The field's name.
        field: &'static str,
    },
    /// An order is larger than the largest the type accepts.
    OrderTooLarge {
        /// The field's name.
        field: &'static str,
        /// The largest value accepted.
        max: usize,
    },
    /// The requested orders need more history than a fixed-capacity buffer holds.
    CapacityExceeded {
        /// The field's name.
        field: &'static str,
        /// The history length the orders need.
        needed: usize,
        /// The buffer's capacity.
        capacity: usize,
    },
    /// A value that must be finite is NaN or infinite.
    NonFinite {
        /// The field's name.
        field: &'static str,
    },
    /// A slice has the wrong length.
    LengthMismatch {
        /// The field's name.
        field: &'static str,
        /// The length expected.
        expected: usize,
        /// The length given.
        found: usize,
    },
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ConfigError::ZeroOrder { field } => write!(f, "`{field}` must be at least 1"),
            ConfigError::OrderTooLarge { field, max } => {
                write!(f, "`{field}` must be at most {max}")
            }
            ConfigError::CapacityExceeded {
                field,
                needed,
                capacity,
            } => write!(
                f,
                "`{field}` needs a history of {needed} samples but the buffer holds {capacity}"
            ),
            ConfigError::NonFinite { field } => write!(f, "`{field}` must be finite"),
            ConfigError::LengthMismatch {
                field,
                expected,
                found,
            } => write!(f, "`{field}` has length {found}, expected {expected}"),
        }
    }
}

impl core::error::Error for ConfigError {}
