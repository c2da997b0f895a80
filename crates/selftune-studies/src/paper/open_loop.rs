//! Open-loop validation (the seed's figures 3–5) and the open-loop scale of
//! every disturbance the closed-loop cases use.
//!
//! Each disturbance is a separate open-loop run from the steady state with
//! the excitation voltage held; the terminal voltage is reported in volts and
//! in per unit of its pre-step value, with both sensors (the instantaneous
//! value and the one-cycle RMS transducer).

use crate::{Result, StudyError};
use selftune_core::{Plant, SteadyState};
use selftune_plants::{Dwig, DwigParameters};
use selftune_sim::scenario::{Choice, ControllerSection, DwigSensor, Scenario, SimulationSection};
use selftune_sim::sweep::par_map;
use selftune_sim::Trace;

use super::exec::Scale;
use super::setup::{Disturbance, Operating, Plan};

/// One open-loop response.
#[derive(Debug, Clone)]
pub struct Response {
    /// The disturbance.
    pub disturbance: Disturbance,
    /// The operating point.
    pub operating: Operating,
    /// `"instantaneous"` or `"moving-rms"`.
    pub sensor: &'static str,
    /// The terminal voltage before the step (V).
    pub y0: f64,
    /// The steady-state change (V): the mean over the last second minus `y0`.
    pub steady: f64,
    /// The signed peak deviation from `y0` after the step (V).
    pub peak: f64,
    /// When it happened (s).
    pub peak_time: f64,
    /// The traces.
    pub trace: Trace,
}

impl Response {
    /// The scale of the disturbance for the closed-loop figures.
    pub fn scale(&self) -> Scale {
        Scale {
            steady: self.steady,
            peak: self.peak,
        }
    }
}

/// The open-loop run of `d` at `op`, read by `sensor` (a `plant.sensor`
/// spelling): the excitation voltage held, 5 ms samples, the plant's step 50 µs.
pub(super) fn scenario(
    plan: &Plan,
    d: Disturbance,
    op: Operating,
    sensor: &str,
    duration: f64,
) -> Result<Scenario> {
    let sensor = DwigSensor::CHOICES
        .iter()
        .find(|(name, _)| *name == sensor)
        .map(|&(_, s)| s)
        .ok_or_else(|| StudyError::plan(format!("no DWIG sensor `{sensor}`")))?;
    let mut s = Scenario::new(op.plant(sensor), ControllerSection::default());
    s.simulation = SimulationSection {
        duration,
        sample_time: 0.005,
        plant_step: Some(5e-5),
        ..SimulationSection::default()
    };
    s.events.push(d.event(plan));
    Ok(s)
}

fn respond(
    plan: &Plan,
    d: Disturbance,
    op: Operating,
    sensor: &'static str,
    duration: f64,
) -> Result<Response> {
    let run = scenario(plan, d, op, sensor, duration)?
        .run()
        .map_err(|e| StudyError::run(format!("open-loop run {}", d.key()), e))?;
    let trace = run.result.trace;
    if !run.result.termination.is_finished() {
        return Err(StudyError::run(
            format!("open-loop run {} ended early", d.key()),
            &run.result.termination,
        ));
    }
    let k0 = trace.time.partition_point(|&t| t < plan.step - 1e-9);
    let y0 = trace.output[k0.saturating_sub(1)];
    let last = *trace.time.last().unwrap_or(&0.0);
    let k1 = trace.time.partition_point(|&t| t < last - 1.0);
    let tail = &trace.output[k1..];
    let steady = tail.iter().sum::<f64>() / tail.len().max(1) as f64 - y0;
    let (mut peak, mut peak_time) = (0.0f64, plan.step);
    for k in k0..trace.len() {
        let dev = trace.output[k] - y0;
        if dev.abs() > peak.abs() {
            peak = dev;
            peak_time = trace.time[k];
        }
    }
    Ok(Response {
        disturbance: d,
        operating: op,
        sensor,
        y0,
        steady,
        peak,
        peak_time,
        trace,
    })
}

/// The far operating point: the consumer resistance doubled, the excitation
/// voltage that keeps the nominal terminal voltage.
///
/// # Errors
///
/// If the plant has no such steady state.
pub fn far_point() -> Result<Operating> {
    let nominal = Dwig::reference();
    let y = nominal.output();
    let params = DwigParameters {
        consumer_resistance: 2.0 * DwigParameters::default().consumer_resistance,
        ..DwigParameters::default()
    };
    let far = Dwig::new(params).map_err(|e| StudyError::design("far operating point", e))?;
    let u = far.steady_input(y).map_err(|e| {
        StudyError::design(
            "far operating point",
            format!("no steady input for {y} V: {e}"),
        )
    })?;
    Ok(Operating::Far {
        consumer_resistance: params.consumer_resistance,
        excitation_voltage: u,
    })
}

/// The validation runs: the three disturbances of figures 3–5 with both sensors.
///
/// # Errors
///
/// If a run fails.
pub fn validation(plan: &Plan) -> Result<Vec<Response>> {
    let jobs: Vec<(Disturbance, &'static str)> = [
        Disturbance::TorqueStep,
        Disturbance::ResistanceUp,
        Disturbance::ExcitationStep,
    ]
    .into_iter()
    .flat_map(|d| [(d, "instantaneous"), (d, "moving-rms")])
    .collect();
    par_map(
        &jobs,
        |&(d, s)| respond(plan, d, Operating::Nominal, s, plan.open_loop_duration),
        &|| {},
    )
    .into_iter()
    .collect()
}

/// The scale of each (disturbance, operating point), measured with the
/// closed loop's sensor over the closed loop's duration.
///
/// # Errors
///
/// If a run fails.
pub fn scales(plan: &Plan, needed: &[(Disturbance, Operating)]) -> Result<Vec<Response>> {
    par_map(
        needed,
        |&(d, op)| respond(plan, d, op, "moving-rms", plan.duration),
        &|| {},
    )
    .into_iter()
    .collect()
}
