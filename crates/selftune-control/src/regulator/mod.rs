//! The self-tuning regulator: any [`Estimator`] composed with any [`Design`].
//!
//! Each sample `t`, [`control`](Controller::control)`(w_t, y_t)`:
//!
//! 1. records the input the plant received at `t − 1` (told through
//!    [`applied`](Controller::applied), or the regulator's own command if it was not told);
//! 2. if `y_t` is not finite: holds the last applied input, reports
//!    [`Health::MEASUREMENT_REJECTED`], skips the update and keeps the time
//!    alignment of the history by repeating the last valid output;
//! 3. updates the estimator with the regressor built from the past outputs and
//!    the past **applied** inputs (`φ_t = [−y_{t−1} … −y_{t−na}, v_{t−nk} …, 1]`,
//!    target `y_t`), once that history is complete (at once when the history
//!    was [filled](SelfTuningRegulatorBuilder::initial_output));
//! 4. copies `θ̂` for the design, projects `b̂₀` if configured, and in an
//!    incremental model multiplies `Â` by `1 − q⁻¹`;
//! 5. asks the design for the input (while warming up the design does not
//!    run: the regulator applies the warm-up input); a design that returns
//!    none triggers the [`FallbackPolicy`];
//! 6. applies the rate limit and the actuator range and returns the command,
//!    which is always finite, with the health of the sample.
//!
//! [`control`](Controller::control) is these stages as named calls, in this
//! order; the one place an applied input enters the history is
//! [`applied`](Controller::applied) (step 1 confirms the regulator's own
//! command through the same call when the loop did not report one).
//!
//! # Model variables
//!
//! - *Absolute*: `v = u`, the model's `y` is the measurement; a constant
//!   `c` ([`ArxOrders::with_constant`]) absorbs the operating point (a bias term).
//! - *Deviation*: with an [`OperatingPoint`](selftune_core::OperatingPoint), `v = u − u₀` and the model's
//!   output is `y − y₀`.
//! - *Incremental*: `v = Δu_t = u_t − u_{t−1}` and the estimator fits
//!   `Â Δy_t = B̂ Δu_{t−nk} + e_t`; the law then acts on `Δu` and the
//!   integrator `u_t = u_{t−1} + Δu_t` (on the *applied* `u_{t−1}`, so
//!   saturation cannot wind it up) gives integral action: no steady offset
//!   after a load change. Combinable with deviation variables, not with a constant.

mod access;
mod builder;
mod control;
mod measured;
mod noise;
mod options;
mod supervision;
mod variables;

pub use builder::SelfTuningRegulatorBuilder;
pub use options::{B0Projection, B0Sign, FallbackPolicy, WarmUp, WarmUpInput};

use alloc::vec;
use alloc::vec::Vec;
use selftune_core::{
    ArxOrders, ArxParameters, Controller, Diagnostics, Estimator, EstimatorFlags, Health, Scalar,
};
use selftune_kernels::{ArxRegressor, RecursiveArx};

use crate::design::{Action, Design, DesignInput, FallbackReason};
use crate::ControlConfigError;
use crate::{Actuator, RegulatorError};
use measured::Measured;
use options::Prbs;
use supervision::{Supervision, Verdict};
use variables::ModelVariables;

