//! Recursive least squares with forgetting, and its guarded variants.
//!
//! With `g = P_{t−1} φ_t`, `r = φ_tᵀ g` and `s = λ + r`:
//!
//! ```text
//! ε_t = y_t − φ_tᵀ θ̂_{t−1}          a-priori error
//! K_t = g / s                        gain
//! θ̂_t = θ̂_{t−1} + K_t ε_t
//! P_t = (P_{t−1} − g gᵀ / s) / λ
//! ```
//!
//! which minimizes `Σ λ^{t−k} e_k² + λ^t (θ − θ₀)ᵀ P₀⁻¹ (θ − θ₀)` exactly
//! (Ljung, *System Identification*, 2nd ed., §11.2; Åström & Wittenmark,
//! *Adaptive Control*, 2nd ed., §2.2). The options of [`RlsBuilder`](crate::RlsBuilder) change
//! how `P` is updated: [`CovarianceUpdate`], [`Forgetting::Directional`],
//! a [`Guard`], a [`CovarianceReset`], a dead zone and a
//! [projection](crate::projection) of `θ̂` onto a prior set.

use alloc::vec;
use alloc::vec::Vec;
use faer::Mat;
use selftune_core::{Covariance, Diagnostics, Estimator, EstimatorFlags, Freeze, Scalar};

use crate::build_checks::fresh_diagnostics;
use crate::covariance;
use crate::kernel::{self, dot, mat_vec, sym_rank1, trace};
use crate::matrix::MatrixView;
use crate::options::{CovarianceReset, CovarianceUpdate, Forgetting, Guard};
use crate::projection::ParameterSet;
use crate::RlsError;

/// The immutable configuration of an [`Rls`].
#[derive(Debug, Clone)]
pub(crate) struct RlsConfig<T> {
    pub(crate) lambda: T,
    pub(crate) theta0: Vec<T>,
    pub(crate) p0: Mat<T>,
    pub(crate) update: CovarianceUpdate,
    pub(crate) forgetting: Forgetting,
    pub(crate) guard: Guard<T>,
    pub(crate) reset: CovarianceReset<T>,
    pub(crate) dead_zone: T,
    pub(crate) excitation_threshold: T,
    pub(crate) projection: Option<ParameterSet<T>>,
}

/// Recursive least squares with forgetting.
///
/// Build it with [`Rls::builder`]; it implements [`Estimator`]. `update`
/// allocates nothing, keeps `P` exactly symmetric, and rejects a NaN or
/// infinite sample with [`RlsError::NonFiniteSample`] leaving the state
/// untouched.
///
/// # Examples
///
/// Identify `y = 2 u_{t−1} − 0.5 y_{t−1}` from noise-free data:
///
/// ```
/// use selftune_core::Estimator;
/// use selftune_rls::Rls;
///
/// let mut est = Rls::builder(2).forgetting_factor(0.99).build()?;
/// let (mut y, mut u) = (0.0_f64, 1.0_f64);
/// for t in 0..200 {
///     let phi = [-y, u];
///     let y_next = 0.5 * y + 2.0 * u; // a1 = −0.5, b0 = 2
///     est.update(&phi, y_next)?;
///     y = y_next;
///     u = if (t * 7) % 5 < 2 { 1.0 } else { -1.0 };
/// }
/// let theta = est.parameters();
/// // the prior P₀ = 10⁴·I biases the estimate by about 1/(10⁴·N)
/// assert!((theta[0] + 0.5).abs() < 1e-4 && (theta[1] - 2.0).abs() < 1e-4);
/// assert!(est.update(&[f64::NAN, 0.0], 1.0).is_err());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Rls<T: Scalar = f64> {
    config: RlsConfig<T>,
    theta: Vec<T>,
    p: Mat<T>,
    /// Scratch: `P φ`.
    g: Vec<T>,
    /// Scratch: the gain `K`.
    k: Vec<T>,
    /// Scratch: Joseph's second correction.
    h: Vec<T>,
    /// Scratch: θ̂ before a projected step (empty without a projection).
    prev: Vec<T>,
    /// Scratch: `√w φ` of a weighted update.
    weighted: Vec<T>,
    /// Scratch: the regressor of the last fused step's a-posteriori error
    /// (`φ`, or RML's `φ` beside its filtered `ψ`), kept for [`Deferred`].
    post: Vec<T>,
    samples: u64,
    adapting: bool,
    /// The diagnostics; after a fused step, all but the fields [`Deferred`]
    /// names.
    diag: Diagnostics<T>,
    /// Whether part of `diag` is still to be computed.
    deferred: Deferred<T>,
    /// Which step the options allow: the fused kernel or the general one.
    path: StepPath,
}

