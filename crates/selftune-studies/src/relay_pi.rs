//! The PI of the reference loop, tuned by a relay experiment on the DWIG
//! (issue 27 §9): the one source of the gains of the paper job's PI baseline
//! and of the fault campaign's backup and PI loops.
//!
//! The loop runs at `Ts = 10 ms` on the one-cycle moving-RMS terminal
//! voltage (`paper::setup`, `paper::baseline::SAMPLE_TIME`). [`tuned`] runs,
//! deterministically (noise seed 1, the scenarios below):
//!
//! 1. **the relay experiment at the loop's own rate and sensor**
//!    ([`loop_rate_scenario`]: `kind = "autotune"`, Ts = 10 ms, d = 60 V,
//!    bias d/4, ε = 2 V). The relay then sees the *discrete* loop — the
//!    zero-order hold, the sample instants — and its limit cycle is a whole
//!    number of samples: it oscillates at 4 samples a period (40 ms)
//!    (`loop_rate.samples_per_period`, reported), the describing function's
//!    continuous-time Nyquist point is meaningless there and the experiment
//!    refuses it (`TooFewSamples`: at least
//!    [`RELAY_MIN_SAMPLES_PER_PERIOD`](selftune_control::defaults::RELAY_MIN_SAMPLES_PER_PERIOD)
//!    are required). If it were accepted (a plant slow enough for 10 ms),
//!    its certified gains would be used as they are.
//! 2. **the documented fallback**: the same experiment at `Ts = 1 ms`
//!    ([`fine_scenario`], the settings of
//!    `examples/scenarios/autotune_dwig.toml`), whose FOPDT fit
//!    `K e^{−Ls}/(Ts + 1)` is then *moved to the loop's rate*: a sampled PI at
//!    `Ts_loop` holds its output for one sample, which to first order is a
//!    dead time of `Ts_loop/2` (the hold's `(1 − e^{−sTs})/(sTs) ≈ e^{−sTs/2}`;
//!    the 1 ms experiment's own half sample is already inside its `L`). The
//!    design model is `K e^{−(L + Ts_loop/2)s}/(Ts + 1)`; AMIGO PI on it
//!    (`autotune::amigo`); then the certificate (`autotune::certify`) at
//!    `Ts_loop` against that model and against the *measured* point seen
//!    through the hold's response `H(iω) = (1 − e^{−iωTs})/(iωTs) =
//!    e^{−iωTs/2}·sin(ωTs/2)/(ωTs/2)` ([`hold_response`]; at the relay's
//!    ω = 251 rad/s and 10 ms that is 72° of lag and a magnitude of 0.76:
//!    ω is near the loop's Nyquist frequency π/Ts = 314 rad/s), with the
//!    default `max_sensitivity` (2.0). The certificate's settling check simulates
//!    the sampled loop at `Ts_loop`, hold included, on the design model: the
//!    hold's delay counted twice there, a conservative check. A refusal is an
//!    error: no gains are typed in its place.
//!
//! [`HAND`] keeps the gains that were typed before (SIMC on the step fit of
//! `docs/paper.md`) for the comparison only.

use std::fmt;
use std::sync::OnceLock;

use crate::{Result, StudyError};
use selftune_control::autotune::{
    amigo, certificate::scratch_len, certify, AutotuneReport, Certificate, CertificateInput,
    Complex, ExperimentRefusal, ProcessModel, RelayResult, TuningForm,
};
use selftune_control::defaults;
use selftune_core::Health;
use selftune_plants::dwig::EXCITATION_VOLTAGE_RANGE;
use selftune_sim::scenario::{
    AutotuneSection, ControllerLaw, ControllerSection, DwigSection, DwigSensor, FormKind,
    NoiseEntryKind, NoiseSection, PlantSection, RuleKind, Scenario, ScenarioController,
    SimulationSection,
};
use selftune_sim::Trace;

/// The loop's sample time, s (the paper's PI and the campaign's).
pub const LOOP_SAMPLE_TIME: f64 = 0.01;
/// The fallback experiment's sample time, s.
pub const FINE_SAMPLE_TIME: f64 = 0.001;

/// PI gains: `kp` and the integral time `ti` (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PiGains {
    /// The proportional gain (V/V).
    pub kp: f64,
    /// The integral time, s.
    pub ti: f64,
}

