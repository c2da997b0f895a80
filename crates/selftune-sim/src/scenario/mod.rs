//! Scenario files: a whole run described in TOML.
//!
//! ```toml
//! [simulation]
//! duration = 15.0          # s
//! sample_time = 0.01       # s
//! seed = 1
//! [plant]
//! model = "dwig"
//! consumer_resistance = 32.0
//! [controller]
//! kind = "open-loop"
//! value = 462.0
//! [[event]]
//! time = 5.0
//! signal = "mechanical_torque"
//! scale = 1.1
//! ```
//!
//! [`Scenario::from_toml`] reads a file in two passes: toml parses it into its
//! spanned tree, then a checked reader walks the tree, so that an unknown key,
//! a wrong type or an out-of-range value is a [`ScenarioError`] naming the
//! key's dotted path and its line. Every key, its unit and its default are
//! documented on the sections of [`Scenario`] (the repository's scenario
//! reference lists them in one table).
//!
//! The kinds are registries: each estimator kind is one file under
//! `estimator/` and each controller kind one file under `controller/`, each
//! reading its own keys and building itself; one table per family
//! (`estimator_kinds!`, `controller_kinds!`) generates the kind enums
//! ([`EstimatorKind`], [`ControllerKind`]), the sections ([`EstimatorMethod`],
//! [`ControllerLaw`]) and every dispatch between them.

/// Forwards an expression to the variant of an enum of implementations:
/// `delegate!(self, Enum { A, B }, x => x.method())`. The scenario layer's one
/// dispatch style (static, no allocation per step).
macro_rules! delegate {
    ($self:expr, $enum:ident { $($variant:ident),+ $(,)? }, $x:ident => $body:expr) => {
        match $self {
            $( $enum::$variant($x) => $body, )+
        }
    };
}
pub(crate) use delegate;

mod construct;
mod controller;
mod estimator;
mod faults;
mod linear_plant;
mod measured;
mod plant;
mod reader;
mod reference;
mod run;
mod schedule;
mod schema;
mod start;
mod supervisor_section;
mod write;
mod write_controller;
mod writer;

// the controller kinds' sections and the registry's types (one list: a new
// kind adds nothing here)
pub use controller::*;
// the estimator kinds' sections and the registry's types (one list: a new
// kind adds nothing here)
pub use estimator::*;
pub use faults::{FaultAction, FaultKindName, FaultSection, DISCONNECTED_RESISTANCE};
pub use linear_plant::{StateSpaceSection, TransferFunctionSection};
pub use measured::{signal_of, EstimatorInputs};
pub use plant::ScenarioPlant;
pub use reference::{ReferenceKind, ReferenceSection};
pub use run::{Identification, ScenarioRun, ScenarioSimulation};
pub use schedule::RK4_STEP_MARGIN;
pub use supervisor_section::SupervisorSection;

pub use reader::{Choice, ScenarioError};
pub use schema::{
    ArmaxSection, ArxSection, ControllerSection, DcMotorSection, DwigSection, DwigSensor,
    EventSection, FopdtSection, IdentificationSection, MetricsSection, NoiseEntryKind,
    NoiseSection, PlantModel, PlantSection, PrbsSection, SimulationSection, WingRockSection,
};

use crate::budget::check_size;
use reader::{LineMap, Lines, TableReader};
use toml::de::DeTable;

/// The keys of the DWIG reference machine's table a `[plant]` section may set
/// (the fields of [`selftune_plants::DwigParameters`]): the structural
/// `frequency` and `pole_pairs`, the plants crate's
/// [`CHANGEABLE_PARAMETERS`](selftune_plants::dwig::CHANGEABLE_PARAMETERS),
/// and the input `excitation_voltage`.
pub const DWIG_KEYS: [&str; 16] = dwig_keys();

const fn dwig_keys() -> [&'static str; 16] {
    use selftune_plants::dwig::CHANGEABLE_PARAMETERS as CHANGEABLE;
    let mut keys = [""; 16];
    keys[0] = "frequency";
    keys[1] = "pole_pairs";
    let mut i = 0;
    while i < CHANGEABLE.len() {
        keys[2 + i] = CHANGEABLE[i];
        i += 1;
    }
    keys[2 + CHANGEABLE.len()] = "excitation_voltage";
    keys
}

