//! Batch prediction-error fits of output-error and Box–Jenkins models
//! (MATLAB's `oe`, `bj`, `pem`).
//!
//! [`fit_oe`] minimizes the simulated-output error and [`fit_bj`] the
//! Box–Jenkins prediction error over a record,
//!
//! ```text
//! V(θ) = (1/N) Σ_t ε_t(θ)²,   OE: ε_t = y_t − Σ_i (B_i/F_i) u_i(t−nk_i)
//!                             BJ: ε_t = (D/C)(y_t − Σ_i (B_i/F_i) u_i(t−nk_i))
//! ```
//!
//! (zero initial conditions; the layout of `θ` is [`Bj`](crate::Bj)'s), by
//! Levenberg–Marquardt: with `ψ_t = −∂ε_t/∂θ` (the same filtered regressor the
//! recursive estimators use, exact at a fixed `θ`), `H = Σ ψψᵀ`, `g = Σ ψ ε`,
//!
//! ```text
//! (H + μ diag(H)) δ = g,   θ ← θ + δ   if V decreases (μ ← μ/10), else μ ← 10 μ
//! ```
//!
//! **F̂ kept stable.** A trial `θ + δ` whose `F̂_i` or `Ĉ` has a root on or
//! outside the unit circle is not evaluated (the simulation would diverge):
//! the step is halved until every one is stable (at most 30 times, then the
//! trial counts as a failure and `μ` grows). The start is stable too.
//!
//! **The start.** Unless [`PemOptions::initial_parameters`] gives one, an ARX
//! fit: least squares of `y` on `[−y_{t−1} … −y_{t−na}, u_i(t−nk_i) … (each i)]`
//! with `na = max nf_i`, giving `B̂_i` and (the first `nf_i` coefficients of
//! `Â`, contracted into `|z| < 0.99` if needed) `F̂_i`; for Box–Jenkins that
//! output-error fit is refined first and `Ĉ = D̂ = 1` added. For one input and
//! noise-free data the ARX fit is already the optimum.
//!
//! The iteration stops when a step lowers `V` by less than
//! [`PemOptions::tolerance`] relative ([`PemTermination::Converged`]), when
//! `μ` exceeds `10¹⁰` without a decrease ([`PemTermination::NoDecrease`]: a
//! minimum to the precision of the problem, or a boundary), or after
//! [`PemOptions::max_iterations`].

use alloc::vec;
use alloc::vec::Vec;

use crate::armax;
use crate::batch;
use crate::bj::BjOrders;
use crate::io_model::IoState;
use crate::oe::OeOrders;
use crate::rml::project_noise_polynomial;
use crate::{BatchError, BuildError};

/// Options of [`fit_oe`] and [`fit_bj`].
///
/// # Examples
///
/// ```
/// use selftune_rls::pem::PemOptions;
///
/// let o = PemOptions::default().max_iterations(50).tolerance(1e-12);
/// assert_eq!(o.max_iterations, 50);
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PemOptions {
    /// The most Levenberg–Marquardt iterations (default 200).
    pub max_iterations: usize,
    /// Stop when an accepted step lowers `V` by less than this fraction of
    /// `V` (default `1e-12`).
    pub tolerance: f64,
    /// The starting `θ` (default: the ARX start of the [module docs](self)).
    pub initial_parameters: Option<Vec<f64>>,
}

impl Default for PemOptions {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            tolerance: 1e-12,
            initial_parameters: None,
        }
    }
}

impl PemOptions {
    /// Sets [`max_iterations`](Self::max_iterations).
    #[must_use]
    pub fn max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = n;
        self
    }

    /// Sets [`tolerance`](Self::tolerance).
    #[must_use]
    pub fn tolerance(mut self, tol: f64) -> Self {
        self.tolerance = tol;
        self
    }

    /// Sets [`initial_parameters`](Self::initial_parameters).
    #[must_use]
    pub fn initial_parameters(mut self, theta0: &[f64]) -> Self {
        self.initial_parameters = Some(theta0.to_vec());
        self
    }
}

/// Why the iteration stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum PemTermination {
    /// The relative decrease of `V` fell below the tolerance.
    Converged,
    /// No step lowered `V`, up to `μ = 10¹⁰`.
    NoDecrease,
    /// [`PemOptions::max_iterations`] were used.
    MaxIterations,
}

