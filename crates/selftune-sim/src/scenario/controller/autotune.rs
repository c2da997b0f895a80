//! `[controller] kind = "autotune"`: its keys, how they are read and how the
//! relay auto-tuner is built (issue 27 §8); the tuned PID's options are
//! `kind = "pid"`'s ([`PidOptions`](super::PidOptions)).
//!
//! ```toml
//! [controller]
//! kind = "autotune"
//! relay_amplitude = 50.0   # d, input units (negative: reverse acting)
//! relay_bias = 12.5        # β (default d/4: gives the static gain)
//! hysteresis = 0.5         # ε, output units (default 0)
//! cycles = 6               # half-periods that must agree
//! tolerance = 0.02         # their relative agreement
//! max_duration = 5.0       # s (default 1000 samples)
//! band = 40.0              # |y − w| that aborts the test (default ∞)
//! rule = "amigo"           # "zn", "tyreus-luyben", "simc", "phase-margin"
//! form = "pi"              # or "pid"
//! max_sensitivity = 2.0
//! then = "pid"             # what runs after the test
//! around_kp = 0.3           # optional: a closed-loop experiment, the relay
//! around_ti = 1.0           #   stepping the set point of this PID (d > 0 in
//! around_td = 0.0           #   output units); also the gains kept on a refusal
//! ```
//!
//! Every default comes from [`selftune_control::defaults`].

use selftune_control::autotune::{Autotuner, TuningForm, TuningRule};
use selftune_control::pid::PidGains;
use selftune_control::{defaults, Actuator};

use super::pid::{anti_windup, discretization, err, read_options};
use super::{ControllerContext, ControllerSpec, PidOptions, ScenarioController};
use crate::scenario::reader::{choice, TableReader};
use crate::scenario::{Scenario, ScenarioError};

choice! {
    /// `controller.rule` (autotune).
    pub enum RuleKind {
        /// `"amigo"` (the default).
        Amigo = "amigo",
        /// `"zn"`: Ziegler–Nichols.
        Zn = "zn",
        /// `"tyreus-luyben"`.
        TyreusLuyben = "tyreus-luyben",
        /// `"simc"` (`tau_c`, s; default `L`).
        Simc = "simc",
        /// `"phase-margin"` (`phase_margin`, degrees, default 60).
        PhaseMargin = "phase-margin",
    }
}

choice! {
    /// `controller.form` (autotune).
    pub enum FormKind {
        /// `"pi"` (the default).
        Pi = "pi",
        /// `"pid"`.
        Pid = "pid",
    }
}

choice! {
    /// `controller.then` (autotune): what runs after the experiment.
    pub enum ThenKind {
        /// `"pid"`: the PID with the certified (or previous) gains.
        Pid = "pid",
    }
}

/// `[controller]` with `kind = "autotune"`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AutotuneSection {
    /// `relay_amplitude` d (required, non-zero).
    pub relay_amplitude: f64,
    /// `relay_bias` β (`d/4`).
    pub relay_bias: Option<f64>,
    /// `hysteresis` ε (0).
    pub hysteresis: Option<f64>,
    /// `cycles` N (6).
    pub cycles: Option<usize>,
    /// `tolerance` (0.02).
    pub tolerance: Option<f64>,
    /// `max_duration`, s (1000 samples).
    pub max_duration: Option<f64>,
    /// `band` on `|y − w|` (∞).
    pub band: Option<f64>,
    /// `output_limits = [low, high]`: reaching either is output saturation.
    pub output_limits: Option<(f64, f64)>,
    /// `rule` (`"amigo"`).
    pub rule: Option<RuleKind>,
    /// `tau_c`, s (simc; `L`).
    pub tau_c: Option<f64>,
    /// `phase_margin`, degrees (phase-margin rule; 60).
    pub phase_margin: Option<f64>,
    /// `form` (`"pi"`).
    pub form: Option<FormKind>,
    /// `max_sensitivity` (2).
    pub max_sensitivity: Option<f64>,
    /// `then` (`"pid"`).
    pub then: Option<ThenKind>,
    /// `previous_kp`, `previous_ti`, `previous_td`: the gains kept on a
    /// refusal (none: the input held before the test).
    pub previous: Option<(f64, f64, f64)>,
    /// `around_kp`, `around_ti`, `around_td`: the PID already in the loop
    /// that the relay runs around (a closed-loop experiment; `ti` absent: ∞,
    /// `td` absent: 0). `None`: the relay replaces the controller.
    pub around: Option<(f64, f64, f64)>,
    /// The tuned PID's options.
    pub options: PidOptions,
}

