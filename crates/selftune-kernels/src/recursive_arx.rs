//! [`RecursiveArx`]: an online ARX estimator that takes `(y, u)` per sample,
//! as MATLAB's `[A, B, yhat] = step(recursiveARX, y, u)`.

use crate::ArxRegressor;
use selftune_core::{ArxOrders, ConfigError, Estimator, EstimatorError};
use selftune_core::{EstimatorErrorKind, OperatingPoint, Scalar};

/// An [`ArxRegressor`] and any [`Estimator`], stepped with the measured output
/// and the applied input.
///
/// [`step(y_t, u_t)`](Self::step) forms `φ_t` from the past, updates the
/// estimate with the target `y_t − y₀` (the operating point is subtracted from
/// the regressor *and* the target, so deviation variables cannot bias the
/// fit), then records `y_t` and `u_t` for the next sample. An estimator with a
/// noise model (ARMAX) keeps its own residual history: it is fed the same
/// ARX part of `φ`. `B` is the buffer type, as for [`ArxRegressor`]: `Vec<T>`
/// from [`new`](Self::new) or `[T; CAP]` from [`fixed`](Self::fixed)
/// (allocation-free; `CAP` must hold the history and `φ`). Stepping does not
/// allocate.
///
/// # Examples
///
/// A heater around 20 °C and 500 W, `y_t = 0.9 y_{t−1} + 0.05 u_{t−1}` in
/// deviation variables (a small RLS, hidden, stands in for `selftune_rls::Rls`):
///
/// ```
/// # use selftune_core::{ArxOrders, Estimator, EstimatorErrorKind, OperatingPoint};
/// # use selftune_kernels::RecursiveArx;
/// # struct Rls2 { th: [f64; 2], p: [[f64; 2]; 2] }
/// # impl Estimator for Rls2 {
/// #     type Error = EstimatorErrorKind;
/// #     fn update(&mut self, f: &[f64], y: f64) -> Result<f64, Self::Error> {
/// #         let (p, e) = (self.p, y - self.predict(f));
/// #         let pf = [p[0][0] * f[0] + p[0][1] * f[1], p[1][0] * f[0] + p[1][1] * f[1]];
/// #         let den = 1.0 + f[0] * pf[0] + f[1] * pf[1];
/// #         for i in 0..2 {
/// #             self.th[i] += pf[i] / den * e;
/// #             for j in 0..2 { self.p[i][j] -= pf[i] * pf[j] / den; }
/// #         }
/// #         Ok(e)
/// #     }
/// #     fn parameters(&self) -> &[f64] { &self.th }
/// #     fn reset(&mut self) {}
/// # }
/// let orders = ArxOrders::new(1, 1, 1)?;
/// let op = OperatingPoint::new(20.0, 500.0)?;
/// let rls = Rls2 { th: [0.0; 2], p: [[1e4, 0.0], [0.0, 1e4]] };
/// let mut arx = RecursiveArx::new(rls, orders)?.with_operating_point(op);
/// arx.fill(20.0, 500.0); // at rest at the operating point
/// let mut y = 20.0;
/// for k in 0..200 {
///     let u = 500.0 + if k % 7 < 3 { 20.0 } else { -20.0 };
///     let step = arx.step(y, u)?; // the target y − y₀ is formed inside
///     if k > 100 {
///         assert!(step.error.abs() < 1e-6 && (step.prediction - y).abs() < 1e-6);
///     }
///     y = 20.0 + 0.9 * (y - 20.0) + 0.05 * (u - 500.0);
/// }
/// let theta = arx.parameters(); // [a1, b0]
/// assert!((theta[0] + 0.9).abs() < 1e-6 && (theta[1] - 0.05).abs() < 1e-6);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct RecursiveArx<E, T, B> {
    estimator: E,
    regressor: ArxRegressor<T, B>,
    /// The regressor buffer; its first `orders.n_regressors()` entries are `φ`.
    phi: B,
}

