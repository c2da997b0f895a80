//! Polynomials in `q⁻¹`: the Schur–Cohn stability test.
//!
//! A polynomial `P(q⁻¹) = p0 + p1 q⁻¹ + … + p_n q⁻ⁿ` is *Schur stable with
//! radius `r`* when every root of `zⁿ P(z⁻¹) = p0 zⁿ + p1 zⁿ⁻¹ + … + p_n`
//! lies strictly inside the circle `|z| < r`. With `r = 1` this is the
//! stability of the filter `1/P(q⁻¹)` (a noise polynomial `C`, a closed-loop
//! characteristic polynomial); with `r < 1` it is a stability margin.
//!
//! [`is_schur_stable`] runs the Schur–Cohn (Jury) recursion — no root finder,
//! no allocation, `O(n²)` multiply–adds — so estimators and control laws can
//! call it at every step.

use selftune_core::Scalar;

/// The largest degree [`is_schur_stable`] accepts (its stack buffer holds
/// `MAX_DEGREE + 1` coefficients); longer polynomials go through
/// [`is_schur_stable_in`] with a caller-provided buffer.
pub const MAX_DEGREE: usize = 128;

/// Whether every root of `zⁿ P(z⁻¹)`, `P = poly[0] + poly[1] q⁻¹ + … + poly[n] q⁻ⁿ`,
/// lies strictly inside `|z| < radius`.
///
/// Returns `false` when `poly[0]` is zero, when a coefficient is not finite,
/// or when `radius` is not finite and positive. An empty `poly` or a constant
/// (`n = 0`, nonzero) has no roots and is stable. Trailing zero coefficients
/// are roots at `z = 0`.
///
/// The test is the Schur–Cohn recursion (the step-down of Levinson's
/// algorithm): with `a = P` scaled to the unit circle (`a_k = p_k / rᵏ`),
/// the reflection coefficient `κ = a_n / a_0` must satisfy `|κ| < 1`, and the
/// polynomial of one degree less, `a'_i = a_i − κ a_{n−i}`, must pass the
/// same test. `P` is Schur stable exactly when every `|κ| < 1`.
///
/// # Panics
///
/// If `poly.len() > MAX_DEGREE + 1`; use [`is_schur_stable_in`] for those.
///
/// # Examples
///
/// ```
/// use selftune_kernels::schur_cohn::is_schur_stable;
///
/// // C = 1 − 1.5 q⁻¹ + 0.7 q⁻²: roots 0.75 ± 0.37i, |z| ≈ 0.84.
/// assert!(is_schur_stable(&[1.0, -1.5, 0.7], 1.0));
/// assert!(!is_schur_stable(&[1.0, -1.5, 0.7], 0.8));
/// // C = 1 − 2.5 q⁻¹ + q⁻² = (1 − 2 q⁻¹)(1 − 0.5 q⁻¹): a root at z = 2.
/// assert!(!is_schur_stable(&[1.0, -2.5, 1.0], 1.0));
/// assert!(is_schur_stable::<f64>(&[1.0], 1.0));
/// ```
#[track_caller]
pub fn is_schur_stable<T: Scalar>(poly: &[T], radius: T) -> bool {
    assert!(
        poly.len() <= MAX_DEGREE + 1,
        "polynomial of degree {} exceeds the stack buffer's {MAX_DEGREE}",
        poly.len().saturating_sub(1)
    );
    let mut buf = [T::zero(); MAX_DEGREE + 1];
    is_schur_stable_in(poly, radius, &mut buf[..poly.len()])
}

