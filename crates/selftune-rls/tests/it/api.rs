//! The contract of every estimator: invalid configurations are rejected with a
//! typed error, a NaN/Inf or mis-sized sample leaves the state untouched,
//! freeze, reset and the flags behave as documented.

use crate::common;

use common::*;
use proptest::prelude::*;
use selftune_core::{
    ArxOrders, Covariance, Estimator, EstimatorError, EstimatorErrorKind, EstimatorFlags, Freeze,
    OperatingPoint,
};
use selftune_rls::{
    batch, CovarianceReset, Els, Forgetting, Guard, KalmanEstimator, NormalizedGradient,
    ParameterSet, Rls, RlsError, UdRls,
};

/// An estimator under test: every one can freeze; `covariance_into` copies
/// `P` and returns `true` where there is one (the [`Covariance`] capability).
trait UnderTest: Freeze<f64> + Estimator<f64, Error = RlsError> {
    fn covariance_into(&self, out: &mut [f64]) -> bool;
}

macro_rules! under_test {
    ($($t:ty => $cov:expr),*) => {$(
        impl UnderTest for $t {
            fn covariance_into(&self, out: &mut [f64]) -> bool {
                let copy: fn(&Self, &mut [f64]) -> bool = $cov;
                copy(self, out)
            }
        }
    )*};
}

under_test!(
    Rls => |e, out| { e.covariance(out); true },
    UdRls => |e, out| { e.covariance(out); true },
    KalmanEstimator => |e, out| { e.covariance(out); true },
    NormalizedGradient => |_, _| false
);

fn all_estimators(n: usize) -> Vec<Box<dyn UnderTest>> {
    vec![
        Box::new(Rls::builder(n).forgetting_factor(0.99).build().unwrap()),
        Box::new(
            Rls::builder(n)
                .forgetting(Forgetting::Directional)
                .forgetting_factor(0.98)
                .build()
                .unwrap(),
        ),
        Box::new(
            Rls::builder(n)
                .forgetting_factor(0.95)
                .trace_bound(1e5)
                .build()
                .unwrap(),
        ),
        Box::new(UdRls::builder(n).forgetting_factor(0.99).build().unwrap()),
        Box::new(KalmanEstimator::builder(n).build().unwrap()),
        Box::new(NormalizedGradient::builder(n).build().unwrap()),
    ]
}

