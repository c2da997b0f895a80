//! The plants a scenario can name, behind one enum.

use super::linear_plant::LinearPlant;
use selftune_core::ArxOrders;
use selftune_core::{Exogenous, IntegrationStep, Plant, PlantErrorKind, SteadyState};
use selftune_plants::{
    ArxPlant, DcMotor, DcMotorModel, DcMotorParameters, Dwig, DwigParameters, Fopdt, Rk4, Sensor,
    StateSpacePlant, TransferFunctionPlant, WingRock,
};

use super::{
    ArmaxSection, ArxSection, DcMotorSection, DwigSection, DwigSensor, PlantModel, PlantSection,
    Scenario, ScenarioError, WingRockSection,
};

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
    /// A continuous transfer function with a dead time.
    TransferFunction(Box<TransferFunctionPlant>),
    /// A continuous state-space model with a dead time.
    StateSpace(Box<StateSpacePlant>),
    /// The wing-rock roll dynamics, by RK4.
    WingRock(Box<Rk4<WingRock, f64, 2>>),
}

macro_rules! dispatch {
    ($self:expr, $p:ident => $e:expr) => {
        super::delegate!($self, ScenarioPlant { Dwig, Arx, Fopdt, DcMotor, TransferFunction, StateSpace, WingRock }, $p => $e)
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
    fn integration_step(&self) -> Option<f64> {
        dispatch!(self, p => p.integration_step())
    }
}

impl Exogenous for ScenarioPlant {
    fn exogenous_names(&self) -> &[&'static str] {
        dispatch!(self, p => p.exogenous_names())
    }
    fn exogenous(&self, name: &str) -> Result<f64, PlantErrorKind> {
        dispatch!(self, p => p.exogenous(name))
    }
    fn set_exogenous(&mut self, name: &str, value: f64) -> Result<(), PlantErrorKind> {
        dispatch!(self, p => p.set_exogenous(name, value))
    }
}

impl ScenarioPlant {
    /// Changes the internal step of a plant that has one (the DWIG, the DC motor).
    fn set_integration_step(&mut self, h: f64) -> Result<(), String> {
        let set = match self {
            ScenarioPlant::Dwig(p) => p.set_integration_step(h),
            ScenarioPlant::DcMotor(p) => p.set_integration_step(h),
            ScenarioPlant::WingRock(p) => p.set_integration_step(h),
            ScenarioPlant::Arx(_)
            | ScenarioPlant::Fopdt(_)
            | ScenarioPlant::TransferFunction(_)
            | ScenarioPlant::StateSpace(_) => {
                return Err("this plant is solved exactly and has no integration step".into())
            }
        };
        set.map_err(|kind| kind.to_string())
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

/// The plant, its nominal (initial) input, at its steady state (or the
/// section's `initial_state`; a linear plant without a steady state at rest).
pub(crate) fn build_plant(s: &Scenario) -> Result<(ScenarioPlant, f64), ScenarioError> {
    let (mut plant, u0, steady) = match &s.plant {
        PlantSection::Dwig(d) => with_steady_state(dwig(s, d)?),
        PlantSection::Arx(a) => with_steady_state(arx(s, a)?),
        PlantSection::Armax(a) => with_steady_state(armax(s, a)?),
        PlantSection::Fopdt(f) => (
            ScenarioPlant::Fopdt(Box::new(
                Fopdt::new(
                    f.gain,
                    f.time_constant,
                    f.dead_time,
                    s.simulation.sample_time,
                )
                .map_err(|e| plant_error(s, &e))?,
            )),
            f.initial_input,
            true,
        ),
        PlantSection::DcMotor(d) => with_steady_state(dc_motor(s, d)?),
        PlantSection::WingRock(w) => with_steady_state(wing_rock(s, w)?),
        // Started (steady state, rest or `initial_state`) by their own rule:
        // not every linear plant has a steady state.
        PlantSection::TransferFunction(_) | PlantSection::StateSpace(_) => {
            let (p, u0) = super::linear_plant::build(s)?;
            let p = match p {
                LinearPlant::TransferFunction(p) => ScenarioPlant::TransferFunction(Box::new(p)),
                LinearPlant::StateSpace(p) => ScenarioPlant::StateSpace(Box::new(p)),
            };
            (p, u0, false)
        }
    };
    if let Some(h) = s.simulation.plant_step {
        plant
            .set_integration_step(h)
            .map_err(|reason| s.error_at("simulation.plant_step", reason))?;
    }
    if steady {
        plant.initialize_steady_state(u0).map_err(|kind| {
            s.error_at(
                "plant",
                format!("no steady state at the input {u0}: {kind}"),
            )
        })?;
        set_initial_state(s, &mut plant)?;
    }
    Ok((plant, u0))
}

/// A plant to be put at its steady state after it is built.
fn with_steady_state((p, u0): (ScenarioPlant, f64)) -> (ScenarioPlant, f64, bool) {
    (p, u0, true)
}

/// Deserializes a parameter table of the plants crate from the section's keys.
fn parameter_table<T: serde::de::DeserializeOwned>(
    s: &Scenario,
    parameters: &[(&'static str, f64)],
) -> Result<T, ScenarioError> {
    let mut table = toml::Table::new();
    for &(k, v) in parameters {
        let value = if k == "pole_pairs" {
            if v.fract() != 0.0 || v < 1.0 {
                return Err(s.error_at("plant.pole_pairs", "must be a positive integer"));
            }
            toml::Value::Integer(v as i64)
        } else {
            toml::Value::Float(v)
        };
        table.insert(k.to_string(), value);
    }
    toml::Value::Table(table)
        .try_into()
        .map_err(|e: toml::de::Error| s.error_at("plant", e.message().to_string()))
}

fn dwig(s: &Scenario, d: &DwigSection) -> Result<(ScenarioPlant, f64), ScenarioError> {
    let params: DwigParameters = parameter_table(s, &d.parameters)?;
    let sensor = match d.sensor {
        Some(DwigSensor::MovingRms) => Sensor::MovingRms,
        _ => Sensor::Instantaneous,
    };
    let dwig = Dwig::new(params)
        .map_err(|e| plant_error(s, &e))?
        .with_sensor(sensor);
    Ok((
        ScenarioPlant::Dwig(Box::new(dwig)),
        params.excitation_voltage,
    ))
}

fn arx(s: &Scenario, a: &ArxSection) -> Result<(ScenarioPlant, f64), ScenarioError> {
    let orders = ArxOrders::new(a.a.len(), a.b.len(), a.nk)
        .map_err(|e| s.error_at("plant", e.to_string()))?;
    let noise = (a.noise_variance, a.noise_seed);
    linear(s, orders, [&a.a, &a.b, &[]], a.bias, noise, a.initial_input)
}

fn armax(s: &Scenario, a: &ArmaxSection) -> Result<(ScenarioPlant, f64), ScenarioError> {
    let orders = ArxOrders::armax(a.a.len(), a.b.len(), a.c.len(), a.nk)
        .map_err(|e| s.error_at("plant", e.to_string()))?;
    let noise = (a.noise_variance, a.noise_seed);
    linear(
        s,
        orders,
        [&a.a, &a.b, &a.c],
        a.bias,
        noise,
        a.initial_input,
    )
}

/// The ARX/ARMAX plant `θ = [a…, b…, c…, bias]` of `orders` (the ARX plant is
/// the `nc = 0` case), with equation noise of the given variance and seed.
fn linear(
    s: &Scenario,
    orders: ArxOrders,
    [a, b, c]: [&[f64]; 3],
    bias: Option<f64>,
    (noise_variance, noise_seed): (Option<f64>, Option<u64>),
    initial_input: f64,
) -> Result<(ScenarioPlant, f64), ScenarioError> {
    let orders = orders.with_constant(bias.is_some());
    let theta: Vec<f64> = [a, b, c].concat().into_iter().chain(bias).collect();
    let mut p =
        ArxPlant::new(orders, &theta, s.simulation.sample_time).map_err(|e| plant_error(s, &e))?;
    if let Some(variance) = noise_variance {
        // The file gives a variance; the plant takes the standard deviation.
        p = p
            .with_noise(variance.sqrt(), noise_seed.unwrap_or(s.simulation.seed))
            .map_err(|e| plant_error(s, &e))?;
    }
    Ok((ScenarioPlant::Arx(Box::new(p)), initial_input))
}

fn dc_motor(s: &Scenario, d: &DcMotorSection) -> Result<(ScenarioPlant, f64), ScenarioError> {
    let params: DcMotorParameters = parameter_table(s, &d.parameters)?;
    let h = s.simulation.plant_step.unwrap_or(1e-4);
    let p = DcMotorModel::new(params)
        .and_then(|m| m.into_plant(h))
        .map_err(|e| plant_error(s, &e))?;
    Ok((ScenarioPlant::DcMotor(Box::new(p)), d.initial_input))
}

fn wing_rock(s: &Scenario, w: &WingRockSection) -> Result<(ScenarioPlant, f64), ScenarioError> {
    let h = s.simulation.plant_step.unwrap_or(1e-3);
    let p = Rk4::new(WingRock::new(), [0.0, 0.0], h)
        .map_err(|kind| s.error_at("simulation.plant_step", kind.to_string()))?;
    Ok((ScenarioPlant::WingRock(Box::new(p)), w.initial_input))
}

/// Replaces the steady state by the section's `initial_state`, if it has one.
fn set_initial_state(s: &Scenario, plant: &mut ScenarioPlant) -> Result<(), ScenarioError> {
    const KEY: &str = "plant.initial_state";
    let wrong = |n: usize, what: &str, found: usize| {
        s.error_at(KEY, format!("needs {n} values{what}, found {found}"))
    };
    match (plant, &s.plant) {
        (
            ScenarioPlant::Dwig(d),
            PlantSection::Dwig(DwigSection {
                initial_state: Some(x0),
                ..
            }),
        ) => {
            let x: [f64; selftune_plants::N_STATES] = x0
                .as_slice()
                .try_into()
                .map_err(|_| wrong(selftune_plants::N_STATES, "", x0.len()))?;
            d.set_state(x).map_err(|e| s.error_at(KEY, e.to_string()))
        }
        (
            ScenarioPlant::DcMotor(d),
            PlantSection::DcMotor(DcMotorSection {
                initial_state: Some(x0),
                ..
            }),
        ) => {
            let x: [f64; 2] = x0
                .as_slice()
                .try_into()
                .map_err(|_| wrong(2, " [current, speed]", x0.len()))?;
            d.set_state(x).map_err(|e| s.error_at(KEY, e.to_string()))
        }
        (
            ScenarioPlant::WingRock(p),
            PlantSection::WingRock(WingRockSection {
                initial_state: Some(x0),
                ..
            }),
        ) => {
            let x: [f64; 2] = x0
                .as_slice()
                .try_into()
                .map_err(|_| wrong(2, " [theta, p]", x0.len()))?;
            p.set_state(x).map_err(|e| s.error_at(KEY, e.to_string()))
        }
        _ => Ok(()),
    }
}

/// A plant-crate error, placed at the key it names when it names one.
fn plant_error(s: &Scenario, e: &selftune_plants::Error) -> ScenarioError {
    let msg = e.to_string();
    if let selftune_plants::Error::Parameter(p) = e {
        return s.error_at(&format!("plant.{}", p.field), msg);
    }
    let keys: &[&str] = match s.plant.model() {
        PlantModel::Dwig => &super::DWIG_KEYS,
        PlantModel::DcMotor => &super::DC_MOTOR_KEYS,
        PlantModel::Arx => &["a", "b", "nk", "bias", "noise_variance"],
        PlantModel::Armax => &["a", "b", "c", "nk", "bias", "noise_variance"],
        _ => &["gain", "time_constant", "dead_time"],
    };
    let key = keys
        .iter()
        .find(|k| msg.contains(*k))
        .map_or_else(|| "plant".to_string(), |k| format!("plant.{k}"));
    s.error_at(&key, msg)
}
