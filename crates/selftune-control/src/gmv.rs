//! Generalized minimum variance: the seed's law (14).
//!
//! For the model `A y_t = q^{−1} B u_t + c + e_t` (`nk = 1`) the law minimizes
//! `E[φ²_{t+1}]` for the generalized output
//! `φ_{t+1} = y_{t+1} − w_t + ρ (u_t − u*_t)` (Clarke & Gawthrop 1975). Setting
//! the prediction of `φ` to zero gives `ŷ_{t+1} = w_t + ρ (u*_t − u_t)`, i.e.
//!
//! ```text
//! (B̂(q⁻¹) + ρ) u_t = w_t − q[1 − Â(q⁻¹)] y_t − ĉ + ρ u*_t            (14)
//! u_t = (w_t − Σ (−âᵢ) y_{t+1−i} − Σ_{j≥1} b̂_j u_{t−j} − ĉ + ρ u*_t) / (b̂₀ + ρ)
//! ```
//!
//! With a fixed `u*` the closed-loop characteristic polynomial is `B + ρA`
//! (see [`rho_crit`](crate::analysis::rho_crit)); `ρ = 0` is plain minimum
//! variance, which needs a minimum-phase `B`.
//!
//! For `nk = d > 1` the law uses the d-step predictor of
//! [`predictor_polynomials`](crate::poly::predictor_polynomials)
//! (`A F + q^{−d} G = 1`): `(F B̂ + ρ) u_t = w_t − G y_t − F(1) ĉ + ρ u*_t`,
//! which sets `ŷ_{t+d|t} = w_t + ρ (u*_t − u_t)`. Since `F B = b̂₀ + …` the gain is
//! still `b̂₀ + ρ`, and the closed-loop polynomial is again
//! `A (F B + ρ) + q^{−d} B G = B + ρA`.

use alloc::vec;
use alloc::vec::Vec;
use selftune_core::{ArxOrders, ArxParameters, Scalar};

use selftune_kernels::unrolled::{self as kernel, UNROLLED};

use crate::design::{Action, Design, DesignInput, DesignSetup, FallbackReason};
use crate::error::{non_negative, positive, ControlConfigError};

mod fixed_order;
pub use fixed_order::FixedOrderGmv;

mod sums;
use sums::{AtLeastOne, Const, Len, Long, Noise, Unrolled};

/// `Â`, `B̂`, `Ĉ`'s `c1 … c_nc` and the constant `ĉ` (zero without one) of a model.
#[inline(always)]
fn split<'a, T: Scalar>(m: &ArxParameters<'a, T>) -> (&'a [T], &'a [T], &'a [T], T) {
    let o = m.orders();
    // `ArxParameters` guarantees `θ` has `na + nb + nc (+ 1)` entries.
    let (a, rest) = m.as_slice().split_at(o.na());
    let (b, rest) = rest.split_at(o.nb());
    let (c, rest) = rest.split_at(o.nc());
    // (`rest` is `[bias]` with a constant and empty without one)
    (a, b, c, rest.first().copied().unwrap_or_else(T::zero))
}

/// The orders of a law before [`Design::start`] (any valid orders: the path
/// says the law is not started).
const UNSTARTED: ArxOrders = match ArxOrders::new(1, 1, 1) {
    Ok(o) => o,
    Err(_) => panic!("ARX(1, 1, 1) is valid"),
};

/// Marks the branch that calls it as unlikely (a fallback), so that the
/// acting path is laid out straight, without taken jumps.
#[cold]
#[inline(never)]
fn cold() {}

/// The body of the law for a model structure, chosen by [`Design::start`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Path {
    /// Before [`Design::start`]: every step falls back ([`FallbackReason::NotStarted`]).
    NotStarted,
    /// `nk = 1`, no noise polynomial (`nc = 0`) and sums of at most
    /// [`UNROLLED`] terms: inline in [`Design::compute`], with `nc = 0` known
    /// at compile time.
    Inline,
    /// `nk = 1` with `0 < nc ≤` [`UNROLLED`] and short sums: the same body out
    /// of line ([`Gmv::compute_general`]).
    ShortWithC,
    /// `nk > 1` or a sum longer than [`UNROLLED`] ([`Gmv::compute_long`]).
    Long,
    /// A model with measured inputs (MISO): the `d`-step predictor with the
    /// held feedforward term ([`Gmv::compute_miso`]).
    Miso,
}