/// The hand-typed gains of before (SIMC on the open-loop step fit θ = 10 ms,
/// τ = 15 ms): kept for the comparison in the paper's report only.
pub const HAND: PiGains = PiGains {
    kp: 0.732,
    ti: 0.015,
};

/// What the relay experiment at the loop's own rate gave.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopRate {
    /// Why the auto-tuner refused (`None`: it accepted).
    pub refusal: Option<String>,
    /// `Tu/Ts` of the consistent oscillation, when the refusal says it.
    pub samples_per_period: Option<f64>,
    /// Half the peak-to-peak output over the experiment's last 20 samples, V.
    pub amplitude: f64,
    /// The gains the auto-tuner committed there, if it did.
    pub committed: Option<PiGains>,
}

/// The tuned PI and how it was found.
#[derive(Debug, Clone, PartialEq)]
pub struct TunedPi {
    /// The gains for the loop at [`LOOP_SAMPLE_TIME`].
    pub gains: PiGains,
    /// The experiment at the loop's rate.
    pub loop_rate: LoopRate,
    /// The fallback experiment at [`FINE_SAMPLE_TIME`] (`None` when the loop
    /// rate's was accepted).
    pub fine: Option<Fine>,
}

/// The fallback: the 1 ms experiment and the design for the loop's rate.
#[derive(Debug, Clone, PartialEq)]
pub struct Fine {
    /// The relay's measurement.
    pub relay: RelayResult,
    /// The FOPDT model fitted to it.
    pub model: ProcessModel,
    /// The gains the auto-tuner certified for a PI at 1 ms.
    pub at_fine_rate: PiGains,
    /// The design model (`L + Ts_loop/2`).
    pub design_model: ProcessModel,
    /// The certificate of [`TunedPi::gains`] at the loop's rate.
    pub certificate: Certificate,
}

/// The relay experiment on the DWIG at sample time `ts` (s), run for
/// `duration` s with the experiment's `max_duration` (s): d = 60 V, ε = 2 V,
/// 5 % agreement, a 60 V band, AMIGO PI, within the excitation voltage's
/// range, on the moving-RMS sensor with measurement noise (seed 1).
fn scenario_at(ts: f64, duration: f64, max_duration: f64) -> Scenario {
    let relay = AutotuneSection {
        relay_amplitude: 60.0,
        hysteresis: Some(2.0),
        tolerance: Some(0.05),
        max_duration: Some(max_duration),
        band: Some(60.0),
        rule: Some(RuleKind::Amigo),
        form: Some(FormKind::Pi),
        ..AutotuneSection::default()
    };
    let controller = ControllerSection {
        limits: Some(EXCITATION_VOLTAGE_RANGE),
        law: ControllerLaw::Autotune(relay),
        ..ControllerSection::default()
    };
    let plant = PlantSection::Dwig(DwigSection {
        sensor: Some(DwigSensor::MovingRms),
        ..DwigSection::default()
    });
    let mut s = Scenario::new(plant, controller);
    s.simulation = SimulationSection {
        duration,
        sample_time: ts,
        plant_step: Some(1e-4),
        seed: 1,
        ..SimulationSection::default()
    };
    s.noise = Some(NoiseSection {
        variance: 0.01,
        entry: NoiseEntryKind::Measurement,
        seed: None,
    });
    s
}

/// The experiment at the loop's rate (10 ms).
pub fn loop_rate_scenario() -> Scenario {
    scenario_at(LOOP_SAMPLE_TIME, 1.0, 0.9)
}

/// The fallback experiment at 1 ms.
pub fn fine_scenario() -> Scenario {
    scenario_at(FINE_SAMPLE_TIME, 0.6, 0.5)
}

/// Runs an autotune scenario: the tuner's report and the trace.
fn run_autotune(s: &Scenario) -> Result<(AutotuneReport, Trace)> {
    let (run, controller) = s
        .run_keeping_controller()
        .map_err(|e| StudyError::run("relay experiment", e))?;
    let Some(ScenarioController::Autotune(tuner)) = controller else {
        return Err(StudyError::plan(
            "internal error: the auto-tuner did not come back from the run",
        ));
    };
    Ok((*tuner.report(), run.result.trace))
}