#[test]
fn invalid_rls_configurations_are_rejected() {
    use selftune_rls::BuildError::*;
    let e = |b: selftune_rls::RlsBuilder<f64>| b.build().unwrap_err();
    assert_eq!(e(Rls::builder(0)), ZeroParameters);
    for l in [0.0, -0.5, 1.0 + 1e-12, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(
                e(Rls::builder(2).forgetting_factor(l)),
                InvalidForgettingFactor { .. }
            ),
            "{l}"
        );
    }
    for (ts, tau) in [
        (0.0, 1.0),
        (-1.0, 1.0),
        (1.0, 1.0),
        (2.0, 1.0),
        (f64::NAN, 1.0),
        (0.1, f64::INFINITY),
    ] {
        assert!(matches!(
            e(Rls::builder(2).forgetting_time_constant(ts, tau)),
            InvalidTimeConstant { .. }
        ));
    }
    assert!(matches!(
        e(Rls::builder(2).initial_parameters(&[1.0])),
        LengthMismatch { .. }
    ));
    assert!(matches!(
        e(Rls::builder(2).initial_parameters(&[1.0, f64::NAN])),
        NonFinite { .. }
    ));
    for a in [0.0, -1.0] {
        assert!(matches!(
            e(Rls::builder(2).initial_covariance_scalar(a)),
            NotPositiveDefinite { .. }
        ));
    }
    assert!(matches!(
        e(Rls::builder(2).initial_covariance_scalar(f64::INFINITY)),
        NonFinite { .. }
    ));
    assert!(matches!(
        e(Rls::builder(2).initial_covariance_diagonal(&[1.0, 0.0])),
        NotPositiveDefinite { .. }
    ));
    assert!(matches!(
        e(Rls::builder(2).initial_covariance_diagonal(&[1.0])),
        LengthMismatch { .. }
    ));
    assert!(matches!(
        e(Rls::builder(2).initial_covariance(&[1.0, 0.5, 0.4, 1.0])),
        NotSymmetric { .. }
    ));
    assert!(matches!(
        e(Rls::builder(2).initial_covariance(&[1.0, 2.0, 2.0, 1.0])),
        NotPositiveDefinite { .. }
    ));
    assert!(matches!(
        e(Rls::builder(2).initial_covariance(&[1.0, 0.0, 0.0])),
        LengthMismatch { .. }
    ));
    assert!(matches!(
        e(Rls::builder(2).initial_covariance(&[1.0, 0.0, 0.0, f64::NAN])),
        NonFinite { .. }
    ));
    // guards, resets, dead zone, excitation threshold
    assert!(matches!(
        e(Rls::builder(2).constant_trace(0.0)),
        InvalidOption { .. }
    ));
    assert!(matches!(
        e(Rls::builder(2).constant_trace(f64::NAN)),
        NonFinite { .. }
    ));
    assert!(matches!(
        e(Rls::builder(2)
            .initial_covariance_scalar(10.0)
            .trace_bound(19.0)),
        InvalidOption { .. }
    ));
    assert!(matches!(
        e(Rls::builder(2).diagonal_bounds(1.0, 1.0)),
        InvalidOption { .. }
    ));
    assert!(matches!(
        e(Rls::builder(2).diagonal_bounds(-1.0, 1e5)),
        InvalidOption { .. }
    ));
    assert!(matches!(
        e(Rls::builder(2)
            .initial_covariance_scalar(10.0)
            .diagonal_bounds(0.0, 5.0)),
        InvalidOption { .. }
    ));
    assert!(matches!(
        e(Rls::builder(2).covariance_reset(CovarianceReset::Every { samples: 0 })),
        InvalidOption { .. }
    ));
    assert!(matches!(
        e(Rls::builder(2)
            .initial_covariance_scalar(1.0)
            .covariance_reset(CovarianceReset::WhenTraceBelow { min_trace: 2.0 })),
        InvalidOption { .. }
    ));
    assert!(matches!(
        e(Rls::builder(2).dead_zone(-0.1)),
        InvalidOption { .. }
    ));
    assert!(matches!(
        e(Rls::builder(2).excitation_threshold(f64::NAN)),
        NonFinite { .. }
    ));
    assert_eq!(e(Rls::builder(0)).kind(), EstimatorErrorKind::Other);
}

#[test]
fn invalid_variant_configurations_are_rejected() {
    use selftune_rls::BuildError::*;
    assert_eq!(
        UdRls::<f64>::builder(0).build().unwrap_err(),
        ZeroParameters
    );
    assert!(matches!(
        UdRls::<f64>::builder(2).forgetting_factor(1.5).build(),
        Err(InvalidForgettingFactor { .. })
    ));
    assert!(matches!(
        UdRls::<f64>::builder(2)
            .initial_covariance(&[1.0, 2.0, 2.0, 1.0])
            .build(),
        Err(NotPositiveDefinite { .. })
    ));
    assert!(matches!(
        KalmanEstimator::<f64>::builder(2)
            .measurement_variance(-1.0)
            .build(),
        Err(InvalidOption { .. })
    ));
    assert!(matches!(
        KalmanEstimator::<f64>::builder(2)
            .process_noise_scalar(-1.0)
            .build(),
        Err(InvalidOption { .. })
    ));
    assert!(matches!(
        KalmanEstimator::<f64>::builder(2)
            .process_noise(&[1.0, 2.0, 2.0, 1.0])
            .build(),
        Err(NotPositiveDefinite { .. })
    ));
    assert!(matches!(
        KalmanEstimator::<f64>::builder(2)
            .process_noise_diagonal(&[1.0])
            .build(),
        Err(LengthMismatch { .. })
    ));
    // a positive semi-definite R1 is fine
    assert!(KalmanEstimator::<f64>::builder(2)
        .process_noise(&[1.0, 1.0, 1.0, 1.0])
        .build()
        .is_ok());
    for g in [0.0, 2.0, -1.0, f64::NAN] {
        assert!(
            NormalizedGradient::<f64>::builder(2)
                .adaptation_gain(g)
                .build()
                .is_err(),
            "{g}"
        );
    }
    assert!(NormalizedGradient::<f64>::builder(2)
        .normalization_bias(-1.0)
        .build()
        .is_err());
    assert_eq!(
        NormalizedGradient::<f64>::builder(0).build().unwrap_err(),
        ZeroParameters
    );
}

