//! Residual analysis in the manner of MATLAB's `resid`: is what the model
//! leaves unexplained white, and independent of the input?
//!
//! For residuals `e_t` and input `u_t` (`N` samples, means removed):
//!
//! - the autocorrelation `ρ_e(τ) = r_e(τ)/r_e(0)`, `r_e(τ) = (1/N) Σ_t e_t e_{t−τ}`,
//!   for `τ = 0 … M`;
//! - the cross-correlation `ρ_eu(τ) = r_eu(τ)/√(r_e(0) r_u(0))`,
//!   `r_eu(τ) = (1/N) Σ_t e_t u_{t−τ}`, for `τ = −M … M` (τ > 0: the input
//!   before the residual, an input effect the model misses; τ < 0: the
//!   input after it, feedback from the residual to the input);
//! - the 99 % bound `z₀.₉₉₅/√N = 2.576/√N` of a correlation of white noise
//!   (Ljung, *System Identification*, 2nd ed., §16.6).
//!
//! A lag range *passes* when every lag in it is within the bound. With
//! `M = 25` lags at 1 % each, a white residual still fails a range about one
//! time in five; a failure by a wide margin, or at a short lag, is the
//! informative one: [`Verdict`] gives the largest value and its lag.
//!
//! # Example
//!
//! ```
//! use selftune_rls::residuals::{analyse, MAX_LAG};
//!
//! // A residual that is the input delayed by one sample: caught at lag 1.
//! let u: Vec<f64> = (0..500).map(|t| ((t * 7919) % 13) as f64 - 6.0).collect();
//! let e: Vec<f64> = (0..500).map(|t| if t > 0 { u[t - 1] } else { 0.0 }).collect();
//! let v = analyse(&e, &u, MAX_LAG).expect("both have variance");
//! let c = v.cross_range(0, MAX_LAG as isize);
//! assert!(!c.pass && c.at == 1);
//! ```

use alloc::format;
use alloc::string::String;
use alloc::vec;
use alloc::vec::Vec;
#[cfg(not(feature = "std"))]
use num_traits::Float as _;

/// The lags analysed (MATLAB's default for `resid`).
pub const MAX_LAG: usize = 25;

/// The two-sided 99 % quantile of the standard normal, `z₀.₉₉₅`.
pub const Z99: f64 = 2.575_829_303_548_900_4;

/// The correlations of a residual record.
#[derive(Debug, Clone, PartialEq)]
pub struct Validation {
    /// The samples `N`.
    pub samples: usize,
    /// The largest lag `M`.
    pub max_lag: usize,
    /// `ρ_e(τ)`, `τ = 0 … M`.
    pub auto: Vec<f64>,
    /// `ρ_eu(τ)`, `τ = −M … M` (index `τ + M`).
    pub cross: Vec<f64>,
    /// The 99 % bound `z₀.₉₉₅/√N`.
    pub bound: f64,
}

/// One lag range's verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verdict {
    /// Every lag within the bound.
    pub pass: bool,
    /// The largest `|ρ|` in the range and its lag.
    pub largest: f64,
    /// The lag of the largest.
    pub at: isize,
}

fn centred(x: &[f64]) -> Vec<f64> {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    x.iter().map(|v| v - mean).collect()
}

/// `(1/N) Σ_t a_t b_{t−τ}` for a lag `τ` of either sign.
fn cov(a: &[f64], b: &[f64], tau: isize) -> f64 {
    let n = a.len() as isize;
    let s: f64 = (0..n)
        .filter(|t| (0..n).contains(&(t - tau)))
        .map(|t| a[t as usize] * b[(t - tau) as usize])
        .sum();
    s / n as f64
}

/// Analyses residuals `e` against the input `u` (same length; the shorter
/// one's length is used) up to `max_lag` (at most `N − 1`).
///
/// Returns `None` if the residuals or the input have no variance (the
/// correlations are undefined), a value is not finite, or there are fewer
/// than 2 samples.
pub fn analyse(e: &[f64], u: &[f64], max_lag: usize) -> Option<Validation> {
    let n = e.len().min(u.len());
    if n < 2 {
        return None;
    }
    let (e, u) = (centred(&e[..n]), centred(&u[..n]));
    let (re0, ru0) = (cov(&e, &e, 0), cov(&u, &u, 0));
    if !(re0 > 0.0 && ru0 > 0.0 && re0.is_finite() && ru0.is_finite()) {
        return None;
    }
    let m = max_lag.min(n - 1);
    let auto = (0..=m as isize).map(|t| cov(&e, &e, t) / re0).collect();
    let cross = (-(m as isize)..=m as isize)
        .map(|t| cov(&e, &u, t) / (re0 * ru0).sqrt())
        .collect();
    Some(Validation {
        samples: n,
        max_lag: m,
        auto,
        cross,
        bound: Z99 / (n as f64).sqrt(),
    })
}

