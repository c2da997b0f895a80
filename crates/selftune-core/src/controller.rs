//! Controllers: from a reference and a measurement to an input.
//!
//! Each sample the loop calls [`Controller::control`] with the reference `w_t`
//! and the measured output `y_t`, applies the returned input (possibly clamped
//! by an actuator, possibly with injected noise) and then tells the controller
//! what the plant really received with [`Controller::applied`]. An adaptive law
//! builds its regressor from that applied input, never from its own command, so
//! saturation does not corrupt the estimates.
//!
//! # Contract
//!
//! - `control` never returns a NaN or an infinity. A non-finite measurement is
//!   either an error or held over (the last applied input returned again), and
//!   the [`Health`] says which; implementations document their choice.
//! - `applied` is called exactly once after every successful `control`, before
//!   the next one; a controller that is not told keeps its own command as the
//!   applied input.
//! - Neither allocates.

use crate::{Diagnostics, Scalar};

/// The error a [`Controller`] returns.
///
/// It is `Debug` and `Display`, so a runner reports it as a sentence.
pub trait ControllerError: core::fmt::Debug + core::fmt::Display {
    /// The kind of error, for generic code.
    fn kind(&self) -> ControllerErrorKind;
}

/// What went wrong in a controller, independent of the implementation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ControllerErrorKind {
    /// The reference or the measurement is not finite and the controller does not hold.
    NonFiniteInput,
    /// Another error.
    Other,
}

impl ControllerError for core::convert::Infallible {
    fn kind(&self) -> ControllerErrorKind {
        match *self {}
    }
}

impl ControllerError for ControllerErrorKind {
    fn kind(&self) -> ControllerErrorKind {
        *self
    }
}

impl core::fmt::Display for ControllerErrorKind {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            ControllerErrorKind::NonFiniteInput => "the reference or the measurement is not finite",
            ControllerErrorKind::Other => "controller error",
        })
    }
}

impl core::error::Error for ControllerErrorKind {}

crate::flags::flag_set! {
    /// Per-step health of a controller (a small bit set).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_core::Health;
    ///
    /// let h = Health::SATURATED | Health::FALLBACK;
    /// assert_eq!(h.names().collect::<Vec<_>>(), ["SATURATED", "FALLBACK"]);
    /// ```
    pub struct Health {
        /// The command was clamped to the actuator range.
        SATURATED = 0,
        /// The command was limited by the actuator's rate limit.
        RATE_LIMITED = 1,
        /// A parameter projection (for example on the sign of `b₀`) was applied.
        PROJECTED = 2,
        /// Adaptation is frozen.
        FROZEN = 3,
        /// The law fell back (to hold or to `u*`) instead of dividing by a near-zero gain.
        FALLBACK = 4,
        /// The estimator's anti-windup guard was active.
        ESTIMATOR_GUARD = 5,
        /// The measurement was not finite: the last applied input was held.
        MEASUREMENT_REJECTED = 6,
        /// The regulator is in its warm-up phase: it identifies but does not act.
        WARMING_UP = 7,
        /// The new estimate failed the regulator's model check: the design
        /// used the last model that passed (or held the input before any did).
        MODEL_REJECTED = 8,
        /// Adaptation is paused by the supervisor (poor excitation).
        ADAPTATION_PAUSED = 9,
        /// The excitation monitor finds the data poorly exciting.
        POORLY_EXCITED = 10,
        /// A probing dither is added to the command (poor excitation).
        PROBING = 11,
        /// A supervisor's backup controller acts instead of the adaptive law.
        BACKUP = 12,
        /// Poor excitation: the estimator adapts with its forgetting factor
        /// raised to the supervisor's bound (no covariance wind-up).
        FORGETTING_BOUNDED = 13,
    }
}