/// How the law chooses the steady-state input `u*`.
///
/// | strategy | steady state | trade-off |
/// |---|---|---|
/// | [`Fixed`](UStar::Fixed) | `y = w` only if the fixed value is right; a load change leaves an offset `∝ ρ` | simple and predictable; no dependence on `B̂(1)` |
/// | [`Model`](UStar::Model) | `y = w` with the exact model | follows the operating point, but divides by `B̂(1)`, which forgetting can make small (a fallback keeps the last valid value) |
/// | [`LowPass`](UStar::LowPass) | the penalty drags `u` towards its own recent mean: a slow drift instead of an offset | no model division; the filter adds a slow pole |
///
/// An incremental (`Δu`) model gives integral action instead: there the
/// penalty is on `Δu` and `u* = 0`, whatever the strategy.
///
/// # Examples
///
/// The exact model `y_{t+1} = 0.5 y_t + 2 u_t` under the law with `ρ = 1`: `u*`
/// from the model reaches `y = w`, a fixed `u* = 0` leaves the steady state
/// `y = 0.8 w`.
///
/// ```
/// use selftune_control::{Design, DesignInput, DesignSetup, Gmv, UStar};
/// use selftune_core::{ArxOrders, ArxParameters};
///
/// let orders = ArxOrders::new(1, 1, 1)?;
/// let setup = DesignSetup::absolute(orders);
/// let run = |strategy| -> Result<f64, Box<dyn std::error::Error>> {
///     let mut law = Gmv::builder().control_penalty(1.0).u_star(strategy).build()?;
///     law.start(&setup)?;
///     let (mut y, mut u) = (0.0, 0.0);
///     for _ in 0..50 {
///         let model = ArxParameters::new(orders, &[-0.5, 2.0])?;
///         let x = DesignInput { model, outputs: &[y], inputs: &[u], reference: 4.0, measured: &[] };
///         u = law.compute(&x).input.unwrap_or(u);
///         law.applied(u);
///         y = 0.5 * y + 2.0 * u;
///     }
///     Ok(y)
/// };
/// assert!((run(UStar::Model)? - 4.0).abs() < 1e-9);
/// assert!((run(UStar::Fixed(0.0))? - 3.2).abs() < 1e-9); // an offset ∝ ρ
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum UStar<T> {
    /// A fixed operating value, in absolute units (the regulator's operating
    /// point is subtracted in deviation variables).
    Fixed(T),
    /// The input at which the model's steady-state output equals `w`:
    /// `(Â(1) w − ĉ) / B̂(1)` in the model's variables (`u₀ + Â(1)(w − y₀)/B̂(1)`
    /// in deviation variables).
    Model,
    /// A first-order low-pass of the applied input,
    /// `u*_t = u*_{t−1} + α (u_{t−1} − u*_{t−1})`, `α ∈ (0, 1]`, started at the
    /// initial input.
    LowPass {
        /// The smoothing factor `α`.
        smoothing: T,
    },
}

/// The generalized minimum-variance law (14), with plain minimum variance as `ρ = 0`.
///
/// # Examples
///
/// The law on a known first-order model, standalone:
///
/// ```
/// use selftune_control::{Design, DesignInput, DesignSetup, Gmv, UStar};
/// use selftune_core::{ArxOrders, ArxParameters};
///
/// let orders = ArxOrders::new(1, 2, 1)?;
/// let mut law = Gmv::<f64>::builder().control_penalty(0.5).u_star(UStar::Fixed(1.0)).build()?;
/// law.start(&DesignSetup::absolute(orders))?; // absolute variables, at rest at u = 0
/// let theta = [-0.8, 1.0, 0.5]; // y_{t+1} = 0.8 y_t + u_t + 0.5 u_{t−1}
/// let x = DesignInput {
///     model: ArxParameters::new(orders, &theta)?,
///     outputs: &[2.0],
///     inputs: &[1.0],
///     reference: 3.0,
///     measured: &[],
/// };
/// let u = law.compute(&x).input.unwrap();
/// // (b0 + ρ) u = w − 0.8·2 − 0.5·1 + ρ u*  ⇒  1.5 u = 1.4
/// assert!((u - 1.4 / 1.5).abs() < 1e-12);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Gmv<T = f64> {
    rho: T,
    strategy: UStar<T>,
    min_gain: T,
    min_static_gain: T,
    // state, set by `start`
    /// The orders `start` accepted ([`UNSTARTED`] before, with
    /// [`Path::NotStarted`]: not an `Option`, so that the check of every step
    /// is one comparison of the orders, with no tag).
    orders: ArxOrders,
    incremental: bool,
    /// `u*` from the model this structure (not incremental, [`UStar::Model`]);
    /// otherwise `u_star` holds `u*` (zero, the fixed value or the filter state).
    from_model: bool,
    /// Which body of the law serves the orders `start` accepted.
    path: Path,
    initial: T,
    u_star: T,
    f: Vec<T>,
    g: Vec<T>,
    fb: Vec<T>,
    /// `z_{t−1} … z_{t−nc}` of `z = w + ρ u*` (model variables), newest
    /// first: the past of `Ĉ w + ρ Ĉ u*` (`nc` entries; shifted by one each
    /// step, which costs no more than the sums over it).
    z: Vec<T>,
    /// `z` for `nc ≤` [`UNROLLED`] on the short path (in its first `nc`
    /// entries): no pointer to load and no length to test.
    z_short: [T; UNROLLED],
    /// Whether `z` holds values of this run (otherwise the first step fills it).
    z_primed: bool,
}