/// The result of [`fit_oe`] or [`fit_bj`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PemFit {
    /// `θ̂` in [`Bj`](crate::Bj)'s layout (`[B…, F…]` for output error).
    pub theta: Vec<f64>,
    /// `V(θ̂) = (1/N) Σ ε_t²`.
    pub loss: f64,
    /// `V` at the start.
    pub initial_loss: f64,
    /// The Levenberg–Marquardt iterations run.
    pub iterations: usize,
    /// Why they stopped.
    pub termination: PemTermination,
}

/// Fits an output-error model to inputs `u` (one slice per input) and the
/// output `y`; see the [module docs](self).
///
/// # Errors
///
/// [`BatchError::Input`] with [`BuildError::LengthMismatch`] if `u` does not
/// have one slice per input or a slice is not as long as `y` (or
/// `initial_parameters` has the wrong length), [`BuildError::NonFinite`] for a
/// NaN or infinite sample, [`BuildError::InvalidOption`] if the initial `F̂`
/// is not stable; [`BatchError::NotEnoughRows`] if `y.len() ≤ n_parameters`;
/// the errors of [`batch::least_squares`] for the ARX start (a record that
/// does not excite the model).
///
/// # Examples
///
/// ```
/// use selftune_rls::oe::OeOrders;
/// use selftune_rls::pem::{self, PemOptions};
///
/// // y = (0.5 q⁻¹ + 0.2 q⁻²)/(1 − 0.7 q⁻¹) u, noise free, from a poor start
/// let u: Vec<f64> = (0..300).map(|t| if (t * 7919) % 17 < 8 { 1.0 } else { -1.0 }).collect();
/// let mut y = vec![0.0; 300];
/// for t in 1..300 {
///     let u2 = if t >= 2 { u[t - 2] } else { 0.0 }; // zero initial conditions
///     y[t] = 0.7 * y[t - 1] + 0.5 * u[t - 1] + 0.2 * u2;
/// }
/// let opts = PemOptions::default().initial_parameters(&[0.1, 0.0, 0.3]);
/// let fit = pem::fit_oe(&OeOrders::siso(2, 1, 1)?, &[&u], &y, &opts)?;
/// let want = [0.5, 0.2, -0.7];
/// assert!(fit.theta.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-8));
/// assert!(fit.loss < 1e-16);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn fit_oe(
    orders: &OeOrders,
    u: &[&[f64]],
    y: &[f64],
    options: &PemOptions,
) -> Result<PemFit, BatchError> {
    let bj = BjOrders::from(orders.clone());
    check_data(&bj, u, y)?;
    let theta0 = match &options.initial_parameters {
        Some(t) => t.clone(),
        None => arx_start(orders, u, y)?,
    };
    minimize(&bj, u, y, theta0, options)
}

/// Fits a Box–Jenkins model; see the [module docs](self).
///
/// # Errors
///
/// As [`fit_oe`] (the initial `Ĉ` checked with the `F̂_i`).
///
/// # Examples
///
/// ```
/// use selftune_rls::bj::BjOrders;
/// use selftune_rls::pem::{self, PemOptions};
///
/// let u: Vec<f64> = (0..200).map(|t| if (t * 7919) % 17 < 8 { 1.0 } else { -1.0 }).collect();
/// let mut y = vec![0.0; 200];
/// for t in 1..200 { y[t] = 0.6 * y[t - 1] + u[t - 1]; }
/// let fit = pem::fit_bj(&BjOrders::siso(1, 1, 1, 1, 1)?, &[&u], &y, &PemOptions::default())?;
/// assert!((fit.theta[0] - 1.0).abs() < 1e-6 && (fit.theta[3] + 0.6).abs() < 1e-6);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn fit_bj(
    orders: &BjOrders,
    u: &[&[f64]],
    y: &[f64],
    options: &PemOptions,
) -> Result<PemFit, BatchError> {
    check_data(orders, u, y)?;
    let theta0 = match &options.initial_parameters {
        Some(t) => t.clone(),
        None => {
            let plant = orders.plant();
            let oe = fit_oe(
                plant,
                u,
                y,
                &PemOptions {
                    initial_parameters: None,
                    ..options.clone()
                },
            )?;
            let (nb, nn) = (
                plant.n_parameters() - (0..plant.n_inputs()).map(|i| plant.nf(i)).sum::<usize>(),
                orders.nc() + orders.nd(),
            );
            let mut t = Vec::with_capacity(orders.n_parameters());
            t.extend_from_slice(&oe.theta[..nb]);
            t.extend(core::iter::repeat_n(0.0, nn));
            t.extend_from_slice(&oe.theta[nb..]);
            t
        }
    };
    minimize(orders, u, y, theta0, options)
}

