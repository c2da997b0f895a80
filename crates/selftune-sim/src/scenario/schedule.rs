//! Read-time checks of the plant along the schedule: every value an event or
//! a ramp reaches is one the plant accepts, and the plant's RK4 step is
//! stable at the initial parameters and at each of those values.

use selftune_core::{Exogenous, Plant};
use selftune_plants::{rk4_region, Dwig};

use super::plant::{build_plant, ScenarioPlant};
use super::{Scenario, ScenarioError};

/// The margin on RK4's stability region: a step is accepted up to this
/// fraction of the largest stable step of the DWIG's linearization.
pub const RK4_STEP_MARGIN: f64 = 0.8;

/// Walks the events in time order on a copy of the plant.
///
/// A plant that cannot be built is left to [`Scenario::simulation`], which
/// reports why; signals the plant does not have are reported there too.
pub(crate) fn check_schedule(s: &Scenario) -> Result<(), ScenarioError> {
    let Ok((mut plant, _)) = build_plant(s) else {
        return Ok(());
    };
    check_step(s, &plant, None)?;
    let mut order: Vec<usize> = (0..s.events.len()).collect();
    order.sort_by(|&a, &b| s.events[a].time.total_cmp(&s.events[b].time));
    for i in order {
        let e = &s.events[i];
        let name = e.signal.as_str();
        if !plant.exogenous_names().contains(&name) {
            continue;
        }
        let Ok(current) = plant.exogenous(name) else {
            continue;
        };
        let (target, key) = match (e.value, e.scale) {
            (Some(v), _) => (v, format!("event[{i}].value")),
            (None, Some(f)) => (f * current, format!("event[{i}].scale")),
            (None, None) => continue,
        };
        // A ramp that outlasts the run reaches only the value at its end.
        let end_of_run = s.simulation.duration;
        let reached = match e.end {
            Some(end) if end > end_of_run => {
                current + (target - current) * (end_of_run - e.time) / (end - e.time)
            }
            _ => target,
        };
        plant.set_exogenous(name, reached).map_err(|kind| {
            s.error_at(
                &key,
                format!("the plant refuses `{name}` = {reached}: {kind}"),
            )
        })?;
        check_step(s, &plant, Some((&key, name, reached)))?;
    }
    Ok(())
}

/// Refuses an RK4 step outside the stability region (with the margin) of the
/// DWIG's linearization at its steady state (or at its present state when
/// the new parameters have no steady state).
pub(super) fn check_step(
    s: &Scenario,
    plant: &ScenarioPlant,
    event: Option<(&str, &str, f64)>,
) -> Result<(), ScenarioError> {
    let ScenarioPlant::Dwig(d) = plant else {
        return Ok(());
    };
    let Some(h) = d.integration_step() else {
        return Ok(());
    };
    let Some(h_max) = stable_step(d) else {
        return Ok(());
    };
    let allowed = RK4_STEP_MARGIN * h_max;
    if h <= allowed {
        return Ok(());
    }
    let at = match event {
        Some((key, name, v)) => format!(" after `{key}` (line {}, `{name}` = {v})", s.line_of(key)),
        None => String::new(),
    };
    let message = format!(
        "the plant step {h} s is outside RK4's stability region{at}: the largest stable step is \
         {h_max:.3e} s, {allowed:.3e} s with the margin of {RK4_STEP_MARGIN}; set a smaller \
         `simulation.plant_step`"
    );
    let key = match event {
        Some((key, ..)) if s.line_of("simulation.plant_step") == 0 => key.to_string(),
        _ => "simulation.plant_step".to_string(),
    };
    Err(s.error_at(&key, message))
}

/// The largest stable RK4 step of the DWIG's linearization, if it has one.
fn stable_step(d: &Dwig) -> Option<f64> {
    let lin = d
        .linearize()
        .unwrap_or_else(|_| d.model().linearize(d.state(), d.excitation_voltage()));
    let h = rk4_region::stable_step(&lin.eigenvalues().ok()?);
    h.is_finite().then_some(h)
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = "[simulation]\nduration = 1.0\n";
    const LOOP: &str = "[plant]\nmodel = \"dwig\"\n[controller]\nkind = \"open-loop\"\n";

    fn with(sim: &str, event: &str) -> Result<Scenario, ScenarioError> {
        Scenario::from_toml(&format!("{BASE}{sim}{LOOP}{event}"))
    }

    #[test]
    fn a_stiffer_plant_refuses_the_step_that_is_unstable_for_it() {
        let ev = "[[event]]\ntime = 0.5\nsignal = \"consumer_resistance\"\nscale = 10.0\n";
        let err = with("plant_step = 1e-4\n", ev).unwrap_err();
        assert_eq!(err.key, "simulation.plant_step");
        assert_eq!(err.line, 3);
        assert!(err.message.contains("largest stable step is 6.7"), "{err}");
        assert!(err.message.contains("`event[0].scale` (line 11"), "{err}");
        // At the default step (5e-5 s) it runs; without the event 1e-4 is fine.
        assert!(with("", ev).is_ok());
        assert!(with("plant_step = 5e-5\n", ev).is_ok());
        assert!(with("plant_step = 1e-4\n", "").is_ok());
        // A step unstable at the nominal point is refused without events.
        let err = with("plant_step = 1e-3\n", "").unwrap_err();
        assert!(err.message.contains("largest stable step is 6.4"), "{err}");
    }

    #[test]
    fn a_ramp_past_the_end_is_checked_at_the_value_it_reaches() {
        // ×10 reached at 10 s, but the run ends at 1 s: ×1.45 at most.
        let ramp =
            "[[event]]\ntime = 0.5\nend = 10.5\nsignal = \"consumer_resistance\"\nscale = 10.0\n";
        assert!(with("plant_step = 1e-4\n", ramp).is_ok());
        let ramp =
            "[[event]]\ntime = 0.5\nend = 0.9\nsignal = \"consumer_resistance\"\nscale = 10.0\n";
        assert!(with("plant_step = 1e-4\n", ramp).is_err());
    }

    #[test]
    fn an_event_value_the_plant_refuses_is_refused_when_read() {
        let ev = "[[event]]\ntime = 0.5\nsignal = \"consumer_resistance\"\nscale = 0.0\n";
        let err = with("", ev).unwrap_err();
        assert_eq!(err.key, "event[0].scale");
        assert_eq!(err.line, 10);
        assert!(
            err.message
                .starts_with("the plant refuses `consumer_resistance` = 0"),
            "{err}"
        );
        // As the same value in [plant] is.
        let plant = "[plant]\nmodel = \"dwig\"\nconsumer_resistance = 0.0\n[controller]\nkind = \"open-loop\"\n";
        assert!(Scenario::from_toml(plant)
            .unwrap()
            .simulation(None)
            .is_err());
        let ev = "[[event]]\ntime = 0.5\nsignal = \"mechanical_torque\"\nvalue = -1e9\n";
        let _ = with("", ev);
    }
}