/// The keys of a DC motor's parameters a `[plant]` section may set (the
/// fields of [`selftune_plants::DcMotorParameters`]).
pub const DC_MOTOR_KEYS: [&str; 6] = [
    "resistance",
    "inductance",
    "motor_constant",
    "inertia",
    "friction",
    "load_torque",
];

/// A whole run: the plant, the law, the schedule and what to measure.
///
/// Read from a file by [`Scenario::from_toml`], written by
/// [`Scenario::to_toml`], built in Rust by [`Scenario::new`] (the module
/// `construct.rs` explains how).
#[derive(Debug, Clone)]
pub struct Scenario {
    /// `[simulation]`.
    pub simulation: SimulationSection,
    /// `[plant]`.
    pub plant: PlantSection,
    /// `[controller]`.
    pub controller: ControllerSection,
    /// `[reference]`: a reference signal (in place of `controller.reference`).
    pub reference: Option<ReferenceSection>,
    /// `[estimator]` (required by the adaptive controllers).
    pub estimator: Option<EstimatorSection>,
    /// `[noise]`.
    pub noise: Option<NoiseSection>,
    /// `[prbs]`.
    pub prbs: Option<PrbsSection>,
    /// `[identification]`.
    pub identification: Option<IdentificationSection>,
    /// `[metrics]`.
    pub metrics: MetricsSection,
    /// `[[event]]`, in file order.
    pub events: Vec<EventSection>,
    /// `[[fault]]`, in file order.
    pub faults: Vec<FaultSection>,
    /// `[supervisor]`.
    pub supervisor: Option<SupervisorSection>,
    /// `[estimator]`'s `inputs` with several names: the manipulated input
    /// and the measured disturbances, with their orders (`None` for one input).
    pub estimator_inputs: Option<EstimatorInputs>,
    lines: LineMap,
}

fn required<T>(v: Option<T>, t: &TableReader<'_, '_>, key: &str) -> Result<T, ScenarioError> {
    v.ok_or_else(|| t.error_here(key, "is required"))
}

impl Scenario {
    /// Reads a scenario from TOML text.
    ///
    /// # Errors
    ///
    /// A [`ScenarioError`] naming the key and its line: a TOML syntax error, an
    /// unknown key or section, a wrong type, a value out of range, or a
    /// missing required key (`plant.model`, `controller.kind`).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_sim::scenario::Scenario;
    ///
    /// let s = Scenario::from_toml("[plant]\nmodel = \"dwig\"\n[controller]\nkind = \"open-loop\"\n")?;
    /// assert_eq!(s.simulation.sample_time, 0.01);
    ///
    /// let err = Scenario::from_toml("[simulation]\nduraton = 3.0\n").unwrap_err();
    /// assert_eq!(err.line, 2);
    /// assert_eq!(err.key, "simulation.duraton");
    /// let err = Scenario::from_toml("[simulation]\n\nsample_time = -1\n").unwrap_err();
    /// assert_eq!(err.to_string(), "line 3: `simulation.sample_time`: -1 is out of range: must be positive");
    /// # Ok::<(), selftune_sim::scenario::ScenarioError>(())
    /// ```
    pub fn from_toml(src: &str) -> Result<Self, ScenarioError> {
        let lines = Lines::new(src);
        let doc = DeTable::parse(src).map_err(|e| ScenarioError {
            line: e.span().map_or(0, |s| lines.line(s.start)),
            key: String::new(),
            message: e
                .message()
                .lines()
                .next()
                .unwrap_or("invalid TOML")
                .to_string(),
        })?;
        let mut seen = LineMap::new();
        let mut root = TableReader::new(&lines, "", doc.get_ref(), doc.span(), &mut seen);
        let simulation = match root.table("simulation")? {
            Some(t) => read_simulation(t)?,
            None => SimulationSection::default(),
        };
        let plant = read_plant(required_table(&mut root, "plant")?)?;
        let controller = read_controller(required_table(&mut root, "controller")?)?;
        let reference = root
            .table("reference")?
            .map(reference::read_reference)
            .transpose()?;
        let (estimator, estimator_inputs) = match root.table("estimator")?.map(read_estimator) {
            Some(r) => {
                let (e, inputs) = r?;
                (Some(e), inputs)
            }
            None => (None, None),
        };
        let noise = root.table("noise")?.map(read_noise).transpose()?;
        let prbs = root.table("prbs")?.map(read_prbs).transpose()?;
        let identification = root
            .table("identification")?
            .map(read_identification)
            .transpose()?;
        let metrics = match root.table("metrics")? {
            Some(t) => read_metrics(t)?,
            None => MetricsSection::default(),
        };
        let supervisor = root
            .table("supervisor")?
            .map(supervisor_section::read_supervisor)
            .transpose()?;
        let events = read_events(&mut root)?;
        let faults = read_faults(&mut root, noise.as_ref(), simulation.seed)?;
        root.finish()?;
        let s = Scenario {
            simulation,
            plant,
            controller,
            reference,
            estimator,
            noise,
            prbs,
            identification,
            metrics,
            events,
            faults,
            supervisor,
            estimator_inputs,
            lines: seen,
        };
        s.check_consistency()?;
        schedule::check_schedule(&s)?;
        s.check_faults()?;
        Ok(s)
    }