/// What one [`RecursiveArx::step`] returns (the errors and the prediction in
/// the caller's, absolute variables).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArxStep<'a, T> {
    /// `θ̂_t` after the update (`a…, b…(, bias)`, as [`ArxOrders::parameter_name`] names them).
    pub parameters: &'a [T],
    /// The one-step prediction `ŷ_t` from `θ̂_{t−1}`: `y_t − ε_t`.
    pub prediction: T,
    /// The a-priori prediction error `ε_t = y_t − ŷ_t`.
    pub error: T,
}

/// Why [`RecursiveArx::step`] refused a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecursiveArxError<E> {
    /// `y` or `u` was not finite: nothing was updated or recorded.
    NonFinite,
    /// The estimator refused the update (the sample was still recorded).
    Estimator(E),
}

impl<E: EstimatorError> EstimatorError for RecursiveArxError<E> {
    fn kind(&self) -> EstimatorErrorKind {
        match self {
            RecursiveArxError::NonFinite => EstimatorErrorKind::NonFiniteSample,
            RecursiveArxError::Estimator(e) => e.kind(),
        }
    }
}

impl<E: core::fmt::Display> core::fmt::Display for RecursiveArxError<E> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            RecursiveArxError::NonFinite => f.write_str("the output or the input is not finite"),
            RecursiveArxError::Estimator(e) => write!(f, "the estimator refused the sample: {e}"),
        }
    }
}

impl<E: core::fmt::Debug + core::fmt::Display> core::error::Error for RecursiveArxError<E> {}

#[cfg(feature = "alloc")]
impl<E: Estimator<T>, T: Scalar> RecursiveArx<E, T, alloc::vec::Vec<T>> {
    /// Run-time sized buffers, absolute variables, zero history.
    ///
    /// # Errors
    ///
    /// As [`from_parts`](Self::from_parts).
    pub fn new(estimator: E, orders: ArxOrders) -> Result<Self, ConfigError> {
        let phi = alloc::vec![T::zero(); orders.n_regressors()];
        Self::from_parts(estimator, ArxRegressor::new(orders)?, phi)
    }
}

impl<E: Estimator<T>, T: Scalar, const CAP: usize> RecursiveArx<E, T, [T; CAP]> {
    /// Fixed arrays of capacity `CAP`, absolute variables, zero history.
    ///
    /// # Errors
    ///
    /// As [`from_parts`](Self::from_parts), and [`ConfigError::CapacityExceeded`]
    /// if `CAP` cannot hold the history.
    pub fn fixed(estimator: E, orders: ArxOrders) -> Result<Self, ConfigError> {
        Self::from_parts(estimator, ArxRegressor::fixed(orders)?, [T::zero(); CAP])
    }
}

impl<E: Estimator<T>, T: Scalar, B: AsRef<[T]> + AsMut<[T]>> RecursiveArx<E, T, B> {
    /// From an estimator, a regressor (its history and operating point are
    /// kept) and a buffer for `φ`.
    ///
    /// # Errors
    ///
    /// [`ConfigError::CapacityExceeded`] naming `phi` if the buffer is shorter
    /// than `orders.n_regressors()`; [`ConfigError::LengthMismatch`] naming
    /// `estimator` if its number of parameters or of regressors differs from
    /// the orders' (an ARMAX estimator has `nc` more parameters than regressors).
    pub fn from_parts(
        estimator: E,
        regressor: ArxRegressor<T, B>,
        phi: B,
    ) -> Result<Self, ConfigError> {
        let o = regressor.orders();
        let found = (estimator.n_parameters(), estimator.n_regressors());
        if found != (o.n_parameters(), o.n_regressors()) {
            return Err(ConfigError::LengthMismatch {
                field: "estimator",
                expected: o.n_parameters(),
                found: found.0,
            });
        }
        Self::from_parts_any_regressor_length(estimator, regressor, phi)
    }

