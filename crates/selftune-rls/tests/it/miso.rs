//! Several inputs (issue 30 §1, §5): the MISO batch fit against an
//! independent faer QR on a regressor matrix stacked here by hand, recursive
//! MISO RLS against the batch fit, a known two-input plant with a measured
//! disturbance (`nk = 0`), a left-out input (`nb = 0`), ELS and RML on a MISO
//! ARMAX plant, and the typed errors of bad orders and records.

use faer::prelude::SolveLstsq;
use faer::Mat;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use selftune_core::{ArxOrders, ArxParameters, ConfigError, Estimator, InputOrders};
use selftune_kernels::MisoRegressor;
use selftune_rls::{batch, BatchError, BuildError, Els, Rls, Rml};

/// Records of a two-input ARX plant, `u` a random binary signal and `v` a
/// random walk (a slowly moving measured disturbance), with white noise of
/// standard deviation `sigma`:
/// `y_t = 1.2 y_{t−1} − 0.5 y_{t−2} + 0.8 u_{t−1} + 0.3 u_{t−2} + 1.5 v_t + e_t`.
fn two_input_records(seed: u64, samples: usize, sigma: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, sigma).unwrap();
    let (mut u, mut v, mut y) = (vec![0.0; samples], vec![0.0; samples], vec![0.0; samples]);
    for t in 0..samples {
        u[t] = if rng.random::<bool>() { 1.0 } else { -1.0 };
        v[t] = if t == 0 { 0.0 } else { 0.9 * v[t - 1] } + rng.random_range(-0.5..0.5);
        let past = |x: &[f64], k: usize| if t >= k { x[t - k] } else { 0.0 };
        y[t] = 1.2 * past(&y, 1) - 0.5 * past(&y, 2)
            + 0.8 * past(&u, 1)
            + 0.3 * past(&u, 2)
            + 1.5 * v[t]
            + noise.sample(&mut rng);
    }
    (u, v, y)
}

/// θ of [`two_input_records`] for na = 2, nb = [2, 1], nk = [1, 0].
const TWO_INPUT_THETA: [f64; 5] = [-1.2, 0.5, 0.8, 0.3, 1.5];

fn two_input_orders() -> ArxOrders {
    ArxOrders::miso(2, &[InputOrders::new(2, 1), InputOrders::new(1, 0)], 0).unwrap()
}