    /// The line of a key (dotted path such as `controller.control_penalty`) in
    /// the file it was read from; 0 if unknown.
    pub fn line_of(&self, key: &str) -> usize {
        self.lines.get(key).copied().unwrap_or(0)
    }

    /// An error at a key of this scenario, with its line.
    pub fn error_at(&self, key: &str, message: impl Into<String>) -> ScenarioError {
        ScenarioError {
            line: self.line_of(key),
            key: key.to_string(),
            message: message.into(),
        }
    }

    /// Several inputs: a self-tuning regulator's law, and on the DWIG
    /// measured signals the plant has (other plants are checked when built).
    fn check_estimator_inputs(&self) -> Result<(), ScenarioError> {
        let Some(inputs) = &self.estimator_inputs else {
            return Ok(());
        };
        if self.controller.regulator().is_none() {
            return Err(self.error_at(
                "estimator.inputs",
                format!(
                    "measured inputs need a self-tuning regulator ({}), not `{}`",
                    ControllerKind::regulators().join(", "),
                    self.controller.kind()
                ),
            ));
        }
        if self.plant.model() == PlantModel::Dwig {
            let known = selftune_plants::dwig::EXOGENOUS_NAMES;
            for (name, signal) in inputs.names[1..].iter().zip(inputs.signals()) {
                if !known.contains(&signal) {
                    return Err(self.error_at(
                        "estimator.inputs",
                        format!(
                            "the plant has no signal `{name}` (it has: {}; `torque` and `load` stand for the first two)",
                            known.join(", ")
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Checks the relations between sections (the controller needs an
    /// estimator, a ramp's end after its start, ...).
    ///
    /// # Errors
    ///
    /// A [`ScenarioError`] naming the key.
    pub fn check_consistency(&self) -> Result<(), ScenarioError> {
        let kind = self.controller.kind();
        if self.reference.is_some() && self.controller.reference.is_some() {
            return Err(self.error_at(
                "controller.reference",
                "a file with a [reference] section sets the level there (`reference.offset`): \
                 `controller.reference` and [reference] cannot both be given",
            ));
        }
        if kind.is_adaptive() && self.estimator.is_none() {
            return Err(self.error_at(
                "controller.kind",
                format!("`{kind}` needs an [estimator] section"),
            ));
        }
        if self.supervisor.is_some() && !kind.has_regulator() {
            let listed = ControllerKind::regulators_listed();
            return Err(self.error_at(
                "supervisor",
                format!("`{kind}` is not adaptive: a supervisor needs {listed}"),
            ));
        }
        self.check_estimator_inputs()?;
        self.controller.law.check(self)?;
        if self.simulation.sample_time > self.simulation.duration {
            return Err(self.error_at(
                "simulation.sample_time",
                "must not exceed `simulation.duration`",
            ));
        }
        self.check_sizes()?;
        self.check_times()?;
        // a PRBS hold is a whole number of samples (checked here, converted
        // by the same code when the run is built)
        self.prbs_spec()?;
        if let Some(id) = &self.identification {
            self.identification_prbs(id)?;
        }
        if let Some(e) = &self.estimator {
            if let Some(theta0) = &e.theta0 {
                let n = match self.controller.law.n_parameters() {
                    Some(n) => n,
                    // θ = [a…, b… of every input, c… (ELS/RML), bias]
                    None => controller::orders(self, e)?.n_parameters(),
                };
                if theta0.len() != n {
                    return Err(self.error_at(
                        "estimator.theta0",
                        format!(
                            "has {} elements, the model has {n} parameters",
                            theta0.len()
                        ),
                    ));
                }
            }
        }
        for (i, e) in self.events.iter().enumerate() {
            let key = |k: &str| format!("event[{i}].{k}");
            if let Some(end) = e.end {
                if end <= e.time {
                    return Err(self.error_at(&key("end"), "a ramp must end after its `time`"));
                }
            }
        }
        Ok(())
    }
}

impl Scenario {
    /// Refuses a size above [`SIZE_LIMIT`](crate::budget::SIZE_LIMIT) before
    /// anything is allocated: the samples of the run and of the identification
    /// pre-run, and the DWIG's moving-RMS window (one supply cycle in half
    /// internal steps).
    fn check_sizes(&self) -> Result<(), ScenarioError> {
        let sim = &self.simulation;
        let samples = |duration: f64| (duration / sim.sample_time + 1e-9).floor() + 1.0;
        check_size(
            "the run's samples (duration / sample_time + 1)",
            samples(sim.duration),
        )
        .map_err(|e| self.error_at("simulation.duration", e))?;
        if let Some(id) = &self.identification {
            check_size(
                "the identification's samples (duration / sample_time + 1)",
                samples(id.duration),
            )
            .map_err(|e| self.error_at("identification.duration", e))?;
        }
        if let (PlantSection::Dwig(_), Some(h)) = (&self.plant, sim.plant_step) {
            let frequency = self
                .plant
                .parameter("frequency")
                .unwrap_or(selftune_plants::DwigParameters::default().frequency);
            if frequency > 0.0 {
                check_size(
                    "the moving-RMS window's entries (2 / (frequency · plant_step))",
                    2.0 / (frequency * h),
                )
                .map_err(|e| self.error_at("simulation.plant_step", e))?;
            }
        }
        Ok(())
    }

    /// Refuses an event or a `[metrics] from` at or after the end of the run
    /// (it would change or measure nothing).
    fn check_times(&self) -> Result<(), ScenarioError> {
        let end = self.simulation.duration;
        let after = |what: &str, t: f64| {
            format!(
                "{what} {t} s is at or after the end of the run (`simulation.duration` = {end} s)"
            )
        };
        if let Some(from) = self.metrics.from {
            if from >= end {
                return Err(self.error_at("metrics.from", after("the start", from)));
            }
        }
        for (i, e) in self.events.iter().enumerate() {
            if e.time >= end {
                return Err(self.error_at(&format!("event[{i}].time"), after("the time", e.time)));
            }
        }
        Ok(())
    }
}

fn read_simulation(mut t: TableReader<'_, '_>) -> Result<SimulationSection, ScenarioError> {
    let d = SimulationSection::default();
    let s = SimulationSection {
        duration: t.positive("duration")?.unwrap_or(d.duration),
        sample_time: t.positive("sample_time")?.unwrap_or(d.sample_time),
        plant_step: t.positive("plant_step")?,
        seed: t.u64("seed")?.unwrap_or(d.seed),
        divergence_bound: t.positive("divergence_bound")?,
        input_readback: t.bool("input_readback")?.unwrap_or(d.input_readback),
    };
    t.finish()?;
    Ok(s)
}

/// The keys of `keys` the table sets, in the order of `keys`.
fn parameters(
    t: &mut TableReader<'_, '_>,
    keys: &[&'static str],
) -> Result<Vec<(&'static str, f64)>, ScenarioError> {
    let mut out = Vec::new();
    for &key in keys {
        if let Some(v) = t.f64(key)? {
            out.push((key, v));
        }
    }
    Ok(out)
}

fn read_plant(mut t: TableReader<'_, '_>) -> Result<PlantSection, ScenarioError> {
    let model = required(t.choice::<PlantModel>("model")?, &t, "model")?;
    let section = match model {
        PlantModel::Dwig => PlantSection::Dwig(DwigSection {
            sensor: t.choice("sensor")?,
            initial_state: t.f64_array("initial_state")?,
            parameters: parameters(&mut t, &DWIG_KEYS)?,
        }),
        PlantModel::Arx => {
            if t.line_if_present("c").is_some() {
                return Err(t.error_at_key(
                    "c",
                    "the ARX bias constant is now called `bias` (`c` is kept for the noise polynomial C)",
                ));
            }
            PlantSection::Arx(ArxSection {
                a: required(t.f64_array("a")?, &t, "a")?,
                b: required(t.f64_array("b")?, &t, "b")?,
                nk: t.usize_in("nk", 1, 1024)?.unwrap_or(1),
                bias: t.f64("bias")?,
                noise_variance: t.non_negative("noise_variance")?,
                noise_seed: t.u64("noise_seed")?,
                initial_input: t.f64("initial_input")?.unwrap_or(0.0),
            })
        }
        PlantModel::Armax => PlantSection::Armax(ArmaxSection {
            a: required(t.f64_array("a")?, &t, "a")?,
            b: required(t.f64_array("b")?, &t, "b")?,
            c: {
                let c = required(t.f64_array("c")?, &t, "c")?;
                if c.is_empty() || c.len() > selftune_core::ArxOrders::MAX_NC {
                    return Err(t.error_at_key(
                        "c",
                        format!(
                            "must have 1 to {} coefficients [c1, …] (without the leading 1)",
                            selftune_core::ArxOrders::MAX_NC
                        ),
                    ));
                }
                c
            },
            nk: t.usize_in("nk", 1, 1024)?.unwrap_or(1),
            bias: t.f64("bias")?,
            noise_variance: t.non_negative("noise_variance")?,
            noise_seed: t.u64("noise_seed")?,
            initial_input: t.f64("initial_input")?.unwrap_or(0.0),
        }),
        PlantModel::Fopdt => {
            let d = FopdtSection::default();
            PlantSection::Fopdt(FopdtSection {
                gain: t.f64("gain")?.unwrap_or(d.gain),
                time_constant: t.f64("time_constant")?.unwrap_or(d.time_constant),
                dead_time: t.f64("dead_time")?.unwrap_or(d.dead_time),
                initial_input: t.f64("initial_input")?.unwrap_or(d.initial_input),
            })
        }
        PlantModel::TransferFunction => linear_plant::read_transfer_function(&mut t)?,
        PlantModel::StateSpace => linear_plant::read_state_space(&mut t)?,
        PlantModel::DcMotor => PlantSection::DcMotor(DcMotorSection {
            initial_state: t.f64_array("initial_state")?,
            initial_input: t.f64("initial_input")?.unwrap_or(0.0),
            parameters: parameters(&mut t, &DC_MOTOR_KEYS)?,
        }),
        PlantModel::WingRock => PlantSection::WingRock(WingRockSection {
            initial_state: t.f64_array("initial_state")?,
            initial_input: t.f64("initial_input")?.unwrap_or(0.0),
        }),
    };
    t.finish()?;
    Ok(section)
}

/// A section the file must have (`[plant]`, `[controller]`).
fn required_table<'r, 'a, 'b>(
    root: &'r mut TableReader<'a, 'b>,
    name: &'static str,
) -> Result<TableReader<'r, 'b>, ScenarioError> {
    root.table(name)?
        .ok_or_else(|| ScenarioError::new(name, format!("the [{name}] section is required")))
}

/// The `[[event]]` tables, in file order.
fn read_events(root: &mut TableReader<'_, '_>) -> Result<Vec<EventSection>, ScenarioError> {
    let tables = root.array_of_tables("event")?;
    let mut events = Vec::with_capacity(tables.len());
    for (i, (table, span)) in tables.into_iter().enumerate() {
        let (lines, seen) = root.parts();
        let t = TableReader::new(lines, format!("event[{i}]"), table, span, seen);
        events.push(read_event(t)?);
    }
    Ok(events)
}

/// The `[[fault]]` tables, in file order, each with its own noise seed.
fn read_faults(
    root: &mut TableReader<'_, '_>,
    noise: Option<&NoiseSection>,
    seed: u64,
) -> Result<Vec<FaultSection>, ScenarioError> {
    let tables = root.array_of_tables("fault")?;
    let mut faults = Vec::with_capacity(tables.len());
    for (i, (table, span)) in tables.into_iter().enumerate() {
        let (lines, seen) = root.parts();
        let t = TableReader::new(lines, format!("fault[{i}]"), table, span, seen);
        faults.push(faults::read_fault(t, noise, faults::fault_seed(seed, i))?);
    }
    Ok(faults)
}

/// The largest model order (`na`, `nb`, `nk`) of an `[estimator]` section and
/// of `selftune identify`: one limit everywhere.
pub const MAX_ORDER: usize = 32;

fn read_noise(mut t: TableReader<'_, '_>) -> Result<NoiseSection, ScenarioError> {
    let d = NoiseSection::default();
    let n = NoiseSection {
        variance: t.non_negative("variance")?.unwrap_or(d.variance),
        entry: t.choice("entry")?.unwrap_or(d.entry),
        seed: t.u64("seed")?,
    };
    t.finish()?;
    Ok(n)
}

fn read_prbs(mut t: TableReader<'_, '_>) -> Result<PrbsSection, ScenarioError> {
    let d = PrbsSection::default();
    let p = PrbsSection {
        amplitude: t.non_negative("amplitude")?.unwrap_or(d.amplitude),
        hold: t.positive("hold")?.unwrap_or(d.hold),
        order: t.usize_in("order", 2, 20)?.map_or(d.order, |o| o as u32),
        start: t.non_negative("start")?.unwrap_or(d.start),
        end: t.positive("end")?,
        seed: t.u64("seed")?,
    };
    if p.end.is_some_and(|e| e <= p.start) {
        return Err(t.error_here("end", "must be after `start`"));
    }
    t.finish()?;
    Ok(p)
}

fn read_identification(mut t: TableReader<'_, '_>) -> Result<IdentificationSection, ScenarioError> {
    let d = IdentificationSection::default();
    let s = IdentificationSection {
        duration: t.positive("duration")?.unwrap_or(d.duration),
        amplitude: t.non_negative("amplitude")?.unwrap_or(d.amplitude),
        hold: t.positive("hold")?.unwrap_or(d.hold),
        order: t.usize_in("order", 2, 20)?.map_or(d.order, |o| o as u32),
        p0_scale: t.positive("p0_scale")?.unwrap_or(d.p0_scale),
        p0: t.positive("p0")?,
        noise: t.bool("noise")?.unwrap_or(d.noise),
        disturbance_amplitude: t.positive("disturbance_amplitude")?,
        disturbance_p0: t.positive("disturbance_p0")?.unwrap_or(d.disturbance_p0),
    };
    t.finish()?;
    Ok(s)
}

fn read_metrics(mut t: TableReader<'_, '_>) -> Result<MetricsSection, ScenarioError> {
    let d = MetricsSection::default();
    let m = MetricsSection {
        from: t.non_negative("from")?,
        band: t.positive("band")?.unwrap_or(d.band),
        band_fraction: t.positive("band_fraction")?.unwrap_or(d.band_fraction),
        open_loop_deviation: t.f64_where(
            "open_loop_deviation",
            |v| v != 0.0,
            "must not be zero",
        )?,
        steady_window: t.positive("steady_window")?.unwrap_or(d.steady_window),
    };
    t.finish()?;
    Ok(m)
}

fn read_event(mut t: TableReader<'_, '_>) -> Result<EventSection, ScenarioError> {
    let time = required(t.non_negative("time")?, &t, "time")?;
    let signal = required(t.string("signal")?, &t, "signal")?;
    let value = t.f64("value")?;
    let scale = t.f64("scale")?;
    let end = t.positive("end")?;
    match (value, scale) {
        (Some(_), Some(_)) => {
            return Err(t.error_here("scale", "give either `value` or `scale`, not both"))
        }
        (None, None) => return Err(t.error_here("value", "an event needs `value` or `scale`")),
        _ => {}
    }
    let line = t.line();
    t.finish()?;
    Ok(EventSection {
        time,
        signal,
        value,
        scale,
        end,
        line,
    })
}

use controller::read_controller;
use estimator::read_estimator;

#[cfg(test)]
mod tests;
