//! The design abstraction: from an ARX model and the signal history to an input.
//!
//! A self-tuning regulator alternates two steps: the estimator refines `θ̂`,
//! then a [`Design`] turns the model `Â y = q^{−nk} B̂ v + ĉ` into the input
//! `v_t` for this sample. `v` is the input in the variables of the model: the
//! input itself, its deviation from an operating point, or its increment `Δu`
//! in an incremental model. The design sees
//!
//! - the model as an [`ArxParameters`] view (after any projection the regulator
//!   applied; in an incremental model `Â` already carries the factor `1 − q⁻¹`),
//! - the outputs `y_t, y_{t−1}, …` and the past inputs `v_{t−1}, v_{t−2}, …`
//!   (latest first, in model variables),
//! - the reference `w_t` in model variables.
//!
//! It returns an [`Action`]: an input, or no input and the reason why (a
//! near-zero gain, a singular design), so the regulator can apply its
//! documented fallback instead of dividing by nearly zero.

use selftune_core::{ArxOrders, ArxParameters, OperatingPoint, Scalar};

use crate::ControlConfigError;

/// What a design is told once, before the first sample.
///
/// # Examples
///
/// A fixed `u*` given in absolute units is converted to deviation variables
/// once, in [`start`](Design::start):
///
/// ```
/// use selftune_control::{Design, DesignSetup, Gmv, UStar};
/// use selftune_core::{ArxOrders, OperatingPoint};
///
/// let setup = DesignSetup {
///     orders: ArxOrders::new(2, 2, 1)?,
///     incremental: false,
///     operating_point: OperatingPoint::new(10.0, 2.0)?, // (y₀, u₀)
///     initial_input: 0.0,
/// };
/// let mut law = Gmv::builder().u_star(UStar::Fixed(5.0)).build()?;
/// law.start(&setup)?;
/// assert_eq!(law.u_star(), 3.0); // u* − u₀
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignSetup<T> {
    /// The orders of the model the design will see (in an incremental model
    /// `na` is one more than the estimator's).
    pub orders: ArxOrders,
    /// Whether the design's input is the increment `Δu` (integral action is
    /// then in the model).
    pub incremental: bool,
    /// The operating point of the deviation variables (the origin in absolute
    /// variables), so a design can convert settings given in absolute units.
    pub operating_point: OperatingPoint<T>,
    /// The input applied before the first sample, in model variables.
    pub initial_input: T,
}

impl<T: Scalar> DesignSetup<T> {
    /// The setup for a model of `orders` in absolute variables, no
    /// increment, the plant at rest at `u = 0` (the setup of a design used
    /// on its own, outside a regulator).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::DesignSetup;
    /// use selftune_core::{ArxOrders, OperatingPoint};
    ///
    /// let orders = ArxOrders::new(2, 2, 1)?;
    /// let setup = DesignSetup::<f64>::absolute(orders);
    /// assert_eq!(setup, DesignSetup {
    ///     orders,
    ///     incremental: false,
    ///     operating_point: OperatingPoint::absolute(),
    ///     initial_input: 0.0,
    /// });
    /// // another initial input
    /// let at_one = DesignSetup { initial_input: 1.0, ..DesignSetup::absolute(orders) };
    /// assert_eq!(at_one.initial_input, 1.0);
    /// # Ok::<(), selftune_core::ConfigError>(())
    /// ```
    pub fn absolute(orders: ArxOrders) -> Self {
        Self {
            orders,
            incremental: false,
            operating_point: OperatingPoint::absolute(),
            initial_input: T::zero(),
        }
    }
}

