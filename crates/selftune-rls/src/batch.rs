//! Batch (offline) least squares by faer's QR factorization.
//!
//! [`least_squares`] solves `min_θ ‖Φθ − y‖²` with `Φ = Q R`, `θ̂ = R⁻¹ Qᵀ y`,
//! and reports the parameter covariance `σ̂² (ΦᵀΦ)⁻¹ = σ̂² R⁻¹ R⁻ᵀ` with
//! `σ̂² = ‖y − Φθ̂‖²/(N − n)`, and `cond(Φ) = σ_max/σ_min` from faer's singular
//! values. [`fit_arx`] builds `Φ` from input/output records, using only rows
//! whose regressor is complete (no zero-padded history). [`regularized`] is the
//! batch counterpart of RLS from `(θ₀, P₀)` with forgetting factor `λ`:
//!
//! ```text
//! θ̂ = argmin Σ_{t=1}^{N} λ^{N−t} (y_t − φ_tᵀθ)² + λ^N (θ − θ₀)ᵀ P₀⁻¹ (θ − θ₀)
//! ```
//!
//! solved by QR of the stacked, weighted system `[√w Φ; √λᴺ L⁻¹] θ ≈ [√w y; √λᴺ L⁻¹ θ₀]`
//! with `P₀ = L Lᵀ` (faer Cholesky). Everything here allocates; it is not for
//! the per-step path.

use alloc::vec;
use alloc::vec::Vec;
use faer::prelude::*;
use faer::{Mat, Side};
#[cfg(not(feature = "std"))]
use num_traits::Float;
use selftune_core::{ArxOrders, OperatingPoint};

use crate::covariance::{check_len, symmetric_from_row_major};
use crate::{BatchError, BuildError};

/// The result of a batch least-squares fit.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct BatchFit {
    /// The estimate `θ̂`.
    pub theta: Vec<f64>,
    /// The parameter covariance `σ̂² (ΦᵀΦ)⁻¹`, row-major `n × n`, exactly symmetric.
    pub covariance: Vec<f64>,
    /// `σ̂² = ‖y − Φθ̂‖² / (N − n)`.
    pub residual_variance: f64,
    /// The number of rows `N` used.
    pub rows: usize,
    /// `cond(Φ) = σ_max / σ_min`.
    pub condition_number: f64,
}

fn check_problem(phi: &[f64], n: usize, y: &[f64]) -> Result<usize, BatchError> {
    if n == 0 {
        return Err(BuildError::ZeroParameters.into());
    }
    let rows = y.len();
    check_len("phi", rows * n, phi.len())?;
    if phi.iter().any(|v| !v.is_finite()) {
        return Err(BuildError::NonFinite { field: "phi" }.into());
    }
    if y.iter().any(|v| !v.is_finite()) {
        return Err(BuildError::NonFinite { field: "y" }.into());
    }
    Ok(rows)
}

/// `cond(A)` from faer's singular values.
fn condition_number(a: MatRef<'_, f64>) -> Result<f64, BatchError> {
    let sv = a
        .singular_values()
        .map_err(|_| BatchError::NumericalFailure {
            reason: "singular value decomposition did not converge",
        })?;
    let (hi, lo) = (sv[0], sv[sv.len() - 1]);
    Ok(if lo > 0.0 { hi / lo } else { f64::INFINITY })
}

/// Solves `min ‖A θ − b‖²` by faer's QR; refuses a rank-deficient `A`.
/// Returns `θ`, `R⁻¹` (`n × n`) and `cond(A)`.
fn qr_solve(a: &Mat<f64>, b: &[f64]) -> Result<(Vec<f64>, Mat<f64>, f64), BatchError> {
    let (m, n) = (a.nrows(), a.ncols());
    let cond = condition_number(a.as_ref())?;
    if !cond.is_finite() || cond * f64::EPSILON * (m.max(n) as f64) >= 1.0 {
        return Err(BatchError::RankDeficient {
            condition_number: cond,
        });
    }
    let qr = a.qr();
    let rhs = Mat::from_fn(m, 1, |i, _| b[i]);
    let sol = qr.solve_lstsq(&rhs);
    let theta: Vec<f64> = (0..n).map(|i| sol.col_as_slice(0)[i]).collect();
    let r = qr.thin_R();
    let mut r_inv = Mat::<f64>::identity(n, n);
    r.solve_upper_triangular_in_place(&mut r_inv);
    Ok((theta, r_inv, cond))
}

