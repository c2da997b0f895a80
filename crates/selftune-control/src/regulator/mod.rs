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
//! 5. asks the design for the input (or, while warming up, applies the warm-up
//!    input); a design that returns none triggers the [`FallbackPolicy`];
//! 6. applies the rate limit and the actuator range and returns the command,
//!    which is always finite.
//!
//! # Model variables
//!
//! - *Absolute*: `v = u`, the model's `y` is the measurement; a constant
//!   `c` ([`ArxOrders::with_constant`]) absorbs the operating point (a bias term).
//! - *Deviation*: with an [`OperatingPoint`], `v = u − u₀` and the model's
//!   output is `y − y₀`.
//! - *Incremental*: `v = Δu_t = u_t − u_{t−1}` and the estimator fits
//!   `Â Δy_t = B̂ Δu_{t−nk} + e_t`; the law then acts on `Δu` and the
//!   integrator `u_t = u_{t−1} + Δu_t` (on the *applied* `u_{t−1}`, so
//!   saturation cannot wind it up) gives integral action: no steady offset
//!   after a load change. Combinable with deviation variables, not with a constant.

mod builder;
mod options;

pub use builder::SelfTuningRegulatorBuilder;
pub use options::{B0Projection, B0Sign, FallbackPolicy, WarmUp, WarmUpInput};

use alloc::vec::Vec;
use selftune_core::{
    ArxOrders, ArxParameters, Controller, Diagnostics, Estimator, EstimatorFlags, Health,
    OperatingPoint, Scalar,
};

