//! `[[fault]]`: faults a scenario injects (documented in `docs/scenarios.md`
//! and `docs/faults.md`).
//!
//! ```toml
//! [[fault]]
//! kind = "sensor-dropout"   # the last measurement is held
//! from = 5.0                # s
//! until = 6.0               # s (optional: to the end of the run)
//! ```
//!
//! Sensor and actuator faults become runner [`Fault`]s; a plant fault (a
//! `parameter` step or ramp, a `load-disconnection`) becomes two events: the
//! change at `from` and the return to the value at the start of the run at
//! `until`. A fault the plant or the run cannot represent is refused when the
//! file is read, at the fault's key and line.

use selftune_core::{Exogenous, Plant};

use super::reader::{choice, TableReader};
use super::{NoiseEntryKind, PlantModel, Scenario, ScenarioError};
use crate::{Event, EventAction, Fault, FaultKind, Signal};

/// The default consumer resistance of a `load-disconnection`, Ω: about 31
/// times the reference machine's 32 Ω (the load current falls to about 3 %).
/// A very large resistance makes the DWIG stiff: the RK4 step must shrink
/// with it (the reader refuses a step outside RK4's stability region and
/// names the largest stable one).
pub const DISCONNECTED_RESISTANCE: f64 = 1000.0;

choice! {
    /// `fault.kind`.
    pub enum FaultKindName {
        /// `"sensor-nan"`: the sensor reads NaN.
        SensorNan = "sensor-nan",
        /// `"sensor-dropout"`: the last measurement is held.
        SensorDropout = "sensor-dropout",
        /// `"sensor-stuck"`: the sensor reads `value`.
        SensorStuck = "sensor-stuck",
        /// `"sensor-bias"`: the sensor reads the measurement plus `bias`.
        SensorBias = "sensor-bias",
        /// `"sensor-spike"`: `amplitude` added for one sample every `period` s.
        SensorSpike = "sensor-spike",
        /// `"sensor-noise"`: a noise burst (`variance`, or `factor` × the measurement noise's).
        SensorNoise = "sensor-noise",
        /// `"actuator-stuck"`: the plant receives `value`.
        ActuatorStuck = "actuator-stuck",
        /// `"actuator-gain"`: the plant receives `gain` × the input.
        ActuatorGain = "actuator-gain",
        /// `"actuator-limits"`: the plant's input clamped to `limits`.
        ActuatorLimits = "actuator-limits",
        /// `"parameter"`: a step or ramp of a plant parameter.
        Parameter = "parameter",
        /// `"load-disconnection"`: the consumer resistance set very large.
        LoadDisconnection = "load-disconnection",
        /// `"sensor-delay"`: the measurement arrives `samples` samples late.
        SensorDelay = "sensor-delay",
        /// `"sensor-quantization"`: the measurement rounded to a multiple of `step`.
        SensorQuantization = "sensor-quantization",
        /// `"actuator-rate-limit"`: the plant's input moves by at most `rate` per second.
        ActuatorRateLimit = "actuator-rate-limit",
        /// `"sensor-intermittent"`: bursts of `length` s of held samples, `rate` per second.
        SensorIntermittent = "sensor-intermittent",
    }
}

/// What a `[[fault]]` does, with its kind's keys.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum FaultAction {
    /// A sensor or actuator fault of the runner (every kind but the two below;
    /// a `sensor-noise` `factor` is already turned into σ).
    Injected(FaultKind),
    /// `"parameter"`: `parameter` set to `value` or scaled by `scale` at
    /// `from` (reached at `from + ramp` when `ramp` is given).
    Parameter {
        /// `parameter`: the plant's parameter (for the DWIG, one of
        /// [`CHANGEABLE_PARAMETERS`](selftune_plants::CHANGEABLE_PARAMETERS)).
        parameter: String,
        /// `value` or `scale`.
        target: crate::Target,
        /// `ramp`, s: the ramp's length (a step when absent).
        ramp: Option<f64>,
    },
    /// `"load-disconnection"`: `consumer_resistance` set to `resistance`
    /// ([`DISCONNECTED_RESISTANCE`] by default).
    LoadDisconnection {
        /// `resistance`, Ω.
        resistance: f64,
    },
}