/// Builds a [`Gmv`] law; see [`Gmv::builder`].
///
/// The setters store their values; [`build`](Self::build) validates them.
///
/// # Examples
///
/// ```
/// use selftune_control::{Design, Gmv, GmvBuilder, UStar};
///
/// let builder: GmvBuilder<f64> = Gmv::builder().control_penalty(0.1).min_gain(1e-6);
/// let law = builder.clone().build()?;
/// assert_eq!(law.control_penalty(), Some(0.1));
/// assert_eq!(law.u_star_strategy(), UStar::Model);
/// assert!(builder.control_penalty(f64::NAN).build().is_err());
/// # Ok::<(), selftune_control::ControlConfigError>(())
/// ```
#[derive(Debug, Clone)]
pub struct GmvBuilder<T> {
    rho: T,
    strategy: UStar<T>,
    min_gain: T,
    min_static_gain: T,
}

fn f64_of<T: Scalar>(x: T) -> f64 {
    x.to_f64().unwrap_or(f64::NAN)
}

impl<T: Scalar> GmvBuilder<T> {
    /// The control penalty `ρ ≥ 0` (default 0: plain minimum variance).
    ///
    /// # Examples
    ///
    /// With a fixed `u* = 0` the law is `(b̂₀ + ρ) u_t = w_t − 0.5 y_t` on this model:
    ///
    /// ```
    /// use selftune_control::{ControlConfigError, Design, DesignInput, DesignSetup, Gmv, UStar};
    /// use selftune_core::{ArxOrders, ArxParameters};
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let setup = DesignSetup::absolute(orders);
    /// let theta = [-0.5, 2.0]; // b̂₀ = 2
    /// let x = DesignInput {
    ///     model: ArxParameters::new(orders, &theta)?,
    ///     outputs: &[1.0],
    ///     inputs: &[0.0],
    ///     reference: 3.0,
    ///     measured: &[],
    /// };
    /// for (rho, u) in [(0.0, 1.25), (0.5, 1.0)] {
    ///     let mut law = Gmv::builder().control_penalty(rho).u_star(UStar::Fixed(0.0)).build()?;
    ///     law.start(&setup)?;
    ///     assert_eq!(law.compute(&x).input, Some(u));
    /// }
    /// let err = Gmv::<f64>::builder().control_penalty(-1.0).build().unwrap_err();
    /// assert!(matches!(err, ControlConfigError::Negative { field: "control_penalty", .. }));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn control_penalty(mut self, rho: T) -> Self {
        self.rho = rho;
        self
    }

    /// The `u*` strategy (default [`UStar::Model`]).
    ///
    /// # Examples
    ///
    /// `u*` from the model is `Â(1) w / B̂(1) = 0.5 · 4 / 2` here:
    ///
    /// ```
    /// use selftune_control::{Design, DesignInput, DesignSetup, Gmv, UStar};
    /// use selftune_core::{ArxOrders, ArxParameters};
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let setup = DesignSetup::absolute(orders);
    /// let x = DesignInput {
    ///     model: ArxParameters::new(orders, &[-0.5, 2.0])?,
    ///     outputs: &[0.0],
    ///     inputs: &[0.0],
    ///     reference: 4.0,
    ///     measured: &[],
    /// };
    /// for (strategy, u_star) in [(UStar::Fixed(3.0), 3.0), (UStar::Model, 1.0)] {
    ///     let mut law = Gmv::builder().control_penalty(1.0).u_star(strategy).build()?;
    ///     law.start(&setup)?;
    ///     assert_eq!(law.compute(&x).u_star, Some(u_star));
    /// }
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn u_star(mut self, strategy: UStar<T>) -> Self {
        self.strategy = strategy;
        self
    }

    /// The smallest `|b̂₀ + ρ|` the law divides by (default `1e-9`); below it
    /// the law returns no input ([`FallbackReason::SmallGain`]).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{ControlConfigError, Design, DesignInput, DesignSetup};
    /// use selftune_control::{FallbackReason, Gmv};
    /// use selftune_core::{ArxOrders, ArxParameters};
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let setup = DesignSetup::absolute(orders);
    /// let x = DesignInput {
    ///     model: ArxParameters::new(orders, &[-0.5, 0.3])?,
    ///     outputs: &[1.0],
    ///     inputs: &[0.0],
    ///     reference: 1.0,
    ///     measured: &[],
    /// };
    /// let mut cautious = Gmv::builder().min_gain(0.5).build()?; // |b̂₀ + ρ| = 0.3 < 0.5
    /// cautious.start(&setup)?;
    /// let act = cautious.compute(&x);
    /// assert_eq!((act.input, act.fallback), (None, Some(FallbackReason::SmallGain)));
    /// let err = Gmv::<f64>::builder().min_gain(0.0).build().unwrap_err();
    /// assert_eq!(err, ControlConfigError::NotPositive { field: "min_gain", value: 0.0 });
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn min_gain(mut self, min_gain: T) -> Self {
        self.min_gain = min_gain;
        self
    }

    /// The smallest `|B̂(1)|` for `u*` from the model (default `1e-9`); below
    /// it `u*` keeps its last valid value ([`FallbackReason::SmallStaticGain`]).
    ///
    /// # Examples
    ///
    /// `B̂(1) = 0.3` is below the threshold: the law still acts, with `u*` at
    /// its last valid value (here the initial input, 0).
    ///
    /// ```
    /// use selftune_control::{Design, DesignInput, DesignSetup, FallbackReason, Gmv};
    /// use selftune_core::{ArxOrders, ArxParameters};
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let setup = DesignSetup::absolute(orders);
    /// let x = DesignInput {
    ///     model: ArxParameters::new(orders, &[-0.5, 0.3])?,
    ///     outputs: &[0.0],
    ///     inputs: &[0.0],
    ///     reference: 1.0,
    ///     measured: &[],
    /// };
    /// let mut law = Gmv::builder().control_penalty(1.0).min_static_gain(0.5).build()?;
    /// law.start(&setup)?;
    /// let act = law.compute(&x);
    /// assert_eq!(act.fallback, Some(FallbackReason::SmallStaticGain));
    /// assert_eq!(act.u_star, Some(0.0));
    /// assert_eq!(act.input, Some(1.0 / (0.3 + 1.0))); // (w + ρ·0) / (b̂₀ + ρ)
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn min_static_gain(mut self, min_static_gain: T) -> Self {
        self.min_static_gain = min_static_gain;
        self
    }

    /// Validates and builds the law.
    ///
    /// # Errors
    ///
    /// [`ControlConfigError`] naming `control_penalty` (negative or not finite),
    /// `min_gain` or `min_static_gain` (not positive), `u_star` (a fixed value
    /// that is not finite) or `smoothing` (outside `(0, 1]`).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{ControlConfigError, Gmv, UStar};
    ///
    /// assert!(Gmv::<f64>::builder().build().is_ok());
    /// let err = Gmv::builder().u_star(UStar::Fixed(f64::NAN)).build().unwrap_err();
    /// assert_eq!(err, ControlConfigError::NonFinite { field: "u_star" });
    /// let err = Gmv::builder().u_star(UStar::LowPass { smoothing: 1.5 }).build().unwrap_err();
    /// assert!(matches!(err, ControlConfigError::OutOfRange { field: "smoothing", .. }));
    /// let err = Gmv::<f64>::builder().min_static_gain(-1.0).build().unwrap_err();
    /// assert!(matches!(err, ControlConfigError::NotPositive { field: "min_static_gain", .. }));
    /// ```
    pub fn build(self) -> Result<Gmv<T>, ControlConfigError> {
        non_negative("control_penalty", f64_of(self.rho))?;
        positive("min_gain", f64_of(self.min_gain))?;
        positive("min_static_gain", f64_of(self.min_static_gain))?;
        match self.strategy {
            UStar::Fixed(v) if !v.is_finite() => {
                return Err(ControlConfigError::NonFinite { field: "u_star" })
            }
            UStar::LowPass { smoothing } => {
                let s = f64_of(smoothing);
                if !(s > 0.0 && s <= 1.0) {
                    return Err(ControlConfigError::OutOfRange {
                        field: "smoothing",
                        range: "(0, 1]",
                        value: s,
                    });
                }
            }
            _ => {}
        }
        Ok(Gmv::unstarted(self))
    }
}