/// The data of one design step. See the [module docs](self).
///
/// # Examples
///
/// ```
/// use selftune_control::{Design, DesignInput, DesignSetup, Gmv};
/// use selftune_core::{ArxOrders, ArxParameters};
///
/// let orders = ArxOrders::new(1, 2, 1)?;
/// let theta = [-0.5, 2.0, 1.0]; // y_{t+1} = 0.5 y_t + 2 u_t + u_{t−1}
/// let x = DesignInput {
///     model: ArxParameters::new(orders, &theta)?,
///     outputs: &[1.0, 0.0], // y_t, y_{t−1}
///     inputs: &[0.5],       // u_{t−1}
///     reference: 3.0,
///     measured: &[],
/// };
/// let mut mv = Gmv::minimum_variance();
/// let setup = DesignSetup::absolute(orders);
/// mv.start(&setup)?;
/// // ρ = 0: 2 u_t = w − 0.5 y_t − u_{t−1} = 2
/// assert_eq!(mv.compute(&x).input, Some(1.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy)]
pub struct DesignInput<'a, T> {
    /// The model used for the design.
    pub model: ArxParameters<'a, T>,
    /// `y_t, y_{t−1}, …, y_{t−na}` in model variables, newest first. The
    /// regulator passes these `na + 1` values, enough for every design here;
    /// a design reads what it needs (the GMV law the first `na`, pole
    /// placement `deg S + 1`) and falls back with
    /// [`FallbackReason::NotStarted`] when given fewer.
    pub outputs: &'a [T],
    /// `v_{t−1}, v_{t−2}, …` in model variables, newest first. The regulator
    /// passes `nk + nb − 1` values; the GMV law reads `nk + nb − 2`, pole
    /// placement `deg R′`, with the same fallback when given fewer.
    pub inputs: &'a [T],
    /// The reference `w_t` in model variables.
    pub reference: T,
    /// The measured inputs' histories (inputs `1 … m − 1` of a MISO model:
    /// measured disturbances, see [`feedforward`](crate::feedforward)), one
    /// after the other, input 1 first; input `i` with `nb_i ≥ 1` holds
    /// [`measured_segment_len`] values `v_{i,t}, v_{i,t−1}, …` (at least
    /// `nk_i + nb_i`; the value at `t` first, in model variables), an input
    /// with `nb_i = 0` none. Empty for a
    /// single-input model. [`measured_history`](Self::measured_history)
    /// cuts out one input's part.
    pub measured: &'a [T],
}

impl<'a, T: Scalar> DesignInput<'a, T> {
    /// The history `v_{i,t}, v_{i,t−1}, …` of measured input `input`
    /// (`1 ≤ input < n_inputs`) from [`measured`](Self::measured):
    /// [`measured_segment_len`] values, empty for `nb_i = 0`; `None` when `input` is
    /// not a measured input of the model or `measured` is shorter than the
    /// model's orders need.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::DesignInput;
    /// use selftune_core::{ArxOrders, ArxParameters, InputOrders};
    ///
    /// // u: nb = 1, nk = 1; v: nb = 2, nk = 0
    /// let orders = ArxOrders::miso(1, &[InputOrders::new(1, 1), InputOrders::new(2, 0)], 0)?;
    /// let theta = [-0.5, 1.0, 0.3, 0.2];
    /// let x = DesignInput {
    ///     model: ArxParameters::new(orders, &theta)?,
    ///     outputs: &[0.0, 0.0],
    ///     inputs: &[0.0],
    ///     reference: 0.0,
    ///     measured: &[3.0, 2.0], // v_t, v_{t−1}
    /// };
    /// assert_eq!(x.measured_history(1), Some(&[3.0, 2.0][..]));
    /// assert_eq!(x.measured_history(2), None);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn measured_history(&self, input: usize) -> Option<&'a [T]> {
        let o = self.model.orders();
        if input == 0 || input >= o.n_inputs() {
            return None;
        }
        let start: usize = (1..input).map(|i| measured_segment_len(o, i)).sum();
        self.measured
            .get(start..start + measured_segment_len(o, input))
    }
}

/// The length of [`DesignInput::measured`] for `orders`: the sum of
/// [`measured_segment_len`] over the measured inputs.
pub fn measured_history_len(orders: ArxOrders) -> usize {
    (1..orders.n_inputs())
        .map(|i| measured_segment_len(orders, i))
        .sum()
}