/// The diagnostics a fused step leaves to be computed when they are read.
///
/// [`kernel::plain_step`] updates `θ̂`, `P` and the gain `K` (and sums
/// `trace P` in its pass over `P`); the a-posteriori error `y − φᵀθ̂_t`
/// and `‖Δθ̂‖ = √Σ (Kᵢ ε)²` are computed from that state (and the saved
/// `φ` and `y`) by [`Rls::diagnostics`], with the expressions, in the order, the
/// step used to evaluate them every sample — so the values are the same bit
/// for bit, and a loop that never reads them (the self-tuning regulator
/// reads only the flags) does not pay for them. Anything that writes `θ̂`,
/// `P`, `K` or the diagnostics first makes them [`Deferred::None`]
/// ([`Rls::settle`]).
#[derive(Debug, Clone, Copy)]
enum Deferred<T> {
    /// `diag` is complete.
    None,
    /// `diag` lacks the a-posteriori error (of the target `y` on the saved
    /// regressor) and `‖Δθ̂‖` of the last fused step.
    Fused {
        /// The step's target.
        y: T,
    },
}

/// The step an [`Rls`] takes, fixed by its options at construction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum StepPath {
    /// Exponential forgetting, standard update, no guard, no reset and no
    /// projection: one fused kernel ([`kernel::plain_step`]).
    Fused,
    /// Any other option: the gain, the covariance form, the guard and the
    /// projection in turn.
    General,
}

impl<T: Scalar> Rls<T> {
    pub(crate) fn from_parts(config: RlsConfig<T>, theta: Vec<T>, p: Mat<T>) -> Self {
        let n = theta.len();
        let diag = fresh_diagnostics(&p, Some(config.lambda));
        let path = if matches!(config.forgetting, Forgetting::Exponential)
            && matches!(config.update, CovarianceUpdate::Standard)
            && matches!(config.guard, Guard::None)
            && matches!(config.reset, CovarianceReset::Never)
            && config.projection.is_none()
        {
            StepPath::Fused
        } else {
            StepPath::General
        };
        let prev = vec![T::zero(); if config.projection.is_some() { n } else { 0 }];
        Self {
            path,
            config,
            theta,
            p,
            g: vec![T::zero(); n],
            k: vec![T::zero(); n],
            h: vec![T::zero(); n],
            prev,
            weighted: vec![T::zero(); n],
            post: vec![T::zero(); n],
            samples: 0,
            adapting: true,
            diag,
            deferred: Deferred::None,
        }
    }

    /// θ̂ for writing: the ARMAX estimators project `Ĉ` into the stability
    /// region in place (the covariance is left as it is).
    pub(crate) fn parameters_mut(&mut self) -> &mut [T] {
        self.settle();
        &mut self.theta
    }

