//! Recursive Box–Jenkins (issue 30 §2): against the batch prediction-error
//! fit of the same record on a known plant (single input and two inputs),
//! `nc = nd = 0` is output error bit for bit, and the contract.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use selftune_core::{Estimator, EstimatorError, EstimatorErrorKind, InputOutputEstimator};
use selftune_rls::bj::{Bj, BjOrders};
use selftune_rls::oe::{Oe, OeOrders, RecursionForm};
use selftune_rls::pem::{self, PemOptions};
use selftune_rls::RlsError;

use crate::oe::{binary, gauss, run, simulate};

fn bj(orders: BjOrders) -> Bj {
    Bj::builder(orders)
        .forgetting_factor(1.0)
        .initial_covariance_scalar(100.0)
        .build()
        .unwrap()
}

/// `v = C/D e` with `C = 1 + c1 q⁻¹`, `D = 1 + d1 q⁻¹`.
fn arma11(rng: &mut ChaCha8Rng, c1: f64, d1: f64, sigma: f64, n: usize) -> Vec<f64> {
    let (mut e1, mut v1) = (0.0, 0.0);
    (0..n)
        .map(|_| {
            let e = sigma * gauss(rng);
            let v = e + c1 * e1 - d1 * v1;
            (e1, v1) = (e, v);
            v
        })
        .collect()
}

/// `y = 0.5 q⁻¹/(1 − 0.8 q⁻¹) u + (1 + 0.5 q⁻¹)/(1 − 0.9 q⁻¹) e`: recursive
/// BJ (λ = 1) ends within 0.02 of the batch fit, and both near the truth.
#[test]
fn recursive_bj_agrees_with_the_batch_fit() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let n = 10_000;
    let u = binary(&mut rng, n);
    let w = simulate(&[0.5], &[-0.8], 1, &u);
    let v = arma11(&mut rng, 0.5, -0.9, 0.2, n);
    let y: Vec<f64> = w.iter().zip(&v).map(|(a, b)| a + b).collect();
    let orders = BjOrders::siso(1, 1, 1, 1, 1).unwrap();
    let fit = pem::fit_bj(&orders, &[&u], &y, &PemOptions::default()).unwrap();
    let mut est = bj(orders);
    run(&mut est, &[&u], &y);
    println!(
        "recursive {:?}\nbatch     {:?}",
        est.parameters(),
        fit.theta
    );
    let truth = [0.5, 0.5, -0.9, -0.8];
    for ((r, p), t) in est.parameters().iter().zip(&fit.theta).zip(truth) {
        assert!((r - p).abs() < 0.02, "recursive {r} vs batch {p}");
        assert!((p - t).abs() < 0.05, "batch {p} vs truth {t}");
    }
    assert_eq!(est.c_polynomial(), &est.parameters()[1..2]);
    assert_eq!(est.d_polynomial(), &est.parameters()[2..3]);
    assert_eq!(est.f_polynomial(0), &est.parameters()[3..]);
}

/// Two inputs with their own `F`, AR(1) noise: recursive against batch.
#[test]
fn miso_bj_agrees_with_the_batch_fit() {
    let mut rng = ChaCha8Rng::seed_from_u64(22);
    let n = 10_000;
    let (u1, u2) = (binary(&mut rng, n), binary(&mut rng, n));
    let w1 = simulate(&[1.0], &[-0.7], 1, &u1);
    let w2 = simulate(&[-0.5], &[0.4], 1, &u2);
    let v = arma11(&mut rng, 0.0, -0.8, 0.3, n);
    let y: Vec<f64> = (0..n).map(|t| w1[t] + w2[t] + v[t]).collect();
    let orders = BjOrders::new(OeOrders::new(&[1, 1], &[1, 1], &[1, 1]).unwrap(), 0, 1).unwrap();
    let fit = pem::fit_bj(&orders, &[&u1, &u2], &y, &PemOptions::default()).unwrap();
    let mut est = bj(orders);
    run(&mut est, &[&u1, &u2], &y);
    println!(
        "recursive {:?}\nbatch     {:?}",
        est.parameters(),
        fit.theta
    );
    // [b0_1, b0_2, d1, f1_1, f1_2]
    let truth = [1.0, -0.5, -0.8, -0.7, 0.4];
    for ((r, p), t) in est.parameters().iter().zip(&fit.theta).zip(truth) {
        assert!((r - p).abs() < 0.02, "recursive {r} vs batch {p}");
        assert!((p - t).abs() < 0.05, "batch {p} vs truth {t}");
    }
}

/// With `C = D = 1` Box–Jenkins is output error: the same errors, bit for
/// bit, in both forms.
#[test]
fn bj_without_a_noise_model_is_oe() {
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let u = binary(&mut rng, 500);
    let w = simulate(&[1.0, 0.3], &[-1.2, 0.4], 1, &u);
    let y: Vec<f64> = w.iter().map(|w| w + 0.3 * gauss(&mut rng)).collect();
    for form in [RecursionForm::PredictionError, RecursionForm::PseudoLinear] {
        let mut b = Bj::<f64>::builder(BjOrders::siso(2, 0, 0, 2, 1).unwrap())
            .form(form)
            .build()
            .unwrap();
        let mut o = Oe::<f64>::builder(OeOrders::siso(2, 2, 1).unwrap())
            .form(form)
            .build()
            .unwrap();
        for t in 0..u.len() {
            let (eb, eo) = (b.update_io(&[u[t]], y[t]), o.update_io(&[u[t]], y[t]));
            assert_eq!(eb.unwrap().to_bits(), eo.unwrap().to_bits());
        }
        assert_eq!(b.parameters(), o.parameters());
    }
}

/// A refused sample leaves the state (noise histories included) untouched.
#[test]
fn a_refused_sample_changes_nothing() {
    let mut rng = ChaCha8Rng::seed_from_u64(24);
    let u = binary(&mut rng, 300);
    let w = simulate(&[0.5], &[-0.8], 1, &u);
    let v = arma11(&mut rng, 0.5, -0.9, 0.2, 300);
    let y: Vec<f64> = w.iter().zip(&v).map(|(a, b)| a + b).collect();
    let mut est = bj(BjOrders::siso(1, 1, 1, 1, 1).unwrap());
    for t in 0..150 {
        est.update_io(&[u[t]], y[t]).unwrap();
    }
    let mut twin = est.clone();
    let err = est.update_io(&[f64::NAN], 0.0).unwrap_err();
    assert_eq!(err, RlsError::NonFiniteSample);
    assert_eq!(err.kind(), EstimatorErrorKind::NonFiniteSample);
    assert!(est.update_io(&[0.0], f64::NAN).is_err());
    assert_eq!(
        est.update_io(&[], 0.0).unwrap_err().kind(),
        EstimatorErrorKind::DimensionMismatch
    );
    for t in 150..300 {
        assert_eq!(
            est.update_io(&[u[t]], y[t]).unwrap().to_bits(),
            twin.update_io(&[u[t]], y[t]).unwrap().to_bits()
        );
    }
}