fn check_data(orders: &BjOrders, u: &[&[f64]], y: &[f64]) -> Result<(), BatchError> {
    let m = orders.plant().n_inputs();
    if u.len() != m {
        return Err(BuildError::LengthMismatch {
            field: "u",
            expected: m,
            found: u.len(),
        }
        .into());
    }
    for ui in u {
        if ui.len() != y.len() {
            return Err(BuildError::LengthMismatch {
                field: "u",
                expected: y.len(),
                found: ui.len(),
            }
            .into());
        }
    }
    if y.iter()
        .chain(u.iter().flat_map(|ui| ui.iter()))
        .any(|v| !v.is_finite())
    {
        return Err(BuildError::NonFinite { field: "y" }.into());
    }
    let n = orders.n_parameters();
    if y.len() <= n {
        return Err(BatchError::NotEnoughRows {
            rows: y.len(),
            needed: n + 1,
        });
    }
    Ok(())
}

/// The ARX start of the module docs, in the output-error layout `[B…, F…]`.
fn arx_start(orders: &OeOrders, u: &[&[f64]], y: &[f64]) -> Result<Vec<f64>, BatchError> {
    let m = orders.n_inputs();
    let na = (0..m).map(|i| orders.nf(i)).max().unwrap_or(0);
    let nb: usize = (0..m).map(|i| orders.nb(i)).sum();
    let n = na + nb;
    let first = (0..m)
        .filter(|&i| orders.nb(i) > 0)
        .map(|i| orders.nk(i) + orders.nb(i) - 1)
        .chain([na])
        .max()
        .unwrap_or(0);
    let mut phi = Vec::with_capacity((y.len() - first.min(y.len())) * n);
    for t in first..y.len() {
        phi.extend((1..=na).map(|k| -y[t - k]));
        for (i, ui) in u.iter().enumerate() {
            phi.extend((0..orders.nb(i)).map(|k| ui[t - orders.nk(i) - k]));
        }
    }
    let fit = batch::least_squares(&phi, n, &y[first..])?;
    let mut theta = Vec::with_capacity(orders.n_parameters());
    theta.extend_from_slice(&fit.theta[na..]);
    for i in 0..m {
        let mut f = fit.theta[..orders.nf(i)].to_vec();
        project_noise_polynomial(&mut f, 0.99);
        theta.extend(f);
    }
    Ok(theta)
}

/// Whether every `F̂_i` and `Ĉ` of `theta` has its roots inside `|z| < 1`.
fn stable(state: &IoState<f64>, theta: &[f64]) -> bool {
    let l = &state.layout;
    (0..l.orders.plant().n_inputs()).all(|i| armax::c_is_stable(l.f_of(theta, i), 1.0))
        && armax::c_is_stable(l.c_of(theta), 1.0)
}

/// `V(θ)`, and with `normal = Some((H, g))` the Gauss–Newton normal equations.
fn evaluate(
    state: &mut IoState<f64>,
    u: &[&[f64]],
    y: &[f64],
    theta: &[f64],
    mut normal: Option<(&mut [f64], &mut [f64])>,
) -> f64 {
    let n = theta.len();
    state.clear();
    if let Some((h, g)) = normal.as_mut() {
        h.fill(0.0);
        g.fill(0.0);
    }
    let mut ut = vec![0.0; u.len()];
    let mut v = 0.0;
    for (t, &yt) in y.iter().enumerate() {
        for (o, ui) in ut.iter_mut().zip(u) {
            *o = ui[t];
        }
        state.load(&ut);
        let eps = yt
            - theta
                .iter()
                .zip(&state.phi)
                .map(|(a, b)| a * b)
                .sum::<f64>();
        v += eps * eps;
        if let Some((h, g)) = normal.as_mut() {
            state.filter(theta);
            let psi = &state.psi;
            for i in 0..n {
                g[i] += psi[i] * eps;
                for j in 0..=i {
                    h[i * n + j] += psi[i] * psi[j];
                }
            }
        }
        state.commit(&ut, theta, yt, normal.is_some());
    }
    if let Some((h, _)) = normal {
        for i in 0..n {
            for j in 0..i {
                h[j * n + i] = h[i * n + j];
            }
        }
    }
    v / y.len() as f64
}