    /// As [`from_parts`](Self::from_parts), without the check of the
    /// estimator's [`n_regressors`](Estimator::n_regressors): the
    /// self-tuning regulator's construction, which checks the number of
    /// parameters itself and counts an update the estimator refuses (for
    /// example one whose `φ` length it does not take) as a rejected sample.
    ///
    /// # Errors
    ///
    /// [`ConfigError::CapacityExceeded`] naming `phi` if the buffer is shorter
    /// than `orders.n_regressors()`.
    pub fn from_parts_any_regressor_length(
        estimator: E,
        regressor: ArxRegressor<T, B>,
        phi: B,
    ) -> Result<Self, ConfigError> {
        let n = regressor.orders().n_regressors();
        if phi.as_ref().len() < n {
            return Err(ConfigError::CapacityExceeded {
                field: "phi",
                needed: n,
                capacity: phi.as_ref().len(),
            });
        }
        Ok(Self {
            estimator,
            regressor,
            phi,
        })
    }

    /// The same object in deviation variables around `op`.
    #[must_use]
    pub fn with_operating_point(mut self, op: OperatingPoint<T>) -> Self {
        self.regressor = self.regressor.with_operating_point(op);
        self
    }

    /// Takes the output `y_t` measured now and the input `u_t` applied now:
    /// updates `θ̂` from `φ_t` (the past) and `y_t`, then records both.
    ///
    /// # Errors
    ///
    /// [`RecursiveArxError::NonFinite`] (nothing changes) for a non-finite `y`
    /// or `u`; [`RecursiveArxError::Estimator`] if the estimator refused the
    /// update (its state is unchanged, the sample is recorded so the history
    /// stays aligned in time).
    pub fn step(&mut self, y: T, u: T) -> Result<ArxStep<'_, T>, RecursiveArxError<E::Error>> {
        if !(y.is_finite() && u.is_finite()) {
            return Err(RecursiveArxError::NonFinite);
        }
        let updated = self.update_with(|regressor, phi| {
            regressor.regressor(phi);
            regressor.to_model_output(y)
        });
        self.regressor.push_output(y);
        self.regressor.push_input(u);
        let error = updated.map_err(RecursiveArxError::Estimator)?;
        Ok(ArxStep {
            parameters: self.estimator.parameters(),
            prediction: y - error,
            error,
        })
    }

    /// The update stage of [`step`](Self::step) on its own, for a caller
    /// that keeps its history in variables of its own (the self-tuning
    /// regulator's incremental model, for example): `form` writes `φ_t`
    /// (`orders.n_regressors()` entries) from the history and returns the
    /// target; the estimator is updated with both. Nothing is recorded by
    /// this stage: `form` may push the sample once it has formed `φ_t` (the
    /// history is then written before the estimator runs, so that a caller
    /// that reads the history right after the update does not wait for its
    /// writes), or push it through [`regressor_mut`](Self::regressor_mut)
    /// afterwards.
    /// [`step`](Self::step) is this stage with `φ_t` from
    /// [`ArxRegressor::regressor`] and the target `y_t − y₀`, then the pushes.
    ///
    /// # Errors
    ///
    /// The estimator's, if it refused the update (its state is unchanged).
    ///
    /// # Examples
    ///
    /// A model of the increments `Δy` (a hidden stand-in estimator records
    /// what it is given):
    ///
    /// ```
    /// # use selftune_core::{ArxOrders, Estimator, EstimatorErrorKind};
    /// # use selftune_kernels::{ArxRegressor, RecursiveArx};
    /// # struct Seen { theta: [f64; 2], last: (Vec<f64>, f64) }
    /// # impl Estimator for Seen {
    /// #     type Error = EstimatorErrorKind;
    /// #     fn update(&mut self, phi: &[f64], y: f64) -> Result<f64, Self::Error> {
    /// #         self.last = (phi.to_vec(), y);
    /// #         Ok(y - self.predict(phi))
    /// #     }
    /// #     fn parameters(&self) -> &[f64] { &self.theta }
    /// #     fn reset(&mut self) {}
    /// # }
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let est = Seen { theta: [0.0; 2], last: (Vec::new(), 0.0) };
    /// // two stored outputs: the differenced regressor needs na + 1
    /// let history = ArxRegressor::from_buffers(orders, vec![0.0; 2], vec![0.0; 1])?;
    /// let mut arx = RecursiveArx::from_parts(est, history, vec![0.0; 2])?;
    /// arx.regressor_mut().push_output(1.0);
    /// arx.regressor_mut().push_output(3.0);
    /// arx.regressor_mut().push_input(0.5); // an increment Δu
    /// let y = 4.0;
    /// arx.update_with(|h, phi| {
    ///     h.differenced_regressor(phi);
    ///     y - h.output_lag(0) // the target Δy_t
    /// })?;
    /// assert_eq!(arx.estimator().last, (vec![-2.0, 0.5], 1.0));
    /// arx.regressor_mut().push_output(y);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[inline]
    pub fn update_with(
        &mut self,
        form: impl FnOnce(&mut ArxRegressor<T, B>, &mut [T]) -> T,
    ) -> Result<T, E::Error> {
        let phi = &mut self.phi.as_mut()[..self.regressor.orders().n_regressors()];
        let target = form(&mut self.regressor, phi);
        self.estimator.update(phi, target)
    }

    /// [`update_with`](Self::update_with) with the estimator's
    /// [`update_weighted`](Estimator::update_weighted) and the weight
    /// `weight` (1: the plain update).
    ///
    /// # Errors
    ///
    /// The estimator's, if it refused the update (its state is unchanged).
    #[inline]
    pub fn update_weighted_with(
        &mut self,
        weight: T,
        form: impl FnOnce(&mut ArxRegressor<T, B>, &mut [T]) -> T,
    ) -> Result<T, E::Error> {
        let phi = &mut self.phi.as_mut()[..self.regressor.orders().n_regressors()];
        let target = form(&mut self.regressor, phi);
        if weight == T::one() {
            self.estimator.update(phi, target)
        } else {
            self.estimator.update_weighted(phi, target, weight)
        }
    }

    /// The estimator's one-step prediction [`predict`](Estimator::predict)
    /// of the regressor `form` writes from the history (in the buffer the
    /// update uses; nothing is recorded, the estimator is not changed).
    #[inline]
    pub fn predict_with(&mut self, form: impl FnOnce(&ArxRegressor<T, B>, &mut [T])) -> T {
        let phi = &mut self.phi.as_mut()[..self.regressor.orders().n_regressors()];
        form(&self.regressor, phi);
        self.estimator.predict(phi)
    }

    /// Fills the history as if the plant had rested at `(y, u)` (absolute values).
    pub fn fill(&mut self, y: T, u: T) {
        self.regressor.fill(y, u);
    }

    /// Resets the estimator and clears the history.
    pub fn reset(&mut self) {
        self.estimator.reset();
        self.regressor.clear();
    }

    /// `θ̂` after the last update.
    pub fn parameters(&self) -> &[T] {
        self.estimator.parameters()
    }

    /// The orders.
    pub fn orders(&self) -> ArxOrders {
        self.regressor.orders()
    }

    /// The estimator.
    pub fn estimator(&self) -> &E {
        &self.estimator
    }

    /// The estimator, mutably (to freeze it, for example).
    pub fn estimator_mut(&mut self) -> &mut E {
        &mut self.estimator
    }

    /// The regressor and its history.
    pub fn regressor(&self) -> &ArxRegressor<T, B> {
        &self.regressor
    }

    /// The regressor and its history, mutably: to push, fill or clear it
    /// alongside [`update_with`](Self::update_with) (its orders, and so the
    /// length of `φ`, cannot change).
    pub fn regressor_mut(&mut self) -> &mut ArxRegressor<T, B> {
        &mut self.regressor
    }
}
