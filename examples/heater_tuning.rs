//! The tuning guide's heater, worked through its recipe (`docs/tuning.md`):
//! `cargo run -p selftune --example heater_tuning`.
//!
//! A room heated by a 0–2000 W heater, sampled every 60 s, whose sampled model
//! is ARX(2,2,1): `A = 1 − 1.7 q⁻¹ + 0.72 q⁻²` (poles 0.9 and 0.8, time
//! constants 569 s and 269 s), `B = 4e-4 + 3.5e-4 q⁻¹` K/W (gain 0.0375 K/W),
//! around 20 °C and 500 W. The loop identifies for 20 samples under a PRBS,
//! then closes and follows a 1 K step of the set point.

use selftune::control::analysis::{closed_loop_radius, rho_crit, RhoCritOptions};
use selftune::prelude::*;

const A: [f64; 2] = [-1.7, 0.72];
const B: [f64; 2] = [4e-4, 3.5e-4];
const OP: (f64, f64) = (20.0, 500.0);

/// The room: the exact ARX(2,2,1) recursion in deviation variables.
struct Room {
    y: [f64; 2],
    u: [f64; 2],
}

impl Plant for Room {
    type Error = core::convert::Infallible;
    fn step(&mut self, u: f64, _dt: f64) -> Result<(), Self::Error> {
        let du = u - OP.1;
        let y = -A[0] * self.y[0] - A[1] * self.y[1] + B[0] * du + B[1] * self.u[0];
        self.y = [y, self.y[0]];
        self.u = [du, self.u[0]];
        Ok(())
    }
    fn output(&self) -> f64 {
        OP.0 + self.y[0]
    }
    fn outputs(&self, out: &mut [f64]) {
        out[0] = self.output();
    }
    fn output_names(&self) -> &[&'static str] {
        &["temperature"]
    }
}

/// Reference events need the `Exogenous` capability; the room has no signals.
impl Exogenous for Room {
    fn exogenous_names(&self) -> &[&'static str] {
        &[]
    }
    fn exogenous(&self, _: &str) -> Result<f64, selftune::core::PlantErrorKind> {
        Err(selftune::core::PlantErrorKind::UnknownSignal)
    }
    fn set_exogenous(&mut self, _: &str, _: f64) -> Result<(), selftune::core::PlantErrorKind> {
        Err(selftune::core::PlantErrorKind::UnknownSignal)
    }
}

fn run(rho: f64) -> Result<SimResult, Box<dyn std::error::Error>> {
    let orders = ArxOrders::new(2, 2, 1)?;
    let est = Rls::builder(4).initial_covariance_scalar(1e4).build()?;
    let law = Gmv::builder()
        .control_penalty(rho)
        .u_star(UStar::Fixed(OP.1))
        .build()?;
    let reg = SelfTuningRegulator::builder(orders, est, law)
        .operating_point(OperatingPoint::new(OP.0, OP.1)?)
        .actuator(Actuator::new(0.0, 2000.0)?)
        .warm_up(WarmUp::prbs(20, OP.1, 100.0, 1, 7)?)
        .build()?;
    let room = Room {
        y: [0.0; 2],
        u: [0.0; 2],
    };
    Ok(Simulation::closed_loop(room, reg, 60.0)?
        .duration(60.0 * 120.0)
        .reference(OP.0)
        .event(Event::set(60.0 * 40.0, Signal::Reference, OP.0 + 1.0))
        .run()?)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = ArxParameters::new(ArxOrders::new(2, 2, 1)?, &[A[0], A[1], B[0], B[1]])?;
    let rc = rho_crit(&model, &RhoCritOptions::default())?;
    let margin = RhoCritOptions {
        stability_margin: 0.2,
        ..RhoCritOptions::default()
    };
    let rc_margin = rho_crit(&model, &margin)?;
    println!(
        "rho_crit = {:.3e}, with |z| < 0.8: {:.3e}",
        rc.value(),
        rc_margin.value()
    );
    for kappa in [0.0, 0.1, 0.5, 1.0, 2.0, 250.0] {
        let rho = kappa * B[0];
        let r = closed_loop_radius(&A, &B, rho)?;
        let run = run(rho)?;
        let t = &run.trace;
        let k0 = t.index_at(60.0 * 40.0);
        let peak_u = t.input[k0..].iter().copied().fold(f64::MIN, f64::max);
        let settle = (k0..t.len())
            .rev()
            .find(|&k| (t.output[k] - 21.0).abs() > 0.05)
            .map_or(0.0, |k| (t.time[k] - 2400.0 + 60.0) / 60.0);
        println!(
            "rho = {kappa:>5} b0 = {rho:.1e}: radius {r:.3}, {}, peak input {peak_u:.0} W, \
             within 0.05 K after {settle:.0} samples, final {:.3} K, stalled {}",
            run.termination,
            t.output[t.len() - 1],
            run.is_stalled()
        );
    }
    Ok(())
}
