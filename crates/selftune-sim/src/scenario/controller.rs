//! The controllers a scenario can name, behind enums (the estimators are
//! [`super::estimator`]'s).
//!
//! One dispatch style for the whole scenario layer: an enum with one variant
//! per implementation and [`delegate!`](super::delegate) forwarding each trait
//! method to the variant (static dispatch, no allocation per step).

use super::start::Start;
use selftune_control::{Action, ControlConfigError};
use selftune_control::{
    Actuator, B0Projection, B0Sign, Design, DesignInput, DesignSetup, FallbackPolicy, Gmv, Gpc, Pi,
    PolePlacement, SelfTuningRegulator, UStar, WarmUp,
};
use selftune_control::{DirectMv, LeadingCoefficient};
use selftune_core::{
    ArxOrders, Controller, ControllerError, ControllerErrorKind, Diagnostics, Estimator, Freeze,
    Health, OperatingPoint,
};

use super::{
    build_estimator, AdaptationKind, B0SignKind, ControllerLaw, DirectMvSection, EstimatorSection,
    FallbackKind, ForgettingEstimator, GmvSection, GpcSection, Prior, RegulatorSection, Scenario,
    ScenarioError, ScenarioEstimator, UStarKind, VariablesKind,
};

/// The adaptive designs a scenario can name.
#[derive(Debug)]
#[non_exhaustive]
// `Gmv` inline (its law is the hot path; one regulator holds one design)
#[allow(clippy::large_enum_variant)]
pub enum ScenarioDesign {
    /// Generalized minimum variance (ρ = 0: minimum variance).
    Gmv(Gmv<f64>),
    /// Indirect pole placement with integral action.
    PolePlacement(Box<PolePlacement>),
    /// Generalized predictive control on the incremental model.
    Gpc(Box<Gpc<f64>>),
}

macro_rules! design {
    ($self:expr, $d:ident => $e:expr) => {
        super::delegate!($self, ScenarioDesign { Gmv, PolePlacement, Gpc }, $d => $e)
    };
}

impl Design<f64> for ScenarioDesign {
    fn start(&mut self, setup: &DesignSetup<f64>) -> Result<(), ControlConfigError> {
        design!(self, d => d.start(setup))
    }
    fn compute(&mut self, input: &DesignInput<'_, f64>) -> Action<f64> {
        design!(self, d => d.compute(input))
    }
    fn applied(&mut self, v: f64) {
        design!(self, d => d.applied(v))
    }
    fn reset(&mut self) {
        design!(self, d => d.reset())
    }
    fn control_penalty(&self) -> Option<f64> {
        design!(self, d => d.control_penalty())
    }
}

/// The self-tuning regulator a scenario builds.
pub type ScenarioRegulator = SelfTuningRegulator<ScenarioEstimator, ScenarioDesign, f64>;

/// The self-tuning regulator of a supervisor that bounds the forgetting
/// factor while excitation is poor (`on_poor_excitation =
/// "bound-forgetting"`): its estimator has λ by type.
pub type ForgettingRegulator = SelfTuningRegulator<ForgettingEstimator, ScenarioDesign, f64>;

/// The feedback controller a scenario builds.
#[non_exhaustive]
pub enum ScenarioController {
    /// A self-tuning regulator.
    Regulator(Box<ScenarioRegulator>),
    /// A fixed-gain PI.
    Pi(Box<Pi<f64>>),
    /// A self-tuning regulator inside the supervisor, with a PI backup (`[supervisor]`).
    Supervised(Box<selftune_control::supervisor::Supervised<ScenarioRegulator, Pi<f64>>>),
    /// A self-tuning regulator whose estimator has a forgetting factor, to be
    /// supervised with bounded forgetting (what `[supervisor]` wraps into
    /// [`SupervisedForgetting`](Self::SupervisedForgetting)).
    ForgettingRegulator(Box<ForgettingRegulator>),
    /// A self-tuning regulator inside the supervisor with a PI backup, bounding
    /// its estimator's forgetting factor while excitation is poor.
    SupervisedForgetting(
        Box<selftune_control::supervisor::Supervised<ForgettingRegulator, Pi<f64>>>,
    ),
    /// The direct self-tuner.
    DirectMv(Box<DirectMv<ScenarioEstimator, f64>>),
    /// Output model-reference adaptive control (`kind = "mrac"`).
    Mrac(Box<selftune_control::mrac::Mrac<f64>>),
    /// State-feedback model-reference adaptive control (`law = "state-feedback"`).
    StateMrac(Box<selftune_control::mrac::StateFeedbackMrac<f64>>),
    /// A fixed-gain PID (`kind = "pid"`).
    Pid(Box<selftune_control::Pid<f64>>),
    /// The relay auto-tuner (`kind = "autotune"`).
    Autotune(Box<selftune_control::autotune::Autotuner>),
}