/// [`is_schur_stable`] with a caller-provided scratch buffer, for any degree.
///
/// `scratch` is overwritten.
///
/// # Panics
///
/// If `scratch.len() < poly.len()`.
///
/// # Examples
///
/// ```
/// use selftune_kernels::schur_cohn::is_schur_stable_in;
///
/// let mut scratch = vec![0.0; 3];
/// assert!(is_schur_stable_in(&[1.0, 0.0, 0.25], 1.0, &mut scratch)); // z = ±0.5i
/// ```
#[track_caller]
pub fn is_schur_stable_in<T: Scalar>(poly: &[T], radius: T, scratch: &mut [T]) -> bool {
    assert!(
        scratch.len() >= poly.len(),
        "scratch of length {} is shorter than the polynomial's {} coefficients",
        scratch.len(),
        poly.len()
    );
    if !(radius.is_finite() && radius > T::zero()) {
        return false;
    }
    if poly.is_empty() {
        return true;
    }
    let a = &mut scratch[..poly.len()];
    let inv_r = T::one() / radius;
    let mut scale = T::one();
    for (dst, &p) in a.iter_mut().zip(poly) {
        if !p.is_finite() {
            return false;
        }
        *dst = p * scale;
        scale = scale * inv_r;
    }
    if a[0] == T::zero() || a.iter().any(|v| !v.is_finite()) {
        return false;
    }
    let mut n = a.len() - 1;
    while n > 0 {
        let k = a[n] / a[0];
        if k.is_nan() || k.abs() >= T::one() {
            return false;
        }
        // a'_i = a_i − κ a_{n−i} for i = 0 … n − 1, in place by pairs (i, n − i).
        let (mut i, mut j) = (0, n);
        while i < j {
            let (ai, aj) = (a[i], a[j]);
            a[i] = ai - k * aj;
            a[j] = aj - k * ai;
            i += 1;
            j -= 1;
        }
        if i == j {
            a[i] = a[i] - k * a[i];
        }
        n -= 1;
        // Normalise so a'_0 = 1 (1 − κ² > 0 keeps the sign) and the
        // recursion stays well scaled at high degree.
        let lead = a[0];
        for v in a[..=n].iter_mut() {
            *v = *v / lead;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The coefficients of ∏ (1 − r_k q⁻¹) for real roots r_k.
    fn from_roots(roots: &[f64], out: &mut [f64]) -> usize {
        out.fill(0.0);
        out[0] = 1.0;
        for (d, &r) in roots.iter().enumerate() {
            for i in (1..=d + 1).rev() {
                out[i] -= r * out[i - 1];
            }
        }
        roots.len() + 1
    }

    #[test]
    fn real_roots_against_their_moduli() {
        let cases: &[&[f64]] = &[
            &[0.5],
            &[-0.99],
            &[1.01],
            &[0.9, -0.8, 0.3],
            &[0.9, -0.8, 1.2],
            &[0.0, 0.0, 0.5],
            &[0.95, 0.95, 0.95, 0.95],
            &[-0.3, 0.2, 0.1, -0.999, 0.7],
        ];
        let mut c = [0.0; 8];
        for roots in cases {
            let n = from_roots(roots, &mut c);
            let max = roots.iter().fold(0.0f64, |m, r| m.max(r.abs()));
            for radius in [0.5, 0.96, 1.0, 1.5] {
                assert_eq!(
                    is_schur_stable(&c[..n], radius),
                    max < radius,
                    "roots {roots:?} radius {radius}"
                );
            }
        }
    }

    #[test]
    fn complex_pairs_and_scaling() {
        // (1 − 2ρ cos ω q⁻¹ + ρ² q⁻²): a pair of modulus ρ.
        for rho in [0.3, 0.8, 0.99, 1.0, 1.01, 1.7] {
            for w in [0.1, 1.0, 2.5] {
                let c = [1.0, -2.0 * rho * f64::cos(w), rho * rho];
                assert_eq!(is_schur_stable(&c, 1.0), rho < 1.0, "rho {rho} w {w}");
                // Scaling the leading coefficient does not move roots.
                let c3 = [3.0 * c[0], 3.0 * c[1], 3.0 * c[2]];
                assert_eq!(is_schur_stable(&c3, 1.0), rho < 1.0);
                let cf = [c[0] as f32, c[1] as f32, c[2] as f32];
                if (rho - 1.0f64).abs() > 1e-3 {
                    assert_eq!(is_schur_stable(&cf, 1.0f32), rho < 1.0);
                }
            }
        }
    }

    #[test]
    fn degenerate_inputs() {
        assert!(is_schur_stable::<f64>(&[], 1.0));
        assert!(is_schur_stable(&[2.0], 1.0));
        assert!(!is_schur_stable(&[0.0, 1.0], 1.0));
        assert!(!is_schur_stable(&[1.0, f64::NAN], 1.0));
        assert!(!is_schur_stable(&[1.0, 0.1], 0.0));
        assert!(!is_schur_stable(&[1.0, 0.1], f64::INFINITY));
        assert!(!is_schur_stable(&[1.0, 0.1], f64::NAN));
    }
}
