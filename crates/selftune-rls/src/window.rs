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
//! The estimator keeps the upper-triangular factor `R_t` (`R_tᵀ R_t = M_t`)
//! and `z_t = R_t⁻ᵀ (Φ_tᵀ Y_t + P₀⁻¹θ₀)`, so `θ̂_t = R_t⁻¹ z_t`. Each step
//! - adds the new row `(φ_t, y_t)` by `n` Givens rotations (LINPACK `dchud`);
//! - removes the row leaving the window by Saunders' orthogonal downdate
//!   (LINPACK `dchdd`): solve `R_tᵀ a = φ_old`, then `n` rotations that zero
//!   `a` against `√(1 − ‖a‖²)`. It fails exactly when `‖a‖ ≥ 1`, i.e. when the
//!   downdated matrix is not positive definite in floating point;
//! - estimates the condition of `M_t` in `O(n²)` (below), and back-substitutes
//!   `θ̂_t` unless the estimate is held.
//!
//! **The condition estimate.** `R_t⁻¹` is never formed. The estimator keeps a
//! unit probe vector `v` and does one step of inverse iteration per sample,
//! warm-started from the last sample's vector: two triangular solves give
//! `x = M_t⁻¹ v` (`O(n²)`), then `μ_t = ‖x‖` and `v ← x/‖x‖`. For a unit `v`,
//! `μ_t ≤ λ_max(M_t⁻¹)` always, and while the window changes slowly the probe
//! converges to the direction of least excitation, so `μ_t → λ_max(M_t⁻¹)`
//! geometrically (ratio `λ₂/λ₁` of `M_t⁻¹` per sample; fast exactly when the
//! window goes ill-conditioned, where the gap is large). The test quantity is
//!
//! ```text
//! ĉ_t = n · tr(M_t) · μ_t,      tr(M_t) = ‖R_t‖_F²,
//! ```
//!
//! which once `μ_t` has converged lies between `tr(M_t)·tr(M_t⁻¹)` (≥ κ₂(M_t))
//! and `n²κ₂(M_t)` — the range the threshold is documented in. It is never
//! above `n·tr(M_t)·λ_max(M_t⁻¹) ≤ n²κ₂(M_t)`; the tests measure how close
//! it stays to `tr(M_t)·tr(M_t⁻¹)` (`crates/selftune-rls/tests/window.rs`).
//!
//! The factor is re-factorized from the stored window (`O(L n²)`, no
//! allocation) when the downdate fails, when a held stretch ends, and every
//! [`refactor_every`](WindowRlsBuilder::refactor_every) samples (by default
//! [`WINDOW_REFACTOR_INTERVAL`](crate::defaults::WINDOW_REFACTOR_INTERVAL)
//! window lengths), so downdating errors cannot accumulate without bound.
//!
//! - **Filling.** Until `L` samples have arrived the estimate is the
//!   growing-window fit and [`EstimatorFlags::WINDOW_FILLING`] is raised.
//! - **Held.** When `c_t` exceeds the
//!   [condition threshold](WindowRlsBuilder::condition_threshold), or `R_t`
//!   is singular (fewer than `n` independent rows and no prior), `θ̂` keeps its
//!   last fitted value (or `θ₀` before the first fit) and
//!   [`EstimatorFlags::HELD`] and [`EstimatorFlags::POORLY_EXCITED`] are
//!   raised. The window keeps sliding, and the fit resumes as soon as the
//!   window is well conditioned again.
//!
//! The reasoning behind the chosen form, with the test that justifies it, is in
//! the repository's estimation notes ("Finite-history least squares"); this
//! page states the result.
//!
//! ## Reference
//!
//! Dongarra, Bunch, Moler & Stewart, *LINPACK Users' Guide* (SIAM, 1979),
//! ch. 10 (`dchud`, `dchdd`); Golub & Van Loan, *Matrix Computations*, 4th ed.,
//! §6.5.4 (downdating the Cholesky factor).

use alloc::vec;
use alloc::vec::Vec;
use selftune_core::{Covariance, Diagnostics, Estimator, EstimatorFlags, Freeze, Scalar};

