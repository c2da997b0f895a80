//! Finite-history (sliding-window) least squares: the exact fit over the last
//! `L` samples (MATLAB's `History = "Finite"`, `WindowLength`).
//!
//! With the window `Φ_t` (the last `L` regressors as rows), `Y_t` (their
//! outputs) and an optional fixed prior `(θ₀, P₀)`, the estimate minimizes
//!
//! ```text
//! ‖Y_t − Φ_t θ‖² + (θ − θ₀)ᵀ P₀⁻¹ (θ − θ₀)
//! ```
//!
//! (no prior term by default), i.e. it solves `M_t θ̂ = Φ_tᵀ Y_t + P₀⁻¹ θ₀`
//! with the information matrix `M_t = Φ_tᵀ Φ_t + P₀⁻¹`. Old samples leave the
//! fit abruptly after `L` steps: there is no exponential wind-up, but a window
//! without excitation makes `M_t` singular.
//!
//! **Three numerical forms** ([`WindowForm`], set by
//! [`form`](WindowRlsBuilder::form)):
//!
//! - [`WindowForm::Auto`] (the default) runs the covariance form while the
//!   window's `ĉ = tr(M)·tr(M⁻¹)` is at or below the
//!   [form switch](WindowRlsBuilder::form_switch) `S` (default
//!   [`WINDOW_FORM_SWITCH`](crate::defaults::WINDOW_FORM_SWITCH) = 10³) and
//!   the factor form above it. `κ₂(Φ)² = κ₂(M) ≤ ĉ`, so on the covariance
//!   form the error `≈ c₁·κ₂(Φ)²·ε` is within `c₁·√S·κ₂(Φ)·ε`: the fit stays
//!   within `c·κ₂(Φ)·ε` (`c = 10·√S ≈ 316` asserted) on every window, at the
//!   covariance form's cost on well-conditioned ones. A fit with `ĉ > S` is
//!   re-done by the factor form (re-factorized from the stored window) and
//!   the factor form continues; it hands back after at least `L` samples when
//!   its estimate is at or below `S/2` and a covariance re-factorization
//!   confirms `ĉ ≤ S/4` (hysteresis), and a held stretch goes to the
//!   covariance form's held state (below).
//! - [`WindowForm::Covariance`] keeps `P_t = M_t⁻¹` and `θ̂_t`
//!   directly. Each step adds the new sample by the RLS update at λ = 1
//!   (`g = Pφ`, `K = g/(1 + φᵀg)`, `θ̂ += Kε`, `P −= K gᵀ`) and removes the
//!   leaving one `(φ_o, y_o)` by the same update at weight −1
//!   (`h = P₊φ_o`, `d = 1 − φ_oᵀh`, `θ̂ −= h (y_o − φ_oᵀθ̂)/d`,
//!   `P += h hᵀ/d`), fused into one pass that reads `P` once and writes it
//!   once (`≈ 4n²` flops, `P` exactly symmetric). The downdate is refused
//!   when its pivot `d = det(M_new)/det(M₊)` is not above
//!   [`WINDOW_DOWNDATE_PIVOT`](crate::defaults::WINDOW_DOWNDATE_PIVOT) (it
//!   divides by `d`); the window is then re-factorized. The condition test
//!   costs `O(n)`: `ĉ_t = tr(M_t)·tr(P_t)`, with `tr(M_t)` kept as the prior's
//!   trace plus a running `Σ‖φ‖²` (reset at each re-factorization).
//!   Its error is that of the normal equations, about `κ₂(M)·ε = κ₂(Φ)²·ε`.
//! - [`WindowForm::Factor`] keeps the upper-triangular factor `R_t`
//!   (`R_tᵀR_t = M_t`) and `z_t = R_t⁻ᵀ(Φ_tᵀY_t + P₀⁻¹θ₀)`, adds the new row
//!   by `n` Givens rotations (LINPACK `dchud`), removes the leaving one by
//!   Saunders' orthogonal downdate (LINPACK `dchdd`, which fails exactly when
//!   the downdated matrix is not positive definite in floating point), and
//!   estimates the condition by one warm-started step of inverse iteration
//!   per sample (below). About 3× the covariance form's cost per step, but its
//!   error grows like `κ₂(Φ)·ε`: the choice for badly conditioned regressions
//!   (the tests show the difference on an ARX window with κ₂(Φ) ≈ 10³ and on
//!   one with κ₂(M) ≈ 10⁸).
//!
//! **Re-factorization.** Both forms rebuild their state from the stored
//! window (`O(L n²)`, no allocation; the covariance form forms
//! `M = ΦᵀΦ + P₀⁻¹` and `Φᵀ Y + P₀⁻¹θ₀`, factors `M = RᵀR` and takes
//! `P = R⁻¹R⁻ᵀ`, `θ̂ = R⁻¹R⁻ᵀ b` by triangular solves) every
//! [`refactor_every`](WindowRlsBuilder::refactor_every) samples (by default
//! [`WINDOW_REFACTOR_INTERVAL`](crate::defaults::WINDOW_REFACTOR_INTERVAL) = 4
//! window lengths), when a downdate is refused, and around held stretches,
//! so rounding errors — which never leave the window by themselves — cannot
//! accumulate without bound.
//!
//! **The condition estimates.** Both lie in `[κ₂(M), n²κ₂(M)]`, the range the
//! [threshold](WindowRlsBuilder::condition_threshold) is documented in.
//!
//! - Covariance form: `ĉ_t = tr(M_t)·tr(M_t⁻¹)` exactly (to rounding), with
//!   no iteration: `tr(M) ∈ [λ_max, nλ_max]` and `tr(M⁻¹) ∈ [1/λ_min,
//!   n/λ_min]`. When `ĉ_t` from the recursion exceeds the threshold, a
//!   re-factorization decides. While held, `P` is not kept: `M_t` itself is
//!   (rank-one add and subtract, `O(n²)`) and tested by its Cholesky factor
//!   every sample (`tr(M⁻¹) = ‖R⁻¹‖_F²`, `O(n³/3)`); a passing test is
//!   confirmed by a re-factorization before the fit resumes.
//! - Factor form: `R_t⁻¹` is never formed. The estimator keeps a unit probe
//!   vector `v` and does one step of inverse iteration per sample,
//!   warm-started from the last sample's vector: two triangular solves give
//!   `x = M_t⁻¹ v`, then `μ_t = ‖x‖` and `v ← x/‖x‖`, and
//!   `ĉ_t = n·tr(M_t)·μ_t` (`tr(M_t) = ‖R_t‖_F²`). For a unit `v`,
//!   `μ_t ≤ λ_max(M_t⁻¹)` always, so `ĉ_t ≤ n²κ₂(M_t)`; while the window
//!   changes slowly the probe converges to the direction of least excitation
//!   geometrically, and then `ĉ_t ≥ tr(M_t)·tr(M_t⁻¹) ≥ κ₂(M_t)`. A held
//!   stretch ends with a re-factorization (the factor was downdated while
//!   nearly singular).
//!
//! - **Filling.** Until `L` samples have arrived the estimate is the
//!   growing-window fit and [`EstimatorFlags::WINDOW_FILLING`] is raised.
//! - **Held.** When `ĉ_t` exceeds the
//!   [condition threshold](WindowRlsBuilder::condition_threshold), or `M_t`
//!   is singular (fewer than `n` independent rows and no prior), `θ̂` keeps its
//!   last fitted value (or `θ₀` before the first fit) and
//!   [`EstimatorFlags::HELD`] and [`EstimatorFlags::POORLY_EXCITED`] are
//!   raised. The window keeps sliding, and the fit resumes as soon as the
//!   window is well conditioned again.
//!
//! **Cost** (callgrind instructions per step, n = 9, L = 200, the
//! `rls_update` bench's data, 2·10⁴ steps from an empty window;
//! `crates/selftune-rls/examples/window_cost.rs`): `Rls::update` 1003; the
//! automatic form 1964 (2.0×: it runs on the covariance form once the window
//! has filled); the covariance form 1899 (1.9×), of which about 20 are the
//! re-factorization schedule amortized (about 68 000 per re-factorization,
//! every `4L`); a held sample 4931 (4.9×); the factor form 5759 (5.7×).
//!
//! The reasoning behind the chosen forms, with the tests that justify them,
//! is in the repository's estimation notes ("Finite-history least squares");
//! this page states the result.
//!
//! ## Reference
//!
//! Dongarra, Bunch, Moler & Stewart, *LINPACK Users' Guide* (SIAM, 1979),
//! ch. 10 (`dchud`, `dchdd`); Golub & Van Loan, *Matrix Computations*, 4th ed.,
//! §6.5.4 (downdating the Cholesky factor); Ljung, *System Identification*,
//! 2nd ed., §11.2 (the RLS update).

