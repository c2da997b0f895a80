//! The output-error and Box–Jenkins estimators' `update` allocates nothing
//! after construction (issue 30 §2), in both forms, single input and MISO,
//! frozen too (counting global allocator, per thread).

use crate::counting_alloc::allocations_in;
use selftune::core::{Freeze, InputOutputEstimator};
use selftune::rls::{Bj, BjOrders, Oe, OeOrders, RecursionForm};

fn drive<E: InputOutputEstimator<f64>>(est: &mut E, m: usize, from: usize, to: usize) {
    let mut u = [0.0; 2];
    for t in from..to {
        for (i, ui) in u.iter_mut().enumerate().take(m) {
            *ui = if (t * 7919 + i * 104_729) % 13 < 6 {
                1.0
            } else {
                -1.0
            };
        }
        // a deterministic, noise-like term keeps the noise model identifiable
        let y = 0.3 * u[0] + 0.1 * ((t * 7_727) % 101) as f64 / 101.0;
        est.update_io(&u[..m], y).unwrap();
    }
}

#[test]
fn output_error_and_box_jenkins_updates_do_not_allocate() {
    let miso = OeOrders::new(&[2, 1], &[2, 1], &[1, 0]).unwrap();
    for form in [RecursionForm::PredictionError, RecursionForm::PseudoLinear] {
        let mut oe = Oe::<f64>::builder(OeOrders::siso(2, 2, 1).unwrap())
            .form(form)
            .initial_covariance_scalar(100.0)
            .build()
            .unwrap();
        let mut oe2 = Oe::<f64>::builder(miso.clone())
            .form(form)
            .initial_covariance_scalar(100.0)
            .build()
            .unwrap();
        let mut bj = Bj::<f64>::builder(BjOrders::siso(2, 2, 2, 2, 1).unwrap())
            .form(form)
            .initial_covariance_scalar(100.0)
            .build()
            .unwrap();
        let mut bj2 = Bj::<f64>::builder(BjOrders::new(miso.clone(), 1, 1).unwrap())
            .form(form)
            .initial_covariance_scalar(100.0)
            .build()
            .unwrap();
        drive(&mut oe, 1, 0, 10);
        drive(&mut oe2, 2, 0, 10);
        drive(&mut bj, 1, 0, 10);
        drive(&mut bj2, 2, 0, 10);
        let (n, _) = allocations_in(|| {
            drive(&mut oe, 1, 10, 500);
            drive(&mut oe2, 2, 10, 500);
            drive(&mut bj, 1, 10, 500);
            drive(&mut bj2, 2, 10, 500);
            oe.set_adaptation(false);
            drive(&mut oe, 1, 500, 600);
            oe.set_adaptation(true);
            for t in 600..650 {
                selftune::core::Estimator::update_weighted(&mut oe, &[1.0], t as f64 * 1e-3, 0.5)
                    .unwrap();
            }
        });
        assert_eq!(n, 0, "{form:?}: {n} allocations");
    }
}
