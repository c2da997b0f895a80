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
/// let act = Actuator::dwig().with_rate_limit(50.0)?;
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
    pub fn unlimited() -> Self {
        Self {
            min: T::neg_infinity(),
            max: T::infinity(),
            rate: None,
        }
    }

    /// The DWIG's excitation source: 0–700 V, no rate limit.
    pub fn dwig() -> Self {
        Self {
            min: T::zero(),
            max: T::from(700.0).unwrap_or_else(T::infinity),
            rate: None,
        }
    }

    /// The same range with a rate limit of `rate` input units per sample.
    ///
    /// # Errors
    ///
    /// [`ControlConfigError::NotPositive`] unless `rate > 0` and finite.
    pub fn with_rate_limit(mut self, rate: T) -> Result<Self, ControlConfigError> {
        let r = rate.to_f64().unwrap_or(f64::NAN);
        finite("rate_limit", r)?;
        positive("rate_limit", r)?;
        self.rate = Some(rate);
        Ok(self)
    }

    /// The lower end of the range.
    pub fn min(&self) -> T {
        self.min
    }
    /// The upper end of the range.
    pub fn max(&self) -> T {
        self.max
    }
    /// The rate limit per sample, if any.
    pub fn rate_limit(&self) -> Option<T> {
        self.rate
    }

    /// Clamps `x` to the range (no health report).
    #[inline]
    pub fn clamp(&self, x: T) -> T {
        x.max(self.min).min(self.max)
    }

    /// Applies the rate limit against `previous` (the last applied input), then
    /// the range; reports what it changed. A non-finite `previous` disables the
    /// rate limit for this sample.
    #[inline]
    pub fn limit(&self, command: T, previous: T) -> (T, Health) {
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
    fn validates_the_range() {
        assert!(Actuator::new(1.0, 1.0).is_err());
        assert!(Actuator::new(f64::NAN, 1.0).is_err());
        assert!(Actuator::new(f64::NEG_INFINITY, 1.0).is_ok());
        assert!(Actuator::<f64>::dwig().with_rate_limit(0.0).is_err());
        assert!(Actuator::<f64>::dwig()
            .with_rate_limit(f64::INFINITY)
            .is_err());
    }
}