/// The least-squares solution of `Φ θ ≈ y` by faer's QR with column
/// pivoting (`pivot`) or without, `Φ` row-major.
fn qr_solve(phi: &[f64], n: usize, y: &[f64], pivot: bool) -> Vec<f64> {
    let rows = y.len();
    let a = Mat::from_fn(rows, n, |i, j| phi[i * n + j]);
    let b = Mat::from_fn(rows, 1, |i, _| y[i]);
    let sol = if pivot {
        a.col_piv_qr().solve_lstsq(&b)
    } else {
        a.qr().solve_lstsq(&b)
    };
    (0..n).map(|i| sol.col_as_slice(0)[i]).collect()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// `fit_miso` against a QR solve of a regressor matrix written out here
/// for na = 2, nb = [3, 2], nk = [1, 0] with a constant and an operating
/// point: row `t ≥ 3` is `[−ỹ_{t−1}, −ỹ_{t−2}, ũ_{t−1}, ũ_{t−2}, ũ_{t−3}, ṽ_t, ṽ_{t−1}, 1]`.
#[test]
fn batch_miso_matches_an_independent_qr() {
    let (u, v, y) = two_input_records(3, 400, 0.1);
    let (y0, u0) = (0.5, [0.2, -0.1]);
    let orders = ArxOrders::miso(2, &[InputOrders::new(3, 1), InputOrders::new(2, 0)], 0)
        .unwrap()
        .with_constant(true);
    let fit = batch::fit_miso(orders, &[&u, &v], &y, y0, &u0).unwrap();
    let (mut phi, mut target) = (Vec::new(), Vec::new());
    for t in 3..y.len() {
        let (yt, ut, vt) = (
            |k: usize| y[t - k] - y0,
            |k: usize| u[t - k] - u0[0],
            |k: usize| v[t - k] - u0[1],
        );
        phi.extend_from_slice(&[-yt(1), -yt(2), ut(1), ut(2), ut(3), vt(0), vt(1), 1.0]);
        target.push(y[t] - y0);
    }
    assert_eq!(fit.rows, target.len());
    let scale = fit.theta.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for pivot in [false, true] {
        let reference = qr_solve(&phi, 8, &target, pivot);
        let diff = max_abs_diff(&fit.theta, &reference);
        println!(
            "fit_miso vs hand-stacked QR (column pivoting: {pivot}): max |Δθ| = {diff:.3e} (max |θ| = {scale:.3})"
        );
        // two QR solves of one well-conditioned 397 × 8 problem agree to a
        // few hundred ε of the largest entry
        assert!(diff <= 1e-12 * scale.max(1.0), "{diff:e}");
    }
    println!("cond(Φ) = {:.1}", fit.condition_number);
    // and the fit is near the plant (the extra lags and the bias near zero;
    // in deviation variables the bias absorbs the operating point)
    let truth = [-1.2, 0.5, 0.8, 0.3, 0.0, 1.5, 0.0];
    assert!(
        max_abs_diff(&fit.theta[..7], &truth) < 0.1,
        "{:?}",
        fit.theta
    );
}

/// Recursive MISO RLS, fed by `MisoRegressor` over the complete rows only,
/// with λ = 1 and `P₀ = α I` (α = 10⁸), against `fit_miso` on the same rows.
///
/// RLS computes exactly `argmin ‖Φθ − y‖² + θᵀθ/α`; the prior moves the
/// least-squares solution by `(ΦᵀΦ + I/α)⁻¹ θ̂/α`, at most
/// `‖θ̂‖ / (α λ_min(ΦᵀΦ))`. Here `λ_min(ΦᵀΦ) > 10` (1,000 rows of
/// unit-variance regressors), so the bias is below `10⁻⁸`; the recursion's
/// rounding with `P₀` of 10⁸ adds at most about `α ε λ_max / λ_min ≈ 10⁻⁶`
/// relative in the first steps, damped since. The tolerance is 10⁻⁶.
#[test]
fn recursive_miso_rls_equals_batch_at_lambda_one() {
    let (u, v, y) = two_input_records(5, 1_000, 0.05);
    let orders = two_input_orders();
    let batch_fit = batch::fit_miso(orders, &[&u, &v], &y, 0.0, &[0.0, 0.0]).unwrap();
    let mut est = Rls::builder(orders.n_parameters())
        .forgetting_factor(1.0)
        .initial_covariance_scalar(1e8)
        .build()
        .unwrap();
    let mut reg = MisoRegressor::<f64, [f64; 8]>::fixed(orders).unwrap();
    let mut phi = [0.0; 5];
    for t in 0..y.len() {
        reg.push_inputs(&[u[t], v[t]]);
        reg.regressor(&mut phi);
        if t >= orders.first_complete_sample() {
            assert!(reg.is_complete());
            est.update(&phi, y[t]).unwrap();
        }
        reg.push_output(y[t]);
    }
    let diff = max_abs_diff(est.parameters(), &batch_fit.theta);
    println!("recursive MISO RLS vs fit_miso: max |Δθ| = {diff:.3e}");
    assert!(diff < 1e-6, "{diff:e}");
}

/// The known plant with nb = [2, 1], nk = [1, 0] is recovered by RLS (and
/// exactly, without noise, by the batch fit), and `b_of` returns each
/// input's `B`.
#[test]
fn a_known_two_input_plant_with_a_measured_disturbance_is_recovered() {
    let orders = two_input_orders();
    let (u, v, y) = two_input_records(7, 300, 0.0);
    let exact = batch::fit_miso(orders, &[&u, &v], &y, 0.0, &[0.0, 0.0]).unwrap();
    assert!(
        max_abs_diff(&exact.theta, &TWO_INPUT_THETA) < 1e-10,
        "{:?}",
        exact.theta
    );

    // with noise σ = 0.05 over 5,000 samples the estimate's standard error is
    // about σ / (√N σ_φ) < 10⁻³; 10⁻² is ten of them
    let (u, v, y) = two_input_records(8, 5_000, 0.05);
    let mut est = Rls::builder(5).build().unwrap();
    let mut reg = MisoRegressor::<f64, Vec<f64>>::new(orders).unwrap();
    let mut phi = vec![0.0; 5];
    let mut last_prediction_error = 0.0;
    for t in 0..y.len() {
        reg.push_inputs(&[u[t], v[t]]);
        reg.regressor(&mut phi);
        let y_hat = est.predict(&phi);
        last_prediction_error = est.update(&phi, y[t]).unwrap();
        assert!((y[t] - y_hat - last_prediction_error).abs() < 1e-9);
        reg.push_output(y[t]);
    }
    let theta = est.parameters();
    assert!(max_abs_diff(theta, &TWO_INPUT_THETA) < 1e-2, "{theta:?}");
    assert!(last_prediction_error.abs() < 0.3);
    let p = ArxParameters::new(orders, theta).unwrap();
    assert!(max_abs_diff(p.b_of(0), &[0.8, 0.3]) < 1e-2);
    assert!(max_abs_diff(p.b_of(1), &[1.5]) < 1e-2);
    assert_eq!(p.b(), p.b_of(0));
}

/// An input with nb = 0 has no column: the fit with a third, left-out
/// input (pure noise) equals the two-input fit, and the names skip it.
#[test]
fn nb_zero_leaves_the_input_out() {
    let (u, v, y) = two_input_records(9, 400, 0.1);
    let w: Vec<f64> = (0..y.len()).map(|t| ((t * 7919) % 101) as f64).collect();
    let with_w = ArxOrders::miso(
        2,
        &[
            InputOrders::new(2, 1),
            InputOrders::new(0, 3),
            InputOrders::new(1, 0),
        ],
        0,
    )
    .unwrap();
    let without = ArxOrders::miso(2, &[InputOrders::new(2, 1), InputOrders::new(1, 0)], 0).unwrap();
    assert_eq!(with_w.n_parameters(), 5);
    assert_eq!(with_w.b_range(1), 4..4);
    let a = batch::fit_miso(with_w, &[&u, &w, &v], &y, 0.0, &[0.0; 3]).unwrap();
    let b = batch::fit_miso(without, &[&u, &v], &y, 0.0, &[0.0; 2]).unwrap();
    assert_eq!(a.theta, b.theta);
    let names: Vec<String> = (0..5)
        .map(|i| {
            with_w
                .parameter_name(i)
                .labelled(&["u", "w", "torque"])
                .to_string()
        })
        .collect();
    assert_eq!(names, ["a1", "a2", "b0_u", "b1_u", "b0_torque"]);
    // and the recursive regressor has no entry for it either
    let mut reg = MisoRegressor::<f64, Vec<f64>>::new(with_w).unwrap();
    reg.push_inputs(&[1.0, 1e6, 2.0]);
    let mut phi = [0.0; 5];
    reg.regressor(&mut phi);
    assert_eq!(phi, [0.0, 0.0, 0.0, 0.0, 2.0]);
}

/// ELS and RML on the MISO ARMAX plant
/// `y_t = 0.7 y_{t−1} + u_{t−1} + 0.5 u_{t−2} − 0.8 v_t + e_t + 0.5 e_{t−1}`
/// (C = 1 + 0.5 q⁻¹ is positive real enough for ELS: 1/C − ½ > 0) converge
/// near the truth; θ = [a1, b0_u, b1_u, b0_v, c1].
#[test]
fn els_and_rml_converge_on_a_miso_armax_plant() {
    let orders = ArxOrders::miso(1, &[InputOrders::new(2, 1), InputOrders::new(1, 0)], 1).unwrap();
    let truth = [-0.7, 1.0, 0.5, -0.8, 0.5];
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let noise = Normal::new(0.0, 0.3).unwrap();
    let mut els = Els::builder(orders).build().unwrap();
    let mut rml = Rml::builder(orders).build().unwrap();
    let mut reg = MisoRegressor::<f64, Vec<f64>>::new(orders).unwrap();
    let mut phi = vec![0.0; orders.n_regressors()];
    assert_eq!(phi.len(), 4);
    let (mut u1, mut u2, mut y1, mut e1, mut v) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for _ in 0..20_000 {
        let u = if rng.random::<bool>() { 1.0 } else { -1.0 };
        v = 0.8 * v + rng.random_range(-0.5..0.5);
        let e = noise.sample(&mut rng);
        let y = 0.7 * y1 + u1 + 0.5 * u2 - 0.8 * v + e + 0.5 * e1;
        reg.push_inputs(&[u, v]);
        reg.regressor(&mut phi);
        els.update(&phi, y).unwrap();
        rml.update(&phi, y).unwrap();
        reg.push_output(y);
        (u2, u1, y1, e1) = (u1, u, y, e);
    }
    for (name, theta) in [("els", els.parameters()), ("rml", rml.parameters())] {
        let diff = max_abs_diff(theta, &truth);
        println!("{name}: θ̂ = {theta:.3?}, max |Δθ| = {diff:.3}");
        assert!(diff < 0.03, "{name}: {theta:?}");
    }
    assert!(max_abs_diff(els.b_of(0), &[1.0, 0.5]) < 0.03);
    assert!(max_abs_diff(rml.b_of(1), &[-0.8]) < 0.03);
    assert!(max_abs_diff(els.noise_polynomial(), &[0.5]) < 0.03);
}

/// Bad orders and records give typed errors.
#[test]
fn bad_orders_and_records_give_typed_errors() {
    // orders
    assert_eq!(
        ArxOrders::from_lists(2, &[2, 1], &[1], 0),
        Err(ConfigError::LengthMismatch {
            field: "nk",
            expected: 2,
            found: 1
        })
    );
    assert_eq!(
        ArxOrders::from_lists(2, &[1; 9], &[1; 9], 0),
        Err(ConfigError::OrderTooLarge {
            field: "inputs",
            max: 8
        })
    );
    assert_eq!(
        ArxOrders::miso(2, &[InputOrders::new(1, 1); 9], 0),
        Err(ConfigError::OrderTooLarge {
            field: "inputs",
            max: 8
        })
    );
    assert_eq!(
        ArxOrders::from_lists(2, &[0, 0], &[1, 0], 0),
        Err(ConfigError::ZeroOrder { field: "nb" })
    );
    assert_eq!(
        ArxOrders::from_lists(2, &[1, 256], &[1, 0], 0),
        Err(ConfigError::OrderTooLarge {
            field: "nb",
            max: 255
        })
    );
    assert_eq!(
        ArxOrders::from_lists(2, &[1, 1], &[1, 256], 0),
        Err(ConfigError::OrderTooLarge {
            field: "nk",
            max: 255
        })
    );
    assert_eq!(
        ArxOrders::from_lists(2, &[1, 1], &[1, 0], 33),
        Err(ConfigError::OrderTooLarge {
            field: "nc",
            max: 32
        })
    );
    assert_eq!(
        ArxOrders::miso(2, &[], 0),
        Err(ConfigError::ZeroOrder { field: "inputs" })
    );
    assert_eq!(
        ArxOrders::from_lists(0, &[1, 1], &[1, 0], 0),
        Err(ConfigError::ZeroOrder { field: "na" })
    );

    // records
    let orders = two_input_orders();
    let (u, v, y) = two_input_records(1, 50, 0.1);
    let input = |e: BuildError| Err::<(), _>(BatchError::Input(e));
    let fit = |inputs: &[&[f64]], y: &[f64], u0: &[f64]| {
        batch::fit_miso(orders, inputs, y, 0.0, u0).map(|_| ())
    };
    assert_eq!(
        fit(&[&u], &y, &[0.0, 0.0]),
        input(BuildError::LengthMismatch {
            field: "inputs",
            expected: 2,
            found: 1
        })
    );
    assert_eq!(
        fit(&[&u, &v], &y, &[0.0]),
        input(BuildError::LengthMismatch {
            field: "u0",
            expected: 2,
            found: 1
        })
    );
    assert_eq!(
        fit(&[&u, &v[..49]], &y, &[0.0, 0.0]),
        input(BuildError::LengthMismatch {
            field: "u",
            expected: 50,
            found: 49
        })
    );
    assert_eq!(
        fit(&[&u[..48], &v], &y, &[0.0, 0.0]),
        input(BuildError::LengthMismatch {
            field: "u",
            expected: 50,
            found: 48
        })
    );
    assert_eq!(
        fit(&[&u[..5], &v[..5]], &y[..5], &[0.0, 0.0]),
        Err(BatchError::NotEnoughRows { rows: 3, needed: 6 })
    );
    assert_eq!(
        fit(&[&u, &v], &y, &[f64::NAN, 0.0]),
        input(BuildError::NonFinite {
            field: "operating_point"
        })
    );
    let armax = ArxOrders::miso(2, &[InputOrders::new(1, 1), InputOrders::new(1, 0)], 1).unwrap();
    assert!(matches!(
        batch::fit_miso(armax, &[&u, &v], &y, 0.0, &[0.0, 0.0]),
        Err(BatchError::Input(BuildError::InvalidOption {
            field: "orders",
            ..
        }))
    ));
    // the same signal twice is rank deficient (the existing rank rule)
    let twice = ArxOrders::miso(2, &[InputOrders::new(1, 1), InputOrders::new(1, 1)], 0).unwrap();
    assert!(matches!(
        batch::fit_miso(twice, &[&u, &u], &y, 0.0, &[0.0, 0.0]),
        Err(BatchError::RankDeficient {
            rank: 3,
            columns: 4,
            ..
        })
    ));
    // fit_arx refuses MISO orders instead of reading one column
    assert!(matches!(
        batch::fit_arx(orders, &u, &y, selftune_core::OperatingPoint::absolute()),
        Err(BatchError::Input(BuildError::InvalidOption {
            field: "orders",
            ..
        }))
    ));
    // the initial θ per input
    let mut theta0 = [0.0; 5];
    assert_eq!(
        orders.assemble_theta(&[0.0, 0.0], &[&[1.0], &[2.0]], &[], 0.0, &mut theta0),
        Err(ConfigError::LengthMismatch {
            field: "b_i",
            expected: 2,
            found: 1
        })
    );
    assert_eq!(
        orders.assemble_theta(&[0.0, 0.0], &[&[1.0, 0.5]], &[], 0.0, &mut theta0),
        Err(ConfigError::LengthMismatch {
            field: "b",
            expected: 2,
            found: 1
        })
    );
    assert_eq!(theta0, [0.0; 5]);
}

/// MATLAB's `InitialA`/`InitialB`/`InitialC` through every builder:
/// `initial_polynomials` lays θ₀ out per input, and its errors are the
/// builders' typed errors, reported by `build`.
#[test]
fn every_builder_takes_the_initial_polynomials_per_input() {
    use selftune_rls::{KalmanEstimator, NormalizedGradient, UdRls, WindowRls};
    let orders = two_input_orders();
    let (a, b): (&[f64], &[&[f64]]) = (&[-1.0, 0.25], &[&[0.5, 0.1], &[1.0]]);
    let want = [-1.0, 0.25, 0.5, 0.1, 1.0];
    let n = orders.n_parameters();
    let thetas: Vec<(&str, Vec<f64>)> = vec![
        (
            "rls",
            Rls::builder(n)
                .initial_polynomials(orders, a, b, &[])
                .build()
                .unwrap()
                .parameters()
                .to_vec(),
        ),
        (
            "ud",
            UdRls::builder(n)
                .initial_polynomials(orders, a, b, &[])
                .build()
                .unwrap()
                .parameters()
                .to_vec(),
        ),
        (
            "kalman",
            KalmanEstimator::builder(n)
                .initial_polynomials(orders, a, b, &[])
                .build()
                .unwrap()
                .parameters()
                .to_vec(),
        ),
        (
            "ng",
            NormalizedGradient::builder(n)
                .initial_polynomials(orders, a, b, &[])
                .build()
                .unwrap()
                .parameters()
                .to_vec(),
        ),
        (
            "window",
            WindowRls::builder(n)
                .window_length(50)
                .initial_polynomials(orders, a, b, &[])
                .build()
                .unwrap()
                .parameters()
                .to_vec(),
        ),
    ];
    for (name, theta) in thetas {
        assert_eq!(theta, want, "{name}");
    }
    let armax = ArxOrders::miso(2, &[InputOrders::new(2, 1), InputOrders::new(1, 0)], 1).unwrap();
    let els = Els::builder(armax)
        .initial_polynomials(armax, a, b, &[0.3])
        .build()
        .unwrap();
    assert_eq!(
        (els.b_of(1), els.noise_polynomial()),
        (&[1.0][..], &[0.3][..])
    );
    let rml = Rml::builder(armax)
        .initial_polynomials(armax, a, b, &[0.3])
        .build()
        .unwrap();
    assert_eq!(rml.b_of(0), &[0.5, 0.1]);
    // typed errors, from build
    assert_eq!(
        Rls::builder(n)
            .initial_polynomials(orders, a, &[&[0.5], &[1.0]], &[])
            .build()
            .unwrap_err(),
        BuildError::LengthMismatch {
            field: "b_i",
            expected: 2,
            found: 1
        }
    );
    assert_eq!(
        UdRls::builder(n)
            .initial_polynomials(orders, a, &b[..1], &[])
            .build()
            .unwrap_err(),
        BuildError::LengthMismatch {
            field: "b",
            expected: 2,
            found: 1
        }
    );
    assert_eq!(
        Rls::builder(n + 1)
            .initial_polynomials(orders, a, b, &[])
            .build()
            .unwrap_err(),
        BuildError::LengthMismatch {
            field: "initial_parameters",
            expected: 6,
            found: 5
        }
    );
    assert_eq!(
        Els::builder(armax)
            .initial_polynomials(armax, a, b, &[f64::NAN])
            .build()
            .unwrap_err(),
        BuildError::NonFinite { field: "c" }
    );
}

/// MATLAB's `InitialB` per input: θ₀ assembled from `A₀` and one `B₀` per
/// input starts every estimator there, and a frozen estimator keeps it.
#[test]
fn initial_b_per_input_and_freezing() {
    use selftune_core::Freeze;
    let orders = two_input_orders();
    let mut theta0 = [0.0; 5];
    orders
        .assemble_theta(&[-1.0, 0.25], &[&[0.5, 0.1], &[1.0]], &[], 0.0, &mut theta0)
        .unwrap();
    let mut est = Rls::builder(orders.n_parameters())
        .initial_parameters(&theta0)
        .build()
        .unwrap();
    let p = ArxParameters::new(orders, est.parameters()).unwrap();
    assert_eq!(
        (p.a(), p.b_of(0), p.b_of(1)),
        (&[-1.0, 0.25][..], &[0.5, 0.1][..], &[1.0][..])
    );
    est.set_adaptation(false);
    est.update(&[1.0, 0.0, 1.0, 0.0, 1.0], 10.0).unwrap();
    assert_eq!(est.parameters(), theta0);
    est.set_adaptation(true);
    est.update(&[1.0, 0.0, 1.0, 0.0, 1.0], 10.0).unwrap();
    assert_ne!(est.parameters(), theta0);
}

/// `RecursiveMiso` with `Rls`, in deviation variables from a zero history,
/// against `batch::regularized` (the batch solution RLS computes from
/// `(θ₀, P₀)`) on rows written out here, zero-padded before `t = 0`: the
/// wrapper's sample order (inputs of `t`, `φ_t`, `y_t`), its operating point
/// and its one-step prediction `ŷ_t = φ_tᵀ θ̂_{t−1}`; then freezing.
#[test]
fn recursive_miso_matches_the_regularized_batch_solution() {
    use selftune_core::Freeze;
    use selftune_kernels::RecursiveMiso;
    let (u, v, y) = two_input_records(13, 300, 0.05);
    let (y0, u0) = (2.0, [1.0, -0.5]);
    let (y, u, v): (Vec<f64>, Vec<f64>, Vec<f64>) = (
        y.iter().map(|x| x + y0).collect(),
        u.iter().map(|x| x + u0[0]).collect(),
        v.iter().map(|x| x + u0[1]).collect(),
    );
    let orders = two_input_orders();
    let alpha = 100.0;
    let rls = Rls::builder(5)
        .initial_covariance_scalar(alpha)
        .build()
        .unwrap();
    let reg = MisoRegressor::<f64, Vec<f64>>::new(orders)
        .unwrap()
        .with_operating_point(y0, &u0)
        .unwrap();
    let mut arx = RecursiveMiso::from_parts(rls, reg, vec![0.0; 5]).unwrap();
    let (mut rows, mut target) = (Vec::new(), Vec::new());
    let lag = |x: &[f64], x0: f64, t: usize, k: usize| if t >= k { x[t - k] - x0 } else { 0.0 };
    let mut theta_prev = vec![0.0; 5];
    for t in 0..y.len() {
        let row = [
            -lag(&y, y0, t, 1),
            -lag(&y, y0, t, 2),
            lag(&u, u0[0], t, 1),
            lag(&u, u0[0], t, 2),
            lag(&v, u0[1], t, 0),
        ];
        let by_hand: f64 = row.iter().zip(&theta_prev).map(|(a, b)| a * b).sum::<f64>() + y0;
        let step = arx.step(y[t], &[u[t], v[t]]).unwrap();
        assert!((step.prediction - by_hand).abs() < 1e-9, "t = {t}");
        theta_prev = step.parameters.to_vec();
        rows.extend_from_slice(&row);
        target.push(y[t] - y0);
    }
    let mut p0 = vec![0.0; 25];
    for i in 0..5 {
        p0[i * 6] = alpha;
    }
    let reference = batch::regularized(&rows, 5, &target, &[0.0; 5], &p0, 1.0).unwrap();
    let diff = max_abs_diff(arx.parameters(), &reference);
    println!("RecursiveMiso + Rls vs batch::regularized: max |Δθ| = {diff:.3e}");
    assert!(diff < 1e-9, "{diff:e}");
    assert_eq!(arx.b_of(1), &arx.parameters()[4..5]);
    assert_eq!(arx.a(), &arx.parameters()[..2]);
    // frozen: the prediction is still made, θ̂ stays
    arx.estimator_mut().set_adaptation(false);
    let before = arx.parameters().to_vec();
    let step = arx.step(y0 + 10.0, &[u0[0], u0[1]]).unwrap();
    assert!(step.error.abs() > 1.0);
    assert_eq!(arx.parameters(), before);
    // a non-finite input changes nothing
    assert!(arx.step(y0, &[f64::NAN, 0.0]).is_err());
}
