//! Controllers: from a reference and a measurement to an input. The protocol
//! a runner and a law agree on is on [`Controller`]'s page; [`Health`] is the
//! per-sample report.

use crate::{Diagnostics, Scalar};

crate::macros::error_kind! {
    /// The error a [`Controller`] returns: `Debug` and `Display`, so a runner
    /// reports it as a sentence.
    pub trait ControllerError;
    /// What went wrong in a controller, independent of the implementation.
    pub enum ControllerErrorKind {
        /// The reference or the measurement is not finite and the controller does not hold.
        NonFiniteInput => "the reference or the measurement is not finite",
        /// Another error.
        Other => "controller error",
    }
}

crate::macros::flag_set! {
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
/// Required: [`control`](Self::control) and [`applied`](Self::applied).
/// Adaptive controllers also override [`estimates`](Self::estimates) and
/// [`estimator_diagnostics`](Self::estimator_diagnostics) so a recorder can
/// log them. Every other method has a default that changes nothing, and a
/// wrapper forwards every one of them.
///
/// # Protocol
///
/// Each sample, in this order:
///
/// 1. a loop that measures disturbances (inputs of the plant the controller
///    does not set, such as a prime mover's torque) passes them with
///    [`measured_disturbances`](Self::measured_disturbances)`(v_t)`; a
///    supervisor may call [`predicted_measurement`](Self::predicted_measurement),
///    [`weight_next_update`](Self::weight_next_update) and
///    [`revise_measurement`](Self::revise_measurement);
/// 2. [`control`](Self::control)`(w_t, y_t)` (or
///    [`control_with_outputs`](Self::control_with_outputs)) returns the input;
/// 3. the loop applies it (possibly clamped by an actuator, with injected
///    noise, changed by an actuator fault) and calls
///    [`applied`](Self::applied) with what the plant really received:
///    exactly once after every successful `control`, before the next one (a
///    controller that is not told keeps its own command as the applied
///    input). An adaptive law builds its regressor from that input, never
///    from its own command, so saturation does not corrupt the estimates;
/// 4. a loop with an input readback then calls
///    [`measured_input`](Self::measured_input).
///
/// `control` never returns a NaN or an infinity: a non-finite measurement is
/// either an error or held over (the last applied input returned again), the
/// [`Health`] says which, and implementations document their choice. Neither
/// `control` nor `applied` (nor `measured_disturbances`) allocates.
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

    /// Restores the state the controller was built with (signals, estimates,
    /// counters). Configuration is kept, whether it adapts included (a
    /// regulator's `set_adaptation(false)`, an estimator's
    /// [`Freeze`](crate::Freeze)): a frozen controller stays frozen. The
    /// default does nothing.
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

    /// The orders of the model behind [`estimates`](Self::estimates), which
    /// name them ([`ArxOrders::parameter_name`](crate::ArxOrders::parameter_name)):
    /// `Some` only if `estimates()` has
    /// [`n_parameters`](crate::ArxOrders::n_parameters) entries in that order; `None` by default.
    fn model_orders(&self) -> Option<crate::ArxOrders> {
        None
    }

    /// The control step of a controller that reads more of the plant than the
    /// controlled output (a state-feedback law, a measured disturbance), with
    /// [`control`](Self::control)'s protocol: a runner that knows the plant's
    /// outputs calls it instead of `control`.
    ///
    /// `outputs` holds every output of the plant in its
    /// [`output_names`](crate::Plant::output_names) order, the controlled one
    /// as measured (the same value as `measurement`). The default ignores
    /// `outputs` and calls `control`. An implementation that needs a given
    /// number of outputs checks `outputs.len()` and returns an error, never
    /// panics.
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
    /// are not the θ of an ARX model (`kr`, `ky` of a model-reference law, a
    /// direct self-tuner's own coefficients): as many names as `estimates()`
    /// has entries. Empty by default: a runner then names the estimates from
    /// [`model_orders`](Self::model_orders) (`a1 …, b0 …`).
    fn estimate_names(&self) -> &[&'static str] {
        &[]
    }

    /// The names of the signals this controller reports every sample (`kp`,
    /// `ti`, `td` of an auto-tuner, `reference_model_output`), fixed for the
    /// controller's life so a recorder sizes its columns once; empty by default.
    fn signal_names(&self) -> &[&'static str] {
        &[]
    }

    /// The one-step prediction `ŷ_t` of the measurement the next
    /// [`control`](Self::control) receives, in measurement units, from the
    /// data up to the last applied input and the current estimate (for an
    /// ARX model `φ_tᵀθ̂_{t−1}`); a supervisor's outlier gate passes it to the
    /// law in place of an outlier. It takes `&mut self` because a controller
    /// not told the applied input may first confirm its own command, as its
    /// next `control` would; calling it does not change what that `control`
    /// returns. `None` (the default) without a model or a complete history.
    fn predicted_measurement(&mut self) -> Option<T> {
        None
    }

    /// Tells the controller the measured disturbances `v_t`, one value per
    /// measured input in the order it was configured with (not the readback
    /// of `u`: that is [`measured_input`](Self::measured_input)). A
    /// feedforward law records them; its
    /// [`predicted_measurement`](Self::predicted_measurement) then includes
    /// `D̂ v`. A value not given this sample is held. A wrong number of values
    /// or a non-finite one is the implementation's to refuse (it holds the
    /// last values and reports it in its [`Health`]), never a panic. The
    /// default ignores `v`.
    fn measured_disturbances(&mut self, v: &[T]) {
        let _ = v;
    }

    /// Weights the estimator update of the next [`control`](Self::control)
    /// call, and that call only, by `weight`: `1` is the ordinary update, `0`
    /// skips it (the history still records the sample), a value in between is
    /// a bounded-influence update
    /// ([`Estimator::update_weighted`](crate::Estimator::update_weighted)); a
    /// NaN or negative weight is taken as 0, one above 1 as 1. Returns whether
    /// the controller honours it; the default does not (`false`).
    fn weight_next_update(&mut self, weight: T) -> bool {
        let _ = weight;
        false
    }

    /// Revises the measurement that the [`control`](Self::control) call `lag`
    /// calls ago received (`0`: the last one) in the history the model and
    /// the law read from then on; what was computed from the old value stays.
    /// A supervisor's outlier gate calls it for the samples it replaced by
    /// [`predicted_measurement`](Self::predicted_measurement) once the run of
    /// outliers proves a lasting change (a step of the plant or its load).
    /// Returns whether the sample was revised; the default keeps no history
    /// (`false`), and a non-finite `measurement` is not recorded (`false`).
    fn revise_measurement(&mut self, lag: usize, measurement: T) -> bool {
        let _ = (lag, measurement);
        false
    }

    /// The input the plant was measured to receive at the last sample (an
    /// input readback), told after [`applied`](Self::applied). `applied` is
    /// what the integrators track (a PI's back-calculation, an incremental
    /// law's base), to which a loop may pass only the limit-type differences
    /// (a saturation, a stuck actuator: tracking a gain loss would turn it
    /// into an offset); `measured_input` is every difference, for a controller
    /// whose model history should hold the input the plant really had (its
    /// estimator need not learn an actuator's gain loss as a plant change).
    /// Returns whether it was used; the default ignores it (`false`), as does
    /// any implementation for a non-finite value.
    fn measured_input(&mut self, u: T) -> bool {
        let _ = u;
        false
    }

    /// Writes the current value of each signal of
    /// [`signal_names`](Self::signal_names), in that order, into `out`
    /// (`out.len() == signal_names().len()`); a signal without a value yet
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
            crate::macros::forward_methods! {
                fn control(&mut self, reference: T, measurement: T) -> Result<T, Self::Error>;
                fn applied(&mut self, u: T);
                fn reset(&mut self);
                fn health(&self) -> Health;
                fn estimates(&self) -> &[T];
                fn estimator_diagnostics(&self) -> Option<Diagnostics<T>>;
                fn model_orders(&self) -> Option<crate::ArxOrders>;
                fn control_with_outputs(&mut self, reference: T, measurement: T, outputs: &[T])
                    -> Result<T, Self::Error>;
                fn estimate_names(&self) -> &[&'static str];
                fn signal_names(&self) -> &[&'static str];
                fn signals(&self, out: &mut [T]);
                fn predicted_measurement(&mut self) -> Option<T>;
                fn weight_next_update(&mut self, weight: T) -> bool;
                fn measured_disturbances(&mut self, v: &[T]);
                fn revise_measurement(&mut self, lag: usize, measurement: T) -> bool;
                fn measured_input(&mut self, u: T) -> bool;
            }
        }
    )*};
}

forward_controller!(&mut C);
#[cfg(feature = "alloc")]
forward_controller!(alloc::boxed::Box<C>);
