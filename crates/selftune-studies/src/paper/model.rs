//! The estimated model against the law: zeros, `ρ_crit` and the closed-loop
//! radius at the penalty in use.
//!
//! With a fixed `u*` the law (14) closes the loop with the characteristic
//! polynomial `B + ρA` (`selftune_control::analysis`). For the absolute and
//! deviation models `ρ_crit` is the library's: the loop is stable for every
//! `ρ > ρ_crit`. An incremental model designs on `(1 − q⁻¹)A`, whose root at 1
//! makes the roots approach the unit circle as `ρ → ∞`: there the loop is
//! stable on a window `ρ_low < ρ < ρ_high`, found here on a logarithmic grid.

use selftune_control::analysis::{closed_loop_radius, rho_crit, zeros, RhoCritOptions};
use selftune_core::{ArxOrders, ArxParameters};

/// The checks of one estimated model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelCheck {
    /// The smallest stabilizing penalty (`+∞` if none), the lower end of the window.
    pub rho_low: f64,
    /// The upper end of the stable window (`+∞` for a non-incremental model).
    pub rho_high: f64,
    /// The largest closed-loop root modulus at the penalty in use.
    pub radius: f64,
    /// The largest zero modulus of `B̂`.
    pub max_zero: f64,
}

/// `(1 − q⁻¹) A`: `[a1 − 1, a2 − a1, …, −a_na]`.
pub fn incremental_a(a: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(a.len() + 1);
    let mut prev = 1.0;
    for &ai in a {
        out.push(ai - prev);
        prev = ai;
    }
    out.push(-prev);
    out
}

/// The stable window of `B + ρ A_d` on a grid of 30 points per decade from
/// 1e-6 to 1e3 (`None` if the loop is unstable on the whole grid).
fn window(a: &[f64], b: &[f64]) -> Option<(f64, f64)> {
    let grid: Vec<f64> = (0..=270)
        .map(|i| 10f64.powf(-6.0 + i as f64 / 30.0))
        .collect();
    let stable: Vec<bool> = grid
        .iter()
        .map(|&r| closed_loop_radius(a, b, r).is_ok_and(|m| m < 1.0))
        .collect();
    let first = stable.iter().position(|&s| s)?;
    let last = stable.iter().rposition(|&s| s)?;
    let high = if last + 1 == grid.len() {
        f64::INFINITY
    } else {
        grid[last]
    };
    Some((grid[first], high))
}

/// Checks the model `theta` (`[a…, b…]`) for the penalty `rho`.
pub fn check(
    theta: &[f64],
    na: usize,
    nb: usize,
    incremental: bool,
    rho: f64,
) -> Option<ModelCheck> {
    if theta.len() < na + nb || theta.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let orders = ArxOrders::new(na, nb, 1).ok()?;
    let model = ArxParameters::new(orders, &theta[..na + nb]).ok()?;
    let (a, b) = (model.a(), model.b());
    let max_zero = zeros(&model)
        .ok()?
        .iter()
        .map(|z| z.modulus())
        .fold(0.0, f64::max);
    if incremental {
        let ad = incremental_a(a);
        let radius = closed_loop_radius(&ad, b, rho).ok()?;
        let (rho_low, rho_high) = window(&ad, b).unwrap_or((f64::INFINITY, f64::INFINITY));
        Some(ModelCheck {
            rho_low,
            rho_high,
            radius,
            max_zero,
        })
    } else {
        let rc = rho_crit(&model, &RhoCritOptions::default()).ok()?;
        Some(ModelCheck {
            rho_low: rc.value(),
            rho_high: f64::INFINITY,
            radius: closed_loop_radius(a, b, rho).ok()?,
            max_zero,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn incremental_polynomial() {
        // (1 − q⁻¹)(1 − 0.5 q⁻¹) = 1 − 1.5 q⁻¹ + 0.5 q⁻²
        assert_eq!(incremental_a(&[-0.5]), vec![-1.5, 0.5]);
    }

    #[test]
    fn zero_at_minus_one_needs_a_penalty() {
        // A = 1 − 0.5 q⁻¹, B = 1 + q⁻¹: ρ = 0 is on the circle, any ρ > 0 is stable.
        let c = check(&[-0.5, 1.0, 1.0], 1, 2, false, 0.1).unwrap();
        assert!(c.rho_low < 1e-3);
        assert!(c.radius < 1.0);
        assert!((c.max_zero - 1.0).abs() < 1e-9);
        // The incremental design: (1+ρ)z² + (1 − 1.5ρ)z + 0.5ρ, stable for small ρ > 0 and
        // for large ρ (the root near 1 is 1 − 4/ρ).
        let i = check(&[-0.5, 1.0, 1.0], 1, 2, true, 0.1).unwrap();
        assert!(i.rho_low < 1e-3 && i.rho_high.is_infinite() && i.radius < 1.0);
        // A non-minimum-phase zero at −2 needs ρ > 2/3 (as in the library's example).
        let n = check(&[-0.5, 1.0, 2.0], 1, 2, false, 0.5).unwrap();
        assert!((n.rho_low - 2.0 / 3.0).abs() < 1e-4 && n.radius > 1.0);
    }
}