#[test]
fn invalid_batch_problems_are_rejected() {
    use selftune_rls::BatchError::{Input, NotEnoughRows, RankDeficient};
    use selftune_rls::BuildError::*;
    assert_eq!(
        batch::least_squares(&[], 0, &[]).unwrap_err(),
        Input(ZeroParameters)
    );
    assert!(matches!(
        batch::least_squares(&[1.0, 2.0, 3.0], 2, &[1.0, 2.0]),
        Err(Input(LengthMismatch { .. }))
    ));
    assert!(matches!(
        batch::least_squares(&[1.0, 2.0], 2, &[1.0]),
        Err(NotEnoughRows { .. })
    ));
    assert!(matches!(
        batch::least_squares(&[1.0, f64::NAN, 1.0, 1.0, 0.0, 1.0], 2, &[1.0; 3]),
        Err(Input(NonFinite { .. }))
    ));
    // two identical columns
    let phi = [1.0, 1.0, 2.0, 2.0, 3.0, 3.0];
    assert!(matches!(
        batch::least_squares(&phi, 2, &[1.0, 2.0, 3.0]),
        Err(RankDeficient { .. })
    ));
    let orders = ArxOrders::new(2, 2, 1).unwrap();
    let op = OperatingPoint::absolute();
    assert!(matches!(
        batch::fit_arx(orders, &[0.0; 5], &[0.0; 6], op),
        Err(Input(LengthMismatch { .. }))
    ));
    assert!(matches!(
        batch::fit_arx(orders, &[0.0; 5], &[0.0; 5], op),
        Err(NotEnoughRows { .. })
    ));
    // a constant input does not excite the model
    assert!(matches!(
        batch::fit_arx(orders, &[1.0; 50], &[0.0; 50], op),
        Err(RankDeficient { .. })
    ));
    assert!(matches!(
        batch::regularized(&[1.0], 1, &[1.0], &[0.0], &[-1.0], 1.0),
        Err(Input(NotPositiveDefinite { .. }))
    ));
    assert!(matches!(
        batch::regularized(&[1.0], 1, &[1.0], &[0.0], &[1.0], 0.0),
        Err(Input(InvalidForgettingFactor { .. }))
    ));
}

#[test]
fn every_estimator_rejects_bad_samples_and_keeps_its_state() {
    let n = 3;
    let mut r = rng(7);
    let (_, phi, y) = random_regression(&mut r, n, 50, 0.1);
    for mut est in all_estimators(n) {
        for (row, &yt) in phi.chunks(n).zip(&y) {
            est.update(row, yt).unwrap();
        }
        let theta = est.parameters().to_vec();
        let mut p_before = vec![0.0; n * n];
        let has_p = est.covariance_into(&mut p_before);
        let diag = est.diagnostics();
        for (bad_phi, bad_y) in [
            (vec![f64::NAN, 0.0, 0.0], 1.0),
            (vec![0.0, f64::INFINITY, 0.0], 1.0),
            (vec![0.0, 0.0, 0.0], f64::NAN),
            (vec![0.0, 0.0, 0.0], f64::NEG_INFINITY),
        ] {
            let err = est.update(&bad_phi, bad_y).unwrap_err();
            assert_eq!(err, RlsError::NonFiniteSample);
            assert_eq!(err.kind(), EstimatorErrorKind::NonFiniteSample);
        }
        let err = est.update(&[1.0, 2.0], 1.0).unwrap_err();
        assert_eq!(err.kind(), EstimatorErrorKind::DimensionMismatch);
        assert_eq!(est.parameters(), &theta[..]);
        if has_p {
            let mut p_after = vec![0.0; n * n];
            assert!(est.covariance_into(&mut p_after));
            assert_eq!(p_before, p_after);
        }
        assert_eq!(est.diagnostics(), diag);
    }
}

