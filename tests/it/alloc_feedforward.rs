//! The MISO self-tuning regulator (issue 30 §3) allocates nothing per
//! sample: `measured_disturbances`, `predicted_measurement`, `control` and
//! `applied` with RLS on `nb = [5, 2]`, `nk = [1, 0]`, for GMV (the d-step
//! path with the held feedforward), GPC and pole placement; and its
//! adaptive loop learns `D` (an independent check: the converged estimate
//! against the plant's own coefficients).

use crate::counting_alloc::allocations_in;
use selftune::control::Design;
use selftune::control::{Gmv, Gpc, PolePlacement, SelfTuningRegulator};
use selftune::core::{ArxOrders, Controller, InputOrders};
use selftune::rls::Rls;

/// `y_t = 0.8 y_{t−1} + 0.5 u_{t−1} + 0.3 u_{t−2} + 0.6 v_t + 0.4 v_{t−1}`,
/// 2000 samples of the loop, with a PRBS-like dither on `u` and a
/// square-wave `v`; the allocations counted in the last 1500.
fn run<D: Design>(law: D, incremental: bool) -> (u64, Vec<f64>) {
    let orders = ArxOrders::miso(1, &[InputOrders::new(2, 1), InputOrders::new(2, 0)], 0).unwrap();
    let rls = Rls::builder(orders.n_parameters())
        .forgetting_factor(0.999)
        .initial_covariance_scalar(100.0)
        .build()
        .unwrap();
    let mut reg = SelfTuningRegulator::builder(orders, rls, law)
        .incremental(incremental)
        .build()
        .unwrap();
    let (mut y, mut y1, mut u1, mut u2, mut v1) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut step = |t: u32, reg: &mut SelfTuningRegulator<Rls, D>| {
        let v = if (t / 37) % 2 == 0 { 1.0 } else { -1.0 };
        let dither = if (t * 7919) % 13 < 6 { 0.2 } else { -0.2 };
        y = 0.8 * y1 + 0.5 * u1 + 0.3 * u2 + 0.6 * v + 0.4 * v1;
        reg.measured_disturbances(&[v]);
        let _ = reg.predicted_measurement();
        let u = reg.control(0.0, y).unwrap() + dither;
        reg.applied(u);
        (y1, u2, u1, v1) = (y, u1, u, v);
    };
    for t in 0..500 {
        step(t, &mut reg);
    }
    let (count, ()) = allocations_in(|| {
        for t in 500..2000 {
            step(t, &mut reg);
        }
    });
    (count, reg.estimates().to_vec())
}

#[test]
fn the_miso_regulator_step_does_not_allocate_and_learns_d() {
    let gmv = Gmv::builder().control_penalty(0.1).build().unwrap();
    let (count, theta) = run(gmv, false);
    assert_eq!(count, 0, "{count} allocations in 1500 MISO GMV samples");
    // θ = [a1, b0, b1, d0, d1] against the plant's [−0.8, 0.5, 0.3, 0.6, 0.4]
    for (got, want) in theta.iter().zip([-0.8, 0.5, 0.3, 0.6, 0.4]) {
        assert!((got - want).abs() < 1e-3, "θ̂ {theta:?}");
    }
    let gpc = Gpc::builder()
        .horizons(1, 8)
        .control_horizon(2)
        .move_penalty(0.1)
        .build()
        .unwrap();
    let (count, _) = run(gpc, true);
    assert_eq!(count, 0, "{count} allocations in 1500 MISO GPC samples");
    let pp = PolePlacement::builder()
        .closed_loop_poles(&[0.5, 0.5])
        .unwrap()
        .build()
        .unwrap();
    let (count, _) = run(pp, false);
    assert_eq!(
        count, 0,
        "{count} allocations in 1500 MISO pole-placement samples"
    );
}