/// One `[[fault]]` (equal faults have equal keys, whatever their `line`).
#[derive(Debug, Clone)]
pub struct FaultSection {
    /// `kind` and its keys.
    pub action: FaultAction,
    /// `from`, s.
    pub from: f64,
    /// `until`, s (to the end of the run when absent).
    pub until: Option<f64>,
    /// The fault's line in the file (0 when built in code).
    pub line: usize,
}

impl FaultSection {
    /// The plant signal a plant fault changes and the value it goes to
    /// (`None` for a sensor or actuator fault).
    fn plant_change(&self) -> Option<(&str, crate::Target)> {
        match &self.action {
            FaultAction::Parameter {
                parameter, target, ..
            } => Some((parameter, *target)),
            FaultAction::LoadDisconnection { resistance } => {
                Some(("consumer_resistance", crate::Target::Value(*resistance)))
            }
            FaultAction::Injected(_) => None,
        }
    }
}

fn need(t: &TableReader<'_, '_>, v: Option<f64>, key: &str) -> Result<f64, ScenarioError> {
    v.ok_or_else(|| t.error_here(key, format!("this kind of fault needs `{key}`")))
}

/// The required real key `key` of a fault.
fn required_f64(t: &mut TableReader<'_, '_>, key: &'static str) -> Result<f64, ScenarioError> {
    let v = t.f64(key)?;
    need(t, v, key)
}

/// The required positive key `key` of a fault.
fn required_positive(t: &mut TableReader<'_, '_>, key: &'static str) -> Result<f64, ScenarioError> {
    let v = t.positive(key)?;
    need(t, v, key)
}

/// Reads one `[[fault]]` table.
pub(crate) fn read_fault(
    mut t: TableReader<'_, '_>,
    noise: Option<&super::NoiseSection>,
    seed: u64,
) -> Result<FaultSection, ScenarioError> {
    let kind = t
        .choice::<FaultKindName>("kind")?
        .ok_or_else(|| t.error_here("kind", "is required"))?;
    let from = t
        .non_negative("from")?
        .ok_or_else(|| t.error_here("from", "is required"))?;
    let until = t.positive("until")?;
    if until.is_some_and(|u| u <= from) {
        return Err(t.error_at_key("until", "must be after `from`"));
    }
    let action = read_action(&mut t, kind, noise, seed)?;
    let line = t.line();
    t.finish()?;
    Ok(FaultSection {
        action,
        from,
        until,
        line,
    })
}