/// The phase-margin rule's default target, degrees.
pub(crate) const DEFAULT_PHASE_MARGIN_DEG: f64 = 60.0;

/// Reads `kind = "autotune"`'s keys.
fn read_autotune(t: &mut TableReader<'_, '_>) -> Result<AutotuneSection, ScenarioError> {
    let d = t.f64_where("relay_amplitude", |d| d != 0.0, "must not be zero")?;
    let output_limits = match t.f64_array("output_limits")? {
        None => None,
        Some(v) if v.len() == 2 && v[0] < v[1] => Some((v[0], v[1])),
        Some(_) => return Err(t.error_here("output_limits", "must be [low, high] with low < high")),
    };
    let previous = (
        t.f64("previous_kp")?,
        t.positive("previous_ti")?,
        t.non_negative("previous_td")?,
    );
    let previous = match previous {
        (None, None, None) => None,
        (Some(kp), ti, td) => Some((kp, ti.unwrap_or(f64::INFINITY), td.unwrap_or(0.0))),
        (None, _, _) => {
            return Err(t.error_here("previous_ti", "previous gains need `previous_kp`"))
        }
    };
    let around = (
        t.f64_where("around_kp", |k| k != 0.0, "must not be zero")?,
        t.positive("around_ti")?,
        t.non_negative("around_td")?,
    );
    let around = match around {
        (None, None, None) => None,
        (Some(kp), ti, td) => Some((kp, ti.unwrap_or(f64::INFINITY), td.unwrap_or(0.0))),
        (None, Some(_), _) => {
            return Err(t.error_here("around_ti", "a closed-loop experiment needs `around_kp`"))
        }
        (None, None, Some(_)) => {
            return Err(t.error_here("around_td", "a closed-loop experiment needs `around_kp`"))
        }
    };
    if around.is_some() && d.is_some_and(|d| d < 0.0) {
        return Err(t.error_here(
            "relay_amplitude",
            "must be positive with `around_kp`: the relay steps the set point (output units)",
        ));
    }
    let s = AutotuneSection {
        relay_amplitude: 0.0,
        relay_bias: t.f64("relay_bias")?,
        hysteresis: t.non_negative("hysteresis")?,
        cycles: t.usize_in("cycles", 4, defaults::RELAY_MAX_CYCLES)?,
        tolerance: t.positive("tolerance")?,
        max_duration: t.positive("max_duration")?,
        band: t.positive("band")?,
        output_limits,
        rule: t.choice("rule")?,
        tau_c: t.positive("tau_c")?,
        phase_margin: t.f64_where(
            "phase_margin",
            |p| p > 0.0 && p < 90.0,
            "must be in (0, 90) degrees",
        )?,
        form: t.choice("form")?,
        max_sensitivity: t.f64_where("max_sensitivity", |m| m > 1.0, "must exceed 1")?,
        then: t.choice("then")?,
        previous,
        around,
        options: read_options(t)?,
    };
    if s.tau_c.is_some() && s.rule != Some(RuleKind::Simc) {
        return Err(t.error_here("tau_c", "is a key of `rule = \"simc\"`"));
    }
    if s.phase_margin.is_some() && s.rule != Some(RuleKind::PhaseMargin) {
        return Err(t.error_here("phase_margin", "is a key of `rule = \"phase-margin\"`"));
    }
    let Some(d) = d else {
        return Err(t.error_here("kind", "an auto-tuner needs `controller.relay_amplitude`"));
    };
    Ok(AutotuneSection {
        relay_amplitude: d,
        ..s
    })
}

