//! Polynomials in the backward shift `q⁻¹`, stored as coefficient slices
//! `[p0, p1, …]` for `p0 + p1 q⁻¹ + …`.
//!
//! The d-step predictor of an ARX model `A y_t = q^{−d} B u_t + c + e_t`
//! comes from the identity
//!
//! ```text
//! A(q⁻¹) F(q⁻¹) + q^{−d} G(q⁻¹) = 1,   deg F = d − 1 (f0 = 1),   deg G = na − 1,
//! ```
//!
//! solved exactly by long division of 1 by `A`: `F` is the first `d` terms
//! of `1/A` and `G` what is left over. Multiplying the model by `F` gives
//! `y_{t+d} = G y_t + F B u_t + F(1) c + F e_{t+d}`, whose predictable part is
//! `ŷ_{t+d|t} = G y_t + F B u_t + F(1) c` and whose error `F e` is a moving
//! average of order `d − 1`.

use selftune_core::Scalar;

/// Solves `A F + q^{−d} G = 1` for the `d`-step predictor.
///
/// `a` holds `a1 … a_na` (the leading 1 of `A` is implicit); `f` receives
/// `f0 … f_{d−1}` (`f0 = 1`) and `g` receives `g0 … g_{na−1}`: the horizon
/// `d ≥ 1` is `f.len()` and `g.len()` is `na`. The long division is exact in
/// exact arithmetic (no iteration, no truncation).
///
/// # Panics
///
/// If `f` is empty or `g.len() != a.len()`.
///
/// # Examples
///
/// ```
/// use selftune_control::poly::{mul, predictor_polynomials};
///
/// let a: [f64; 2] = [-1.5, 0.7]; // A = 1 − 1.5 q⁻¹ + 0.7 q⁻²
/// let (mut f, mut g) = ([0.0f64; 3], [0.0f64; 2]);
/// predictor_polynomials(&a, &mut f, &mut g);
/// // Check A F + q⁻³ G = 1 coefficient by coefficient.
/// let mut af = [0.0f64; 5];
/// mul(&[1.0, -1.5, 0.7], &f, &mut af);
/// let mut lhs = af;
/// lhs[3] += g[0];
/// lhs[4] += g[1];
/// assert!((lhs[0] - 1.0).abs() < 1e-14);
/// assert!(lhs[1..].iter().all(|v| v.abs() < 1e-14));
/// ```
#[track_caller]
pub fn predictor_polynomials<T: Scalar>(a: &[T], f: &mut [T], g: &mut [T]) {
    assert_eq!(g.len(), a.len(), "g must have na coefficients");
    carma_predictor_polynomials(a, &[], f, g);
}

/// The number of coefficients of `G` in `A F + q^{−d} G = C`:
/// `deg G + 1 = max(na, nc + 1 − d)` (`deg G = max(na − 1, nc − d)`).
///
/// # Examples
///
/// ```
/// use selftune_control::poly::predictor_g_len;
///
/// assert_eq!(predictor_g_len(2, 0, 1), 2); // C = 1: deg G = na − 1
/// assert_eq!(predictor_g_len(1, 3, 1), 3); // deg G = nc − d
/// assert_eq!(predictor_g_len(2, 2, 2), 2);
/// ```
pub const fn predictor_g_len(na: usize, nc: usize, d: usize) -> usize {
    let from_c = (nc + 1).saturating_sub(d);
    if na > from_c {
        na
    } else {
        from_c
    }
}