/// Least squares `min_θ ‖Φθ − y‖²` for `Φ` given row-major (`y.len()` rows of `n`).
///
/// # Errors
///
/// [`BatchError::Input`] with [`BuildError::ZeroParameters`],
/// [`BuildError::LengthMismatch`] if `phi.len() != y.len()·n` or
/// [`BuildError::NonFinite`]; [`BatchError::NotEnoughRows`]
/// if `N ≤ n` (the residual variance needs `N > n`), [`BatchError::RankDeficient`]
/// if `cond(Φ)·ε·max(N, n) ≥ 1`.
///
/// # Examples
///
/// ```
/// use selftune_rls::batch;
///
/// // y = 1 + 2x, exactly
/// let x = [0.0, 1.0, 2.0, 3.0];
/// let phi: Vec<f64> = x.iter().flat_map(|&x| [1.0, x]).collect();
/// let y: Vec<f64> = x.iter().map(|&x| 1.0 + 2.0 * x).collect();
/// let fit = batch::least_squares(&phi, 2, &y)?;
/// assert!((fit.theta[0] - 1.0).abs() < 1e-12 && (fit.theta[1] - 2.0).abs() < 1e-12);
/// assert!(fit.residual_variance < 1e-20);
/// assert_eq!(fit.rows, 4);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn least_squares(phi: &[f64], n: usize, y: &[f64]) -> Result<BatchFit, BatchError> {
    let rows = check_problem(phi, n, y)?;
    if rows <= n {
        return Err(BatchError::NotEnoughRows {
            rows,
            needed: n + 1,
        });
    }
    let a = Mat::from_fn(rows, n, |i, j| phi[i * n + j]);
    let (theta, r_inv, cond) = qr_solve(&a, y)?;
    let rss: f64 = (0..rows)
        .map(|i| {
            let pred: f64 = (0..n).map(|j| phi[i * n + j] * theta[j]).sum();
            (y[i] - pred).powi(2)
        })
        .sum();
    let sigma2 = rss / (rows - n) as f64;
    // σ² R⁻¹ R⁻ᵀ, evaluated on the upper triangle and mirrored: exactly symmetric
    let mut covariance = vec![0.0; n * n];
    for i in 0..n {
        for j in i..n {
            let v: f64 = (0..n)
                .map(|k| r_inv.col_as_slice(k)[i] * r_inv.col_as_slice(k)[j])
                .sum();
            covariance[i * n + j] = sigma2 * v;
            covariance[j * n + i] = sigma2 * v;
        }
    }
    Ok(BatchFit {
        theta,
        covariance,
        residual_variance: sigma2,
        rows,
        condition_number: cond,
    })
}

/// Fits an ARX model `A(q⁻¹) y = B(q⁻¹) u_{t−nk} (+ c)` to records `u`, `y`
/// (same length, absolute values; the operating point is subtracted), using
/// only samples `t ≥ max(na, nk + nb − 1)`, whose regressor is complete.
///
/// `theta` follows [`ArxParameters`](selftune_core::ArxParameters):
/// `[a1 … a_na, b0 … b_{nb−1} (, c)]`.
///
/// # Errors
///
/// [`BatchError::Input`] with [`BuildError::LengthMismatch`] if
/// `u.len() != y.len()` or [`BuildError::NonFinite`];
/// [`BatchError::NotEnoughRows`] if fewer than `n + 1` complete rows remain,
/// [`BatchError::RankDeficient`] for an input that does not excite the model.
///
/// # Examples
///
/// ```
/// use selftune_core::{ArxOrders, OperatingPoint};
/// use selftune_rls::batch;
///
/// // y_t = 0.8 y_{t−1} + 0.5 u_{t−1}
/// let u: Vec<f64> = (0..50).map(|t| ((t * 37) % 11) as f64 - 5.0).collect();
/// let mut y = vec![0.0; 50];
/// for t in 1..50 { y[t] = 0.8 * y[t - 1] + 0.5 * u[t - 1]; }
/// let orders = ArxOrders::new(1, 1, 1)?;
/// let fit = batch::fit_arx(orders, &u, &y, OperatingPoint::absolute())?;
/// assert!((fit.theta[0] + 0.8).abs() < 1e-10); // a1 = −0.8
/// assert!((fit.theta[1] - 0.5).abs() < 1e-10); // b0 = 0.5
/// assert_eq!(fit.rows, 49);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn fit_arx(
    orders: ArxOrders,
    u: &[f64],
    y: &[f64],
    op: OperatingPoint<f64>,
) -> Result<BatchFit, BatchError> {
    check_len("u", y.len(), u.len())?;
    if orders.nc() > 0 {
        return Err(BuildError::InvalidOption {
            field: "orders",
            reason: "batch least squares fits ARX models (nc = 0); use Els or Rml for ARMAX",
        }
        .into());
    }
    if !op.y0.is_finite() || !op.u0.is_finite() {
        return Err(BuildError::NonFinite {
            field: "operating_point",
        }
        .into());
    }
    let (na, nb, nk) = (orders.na(), orders.nb(), orders.nk());
    let n = orders.n_parameters();
    let first = orders.first_complete_sample();
    let rows = y.len().saturating_sub(first);
    let mut phi = Vec::with_capacity(rows * n);
    let mut target = Vec::with_capacity(rows);
    for t in first..y.len() {
        for i in 1..=na {
            phi.push(-(y[t - i] - op.y0));
        }
        for j in 0..nb {
            phi.push(u[t - nk - j] - op.u0);
        }
        if orders.has_constant() {
            phi.push(1.0);
        }
        target.push(y[t] - op.y0);
    }
    least_squares(&phi, n, &target)
}