use crate::builder::resolve_theta0;
use crate::defaults;
use crate::kernel::{self, dot, from_f64};
use crate::{BuildError, RlsError};

/// The builder of a [`WindowRls`]: infallible setters, one fallible
/// [`build`](Self::build).
#[derive(Debug, Clone)]
pub struct WindowRlsBuilder<T: Scalar = f64> {
    n: usize,
    window_length: usize,
    theta0: Option<Vec<T>>,
    prior: Option<Vec<T>>,
    prior_scalar: Option<T>,
    threshold: Option<T>,
    refactor_every: Option<usize>,
}

impl<T: Scalar> WindowRlsBuilder<T> {
    fn new(n: usize) -> Self {
        Self {
            n,
            window_length: defaults::WINDOW_LENGTH,
            theta0: None,
            prior: None,
            prior_scalar: None,
            threshold: None,
            refactor_every: None,
        }
    }

    /// The window length `L` in samples (at least `n + 1`; default
    /// [`WINDOW_LENGTH`](defaults::WINDOW_LENGTH), MATLAB's `WindowLength`).
    pub fn window_length(mut self, samples: usize) -> Self {
        self.window_length = samples;
        self
    }

    /// `θ₀`: the mean of the prior if one is set, and the estimate reported
    /// before the first fit (default zeros).
    pub fn initial_parameters(mut self, theta0: &[T]) -> Self {
        self.theta0 = Some(theta0.to_vec());
        self
    }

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