    /// The diagnostics of the last step with the deferred part computed
    /// (see [`Deferred`]).
    #[inline]
    fn complete_diagnostics(&self) -> Diagnostics<T> {
        let mut d = self.diag;
        if let Deferred::Fused { y } = self.deferred {
            // as the fused kernel used to: Δθᵢ = Kᵢ ε, Σ (Δθᵢ)² and φᵀθ̂_t
            // from zero, left to right (slice zips and arithmetic only, so
            // that an inlined call whose caller reads other fields is
            // removed whole)
            let eps = d.a_priori_error;
            let mut step_norm2 = T::zero();
            let mut fit = T::zero();
            for ((&t, &k), &x) in self.theta.iter().zip(&self.k).zip(&self.post) {
                let dt = k * eps;
                step_norm2 = step_norm2 + dt * dt;
                fit = fit + t * x;
            }
            d.a_posteriori_error = y - fit;
            d.delta_theta_norm = step_norm2.sqrt();
        }
        d
    }

    /// Computes the deferred diagnostics into `diag` (before anything
    /// changes the state they are computed from).
    #[inline]
    fn settle(&mut self) {
        if matches!(self.deferred, Deferred::Fused { .. }) {
            self.diag = self.complete_diagnostics();
            self.deferred = Deferred::None;
        }
    }

    /// The configured forgetting factor `λ`.
    pub fn forgetting_factor(&self) -> T {
        self.config.lambda
    }

    /// The covariance update form.
    pub fn covariance_update(&self) -> CovarianceUpdate {
        self.config.update
    }

    /// Exponential or directional forgetting.
    pub fn forgetting(&self) -> Forgetting {
        self.config.forgetting
    }

    /// The anti-windup guard.
    pub fn guard(&self) -> Guard<T> {
        self.config.guard
    }

