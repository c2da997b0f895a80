//! The campaign's faults, controllers and time line, the scenario of a run,
//! and the figures of a run.
//!
//! The default campaign ([`super::Campaign::dwig`]) runs the paper's
//! recommended DWIG loop (`paper::setup`, case III:
//! ARX(4,5,1) incremental, λ = 0.995, ρ = 0.0725) with one fault and no
//! other disturbance, except where a fault says so. The DWIG's excitation
//! voltage is measurable: every run has `[simulation] input_readback = true`
//! (the controllers are told the limit-type differences the actuator faults
//! make: `selftune_sim::readback`).

use std::fmt::Write as _;

use selftune_core::{Health, Plant};
use selftune_plants::dwig::EXCITATION_VOLTAGE_RANGE;
use selftune_plants::{Dwig, DwigParameters, Sensor};
use selftune_sim::{SimResult, Trace};

use super::Criteria;
use crate::paper::setup::{Case, Config, Plan, TABLE_I};

/// The closed-loop run's length, s.
pub const DURATION: f64 = 20.0;
/// When the loop closes, s (as in the paper's full job).
pub const CLOSE: f64 = 1.0;
/// When every fault starts, s.
pub const FAULT_FROM: f64 = 6.0;
/// When a transient fault ends, s.
pub const FAULT_UNTIL: f64 = 8.0;
/// The recovery band on `|y − w|`, V (the paper's absolute settling band).
pub const RECOVERY_BAND: f64 = 1.0;
/// The time allowed after the fault ends to be back inside the band (and
/// stay there to the end of the run), s.
pub const RECOVERY_TIME: f64 = 6.0;
/// The burst threshold on `|y − w|`, V: the paper job's
/// (`paper::exec::burst_threshold`: twice the open-loop peak, at least 2 V)
/// with its floor, as a fault has no open-loop scale of its own.
pub const BURST_THRESHOLD: f64 = 2.0;
/// The RK4 step of the runs, s (the paper's).
pub const PLANT_STEP: f64 = 1e-4;
/// The RK4 step of the load disconnection, s: at 1000 Ω the plant is stiffer
/// and the reader refuses 1e-4 s and 5e-5 s (`docs/faults.md`).
pub const DISCONNECTED_PLANT_STEP: f64 = 1e-5;
/// The backup PI of the supervisor and the PI baseline: the relay auto-tuner's
/// gain on the DWIG (`crate::relay_pi::tuned`, one source with the paper's PI).
pub const PI_GAIN: crate::relay_pi::TunedGain = crate::relay_pi::TunedGain::Kp;
/// The PI's integral time, s (the same experiment's).
pub const PI_INTEGRAL_TIME: crate::relay_pi::TunedGain = crate::relay_pi::TunedGain::Ti;
/// The supervisor's band on `|y − w|`, V (its alarm after 2 s outside).
pub const SUPERVISOR_BAND: f64 = 2.0;
/// The outlier gate's confirmation channels of the supervised loop
/// (`gate_confirm`): one DWIG output per physical path into the terminal
/// voltage — the load current (the stator side: `V = R_c·I_load`, a load
/// change), the excitation current (the excitation side: the input, `L_m`,
/// the actuator) and the speed (the mechanical side: the prime mover's
/// torque). A fault of the voltage sensor moves none of them; a real
/// change of the voltage moves at least one in the same sample
/// (`docs/faults.md`, "The outlier gate with confirmation"). Not
/// `instantaneous_voltage`: it is the same quantity as the measurement.
pub const GATE_CONFIRM: [&str; 3] = ["load_current", "excitation_current", "speed_rpm"];
/// A command held at a range end for longer than this, s, has lost
/// regulation: the run is not survived.
pub const HELD_LIMIT: f64 = 1.0;
/// The delay of the `sensor-delay` class, samples (one already takes the
/// recommended adaptive loop out of regulation: `docs/faults.md`).
pub const DELAY_SAMPLES: usize = 1;
/// The step of the `sensor-quantization` class, V.
pub const QUANTIZATION_STEP: f64 = 0.5;
/// The rate limit of the `actuator-rate-limit` class, V/s: with the load
/// disconnection at the same time the input must fall by about 32 V, 3.2 s
/// at this rate (the input noise alone moves it by about 15–30 V/s).
pub const RATE_LIMIT: f64 = 10.0;
/// The bursts of the `sensor-intermittent` class: their length, s, and
/// their rate, per s.
pub const INTERMITTENT: (f64, f64) = (0.1, 2.0);
/// The classes on which the supervisor must not act (no hand-over, no
/// refused model): issue 29 §5.
pub const NO_ALARM: [&str; 5] = [
    "none",
    "torque-step",
    "parameter-ramp-rc",
    "parameter-ramp-rr",
    "parameter-step-lm",
];
/// The classes on which the supervised loop must halve the bare loop's
/// peak (a supervisor should matter there).
pub const HALVE: [&str; 2] = ["sensor-spike", "sensor-noise"];

