//! Recursive output error (issue 30 §2): noise-free convergence (one and two
//! inputs, both forms), agreement with the batch prediction-error fit, the
//! open-loop bias study (OE consistent where ARX is biased) and the
//! closed-loop one (OE biased, Box–Jenkins with the right noise model not),
//! over 20 seeds each, and the contract (typed errors, untouched state,
//! freeze, reset, `n_regressors` = inputs).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use selftune_core::{
    Estimator, EstimatorError, EstimatorErrorKind, EstimatorFlags, Freeze, InputOutputEstimator,
};
use selftune_rls::bj::{Bj, BjOrders};
use selftune_rls::oe::{Oe, OeOrders, RecursionForm};
use selftune_rls::pem::{self, PemOptions};
use selftune_rls::{BuildError, Rls, RlsError};

/// The first-order plant of the bias studies: `y = 0.5 q⁻¹/(1 − 0.8 q⁻¹) u + v`.
pub const B1: f64 = 0.5;
pub const F1: f64 = -0.8;
/// The noise `v = e/(1 − 0.9 q⁻¹)` (Box–Jenkins `C = 1`, `D = 1 − 0.9 q⁻¹`), `e ~ N(0, σ²)`.
pub const D1: f64 = -0.9;
pub const SIGMA: f64 = 0.3;
pub const SEEDS: u64 = 20;
/// Samples per seed: enough for a standard error near 0.002 on the OE
/// estimates, few enough for the 20-seed studies to run in seconds in debug.
pub const SAMPLES: usize = 10_000;

/// A random ±1 input (a persistently exciting binary sequence).
pub fn binary(rng: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
    (0..n)
        .map(|_| if rng.random::<bool>() { 1.0 } else { -1.0 })
        .collect()
}

/// `w = (B/F) u_{t−nk}` with zero initial conditions, `b = [b0 …]`, `f = [f1 …]`.
pub fn simulate(b: &[f64], f: &[f64], nk: usize, u: &[f64]) -> Vec<f64> {
    let mut w = vec![0.0; u.len()];
    for t in 0..u.len() {
        let mut acc = 0.0;
        for (k, &bk) in b.iter().enumerate() {
            if t >= nk + k {
                acc += bk * u[t - nk - k];
            }
        }
        for (k, &fk) in f.iter().enumerate() {
            if t > k {
                acc -= fk * w[t - 1 - k];
            }
        }
        w[t] = acc;
    }
    w
}

/// One N(0, 1) sample.
pub fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// Coloured noise `v = e/(1 + d1 q⁻¹)`, `e ~ N(0, σ²)`.
pub fn ar1_noise(rng: &mut ChaCha8Rng, d1: f64, sigma: f64, n: usize) -> Vec<f64> {
    let mut v = vec![0.0; n];
    let mut prev = 0.0;
    for x in &mut v {
        let e: f64 = StandardNormal.sample(rng);
        prev = sigma * e - d1 * prev;
        *x = prev;
    }
    v
}

/// Runs a recursive input-output estimator over a record (one slice per input).
pub fn run<E: InputOutputEstimator<f64>>(est: &mut E, u: &[&[f64]], y: &[f64]) {
    let mut ut = vec![0.0; u.len()];
    for t in 0..y.len() {
        for (o, ui) in ut.iter_mut().zip(u) {
            *o = ui[t];
        }
        est.update_io(&ut, y[t]).expect("finite samples");
    }
}

fn oe(orders: OeOrders, form: RecursionForm) -> Oe {
    Oe::builder(orders)
        .forgetting_factor(1.0)
        .initial_covariance_scalar(100.0)
        .form(form)
        .build()
        .unwrap()
}

/// Mean and standard error of the mean.
pub fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// Noise-free second-order data: the prediction-error form converges to the
/// true `B`, `F` (a resonant `F`, poles 0.75 ± 0.37i).
#[test]
fn noise_free_oe_converges_to_the_plant() {
    let (b, f) = ([1.0, 0.5], [-1.5, 0.7]);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let u = binary(&mut rng, 3_000);
    let y = simulate(&b, &f, 1, &u);
    let mut est = oe(
        OeOrders::siso(2, 2, 1).unwrap(),
        RecursionForm::PredictionError,
    );
    run(&mut est, &[&u], &y);
    let want = [1.0, 0.5, -1.5, 0.7];
    for (got, want) in est.parameters().iter().zip(want) {
        // λ = 1: the start-up transient's weight decays as 1/t, not geometrically
        assert!((got - want).abs() < 1e-3, "{:?}", est.parameters());
    }
    // ŷ each sample: the last prediction is the simulated output
    assert!((est.last_prediction() - y[y.len() - 1]).abs() < 1e-3);
    assert_eq!(est.f_polynomial(0), &est.parameters()[2..]);
}

