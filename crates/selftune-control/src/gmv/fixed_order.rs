//! The law (14) with the model's orders fixed at compile time.

use selftune_core::{ArxOrders, Scalar};

use super::{Const, Gmv};
use crate::design::{Action, Design, DesignInput, DesignSetup, FallbackReason};
use crate::error::ControlConfigError;

/// [`Gmv`] for a model structure known at compile time: ARX(`NA`, `NB`, 1),
/// with or without a constant (no noise polynomial: `nc = 0`, law (14)).
///
/// The same law, the same `u*` strategies, the same guards and the same
/// results bit for bit as the [`Gmv`] it wraps; only the sums have lengths
/// the compiler knows, so they compile to straight-line code with no
/// dispatch on the orders. Use it where the structure is fixed by design — the
/// seed's ARX(4, 5, 1) for the DWIG is `FixedOrderGmv<f64, 4, 5>` — and
/// [`Gmv`] where the orders come from a file or a sweep. In an incremental
/// model the design sees `na + 1` (see
/// [`SelfTuningRegulator::design_orders`](crate::SelfTuningRegulator::design_orders)),
/// so ARX(4, 5, 1) in `Δu` is `FixedOrderGmv<f64, 5, 5>`.
///
/// Only `nk = 1`: the d-step predictor of `nk > 1` is [`Gmv`]'s. `NA` and `NB`
/// must be at least 1; other values do not compile:
///
/// ```compile_fail
/// use selftune_control::{FixedOrderGmv, Gmv};
///
/// let law = FixedOrderGmv::<f64, 0, 5>::new(Gmv::minimum_variance()); // NA = 0
/// ```
///
/// # Examples
///
/// The seed's structure behind the regulator, on a known model (a fixed θ),
/// beside the run-time-order law it wraps:
///
/// ```
/// use selftune_control::{FixedOrderGmv, Gmv, KnownModel, SelfTuningRegulator, UStar};
/// use selftune_core::{ArxOrders, Controller};
///
/// let orders = ArxOrders::new(4, 5, 1)?;
/// let theta = [-1.2, 0.4, -0.1, 0.02, 0.3, 0.1, 0.05, 0.02, 0.01];
/// let law = || Gmv::builder().control_penalty(0.0725).u_star(UStar::Model).build();
/// let mut fixed = SelfTuningRegulator::builder(orders, KnownModel::new(&theta)?, FixedOrderGmv::<f64, 4, 5>::new(law()?))
///     .build()?;
/// let mut dynamic = SelfTuningRegulator::builder(orders, KnownModel::new(&theta)?, law()?).build()?;
/// for t in 0..20 {
///     let y = (t as f64 * 0.3).sin();
///     assert_eq!(fixed.control(1.0, y)?.to_bits(), dynamic.control(1.0, y)?.to_bits());
/// }
/// // other orders are refused when the regulator is built
/// let other = ArxOrders::new(2, 2, 1)?;
/// assert!(SelfTuningRegulator::builder(other, KnownModel::new(&[0.0; 4])?, FixedOrderGmv::<f64, 4, 5>::new(law()?))
///     .build()
///     .is_err());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct FixedOrderGmv<T, const NA: usize, const NB: usize> {
    law: Gmv<T>,
    /// Whether the model `start` accepted has a constant; `None` before.
    constant: Option<bool>,
}

impl<T: Scalar, const NA: usize, const NB: usize> FixedOrderGmv<T, NA, NB> {
    /// Evaluated for every `NA`, `NB` used: a compile-time error for a zero order.
    const ORDERS_AT_LEAST_ONE: () = assert!(NA >= 1 && NB >= 1, "NA and NB must be at least 1");

    /// The law `law` for ARX(`NA`, `NB`, 1) models.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Design, FixedOrderGmv, Gmv};
    ///
    /// let law = FixedOrderGmv::<f64, 4, 5>::new(Gmv::builder().control_penalty(0.1).build()?);
    /// assert_eq!(law.control_penalty(), Some(0.1));
    /// assert_eq!(law.orders(), (4, 5));
    /// # Ok::<(), selftune_control::ControlConfigError>(())
    /// ```
    pub fn new(law: Gmv<T>) -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::ORDERS_AT_LEAST_ONE;
        Self {
            law,
            constant: None,
        }
    }

    /// `(NA, NB)`.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{FixedOrderGmv, Gmv};
    ///
    /// assert_eq!(FixedOrderGmv::<f64, 2, 3>::new(Gmv::minimum_variance()).orders(), (2, 3));
    /// ```
    pub fn orders(&self) -> (usize, usize) {
        (NA, NB)
    }

    /// The wrapped law (its `u*`, its settings).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{FixedOrderGmv, Gmv, UStar};
    ///
    /// let law = FixedOrderGmv::<f64, 1, 1>::new(Gmv::builder().u_star(UStar::Fixed(2.0)).build()?);
    /// assert_eq!(law.law().u_star_strategy(), UStar::Fixed(2.0));
    /// # Ok::<(), selftune_control::ControlConfigError>(())
    /// ```
    pub fn law(&self) -> &Gmv<T> {
        &self.law
    }

    /// The wrapped law, for orders known only at run time.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Design, FixedOrderGmv, Gmv};
    ///
    /// let law: Gmv = FixedOrderGmv::<f64, 4, 5>::new(Gmv::minimum_variance()).into_law();
    /// assert_eq!(law.control_penalty(), Some(0.0));
    /// ```
    pub fn into_law(self) -> Gmv<T> {
        self.law
    }
}

impl<T: Scalar, const NA: usize, const NB: usize> Design<T> for FixedOrderGmv<T, NA, NB> {
    /// # Errors
    ///
    /// [`ControlConfigError::Unsupported`] unless the model is ARX(`NA`, `NB`,
    /// 1), with or without a constant.
    fn start(&mut self, setup: &DesignSetup<T>) -> Result<(), ControlConfigError> {
        let o: ArxOrders = setup.orders;
        if o.na() != NA || o.nb() != NB || o.nk() != 1 || o.nc() != 0 {
            return Err(ControlConfigError::Unsupported(
                "FixedOrderGmv<T, NA, NB> needs an ARX model (nc = 0) with na = NA, nb = NB and nk = 1",
            ));
        }
        self.constant = None;
        self.law.start(setup)?;
        self.constant = Some(o.has_constant());
        Ok(())
    }

    // `Gmv`'s own body of the law with the sums' lengths known at compile
    // time: the same expressions in the same order, so the same result bit
    // for bit, with straight-line sums.
    #[inline(always)]
    fn compute(&mut self, x: &DesignInput<'_, T>) -> Action<T> {
        let o = x.model.orders();
        // The orders compared with the constants themselves (not with the
        // ones `start` stored), so that θ's layout is known at compile time.
        if o.na() != NA
            || o.nb() != NB
            || o.nk() != 1
            || o.nc() != 0
            || Some(o.has_constant()) != self.constant
        {
            return Action::fallback(FallbackReason::NotStarted, None);
        }
        self.law
            .compute_nk1(Const::<NA>, Const::<NB>, Const::<0>, x)
    }

    #[inline]
    fn applied(&mut self, v: T) {
        self.law.applied(v);
    }

    fn reset(&mut self) {
        self.law.reset();
    }

    fn control_penalty(&self) -> Option<T> {
        self.law.control_penalty()
    }
}