/// A self-tuning regulator. See the [module docs](self) for one step.
///
/// Build it with [`SelfTuningRegulator::builder`].
///
/// # Examples
///
/// A regulator with the GMV law on a first-order plant, with a tiny
/// hand-written least-squares estimator (any [`Estimator`] works, for example
/// `selftune_rls::Rls`):
///
/// ```
/// use selftune_control::{Gmv, SelfTuningRegulator, UStar};
/// use selftune_core::{ArxOrders, Controller, Estimator, EstimatorErrorKind};
///
/// // Normalized-gradient estimator for two parameters.
/// struct Ng { theta: [f64; 2] }
/// impl Estimator for Ng {
///     type Error = EstimatorErrorKind;
///     fn update(&mut self, phi: &[f64], y: f64) -> Result<f64, Self::Error> {
///         let e = y - self.predict(phi);
///         let n = 1.0 + phi.iter().map(|p| p * p).sum::<f64>();
///         for (t, p) in self.theta.iter_mut().zip(phi) { *t += e * p / n; }
///         Ok(e)
///     }
///     fn parameters(&self) -> &[f64] { &self.theta }
///     fn reset(&mut self) { self.theta = [0.0, 1.0]; }
/// }
///
/// let orders = ArxOrders::new(1, 1, 1)?;
/// let law = Gmv::builder().control_penalty(0.1).u_star(UStar::Model).build()?;
/// let mut reg = SelfTuningRegulator::builder(orders, Ng { theta: [0.0, 1.0] }, law)
///     .initial_input(0.0)
///     .build()?;
/// // The plant y_{t+1} = 0.9 y_t + 0.5 u_t.
/// let (mut y, w) = (0.0, 1.0);
/// for _ in 0..300 {
///     let u = reg.control(w, y)?;
///     reg.applied(u);
///     y = 0.9 * y + 0.5 * u;
/// }
/// assert!((y - w).abs() < 1e-3);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct SelfTuningRegulator<E, D, T: Scalar = f64> {
    /// The estimator and the past outputs and inputs in model variables, the
    /// history both `φ` and the design read: the estimator is fed through
    /// [`RecursiveArx::update_with`], with `φ` and the target from the
    /// [`ModelVariables`].
    arx: Feed<E, T>,
    design: D,
    /// What the builder validated; fixed for the regulator's life.
    settings: Settings<T>,
    /// How much of the history is complete, and the last valid output.
    signals: Signals<T>,
    /// The input the plant received, and the command not yet confirmed.
    input: AppliedInput<T>,
    /// The parameters the design sees (after the `b̂₀` projection and, in an
    /// incremental model, with `Ā = (1 − q⁻¹) Â`).
    design_theta: DesignTheta<T>,
    /// What the regulator reports: counts, health, `u*`, and the warm-up clock.
    status: Status<T>,
    /// The model checks before use: `Ĉ`, and with a [`ModelCheck`](crate::supervisor::ModelCheck)
    /// `b̂₀` and the closed loop, with the last good model.
    supervision: Supervision<T, E>,
    /// The measured inputs of a MISO model (their history and the full
    /// `φ_t`); `None` for one input.
    measured: Option<Measured<T>>,
}

/// The regulator's validated configuration.
#[derive(Debug, Clone)]
struct Settings<T> {
    /// The estimator's orders.
    orders: ArxOrders,
    /// The orders of the model the design sees.
    design_orders: ArxOrders,
    variables: ModelVariables<T>,
    actuator: Actuator<T>,
    projection: B0Projection<T>,
    fallback: FallbackPolicy,
    warm_up: WarmUp<T>,
    /// The input applied before the first sample (absolute units).
    initial_input: T,
    /// The output the history is filled with, if any (absolute units).
    initial_output: Option<T>,
}

/// The bookkeeping of the signal history (the history itself is the
/// regulator's [`RecursiveArx`]'s regressor).
#[derive(Debug, Clone)]
struct Signals<T> {
    /// Valid outputs and inputs recorded since the start, capped at the
    /// history's lengths: the estimator waits for both to be complete.
    filled_outputs: usize,
    filled_inputs: usize,
    /// The last valid output (model variables), held when a measurement is rejected.
    last_output: Option<T>,
}

/// The history in model variables: the past model outputs `y_t … y_{t−na}`
/// (one lag more in an incremental model) and inputs `v_{t−1} … v_{t−nk−nb+1}`,
/// newest first. The estimator's `φ` and the design's histories both read it.
type History<T> = ArxRegressor<T, Vec<T>>;

/// The estimator fed through the [`History`].
type Feed<E, T> = RecursiveArx<E, T, Vec<T>>;