/// The pseudo-linear form on an `F` with `1/F − ½` strictly positive real
/// (`F = 1 − 0.5 q⁻¹`: min Re{1/F} − ½ = 1/1.5 − ½ ≈ 0.17) converges too.
#[test]
fn pseudo_linear_oe_converges_when_one_over_f_minus_half_is_spr() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let u = binary(&mut rng, 3_000);
    let y = simulate(&[0.8], &[-0.5], 2, &u);
    let mut est = oe(
        OeOrders::siso(1, 1, 2).unwrap(),
        RecursionForm::PseudoLinear,
    );
    run(&mut est, &[&u], &y);
    let th = est.parameters();
    assert!(
        (th[0] - 0.8).abs() < 1e-3 && (th[1] + 0.5).abs() < 1e-3,
        "{th:?}"
    );
    assert_eq!(est.form(), RecursionForm::PseudoLinear);
}

/// Two inputs, one `F` each, the second with `nk = 0` (a measured
/// disturbance acting at once): noise free, both `F`s are recovered, and
/// with white noise the recursive estimate agrees with the batch fit.
#[test]
fn miso_oe_with_two_inputs() {
    let orders = OeOrders::new(&[2, 1], &[1, 1], &[1, 0]).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (u1, u2) = (binary(&mut rng, 4_000), binary(&mut rng, 4_000));
    let w1 = simulate(&[1.0, 0.4], &[-0.7], 1, &u1);
    let w2 = simulate(&[-0.6], &[0.5], 0, &u2);
    let y: Vec<f64> = w1.iter().zip(&w2).map(|(a, b)| a + b).collect();
    let truth = [1.0, 0.4, -0.6, -0.7, 0.5];
    let mut est = oe(orders.clone(), RecursionForm::PredictionError);
    assert_eq!((est.n_inputs(), est.n_regressors()), (2, 2));
    run(&mut est, &[&u1, &u2], &y);
    for (g, w) in est.parameters().iter().zip(truth) {
        assert!((g - w).abs() < 1e-3, "{:?}", est.parameters());
    }
    assert_eq!(est.b_polynomial(1), [est.parameters()[2]]);

    let noise: Vec<f64> = (0..y.len()).map(|_| 0.3 * gauss(&mut rng)).collect();
    let y: Vec<f64> = y.iter().zip(&noise).map(|(a, b)| a + b).collect();
    let fit = pem::fit_oe(&orders, &[&u1, &u2], &y, &PemOptions::default()).unwrap();
    let mut est = oe(orders, RecursionForm::PredictionError);
    run(&mut est, &[&u1, &u2], &y);
    for ((r, p), w) in est.parameters().iter().zip(&fit.theta).zip(truth) {
        assert!((r - p).abs() < 0.02, "recursive {r} vs batch {p}");
        assert!((p - w).abs() < 0.05, "batch {p} vs truth {w}");
    }
}

/// On a known plant with white noise, recursive OE (λ = 1) ends within
/// 0.01 of the batch prediction-error optimum of the same record: both
/// minimize the same criterion, the recursion with a start-up transient
/// whose weight is about k/N.
#[test]
fn recursive_oe_agrees_with_the_batch_fit() {
    let (b, f) = ([1.0, 0.5], [-1.5, 0.7]);
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let u = binary(&mut rng, 5_000);
    let w = simulate(&b, &f, 1, &u);
    let y: Vec<f64> = w.iter().map(|w| w + 0.5 * gauss(&mut rng)).collect();
    let orders = OeOrders::siso(2, 2, 1).unwrap();
    let fit = pem::fit_oe(&orders, &[&u], &y, &PemOptions::default()).unwrap();
    let mut est = oe(orders, RecursionForm::PredictionError);
    run(&mut est, &[&u], &y);
    println!(
        "recursive {:?}\nbatch     {:?}",
        est.parameters(),
        fit.theta
    );
    for (r, p) in est.parameters().iter().zip(&fit.theta) {
        assert!((r - p).abs() < 0.01, "recursive {r} vs batch {p}");
    }
}

