//! Property tests of the robust variants (issue 3 §2): wind-up and its guards,
//! agreement of the covariance forms, UD in f32, directional forgetting's
//! invariant subspace, Kalman ≡ RLS, and convergence of every variant.

use crate::common;

use common::*;
use faer::Mat;
use proptest::prelude::*;
use rand::Rng;
use selftune_core::{ArxOrders, Covariance, Estimator, EstimatorFlags};
use selftune_kernels::ArxRegressor;
use selftune_rls::{
    CovarianceReset, CovarianceUpdate, Forgetting, KalmanEstimator, NormalizedGradient, Rls,
    RlsError, UdRls,
};

type Boxed = Box<dyn Estimator<f64, Error = RlsError>>;
type WithP = Box<dyn Covariance<f64, Error = RlsError>>;

fn config(cases: u32) -> ProptestConfig {
    proptest_config(cases)
}

/// ARX(na, nb) data with an exciting ±1 input, then `hold` samples of a
/// constant input (the regressor settles to a constant vector), then exciting
/// again. Returns the regressor rows and outputs.
fn data_with_constant_stretch(
    seed: u64,
    orders: ArxOrders,
    theta: &[f64],
    hold: usize,
) -> (Vec<f64>, Vec<f64>) {
    let mut r = rng(seed);
    let n = orders.n_parameters();
    let mut reg = ArxRegressor::<f64, Vec<f64>>::new(orders).unwrap();
    let mut phi = vec![0.0; n];
    let (mut rows, mut ys) = (Vec::new(), Vec::new());
    let total = 200 + hold + 200;
    for t in 0..total {
        reg.regressor(&mut phi);
        let y: f64 = phi.iter().zip(theta).map(|(p, t)| p * t).sum();
        rows.extend_from_slice(&phi);
        ys.push(y);
        reg.push_output(y);
        let u = if (200..200 + hold).contains(&t) {
            0.7
        } else if r.random::<bool>() {
            1.0
        } else {
            -1.0
        };
        reg.push_input(u);
    }
    (rows, ys)
}

/// What a variant promises about `trace(P)` over a run with a quiet stretch.
#[derive(Debug, Clone, Copy)]
enum Promise {
    /// `trace(P) ≤ bound` at every step (a trace bound, a constant trace,
    /// diagonal bounds `max` (`n·max`), a reset every `m` samples
    /// (`tr P₀·λ^{−m}`: between resets `P ≤ λ^{−m} P₀`)).
    TraceAtMost(f64),
    /// The constant-trace guard: `tr P = c` after every step, as
    /// `docs/estimation.md` promises. The guard rescales `P` by `c/tr P`; the
    /// rescaled trace is `c` up to the rounding of an n-term sum of
    /// products (n ≤ 6 here: a few ulps), so `|tr P − c| ≤ 1e-9·c` has
    /// margin and still fails for any guard that only bounds the trace.
    TraceEquals(f64),
    /// Directional forgetting: information is only forgotten along φ, so no
    /// wind-up (`trace(P) ≤ 1.5 tr P₀`).
    NoWindup,
    /// Kalman: `P_k ≤ P_{k−1} + R1`, so `tr P_k ≤ tr P₀ + k·tr R1` and each step
    /// adds at most `tr R1`: linear growth, not exponential.
    LinearGrowth {
        /// `tr R1`.
        trace_r1: f64,
    },
    /// No guard: UD and Joseph are numerical forms of the same update and wind
    /// up exactly as plain forgetting does (their peak trace equals plain's
    /// to 1e-6 relative).
    SameWindupAsPlain,
    /// Resetting *when the trace falls below* a threshold protects against a
    /// vanishing gain, not against wind-up (as `docs/estimation.md` says): the
    /// trace still grows by more than 10³ over the quiet stretch.
    Unbounded,
}