use crate::design::{Action, Design, DesignInput, DesignSetup, FallbackReason};
use crate::history::SignalHistory;
use crate::ControlConfigError;
use crate::{Actuator, RegulatorError};
use options::Prbs;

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
    estimator: E,
    design: D,
    orders: ArxOrders,
    design_orders: ArxOrders,
    op: OperatingPoint<T>,
    incremental: bool,
    actuator: Actuator<T>,
    projection: B0Projection<T>,
    fallback: FallbackPolicy,
    warm_up: WarmUp<T>,
    initial_input: T,
    initial_output: Option<T>,
    // state
    y_hist: SignalHistory<T>,
    v_hist: SignalHistory<T>,
    phi: Vec<T>,
    theta_design: Vec<T>,
    filled_y: usize,
    filled_v: usize,
    samples: u64,
    last_applied: T,
    last_command: T,
    pending: bool,
    last_output: Option<T>,
    adaptation: bool,
    health: Health,
    u_star: Option<T>,
    rejected_updates: u64,
    prbs: Prbs,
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
    /// use selftune_control::KnownModel; // a known, fixed θ: the numbers below are exact
    /// # use selftune_core::Estimator;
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

    /// The estimator.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::{ArxOrders, Controller};
    /// use selftune_control::KnownModel; // a known, fixed θ: the numbers below are exact
    /// # use selftune_core::Estimator;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .initial_output(0.0)
    ///     .build()?;
    /// reg.control(1.0, 0.0)?;
    /// assert_eq!(reg.estimator().updates(), 1);
    /// assert_eq!(reg.estimator().parameters(), reg.estimates());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn estimator(&self) -> &E {
        &self.estimator
    }

    /// The estimator, mutably (for example to change its settings mid-run).
    ///
    /// # Examples
    ///
    /// Changing the estimate changes the next input:
    ///
    /// ```
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::{ArxOrders, Controller};
    /// use selftune_control::KnownModel; // a known, fixed θ: the numbers below are exact
    /// # use selftune_core::Estimator;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .build()?;
    /// assert_eq!(reg.control(1.0, 0.0)?, 2.0);
    /// reg.estimator_mut().parameters_mut()[1] = 0.25;
    /// assert_eq!(reg.control(1.0, 0.0)?, 4.0); // u = w / b̂₀
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn estimator_mut(&mut self) -> &mut E {
        &mut self.estimator
    }

    /// The design.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Design, Gmv, SelfTuningRegulator, UStar};
    /// use selftune_core::ArxOrders;
    /// use selftune_control::KnownModel; // a known, fixed θ: the numbers below are exact
    /// # use selftune_core::Estimator;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let law = Gmv::builder().control_penalty(0.5).u_star(UStar::Fixed(1.0)).build()?;
    /// let reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, law).build()?;
    /// assert_eq!(reg.design().control_penalty(), Some(0.5));
    /// assert_eq!(reg.design().u_star(), 1.0);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn design(&self) -> &D {
        &self.design
    }

    /// Replaces the design, [starting](Design::start) the new one for the
    /// model the regulator's design sees, and returns the old one.
    ///
    /// The new design starts at the input last applied (in the design's
    /// variables: `u − u₀`, or 0 in an incremental model), so a `u*` filter or
    /// `u*` from the model continues from where the loop is: a bumpless switch
    /// as far as `u*` is concerned. The estimator, the histories and the
    /// actuator's state are kept. Prefer this to [`design_mut`](Self::design_mut)
    /// when the whole design changes.
    ///
    /// # Errors
    ///
    /// The new design's [`start`](Design::start) error, for example a pole
    /// placement whose polynomials do not fit the orders. The regulator then
    /// keeps its old design, unchanged.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Design, Gmv, SelfTuningRegulator, UStar};
    /// use selftune_core::{ArxOrders, Controller};
    /// use selftune_control::KnownModel; // a known, fixed θ: the numbers below are exact
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .build()?;
    /// let law = Gmv::builder().control_penalty(0.5).u_star(UStar::Fixed(0.0)).build()?;
    /// let old = reg.set_design(law)?;
    /// assert_eq!(old.control_penalty(), Some(0.0));
    /// // (b̂₀ + ρ) u = w − 0.9 y + ρ u*  ⇒  u = 1 / (0.5 + 0.5)
    /// assert_eq!(reg.control(1.0, 0.0)?, 1.0);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_design(&mut self, mut design: D) -> Result<D, ControlConfigError> {
        let initial_input = if self.incremental {
            T::zero()
        } else {
            self.last_applied - self.op.u0
        };
        design.start(&DesignSetup {
            orders: self.design_orders,
            incremental: self.incremental,
            operating_point: self.op,
            initial_input,
        })?;
        Ok(core::mem::replace(&mut self.design, design))
    }

    /// The design, mutably: for changing a design's own settings in place.
    ///
    /// To replace the whole design use [`set_design`](Self::set_design),
    /// which starts it.
    ///
    /// # Examples
    ///
    /// A design assigned here must be [started](Design::start) for the model
    /// the regulator's design sees, or it falls back at every sample:
    ///
    /// ```
    /// use selftune_control::{Design, DesignSetup, Gmv, SelfTuningRegulator, UStar};
    /// use selftune_core::{ArxOrders, Controller, OperatingPoint};
    /// use selftune_control::KnownModel; // a known, fixed θ: the numbers below are exact
    /// # use selftune_core::Estimator;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .build()?;
    /// let mut law = Gmv::builder().control_penalty(0.5).u_star(UStar::Fixed(0.0)).build()?;
    /// let operating_point = OperatingPoint::absolute();
    /// law.start(&DesignSetup { orders: reg.design_orders(), incremental: false, operating_point, initial_input: 0.0 })?;
    /// *reg.design_mut() = law;
    /// // (b̂₀ + ρ) u = w − 0.9 y + ρ u*  ⇒  u = 1 / (0.5 + 0.5)
    /// assert_eq!(reg.control(1.0, 0.0)?, 1.0);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn design_mut(&mut self) -> &mut D {
        &mut self.design
    }

    /// The estimator's model orders.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::ArxOrders;
    /// use selftune_control::KnownModel; // a known, fixed θ: the numbers below are exact
    /// # use selftune_core::Estimator;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .build()?;
    /// assert_eq!(reg.orders(), orders);
    /// assert_eq!(reg.design_orders(), orders); // the same without an increment
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn orders(&self) -> ArxOrders {
        self.orders
    }

    /// The orders of the model the design sees (`na + 1` in an incremental model).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::ArxOrders;
    /// use selftune_control::KnownModel; // a known, fixed θ: the numbers below are exact
    /// # use selftune_core::Estimator;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .incremental(true)
    ///     .build()?;
    /// assert_eq!(reg.orders(), orders);
    /// assert_eq!(reg.design_orders(), ArxOrders::new(2, 1, 1)?);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn design_orders(&self) -> ArxOrders {
        self.design_orders
    }

    /// The parameters the design used at the last step (after projection and,
    /// in an incremental model, with `Â` multiplied by `1 − q⁻¹`).
    ///
    /// # Examples
    ///
    /// In an incremental model the design sees `Ā = (1 − q⁻¹) Â`:
    ///
    /// ```
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::{ArxOrders, Controller};
    /// use selftune_control::KnownModel; // a known, fixed θ: the numbers below are exact
    /// # use selftune_core::Estimator;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .incremental(true)
    ///     .build()?;
    /// reg.control(1.0, 0.0)?;
    /// // (1 − q⁻¹)(1 − 0.9 q⁻¹) = 1 − 1.9 q⁻¹ + 0.9 q⁻², b̂₀ unchanged
    /// approx::assert_abs_diff_eq!(reg.design_parameters(), &[-1.9, 0.9, 0.5][..], epsilon = 1e-12);
    /// assert_eq!(reg.estimates(), &[-0.9, 0.5]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn design_parameters(&self) -> &[T] {
        &self.theta_design
    }

    /// Freezes (`false`) or resumes (`true`) adaptation. A frozen regulator
    /// keeps acting on its last estimate and reports [`Health::FROZEN`]; the
    /// estimator is simply not updated, so this works with any estimator.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::{ArxOrders, Controller, Health};
    /// use selftune_control::KnownModel; // a known, fixed θ: the numbers below are exact
    /// # use selftune_core::Estimator;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .initial_output(0.0)
    ///     .build()?;
    /// reg.set_adaptation(false);
    /// assert_eq!(reg.control(1.0, 0.0)?, 2.0); // still acting on θ̂
    /// assert!(reg.health().contains(Health::FROZEN));
    /// assert_eq!(reg.estimator().updates(), 0);
    /// reg.set_adaptation(true);
    /// reg.control(1.0, 1.0)?;
    /// assert!(!reg.health().contains(Health::FROZEN));
    /// assert_eq!(reg.estimator().updates(), 1);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_adaptation(&mut self, enabled: bool) {
        self.adaptation = enabled;
    }

    /// Whether adaptation is enabled.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::ArxOrders;
    /// use selftune_control::KnownModel; // a known, fixed θ: the numbers below are exact
    /// # use selftune_core::Estimator;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .build()?;
    /// assert!(reg.adaptation_enabled());
    /// reg.set_adaptation(false);
    /// assert!(!reg.adaptation_enabled());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn adaptation_enabled(&self) -> bool {
        self.adaptation
    }

    /// The number of samples `control` has handled since construction or reset.
    ///
    /// # Examples
    ///
    /// A rejected (non-finite) measurement is a sample too:
    ///
    /// ```
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::{ArxOrders, Controller};
    /// use selftune_control::KnownModel; // a known, fixed θ: the numbers below are exact
    /// # use selftune_core::Estimator;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .build()?;
    /// assert_eq!(reg.samples(), 0);
    /// reg.control(1.0, 0.0)?;
    /// reg.control(1.0, f64::NAN)?;
    /// assert_eq!(reg.samples(), 2);
    /// reg.reset();
    /// assert_eq!(reg.samples(), 0);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// Whether the regulator is still in its warm-up phase.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Gmv, SelfTuningRegulator, WarmUp};
    /// use selftune_core::{ArxOrders, Controller};
    /// use selftune_control::KnownModel; // a known, fixed θ: the numbers below are exact
    /// # use selftune_core::Estimator;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .warm_up(WarmUp::hold(2, 0.5)?)
    ///     .build()?;
    /// assert!(reg.in_warm_up());
    /// reg.control(1.0, 0.0)?;
    /// assert!(reg.in_warm_up());
    /// reg.control(1.0, 0.0)?;
    /// assert!(!reg.in_warm_up());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn in_warm_up(&self) -> bool {
        self.samples < self.warm_up.samples()
    }

    /// The last input the plant received (absolute units).
    ///
    /// # Examples
    ///
    /// The command counts as applied at the next sample unless the loop tells the
    /// regulator otherwise through [`applied`](Controller::applied):
    ///
    /// ```
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::{ArxOrders, Controller};
    /// use selftune_control::KnownModel; // a known, fixed θ: the numbers below are exact
    /// # use selftune_core::Estimator;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .initial_input(0.5)
    ///     .build()?;
    /// assert_eq!(reg.last_applied(), 0.5);
    /// let u = reg.control(1.0, 0.0)?;
    /// reg.control(1.0, 0.0)?;
    /// assert_eq!(reg.last_applied(), u);
    /// reg.applied(1.5); // the plant got something else
    /// assert_eq!(reg.last_applied(), 1.5);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn last_applied(&self) -> T {
        self.last_applied
    }

    /// The `u*` of the last step in absolute units, if the design has one.
    ///
    /// # Examples
    ///
    /// A fixed `u*` in deviation variables is still reported in absolute units:
    ///
    /// ```
    /// use selftune_control::{Gmv, SelfTuningRegulator, UStar};
    /// use selftune_core::{ArxOrders, Controller, OperatingPoint};
    /// use selftune_control::KnownModel; // a known, fixed θ: the numbers below are exact
    /// # use selftune_core::Estimator;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let law = Gmv::builder().control_penalty(0.5).u_star(UStar::Fixed(462.0)).build()?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, law)
    ///     .operating_point(OperatingPoint::new(10.0, 400.0)?)
    ///     .build()?;
    /// assert_eq!(reg.u_star(), None); // before the first step
    /// reg.control(10.0, 10.0)?;
    /// assert_eq!(reg.u_star(), Some(462.0));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn u_star(&self) -> Option<T> {
        self.u_star
    }

    /// How many samples the estimator refused (its previous estimate was kept
    /// and [`Health::ESTIMATOR_GUARD`] raised).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::{ArxOrders, Controller, Estimator, EstimatorErrorKind, Health};
    ///
    /// // An estimator that refuses every sample.
    /// struct Refuses([f64; 2]);
    /// impl Estimator for Refuses {
    ///     type Error = EstimatorErrorKind;
    ///     fn update(&mut self, _: &[f64], _: f64) -> Result<f64, Self::Error> {
    ///         Err(EstimatorErrorKind::NumericalFailure)
    ///     }
    ///     fn parameters(&self) -> &[f64] { &self.0 }
    ///     fn reset(&mut self) {}
    /// }
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, Refuses([-0.9, 0.5]), Gmv::minimum_variance())
    ///     .initial_output(0.0)
    ///     .build()?;
    /// assert_eq!(reg.control(1.0, 0.0)?, 2.0); // acts on the previous estimate
    /// assert_eq!(reg.rejected_updates(), 1);
    /// assert!(reg.health().contains(Health::ESTIMATOR_GUARD));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn rejected_updates(&self) -> u64 {
        self.rejected_updates
    }

    /// The actuator limits.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Actuator, Gmv, SelfTuningRegulator};
    /// use selftune_core::ArxOrders;
    /// use selftune_control::KnownModel; // a known, fixed θ: the numbers below are exact
    /// # use selftune_core::Estimator;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .actuator(Actuator::new(0.0, 700.0)?)
    ///     .build()?;
    /// assert_eq!((reg.actuator().min(), reg.actuator().max()), (0.0, 700.0));
    /// assert_eq!(reg.actuator().rate_limit(), None);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn actuator(&self) -> &Actuator<T> {
        &self.actuator
    }

    fn push_applied(&mut self, u: T) {
        let v = if self.incremental {
            u - self.last_applied
        } else {
            u - self.op.u0
        };
        self.v_hist.push(v);
        self.filled_v = (self.filled_v + 1).min(self.v_hist.capacity());
        self.design.applied(v);
        self.last_applied = u;
        self.pending = false;
    }

    fn history_complete(&self) -> bool {
        self.filled_y >= self.y_hist.capacity() && self.filled_v >= self.v_hist.capacity()
    }

    /// Builds `φ_t` from the history before `y_t` is pushed.
    fn build_regressor(&mut self) {
        let o = self.orders;
        let (na, nb, nk) = (o.na(), o.nb(), o.nk());
        let y = self.y_hist.as_slice();
        if self.incremental {
            for (i, p) in self.phi[..na].iter_mut().enumerate() {
                *p = y[i + 1] - y[i];
            }
        } else {
            for (p, yi) in self.phi[..na].iter_mut().zip(y) {
                *p = -*yi;
            }
        }
        let v = self.v_hist.as_slice();
        self.phi[na..na + nb].copy_from_slice(&v[nk - 1..nk - 1 + nb]);
        if o.has_constant() {
            self.phi[na + nb] = T::one();
        }
    }

    /// Copies θ̂ into the design vector (incremental augmentation, projection).
    fn prepare_design_model(&mut self) -> bool {
        let theta = self.estimator.parameters();
        let o = self.orders;
        let (na, nb) = (o.na(), o.nb());
        if self.incremental {
            // Ā = (1 − q⁻¹) Â: ā_1 = a_1 − 1, ā_i = a_i − a_{i−1}, ā_{na+1} = −a_na
            let a = &theta[..na];
            let d = &mut self.theta_design;
            let mut prev = T::one();
            for i in 0..na {
                d[i] = a[i] - prev;
                prev = a[i];
            }
            d[na] = -prev;
            d[na + 1..na + 1 + nb].copy_from_slice(&theta[na..na + nb]);
        } else {
            self.theta_design.copy_from_slice(theta);
        }
        let b0 = self.design_orders.na();
        let mut v = self.theta_design[b0];
        let changed = self.projection.apply(&mut v);
        self.theta_design[b0] = v;
        changed
    }

    fn warm_up_input(&mut self) -> T {
        match self.warm_up.input() {
            WarmUpInput::Hold(u) => u,
            WarmUpInput::Prbs {
                center,
                amplitude,
                hold,
                ..
            } => {
                if self.prbs.next(hold) {
                    center + amplitude
                } else {
                    center - amplitude
                }
            }
        }
    }

    fn finish(&mut self, command: T) -> T {
        let (mut u, h) = self.actuator.limit(command, self.last_applied);
        self.health.insert(h);
        if !u.is_finite() {
            u = self.actuator.clamp(self.last_applied);
            self.health.insert(Health::FALLBACK);
            if !u.is_finite() {
                u = self.actuator.clamp(self.initial_input);
            }
        }
        self.last_command = u;
        self.pending = true;
        self.samples += 1;
        u
    }

    fn restore(&mut self) {
        self.y_hist.fill(T::zero());
        self.v_hist.fill(T::zero());
        self.filled_y = 0;
        self.filled_v = 0;
        if let Some(y0) = self.initial_output {
            let ym = y0 - self.op.y0;
            let vm = if self.incremental {
                T::zero()
            } else {
                self.initial_input - self.op.u0
            };
            self.y_hist.fill(ym);
            self.v_hist.fill(vm);
            self.filled_y = self.y_hist.capacity();
            self.filled_v = self.v_hist.capacity();
            self.last_output = Some(ym);
        } else {
            self.last_output = None;
        }
        self.phi.fill(T::zero());
        self.samples = 0;
        self.last_applied = self.initial_input;
        self.last_command = self.initial_input;
        self.pending = false;
        self.health = Health::NONE;
        self.u_star = None;
        self.rejected_updates = 0;
        self.prbs.reset();
        let _ = self.prepare_design_model();
    }
}

