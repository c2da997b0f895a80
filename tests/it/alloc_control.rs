//! The control laws and whole regulator steps allocate nothing after
//! construction (counting global allocator, per thread).

use crate::counting_alloc::allocations_in;
use selftune::control::{
    Actuator, B0Projection, Design, DesignInput, DesignSetup, FixedOrderGmv, Gmv, Pi,
    PolePlacement, SelfTuningRegulator, UStar, WarmUp,
};
use selftune::core::{ArxOrders, ArxParameters, Controller, OperatingPoint};
use selftune::rls::Rls;

/// The DWIG's excitation source as an actuator (the range comes from the plant).
fn dwig_actuator() -> Actuator {
    let (lo, hi) = selftune::plants::dwig::EXCITATION_VOLTAGE_RANGE;
    Actuator::new(lo, hi).unwrap()
}

/// A deterministic pseudo-measurement around 400 V (no RNG allocation inside the loop).
fn measurement(k: usize) -> f64 {
    400.0 + (k as f64 * 0.37).sin() + 0.3 * (k as f64 * 1.91).cos()
}

fn seed_theta() -> Vec<f64> {
    vec![-1.2, 0.4, -0.1, 0.02, 0.3, 0.1, 0.05, 0.02, 0.01]
}

/// The paper's estimator for ARX(4, 5, 1): λ = 0.995 from the seed's θ, P₀ = 100·I.
fn seed_rls() -> Rls<f64> {
    Rls::builder(9)
        .forgetting_factor(0.995)
        .initial_parameters(&seed_theta())
        .initial_covariance_scalar(1e2)
        .build()
        .unwrap()
}

/// The paper's law: GMV with ρ = 0.0725 and `u*` from the model.
fn seed_gmv() -> Gmv<f64> {
    Gmv::builder()
        .control_penalty(0.0725)
        .u_star(UStar::Model)
        .build()
        .unwrap()
}

/// Allocations in 1000 `compute` + `applied` calls of a started law on an
/// incremental model (each move applied as computed), with a reference that
/// steps through seven levels.
fn incremental_law_allocations<D: Design<f64>>(
    law: &mut D,
    o: ArxOrders,
    theta: &[f64],
    y: &[f64],
    v: &[f64],
) -> u64 {
    let (n, _) = allocations_in(|| {
        let mut acc = 0.0;
        for k in 0..1000 {
            let x = DesignInput {
                model: ArxParameters::new(o, theta).unwrap(),
                outputs: y,
                inputs: v,
                reference: 400.0 + (k % 7) as f64 * 3.0,
                measured: &[],
            };
            let du = law.compute(&x).input.unwrap();
            law.applied(du);
            acc += du;
        }
        acc
    });
    n
}

/// Allocations in 1000 `compute` + `applied` calls of a started law for the
/// seed's θ with orders `o`.
fn law_allocations<D: Design<f64>>(law: &mut D, o: ArxOrders) -> u64 {
    let theta = seed_theta();
    let y = [400.0; 5];
    let v = vec![462.0; o.input_history()];
    let (n, _) = allocations_in(|| {
        let mut acc = 0.0;
        for k in 0..1000 {
            let x = DesignInput {
                model: ArxParameters::new(o, &theta).unwrap(),
                outputs: &y,
                inputs: &v,
                reference: 400.0 + k as f64 * 1e-3,
                measured: &[],
            };
            acc += law.compute(&x).input.unwrap();
            law.applied(462.0);
        }
        acc
    });
    n
}

#[test]
fn gmv_law_step_does_not_allocate() {
    for nk in [1, 3] {
        for u_star in [
            UStar::Model,
            UStar::Fixed(462.0),
            UStar::LowPass { smoothing: 0.1 },
        ] {
            let o = ArxOrders::new(4, 5, nk).unwrap();
            let mut law = Gmv::builder()
                .control_penalty(0.0725)
                .u_star(u_star)
                .build()
                .unwrap();
            law.start(&DesignSetup {
                orders: o,
                incremental: false,
                operating_point: OperatingPoint::absolute(),
                initial_input: 462.0,
            })
            .unwrap();
            let n = law_allocations(&mut law, o);
            assert_eq!(n, 0, "GMV law with nk = {nk}, {u_star:?} allocated");
        }
    }
}

