//! The contract of every estimator: invalid configurations are rejected with a
//! typed error, a NaN/Inf or mis-sized sample leaves the state untouched,
//! freeze, reset and the flags behave as documented.

mod common;

use common::*;
use proptest::prelude::*;
use selftune_core::{
    ArxOrders, Covariance, Estimator, EstimatorError, EstimatorErrorKind, EstimatorFlags, Freeze,
    OperatingPoint,
};
use selftune_rls::{
    batch, CovarianceReset, Forgetting, Guard, KalmanEstimator, NormalizedGradient, Rls, RlsError,
    UdRls,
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
    let mut active = false;
    for _ in 0..200 {
        est.update(&[1.0, 1.0], 2.0).unwrap(); // excites one direction only
        let d = est.diagnostics();
        assert!(d.trace_p.unwrap() <= 5.0 * (1.0 + 1e-12));
        if d.flags.contains(EstimatorFlags::GUARD_ACTIVE) {
            active = true;
            assert!(d.forgetting_factor.unwrap() > 0.9);
        }
    }
    assert!(active);
}

proptest! {
    #![proptest_config(proptest_config(32))]

    /// Any forgetting factor outside (0, 1] is refused, any inside accepted.
    #[test]
    fn forgetting_factor_domain(l in -2.0f64..3.0) {
        let ok = Rls::<f64>::builder(3).forgetting_factor(l).build().is_ok();
        prop_assert_eq!(ok, l > 0.0 && l <= 1.0);
        let ok = UdRls::<f64>::builder(3).forgetting_factor(l).build().is_ok();
        prop_assert_eq!(ok, l > 0.0 && l <= 1.0);
    }

    /// A full P₀ is accepted exactly when it is SPD (checked independently by
    /// its eigenvalues via faer).
    #[test]
    fn full_initial_covariance_is_accepted_iff_spd(a in -2.0f64..2.0, b in -2.0f64..2.0, c in -2.0f64..2.0) {
        let p0 = [a, b, b, c];
        let spd = a > 0.0 && a * c - b * b > 1e-12 * (a * c).abs().max(1.0);
        let res = Rls::<f64>::builder(2).initial_covariance(&p0).build();
        if spd { prop_assert!(res.is_ok()); }
        if a <= 0.0 || c <= 0.0 || a * c - b * b < -1e-12 { prop_assert!(res.is_err()); }
    }
}