/// Every variant with a covariance, with a name and the promise it makes on trace(P).
fn guarded_variants(n: usize, lambda: f64, alpha: f64) -> Vec<(&'static str, WithP, Promise)> {
    let b = || {
        Rls::builder(n)
            .forgetting_factor(lambda)
            .initial_covariance_scalar(alpha)
    };
    let tr0 = alpha * n as f64;
    let reset_period = 50u64;
    let r1 = 1e-4;
    vec![
        (
            "directional",
            Box::new(b().forgetting(Forgetting::Directional).build().unwrap()) as WithP,
            Promise::NoWindup,
        ),
        (
            "trace bound",
            Box::new(b().trace_bound(10.0 * tr0).build().unwrap()),
            Promise::TraceAtMost(10.0 * tr0),
        ),
        (
            "constant trace",
            Box::new(b().constant_trace(tr0).build().unwrap()),
            Promise::TraceEquals(tr0),
        ),
        (
            "diagonal bounds",
            Box::new(b().diagonal_bounds(1e-6, 10.0 * alpha).build().unwrap()),
            Promise::TraceAtMost(10.0 * alpha * n as f64),
        ),
        (
            "reset schedule",
            Box::new(
                b().covariance_reset(CovarianceReset::Every {
                    samples: reset_period,
                })
                .build()
                .unwrap(),
            ),
            Promise::TraceAtMost(tr0 * lambda.powi(-(reset_period as i32))),
        ),
        (
            "reset below a trace",
            Box::new(
                b().covariance_reset(CovarianceReset::WhenTraceBelow {
                    min_trace: 0.5 * tr0,
                })
                .build()
                .unwrap(),
            ),
            Promise::Unbounded,
        ),
        (
            "kalman",
            Box::new(
                KalmanEstimator::builder(n)
                    .initial_covariance_scalar(alpha)
                    .process_noise_scalar(r1)
                    .measurement_variance(1.0)
                    .build()
                    .unwrap(),
            ),
            Promise::LinearGrowth {
                trace_r1: r1 * n as f64,
            },
        ),
        (
            "ud",
            Box::new(
                UdRls::builder(n)
                    .forgetting_factor(lambda)
                    .initial_covariance_scalar(alpha)
                    .build()
                    .unwrap(),
            ),
            Promise::SameWindupAsPlain,
        ),
        (
            "joseph",
            Box::new(
                b().covariance_update(CovarianceUpdate::Joseph)
                    .build()
                    .unwrap(),
            ),
            Promise::SameWindupAsPlain,
        ),
    ]
}

