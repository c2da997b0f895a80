//! The exact condition number of an information matrix, by faer's
//! symmetric eigensolver: the reference the project's one excitation
//! measure, [`selftune_kernels::persistent_excitation`], is checked against (and the
//! cross-check column of `selftune identify`'s excitation report).
//!
//! The verdict "poorly excited" comes from the project's one measure `m` (the
//! inverse Frobenius condition number of the unit-diagonal scaled
//! information matrix `S`, `m ≤ 1/κ₂(S) ≤ n·m`, with its threshold
//! [`DEFAULT_THRESHOLD`](selftune_kernels::persistent_excitation::DEFAULT_THRESHOLD)); this
//! module gives `κ₂(S) = λ_max(S)/λ_min(S)` itself, `O(n³)` and allocating,
//! for reports and tests.
//!
//! ## Reference
//!
//! L. Ljung, *System Identification: Theory for the User*, 2nd ed., §13.2
//! (informative experiments, persistence of excitation) and Söderström &
//! Stoica, *System Identification*, §5.4: a persistently exciting input of
//! order `n` makes the `n × n` covariance of the lagged inputs nonsingular.

use alloc::vec::Vec;
use faer::{Mat, Side};
#[cfg(not(feature = "std"))]
use num_traits::Float;

use crate::BatchError;