/// The regularized, exponentially weighted least-squares solution that RLS
/// with forgetting factor `λ` computes recursively from `(θ₀, P₀)`:
/// `argmin Σ λ^{N−t} e_t² + λ^N (θ − θ₀)ᵀ P₀⁻¹ (θ − θ₀)`.
///
/// `p0` is row-major `n × n`, symmetric positive definite.
///
/// # Errors
///
/// As [`least_squares`] for `phi` and `y` (any `N ≥ 0` is allowed: the prior
/// makes the problem well posed); [`BatchError::Input`] with
/// [`BuildError::LengthMismatch`] / [`BuildError::NotPositiveDefinite`] for
/// `θ₀` or `P₀`, [`BuildError::InvalidForgettingFactor`] for `λ ∉ (0, 1]`.
///
/// # Examples
///
/// ```
/// use selftune_core::Estimator;
/// use selftune_rls::{batch, Rls};
///
/// let phi = [1.0, 0.0, 1.0, 1.0, 1.0, 2.0];
/// let y = [1.0, 2.5, 5.0];
/// let batch = batch::regularized(&phi, 2, &y, &[0.0, 0.0], &[10.0, 0.0, 0.0, 10.0], 1.0)?;
/// let mut rls = Rls::builder(2).initial_covariance_scalar(10.0).build()?;
/// for (row, &yt) in phi.chunks(2).zip(&y) { rls.update(row, yt)?; }
/// for (a, b) in batch.iter().zip(rls.parameters()) { assert!((a - b).abs() < 1e-12); }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn regularized(
    phi: &[f64],
    n: usize,
    y: &[f64],
    theta0: &[f64],
    p0: &[f64],
    forgetting_factor: f64,
) -> Result<Vec<f64>, BatchError> {
    let rows = check_problem(phi, n, y)?;
    check_len("theta0", n, theta0.len())?;
    if theta0.iter().any(|v| !v.is_finite()) {
        return Err(BuildError::NonFinite { field: "theta0" }.into());
    }
    check_len("p0", n * n, p0.len())?;
    let lambda = forgetting_factor;
    if !(lambda > 0.0 && lambda <= 1.0) {
        return Err(BuildError::InvalidForgettingFactor { value: lambda }.into());
    }
    let p0 = symmetric_from_row_major(p0, n, "p0")?;
    let llt = p0
        .llt(Side::Lower)
        .map_err(|_| BuildError::NotPositiveDefinite { field: "p0" })?;
    let mut l_inv = Mat::<f64>::identity(n, n);
    llt.L().solve_lower_triangular_in_place(&mut l_inv);
    let prior_w = lambda.powi(rows.min(i32::MAX as usize) as i32).sqrt();
    let m = rows + n;
    let weight = |t: usize| {
        lambda
            .powi((rows - 1 - t).min(i32::MAX as usize) as i32)
            .sqrt()
    };
    let a = Mat::from_fn(m, n, |i, j| {
        if i < rows {
            weight(i) * phi[i * n + j]
        } else {
            prior_w * l_inv.col_as_slice(j)[i - rows]
        }
    });
    let b: Vec<f64> = (0..m)
        .map(|i| {
            if i < rows {
                weight(i) * y[i]
            } else {
                let k = i - rows;
                prior_w
                    * (0..n)
                        .map(|j| l_inv.col_as_slice(j)[k] * theta0[j])
                        .sum::<f64>()
            }
        })
        .collect();
    let (theta, _, _) = qr_solve(&a, &b)?;
    Ok(theta)
}