impl<T: Scalar> Gmv<T> {
    /// A builder with `ρ = 0`, `u*` from the model and thresholds `1e-9`.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Design, Gmv, UStar};
    ///
    /// let law = Gmv::<f64>::builder().build()?;
    /// assert_eq!(law.control_penalty(), Some(0.0));
    /// assert_eq!(law.u_star_strategy(), UStar::Model);
    /// # Ok::<(), selftune_control::ControlConfigError>(())
    /// ```
    pub fn builder() -> GmvBuilder<T> {
        let tiny = T::from(1e-9).unwrap_or_else(T::epsilon);
        GmvBuilder {
            rho: T::zero(),
            strategy: UStar::Model,
            min_gain: tiny,
            min_static_gain: tiny,
        }
    }

    /// Plain minimum variance: `ρ = 0` (for minimum-phase `B` only).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Design, Gmv};
    /// assert_eq!(Gmv::<f64>::minimum_variance().control_penalty(), Some(0.0));
    /// ```
    pub fn minimum_variance() -> Self {
        Self::unstarted(Self::builder())
    }

    /// The law of a validated builder, before [`Design::start`].
    fn unstarted(b: GmvBuilder<T>) -> Self {
        Gmv {
            rho: b.rho,
            strategy: b.strategy,
            min_gain: b.min_gain,
            min_static_gain: b.min_static_gain,
            orders: UNSTARTED,
            incremental: false,
            from_model: false,
            path: Path::NotStarted,
            initial: T::zero(),
            u_star: T::zero(),
            f: Vec::new(),
            g: Vec::new(),
            fb: Vec::new(),
            z: Vec::new(),
            z_short: [T::zero(); UNROLLED],
            z_primed: false,
        }
    }

