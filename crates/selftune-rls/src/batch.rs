//! Batch (offline) least squares by faer's QR factorization.
//!
//! [`least_squares`] solves `min_θ ‖Φθ − y‖²` with `Φ = Q R`, `θ̂ = R⁻¹ Qᵀ y`,
//! and reports the parameter covariance `σ̂² (ΦᵀΦ)⁻¹ = σ̂² R⁻¹ R⁻ᵀ` with
//! `σ̂² = ‖y − Φθ̂‖²/(N − n)`, and `cond(Φ) = σ_max/σ_min` from faer's singular
//! values.
//!
//! A problem is refused only when it is numerically rank deficient
//! ([`numerical_rank`]): the rank of the column-scaled `Φ D` (`D` makes each
//! column of unit 2-norm, so units do not matter) is the number of its
//! singular values above `max(N, n)·ε·σ_max`, the tolerance of numpy's
//! `matrix_rank` and LAPACK's `xGELSD` (Golub & Van Loan, *Matrix
//! Computations*, 4th ed., §5.4.1). Full-rank but poorly exciting data are
//! fitted: how poorly is a warning for the caller to give
//! ([`selftune_kernels::persistent_excitation`]), not a refusal. [`fit_arx`] builds `Φ` from input/output records, using only rows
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
    /// The singular values of the column-scaled `Φ D`, nonincreasing (the
    /// ones the rank test of [`numerical_rank`] compared with its tolerance).
    pub scaled_singular_values: Vec<f64>,
}

/// The numerical rank of a regressor matrix, by [`numerical_rank`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Rank {
    /// The number of singular values above `tolerance`.
    pub rank: usize,
    /// The number of columns `n` (full rank is `rank == n`).
    pub columns: usize,
    /// The singular values of the column-scaled matrix, nonincreasing.
    pub singular_values: Vec<f64>,
    /// `max(N, n)·ε·σ_max`.
    pub tolerance: f64,
}

impl Rank {
    /// Whether the matrix has full column rank.
    pub fn is_full(&self) -> bool {
        self.rank == self.columns
    }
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

/// faer's singular values of `a`, nonincreasing.
fn singular_values(a: MatRef<'_, f64>) -> Result<Vec<f64>, BatchError> {
    a.singular_values()
        .map_err(|_| BatchError::NumericalFailure {
            reason: "singular value decomposition did not converge",
        })
}

/// `σ_max/σ_min` of nonincreasing singular values (`∞` if `σ_min = 0`).
fn condition_of(sv: &[f64]) -> f64 {
    match (sv.first(), sv.last()) {
        (Some(&hi), Some(&lo)) if lo > 0.0 => hi / lo,
        _ => f64::INFINITY,
    }
}

/// The rank of `A D`, `D` scaling each column to unit 2-norm (a zero column
/// stays zero), with the tolerance `max(m, n)·ε·σ_max`.
fn rank_of(a: MatRef<'_, f64>) -> Result<Rank, BatchError> {
    let (m, n) = (a.nrows(), a.ncols());
    let norms: Vec<f64> = (0..n)
        .map(|j| (0..m).map(|i| a[(i, j)].powi(2)).sum::<f64>().sqrt())
        .collect();
    let scaled = Mat::from_fn(m, n, |i, j| {
        if norms[j] > 0.0 {
            a[(i, j)] / norms[j]
        } else {
            0.0
        }
    });
    let sv = singular_values(scaled.as_ref())?;
    let tolerance = m.max(n) as f64 * f64::EPSILON * sv.first().copied().unwrap_or(0.0);
    let rank = sv.iter().filter(|&&s| s > tolerance).count();
    Ok(Rank {
        rank,
        columns: n,
        singular_values: sv,
        tolerance,
    })
}

/// The numerical rank of `Φ` (row-major, `rows` rows of `n`, `rows = phi.len()/n`)
/// after scaling its columns to unit 2-norm: the number of singular values of
/// `Φ D` above `max(rows, n)·ε·σ_max` (numpy's `matrix_rank`, LAPACK's rule).
/// The [batch](self) fits refuse exactly the matrices this finds rank deficient.
///
/// # Errors
///
/// [`BatchError::Input`] with [`BuildError::ZeroParameters`],
/// [`BuildError::LengthMismatch`] if `phi.len()` is not a multiple of `n`, or
/// [`BuildError::NonFinite`]; [`BatchError::NumericalFailure`] if the SVD
/// does not converge.
///
/// # Examples
///
/// ```
/// use selftune_rls::batch;
///
/// // the second column is twice the first: rank 1 of 2
/// let phi = [1.0, 2.0, 2.0, 4.0, 3.0, 6.0];
/// let r = batch::numerical_rank(&phi, 2)?;
/// assert_eq!((r.rank, r.columns), (1, 2));
/// assert!(r.singular_values[1] <= r.tolerance);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn numerical_rank(phi: &[f64], n: usize) -> Result<Rank, BatchError> {
    if n == 0 {
        return Err(BuildError::ZeroParameters.into());
    }
    let rows = phi.len() / n;
    check_len("phi", rows * n, phi.len())?;
    if phi.iter().any(|v| !v.is_finite()) {
        return Err(BuildError::NonFinite { field: "phi" }.into());
    }
    let a = Mat::from_fn(rows, n, |i, j| phi[i * n + j]);
    rank_of(a.as_ref())
}

