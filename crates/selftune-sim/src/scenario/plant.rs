//! The plants a scenario can name, behind one enum.

use selftune_core::ArxOrders;
use selftune_core::{Plant, PlantErrorKind, SteadyState};
use selftune_plants::{
    ArxPlant, DcMotor, DcMotorModel, DcMotorParameters, Dwig, DwigParameters, Fopdt, Sensor,
};

use super::{Scenario, ScenarioError};

/// The plant a scenario builds (enum dispatch: no virtual call per step).
#[derive(Debug, Clone)]
#[non_exhaustive]
pub enum ScenarioPlant {
    /// The DWIG reference plant.
    Dwig(Box<Dwig>),
    /// A discrete ARX plant with known θ.
    Arx(Box<ArxPlant>),
    /// A first-order-plus-dead-time plant.
    Fopdt(Box<Fopdt>),
    /// A DC motor.
    DcMotor(Box<DcMotor>),
}

macro_rules! dispatch {
    ($self:expr, $p:ident => $e:expr) => {
        match $self {
            ScenarioPlant::Dwig($p) => $e,
            ScenarioPlant::Arx($p) => $e,
            ScenarioPlant::Fopdt($p) => $e,
            ScenarioPlant::DcMotor($p) => $e,
        }
    };
}

// The DC motor's error already is `PlantErrorKind`: its `into` is the identity.
#[allow(clippy::useless_conversion)]
impl Plant for ScenarioPlant {
    type Error = PlantErrorKind;
    fn step(&mut self, u: f64, dt: f64) -> Result<(), PlantErrorKind> {
        dispatch!(self, p => p.step(u, dt).map_err(Into::into))
    }
    fn output(&self) -> f64 {
        dispatch!(self, p => p.output())
    }
    fn outputs(&self, out: &mut [f64]) {
        dispatch!(self, p => p.outputs(out))
    }
    fn output_names(&self) -> &[&'static str] {
        dispatch!(self, p => p.output_names())
    }
    fn controlled_output(&self) -> usize {
        dispatch!(self, p => p.controlled_output())
    }
    fn input_name(&self) -> &'static str {
        dispatch!(self, p => p.input_name())
    }
    fn exogenous_names(&self) -> &[&'static str] {
        dispatch!(self, p => p.exogenous_names())
    }
    fn exogenous(&self, name: &str) -> Result<f64, PlantErrorKind> {
        dispatch!(self, p => p.exogenous(name))
    }
    fn set_exogenous(&mut self, name: &str, value: f64) -> Result<(), PlantErrorKind> {
        dispatch!(self, p => p.set_exogenous(name, value))
    }
    fn integration_step(&self) -> Option<f64> {
        dispatch!(self, p => p.integration_step())
    }
    fn set_integration_step(&mut self, h: f64) -> Result<(), PlantErrorKind> {
        dispatch!(self, p => p.set_integration_step(h))
    }
}

#[allow(clippy::useless_conversion)]
impl SteadyState for ScenarioPlant {
    fn initialize_steady_state(&mut self, u: f64) -> Result<(), PlantErrorKind> {
        dispatch!(self, p => p.initialize_steady_state(u).map_err(Into::into))
    }
    fn steady_input(&self, y: f64) -> Result<f64, PlantErrorKind> {
        dispatch!(self, p => p.steady_input(y).map_err(Into::into))
    }
}