/// How many values `v_{i,t}, v_{i,t−1}, …` of measured input `i ≥ 1`
/// [`DesignInput::measured`] holds: none for `nb_i = 0`, otherwise
/// `max(nk_i + nb_i, nk + nb)` with `nk`, `nb` of input 0 (the model's
/// terms need `nk_i + nb_i`; pole placement's feedforward filters `Δv`
/// through `R′`, of `nk + nb − 1` coefficients).
///
/// # Panics
///
/// If `input >= orders.n_inputs()`.
pub fn measured_segment_len(orders: ArxOrders, input: usize) -> usize {
    match orders.nb_of(input) {
        0 => 0,
        nb => (nb + orders.nk_of(input)).max(orders.nk() + orders.nb()),
    }
}

/// Why a design produced no input, or fell back for part of it.
///
/// # Examples
///
/// ```
/// use selftune_control::{Design, DesignInput, DesignSetup, FallbackReason, Gmv};
/// use selftune_core::{ArxOrders, ArxParameters};
///
/// let orders = ArxOrders::new(1, 1, 1)?;
/// let theta = [-0.5, 1e-12]; // b̂₀ ≈ 0: the law would divide by almost nothing
/// let x = DesignInput {
///     model: ArxParameters::new(orders, &theta)?,
///     outputs: &[1.0],
///     inputs: &[0.0],
///     reference: 1.0,
///     measured: &[],
/// };
/// let mut mv = Gmv::minimum_variance();
/// assert_eq!(mv.compute(&x).fallback, Some(FallbackReason::NotStarted));
/// let setup = DesignSetup::absolute(orders);
/// mv.start(&setup)?;
/// let act = mv.compute(&x);
/// assert_eq!((act.input, act.fallback), (None, Some(FallbackReason::SmallGain)));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum FallbackReason {
    /// `|b̂₀ + ρ|` (the gain the law divides by) is below its threshold.
    SmallGain,
    /// `|B̂(1)|` is below its threshold, so `u*` from the model is not defined.
    SmallStaticGain,
    /// The design equations are (nearly) singular, e.g. `Â` and `B̂` share a root.
    SingularDesign,
    /// The computed input is not finite.
    NonFinite,
    /// The design was not [started](Design::start) for these orders, or the
    /// history slices are shorter than the orders need.
    NotStarted,
}

/// The outcome of one design step.
///
/// # Examples
///
/// How a caller might read it (the regulator's own fallback is configurable):
///
/// ```
/// use selftune_control::{Action, FallbackReason};
///
/// let hold = 2.0;
/// let apply = |a: Action<f64>| a.input.or(a.u_star).unwrap_or(hold);
/// assert_eq!(apply(Action::input(1.5, Some(1.0))), 1.5);
/// assert_eq!(apply(Action::fallback(FallbackReason::SmallGain, Some(1.0))), 1.0);
/// assert_eq!(apply(Action::fallback(FallbackReason::NonFinite, None)), hold);
/// // A partial fallback: an input, but `u*` kept its last valid value.
/// let partial = Action {
///     input: Some(0.8),
///     u_star: Some(1.0),
///     fallback: Some(FallbackReason::SmallStaticGain),
/// };
/// assert_eq!(apply(partial), 0.8);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Action<T> {
    /// The input in model variables; `None` asks the regulator for its fallback.
    pub input: Option<T>,
    /// The steady-state input `u*` in model variables, where the design has one.
    pub u_star: Option<T>,
    /// Set when the design fell back, fully (`input` is `None`) or in part
    /// (for example `u*` from the model kept its last valid value).
    pub fallback: Option<FallbackReason>,
}

impl<T> Action<T> {
    /// A normal input.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::Action;
    ///
    /// let a = Action::input(1.5, Some(1.0));
    /// assert_eq!(a, Action { input: Some(1.5), u_star: Some(1.0), fallback: None });
    /// ```
    pub fn input(input: T, u_star: Option<T>) -> Self {
        Self {
            input: Some(input),
            u_star,
            fallback: None,
        }
    }