/// The keys of a fault of kind `kind`: a fault the runner injects (a sensor
/// or actuator fault), a parameter change, or the load disconnection.
fn read_action(
    t: &mut TableReader<'_, '_>,
    kind: FaultKindName,
    noise: Option<&super::NoiseSection>,
    seed: u64,
) -> Result<FaultAction, ScenarioError> {
    use FaultKindName as N;
    Ok(FaultAction::Injected(match kind {
        N::SensorNan => FaultKind::SensorNan,
        N::SensorDropout => FaultKind::SensorDropout,
        N::SensorStuck => FaultKind::SensorStuck {
            value: required_f64(t, "value")?,
        },
        N::SensorBias => FaultKind::SensorBias {
            bias: required_f64(t, "bias")?,
        },
        N::SensorSpike => {
            let amplitude = t.f64("amplitude")?;
            let period = t.positive("period")?;
            FaultKind::SensorSpike {
                amplitude: need(t, amplitude, "amplitude")?,
                period,
            }
        }
        N::SensorNoise => FaultKind::SensorNoise {
            std_dev: noise_burst_variance(t, noise)?.sqrt(),
            seed,
        },
        N::ActuatorStuck => FaultKind::ActuatorStuck {
            value: required_f64(t, "value")?,
        },
        N::ActuatorGain => FaultKind::ActuatorGain {
            gain: required_f64(t, "gain")?,
        },
        N::ActuatorLimits => match t.f64_array("limits")? {
            Some(v) if v.len() == 2 && v[0] < v[1] => FaultKind::ActuatorLimits {
                low: v[0],
                high: v[1],
            },
            Some(_) => return Err(t.error_at_key("limits", "must be [low, high] with low < high")),
            None => return Err(t.error_here("limits", "this kind of fault needs `limits`")),
        },
        N::SensorDelay => {
            let samples = t.usize_in("samples", 1, crate::fault::MAX_DELAY)?;
            let samples = samples
                .ok_or_else(|| t.error_here("samples", "this kind of fault needs `samples`"))?;
            FaultKind::SensorDelay { samples }
        }
        N::SensorQuantization => FaultKind::SensorQuantization {
            step: required_positive(t, "step")?,
        },
        N::ActuatorRateLimit => FaultKind::ActuatorRateLimit {
            rate: required_positive(t, "rate")?,
        },
        N::SensorIntermittent => {
            let length = t.positive("length")?;
            let rate = t.non_negative("rate")?;
            FaultKind::SensorIntermittent {
                length: need(t, length, "length")?,
                rate: need(t, rate, "rate")?,
                seed,
            }
        }
        N::Parameter => return read_parameter_fault(t),
        N::LoadDisconnection => {
            return Ok(FaultAction::LoadDisconnection {
                resistance: t.positive("resistance")?.unwrap_or(DISCONNECTED_RESISTANCE),
            })
        }
    }))
}

/// A noise burst's variance: `variance`, or `factor` times the
/// measurement noise's (`factor − 1` added).
fn noise_burst_variance(
    t: &mut TableReader<'_, '_>,
    noise: Option<&super::NoiseSection>,
) -> Result<f64, ScenarioError> {
    let variance = t.non_negative("variance")?;
    let factor = t.f64_where("factor", |k| k >= 1.0, "must be at least 1")?;
    Ok(match (variance, factor) {
        (Some(v), None) => v,
        (None, Some(k)) => match noise {
            Some(n) if n.entry == NoiseEntryKind::Measurement => (k - 1.0) * n.variance,
            _ => {
                return Err(t.error_at_key(
                    "factor",
                    "a `factor` multiplies the measurement noise's variance: it needs \
                     [noise] with entry = \"measurement\" (or give `variance`)",
                ))
            }
        },
        _ => {
            return Err(t.error_here(
                "variance",
                "a noise burst needs either `variance` or `factor`",
            ))
        }
    })
}

/// A parameter fault: `parameter`, `value` or `scale`, and `ramp`.
fn read_parameter_fault(t: &mut TableReader<'_, '_>) -> Result<FaultAction, ScenarioError> {
    let parameter = t
        .string("parameter")?
        .ok_or_else(|| t.error_here("parameter", "is required"))?;
    let value = t.f64("value")?;
    let scale = t.f64("scale")?;
    let ramp = t.positive("ramp")?;
    let target = match (value, scale) {
        (Some(v), None) => crate::Target::Value(v),
        (None, Some(s)) => crate::Target::Scale(s),
        (Some(_), Some(_)) => {
            return Err(t.error_at_key("scale", "give either `value` or `scale`, not both"))
        }
        (None, None) => {
            return Err(t.error_here("value", "a parameter fault needs `value` or `scale`"))
        }
    };
    Ok(FaultAction::Parameter {
        parameter,
        target,
        ramp,
    })
}

/// A seed for fault `i`'s noise stream, far from the run's other streams.
pub(crate) fn fault_seed(seed: u64, i: usize) -> u64 {
    seed ^ (0xFA17_0000_0000_0000_u64
        .wrapping_add(i as u64)
        .rotate_left(17))
}