/// The plant, its nominal (initial) input.
pub(crate) fn build_plant(s: &Scenario) -> Result<(ScenarioPlant, f64), ScenarioError> {
    let section = &s.plant;
    let (mut plant, u0) = match section.model.as_str() {
        "dwig" => {
            let mut table = toml::Table::new();
            for (k, v) in &section.parameters {
                let value = if k == "pole_pairs" {
                    if v.fract() != 0.0 || *v < 1.0 {
                        return Err(s.error_at("plant.pole_pairs", "must be a positive integer"));
                    }
                    toml::Value::Integer(*v as i64)
                } else {
                    toml::Value::Float(*v)
                };
                table.insert(k.clone(), value);
            }
            let params: DwigParameters = toml::Value::Table(table)
                .try_into()
                .map_err(|e: toml::de::Error| s.error_at("plant", e.message().to_string()))?;
            let dwig = Dwig::new(params).map_err(|e| plant_error(s, &e))?;
            let sensor = match section.sensor.as_deref() {
                Some("moving-rms") => Sensor::MovingRms,
                _ => Sensor::Instantaneous,
            };
            let dwig = dwig.with_sensor(sensor);
            (
                ScenarioPlant::Dwig(Box::new(dwig)),
                params.excitation_voltage,
            )
        }
        "arx" => {
            let a = section
                .array("a")
                .ok_or_else(|| s.error_at("plant", "an ARX plant needs `a`"))?;
            let b = section
                .array("b")
                .ok_or_else(|| s.error_at("plant", "an ARX plant needs `b`"))?;
            let nk = section.parameter("nk").unwrap_or(1.0);
            if nk.fract() != 0.0 || nk < 1.0 {
                return Err(s.error_at("plant.nk", "must be a positive integer"));
            }
            let c = section.parameter("c");
            let orders = ArxOrders::new(a.len(), b.len(), nk as usize)
                .map_err(|e| s.error_at("plant", e.to_string()))?
                .with_constant(c.is_some());
            let mut theta = a.to_vec();
            theta.extend_from_slice(b);
            theta.extend(c);
            let mut p = ArxPlant::new(orders, &theta, s.simulation.sample_time)
                .map_err(|e| plant_error(s, &e))?;
            if let Some(var) = section.parameter("noise_variance") {
                if var < 0.0 {
                    return Err(s.error_at("plant.noise_variance", "must be non-negative"));
                }
                let seed = section
                    .parameter("noise_seed")
                    .unwrap_or(s.simulation.seed as f64);
                p = p
                    .with_noise(var.sqrt(), seed.max(0.0) as u64)
                    .map_err(|e| plant_error(s, &e))?;
            }
            (
                ScenarioPlant::Arx(Box::new(p)),
                section.parameter("initial_input").unwrap_or(0.0),
            )
        }
        "fopdt" => {
            let p = Fopdt::new(
                section.parameter("gain").unwrap_or(1.0),
                section.parameter("time_constant").unwrap_or(1.0),
                section.parameter("dead_time").unwrap_or(0.0),
                s.simulation.sample_time,
            )
            .map_err(|e| plant_error(s, &e))?;
            (
                ScenarioPlant::Fopdt(Box::new(p)),
                section.parameter("initial_input").unwrap_or(0.0),
            )
        }
        "dc-motor" => {
            let mut table = toml::Table::new();
            for (k, v) in section
                .parameters
                .iter()
                .filter(|(k, _)| k != "initial_input")
            {
                table.insert(k.clone(), toml::Value::Float(*v));
            }
            let params: DcMotorParameters = toml::Value::Table(table)
                .try_into()
                .map_err(|e: toml::de::Error| s.error_at("plant", e.message().to_string()))?;
            let h = s.simulation.plant_step.unwrap_or(1e-4);
            let p = DcMotorModel::new(params)
                .and_then(|m| m.into_plant(h))
                .map_err(|e| plant_error(s, &e))?;
            (
                ScenarioPlant::DcMotor(Box::new(p)),
                section.parameter("initial_input").unwrap_or(0.0),
            )
        }
        other => {
            return Err(s.error_at(
                "plant.model",
                format!("the plant model \"{other}\" is not available in this build"),
            ))
        }
    };
    if let Some(h) = s.simulation.plant_step {
        plant
            .set_integration_step(h)
            .map_err(|kind| s.error_at("simulation.plant_step", kind.to_string()))?;
    }
    plant.initialize_steady_state(u0).map_err(|kind| {
        s.error_at(
            "plant",
            format!("no steady state at the input {u0}: {kind}"),
        )
    })?;
    if let Some(x0) = &section.initial_state {
        match &mut plant {
            ScenarioPlant::Dwig(d) => {
                let x: [f64; selftune_plants::N_STATES] = x0.as_slice().try_into().map_err(|_| {
                    s.error_at(
                        "plant.initial_state",
                        format!("needs {} values, found {}", selftune_plants::N_STATES, x0.len()),
                    )
                })?;
                d.set_state(x).map_err(|e| s.error_at("plant.initial_state", e.to_string()))?;
            }
            ScenarioPlant::DcMotor(d) => {
                let x: [f64; 2] = x0.as_slice().try_into().map_err(|_| {
                    s.error_at("plant.initial_state", format!("needs 2 values [current, speed], found {}", x0.len()))
                })?;
                d.set_state(x).map_err(|e| s.error_at("plant.initial_state", e.to_string()))?;
            }
            _ => {
                return Err(s.error_at(
                    "plant.initial_state",
                    format!("the plant model \"{}\" takes no initial state: it starts at the steady state of `initial_input`", section.model),
                ))
            }
        }
    }
    Ok((plant, u0))
}

/// A plant-crate error, placed at the key it names when it names one.
fn plant_error(s: &Scenario, e: &selftune_plants::Error) -> ScenarioError {
    let msg = e.to_string();
    if let selftune_plants::Error::Parameter(p) = e {
        return s.error_at(&format!("plant.{}", p.field), msg);
    }
    let key = super::plant_keys(&s.plant.model)
        .unwrap_or(&[])
        .iter()
        .find(|k| msg.contains(*k))
        .map_or_else(|| "plant".to_string(), |k| format!("plant.{k}"));
    s.error_at(&key, msg)
}