mod auto;
mod covariance;
mod factor;
mod triangular;

use alloc::vec;
use alloc::vec::Vec;
use selftune_core::{Covariance, Diagnostics, Estimator, EstimatorFlags, Freeze, Scalar};

use crate::build_checks::{prior_setters, Prior};
use crate::defaults;
use crate::kernel::{self, copy_short, dot, from_f64};
use crate::{BuildError, RlsError};
use auto::AutoForm;
use covariance::CovarianceForm;
use factor::FactorForm;

/// The numerical form a [`WindowRls`] keeps its window in; see the
/// [module docs](crate::window).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum WindowForm {
    /// The default: [`Covariance`](Self::Covariance) while the window's
    /// `ĉ = tr(M)·tr(M⁻¹)` is at or below the
    /// [form switch](WindowRlsBuilder::form_switch) `S`, where its error is
    /// within `√S·κ₂(Φ)·ε` (times its constant), and
    /// [`Factor`](Self::Factor) above it, with hysteresis. The covariance
    /// form's speed on well-conditioned windows, the factor form's
    /// `κ₂(Φ)·ε` accuracy on the others.
    #[default]
    Auto,
    /// `P = M⁻¹` and `θ̂` kept directly: the RLS update at λ = 1 adds the new
    /// sample, the same update at weight −1 removes the leaving one, and the
    /// window is re-factorized from the stored samples on a schedule
    /// (`≈ 4n²` flops per step). Its error is about `κ₂(M)·ε` (`M = ΦᵀΦ`, so
    /// `κ₂(Φ)²·ε`), the normal equations', whatever the window.
    Covariance,
    /// The Cholesky/QR factor `R` of `M` (`RᵀR = M`) kept by Givens
    /// rotations and Saunders' orthogonal downdate (`≈ 8n²` flops and `2n`
    /// square roots per step, about 3× the covariance form's cost). Its
    /// error is about `κ₂(Φ)·ε` (it grows to `κ₂(M)·ε` only in a window
    /// going singular): the choice for badly conditioned regressions.
    Factor,
}