    /// The bound on the condition estimate `ĉ = n·tr(M)·μ` (see the
    /// [module docs](crate::window): `μ` is a warm-started inverse-iteration
    /// estimate of `λ_max(M⁻¹)`, so `ĉ` lies between `tr(M)·tr(M⁻¹) ≥ κ₂(M)`
    /// and `n²κ₂(M)` once converged) above which the estimate is held. Default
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
    /// 1). Default:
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
    /// positive, a threshold that is not above 1, or `refactor_every(0)`.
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
        let theta0 = resolve_theta0(self.theta0.as_ref(), n)?;
        let prior = match (self.prior, self.prior_scalar) {
            (Some(p), _) => {
                crate::covariance::check_len("prior_covariance_diagonal", n, p.len())?;
                Some(p)
            }
            (None, Some(a)) => Some(vec![a; n]),
            (None, None) => None,
        };
        let mut r0 = vec![T::zero(); n * n];
        let mut z0 = vec![T::zero(); n];
        if let Some(p) = &prior {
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
        let refactor = match self.refactor_every {
            Some(0) => {
                return Err(BuildError::InvalidOption {
                    field: "refactor_every",
                    reason: "must be at least 1 sample",
                })
            }
            Some(k) => k,
            None => l.saturating_mul(defaults::WINDOW_REFACTOR_INTERVAL),
        };
        let mut phis = Vec::new();
        phis.try_reserve_exact(cells)
            .map_err(|_| too_large.clone())?;
        phis.resize(cells, T::zero());
        let mut ys = Vec::new();
        ys.try_reserve_exact(l).map_err(|_| too_large)?;
        ys.resize(l, T::zero());
        let config = WindowConfig {
            window_length: l,
            theta0: theta0.clone(),
            r0: r0.clone(),
            z0: z0.clone(),
            has_prior: prior.is_some(),
            threshold,
            refactor_every: refactor,
        };
        let mut est = WindowRls {
            theta: theta0,
            r: r0,
            z: z0,
            probe: vec![T::zero(); n],
            inv_diag: vec![T::zero(); n],
            phis,
            ys,
            head: 0,
            len: 0,
            c: vec![T::zero(); n],
            s: vec![T::zero(); n],
            old: vec![T::zero(); n],
            condition: T::infinity(),
            held: true,
            fitted: false,
            since_refactor: 0,
            samples: 0,
            refactorizations: 0,
            adapting: true,
            diag: Diagnostics::new(),
            config,
        };
        est.reset();
        Ok(est)
    }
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
    has_prior: bool,
    threshold: T,
    refactor_every: usize,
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
    /// `R` (upper triangular, column-major: `R_ij` at `j·n + i`).
    r: Vec<T>,
    /// `z` with `θ̂ = R⁻¹ z`.
    z: Vec<T>,
    /// The unit probe vector of the inverse iteration (the estimated
    /// direction of least excitation).
    probe: Vec<T>,
    /// `1/R_kk` of the current factor.
    inv_diag: Vec<T>,
    /// The window's regressors, one row of `n` per slot.
    phis: Vec<T>,
    /// The window's outputs.
    ys: Vec<T>,
    /// The slot the next sample goes to (the oldest sample once full).
    head: usize,
    /// The number of samples in the window.
    len: usize,
    /// Scratch: rotation cosines.
    c: Vec<T>,
    /// Scratch: rotation sines (and the downdate's triangular solve).
    s: Vec<T>,
    /// Scratch: the regressor leaving the window.
    old: Vec<T>,
    condition: T,
    held: bool,
    /// Whether `θ̂` has been fitted since the last reset.
    fitted: bool,
    since_refactor: usize,
    samples: u64,
    refactorizations: u64,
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
        self.len
    }

    /// The condition threshold in force.
    pub fn condition_threshold(&self) -> T {
        self.config.threshold
    }

    /// The condition estimate `ĉ = n·tr(M)·μ` of the current window (infinite
    /// if `M` is singular); see the [module docs](crate::window).
    pub fn condition_bound(&self) -> T {
        self.condition
    }

    /// Whether the last step held the estimate.
    pub fn is_held(&self) -> bool {
        self.held
    }

    /// How many times the factor was rebuilt from the stored window since
    /// construction or the last reset (on schedule, after a failed downdate or
    /// at the end of a held stretch).
    pub fn refactorizations(&self) -> u64 {
        self.refactorizations
    }

    /// The `i`-th oldest sample of the window (`i < window_fill()`).
    ///
    /// # Panics
    ///
    /// If `i ≥ window_fill()`.
    pub fn window_sample(&self, i: usize) -> (&[T], T) {
        assert!(i < self.len, "window sample {i} of {}", self.len);
        let l = self.config.window_length;
        let slot = (self.head + l - self.len + i) % l;
        let n = self.theta.len();
        (&self.phis[slot * n..(slot + 1) * n], self.ys[slot])
    }

    /// Rebuilds `R`, `z` from the prior and the stored window.
    fn refactor(&mut self) {
        let n = self.theta.len();
        let l = self.config.window_length;
        self.r.copy_from_slice(&self.config.r0);
        self.z.copy_from_slice(&self.config.z0);
        for i in 0..self.len {
            let slot = (self.head + l - self.len + i) % l;
            givens_update(
                n,
                &mut self.r,
                &mut self.z,
                &self.phis[slot * n..(slot + 1) * n],
                self.ys[slot],
                &mut self.c,
                &mut self.s,
            );
        }
        self.since_refactor = 0;
        self.refactorizations += 1;
    }

    /// The condition estimate `ĉ = n·tr(M)·μ`: one warm-started step of
    /// inverse iteration on `M = RᵀR` (two triangular solves, `O(n²)`).
    /// Also refreshes `inv_diag`.
    fn condition(&mut self) -> T {
        let n = self.theta.len();
        let tr_m = self.r.iter().fold(T::zero(), |a, &v| a + v * v);
        for k in 0..n {
            let d = self.r[k * n + k];
            if d == T::zero() {
                return T::infinity();
            }
            self.inv_diag[k] = T::one() / d;
        }
        // Rᵀ u = v (forward), then R x = u (backward), in `s`
        let x = &mut self.s;
        for j in 0..n {
            let col = &self.r[j * n..(j + 1) * n];
            let v = self.probe[j] - dot(&col[..j], &x[..j]);
            x[j] = v * self.inv_diag[j];
        }
        back_substitute(n, &self.r, &self.inv_diag, x);
        let norm2 = x.iter().fold(T::zero(), |a, &v| a + v * v);
        let mu = norm2.sqrt();
        if !(mu.is_finite() && mu > T::zero()) {
            reset_probe(&mut self.probe);
            return T::infinity();
        }
        let inv = T::one() / mu;
        for (p, &v) in self.probe.iter_mut().zip(x.iter()) {
            *p = v * inv;
        }
        let c = from_f64::<T>(n as f64) * tr_m * mu;
        if c.is_finite() {
            c
        } else {
            T::infinity()
        }
    }
}