/// Solves `A F + q^{−d} G = C` for the `d`-step predictor of a CARMA
/// (ARMAX) model `A y_t = q^{−d} B u_t + bias + C e_t`.
///
/// `a` holds `a1 … a_na` and `c` holds `c1 … c_nc` (the leading 1s of `A`
/// and `C` are implicit); `f` receives `f0 … f_{d−1}` (`f0 = 1`) and `g`
/// receives `g0 … g_{deg G}`: the horizon `d ≥ 1` is `f.len()` and `g.len()`
/// must be [`predictor_g_len`]`(na, nc, d)`. The long division of `C` by `A`
/// is exact in exact arithmetic: for integer coefficients the identity holds
/// exactly in floating point while the values stay below `2^53`. With `c`
/// empty the operations are those of [`predictor_polynomials`], so the
/// results are the same bit for bit.
///
/// Multiplying the model by `F` gives
/// `C y_{t+d} = G y_t + F B u_t + F(1) bias + C F e_{t+d}`, so the predictor
/// `ŷ_{t+d|t}` solves `C ŷ_{t+d|t} = G y_t + F B u_t + F(1) bias` and its
/// error `F e_{t+d}` is a moving average of order `d − 1`.
///
/// # Panics
///
/// If `f` is empty or `g.len()` is not `predictor_g_len(a.len(), c.len(), f.len())`.
///
/// # Examples
///
/// `A = 1 − 0.5 q⁻¹`, `C = 1 + 0.7 q⁻¹`, `d = 2`: `F = 1 + 1.2 q⁻¹`, `G = 0.6`.
///
/// ```
/// use selftune_control::poly::carma_predictor_polynomials;
///
/// let (mut f, mut g) = ([0.0f64; 2], [0.0f64; 1]);
/// carma_predictor_polynomials(&[-0.5], &[0.7], &mut f, &mut g);
/// assert!((f[1] - 1.2).abs() < 1e-15 && (g[0] - 0.6).abs() < 1e-15);
/// ```
#[track_caller]
pub fn carma_predictor_polynomials<T: Scalar>(a: &[T], c: &[T], f: &mut [T], g: &mut [T]) {
    let d = f.len();
    let (na, nc) = (a.len(), c.len());
    assert!(
        d >= 1,
        "the predictor horizon d = f.len() must be at least 1"
    );
    assert_eq!(
        g.len(),
        predictor_g_len(na, nc, d),
        "g must have max(na, nc + 1 − d) coefficients"
    );
    f[0] = T::one();
    for k in 1..d {
        let mut s = T::zero();
        for i in 1..=k.min(na) {
            s = s + a[i - 1] * f[k - i];
        }
        // (c_k − s, or −s where C has no term: the C = 1 operations)
        f[k] = if k <= nc { c[k - 1] - s } else { -s };
    }
    for (m, gm) in g.iter_mut().enumerate() {
        let p = d + m; // power of q⁻¹ in A F
        let mut s = T::zero();
        // (A F)_p = Σ_{i=0}^{na} a_i f_{p−i}, a_0 = 1, f_j = 0 outside 0..d
        for i in 0..=na {
            if i > p || p - i >= d {
                continue;
            }
            let ai = if i == 0 { T::one() } else { a[i - 1] };
            s = s + ai * f[p - i];
        }
        *gm = if p <= nc { c[p - 1] - s } else { -s };
    }
}

/// The product `out = p · r` of two polynomials (a convolution).
///
/// # Panics
///
/// If `out.len() != p.len() + r.len() − 1` (or either input is empty).
///
/// # Examples
///
/// ```
/// use selftune_control::poly::mul;
///
/// let mut out = [0.0; 3];
/// mul(&[1.0, -1.0], &[1.0, 1.0], &mut out); // (1 − q⁻¹)(1 + q⁻¹)
/// assert_eq!(out, [1.0, 0.0, -1.0]);
/// ```
#[track_caller]
pub fn mul<T: Scalar>(p: &[T], r: &[T], out: &mut [T]) {
    assert!(
        !p.is_empty() && !r.is_empty(),
        "polynomials must not be empty"
    );
    assert_eq!(
        out.len(),
        p.len() + r.len() - 1,
        "out must have deg p + deg r + 1 coefficients"
    );
    out.fill(T::zero());
    for (i, &pi) in p.iter().enumerate() {
        for (j, &rj) in r.iter().enumerate() {
            out[i + j] = out[i + j] + pi * rj;
        }
    }
}

/// The value at `q⁻¹ = 1`, the sum of the coefficients.
///
/// # Examples
///
/// ```
/// use selftune_control::poly::at_one;
///
/// // B = 1 + 0.5 q⁻¹ has the static gain B(1) = 1.5.
/// assert_eq!(at_one(&[1.0, 0.5]), 1.5);
/// // 1 − q⁻¹ (an integrator's factor) vanishes at q⁻¹ = 1.
/// assert_eq!(at_one(&[1.0, -1.0]), 0.0);
/// assert_eq!(at_one::<f64>(&[]), 0.0);
/// ```
pub fn at_one<T: Scalar>(p: &[T]) -> T {
    p.iter().fold(T::zero(), |s, &v| s + v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_step_predictor_is_minus_a() {
        let a = [0.3, -0.2, 0.1];
        let (mut f, mut g) = ([0.0; 1], [0.0; 3]);
        predictor_polynomials(&a, &mut f, &mut g);
        assert_eq!(f, [1.0]);
        assert_eq!(g, [-0.3, 0.2, -0.1]);
    }

    #[test]
    fn integer_polynomials_satisfy_the_identity_exactly() {
        let a = [2.0, -1.0, 3.0];
        let (mut f, mut g) = ([0.0; 4], [0.0; 3]);
        predictor_polynomials(&a, &mut f, &mut g);
        let mut af = [0.0; 7];
        mul(&[1.0, 2.0, -1.0, 3.0], &f, &mut af);
        for (m, gm) in g.iter().enumerate() {
            af[4 + m] += gm;
        }
        assert_eq!(af, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    }
}
