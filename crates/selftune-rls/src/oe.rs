//! Recursive output-error estimation (MATLAB's `recursiveOE`, `roe`), single
//! input and MISO.
//!
//! The model, for `m` inputs, has one `F` per input:
//!
//! ```text
//! y_t = Σ_i (B_i(q⁻¹)/F_i(q⁻¹)) u_i(t − nk_i) + e_t
//! B_i = b0 + b1 q⁻¹ + … + b_{nb_i−1} q^{−nb_i+1},   F_i = 1 + f1 q⁻¹ + … + f_{nf_i} q^{−nf_i}
//! θ   = [B_1 … B_m, F_1 … F_m]                      (MATLAB's names b…, f…)
//! ```
//!
//! The estimator simulates `w_i = (B̂_i/F̂_i) u_i` itself, so the caller passes
//! the current inputs `u_t`, not a regressor (the
//! [`InputOutputEstimator`](selftune_core::InputOutputEstimator) contract).
//! Each step, with `θ̂_{t−1}`:
//!
//! ```text
//! φ_t = [u_i(t−nk_i) … u_i(t−nk_i−nb_i+1) (each i), −w_i(t−1) … −w_i(t−nf_i) (each i)]
//! ŷ_t = φ_tᵀ θ̂_{t−1},   ε_t = y_t − ŷ_t                    (returned by `update`)
//! ψ_t = φ_t filtered by 1/F̂_i (the entries of input i)      (the gradient −∂ε/∂θ)
//! P_t = (P − P ψ ψᵀ P/(λ + ψᵀ P ψ))/λ,   θ̂_t = θ̂_{t−1} + P_t ψ_t ε_t
//! F̂_i projected into |z| < ρ
//! w_i(t) = [B̂_i, F̂_i]ᵀ φ_{i,t} with θ̂_t                     (a-posteriori, shifted in)
//! ```
//!
//! (Ljung, *System Identification*, 2nd ed., §11.2–11.4; Ljung & Söderström,
//! *Theory and Practice of Recursive Identification*, §3.7.) The covariance
//! step is [`Rls`](crate::Rls)'s, with all its options (forgetting, guards,
//! dead zone, freezing).
//!
//! **Convergence.** The prediction-error form
//! ([`RecursionForm::PredictionError`], the default) converges to a minimum of
//! the output-error criterion without a positive-real condition, but the
//! filter `1/F̂_i` must be stable at every step: after each update every `F̂_i`
//! outside `|z| < ρ` ([`OeBuilder::stability_radius`], default
//! [`defaults::RML_STABILITY_RADIUS`])
//! is contracted radially, `f_k ← μᵏ f_k`, as [`Rml`](crate::Rml) does with
//! `Ĉ` ([`project_noise_polynomial`](crate::rml::project_noise_polynomial)),
//! and the step is flagged
//! [`PROJECTED`](selftune_core::EstimatorFlags::PROJECTED). The pseudo-linear
//! form ([`RecursionForm::PseudoLinear`], `ψ = φ`) converges if
//! `1/F(e^{iω}) − ½` is strictly positive real (Ljung 1977); it keeps the
//! projection too, since the simulation `w = (B̂/F̂) u` needs `F̂` stable.
//!
//! Output error is consistent under coloured noise in **open loop** (the
//! noise is not modelled, but it is uncorrelated with `u`), where ARX is
//! biased; in **closed loop** `u` is correlated with the noise and it is
//! biased. The 20-seed studies are in `docs/estimation.md` and
//! `tests/it/oe.rs`.
//!
//! A sample with a NaN or an infinity in `u` or `y` is refused
//! ([`RlsError::NonFiniteSample`](crate::RlsError::NonFiniteSample)) and
//! changes nothing; `update` allocates nothing.

use selftune_core::Scalar;

use crate::armax::forward_rls_options;
use crate::defaults;
pub use crate::io_model::RecursionForm;
use crate::io_model::{io_estimator_impls, Recursive};
use crate::io_orders::BjOrders;
pub use crate::io_orders::OeOrders;
use crate::kernel::from_f64;
use crate::rls_builder::RlsBuilder;
use crate::BuildError;