/// The builder of a [`WindowRls`]: infallible setters, one fallible
/// [`build`](Self::build).
#[derive(Debug, Clone)]
pub struct WindowRlsBuilder<T: Scalar = f64> {
    n: usize,
    window_length: usize,
    /// `θ₀` (the window takes no `λ` and no `P₀` from it: its prior
    /// covariance is the regularizing one below).
    initial: Prior<T>,
    prior: Option<Vec<T>>,
    prior_scalar: Option<T>,
    threshold: Option<T>,
    refactor_every: Option<usize>,
    form: WindowForm,
    form_switch: Option<T>,
}

impl<T: Scalar> WindowRlsBuilder<T> {
    fn new(n: usize) -> Self {
        Self {
            n,
            window_length: defaults::WINDOW_LENGTH,
            initial: Prior::new(),
            prior: None,
            prior_scalar: None,
            threshold: None,
            refactor_every: None,
            form: WindowForm::default(),
            form_switch: None,
        }
    }

    /// The numerical form (default [`WindowForm::Auto`]).
    pub fn form(mut self, form: WindowForm) -> Self {
        self.form = form;
        self
    }

    /// The switch `S` of [`WindowForm::Auto`]: the covariance form while
    /// `tr(M)·tr(M⁻¹) ≤ S`, the factor form above (greater than 1; default
    /// [`WINDOW_FORM_SWITCH`](defaults::WINDOW_FORM_SWITCH)). Ignored by the
    /// other forms.
    pub fn form_switch(mut self, threshold: T) -> Self {
        self.form_switch = Some(threshold);
        self
    }

    /// The window length `L` in samples (at least `n + 1`; default
    /// [`WINDOW_LENGTH`](defaults::WINDOW_LENGTH), MATLAB's `WindowLength`).
    pub fn window_length(mut self, samples: usize) -> Self {
        self.window_length = samples;
        self
    }

    prior_setters!(
        initial_parameters: initial,
        "`θ₀` is the mean of the prior if one is set, and the estimate reported before the first fit."
    );