/// The applied input, as the plant received it.
#[derive(Debug, Clone, Copy)]
struct AppliedInput<T> {
    /// The last input that entered the history (absolute units).
    last_applied: T,
    /// The last command returned by `control`.
    last_command: T,
    /// `last_command` has not entered the history yet: it does at the next
    /// `control` unless `applied` tells the regulator otherwise first.
    pending: bool,
    /// The inputs the history's latest and previous entries stand for
    /// (absolute units): the applied ones, or the measured ones where
    /// [`measured_input`](Controller::measured_input) told them.
    model_last: T,
    model_prev: T,
}

/// The parameters the design sees: its own copy of `θ̂`, or `θ̂` itself
/// when the copy would equal it.
#[derive(Debug, Clone)]
pub(super) struct DesignTheta<T> {
    /// The copy (after the projection, the augmentation, the supervision).
    copy: Vec<T>,
    /// Whether the design reads the estimate itself this sample.
    estimate: bool,
}

impl<T: Scalar> DesignTheta<T> {
    /// A copy of `n` zeros, in use.
    pub(super) fn new(n: usize) -> Self {
        Self {
            copy: vec![T::zero(); n],
            estimate: false,
        }
    }

    /// The design's parameters, given the estimate `theta`.
    #[inline]
    fn get<'a>(&'a self, theta: &'a [T]) -> &'a [T] {
        if self.estimate {
            theta
        } else {
            &self.copy
        }
    }
}

/// What the regulator reports, and the warm-up clock.
#[derive(Debug, Clone)]
struct Status<T> {
    samples: u64,
    adaptation: bool,
    health: Health,
    u_star: Option<T>,
    rejected_updates: u64,
    prbs: Prbs,
    /// The weight of the next estimator update
    /// ([`weight_next_update`](Controller::weight_next_update); 1 otherwise).
    next_weight: T,
    /// `φ_t` is in the feed's buffer already (formed by
    /// [`predicted_measurement`](Controller::predicted_measurement) from the
    /// history as it is): the update does not form it again.
    phi_formed: bool,
}

/// The orders of input 0 alone (the same orders for a SISO model): the
/// shape of the `y`, `u` history.
pub(super) fn siso_part(orders: ArxOrders) -> Result<ArxOrders, ControlConfigError> {
    if orders.is_siso() {
        return Ok(orders);
    }
    Ok(
        ArxOrders::armax(orders.na(), orders.nb(), orders.nc(), orders.nk())?
            .with_constant(orders.has_constant()),
    )
}

impl<T: Scalar> Signals<T> {
    /// The estimator `estimator` of `orders` fed through an empty history
    /// long enough for a design of `design_orders`, and that history's
    /// bookkeeping. The history is in model variables (the regulator's
    /// [`ModelVariables`] convert; the regressor's own operating point is the origin).
    fn new<E: Estimator<T>>(
        orders: ArxOrders,
        design_orders: ArxOrders,
        estimator: E,
    ) -> Result<(Feed<E, T>, Self), ControlConfigError> {
        // y_t … y_{t−na} for the design (a pole-placement S has degree na);
        // at least na + 1 outputs, as the differenced regressor needs, and
        // `nc` values of each for GMV with `Ĉ`
        let nc = orders.nc();
        let outputs = vec![T::zero(); (design_orders.na() + 1).max(nc)];
        let inputs = vec![T::zero(); orders.input_history().max(nc)];
        // (a MISO model's measured inputs have their own history: this one
        // holds `y` and `u`, with the SISO part of the orders)
        let orders = siso_part(orders)?;
        let history = ArxRegressor::from_buffers(orders, outputs, inputs)?;
        // φ is the ARX part: an ARMAX estimator keeps its own residual history
        let phi = vec![T::zero(); orders.n_regressors()];
        let arx = RecursiveArx::from_parts_any_regressor_length(estimator, history, phi)?;
        let signals = Self {
            filled_outputs: 0,
            filled_inputs: 0,
            last_output: None,
        };
        Ok((arx, signals))
    }

