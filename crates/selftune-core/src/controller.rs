//! Controllers: from a reference and a measurement to an input.
//!
//! The trait [`Controller`] carries the protocol a runner and a law agree on
//! (on its page: the order of the calls, what `applied` means, what a
//! non-finite measurement does); [`Health`] is the per-sample report and
//! [`ControllerError`] the error shape.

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
    pub struct Health: u32 {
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
        /// An identification experiment (for example a relay auto-tuner's
        /// oscillation) drives the input instead of a feedback law.
        EXPERIMENT = 14,
        /// Candidate gains or a candidate model failed their certificate: the
        /// last certified ones stay in use.
        CERTIFICATE_REFUSED = 15,
        /// The measurement was judged an outlier and replaced for the law.
        OUTLIER_GATED = 16,
    }
}

/// A feedback law.
///
/// # Protocol
///
/// Each sample the loop calls [`control`](Self::control) with the reference
/// `w_t` and the measured output `y_t`, applies the returned input (possibly
/// clamped by an actuator, possibly with injected noise, possibly changed by
/// an actuator fault) and then tells the controller what the plant really
/// received with [`applied`](Self::applied). An adaptive law builds its
/// regressor from that applied input, never from its own command, so
/// saturation does not corrupt the estimates.
///
/// - `control` never returns a NaN or an infinity. A non-finite measurement is
///   either an error or held over (the last applied input returned again), and
///   the [`Health`] says which; implementations document their choice.
/// - `applied` is called exactly once after every successful `control`, before
///   the next one; a controller that is not told keeps its own command as the
///   applied input.
/// - The provided methods a runner or a supervisor may call between the two
///   ([`predicted_measurement`](Self::predicted_measurement) before `control`,
///   [`weight_next_update`](Self::weight_next_update) before the `control`
///   whose update it weights) have defaults that change nothing; a wrapper
///   forwards every one of them.
/// - A loop that measures disturbances (inputs of the plant the controller
///   does not set, such as a prime mover's torque) calls
///   [`measured_disturbances`](Self::measured_disturbances)`(v_t)` each sample *before*
///   `control`, with the values at `t` in the order the controller was
///   configured with; a feedforward law reads them in that `control`. The
///   default ignores them.
/// - Neither `control` nor `applied` (nor `measured_disturbances`) allocates.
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

    /// Restores the state the controller was built with: its signals, its
    /// estimates and its counters. Configuration is kept, and whether an
    /// adaptive controller adapts (a regulator frozen by `set_adaptation(false)`,
    /// an estimator's [`Freeze`](crate::Freeze)) is configuration: a frozen
    /// controller stays frozen after a reset. The default does nothing.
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

    /// The control step for a controller that reads more of the plant than the
    /// controlled output (a state-feedback law, a measured disturbance).
    ///
    /// `outputs` holds every output of the plant, in the plant's
    /// [`output_names`](crate::Plant::output_names) order; the controlled one
    /// appears there as measured (after measurement noise and sensor faults,
    /// the same value as `measurement`), the others as the plant gives them. A
    /// runner that knows the plant's outputs calls this method instead of
    /// [`control`](Self::control), with the same protocol: one
    /// [`applied`](Self::applied) after every successful call.
    ///
    /// The default ignores `outputs` and calls [`control`](Self::control), so
    /// a controller that needs only the measurement implements nothing more.
    /// An implementation that needs a given number of outputs checks
    /// `outputs.len()` and returns an error, never panics.
    ///
    /// # Errors
    ///
    /// As [`control`](Self::control).
    fn control_with_outputs(
        &mut self,
        reference: T,
        measurement: T,
        outputs: &[T],
    ) -> Result<T, Self::Error> {
        let _ = outputs;
        self.control(reference, measurement)
    }

    /// The names of the entries of [`estimates`](Self::estimates) when they
    /// are not the θ of an ARX model (for example `kr`, `ky` of a
    /// model-reference law, or a direct self-tuner's own coefficients).
    ///
    /// Empty by default: a runner then names the estimates from
    /// [`model_orders`](Self::model_orders) (`a1 …, b0 …`). When not empty it
    /// has as many names as `estimates()` has entries.
    fn estimate_names(&self) -> &[&'static str] {
        &[]
    }

    /// The names of the signals this controller reports every sample (for
    /// example `kp`, `ti`, `td` of an auto-tuner, or
    /// `reference_model_output`); empty by default.
    ///
    /// The set is fixed for a controller's life, so a recorder sizes its
    /// columns once.
    fn signal_names(&self) -> &[&'static str] {
        &[]
    }

    /// The adaptive law's one-step prediction `ŷ_t` of the measurement the
    /// next [`control`](Self::control) call receives, in measurement units,
    /// formed from the data up to the last applied input and the current
    /// estimate (before `y_t` is seen): for an ARX model `φ_tᵀθ̂_{t−1}` turned
    /// back into a measurement. A supervisor's outlier gate compares `y_t`
    /// with it and, for an outlier, passes `ŷ_t` to the law instead.
    ///
    /// It takes `&mut self` because a controller that was not told the
    /// applied input ([`applied`](Self::applied)) may first confirm its own
    /// command, as its next `control` would; calling it does not change what
    /// that `control` returns. `None` (the default) when the controller has
    /// no model, or its history is not complete yet.
    fn predicted_measurement(&mut self) -> Option<T> {
        None
    }

    /// Tells the controller the measured disturbances `v_t` (one value per
    /// measured input, in the order the controller was configured with)
    /// before this sample's [`control`](Self::control). (Not to be confused
    /// with [`measured_input`](Self::measured_input), the readback of the
    /// manipulated input `u`.)
    ///
    /// A feedforward law records them in its history; its model's
    /// prediction ([`predicted_measurement`](Self::predicted_measurement))
    /// then includes `D̂ v`. A value not given this sample is held (the last
    /// one given is used again). A wrong number of values, or a non-finite
    /// one, is the implementation's to refuse (it holds the last values and
    /// reports it in its [`Health`]); it never panics. The default ignores `v`.
    fn measured_disturbances(&mut self, v: &[T]) {
        let _ = v;
    }

    /// Weights the estimator update of the next [`control`](Self::control)
    /// call by `weight`: `1` is the ordinary update, `0` skips it (the law
    /// acts on the estimate it has; the history still records the sample),
    /// a value in between is a bounded-influence update
    /// ([`Estimator::update_weighted`](crate::Estimator::update_weighted)).
    /// The weight applies to that one call only; a NaN or negative weight is
    /// taken as 0 and one above 1 as 1.
    ///
    /// Returns whether the controller honours it; the default honours
    /// nothing (`false`): a controller without an estimator, or one that
    /// does not implement the path, adapts as usual.
    fn weight_next_update(&mut self, weight: T) -> bool {
        let _ = weight;
        false
    }

    /// Revises the measurement that the [`control`](Self::control) call
    /// `lag` calls ago received (`0`: the last one) to `measurement`: the
    /// controller rewrites the sample in the history its model and its law
    /// read from then on. What was already computed from the old value (the
    /// inputs applied, an update made with it) stays. A supervisor's outlier
    /// gate calls it, before the next `control`, for the samples it replaced
    /// by [`predicted_measurement`](Self::predicted_measurement) once the
    /// run of outliers proves to be a lasting change (a step of the plant or
    /// of its load), so that the prediction does not stay in the history.
    ///
    /// Returns whether the controller revised the sample; the default keeps
    /// no history of measurements and revises nothing (`false`). A
    /// non-finite `measurement` is not recorded (`false`).
    fn revise_measurement(&mut self, lag: usize, measurement: T) -> bool {
        let _ = (lag, measurement);
        false
    }

    /// The input the plant was measured to receive at the last sample (an
    /// input readback), told after [`applied`](Self::applied). The two can
    /// differ: `applied` is what the controller's integrators track (the
    /// back-calculation of a PI, the base of an incremental law), and a
    /// loop may pass it only the differences of the limit type (a
    /// saturation, a stuck actuator), because tracking a gain loss would
    /// turn it into an offset; `measured_input` is every difference, for a
    /// controller with a model of the plant, whose history then holds the
    /// input the plant really had (its estimator need not learn an
    /// actuator's gain loss as a change of the plant).
    ///
    /// Returns whether the controller used it; the default ignores it
    /// (`false`). A non-finite value is ignored.
    fn measured_input(&mut self, u: T) -> bool {
        let _ = u;
        false
    }

    /// Writes the current value of each signal of
    /// [`signal_names`](Self::signal_names), in that order, into `out`
    /// (`out.len() == signal_names().len()`). A signal without a value yet
    /// (gains before an auto-tuner's first commit) is NaN. The default writes
    /// nothing.
    fn signals(&self, out: &mut [T]) {
        let _ = out;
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
            fn control_with_outputs(
                &mut self,
                reference: T,
                measurement: T,
                outputs: &[T],
            ) -> Result<T, Self::Error> {
                (**self).control_with_outputs(reference, measurement, outputs)
            }
            fn estimate_names(&self) -> &[&'static str] {
                (**self).estimate_names()
            }
            fn signal_names(&self) -> &[&'static str] {
                (**self).signal_names()
            }
            fn signals(&self, out: &mut [T]) {
                (**self).signals(out)
            }
            fn predicted_measurement(&mut self) -> Option<T> {
                (**self).predicted_measurement()
            }
            fn weight_next_update(&mut self, weight: T) -> bool {
                (**self).weight_next_update(weight)
            }
            fn measured_disturbances(&mut self, v: &[T]) {
                (**self).measured_disturbances(v)
            }
            fn revise_measurement(&mut self, lag: usize, measurement: T) -> bool {
                (**self).revise_measurement(lag, measurement)
            }
            fn measured_input(&mut self, u: T) -> bool {
                (**self).measured_input(u)
            }
        }
    )*};
}

forward_controller!(&mut C);
#[cfg(feature = "alloc")]
forward_controller!(alloc::boxed::Box<C>);
