//! Extended least squares (ELS, pseudo-linear regression; MATLAB's `rplr`)
//! for the ARMAX model `A(q⁻¹) y_t = B(q⁻¹) u_{t−nk} + bias + C(q⁻¹) e_t`.
//!
//! The unknown noise `e_{t−k}` in the regressor is replaced by the
//! a-posteriori residual `ε̄_{t−k} = y_{t−k} − φ_{t−k}ᵀ θ̂_{t−k}`, and the
//! regression is then solved by [`Rls`] with all its options (forgetting, the
//! trace bound, freezing, the dead zone):
//!
//! ```text
//! φ_t = [−y_{t−1} … −y_{t−na}, u_{t−nk} … u_{t−nk−nb+1}, ε̄_{t−1} … ε̄_{t−nc} (, 1)]
//! ε_t = y_t − φ_tᵀ θ̂_{t−1}                 a-priori error (returned by `update`)
//! θ̂_t, P_t = the RLS step on (φ_t, y_t)
//! ε̄_t = y_t − φ_tᵀ θ̂_t                     a-posteriori residual, shifted into φ_{t+1}
//! ```
//!
//! **Why the a-posteriori residual.** `ε̄_t` uses `θ̂_t`, which has already
//! seen `y_t`, so it is the best estimate of `e_t` available at time `t`, and
//! it is the residual the convergence analysis is written for: with it the
//! error equation is `C(q⁻¹)(ε̄_t − e_t) = φ_tᵀ(θ − θ̂_t)`, a feedback loop
//! through `1/C`, and ELS converges with probability one when
//! `Re{1/C(e^{iω})} − 1/2 > 0` for every ω (Ljung, *System Identification*,
//! 2nd ed., §11.6; Solo 1979; Ljung & Söderström 1983, §4.3). The a-priori
//! error `ε_t` would use an estimate one step older; in practice the start-up
//! transient is then rougher (a large early `θ̂` error goes straight into
//! the regressor). `ε̄` is also what [`Rls`] already computes for its
//! diagnostics, so it costs nothing.
//!
//! ELS does not filter by `1/Ĉ` and does not project `Ĉ`; where the
//! positive-real condition fails it may converge to a wrong value or not at
//! all, and [`Rml`](crate::Rml) is the estimator to use (see `docs/estimation.md`).

use selftune_core::{ArxOrders, Covariance, Diagnostics, Estimator, Freeze, Scalar};

use crate::armax::{
    armax_accessors, armax_covariance_and_freeze, armax_estimator_methods, forward_rls_options,
    ResidualHistory,
};
use crate::kernel;
use crate::rls_builder::RlsBuilder;
use crate::{BuildError, Rls, RlsError};

/// Extended least squares for ARMAX orders (`nc` from [`ArxOrders::armax`]).
///
/// [`update`](Estimator::update) takes the ARX part of the regressor (length
/// [`n_regressors`](Estimator::n_regressors) `= na + nb (+1)`, as
/// [`ArxRegressor`](selftune_kernels::ArxRegressor) forms it) and `y`, exactly as
/// for [`Rls`]; the estimator keeps the residual history that multiplies
/// `c1 … c_nc` itself, and `θ̂` has [`n_parameters`](Estimator::n_parameters)
/// `= na + nb + nc (+1)` entries. [`predict`](Estimator::predict) and
/// [`residual`](Estimator::residual) include that history. With `nc = 0` it
/// is [`Rls`] on the same data, bit for bit.
///
/// # Examples
///
/// Identify `y_t = 0.5 y_{t−1} + u_{t−1} + e_t + 0.5 e_{t−1}` (ARMAX(1, 1, 1, 1)):
///
/// ```
/// use selftune_core::{ArxOrders, Estimator};
/// use selftune_kernels::ArxRegressor;
/// use selftune_rls::Els;
///
/// let orders = ArxOrders::armax(1, 1, 1, 1)?;
/// let mut est = Els::builder(orders).build()?;
/// let mut reg = ArxRegressor::<f64, Vec<f64>>::new(orders)?; // forms the ARX part of φ
/// let (mut seed, mut e_prev, mut y) = (12345_u64, 0.0, 0.0);
/// let mut noise = || {
///     // a small LCG: uniform on (−0.5, 0.5)
///     seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
///     (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
/// };
/// let mut phi = vec![0.0; est.n_regressors()];
/// for _ in 0..20_000 {
///     let u = if noise() > 0.0 { 1.0 } else { -1.0 };
///     reg.push_input(u);
///     let e = 0.3 * noise();
///     reg.regressor(&mut phi); // [−y_{t−1}, u_{t−1}]
///     y = 0.5 * y + u + e + 0.5 * e_prev;
///     e_prev = e;
///     est.update(&phi, y)?;
///     reg.push_output(y);
/// }
/// let theta = est.parameters(); // [a1, b0, c1]
/// assert!((theta[0] + 0.5).abs() < 0.02 && (theta[1] - 1.0).abs() < 0.02);
/// assert!((theta[2] - 0.5).abs() < 0.05);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Els<T: Scalar = f64> {
    inner: Rls<T>,
    hist: ResidualHistory<T>,
}

