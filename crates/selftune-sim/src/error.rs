//! The simulator's errors.

use selftune_core::PlantErrorKind;

/// A simulation could not be set up or a scenario could not be run.
///
/// Failures *during* a run (a diverged plant, a non-finite output, a refused
/// input) are not errors: they end the run with a
/// [`Termination`](crate::Termination) and the traces up to that point.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A setting of the run is out of range (names the setting).
    #[error("`{field}` {reason}")]
    InvalidSetting {
        /// The setting's name.
        field: &'static str,
        /// Why it was refused.
        reason: String,
    },
    /// An event names a signal the plant does not have, or one that cannot be
    /// scheduled in this loop.
    #[error("event at t = {time} s: {reason}")]
    InvalidEvent {
        /// The event's time.
        time: f64,
        /// Why it was refused.
        reason: String,
    },
    /// The plant refused a setting before the run (its steady state, its step, a signal).
    #[error("plant: {what}: {kind}")]
    Plant {
        /// What was being done.
        what: String,
        /// The plant's error kind.
        kind: PlantErrorKind,
    },
}

impl SimError {
    pub(crate) fn setting(field: &'static str, reason: impl Into<String>) -> Self {
        SimError::InvalidSetting {
            field,
            reason: reason.into(),
        }
    }
}