    /// The covariance `P`, a read-only view (exactly symmetric).
    pub fn covariance_matrix(&self) -> MatrixView<'_, T> {
        MatrixView::new(&self.p)
    }

    /// The eigenvalues of `P`, nondecreasing, by faer's symmetric eigensolver
    /// (computed in `f64`; allocates, not for the per-step path).
    ///
    /// # Errors
    ///
    /// [`RlsError::NumericalFailure`] if the eigensolver does not converge.
    pub fn covariance_eigenvalues(&self) -> Result<Vec<f64>, RlsError> {
        covariance::eigenvalues(&self.p)
    }

    /// `cond(P) = λ_max/λ_min` (infinite if `P` is singular), by faer.
    ///
    /// # Errors
    ///
    /// As [`covariance_eigenvalues`](Self::covariance_eigenvalues).
    pub fn covariance_condition_number(&self) -> Result<f64, RlsError> {
        let ev = self.covariance_eigenvalues()?;
        let (lo, hi) = (ev[0], ev[ev.len() - 1]);
        Ok(if lo > 0.0 { hi / lo } else { f64::INFINITY })
    }

    /// The forgetting factor to use this step with exponential forgetting: `λ`,
    /// raised toward 1 by a bound guard that would otherwise be exceeded.
    fn effective_lambda(&self, r: T) -> T {
        let lambda = self.config.lambda;
        let s = lambda + r;
        match self.config.guard {
            Guard::TraceBound { max_trace } => {
                // trace after the update = (tr P − ‖g‖²/s)/λ
                let shrunk = trace(&self.p) - dot(&self.g, &self.g) / s;
                (shrunk / max_trace).max(lambda).min(T::one())
            }
            Guard::DiagonalBounds { max, .. } => {
                let mut worst = T::zero();
                for (i, &gi) in self.g.iter().enumerate() {
                    worst = worst.max(self.p.col_as_slice(i)[i] - gi * gi / s);
                }
                (worst / max).max(lambda).min(T::one())
            }
            _ => lambda,
        }
    }

    /// The exponential-forgetting covariance update with gain `K = g/s`.
    fn update_covariance(&mut self, phi: &[T], s: T, lambda: T) {
        let inv_s = T::one() / s;
        let inv_l = T::one() / lambda;
        for (k, &g) in self.k.iter_mut().zip(&self.g) {
            *k = g * inv_s;
        }
        match self.config.update {
            CovarianceUpdate::Standard => sym_rank1(&mut self.p, &self.g, inv_s, inv_l),
            CovarianceUpdate::Symmetrized => {
                // textbook P − K (φᵀP) on every element, then (P + Pᵀ)/2
                for (j, &gj) in self.g.iter().enumerate() {
                    let col = self.p.col_as_slice_mut(j);
                    for (pij, &ki) in col.iter_mut().zip(&self.k) {
                        *pij = (*pij - ki * gj) * inv_l;
                    }
                }
                kernel::symmetrize(&mut self.p);
            }
            CovarianceUpdate::Joseph => {
                // A = (I − Kφᵀ) P = P − K gᵀ
                for (j, &gj) in self.g.iter().enumerate() {
                    let col = self.p.col_as_slice_mut(j);
                    for (pij, &ki) in col.iter_mut().zip(&self.k) {
                        *pij = *pij - ki * gj;
                    }
                }
                // A (I − Kφᵀ)ᵀ + λ K Kᵀ = A − (Aφ) Kᵀ + λ K Kᵀ, with Aφ from the rounded A
                mat_vec(&self.p, phi, &mut self.h);
                for (j, &kj) in self.k.iter().enumerate() {
                    let col = self.p.col_as_slice_mut(j);
                    for ((pij, &hi), &ki) in col.iter_mut().zip(&self.h).zip(&self.k) {
                        *pij = (*pij - hi * kj + lambda * ki * kj) * inv_l;
                    }
                }
                kernel::symmetrize(&mut self.p);
            }
        }
    }

    /// Applies the post-update part of a guard; returns whether it acted.
    fn apply_guard(&mut self) -> bool {
        match self.config.guard {
            Guard::None => false,
            Guard::ConstantTrace { trace: c } => {
                let t = trace(&self.p);
                let f = c / t;
                kernel::scale(&mut self.p, f);
                (f - T::one()).abs() > T::epsilon().sqrt()
            }
            Guard::TraceBound { max_trace } => {
                let t = trace(&self.p);
                if t > max_trace {
                    kernel::scale(&mut self.p, max_trace / t);
                    true
                } else {
                    false
                }
            }
            Guard::DiagonalBounds { min, max } => {
                let n = self.p.ncols();
                let mut acted = false;
                // congruence P ← D P D, D_ii = sqrt(max/P_ii) where P_ii > max
                for i in 0..n {
                    let pii = self.p.col_as_slice(i)[i];
                    self.h[i] = if pii > max {
                        acted = true;
                        (max / pii).sqrt()
                    } else {
                        T::one()
                    };
                }
                if acted {
                    for j in 0..n {
                        let dj = self.h[j];
                        let col = self.p.col_as_slice_mut(j);
                        for (pij, &di) in col.iter_mut().zip(&self.h) {
                            *pij = *pij * (di * dj);
                        }
                    }
                    for i in 0..n {
                        let v = &mut self.p.col_as_slice_mut(i)[i];
                        if *v > max {
                            *v = max;
                        }
                    }
                }
                for i in 0..n {
                    let v = &mut self.p.col_as_slice_mut(i)[i];
                    if *v < min {
                        *v = min;
                        acted = true;
                    }
                }
                acted
            }
        }
    }

    /// Resets `P` to `P₀` if the reset rule fires; returns whether it did.
    fn apply_reset(&mut self) -> bool {
        let fire = match self.config.reset {
            CovarianceReset::Never => false,
            CovarianceReset::Every { samples } => self.samples % samples == 0,
            CovarianceReset::WhenTraceBelow { min_trace } => trace(&self.p) < min_trace,
        };
        if fire {
            for j in 0..self.p.ncols() {
                self.p
                    .col_as_slice_mut(j)
                    .copy_from_slice(self.config.p0.col_as_slice(j));
            }
        }
        fire
    }

    /// θ̂'s gain of the last adapting step (`θ̂_t − θ̂_{t−1} = K ε_t`).
    pub(crate) fn gain(&self) -> &[T] {
        &self.k
    }

    /// The diagnostics for writing: an ARMAX estimator flags its projection.
    pub(crate) fn diagnostics_mut(&mut self) -> &mut Diagnostics<T> {
        self.settle();
        &mut self.diag
    }

    /// One step on a sample the caller has checked ([`kernel::check_sample`]
    /// on `phi` and `y`) with the a-priori error `eps` it has computed
    /// (`y − φᵀθ̂`); the a-posteriori error in the diagnostics is
    /// `y − post_phiᵀθ̂_t` (`post_phi = phi` for RLS itself; RML steps on the
    /// filtered `ψ` with `φ`'s error; the fused path defers it, see
    /// [`Deferred`]). Returns whether `θ̂` moved (`false` when frozen or in
    /// the dead zone).
    ///
    /// # Errors
    ///
    /// [`RlsError::NumericalFailure`] if `φᵀPφ` is negative or not finite;
    /// the state is then unchanged.
    #[inline(always)]
    pub(crate) fn step_checked(
        &mut self,
        phi: &[T],
        eps: T,
        post_phi: &[T],
        y: T,
    ) -> Result<bool, RlsError> {
        let mut flags = EstimatorFlags::NONE;
        if !self.adapting
            || (self.config.dead_zone > T::zero() && eps.abs() <= self.config.dead_zone)
        {
            flags |= if self.adapting {
                EstimatorFlags::DEAD_ZONE
            } else {
                EstimatorFlags::FROZEN
            };
            // (settled first: the fields a deferred computation fills are
            // written here; `trace P` and the counts stay the last step's)
            self.settle();
            let d = &mut self.diag;
            d.a_priori_error = eps;
            d.a_posteriori_error = eps;
            d.delta_theta_norm = T::zero();
            d.excitation = None;
            d.flags = flags;
            return Ok(false);
        }

        if self.path == StepPath::Fused {
            let lambda = self.config.lambda;
            let Some((r, tr)) = kernel::plain_step(
                &mut self.p,
                &mut self.theta,
                phi,
                eps,
                lambda,
                &mut self.g,
                &mut self.k,
                Some((post_phi, &mut self.post)),
            ) else {
                return Err(RlsError::NumericalFailure {
                    reason: "phi'P phi is negative or not finite",
                });
            };
            if r < self.config.excitation_threshold {
                flags |= EstimatorFlags::POORLY_EXCITED;
            }
            self.samples += 1;
            // every field but the deferred ones (see `Deferred`)
            let d = &mut self.diag;
            d.samples = self.samples;
            d.a_priori_error = eps;
            d.trace_p = Some(tr);
            d.excitation = Some(r);
            d.forgetting_factor = Some(lambda);
            d.flags = flags;
            self.deferred = Deferred::Fused { y };
            return Ok(true);
        }

        self.general_step(phi, eps, post_phi, y, flags)
    }

    /// The step of any options but the fused kernel's: the gain, the
    /// covariance by the configured form and forgetting, `θ̂` (projected if a
    /// set is configured), the guard and the reset, then the diagnostics.
    ///
    /// # Errors
    ///
    /// As [`step_checked`](Self::step_checked).
    #[inline]
    fn general_step(
        &mut self,
        phi: &[T],
        eps: T,
        post_phi: &[T],
        y: T,
        mut flags: EstimatorFlags,
    ) -> Result<bool, RlsError> {
        mat_vec(&self.p, phi, &mut self.g);
        let r = dot(phi, &self.g);
        if !r.is_finite() || r < T::zero() {
            return Err(RlsError::NumericalFailure {
                reason: "phi'P phi is negative or not finite",
            });
        }
        if r < self.config.excitation_threshold {
            flags |= EstimatorFlags::POORLY_EXCITED;
        }

        let lambda_used = match self.config.forgetting {
            Forgetting::Exponential => {
                let lambda = self.effective_lambda(r);
                if lambda > self.config.lambda {
                    flags |= EstimatorFlags::GUARD_ACTIVE;
                }
                self.update_covariance(phi, lambda + r, lambda);
                lambda
            }
            Forgetting::Directional => {
                self.directional_update(r);
                self.config.lambda
            }
        };

        let mut step_norm2 = T::zero();
        if self.prev.is_empty() {
            for (t, &k) in self.theta.iter_mut().zip(&self.k) {
                let d = k * eps;
                *t = *t + d;
                step_norm2 = step_norm2 + d * d;
            }
        } else {
            step_norm2 = self.projected_step(eps, &mut flags);
        }
        self.samples += 1;
        if self.apply_guard() {
            flags |= EstimatorFlags::GUARD_ACTIVE;
        }
        if self.apply_reset() {
            flags |= EstimatorFlags::RESET;
        }
        let st = kernel::PlainStep {
            r,
            step_norm2,
            a_posteriori: y - dot(&self.theta, post_phi),
            trace: trace(&self.p),
        };
        self.record_step(eps, st, lambda_used, flags);
        Ok(true)
    }

    /// `θ̂ ← Π(θ̂ + K ε)` onto the projection set; returns `‖Δθ̂‖²` of the
    /// projected step and raises `PROJECTED` if the projection moved `θ̂`.
    fn projected_step(&mut self, eps: T, flags: &mut EstimatorFlags) -> T {
        self.prev.copy_from_slice(&self.theta);
        for (t, &k) in self.theta.iter_mut().zip(&self.k) {
            *t = *t + k * eps;
        }
        if let Some(set) = &self.config.projection {
            if set.project(&mut self.theta) {
                *flags |= EstimatorFlags::PROJECTED;
            }
        }
        self.theta
            .iter()
            .zip(&self.prev)
            .fold(T::zero(), |s, (&t, &p)| s + (t - p) * (t - p))
    }

    /// The projection onto a prior set, if any.
    pub fn projection(&self) -> Option<&ParameterSet<T>> {
        self.config.projection.as_ref()
    }

    /// The diagnostics of an update that adapted.
    #[inline]
    fn record_step(&mut self, eps: T, st: kernel::PlainStep<T>, lambda: T, flags: EstimatorFlags) {
        self.deferred = Deferred::None;
        let d = &mut self.diag;
        d.samples = self.samples;
        d.a_priori_error = eps;
        d.a_posteriori_error = st.a_posteriori;
        d.trace_p = Some(st.trace);
        d.delta_theta_norm = st.step_norm2.sqrt();
        d.excitation = Some(st.r);
        d.forgetting_factor = Some(lambda);
        d.flags = flags;
    }

    /// Kulhavý's directional forgetting: `P⁻¹ ← P⁻¹ + β φφᵀ`,
    /// `β = λ − (1 − λ)/r`, so `P ← P − g gᵀ β/(1 + β r)`; gain `K = g/(1 + r)`.
    fn directional_update(&mut self, r: T) {
        let lambda = self.config.lambda;
        let one = T::one();
        let inv = one / (one + r);
        for (k, &g) in self.k.iter_mut().zip(&self.g) {
            *k = g * inv;
        }
        // Below this r forgetting along φ is skipped: the direction carries no
        // information worth discounting, and 1/r would amplify rounding.
        let c = if r > T::epsilon() * (one + trace(&self.p)) {
            let beta = lambda - (one - lambda) / r;
            // β/(1 + βr) with 1 + βr = λ(1 + r) > 0
            beta / (lambda * (one + r))
        } else {
            inv
        };
        sym_rank1(&mut self.p, &self.g, c, one);
    }
}

