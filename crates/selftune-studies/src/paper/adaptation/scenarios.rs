//! The scenarios of the adaptation study: the regulator, the wrong machine
//! and the PI, on the study's time line, each built from the base case's
//! typed [`Scenario`] with the study's change made to its fields.

use super::super::setup::{input_noise, Operating};
use super::*;
use selftune_sim::scenario::{
    AdaptationKind, ControllerLaw, ControllerSection, DwigSensor, EstimatorMethod, EventSection,
    PiSection, PlantSection, SimulationSection,
};
use selftune_sim::Target;

/// The drift's `[[event]]`s: R_c ramps ×[`DRIFT_FACTOR`] from the
/// loop's closing to the end, the torque steps on top.
pub fn drift_events(plan: &Plan, d: DriftPlan) -> Vec<EventSection> {
    let ramp = EventSection::new(
        plan.close,
        "consumer_resistance",
        Target::Scale(DRIFT_FACTOR),
    )
    .ending(d.duration);
    let steps = d
        .steps()
        .into_iter()
        .map(|(t, f)| EventSection::new(t, "mechanical_torque", Target::Scale(f)));
    std::iter::once(ramp).chain(steps).collect()
}

/// The wrong-prior study's machine: [`WRONG_MACHINE`]'s parameters of the
/// reference machine changed in a DWIG's `[plant]`.
///
/// # Errors
///
/// If the plant is not the DWIG or a key is not one of its parameters (a bug).
pub fn make_wrong_machine(plant: &mut PlantSection) -> Result<()> {
    let PlantSection::Dwig(dwig) = plant else {
        return Err(StudyError::plan("the wrong machine needs the DWIG"));
    };
    let p = DwigParameters::default();
    for &(key, factor) in &WRONG_MACHINE {
        let nominal = match key {
            "inertia" => p.inertia,
            "r1" => p.r1,
            _ => p.consumer_resistance,
        };
        dwig.set_parameter(key, nominal * factor)
            .map_err(|e| StudyError::scenario("wrong-machine scenario", e))?;
    }
    Ok(())
}

/// The scenario of a study's self-tuning run (adaptive or frozen) and seed.
///
/// # Errors
///
/// If the base scenario lacks what the change needs (a bug).
pub fn regulator(plan: &Plan, study: Study, arm: Arm, seed: u64) -> Result<Scenario> {
    let mut s = base_case().scenario(plan, seed);
    if arm == Arm::Frozen {
        let regulator = match &mut s.controller.law {
            ControllerLaw::Gmv(r) => &mut r.regulator,
            ControllerLaw::Mv(r) => &mut r.regulator,
            ControllerLaw::PolePlacement(r) => &mut r.regulator,
            ControllerLaw::Gpc(r) => &mut r.regulator,
            _ => return Err(StudyError::plan("internal scenario has no regulator")),
        };
        regulator.adaptation = Some(AdaptationKind::Frozen);
    }
    match study {
        Study::Nominal | Study::WrongPrior => {}
        Study::ColdStart => {
            s.identification = None;
            match s.estimator.as_mut().map(|e| &mut e.method) {
                Some(EstimatorMethod::Rls(r)) => r.p0 = Some(cold_p0()),
                _ => return Err(StudyError::plan("internal scenario has no RLS estimator")),
            }
        }
        Study::Drift => {
            let d = DriftPlan::of(plan);
            s.simulation.duration = d.duration;
            s.events = drift_events(plan, d);
        }
    }
    Ok(s)
}

/// The scenario of the wrong prior's identification (the other machine).
///
/// # Errors
///
/// As [`make_wrong_machine`].
pub fn wrong_machine_scenario(plan: &Plan, seed: u64) -> Result<Scenario> {
    let mut s = base_case().scenario(plan, seed);
    make_wrong_machine(&mut s.plant)?;
    Ok(s)
}

/// The PI baseline's scenario in a study (the drift's time line, or the
/// torque step of Table I).
pub fn pi(plan: &Plan, study: Study, pi: PiGains, seed: u64) -> Scenario {
    let (duration, events) = if study == Study::Drift {
        let d = DriftPlan::of(plan);
        (d.duration, drift_events(plan, d))
    } else {
        (plan.duration, vec![Disturbance::TorqueStep.event(plan)])
    };
    let controller = ControllerSection {
        limits: Some(EXCITATION_VOLTAGE_RANGE),
        law: ControllerLaw::Pi(PiSection {
            kp: pi.kp,
            ti: pi.ti,
            tracking_time: None,
        }),
        ..ControllerSection::default()
    };
    let mut s = Scenario::new(Operating::Nominal.plant(DwigSensor::MovingRms), controller);
    s.simulation = SimulationSection {
        duration,
        sample_time: PI_SAMPLE_TIME,
        plant_step: Some(1e-4),
        seed,
        ..SimulationSection::default()
    };
    s.noise = Some(input_noise());
    s.events = events;
    s
}