proptest! {
    #![proptest_config(config(12))]

    /// Over a run with a long constant-input stretch, plain exponential
    /// forgetting winds up (trace(P) grows by more than three orders of
    /// magnitude), while every variant keeps P exactly symmetric (UD: by
    /// construction), positive definite and finite, and each keeps the
    /// promise it makes on trace(P), checked at every step ([`Promise`]):
    /// the guards their bound, Kalman its linear growth, directional
    /// forgetting no wind-up; UD and Joseph (no guard) wind up exactly like
    /// plain forgetting, and resetting when the trace falls below a threshold
    /// does not bound the growth.
    #[test]
    fn guards_prevent_windup_that_plain_forgetting_shows(
        seed in any::<u64>(), na in 1usize..=3, nb in 1usize..=3,
        lambda in prop::sample::select(vec![0.9f64, 0.95, 0.98]),
    ) {
        let orders = ArxOrders::new(na, nb, 1).unwrap();
        let n = orders.n_parameters();
        let theta = random_arx(&mut rng(seed ^ 0x5eed), orders);
        // long enough for λ^{−hold} ≥ 10⁵
        let hold = (5.0 * std::f64::consts::LN_10 / -lambda.ln()).ceil() as usize;
        let (phi, y) = data_with_constant_stretch(seed, orders, &theta, hold);
        let alpha = 1.0;
        let tr0 = alpha * n as f64;

        let mut plain = Rls::builder(n).forgetting_factor(lambda).initial_covariance_scalar(alpha).build().unwrap();
        let mut trace_before = 0.0;
        let mut trace_max: f64 = 0.0;
        for (k, (row, &yt)) in phi.chunks(n).zip(&y).enumerate() {
            plain.update(row, yt).unwrap();
            let t = plain.diagnostics().trace_p.unwrap();
            if k == 199 { trace_before = t; }
            if k >= 200 { trace_max = trace_max.max(t); }
        }
        prop_assert!(trace_max > 1e3 * trace_before,
            "plain forgetting did not wind up: {trace_before:e} -> {trace_max:e}");

        for (name, mut est, promise) in guarded_variants(n, lambda, alpha) {
            let mut est_max: f64 = 0.0;
            let (mut stretch_start, mut stretch_max) = (0.0, 0.0f64);
            let mut previous = tr0;
            for (k, (row, &yt)) in phi.chunks(n).zip(&y).enumerate() {
                est.update(row, yt).unwrap();
                let tk = est.diagnostics().trace_p.unwrap();
                if k == 199 { stretch_start = tk; }
                if k >= 200 { stretch_max = stretch_max.max(tk); }
                match promise {
                    Promise::TraceAtMost(b) => {
                        prop_assert!(tk <= b * (1.0 + 1e-12), "{name}: trace {tk} above its bound {b} at {k}");
                    }
                    Promise::TraceEquals(c) => {
                        prop_assert!((tk - c).abs() <= 1e-9 * c, "{name}: trace {tk} ≠ {c} at {k}");
                        let t = trace(&covariance_of(&est), n);
                        prop_assert!((t - c).abs() <= 1e-9 * c, "{name}: tr P {t} ≠ {c} at {k}");
                    }
                    Promise::LinearGrowth { trace_r1 } => {
                        let steps = (k + 1) as f64;
                        let bound = tr0 + steps * trace_r1;
                        prop_assert!(tk <= bound * (1.0 + 1e-12),
                            "{name}: trace {tk} above tr P₀ + k·tr R1 = {bound} at {k}");
                        prop_assert!(tk - previous <= trace_r1 * (1.0 + 1e-9) + 1e-12 * previous,
                            "{name}: one step added {} > tr R1 = {trace_r1} at {k}", tk - previous);
                    }
                    _ => {}
                }
                previous = tk;
                if k % 23 == 0 || k == y.len() - 1 {
                    let p = covariance_of(&est);
                    prop_assert!(exactly_symmetric(&p, n), "{name}: P not symmetric at {k}");
                    prop_assert!(positive_definite(&p, n), "{name}: P not SPD at {k}");
                    let t = trace(&p, n);
                    est_max = est_max.max(t);
                    if name == "diagonal bounds" {
                        let worst = (0..n).map(|i| p[i * n + i]).fold(0.0, f64::max);
                        prop_assert!(worst <= 10.0 * alpha * (1.0 + 1e-12), "diagonal {worst} above its bound");
                    }
                    if let Promise::TraceAtMost(b) = promise {
                        prop_assert!(t <= b * (1.0 + 1e-12), "{name}: trace {t} above its bound {b}");
                    }
                }
            }
            match promise {
                Promise::NoWindup => {
                    // information is only forgotten along φ: no wind-up
                    prop_assert!(est_max <= 1.5 * alpha * n as f64, "{name}: wound up to {est_max:e}");
                }
                Promise::SameWindupAsPlain => {
                    prop_assert!((stretch_max - trace_max).abs() <= 1e-6 * trace_max,
                        "{name}: peak trace {stretch_max:e}, plain forgetting's {trace_max:e}");
                }
                Promise::Unbounded => {
                    prop_assert!(stretch_max > 1e3 * stretch_start,
                        "{name}: did not wind up ({stretch_start:e} -> {stretch_max:e})");
                }
                _ => {}
            }
        }
    }

    /// Joseph, symmetrized and UD agree with the standard form in f64.
    #[test]
    fn covariance_forms_agree_in_f64(
        seed in any::<u64>(), n in 1usize..=10,
        lambda in prop::sample::select(vec![1.0, 0.99, 0.95]),
    ) {
        let mut r = rng(seed);
        let (_, phi, y) = random_regression(&mut r, n, 400, 0.3);
        let p0 = random_spd(&mut r, n, 1.0);
        let b = || Rls::builder(n).forgetting_factor(lambda).initial_covariance(&p0);
        let mut standard = b().build().unwrap();
        let mut others: Vec<(&str, WithP)> = vec![
            ("symmetrized", Box::new(b().covariance_update(CovarianceUpdate::Symmetrized).build().unwrap())),
            ("joseph", Box::new(b().covariance_update(CovarianceUpdate::Joseph).build().unwrap())),
            ("ud", Box::new(UdRls::builder(n).forgetting_factor(lambda).initial_covariance(&p0).build().unwrap())),
        ];
        for (row, &yt) in phi.chunks(n).zip(&y) {
            let e = standard.update(row, yt).unwrap();
            for (name, o) in others.iter_mut() {
                let eo = o.update(row, yt).unwrap();
                prop_assert!((e - eo).abs() <= 1e-9 * (1.0 + e.abs()), "{name}: ε {eo} vs {e}");
            }
        }
        let p_std = covariance_of(&standard);
        for (name, o) in &others {
            let dt = max_rel_diff(o.parameters(), standard.parameters());
            let dp = max_rel_diff(&covariance_of(o), &p_std);
            prop_assert!(dt < 1e-10 && dp < 1e-9, "{name}: θ {dt:e}, P {dp:e}");
        }
    }

    /// Directional forgetting leaves P⁻¹ unchanged on the directions the data
    /// never excite: with P₀ = α·I, P v = α v for every v ⊥ the excited
    /// subspace; exponential forgetting does not (P v = α λ^{−N} v).
    #[test]
    fn directional_forgetting_keeps_unexcited_directions(
        seed in any::<u64>(), n in 2usize..=8, lambda in 0.9f64..0.999, alpha in 0.1f64..100.0,
    ) {
        let mut r = rng(seed);
        let k = r.random_range(1..n); // dimension of the excited subspace
        // a random orthogonal basis Q by faer QR
        let a = Mat::from_fn(n, n, |_, _| r.random_range(-1.0..1.0));
        let q = a.qr().compute_Q();
        let mut dir = Rls::builder(n)
            .forgetting(Forgetting::Directional)
            .forgetting_factor(lambda)
            .initial_covariance_scalar(alpha)
            .build()
            .unwrap();
        let mut expo = Rls::builder(n).forgetting_factor(lambda).initial_covariance_scalar(alpha).build().unwrap();
        let steps: i32 = 300;
        for _ in 0..steps {
            // φ = Σ_{j<k} z_j q_j
            let z: Vec<f64> = (0..k).map(|_| r.random_range(-1.0..1.0)).collect();
            let phi: Vec<f64> = (0..n).map(|i| (0..k).map(|j| q[(i, j)] * z[j]).sum()).collect();
            let y = phi.iter().sum::<f64>();
            dir.update(&phi, y).unwrap();
            expo.update(&phi, y).unwrap();
        }
        let pd = covariance_of(&dir);
        let pe = covariance_of(&expo);
        for j in k..n {
            let v: Vec<f64> = (0..n).map(|i| q[(i, j)]).collect();
            let pv: Vec<f64> = (0..n).map(|i| (0..n).map(|l| pd[i * n + l] * v[l]).sum()).collect();
            let err = pv.iter().zip(&v).map(|(a, b)| (a - alpha * b).abs()).fold(0.0, f64::max);
            prop_assert!(err < 1e-8 * alpha, "directional: ‖Pv − αv‖ = {err:e}");
            // exponential forgetting: P v = α λ^{−N} v exactly on the same directions
            let vpv: f64 = (0..n).map(|i| v[i] * (0..n).map(|l| pe[i * n + l] * v[l]).sum::<f64>()).sum();
            let grown = alpha * lambda.powi(-steps);
            prop_assert!((vpv - grown).abs() < 1e-8 * grown, "exponential: vᵀPv = {vpv}, expected {grown}");
        }
        prop_assert!(positive_definite(&pd, n));
    }

    /// The Kalman estimator with R1 = 0 and P₀ scaled by R2 gives the same θ̂
    /// as RLS with λ = 1.
    #[test]
    fn kalman_with_zero_process_noise_is_rls(
        seed in any::<u64>(), n in 1usize..=8, r2 in 0.01f64..100.0,
    ) {
        let mut r = rng(seed);
        let (_, phi, y) = random_regression(&mut r, n, 300, 0.5);
        let p0 = random_spd(&mut r, n, 0.5);
        let p0_k: Vec<f64> = p0.iter().map(|v| v * r2).collect();
        let mut rls = Rls::builder(n).initial_covariance(&p0).build().unwrap();
        let mut kal = KalmanEstimator::builder(n)
            .initial_covariance(&p0_k)
            .process_noise_scalar(0.0)
            .measurement_variance(r2)
            .build()
            .unwrap();
        for (row, &yt) in phi.chunks(n).zip(&y) {
            rls.update(row, yt).unwrap();
            kal.update(row, yt).unwrap();
        }
        let err = max_rel_diff(kal.parameters(), rls.parameters());
        prop_assert!(err < 1e-9, "relative difference {err:e}");
    }
}

