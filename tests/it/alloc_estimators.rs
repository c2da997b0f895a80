//! Every estimator's `update` allocates nothing after construction, in every
//! configuration (counting global allocator, per thread).

use crate::counting_alloc::allocations_in;
use selftune::core::{ArxOrders, Covariance, Estimator};
use selftune::kernels::ArxRegressor;
use selftune::rls::{
    CovarianceReset, CovarianceUpdate, Forgetting, Guard, KalmanEstimator, NormalizedGradient, Rls,
    RlsError, UdRls, WindowForm, WindowRls,
};

/// An estimator under test; `copy_covariance` copies `P` where there is one
/// (the [`Covariance`] capability) and says whether it did.
trait Probe: Estimator<f64, Error = RlsError> {
    fn copy_covariance(&self, out: &mut [f64]) -> bool;
}

macro_rules! probe {
    ($($t:ty),* ; $($none:ty),*) => {
        $(impl Probe for $t {
            fn copy_covariance(&self, out: &mut [f64]) -> bool {
                self.covariance(out);
                true
            }
        })*
        $(impl Probe for $none {
            fn copy_covariance(&self, _: &mut [f64]) -> bool {
                false
            }
        })*
    };
}

probe!(Rls, UdRls, KalmanEstimator, WindowRls; NormalizedGradient);

type Boxed = Box<dyn Probe>;

fn estimators(n: usize) -> Vec<(&'static str, Boxed)> {
    let rls = |f: fn(selftune::rls::RlsBuilder<f64>) -> selftune::rls::RlsBuilder<f64>| {
        Box::new(f(Rls::builder(n).forgetting_factor(0.98)).build().unwrap()) as Boxed
    };
    vec![
        ("rls standard", rls(|b| b)),
        (
            "rls symmetrized",
            rls(|b| b.covariance_update(CovarianceUpdate::Symmetrized)),
        ),
        (
            "rls joseph",
            rls(|b| b.covariance_update(CovarianceUpdate::Joseph)),
        ),
        (
            "rls directional",
            rls(|b| b.forgetting(Forgetting::Directional)),
        ),
        (
            "rls constant trace",
            rls(|b| b.guard(Guard::ConstantTrace { trace: 50.0 })),
        ),
        ("rls trace bound", rls(|b| b.trace_bound(1e6))),
        ("rls diagonal bounds", rls(|b| b.diagonal_bounds(1e-3, 1e5))),
        (
            "rls reset schedule",
            rls(|b| b.covariance_reset(CovarianceReset::Every { samples: 7 })),
        ),
        (
            "rls reset trace",
            rls(|b| b.covariance_reset(CovarianceReset::WhenTraceBelow { min_trace: 1.0 })),
        ),
        ("rls dead zone", rls(|b| b.dead_zone(1e-3))),
        (
            "ud",
            Box::new(UdRls::builder(n).forgetting_factor(0.98).build().unwrap()),
        ),
        (
            "kalman",
            Box::new(
                KalmanEstimator::builder(n)
                    .process_noise(&full_r1(n))
                    .build()
                    .unwrap(),
            ),
        ),
        (
            "kalman diagonal",
            Box::new(KalmanEstimator::builder(n).build().unwrap()),
        ),
        (
            "normalized gradient",
            Box::new(NormalizedGradient::builder(n).build().unwrap()),
        ),
        // 500 samples slide a 50-sample window through several scheduled
        // re-factorizations (every 4·L)
        (
            "window",
            Box::new(WindowRls::builder(n).window_length(50).build().unwrap()),
        ),
        (
            "window, factor form",
            Box::new(
                WindowRls::builder(n)
                    .window_length(50)
                    .form(WindowForm::Factor)
                    .build()
                    .unwrap(),
            ),
        ),
        (
            "window with prior",
            Box::new(
                WindowRls::builder(n)
                    .window_length(12)
                    .prior_covariance_scalar(100.0)
                    .build()
                    .unwrap(),
            ),
        ),
    ]
}

fn full_r1(n: usize) -> Vec<f64> {
    (0..n * n)
        .map(|k| if k / n == k % n { 1e-3 } else { 1e-4 })
        .collect()
}

#[test]
fn estimator_updates_do_not_allocate() {
    // the seed's model: na = 4, nb = 5, nk = 1
    let orders = ArxOrders::new(4, 5, 1).unwrap();
    let n = orders.n_parameters();
    for (name, mut est) in estimators(n) {
        let mut reg = ArxRegressor::<f64, [f64; 8]>::fixed(orders).unwrap();
        let mut phi = [0.0; 9];
        let mut y = 0.0;
        let (count, sum) = allocations_in(|| {
            let mut sum = 0.0;
            for t in 0..500 {
                let u = if (t * 7919) % 13 < 6 { 1.0 } else { -1.0 };
                reg.push_input(u);
                reg.regressor(&mut phi);
                y = 0.6 * y + 0.3 * u + 0.01 * ((t % 5) as f64 - 2.0);
                // the weighted path (exact or pausing) on every third sample
                sum += match t % 3 {
                    0 => est.update_weighted(&phi, y, 0.3).unwrap(),
                    _ => est.update(&phi, y).unwrap(),
                };
                // the diagnostics and the covariance copy are allocation-free too
                sum += est.diagnostics().a_priori_error;
                reg.push_output(y);
            }
            // rejected samples do not allocate either
            assert!(est.update(&[f64::NAN; 9], 0.0).is_err());
            assert!(est.update(&[0.0; 3], 0.0).is_err());
            est.reset();
            sum
        });
        assert!(sum.is_finite());
        assert_eq!(count, 0, "{name}: update allocated {count} times");
    }
}

