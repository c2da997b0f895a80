//! How well a record of regressors excites a model: the condition number of
//! its information matrix, one measure for the whole project.
//!
//! The information matrix of regressors `φ_1 … φ_N` is `M = ΦᵀΦ = Σ φ_t φ_tᵀ`.
//! Its columns are first scaled to unit diagonal (`S = D⁻¹ M D⁻¹`,
//! `D = diag(√M_ii)`: the correlation form), so that the measure does not
//! depend on the units of the signals, only on how nearly the regressors are
//! linearly dependent; then `κ₂(S) = λ_max(S)/λ_min(S)` from faer's
//! symmetric eigensolver. `κ = 1` for orthogonal regressors; a constant
//! input makes two lagged-input columns equal and `κ` infinite (or near
//! `1/ε`). The estimate `θ̂` is determined by the data to about
//! `κ·(noise/signal)`; above [`POOR_EXCITATION`] the data do not identify the
//! model.
//!
//! [`InformationMatrix`] accumulates `M` row by row without allocating (an
//! online monitor can keep one, with forgetting, and ask for its condition
//! now and then: the eigensolver is the only cost, `O(n³)`, and allocates).
//!
//! ## Reference
//!
//! L. Ljung, *System Identification: Theory for the User*, 2nd ed., §13.2
//! (informative experiments, persistence of excitation) and Söderström &
//! Stoica, *System Identification*, §5.4: a persistently exciting input of
//! order `n` makes the `n × n` covariance of the lagged inputs nonsingular.

use alloc::vec;
use alloc::vec::Vec;
use faer::{Mat, Side};
#[cfg(not(feature = "std"))]
use num_traits::Float;

use crate::BatchError;

/// The condition number of the scaled information matrix above which the
/// data are said not to excite the model: 10⁸ (the estimate then loses about
/// eight significant digits to the data's near-dependence; `selftune
/// identify` warns, and its batch method refuses).
pub const POOR_EXCITATION: f64 = 1.0e8;

/// The information matrix `M = Σ w_t φ_t φ_tᵀ` of `n` regressors, accumulated
/// row by row.
///
/// # Examples
///
/// ```
/// use selftune_rls::excitation::InformationMatrix;
///
/// let mut m = InformationMatrix::new(2);
/// for t in 0..100 {
///     let x = (t as f64 * 0.3).sin();
///     m.add(&[1.0, x], 1.0);
/// }
/// assert!(m.condition_number()? < 10.0);
/// // A regressor that repeats another: no excitation along their difference.
/// let mut m = InformationMatrix::new(2);
/// for _ in 0..100 {
///     m.add(&[1.0, 1.0], 1.0);
/// }
/// assert!(m.condition_number()? > selftune_rls::excitation::POOR_EXCITATION);
/// # Ok::<(), selftune_rls::BatchError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct InformationMatrix {
    n: usize,
    m: Vec<f64>,
    rows: usize,
}

impl InformationMatrix {
    /// The empty information matrix of `n` regressors (`M = 0`).
    pub fn new(n: usize) -> Self {
        Self {
            n,
            m: vec![0.0; n * n],
            rows: 0,
        }
    }

    /// Adds `w·φφᵀ` (no allocation).
    ///
    /// # Panics
    ///
    /// If `phi.len()` is not the `n` of [`new`](Self::new).
    #[track_caller]
    pub fn add(&mut self, phi: &[f64], w: f64) {
        assert_eq!(phi.len(), self.n, "a regressor of the wrong length");
        for (i, &pi) in phi.iter().enumerate() {
            for (j, &pj) in phi.iter().enumerate() {
                self.m[i * self.n + j] += w * pi * pj;
            }
        }
        self.rows += 1;
    }

    /// Scales `M` by `lambda` (exponential forgetting of an online monitor).
    pub fn forget(&mut self, lambda: f64) {
        self.m.iter_mut().for_each(|v| *v *= lambda);
    }

    /// The rows added.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// `M`, row-major `n × n`.
    pub fn matrix(&self) -> &[f64] {
        &self.m
    }