fn all_variants(n: usize) -> Vec<(&'static str, Boxed, f64)> {
    let b = || Rls::builder(n).forgetting_factor(0.98);
    vec![
        ("standard", Box::new(b().build().unwrap()) as Boxed, 1e-8),
        (
            "symmetrized",
            Box::new(
                b().covariance_update(CovarianceUpdate::Symmetrized)
                    .build()
                    .unwrap(),
            ),
            1e-8,
        ),
        (
            "joseph",
            Box::new(
                b().covariance_update(CovarianceUpdate::Joseph)
                    .build()
                    .unwrap(),
            ),
            1e-8,
        ),
        (
            "directional",
            Box::new(b().forgetting(Forgetting::Directional).build().unwrap()),
            1e-6,
        ),
        (
            "constant trace",
            Box::new(
                b().forgetting_factor(1.0)
                    .constant_trace(1.0)
                    .build()
                    .unwrap(),
            ),
            1e-8,
        ),
        (
            "trace bound",
            Box::new(b().trace_bound(1e5 * n as f64).build().unwrap()),
            1e-8,
        ),
        (
            "diagonal bounds",
            Box::new(b().diagonal_bounds(1e-8, 1e4).build().unwrap()),
            1e-8,
        ),
        (
            "reset",
            Box::new(
                b().covariance_reset(CovarianceReset::Every { samples: 500 })
                    .build()
                    .unwrap(),
            ),
            1e-8,
        ),
        (
            "ud",
            Box::new(UdRls::builder(n).forgetting_factor(0.98).build().unwrap()),
            1e-8,
        ),
        (
            "kalman",
            Box::new(
                KalmanEstimator::builder(n)
                    .process_noise_scalar(1e-3)
                    .build()
                    .unwrap(),
            ),
            1e-8,
        ),
        (
            "normalized gradient",
            Box::new(NormalizedGradient::builder(n).build().unwrap()),
            1e-3,
        ),
    ]
}