#[test]
fn freeze_and_reset_restore_the_documented_state() {
    let n = 3;
    let mut r = rng(11);
    let (_, phi, y) = random_regression(&mut r, n, 40, 0.1);
    for mut est in all_estimators(n) {
        let theta0 = est.parameters().to_vec();
        let mut p0 = vec![0.0; n * n];
        let has_p = est.covariance_into(&mut p0);
        for (row, &yt) in phi.chunks(n).zip(&y).take(20) {
            est.update(row, yt).unwrap();
        }
        est.set_adaptation(false);
        assert!(!est.adaptation_enabled());
        let frozen = est.parameters().to_vec();
        let e = est.update(&phi[..n], y[0] + 1.0).unwrap();
        assert_eq!(e, est.residual(&phi[..n], y[0] + 1.0));
        assert_eq!(est.parameters(), &frozen[..]);
        assert!(est.diagnostics().flags.contains(EstimatorFlags::FROZEN));
        est.set_adaptation(true);
        est.update(&phi[..n], y[0]).unwrap();
        assert_ne!(est.parameters(), &frozen[..]);
        est.reset();
        assert_eq!(est.parameters(), &theta0[..]);
        assert_eq!(est.diagnostics().samples, 0);
        if has_p {
            let mut p = vec![0.0; n * n];
            assert!(est.covariance_into(&mut p));
            assert_eq!(p, p0);
        }
        // the same data after a reset gives the same estimate
        let mut a = Vec::new();
        for (row, &yt) in phi.chunks(n).zip(&y) {
            est.update(row, yt).unwrap();
        }
        a.extend_from_slice(est.parameters());
        est.reset();
        for (row, &yt) in phi.chunks(n).zip(&y) {
            est.update(row, yt).unwrap();
        }
        assert_eq!(est.parameters(), &a[..]);
    }
}

/// Whether adaptation is enabled is configuration (as λ is): `reset`
/// restores θ̂₀ and P₀ and keeps a frozen estimator frozen, so the update
/// after the reset changes nothing.
#[test]
fn reset_keeps_a_frozen_estimator_frozen() {
    let n = 3;
    let mut r = rng(12);
    let (_, phi, y) = random_regression(&mut r, n, 20, 0.1);
    for mut est in all_estimators(n) {
        let theta0 = est.parameters().to_vec();
        for (row, &yt) in phi.chunks(n).zip(&y) {
            est.update(row, yt).unwrap();
        }
        est.set_adaptation(false);
        est.reset();
        assert!(!est.adaptation_enabled());
        assert_eq!(est.parameters(), &theta0[..]);
        for (row, &yt) in phi.chunks(n).zip(&y) {
            est.update(row, yt).unwrap();
        }
        assert_eq!(est.parameters(), &theta0[..]);
        assert!(est.diagnostics().flags.contains(EstimatorFlags::FROZEN));
        est.set_adaptation(true);
        est.reset();
        assert!(est.adaptation_enabled());
    }
}