/// Builds `kind = "autotune"`: the relay centred on the initial input.
fn build_autotune(
    s: &Scenario,
    a: &AutotuneSection,
    start: crate::scenario::start::Start,
    actuator: Option<Actuator<f64>>,
) -> Result<Autotuner, ScenarioError> {
    let mut b = Autotuner::builder(a.relay_amplitude, start.sample_time).input_held(start.u0);
    if let Some(v) = a.relay_bias {
        b = b.bias(v);
    }
    if let Some(v) = a.hysteresis {
        b = b.hysteresis(v);
    }
    if let Some(v) = a.cycles {
        b = b.cycles(v);
    }
    if let Some(v) = a.tolerance {
        b = b.tolerance(v);
    }
    if let Some(v) = a.max_duration {
        b = b.max_duration(v);
    }
    if let Some(v) = a.band {
        b = b.band(v);
    }
    if let Some((lo, hi)) = a.output_limits {
        b = b.output_range(lo, hi);
    }
    if let Some(v) = a.max_sensitivity {
        b = b.max_sensitivity(v);
    }
    b = b.rule(match a.rule.unwrap_or(RuleKind::Amigo) {
        RuleKind::Amigo => TuningRule::Amigo,
        RuleKind::Zn => TuningRule::ZieglerNichols,
        RuleKind::TyreusLuyben => TuningRule::TyreusLuyben,
        RuleKind::Simc => TuningRule::Simc(a.tau_c),
        RuleKind::PhaseMargin => {
            TuningRule::PhaseMargin(a.phase_margin.unwrap_or(DEFAULT_PHASE_MARGIN_DEG))
        }
    });
    b = b.form(match a.form.unwrap_or(FormKind::Pi) {
        FormKind::Pi => TuningForm::Pi,
        FormKind::Pid => TuningForm::Pid,
    });
    if let Some((kp, ti, td)) = a.previous {
        b = b.previous_gains(PidGains::new(kp, ti, td));
    }
    if let Some((kp, ti, td)) = a.around {
        b = b.around(PidGains::new(kp, ti, td));
    }
    let o = &a.options;
    b = b
        .derivative_filter(o.n.unwrap_or(defaults::DERIVATIVE_FILTER))
        .setpoint_weights(o.b.unwrap_or(1.0), o.c.unwrap_or(0.0))
        .discretization(discretization(o))
        .anti_windup(anti_windup(o));
    if let Some(act) = actuator {
        b = b.actuator(act);
    }
    b.build().map_err(|e| err(s, e))
}

impl ControllerSpec for AutotuneSection {
    const NAME: &'static str = "autotune";
    const KEYS: &'static [&'static str] = &[
        "relay_amplitude",
        "output_limits",
        "previous_kp",
        "previous_ti",
        "previous_td",
        "around_kp",
        "around_ti",
        "around_td",
        "relay_bias",
        "hysteresis",
        "cycles",
        "tolerance",
        "max_duration",
        "band",
        "rule",
        "tau_c",
        "phase_margin",
        "form",
        "max_sensitivity",
        "then",
        "n",
        "b",
        "c",
        "tt",
        "discretization",
        "anti_windup",
    ];
    const HEALTH_COLUMN: bool = true;
    const MINIMAL: &'static str = "relay_amplitude = 1.0\n";

    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError> {
        read_autotune(t)
    }

    fn build(&self, at: &ControllerContext<'_>) -> Result<ScenarioController, ScenarioError> {
        let tuner = build_autotune(at.scenario, self, at.start, at.actuator)?;
        Ok(ScenarioController::Autotune(Box::new(tuner)))
    }
}

#[cfg(test)]
mod tests {
    use selftune_core::Health;

    use crate::scenario::Scenario;

    const FOPDT: &str = r#"
[simulation]
duration = 30.0
sample_time = 0.01
[plant]
model = "fopdt"
gain = 1.5
time_constant = 1.0
dead_time = 0.4
[[event]]
time = 20.0
signal = "reference"
value = 1.0
"#;

    fn with(controller: &str) -> String {
        format!("{FOPDT}[controller]\n{controller}\n")
    }

    #[test]
    fn autotune_runs_commits_and_reports_its_signals() {
        let s = Scenario::from_toml(&with(
            "kind = \"autotune\"\nrelay_amplitude = 1.0\nmax_duration = 15.0",
        ))
        .unwrap();
        let (run, c) = s.run_keeping_controller().unwrap();
        let t = &run.result.trace;
        assert_eq!(t.signal_names, ["kp", "ti", "td"]);
        assert!(t.health[0].contains(Health::EXPERIMENT));
        assert!(t.signals[0][0].is_nan());
        let Some(crate::scenario::ScenarioController::Autotune(a)) = c else {
            panic!("{c:?}")
        };
        let r = a.report();
        assert!(r.accepted(), "{r:?}");
        let k = t.len() - 1;
        assert_eq!(t.signals[0][k], r.running.unwrap().kp);
        assert!((t.output[k] - 1.0).abs() < 1e-2, "{}", t.output[k]);
    }