impl<T: Scalar> Estimator<T> for Rls<T> {
    type Error = RlsError;

    /// One RLS step; see the [module docs](crate::rls).
    ///
    /// # Errors
    ///
    /// [`RlsError::DimensionMismatch`], [`RlsError::NonFiniteSample`], or
    /// [`RlsError::NumericalFailure`] if `φᵀPφ` is negative or not finite; in
    /// every case the state is unchanged.
    fn update(&mut self, phi: &[T], y: T) -> Result<T, RlsError> {
        let eps = crate::sample::a_priori_error(&self.theta, phi, y)?;
        self.step_checked(phi, eps, phi, y)?;
        Ok(eps)
    }

    fn parameters(&self) -> &[T] {
        &self.theta
    }

    fn reset(&mut self) {
        self.theta.copy_from_slice(&self.config.theta0);
        for j in 0..self.p.ncols() {
            self.p
                .col_as_slice_mut(j)
                .copy_from_slice(self.config.p0.col_as_slice(j));
        }
        self.samples = 0;
        self.diag = fresh_diagnostics(&self.p, Some(self.config.lambda));
        self.deferred = Deferred::None;
    }

    /// The diagnostics of the last update. After a step of the fused path
    /// (exponential forgetting, standard update, no guard, reset or
    /// projection) the a-posteriori error and `‖Δθ̂‖` are computed here, on
    /// demand, from the state the step left (the same
    /// values bit for bit as when the step computed them; a caller that
    /// reads only some fields of an inlined call does not pay for the rest).
    #[inline]
    fn diagnostics(&self) -> Diagnostics<T> {
        self.complete_diagnostics()
    }

