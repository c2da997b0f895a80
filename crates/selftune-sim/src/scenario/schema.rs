//! The scenario file's sections as plain data (every field public, so a
//! program can read a file and change a field before running it).
//!
//! A section whose keys depend on a `kind` (or the plant's `model`) is an enum
//! with one struct per kind: a key of another kind is an unknown key. Values
//! spelled as one of a few strings are [`Choice`](super::Choice) enums.
//! Each field's documentation names its key, its unit and its default; the
//! estimator defaults are [`selftune_rls::defaults`].

use super::reader::choice;
use super::{ControllerKind, ControllerLaw, OpenLoopSection, RegulatorSection};

/// `[simulation]`.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationSection {
    /// `duration`, s (15).
    pub duration: f64,
    /// `sample_time`, s (0.01); in an open-loop run the recording interval.
    pub sample_time: f64,
    /// `plant_step`, s: the plant's internal step (the plant's default).
    pub plant_step: Option<f64>,
    /// `seed` (1): seeds the noise, the PRBS and the identification run.
    pub seed: u64,
    /// `divergence_bound`: the run ends "diverged" when `|y|` exceeds it (none).
    pub divergence_bound: Option<f64>,
    /// `input_readback` (`false`): the plant's input is measured, so the
    /// controller is told the input after the actuator faults (limit-type
    /// differences only: [`Simulation::input_readback`](crate::Simulation::input_readback)).
    /// Off by default: most plants have no measured input, and a scenario
    /// written before the key runs as it did.
    pub input_readback: bool,
}

impl Default for SimulationSection {
    fn default() -> Self {
        Self {
            duration: 15.0,
            sample_time: 0.01,
            plant_step: None,
            seed: 1,
            divergence_bound: None,
            input_readback: false,
        }
    }
}

choice! {
    /// `plant.model`.
    pub enum PlantModel {
        /// `"dwig"`: the DWIG reference plant.
        Dwig = "dwig",
        /// `"arx"`: a discrete ARX plant with known θ.
        Arx = "arx",
        /// `"armax"`: a discrete ARMAX plant with known θ (noise coloured by `C`).
        Armax = "armax",
        /// `"fopdt"`: first order plus dead time.
        Fopdt = "fopdt",
        /// `"dc-motor"`: a DC motor.
        DcMotor = "dc-motor",
        /// `"transfer-function"`: a continuous transfer function with a dead time.
        TransferFunction = "transfer-function",
        /// `"state-space"`: a continuous state-space model with a dead time.
        StateSpace = "state-space",
        /// `"wing-rock"`: the wing-rock roll dynamics (MRAC's benchmark).
        WingRock = "wing-rock",
    }
}

choice! {
    /// `plant.sensor` (DWIG).
    pub enum DwigSensor {
        /// `"instantaneous"`: the amplitude of the instantaneous phase voltage.
        Instantaneous = "instantaneous",
        /// `"moving-rms"`: the RMS over one electrical cycle.
        MovingRms = "moving-rms",
    }
}

/// `[plant]`: one section per `model`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum PlantSection {
    /// `model = "dwig"`.
    Dwig(DwigSection),
    /// `model = "arx"`.
    Arx(ArxSection),
    /// `model = "armax"`.
    Armax(ArmaxSection),
    /// `model = "fopdt"`.
    Fopdt(FopdtSection),
    /// `model = "dc-motor"`.
    DcMotor(DcMotorSection),
    /// `model = "transfer-function"`.
    TransferFunction(super::TransferFunctionSection),
    /// `model = "state-space"`.
    StateSpace(super::StateSpaceSection),
    /// `model = "wing-rock"`.
    WingRock(WingRockSection),
}

impl PlantSection {
    /// The model.
    pub fn model(&self) -> PlantModel {
        match self {
            Self::Dwig(_) => PlantModel::Dwig,
            Self::Arx(_) => PlantModel::Arx,
            Self::Armax(_) => PlantModel::Armax,
            Self::Fopdt(_) => PlantModel::Fopdt,
            Self::DcMotor(_) => PlantModel::DcMotor,
            Self::TransferFunction(_) => PlantModel::TransferFunction,
            Self::StateSpace(_) => PlantModel::StateSpace,
            Self::WingRock(_) => PlantModel::WingRock,
        }
    }