    /// `around_kp`/`around_ti`: the relay runs around the PI, the loop
    /// is tuned and tracks the step; the process point is the recovered one.
    #[test]
    fn autotune_around_a_controller_commits() {
        let s = Scenario::from_toml(&with(
            "kind = \"autotune\"\nrelay_amplitude = 0.2\nhysteresis = 0.01\nmax_duration = 15.0\naround_kp = 0.3\naround_ti = 1.0",
        ))
        .unwrap();
        let (run, c) = s.run_keeping_controller().unwrap();
        let t = &run.result.trace;
        assert!(t.health[0].contains(Health::EXPERIMENT));
        let Some(crate::scenario::ScenarioController::Autotune(a)) = c else {
            panic!("{c:?}")
        };
        let r = a.report();
        assert!(r.accepted(), "{r:?}");
        let relay = r.relay.unwrap();
        assert!(relay.around.is_some());
        assert_ne!(relay.loop_point(), relay.nyquist_point());
        let k = t.len() - 1;
        assert!((t.output[k] - 1.0).abs() < 1e-2, "{}", t.output[k]);
    }

    #[test]
    fn pid_runs_and_tracks() {
        let s = Scenario::from_toml(&with(
            "kind = \"pid\"\nkp = 0.8833\nti = 0.768\ntd = 0.1786\ntt = 0.36\nb = 0.8",
        ))
        .unwrap();
        let run = s.run().unwrap();
        let t = &run.result.trace;
        assert!((t.output[t.len() - 1] - 1.0).abs() < 1e-3);
        assert!(t.signal_names.is_empty());
    }

    #[test]
    fn bad_keys_are_named() {
        for (body, key) in [
            ("kind = \"autotune\"", "controller.kind"),
            (
                "kind = \"autotune\"\nrelay_amplitude = 0.0",
                "controller.relay_amplitude",
            ),
            (
                "kind = \"autotune\"\nrelay_amplitude = 1.0\ntau_c = 1.0",
                "controller.tau_c",
            ),
            (
                "kind = \"autotune\"\nrelay_amplitude = 1.0\ncycles = 3",
                "controller.cycles",
            ),
            (
                "kind = \"autotune\"\nrelay_amplitude = 1.0\nrule = \"best\"",
                "controller.rule",
            ),
            (
                "kind = \"autotune\"\nrelay_amplitude = 1.0\nprevious_ti = 1.0",
                "controller.previous_ti",
            ),
            (
                "kind = \"autotune\"\nrelay_amplitude = 1.0\noutput_limits = [1.0, 0.0]",
                "controller.output_limits",
            ),
            (
                "kind = \"autotune\"\nrelay_amplitude = 1.0\naround_ti = 1.0",
                "controller.around_ti",
            ),
            (
                "kind = \"autotune\"\nrelay_amplitude = 1.0\naround_kp = 0.0",
                "controller.around_kp",
            ),
            (
                "kind = \"autotune\"\nrelay_amplitude = 1.0\naround_kp = 0.3\naround_td = -1.0",
                "controller.around_td",
            ),
            (
                "kind = \"autotune\"\nrelay_amplitude = -1.0\naround_kp = 0.3",
                "controller.relay_amplitude",
            ),
            ("kind = \"pid\"\nti = 1.0", "controller.kind"),
            (
                "kind = \"pid\"\nkp = 1.0\ntt = 1.0\nanti_windup = \"conditional\"",
                "controller.tt",
            ),
            ("kind = \"pid\"\nkp = 1.0\nn = -1.0", "controller.n"),
            ("kind = \"pid\"\nkp = 1.0\ngain = 1.0", "controller.gain"),
        ] {
            let err = Scenario::from_toml(&with(body)).unwrap_err();
            assert_eq!(err.key, key, "{body}: {err}");
        }
        // An odd `cycles` passes the reader's range and is refused by the builder.
        let s = Scenario::from_toml(&with(
            "kind = \"autotune\"\nrelay_amplitude = 1.0\ncycles = 5",
        ))
        .unwrap();
        let err = s.run().unwrap_err();
        assert!(err.to_string().contains("cycles"), "{err}");
    }
}