    /// The `u*` strategy.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Gmv, UStar};
    ///
    /// let law = Gmv::builder().u_star(UStar::LowPass { smoothing: 0.2 }).build()?;
    /// assert_eq!(law.u_star_strategy(), UStar::LowPass { smoothing: 0.2 });
    /// assert_eq!(Gmv::<f64>::minimum_variance().u_star_strategy(), UStar::Model);
    /// # Ok::<(), selftune_control::ControlConfigError>(())
    /// ```
    pub fn u_star_strategy(&self) -> UStar<T> {
        self.strategy
    }

    /// The `u*` of the last step in model variables. Before the first step it
    /// is the fixed value converted to model variables for [`UStar::Fixed`],
    /// zero for an incremental model, and the initial input for
    /// [`UStar::Model`] and [`UStar::LowPass`].
    ///
    /// # Examples
    ///
    /// A low-pass `u*` starts at the initial input and moves by `α (v − u*)`
    /// for each applied input `v`:
    ///
    /// ```
    /// use selftune_control::{Design, DesignSetup, Gmv, UStar};
    /// use selftune_core::ArxOrders;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let setup = DesignSetup { initial_input: 1.0, ..DesignSetup::absolute(orders) };
    /// let mut law = Gmv::builder().u_star(UStar::LowPass { smoothing: 0.5 }).build()?;
    /// law.start(&setup)?; // initial input 1
    /// assert_eq!(law.u_star(), 1.0);
    /// law.applied(5.0);
    /// assert_eq!(law.u_star(), 3.0);
    /// law.applied(5.0);
    /// assert_eq!(law.u_star(), 4.0);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn u_star(&self) -> T {
        self.u_star
    }

    /// The law for `nk = 1` with sums of the lengths `na`, `nb` and `nc`,
    /// known at compile time or at run time: the one body of the law for
    /// every `nk = 1` path ([`Gmv`]'s two and [`FixedOrderGmv`]'s), law (14)
    /// for `nc = 0` and GMV with `Ĉ` otherwise.
    #[inline(always)]
    pub(crate) fn compute_nk1<A: Len, B: Len, C: Len>(
        &mut self,
        na: A,
        nb: B,
        nc: C,
        x: &DesignInput<'_, T>,
    ) -> Action<T> {
        // `ArxParameters` guarantees `θ` has `na + nb + nc (+ 1)` entries,
        // with orders checked by the caller; the `None`s are for the compiler.
        // (Each test returns at once, so that no `Option` is kept in a
        // register until a joint test.)
        let rest = x.model.as_slice();
        if A::CONST && B::CONST && C::CONST && rest.len() < na.get() + nb.get() + nc.get() {
            // (one test of θ's length that implies the three below, when
            // the lengths are constants)
            return Action::fallback(FallbackReason::NotStarted, None);
        }
        let Some((a, rest)) = rest.split_at_checked(na.get()) else {
            return Action::fallback(FallbackReason::NotStarted, None);
        };
        let Some((b, rest)) = rest.split_at_checked(nb.get()) else {
            return Action::fallback(FallbackReason::NotStarted, None);
        };
        let Some((cn, rest)) = rest.split_at_checked(nc.get()) else {
            return Action::fallback(FallbackReason::NotStarted, None);
        };
        // (`rest` is `[bias]` with a constant and empty without one)
        let c = rest.first().copied().unwrap_or_else(T::zero);
        let Some(&b0) = b.first() else {
            return Action::fallback(FallbackReason::NotStarted, None);
        };
        let (y, v, w) = (x.outputs, x.inputs, x.reference);
        // ŷ_{t+1} without the u_t term: Σ −aᵢ y_{t+1−i} + Σ_{j≥1} b_j v_{t−j} + c,
        // as two independent sums (half the dependency chain). The histories
        // are cut to the sums' lengths first, so that no slice length is kept
        // in a register past its test (the sums' own tests then compile out).
        let (Some(ya), Some(vb)) = (y.get(..na.get()), v.get(..nb.get() - 1)) else {
            return Action::fallback(FallbackReason::NotStarted, None);
        };
        // (`Ĉ`'s histories: `None` makes the `Ĉ` terms fall back)
        let (yc, vc) = (y.get(..nc.get()), v.get(..nc.get()));
        let Some(ay) = na.dot(a, ya) else {
            return Action::fallback(FallbackReason::NotStarted, None);
        };
        let Some(bv) = nb.dot_tail(b, vb) else {
            return Action::fallback(FallbackReason::NotStarted, None);
        };
        let (u_star, static_fallback) = self.u_star_for(a, b, c, w);
        let mut prediction = c + (bv - ay);
        if !nc.is_zero() {
            // G = q (C − A): the `Ĉ` part of `G y_t`, then `ρ Ĉ v − Ĉ z`'s past.
            let Some(terms) = self.noise_terms(nc, cn, yc, vc, w, u_star) else {
                return Action::fallback(FallbackReason::NotStarted, Some(u_star));
            };
            prediction = prediction + terms;
        }
        self.finish(b0, w, prediction, u_star, static_fallback)
    }

    /// The `Ĉ` terms of the prediction: `Σ_{i=1}^{nc} ĉᵢ y_{t+1−i}` (the
    /// `Ĉ` part of `G y_t`) plus the past of `ρ Ĉ v − Ĉ z` with
    /// `z = w + ρ u*`, `Σ_{i=1}^{nc} ĉᵢ (ρ v_{t−i} − z_{t−i})`; then records
    /// `z_t`. `None` when `v` is shorter than `nc` (the history is not
    /// recorded then) or `y` is.
    #[inline(always)]
    fn noise_terms<C: Len>(
        &mut self,
        nc: C,
        c: &[T],
        y: Option<&[T]>,
        v: Option<&[T]>,
        w: T,
        u_star: T,
    ) -> Option<T> {
        let rho = self.rho;
        let z_t = w + rho * u_star;
        let z: &mut [T] = if C::SHORT {
            &mut self.z_short
        } else {
            &mut self.z
        };
        if !self.z_primed {
            // as if `w` and `u*` had rested at their first values
            z.fill(z_t);
            self.z_primed = true;
        }
        nc.noise(Noise {
            c,
            y,
            v,
            z,
            z_t,
            rho,
        })
    }

    /// The past of `ρ Ĉ v − Ĉ z` alone, for the d-step predictor (whose `G`
    /// holds `Ĉ`'s part of the outputs); then records `z_t`, as
    /// [`noise_terms`](Self::noise_terms).
    fn noise_past(&mut self, c: &[T], v: &[T], w: T, u_star: T) -> Option<T> {
        let rho = self.rho;
        let z_t = w + rho * u_star;
        if !self.z_primed {
            self.z.fill(z_t);
            self.z_primed = true;
        }
        let z = &mut self.z;
        Noise {
            c,
            y: None,
            v: v.get(..c.len()),
            z,
            z_t,
            rho,
        }
        .past(c.len())
    }

    /// The law for `nk = d > 1`, through the d-step predictor, and for
    /// `nk = 1` with a noise polynomial (`nc > 0`) or with more than
    /// [`UNROLLED`] terms in a sum: the same body as the inline path,
    /// [`compute_nk1`](Self::compute_nk1), for every `nk = 1` model.
    ///
    /// The short `nk = 1` case (ARMAX with `nc ≤` [`UNROLLED`]) is the body
    /// here; the rest is a tail call of [`compute_long`](Self::compute_long),
    /// so that this function needs only the registers and the frame of the
    /// short law.
    #[inline(never)]
    fn compute_general(&mut self, x: &DesignInput<'_, T>) -> Action<T> {
        // (`compute` checked that these are the orders `start` chose the path for)
        if self.path == Path::ShortWithC {
            let o = x.model.orders();
            let nc = AtLeastOne(Unrolled(o.nc()));
            return self.compute_nk1(Unrolled(o.na()), Unrolled(o.nb()), nc, x);
        }
        self.compute_long(x)
    }

    /// [`compute_general`](Self::compute_general) for `nk > 1` and for sums
    /// longer than [`UNROLLED`].
    #[inline(never)]
    fn compute_long(&mut self, x: &DesignInput<'_, T>) -> Action<T> {
        if self.path == Path::NotStarted {
            return Action::fallback(FallbackReason::NotStarted, None);
        }
        if self.path == Path::Miso {
            return self.compute_miso(x);
        }
        let o = x.model.orders();
        let nc = o.nc();
        if o.nk() == 1 {
            return self.compute_nk1(Long(o.na()), Long(o.nb()), Long(nc), x);
        }
        let (y, v, w) = (x.outputs, x.inputs, x.reference);
        if y.len() < self.g.len() || v.len() + 2 < o.nk() + o.nb() || v.len() < nc {
            return Action::fallback(FallbackReason::NotStarted, None);
        }
        let (a, b, cn, c) = split(&x.model);
        let (u_star, static_fallback) = self.u_star_for(a, b, c, w);
        crate::poly::carma_predictor_polynomials(a, cn, &mut self.f, &mut self.g);
        crate::poly::mul(&self.f, b, &mut self.fb);
        let f1 = crate::poly::at_one(&self.f);
        let mut prediction = f1 * c + kernel::dot(&self.g, y) + kernel::dot(&self.fb[1..], v);
        if nc > 0 {
            let Some(past) = self.noise_past(cn, v, w, u_star) else {
                return Action::fallback(FallbackReason::NotStarted, Some(u_star));
            };
            prediction = prediction + past;
        }
        self.finish(b[0], w, prediction, u_star, static_fallback)
    }

    /// The law for a model with measured inputs, `A y = q^{−d} B u +
    /// Σ q^{−k_i} D_i v_i + C e` (any `d ≥ 1`): the `d`-step predictor of
    /// [`compute_long`](Self::compute_long) with the held feedforward term
    /// `Σ F D̂_i v̄_i` ([`feedforward`](crate::feedforward)) in the
    /// prediction, so `ŷ_{t+d|t} = w_t + ρ (u*_t − u_t)` with the predictable
    /// part of `v` cancelled. The gain is still `b̂₀ + ρ`: `B̂` is not
    /// inverted. `u*` from the model holds `v` at `v_t`:
    /// `(Â(1) w − ĉ − Σ D̂_i(1) v_{i,t}) / B̂(1)`.
    #[inline(never)]
    fn compute_miso(&mut self, x: &DesignInput<'_, T>) -> Action<T> {
        let o = x.model.orders();
        let nc = o.nc();
        let (y, v, w) = (x.outputs, x.inputs, x.reference);
        if y.len() < self.g.len() || v.len() + 2 < o.nk() + o.nb() || v.len() < nc {
            return Action::fallback(FallbackReason::NotStarted, None);
        }
        let (a, b, cn) = (x.model.a(), x.model.b(), x.model.c());
        let c = x.model.bias().unwrap_or_else(T::zero);
        let Some(&b0) = b.first() else {
            return Action::fallback(FallbackReason::NotStarted, None);
        };
        let Some(level) = crate::feedforward::held_level(x, self.incremental) else {
            return Action::fallback(FallbackReason::NotStarted, None);
        };
        let (u_star, static_fallback) = self.u_star_for(a, b, c + level, w);
        crate::poly::carma_predictor_polynomials(a, cn, &mut self.f, &mut self.g);
        crate::poly::mul(&self.f, b, &mut self.fb);
        let Some(ff) = crate::feedforward::held_prediction(&self.f, x, self.incremental) else {
            return Action::fallback(FallbackReason::NotStarted, Some(u_star));
        };
        let f1 = crate::poly::at_one(&self.f);
        let mut prediction = f1 * c + kernel::dot(&self.g, y) + kernel::dot(&self.fb[1..], v) + ff;
        if nc > 0 {
            let Some(past) = self.noise_past(cn, v, w, u_star) else {
                return Action::fallback(FallbackReason::NotStarted, Some(u_star));
            };
            prediction = prediction + past;
        }
        self.finish(b0, w, prediction, u_star, static_fallback)
    }

    /// `u*` in model variables for this step, and whether `u*` from the
    /// model fell back to its last valid value.
    #[inline(always)]
    fn u_star_for(&mut self, a: &[T], b: &[T], c: T, w: T) -> (T, bool) {
        if self.from_model {
            self.model_u_star(a, b, c, w)
        } else {
            (self.u_star, false)
        }
    }

    /// `u = (w − prediction + ρ u*) / (b̂₀ + ρ)`, guarded against a small or
    /// NaN gain and a non-finite result.
    #[inline(always)]
    fn finish(&self, b0: T, w: T, prediction: T, u_star: T, static_fallback: bool) -> Action<T> {
        let rho = self.rho;
        let gain = b0 + rho;
        if gain.is_nan() || gain.abs() < self.min_gain {
            cold();
            return Action::fallback(FallbackReason::SmallGain, Some(u_star));
        }
        let u = (w - prediction + rho * u_star) / gain;
        if !u.is_finite() {
            cold();
            return Action::fallback(FallbackReason::NonFinite, Some(u_star));
        }
        Action {
            input: Some(u),
            u_star: Some(u_star),
            fallback: static_fallback.then_some(FallbackReason::SmallStaticGain),
        }
    }

    /// `u*` from the model, `(Â(1) w − ĉ) / B̂(1)`; keeps the last valid
    /// value (and says so) when `|B̂(1)|` is too small or the result is not finite.
    #[inline(always)]
    fn model_u_star(&mut self, a: &[T], b: &[T], c: T, w: T) -> (T, bool) {
        // B̂(1) = b̂₀ + b̂₁ + … from b̂₀, as the dot products (no leading `0 +`)
        let b_at_one = match b.split_first() {
            Some((&b0, rest)) => kernel::sum_n(b0, rest),
            None => T::zero(),
        };
        let a_at_one = kernel::sum_n(T::one(), a);
        if b_at_one.abs() < self.min_static_gain {
            return (self.u_star, true);
        }
        let u = (a_at_one * w - c) / b_at_one;
        if u.is_finite() {
            self.u_star = u;
            (u, false)
        } else {
            (self.u_star, true)
        }
    }
}