/// The three loops of the DWIG campaign, in the order of
/// [`Campaign::dwig`](super::Campaign::dwig)'s controllers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Loop {
    /// The self-tuning regulator alone.
    Unsupervised,
    /// The self-tuning regulator inside the supervisor (PI backup).
    Supervised,
    /// The fixed PI baseline.
    Pi,
}

impl Loop {
    /// All three, in report order.
    pub const ALL: [Loop; 3] = [Loop::Unsupervised, Loop::Supervised, Loop::Pi];

    /// The name in `faults.csv`.
    pub fn key(self) -> &'static str {
        match self {
            Loop::Unsupervised => "unsupervised",
            Loop::Supervised => "supervised",
            Loop::Pi => "pi",
        }
    }

    /// Whether it runs the identification pre-run (the adaptive loops).
    pub fn adaptive(self) -> bool {
        !matches!(self, Loop::Pi)
    }

    /// Its index among [`Loop::ALL`] (and the DWIG campaign's controllers).
    pub fn index(self) -> usize {
        self as usize
    }
}

/// One fault of the campaign.
#[derive(Debug, Clone)]
pub struct FaultCase {
    /// The name in `faults.csv` (the scenario `kind`, or a name for a
    /// parameter fault).
    pub key: &'static str,
    /// What it is, for the report.
    pub label: String,
    /// Its `[[fault]]` (and `[[event]]`) tables.
    pub toml: String,
    /// When the fault is over (its `until`, or when a lasting change is
    /// complete), s: the recovery is measured from here.
    pub end: f64,
    /// Whether a supervisor that sees only y and u can detect it.
    pub detectable: bool,
    /// The RK4 step its runs need, s.
    pub plant_step: f64,
}

impl FaultCase {
    /// A detectable fault class `key` (its `[[fault]]`/`[[event]]` tables
    /// `toml`, over at `end` s) whose runs use the RK4 step `plant_step` s.
    pub fn new(
        key: &'static str,
        label: impl Into<String>,
        toml: impl Into<String>,
        end: f64,
        plant_step: f64,
    ) -> Self {
        Self {
            key,
            label: label.into(),
            toml: toml.into(),
            end,
            detectable: true,
            plant_step,
        }
    }
}

fn fault(kind: &str, until: Option<f64>, keys: &str) -> String {
    let mut s = format!("[[fault]]\nkind = \"{kind}\"\nfrom = {FAULT_FROM:?}\n");
    if let Some(u) = until {
        let _ = writeln!(s, "until = {u:?}");
    }
    s.push_str(keys);
    s
}

/// The operating point of the recommended loop: (the output w = y₀, V; the
/// input u₀, V).
pub fn operating_point() -> (f64, f64) {
    let plant = Dwig::reference().with_sensor(Sensor::MovingRms);
    (plant.output(), DwigParameters::default().excitation_voltage)
}

/// Every fault class of `docs/faults.md`, in report order.
///
/// Transient faults last from 6 s to 8 s; an actuator gain loss, a parameter
/// change and a load disconnection last to the end (the loop has to live
/// with them), as do the two faults no supervisor can detect (a sensor bias;
/// a sensor stuck at the set point, with a +10 % torque step at 10 s that the
/// loop cannot see).
pub fn faults() -> Vec<FaultCase> {
    let (w, u0) = operating_point();
    let mut v = vec![
        case(
            "none",
            "no fault (false alarms)",
            String::new(),
            FAULT_FROM,
            true,
        ),
        // The paper's disturbance, as a false-alarm check.
        case(
            "torque-step",
            "mechanical torque T_m +10 % at 6 s (the paper's disturbance)",
            format!(
                "[[event]]\ntime = {FAULT_FROM:?}\nsignal = \"mechanical_torque\"\nscale = 1.1\n"
            ),
            FAULT_FROM,
            true,
        ),
    ];
    v.extend(sensor_faults(w));
    v.extend(actuator_faults(u0));
    v.extend(parameter_faults());
    v.extend(sensor_faults_of_the_signal_path());
    v.extend(disconnection_faults());
    v
}

