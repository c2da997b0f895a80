//! [`RecursiveMiso`]: an online MISO ARX estimator that takes `y` and the
//! inputs of each sample, as MATLAB's `[A, B, yhat] = step(recursiveARX, y, u)`
//! with a row `u` of several inputs.

use crate::{ArxStep, MisoRegressor, RecursiveArxError};
use selftune_core::{ArxOrders, ConfigError, Estimator, Scalar};

/// A [`MisoRegressor`] and any [`Estimator`], stepped with the measured
/// output and the inputs of the same sample.
///
/// [`step(y_t, &[u_{1,t}, …])`](Self::step) records the inputs of sample
/// `t`, forms `φ_t` (an input with `nk_i = 0` enters with its value at `t`),
/// updates the estimate with the target `y_t − y₀`, then records `y_t`;
/// it returns `θ̂_t`, the one-step prediction `ŷ_t` from `θ̂_{t−1}` and the
/// error. Adaptation is switched on and off through the estimator
/// ([`Freeze`](selftune_core::Freeze) on [`estimator_mut`](Self::estimator_mut));
/// a finite history is the estimator's too (`selftune_rls::WindowRls`). An
/// ARMAX estimator (ELS, RML) is fed the same ARX part of `φ`. Stepping does
/// not allocate; with `[T; CAP]` buffers ([`fixed`](Self::fixed)) nothing does.
///
/// # Examples
///
/// `y_t = 0.5 y_{t−1} + u_{t−1} + 2 v_t` learnt by a small hidden RLS (a
/// stand-in for `selftune_rls::Rls`):
///
/// ```
/// # use selftune_core::{ArxOrders, Estimator, EstimatorErrorKind, InputOrders};
/// # use selftune_kernels::RecursiveMiso;
/// # struct Rls3 { th: [f64; 3], p: [[f64; 3]; 3] }
/// # impl Estimator for Rls3 {
/// #     type Error = EstimatorErrorKind;
/// #     fn update(&mut self, f: &[f64], y: f64) -> Result<f64, Self::Error> {
/// #         let e = y - self.predict(f);
/// #         let mut pf = [0.0; 3];
/// #         for i in 0..3 { for j in 0..3 { pf[i] += self.p[i][j] * f[j]; } }
/// #         let den = 1.0 + (0..3).map(|i| f[i] * pf[i]).sum::<f64>();
/// #         for i in 0..3 {
/// #             self.th[i] += pf[i] / den * e;
/// #             for j in 0..3 { self.p[i][j] -= pf[i] * pf[j] / den; }
/// #         }
/// #         Ok(e)
/// #     }
/// #     fn parameters(&self) -> &[f64] { &self.th }
/// #     fn reset(&mut self) {}
/// # }
/// let orders = ArxOrders::miso(1, &[InputOrders::new(1, 1), InputOrders::new(1, 0)], 0)?;
/// let rls = Rls3 { th: [0.0; 3], p: [[1e4, 0.0, 0.0], [0.0, 1e4, 0.0], [0.0, 0.0, 1e4]] };
/// let mut arx = RecursiveMiso::<_, f64, [f64; 4]>::fixed(rls, orders)?;
/// let (mut y, mut u_prev) = (0.0, 0.0);
/// for k in 0..200 {
///     let (u, v) = (if k % 3 == 0 { 1.0 } else { -1.0 }, (k as f64 * 0.3).sin());
///     y = 0.5 * y + u_prev + 2.0 * v;
///     let step = arx.step(y, &[u, v])?;
///     if k > 100 {
///         // ŷ_t from θ̂_{t−1}: the prior P₀ = 10⁴ I leaves a bias of order 10⁻⁵
///         assert!((step.prediction - y).abs() < 1e-3);
///     }
///     u_prev = u;
/// }
/// assert!((arx.b_of(1)[0] - 2.0).abs() < 1e-3); // B of v
/// assert!((arx.a()[0] + 0.5).abs() < 1e-3);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct RecursiveMiso<E, T, B> {
    estimator: E,
    regressor: MisoRegressor<T, B>,
    /// Its first `orders.n_regressors()` entries are `φ`.
    phi: B,
}

