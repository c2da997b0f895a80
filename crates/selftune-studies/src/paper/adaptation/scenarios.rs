//! The scenario files of the adaptation study: the regulator, the wrong machine and the PI, on the study's time line.

use super::*;

pub(super) fn insert_after(src: &str, anchor: &str, text: &str) -> Result<String> {
    let at = src
        .find(anchor)
        .ok_or_else(|| StudyError::plan(format!("internal scenario has no `{}`", anchor.trim())))?
        + anchor.len();
    Ok(format!("{}{text}{}", &src[..at], &src[at..]))
}

/// Removes the section `[name]` (up to the next section).
pub(super) fn without_section(src: &str, name: &str) -> Result<String> {
    let head = format!("\n[{name}]\n");
    let start = src
        .find(&head)
        .ok_or_else(|| StudyError::plan(format!("internal scenario has no [{name}]")))?;
    let rest = &src[start + head.len()..];
    let end = rest
        .find("\n[")
        .map_or(src.len(), |i| start + head.len() + i);
    Ok(format!("{}{}", &src[..start], &src[end..]))
}

/// Replaces the run's length and the `[[event]]` tables.
pub(super) fn with_timeline(src: &str, plan: &Plan, duration: f64, events: &str) -> Result<String> {
    let old = format!("[simulation]\nduration = {:?}\n", plan.duration);
    let new = format!("[simulation]\nduration = {duration:?}\n");
    if !src.contains(&old) {
        return Err(StudyError::plan("internal scenario has no run length"));
    }
    let s = src.replacen(&old, &new, 1);
    let at = s
        .find("[[event]]")
        .ok_or_else(|| StudyError::plan("internal scenario has no event"))?;
    Ok(format!("{}{events}", &s[..at]))
}

/// The drift's `[[event]]` tables: R_c ramps ×[`DRIFT_FACTOR`] from the
/// loop's closing to the end, the torque steps on top.
pub fn drift_events(plan: &Plan, d: DriftPlan) -> String {
    let mut s = format!(
        "[[event]]\ntime = {:?}\nsignal = \"consumer_resistance\"\nscale = {DRIFT_FACTOR:?}\nend = {:?}\n",
        plan.close, d.duration
    );
    for (t, f) in d.steps() {
        let _ = write!(
            s,
            "\n[[event]]\ntime = {t:?}\nsignal = \"mechanical_torque\"\nscale = {f:?}\n"
        );
    }
    s
}

/// The `[plant]` keys of the wrong-prior study's machine.
pub fn wrong_machine_toml() -> String {
    let p = DwigParameters::default();
    WRONG_MACHINE
        .iter()
        .map(|&(key, factor)| {
            let nominal = match key {
                "inertia" => p.inertia,
                "r1" => p.r1,
                _ => p.consumer_resistance,
            };
            format!("{key} = {:?}\n", nominal * factor)
        })
        .collect()
}

/// The scenario of a study's self-tuning run (adaptive or frozen) and seed.
///
/// # Errors
///
/// If the base scenario lacks a section the edit needs (a bug).
pub fn regulator_toml(plan: &Plan, study: Study, arm: Arm, seed: u64) -> Result<String> {
    let mut s = base_case().scenario_toml(plan, seed);
    if arm == Arm::Frozen {
        s = insert_after(&s, "[controller]\n", "adaptation = \"frozen\"\n")?;
    }
    match study {
        Study::Nominal | Study::WrongPrior => {}
        Study::ColdStart => {
            s = without_section(&s, "identification")?;
            s = insert_after(&s, "[estimator]\n", &format!("p0 = {:?}\n", cold_p0()))?;
        }
        Study::Drift => {
            let d = DriftPlan::of(plan);
            s = with_timeline(&s, plan, d.duration, &drift_events(plan, d))?;
        }
    }
    Ok(s)
}

/// The scenario of the wrong prior's identification (the other machine).
///
/// # Errors
///
/// If the base scenario lacks a `[plant]` section (a bug).
pub fn wrong_machine_scenario(plan: &Plan, seed: u64) -> Result<String> {
    let s = base_case().scenario_toml(plan, seed);
    insert_after(&s, "[plant]\n", &wrong_machine_toml())
}

/// The PI baseline's scenario in a study (the drift's time line, or the
/// torque step of Table I).
pub fn pi_toml(plan: &Plan, study: Study, pi: PiGains, seed: u64) -> String {
    let (duration, events) = if study == Study::Drift {
        let d = DriftPlan::of(plan);
        (d.duration, drift_events(plan, d))
    } else {
        (plan.duration, Disturbance::TorqueStep.event_toml(plan))
    };
    let (lo, hi) = EXCITATION_VOLTAGE_RANGE;
    format!(
        "# selftune paper, does it tune itself: the PI baseline, {}.\n\
         [simulation]\nduration = {duration:?}\nsample_time = {PI_SAMPLE_TIME:?}\nplant_step = 1e-4\nseed = {seed}\n\n\
         [plant]\nmodel = \"dwig\"\nsensor = \"moving-rms\"\n\n\
         [controller]\nkind = \"pi\"\nkp = {:?}\nti = {:?}\nlimits = [{lo:?}, {hi:?}]\n\n\
         [noise]\nvariance = 0.01\nentry = \"input\"\n\n{events}",
        study.label().to_lowercase(),
        pi.kp,
        pi.ti
    )
}