#[test]
fn fixed_order_law_and_its_regulator_do_not_allocate() {
    let o = ArxOrders::new(4, 5, 1).unwrap();
    let gmv = || seed_gmv();
    let mut law = FixedOrderGmv::<f64, 4, 5>::new(gmv());
    law.start(&DesignSetup {
        orders: o,
        incremental: false,
        operating_point: OperatingPoint::absolute(),
        initial_input: 462.0,
    })
    .unwrap();
    assert_eq!(
        law_allocations(&mut law, o),
        0,
        "FixedOrderGmv law allocated"
    );
    let est = seed_rls();
    let mut reg = SelfTuningRegulator::builder(o, est, FixedOrderGmv::<f64, 4, 5>::new(gmv()))
        .operating_point(OperatingPoint::new(400.0, 462.0).unwrap())
        .actuator(dwig_actuator())
        .initial_input(462.0)
        .initial_output(400.0)
        .build()
        .unwrap();
    let (n, _) = allocations_in(|| {
        for k in 0..1000 {
            let u = reg.control(400.0, measurement(k)).unwrap();
            reg.applied(u);
        }
    });
    assert_eq!(n, 0, "regulator step with FixedOrderGmv allocated");
}

#[test]
fn whole_regulator_step_with_rls_does_not_allocate() {
    let o = ArxOrders::new(4, 5, 1).unwrap();
    // (the last case never calls `applied`: the regulator confirms its own
    // command at the next sample, through the same path)
    for (label, incremental, warm, tell) in [
        ("absolute", false, 0, true),
        ("incremental", true, 0, true),
        ("warm-up", false, 500, true),
        ("own command", true, 0, false),
    ] {
        let est = seed_rls();
        let law = seed_gmv();
        let mut reg = SelfTuningRegulator::builder(o, est, law)
            .operating_point(OperatingPoint::new(400.0, 462.0).unwrap())
            .incremental(incremental)
            .actuator(dwig_actuator().with_rate_limit(50.0).unwrap())
            .b0_projection(B0Projection::positive(1e-3).unwrap())
            .warm_up(WarmUp::prbs(warm, 462.0, 5.0, 10, 1).unwrap())
            .initial_input(462.0)
            .initial_output(400.0)
            .build()
            .unwrap();
        // warm the regulator up first (any lazy state), then count
        for k in 0..20 {
            let u = reg.control(400.0, measurement(k)).unwrap();
            reg.applied(u);
        }
        let (n, _) = allocations_in(|| {
            for k in 20..1020 {
                let y = if k % 97 == 0 {
                    f64::NAN
                } else {
                    measurement(k)
                };
                let u = reg.control(400.0, y).unwrap();
                if tell {
                    reg.applied(u);
                }
                let _ = reg.health();
                let _ = reg.estimator_diagnostics();
            }
        });
        assert_eq!(n, 0, "regulator step ({label}) allocated");
    }
}

#[test]
fn pole_placement_and_pi_steps_do_not_allocate() {
    let o = ArxOrders::new(4, 5, 1).unwrap();
    let est = Rls::builder(9)
        .initial_parameters(&seed_theta())
        .initial_covariance_scalar(1e2)
        .build()
        .unwrap();
    let pp = PolePlacement::builder()
        .closed_loop_poles(&[0.7, 0.7])
        .unwrap()
        .build()
        .unwrap();
    let mut reg = SelfTuningRegulator::builder(o, est, pp)
        .operating_point(OperatingPoint::new(400.0, 462.0).unwrap())
        .actuator(dwig_actuator())
        .initial_input(462.0)
        .initial_output(400.0)
        .build()
        .unwrap();
    let mut pi = Pi::builder(0.5, 0.1, 0.005)
        .bias(462.0)
        .actuator(dwig_actuator())
        .build()
        .unwrap();
    let (n, _) = allocations_in(|| {
        for k in 0..1000 {
            let u = reg.control(400.0, measurement(k)).unwrap();
            reg.applied(u);
            let u = pi.control(400.0, measurement(k)).unwrap();
            pi.applied(u);
        }
    });
    assert_eq!(n, 0, "pole placement / PI step allocated");
}