/// Every estimator whose θ̂ is its own state takes the same projection as
/// RLS: on data that say θ = [3, −3] with the box [0, 2] × [−1, 1] every
/// estimate stays in the box and the projection acts; the first step equals the clamp (the box's closed-form projection) of the same
/// estimator's unprojected first step, flagged PROJECTED exactly when the
/// clamp moved it; a θ₀ outside the set is refused.
#[test]
fn every_recursive_estimator_takes_the_same_projection() {
    let (lo, hi) = ([0.0, -1.0], [2.0, 1.0]);
    let set = || ParameterSet::box_set(&lo, &hi);
    let theta0 = [1.0, 0.0];
    type Make = fn(Option<ParameterSet<f64>>, &[f64]) -> Result<Box<dyn UnderTest>, String>;
    let makers: [(&str, Make); 4] = [
        ("ud", |p, t0| {
            let mut b = UdRls::builder(2)
                .initial_parameters(t0)
                .forgetting_factor(0.99);
            if let Some(p) = p {
                b = b.projection(p);
            }
            b.build()
                .map(|e| Box::new(e) as Box<dyn UnderTest>)
                .map_err(|e| e.to_string())
        }),
        ("kalman", |p, t0| {
            let mut b = KalmanEstimator::builder(2).initial_parameters(t0);
            if let Some(p) = p {
                b = b.projection(p);
            }
            b.build()
                .map(|e| Box::new(e) as Box<dyn UnderTest>)
                .map_err(|e| e.to_string())
        }),
        ("ngrad", |p, t0| {
            let mut b = NormalizedGradient::builder(2).initial_parameters(t0);
            if let Some(p) = p {
                b = b.projection(p);
            }
            b.build()
                .map(|e| Box::new(e) as Box<dyn UnderTest>)
                .map_err(|e| e.to_string())
        }),
        ("rls", |p, t0| {
            let mut b = Rls::builder(2).initial_parameters(t0);
            if let Some(p) = p {
                b = b.projection(p);
            }
            b.build()
                .map(|e| Box::new(e) as Box<dyn UnderTest>)
                .map_err(|e| e.to_string())
        }),
    ];
    let phis = [
        [1.0, 0.5],
        [0.3, -1.0],
        [-0.7, 0.2],
        [1.0, 1.0],
        [0.1, -0.4],
    ];
    for (name, make) in makers {
        let mut est = make(Some(set()), &theta0).unwrap();
        let mut moved_any = false;
        for (k, phi) in phis.iter().cycle().take(30).enumerate() {
            let y = 3.0 * phi[0] - 3.0 * phi[1];
            est.update(phi, y).unwrap();
            let theta = est.parameters();
            for i in 0..2 {
                assert!(
                    theta[i] >= lo[i] && theta[i] <= hi[i],
                    "{name}, step {k}: {theta:?}"
                );
            }
            if est.diagnostics().flags.contains(EstimatorFlags::PROJECTED) {
                moved_any = true;
            }
        }
        assert!(moved_any, "{name}: the projection never acted");
        let e = make(Some(set()), &[5.0, 0.0]).map(|_| ()).unwrap_err();
        assert!(e.contains("projection"), "{name}: {e}");
    }
    // the first step of each: the clamp of the unprojected first step
    for (name, make) in makers {
        let mut free = make(None, &theta0).unwrap();
        let mut boxed = make(Some(set()), &theta0).unwrap();
        let (phi, y) = ([1.0, 0.5], 3.0 - 1.5);
        free.update(&phi, y).unwrap();
        boxed.update(&phi, y).unwrap();
        let want: Vec<f64> = (0..2)
            .map(|i| free.parameters()[i].clamp(lo[i], hi[i]))
            .collect();
        assert_eq!(boxed.parameters(), &want[..], "{name}");
        let moved = want != free.parameters();
        assert_eq!(
            boxed
                .diagnostics()
                .flags
                .contains(EstimatorFlags::PROJECTED),
            moved,
            "{name}"
        );
    }
    // ELS: the whole θ (a, b, c) in the box
    let orders = ArxOrders::armax(1, 1, 1, 1).unwrap();
    let mut els = Els::builder(orders)
        .projection(ParameterSet::box_set(&[-0.5, 0.0, -0.2], &[0.5, 0.8, 0.2]))
        .build()
        .unwrap();
    let mut y_prev = 0.0;
    for t in 0..200 {
        let u = if t % 3 == 0 { 1.0 } else { -1.0 };
        let y = 0.9 * y_prev + 1.5 * u; // a = −0.9, b = 1.5: outside the box
        els.update(&[-y_prev, u], y).unwrap();
        let th = els.parameters();
        assert!(
            th[0] >= -0.5 && th[0] <= 0.5 && th[1] >= 0.0 && th[1] <= 0.8,
            "{th:?}"
        );
        assert!(th[2] >= -0.2 && th[2] <= 0.2, "{th:?}");
        y_prev = y;
    }
}

