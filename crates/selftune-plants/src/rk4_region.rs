//! The stability region of the classical Runge–Kutta method (RK4, the
//! integrator of [`rk4_step`](crate::rk4_step)).
//!
//! On the test equation `x' = λx` one RK4 step of length `h` multiplies `x` by
//! `R(z) = 1 + z + z²/2 + z³/6 + z⁴/24` with `z = hλ`; the step is stable when
//! `|R(z)| ≤ 1`. The region reaches about −2.785 on the real axis and ±2.828
//! (2√2) on the imaginary one. A linear (or linearized) system integrated
//! with RK4 is stable when `hλ` lies in the region for every eigenvalue `λ`
//! of its state matrix.
//!
//! ## Reference
//!
//! E. Hairer, G. Wanner, *Solving Ordinary Differential Equations II*, 2nd ed.,
//! Springer 1996, §IV.2 (stability functions of explicit Runge–Kutta methods).

use crate::linalg::Root;

/// `|R(z)|`, the modulus of RK4's stability function at `z`.
///
/// # Examples
///
/// ```
/// use selftune_plants::{rk4_region, Root};
///
/// assert_eq!(rk4_region::amplification(Root { re: 0.0, im: 0.0 }), 1.0);
/// assert!(rk4_region::amplification(Root { re: -2.7, im: 0.0 }) < 1.0);
/// assert!(rk4_region::amplification(Root { re: -2.9, im: 0.0 }) > 1.0);
/// ```
pub fn amplification(z: Root) -> f64 {
    // Horner in complex arithmetic: 1 + z(1 + z(1/2 + z(1/6 + z/24))).
    let mul = |a: (f64, f64), b: (f64, f64)| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
    let zc = (z.re, z.im);
    let mut acc = (1.0 / 24.0, 0.0);
    for c in [1.0 / 6.0, 0.5, 1.0, 1.0] {
        let p = mul(acc, zc);
        acc = (p.0 + c, p.1);
    }
    acc.0.hypot(acc.1)
}

/// The largest `h` with `|R(hλ)| ≤ 1` for one eigenvalue `λ` with a negative
/// real part, or `None` for `Re λ ≥ 0` (no step makes RK4 contract a mode that
/// does not decay; the integrator then follows the mode's own growth).
///
/// Along the ray `hλ` the first crossing of the region's boundary is found
/// by a scan of `|hλ|` up to 3 in steps of 10⁻³ and bisection to 10⁻¹².
///
/// # Examples
///
/// ```
/// use selftune_plants::{rk4_region, Root};
///
/// let h = rk4_region::largest_stable_step(Root { re: -1000.0, im: 0.0 }).unwrap();
/// assert!((h * 1000.0 - 2.785).abs() < 1e-3);
/// assert_eq!(rk4_region::largest_stable_step(Root { re: 1.0, im: 0.0 }), None);
/// ```
pub fn largest_stable_step(lambda: Root) -> Option<f64> {
    let modulus = lambda.norm();
    if lambda.re.is_nan() || lambda.re >= 0.0 || !modulus.is_finite() {
        return None;
    }
    // r = |hλ| along the direction of λ.
    let at = |r: f64| {
        amplification(Root {
            re: r * lambda.re / modulus,
            im: r * lambda.im / modulus,
        })
    };
    const STEP: f64 = 1e-3;
    let mut lo = 0.0;
    let mut hi = None;
    for k in 1..=3000 {
        let r = k as f64 * STEP;
        if at(r) > 1.0 {
            hi = Some(r);
            break;
        }
        lo = r;
    }
    // The region lies inside |z| < 3, so the scan always crosses.
    let mut hi = hi.unwrap_or(3.0);
    while hi - lo > 1e-12 {
        let mid = 0.5 * (lo + hi);
        if at(mid) > 1.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(lo / modulus)
}

/// The largest RK4 step that is stable for every eigenvalue in `eigenvalues`
/// (those with `Re λ ≥ 0` do not bound it): `f64::INFINITY` when none does.
///
/// # Examples
///
/// ```
/// use selftune_plants::{rk4_region, Dwig};
///
/// let eig = Dwig::reference().linearize().unwrap().eigenvalues().unwrap();
/// let h = rk4_region::stable_step(&eig);
/// // The default internal step, 5e-5 s, is well inside the region.
/// assert!(h > 2.0 * 5e-5);
/// ```
pub fn stable_step(eigenvalues: &[Root]) -> f64 {
    eigenvalues
        .iter()
        .filter_map(|&l| largest_stable_step(l))
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn z(re: f64, im: f64) -> Root {
        Root { re, im }
    }

    #[test]
    fn real_axis_limit_is_about_minus_2_785() {
        // The real root of R(x) = 1 besides 0 satisfies 1 + x/2 + x²/6 + x³/24 = 0.
        let h = largest_stable_step(z(-1.0, 0.0)).unwrap();
        assert!((h - 2.785_293_563).abs() < 1e-6, "{h}");
        assert!(amplification(z(-h, 0.0)) <= 1.0 + 1e-12);
    }

    #[test]
    fn imaginary_axis_limit_is_2_sqrt_2() {
        // On z = iy, |R|² = 1 − y⁶/72 + y⁸/576, which is 1 at y = √8.
        let h = largest_stable_step(z(-1e-9, 1.0)).unwrap();
        assert!((h - 8f64.sqrt()).abs() < 1e-4, "{h}");
        assert!((amplification(z(0.0, 8f64.sqrt())) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_region_predicts_the_dwig_blowing_up_after_a_tenfold_load_step() {
        use crate::Dwig;
        use selftune_core::Plant;
        let run = |h: f64| {
            let mut d = Dwig::reference().with_integration_step(h).unwrap();
            d.set_consumer_resistance(10.0 * d.consumer_resistance())
                .unwrap();
            let limit = stable_step(&d.linearize().unwrap().eigenvalues().unwrap());
            let u = d.excitation_voltage();
            let ok = (0..200).all(|_| d.step(u, 0.01).is_ok());
            (limit, ok)
        };
        let (limit, ok) = run(1e-4);
        assert!(1e-4 > limit && !ok, "limit {limit}, finished {ok}");
        let (limit, ok) = run(5e-5);
        assert!(5e-5 < 0.8 * limit && ok, "limit {limit}, finished {ok}");
    }

    #[test]
    fn the_step_scales_with_the_eigenvalue_and_takes_the_fastest() {
        let slow = largest_stable_step(z(-10.0, 5.0)).unwrap();
        let fast = largest_stable_step(z(-1000.0, 500.0)).unwrap();
        assert!((slow / fast - 100.0).abs() < 1e-6);
        assert_eq!(
            stable_step(&[z(-10.0, 5.0), z(-1000.0, 500.0), z(2.0, 0.0)]),
            fast
        );
        assert_eq!(stable_step(&[z(0.0, 3.0)]), f64::INFINITY);
    }
}