/// The probe's starting direction, `(1, …, 1)/√n`.
fn reset_probe<T: Scalar>(probe: &mut [T]) {
    let v = T::one() / from_f64::<T>(probe.len() as f64).sqrt();
    probe.fill(v);
}

/// Solves `R x = b` in place (`R` upper triangular, column-major, with
/// `inv_diag = 1/diag(R)`), column-oriented.
fn back_substitute<T: Scalar>(n: usize, r: &[T], inv_diag: &[T], x: &mut [T]) {
    for k in (0..n).rev() {
        let rk = &r[k * n..(k + 1) * n];
        let t = x[k] * inv_diag[k];
        x[k] = t;
        for (xi, &ri) in x[..k].iter_mut().zip(&rk[..k]) {
            *xi = *xi - ri * t;
        }
    }
}

/// Adds the row `(x, y)`: `Rᵀ R += x xᵀ`, `Rᵀ z += x y` (LINPACK `dchud`).
fn givens_update<T: Scalar>(
    n: usize,
    r: &mut [T],
    z: &mut [T],
    x: &[T],
    y: T,
    c: &mut [T],
    s: &mut [T],
) {
    for j in 0..n {
        let col = &mut r[j * n..(j + 1) * n];
        let mut xj = x[j];
        for ((ri, &ci), &si) in col[..j].iter_mut().zip(&c[..j]).zip(&s[..j]) {
            let t = ci * *ri + si * xj;
            xj = ci * xj - si * *ri;
            *ri = t;
        }
        let rjj = col[j];
        let h = (rjj * rjj + xj * xj).sqrt();
        if h == T::zero() {
            c[j] = T::one();
            s[j] = T::zero();
        } else {
            c[j] = rjj / h;
            s[j] = xj / h;
            col[j] = h;
        }
    }
    let mut zeta = y;
    for i in 0..n {
        let t = c[i] * z[i] + s[i] * zeta;
        zeta = c[i] * zeta - s[i] * z[i];
        z[i] = t;
    }
}

/// Removes the row `(x, y)`: `Rᵀ R −= x xᵀ`, `Rᵀ z −= x y` (Saunders'
/// downdate, LINPACK `dchdd`). Returns `false`, with `R` and `z` untouched,
/// when the downdated matrix would not be positive definite (`‖R⁻ᵀx‖ ≥ 1`) or
/// the solve is not finite.
fn saunders_downdate<T: Scalar>(
    n: usize,
    r: &mut [T],
    z: &mut [T],
    x: &[T],
    y: T,
    c: &mut [T],
    s: &mut [T],
) -> bool {
    // Rᵀ a = x (forward substitution), a in s
    let mut norm2 = T::zero();
    for j in 0..n {
        let col = &r[j * n..(j + 1) * n];
        let v = col[..j]
            .iter()
            .zip(&s[..j])
            .fold(x[j], |v, (&r, &a)| v - r * a);
        let a = v / col[j];
        s[j] = a;
        norm2 = norm2 + a * a;
    }
    // NaN (a zero pivot) fails too
    if norm2.is_nan() || norm2 >= T::one() {
        return false;
    }
    let mut alpha = (T::one() - norm2).sqrt();
    for i in (0..n).rev() {
        let scale = alpha + s[i].abs();
        let a = alpha / scale;
        let b = s[i] / scale;
        let norm = (a * a + b * b).sqrt();
        c[i] = a / norm;
        s[i] = b / norm;
        alpha = scale * norm;
    }
    for j in 0..n {
        let col = &mut r[j * n..(j + 1) * n];
        let mut xx = T::zero();
        for i in (0..=j).rev() {
            let t = c[i] * xx + s[i] * col[i];
            col[i] = c[i] * col[i] - s[i] * xx;
            xx = t;
        }
    }
    let mut zeta = y;
    for i in 0..n {
        z[i] = (z[i] - s[i] * zeta) / c[i];
        zeta = c[i] * zeta - s[i] * z[i];
    }
    true
}