macro_rules! ctrl {
    ($self:expr, $c:ident => $e:expr) => {
        super::delegate!($self, ScenarioController { Regulator, Pi, Supervised, ForgettingRegulator, SupervisedForgetting, DirectMv, Mrac, StateMrac, Pid, Autotune }, $c => $e)
    };
}

impl core::fmt::Debug for ScenarioController {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ScenarioController::Regulator(r) => f
                .debug_struct("Regulator")
                .field("orders", &r.orders())
                .field("samples", &r.samples())
                .finish_non_exhaustive(),
            ScenarioController::Pi(p) => p.fmt(f),
            ScenarioController::Pid(p) => p.fmt(f),
            ScenarioController::Autotune(a) => a.report().fmt(f),
            ScenarioController::ForgettingRegulator(r) => f
                .debug_struct("ForgettingRegulator")
                .field("orders", &r.orders())
                .field("samples", &r.samples())
                .finish_non_exhaustive(),
            ScenarioController::Supervised(s) => f
                .debug_struct("Supervised")
                .field("state", &s.state())
                .field("counts", &s.counts())
                .finish_non_exhaustive(),
            ScenarioController::SupervisedForgetting(s) => f
                .debug_struct("Supervised")
                .field("state", &s.state())
                .field("counts", &s.counts())
                .finish_non_exhaustive(),
            ScenarioController::DirectMv(c) => f
                .debug_struct("DirectMv")
                .field("orders", &c.orders())
                .field("samples", &c.samples())
                .finish_non_exhaustive(),
            ScenarioController::Mrac(c) => c.fmt(f),
            ScenarioController::StateMrac(c) => c.fmt(f),
        }
    }
}

/// The error of a [`ScenarioController`]: the kind and a one-line cause.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct ControllerFailure {
    /// The kind.
    pub kind: ControllerErrorKind,
    /// The cause.
    pub message: String,
}

impl ControllerError for ControllerFailure {
    fn kind(&self) -> ControllerErrorKind {
        self.kind
    }
}

fn failure<E: ControllerError + core::fmt::Display>(e: E) -> ControllerFailure {
    ControllerFailure {
        kind: e.kind(),
        message: e.to_string(),
    }
}

impl Controller for ScenarioController {
    type Error = ControllerFailure;
    fn control(&mut self, reference: f64, measurement: f64) -> Result<f64, ControllerFailure> {
        ctrl!(self, c => c.control(reference, measurement).map_err(failure))
    }
    fn applied(&mut self, u: f64) {
        ctrl!(self, c => c.applied(u))
    }
    fn reset(&mut self) {
        ctrl!(self, c => c.reset())
    }
    fn health(&self) -> Health {
        ctrl!(self, c => c.health())
    }
    fn estimates(&self) -> &[f64] {
        ctrl!(self, c => c.estimates())
    }
    fn estimator_diagnostics(&self) -> Option<Diagnostics<f64>> {
        ctrl!(self, c => c.estimator_diagnostics())
    }
    fn model_orders(&self) -> Option<selftune_core::ArxOrders> {
        ctrl!(self, c => c.model_orders())
    }
    fn control_with_outputs(
        &mut self,
        reference: f64,
        measurement: f64,
        outputs: &[f64],
    ) -> Result<f64, ControllerFailure> {
        ctrl!(self, c => c.control_with_outputs(reference, measurement, outputs).map_err(failure))
    }
    fn estimate_names(&self) -> &[&'static str] {
        ctrl!(self, c => c.estimate_names())
    }
    fn signal_names(&self) -> &[&'static str] {
        ctrl!(self, c => c.signal_names())
    }
    fn signals(&self, out: &mut [f64]) {
        ctrl!(self, c => c.signals(out))
    }
    fn predicted_measurement(&mut self) -> Option<f64> {
        ctrl!(self, c => c.predicted_measurement())
    }
    fn weight_next_update(&mut self, weight: f64) -> bool {
        ctrl!(self, c => c.weight_next_update(weight))
    }
    fn measured_disturbances(&mut self, v: &[f64]) {
        ctrl!(self, c => c.measured_disturbances(v))
    }
    fn revise_measurement(&mut self, lag: usize, measurement: f64) -> bool {
        ctrl!(self, c => c.revise_measurement(lag, measurement))
    }
    fn measured_input(&mut self, u: f64) -> bool {
        ctrl!(self, c => c.measured_input(u))
    }
}