proptest! {
    #![proptest_config(config(12))]

    /// Every variant converges to the true θ on a persistently exciting,
    /// noise-free ARX plant (normalized gradient, a first-order method, to a
    /// looser tolerance; directional forgetting keeps a trace of its prior
    /// along weakly excited directions).
    #[test]
    fn every_variant_converges_on_noise_free_arx(
        seed in any::<u64>(), na in 1usize..=2, nb in 1usize..=2,
    ) {
        let mut r = rng(seed);
        let orders = ArxOrders::new(na, nb, 1).unwrap();
        let theta = random_arx(&mut r, orders);
        let (phi, y) = arx_data(&mut r, orders, &theta, 3000);
        let n = orders.n_parameters();
        // barely identifiable models (a pole nearly cancelling a zero) are left out
        prop_assume!(min_information(&phi, n) >= 30.0);
        for (name, mut est, tol) in all_variants(n) {
            for (row, &yt) in phi.chunks(n).zip(&y) {
                est.update(row, yt).unwrap();
            }
            let err = max_rel_diff(est.parameters(), &theta);
            prop_assert!(err < tol, "{name}: relative error {err:e} > {tol:e}");
        }
    }
}

fn min_eigenvalue_2x2(p: &[f32]) -> f64 {
    let (a, b, c) = (f64::from(p[0]), f64::from(p[1]), f64::from(p[3]));
    (a + c) / 2.0 - (((a - c) / 2.0).powi(2) + b * b).sqrt()
}

/// An ill-conditioned f32 case: nearly collinear regressors φ = [1, 1 ± 10⁻⁴]
/// with P₀ = 10⁶·I and λ = 0.99. The standard form loses positive
/// definiteness within a few steps; UD keeps D > 0 (hence P = U D Uᵀ positive
/// definite) at every step and a far better estimate.
#[test]
fn ud_keeps_positive_definiteness_in_f32_where_the_standard_form_fails() {
    let mut standard = Rls::<f32>::builder(2)
        .forgetting_factor(0.99)
        .initial_covariance_scalar(1e6)
        .build()
        .unwrap();
    let mut ud = UdRls::<f32>::builder(2)
        .forgetting_factor(0.99)
        .initial_covariance_scalar(1e6)
        .build()
        .unwrap();
    let mut standard_lost = None;
    for t in 0..2000 {
        let phi = [1.0f32, 1.0 + 1e-4 * if t % 2 == 0 { 1.0 } else { -1.0 }];
        let y = phi[0] + 2.0 * phi[1];
        // the standard form may even refuse a sample once φᵀPφ < 0
        let _ = standard.update(&phi, y);
        ud.update(&phi, y).unwrap();
        let mut p = [0f32; 4];
        standard.covariance(&mut p);
        let min_eig = min_eigenvalue_2x2(&p);
        if standard_lost.is_none() && (min_eig.is_nan() || min_eig <= 0.0) {
            standard_lost = Some(t);
        }
        assert!(
            ud.d().iter().all(|&d| d > 0.0 && d.is_finite()),
            "UD lost D > 0 at {t}"
        );
        // U unit triangular and D > 0: P = U D Uᵀ is positive definite exactly
        // (forming it in f32 would round it, which is the point of UD).
        let u = ud.u();
        assert!(u[(0, 0)] == 1.0 && u[(1, 1)] == 1.0 && u[(1, 0)] == 0.0);
    }
    assert!(
        standard_lost.is_some(),
        "the standard form kept P positive definite: the case is not ill-conditioned"
    );
    let err = |est: &dyn Estimator<f32, Error = RlsError>| {
        (f64::from(est.parameters()[0]) - 1.0).abs() + (f64::from(est.parameters()[1]) - 2.0).abs()
    };
    assert!(err(&ud) < 1e-2, "UD estimate error {}", err(&ud));
    assert!(
        err(&ud) < 0.1 * err(&standard),
        "UD {} vs standard {}",
        err(&ud),
        err(&standard)
    );
}