/// Solves `min ‖A θ − b‖²` by faer's QR; refuses a numerically rank-deficient
/// `A` ([`numerical_rank`]'s rule). Returns `θ`, `R⁻¹` (`n × n`), `cond(A)`
/// and the singular values of the column-scaled `A`.
#[allow(clippy::type_complexity)]
fn qr_solve(a: &Mat<f64>, b: &[f64]) -> Result<(Vec<f64>, Mat<f64>, f64, Vec<f64>), BatchError> {
    let (m, n) = (a.nrows(), a.ncols());
    let rank = rank_of(a.as_ref())?;
    if !rank.is_full() {
        return Err(BatchError::RankDeficient {
            rank: rank.rank,
            columns: n,
            singular_values: rank.singular_values,
            tolerance: rank.tolerance,
        });
    }
    let cond = condition_of(&singular_values(a.as_ref())?);
    let qr = a.qr();
    let rhs = Mat::from_fn(m, 1, |i, _| b[i]);
    let sol = qr.solve_lstsq(&rhs);
    let theta: Vec<f64> = (0..n).map(|i| sol.col_as_slice(0)[i]).collect();
    let r = qr.thin_R();
    let mut r_inv = Mat::<f64>::identity(n, n);
    r.solve_upper_triangular_in_place(&mut r_inv);
    Ok((theta, r_inv, cond, rank.singular_values))
}

/// Least squares `min_θ ‖Φθ − y‖²` for `Φ` given row-major (`y.len()` rows of `n`).
///
/// # Errors
///
/// [`BatchError::Input`] with [`BuildError::ZeroParameters`],
/// [`BuildError::LengthMismatch`] if `phi.len() != y.len()·n` or
/// [`BuildError::NonFinite`]; [`BatchError::NotEnoughRows`]
/// if `N ≤ n` (the residual variance needs `N > n`), [`BatchError::RankDeficient`]
/// if `Φ` is numerically rank deficient ([`numerical_rank`]).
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
    let (theta, r_inv, cond, scaled_singular_values) = qr_solve(&a, y)?;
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
        scaled_singular_values,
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
/// [`BatchError::RankDeficient`] if the regressors are numerically rank
/// deficient ([`numerical_rank`]: an input that does not excite the model in
/// some direction, such as a constant one with `nb ≥ 2`).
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
    if !orders.is_siso() {
        return Err(BuildError::InvalidOption {
            field: "orders",
            reason: "fit_arx takes one input; use fit_miso for several",
        }
        .into());
    }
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