    /// A numeric parameter of a DWIG or a DC motor by key (`None` for the
    /// other models and for a key the file leaves at its default).
    pub fn parameter(&self, key: &str) -> Option<f64> {
        let list = match self {
            Self::Dwig(d) => &d.parameters,
            Self::DcMotor(d) => &d.parameters,
            _ => return None,
        };
        list.iter().find(|(k, _)| *k == key).map(|(_, v)| *v)
    }
}

/// `[plant]` with `model = "dwig"`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DwigSection {
    /// `sensor` (`"instantaneous"`).
    pub sensor: Option<DwigSensor>,
    /// The keys of the reference machine's table the file sets, in file
    /// order (the others keep the reference machine's values).
    pub parameters: Vec<(&'static str, f64)>,
    /// `initial_state`: the 7 states at t = 0 instead of the steady state.
    pub initial_state: Option<Vec<f64>>,
}

/// `[plant]` with `model = "arx"` (`Default`: the reader's defaults, `a`
/// and `b` empty — they are required).
#[derive(Debug, Clone, PartialEq)]
pub struct ArxSection {
    /// `a = [a1, …]` (required).
    pub a: Vec<f64>,
    /// `b = [b0, …]` (required).
    pub b: Vec<f64>,
    /// `nk` (1): the input delay in samples.
    pub nk: usize,
    /// `bias`: the constant term of the equation (none).
    pub bias: Option<f64>,
    /// `noise_variance`: the variance σ² of the equation noise `e` (none).
    pub noise_variance: Option<f64>,
    /// `noise_seed` (default `simulation.seed`).
    pub noise_seed: Option<u64>,
    /// `initial_input` (0).
    pub initial_input: f64,
}

/// `[plant]` with `model = "armax"`: the ARX plant's keys and the noise
/// polynomial `c`, `A y = B u_{t−nk} + bias + C e` (`Default`: the
/// reader's defaults, `a`, `b` and `c` empty — they are required).
#[derive(Debug, Clone, PartialEq)]
pub struct ArmaxSection {
    /// `a = [a1, …]` (required).
    pub a: Vec<f64>,
    /// `b = [b0, …]` (required).
    pub b: Vec<f64>,
    /// `c = [c1, …]` (required, 1 to 32 entries): `C = 1 + c1 q⁻¹ + …`, every
    /// root inside the unit circle.
    pub c: Vec<f64>,
    /// `nk` (1): the input delay in samples.
    pub nk: usize,
    /// `bias`: the constant term of the equation (none).
    pub bias: Option<f64>,
    /// `noise_variance`: the variance σ² of the white noise `e` (none: `e = 0`).
    pub noise_variance: Option<f64>,
    /// `noise_seed` (default `simulation.seed`).
    pub noise_seed: Option<u64>,
    /// `initial_input` (0).
    pub initial_input: f64,
}

impl Default for ArxSection {
    fn default() -> Self {
        Self {
            a: Vec::new(),
            b: Vec::new(),
            nk: 1,
            bias: None,
            noise_variance: None,
            noise_seed: None,
            initial_input: 0.0,
        }
    }
}

impl Default for ArmaxSection {
    fn default() -> Self {
        Self {
            a: Vec::new(),
            b: Vec::new(),
            c: Vec::new(),
            nk: 1,
            bias: None,
            noise_variance: None,
            noise_seed: None,
            initial_input: 0.0,
        }
    }
}

/// `[plant]` with `model = "fopdt"`.
#[derive(Debug, Clone, PartialEq)]
pub struct FopdtSection {
    /// `gain` K (1).
    pub gain: f64,
    /// `time_constant` τ, s (1).
    pub time_constant: f64,
    /// `dead_time` L, s (0).
    pub dead_time: f64,
    /// `initial_input` (0).
    pub initial_input: f64,
}