    /// Whether the estimator may update: both histories are complete.
    #[inline]
    fn complete(&self, history: &History<T>) -> bool {
        self.filled_outputs >= history.outputs().len()
            && self.filled_inputs >= history.inputs().len()
    }

    /// Records the model output `ym` (a valid one counts towards a complete history).
    #[inline]
    fn record_output(&mut self, history: &mut History<T>, ym: T, valid: bool) {
        history.push_output(ym);
        if valid {
            self.filled_outputs = (self.filled_outputs + 1).min(history.outputs().len());
            self.last_output = Some(ym);
        }
    }

    /// Records the model input `v`.
    #[inline]
    fn record_input(&mut self, history: &mut History<T>, v: T) {
        history.push_input(v);
        self.filled_inputs = (self.filled_inputs + 1).min(history.inputs().len());
    }

    /// Clears the history, or fills it as if the plant had rested at
    /// `(ym, v)` forever (model variables).
    fn restore(&mut self, history: &mut History<T>, rest: Option<(T, T)>) {
        match rest {
            Some((ym, v)) => history.fill(ym, v),
            None => history.clear(),
        }
        let filled = rest.is_some();
        self.filled_outputs = if filled { history.outputs().len() } else { 0 };
        self.filled_inputs = if filled { history.inputs().len() } else { 0 };
        self.last_output = rest.map(|(ym, _)| ym);
    }
}

