//! The Schur–Cohn (Jury) stability test: are all roots of a polynomial
//! inside a radius? Decided from the coefficients, without a root finder.

use selftune_core::Scalar;

/// The largest degree [`schur_stable`] takes (the scratch is on the stack).
pub const MAX_DEGREE: usize = 64;

/// Whether every root of `z^n P(z⁻¹)`, with `P(q⁻¹) = p₀ + p₁q⁻¹ + … + pₙq⁻ⁿ`
/// the coefficients `poly` (the convention of `A(q⁻¹)`, `B(q⁻¹)`), lies
/// strictly inside `|z| < radius`.
///
/// The Schur–Cohn step-down recursion: with `k = pₙ/p₀` (the polynomial
/// scaled by `radius`), the roots are inside iff `|k| < 1` and those of
/// `(P − k P*)/z` are, `P*` the reversed polynomial. `n` divisions and `n²/2`
/// multiply–adds; no allocation.
///
/// A constant (`n = 0`, `p₀ ≠ 0`) has no roots: `true`. A zero leading
/// coefficient, a non-finite coefficient, a degree above [`MAX_DEGREE`] or a
/// radius that is not positive and finite give `false` (not stable: the test
/// cannot vouch for it).
///
/// # Examples
///
/// `1 − 1.5q⁻¹ + 0.56q⁻²` has the roots 0.7 and 0.8:
///
/// ```
/// use selftune_control::supervisor::schur_stable;
///
/// let a = [1.0, -1.5, 0.56];
/// assert!(schur_stable(&a, 1.0));
/// assert!(schur_stable(&a, 0.81));
/// assert!(!schur_stable(&a, 0.79));
/// ```
///
/// ## Reference
///
/// E. I. Jury, *Theory and Application of the z-Transform Method*, Wiley,
/// 1964, ch. 3; Åström & Wittenmark, *Computer-Controlled Systems*, 3rd ed.,
/// §3.3 (the Jury table).
pub fn schur_stable<T: Scalar>(poly: &[T], radius: T) -> bool {
    let Some(n) = poly.len().checked_sub(1) else {
        return false;
    };
    if n > MAX_DEGREE || !(radius > T::zero() && radius.is_finite()) {
        return false;
    }
    let mut c = [T::zero(); MAX_DEGREE + 1];
    // p(r z) / r^n: the coefficient of z^(n−i) is p_i / r^i.
    let mut scale = T::one();
    for (ci, &pi) in c.iter_mut().zip(poly) {
        if !pi.is_finite() {
            return false;
        }
        *ci = pi * scale;
        scale = scale / radius;
    }
    if c[0] == T::zero() {
        return false;
    }
    let mut m = n;
    while m > 0 {
        let k = c[m] / c[0];
        if k.is_nan() || k.abs() >= T::one() {
            return false;
        }
        // (P − k P*)/z: q_i = c_i − k c_{m−i}, i = 0..m−1 (from the old values).
        let old = c;
        for i in 0..m {
            c[i] = old[i] - k * old[m - i];
        }
        m -= 1;
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The coefficients (in q⁻¹) of Π (1 − r_i q⁻¹) times a gain.
    fn from_roots(gain: f64, roots: &[f64], pairs: &[(f64, f64)]) -> Vec<f64> {
        let mut p = vec![gain];
        let mul = |p: &mut Vec<f64>, f: &[f64]| {
            let mut out = vec![0.0; p.len() + f.len() - 1];
            for (i, a) in p.iter().enumerate() {
                for (j, b) in f.iter().enumerate() {
                    out[i + j] += a * b;
                }
            }
            *p = out;
        };
        for &r in roots {
            mul(&mut p, &[1.0, -r]);
        }
        // A complex pair ρe^{±iφ}: 1 − 2ρcosφ q⁻¹ + ρ² q⁻².
        for &(rho, phi) in pairs {
            mul(&mut p, &[1.0, -2.0 * rho * phi.cos(), rho * rho]);
        }
        p
    }

    /// Against the roots the polynomial was built from (an independent
    /// reference): stable iff the largest modulus is below the radius.
    #[test]
    fn agrees_with_the_roots_it_was_built_from() {
        let mut seed = 0x2545_F491_4F6C_DD1D_u64;
        let mut uniform = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut disagreements = 0;
        for case in 0..4000 {
            let n_real = case % 5;
            let n_pairs = (case / 5) % 3;
            let roots: Vec<f64> = (0..n_real).map(|_| 2.4 * uniform() - 1.2).collect();
            let pairs: Vec<(f64, f64)> = (0..n_pairs)
                .map(|_| (1.2 * uniform(), std::f64::consts::PI * uniform()))
                .collect();
            let radius = 0.5 + 0.6 * uniform();
            let largest = roots
                .iter()
                .map(|r| r.abs())
                .chain(pairs.iter().map(|p| p.0))
                .fold(0.0, f64::max);
            // Skip a root within 1e-6 of the circle (decided by rounding).
            if (largest - radius).abs() < 1e-6 {
                continue;
            }
            let p = from_roots(0.5 + uniform(), &roots, &pairs);
            if schur_stable(&p, radius) != (largest < radius) {
                disagreements += 1;
            }
        }
        assert_eq!(disagreements, 0);
    }

    #[test]
    fn degenerate_polynomials_are_not_vouched_for() {
        assert!(schur_stable(&[2.0], 1.0));
        assert!(!schur_stable::<f64>(&[], 1.0));
        assert!(!schur_stable(&[0.0, 1.0], 1.0));
        assert!(!schur_stable(&[1.0, f64::NAN], 1.0));
        assert!(!schur_stable(&[1.0, 0.5], 0.0));
        // A root on the circle is not inside it.
        assert!(!schur_stable(&[1.0, -1.0], 1.0));
        assert!(!schur_stable(&vec![1.0; MAX_DEGREE + 2], 1.0));
    }
}