/// Half the peak-to-peak output over the last 20 samples of the experiment.
fn experiment_amplitude(t: &Trace) -> f64 {
    let end = t
        .health
        .iter()
        .position(|h| !h.contains(Health::EXPERIMENT))
        .unwrap_or(t.len());
    let y = &t.output[end.saturating_sub(20)..end];
    let (lo, hi) = y
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    0.5 * (hi - lo)
}

fn pi_of(g: selftune_control::pid::PidGains) -> PiGains {
    PiGains { kp: g.kp, ti: g.ti }
}

/// The model `m` seen through a hold of `ts`: `L + ts/2`.
pub fn with_hold(m: ProcessModel, ts: f64) -> ProcessModel {
    match m {
        ProcessModel::Fopdt {
            gain,
            time_constant,
            dead_time,
        } => ProcessModel::Fopdt {
            gain,
            time_constant,
            dead_time: dead_time + 0.5 * ts,
        },
        ProcessModel::Integrating { gain, dead_time } => ProcessModel::Integrating {
            gain,
            dead_time: dead_time + 0.5 * ts,
        },
    }
}

/// The zero-order hold's response `(1 − e^{−iωh})/(iωh)` at `ω` for a hold of `h`.
pub fn hold_response(omega: f64, h: f64) -> Complex {
    let x = 0.5 * omega * h;
    let sinc = if x == 0.0 { 1.0 } else { x.sin() / x };
    Complex::polar(sinc, -x)
}

/// AMIGO PI for the loop at `ts` from the fine experiment's result and
/// model, and its certificate (see the [module](self)).
///
/// # Errors
///
/// If AMIGO has no gains for the model or the certificate refuses them.
pub fn design_for_rate(
    relay: &RelayResult,
    model: ProcessModel,
    ts: f64,
) -> Result<(PiGains, ProcessModel, Certificate)> {
    let design = with_hold(model, ts);
    let g = amigo(&design, TuningForm::Pi)
        .map_err(|e| StudyError::design(format!("AMIGO at {ts} s"), e))?;
    let (re, im) = relay.nyquist_point();
    let w = relay.frequency();
    let input = CertificateInput {
        model: design,
        measured_point: Complex::new(re, im) * hold_response(w, ts),
        frequency: w,
        sample_time: ts,
        derivative_filter: defaults::DERIVATIVE_FILTER,
        max_sensitivity: defaults::MAX_SENSITIVITY,
    };
    let mut scratch = vec![0.0; scratch_len(design.dead_time(), ts)];
    let cert = certify(g, &input, &mut scratch);
    if let Some(why) = cert.failure {
        return Err(StudyError::design(
            format!(
                "the certificate refused kp = {}, Ti = {} s at Ts = {ts} s",
                g.kp, g.ti
            ),
            why,
        ));
    }
    Ok((pi_of(g), design, cert))
}

fn compute() -> Result<TunedPi> {
    let (report, trace) = run_autotune(&loop_rate_scenario())
        .map_err(|e| StudyError::design("at the loop's rate", e))?;
    let samples_per_period = match report.refusal {
        Some(selftune_control::autotune::AutotuneRefusal::Experiment(
            ExperimentRefusal::TooFewSamples {
                samples_per_period, ..
            },
        )) => Some(samples_per_period),
        _ => None,
    };
    let loop_rate = LoopRate {
        refusal: report.refusal.map(|r| r.to_string()),
        samples_per_period,
        amplitude: experiment_amplitude(&trace),
        committed: if report.accepted() {
            report.running.map(pi_of)
        } else {
            None
        },
    };
    if let Some(gains) = loop_rate.committed {
        return Ok(TunedPi {
            gains,
            loop_rate,
            fine: None,
        });
    }
    let (report, _) =
        run_autotune(&fine_scenario()).map_err(|e| StudyError::design("at 1 ms", e))?;
    if let Some(why) = report.refusal {
        return Err(StudyError::design(
            format!("the relay experiment at {FINE_SAMPLE_TIME} s was refused"),
            why,
        ));
    }
    let (Some(relay), Some(model), Some(at_fine)) = (report.relay, report.model, report.running)
    else {
        return Err(StudyError::plan(format!(
            "the relay experiment at {FINE_SAMPLE_TIME} s did not finish"
        )));
    };
    let (gains, design_model, certificate) = design_for_rate(&relay, model, LOOP_SAMPLE_TIME)?;
    Ok(TunedPi {
        gains,
        loop_rate,
        fine: Some(Fine {
            relay,
            model,
            at_fine_rate: pi_of(at_fine),
            design_model,
            certificate,
        }),
    })
}