#[test]
fn dead_zone_skips_small_errors() {
    let mut est = Rls::builder(1).dead_zone(0.1).build().unwrap();
    est.update(&[1.0], 1.0).unwrap();
    let theta = est.parameters()[0];
    est.update(&[1.0], theta + 0.05).unwrap();
    assert_eq!(est.parameters()[0], theta);
    assert!(est.diagnostics().flags.contains(EstimatorFlags::DEAD_ZONE));
    est.update(&[1.0], theta + 0.5).unwrap();
    assert!(est.parameters()[0] > theta);
    assert!(!est.diagnostics().flags.contains(EstimatorFlags::DEAD_ZONE));
}

#[test]
fn covariance_reset_on_schedule_and_on_condition() {
    let mut est = Rls::builder(2)
        .initial_covariance_scalar(100.0)
        .covariance_reset(CovarianceReset::Every { samples: 10 })
        .build()
        .unwrap();
    for k in 1..=30u64 {
        est.update(&[1.0, (k as f64).sin()], 1.0).unwrap();
        let d = est.diagnostics();
        assert_eq!(
            d.flags.contains(EstimatorFlags::RESET),
            k % 10 == 0,
            "step {k}"
        );
        if k % 10 == 0 {
            assert_eq!(d.trace_p, Some(200.0));
        }
    }
    let mut est = Rls::builder(2)
        .initial_covariance_scalar(100.0)
        .covariance_reset(CovarianceReset::WhenTraceBelow { min_trace: 0.5 })
        .build()
        .unwrap();
    let mut resets = 0;
    for k in 1..=200 {
        est.update(&[1.0, (k as f64).sin()], 1.0).unwrap();
        let d = est.diagnostics();
        if d.flags.contains(EstimatorFlags::RESET) {
            resets += 1;
        }
        assert!(
            d.trace_p.unwrap() >= 0.5 * 0.5,
            "trace fell far below the threshold"
        );
    }
    assert!(resets >= 1);
}

#[test]
fn guards_raise_their_flags_and_report_the_forgetting_in_force() {
    let mut est = Rls::builder(2)
        .forgetting_factor(0.9)
        .initial_covariance_scalar(1.0)
        .guard(Guard::TraceBound { max_trace: 5.0 })
        .build()
        .unwrap();
    // The flag on exactly the samples where the plain λ = 0.9 update would
    // exceed the bound (computed here from P before the step); then the
    // forgetting in force is above 0.9 and the trace is at the bound, else
    // it is 0.9 and the trace the plain update's.
    let mut active = 0;
    for k in 0..200 {
        let before = covariance_of(&est);
        let (plain, _) = rls_covariance_step(&before, &[1.0, 1.0], 0.9);
        let plain_trace = trace(&plain, 2);
        est.update(&[1.0, 1.0], 2.0).unwrap(); // excites one direction only
        let d = est.diagnostics();
        let tr = d.trace_p.unwrap();
        let on = d.flags.contains(EstimatorFlags::GUARD_ACTIVE);
        assert_eq!(on, plain_trace > 5.0, "{k}: plain trace {plain_trace}");
        if on {
            active += 1;
            assert!(d.forgetting_factor.unwrap() > 0.9);
            assert!((tr - 5.0).abs() <= 1e-12 * 5.0, "{k}: tr P = {tr}");
        } else {
            assert_eq!(d.forgetting_factor, Some(0.9));
            assert!(
                (tr - plain_trace).abs() <= 1e-12 * plain_trace,
                "{k}: {tr} vs {plain_trace}"
            );
        }
    }
    assert!(active > 100, "{active} guarded samples");
}