    /// A fixed regularizing prior `P₀ = α·I`: `P₀⁻¹ = I/α` is added to the
    /// window's information matrix at every step (it never leaves the window).
    /// Default: no prior.
    pub fn prior_covariance_scalar(mut self, alpha: T) -> Self {
        self.prior_scalar = Some(alpha);
        self.prior = None;
        self
    }

    /// A fixed regularizing prior `P₀ = diag(p)`, as
    /// [`prior_covariance_scalar`](Self::prior_covariance_scalar).
    pub fn prior_covariance_diagonal(mut self, p: &[T]) -> Self {
        self.prior = Some(p.to_vec());
        self.prior_scalar = None;
        self
    }

    /// The bound on the condition estimate `ĉ` above which the estimate is
    /// held (see the [module docs](crate::window)): `ĉ = tr(M)·tr(M⁻¹)` in the
    /// covariance form, `n·tr(M)·μ` in the factor form (`μ` a warm-started
    /// inverse-iteration estimate of `λ_max(M⁻¹)`, so between `tr(M)·tr(M⁻¹)`
    /// and `n²κ₂(M)` once converged); both lie in `[κ₂(M), n²κ₂(M)]`. Default
    /// `min(`[`WINDOW_CONDITION_LIMIT`](defaults::WINDOW_CONDITION_LIMIT)`,
    /// 1/(`[`WINDOW_ROUNDING_MARGIN`](defaults::WINDOW_ROUNDING_MARGIN)` · ε))`
    /// with `ε` the scalar's machine epsilon: 10¹⁰ in `f64`, about 8.4·10⁴ in
    /// `f32`. The recursive fit's rounding error is about `κ(M)·ε`, so this
    /// keeps it near or below 10⁻⁶ (`f64`) and 10⁻² (`f32`).
    ///
    /// The threshold is numerical: with output noise of size `σ` on a signal
    /// of size `Y` a window without excitation has `κ(M) ≈ (Y/σ)²`, and holding
    /// there needs a threshold below that.
    pub fn condition_threshold(mut self, threshold: T) -> Self {
        self.threshold = Some(threshold);
        self
    }

    /// Re-factorize from the stored window every `samples` samples (at least
    /// 1; `usize::MAX` for never on schedule). Default:
    /// [`WINDOW_REFACTOR_INTERVAL`](defaults::WINDOW_REFACTOR_INTERVAL) window
    /// lengths.
    pub fn refactor_every(mut self, samples: usize) -> Self {
        self.refactor_every = Some(samples);
        self
    }

    /// Validates the configuration and allocates the window (`L × n`).
    ///
    /// # Errors
    ///
    /// [`BuildError::ZeroParameters`] if `n = 0`;
    /// [`BuildError::InvalidWindowLength`] if `L < n + 1`;
    /// [`BuildError::WindowTooLarge`] if `L·n` overflows or cannot be
    /// allocated (checked before allocating);
    /// [`BuildError::LengthMismatch`] / [`BuildError::NonFinite`] for `θ₀`
    /// or the prior; [`BuildError::InvalidOption`] for a prior that is not
    /// positive, a condition threshold or form switch that is not above 1, or
    /// `refactor_every(0)`.
    pub fn build(self) -> Result<WindowRls<T>, BuildError> {
        let n = self.n;
        if n == 0 {
            return Err(BuildError::ZeroParameters);
        }
        let l = self.window_length;
        if l < n + 1 {
            return Err(BuildError::InvalidWindowLength {
                window_length: l,
                minimum: n + 1,
            });
        }
        let too_large = BuildError::WindowTooLarge {
            window_length: l,
            n_parameters: n,
        };
        let cells = l.checked_mul(n).ok_or(too_large.clone())?;
        let theta0 = self.initial.theta0(n)?;
        let prior = self.prior_diagonal()?;
        let (r0, z0) = prior_factor(prior.as_deref(), &theta0)?;
        let (threshold, form_switch, refactor) = self.numerics()?;
        // the ring, allocated with a typed error for a size the memory refuses
        let mut phis = Vec::new();
        phis.try_reserve_exact(cells)
            .map_err(|_| too_large.clone())?;
        phis.resize(cells, T::zero());
        let mut ys = Vec::new();
        ys.try_reserve_exact(l).map_err(|_| too_large)?;
        ys.resize(l, T::zero());
        let prior_inv = match &prior {
            Some(p) => p.iter().map(|&pi| T::one() / pi).collect(),
            None => vec![T::zero(); n],
        };
        let config = WindowConfig {
            window_length: l,
            theta0: theta0.clone(),
            r0,
            z0,
            prior_inv,
            has_prior: prior.is_some(),
            threshold,
            refactor_every: refactor,
            min_pivot: from_f64(defaults::WINDOW_DOWNDATE_PIVOT),
            form_switch,
        };
        let form = match self.form {
            WindowForm::Auto => Form::Auto(AutoForm::new(n)),
            WindowForm::Covariance => Form::Covariance(CovarianceForm::new(n)),
            WindowForm::Factor => Form::Factor(FactorForm::new(n)),
        };
        let mut est = WindowRls {
            theta: theta0,
            ring: Ring {
                n,
                window_length: l,
                phis,
                ys,
                head: 0,
                len: 0,
                since_refactor: 0,
                refactorizations: 0,
            },
            form,
            condition: T::infinity(),
            fit: FitState::Unfitted,
            samples: 0,
            adapting: true,
            diag: Diagnostics::new(),
            config,
        };
        est.reset();
        Ok(est)
    }

