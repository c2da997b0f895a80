//! The batch prediction-error fit (issue 30 §2) against closed forms and
//! independent checks: `nf = 0` is least squares (QR), noise-free data give
//! the plant exactly (two inputs with different `F`s, from the ARX start
//! that is not exact there), and a first-order fit is a minimum of a loss
//! computed here by a plain simulation (its gradient by finite differences
//! is zero, every neighbour is worse); typed errors.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use selftune_rls::bj::BjOrders;
use selftune_rls::oe::OeOrders;
use selftune_rls::pem::{self, PemOptions, PemTermination};
use selftune_rls::{batch, BatchError, BuildError};

use crate::oe::{binary, gauss, simulate};

/// Output error with `nf = 0` is a FIR model: the fit is least squares on
/// the lagged inputs, which `batch::least_squares` (faer QR) solves in
/// closed form. Zero initial conditions: the rows before `nk + nb − 1` have
/// zeros for the missing inputs.
#[test]
fn fir_output_error_is_least_squares() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let n = 500;
    let u = binary(&mut rng, n);
    let w = simulate(&[0.7, -0.3, 0.2], &[], 2, &u);
    let y: Vec<f64> = w.iter().map(|w| w + 0.4 * gauss(&mut rng)).collect();
    let fit = pem::fit_oe(
        &OeOrders::siso(3, 0, 2).unwrap(),
        &[&u],
        &y,
        &PemOptions::default(),
    )
    .unwrap();
    let lag = |t: usize, j: usize| if t >= j { u[t - j] } else { 0.0 };
    let phi: Vec<f64> = (0..n)
        .flat_map(|t| [lag(t, 2), lag(t, 3), lag(t, 4)])
        .collect();
    let ls = batch::least_squares(&phi, 3, &y).unwrap();
    for (a, b) in fit.theta.iter().zip(&ls.theta) {
        assert!((a - b).abs() < 1e-10, "{:?} vs {:?}", fit.theta, ls.theta);
    }
    let rss: f64 = (0..n)
        .map(|t| {
            let p: f64 = (0..3).map(|j| phi[t * 3 + j] * ls.theta[j]).sum();
            (y[t] - p).powi(2)
        })
        .sum();
    assert!((fit.loss - rss / n as f64).abs() < 1e-12);
}

/// Noise-free data of two inputs with different `F`s: the common-denominator
/// ARX start is not the plant, the fit is, to rounding.
#[test]
fn noise_free_miso_data_give_the_plant_exactly() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let n = 600;
    let (u1, u2) = (binary(&mut rng, n), binary(&mut rng, n));
    let w1 = simulate(&[1.0, 0.4], &[-1.2, 0.5], 1, &u1);
    let w2 = simulate(&[-0.6], &[0.5], 0, &u2);
    let y: Vec<f64> = w1.iter().zip(&w2).map(|(a, b)| a + b).collect();
    let orders = OeOrders::new(&[2, 1], &[2, 1], &[1, 0]).unwrap();
    let fit = pem::fit_oe(&orders, &[&u1, &u2], &y, &PemOptions::default()).unwrap();
    let truth = [1.0, 0.4, -0.6, -1.2, 0.5, 0.5];
    println!("{fit:?}");
    assert!(fit.initial_loss > 1e-3, "the start is not the plant");
    for (a, b) in fit.theta.iter().zip(truth) {
        assert!((a - b).abs() < 1e-7, "{:?}", fit.theta);
    }
    assert!(fit.loss < 1e-14);
}

/// `V(θ)` of a first-order output-error model, by a plain simulation.
fn loss(b: f64, f: f64, u: &[f64], y: &[f64]) -> f64 {
    let w = simulate(&[b], &[f], 1, u);
    w.iter().zip(y).map(|(w, y)| (y - w).powi(2)).sum::<f64>() / y.len() as f64
}

