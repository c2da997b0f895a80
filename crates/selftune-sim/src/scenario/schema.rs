//! The scenario file's sections as plain data (every field public, so a
//! program can read a file and change a field before running it).
//!
//! `docs/scenarios.md` documents every key with its unit and default.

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
}

impl Default for SimulationSection {
    fn default() -> Self {
        Self {
            duration: 15.0,
            sample_time: 0.01,
            plant_step: None,
            seed: 1,
            divergence_bound: None,
        }
    }
}

/// `[plant]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlantSection {
    /// `model`: `"dwig"`, `"arx"`, `"fopdt"` or `"dc-motor"`.
    pub model: String,
    /// `sensor` (DWIG): `"instantaneous"` or `"moving-rms"`.
    pub sensor: Option<String>,
    /// Numeric parameters of the model, by key (for the DWIG, any key of the
    /// reference machine's table), in file order.
    pub parameters: Vec<(String, f64)>,
    /// Array parameters (an ARX plant's `a` and `b`), by key.
    pub arrays: Vec<(String, Vec<f64>)>,
    /// `initial_state`: the state at t = 0 instead of the steady state.
    pub initial_state: Option<Vec<f64>>,
}

impl PlantSection {
    /// A numeric parameter by key.
    pub fn parameter(&self, key: &str) -> Option<f64> {
        self.parameters
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| *v)
    }
    /// Sets (or adds) a numeric parameter.
    pub fn set_parameter(&mut self, key: &str, value: f64) {
        match self.parameters.iter_mut().find(|(k, _)| k == key) {
            Some((_, v)) => *v = value,
            None => self.parameters.push((key.to_string(), value)),
        }
    }
    /// An array parameter by key.
    pub fn array(&self, key: &str) -> Option<&[f64]> {
        self.arrays
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_slice())
    }
}

/// `[controller]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ControllerSection {
    /// `kind`: `"open-loop"`, `"gmv"`, `"mv"`, `"pole-placement"` or `"pi"`.
    pub kind: String,
    /// `value` (open loop): the input held (default: the plant's nominal input).
    pub value: Option<f64>,
    /// `reference`: the set point (default: the output at the start).
    pub reference: Option<f64>,
    /// `limits = [low, high]`: the actuator range (DWIG default 0–700 V).
    pub limits: Option<(f64, f64)>,
    /// `rate_limit`: the largest input change per second.
    pub rate_limit: Option<f64>,
    /// `control_penalty` ρ (gmv).
    pub control_penalty: Option<f64>,
    /// `u_star`: `"model"`, `"fixed"` or `"filtered"`.
    pub u_star: Option<String>,
    /// `u_star_value`: the fixed u* (default: the initial input).
    pub u_star_value: Option<f64>,
    /// `u_star_time_constant`, s: the low-pass of a filtered u*.
    pub u_star_time_constant: Option<f64>,
    /// `close_at`, s: the loop identifies without acting before this time.
    pub close_at: Option<f64>,
    /// `variables`: `"absolute"` or `"deviation"` (around the initial operating point).
    pub variables: Option<String>,
    /// `incremental`: an incremental (Δu) model with integral action.
    pub incremental: Option<bool>,
    /// `b0_sign`: `"positive"`, `"negative"` or `"free"`.
    pub b0_sign: Option<String>,
    /// `b0_min`: the smallest |b̂₀| the projection allows.
    pub b0_min: Option<f64>,
    /// `fallback`: `"hold"` or `"u-star"`.
    pub fallback: Option<String>,
    /// `poles` (pole placement): desired closed-loop poles (real, in z).
    pub poles: Option<Vec<f64>>,
    /// `kp` (pi): the proportional gain K.
    pub kp: Option<f64>,
    /// `ti` (pi): the integral time Ti, s.
    pub ti: Option<f64>,
    /// `tracking_time` (pi): the anti-windup tracking time Tt, s (default Ti).
    pub tracking_time: Option<f64>,
}

/// `[estimator]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EstimatorSection {
    /// `kind`: `"rls"`, `"ud"`, `"kalman"`, `"ngrad"`.
    pub kind: String,
    /// `na` (4).
    pub na: usize,
    /// `nb` (5).
    pub nb: usize,
    /// `nk` (1).
    pub nk: usize,
    /// `constant`: a bias term `c` in the model (false).
    pub constant: bool,
    /// `forgetting_factor` λ (1).
    pub forgetting_factor: Option<f64>,
    /// `forgetting`: `"exponential"` or `"directional"`.
    pub forgetting: Option<String>,
    /// `p0`: P₀ = p0·I (1000).
    pub p0: Option<f64>,
    /// `theta0`: θ₀ (zeros).
    pub theta0: Option<Vec<f64>>,
    /// `covariance_update`: `"standard"`, `"symmetric"`, `"joseph"`.
    pub covariance_update: Option<String>,
    /// `trace_bound`: an upper bound on trace(P).
    pub trace_bound: Option<f64>,
    /// `constant_trace`: keep trace(P) at this value.
    pub constant_trace: Option<f64>,
    /// `dead_zone`: no update when |ε| is below it.
    pub dead_zone: Option<f64>,
    /// `r1` (kalman): the parameters' random-walk variance.
    pub r1: Option<f64>,
    /// `r2` (kalman): the measurement variance.
    pub r2: Option<f64>,
    /// `gain` (ngrad): the adaptation gain.
    pub gain: Option<f64>,
    /// `normalization_bias` (ngrad).
    pub normalization_bias: Option<f64>,
}

/// `[noise]`.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseSection {
    /// `variance` σ² (0.01, the seed's value), in the squared unit of the signal.
    pub variance: f64,
    /// `entry`: `"input"` (default) or `"measurement"`.
    pub entry: String,
    /// `seed` (default `simulation.seed`).
    pub seed: Option<u64>,
}

impl Default for NoiseSection {
    fn default() -> Self {
        Self {
            variance: 0.01,
            entry: "input".into(),
            seed: None,
        }
    }
}

/// `[prbs]`: a PRBS added to the input during the run.
#[derive(Debug, Clone, PartialEq)]
pub struct PrbsSection {
    /// `amplitude` (5), input unit.
    pub amplitude: f64,
    /// `hold`, s (0.05).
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
    /// `hold`, s (0.05).
    pub hold: f64,
    /// `order` (11).
    pub order: u32,
    /// `p0_scale` (1): P₀ = p0_scale · σ̂²(ΦᵀΦ)⁻¹, the batch covariance.
    pub p0_scale: f64,
    /// `p0`: P₀ = p0·I instead of the batch covariance.
    pub p0: Option<f64>,
    /// `noise` (true): excite the pre-run with the scenario's noise too.
    pub noise: bool,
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

/// One `[[event]]`.
#[derive(Debug, Clone, PartialEq)]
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