/// The model orders of an estimator section.
pub(crate) fn orders(s: &Scenario, e: &EstimatorSection) -> Result<ArxOrders, ScenarioError> {
    if let Some(inputs) = &s.estimator_inputs {
        return inputs
            .arx_orders(e.na, e.nc(), e.constant)
            .map_err(|err| s.error_at("estimator.inputs", err));
    }
    ArxOrders::armax(e.na, e.nb, e.nc(), e.nk)
        .map(|o| o.with_constant(e.constant))
        .map_err(|err| s.error_at("estimator", err.to_string()))
}

/// Input 0's part of MISO `orders` (the same orders for one input).
pub(crate) fn siso_orders(s: &Scenario, orders: ArxOrders) -> Result<ArxOrders, ScenarioError> {
    if orders.is_siso() {
        return Ok(orders);
    }
    ArxOrders::armax(orders.na(), orders.nb(), orders.nc(), orders.nk())
        .map(|o| o.with_constant(orders.has_constant()))
        .map_err(|err| s.error_at("estimator", err.to_string()))
}

/// The names `a1…a_na, b0…b_{nb−1}, c1…c_nc(, bias)` of θ's entries.
pub fn parameter_names(orders: ArxOrders) -> Vec<String> {
    (0..orders.n_parameters())
        .map(|i| orders.parameter_name(i).to_string())
        .collect()
}

fn scenario_estimator(
    s: &Scenario,
    e: &EstimatorSection,
    n: usize,
    prior: &Prior,
) -> Result<ScenarioEstimator, ScenarioError> {
    build_estimator(e, n, prior).map_err(|err| s.error_at("estimator", err.to_string()))
}

fn control_error(s: &Scenario, e: ControlConfigError) -> ScenarioError {
    s.error_at("controller", e.to_string())
}

/// The actuator of `[controller]` (`limits`, `rate_limit`), if limited.
fn actuator(s: &Scenario, start: Start) -> Result<Option<Actuator<f64>>, ScenarioError> {
    let Some((lo, hi)) = start.limits else {
        return Ok(None);
    };
    let mut a =
        Actuator::new(lo, hi).map_err(|err| s.error_at("controller.limits", err.to_string()))?;
    if let Some(rate) = s.controller.rate_limit {
        a = a
            .with_rate_limit(rate * start.sample_time)
            .map_err(|err| s.error_at("controller.rate_limit", err.to_string()))?;
    }
    Ok(Some(a))
}