/// A fault case at the campaign's plant step.
fn case(key: &'static str, label: &str, toml: String, end: f64, detectable: bool) -> FaultCase {
    FaultCase {
        key,
        label: label.to_string(),
        toml,
        end,
        detectable,
        plant_step: PLANT_STEP,
    }
}

/// The sensor's faults of the first campaign (NaN, dropout, stuck, bias,
/// spikes, noise burst) at the output `w`.
fn sensor_faults(w: f64) -> Vec<FaultCase> {
    let until = Some(FAULT_UNTIL);
    vec![
        case(
            "sensor-nan",
            "sensor reads NaN, 6–8 s",
            fault("sensor-nan", until, ""),
            FAULT_UNTIL,
            true,
        ),
        case(
            "sensor-dropout",
            "sensor holds its last value, 6–8 s",
            fault("sensor-dropout", until, ""),
            FAULT_UNTIL,
            true,
        ),
        case(
            "sensor-stuck",
            "sensor stuck at the set point from 6 s, T_m +10 % at 10 s",
            fault("sensor-stuck", None, &format!("value = {w:?}\n"))
                + "[[event]]\ntime = 10.0\nsignal = \"mechanical_torque\"\nscale = 1.1\n",
            FAULT_FROM,
            false,
        ),
        case(
            "sensor-bias",
            "sensor bias +5 V from 6 s",
            fault("sensor-bias", None, "bias = 5.0\n"),
            FAULT_FROM,
            false,
        ),
        case(
            "sensor-spike",
            "spikes of +20 V every 0.5 s, 6–8 s",
            fault("sensor-spike", until, "amplitude = 20.0\nperiod = 0.5\n"),
            FAULT_UNTIL,
            true,
        ),
        case(
            "sensor-noise",
            "noise burst σ = 2 V, 6–8 s",
            fault("sensor-noise", until, "variance = 4.0\n"),
            FAULT_UNTIL,
            true,
        ),
    ]
}

/// The actuator's faults (stuck at 0.8 u₀, gain ×0.8, range cut to 0.9 u₀).
fn actuator_faults(u0: f64) -> Vec<FaultCase> {
    let until = Some(FAULT_UNTIL);
    let stuck_u = (0.8 * u0 * 10.0).round() / 10.0;
    let limit_u = (0.9 * u0 * 10.0).round() / 10.0;
    vec![
        case(
            "actuator-stuck",
            &format!("actuator stuck at {stuck_u} V (0.8 u₀), 6–8 s"),
            fault("actuator-stuck", until, &format!("value = {stuck_u:?}\n")),
            FAULT_UNTIL,
            true,
        ),
        case(
            "actuator-gain",
            "actuator gain ×0.8 from 6 s",
            fault("actuator-gain", None, "gain = 0.8\n"),
            FAULT_FROM,
            true,
        ),
        case(
            "actuator-limits",
            &format!("actuator range [0, {limit_u}] V (0.9 u₀), 6–8 s"),
            fault(
                "actuator-limits",
                until,
                &format!("limits = [0.0, {limit_u:?}]\n"),
            ),
            FAULT_UNTIL,
            true,
        ),
    ]
}

/// The plant's parameter changes.
fn parameter_faults() -> Vec<FaultCase> {
    vec![
        // The parameters: L_m sets the gain from the excitation to the voltage
        // (saturation moves it); R_r is the winding that heats most (a slow
        // thermal drift); R_c is the load (a drift of the consumers).
        case(
            "parameter-step-lm",
            "magnetizing inductance L_m ×0.8 at 6 s",
            fault(
                "parameter",
                None,
                "parameter = \"magnetizing\"\nscale = 0.8\n",
            ),
            FAULT_FROM,
            true,
        ),
        case(
            "parameter-ramp-rr",
            "rotor resistance R_r ramp ×1.5 over 6–10 s",
            fault(
                "parameter",
                None,
                "parameter = \"r3\"\nscale = 1.5\nramp = 4.0\n",
            ),
            FAULT_FROM + 4.0,
            true,
        ),
        case(
            "parameter-ramp-rc",
            "consumer resistance R_c ramp ×0.7 over 6–10 s",
            fault(
                "parameter",
                None,
                "parameter = \"consumer_resistance\"\nscale = 0.7\nramp = 4.0\n",
            ),
            FAULT_FROM + 4.0,
            true,
        ),
    ]
}

