//! The estimators and controllers a scenario can name, behind enums.

use selftune_control::{Action, ControlConfigError};
use selftune_control::{
    Actuator, B0Projection, B0Sign, Design, DesignInput, DesignSetup, FallbackPolicy, Gmv, Pi,
    PolePlacement, SelfTuningRegulator, UStar, WarmUp,
};
use selftune_core::{
    ArxOrders, Controller, ControllerError, ControllerErrorKind, Diagnostics, Estimator, Health,
    OperatingPoint,
};
use selftune_rls::{
    BuildError, CovarianceUpdate, Forgetting, KalmanEstimator, NormalizedGradient, Rls, RlsError,
    UdRls,
};

use super::{EstimatorSection, Scenario, ScenarioError};

/// Any estimator of `selftune-rls` (they share the error type).
pub type BoxedEstimator = Box<dyn Estimator<f64, Error = RlsError> + Send>;

/// The adaptive designs a scenario can name.
#[derive(Debug)]
#[non_exhaustive]
pub enum ScenarioDesign {
    /// Generalized minimum variance (ρ = 0: minimum variance).
    Gmv(Gmv<f64>),
    /// Indirect pole placement with integral action.
    PolePlacement(Box<PolePlacement>),
}

macro_rules! design {
    ($self:expr, $d:ident => $e:expr) => {
        match $self {
            ScenarioDesign::Gmv($d) => $e,
            ScenarioDesign::PolePlacement($d) => $e,
        }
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
pub type ScenarioRegulator = SelfTuningRegulator<BoxedEstimator, ScenarioDesign, f64>;

/// The feedback controller a scenario builds.
#[non_exhaustive]
pub enum ScenarioController {
    /// A self-tuning regulator.
    Regulator(Box<ScenarioRegulator>),
    /// A fixed-gain PI.
    Pi(Box<Pi<f64>>),
}

macro_rules! ctrl {
    ($self:expr, $c:ident => $e:expr) => {
        match $self {
            ScenarioController::Regulator($c) => $e,
            ScenarioController::Pi($c) => $e,
        }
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
}

/// The model orders of an estimator section.
pub(crate) fn orders(s: &Scenario, e: &EstimatorSection) -> Result<ArxOrders, ScenarioError> {
    ArxOrders::new(e.na, e.nb, e.nk)
        .map(|o| o.with_constant(e.constant))
        .map_err(|err| s.error_at("estimator", err.to_string()))
}

/// The names `a1…a_na, b0…b_{nb−1}(, c)`.
pub fn parameter_names(orders: ArxOrders) -> Vec<String> {
    let mut names: Vec<String> = (1..=orders.na()).map(|i| format!("a{i}")).collect();
    names.extend((0..orders.nb()).map(|j| format!("b{j}")));
    if orders.has_constant() {
        names.push("c".into());
    }
    names
}

/// The prior of an estimator: θ₀ and P₀ (row-major), from the scenario or an identification run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Prior {
    /// θ₀.
    pub theta0: Option<Vec<f64>>,
    /// P₀, row-major `n × n`.
    pub p0: Option<Vec<f64>>,
}

/// Builds the estimator an `[estimator]` section describes, for `n` parameters,
/// with a prior that overrides the section's `theta0`/`p0`.
///
/// Defaults: λ = 1, P₀ = 1000·I (`p0`), θ₀ = 0. `kalman` uses `r1` (0) as
/// the random-walk variance of every parameter and `r2` (1) as the
/// measurement variance; `ngrad` uses `gain` (0.5) and `normalization_bias` (1).
///
/// # Errors
///
/// The estimator crate's [`BuildError`] for an option it refuses, or an
/// unknown `kind`.
pub fn build_estimator(
    e: &EstimatorSection,
    n: usize,
    prior: &Prior,
) -> Result<BoxedEstimator, BuildError> {
    let theta0 = prior.theta0.clone().or_else(|| e.theta0.clone());
    let p0 = prior.p0.clone();
    let alpha = e.p0.unwrap_or(1000.0);
    match e.kind.as_str() {
        "rls" => {
            let mut b = Rls::builder(n);
            if let Some(l) = e.forgetting_factor {
                b = b.forgetting_factor(l);
            }
            if let Some(t) = &theta0 {
                b = b.initial_parameters(t);
            }
            b = match &p0 {
                Some(p0) => b.initial_covariance(p0),
                None => b.initial_covariance_scalar(alpha),
            };
            if let Some(form) = e.covariance_update.as_deref() {
                b = b.covariance_update(match form {
                    "joseph" => CovarianceUpdate::Joseph,
                    "symmetric" => CovarianceUpdate::Symmetrized,
                    _ => CovarianceUpdate::Standard,
                });
            }
            if e.forgetting.as_deref() == Some("directional") {
                b = b.forgetting(Forgetting::Directional);
            }
            if let Some(t) = e.trace_bound {
                b = b.trace_bound(t);
            }
            if let Some(t) = e.constant_trace {
                b = b.constant_trace(t);
            }
            if let Some(w) = e.dead_zone {
                b = b.dead_zone(w);
            }
            Ok(Box::new(b.build()?))
        }
        "ud" => {
            let mut b = UdRls::builder(n);
            if let Some(l) = e.forgetting_factor {
                b = b.forgetting_factor(l);
            }
            if let Some(t) = &theta0 {
                b = b.initial_parameters(t);
            }
            b = match &p0 {
                Some(p0) => b.initial_covariance(p0),
                None => b.initial_covariance_scalar(alpha),
            };
            Ok(Box::new(b.build()?))
        }
        "kalman" => {
            let mut b = KalmanEstimator::builder(n)
                .process_noise_scalar(e.r1.unwrap_or(0.0))
                .measurement_variance(e.r2.unwrap_or(1.0));
            if let Some(t) = &theta0 {
                b = b.initial_parameters(t);
            }
            b = match &p0 {
                Some(p0) => b.initial_covariance(p0),
                None => b.initial_covariance_scalar(alpha),
            };
            Ok(Box::new(b.build()?))
        }
        "ngrad" => {
            let mut b = NormalizedGradient::builder(n)
                .adaptation_gain(e.gain.unwrap_or(0.5))
                .normalization_bias(e.normalization_bias.unwrap_or(1.0));
            if let Some(t) = &theta0 {
                b = b.initial_parameters(t);
            }
            Ok(Box::new(b.build()?))
        }
        _ => Err(BuildError::InvalidOption {
            field: "kind",
            reason: "unknown estimator kind (expected rls, ud, kalman or ngrad)",
        }),
    }
}

fn scenario_estimator(
    s: &Scenario,
    e: &EstimatorSection,
    n: usize,
    prior: &Prior,
) -> Result<BoxedEstimator, ScenarioError> {
    build_estimator(e, n, prior).map_err(|err| s.error_at("estimator", err.to_string()))
}

/// What the controller needs to know about the start of the run.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Start {
    pub y0: f64,
    pub u0: f64,
    pub sample_time: f64,
    pub limits: Option<(f64, f64)>,
}

fn control_error(s: &Scenario, e: ControlConfigError) -> ScenarioError {
    s.error_at("controller", e.to_string())
}

/// Builds the feedback controller of `[controller]`.
pub(crate) fn build_controller(
    s: &Scenario,
    start: Start,
    prior: &Prior,
) -> Result<ScenarioController, ScenarioError> {
    let c = &s.controller;
    let kind = c.kind.as_str();
    let actuator = match start.limits {
        Some((lo, hi)) => {
            let mut a = Actuator::new(lo, hi)
                .map_err(|err| s.error_at("controller.limits", err.to_string()))?;
            if let Some(rate) = c.rate_limit {
                a = a
                    .with_rate_limit(rate * start.sample_time)
                    .map_err(|err| s.error_at("controller.rate_limit", err.to_string()))?;
            }
            Some(a)
        }
        None => None,
    };
    if kind == "pi" {
        let kp =
            c.kp.ok_or_else(|| s.error_at("controller.kind", "a PI needs `kp`"))?;
        let ti =
            c.ti.ok_or_else(|| s.error_at("controller.kind", "a PI needs `ti`"))?;
        let mut b = Pi::builder(kp, ti, start.sample_time).bias(start.u0);
        if let Some(tt) = c.tracking_time {
            b = b.tracking_time(tt);
        }
        if let Some(a) = actuator {
            b = b.actuator(a);
        }
        let pi = b.build().map_err(|err| control_error(s, err))?;
        return Ok(ScenarioController::Pi(Box::new(pi)));
    }
    let e = s
        .estimator
        .as_ref()
        .ok_or_else(|| s.error_at("controller.kind", "needs an [estimator] section"))?;
    let orders = orders(s, e)?;
    let design = match kind {
        "gmv" | "mv" => {
            let rho = if kind == "mv" {
                0.0
            } else {
                c.control_penalty.unwrap_or(0.0)
            };
            let strategy = match c.u_star.as_deref() {
                Some("fixed") => UStar::Fixed(c.u_star_value.unwrap_or(start.u0)),
                Some("filtered") => {
                    let tau = c.u_star_time_constant.unwrap_or(1.0);
                    UStar::LowPass {
                        smoothing: (start.sample_time / tau).min(1.0),
                    }
                }
                _ => UStar::Model,
            };
            let law = Gmv::builder()
                .control_penalty(rho)
                .u_star(strategy)
                .build()
                .map_err(|err| control_error(s, err))?;
            ScenarioDesign::Gmv(law)
        }
        "pole-placement" => {
            let mut b = PolePlacement::builder();
            if let Some(p) = &c.poles {
                b = b
                    .closed_loop_poles(p)
                    .map_err(|err| s.error_at("controller.poles", err.to_string()))?;
            }
            ScenarioDesign::PolePlacement(Box::new(b.build().map_err(|err| control_error(s, err))?))
        }
        other => {
            return Err(s.error_at(
                "controller.kind",
                format!("the controller \"{other}\" is not available in this build"),
            ))
        }
    };
    let estimator = scenario_estimator(s, e, orders.n_parameters(), prior)?;
    let mut b = SelfTuningRegulator::builder(orders, estimator, design)
        .initial_input(start.u0)
        .initial_output(start.y0)
        .incremental(c.incremental.unwrap_or(false));
    if c.variables.as_deref() == Some("deviation") {
        let op = OperatingPoint::new(start.y0, start.u0)
            .map_err(|err| s.error_at("controller.variables", err.to_string()))?;
        b = b.operating_point(op);
    }
    if let Some(a) = actuator {
        b = b.actuator(a);
    }
    if let Some(sign) = c.b0_sign.as_deref() {
        let sign = match sign {
            "positive" => B0Sign::Positive,
            "negative" => B0Sign::Negative,
            _ => B0Sign::Free,
        };
        let p = B0Projection::new(sign, c.b0_min.unwrap_or(0.0))
            .map_err(|err| s.error_at("controller.b0_min", err.to_string()))?;
        b = b.b0_projection(p);
    }
    if c.fallback.as_deref() == Some("u-star") {
        b = b.fallback(FallbackPolicy::UStar);
    }
    if let Some(close_at) = c.close_at {
        let samples = (close_at / start.sample_time).round() as u64;
        let w = WarmUp::hold(samples, start.u0)
            .map_err(|err| s.error_at("controller.close_at", err.to_string()))?;
        b = b.warm_up(w);
    }
    let reg = b.build().map_err(|err| control_error(s, err))?;
    Ok(ScenarioController::Regulator(Box::new(reg)))
}