impl Default for FopdtSection {
    fn default() -> Self {
        Self {
            gain: 1.0,
            time_constant: 1.0,
            dead_time: 0.0,
            initial_input: 0.0,
        }
    }
}

/// `[plant]` with `model = "wing-rock"`: `θ̇ = p`,
/// `ṗ = Lδ δa + W*ᵀ[1, θ, p, |θ|p, |p|p, θ³]`
/// ([`selftune_plants::WingRock`]), integrated by RK4 at
/// `simulation.plant_step` (default 1e-3 s); outputs `theta` (controlled)
/// and `p`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WingRockSection {
    /// `initial_input` (0), the aileron command before the loop acts.
    pub initial_input: f64,
    /// `initial_state = [theta, p]` (rad, rad/s) instead of the equilibrium
    /// at `initial_input` (every equilibrium is unstable).
    pub initial_state: Option<Vec<f64>>,
}

/// `[plant]` with `model = "dc-motor"`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DcMotorSection {
    /// The motor parameters the file sets, in file order (the others keep
    /// their defaults).
    pub parameters: Vec<(&'static str, f64)>,
    /// `initial_input` (0), V.
    pub initial_input: f64,
    /// `initial_state = [current, speed]` instead of the steady state.
    pub initial_state: Option<Vec<f64>>,
}

/// `[controller]`: the keys every kind takes, and the kind's own section.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSection {
    /// `reference`: the set point (default: the output at the start).
    pub reference: Option<f64>,
    /// `limits = [low, high]`: the actuator range (DWIG default 0–700 V).
    pub limits: Option<(f64, f64)>,
    /// `rate_limit`: the largest input change per second.
    pub rate_limit: Option<f64>,
    /// `kind` and its keys.
    pub law: ControllerLaw,
}

impl Default for ControllerSection {
    fn default() -> Self {
        Self {
            reference: None,
            limits: None,
            rate_limit: None,
            law: ControllerLaw::OpenLoop(OpenLoopSection::default()),
        }
    }
}

impl ControllerSection {
    /// The kind.
    pub fn kind(&self) -> ControllerKind {
        self.law.kind()
    }

    /// The self-tuning regulator's keys (`None` for a kind without a
    /// regulator: open loop, pi, direct-mv, mrac, pid, autotune).
    pub fn regulator(&self) -> Option<&RegulatorSection> {
        self.law.regulator()
    }

    /// The GMV control penalty ρ (`None` unless `kind = "gmv"`, or left at its default).
    pub fn control_penalty(&self) -> Option<f64> {
        self.law.control_penalty().flatten()
    }

    /// Sets ρ of a GMV controller; `false` (and nothing changed) for another kind.
    pub fn set_control_penalty(&mut self, rho: f64) -> bool {
        self.law.set_control_penalty(rho)
    }
}

choice! {
    /// `noise.entry`.
    pub enum NoiseEntryKind {
        /// `"input"`: added to the plant's input.
        Input = "input",
        /// `"measurement"`: added to the measured output.
        Measurement = "measurement",
    }
}

/// `[noise]`.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseSection {
    /// `variance` σ² (0.01, the seed's value), in the squared unit of the signal.
    pub variance: f64,
    /// `entry` (`"input"`).
    pub entry: NoiseEntryKind,
    /// `seed` (default `simulation.seed`).
    pub seed: Option<u64>,
}

impl Default for NoiseSection {
    fn default() -> Self {
        Self {
            variance: 0.01,
            entry: NoiseEntryKind::Input,
            seed: None,
        }
    }
}