    /// No input, for `reason`.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Action, FallbackReason};
    ///
    /// let a = Action::<f64>::fallback(FallbackReason::SingularDesign, None);
    /// assert_eq!(a.input, None);
    /// assert_eq!(a.fallback, Some(FallbackReason::SingularDesign));
    /// ```
    pub fn fallback(reason: FallbackReason, u_star: Option<T>) -> Self {
        Self {
            input: None,
            u_star,
            fallback: Some(reason),
        }
    }
}

/// A control design for an ARX model, recomputed every sample.
///
/// Required: [`start`](Self::start) and [`compute`](Self::compute). A design
/// allocates only in `start`; `compute` and `applied` must not allocate.
///
/// # Examples
///
/// A deadbeat design for a first-order model written against the trait:
///
/// ```
/// use selftune_control::{Action, Design, DesignInput, DesignSetup, FallbackReason, ControlConfigError};
/// use selftune_core::{ArxOrders, ArxParameters};
///
/// struct Deadbeat;
/// impl Design<f64> for Deadbeat {
///     fn start(&mut self, _setup: &DesignSetup<f64>) -> Result<(), ControlConfigError> { Ok(()) }
///     fn compute(&mut self, x: &DesignInput<'_, f64>) -> Action<f64> {
///         let (a, b) = (x.model.a()[0], x.model.b()[0]);
///         if b.abs() < 1e-9 { return Action::fallback(FallbackReason::SmallGain, None); }
///         Action::input((x.reference + a * x.outputs[0]) / b, None)
///     }
/// }
///
/// let orders = ArxOrders::new(1, 1, 1).unwrap();
/// let theta = [-0.5, 2.0];
/// let x = DesignInput {
///     model: ArxParameters::new(orders, &theta).unwrap(),
///     outputs: &[1.0, 0.0],
///     inputs: &[0.0],
///     reference: 3.0,
///     measured: &[],
/// };
/// // y_{t+1} = 0.5 y_t + 2 u_t = 3  ⇒  u_t = 1.25
/// assert_eq!(Deadbeat.compute(&x).input, Some(1.25));
/// ```
pub trait Design<T: Scalar = f64> {
    /// Prepares for a model structure: sizes the work buffers (the only place a
    /// design allocates) and resets the design's own state.
    ///
    /// # Errors
    ///
    /// [`ControlConfigError`] when the design cannot serve this structure (for
    /// example an option that needs absolute variables in an incremental model).
    fn start(&mut self, setup: &DesignSetup<T>) -> Result<(), ControlConfigError>;

    /// Computes the input for this sample.
    fn compute(&mut self, input: &DesignInput<'_, T>) -> Action<T>;

    /// Tells the design the input the plant received, in model variables
    /// (for example to low-pass it into `u*`). The default does nothing.
    fn applied(&mut self, v: T) {
        let _ = v;
    }

    /// Restores the state `start` left. The default does nothing.
    fn reset(&mut self) {}

    /// The control penalty `ρ` where the design has one; `None` by default.
    fn control_penalty(&self) -> Option<T> {
        None
    }
}

impl<T: Scalar, D: Design<T> + ?Sized> Design<T> for &mut D {
    #[inline]
    fn start(&mut self, setup: &DesignSetup<T>) -> Result<(), ControlConfigError> {
        (**self).start(setup)
    }
    #[inline]
    fn compute(&mut self, input: &DesignInput<'_, T>) -> Action<T> {
        (**self).compute(input)
    }
    #[inline]
    fn applied(&mut self, v: T) {
        (**self).applied(v)
    }
    #[inline]
    fn reset(&mut self) {
        (**self).reset()
    }
    #[inline]
    fn control_penalty(&self) -> Option<T> {
        (**self).control_penalty()
    }
}