    /// The exact weighted update: `φ` and `y` scaled by `√w`, the
    /// criterion `Σ λ^{t−k} w_k ε_k²`; `w = 0` changes nothing. The
    /// returned error and the diagnostics' errors are unweighted.
    ///
    /// # Errors
    ///
    /// As [`update`](Estimator::update).
    fn update_weighted(&mut self, phi: &[T], y: T, weight: T) -> Result<T, RlsError> {
        use crate::kernel::{skip_step, unscale, weight_sample, Weighted};
        let mut buf = core::mem::take(&mut self.weighted);
        let out = match weight_sample(self.theta.len(), phi, y, weight, &mut buf) {
            Err(e) => Err(e),
            Ok(Weighted::Plain) => self.update(phi, y),
            Ok(Weighted::Skip) => {
                // (settled first, as a frozen step: the skip writes the
                // deferred fields; `trace P` stays the last step's)
                self.settle();
                Ok(skip_step(&self.theta, phi, y, &mut self.diag))
            }
            Ok(Weighted::Scaled(s)) => self.update(&buf, s * y).map(|e| {
                unscale(self.diagnostics_mut(), s);
                e / s
            }),
        };
        self.weighted = buf;
        out
    }

    fn weighting(&self) -> selftune_core::Weighting {
        selftune_core::Weighting::Exact
    }
}