/// The poorly-excited flag is raised on a constant regressor and the guard flag
/// while a trace bound acts, each on exactly the samples its rule names
/// (computed here from the covariance before the step): POORLY_EXCITED iff
/// `φᵀPφ < 10⁻²`, GUARD_ACTIVE iff the plain λ = 0.9 update would take
/// `tr P` above 4 (then the guard keeps `tr P = 4`). With φ = [1, 0] the
/// unexcited `P₂₂` grows by 1/0.9 a step, so the bound is first reached by
/// the 13th update, sample 12 counted from 0 (`0.9^{−13} = 3.93` plus
/// `P₁₁ ≈ 0.1`), and acts from then on.
#[test]
fn flags_report_poor_excitation_and_active_guards() {
    let mut est = Rls::builder(2)
        .forgetting_factor(0.9)
        .initial_covariance_scalar(1.0)
        .trace_bound(4.0)
        .excitation_threshold(1e-2)
        .build()
        .unwrap();
    let (mut poor, mut guard) = (0, None);
    for k in 0..300 {
        let before = covariance_of(&est);
        let (plain, r) = rls_covariance_step(&before, &[1.0, 0.0], 0.9);
        est.update(&[1.0, 0.0], 1.0).unwrap();
        let f = est.diagnostics().flags;
        assert_eq!(
            f.contains(EstimatorFlags::POORLY_EXCITED),
            r < 1e-2,
            "{k}: φᵀPφ = {r}"
        );
        let above = trace(&plain, 2) > 4.0;
        assert_eq!(f.contains(EstimatorFlags::GUARD_ACTIVE), above, "{k}");
        if above {
            let t = trace(&covariance_of(&est), 2);
            assert!((t - 4.0).abs() <= 1e-12 * 4.0, "{k}: tr P = {t}");
            guard.get_or_insert(k);
        }
        poor += usize::from(r < 1e-2);
    }
    assert_eq!(
        guard,
        Some(12),
        "the bound is first reached by the 13th update"
    );
    assert!(poor > 100, "{poor} poorly excited samples");
}

/// Along a repeated regressor, directional forgetting drives `φᵀPφ` to its
/// fixed point `(1 − λ)/λ` (it does forget there), where λ = 1 would drive it to 0.
#[test]
fn directional_forgetting_forgets_along_the_excited_direction() {
    for lambda in [0.9f64, 0.98, 0.995] {
        let mut est = Rls::builder(3)
            .forgetting(Forgetting::Directional)
            .forgetting_factor(lambda)
            .initial_covariance_scalar(10.0)
            .build()
            .unwrap();
        let phi = [1.0, -2.0, 0.5];
        for _ in 0..20_000 {
            est.update(&phi, 1.0).unwrap();
        }
        est.update(&phi, 1.0).unwrap();
        let r = est.diagnostics().excitation.unwrap();
        let fixed_point = (1.0 - lambda) / lambda;
        assert!(
            (r - fixed_point).abs() < 1e-6 * fixed_point,
            "λ = {lambda}: φᵀPφ = {r}, expected {fixed_point}"
        );
    }
}