/// `R⁻¹` of an upper-triangular `R` with a nonzero diagonal, column by column
/// (both column-major).
fn invert_upper<T: Scalar>(n: usize, r: &[T], out: &mut [T]) {
    for j in 0..n {
        let col = &mut out[j * n..(j + 1) * n];
        col.fill(T::zero());
        // solve R x = e_j; rows > j stay zero
        for k in (0..=j).rev() {
            let rk = &r[k * n..(k + 1) * n];
            let e = if k == j { T::one() } else { T::zero() };
            let xk = (e - col[k]) / rk[k];
            col[k] = xk;
            for (ci, &ri) in col[..k].iter_mut().zip(&rk[..k]) {
                *ci = *ci + ri * xk;
            }
        }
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
    /// state is then unchanged. A finite sample is always accepted (a failed
    /// downdate falls back to a re-factorization).
    fn update(&mut self, phi: &[T], y: T) -> Result<T, RlsError> {
        let n = self.theta.len();
        let eps = match kernel::begin_step(&self.theta, phi, y, self.adapting, &mut self.diag)? {
            kernel::Begin::Frozen(eps) => return Ok(eps),
            kernel::Begin::Adapt(eps) => eps,
        };
        let l = self.config.window_length;
        let slot = self.head;
        let full = self.len == l;
        let y_old = self.ys[slot];
        if full {
            self.old
                .copy_from_slice(&self.phis[slot * n..(slot + 1) * n]);
        }
        self.phis[slot * n..(slot + 1) * n].copy_from_slice(phi);
        self.ys[slot] = y;
        self.head = (slot + 1) % l;
        if !full {
            self.len += 1;
        }
        givens_update(
            n,
            &mut self.r,
            &mut self.z,
            phi,
            y,
            &mut self.c,
            &mut self.s,
        );
        self.since_refactor += 1;
        let mut refactored = false;
        if full
            && !saunders_downdate(
                n,
                &mut self.r,
                &mut self.z,
                &self.old,
                y_old,
                &mut self.c,
                &mut self.s,
            )
        {
            self.refactor();
            refactored = true;
        }
        if !refactored && self.since_refactor >= self.config.refactor_every {
            self.refactor();
            refactored = true;
        }
        let mut cond = self.condition();
        if cond <= self.config.threshold && self.held && !refactored && self.fitted {
            // leaving a held stretch: the factor was downdated while nearly
            // singular, rebuild it before trusting it
            self.refactor();
            cond = self.condition();
        }
        self.condition = cond;
        let mut flags = EstimatorFlags::NONE;
        if self.len < l {
            flags.insert(EstimatorFlags::WINDOW_FILLING);
        }
        let mut step2 = T::zero();
        if cond <= self.config.threshold {
            self.held = false;
            self.fitted = true;
            // θ̂ = R⁻¹ z by back substitution (`inv_diag` is fresh: the
            // condition estimate just ran on this factor)
            let mut sol = core::mem::take(&mut self.old);
            sol.copy_from_slice(&self.z);
            back_substitute(n, &self.r, &self.inv_diag, &mut sol);
            for (t, &v) in self.theta.iter_mut().zip(&sol) {
                let d = v - *t;
                step2 = step2 + d * d;
                *t = v;
            }
            self.old = sol;
        } else {
            self.held = true;
            flags.insert(EstimatorFlags::HELD | EstimatorFlags::POORLY_EXCITED);
        }
        self.samples += 1;
        let d = &mut self.diag;
        d.samples = self.samples;
        d.a_priori_error = eps;
        d.a_posteriori_error = y - dot(&self.theta, phi);
        d.delta_theta_norm = step2.sqrt();
        // tr(M⁻¹) would need R⁻¹ (O(n³)); `covariance` forms M⁻¹ on demand
        d.trace_p = None;
        d.excitation = None;
        d.forgetting_factor = None;
        d.flags = flags;
        if refactored {
            d.flags.insert(EstimatorFlags::RESET);
        }
        Ok(eps)
    }

    fn parameters(&self) -> &[T] {
        &self.theta
    }

    /// Empties the window and restores `θ₀` and the prior.
    fn reset(&mut self) {
        self.theta.copy_from_slice(&self.config.theta0);
        self.r.copy_from_slice(&self.config.r0);
        self.z.copy_from_slice(&self.config.z0);
        self.head = 0;
        self.len = 0;
        self.since_refactor = 0;
        self.samples = 0;
        self.refactorizations = 0;
        self.fitted = false;
        self.adapting = true;
        reset_probe(&mut self.probe);
        self.condition = if self.config.has_prior {
            self.condition()
        } else {
            T::infinity()
        };
        self.held = true;
        self.diag = Diagnostics::new();
    }

    fn diagnostics(&self) -> Diagnostics<T> {
        self.diag
    }
}

impl<T: Scalar> Covariance<T> for WindowRls<T> {
    /// `M⁻¹ = R⁻¹R⁻ᵀ` of the current window (the unscaled covariance:
    /// multiply by the noise variance for the parameter covariance), row-major;
    /// formed on demand (`O(n³)`, no allocation). Filled with `+∞` while `M`
    /// is singular.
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
        // R⁻¹ into `out` (column-major, upper), then P = R⁻¹R⁻ᵀ in place:
        // P_ij (i ≤ j) needs (R⁻¹)_ik, (R⁻¹)_jk for k ≥ j only, so computing
        // row i left to right may overwrite (R⁻¹)_ij with P_ij, and P_ji goes
        // to the (zero) lower triangle
        invert_upper(n, &self.r, out);
        for i in 0..n {
            for j in i..n {
                let mut s = T::zero();
                for k in j..n {
                    s = s + out[k * n + i] * out[k * n + j];
                }
                out[j * n + i] = s;
                out[i * n + j] = s;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invert_upper_inverts() {
        let n = 3;
        // column-major upper triangular
        let r = [2.0, 0.0, 0.0, 1.0, 3.0, 0.0, -1.0, 0.5, 4.0];
        let mut inv = [0.0; 9];
        invert_upper(n, &r, &mut inv);
        for i in 0..n {
            for j in 0..n {
                let v: f64 = (0..n).map(|k| r[k * n + i] * inv[j * n + k]).sum();
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((v - e).abs() < 1e-15, "({i},{j}) = {v}");
            }
        }
    }

    #[test]
    fn downdate_undoes_update() {
        let n = 3;
        let mut r = vec![0.0; 9];
        let mut z = vec![0.0; 3];
        let (mut c, mut s) = (vec![0.0; 3], vec![0.0; 3]);
        let rows = [
            [1.0, 0.2, -0.3],
            [0.5, -1.0, 0.1],
            [0.3, 0.4, 1.2],
            [-0.7, 0.1, 0.2],
        ];
        for (k, x) in rows.iter().enumerate() {
            givens_update(n, &mut r, &mut z, x, k as f64, &mut c, &mut s);
        }
        let (r4, z4) = (r.clone(), z.clone());
        givens_update(n, &mut r, &mut z, &[0.9, -0.2, 0.4], 7.0, &mut c, &mut s);
        assert!(saunders_downdate(
            n,
            &mut r,
            &mut z,
            &[0.9, -0.2, 0.4],
            7.0,
            &mut c,
            &mut s
        ));
        for (a, b) in r.iter().zip(&r4).chain(z.iter().zip(&z4)) {
            assert!((a - b).abs() < 1e-14, "{a} vs {b}");
        }
        // removing a row that is not there makes M indefinite: refused
        let before = r.clone();
        assert!(!saunders_downdate(
            n,
            &mut r,
            &mut z,
            &[10.0, 0.0, 0.0],
            0.0,
            &mut c,
            &mut s
        ));
        assert_eq!(r, before);
    }
}