/// Builds an [`Els`]; see [`Els::builder`].
///
/// Every option is [`RlsBuilder`]'s, with its defaults (the
/// [table of defaults](crate::defaults)), for the `n_parameters()` entries of
/// the ARMAX `θ`.
#[derive(Debug, Clone)]
#[must_use]
pub struct ElsBuilder<T: Scalar = f64> {
    orders: ArxOrders,
    rls: RlsBuilder<T>,
}

impl<T: Scalar> Els<T> {
    /// A builder for the ARMAX orders `orders`.
    pub fn builder(orders: ArxOrders) -> ElsBuilder<T> {
        ElsBuilder {
            orders,
            rls: RlsBuilder::new(orders.n_parameters()),
        }
    }

    armax_accessors!(
        "Whether `Ĉ` has every root strictly inside the unit circle \
         (Schur–Cohn test; `true` for `nc = 0`)."
    );
}

impl<T: Scalar> ElsBuilder<T> {
    forward_rls_options!();

    /// Projects the whole `θ̂` (`a…, b…, c…`) onto `set` after every update;
    /// see [`RlsBuilder::projection`](crate::RlsBuilder::projection).
    pub fn projection(mut self, set: crate::ParameterSet<T>) -> Self {
        self.rls = self.rls.projection(set);
        self
    }

    /// Validates the configuration and builds the estimator.
    ///
    /// # Errors
    ///
    /// Those of [`RlsBuilder::build`], for the `n_parameters()` entries of
    /// the ARMAX `θ` (`θ₀` and `P₀` have that length).
    pub fn build(self) -> Result<Els<T>, BuildError> {
        Ok(Els {
            inner: self.rls.build()?,
            hist: ResidualHistory::new(self.orders),
        })
    }
}

impl<T: Scalar> Estimator<T> for Els<T> {
    type Error = RlsError;

    /// One ELS step on the ARX part `phi` of the regressor; returns the
    /// a-priori error. See the [module docs](crate::els).
    ///
    /// # Errors
    ///
    /// [`RlsError::DimensionMismatch`] if `phi.len() != n_regressors()`,
    /// [`RlsError::NonFiniteSample`], or [`RlsError::NumericalFailure`] as
    /// for [`Rls`]; in every case the state (residual history included) is
    /// unchanged.
    #[inline]
    fn update(&mut self, phi: &[T], y: T) -> Result<T, RlsError> {
        self.hist.load(phi, y)?;
        let phi = &self.hist.phi;
        let eps = y - kernel::dot(self.inner.parameters(), phi);
        self.inner.step_checked(phi, eps, phi, y)?;
        let post = self.inner.diagnostics().a_posteriori_error;
        self.hist.push(post);
        Ok(eps)
    }

    fn reset(&mut self) {
        self.inner.reset();
        self.hist.clear();
    }

    armax_estimator_methods!();
}

armax_covariance_and_freeze!(
    Els,
    "A frozen ELS still shifts its residuals (`ε̄ = ε` while frozen)."
);

/// The inner [`Rls`]'s `λ`, changeable between updates; [`reset`](Estimator::reset) keeps it.
impl<T: Scalar> selftune_core::Forgetting<T> for Els<T> {
    fn forgetting_factor(&self) -> T {
        selftune_core::Forgetting::forgetting_factor(&self.inner)
    }

    /// # Errors
    ///
    /// [`RlsError::InvalidForgettingFactor`] outside `(0, 1]`.
    fn set_forgetting_factor(&mut self, lambda: T) -> Result<(), RlsError> {
        self.inner.set_forgetting_factor(lambda)
    }
}