    /// The prior covariance's diagonal (the vector, a scalar for every
    /// entry, or none), its length checked.
    fn prior_diagonal(&self) -> Result<Option<Vec<T>>, BuildError> {
        Ok(match (&self.prior, self.prior_scalar) {
            (Some(p), _) => {
                crate::covariance::check_len("prior_covariance_diagonal", self.n, p.len())?;
                Some(p.clone())
            }
            (None, Some(a)) => Some(vec![a; self.n]),
            (None, None) => None,
        })
    }

    /// The condition threshold, the form switch and the refactorization
    /// interval, each validated (a default from [`defaults`] where unset).
    fn numerics(&self) -> Result<(T, T, usize), BuildError> {
        let threshold = match self.threshold {
            Some(c) => c,
            None => {
                let margin = from_f64::<T>(defaults::WINDOW_ROUNDING_MARGIN) * T::epsilon();
                (T::one() / margin).min(from_f64(defaults::WINDOW_CONDITION_LIMIT))
            }
        };
        if threshold.is_nan() || threshold <= T::one() {
            return Err(BuildError::InvalidOption {
                field: "condition_threshold",
                reason: "must be greater than 1",
            });
        }
        let form_switch = self
            .form_switch
            .unwrap_or_else(|| from_f64(defaults::WINDOW_FORM_SWITCH));
        if form_switch.is_nan() || form_switch <= T::one() {
            return Err(BuildError::InvalidOption {
                field: "form_switch",
                reason: "must be greater than 1",
            });
        }
        let refactor = match self.refactor_every {
            Some(0) => {
                return Err(BuildError::InvalidOption {
                    field: "refactor_every",
                    reason: "must be at least 1 sample",
                })
            }
            Some(k) => k,
            None => self
                .window_length
                .saturating_mul(defaults::WINDOW_REFACTOR_INTERVAL),
        };
        Ok((threshold, form_switch, refactor))
    }
}

/// The prior's square-root information `R₀ = diag(1/√pᵢ)` and `z₀ = R₀ θ₀`
/// (zero without a prior).
fn prior_factor<T: Scalar>(
    prior: Option<&[T]>,
    theta0: &[T],
) -> Result<(Vec<T>, Vec<T>), BuildError> {
    let n = theta0.len();
    let mut r0 = vec![T::zero(); n * n];
    let mut z0 = vec![T::zero(); n];
    if let Some(p) = prior {
        for (i, &pi) in p.iter().enumerate() {
            if !pi.is_finite() {
                return Err(BuildError::NonFinite {
                    field: "prior_covariance",
                });
            }
            if pi <= T::zero() {
                return Err(BuildError::InvalidOption {
                    field: "prior_covariance",
                    reason: "must be positive",
                });
            }
            let ri = T::one() / pi.sqrt();
            r0[i * n + i] = ri;
            z0[i] = ri * theta0[i];
        }
    }
    Ok((r0, z0))
}