/// The tuned PI, computed once a process (both experiments take a few
/// tens of milliseconds).
///
/// # Errors
///
/// If an experiment cannot run or is refused, or the certificate refuses
/// the gains at the loop's rate: there are then no gains.
pub fn tuned() -> Result<&'static TunedPi> {
    static CELL: OnceLock<Result<TunedPi, String>> = OnceLock::new();
    CELL.get_or_init(|| compute().map_err(|e| error_chain(&e)))
        .as_ref()
        .map_err(|e| StudyError::design("the relay-tuned PI", e))
}

/// `e` and its sources, joined by `": "` (as the command line prints an error).
fn error_chain(e: &StudyError) -> String {
    let mut text = e.to_string();
    let mut source = std::error::Error::source(e);
    while let Some(s) = source {
        text.push_str(": ");
        text.push_str(&s.to_string());
        source = s.source();
    }
    text
}

/// One of the tuned gains, formatted as the `f64` it stands for (`{}` and
/// `{:?}` as `f64`'s): what `faults::campaign::PI_GAIN` and
/// `PI_INTEGRAL_TIME` are, so the scenario files they are written into get
/// the relay-tuned value. NaN when [`tuned`] fails (the scenario then
/// refuses the key, a typed error).
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum TunedGain {
    /// `kp`.
    Kp,
    /// `Ti`, s.
    Ti,
}

impl TunedGain {
    /// The value.
    pub fn value(self) -> f64 {
        tuned().map_or(f64::NAN, |t| match self {
            TunedGain::Kp => t.gains.kp,
            TunedGain::Ti => t.gains.ti,
        })
    }
}

impl fmt::Debug for TunedGain {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(&self.value(), f)
    }
}

impl fmt::Display for TunedGain {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.value(), f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A relay result on `K e^{−Ls}/(Tτs + 1)` with ε = 0 at its exact
    /// ultimate point: `ωL + atan(ωT) = π` (bisection), `a = d·|G(iω)|`·4/π.
    fn relay_on(k: f64, t: f64, l: f64) -> RelayResult {
        let phase = |w: f64| w * l + (w * t).atan();
        let (mut lo, mut hi) = (1e-6, std::f64::consts::PI / l);
        for _ in 0..200 {
            let m = 0.5 * (lo + hi);
            if phase(m) < std::f64::consts::PI {
                lo = m;
            } else {
                hi = m;
            }
        }
        let w = 0.5 * (lo + hi);
        let mag = k / (1.0 + (w * t).powi(2)).sqrt();
        let d = 1.0;
        RelayResult {
            amplitude: 4.0 * d * mag / std::f64::consts::PI,
            period: 2.0 * std::f64::consts::PI / w,
            relay_amplitude: d,
            hysteresis: 0.0,
            bias: 0.25,
            mean_input: 0.25,
            mean_output: 0.25 * k,
            input_held: 0.0,
            duration: 1.0,
            around: None,
            step_gain: None,
        }
    }

    /// AMIGO PI (Åström & Hägglund 2006, eq. 7.6) written out here.
    fn amigo_pi(k: f64, t: f64, l: f64) -> (f64, f64) {
        let kp = 0.15 / k + (0.35 - l * t / (l + t).powi(2)) * t / (k * l);
        let ti = 0.35 * l + 13.0 * l * t * t / (t * t + 12.0 * l * t + 7.0 * l * l);
        (kp, ti)
    }

