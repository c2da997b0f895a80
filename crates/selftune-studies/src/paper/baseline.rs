//! The fixed PI baseline, tuned once at the nominal point.
//!
//! Tuning: a first-order-plus-dead-time fit of the open-loop excitation step
//! (figure 5, one-cycle RMS sensor) by the two-point method (Smith: the
//! times `t28`, `t63` at 28 % and 63 % of the final change give
//! `τ = 1.5 (t63 − t28)`, `θ = t63 − τ`), then the SIMC rules (Skogestad 2003)
//! `K = τ / (k (τc + θ))`, `Ti = min(τ, 4 (τc + θ))` with the closed-loop time
//! constant `τc` below. This fit is what the hand gains
//! ([`crate::relay_pi::HAND`]) were typed from and what GPC's horizon rule
//! reads; the PI baseline itself runs the relay auto-tuner's gains
//! ([`crate::relay_pi::tuned`]), and the hand gains beside them for the
//! comparison of the report. The same gains then run at the far operating
//! point.

use crate::{Result, StudyError};
use selftune_control::{Actuator, Pi};
use selftune_plants::dwig::{CONSUMER_RESISTANCE, EXCITATION_VOLTAGE_RANGE, MECHANICAL_TORQUE};
use selftune_plants::{Dwig, DwigParameters, Sensor};
use selftune_sim::sweep::par_map;
use selftune_sim::{Event, EventAction, NoiseEntry, NoiseSpec, Signal, Simulation, Target};

use super::exec::{outcome, Outcome, Scale};
use super::open_loop::Response;
use super::setup::{Disturbance, Operating, Plan};
use crate::relay_pi::PiGains;

/// The PI's sample time (s).
pub const SAMPLE_TIME: f64 = crate::relay_pi::LOOP_SAMPLE_TIME;

/// The tuned PI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PiTuning {
    /// The static gain of the fit (V/V).
    pub k: f64,
    /// The time constant of the fit (s).
    pub tau: f64,
    /// The dead time of the fit (s).
    pub theta: f64,
    /// The SIMC closed-loop time constant (s).
    pub tau_c: f64,
    /// The PI gain.
    pub gain: f64,
    /// The integral time (s).
    pub integral_time: f64,
}

fn crossing(r: &Response, step: f64, fraction: f64) -> Option<f64> {
    let t = &r.trace.time;
    let y = &r.trace.output;
    let target = fraction * r.steady;
    let k0 = t.partition_point(|&x| x < step - 1e-9);
    (k0..t.len())
        .find(|&k| (y[k] - r.y0) * r.steady.signum() >= target.abs())
        .map(|k| t[k] - step)
}

/// Fits the excitation step and applies SIMC.
///
/// # Errors
///
/// If the response never reaches 28 % or 63 % of its final change.
pub fn tune(plan: &Plan, excitation_step: &Response) -> Result<PiTuning> {
    let du = 0.1 * DwigParameters::default().excitation_voltage;
    let k = excitation_step.steady / du;
    let t28 = crossing(excitation_step, plan.step, 0.283)
        .ok_or_else(|| StudyError::plan("the excitation step never reaches 28 %"))?;
    let t63 = crossing(excitation_step, plan.step, 0.632)
        .ok_or_else(|| StudyError::plan("the excitation step never reaches 63 %"))?;
    let tau = (1.5 * (t63 - t28)).max(SAMPLE_TIME);
    let theta = (t63 - tau).max(0.0) + SAMPLE_TIME / 2.0;
    let tau_c = tau.max(theta);
    let gain = tau / (k * (tau_c + theta));
    let integral_time = tau.min(4.0 * (tau_c + theta));
    Ok(PiTuning {
        k,
        tau,
        theta,
        tau_c,
        gain,
        integral_time,
    })
}

/// Runs the PI with `pi`'s gains under a disturbance at an operating point,
/// over the plan's seeds.
///
/// # Errors
///
/// If a run cannot be set up.
pub fn run(
    plan: &Plan,
    pi: PiGains,
    disturbance: Disturbance,
    operating: Operating,
    scale: Scale,
    stats: &super::exec::RunStats,
) -> Result<Vec<Outcome>> {
    let params = match operating {
        Operating::Nominal => DwigParameters::default(),
        Operating::Far {
            consumer_resistance,
            excitation_voltage,
        } => DwigParameters {
            consumer_resistance,
            excitation_voltage,
            ..DwigParameters::default()
        },
    };
    let (signal, action) = match disturbance {
        Disturbance::TorqueStep => (MECHANICAL_TORQUE, EventAction::Scale(1.1)),
        Disturbance::ResistanceUp => (CONSUMER_RESISTANCE, EventAction::Scale(1.1)),
        Disturbance::ResistanceDown => (CONSUMER_RESISTANCE, EventAction::Scale(0.7)),
        Disturbance::TorqueRamp => (
            MECHANICAL_TORQUE,
            EventAction::Ramp {
                end: plan.ramp_end,
                target: Target::Scale(1.2),
            },
        ),
        Disturbance::ExcitationStep => {
            return Err(StudyError::plan("the PI controls the excitation"))
        }
    };
    let (lo, hi) = EXCITATION_VOLTAGE_RANGE;
    let actuator = Actuator::new(lo, hi).map_err(|e| StudyError::design("PI actuator", e))?;
    let results = par_map(
        &plan.seeds,
        |&seed| -> Result<Outcome> {
            let plant = Dwig::new(params)
                .map_err(|e| StudyError::design("PI plant", e))?
                .with_sensor(Sensor::MovingRms);
            let law = Pi::builder(pi.kp, pi.ti, SAMPLE_TIME)
                .bias(params.excitation_voltage)
                .actuator(actuator)
                .build()
                .map_err(|e| StudyError::design("PI", e))?;
            let noise = NoiseSpec::with_std_dev(0.01f64.sqrt(), seed, NoiseEntry::Input)
                .map_err(|e| StudyError::plan(e.to_string()))?;
            let sim = Simulation::closed_loop(plant, law, SAMPLE_TIME)
                .map(|s| {
                    s.duration(plan.duration)
                        .plant_step(1e-4)
                        .input_limits(lo, hi)
                })
                .map_err(|e| StudyError::scenario("PI run", e))?
                .noise(noise)
                .event(Event {
                    time: plan.step,
                    signal: Signal::Exogenous(signal.into()),
                    action,
                });
            let result = stats
                .time(|| sim.run())
                .map_err(|e| StudyError::run("PI run", e))?;
            Ok(outcome(plan, None, seed, &result, scale))
        },
        &|| {},
    );
    results.into_iter().collect()
}
