//! The MISO step (issue 30 §6) allocates nothing: forming φ with
//! `MisoRegressor` and updating RLS (and ELS) once per sample, after
//! construction; and bad MISO records are refused before anything is
//! allocated.

use crate::counting_alloc::allocations_in;
use selftune::core::{ArxOrders, Estimator, InputOrders};
use selftune::kernels::MisoRegressor;
use selftune::rls::{batch, Els, Rls};

#[test]
fn miso_regressor_and_rls_step_do_not_allocate() {
    // na = 4, nb = [5, 3], nk = [1, 0]: n = 12, the bench's model
    let orders = ArxOrders::miso(4, &[InputOrders::new(5, 1), InputOrders::new(3, 0)], 0).unwrap();
    let mut rls = Rls::builder(12).forgetting_factor(0.99).build().unwrap();
    let mut reg = MisoRegressor::<f64, [f64; 16]>::fixed(orders).unwrap();
    let mut phi = [0.0; 12];
    let (count, y) = allocations_in(|| {
        let mut y = 0.0;
        for t in 0..500 {
            let (u, v) = ((f64::from(t) * 0.7).sin(), (f64::from(t) * 0.13).cos());
            reg.push_inputs(&[u, v]);
            reg.regressor(&mut phi);
            y = 0.5 * y + u + 0.3 * v;
            rls.update(&phi, y).unwrap();
            reg.push_output(y);
        }
        y
    });
    assert_eq!(count, 0, "{count} allocations in 500 MISO steps");
    assert!(y.is_finite() && rls.parameters().iter().all(|v| v.is_finite()));

    let armax = ArxOrders::miso(4, &[InputOrders::new(5, 1), InputOrders::new(3, 0)], 2).unwrap();
    let mut els = Els::builder(armax).forgetting_factor(0.99).build().unwrap();
    let mut reg = MisoRegressor::<f64, [f64; 16]>::fixed(armax).unwrap();
    let (count, ()) = allocations_in(|| {
        for t in 0..500 {
            reg.push_inputs(&[f64::from(t % 3), f64::from(t % 5)]);
            reg.regressor(&mut phi);
            els.update(&phi, f64::from(t % 7)).unwrap();
            reg.push_output(f64::from(t % 7));
        }
    });
    assert_eq!(count, 0, "{count} allocations in 500 MISO ELS steps");
}

#[test]
fn bad_miso_records_are_refused_before_allocating() {
    let orders = ArxOrders::from_lists(2, &[2, 1], &[1, 0], 0).unwrap();
    let (u, y) = (vec![0.0; 100], vec![0.0; 100]);
    /// The records, `y` and `u0` of one refused fit.
    type Case<'a> = (&'a [&'a [f64]], &'a [f64], &'a [f64]);
    let cases: [Case<'_>; 4] = [
        (&[&u], &y, &[0.0, 0.0]),                    // one record for two inputs
        (&[&u, &u[..99]], &y, &[0.0, 0.0]),          // a short record
        (&[&u, &u], &y, &[0.0]),                     // u0 of the wrong length
        (&[&u[..6], &u[..6]], &y[..6], &[0.0, 0.0]), // too few rows for n = 5
    ];
    for (inputs, y, u0) in cases {
        let (count, fit) = allocations_in(|| batch::fit_miso(orders, inputs, y, 0.0, u0).is_err());
        assert!(fit);
        assert_eq!(count, 0, "a refused fit allocated {count} times");
    }
    let (count, err) = allocations_in(|| ArxOrders::from_lists(2, &[1; 9], &[1; 9], 0).is_err());
    assert!(err && count == 0);
}