/// Solves `a x = b` for a symmetric positive definite `a` (row-major, `n × n`)
/// by Cholesky; `None` if it is not positive definite.
fn cholesky_solve(a: &[f64], b: &[f64]) -> Option<Vec<f64>> {
    let n = b.len();
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let s = a[i * n + j] - (0..j).map(|k| l[i * n + k] * l[j * n + k]).sum::<f64>();
            if i == j {
                if s.is_nan() || s <= 0.0 || !s.is_finite() {
                    return None;
                }
                l[i * n + i] = num_traits::Float::sqrt(s);
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
    }
    let mut x = b.to_vec();
    for i in 0..n {
        x[i] = (x[i] - (0..i).map(|k| l[i * n + k] * x[k]).sum::<f64>()) / l[i * n + i];
    }
    for i in (0..n).rev() {
        x[i] = (x[i] - (i + 1..n).map(|k| l[k * n + i] * x[k]).sum::<f64>()) / l[i * n + i];
    }
    Some(x)
}

/// The starting point's checks: `n` finite values, `F` (and `C`) stable.
fn check_start(state: &IoState<f64>, n: usize, theta: &[f64]) -> Result<(), BatchError> {
    if theta.len() != n {
        return Err(BuildError::LengthMismatch {
            field: "initial_parameters",
            expected: n,
            found: theta.len(),
        }
        .into());
    }
    if theta.iter().any(|v| !v.is_finite()) {
        return Err(BuildError::NonFinite {
            field: "initial_parameters",
        }
        .into());
    }
    if !stable(state, theta) {
        return Err(BuildError::InvalidOption {
            field: "initial_parameters",
            reason: "the initial F (and C) must have every root inside the unit circle",
        }
        .into());
    }
    Ok(())
}

fn minimize(
    orders: &BjOrders,
    u: &[&[f64]],
    y: &[f64],
    mut theta: Vec<f64>,
    options: &PemOptions,
) -> Result<PemFit, BatchError> {
    let n = orders.n_parameters();
    let mut state = IoState::<f64>::new(orders);
    check_start(&state, n, &theta)?;
    let (mut h, mut g) = (vec![0.0; n * n], vec![0.0; n]);
    let mut loss = evaluate(&mut state, u, y, &theta, Some((&mut h, &mut g)));
    let initial_loss = loss;
    let mut mu = 1e-3;
    let mut trial = vec![0.0; n];
    let mut termination = PemTermination::MaxIterations;
    let mut iterations = 0;
    'outer: while iterations < options.max_iterations {
        iterations += 1;
        loop {
            let mut a = h.clone();
            for i in 0..n {
                // Marquardt's scaling, with a floor for a column that is all zero
                a[i * n + i] += mu * h[i * n + i].max(1e-12 * (1.0 + h[i * n + i]));
            }
            let accepted = cholesky_solve(&a, &g).and_then(|mut delta| {
                for _ in 0..30 {
                    for ((t, &th), &d) in trial.iter_mut().zip(&theta).zip(&delta) {
                        *t = th + d;
                    }
                    if stable(&state, &trial) {
                        let v = evaluate(&mut state, u, y, &trial, None);
                        return (v.is_finite() && v < loss).then_some(v);
                    }
                    delta.iter_mut().for_each(|d| *d *= 0.5);
                }
                None
            });
            match accepted {
                Some(v) => {
                    let decrease = loss - v;
                    theta.copy_from_slice(&trial);
                    loss = evaluate(&mut state, u, y, &theta, Some((&mut h, &mut g)));
                    mu = (mu * 0.1).max(1e-12);
                    if decrease <= options.tolerance * (loss + decrease) {
                        termination = PemTermination::Converged;
                        break 'outer;
                    }
                    break;
                }
                None => {
                    mu *= 10.0;
                    if mu > 1e10 {
                        termination = PemTermination::NoDecrease;
                        break 'outer;
                    }
                }
            }
        }
    }
    Ok(PemFit {
        theta,
        loss,
        initial_loss,
        iterations,
        termination,
    })
}