    /// `κ₂` of the unit-diagonal scaled `M` (see the [module](self)):
    /// `∞` if a regressor was always zero or `M` is singular.
    ///
    /// # Errors
    ///
    /// [`BatchError::NumericalFailure`] if a value is not finite or the
    /// eigensolver does not converge.
    pub fn condition_number(&self) -> Result<f64, BatchError> {
        condition_of_information(&self.m, self.n)
    }
}

/// `κ₂` of the unit-diagonal scaling of the symmetric `n × n` information
/// matrix `m` (row-major): `λ_max/λ_min`, `∞` when `λ_min ≤ 0` or a diagonal
/// entry is zero.
///
/// # Errors
///
/// [`BatchError::NumericalFailure`] if `m.len() != n²`, a value is not finite
/// or the eigensolver does not converge.
///
/// # Examples
///
/// ```
/// use selftune_rls::excitation::condition_of_information;
///
/// // diag(1, 4) is orthogonal: κ = 1 after scaling, whatever the units.
/// assert_eq!(condition_of_information(&[1.0, 0.0, 0.0, 4.0], 2)?, 1.0);
/// // Correlation 0.5 between two regressors: eigenvalues 1.5 and 0.5.
/// let k = condition_of_information(&[4.0, 1.0, 1.0, 1.0], 2)?;
/// assert!((k - 3.0).abs() < 1e-12);
/// # Ok::<(), selftune_rls::BatchError>(())
/// ```
pub fn condition_of_information(m: &[f64], n: usize) -> Result<f64, BatchError> {
    let fail = |reason| BatchError::NumericalFailure { reason };
    if m.len() != n * n || n == 0 {
        return Err(fail("the information matrix is not n × n"));
    }
    if m.iter().any(|v| !v.is_finite()) {
        return Err(fail("the information matrix is not finite"));
    }
    let d: Vec<f64> = (0..n).map(|i| m[i * n + i]).collect();
    if d.iter().any(|&v| v <= 0.0) {
        return Ok(f64::INFINITY);
    }
    let s = Mat::from_fn(n, n, |i, j| {
        // Symmetrized, so that rounding in `m` cannot make `s` unsymmetric.
        0.5 * (m[i * n + j] + m[j * n + i]) / (d[i].sqrt() * d[j].sqrt())
    });
    let ev = s
        .self_adjoint_eigenvalues(Side::Lower)
        .map_err(|_| fail("eigenvalue decomposition did not converge"))?;
    let (lo, hi) = (ev[0], ev[n - 1]);
    Ok(if lo > 0.0 { hi / lo } else { f64::INFINITY })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against an independent reference: κ₂(ΦᵀΦ) = cond₂(Φ)², with cond₂(Φ)
    /// from faer's singular values of Φ (columns scaled to unit norm first).
    #[test]
    fn condition_is_the_squared_condition_of_the_scaled_regressors() {
        let n = 3;
        let rows: Vec<[f64; 3]> = (0..50)
            .map(|t| {
                let t = t as f64;
                [
                    1.0,
                    (0.4 * t).sin() * 100.0,
                    0.9 * (0.4 * t).sin() + 0.1 * (1.3 * t).cos(),
                ]
            })
            .collect();
        let mut m = InformationMatrix::new(n);
        for r in &rows {
            m.add(r, 1.0);
        }
        let norms: Vec<f64> = (0..n)
            .map(|j| rows.iter().map(|r| r[j] * r[j]).sum::<f64>().sqrt())
            .collect();
        let phi = Mat::from_fn(rows.len(), n, |i, j| rows[i][j] / norms[j]);
        let sv = phi.singular_values().unwrap();
        let want = (sv[0] / sv[n - 1]).powi(2);
        let got = m.condition_number().unwrap();
        assert!((got / want - 1.0).abs() < 1e-9, "{got} vs {want}");
        assert!(got > 10.0, "the regressors are correlated: {got}");
        // A zero column and bad input.
        assert_eq!(
            condition_of_information(&[1.0, 0.0, 0.0, 0.0], 2).unwrap(),
            f64::INFINITY
        );
        assert!(condition_of_information(&[1.0, 0.0, 0.0], 2).is_err());
        assert!(condition_of_information(&[f64::NAN, 0.0, 0.0, 1.0], 2).is_err());
        let mut f = m.clone();
        f.forget(0.5);
        assert!((f.condition_number().unwrap() - got).abs() < 1e-6 * got);
    }
}