/// `[prbs]`: a PRBS added to the input during the run. The file gives times
/// in seconds; they become samples of `simulation.sample_time` (the unit of
/// [`PrbsSpec`](crate::PrbsSpec)): the hold must be a whole number of
/// samples, checked when the file is read.
#[derive(Debug, Clone, PartialEq)]
pub struct PrbsSection {
    /// `amplitude` (5), input unit.
    pub amplitude: f64,
    /// `hold`, s (0.05): a whole number of samples.
    pub hold: f64,
    /// `order` (11): period 2^order − 1 holds.
    pub order: u32,
    /// `start`, s (0).
    pub start: f64,
    /// `end`, s (the end of the run).
    pub end: Option<f64>,
    /// `seed` (default `simulation.seed`).
    pub seed: Option<u64>,
}

impl Default for PrbsSection {
    fn default() -> Self {
        Self {
            amplitude: 5.0,
            hold: 0.05,
            order: 11,
            start: 0.0,
            end: None,
            seed: None,
        }
    }
}

/// `[identification]`: an open-loop pre-run with a PRBS around the operating
/// point; batch least squares on it gives the estimator's θ₀ and P₀.
#[derive(Debug, Clone, PartialEq)]
pub struct IdentificationSection {
    /// `duration`, s (10).
    pub duration: f64,
    /// `amplitude` (5), input unit.
    pub amplitude: f64,
    /// `hold`, s (0.05): a whole number of samples.
    pub hold: f64,
    /// `order` (11).
    pub order: u32,
    /// `p0_scale` (1): P₀ = p0_scale · σ̂²(ΦᵀΦ)⁻¹, the batch covariance.
    pub p0_scale: f64,
    /// `p0`: P₀ = p0·I instead of the batch covariance.
    pub p0: Option<f64>,
    /// `noise` (true): excite the pre-run with the scenario's noise too.
    pub noise: bool,
    /// `disturbance_amplitude`: a PRBS of this amplitude (signal units) on
    /// every measured input of `[estimator] inputs` around its value at the
    /// start (another seed, the same hold and order), so the pre-run
    /// identifies `D` too. Without it the measured inputs stay constant,
    /// their `D̂` starts at 0 with `P₀ = disturbance_p0 · I`, and the first
    /// change of `v` teaches the model `D`: that first change gets no feedforward.
    pub disturbance_amplitude: Option<f64>,
    /// `disturbance_p0` (1): the prior covariance of `D̂` when the pre-run
    /// does not excite the measured inputs.
    pub disturbance_p0: f64,
}

impl Default for IdentificationSection {
    fn default() -> Self {
        Self {
            duration: 10.0,
            amplitude: 5.0,
            hold: 0.05,
            order: 11,
            p0_scale: 1.0,
            p0: None,
            noise: true,
            disturbance_amplitude: None,
            disturbance_p0: 1.0,
        }
    }
}

/// `[metrics]`.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricsSection {
    /// `from`, s: the start of the evaluation (default: the first event's time, or 0).
    pub from: Option<f64>,
    /// `band` (1.0), output unit: the absolute settling band.
    pub band: f64,
    /// `band_fraction` (0.1): the relative band, a fraction of `open_loop_deviation`.
    pub band_fraction: f64,
    /// `open_loop_deviation`, output unit: the disturbance's open-loop effect.
    pub open_loop_deviation: Option<f64>,
    /// `steady_window`, s (1.0).
    pub steady_window: f64,
}

impl Default for MetricsSection {
    fn default() -> Self {
        Self {
            from: None,
            band: 1.0,
            band_fraction: 0.1,
            open_loop_deviation: None,
            steady_window: 1.0,
        }
    }
}

/// One `[[event]]` (equal events have equal keys, whatever their `line`).
#[derive(Debug, Clone)]
pub struct EventSection {
    /// `time`, s (the start of a ramp).
    pub time: f64,
    /// `signal`: an exogenous signal, the plant's input name (open loop only) or `"reference"`.
    pub signal: String,
    /// `value`: the new value (or the ramp's target).
    pub value: Option<f64>,
    /// `scale`: a factor on the value in force.
    pub scale: Option<f64>,
    /// `end`, s: makes the event a ramp ending then.
    pub end: Option<f64>,
    /// The event's line in the file (0 when built in code).
    pub line: usize,
}