/// Recursive output-error estimation; see the [module docs](self).
///
/// Fed with the current inputs `u_t` and output `y_t`
/// ([`InputOutputEstimator`](selftune_core::InputOutputEstimator)).
///
/// # Examples
///
/// ```
/// use selftune_core::{Estimator, InputOutputEstimator};
/// use selftune_rls::oe::{Oe, OeOrders};
///
/// // y = 0.5 q⁻¹/(1 − 0.8 q⁻¹) u, noise free
/// let mut est: Oe = Oe::builder(OeOrders::siso(1, 1, 1)?).forgetting_factor(1.0).build()?;
/// let (mut w, mut u1) = (0.0, 0.0);
/// for t in 0..400 {
///     let u = if (t * 7919) % 13 < 6 { 1.0 } else { -1.0 };
///     w = 0.8 * w + 0.5 * u1;
///     est.update_io(&[u], w)?;
///     u1 = u;
/// }
/// let th = est.parameters(); // [b0, f1]
/// assert!((th[0] - 0.5).abs() < 1e-3 && (th[1] + 0.8).abs() < 1e-3);
/// assert!((est.last_prediction() - w).abs() < 1e-3); // ŷ of the last sample
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Oe<T: Scalar = f64> {
    engine: Recursive<T>,
}

/// Builds an [`Oe`]; see [`Oe::builder`].
///
/// Every option of [`RlsBuilder`] with its defaults (the
/// [table of defaults](crate::defaults)), plus the projection radius and the
/// recursion's form.
#[derive(Debug, Clone)]
#[must_use]
pub struct OeBuilder<T: Scalar = f64> {
    orders: OeOrders,
    rls: RlsBuilder<T>,
    radius: T,
    form: RecursionForm,
}

impl<T: Scalar> Oe<T> {
    /// A builder for the orders `orders`.
    pub fn builder(orders: OeOrders) -> OeBuilder<T> {
        OeBuilder {
            rls: RlsBuilder::new(orders.n_parameters()),
            orders,
            radius: from_f64(defaults::RML_STABILITY_RADIUS),
            form: RecursionForm::PredictionError,
        }
    }

    /// The orders.
    pub fn orders(&self) -> &OeOrders {
        self.engine.state.layout.orders.plant()
    }

    /// `f̂1 … f̂_nf` of input `i`.
    ///
    /// # Panics
    ///
    /// If `i ≥ n_inputs()`.
    pub fn f_polynomial(&self, i: usize) -> &[T] {
        self.engine
            .state
            .layout
            .f_of(selftune_core::Estimator::parameters(&self.engine.inner), i)
    }

    /// `b̂0 … b̂_{nb−1}` of input `i`.
    ///
    /// # Panics
    ///
    /// If `i ≥ n_inputs()`.
    pub fn b_polynomial(&self, i: usize) -> &[T] {
        let o = self.engine.state.layout.b_off[i];
        let nb = self.orders().nb(i);
        &selftune_core::Estimator::parameters(&self.engine.inner)[o..o + nb]
    }

    /// The prediction `ŷ_t` of the last accepted sample (`y_t − ε_t`; 0
    /// before the first).
    pub fn last_prediction(&self) -> T {
        self.engine.last_prediction()
    }

    /// The recursion's form.
    pub fn form(&self) -> RecursionForm {
        self.engine.form()
    }

    /// The projection radius `ρ`.
    pub fn stability_radius(&self) -> T {
        self.engine.radius()
    }

    /// How many steps projected an `F̂_i` since construction or the last reset.
    pub fn projections(&self) -> u64 {
        self.engine.projections()
    }

    /// The covariance `P` (`n_parameters()²`), a read-only view.
    pub fn covariance_matrix(&self) -> crate::MatrixView<'_, T> {
        self.engine.inner.covariance_matrix()
    }
}

impl<T: Scalar> OeBuilder<T> {
    forward_rls_options!();

    /// The projection radius `ρ ∈ (0, 1]`: after every update each `F̂_i`'s
    /// roots are kept inside `|z| < ρ` (default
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
    /// Those of [`RlsBuilder::build`] for the `n_parameters()` entries of
    /// `θ`; [`BuildError::InvalidOption`] naming `stability_radius` if
    /// `ρ ∉ (0, 1]` ([`BuildError::NonFinite`] if it is not finite), or
    /// `initial_parameters` if an initial `F̂_i` is not inside `|z| < ρ`.
    pub fn build(self) -> Result<Oe<T>, BuildError> {
        let orders = BjOrders::from(self.orders);
        Ok(Oe {
            engine: Recursive::build(&orders, self.rls, self.radius, self.form)?,
        })
    }
}

io_estimator_impls!(Oe);
