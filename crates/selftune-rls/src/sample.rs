//! The a-priori error of a sample with its checks, fused: what
//! [`Rls::update`](crate::rls::Rls) starts with.
//!
//! `ε = y − φᵀθ̂` after [`check_sample`](crate::kernel::check_sample) (the
//! length of `φ`, then the finiteness of `y` and of every `φᵢ`), with
//! `φᵀθ̂` summed as [`dot`](crate::kernel::dot): from zero, left to right,
//! so the result is the same bit for bit. Over arrays of a compile-time
//! length (`n ≤ 16`) the finiteness test is one sum, `y·0 + Σ φᵢ·0`, taken
//! in the same pass as the dot product: `±0` when every value is finite,
//! NaN as soon as one is not (`∞·0` and `NaN·0` are NaN) — no test and
//! jump per entry.

use selftune_core::Scalar;

use crate::kernel::{check_sample, dispatch, dot};

/// `y − φᵀθ̂` after the sample checks (see the [module docs](self)).
///
/// # Errors
///
/// Those of [`check_sample`]: [`RlsError::DimensionMismatch`](crate::RlsError::DimensionMismatch)
/// if `phi.len() != theta.len()`, else
/// [`RlsError::NonFiniteSample`](crate::RlsError::NonFiniteSample).
#[inline]
pub(crate) fn a_priori_error<T: Scalar>(
    theta: &[T],
    phi: &[T],
    y: T,
) -> Result<T, crate::RlsError> {
    dispatch!(phi.len(), fixed, dynamic, (theta, phi, y))
}

fn dynamic<T: Scalar>(theta: &[T], phi: &[T], y: T) -> Result<T, crate::RlsError> {
    check_sample(theta.len(), phi, y)?;
    Ok(y - dot(theta, phi))
}

#[inline]
fn fixed<T: Scalar, const N: usize>(theta: &[T], phi: &[T], y: T) -> Result<T, crate::RlsError> {
    let (Ok(t), Ok(p)) = (<&[T; N]>::try_from(theta), <&[T; N]>::try_from(phi)) else {
        return dynamic(theta, phi, y);
    };
    let mut zero = y * T::zero();
    let mut fit = T::zero();
    for (&ti, &pi) in t.iter().zip(p) {
        zero = zero + pi * T::zero();
        fit = fit + ti * pi;
    }
    if zero != T::zero() {
        return Err(crate::RlsError::NonFiniteSample);
    }
    Ok(y - fit)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::RlsError;
    use rand::{Rng, SeedableRng};

    /// Against the definition written out: the length check, `is_finite`
    /// on `y` and on each `φᵢ`, then `y − (((0 + θ₀φ₀) + θ₁φ₁) + …)` — bit
    /// for bit, for every dispatched length and one beyond (17: the
    /// dynamic path), with a non-finite value (±∞, NaN) put in `y` or in
    /// each position of `φ` in turn, and a `θ̂` of another length.
    #[test]
    fn equals_the_checks_and_the_left_to_right_sum() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(25);
        for n in 1..=17 {
            let theta: Vec<f64> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
            let phi: Vec<f64> = (0..n).map(|_| rng.random_range(-1e3..1e3)).collect();
            let y: f64 = rng.random_range(-1e3..1e3);
            let mut s = 0.0;
            for (t, p) in theta.iter().zip(&phi) {
                s += t * p;
            }
            let eps = a_priori_error(&theta, &phi, y).unwrap();
            assert_eq!(eps.to_bits(), (y - s).to_bits(), "n = {n}");
            for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
                let e = a_priori_error(&theta, &phi, bad);
                assert!(
                    matches!(e, Err(RlsError::NonFiniteSample)),
                    "n = {n}, y = {bad}"
                );
                for i in 0..n {
                    let mut p = phi.clone();
                    p[i] = bad;
                    let e = a_priori_error(&theta, &p, y);
                    assert!(
                        matches!(e, Err(RlsError::NonFiniteSample)),
                        "n = {n}, φ[{i}] = {bad}"
                    );
                }
            }
            let e = a_priori_error(&theta[..n - 1], &phi, y);
            assert!(
                matches!(e, Err(RlsError::DimensionMismatch { expected, found }) if expected == n - 1 && found == n),
                "n = {n}"
            );
        }
    }
}