/// `κ₂` of the unit-diagonal scaling of the symmetric `n × n` information
/// matrix `m` (row-major; the lower triangle is read, as
/// [`ExcitationWindow::matrix`](selftune_kernels::persistent_excitation::ExcitationWindow::matrix)
/// keeps it): `λ_max/λ_min`, `∞` when `λ_min ≤ 0` or a diagonal entry is zero.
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
/// let k = condition_of_information(&[4.0, 0.0, 1.0, 1.0], 2)?;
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
        let (i, j) = if j <= i { (i, j) } else { (j, i) };
        m[i * n + j] / (d[i].sqrt() * d[j].sqrt())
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
    use alloc::vec;
    use selftune_kernels::persistent_excitation::{excitation_measure, ExcitationWindow, Window};

    /// The exact κ₂ against an independent reference: κ₂(ΦᵀΦ) = cond₂(Φ)²,
    /// with cond₂(Φ) from faer's singular values of Φ (columns scaled to unit
    /// norm first).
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
        let mut m = ExcitationWindow::new(n, Window::Unbounded, vec![0.0; 27]).unwrap();
        for r in &rows {
            m.add(r);
        }
        let norms: Vec<f64> = (0..n)
            .map(|j| rows.iter().map(|r| r[j] * r[j]).sum::<f64>().sqrt())
            .collect();
        let phi = Mat::from_fn(rows.len(), n, |i, j| rows[i][j] / norms[j]);
        let sv = phi.singular_values().unwrap();
        let want = (sv[0] / sv[n - 1]).powi(2);
        let got = condition_of_information(m.matrix(), n).unwrap();
        assert!((got / want - 1.0).abs() < 1e-9, "{got} vs {want}");
        assert!(got > 10.0, "the regressors are correlated: {got}");
        // A zero column and bad input.
        assert_eq!(
            condition_of_information(&[1.0, 0.0, 0.0, 0.0], 2).unwrap(),
            f64::INFINITY
        );
        assert!(condition_of_information(&[1.0, 0.0, 0.0], 2).is_err());
        assert!(condition_of_information(&[f64::NAN, 0.0, 0.0, 1.0], 2).is_err());
    }

    /// A small xorshift generator (deterministic).
    fn uniform(seed: &mut u64) -> f64 {
        *seed ^= *seed << 13;
        *seed ^= *seed >> 7;
        *seed ^= *seed << 17;
        (*seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }

    /// The core's one excitation measure `m` against the exact eigenvalues
    /// (faer): `m ≤ 1/κ₂ ≤ n·m`, the bound its docs state, on 400 random
    /// information matrices (n = 1…9, random regressors with random scales
    /// and correlations, over exponential and unbounded windows).
    #[test]
    fn the_core_measure_is_within_its_stated_bound_of_the_exact_inverse_condition() {
        let mut seed = 0x2545_F491_4F6C_DD1D_u64;
        let mut tightest = f64::INFINITY;
        for case in 0..400 {
            let n = 1 + case % 9;
            let window = if case % 2 == 0 {
                Window::Samples(50)
            } else {
                Window::Unbounded
            };
            let mut w = ExcitationWindow::new(n, window, vec![0.0; 3 * n * n]).unwrap();
            let scale: Vec<f64> = (0..n)
                .map(|_| 10f64.powf(6.0 * uniform(&mut seed)))
                .collect();
            let mix = 2.0 * uniform(&mut seed) + 1.0; // how strongly the columns are shared
            let mut phi = vec![0.0; n];
            for _ in 0..(n + 30) {
                let common = uniform(&mut seed);
                for (j, p) in phi.iter_mut().enumerate() {
                    *p = scale[j] * (mix * common + uniform(&mut seed));
                }
                w.add(&phi);
            }
            let exact = 1.0 / condition_of_information(w.matrix(), n).unwrap();
            let m = w.measure();
            assert!(m > 0.0, "case {case}: {m}");
            assert!(
                m <= exact * (1.0 + 1e-9),
                "case {case} n {n}: {m} > 1/κ = {exact}"
            );
            assert!(
                n as f64 * m >= exact * (1.0 - 1e-9),
                "case {case} n {n}: n·{m} < {exact}"
            );
            tightest = tightest.min(exact / m);
        }
        // The bound is attained in places: some cases have m close to 1/κ.
        assert!(tightest < 1.5, "{tightest}");
    }

    /// A constant input: two lagged inputs of an ARX(2, 3) regressor are
    /// equal, the exact κ₂ is infinite (or about 1/ε) and the measure is
    /// below the default threshold; the same loop driven by a PRBS is far
    /// above it, and within the bound of the exact value.
    #[test]
    fn a_constant_input_window_is_poor_by_both_and_a_prbs_is_not() {
        use selftune_kernels::persistent_excitation::DEFAULT_THRESHOLD;
        let n = 5;
        for prbs in [false, true] {
            let mut w = ExcitationWindow::new(n, Window::Samples(200), vec![0.0; 75]).unwrap();
            let (mut y, mut u) = ([0.0f64; 3], [0.0f64; 4]);
            let mut seed = 7u64;
            for t in 0..1000 {
                let u_now = match prbs {
                    true if uniform(&mut seed) > 0.0 => 1.5,
                    true => 0.5,
                    false => 1.0,
                };
                u.rotate_right(1);
                u[0] = u_now;
                y.rotate_right(1);
                y[0] = 1.5 * y[1] - 0.7 * y[2]
                    + 0.5 * u[1]
                    + 0.3 * u[2]
                    + 0.1 * u[3]
                    + 1e-4 * uniform(&mut seed);
                if t > 3 {
                    w.add(&[-y[1], -y[2], u[1], u[2], u[3]]);
                }
            }
            let kappa = condition_of_information(w.matrix(), n).unwrap();
            let m = w.measure();
            let mut scratch = vec![0.0; 2 * n * n];
            assert_eq!(m, excitation_measure(w.matrix(), n, &mut scratch));
            if prbs {
                // measured: m 7.3e-4, κ 1.4e3
                assert!(m > 1e-5 && kappa < 1e5, "PRBS: m {m}, κ {kappa}");
                assert!(m <= 1.0 / kappa && n as f64 * m >= 1.0 / kappa);
            } else {
                assert!(m < DEFAULT_THRESHOLD, "constant: m {m}");
                assert!(kappa > 1e12, "constant: κ {kappa}");
                assert!(m <= 1.0 / kappa + 1e-300);
            }
        }
    }
}