/// A supervised step (the watch, the model check on every sample since θ̂
/// moves, the excitation monitor, the backup PI and the switches) allocates nothing.
#[test]
fn supervised_step_does_not_allocate() {
    use selftune::control::supervisor::{
        ExcitationMonitor, ModelCheck, Supervised, SupervisorConfig,
    };
    let o = ArxOrders::new(4, 5, 1).unwrap();
    let est = seed_rls();
    let law = seed_gmv();
    let reg = SelfTuningRegulator::builder(o, est, law)
        .operating_point(OperatingPoint::new(400.0, 462.0).unwrap())
        .actuator(dwig_actuator())
        .initial_input(462.0)
        .initial_output(400.0)
        .build()
        .unwrap();
    let pi = Pi::builder(0.5, 0.2, 0.01)
        .bias(462.0)
        .actuator(dwig_actuator())
        .build()
        .unwrap();
    // A tight band and short times so the loop switches back and forth.
    // the gate with a confirmation channel (outputs[1]) on the
    // control_with_outputs path
    let config = SupervisorConfig {
        band_time: 0.05,
        return_time: 0.05,
        gate: Some(selftune::control::supervisor::GateConfig {
            confirm: 1 << 1,
            ..Default::default()
        }),
        ..SupervisorConfig::new(0.01, 0.5)
    };
    let check = ModelCheck::new().b0_sign(1.0).recheck(0.0);
    let mut sup = Supervised::new(reg, pi, config, 462.0)
        .unwrap()
        .with_model_check(check, 4, 5, 0.0725);
    let mut monitor = ExcitationMonitor::new(9, 200, 1e-8, 1).unwrap();
    for k in 0..20 {
        let u = sup.control(400.0, measurement(k)).unwrap();
        sup.applied(u);
    }
    let (n, _) = allocations_in(|| {
        for k in 20..1020 {
            // a spike every 50 samples: the outlier gate's path
            let spike = if k % 50 == 0 { 20.0 } else { 0.0 };
            // the channel jumps with every other spike: confirmed and not
            let jump = if k % 100 == 0 { 5.0 } else { 0.0 };
            let y = 400.0 + 2.0 * (k as f64 * 0.05).sin() + spike;
            let channel = 7.0 + 0.01 * (k as f64 * 0.3).sin() + jump;
            let u = sup.control_with_outputs(400.0, y, &[y, channel]).unwrap();
            sup.applied(u);
            let phi = [
                measurement(k),
                measurement(k + 1),
                measurement(k + 2),
                1.0,
                u,
                u,
                0.5,
                0.1,
                0.2,
            ];
            monitor.update(&phi);
            let _ = sup.health();
        }
    });
    assert_eq!(n, 0, "supervised step allocated");
    assert!(
        sup.counts().switches > 0,
        "the test must exercise the switches"
    );
    assert!(
        sup.counts().outliers_gated > 0 && sup.counts().outliers_confirmed > 0,
        "the test must exercise the gate and its confirmation: {:?}",
        sup.counts()
    );
}

/// GPC (issue 15): the unconstrained law and the constrained one (its QP
/// active on most samples) allocate nothing per step.
#[test]
fn gpc_does_not_allocate() {
    use selftune::control::Gpc;
    let o = ArxOrders::new(5, 5, 1).unwrap();
    // Ā = (1 − q⁻¹)Â of the seed's Â, and its B̂
    let theta = [-2.2, 1.6, -0.5, 0.12, -0.02, 0.3, 0.1, 0.05, 0.02, 0.01];
    let setup = DesignSetup {
        orders: o,
        incremental: true,
        operating_point: OperatingPoint::absolute(),
        initial_input: 0.0,
    };
    let laws = [
        Gpc::builder()
            .horizons(1, 10)
            .control_horizon(3)
            .move_penalty(0.1),
        Gpc::builder()
            .horizons(1, 10)
            .control_horizon(3)
            .move_penalty(0.1)
            .input_limits(400.0, 500.0)
            .rate_limit(2.0)
            .initial_input_level(462.0),
    ];
    for (i, b) in laws.into_iter().enumerate() {
        let mut law = b.build().unwrap();
        law.start(&setup).unwrap();
        let y = [400.0; 6];
        let v = [0.0; 4];
        let n = incremental_law_allocations(&mut law, o, &theta, &y, &v);
        assert_eq!(n, 0, "GPC law {i} allocated");
    }
}