/// One seed of the open-loop study: `[rls a1, rls b0, oe f1, oe b0, pem f1, pem b0]`.
fn open_loop_seed(seed: u64) -> [f64; 6] {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let u = binary(&mut rng, SAMPLES);
    let w = simulate(&[B1], &[F1], 1, &u);
    let v = ar1_noise(&mut rng, D1, SIGMA, SAMPLES);
    let y: Vec<f64> = w.iter().zip(&v).map(|(a, b)| a + b).collect();
    // ARX(1, 1, 1) by RLS: φ = [−y_{t−1}, u_{t−1}]
    let mut rls = Rls::builder(2)
        .forgetting_factor(1.0)
        .initial_covariance_scalar(100.0)
        .build()
        .unwrap();
    for t in 1..SAMPLES {
        rls.update(&[-y[t - 1], u[t - 1]], y[t]).unwrap();
    }
    let orders = OeOrders::siso(1, 1, 1).unwrap();
    let mut est = oe(orders.clone(), RecursionForm::PredictionError);
    run(&mut est, &[&u], &y);
    let fit = pem::fit_oe(&orders, &[&u], &y, &PemOptions::default()).unwrap();
    let (r, o) = (rls.parameters(), est.parameters());
    [r[0], r[1], o[1], o[0], fit.theta[1], fit.theta[0]]
}

/// The start-up allowance on a 20-seed mean: the recursion's transient
/// (θ̂ far from θ while the simulated output in φ is wrong) weighs about
/// k/N in the λ = 1 fit; 0.005 is k ≈ 50 samples of error 1 in 10,000.
const STARTUP_ALLOWANCE: f64 = 0.005;

/// Open loop, coloured noise: ARX (RLS) is biased (the equation error
/// `F v` is correlated with `y_{t−1}`), OE — recursive and batch — is
/// consistent. Prints the table of docs/estimation.md.
#[test]
fn open_loop_oe_is_consistent_where_arx_is_biased() {
    let runs: Vec<[f64; 6]> = (0..SEEDS).map(|s| open_loop_seed(3000 + s)).collect();
    let col = |j: usize| mean_se(&runs.iter().map(|r| r[j]).collect::<Vec<_>>());
    let cell = |(m, se): (f64, f64)| format!("{m:.4} ± {se:.4}");
    println!("| parameter | truth | RLS ARX(1,1) | recursive OE | batch PEM OE |");
    println!("|---|---|---|---|---|");
    for (name, truth, j) in [("f1 (a1)", F1, 0), ("b0", B1, 1)] {
        println!(
            "| {name} | {truth:.4} | {} | {} | {} |",
            cell(col(j)),
            cell(col(j + 2)),
            cell(col(j + 4))
        );
    }
    for (j, truth) in [(0, F1), (1, B1)] {
        let (m, se) = col(j);
        println!(
            "RLS bias {:.4} = {:.1} SE",
            m - truth,
            (m - truth).abs() / se
        );
        for k in [j + 2, j + 4] {
            let (m, se) = col(k);
            assert!(
                (m - truth).abs() < 4.0 * se + STARTUP_ALLOWANCE,
                "column {k}: mean {m} ± {se}, truth {truth}"
            );
        }
    }
    // ARX's f1 (= a1) bias: far outside its standard error
    let (m, se) = col(0);
    assert!((m - F1).abs() > 10.0 * se, "RLS a1 {m} ± {se}");
}

/// The fixed controller of the closed-loop study: `u_t = r_t − K y_t` with
/// a ±1 reference `r` (the plant's delay of 1 keeps the loop causal).
pub const K: f64 = 0.5;