impl<E, D, T> SelfTuningRegulator<E, D, T>
where
    T: Scalar,
    E: Estimator<T>,
    D: Design<T>,
{
    /// A builder for a regulator with the given model orders, estimator and design.
    ///
    /// The estimator must have `orders.n_parameters()` parameters; a prior
    /// `θ₀` and `P₀` are the estimator's own settings.
    ///
    /// # Examples
    ///
    /// Minimum variance on `y_{t+1} = 0.9 y_t + 0.5 u_t`:
    ///
    /// ```
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::{ArxOrders, Controller};
    /// # use selftune_control::doc_fixture::*; // KnownModel: a known, fixed θ, so the numbers are exact
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .build()?;
    /// // u = (w − 0.9 y) / 0.5: deadbeat, y_{t+1} = 0.9·0 + 0.5·2 = w
    /// assert_eq!(reg.control(1.0, 0.0)?, 2.0);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn builder(
        orders: ArxOrders,
        estimator: E,
        design: D,
    ) -> SelfTuningRegulatorBuilder<E, D, T> {
        SelfTuningRegulatorBuilder::new(orders, estimator, design)
    }

    /// The applied input `u` enters the history (the one place it does), and
    /// the design is told (a `u*` filter follows it).
    #[inline]
    fn record_applied(&mut self, u: T) {
        let v = self.settings.variables.input(u, self.input.last_applied);
        self.signals.record_input(self.arx.regressor_mut(), v);
        self.design.applied(v);
        self.input.last_applied = u;
        self.input.pending = false;
        self.input.model_prev = self.input.model_last;
        self.input.model_last = u;
        self.status.phi_formed = false;
    }

    /// The measured input `r` replaces the latest input of the history (as
    /// a model input: `r − u₀`, or `r` less the previous entry's input); the
    /// integrator's base stays the applied input.
    fn record_measured(&mut self, r: T) -> bool {
        let v = self.settings.variables.input(r, self.input.model_prev);
        if !self.arx.regressor_mut().replace_input(0, v) {
            return false;
        }
        self.input.model_last = r;
        self.status.phi_formed = false;
        true
    }

    /// Stage 0: the last command counts as applied unless
    /// [`applied`](Controller::applied) said otherwise.
    #[inline]
    fn confirm_last_command(&mut self) {
        if self.input.pending {
            self.record_applied(self.input.last_command);
        }
    }

    /// Starts the health report of a sample; whether it is a warm-up sample.
    #[inline]
    fn start_health(&mut self) -> bool {
        let mut health = Health::NONE;
        if !self.status.adaptation {
            health.insert(Health::FROZEN);
        }
        let warming = self.in_warm_up();
        if warming {
            health.insert(Health::WARMING_UP);
        }
        self.status.health = health;
        warming
    }

    /// Stage 1: the measurement in model variables; `None` (and the held
    /// output recorded, to keep the history aligned) if it is not finite.
    #[inline]
    fn take_measurement(&mut self, measurement: T) -> Option<T> {
        if measurement.is_finite() {
            return Some(self.settings.variables.output(measurement));
        }
        self.status.health.insert(Health::MEASUREMENT_REJECTED);
        let held = self.signals.last_output.unwrap_or_else(T::zero);
        self.signals
            .record_output(self.arx.regressor_mut(), held, false);
        None
    }

    /// Stage 2: one estimator update with `φ_t` from the history before
    /// `y_t` (once it is complete, unless frozen); `y_t` is recorded once
    /// `φ_t` is formed.
    #[inline]
    fn update_estimator(&mut self, ym: T, weight: T, formed: bool) {
        let complete = self.signals.complete(self.arx.regressor());
        let paused = self.supervision.watch_excitation(
            &self.settings.variables,
            &mut self.arx,
            complete,
            self.status.adaptation,
            &mut self.status.health,
        );
        let signals = &mut self.signals;
        let complete = complete && self.measured.as_ref().is_none_or(Measured::complete);
        if self.status.adaptation && !paused && complete && weight > T::zero() {
            let vars = &self.settings.variables;
            let updated = if let Some(m) = self.measured.as_mut() {
                // MISO: the full φ_t (the SISO part and the measured inputs)
                if !formed {
                    m.form(vars, self.arx.regressor());
                }
                let history = self.arx.regressor_mut();
                let target = vars.estimator_target(ym, history.output_lag(0));
                signals.record_output(history, ym, true);
                let est = self.arx.estimator_mut();
                if weight == T::one() {
                    est.update(&m.phi, target)
                } else {
                    est.update_weighted(&m.phi, target, weight)
                }
            } else {
                // `y_t` enters the history as soon as `φ_t` and the target are
                // formed: the estimator's update then runs between the history's
                // writes and the design's reads of it (a read of values still
                // being written waits for them)
                self.arx.update_weighted_with(weight, |history, phi| {
                    if !formed {
                        vars.regressor(history, phi);
                    }
                    let target = vars.estimator_target(ym, history.output_lag(0));
                    signals.record_output(history, ym, true);
                    target
                })
            };
            let guarded = match updated {
                Ok(_) => self
                    .arx
                    .estimator()
                    .diagnostics()
                    .flags
                    .contains(EstimatorFlags::GUARD_ACTIVE),
                Err(_) => {
                    self.status.rejected_updates += 1;
                    true
                }
            };
            if guarded {
                self.status.health.insert(Health::ESTIMATOR_GUARD);
            }
        } else {
            signals.record_output(self.arx.regressor_mut(), ym, true);
        }
    }

    /// Stage 3: the design's copy of `θ̂` (the incremental augmentation, the
    /// `b̂₀` projection), then the model supervision (`Ĉ` replaced by the last
    /// Schur-stable one if it is not stable; with a model check, the last good
    /// model for one that fails); the verdict, with `projected` whether the
    /// projection changed `b̂₀`.
    fn check_model(&mut self) -> (Verdict, bool) {
        let s = &self.settings;
        let na = s.design_orders.na();
        let theta = self.arx.parameters();
        let dt = &mut self.design_theta;
        // The design reads θ̂ itself when its copy would equal it: the same
        // variables, `b̂₀` inside the projection's range (and not zero, whose
        // sign a projection may change), no `Ĉ` and no model check (the
        // supervision then passes the copy unchanged). This saves the copy
        // and the design's reads of values just written.
        dt.estimate = false;
        if s.variables.is_deviation()
            && s.design_orders.nc() == 0
            && self.supervision.model_check().is_none()
            && theta.len() == dt.copy.len()
        {
            let b0 = theta[na];
            let mut projected = b0;
            if !s.projection.apply(&mut projected) && b0 != T::zero() {
                dt.estimate = true;
                return (Verdict::Estimate, false);
            }
        }
        s.variables.design_parameters(s.orders, theta, &mut dt.copy);
        let projected = s.projection.apply(&mut dt.copy[na]);
        let rho = self.design.control_penalty();
        let incremental = !s.variables.is_deviation();
        let verdict = self
            .supervision
            .supervise(&mut dt.copy, s.design_orders, rho, incremental);
        (verdict, projected)
    }

    /// Stage 4: the design's input in absolute units, with the
    /// [`FallbackPolicy`] when it has none.
    #[inline]
    fn design_input(&mut self, reference: T) -> T {
        let vars = self.settings.variables;
        let last = self.input.last_applied;
        let theta = self.design_theta.get(self.arx.parameters());
        let action = match ArxParameters::new(self.settings.design_orders, theta) {
            Ok(model) => self.design.compute(&DesignInput {
                model,
                outputs: self.arx.regressor().outputs(),
                inputs: self.arx.regressor().inputs(),
                reference: vars.reference(reference),
                measured: self.measured.as_ref().map_or(&[], |m| m.values()),
            }),
            // design_theta is sized from design_orders at construction
            Err(_) => Action::fallback(FallbackReason::NotStarted, None),
        };
        self.status.u_star = action.u_star.and_then(|s| vars.plant_u_star(s));
        if action.fallback.is_some() {
            self.status.health.insert(Health::FALLBACK);
        }
        let v = action.input.or(match self.settings.fallback {
            FallbackPolicy::Hold => None,
            FallbackPolicy::UStar => action.u_star,
        });
        v.map_or(last, |v| vars.plant_input(v, last))
    }

    /// Stage 4 in warm-up: the warm-up input (the design does not run).
    fn warm_up_input(&mut self) -> T {
        match self.settings.warm_up.input() {
            WarmUpInput::Hold(u) => u,
            WarmUpInput::Prbs {
                center,
                amplitude,
                hold,
                ..
            } => {
                if self.status.prbs.next(hold) {
                    center + amplitude
                } else {
                    center - amplitude
                }
            }
        }
    }

    /// Stage 5: the rate limit and the actuator range, a finite command
    /// whatever the design asked for; the sample is counted.
    #[inline]
    fn limit(&mut self, command: T) -> T {
        let actuator = &self.settings.actuator;
        let last = self.input.last_applied;
        let (mut u, h) = actuator.limit(command, last);
        self.status.health.insert(h);
        if !u.is_finite() {
            u = actuator.clamp(last);
            self.status.health.insert(Health::FALLBACK);
            if !u.is_finite() {
                u = actuator.clamp(self.settings.initial_input);
            }
        }
        self.input.last_command = u;
        self.input.pending = true;
        self.status.samples += 1;
        u
    }

    /// The state of construction, with the estimator and the design as they are.
    fn restore(&mut self) {
        let s = &self.settings;
        let vars = s.variables;
        let rest = s
            .initial_output
            .map(|y| (vars.output(y), vars.resting_input(s.initial_input)));
        self.signals.restore(self.arx.regressor_mut(), rest);
        if let Some(m) = self.measured.as_mut() {
            m.restore(rest.is_some());
        }
        self.input = AppliedInput {
            last_applied: s.initial_input,
            last_command: s.initial_input,
            pending: false,
            model_last: s.initial_input,
            model_prev: s.initial_input,
        };
        let st = &mut self.status;
        st.samples = 0;
        st.health = Health::NONE;
        st.u_star = None;
        st.rejected_updates = 0;
        st.prbs.reset();
        st.next_weight = T::one();
        st.phi_formed = false;
        self.supervision.reset();
        let _ = self.check_model();
        // (a prior's unstable `Ĉ` or failed model is replaced, but not counted as a sample's)
        self.supervision.reset_counts();
    }
}

#[cfg(test)]
mod tests;
