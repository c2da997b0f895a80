//! The one size budget: every size a user controls is checked against it
//! before anything is allocated.
//!
//! A scenario's samples (`duration / sample_time`, and the identification
//! pre-run's), the DWIG's moving-RMS window (one supply cycle in internal
//! steps), the points of a sweep range and a sweep's or the paper's runs (grid
//! points × seeds) are each at most [`SIZE_LIMIT`]. A larger job is refused
//! with its size and the limit; nothing streams, so a
//! refused job has written nothing.

/// The largest size (samples of a run, entries of a buffer, points of a range,
/// runs of a sweep) that selftune allocates for: 10⁷.
///
/// At 10⁷ samples a recorded DWIG trace holds a few gigabytes; at 10 ms per
/// sample it is 10⁵ s (about 28 hours) of simulated time.
pub const SIZE_LIMIT: u64 = 10_000_000;

/// Checks a size against [`SIZE_LIMIT`]; `what` names it in the message.
///
/// `size` is a float so that an overflowing product (`duration / h`) is
/// checked before it is converted.
///
/// # Errors
///
/// A sentence with the size and the limit when `size` exceeds the limit or is
/// not finite.
///
/// # Examples
///
/// ```
/// use selftune_sim::budget::check_size;
///
/// assert!(check_size("the run's samples", 1e4).is_ok());
/// let err = check_size("the run's samples", 1e11).unwrap_err();
/// assert_eq!(err, "the run's samples (100000000000) exceed the limit of 10000000");
/// ```
pub fn check_size(what: &str, size: f64) -> Result<(), String> {
    if size.is_finite() && size <= SIZE_LIMIT as f64 {
        Ok(())
    } else if size.is_finite() {
        Err(format!(
            "{what} ({size:.0}) exceed the limit of {SIZE_LIMIT}"
        ))
    } else {
        Err(format!("{what} are unbounded (the limit is {SIZE_LIMIT})"))
    }
}