proptest! {
    #![proptest_config(proptest_config(32))]

    /// Any forgetting factor outside (0, 1] is refused, any inside accepted:
    /// the edges 0 and 1, the neighbours of 1 and 0, NaN and ±∞ are drawn
    /// explicitly (a uniform draw never hits them), the interior uniformly.
    #[test]
    fn forgetting_factor_domain(l in prop_oneof![
        3 => prop::sample::select(vec![
            0.0, -0.0, 1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY,
            1.0 + f64::EPSILON, 1.0 - f64::EPSILON / 2.0, f64::MIN_POSITIVE, -f64::MIN_POSITIVE,
        ]),
        1 => -2.0f64..3.0,
    ]) {
        let inside = l > 0.0 && l <= 1.0;
        let ok = Rls::<f64>::builder(3).forgetting_factor(l).build().is_ok();
        prop_assert_eq!(ok, inside, "Rls, λ = {}", l);
        let ok = UdRls::<f64>::builder(3).forgetting_factor(l).build().is_ok();
        prop_assert_eq!(ok, inside, "UdRls, λ = {}", l);
    }

    /// A full P₀ (n = 1…4, a random symmetric matrix shifted by s·I, so both
    /// signs of the smallest eigenvalue occur) is accepted exactly when it is
    /// SPD, checked independently by its eigenvalues (faer's self-adjoint
    /// eigenvalues; the builder uses a Cholesky factorization): accepted if
    /// λ_min > 1e-12·max|λ|, refused if λ_min < −1e-12·max|λ| (between the two
    /// rounding decides).
    #[test]
    fn full_initial_covariance_is_accepted_iff_spd(
        n in 1usize..=4, entries in prop::collection::vec(-2.0f64..2.0, 16), shift in -3.0f64..4.0,
    ) {
        let p0: Vec<f64> = (0..n * n)
            .map(|ij| {
                let (i, j) = (ij / n, ij % n);
                let (lo, hi) = (i.min(j), i.max(j));
                entries[lo * 4 + hi] + if i == j { shift } else { 0.0 }
            })
            .collect();
        let ev = faer::Mat::from_fn(n, n, |i, j| p0[i * n + j])
            .self_adjoint_eigenvalues(faer::Side::Lower)
            .unwrap();
        let scale = ev.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
        let res = Rls::<f64>::builder(n).initial_covariance(&p0).build();
        if ev[0] > 1e-12 * scale { prop_assert!(res.is_ok(), "λ = {:?} refused", ev); }
        if ev[0] < -1e-12 * scale { prop_assert!(res.is_err(), "λ = {:?} accepted", ev); }
    }
}

/// Data of `ỹ_t = 1.5 ỹ_{t−1} − 0.7 ỹ_{t−2} + 0.5 ũ_{t−1} + 0.3 ũ_{t−2} + e_t` around
/// `(y₀, u₀) = (400, 462)`: absolute `(y, u)` per sample.
fn operating_point_data(noise: f64) -> Vec<(f64, f64)> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(18);
    let (mut y1, mut y2, mut u1, mut u2) = (0.0, 0.0, 0.0, 0.0);
    (0..600)
        .map(|_| {
            let u: f64 = if rng.random::<bool>() { 1.0 } else { -1.0 };
            let y = 1.5 * y1 - 0.7 * y2 + 0.5 * u1 + 0.3 * u2 + noise * rng.random::<f64>();
            (y2, y1, u2, u1) = (y1, y, u1, u);
            (400.0 + y, 462.0 + u)
        })
        .collect()
}

/// `RecursiveArx` is the hand-written loop (regressor, update with `y − y₀`,
/// push), bit for bit, with run-time and fixed buffers.
#[test]
fn recursive_arx_is_the_hand_written_loop_bit_for_bit() {
    let orders = ArxOrders::new(2, 2, 1).unwrap().with_constant(true);
    let op = OperatingPoint::new(400.0, 462.0).unwrap();
    let rls = || Rls::builder(5).forgetting_factor(0.99).build().unwrap();
    let mut arx = selftune_kernels::RecursiveArx::new(rls(), orders)
        .unwrap()
        .with_operating_point(op);
    let mut fixed = selftune_kernels::RecursiveArx::<_, f64, [f64; 5]>::fixed(rls(), orders)
        .unwrap()
        .with_operating_point(op);
    let mut est = rls();
    let mut reg = selftune_kernels::ArxRegressor::<f64, Vec<f64>>::new(orders)
        .unwrap()
        .with_operating_point(op);
    let mut phi = [0.0; 5];
    for (y, u) in operating_point_data(0.01) {
        reg.regressor(&mut phi);
        let e = est.update(&phi, reg.to_model_output(y)).unwrap();
        reg.push_output(y);
        reg.push_input(u);
        let step = arx.step(y, u).unwrap();
        assert_eq!(step.error.to_bits(), e.to_bits());
        assert_eq!(step.prediction, y - e);
        let bits = |t: &[f64]| t.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(step.parameters), bits(est.parameters()));
        let step = fixed.step(y, u).unwrap();
        assert_eq!(bits(step.parameters), bits(est.parameters()));
    }
}