impl Scenario {
    /// Refuses a fault the run cannot represent: one at or after the end of
    /// the run, a plant fault on a parameter the plant does not have (or
    /// cannot change during a run), a value the plant refuses, or one that
    /// takes the plant's RK4 step outside its stability region (the message
    /// names the largest stable step).
    pub(crate) fn check_faults(&self) -> Result<(), ScenarioError> {
        let end = self.simulation.duration;
        for (i, f) in self.faults.iter().enumerate() {
            let key = |k: &str| format!("fault[{i}].{k}");
            if f.from >= end {
                return Err(self.error_at(
                    &key("from"),
                    format!(
                        "{} s is at or after the end of the run (`simulation.duration` = {end} s)",
                        f.from
                    ),
                ));
            }
            let Some((name, target)) = f.plant_change() else {
                continue;
            };
            let Ok((mut plant, _)) = super::plant::build_plant(self) else {
                // The plant's own error is reported by `Scenario::simulation`.
                return Ok(());
            };
            let what = match &f.action {
                FaultAction::Parameter { .. } => key("parameter"),
                _ => key("kind"),
            };
            let current = plant.exogenous(name).map_err(|_| {
                let changeable = match self.plant.model() {
                    PlantModel::Dwig => selftune_plants::CHANGEABLE_PARAMETERS.join(", "),
                    _ => plant.exogenous_names().join(", "),
                };
                let changeable = if changeable.is_empty() {
                    "none".to_string()
                } else {
                    changeable
                };
                let structural = if ["frequency", "pole_pairs", "excitation_voltage"].contains(&name)
                {
                    " (a structural parameter or the input: it cannot change during a run)"
                } else {
                    ""
                };
                self.error_at(
                    &what,
                    format!(
                        "the plant `{}` has no parameter `{name}` a fault can change{structural}; it has: {changeable}",
                        self.plant.model()
                    ),
                )
            })?;
            let value = target.resolve(current);
            let value_key = match (&f.action, target) {
                (FaultAction::Parameter { .. }, crate::Target::Scale(_)) => key("scale"),
                (FaultAction::Parameter { .. }, _) => key("value"),
                _ => key("kind"),
            };
            plant.set_exogenous(name, value).map_err(|kind| {
                self.error_at(
                    &value_key,
                    format!("the plant refuses `{name}` = {value}: {kind}"),
                )
            })?;
            super::schedule::check_step(self, &plant, Some((&value_key, name, value)))?;
        }
        Ok(())
    }

    /// The runner's sensor and actuator faults.
    pub(crate) fn injected_faults(&self) -> Result<Vec<Fault>, ScenarioError> {
        self.faults
            .iter()
            .enumerate()
            .filter_map(|(i, f)| match f.action {
                FaultAction::Injected(kind) => Some(
                    Fault::new(kind, f.from, f.until)
                        .map_err(|e| self.error_at(&format!("fault[{i}]"), e.to_string())),
                ),
                _ => None,
            })
            .collect()
    }