    /// The design for a slower loop is AMIGO on `L + Ts/2` (the published
    /// formulas, not the library's), certified; with the DWIG's fit
    /// (K = 0.663, T = 27.7 ms, L = 5.7 ms) at 10 ms.
    #[test]
    fn the_design_for_the_loop_rate_is_amigo_on_the_held_dead_time() {
        let (k, t, l) = (0.663, 0.0277, 0.0057);
        let relay = relay_on(k, t, l);
        let model = ProcessModel::Fopdt {
            gain: k,
            time_constant: t,
            dead_time: l,
        };
        let (g, design, cert) = design_for_rate(&relay, model, 0.01).expect("certified");
        assert_eq!(design.dead_time(), l + 0.005);
        let (kp, ti) = amigo_pi(k, t, l + 0.005);
        assert!((g.kp - kp).abs() < 1e-12 * kp, "{} against {kp}", g.kp);
        assert!((g.ti - ti).abs() < 1e-12 * ti, "{} against {ti}", g.ti);
        assert!(cert.accepted() && cert.max_sensitivity < 2.0, "{cert:?}");
        // At 1 ms the hold adds half a millisecond only: a larger gain.
        let (g1, _, _) = design_for_rate(&relay, model, 0.001).expect("certified");
        assert!((g1.kp - amigo_pi(k, t, l + 0.0005).0).abs() < 1e-12 * g1.kp);
        assert!(g1.kp > g.kp);
    }

    /// A measured point that the model does not explain — one that, through
    /// the PI and the 10 ms hold, lands 0.25 from −1 — makes the certificate
    /// refuse (sensitivity 3.9 at the measured point): an error, no gains.
    #[test]
    fn a_measured_point_the_model_does_not_explain_is_refused() {
        let (k, t, l) = (0.663, 0.0277, 0.0057);
        let model = ProcessModel::Fopdt {
            gain: k,
            time_constant: t,
            dead_time: l,
        };
        let good = relay_on(k, t, l);
        let (g, _, _) = design_for_rate(&good, model, 0.01).expect("certified");
        let w = good.frequency();
        let c = selftune_control::autotune::certificate::pid_response(
            selftune_control::pid::PidGains::pi(g.kp, g.ti),
            defaults::DERIVATIVE_FILTER,
            w,
        );
        // 1 + q with q = 0.8·e^{i170°}: |1 + q| = 0.25, a sensitivity of 3.9.
        let q = Complex::polar(0.8, 170f64.to_radians());
        let p = q / (c * hold_response(w, 0.01));
        assert!(p.re < 0.0 && p.im < 0.0, "{p:?}: a relay's point");
        // −(π/4d)(√(a² − ε²) + iε) = p with d = 1.
        let eps = -4.0 * p.im / std::f64::consts::PI;
        let bad = RelayResult {
            amplitude: 4.0 * p.abs() / std::f64::consts::PI,
            hysteresis: eps,
            ..good
        };
        let (re, im) = bad.nyquist_point();
        assert!((re - p.re).abs() < 1e-12 && (im - p.im).abs() < 1e-12);
        let e = design_for_rate(&bad, model, 0.01).expect_err("refused");
        assert!(e.to_string().contains("measured point"), "{e}");
    }

    /// The hold's response: `H(0) = 1`; at `ωh = π` a magnitude of `2/π`
    /// and a lag of 90°.
    #[test]
    fn the_hold_response_is_the_closed_form() {
        assert_eq!(hold_response(0.0, 0.01).abs(), 1.0);
        let z = hold_response(std::f64::consts::PI / 0.01, 0.01);
        assert!((z.abs() - 2.0 / std::f64::consts::PI).abs() < 1e-15);
        assert!((z.arg() + std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    }

    /// The hold adds `Ts/2` to either kind of model.
    #[test]
    fn the_hold_adds_half_a_sample_of_dead_time() {
        let m = ProcessModel::Integrating {
            gain: 2.0,
            dead_time: 0.1,
        };
        assert!((with_hold(m, 0.04).dead_time() - 0.12).abs() < 1e-15);
        assert_eq!(with_hold(m, 0.04).gain(), 2.0);
    }

    /// The scenarios are the documented experiments.
    #[test]
    fn the_two_scenarios_parse_at_their_rates() {
        for (src, ts) in [
            (loop_rate_scenario(), LOOP_SAMPLE_TIME),
            (fine_scenario(), FINE_SAMPLE_TIME),
        ] {
            let s = src.checked().unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(s.simulation.sample_time, ts);
            assert_eq!(s.simulation.seed, 1);
        }
    }
}