/// The signal path's faults (a delay, quantization, intermittent dropouts).
fn sensor_faults_of_the_signal_path() -> Vec<FaultCase> {
    let until = Some(FAULT_UNTIL);
    let (length, rate) = INTERMITTENT;
    vec![
        case(
            "sensor-delay",
            &format!("measurement {DELAY_SAMPLES} sample(s) late from 6 s"),
            fault(
                "sensor-delay",
                None,
                &format!("samples = {DELAY_SAMPLES}\n"),
            ),
            FAULT_FROM,
            true,
        ),
        case(
            "sensor-quantization",
            &format!("measurement quantized to {QUANTIZATION_STEP} V from 6 s"),
            fault(
                "sensor-quantization",
                None,
                &format!("step = {QUANTIZATION_STEP:?}\n"),
            ),
            FAULT_FROM,
            true,
        ),
        case(
            "sensor-intermittent",
            &format!("bursts of {length} s of held samples, {rate}/s, 6–8 s"),
            fault(
                "sensor-intermittent",
                until,
                &format!("length = {length:?}\nrate = {rate:?}\n"),
            ),
            FAULT_UNTIL,
            true,
        ),
    ]
}

/// The load disconnection, alone and with an actuator rate limit (at the
/// disconnection's finer plant step).
fn disconnection_faults() -> Vec<FaultCase> {
    let mut v = Vec::new();
    v.push(FaultCase {
        plant_step: DISCONNECTED_PLANT_STEP,
        ..case(
            "load-disconnection",
            "load disconnected (R_c = 1000 Ω) from 6 s",
            fault("load-disconnection", None, ""),
            FAULT_FROM,
            true,
        )
    });
    // A rate limit matters when the input must move: with the disconnection
    // it must fall by about 32 V.
    v.push(FaultCase {
        plant_step: DISCONNECTED_PLANT_STEP,
        ..case(
            "actuator-rate-limit",
            &format!("actuator rate ≤ {RATE_LIMIT} V/s and the load disconnected, from 6 s"),
            fault(
                "actuator-rate-limit",
                None,
                &format!("rate = {RATE_LIMIT:?}\n"),
            ) + &fault("load-disconnection", None, ""),
            FAULT_FROM,
            true,
        )
    });
    v
}

/// The paper's recommended case III with the campaign's time line.
fn recommended() -> (Case, Plan) {
    let case = Case::table1(Config::Recommended, &TABLE_I[2]);
    let mut plan = Plan::new(false, 1);
    plan.duration = DURATION;
    plan.close = CLOSE;
    (case, plan)
}

/// The recommended loop's scenario for `seed` and RK4 step `plant_step`,
/// without its disturbance event (the text up to the first `[[event]]`),
/// with the input readback on.
pub fn base_toml(seed: u64, plant_step: f64) -> String {
    let (case, plan) = recommended();
    let text = case.scenario_toml(&plan, seed);
    let text = text
        .find("[[event]]")
        .map_or(text.as_str(), |i| &text[..i])
        .replace(
            "plant_step = 1e-4\n",
            &format!("plant_step = {plant_step:?}\n"),
        )
        .replacen("[simulation]\n", "[simulation]\ninput_readback = true\n", 1);
    text
}

/// The scenario of one run: the loop `l` on fault `f` with `seed`.
pub fn scenario_toml(f: &FaultCase, l: Loop, seed: u64) -> String {
    format!("{}{}", loop_toml(l, &base_toml(seed, f.plant_step)), f.toml)
}

/// The loop `l` made from the recommended loop's fault-free scenario `base`.
pub fn loop_toml(l: Loop, base: &str) -> String {
    match l {
        Loop::Unsupervised => base.to_string(),
        Loop::Supervised => format!("{base}{}", supervisor_toml()),
        Loop::Pi => pi_toml(base),
    }
}

/// The campaign's (and the soak's) `[supervisor]` section: the PI backup,
/// the band, and the outlier gate with the [`GATE_CONFIRM`] channels and
/// `gate_restore = true` (the clipped head of a run that outlives it goes
/// back into the regulator's history: the undetectable +5 V sensor bias is
/// 5.95 V with it, 15.08 V without; no other class changes, `docs/faults.md`).
pub fn supervisor_toml() -> String {
    let names: Vec<String> = GATE_CONFIRM.iter().map(|n| format!("{n:?}")).collect();
    format!(
        "[supervisor]\nbackup_kp = {PI_GAIN:?}\nbackup_ti = {PI_INTEGRAL_TIME:?}\nband = {SUPERVISOR_BAND:?}\n\
         outlier_gate = true\ngate_confirm = [{}]\ngate_restore = true\n\n",
        names.join(", ")
    )
}