/// One seed under feedback: `[oe f1, oe b0, bj f1, bj b0, bj d1, recursive
/// oe f1, b0]`, the BJ fit with the true noise structure (`nc = 0`, `nd = 1`).
fn closed_loop_seed(seed: u64) -> [f64; 7] {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let r = binary(&mut rng, SAMPLES);
    let v = ar1_noise(&mut rng, D1, SIGMA, SAMPLES);
    let (mut u, mut y) = (vec![0.0; SAMPLES], vec![0.0; SAMPLES]);
    let mut w1 = 0.0;
    for t in 0..SAMPLES {
        let w = if t > 0 { B1 * u[t - 1] - F1 * w1 } else { 0.0 };
        w1 = w;
        y[t] = w + v[t];
        u[t] = r[t] - K * y[t];
    }
    let oe_fit = pem::fit_oe(
        &OeOrders::siso(1, 1, 1).unwrap(),
        &[&u],
        &y,
        &PemOptions::default(),
    )
    .unwrap();
    let bj_fit = pem::fit_bj(
        &BjOrders::siso(1, 0, 1, 1, 1).unwrap(),
        &[&u],
        &y,
        &PemOptions::default(),
    )
    .unwrap();
    // recursive OE too: the same bias
    let mut est = oe(
        OeOrders::siso(1, 1, 1).unwrap(),
        RecursionForm::PredictionError,
    );
    run(&mut est, &[&u], &y);
    let (o, b, r) = (&oe_fit.theta, &bj_fit.theta, est.parameters());
    [o[1], o[0], b[2], b[0], b[1], r[1], r[0]]
}

/// Closed loop, coloured noise: OE's noise model (white) is wrong and `u`
/// is correlated with the noise, so OE is biased; Box–Jenkins with the
/// right noise model (the direct prediction-error method) is consistent.
#[test]
fn closed_loop_oe_is_biased() {
    let runs: Vec<[f64; 7]> = (0..SEEDS).map(|s| closed_loop_seed(4000 + s)).collect();
    let col = |j: usize| mean_se(&runs.iter().map(|r| r[j]).collect::<Vec<_>>());
    let cell = |(m, se): (f64, f64)| format!("{m:.4} ± {se:.4}");
    println!("| parameter | truth | recursive OE | batch PEM OE | batch PEM BJ (nd = 1) |");
    println!("|---|---|---|---|---|");
    for (name, truth, j) in [("f1", F1, 0), ("b0", B1, 1)] {
        println!(
            "| {name} | {truth:.4} | {} | {} | {} |",
            cell(col(j + 5)),
            cell(col(j)),
            cell(col(j + 2))
        );
    }
    println!("| d1 | {D1:.4} | — | — | {} |", cell(col(4)));
    for (j, truth) in [(0, F1), (1, B1)] {
        let (m, se) = col(j);
        println!(
            "batch OE bias {:.4} = {:.1} SE",
            m - truth,
            (m - truth).abs() / se
        );
        assert!((m - truth).abs() > 10.0 * se, "OE col {j}: {m} ± {se}");
        let (m, se) = col(j + 5);
        println!(
            "recursive OE bias {:.4} = {:.1} SE",
            m - truth,
            (m - truth).abs() / se
        );
        assert!(
            (m - truth).abs() > 10.0 * se,
            "recursive OE col {j}: {m} ± {se}"
        );
        let (m, se) = col(j + 2);
        println!(
            "BJ error {:.4} = {:.1} SE",
            m - truth,
            (m - truth).abs() / se
        );
        assert!(
            (m - truth).abs() < 4.0 * se + STARTUP_ALLOWANCE,
            "BJ col {j}: {m} ± {se}"
        );
    }
}

