//! Actuator limits: a range and an optional rate limit.
//!
//! A command is first rate-limited against the last applied input
//! (`|u_t − u_{t−1}| ≤ r` per sample), then clamped to `[min, max]`; the
//! regulator reports each with [`Health::RATE_LIMITED`] and
//! [`Health::SATURATED`]. The estimator always learns from the input the
//! plant really got ([`Controller::applied`](selftune_core::Controller::applied)).

use selftune_core::{Health, Scalar};

use crate::error::{finite, positive, ControlConfigError};

/// Actuator range and rate limit.
///
/// # Examples
///
/// ```
/// use selftune_control::Actuator;
/// use selftune_core::Health;
///
/// let act = Actuator::new(0.0, 700.0)?.with_rate_limit(50.0)?;
/// let (u, h) = act.limit(800.0, 680.0);
/// assert_eq!(u, 700.0);
/// assert!(h.contains(Health::SATURATED));
/// let (u, h) = act.limit(300.0, 462.0);
/// assert_eq!(u, 412.0);
/// assert!(h.contains(Health::RATE_LIMITED));
/// # Ok::<(), selftune_control::ControlConfigError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuator<T = f64> {
    min: T,
    max: T,
    rate: Option<T>,
}

impl<T: Scalar> Actuator<T> {
    /// The range `[min, max]`; either end may be infinite (`-∞`, `+∞`), neither NaN.
    ///
    /// # Errors
    ///
    /// [`ControlConfigError::EmptyRange`] unless `min < max`;
    /// [`ControlConfigError::NonFinite`] for a NaN end.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Actuator, ControlConfigError};
    ///
    /// let act = Actuator::new(-1.0, f64::INFINITY)?;
    /// assert_eq!((act.min(), act.max()), (-1.0, f64::INFINITY));
    /// assert!(matches!(Actuator::new(5.0, 1.0), Err(ControlConfigError::EmptyRange { .. })));
    /// assert_eq!(
    ///     Actuator::new(f64::NAN, 1.0),
    ///     Err(ControlConfigError::NonFinite { field: "min" })
    /// );
    /// # Ok::<(), ControlConfigError>(())
    /// ```
    pub fn new(min: T, max: T) -> Result<Self, ControlConfigError> {
        if min.is_nan() {
            return Err(ControlConfigError::NonFinite { field: "min" });
        }
        if max.is_nan() {
            return Err(ControlConfigError::NonFinite { field: "max" });
        }
        if min >= max {
            return Err(ControlConfigError::EmptyRange {
                field: "actuator",
                min: min.to_f64().unwrap_or(f64::NAN),
                max: max.to_f64().unwrap_or(f64::NAN),
            });
        }
        Ok(Self {
            min,
            max,
            rate: None,
        })
    }

    /// No limits at all (the regulator still never emits a non-finite value).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::Actuator;
    ///
    /// let act = Actuator::<f64>::unlimited();
    /// assert_eq!(act, Actuator::default());
    /// let (u, h) = act.limit(-1e12, 0.0);
    /// assert_eq!(u, -1e12);
    /// assert!(h.is_empty());
    /// ```
    pub fn unlimited() -> Self {
        Self {
            min: T::neg_infinity(),
            max: T::infinity(),
            rate: None,
        }
    }

    /// The same range with a rate limit of `rate` input units per sample.
    ///
    /// # Errors
    ///
    /// [`ControlConfigError::NotPositive`] unless `rate > 0`;
    /// [`ControlConfigError::NonFinite`] for a NaN or infinite `rate`.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Actuator, ControlConfigError};
    ///
    /// let act = Actuator::new(0.0, 10.0)?.with_rate_limit(0.5)?;
    /// assert_eq!(act.rate_limit(), Some(0.5));
    /// assert_eq!(act.limit(10.0, 2.0).0, 2.5);
    /// let err = Actuator::new(0.0, 700.0)?.with_rate_limit(0.0).unwrap_err();
    /// assert_eq!(err, ControlConfigError::NotPositive { field: "rate_limit", value: 0.0 });
    /// # Ok::<(), ControlConfigError>(())
    /// ```
    pub fn with_rate_limit(mut self, rate: T) -> Result<Self, ControlConfigError> {
        let r = rate.to_f64().unwrap_or(f64::NAN);
        finite("rate_limit", r)?;
        positive("rate_limit", r)?;
        self.rate = Some(rate);
        Ok(self)
    }

    /// The lower end of the range.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::Actuator;
    ///
    /// assert_eq!(Actuator::new(-5.0, 5.0)?.min(), -5.0);
    /// assert_eq!(Actuator::<f64>::unlimited().min(), f64::NEG_INFINITY);
    /// # Ok::<(), selftune_control::ControlConfigError>(())
    /// ```
    pub fn min(&self) -> T {
        self.min
    }
    /// The upper end of the range.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::Actuator;
    ///
    /// assert_eq!(Actuator::new(-5.0, 5.0)?.max(), 5.0);
    /// assert_eq!(Actuator::new(0.0, 700.0)?.max(), 700.0);
    /// # Ok::<(), selftune_control::ControlConfigError>(())
    /// ```
    pub fn max(&self) -> T {
        self.max
    }
    /// The rate limit per sample, if any.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::Actuator;
    ///
    /// let act = Actuator::new(0.0, 700.0)?;
    /// assert_eq!(act.rate_limit(), None);
    /// assert_eq!(act.with_rate_limit(25.0)?.rate_limit(), Some(25.0));
    /// # Ok::<(), selftune_control::ControlConfigError>(())
    /// ```
    pub fn rate_limit(&self) -> Option<T> {
        self.rate
    }