#[test]
fn gmv_with_c_and_the_direct_self_tuner_do_not_allocate() {
    // GMV with Ĉ (nc = 2) for d = 1 (the one body) and d = 3 (the predictor),
    // standalone and in a regulator with a known ARMAX model (the Ĉ check runs)
    for nk in [1, 3] {
        let o = ArxOrders::armax(4, 5, 2, nk).unwrap();
        let mut theta = seed_theta();
        theta.extend([0.5, 0.06]);
        let mut law = seed_gmv();
        law.start(&DesignSetup::absolute(o)).unwrap();
        let y = [400.0; 5];
        let v = vec![462.0; o.input_history()];
        let (n, _) = allocations_in(|| {
            let mut acc = 0.0;
            for k in 0..1000 {
                let x = DesignInput {
                    model: ArxParameters::new(o, &theta).unwrap(),
                    outputs: &y,
                    inputs: &v,
                    reference: 400.0 + k as f64 * 1e-3,
                    measured: &[],
                };
                acc += law.compute(&x).input.unwrap();
                law.applied(462.0);
            }
            acc
        });
        assert_eq!(n, 0, "GMV with C (nk = {nk}) allocated");
        let known = selftune::control::KnownModel::armax(o, &theta).unwrap();
        let mut reg = SelfTuningRegulator::builder(o, known, Gmv::minimum_variance())
            .initial_output(400.0)
            .initial_input(462.0)
            .build()
            .unwrap();
        let (n, _) = allocations_in(|| {
            for k in 0..1000 {
                let u = reg.control(400.0, measurement(k)).unwrap();
                reg.applied(u);
                if k == 500 {
                    // an unstable Ĉ: the check replaces it
                    reg.estimator_mut().parameters_mut()[9] = -2.5;
                    reg.estimator_mut().parameters_mut()[10] = 1.0;
                }
            }
        });
        assert_eq!(n, 0, "regulator with Ĉ (nk = {nk}) allocated");
        assert!(reg.noise_model_rejections() > 0);
    }
    // the direct self-tuner with RLS, with NaN samples
    let est = Rls::builder(4)
        .initial_covariance_scalar(1e2)
        .build()
        .unwrap();
    let mut c = selftune::control::DirectMv::builder(est)
        .orders(3, 2, 2)
        .leading(selftune::control::LeadingCoefficient::Fixed(0.5))
        .actuator(dwig_actuator())
        .initial_output(400.0)
        .build()
        .unwrap();
    let (n, _) = allocations_in(|| {
        for k in 0..1000 {
            let y = if k % 97 == 0 {
                f64::NAN
            } else {
                measurement(k)
            };
            let u = c.control(400.0, y).unwrap();
            c.applied(u);
        }
    });
    assert_eq!(n, 0, "direct self-tuner allocated");
}

/// The regulator's own supervision: the model check on every sample (θ̂
/// moves; threshold 0) with its last good model, the excitation monitor,
/// the pause and the dither, allocate nothing per step.
#[test]
fn regulator_model_check_and_excitation_do_not_allocate() {
    use selftune::control::supervisor::{ExcitationPolicy, ModelCheck, OnPoorExcitation};
    let o = ArxOrders::new(4, 5, 1).unwrap();
    for (label, radius) in [("passing", 1.0), ("rejecting", 0.05)] {
        let est = seed_rls();
        let law = seed_gmv();
        let policy = ExcitationPolicy::new()
            .every(1)
            .on_poor(OnPoorExcitation::Pause)
            .dither(1.0, 2);
        let mut reg = SelfTuningRegulator::builder(o, est, law)
            .operating_point(OperatingPoint::new(400.0, 462.0).unwrap())
            .actuator(dwig_actuator())
            .model_check(ModelCheck::new().b0_sign(1.0).radius(radius).recheck(0.0))
            .excitation(policy)
            .initial_input(462.0)
            .initial_output(400.0)
            .build()
            .unwrap();
        for k in 0..20 {
            let u = reg.control(400.0, measurement(k)).unwrap();
            reg.applied(u);
        }
        let (n, _) = allocations_in(|| {
            for k in 20..1020 {
                let u = reg.control(400.0, measurement(k)).unwrap();
                reg.applied(u);
                let _ = reg.health();
            }
        });
        assert_eq!(n, 0, "regulator step with supervision ({label}) allocated");
        if radius < 1.0 {
            assert!(reg.model_rejections() > 0, "the test must reject models");
        }
    }
}