/// The immutable configuration of a [`WindowRls`].
#[derive(Debug, Clone)]
struct WindowConfig<T> {
    window_length: usize,
    theta0: Vec<T>,
    /// The prior's factor `P₀^{-1/2}` (zero without a prior), column-major.
    r0: Vec<T>,
    /// `P₀^{-1/2} θ₀` (zero without a prior).
    z0: Vec<T>,
    /// `diag(P₀⁻¹)` (zero without a prior).
    prior_inv: Vec<T>,
    has_prior: bool,
    threshold: T,
    refactor_every: usize,
    /// The covariance form refuses a downdate whose pivot `1 − φ_oᵀPφ_o` is
    /// not above this.
    min_pivot: T,
    /// The automatic form's switch `S` on `tr(M)·tr(M⁻¹)`.
    form_switch: T,
}

/// The stored window: a ring buffer of `L` samples, and the re-factorization
/// schedule.
#[derive(Debug, Clone)]
struct Ring<T> {
    n: usize,
    window_length: usize,
    /// The window's regressors, one row of `n` per slot.
    phis: Vec<T>,
    /// The window's outputs.
    ys: Vec<T>,
    /// The slot the next sample goes to (the oldest sample once full).
    head: usize,
    /// The number of samples in the window.
    len: usize,
    /// Samples since the last re-factorization.
    since_refactor: usize,
    /// Re-factorizations since construction or the last reset.
    refactorizations: u64,
}

impl<T: Scalar> Ring<T> {
    fn is_full(&self) -> bool {
        self.len == self.window_length
    }

    /// The sample in the slot the next one goes to: the oldest once the
    /// window is full (stale otherwise).
    fn oldest(&self) -> (&[T], T) {
        let (n, h) = (self.n, self.head);
        (&self.phis[h * n..(h + 1) * n], self.ys[h])
    }

    /// The `i`-th oldest sample (`i < len`).
    fn sample(&self, i: usize) -> (&[T], T) {
        let l = self.window_length;
        let slot = (self.head + l - self.len + i) % l;
        let n = self.n;
        (&self.phis[slot * n..(slot + 1) * n], self.ys[slot])
    }

    /// Stores `(φ, y)` over the oldest sample.
    fn push(&mut self, phi: &[T], y: T) {
        let (n, h) = (self.n, self.head);
        copy_short(&mut self.phis[h * n..(h + 1) * n], phi);
        self.ys[h] = y;
        self.head = if h + 1 == self.window_length {
            0
        } else {
            h + 1
        };
        if self.len < self.window_length {
            self.len += 1;
        }
    }
}

/// What one step of a form did.
#[derive(Debug, Clone, Copy)]
struct Slide<T> {
    /// The condition estimate of the new window.
    condition: T,
    /// Whether the window was re-factorized.
    refactored: bool,
    /// Whether `θ̂` was set to the fit of the new window (otherwise it is
    /// unchanged: held).
    fit: bool,
    /// `‖Δθ̂‖²` of the step (zero when held).
    step_norm2: T,
}

/// The numerical form's state.
// one per estimator, never moved on the hot path: boxing the large variant
// would only add an indirection to every step
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum Form<T> {
    Auto(AutoForm<T>),
    Covariance(CovarianceForm<T>),
    Factor(FactorForm<T>),
}

/// Whether the estimate is fitted: never since the last reset (the window
/// filling, `θ̂ = θ₀`), fitted by the last step, or held after a fit (the
/// last step refused the window; the factor form rebuilds its factor before
/// it trusts the window again).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum FitState {
    /// Not fitted since the last reset (held at `θ₀`).
    Unfitted,
    /// The last step fitted `θ̂`.
    Fitted,
    /// The last step held a `θ̂` fitted before.
    Held,
}

impl FitState {
    /// The state after a step that holds `θ̂`.
    fn held(self) -> Self {
        match self {
            FitState::Unfitted => FitState::Unfitted,
            FitState::Fitted | FitState::Held => FitState::Held,
        }
    }
}