/// Fits a MISO ARX model
/// `A(q⁻¹) y_t = Σ_i B_i(q⁻¹) u_{i,t−nk_i} (+ c)` (orders from
/// [`ArxOrders::miso`]) to records `inputs[i]` (one column per input) and
/// `y`, all of the same length, in absolute values: the operating point
/// `y0`, `u0[i]` is subtracted. Only samples `t ≥ max(na, nk_i + nb_i − 1)`,
/// whose regressor is complete, are used; an input with `nb_i = 0` has no
/// column (its record is still length-checked). `theta` follows
/// [`ArxOrders::parameter_name`]:
/// `[a1 … a_na, b0_u1 … b{nb_1−1}_u1, …, b0_um … (, c)]`. With one input it
/// is [`fit_arx`] with the operating point `(y0, u0[0])`.
///
/// The orders and records are checked before anything is allocated.
///
/// # Errors
///
/// [`BatchError::Input`] with
/// - [`BuildError::LengthMismatch`] naming `inputs` if
///   `inputs.len() != orders.n_inputs()`, `u0` if
///   `u0.len() != orders.n_inputs()`, `u` if a record's length differs from `y`'s;
/// - [`BuildError::InvalidOption`] naming `orders` for `nc > 0`;
/// - [`BuildError::NonFinite`] naming `operating_point`, `phi` or `y`;
///
/// [`BatchError::NotEnoughRows`] if fewer than `n + 1` complete rows remain
/// (orders too large for the records), [`BatchError::RankDeficient`] as
/// for [`fit_arx`] (for example two inputs that are the same signal).
///
/// # Examples
///
/// ```
/// use selftune_core::{ArxOrders, InputOrders};
/// use selftune_rls::batch;
///
/// // y_t = 0.5 y_{t−1} + u_{t−1} − 2 v_t
/// let u: Vec<f64> = (0..60).map(|t| ((t * 37) % 11) as f64 - 5.0).collect();
/// let v: Vec<f64> = (0..60).map(|t| ((t * 13) % 7) as f64 - 3.0).collect();
/// let mut y = vec![0.0; 60];
/// for t in 1..60 { y[t] = 0.5 * y[t - 1] + u[t - 1] - 2.0 * v[t]; }
/// let orders = ArxOrders::miso(1, &[InputOrders::new(1, 1), InputOrders::new(1, 0)], 0)?;
/// let fit = batch::fit_miso(orders, &[&u, &v], &y, 0.0, &[0.0, 0.0])?;
/// for (got, want) in fit.theta.iter().zip([-0.5, 1.0, -2.0]) {
///     assert!((got - want).abs() < 1e-10);
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn fit_miso(
    orders: ArxOrders,
    inputs: &[&[f64]],
    y: &[f64],
    y0: f64,
    u0: &[f64],
) -> Result<BatchFit, BatchError> {
    let m = orders.n_inputs();
    check_len("inputs", m, inputs.len())?;
    check_len("u0", m, u0.len())?;
    for u in inputs {
        check_len("u", y.len(), u.len())?;
    }
    if orders.nc() > 0 {
        return Err(BuildError::InvalidOption {
            field: "orders",
            reason: "batch least squares fits ARX models (nc = 0); use Els or Rml for ARMAX",
        }
        .into());
    }
    if !y0.is_finite() || u0.iter().any(|v| !v.is_finite()) {
        return Err(BuildError::NonFinite {
            field: "operating_point",
        }
        .into());
    }
    let n = orders.n_parameters();
    let first = orders.first_complete_sample();
    let rows = y.len().saturating_sub(first);
    if rows < n + 1 {
        return Err(BatchError::NotEnoughRows {
            rows,
            needed: n + 1,
        });
    }
    let mut phi = Vec::with_capacity(rows * n);
    let mut target = Vec::with_capacity(rows);
    for t in first..y.len() {
        for i in 1..=orders.na() {
            phi.push(-(y[t - i] - y0));
        }
        for (i, io) in orders.inputs().enumerate() {
            for j in 0..io.nb {
                phi.push(inputs[i][t - io.nk - j] - u0[i]);
            }
        }
        if orders.has_constant() {
            phi.push(1.0);
        }
        target.push(y[t] - y0);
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
    let (theta, ..) = qr_solve(&a, &b)?;
    Ok(theta)
}
