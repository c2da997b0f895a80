//! `[controller] kind = "pid"`: a fixed-gain PID ([`selftune_control::Pid`]),
//! started bumpless; its options ([`PidOptions`]) are also the tuned PID's
//! of `kind = "autotune"`.
//!
//! Every default comes from [`selftune_control::defaults`].

use selftune_control::pid::{AntiWindup, Discretization, PidGains};
use selftune_control::{defaults, Actuator, ControlConfigError, Pid};

use super::{ControllerContext, ControllerSpec, ScenarioController};
use crate::scenario::reader::{choice, TableReader};
use crate::scenario::{Scenario, ScenarioError};

choice! {
    /// `controller.discretization` (pid).
    pub enum DiscretizationKind {
        /// `"backward-euler"` (the default).
        BackwardEuler = "backward-euler",
        /// `"tustin"`: trapezoidal.
        Tustin = "tustin",
        /// `"forward-euler"`: the `pi` kind's integral.
        ForwardEuler = "forward-euler",
    }
}

choice! {
    /// `controller.anti_windup` (pid).
    pub enum AntiWindupKind {
        /// `"back-calculation"` with `tt` (the default when `tt` is given).
        BackCalculation = "back-calculation",
        /// `"conditional"`: conditional integration (the default otherwise).
        Conditional = "conditional",
    }
}

/// The PID's own keys (`kind = "pid"`, and the tuned PID of `kind = "autotune"`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PidOptions {
    /// `n`: the derivative filter `N` (10).
    pub n: Option<f64>,
    /// `b`: the proportional set-point weight (1).
    pub b: Option<f64>,
    /// `c`: the derivative set-point weight (0).
    pub c: Option<f64>,
    /// `tt`: the back-calculation tracking time, s (`√(Ti Td)`, or `Ti`).
    pub tt: Option<f64>,
    /// `discretization` (`"backward-euler"`).
    pub discretization: Option<DiscretizationKind>,
    /// `anti_windup` (`"back-calculation"` with `tt`, else `"conditional"`).
    pub anti_windup: Option<AntiWindupKind>,
}

/// `[controller]` with `kind = "pid"`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PidSection {
    /// `kp` (required; negative: reverse acting).
    pub kp: f64,
    /// `ti`, s (none: no integral action).
    pub ti: Option<f64>,
    /// `td`, s (0).
    pub td: Option<f64>,
    /// The PID's options.
    pub options: PidOptions,
}

pub(super) fn read_options(t: &mut TableReader<'_, '_>) -> Result<PidOptions, ScenarioError> {
    let o = PidOptions {
        n: t.positive("n")?,
        b: t.f64("b")?,
        c: t.f64("c")?,
        tt: t.positive("tt")?,
        discretization: t.choice("discretization")?,
        anti_windup: t.choice("anti_windup")?,
    };
    if o.anti_windup == Some(AntiWindupKind::Conditional) && o.tt.is_some() {
        return Err(t.error_here(
            "tt",
            "a tracking time needs `anti_windup = \"back-calculation\"`",
        ));
    }
    Ok(o)
}

/// Reads `kind = "pid"`'s keys.
fn read_pid(t: &mut TableReader<'_, '_>) -> Result<PidSection, ScenarioError> {
    let kp = t.f64_where("kp", |k| k != 0.0, "must not be zero")?;
    let ti = t.positive("ti")?;
    let td = t.non_negative("td")?;
    let options = read_options(t)?;
    let Some(kp) = kp else {
        return Err(t.error_here("kind", "a PID needs `controller.kp`"));
    };
    Ok(PidSection {
        kp,
        ti,
        td,
        options,
    })
}

pub(super) fn err(s: &Scenario, e: ControlConfigError) -> ScenarioError {
    s.error_at("controller", e.to_string())
}

fn pid_builder(
    gains: PidGains,
    o: &PidOptions,
    ts: f64,
    actuator: Option<Actuator<f64>>,
) -> selftune_control::PidBuilder<f64> {
    let mut b = Pid::builder(gains, ts)
        .derivative_filter(o.n.unwrap_or(defaults::DERIVATIVE_FILTER))
        .setpoint_weight(o.b.unwrap_or(1.0))
        .derivative_setpoint_weight(o.c.unwrap_or(0.0))
        .discretization(discretization(o))
        .anti_windup(anti_windup(o));
    if let Some(a) = actuator {
        b = b.actuator(a);
    }
    b
}

pub(super) fn discretization(o: &PidOptions) -> Discretization {
    match o.discretization {
        Some(DiscretizationKind::Tustin) => Discretization::Tustin,
        Some(DiscretizationKind::ForwardEuler) => Discretization::ForwardEuler,
        _ => Discretization::BackwardEuler,
    }
}

pub(super) fn anti_windup(o: &PidOptions) -> AntiWindup {
    match (o.anti_windup, o.tt) {
        (Some(AntiWindupKind::Conditional), _) | (None, None) => AntiWindup::ConditionalIntegration,
        (_, tt) => AntiWindup::BackCalculation(tt),
    }
}

/// Builds `kind = "pid"`, starting bumpless from the initial input at the
/// initial output.
fn build_pid(
    s: &Scenario,
    p: &PidSection,
    start: crate::scenario::start::Start,
    actuator: Option<Actuator<f64>>,
    reference: f64,
) -> Result<Pid<f64>, ScenarioError> {
    let gains = PidGains::new(p.kp, p.ti.unwrap_or(f64::INFINITY), p.td.unwrap_or(0.0));
    let mut pid = pid_builder(gains, &p.options, start.sample_time, actuator)
        .build()
        .map_err(|e| err(s, e))?;
    pid.initialize_bumpless(reference, start.y0, start.u0);
    Ok(pid)
}

impl ControllerSpec for PidSection {
    const NAME: &'static str = "pid";
    const KEYS: &'static [&'static str] = &[
        "kp",
        "ti",
        "td",
        "n",
        "b",
        "c",
        "tt",
        "discretization",
        "anti_windup",
    ];
    const MINIMAL: &'static str = "kp = 1.0\n";

    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError> {
        read_pid(t)
    }

    fn build(&self, at: &ControllerContext<'_>) -> Result<ScenarioController, ScenarioError> {
        let (s, start) = (at.scenario, at.start);
        let w = s.controller.reference.unwrap_or(start.y0);
        let pid = build_pid(s, self, start, at.actuator, w)?;
        Ok(ScenarioController::Pid(Box::new(pid)))
    }
}