/// `OnPoorExcitation::BoundForgetting` allocates nothing per step, also on
/// the samples where the forgetting factor is raised and restored: a
/// constant set point (the loop at rest: poor) alternating with a ±20 V
/// square wave of the set point (excited), monitor window 50, threshold 1e-2.
#[test]
fn regulator_bounded_forgetting_does_not_allocate() {
    use selftune::control::supervisor::ExcitationPolicy;
    let o = ArxOrders::new(4, 5, 1).unwrap();
    let est = seed_rls();
    let law = seed_gmv();
    let policy = ExcitationPolicy::new().window(50).threshold(1e-2).every(1);
    let mut reg = SelfTuningRegulator::builder(o, est, law)
        .operating_point(OperatingPoint::new(400.0, 462.0).unwrap())
        .actuator(dwig_actuator())
        .excitation_bounding_forgetting(policy, 1.0)
        .initial_input(462.0)
        .initial_output(400.0)
        .build()
        .unwrap();
    let reference = |k: usize| {
        if (k / 400) % 2 == 0 {
            400.0
        } else if (k / 7) % 2 == 0 {
            420.0
        } else {
            380.0
        }
    };
    for k in 0..20 {
        let u = reg.control(reference(k), measurement(k)).unwrap();
        reg.applied(u);
    }
    let (mut transitions, mut was) = (0, reg.estimator().forgetting_factor());
    let (n, _) = allocations_in(|| {
        for k in 20..4020 {
            let u = reg.control(reference(k), measurement(k)).unwrap();
            reg.applied(u);
            let lambda = reg.estimator().forgetting_factor();
            transitions += usize::from(lambda != was);
            was = lambda;
        }
    });
    assert_eq!(n, 0, "regulator step with bounded forgetting allocated");
    assert!(
        transitions >= 2,
        "λ raised and restored in the span: {transitions}"
    );
}

#[test]
fn t_filtered_gpc_does_not_allocate() {
    use selftune::control::Gpc;
    // the seed's Ā, B̂ with Ĉ = 1 + 0.5 q⁻¹ + 0.06 q⁻² (nc = 2)
    let o = ArxOrders::armax(5, 5, 2, 1).unwrap();
    let theta = [
        -2.2, 1.6, -0.5, 0.12, -0.02, 0.3, 0.1, 0.05, 0.02, 0.01, 0.5, 0.06,
    ];
    let mut law = Gpc::builder()
        .horizons(1, 10)
        .control_horizon(3)
        .move_penalty(0.1)
        .t_filter(true)
        .build()
        .unwrap();
    law.start(&DesignSetup {
        orders: o,
        incremental: true,
        operating_point: OperatingPoint::absolute(),
        initial_input: 0.0,
    })
    .unwrap();
    let y = [400.0; 6];
    let v = [0.0; 5];
    let n = incremental_law_allocations(&mut law, o, &theta, &y, &v);
    assert_eq!(n, 0, "the T-filtered GPC allocated");
}

/// The PID step (issue 27 §12).
#[test]
fn pid_step_does_not_allocate() {
    let mut pid =
        selftune::control::Pid::builder(selftune::control::pid::PidGains::new(0.8, 0.5, 0.1), 0.01)
            .setpoint_weight(0.7)
            .anti_windup(selftune::control::pid::AntiWindup::BackCalculation(Some(
                0.2,
            )))
            .actuator(selftune::control::Actuator::new(-2.0, 2.0).unwrap())
            .build()
            .unwrap();
    let mut y = 0.0;
    let (n, _) = allocations_in(|| {
        for k in 0..5000 {
            let w = if k % 1000 < 500 { 1.0 } else { -1.0 };
            let u = pid.control(w, y).unwrap();
            pid.applied(u);
            y = 0.95 * y + 0.05 * u;
            if k == 2500 {
                pid.set_gains(selftune::control::pid::PidGains::pi(0.5, 0.4))
                    .unwrap();
            }
        }
    });
    assert_eq!(n, 0);
}

#[test]
fn autotuner_run_does_not_allocate() {
    let ts = 0.01;
    let mut tuner = selftune::control::autotune::Autotuner::builder(1.0, ts)
        .form(selftune::control::autotune::TuningForm::Pid)
        .max_duration(100.0)
        .build()
        .unwrap();
    // y_{t+1} = 0.99 y_t + 0.01 u_{t−30}: K = 1, T ≈ 1 s, L = 0.3 s.
    let (mut y, mut past, mut head) = (0.0_f64, [0.0_f64; 30], 0usize);
    let (n, _) = allocations_in(|| {
        for k in 0..20_000 {
            let w = if k < 10_000 { 0.0 } else { 1.0 };
            let u = tuner.control(w, y).unwrap();
            tuner.applied(u);
            y = 0.99 * y + 0.01 * past[head];
            past[head] = u;
            head = (head + 1) % past.len();
        }
    });
    assert!(tuner.report().finished, "{:?}", tuner.report());
    assert!(tuner.report().certificate.is_some(), "{:?}", tuner.report());
    assert_eq!(n, 0);
}