#[cfg(feature = "alloc")]
impl<E: Estimator<T>, T: Scalar> RecursiveMiso<E, T, alloc::vec::Vec<T>> {
    /// Run-time sized buffers, absolute variables, zero history.
    ///
    /// # Errors
    ///
    /// As [`from_parts`](Self::from_parts).
    pub fn new(estimator: E, orders: ArxOrders) -> Result<Self, ConfigError> {
        let phi = alloc::vec![T::zero(); orders.n_regressors()];
        Self::from_parts(estimator, MisoRegressor::new(orders)?, phi)
    }
}

impl<E: Estimator<T>, T: Scalar, const CAP: usize> RecursiveMiso<E, T, [T; CAP]> {
    /// Fixed arrays of capacity `CAP`, absolute variables, zero history.
    ///
    /// # Errors
    ///
    /// As [`from_parts`](Self::from_parts), and
    /// [`ConfigError::CapacityExceeded`] if `CAP` cannot hold the history.
    pub fn fixed(estimator: E, orders: ArxOrders) -> Result<Self, ConfigError> {
        Self::from_parts(estimator, MisoRegressor::fixed(orders)?, [T::zero(); CAP])
    }
}

impl<E: Estimator<T>, T: Scalar, B: AsRef<[T]> + AsMut<[T]>> RecursiveMiso<E, T, B> {
    /// From an estimator, a regressor (its history and operating point are
    /// kept) and a buffer for `φ`.
    ///
    /// # Errors
    ///
    /// [`ConfigError::CapacityExceeded`] naming `phi` if the buffer is
    /// shorter than `orders.n_regressors()`; [`ConfigError::LengthMismatch`]
    /// naming `estimator` if its numbers of parameters and regressors are
    /// not the orders'.
    pub fn from_parts(
        estimator: E,
        regressor: MisoRegressor<T, B>,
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
        if phi.as_ref().len() < o.n_regressors() {
            return Err(ConfigError::CapacityExceeded {
                field: "phi",
                needed: o.n_regressors(),
                capacity: phi.as_ref().len(),
            });
        }
        Ok(Self {
            estimator,
            regressor,
            phi,
        })
    }

    /// Takes the output `y_t` measured now and the inputs `u` of the same
    /// sample (one per input): records the inputs, updates `θ̂` from `φ_t`
    /// and `y_t`, then records `y_t`.
    ///
    /// # Errors
    ///
    /// [`RecursiveArxError::NonFinite`] (nothing changes) for a non-finite
    /// `y` or input; [`RecursiveArxError::Estimator`] if the estimator
    /// refused the update (its state is unchanged, the sample is recorded
    /// so the history stays aligned in time).
    ///
    /// # Panics
    ///
    /// If `u.len() != orders().n_inputs()`.
    #[track_caller]
    pub fn step(&mut self, y: T, u: &[T]) -> Result<ArxStep<'_, T>, RecursiveArxError<E::Error>> {
        assert_eq!(u.len(), self.orders().n_inputs(), "one value per input");
        if !(y.is_finite() && u.iter().all(|v| v.is_finite())) {
            return Err(RecursiveArxError::NonFinite);
        }
        self.regressor.push_inputs(u);
        let phi = &mut self.phi.as_mut()[..self.regressor.orders().n_regressors()];
        self.regressor.regressor(phi);
        let updated = self
            .estimator
            .update(phi, y - self.regressor.output_operating_point());
        self.regressor.push_output(y);
        let error = updated.map_err(RecursiveArxError::Estimator)?;
        Ok(ArxStep {
            parameters: self.estimator.parameters(),
            prediction: y - error,
            error,
        })
    }

    /// `b̂0 … b̂_{nb_i−1}` of input `input` (empty for `nb_i = 0`).
    ///
    /// # Panics
    ///
    /// If `input >= orders().n_inputs()`.
    #[track_caller]
    pub fn b_of(&self, input: usize) -> &[T] {
        &self.estimator.parameters()[self.orders().b_range(input)]
    }

    /// `â1 … â_na`.
    pub fn a(&self) -> &[T] {
        &self.estimator.parameters()[self.orders().a_range()]
    }

    /// Fills the history as if the plant had rested at the output `y` and
    /// the inputs `u` (absolute values).
    ///
    /// # Panics
    ///
    /// If `u.len() != orders().n_inputs()`.
    #[track_caller]
    pub fn fill(&mut self, y: T, u: &[T]) {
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
    pub fn regressor(&self) -> &MisoRegressor<T, B> {
        &self.regressor
    }
}
