//! Shared helpers for the integration tests: seeded ARX data and independent
//! checks (faer Cholesky for positive definiteness).
#![allow(dead_code)]

use faer::{Mat, Side};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use selftune_core::{ArxOrders, Covariance};
use selftune_kernels::ArxRegressor;

/// A random stable `A` and a random `B`. Returns
/// `θ = [a1 … a_na, b0 … b_{nb−1}]`.
///
/// The roots of `A` explore what a plant has: complex pairs (with
/// probability 1/2 while two roots remain) as well as real roots of either
/// sign, and one root (or pair) in four near the unit circle, of modulus in
/// `[0.9, 0.98]`; the others have modulus below 0.9.
pub fn random_arx(rng: &mut ChaCha8Rng, orders: ArxOrders) -> Vec<f64> {
    // A(z) = Π (1 − r_i z⁻¹) Π (1 − 2ρ cos ω z⁻¹ + ρ² z⁻²)
    let mut a = vec![1.0];
    let times = |a: &[f64], f: &[f64]| {
        let mut next = vec![0.0; a.len() + f.len() - 1];
        for (k, &c) in a.iter().enumerate() {
            for (l, &d) in f.iter().enumerate() {
                next[k + l] += c * d;
            }
        }
        next
    };
    let mut left = orders.na();
    while left > 0 {
        let modulus: f64 = if rng.random_range(0..4) == 0 {
            rng.random_range(0.9..=0.98)
        } else {
            rng.random_range(0.0..0.9)
        };
        if left >= 2 && rng.random::<bool>() {
            let omega: f64 = rng.random_range(0.05..std::f64::consts::PI - 0.05);
            a = times(&a, &[1.0, -2.0 * modulus * omega.cos(), modulus * modulus]);
            left -= 2;
        } else {
            let r = if rng.random::<bool>() {
                modulus
            } else {
                -modulus
            };
            a = times(&a, &[1.0, -r]);
            left -= 1;
        }
    }
    let mut theta: Vec<f64> = a[1..].to_vec();
    for _ in 0..orders.nb() {
        let b: f64 = rng.random_range(0.2..1.0);
        theta.push(if rng.random::<bool>() { b } else { -b });
    }
    theta
}

/// Noise-free data of the ARX model `theta` under a random ±1 input (persistently
/// exciting of every order). Returns the regressors (row-major) and outputs of
/// the samples `t ≥ first_complete_sample`.
pub fn arx_data(
    rng: &mut ChaCha8Rng,
    orders: ArxOrders,
    theta: &[f64],
    samples: usize,
) -> (Vec<f64>, Vec<f64>) {
    let n = orders.n_parameters();
    let mut reg = ArxRegressor::<f64, Vec<f64>>::new(orders).unwrap();
    let mut phi = vec![0.0; n];
    let (mut rows, mut ys) = (Vec::new(), Vec::new());
    for t in 0..samples + orders.first_complete_sample() {
        // φ for y_t: −y_{t−1} … −y_{t−na}, u_{t−nk} …
        reg.regressor(&mut phi);
        let y: f64 = phi.iter().zip(theta).map(|(p, t)| p * t).sum();
        if t >= orders.first_complete_sample() {
            rows.extend_from_slice(&phi);
            ys.push(y);
        }
        reg.push_output(y);
        let u: f64 = if rng.random::<bool>() { 1.0 } else { -1.0 };
        reg.push_input(u);
    }
    (rows, ys)
}

/// Gaussian-ish random regressors and outputs `y = φᵀθ + noise`.
pub fn random_regression(
    rng: &mut ChaCha8Rng,
    n: usize,
    rows: usize,
    noise: f64,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let theta: Vec<f64> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
    let mut phi = Vec::with_capacity(rows * n);
    let mut y = Vec::with_capacity(rows);
    for _ in 0..rows {
        let row: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let v: f64 = row.iter().zip(&theta).map(|(p, t)| p * t).sum();
        y.push(v + noise * rng.random_range(-1.0..1.0));
        phi.extend(row);
    }
    (theta, phi, y)
}

/// Ill-conditioned regressors and outputs `y = φᵀθ + noise`: a common random
/// component shared by every column (so they are nearly collinear) plus an
/// independent one, with column `j` scaled by `spread^{−j/(n−1)}` (from 1 down
/// to `1/spread`). `cond(ΦᵀΦ)` grows roughly as `spread²` times the collinearity.
pub fn ill_conditioned_regression(
    rng: &mut ChaCha8Rng,
    n: usize,
    rows: usize,
    noise: f64,
    spread: f64,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let theta: Vec<f64> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
    let scale: Vec<f64> = (0..n)
        .map(|j| {
            if n > 1 {
                spread.powf(-(j as f64) / (n - 1) as f64)
            } else {
                1.0
            }
        })
        .collect();
    let mut phi = Vec::with_capacity(rows * n);
    let mut y = Vec::with_capacity(rows);
    for _ in 0..rows {
        let common: f64 = rng.random_range(-1.0..1.0);
        let row: Vec<f64> = scale
            .iter()
            .map(|&s| s * (common + 1e-2 * rng.random_range(-1.0..1.0)))
            .collect();
        let v: f64 = row.iter().zip(&theta).map(|(p, t)| p * t).sum();
        y.push(v + noise * rng.random_range(-1.0..1.0));
        phi.extend(row);
    }
    (theta, phi, y)
}