#[test]
fn covariance_copy_does_not_allocate() {
    let n = 9;
    for (name, est) in estimators(n) {
        let mut p = vec![0.0; n * n];
        let (count, _) = allocations_in(|| est.copy_covariance(&mut p));
        assert_eq!(count, 0, "{name}: covariance copy allocated");
    }
}

/// The window estimator's fallback paths (a failed downdate, the end of a
/// held stretch: both re-factorize from the stored window) allocate nothing.
#[test]
fn window_hold_and_refactorization_do_not_allocate() {
    let mut est = WindowRls::builder(2).window_length(10).build().unwrap();
    let (count, _) = allocations_in(|| {
        let mut y = 0.0;
        for t in 0..300 {
            let u = if t % 100 < 50 {
                1.0
            } else if t % 3 == 0 {
                -1.0
            } else {
                1.0
            };
            let phi = [-y, u];
            y = 0.6 * y + 0.8 * u;
            est.update(&phi, y).unwrap();
        }
    });
    assert!(est.refactorizations() > 2);
    assert_eq!(count, 0, "window: update allocated {count} times");
}

/// ELS and RML (ARMAX, issue 14) allocate nothing per step either: the
/// residual and filter histories and the projection (RML's Schur–Cohn test
/// and bisection run on stack buffers) live in the estimator.
#[test]
fn armax_estimator_updates_do_not_allocate() {
    use selftune::rls::{Els, Rml};
    let orders = ArxOrders::armax(2, 2, 2, 1).unwrap().with_constant(true);
    let els = || {
        Els::builder(orders)
            .forgetting_factor(0.99)
            .build()
            .unwrap()
    };
    let rml = || {
        Rml::builder(orders)
            .forgetting_factor(0.99)
            .build()
            .unwrap()
    };
    type Dyn = Box<dyn Estimator<f64, Error = RlsError>>;
    let cases: Vec<(&str, Dyn)> = vec![
        ("els", Box::new(els())),
        ("rml", Box::new(rml())),
        (
            "rml trace bound",
            Box::new(Rml::builder(orders).trace_bound(1e5).build().unwrap()),
        ),
    ];
    for (name, mut est) in cases {
        let mut reg = ArxRegressor::<f64, [f64; 8]>::fixed(orders).unwrap();
        let mut phi = [0.0; 5];
        let (mut y, mut e1, mut projections) = (0.0, 0.0, 0);
        let (count, sum) = allocations_in(|| {
            let mut sum = 0.0;
            for t in 0..2000 {
                let u = if (t * 7919) % 13 < 6 { 1.0 } else { -1.0 };
                reg.push_input(u);
                reg.regressor(&mut phi);
                // C = 1 + 2 q⁻¹ (a root outside): RML's projection acts
                let e = 0.1 * (((t * 37) % 11) as f64 - 5.0);
                y = 0.6 * y + 0.3 * u + e + 2.0 * e1;
                e1 = e;
                sum += est.update(&phi, y).unwrap();
                if est
                    .diagnostics()
                    .flags
                    .contains(selftune::core::EstimatorFlags::PROJECTED)
                {
                    projections += 1;
                }
                sum += est.predict(&phi);
                reg.push_output(y);
            }
            assert!(est.update(&[f64::NAN; 5], 0.0).is_err());
            assert!(est.update(&[0.0; 7], 0.0).is_err());
            est.reset();
            sum
        });
        assert!(sum.is_finite());
        if name.starts_with("rml") {
            assert!(projections > 0, "{name}: the projection must be exercised");
        }
        assert_eq!(count, 0, "{name}: update allocated {count} times");
    }
}

/// RLS with a projection onto a box or a ball: the projected step (and its
/// scratch copy of θ̂) allocates nothing, with the projection acting.
#[test]
fn projected_rls_updates_do_not_allocate() {
    use selftune::rls::ParameterSet;
    let n = 3;
    let sets = [
        ParameterSet::box_set(&[-0.5, 0.0, -1.0], &[0.5, 0.2, 1.0]),
        ParameterSet::ball(&[0.0; 3], 0.3),
    ];
    for set in sets {
        let mut est = Rls::builder(n)
            .forgetting_factor(0.98)
            .projection(set)
            .build()
            .unwrap();
        let mut projections = 0;
        let (count, sum) = allocations_in(|| {
            let mut sum = 0.0;
            for t in 0..500 {
                let phi = [(t as f64 * 0.3).sin(), 1.0, (t as f64 * 0.7).cos()];
                // θ = [0.8, 1.0, 0.0] lies outside both sets
                let y = 0.8 * phi[0] + phi[1];
                sum += est.update(&phi, y).unwrap();
                if est
                    .diagnostics()
                    .flags
                    .contains(selftune::core::EstimatorFlags::PROJECTED)
                {
                    projections += 1;
                }
            }
            est.reset();
            sum
        });
        assert!(sum.is_finite());
        assert!(projections > 100, "the projection must act: {projections}");
        assert_eq!(count, 0, "projected update allocated {count} times");
    }
}