impl<T: Scalar> Covariance<T> for Rls<T> {
    /// # Panics
    ///
    /// If `out.len() != n²`.
    fn covariance(&self, out: &mut [T]) {
        let n = self.theta.len();
        assert_eq!(out.len(), n * n, "covariance output must hold n² values");
        kernel::copy_row_major(&self.p, out);
    }
}

impl<T: Scalar> Freeze<T> for Rls<T> {
    fn set_adaptation(&mut self, enabled: bool) {
        self.adapting = enabled;
    }

    fn adaptation_enabled(&self) -> bool {
        self.adapting
    }
}

/// The configured `λ`, changeable between updates (a guard's variable
/// forgetting keeps it as its floor; directional forgetting uses it as its
/// `λ`). [`reset`](Estimator::reset) keeps it.
impl<T: Scalar> selftune_core::Forgetting<T> for Rls<T> {
    fn forgetting_factor(&self) -> T {
        self.config.lambda
    }

    /// # Errors
    ///
    /// [`RlsError::InvalidForgettingFactor`] outside `(0, 1]`.
    fn set_forgetting_factor(&mut self, lambda: T) -> Result<(), RlsError> {
        RlsError::check_forgetting(lambda)?;
        self.config.lambda = lambda;
        Ok(())
    }
}