/// Finite-history (sliding-window) least squares; see the
/// [module docs](crate::window) for the maths.
///
/// Build it with [`WindowRls::builder`]; it implements [`Estimator`].
/// `update` allocates nothing (the window is a preallocated `L × n` ring
/// buffer) and rejects a NaN or infinite sample with
/// [`RlsError::NonFiniteSample`], leaving the state untouched.
///
/// # Examples
///
/// The fit forgets an abrupt change after exactly `L` samples:
///
/// ```
/// use selftune_core::{Estimator, EstimatorFlags};
/// use selftune_rls::WindowRls;
///
/// let mut est = WindowRls::builder(2).window_length(20).build()?;
/// for t in 0..60 {
///     let phi = [1.0, (t as f64 * 0.7).sin()];
///     let theta = if t < 30 { [3.0, -2.0] } else { [1.0, 0.5] };
///     est.update(&phi, theta[0] * phi[0] + theta[1] * phi[1])?;
///     if t == 0 {
///         // one sample, two parameters: nothing to fit yet
///         assert!(est.diagnostics().flags.contains(EstimatorFlags::HELD));
///     }
/// }
/// let theta = est.parameters();
/// assert!((theta[0] - 1.0).abs() < 1e-12 && (theta[1] - 0.5).abs() < 1e-12);
/// assert!(est.diagnostics().flags.is_empty());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct WindowRls<T: Scalar = f64> {
    config: WindowConfig<T>,
    theta: Vec<T>,
    ring: Ring<T>,
    form: Form<T>,
    condition: T,
    /// Whether the last step held `θ̂`, and whether it was fitted since the
    /// last reset.
    fit: FitState,
    samples: u64,
    adapting: bool,
    diag: Diagnostics<T>,
}

impl<T: Scalar> WindowRls<T> {
    /// A builder for an estimator of `n` parameters; see [`WindowRlsBuilder`].
    pub fn builder(n: usize) -> WindowRlsBuilder<T> {
        WindowRlsBuilder::new(n)
    }

    /// The window length `L`.
    pub fn window_length(&self) -> usize {
        self.config.window_length
    }

    /// The number of samples in the window (`L` once it is full).
    pub fn window_fill(&self) -> usize {
        self.ring.len
    }

    /// The numerical form chosen at build time.
    pub fn form(&self) -> WindowForm {
        match self.form {
            Form::Auto(_) => WindowForm::Auto,
            Form::Covariance(_) => WindowForm::Covariance,
            Form::Factor(_) => WindowForm::Factor,
        }
    }

    /// The form the last step ran on: [`WindowForm::Covariance`] or
    /// [`WindowForm::Factor`] (for [`WindowForm::Auto`], the one in use).
    pub fn active_form(&self) -> WindowForm {
        match &self.form {
            Form::Auto(a) if a.on_factor => WindowForm::Factor,
            Form::Auto(_) | Form::Covariance(_) => WindowForm::Covariance,
            Form::Factor(_) => WindowForm::Factor,
        }
    }

    /// How many times [`WindowForm::Auto`] handed over between the forms
    /// since construction or the last reset (zero for the other forms).
    pub fn form_switches(&self) -> u64 {
        match &self.form {
            Form::Auto(a) => a.switches,
            _ => 0,
        }
    }

    /// The condition threshold in force.
    pub fn condition_threshold(&self) -> T {
        self.config.threshold
    }

    /// The condition estimate `ĉ` of the current window (infinite if `M` is
    /// singular): `tr(M)·tr(M⁻¹)` in the covariance form, `n·tr(M)·μ` in the
    /// factor form; both lie between `κ₂(M)` and `n²κ₂(M)`. See the
    /// [module docs](crate::window).
    pub fn condition_bound(&self) -> T {
        self.condition
    }

    /// Whether the last step held the estimate.
    pub fn is_held(&self) -> bool {
        self.fit != FitState::Fitted
    }

    /// How many times the window was re-factorized from the stored samples
    /// since construction or the last reset (on schedule, after a refused
    /// downdate, and around held stretches).
    pub fn refactorizations(&self) -> u64 {
        self.ring.refactorizations
    }

    /// The `i`-th oldest sample of the window (`i < window_fill()`).
    ///
    /// # Panics
    ///
    /// If `i ≥ window_fill()`.
    pub fn window_sample(&self, i: usize) -> (&[T], T) {
        assert!(i < self.ring.len, "window sample {i} of {}", self.ring.len);
        self.ring.sample(i)
    }
}

impl<T: Scalar> Estimator<T> for WindowRls<T> {
    type Error = RlsError;