    /// Clamps `x` to the range (no health report); the rate limit does not apply.
    /// A NaN stays NaN, as with [`f64::clamp`]: no range can say which input it
    /// meant ([`limit`](Self::limit) holds the previous input instead).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::Actuator;
    ///
    /// let act = Actuator::new(0.0, 10.0)?.with_rate_limit(1.0)?;
    /// assert_eq!(act.clamp(12.0), 10.0);
    /// assert_eq!(act.clamp(-3.0), 0.0);
    /// assert_eq!(act.clamp(4.5), 4.5);
    /// assert!(act.clamp(f64::NAN).is_nan());
    /// # Ok::<(), selftune_control::ControlConfigError>(())
    /// ```
    #[inline]
    pub fn clamp(&self, x: T) -> T {
        if x.is_nan() {
            return x;
        }
        x.max(self.min).min(self.max)
    }

    /// Applies the rate limit against `previous` (the last applied input), then
    /// the range; reports what it changed. A non-finite `previous` disables the
    /// rate limit for this sample.
    ///
    /// A NaN `command` is not an input: the actuator holds `previous` (clamped
    /// to the range) and reports [`Health::FALLBACK`]; if `previous` is not
    /// finite either, there is nothing to hold and the NaN comes back, still
    /// flagged, for the caller to replace (the regulator and [`Pi`](crate::Pi)
    /// fall back to their initial input). An infinite command is limited like
    /// any other, to a finite end of a finite range.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::Actuator;
    /// use selftune_core::Health;
    ///
    /// let act = Actuator::new(0.0, 10.0)?.with_rate_limit(2.0)?;
    /// assert_eq!(act.limit(5.0, 4.0), (5.0, Health::NONE));
    /// assert_eq!(act.limit(9.0, 4.0), (6.0, Health::RATE_LIMITED));
    /// // Rate-limited to 11, then clamped to 10: both are reported.
    /// assert_eq!(act.limit(20.0, 9.0), (10.0, Health::RATE_LIMITED | Health::SATURATED));
    /// // No valid previous input: only the range applies.
    /// assert_eq!(act.limit(9.0, f64::NAN), (9.0, Health::NONE));
    /// // A NaN command is not an input: the previous one is held.
    /// assert_eq!(act.limit(f64::NAN, 4.0), (4.0, Health::FALLBACK));
    /// assert_eq!(act.limit(f64::INFINITY, 9.5), (10.0, Health::RATE_LIMITED | Health::SATURATED));
    /// # Ok::<(), selftune_control::ControlConfigError>(())
    /// ```
    #[inline]
    pub fn limit(&self, command: T, previous: T) -> (T, Health) {
        if command.is_nan() {
            return (self.clamp(previous), Health::FALLBACK);
        }
        let mut h = Health::NONE;
        let mut u = command;
        if let Some(r) = self.rate {
            if previous.is_finite() {
                let lo = previous - r;
                let hi = previous + r;
                if u < lo {
                    u = lo;
                    h.insert(Health::RATE_LIMITED);
                } else if u > hi {
                    u = hi;
                    h.insert(Health::RATE_LIMITED);
                }
            }
        }
        if u < self.min {
            u = self.min;
            h.insert(Health::SATURATED);
        } else if u > self.max {
            u = self.max;
            h.insert(Health::SATURATED);
        }
        (u, h)
    }
}

impl<T: Scalar> Default for Actuator<T> {
    fn default() -> Self {
        Self::unlimited()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_holds_the_previous_input_and_infinities_are_limited() {
        let act = Actuator::new(0.0, 10.0)
            .unwrap()
            .with_rate_limit(1.0)
            .unwrap();
        assert_eq!(act.limit(f64::NAN, 5.0), (5.0, Health::FALLBACK));
        assert_eq!(act.limit(f64::NAN, 12.0), (10.0, Health::FALLBACK));
        let (u, h) = act.limit(f64::NAN, f64::NAN);
        assert!(u.is_nan());
        assert_eq!(h, Health::FALLBACK);
        assert!(Actuator::<f64>::unlimited().clamp(f64::NAN).is_nan());
        assert_eq!(act.limit(f64::NEG_INFINITY, f64::NAN).0, 0.0);
        assert_eq!(act.clamp(f64::INFINITY), 10.0);
    }

    #[test]
    fn validates_the_range() {
        assert!(Actuator::new(1.0, 1.0).is_err());
        assert!(Actuator::new(f64::NAN, 1.0).is_err());
        assert!(Actuator::new(f64::NEG_INFINITY, 1.0).is_ok());
        let act = Actuator::new(0.0, 700.0).unwrap();
        assert!(act.with_rate_limit(0.0).is_err());
        assert!(act.with_rate_limit(f64::INFINITY).is_err());
    }
}