impl<T: Scalar> Design<T> for Gmv<T> {
    fn start(&mut self, setup: &DesignSetup<T>) -> Result<(), ControlConfigError> {
        let o = setup.orders;
        let d = o.nk();
        self.orders = o;
        self.incremental = setup.incremental;
        self.from_model = !setup.incremental && matches!(self.strategy, UStar::Model);
        let nc = o.nc();
        let short = d == 1 && o.na() <= UNROLLED && o.nb() <= UNROLLED + 1 && nc <= UNROLLED;
        let miso = !o.is_siso();
        self.path = match (short, nc) {
            _ if miso => Path::Miso,
            (true, 0) => Path::Inline,
            (true, _) => Path::ShortWithC,
            (false, _) => Path::Long,
        };
        self.z.clear();
        self.z.resize(nc, T::zero());
        self.z_primed = false;
        // An incremental model has `u* = 0`; a fixed `u*` is converted to model
        // variables once; the filter and `u*` from the model start at the
        // initial input. `applied` changes `u_star` only for the filter.
        self.initial = match (setup.incremental, self.strategy) {
            (true, _) => T::zero(),
            (false, UStar::Fixed(v)) => v - setup.operating_point.u0,
            (false, _) => setup.initial_input,
        };
        self.u_star = self.initial;
        if d > 1 || miso {
            self.f = vec![T::zero(); d];
            self.g = vec![T::zero(); crate::poly::predictor_g_len(o.na(), nc, d)];
            self.fb = vec![T::zero(); d + o.nb() - 1];
        } else {
            self.f.clear();
            self.g.clear();
            self.fb.clear();
        }
        Ok(())
    }

