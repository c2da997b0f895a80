//! Validated construction of a [`SelfTuningRegulator`].

use selftune_core::{ArxOrders, Estimator, Health, OperatingPoint, Scalar};

use super::options::Prbs;
use super::variables::ModelVariables;
use super::{AppliedInput, Settings, Signals, Status};
use super::{B0Projection, FallbackPolicy, SelfTuningRegulator, WarmUp, WarmUpInput};
use crate::design::Design;
use crate::error::ControlConfigError;
use crate::supervisor::{ExcitationPolicy, ModelCheck};
use crate::Actuator;

/// Builds a [`SelfTuningRegulator`]; see [`SelfTuningRegulator::builder`].
///
/// Defaults: absolute variables, no increment, no actuator limits, no
/// projection, [`FallbackPolicy::Hold`], no warm-up, initial input `u₀` (0 in
/// absolute variables, clamped into the actuator range), history unfilled.
///
/// # Examples
///
/// ```
/// use selftune_control::{Actuator, Gmv, SelfTuningRegulator};
/// use selftune_core::{ArxOrders, OperatingPoint};
/// # use selftune_control::doc_fixture::*; // KnownModel: a known, fixed θ, so the numbers are exact
///
/// let orders = ArxOrders::new(1, 1, 1)?;
/// let reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
///     .build()?;
/// assert_eq!(reg.last_applied(), 0.0);
/// assert_eq!(reg.actuator(), &Actuator::unlimited());
/// assert!(!reg.in_warm_up() && reg.adaptation_enabled());
/// // the default initial input u₀ = 800 is clamped into 0–700 V
/// let reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
///     .operating_point(OperatingPoint::new(0.0, 800.0)?)
///     .actuator(Actuator::new(0.0, 700.0)?)
///     .build()?;
/// assert_eq!(reg.last_applied(), 700.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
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
    model_check: Option<ModelCheck<T>>,
    pub(super) excitation: Option<super::supervision::ExcitationSetup<T, E>>,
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
            model_check: None,
            excitation: None,
        }
    }

    /// Deviation variables around `op`: the model sees `y − y₀` and `u − u₀`.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::{ArxOrders, Controller, OperatingPoint};
    /// # use selftune_control::doc_fixture::*; // KnownModel: a known, fixed θ, so the numbers are exact
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .operating_point(OperatingPoint::new(10.0, 5.0)?) // (y₀, u₀)
    ///     .build()?;
    /// assert_eq!(reg.last_applied(), 5.0); // the initial input defaults to u₀
    /// // the model sees y − y₀ = 0 and w − y₀ = 1: v = 1 / 0.5, u = u₀ + v
    /// assert_eq!(reg.control(11.0, 10.0)?, 7.0);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn operating_point(mut self, op: OperatingPoint<T>) -> Self {
        self.op = op;
        self
    }

    /// An incremental (`Δu`) model: integral action (default `false`).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{ControlConfigError, Gmv, SelfTuningRegulator};
    /// use selftune_core::{ArxOrders, Controller};
    /// # use selftune_control::doc_fixture::*; // KnownModel: a known, fixed θ, so the numbers are exact
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .incremental(true)
    ///     .initial_input(1.0)
    ///     .build()?;
    /// assert_eq!(reg.design_orders().na(), 2);
    /// assert_eq!(reg.control(1.0, 0.0)?, 3.0); // u = 1 + Δu, Δu = 1 / 0.5
    /// let err = SelfTuningRegulator::builder(orders.with_constant(true), KnownModel::new(&[-0.9, 0.5, 0.0])?, Gmv::minimum_variance())
    ///     .incremental(true)
    ///     .build()
    ///     .unwrap_err();
    /// assert!(matches!(err, ControlConfigError::Unsupported(_)));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn incremental(mut self, incremental: bool) -> Self {
        self.incremental = incremental;
        self
    }

    /// Actuator range and rate limit (default: unlimited).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Actuator, Gmv, SelfTuningRegulator};
    /// use selftune_core::{ArxOrders, Controller, Health};
    /// # use selftune_control::doc_fixture::*; // KnownModel: a known, fixed θ, so the numbers are exact
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .actuator(Actuator::new(-1.0, 1.0)?)
    ///     .build()?;
    /// assert_eq!(reg.control(1.0, 0.0)?, 1.0); // the law asks for 2
    /// assert!(reg.health().contains(Health::SATURATED));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn actuator(mut self, actuator: Actuator<T>) -> Self {
        self.actuator = actuator;
        self
    }

    /// A projection of `b̂₀` (default: none).
    ///
    /// # Examples
    ///
    /// An estimate with the wrong sign of `b̂₀`:
    ///
    /// ```
    /// use selftune_control::{B0Projection, Gmv, SelfTuningRegulator};
    /// use selftune_core::{ArxOrders, Controller, Health};
    /// # use selftune_control::doc_fixture::*; // KnownModel: a known, fixed θ, so the numbers are exact
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, -0.5])?, Gmv::minimum_variance())
    ///     .b0_projection(B0Projection::positive(0.25)?)
    ///     .build()?;
    /// assert_eq!(reg.control(1.0, 0.0)?, 4.0); // u = w / 0.25
    /// assert!(reg.health().contains(Health::PROJECTED));
    /// assert_eq!(reg.design_parameters(), &[-0.9, 0.25]);
    /// assert_eq!(reg.estimates(), &[-0.9, -0.5]); // the estimator's θ̂ is left alone
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn b0_projection(mut self, projection: B0Projection<T>) -> Self {
        self.projection = projection;
        self
    }

    /// Checks every new estimate before the design uses it (default: none;
    /// only an ARMAX model's `Ĉ` is checked): `b̂₀`'s sign and size, the
    /// closed loop `B̂ + ρÂ` of a law with a penalty `ρ`
    /// ([`Design::control_penalty`]) inside the check's radius, and `Ĉ`;
    /// only when `θ̂` moved by more than the check's re-check threshold. A
    /// model that fails is not used: the last good one is
    /// ([`Health::MODEL_REJECTED`](selftune_core::Health::MODEL_REJECTED)).
    /// The check runs after the [`b0_projection`](Self::b0_projection).
    ///
    /// # Examples
    ///
    /// A model whose closed loop `B̂ + ρÂ = 0.5 + 0.1(1 − 1.2q⁻¹)` has its
    /// root at 0.2 passes; the prior is the last good model:
    ///
    /// ```
    /// use selftune_control::supervisor::ModelCheck;
    /// use selftune_control::{Gmv, SelfTuningRegulator, UStar};
    /// use selftune_core::{ArxOrders, Controller, Health};
    /// # use selftune_control::doc_fixture::*;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let law = Gmv::builder().control_penalty(0.1).u_star(UStar::Fixed(0.0)).build()?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-1.2, 0.5])?, law)
    ///     .model_check(ModelCheck::new().radius(0.9))
    ///     .build()?;
    /// reg.control(1.0, 0.0)?;
    /// assert!(!reg.health().contains(Health::MODEL_REJECTED));
    /// // b̂₀ = 0.01: B̂ + ρÂ = 0.11 − 0.12q⁻¹ has its root at 1.09
    /// reg.estimator_mut().parameters_mut()[1] = 0.01;
    /// reg.control(1.0, 0.0)?;
    /// assert!(reg.health().contains(Health::MODEL_REJECTED));
    /// assert_eq!(reg.design_parameters(), &[-1.2, 0.5]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn model_check(mut self, check: ModelCheck<T>) -> Self {
        self.model_check = Some(check);
        self
    }

    /// Watches the excitation of the estimator's regressor `φ` with an
    /// [`ExcitationMonitor`](crate::supervisor::ExcitationMonitor) (default:
    /// none): the health says when the data excite the model poorly
    /// ([`Health::POORLY_EXCITED`](selftune_core::Health::POORLY_EXCITED)), and the policy says
    /// whether adaptation pauses meanwhile and whether a probing dither is
    /// added to the command. Validated by [`build`](Self::build).
    ///
    /// # Examples
    ///
    /// A dither of ±0.1 while excitation is poor (a constant regressor):
    ///
    /// ```
    /// use selftune_control::supervisor::ExcitationPolicy;
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::{ArxOrders, Controller, Health};
    /// # use selftune_control::doc_fixture::*;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .initial_output(0.0)
    ///     .excitation(ExcitationPolicy::new().every(1).dither(0.1, 1))
    ///     .build()?;
    /// let u: f64 = reg.control(0.0, 0.0)?; // MV asks for 0
    /// assert_eq!(u.abs(), 0.1);
    /// assert!(reg.health().contains(Health::PROBING));
    /// let err = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .excitation(ExcitationPolicy::new().window(1))
    ///     .build();
    /// assert!(err.is_err());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn excitation(mut self, policy: ExcitationPolicy<T>) -> Self {
        self.excitation = Some(super::supervision::ExcitationSetup::plain(policy));
        self
    }

    /// What to do when the design returns no input (default: hold).
    ///
    /// # Examples
    ///
    /// With `b̂₀ = 0` and `ρ = 0` the law cannot divide; here the regulator applies `u*`:
    ///
    /// ```
    /// use selftune_control::{FallbackPolicy, Gmv, SelfTuningRegulator, UStar};
    /// use selftune_core::{ArxOrders, Controller, Health};
    /// # use selftune_control::doc_fixture::*; // KnownModel: a known, fixed θ, so the numbers are exact
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let law = Gmv::builder().u_star(UStar::Fixed(3.0)).build()?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.0])?, law)
    ///     .fallback(FallbackPolicy::UStar)
    ///     .build()?;
    /// assert_eq!(reg.control(1.0, 0.0)?, 3.0);
    /// assert!(reg.health().contains(Health::FALLBACK));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn fallback(mut self, policy: FallbackPolicy) -> Self {
        self.fallback = policy;
        self
    }

    /// A warm-up phase that identifies without acting (default: none).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Gmv, SelfTuningRegulator, WarmUp};
    /// use selftune_core::{ArxOrders, Controller, Health};
    /// # use selftune_control::doc_fixture::*; // KnownModel: a known, fixed θ, so the numbers are exact
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .warm_up(WarmUp::hold(2, 0.5)?)
    ///     .build()?;
    /// for _ in 0..2 {
    ///     assert_eq!(reg.control(1.0, 0.0)?, 0.5);
    ///     assert!(reg.health().contains(Health::WARMING_UP));
    /// }
    /// assert_eq!(reg.control(1.0, 0.0)?, 2.0); // then the law acts
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn warm_up(mut self, warm_up: WarmUp<T>) -> Self {
        self.warm_up = warm_up;
        self
    }

    /// The input applied before the first sample (absolute units): the first
    /// held value and the start of the integrator and of a low-pass `u*`.
    ///
    /// # Examples
    ///
    /// With `b̂₀ = 0` the law falls back to holding, and the first value held is the initial input:
    ///
    /// ```
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::{ArxOrders, Controller};
    /// # use selftune_control::doc_fixture::*; // KnownModel: a known, fixed θ, so the numbers are exact
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.0])?, Gmv::minimum_variance())
    ///     .initial_input(0.5)
    ///     .build()?;
    /// assert_eq!(reg.last_applied(), 0.5);
    /// assert_eq!(reg.control(1.0, 0.0)?, 0.5);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn initial_input(mut self, u: T) -> Self {
        self.initial_input = Some(u);
        self
    }

    /// Fills the history as if the plant had rested at `(y, initial_input)`
    /// forever, so the estimator updates from the first sample. Without it the
    /// estimator waits for a complete history (`max(na + 1, nk + nb − 1)` samples,
    /// one more in an incremental model).
    ///
    /// # Examples
    ///
    /// With `na = nb = nk = 1` the estimator otherwise waits `max(na + 1, nk + nb − 1) = 2` samples:
    ///
    /// ```
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::{ArxOrders, Controller};
    /// # use selftune_control::doc_fixture::*; // KnownModel: a known, fixed θ, so the numbers are exact
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut filled = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .initial_output(0.0)
    ///     .build()?;
    /// let mut empty = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .build()?;
    /// let mut updates = Vec::new();
    /// for _ in 0..3 {
    ///     filled.control(1.0, 0.0)?;
    ///     empty.control(1.0, 0.0)?;
    ///     updates.push((filled.estimator().updates(), empty.estimator().updates()));
    /// }
    /// assert_eq!(updates, [(1, 0), (2, 0), (3, 1)]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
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
    /// - [`ControlConfigError::OutOfRange`] naming `initial_input`, or a warm-up
    ///   level (`warm_up_input`; `center`, `center - amplitude` or
    ///   `center + amplitude` of a PRBS), outside the actuator range;
    /// - whatever the design's [`start`](Design::start) refuses.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Actuator, ControlConfigError, Gmv, SelfTuningRegulator};
    /// use selftune_core::ArxOrders;
    /// # use selftune_control::doc_fixture::*; // KnownModel: a known, fixed θ, so the numbers are exact
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let err = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5, 0.0])?, Gmv::minimum_variance())
    ///     .build()
    ///     .unwrap_err();
    /// assert_eq!(err, ControlConfigError::ParameterCount { expected: 2, found: 3 });
    /// let err = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .actuator(Actuator::new(0.0, 700.0)?)
    ///     .initial_input(800.0)
    ///     .build()
    ///     .unwrap_err();
    /// let range = "the actuator range";
    /// assert_eq!(err, ControlConfigError::OutOfRange { field: "initial_input", range, value: 800.0 });
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn build(mut self) -> Result<SelfTuningRegulator<E, D, T>, ControlConfigError> {
        let orders = self.orders;
        let found = self.estimator.n_parameters();
        if found != orders.n_parameters() {
            return Err(ControlConfigError::ParameterCount {
                expected: orders.n_parameters(),
                found,
            });
        }
        let variables = if self.incremental {
            ModelVariables::incremental(self.op, orders)?
        } else {
            ModelVariables::deviation(self.op)
        };
        let initial_input = self.checked_initial_input()?;
        if let Some(y) = self.initial_output {
            if !y.is_finite() {
                return Err(ControlConfigError::NonFinite {
                    field: "initial_output",
                });
            }
        }
        self.check_warm_up_levels()?;
        let design_orders = variables.design_orders(orders)?;
        self.design
            .start(&variables.design_setup(design_orders, initial_input))?;
        let seed = match self.warm_up.input() {
            WarmUpInput::Prbs { seed, .. } => seed,
            WarmUpInput::Hold(_) => 1,
        };
        let (arx, signals) = Signals::new(orders, design_orders, self.estimator)?;
        let measured = super::Measured::new(orders, &variables);
        // (the excitation monitor watches the `y`, `u` part of φ)
        let watched = super::siso_part(orders)?.n_regressors();
        let mut reg = SelfTuningRegulator {
            arx,
            design: self.design,
            settings: Settings {
                orders,
                design_orders,
                variables,
                actuator: self.actuator,
                projection: self.projection,
                fallback: self.fallback,
                warm_up: self.warm_up,
                initial_input,
                initial_output: self.initial_output,
            },
            signals,
            input: AppliedInput {
                last_applied: initial_input,
                last_command: initial_input,
                pending: false,
                model_last: initial_input,
                model_prev: initial_input,
            },
            design_theta: super::DesignTheta::new(design_orders.n_parameters()),
            supervision: super::Supervision::new(
                design_orders,
                watched,
                self.model_check,
                self.excitation,
            )?,
            status: Status {
                samples: 0,
                adaptation: true,
                health: Health::NONE,
                u_star: None,
                rejected_updates: 0,
                prbs: Prbs::new(seed),
                next_weight: T::one(),
                phi_formed: false,
            },
            measured,
        };
        reg.restore();
        Ok(reg)
    }

    /// The initial input: the one given, checked, or `u₀` clamped into the
    /// actuator range.
    fn checked_initial_input(&self) -> Result<T, ControlConfigError> {
        let Some(u) = self.initial_input else {
            return Ok(self.actuator.clamp(self.op.u0));
        };
        if !u.is_finite() {
            return Err(ControlConfigError::NonFinite {
                field: "initial_input",
            });
        }
        self.check_in_range("initial_input", u)?;
        Ok(u)
    }

    /// Every warm-up level must lie in the actuator range, or the plant would
    /// not get the excitation the warm-up promises.
    fn check_warm_up_levels(&self) -> Result<(), ControlConfigError> {
        if self.warm_up.samples() == 0 {
            return Ok(());
        }
        match self.warm_up.input() {
            WarmUpInput::Hold(u) => self.check_in_range("warm_up_input", u),
            WarmUpInput::Prbs {
                center, amplitude, ..
            } => {
                self.check_in_range("center", center)?;
                self.check_in_range("center - amplitude", center - amplitude)?;
                self.check_in_range("center + amplitude", center + amplitude)
            }
        }
    }

    /// [`ControlConfigError::OutOfRange`] naming `field` unless `x` lies in the actuator range.
    fn check_in_range(&self, field: &'static str, x: T) -> Result<(), ControlConfigError> {
        if x >= self.actuator.min() && x <= self.actuator.max() {
            return Ok(());
        }
        Err(ControlConfigError::OutOfRange {
            field,
            range: "the actuator range",
            value: x.to_f64().unwrap_or(f64::NAN),
        })
    }
}
