//! The workload for callgrind's instruction counts of the regulator step with
//! and without the model check (`benches/README.md`, "Supervisor (stop 13)"):
//! 20 000 steps of the paper's `Rls` + `Gmv` regulator at ARX(4, 5, 1) on the
//! seed's model in deviation variables around (400 V, 462 V).
//!
//! ```text
//! cargo build -p selftune --example supervision_cost
//! for m in bare no_recheck full excitation bounded; do
//!   valgrind --tool=callgrind --callgrind-out-file=/tmp/cg.$m.out \
//!     target/debug/examples/supervision_cost $m; done
//! callgrind_annotate --inclusive=yes /tmp/cg.full.out | grep 'Controller<T>>::control'   # ÷ 20 000
//! ```
//!
//! The mode (first argument, default `bare`): `bare`, `no_recheck`, `full`,
//! `excitation` or `bounded` (the excitation policy with bounded forgetting);
//! `supervised` / `supervised_no_gate`: the bare regulator inside
//! `Supervised` with a PI backup, with and without the outlier gate (issue 29
//! §9; a wide band, bursts counted not handed over: the watch is timed, not
//! the backup); `supervised_confirmed`: with the gate and three
//! confirmation channels, as the fault campaign runs it
//! (`control_with_outputs` with four outputs).

use std::error::Error;

use selftune::control::supervisor::{
    ExcitationPolicy, ModelCheck, OnBurst, Supervised, SupervisorConfig,
};
use selftune::control::{Actuator, B0Projection, Gmv, Pi, SelfTuningRegulator, UStar};
use selftune::core::{ArxOrders, Controller, OperatingPoint};
use selftune::rls::Rls;

/// The seed's ARX(4, 5, 1) model `[a1 … a4, b0 … b4]`.
const SEED_THETA: [f64; 9] = [-1.2, 0.4, -0.1, 0.02, 0.3, 0.1, 0.05, 0.02, 0.01];

/// The supervised loop of the workload.
type Loop = Supervised<SelfTuningRegulator<Rls, Gmv, f64>, Pi>;

/// The paper's regulator (`Rls` + `Gmv`, ARX(4, 5, 1)) with the mode's
/// model check or excitation policy, inside `Supervised` with a PI backup.
fn supervised_regulator(mode: &str) -> Result<Loop, Box<dyn Error>> {
    let o = ArxOrders::new(4, 5, 1)?;
    // the paper's estimator (λ = 0.995 from the seed's θ, P₀ = 100·I) and law
    // (GMV, ρ = 0.0725, u* from the model)
    let est = Rls::builder(9)
        .forgetting_factor(0.995)
        .initial_parameters(&SEED_THETA)
        .initial_covariance_scalar(1e2)
        .build()?;
    let law = Gmv::builder()
        .control_penalty(0.0725)
        .u_star(UStar::Model)
        .build()?;
    let (lo, hi) = selftune::plants::dwig::EXCITATION_VOLTAGE_RANGE;
    let mut b = SelfTuningRegulator::builder(o, est, law)
        .operating_point(OperatingPoint::new(400.0, 462.0)?)
        .actuator(Actuator::new(lo, hi)?)
        .b0_projection(B0Projection::positive(1e-3)?)
        .initial_input(462.0)
        .initial_output(400.0);
    match mode {
        "bare" | "supervised" | "supervised_no_gate" | "supervised_confirmed" => {}
        "no_recheck" => b = b.model_check(ModelCheck::new().b0_sign(1.0).recheck(f64::INFINITY)),
        "full" => b = b.model_check(ModelCheck::new().b0_sign(1.0).recheck(0.0)),
        "excitation" => b = b.excitation(ExcitationPolicy::new()),
        "bounded" => b = b.excitation_bounding_forgetting(ExcitationPolicy::new(), 1.0),
        other => return Err(format!("unknown mode {other}").into()),
    }
    let reg = b.build()?;
    let pi = Pi::builder(0.5, 0.2, 0.01)
        .bias(462.0)
        .actuator(Actuator::new(lo, hi)?)
        .build()?;
    let mut config = SupervisorConfig {
        on_burst: OnBurst::Ignore,
        gate: Some(Default::default()),
        ..SupervisorConfig::new(0.01, 1e6)
    };
    if mode == "supervised_no_gate" {
        config.gate = None;
    }
    if mode == "supervised_confirmed" {
        config.gate = Some(selftune::control::supervisor::GateConfig {
            confirm: 0b1110,
            ..Default::default()
        });
    }
    Ok(Supervised::new(reg, pi, config, 462.0)?)
}

fn main() -> Result<(), Box<dyn Error>> {
    let mode = std::env::args().nth(1).unwrap_or_else(|| "bare".into());
    let mut sup = supervised_regulator(&mode)?;
    let supervised = mode.starts_with("supervised");
    let confirmed = mode == "supervised_confirmed";
    // The plant: the seed's model with a small equation error, so that θ̂
    // stays near a model whose B + ρA is stable (every check passes).
    let (mut y, mut v) = ([0.0f64; 4], [0.0f64; 5]);
    let mut e = 0.3_f64;
    for k in 0..20_000 {
        let y_m = std::hint::black_box(400.0 + y[0]);
        let u = if confirmed {
            // three channels that move a little every sample
            let x = (k as f64 * 0.37).sin();
            let outputs = [y_m, 1527.0 + 0.04 * x, 7.2 + 0.003 * x, 6.5 - 0.06 * x];
            sup.control_with_outputs(400.0, y_m, std::hint::black_box(&outputs))?
        } else if supervised {
            sup.control(400.0, y_m)?
        } else {
            sup_adaptive(&mut sup).control(400.0, y_m)?
        };
        // a ±2 V dither keeps the loop exciting (no covariance wind-up)
        let u = u + if (k / 3) % 2 == 0 { 2.0 } else { -2.0 };
        if supervised {
            sup.applied(u);
        } else {
            sup_adaptive(&mut sup).applied(u);
        }
        v.rotate_right(1);
        v[0] = u - 462.0;
        e = (e * 3.7 * (1.0 - e)).clamp(0.01, 0.99);
        let next = -SEED_THETA[..4]
            .iter()
            .zip(&y)
            .map(|(a, y)| a * y)
            .sum::<f64>()
            + SEED_THETA[4..]
                .iter()
                .zip(&v)
                .map(|(b, v)| b * v)
                .sum::<f64>()
            + 0.05 * (e - 0.5);
        y.rotate_right(1);
        y[0] = next;
    }
    let reg = sup.adaptive();
    if !y[0].is_finite() || reg.model_rejections() != 0 || sup.counts().switches != 0 {
        return Err(format!(
            "the workload diverged, switched or rejected models ({}, {:?})",
            reg.model_rejections(),
            sup.counts()
        )
        .into());
    }
    println!("{mode}: 20000 steps, y = {:.4}, {:?}", y[0], sup.counts());
    Ok(())
}

/// The regulator inside the supervisor, driven directly (the bare modes).
fn sup_adaptive<A: Controller, B: Controller>(sup: &mut Supervised<A, B>) -> &mut A {
    sup.adaptive_mut()
}
