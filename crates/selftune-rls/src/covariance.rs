//! The initial covariance `P₀` and its validation by faer factorizations.
//!
//! `P₀` is given as `α·I`, as a diagonal, or as a full symmetric positive
//! definite matrix (row-major). A full `P₀` is checked for symmetry (to a
//! relative `1e-12`, then symmetrized exactly) and for positive definiteness by
//! a faer Cholesky factorization `P₀ = L Lᵀ`, computed in `f64` whatever the
//! estimator's scalar.

use alloc::vec::Vec;
use faer::{Mat, Side};
use selftune_core::Scalar;

use crate::kernel::{from_f64, to_f64, to_f64_mat};
use crate::{BuildError, RlsError};

/// How the initial covariance `P₀` is given.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum InitialCovariance<T> {
    /// `α·I`.
    Scalar(T),
    /// `diag(d)`.
    Diagonal(Vec<T>),
    /// A full matrix, row-major.
    Full(Vec<T>),
}

impl<T: Scalar> InitialCovariance<T> {
    /// Builds `P₀` (`n × n`), exactly symmetric, or says why it cannot.
    pub(crate) fn build(&self, n: usize, field: &'static str) -> Result<Mat<T>, BuildError> {
        match self {
            InitialCovariance::Scalar(alpha) => {
                let a = *alpha;
                if !a.is_finite() {
                    return Err(BuildError::NonFinite { field });
                }
                if a <= T::zero() {
                    return Err(BuildError::NotPositiveDefinite { field });
                }
                Ok(Mat::from_fn(
                    n,
                    n,
                    |i, j| if i == j { a } else { T::zero() },
                ))
            }
            InitialCovariance::Diagonal(d) => {
                check_len(field, n, d.len())?;
                if d.iter().any(|v| !v.is_finite()) {
                    return Err(BuildError::NonFinite { field });
                }
                if d.iter().any(|&v| v <= T::zero()) {
                    return Err(BuildError::NotPositiveDefinite { field });
                }
                Ok(Mat::from_fn(
                    n,
                    n,
                    |i, j| if i == j { d[i] } else { T::zero() },
                ))
            }
            InitialCovariance::Full(m) => {
                check_len(field, n * n, m.len())?;
                let p = symmetric_from_row_major(m, n, field)?;
                check_positive_definite(&p, field)?;
                Ok(p)
            }
        }
    }
}

pub(crate) fn check_len(
    field: &'static str,
    expected: usize,
    found: usize,
) -> Result<(), BuildError> {
    if expected != found {
        return Err(BuildError::LengthMismatch {
            field,
            expected,
            found,
        });
    }
    Ok(())
}

/// A row-major matrix as an exactly symmetric faer matrix (`(A + Aᵀ)/2`),
/// refusing non-finite entries and asymmetry beyond `1e-12` relative.
pub(crate) fn symmetric_from_row_major<T: Scalar>(
    m: &[T],
    n: usize,
    field: &'static str,
) -> Result<Mat<T>, BuildError> {
    if m.iter().any(|v| !v.is_finite()) {
        return Err(BuildError::NonFinite { field });
    }
    let max_abs = m.iter().fold(0.0f64, |s, &v| s.max(to_f64(v).abs()));
    for i in 0..n {
        for j in 0..i {
            let (a, b) = (to_f64(m[i * n + j]), to_f64(m[j * n + i]));
            if (a - b).abs() > 1e-12 * max_abs {
                return Err(BuildError::NotSymmetric { field });
            }
        }
    }
    let half = from_f64::<T>(0.5);
    Ok(Mat::from_fn(n, n, |i, j| {
        if i == j {
            m[i * n + i]
        } else {
            // the same expression for (i, j) and (j, i): exactly symmetric
            let (a, b) = if i < j {
                (m[i * n + j], m[j * n + i])
            } else {
                (m[j * n + i], m[i * n + j])
            };
            (a + b) * half
        }
    }))
}

/// Positive definiteness by a faer Cholesky factorization (in `f64`).
pub(crate) fn check_positive_definite<T: Scalar>(
    p: &Mat<T>,
    field: &'static str,
) -> Result<(), BuildError> {
    let p64 = to_f64_mat(p);
    match p64.llt(Side::Lower) {
        Ok(_) => Ok(()),
        Err(_) => Err(BuildError::NotPositiveDefinite { field }),
    }
}

/// Positive semi-definiteness by faer's symmetric eigenvalues (in `f64`):
/// the smallest eigenvalue must be ≥ `−1e-12·max|λ|`.
pub(crate) fn check_positive_semidefinite<T: Scalar>(
    p: &Mat<T>,
    field: &'static str,
) -> Result<(), BuildError> {
    let p64 = to_f64_mat(p);
    let ev =
        p64.self_adjoint_eigenvalues(Side::Lower)
            .map_err(|_| BuildError::NumericalFailure {
                field,
                reason: "eigenvalue decomposition did not converge",
            })?;
    let max = ev.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    if ev.iter().any(|&v| v < -1e-12 * max) {
        return Err(BuildError::NotPositiveDefinite { field });
    }
    Ok(())
}

/// The eigenvalues of a symmetric matrix, nondecreasing, by faer (in `f64`).
pub(crate) fn eigenvalues<T: Scalar>(p: &Mat<T>) -> Result<Vec<f64>, RlsError> {
    to_f64_mat(p)
        .self_adjoint_eigenvalues(Side::Lower)
        .map_err(|_| RlsError::NumericalFailure {
            reason: "eigenvalue decomposition did not converge",
        })
}