impl Validation {
    /// The report's lines, one per lag range (`selftune identify` prints
    /// them): whiteness over lags `1…M`, the cross-correlation with the input
    /// over `0…M` (an input effect the model missed) and `−M…−1` (feedback),
    /// each with its largest `|ρ|`, its lag, the 99 % bound and `N`.
    pub fn report(&self) -> Vec<String> {
        let m = self.max_lag as isize;
        let line = |what: String, r: Verdict| {
            format!(
                "  residuals {what}: {} (largest |ρ| = {:.3} at lag {}, 99 % bound {:.3}, N = {})",
                if r.pass { "pass" } else { "FAIL" },
                r.largest,
                r.at,
                self.bound,
                self.samples
            )
        };
        vec![
            line(format!("whiteness, lags 1…{m}"), self.whiteness()),
            line(
                format!("× input, lags 0…{m} (input effect missed)"),
                self.cross_range(0, m),
            ),
            line(
                format!("× input, lags −{m}…−1 (feedback)"),
                self.cross_range(-m, -1),
            ),
        ]
    }

    fn verdict(&self, values: impl Iterator<Item = (isize, f64)>) -> Verdict {
        let (at, largest) = values.fold((0, 0.0_f64), |(a, l), (t, v)| {
            if v.abs() > l {
                (t, v.abs())
            } else {
                (a, l)
            }
        });
        Verdict {
            pass: largest <= self.bound,
            largest,
            at,
        }
    }

    /// Whiteness: `ρ_e(τ)` for `τ = 1 … M`.
    pub fn whiteness(&self) -> Verdict {
        self.verdict((1..=self.max_lag).map(|t| (t as isize, self.auto[t])))
    }

    /// `ρ_eu(τ)` for `τ = lo … hi` (within `−M … M`).
    pub fn cross_range(&self, lo: isize, hi: isize) -> Verdict {
        let m = self.max_lag as isize;
        self.verdict((lo..=hi).map(|t| (t, self.cross[(t + m) as usize])))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A reproducible white sequence (xorshift, uniform on (−1, 1)).
    fn white(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            })
            .collect()
    }

    /// Against the closed form: an AR(1) residual `e_t = a e_{t−1} + w_t` has
    /// `ρ(τ) = a^τ`; white noise has `ρ(τ) ≈ 0` within `2.576/√N`.
    #[test]
    fn ar1_residuals_fail_whiteness_at_the_closed_form_values() {
        let n = 20_000;
        let w = white(n, 7);
        let u = white(n, 99);
        let mut e = vec![0.0; n];
        for t in 0..n {
            e[t] = w[t] + if t > 0 { 0.5 * e[t - 1] } else { 0.0 };
        }
        let v = analyse(&e, &u, MAX_LAG).unwrap();
        for tau in 1..=3 {
            let want = 0.5f64.powi(tau as i32);
            assert!(
                (v.auto[tau] - want).abs() < 4.0 / (n as f64).sqrt(),
                "{tau}: {}",
                v.auto[tau]
            );
        }
        assert!(!v.whiteness().pass);
        assert_eq!(v.whiteness().at, 1);
        let white_v = analyse(&w, &u, MAX_LAG).unwrap();
        assert!(white_v.auto[1].abs() < white_v.bound);
        assert_eq!(white_v.auto[0], 1.0);
        // A residual that carries the input two samples back: cross lag 2.
        let e2: Vec<f64> = (0..n)
            .map(|t| w[t] + if t >= 2 { 0.5 * u[t - 2] } else { 0.0 })
            .collect();
        let v2 = analyse(&e2, &u, MAX_LAG).unwrap();
        let c = v2.cross_range(0, MAX_LAG as isize);
        assert!(!c.pass && c.at == 2, "{c:?}");
        assert!(v2.cross_range(-(MAX_LAG as isize), -1).pass);
        // Undefined without variance.
        assert!(analyse(&[1.0; 10], &u[..10], 5).is_none());
        assert!((v.bound - Z99 / (n as f64).sqrt()).abs() < 1e-15);
    }
}