    /// Adds the sample, removes the one leaving the window, and refits (or
    /// holds); see the [module docs](crate::window).
    ///
    /// # Errors
    ///
    /// [`RlsError::DimensionMismatch`] or [`RlsError::NonFiniteSample`]; the
    /// state is then unchanged. A finite sample is always accepted (a refused
    /// downdate falls back to a re-factorization).
    fn update(&mut self, phi: &[T], y: T) -> Result<T, RlsError> {
        let eps = match kernel::begin_step(&self.theta, phi, y, self.adapting, &mut self.diag)? {
            kernel::Begin::Frozen(eps) => return Ok(eps),
            kernel::Begin::Adapt(eps) => eps,
        };
        let slide = match &mut self.form {
            Form::Auto(a) => a.step(
                &self.config,
                &mut self.ring,
                &mut self.theta,
                phi,
                y,
                eps,
                self.fit,
            ),
            Form::Covariance(c) => {
                c.step(&self.config, &mut self.ring, &mut self.theta, phi, y, eps)
            }
            Form::Factor(f) => f.step(
                &self.config,
                &mut self.ring,
                &mut self.theta,
                phi,
                y,
                self.fit,
            ),
        };
        self.condition = slide.condition;
        let mut flags = EstimatorFlags::NONE;
        if !self.ring.is_full() {
            flags.insert(EstimatorFlags::WINDOW_FILLING);
        }
        let mut step_norm2 = T::zero();
        if slide.fit {
            self.fit = FitState::Fitted;
            step_norm2 = slide.step_norm2;
        } else {
            self.fit = self.fit.held();
            flags.insert(EstimatorFlags::HELD | EstimatorFlags::POORLY_EXCITED);
        }
        if slide.refactored {
            flags.insert(EstimatorFlags::RESET);
        }
        self.samples += 1;
        let d = &mut self.diag;
        d.samples = self.samples;
        d.a_priori_error = eps;
        d.a_posteriori_error = y - dot(&self.theta, phi);
        d.delta_theta_norm = step_norm2.sqrt();
        // not every form keeps M⁻¹; `covariance` forms it on demand
        d.trace_p = None;
        d.excitation = None;
        d.forgetting_factor = None;
        d.flags = flags;
        Ok(eps)
    }

    fn parameters(&self) -> &[T] {
        &self.theta
    }

    /// Empties the window and restores `θ₀` and the prior.
    fn reset(&mut self) {
        self.theta.copy_from_slice(&self.config.theta0);
        self.ring.head = 0;
        self.ring.len = 0;
        self.samples = 0;
        self.condition = match &mut self.form {
            Form::Auto(a) => a.reset(&self.config, &self.ring),
            Form::Covariance(c) => c.reset(&self.config, &self.ring),
            Form::Factor(f) => f.reset(&self.config),
        };
        self.ring.since_refactor = 0;
        self.ring.refactorizations = 0;
        self.fit = FitState::Unfitted;
        self.diag = Diagnostics::new();
    }

    fn diagnostics(&self) -> Diagnostics<T> {
        self.diag
    }
}

impl<T: Scalar> Covariance<T> for WindowRls<T> {
    /// `M⁻¹` of the current window (the unscaled covariance: multiply by the
    /// noise variance for the parameter covariance), row-major: the kept `P`
    /// in the covariance form while the fit runs, otherwise formed from the
    /// factor of `M` on demand (`O(n³)`, no allocation). Filled with `+∞`
    /// while `M` is singular.
    ///
    /// # Panics
    ///
    /// If `out.len() != n²`.
    fn covariance(&self, out: &mut [T]) {
        let n = self.theta.len();
        assert_eq!(out.len(), n * n, "covariance output must hold n² values");
        if !self.condition.is_finite() {
            out.fill(T::infinity());
            return;
        }
        match &self.form {
            Form::Auto(a) if a.on_factor => {
                triangular::inverse_gram(n, &a.factor.r, out);
            }
            Form::Auto(AutoForm { cov: c, .. }) | Form::Covariance(c) => {
                if !c.covariance(out) {
                    out.fill(T::infinity());
                }
            }
            Form::Factor(f) => {
                triangular::inverse_gram(n, &f.r, out);
            }
        }
    }
}

impl<T: Scalar> Freeze<T> for WindowRls<T> {
    /// A frozen window estimator stores nothing: the window does not slide.
    fn set_adaptation(&mut self, enabled: bool) {
        self.adapting = enabled;
    }

    fn adaptation_enabled(&self) -> bool {
        self.adapting
    }
}
