//! Recursive Box–Jenkins estimation (MATLAB's `recursiveBJ`, `rbj`), single
//! input and MISO.
//!
//! ```text
//! y_t = Σ_i (B_i/F_i) u_i(t − nk_i) + (C/D) e_t
//! C = 1 + c1 q⁻¹ + … + c_nc q⁻ⁿᶜ,   D = 1 + d1 q⁻¹ + … + d_nd q⁻ⁿᵈ
//! θ = [B_1 … B_m, c1 … c_nc, d1 … d_nd, F_1 … F_m]       (MATLAB's order B, C, D, F)
//! ```
//!
//! With the simulated outputs `w_i = (B̂_i/F̂_i) u_i`, the noise estimate
//! `v = y − Σ w_i` and the residual `ε̄` (all a-posteriori), the model is the
//! pseudo-linear regression `y_t = φ_tᵀθ + e_t` with
//!
//! ```text
//! φ_t = [u_i(t−nk_i) … (each i), ε̄_{t−1} … ε̄_{t−nc}, −v_{t−1} … −v_{t−nd}, −w_i(t−1) … (each i)]
//! ```
//!
//! and the prediction error `ε_t = (D̂/Ĉ)(y_t − Σ w_i) = y_t − φ_tᵀθ̂_{t−1}`
//! (returned by `update`). Its gradient `ψ = −∂ε/∂θ` is `φ` filtered by
//! `D̂/(Ĉ F̂_i)` on the entries of input `i` and by `1/Ĉ` on `c…, d…`; the
//! step is then [`Oe`](crate::Oe)'s (Ljung, *System Identification*, 2nd
//! ed., §10.3, §11.4): `P` from `ψ`, `θ̂_t = θ̂_{t−1} + P_t ψ_t ε_t`, and
//! every `F̂_i` and `Ĉ` projected into `|z| < ρ` (the predictor
//! `ŷ = (1 − D̂/Ĉ) y + (D̂/Ĉ) Σ (B̂_i/F̂_i) u_i` needs `1/Ĉ` and `1/F̂_i`
//! stable; `D̂` may have any roots). With `nc = nd = 0` it is [`Oe`](crate::Oe),
//! bit for bit.
//!
//! A sample with a NaN or an infinity in `u` or `y` is refused
//! ([`RlsError::NonFiniteSample`](crate::RlsError::NonFiniteSample)) and
//! changes nothing; `update` allocates nothing.

use selftune_core::Scalar;

use crate::armax::forward_rls_options;
use crate::defaults;
use crate::io_model::{io_estimator_impls, Recursive};
pub use crate::io_orders::BjOrders;
use crate::kernel::from_f64;
use crate::oe::RecursionForm;
use crate::rls_builder::RlsBuilder;
use crate::BuildError;

/// Recursive Box–Jenkins estimation; see the [module docs](self).
///
/// # Examples
///
/// ```
/// use selftune_core::{Estimator, InputOutputEstimator};
/// use selftune_rls::bj::{Bj, BjOrders};
///
/// let mut est = Bj::builder(BjOrders::siso(1, 1, 1, 1, 1)?).build()?;
/// assert_eq!((est.n_inputs(), est.n_parameters()), (1, 4));
/// let e = est.update_io(&[1.0], 0.5)?;
/// assert_eq!(e, 0.5); // θ̂₀ = 0 predicts 0
/// assert!(est.update_io(&[f64::INFINITY], 0.0).is_err());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Bj<T: Scalar = f64> {
    engine: Recursive<T>,
}

/// Builds a [`Bj`]; see [`Bj::builder`].
///
/// Every option of [`RlsBuilder`] with its defaults, plus the projection
/// radius and the recursion's form.
#[derive(Debug, Clone)]
#[must_use]
pub struct BjBuilder<T: Scalar = f64> {
    orders: BjOrders,
    rls: RlsBuilder<T>,
    radius: T,
    form: RecursionForm,
}

impl<T: Scalar> Bj<T> {
    /// A builder for the orders `orders`.
    pub fn builder(orders: BjOrders) -> BjBuilder<T> {
        BjBuilder {
            rls: RlsBuilder::new(orders.n_parameters()),
            orders,
            radius: from_f64(defaults::RML_STABILITY_RADIUS),
            form: RecursionForm::PredictionError,
        }
    }

    /// The orders.
    pub fn orders(&self) -> &BjOrders {
        &self.engine.state.layout.orders
    }

    fn theta(&self) -> &[T] {
        selftune_core::Estimator::parameters(&self.engine.inner)
    }

    /// `ĉ1 … ĉ_nc`.
    pub fn c_polynomial(&self) -> &[T] {
        self.engine.state.layout.c_of(self.theta())
    }

    /// `d̂1 … d̂_nd`.
    pub fn d_polynomial(&self) -> &[T] {
        let l = &self.engine.state.layout;
        &self.theta()[l.d_off..l.d_off + self.orders().nd()]
    }

    /// `f̂1 … f̂_nf` of input `i`.
    ///
    /// # Panics
    ///
    /// If `i ≥ n_inputs()`.
    pub fn f_polynomial(&self, i: usize) -> &[T] {
        self.engine.state.layout.f_of(self.theta(), i)
    }

    /// The prediction `ŷ_t` of the last accepted sample.
    pub fn last_prediction(&self) -> T {
        self.engine.last_prediction()
    }

    /// How many steps projected an `F̂_i` or `Ĉ` since construction or the last reset.
    pub fn projections(&self) -> u64 {
        self.engine.projections()
    }

    /// The covariance `P` (`n_parameters()²`), a read-only view.
    pub fn covariance_matrix(&self) -> crate::MatrixView<'_, T> {
        self.engine.inner.covariance_matrix()
    }
}

impl<T: Scalar> BjBuilder<T> {
    forward_rls_options!();

    /// The projection radius `ρ ∈ (0, 1]` for every `F̂_i` and `Ĉ` (default
    /// [`defaults::RML_STABILITY_RADIUS`]).
    pub fn stability_radius(mut self, radius: T) -> Self {
        self.radius = radius;
        self
    }

    /// The prediction-error (default) or the pseudo-linear recursion.
    pub fn form(mut self, form: RecursionForm) -> Self {
        self.form = form;
        self
    }

    /// Validates the configuration and builds the estimator.
    ///
    /// # Errors
    ///
    /// As [`OeBuilder::build`](crate::oe::OeBuilder::build), the initial `Ĉ`
    /// checked with the `F̂_i`.
    pub fn build(self) -> Result<Bj<T>, BuildError> {
        Ok(Bj {
            engine: Recursive::build(&self.orders, self.rls, self.radius, self.form)?,
        })
    }
}

io_estimator_impls!(Bj);