/// The contract: typed errors, a refused sample changes nothing, freeze and
/// reset, and bad orders or options are refused by name.
#[test]
fn the_contract() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let u = binary(&mut rng, 200);
    let y = simulate(&[1.0], &[-0.5], 1, &u);
    let mut est = oe(
        OeOrders::siso(1, 1, 1).unwrap(),
        RecursionForm::PredictionError,
    );
    run(&mut est, &[&u[..100]], &y[..100]);
    let before = est.clone();
    for (bad_u, bad_y) in [
        (f64::NAN, 0.0),
        (0.0, f64::INFINITY),
        (f64::NEG_INFINITY, 0.0),
    ] {
        let err = est.update(&[bad_u], bad_y).unwrap_err();
        assert_eq!(err, RlsError::NonFiniteSample);
        assert_eq!(err.kind(), EstimatorErrorKind::NonFiniteSample);
    }
    let err = est.update(&[1.0, 2.0], 0.0).unwrap_err();
    assert_eq!(err.kind(), EstimatorErrorKind::DimensionMismatch);
    // the refused samples changed nothing: the same errors from here on
    let mut twin = before.clone();
    for t in 100..200 {
        assert_eq!(
            est.update(&[u[t]], y[t]).unwrap().to_bits(),
            twin.update(&[u[t]], y[t]).unwrap().to_bits()
        );
    }
    // predict before update is the update's ŷ
    let p = est.predict_io(&[1.0]);
    let e = est.update_io(&[1.0], 3.0).unwrap();
    assert!((3.0 - e - p).abs() < 1e-12, "{p} vs {}", 3.0 - e);
    assert_eq!(est.last_prediction().to_bits(), (3.0 - e).to_bits());
    // frozen: the error is returned, θ̂ stays
    est.set_adaptation(false);
    let th = est.parameters().to_vec();
    est.update(&[1.0], 5.0).unwrap();
    assert_eq!(est.parameters(), &th[..]);
    assert!(est.diagnostics().flags.contains(EstimatorFlags::FROZEN));
    // reset: the initial state (histories too), still frozen
    est.reset();
    assert_eq!(est.parameters(), &[0.0, 0.0]);
    assert_eq!(est.predict(&[1.0]), 0.0);
    assert!(!est.adaptation_enabled());
    est.set_adaptation(true);
    let mut fresh = oe(
        OeOrders::siso(1, 1, 1).unwrap(),
        RecursionForm::PredictionError,
    );
    for t in 0..50 {
        assert_eq!(
            est.update(&[u[t]], y[t]).unwrap().to_bits(),
            fresh.update(&[u[t]], y[t]).unwrap().to_bits()
        );
    }

    // orders
    assert!(matches!(
        OeOrders::new(&[1, 1], &[1, 1], &[1]),
        Err(BuildError::LengthMismatch { field: "nk", .. })
    ));
    assert!(matches!(
        OeOrders::new(&[], &[], &[]),
        Err(BuildError::LengthMismatch { field: "nb", .. })
    ));
    assert!(matches!(
        OeOrders::new(&[0, 0], &[0, 0], &[1, 1]),
        Err(BuildError::InvalidOption { field: "nb", .. })
    ));
    assert!(matches!(
        OeOrders::siso(1, OeOrders::MAX_NF + 1, 1),
        Err(BuildError::InvalidOption { field: "nf", .. })
    ));
    assert!(matches!(
        BjOrders::siso(1, 1, 40, 1, 1),
        Err(BuildError::InvalidOption { field: "nd", .. })
    ));
    // options
    let o = OeOrders::siso(1, 1, 1).unwrap();
    let unstable_f = Oe::<f64>::builder(o.clone())
        .initial_parameters(&[1.0, -1.2])
        .build();
    assert!(matches!(
        unstable_f,
        Err(BuildError::InvalidOption {
            field: "initial_parameters",
            ..
        })
    ));
    assert!(matches!(
        Oe::<f64>::builder(o.clone()).stability_radius(1.5).build(),
        Err(BuildError::InvalidOption {
            field: "stability_radius",
            ..
        })
    ));
    assert!(matches!(
        Oe::<f64>::builder(o).forgetting_factor(0.0).build(),
        Err(BuildError::InvalidForgettingFactor { .. })
    ));
    assert!(matches!(
        Bj::<f64>::builder(BjOrders::siso(1, 1, 0, 0, 1).unwrap())
            .initial_parameters(&[1.0, 2.0])
            .build(),
        Err(BuildError::InvalidOption {
            field: "initial_parameters",
            ..
        })
    ));
}

/// The projection keeps `F̂` stable: a plant with a pole at 0.97 and a
/// small `P₀`-free start overshoots without it; every step's `F̂` stays
/// inside `|z| < ρ`.
#[test]
fn the_projection_keeps_f_stable() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let u = binary(&mut rng, 2_000);
    let w = simulate(&[0.2], &[-0.97], 1, &u);
    let y: Vec<f64> = w.iter().map(|w| w + 0.5 * gauss(&mut rng)).collect();
    let mut est = Oe::<f64>::builder(OeOrders::siso(1, 1, 1).unwrap())
        .forgetting_factor(1.0)
        .initial_covariance_scalar(1.0e4)
        .build()
        .unwrap();
    let rho = est.stability_radius();
    for t in 0..y.len() {
        est.update_io(&[u[t]], y[t]).unwrap();
        let f1 = est.f_polynomial(0)[0];
        assert!(f1.abs() < rho, "t = {t}: f1 = {f1}");
    }
    println!(
        "projections {}; θ̂ {:?}",
        est.projections(),
        est.parameters()
    );
    assert!(est.projections() > 0, "the data should drive F̂ out");
}