/// A first-order OE fit to noisy data is the minimum of the loss computed
/// here: the loss at the fit equals the simulation's, its central-difference
/// gradient is zero to the difference's accuracy, and every point of a
/// ring around the fit is worse.
#[test]
fn a_first_order_fit_is_the_minimum_of_the_simulated_loss() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let n = 1_000;
    let u = binary(&mut rng, n);
    let w = simulate(&[0.5], &[-0.8], 1, &u);
    let y: Vec<f64> = w.iter().map(|w| w + 0.5 * gauss(&mut rng)).collect();
    let fit = pem::fit_oe(
        &OeOrders::siso(1, 1, 1).unwrap(),
        &[&u],
        &y,
        &PemOptions::default(),
    )
    .unwrap();
    assert_eq!(fit.termination, PemTermination::Converged);
    let (b, f) = (fit.theta[0], fit.theta[1]);
    let v = loss(b, f, &u, &y);
    assert!((v - fit.loss).abs() < 1e-12 * v);
    let h = 1e-5;
    let gb = (loss(b + h, f, &u, &y) - loss(b - h, f, &u, &y)) / (2.0 * h);
    let gf = (loss(b, f + h, &u, &y) - loss(b, f - h, &u, &y)) / (2.0 * h);
    println!("θ̂ = ({b}, {f}), V = {v}, ∇V ≈ ({gb:e}, {gf:e})");
    assert!(gb.abs() < 1e-6 && gf.abs() < 1e-6, "({gb}, {gf})");
    for k in 0..16 {
        let a = std::f64::consts::PI * k as f64 / 8.0;
        for r in [1e-3, 1e-2] {
            let vn = loss(b + r * a.cos(), f + r * a.sin(), &u, &y);
            assert!(vn > v, "a neighbour at r = {r}, angle {a} is lower");
        }
    }
    // and near the plant, as the noise level allows
    assert!((b - 0.5).abs() < 0.05 && (f + 0.8).abs() < 0.05);
}

/// Box–Jenkins: noise-free plant part with an AR(1) noise (`C = 1`,
/// `D = 1 − 0.9 q⁻¹`) driven by small noise; the fit from the output-error
/// start finds `D`, and its loss is below output error's (which cannot
/// whiten the noise).
#[test]
fn a_box_jenkins_fit_finds_the_noise_model() {
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let n = 3_000;
    let u = binary(&mut rng, n);
    let w = simulate(&[0.5], &[-0.8], 1, &u);
    let v = crate::oe::ar1_noise(&mut rng, -0.9, 0.1, n);
    let y: Vec<f64> = w.iter().zip(&v).map(|(a, b)| a + b).collect();
    let bj = pem::fit_bj(
        &BjOrders::siso(1, 0, 1, 1, 1).unwrap(),
        &[&u],
        &y,
        &PemOptions::default(),
    )
    .unwrap();
    let oe = pem::fit_oe(
        &OeOrders::siso(1, 1, 1).unwrap(),
        &[&u],
        &y,
        &PemOptions::default(),
    )
    .unwrap();
    println!("BJ {bj:?}\nOE {oe:?}");
    let want = [0.5, -0.9, -0.8];
    for (a, b) in bj.theta.iter().zip(want) {
        assert!((a - b).abs() < 0.03, "{:?}", bj.theta);
    }
    // the one-step prediction error variance is σ² = 0.01 at the truth
    assert!((bj.loss - 0.01).abs() < 0.002, "{}", bj.loss);
    assert!(bj.loss < 0.5 * oe.loss);
}

/// Bad records and starts are typed errors.
#[test]
fn bad_input_is_a_typed_error() {
    let o = OeOrders::siso(1, 1, 1).unwrap();
    let u = vec![1.0; 10];
    let y = vec![0.0; 10];
    let opts = PemOptions::default();
    assert!(matches!(
        pem::fit_oe(&o, &[&u, &u], &y, &opts),
        Err(BatchError::Input(BuildError::LengthMismatch {
            field: "u",
            ..
        }))
    ));
    assert!(matches!(
        pem::fit_oe(&o, &[&u[..9]], &y, &opts),
        Err(BatchError::Input(BuildError::LengthMismatch {
            field: "u",
            ..
        }))
    ));
    let mut bad = y.clone();
    bad[3] = f64::NAN;
    assert!(matches!(
        pem::fit_oe(&o, &[&u], &bad, &opts),
        Err(BatchError::Input(BuildError::NonFinite { .. }))
    ));
    assert!(matches!(
        pem::fit_oe(&o, &[&u[..2]], &y[..2], &opts),
        Err(BatchError::NotEnoughRows { .. })
    ));
    let unstable = PemOptions::default().initial_parameters(&[1.0, -1.5]);
    assert!(matches!(
        pem::fit_oe(&o, &[&u], &y, &unstable),
        Err(BatchError::Input(BuildError::InvalidOption {
            field: "initial_parameters",
            ..
        }))
    ));
    let short = PemOptions::default().initial_parameters(&[1.0]);
    assert!(matches!(
        pem::fit_oe(&o, &[&u], &y, &short),
        Err(BatchError::Input(BuildError::LengthMismatch { .. }))
    ));
}

