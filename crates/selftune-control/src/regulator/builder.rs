//! Validated construction of a [`SelfTuningRegulator`].

use alloc::vec;
use selftune_core::{ArxOrders, Estimator, Health, OperatingPoint, Scalar};

use super::options::Prbs;
use super::{B0Projection, FallbackPolicy, SelfTuningRegulator, WarmUp, WarmUpInput};
use crate::design::{Design, DesignSetup};
use crate::error::ControlConfigError;
use crate::history::SignalHistory;
use crate::Actuator;

/// Builds a [`SelfTuningRegulator`]; see [`SelfTuningRegulator::builder`].
///
/// Defaults: absolute variables, no increment, no actuator limits, no
/// projection, [`FallbackPolicy::Hold`], no warm-up, initial input `u₀` (0 in
/// absolute variables, clamped into the actuator range), history unfilled.
#[derive(Debug, Clone)]
pub struct SelfTuningRegulatorBuilder<E, D, T> {
    orders: ArxOrders,
    estimator: E,
    design: D,
    op: OperatingPoint<T>,
    incremental: bool,
    actuator: Actuator<T>,
    projection: B0Projection<T>,
    fallback: FallbackPolicy,
    warm_up: WarmUp<T>,
    initial_input: Option<T>,
    initial_output: Option<T>,
}

impl<E, D, T> SelfTuningRegulatorBuilder<E, D, T>
where
    T: Scalar,
    E: Estimator<T>,
    D: Design<T>,
{
    pub(super) fn new(orders: ArxOrders, estimator: E, design: D) -> Self {
        Self {
            orders,
            estimator,
            design,
            op: OperatingPoint::absolute(),
            incremental: false,
            actuator: Actuator::unlimited(),
            projection: B0Projection::none(),
            fallback: FallbackPolicy::Hold,
            warm_up: WarmUp::none(),
            initial_input: None,
            initial_output: None,
        }
    }

    /// Deviation variables around `op`: the model sees `y − y₀` and `u − u₀`.
    pub fn operating_point(mut self, op: OperatingPoint<T>) -> Self {
        self.op = op;
        self
    }

    /// An incremental (`Δu`) model: integral action (default `false`).
    pub fn incremental(mut self, incremental: bool) -> Self {
        self.incremental = incremental;
        self
    }

    /// Actuator range and rate limit (default: unlimited).
    pub fn actuator(mut self, actuator: Actuator<T>) -> Self {
        self.actuator = actuator;
        self
    }

    /// A projection of `b̂₀` (default: none).
    pub fn b0_projection(mut self, projection: B0Projection<T>) -> Self {
        self.projection = projection;
        self
    }

    /// What to do when the design returns no input (default: hold).
    pub fn fallback(mut self, policy: FallbackPolicy) -> Self {
        self.fallback = policy;
        self
    }

    /// A warm-up phase that identifies without acting (default: none).
    pub fn warm_up(mut self, warm_up: WarmUp<T>) -> Self {
        self.warm_up = warm_up;
        self
    }

    /// The input applied before the first sample (absolute units): the first
    /// held value and the start of the integrator and of a low-pass `u*`.
    pub fn initial_input(mut self, u: T) -> Self {
        self.initial_input = Some(u);
        self
    }

    /// Fills the history as if the plant had rested at `(y, initial_input)`
    /// forever, so the estimator updates from the first sample. Without it the
    /// estimator waits for a complete history (`max(na + 1, nk + nb − 1)` samples,
    /// one more in an incremental model).
    pub fn initial_output(mut self, y: T) -> Self {
        self.initial_output = Some(y);
        self
    }

    /// Validates and builds; starts the design.
    ///
    /// # Errors
    ///
    /// - [`ControlConfigError::ParameterCount`] if the estimator does not have
    ///   `orders.n_parameters()` parameters;
    /// - [`ControlConfigError::Unsupported`] for an incremental model with a constant;
    /// - [`ControlConfigError::NonFinite`] naming `initial_input` or `initial_output`;
    /// - [`ControlConfigError::OutOfRange`] naming `initial_input` (or the
    ///   warm-up `center`) outside the actuator range;
    /// - whatever the design's [`start`](Design::start) refuses.
    pub fn build(mut self) -> Result<SelfTuningRegulator<E, D, T>, ControlConfigError> {
        let o = self.orders;
        let found = self.estimator.n_parameters();
        if found != o.n_parameters() {
            return Err(ControlConfigError::ParameterCount {
                expected: o.n_parameters(),
                found,
            });
        }
        if self.incremental && o.has_constant() {
            return Err(ControlConfigError::Unsupported(
                "an incremental model cannot carry a constant term (it would be a ramp)",
            ));
        }
        let f = |x: T| x.to_f64().unwrap_or(f64::NAN);
        let in_range = |x: T| x >= self.actuator.min() && x <= self.actuator.max();
        let initial_input = match self.initial_input {
            Some(u) => {
                if !u.is_finite() {
                    return Err(ControlConfigError::NonFinite {
                        field: "initial_input",
                    });
                }
                if !in_range(u) {
                    return Err(ControlConfigError::OutOfRange {
                        field: "initial_input",
                        range: "the actuator range",
                        value: f(u),
                    });
                }
                u
            }
            None => self.actuator.clamp(self.op.u0),
        };
        if let Some(y) = self.initial_output {
            if !y.is_finite() {
                return Err(ControlConfigError::NonFinite {
                    field: "initial_output",
                });
            }
        }
        let (center, seed) = match self.warm_up.input() {
            WarmUpInput::Hold(u) => (u, 1),
            WarmUpInput::Prbs { center, seed, .. } => (center, seed),
        };
        if self.warm_up.samples() > 0 && !in_range(center) {
            return Err(ControlConfigError::OutOfRange {
                field: "center",
                range: "the actuator range",
                value: f(center),
            });
        }
        let design_orders = if self.incremental {
            ArxOrders::new(o.na() + 1, o.nb(), o.nk())?
        } else {
            o
        };
        let initial_v = if self.incremental {
            T::zero()
        } else {
            initial_input - self.op.u0
        };
        self.design.start(&DesignSetup {
            orders: design_orders,
            incremental: self.incremental,
            operating_point: self.op,
            initial_input: initial_v,
        })?;
        // y_t … y_{t−na} for the design (a pole-placement S has degree na), and
        // y_{t−1} … y_{t−na(−1)} for the regressor before y_t is pushed.
        let y_cap = design_orders.na() + 1;
        let v_cap = o.input_history();
        let mut reg = SelfTuningRegulator {
            estimator: self.estimator,
            design: self.design,
            orders: o,
            design_orders,
            op: self.op,
            incremental: self.incremental,
            actuator: self.actuator,
            projection: self.projection,
            fallback: self.fallback,
            warm_up: self.warm_up,
            initial_input,
            initial_output: self.initial_output,
            y_hist: SignalHistory::new(y_cap, T::zero()),
            v_hist: SignalHistory::new(v_cap, T::zero()),
            phi: vec![T::zero(); o.n_parameters()],
            theta_design: vec![T::zero(); design_orders.n_parameters()],
            filled_y: 0,
            filled_v: 0,
            samples: 0,
            last_applied: initial_input,
            last_command: initial_input,
            pending: false,
            last_output: None,
            adaptation: true,
            health: Health::NONE,
            u_star: None,
            rejected_updates: 0,
            prbs: Prbs::new(seed),
        };
        reg.restore();
        Ok(reg)
    }
}