/// `f32` works as `f64` does, to single precision.
#[test]
fn oe_in_f32() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let u = binary(&mut rng, 2_000);
    let y = simulate(&[0.5], &[-0.8], 1, &u);
    let mut est = Oe::<f32>::builder(OeOrders::siso(1, 1, 1).unwrap())
        .forgetting_factor(1.0)
        .initial_covariance_scalar(100.0)
        .build()
        .unwrap();
    for t in 0..u.len() {
        est.update_io(&[u[t] as f32], y[t] as f32).unwrap();
    }
    let th = est.parameters();
    assert!(
        (th[0] - 0.5).abs() < 1e-2 && (th[1] + 0.8).abs() < 1e-2,
        "{th:?}"
    );
    assert!(est.update_io(&[f32::NAN], 0.0).is_err());
}

/// Forgetting works as for `Rls`: after the plant's gain steps from 0.5 to
/// 1.0, λ = 0.98 (a memory of about 50 samples) tracks it, λ = 1 keeps
/// averaging over the whole record; `Forgetting` changes λ between updates
/// and refuses a λ outside (0, 1].
#[test]
fn forgetting_tracks_a_change() {
    use selftune_core::Forgetting;
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let n = 2_000;
    let u = binary(&mut rng, n);
    let before = simulate(&[0.5], &[-0.6], 1, &u);
    let after = simulate(&[1.0], &[-0.6], 1, &u);
    let y: Vec<f64> = (0..n)
        .map(|t| if t < n / 2 { before[t] } else { after[t] } + 0.05 * gauss(&mut rng))
        .collect();
    let build = |lambda: f64| {
        Oe::<f64>::builder(OeOrders::siso(1, 1, 1).unwrap())
            .forgetting_factor(lambda)
            .initial_covariance_scalar(100.0)
            .build()
            .unwrap()
    };
    let (mut fast, mut slow) = (build(0.98), build(1.0));
    run(&mut fast, &[&u], &y);
    run(&mut slow, &[&u], &y);
    println!(
        "λ = 0.98: {:?}; λ = 1: {:?}",
        fast.parameters(),
        slow.parameters()
    );
    assert!(
        (fast.parameters()[0] - 1.0).abs() < 0.05,
        "{:?}",
        fast.parameters()
    );
    assert!(
        (slow.parameters()[0] - 1.0).abs() > 0.1,
        "{:?}",
        slow.parameters()
    );
    assert_eq!(Forgetting::forgetting_factor(&fast), 0.98);
    assert!(fast.set_forgetting_factor(1.5).is_err());
    fast.set_forgetting_factor(0.99).unwrap();
    assert_eq!(Forgetting::forgetting_factor(&fast), 0.99);
}

/// A paused sample (`update_weighted` with `w < 1`) still advances the
/// simulation: it is a frozen step, not a skipped one, so the errors that
/// follow are those of an estimator frozen for that sample.
#[test]
fn a_paused_sample_is_a_frozen_step() {
    use selftune_core::Weighting;
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    let u = binary(&mut rng, 300);
    let w = simulate(&[1.0, 0.5], &[-1.5, 0.7], 1, &u);
    let y: Vec<f64> = w.iter().map(|w| w + 0.1 * gauss(&mut rng)).collect();
    let mut est = oe(
        OeOrders::siso(2, 2, 1).unwrap(),
        RecursionForm::PredictionError,
    );
    run(&mut est, &[&u[..100]], &y[..100]);
    let mut frozen = est.clone();
    assert_eq!(est.weighting(), Weighting::Pause);
    for t in 100..110 {
        let a = est.update_weighted(&[u[t]], y[t], 0.5).unwrap();
        frozen.set_adaptation(false);
        let b = frozen.update(&[u[t]], y[t]).unwrap();
        frozen.set_adaptation(true);
        assert_eq!(a.to_bits(), b.to_bits());
    }
    assert_eq!(est.parameters(), frozen.parameters());
    for t in 110..300 {
        assert_eq!(
            est.update(&[u[t]], y[t]).unwrap().to_bits(),
            frozen.update(&[u[t]], y[t]).unwrap().to_bits()
        );
    }
    assert!(est.update_weighted(&[f64::NAN], 0.0, 0.0).is_err());
}