/// Forgetting `to_model_output(y)` in a hand-written loop biases θ̂ (the
/// target carries the constant `y₀` the regressor does not); `RecursiveArx`
/// cannot forget it. A non-finite sample is refused and changes nothing.
#[test]
fn recursive_arx_translates_the_target_by_the_operating_point() {
    let orders = ArxOrders::new(2, 2, 1).unwrap();
    let op = OperatingPoint::new(400.0, 462.0).unwrap();
    let truth = [-1.5, 0.7, 0.5, 0.3];
    let mut arx = selftune_kernels::RecursiveArx::new(Rls::builder(4).build().unwrap(), orders)
        .unwrap()
        .with_operating_point(op);
    let mut forgot = Rls::builder(4).build().unwrap();
    let mut reg = selftune_kernels::ArxRegressor::<f64, Vec<f64>>::new(orders)
        .unwrap()
        .with_operating_point(op);
    let mut phi = [0.0; 4];
    for (y, u) in operating_point_data(0.0) {
        arx.step(y, u).unwrap();
        reg.regressor(&mut phi);
        forgot.update(&phi, y).unwrap(); // the silent bias: y, not y − y₀
        reg.push_output(y);
        reg.push_input(u);
    }
    let worst = |theta: &[f64]| {
        theta
            .iter()
            .zip(&truth)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    assert!(worst(arx.parameters()) < 1e-6, "{:?}", arx.parameters());
    assert!(
        worst(forgot.parameters()) > 1e-2,
        "{:?}",
        forgot.parameters()
    );
    let before = arx.parameters().to_vec();
    let err = arx.step(f64::NAN, 462.0).unwrap_err();
    assert_eq!(err.kind(), EstimatorErrorKind::NonFiniteSample);
    assert!(arx.step(400.0, f64::INFINITY).is_err());
    assert_eq!(arx.parameters(), &before[..]);
    let wrong = selftune_kernels::RecursiveArx::<_, f64, Vec<f64>>::new(
        Rls::builder(3).build().unwrap(),
        orders,
    );
    assert!(wrong.is_err());
}

/// ARMAX orders: the estimator keeps the residual history, `RecursiveArx`
/// feeds it the ARX part of `φ`, bit for bit as the hand-written loop.
#[test]
fn recursive_arx_feeds_an_armax_estimator_the_arx_part() {
    let orders = ArxOrders::armax(2, 2, 1, 1).unwrap();
    let op = OperatingPoint::new(400.0, 462.0).unwrap();
    let els = || selftune_rls::Els::builder(orders).build().unwrap();
    let mut arx = selftune_kernels::RecursiveArx::new(els(), orders)
        .unwrap()
        .with_operating_point(op);
    let mut est = els();
    let mut reg = selftune_kernels::ArxRegressor::<f64, Vec<f64>>::new(orders)
        .unwrap()
        .with_operating_point(op);
    let mut phi = [0.0; 4];
    for (y, u) in operating_point_data(0.01) {
        reg.regressor(&mut phi);
        let e = est.update(&phi, reg.to_model_output(y)).unwrap();
        reg.push_output(y);
        reg.push_input(u);
        let step = arx.step(y, u).unwrap();
        assert_eq!(step.error.to_bits(), e.to_bits());
        assert_eq!(step.parameters.len(), 5);
        assert_eq!(step.parameters, est.parameters());
    }
    // an ARX estimator for ARMAX orders is refused
    let rls = Rls::builder(4).build().unwrap();
    assert!(selftune_kernels::RecursiveArx::<_, f64, Vec<f64>>::new(rls, orders).is_err());
}