/// Kalman with `R1 = q > 0` against a closed form (issue 26 §3.13): for a
/// random-walk parameter observed with `φ = 1`, the prior covariance obeys
/// the scalar Riccati recursion `p ← p·r/(p + r) + q`, whose fixed point is
/// the positive root of `p² − q·p − q·r = 0`,
/// `p* = (q + √(q² + 4qr))/2`. The recursion contracts with factor
/// `(r/(p* + r))² < 1` near `p*` (far above it `p_k ≈ r/k`, so it arrives
/// within `r/p*` steps); the slowest case here, `q = 10⁻⁶, r = 1`, has
/// `p* ≈ 10⁻³` and a factor 0.998, so 30,000 steps leave an error below
/// `e^{−50}` and rounding is all that is left (1e-12 relative is ~4000 ulps
/// of slack for a contraction, whose rounding errors do not accumulate).
#[test]
fn kalman_random_walk_covariance_converges_to_the_riccati_root() {
    for (q, r, p0) in [
        (1e-3f64, 1e-2f64, 1e4f64),
        (1e-1, 1.0, 1e-6),
        (0.5, 2.0, 3.0),
        (1e-6, 1.0, 1e2),
    ] {
        let mut est = KalmanEstimator::builder(1)
            .initial_covariance_scalar(p0)
            .process_noise_scalar(q)
            .measurement_variance(r)
            .build()
            .unwrap();
        let mut rng = rng(7);
        for _ in 0..30_000 {
            // the covariance does not depend on y: any data will do
            est.update(&[1.0], rng.random_range(-1.0..1.0)).unwrap();
        }
        let p = est.covariance_matrix()[(0, 0)];
        let root = 0.5 * (q + (q * q + 4.0 * q * r).sqrt());
        assert!(
            (root * root - q * root - q * r).abs() <= 1e-12 * q * r,
            "the root does not solve the Riccati equation"
        );
        assert!(
            (p - root).abs() <= 1e-12 * root,
            "q = {q}, r = {r}: P = {p}, Riccati root {root}"
        );
    }
}

/// One Kalman step against the textbook update written out here with a full
/// `R1` (Ljung, *System Identification*, (11.67)):
/// `K = Pφ/(R2 + φᵀPφ)`, `θ̂⁺ = θ̂ + K(y − φᵀθ̂)`, `P⁺ = (I − Kφᵀ)P + R1`.
/// The two are the same arithmetic up to the order of the rounding (`n = 4`,
/// entries of order 1): agreement to 1e-12 relative.
#[test]
fn one_kalman_step_matches_the_textbook_update() {
    let n = 4;
    let mut r = rng(26);
    for _ in 0..20 {
        let p0 = random_spd(&mut r, n, 1.0);
        let r1 = random_spd(&mut r, n, 0.1);
        let theta0: Vec<f64> = (0..n).map(|_| r.random_range(-1.0..1.0)).collect();
        let phi: Vec<f64> = (0..n).map(|_| r.random_range(-2.0..2.0)).collect();
        let y: f64 = r.random_range(-1.0..1.0);
        let r2 = r.random_range(0.01..2.0);
        let mut est = KalmanEstimator::builder(n)
            .initial_parameters(&theta0)
            .initial_covariance(&p0)
            .process_noise(&r1)
            .measurement_variance(r2)
            .build()
            .unwrap();
        est.update(&phi, y).unwrap();

        let pphi: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| p0[i * n + j] * phi[j]).sum())
            .collect();
        let s = r2 + phi.iter().zip(&pphi).map(|(a, b)| a * b).sum::<f64>();
        let k: Vec<f64> = pphi.iter().map(|v| v / s).collect();
        let eps = y - phi.iter().zip(&theta0).map(|(a, b)| a * b).sum::<f64>();
        let theta1: Vec<f64> = theta0.iter().zip(&k).map(|(t, ki)| t + ki * eps).collect();
        // (I − Kφᵀ)P: row i is P's row i minus K_i·(φᵀP)
        let p1: Vec<f64> = (0..n * n)
            .map(|ij| {
                let (i, j) = (ij / n, ij % n);
                let phit_p_j: f64 = (0..n).map(|l| phi[l] * p0[l * n + j]).sum();
                p0[ij] - k[i] * phit_p_j + r1[ij]
            })
            .collect();
        let dt = max_rel_diff(est.parameters(), &theta1);
        let dp = max_rel_diff(&covariance_of(&est), &p1);
        assert!(dt < 1e-12 && dp < 1e-12, "θ {dt:e}, P {dp:e}");
    }
}