/// Builds the feedback controller of `[controller]` (not open loop).
pub(crate) fn build_controller(
    s: &Scenario,
    start: Start,
    prior: &Prior,
) -> Result<ScenarioController, ScenarioError> {
    let actuator = actuator(s, start)?;
    let (design, regulator) = match &s.controller.law {
        ControllerLaw::Pi(p) => {
            let mut b = Pi::builder(p.kp, p.ti, start.sample_time).bias(start.u0);
            if let Some(tt) = p.tracking_time {
                b = b.tracking_time(tt);
            }
            if let Some(a) = actuator {
                b = b.actuator(a);
            }
            let pi = b.build().map_err(|err| control_error(s, err))?;
            return Ok(ScenarioController::Pi(Box::new(pi)));
        }
        ControllerLaw::Gmv { law, regulator } => (gmv(s, law, start)?, regulator),
        ControllerLaw::Mv { law, regulator } => (gmv(s, law, start)?, regulator),
        ControllerLaw::PolePlacement { poles, regulator } => {
            let mut b = PolePlacement::builder();
            if let Some(p) = poles {
                b = b
                    .closed_loop_poles(p)
                    .map_err(|err| s.error_at("controller.poles", err.to_string()))?;
            }
            let law = b.build().map_err(|err| control_error(s, err))?;
            (ScenarioDesign::PolePlacement(Box::new(law)), regulator)
        }
        ControllerLaw::Gpc { law, regulator } => (gpc(s, law, start)?, regulator),
        ControllerLaw::DirectMv(d) => return direct_mv(s, d, actuator, start, prior),
        ControllerLaw::Mrac(m) => return super::mrac::build_mrac(s, m, start.sample_time),
        ControllerLaw::Pid(p) => {
            let w = s.controller.reference.unwrap_or(start.y0);
            let pid = super::autotune::build_pid(s, p, start, actuator, w)?;
            return Ok(ScenarioController::Pid(Box::new(pid)));
        }
        ControllerLaw::Autotune(a) => {
            let tuner = super::autotune::build_autotune(s, a, start, actuator)?;
            return Ok(ScenarioController::Autotune(Box::new(tuner)));
        }
        ControllerLaw::OpenLoop { .. } => {
            return Err(s.error_at("controller.kind", "an open loop has no controller"))
        }
    };
    let e = s
        .estimator
        .as_ref()
        .ok_or_else(|| s.error_at("controller.kind", "needs an [estimator] section"))?;
    let orders = orders(s, e)?;
    let estimator = scenario_estimator(s, e, orders.n_parameters(), prior)?;
    let parts = (orders, design, regulator, actuator, start);
    let estimator = match estimator.with_forgetting() {
        Ok(estimator) if s.bounds_forgetting() => {
            let reg = self_tuning(s, estimator, parts)?;
            return Ok(ScenarioController::ForgettingRegulator(Box::new(reg)));
        }
        Ok(estimator) => estimator.into_inner(),
        // with bounded forgetting, the supervisor refuses the kind, naming it
        Err(estimator) => estimator,
    };
    let reg = self_tuning(s, estimator, parts)?;
    Ok(ScenarioController::Regulator(Box::new(reg)))
}

/// What a self-tuning regulator is built of, besides its estimator.
type RegulatorParts<'a> = (
    ArxOrders,
    ScenarioDesign,
    &'a RegulatorSection,
    Option<Actuator<f64>>,
    Start,
);

/// The self-tuning regulator of `[controller]` around `estimator`.
fn self_tuning<E: Estimator<f64> + Freeze<f64>>(
    s: &Scenario,
    estimator: E,
    (orders, design, regulator, actuator, start): RegulatorParts<'_>,
) -> Result<SelfTuningRegulator<E, ScenarioDesign, f64>, ScenarioError> {
    let b = SelfTuningRegulator::builder(orders, estimator, design)
        .initial_input(start.u0)
        .initial_output(start.y0);
    let b = configure_regulator(s, b, regulator, actuator, start)?;
    let mut reg = b.build().map_err(|err| control_error(s, err))?;
    if regulator.adaptation == Some(AdaptationKind::Frozen) {
        reg.set_adaptation(false);
    }
    Ok(reg)
}

/// The direct self-tuner of `[controller] kind = "direct-mv"`, with the
/// estimator of `[estimator]` for its `ns + nr (− 1)` parameters.
fn direct_mv(
    s: &Scenario,
    d: &DirectMvSection,
    actuator: Option<Actuator<f64>>,
    start: Start,
    prior: &Prior,
) -> Result<ScenarioController, ScenarioError> {
    let e = s
        .estimator
        .as_ref()
        .ok_or_else(|| s.error_at("controller.kind", "needs an [estimator] section"))?;
    let estimator = scenario_estimator(s, e, d.n_parameters(), prior)?;
    let leading = match (d.estimate_r0, d.beta0) {
        (false, Some(b)) => LeadingCoefficient::Fixed(b),
        _ => LeadingCoefficient::Estimated,
    };
    let mut b = DirectMv::builder(estimator)
        .orders(d.nr, d.ns, d.d)
        .leading(leading)
        .initial_input(start.u0)
        .initial_output(start.y0);
    if let Some(a) = actuator {
        b = b.actuator(a);
    }
    let c = b.build().map_err(|err| control_error(s, err))?;
    Ok(ScenarioController::DirectMv(Box::new(c)))
}