/// A feedback law.
///
/// Required: [`control`](Self::control) and [`applied`](Self::applied).
/// Adaptive controllers also override [`estimates`](Self::estimates) and
/// [`estimator_diagnostics`](Self::estimator_diagnostics) so a recorder can log
/// them.
///
/// # Examples
///
/// A proportional law with an actuator clamp, driven for two samples:
///
/// ```
/// use selftune_core::{Controller, ControllerErrorKind, Health};
///
/// struct P { kp: f64, last: f64, health: Health }
/// impl Controller for P {
///     type Error = ControllerErrorKind;
///     fn control(&mut self, w: f64, y: f64) -> Result<f64, Self::Error> {
///         if !y.is_finite() {
///             self.health = Health::MEASUREMENT_REJECTED;
///             return Ok(self.last);
///         }
///         self.health = Health::NONE;
///         let u = self.kp * (w - y);
///         if u > 10.0 { self.health.insert(Health::SATURATED); }
///         Ok(u.min(10.0))
///     }
///     fn applied(&mut self, u: f64) { self.last = u; }
///     fn health(&self) -> Health { self.health }
/// }
///
/// let mut c = P { kp: 2.0, last: 0.0, health: Health::NONE };
/// let u = c.control(1.0, 0.5).unwrap();
/// c.applied(u);
/// assert_eq!(u, 1.0);
/// assert_eq!(c.control(1.0, f64::NAN).unwrap(), 1.0);
/// assert!(c.health().contains(Health::MEASUREMENT_REJECTED));
/// ```
pub trait Controller<T: Scalar = f64> {
    /// The error `control` returns.
    type Error: ControllerError;

    /// Computes the input for this sample from the reference `w_t` and the
    /// measured output `y_t`.
    ///
    /// # Errors
    ///
    /// Implementation-defined; see [`ControllerErrorKind`]. The returned value,
    /// when `Ok`, is always finite.
    fn control(&mut self, reference: T, measurement: T) -> Result<T, Self::Error>;

    /// Tells the controller the input the plant actually received this sample
    /// (after saturation, rate limits and injected noise).
    fn applied(&mut self, u: T);

    /// Restores the state the controller was built with. The default does nothing.
    fn reset(&mut self) {}

    /// The health of the last `control` call. The default reports nothing.
    fn health(&self) -> Health {
        Health::NONE
    }

    /// The model parameters an adaptive controller currently uses
    /// (`a1…a_na, b0…b_{nb−1}[, bias]` for an ARX model, named by
    /// [`ArxOrders::parameter_name`](crate::ArxOrders::parameter_name)); empty by default.
    fn estimates(&self) -> &[T] {
        &[]
    }

    /// The diagnostics of the estimator inside an adaptive controller; `None` by default.
    fn estimator_diagnostics(&self) -> Option<Diagnostics<T>> {
        None
    }

    /// The orders of the model behind [`estimates`](Self::estimates), so a recorder can
    /// name them ([`ArxOrders::parameter_name`](crate::ArxOrders::parameter_name)):
    /// `Some` only if `estimates()` has
    /// [`n_parameters`](crate::ArxOrders::n_parameters) entries in that order; `None`
    /// by default.
    fn model_orders(&self) -> Option<crate::ArxOrders> {
        None
    }
}

macro_rules! forward_controller {
    ($($ptr:ty),*) => {$(
        impl<T: Scalar, C: Controller<T> + ?Sized> Controller<T> for $ptr {
            type Error = C::Error;
            fn control(&mut self, reference: T, measurement: T) -> Result<T, Self::Error> {
                (**self).control(reference, measurement)
            }
            fn applied(&mut self, u: T) {
                (**self).applied(u)
            }
            fn reset(&mut self) {
                (**self).reset()
            }
            fn health(&self) -> Health {
                (**self).health()
            }
            fn estimates(&self) -> &[T] {
                (**self).estimates()
            }
            fn estimator_diagnostics(&self) -> Option<Diagnostics<T>> {
                (**self).estimator_diagnostics()
            }
            fn model_orders(&self) -> Option<crate::ArxOrders> {
                (**self).model_orders()
            }
        }
    )*};
}

forward_controller!(&mut C);
#[cfg(feature = "alloc")]
forward_controller!(alloc::boxed::Box<C>);