impl<E, D, T> Controller<T> for SelfTuningRegulator<E, D, T>
where
    T: Scalar,
    E: Estimator<T>,
    D: Design<T>,
{
    type Error = RegulatorError;

    /// One sample of the regulator (see the [module docs](self)).
    ///
    /// # Errors
    ///
    /// [`RegulatorError::NonFiniteReference`] if `reference` is NaN or
    /// infinite; the state is then unchanged. A non-finite measurement is
    /// held, not an error.
    fn control(&mut self, reference: T, measurement: T) -> Result<T, RegulatorError> {
        if !reference.is_finite() {
            return Err(RegulatorError::NonFiniteReference);
        }
        if self.pending {
            self.push_applied(self.last_command);
        }
        self.health = Health::NONE;
        if !self.adaptation {
            self.health.insert(Health::FROZEN);
        }
        let warming = self.in_warm_up();
        if warming {
            self.health.insert(Health::WARMING_UP);
        }

        if !measurement.is_finite() {
            self.health.insert(Health::MEASUREMENT_REJECTED);
            let held = self.last_output.unwrap_or_else(T::zero);
            self.y_hist.push(held);
            let hold = self.last_applied;
            if warming {
                // keep the PRBS clock running so the sequence stays aligned
                let _ = self.warm_up_input();
            }
            return Ok(self.finish(hold));
        }

        let ym = measurement - self.op.y0;
        if self.adaptation && self.history_complete() {
            self.build_regressor();
            let target = if self.incremental {
                ym - self.y_hist.lag(0)
            } else {
                ym
            };
            match self.estimator.update(&self.phi, target) {
                Ok(_) => {
                    if self
                        .estimator
                        .diagnostics()
                        .flags
                        .contains(EstimatorFlags::GUARD_ACTIVE)
                    {
                        self.health.insert(Health::ESTIMATOR_GUARD);
                    }
                }
                Err(_) => {
                    self.rejected_updates += 1;
                    self.health.insert(Health::ESTIMATOR_GUARD);
                }
            }
        }
        self.y_hist.push(ym);
        self.filled_y = (self.filled_y + 1).min(self.y_hist.capacity());
        self.last_output = Some(ym);

        if self.prepare_design_model() {
            self.health.insert(Health::PROJECTED);
        }
        let action = match ArxParameters::new(self.design_orders, &self.theta_design) {
            Ok(model) => self.design.compute(&DesignInput {
                model,
                outputs: self.y_hist.as_slice(),
                inputs: self.v_hist.as_slice(),
                reference: reference - self.op.y0,
            }),
            // theta_design is sized from design_orders at construction
            Err(_) => Action::fallback(FallbackReason::NotStarted, None),
        };
        let to_absolute = |v: T, last: T, u0: T, inc: bool| if inc { last + v } else { v + u0 };
        self.u_star = if self.incremental {
            None
        } else {
            action.u_star.map(|s| s + self.op.u0)
        };

        let command = if warming {
            self.warm_up_input()
        } else {
            if action.fallback.is_some() {
                self.health.insert(Health::FALLBACK);
            }
            let v = match action.input {
                Some(v) => Some(v),
                None => match self.fallback {
                    FallbackPolicy::Hold => None,
                    FallbackPolicy::UStar => action.u_star,
                },
            };
            match v {
                Some(v) => to_absolute(v, self.last_applied, self.op.u0, self.incremental),
                None => self.last_applied,
            }
        };
        Ok(self.finish(command))
    }

    fn applied(&mut self, u: T) {
        if u.is_finite() {
            self.push_applied(u);
        }
    }

    fn reset(&mut self) {
        self.estimator.reset();
        self.design.reset();
        self.restore();
    }

    fn health(&self) -> Health {
        self.health
    }

    fn estimates(&self) -> &[T] {
        self.estimator.parameters()
    }

    fn estimator_diagnostics(&self) -> Option<Diagnostics<T>> {
        Some(self.estimator.diagnostics())
    }
}

#[cfg(test)]
mod tests;