/// The GMV law of `[controller]` (`mv`: ρ = 0).
fn gmv(s: &Scenario, law: &GmvSection, start: Start) -> Result<ScenarioDesign, ScenarioError> {
    let strategy = match law.u_star {
        Some(UStarKind::Fixed) => UStar::Fixed(law.u_star_value.unwrap_or(start.u0)),
        Some(UStarKind::Filtered) => {
            let tau = law.u_star_time_constant.unwrap_or(1.0);
            UStar::LowPass {
                smoothing: (start.sample_time / tau).min(1.0),
            }
        }
        _ => UStar::Model,
    };
    let law = Gmv::builder()
        .control_penalty(law.control_penalty.unwrap_or(0.0))
        .u_star(strategy)
        .build()
        .map_err(|err| control_error(s, err))?;
    Ok(ScenarioDesign::Gmv(law))
}

/// The GPC law of `[controller]`: its horizons and move penalty, the
/// reference trajectory's time constant converted to samples, and the
/// actuator's limits (`rate_limit` per second → per sample) as its QP
/// constraints, integrated from the initial input.
fn gpc(s: &Scenario, law: &GpcSection, start: Start) -> Result<ScenarioDesign, ScenarioError> {
    let mut b = Gpc::builder()
        .horizons(law.n1.unwrap_or(1), law.n2.unwrap_or(10))
        .control_horizon(law.nu.unwrap_or(1))
        .move_penalty(law.move_penalty.unwrap_or(0.0))
        .t_filter(law.t_filter.unwrap_or(false))
        .initial_input_level(start.u0);
    if let Some(tau) = law.reference_time_constant {
        b = b.reference_time_constant(tau / start.sample_time);
    }
    if let Some((lo, hi)) = start.limits {
        b = b.input_limits(lo, hi);
    }
    if let Some(rate) = s.controller.rate_limit {
        b = b.rate_limit(rate * start.sample_time);
    }
    let law = b.build().map_err(|err| control_error(s, err))?;
    Ok(ScenarioDesign::Gpc(Box::new(law)))
}

type RegulatorBuilder<E> = selftune_control::SelfTuningRegulatorBuilder<E, ScenarioDesign, f64>;

/// The regulator's keys of `[controller]`.
fn configure_regulator<E: Estimator<f64>>(
    s: &Scenario,
    mut b: RegulatorBuilder<E>,
    r: &RegulatorSection,
    actuator: Option<Actuator<f64>>,
    start: Start,
) -> Result<RegulatorBuilder<E>, ScenarioError> {
    b = b.incremental(r.incremental);
    if r.variables == Some(VariablesKind::Deviation) {
        let op = OperatingPoint::new(start.y0, start.u0)
            .map_err(|err| s.error_at("controller.variables", err.to_string()))?;
        b = b.operating_point(op);
    }
    if let Some(a) = actuator {
        b = b.actuator(a);
    }
    if let Some(sign) = r.b0_sign {
        let sign = match sign {
            B0SignKind::Positive => B0Sign::Positive,
            B0SignKind::Negative => B0Sign::Negative,
            B0SignKind::Free => B0Sign::Free,
        };
        let p = B0Projection::new(sign, r.b0_min.unwrap_or(0.0))
            .map_err(|err| s.error_at("controller.b0_min", err.to_string()))?;
        b = b.b0_projection(p);
    }
    if r.fallback == Some(FallbackKind::UStar) {
        b = b.fallback(FallbackPolicy::UStar);
    }
    if let Some(close_at) = r.close_at {
        let samples = (close_at / start.sample_time).round() as u64;
        let w = WarmUp::hold(samples, start.u0)
            .map_err(|err| s.error_at("controller.close_at", err.to_string()))?;
        b = b.warm_up(w);
    }
    Ok(b)
}