    /// The events of the plant faults: the change at `from`, the return to
    /// the value in force at the start at `until`.
    pub(crate) fn fault_events<P: Plant + Exogenous>(
        &self,
        plant: &P,
    ) -> Result<Vec<Event>, ScenarioError> {
        let mut events = Vec::new();
        for (i, f) in self.faults.iter().enumerate() {
            let Some((name, target)) = f.plant_change() else {
                continue;
            };
            let initial = plant
                .exogenous(name)
                .map_err(|e| self.error_at(&format!("fault[{i}]"), e.to_string()))?;
            let signal = Signal::Exogenous(name.to_string());
            let action = match (&f.action, target) {
                (
                    FaultAction::Parameter {
                        ramp: Some(ramp), ..
                    },
                    target,
                ) => EventAction::Ramp {
                    end: f.from + ramp,
                    target,
                },
                (_, crate::Target::Value(v)) => EventAction::Set(v),
                (_, crate::Target::Scale(s)) => EventAction::Scale(s),
            };
            events.push(Event {
                time: f.from,
                signal: signal.clone(),
                action,
            });
            if let Some(until) = f.until {
                events.push(Event {
                    time: until,
                    signal,
                    action: EventAction::Set(initial),
                });
            }
        }
        Ok(events)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "[simulation]\nduration = 1.0\n[plant]\nmodel = \"dwig\"\n[controller]\nkind = \"open-loop\"\n";

    fn read(fault: &str) -> Result<Scenario, ScenarioError> {
        Scenario::from_toml(&format!("{HEAD}[[fault]]\n{fault}"))
    }

    #[test]
    fn a_fault_the_run_cannot_represent_is_refused_at_its_key_and_line() {
        let err = read("kind = \"sensor-nan\"\nfrom = 0.5\nbias = 1.0\n").unwrap_err();
        assert_eq!((err.key.as_str(), err.line), ("fault[0].bias", 10), "{err}");
        let err = read("kind = \"sensor-stuck\"\nfrom = 0.5\n").unwrap_err();
        assert_eq!(err.key, "fault[0].value", "{err}");
        let err = read("kind = \"sensor-nan\"\nfrom = 0.5\nuntil = 0.2\n").unwrap_err();
        assert_eq!(
            (err.key.as_str(), err.line),
            ("fault[0].until", 10),
            "{err}"
        );
        let err = read("kind = \"sensor-nan\"\nfrom = 1.5\n").unwrap_err();
        assert_eq!(err.key, "fault[0].from", "{err}");
        let err = read("kind = \"sensor-noise\"\nfrom = 0.5\nfactor = 4.0\n").unwrap_err();
        assert!(err.message.contains("entry = \"measurement\""), "{err}");
        let err =
            read("kind = \"actuator-limits\"\nfrom = 0.5\nlimits = [5.0, 1.0]\n").unwrap_err();
        assert_eq!(err.key, "fault[0].limits", "{err}");
        // A parameter the plant does not have, or cannot change during a run.
        let err = read("kind = \"parameter\"\nfrom = 0.5\nparameter = \"r9\"\nscale = 1.1\n")
            .unwrap_err();
        assert_eq!(
            (err.key.as_str(), err.line),
            ("fault[0].parameter", 10),
            "{err}"
        );
        assert!(err.message.contains("it has: r1, r2"), "{err}");
        let err =
            read("kind = \"parameter\"\nfrom = 0.5\nparameter = \"frequency\"\nscale = 1.1\n")
                .unwrap_err();
        assert!(err.message.contains("structural"), "{err}");
        let arx =
            "[plant]\nmodel = \"arx\"\na = [-0.5]\nb = [1.0]\n[controller]\nkind = \"open-loop\"\n\
                   [[fault]]\nkind = \"parameter\"\nfrom = 0.5\nparameter = \"r1\"\nscale = 1.1\n";
        let err = Scenario::from_toml(arx).unwrap_err();
        assert!(
            err.message.contains("plant `arx` has no parameter `r1`"),
            "{err}"
        );
        // A value the plant refuses.
        let err = read("kind = \"parameter\"\nfrom = 0.5\nparameter = \"inertia\"\nvalue = -1.0\n")
            .unwrap_err();
        assert_eq!(err.key, "fault[0].value", "{err}");
    }

    /// The new classes: each refused at the key it needs or gets wrong.
    #[test]
    fn the_new_classes_name_their_keys() {
        for (fault, key) in [
            ("kind = \"sensor-delay\"\nfrom = 0.5\n", "fault[0].samples"),
            (
                "kind = \"sensor-delay\"\nfrom = 0.5\nsamples = 0\n",
                "fault[0].samples",
            ),
            (
                "kind = \"sensor-delay\"\nfrom = 0.5\nsamples = 2.5\n",
                "fault[0].samples",
            ),
            (
                "kind = \"sensor-quantization\"\nfrom = 0.5\n",
                "fault[0].step",
            ),
            (
                "kind = \"sensor-quantization\"\nfrom = 0.5\nstep = -1.0\n",
                "fault[0].step",
            ),
            (
                "kind = \"actuator-rate-limit\"\nfrom = 0.5\nrate = 0.0\n",
                "fault[0].rate",
            ),
            (
                "kind = \"actuator-rate-limit\"\nfrom = 0.5\n",
                "fault[0].rate",
            ),
            (
                "kind = \"sensor-intermittent\"\nfrom = 0.5\nrate = 1.0\n",
                "fault[0].length",
            ),
            (
                "kind = \"sensor-intermittent\"\nfrom = 0.5\nlength = 0.1\n",
                "fault[0].rate",
            ),
            (
                "kind = \"sensor-intermittent\"\nfrom = 0.5\nlength = 0.1\nrate = -2.0\n",
                "fault[0].rate",
            ),
        ] {
            let err = read(fault).unwrap_err();
            assert_eq!(err.key, key, "{fault}: {err}");
        }
        for ok in [
            "kind = \"sensor-delay\"\nfrom = 0.5\nsamples = 3\n",
            "kind = \"sensor-quantization\"\nfrom = 0.5\nstep = 0.5\n",
            "kind = \"actuator-rate-limit\"\nfrom = 0.5\nrate = 100.0\n",
            "kind = \"sensor-intermittent\"\nfrom = 0.5\nlength = 0.1\nrate = 1.0\n",
        ] {
            assert!(read(ok).is_ok(), "{ok}");
        }
    }

    #[test]
    fn a_load_disconnection_needs_a_step_rk4_can_take() {
        let err = read("kind = \"load-disconnection\"\nfrom = 0.5\n").unwrap_err();
        assert!(err.message.contains("largest stable step is"), "{err}");
        assert!(err.message.contains("fault[0].kind"), "{err}");
        let small = format!(
            "{}[[fault]]\nkind = \"load-disconnection\"\nfrom = 0.5\n",
            HEAD.replace("duration = 1.0\n", "duration = 1.0\nplant_step = 1e-5\n")
        );
        assert!(Scenario::from_toml(&small).is_ok(), "{small}");
    }

    #[test]
    fn faults_act_in_their_window_and_only_there() {
        let plain = Scenario::from_toml(HEAD)
            .unwrap()
            .run()
            .unwrap()
            .result
            .trace;
        let stuck = read("kind = \"sensor-stuck\"\nfrom = 0.5\nuntil = 0.7\nvalue = 3.0\n")
            .unwrap()
            .run()
            .unwrap()
            .result
            .trace;
        for k in 0..plain.len() {
            let inside = (50..70).contains(&k);
            let m = if inside { 3.0 } else { plain.measurement[k] };
            assert_eq!(stuck.measurement[k], m, "k = {k}");
            assert_eq!(stuck.output[k], plain.output[k], "k = {k}");
        }
        let gain = read("kind = \"actuator-gain\"\nfrom = 0.5\ngain = 0.5\n")
            .unwrap()
            .run()
            .unwrap()
            .result
            .trace;
        assert_eq!(gain.input[49], plain.input[49]);
        assert_eq!(gain.input[60], 0.5 * plain.input[60]);
        assert_eq!(gain.output[50], plain.output[50]);
        assert!((gain.output[100] - plain.output[100]).abs() > 1.0);
        // A parameter step: identical before, different after, back at `until`.
        let r1 = read(
            "kind = \"parameter\"\nfrom = 0.5\nuntil = 0.6\nparameter = \"r1\"\nscale = 3.0\n",
        )
        .unwrap();
        assert_eq!(
            r1.fault_events(&super::super::plant::build_plant(&r1).unwrap().0)
                .unwrap()
                .len(),
            2
        );
        let r1 = r1.run().unwrap().result.trace;
        assert_eq!(r1.output[50], plain.output[50]);
        assert!((r1.output[60] - plain.output[60]).abs() > 0.1);
    }
}