/// A random SPD matrix `M Mᵀ + c·I`, row-major.
pub fn random_spd(rng: &mut ChaCha8Rng, n: usize, c: f64) -> Vec<f64> {
    let m: Vec<f64> = (0..n * n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let mut p = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            let s: f64 = (0..n).map(|k| m[i * n + k] * m[j * n + k]).sum();
            p[i * n + j] = s + if i == j { c } else { 0.0 };
        }
    }
    // exactly symmetric
    for i in 0..n {
        for j in 0..i {
            p[i * n + j] = p[j * n + i];
        }
    }
    p
}

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// The covariance of an estimator, row-major.
pub fn covariance_of<E: Covariance<f64> + ?Sized>(est: &E) -> Vec<f64> {
    let n = est.n_parameters();
    let mut p = vec![0.0; n * n];
    est.covariance(&mut p);
    p
}

/// Exactly symmetric (bit for bit).
pub fn exactly_symmetric(p: &[f64], n: usize) -> bool {
    (0..n).all(|i| (0..i).all(|j| p[i * n + j] == p[j * n + i]))
}

/// Positive definite by an independent faer Cholesky.
pub fn positive_definite(p: &[f64], n: usize) -> bool {
    p.iter().all(|v| v.is_finite())
        && Mat::from_fn(n, n, |i, j| p[i * n + j])
            .llt(Side::Lower)
            .is_ok()
}

pub fn trace(p: &[f64], n: usize) -> f64 {
    (0..n).map(|i| p[i * n + i]).sum()
}

pub fn max_rel_diff(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |s, v| s.max(v.abs())).max(1e-300);
    a.iter()
        .zip(b)
        .fold(0.0f64, |s, (x, y)| s.max((x - y).abs()))
        / scale
}

/// λ_min(ΦᵀΦ) by faer's symmetric eigenvalues.
pub fn min_information(phi: &[f64], n: usize) -> f64 {
    let rows = phi.len() / n;
    let m = Mat::from_fn(n, n, |i, j| {
        (0..rows)
            .map(|t| phi[t * n + i] * phi[t * n + j])
            .sum::<f64>()
    });
    m.self_adjoint_eigenvalues(Side::Lower).unwrap()[0]
}

/// `cond(ΦᵀΦ) = λ_max/λ_min` by faer's symmetric eigenvalues.
pub fn information_condition(phi: &[f64], n: usize) -> f64 {
    let rows = phi.len() / n;
    let m = Mat::from_fn(n, n, |i, j| {
        (0..rows)
            .map(|t| phi[t * n + i] * phi[t * n + j])
            .sum::<f64>()
    });
    let ev = m.self_adjoint_eigenvalues(Side::Lower).unwrap();
    ev[n - 1] / ev[0]
}

/// The proptest configuration of this crate: `cases` cases (or `PROPTEST_CASES`)
/// from a fixed seed, so CI runs are reproducible; set `SELFTUNE_PROPTEST_SEED`
/// to explore other seeds locally.
pub fn proptest_config(cases: u32) -> proptest::test_runner::Config {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(cases);
    let seed = std::env::var("SELFTUNE_PROPTEST_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0x5e1f_7e57);
    proptest::test_runner::Config {
        cases,
        rng_seed: proptest::test_runner::RngSeed::Fixed(seed),
        ..proptest::test_runner::Config::default()
    }
}

/// The exponential-forgetting RLS covariance update written out (Ljung,
/// *System Identification*, (11.12)): `P⁺ = (P − Pφφᵀ P/(λ + φᵀPφ))/λ`, and
/// `φᵀPφ` (row-major `n × n`). An independent reference for the guards'
/// and flags' conditions.
pub fn rls_covariance_step(p: &[f64], phi: &[f64], lambda: f64) -> (Vec<f64>, f64) {
    let n = phi.len();
    let pphi: Vec<f64> = (0..n)
        .map(|i| (0..n).map(|j| p[i * n + j] * phi[j]).sum())
        .collect();
    let r: f64 = phi.iter().zip(&pphi).map(|(a, b)| a * b).sum();
    let next = (0..n * n)
        .map(|ij| (p[ij] - pphi[ij / n] * pphi[ij % n] / (lambda + r)) / lambda)
        .collect();
    (next, r)
}