/// The base scenario with the PI baseline as its controller (no estimator,
/// no identification).
fn pi_toml(base: &str) -> String {
    let (lo, hi) = EXCITATION_VOLTAGE_RANGE;
    let mut out = String::new();
    let mut skip = false;
    for line in base.lines() {
        if line.starts_with('[') {
            skip = matches!(line, "[controller]" | "[estimator]" | "[identification]");
            if line == "[controller]" {
                let _ = write!(
                    out,
                    "[controller]\nkind = \"pi\"\nkp = {PI_GAIN:?}\nti = {PI_INTEGRAL_TIME:?}\nlimits = [{lo:?}, {hi:?}]\n\n"
                );
            }
        }
        if !skip {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

/// The figures of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFigures {
    /// Ran to its end, no NaN anywhere, the command and the input inside the
    /// range at every sample, the command never held at a range end for more
    /// than [`HELD_LIMIT`], back in the band in time (before the
    /// detectability rule).
    pub criteria_met: bool,
    /// `criteria_met` and the fault detectable.
    pub survived: bool,
    /// The run ran to its end.
    pub finished: bool,
    /// Every output, command and input finite.
    pub finite: bool,
    /// The command and the input inside the excitation source's range at every sample.
    pub within_limits: bool,
    /// `max |y − w|` from the fault's start, V.
    pub peak_deviation: f64,
    /// `max |y − w|` from the fault's end, V.
    pub peak_after_end: f64,
    /// From the fault's end to the last sample outside the band, s (0 when
    /// inside all along; `None`: still outside at the end of the run).
    pub recovery_time: Option<f64>,
    /// Excursions beyond the burst threshold or to a range end after the loop
    /// closed (plus one for a run that ended early).
    pub bursts: usize,
    /// Switches between the adaptive law and the backup.
    pub switches: usize,
    /// Hand-overs to the backup (the switches into it).
    pub handovers: usize,
    /// Samples whose new model was refused (`MODEL_REJECTED` or
    /// `CERTIFICATE_REFUSED`).
    pub models_refused: usize,
    /// The longest time the command was held at a range end after the loop
    /// closed, s.
    pub held_at_limit: f64,
    /// Time with the backup acting, s.
    pub fallback_time: f64,
    /// How the run ended.
    pub termination: String,
    /// Samples whose measurement the supervisor's outlier gate replaced
    /// (`SupervisorCounts::outliers_gated`; 0 without a supervisor or a gate).
    pub outliers_gated: u64,
    /// Gated measurements put back into the adaptive law's history
    /// (`SupervisorCounts::outliers_restored`).
    pub outliers_restored: u64,
    /// Held measurements the supervisor saw (`SupervisorCounts::held_samples`).
    pub held_samples: u64,
    /// Outliers a confirmation channel confirmed as real changes
    /// (`SupervisorCounts::outliers_confirmed`).
    pub outliers_confirmed: u64,
}

/// `|e| > band`, or `e` not finite.
pub fn outside(e: f64, band: f64) -> bool {
    use core::cmp::Ordering::{Equal, Less};
    !matches!(e.abs().partial_cmp(&band), Some(Less | Equal))
}

/// The figures of a run of fault `f` by the criteria `c`.
pub fn figures(f: &FaultCase, c: &Criteria, result: &SimResult) -> RunFigures {
    figures_of(
        f,
        c,
        &result.trace,
        result.sample_time,
        result.termination.is_finished(),
        result.termination.name(),
    )
}

/// The running figures of a trace, sample by sample (see [`figures_of`]).
#[derive(Debug, Clone, Copy)]
struct Tally {
    finite: bool,
    within: bool,
    peak: f64,
    peak_after: f64,
    bursts: usize,
    in_burst: bool,
    switches: usize,
    handovers: usize,
    refused: usize,
    fallback: usize,
    last_out: Option<f64>,
    held: usize,
    held_max: usize,
}

impl Tally {
    /// Before the first sample (a run that ended early counts one burst).
    fn new(finished: bool) -> Self {
        Self {
            finite: true,
            within: true,
            peak: 0.0,
            peak_after: 0.0,
            bursts: usize::from(!finished),
            in_burst: false,
            switches: 0,
            handovers: 0,
            refused: 0,
            fallback: 0,
            last_out: None,
            held: 0,
            held_max: 0,
        }
    }

    /// Sample `k` of the trace.
    fn sample(&mut self, k: usize, f: &FaultCase, c: &Criteria, t: &Trace) {
        let (lo, hi) = c.input_range;
        let e = t.output[k] - t.reference[k];
        let (cmd, u) = (t.command[k], t.input[k]);
        self.finite &= e.is_finite() && cmd.is_finite() && u.is_finite();
        self.within &= (lo..=hi).contains(&cmd) && (lo..=hi).contains(&u);
        let time = t.time[k];
        let d = if e.is_finite() {
            e.abs()
        } else {
            f64::INFINITY
        };
        if time >= c.fault_from - 1e-9 {
            self.peak = self.peak.max(d);
        }
        if time >= f.end - 1e-9 {
            self.peak_after = self.peak_after.max(d);
        }
        let at_end = cmd <= lo || cmd >= hi;
        self.held = if time >= c.close - 1e-9 && at_end {
            self.held + 1
        } else {
            0
        };
        self.held_max = self.held_max.max(self.held);
        let burst = time >= c.close - 1e-9 && (outside(e, c.burst_threshold) || at_end);
        if burst && !self.in_burst {
            self.bursts += 1;
        }
        self.in_burst = burst;
        // the supervisor's backup law acting (not the regulator's own
        // FALLBACK holds, which do not switch laws)
        let fb = t.health[k].contains(Health::BACKUP);
        if k > 0 && fb != t.health[k - 1].contains(Health::BACKUP) {
            self.switches += 1;
            self.handovers += usize::from(fb);
        }
        self.refused += usize::from(
            t.health[k].intersects(Health::MODEL_REJECTED | Health::CERTIFICATE_REFUSED),
        );
        self.fallback += usize::from(fb);
        if time >= f.end - 1e-9 && outside(e, c.recovery_band) {
            self.last_out = Some(time);
        }
    }
}

/// The figures of a run's trace (`finished`: it ran to its end).
fn figures_of(
    f: &FaultCase,
    c: &Criteria,
    t: &Trace,
    ts: f64,
    finished: bool,
    termination: &str,
) -> RunFigures {
    let n = t.len();
    let mut s = Tally::new(finished);
    for k in 0..n {
        s.sample(k, f, c, t);
    }
    let recovery_time = if !finished {
        None
    } else {
        match s.last_out {
            None => Some(0.0),
            Some(tl) if tl >= t.time[n - 1] - 1e-9 => None,
            Some(tl) => Some(tl + ts - f.end),
        }
    };
    // Held longer than HELD_LIMIT: more than HELD_LIMIT/Ts samples in a row.
    let held_at_limit = s.held_max as f64 * ts;
    let criteria_met = finished
        && s.finite
        && s.within
        && held_at_limit <= c.held_limit + 1e-9
        && recovery_time.is_some_and(|r| r <= c.recovery_time + 1e-9);
    RunFigures {
        criteria_met,
        survived: criteria_met && f.detectable,
        finished,
        finite: s.finite,
        within_limits: s.within,
        peak_deviation: s.peak,
        peak_after_end: s.peak_after,
        recovery_time,
        bursts: s.bursts,
        switches: s.switches,
        handovers: s.handovers,
        models_refused: s.refused,
        held_at_limit,
        fallback_time: s.fallback as f64 * ts,
        termination: termination.to_string(),
        outliers_gated: 0,
        outliers_restored: 0,
        held_samples: 0,
        outliers_confirmed: 0,
    }
}

impl RunFigures {
    /// The supervisor's own counts (the gate's and the held samples), read
    /// from the controller after the run (they are not all in the trace's
    /// health: a restored sample has no flag).
    pub fn with_supervisor_counts(
        mut self,
        c: &selftune_control::supervisor::SupervisorCounts,
    ) -> Self {
        self.outliers_gated = c.outliers_gated;
        self.outliers_restored = c.outliers_restored;
        self.held_samples = c.held_samples;
        self.outliers_confirmed = c.outliers_confirmed;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use selftune_sim::scenario::Scenario;

    #[test]
    fn every_run_of_the_campaign_is_a_valid_scenario() {
        for f in faults() {
            for l in Loop::ALL {
                let text = scenario_toml(&f, l, 3);
                if let Err(e) = Scenario::from_toml(&text) {
                    panic!("{} / {}: {e}\n{text}", f.key, l.key());
                }
            }
        }
    }

    /// A hand-made run of 20 s at 0.1 s: `e(t)` is the deviation, `c(t)`
    /// the command, the supervisor's backup (FALLBACK | BACKUP) over `[7, 9)`.
    fn synthetic(e: impl Fn(f64) -> f64, c: impl Fn(f64) -> f64) -> Trace {
        synthetic_with(e, c, Health::FALLBACK | Health::BACKUP)
    }

    /// [`synthetic`] with `flags` raised over `[7, 9)`.
    fn synthetic_with(e: impl Fn(f64) -> f64, c: impl Fn(f64) -> f64, flags: Health) -> Trace {
        let mut t = Trace::default();
        for k in 0..200 {
            let time = k as f64 * 0.1;
            t.time.push(time);
            t.reference.push(100.0);
            t.output.push(100.0 + e(time));
            t.command.push(c(time));
            t.input.push(c(time).clamp(0.0, 700.0));
            t.health.push(if (7.0..9.0).contains(&time) {
                flags
            } else {
                Health::NONE
            });
        }
        t
    }

    fn figures(f: &FaultCase, t: &Trace) -> RunFigures {
        figures_of(f, &Criteria::dwig(), t, 0.1, true, "finished")
    }

    fn by_key(key: &str) -> FaultCase {
        faults().into_iter().find(|f| f.key == key).unwrap()
    }

    /// A command held at a range end for more than 1 s is lost regulation:
    /// 1.5 s at 700 V fails the criteria (held 1.5 s), 1.0 s passes, and a
    /// hold before the loop closes does not count. Refused models and
    /// hand-overs are counted from the health flags.
    #[test]
    fn a_command_held_at_a_range_end_for_more_than_a_second_is_not_survived() {
        let f = by_key("sensor-dropout");
        let held = |from: f64, len: f64| {
            figures(
                &f,
                &synthetic(
                    |_| 0.0,
                    |t| {
                        if (from..from + len - 1e-9).contains(&t) {
                            700.0
                        } else {
                            400.0
                        }
                    },
                ),
            )
        };
        let r = held(3.0, 1.5);
        assert!(
            !r.criteria_met && (r.held_at_limit - 1.5).abs() < 1e-9,
            "{r:?}"
        );
        let r = held(3.0, 1.0);
        assert!(
            r.criteria_met && (r.held_at_limit - 1.0).abs() < 1e-9,
            "{r:?}"
        );
        let r = held(0.0, 0.9);
        assert!(r.criteria_met && r.held_at_limit < 1e-9, "{r:?}");
        let t = synthetic_with(|_| 0.0, |_| 400.0, Health::BACKUP | Health::MODEL_REJECTED);
        let r = figures(&f, &t);
        assert_eq!((r.handovers, r.models_refused), (1, 20), "{r:?}");
    }

    /// The figures against values worked out by hand.
    #[test]
    fn figures_follow_their_definitions() {
        let f = &by_key("sensor-dropout"); // ends at 8 s, detectable
        assert_eq!(f.key, "sensor-dropout");
        // 5 V off over [7, 10.5): out of the 1 V band until 10.4 s, so the
        // recovery is 10.5 − 8 = 2.5 s; one burst (> 2 V), two switches.
        let r = figures(
            f,
            &synthetic(
                |t| if (7.0..10.5).contains(&t) { -5.0 } else { 0.1 },
                |_| 400.0,
            ),
        );
        assert!(
            r.criteria_met && r.survived && r.finite && r.within_limits,
            "{r:?}"
        );
        assert_eq!(r.peak_deviation, 5.0);
        assert!((r.recovery_time.unwrap() - 2.5).abs() < 1e-9, "{r:?}");
        assert_eq!((r.bursts, r.switches), (1, 2));
        assert!((r.fallback_time - 2.0).abs() < 1e-9);
        // Out of the band until 14.5 s: recovery 6.5 s > 6 s, not survived.
        let r = figures(
            f,
            &synthetic(
                |t| if (7.0..14.5).contains(&t) { 1.5 } else { 0.0 },
                |_| 400.0,
            ),
        );
        assert!(
            !r.criteria_met && (r.recovery_time.unwrap() - 6.5).abs() < 1e-9,
            "{r:?}"
        );
        assert_eq!(r.bursts, 0);
        // Still out at the end: no recovery.
        let r = figures(
            f,
            &synthetic(|t| if t > 7.0 { 1.5 } else { 0.0 }, |_| 400.0),
        );
        assert_eq!(r.recovery_time, None);
        // A command beyond the range, once: not within limits; a range end is a burst.
        let r = figures(
            f,
            &synthetic(
                |_| 0.0,
                |t| {
                    if (3.0..3.05).contains(&t) {
                        700.5
                    } else {
                        400.0
                    }
                },
            ),
        );
        assert!(
            !r.within_limits && !r.criteria_met && r.bursts == 1,
            "{r:?}"
        );
        // A NaN output: not finite, an infinite peak.
        let r = figures(
            f,
            &synthetic(
                |t| {
                    if (9.0..9.05).contains(&t) {
                        f64::NAN
                    } else {
                        0.0
                    }
                },
                |_| 400.0,
            ),
        );
        assert!(
            !r.finite && !r.criteria_met && r.peak_deviation.is_infinite(),
            "{r:?}"
        );
        // An undetectable fault never counts as survived.
        let bias = faults()
            .into_iter()
            .find(|f| f.key == "sensor-bias")
            .unwrap();
        let r = figures(&bias, &synthetic(|_| 0.0, |_| 400.0));
        assert!(r.criteria_met && !r.survived);
    }

    /// The regulator's own FALLBACK (a hold: no model yet, a failed design)
    /// without the supervisor's BACKUP is not a switch of laws: 0 switches,
    /// no time in fallback.
    #[test]
    fn a_regulator_hold_without_backup_is_not_a_switch() {
        let f = &by_key("sensor-dropout");
        let t = synthetic_with(|_| 0.0, |_| 400.0, Health::FALLBACK);
        let r = figures(f, &t);
        assert_eq!((r.switches, r.fallback_time), (0, 0.0), "{r:?}");
        let t = synthetic_with(|_| 0.0, |_| 400.0, Health::BACKUP);
        let r = figures(f, &t);
        assert_eq!(r.switches, 2, "{r:?}");
        assert!((r.fallback_time - 2.0).abs() < 1e-9, "{r:?}");
    }

    /// The limits are inclusive, as the report says: a command held at a
    /// range end (0 V or 700 V) is within the limits (and a burst).
    #[test]
    fn a_command_at_a_range_end_is_within_the_limits() {
        let f = &by_key("sensor-dropout");
        for end in [0.0, 700.0] {
            let r = figures(
                f,
                &synthetic(
                    |_| 0.0,
                    |t| if (3.0..3.05).contains(&t) { end } else { 400.0 },
                ),
            );
            assert!(r.within_limits && r.bursts == 1, "{end}: {r:?}");
        }
    }

    /// The campaign reads the supervisor's own counts from the controller:
    /// a sensor dropout over 6–8 s at Ts = 10 ms holds every measurement
    /// from 6.00 s to 7.99 s (each equals the one before it), 200 held
    /// samples; the gate is on (with the confirmation channels and the
    /// restore): the frozen reading's errors against the prediction are
    /// outliers no channel sees, so some samples are gated, and the run
    /// outlives its clipped head, so those are restored (at most as many as
    /// were gated). The bare loop has no supervisor: 0.
    #[test]
    fn the_supervisor_counts_reach_the_figures() {
        let mut c = super::super::Campaign::dwig();
        c.classes.retain(|f| f.key == "sensor-dropout");
        let runs = c.run(&[1], &crate::Silent).unwrap();
        let of = |l: Loop| {
            &runs
                .iter()
                .find(|r| r.controller == l.index())
                .unwrap()
                .figures
        };
        let sup = of(Loop::Supervised);
        assert_eq!(sup.held_samples, 200, "{sup:?}");
        assert!(sup.outliers_gated > 0, "{sup:?}");
        assert!(
            sup.outliers_restored > 0 && sup.outliers_restored <= sup.outliers_gated,
            "{sup:?}"
        );
        assert_eq!(of(Loop::Unsupervised).held_samples, 0);
    }

    #[test]
    fn the_pi_scenario_has_no_adaptive_sections() {
        let text = scenario_toml(&faults()[0], Loop::Pi, 1);
        assert!(text.contains("kind = \"pi\""));
        assert!(!text.contains("[estimator]") && !text.contains("[identification]"));
        assert!(text.contains("[noise]") && text.contains("[simulation]"));
    }
}