/// `F̂` is kept stable: on noise-free data of an unstable plant
/// (`F = 1 − 1.02 q⁻¹`, exact fit at `f1 = −1.02` with zero loss) the fit
/// stays inside the unit circle, at a positive loss, and never reports a
/// non-finite one.
#[test]
fn the_fit_keeps_f_stable() {
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    let n = 60;
    let u = binary(&mut rng, n);
    let y = simulate(&[0.5], &[-1.02], 1, &u);
    let fit = pem::fit_oe(
        &OeOrders::siso(1, 1, 1).unwrap(),
        &[&u],
        &y,
        &PemOptions::default(),
    )
    .unwrap();
    println!("{fit:?}");
    assert!(fit.theta[1].abs() < 1.0, "{:?}", fit.theta);
    assert!(fit.loss.is_finite() && fit.loss > 1e-6);
    // the exact, unstable parameters would have had zero loss
    assert!(loss(0.5, -1.02, &u, &y) < 1e-20);
}

/// The Box–Jenkins prediction error of `θ = [b0, c1, d1, f1]` (nk = 1) by a
/// plain recursion: `w = (b0 q⁻¹/F) u`, `v = y − w`, `C ε = D v`.
fn bj_loss(theta: &[f64; 4], u: &[f64], y: &[f64]) -> f64 {
    let [b0, c1, d1, f1] = *theta;
    let w = simulate(&[b0], &[f1], 1, u);
    let (mut v1, mut e1, mut sum) = (0.0, 0.0, 0.0);
    for t in 0..y.len() {
        let v = y[t] - w[t];
        let e = v + d1 * v1 - c1 * e1;
        sum += e * e;
        (v1, e1) = (v, e);
    }
    sum / y.len() as f64
}

/// A Box–Jenkins fit with every polynomial (`nb = nc = nd = nf = 1`) is a
/// stationary point of the prediction-error loss computed here: its
/// central-difference gradient vanishes in all four directions (this needs
/// the gradient the fit uses, `ψ` through `D/(C F)` and `1/C`, to be right).
#[test]
fn a_box_jenkins_fit_is_a_stationary_point_of_the_prediction_error() {
    let mut rng = ChaCha8Rng::seed_from_u64(16);
    let n = 2_000;
    let u = binary(&mut rng, n);
    let w = simulate(&[0.5], &[-0.8], 1, &u);
    let (mut e1, mut v1) = (0.0, 0.0);
    let y: Vec<f64> = w
        .iter()
        .map(|w| {
            let e = 0.3 * gauss(&mut rng);
            let v = e + 0.7 * e1 + 0.6 * v1; // C = 1 + 0.7 q⁻¹, D = 1 − 0.6 q⁻¹
            (e1, v1) = (e, v);
            w + v
        })
        .collect();
    let fit = pem::fit_bj(
        &BjOrders::siso(1, 1, 1, 1, 1).unwrap(),
        &[&u],
        &y,
        &PemOptions::default(),
    )
    .unwrap();
    let th: [f64; 4] = fit.theta.clone().try_into().unwrap();
    let v = bj_loss(&th, &u, &y);
    assert!((v - fit.loss).abs() < 1e-12 * v, "{v} vs {}", fit.loss);
    let h = 1e-5;
    for k in 0..4 {
        let (mut p, mut m) = (th, th);
        p[k] += h;
        m[k] -= h;
        let g = (bj_loss(&p, &u, &y) - bj_loss(&m, &u, &y)) / (2.0 * h);
        assert!(g.abs() < 1e-6, "∂V/∂θ_{k} = {g} at {th:?}");
    }
    println!("{fit:?}");
    let truth = [0.5, 0.7, -0.6, -0.8];
    for (a, b) in th.iter().zip(truth) {
        assert!((a - b).abs() < 0.06, "{th:?}");
    }
}