    // Inlined into its caller, so that the parts of the `Action` a caller
    // does not read and the branches it does not take cost nothing. Only
    // `nk = 1` without a noise polynomial and with sums of at most `UNROLLED`
    // terms is inline, with `nc = 0` known at compile time (the `Ĉ` terms and
    // their history compile out); the rest is a call to an out-of-line
    // function after which nothing is live, so the inline path needs few
    // registers and no loops.
    #[inline(always)]
    fn compute(&mut self, x: &DesignInput<'_, T>) -> Action<T> {
        let o = x.model.orders();
        if self.orders != o {
            return Action::fallback(FallbackReason::NotStarted, None);
        }
        // (`self.path` was set for these orders by `start`)
        if self.path != Path::Inline {
            return self.compute_general(x);
        }
        self.compute_nk1(Unrolled(o.na()), Unrolled(o.nb()), Const::<0>, x)
    }

    #[inline]
    fn applied(&mut self, v: T) {
        if let UStar::LowPass { smoothing } = self.strategy {
            if !self.incremental && v.is_finite() {
                self.u_star = self.u_star + smoothing * (v - self.u_star);
            }
        }
    }

    fn reset(&mut self) {
        self.u_star = self.initial;
        self.z_primed = false;
    }

    fn control_penalty(&self) -> Option<T> {
        Some(self.rho)
    }
}

#[cfg(test)]
mod tests;
