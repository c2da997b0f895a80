//! The estimators and controllers a scenario can name, behind enums.
//!
//! One dispatch style for the whole scenario layer: an enum with one variant
//! per implementation and [`delegate!`](super::delegate) forwarding each trait
//! method to the variant (static dispatch, no allocation per step).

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
use selftune_rls::{
    defaults, BuildError, CovarianceReset, CovarianceUpdate, Els, Forgetting, KalmanEstimator,
    NormalizedGradient, ParameterSet, Rls, RlsError, Rml, UdRls, WindowRls,
};

use super::{
    AdaptationKind, ArmaxEstimatorSection, B0SignKind, ControllerLaw, CovarianceForm,
    DirectMvSection, EstimatorMethod, EstimatorSection, FallbackKind, ForgettingKind, GmvSection,
    GpcSection, KalmanSection, NgradSection, RegulatorSection, RlsSection, Scenario, ScenarioError,
    UStarKind, UdSection, VariablesKind, WindowFormKind, WindowSection,
};

/// The estimators a scenario can name (they share the error type [`RlsError`]).
#[derive(Debug, Clone)]
#[non_exhaustive]
pub enum ScenarioEstimator {
    /// Recursive least squares.
    Rls(Box<Rls<f64>>),
    /// Bierman's UD-factorized RLS.
    Ud(Box<UdRls<f64>>),
    /// Kalman-filter estimation.
    Kalman(Box<KalmanEstimator<f64>>),
    /// The normalized gradient.
    Ngrad(Box<NormalizedGradient<f64>>),
    /// Finite-history (sliding-window) least squares.
    Window(Box<WindowRls<f64>>),
    /// Extended least squares (ARMAX).
    Els(Box<Els<f64>>),
    /// Recursive maximum likelihood (ARMAX).
    Rml(Box<Rml<f64>>),
}

macro_rules! estimator {
    ($self:expr, $e:ident => $body:expr) => {
        super::delegate!($self, ScenarioEstimator { Rls, Ud, Kalman, Ngrad, Window, Els, Rml }, $e => $body)
    };
}

impl Estimator<f64> for ScenarioEstimator {
    type Error = RlsError;
    fn update(&mut self, phi: &[f64], y: f64) -> Result<f64, RlsError> {
        estimator!(self, e => e.update(phi, y))
    }
    fn parameters(&self) -> &[f64] {
        estimator!(self, e => e.parameters())
    }
    fn reset(&mut self) {
        estimator!(self, e => e.reset())
    }
    fn n_parameters(&self) -> usize {
        estimator!(self, e => e.n_parameters())
    }
    fn n_regressors(&self) -> usize {
        estimator!(self, e => e.n_regressors())
    }
    fn predict(&self, phi: &[f64]) -> f64 {
        estimator!(self, e => e.predict(phi))
    }
    fn residual(&self, phi: &[f64], y: f64) -> f64 {
        estimator!(self, e => e.residual(phi, y))
    }
    fn diagnostics(&self) -> Diagnostics<f64> {
        estimator!(self, e => e.diagnostics())
    }
    fn update_weighted(&mut self, phi: &[f64], y: f64, weight: f64) -> Result<f64, RlsError> {
        estimator!(self, e => e.update_weighted(phi, y, weight))
    }
    fn weighting(&self) -> selftune_core::Weighting {
        estimator!(self, e => e.weighting())
    }
}

/// Every estimator a scenario names can freeze (the normalized gradient has
/// no covariance, so the enum does not implement `Covariance`).
impl Freeze<f64> for ScenarioEstimator {
    fn set_adaptation(&mut self, enabled: bool) {
        estimator!(self, e => e.set_adaptation(enabled))
    }
    fn adaptation_enabled(&self) -> bool {
        estimator!(self, e => e.adaptation_enabled())
    }
}

/// The forgetting factor of the kinds that have one (rls, ud, els, rml);
/// the others (kalman, ngrad, window) report 1 and refuse every value (the
/// scenario reader refuses `on_poor_excitation = "bound-forgetting"` for them).
impl selftune_core::Forgetting<f64> for ScenarioEstimator {
    fn forgetting_factor(&self) -> f64 {
        match self {
            Self::Rls(e) => selftune_core::Forgetting::forgetting_factor(e.as_ref()),
            Self::Ud(e) => selftune_core::Forgetting::forgetting_factor(e.as_ref()),
            Self::Els(e) => selftune_core::Forgetting::forgetting_factor(e.as_ref()),
            Self::Rml(e) => selftune_core::Forgetting::forgetting_factor(e.as_ref()),
            Self::Kalman(_) | Self::Ngrad(_) | Self::Window(_) => 1.0,
        }
    }
    fn set_forgetting_factor(&mut self, lambda: f64) -> Result<(), RlsError> {
        match self {
            Self::Rls(e) => selftune_core::Forgetting::set_forgetting_factor(e.as_mut(), lambda),
            Self::Ud(e) => selftune_core::Forgetting::set_forgetting_factor(e.as_mut(), lambda),
            Self::Els(e) => selftune_core::Forgetting::set_forgetting_factor(e.as_mut(), lambda),
            Self::Rml(e) => selftune_core::Forgetting::set_forgetting_factor(e.as_mut(), lambda),
            Self::Kalman(_) | Self::Ngrad(_) | Self::Window(_) => {
                Err(RlsError::InvalidForgettingFactor { value: lambda })
            }
        }
    }
}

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

/// The feedback controller a scenario builds.
#[non_exhaustive]
pub enum ScenarioController {
    /// A self-tuning regulator.
    Regulator(Box<ScenarioRegulator>),
    /// A fixed-gain PI.
    Pi(Box<Pi<f64>>),
    /// A self-tuning regulator inside the supervisor, with a PI backup (`[supervisor]`).
    Supervised(Box<selftune_control::supervisor::Supervised<ScenarioRegulator, Pi<f64>>>),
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
        super::delegate!($self, ScenarioController { Regulator, Pi, Supervised, DirectMv, Mrac, StateMrac, Pid, Autotune }, $c => $e)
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
            ScenarioController::Supervised(s) => f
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

/// The prior of an estimator: θ₀ and P₀ (row-major), from the scenario or an identification run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Prior {
    /// θ₀.
    pub theta0: Option<Vec<f64>>,
    /// P₀, row-major `n × n`.
    pub p0: Option<Vec<f64>>,
}

/// The projection set of the keys `projection_radius` (a ball around θ₀:
/// the prior's, `theta0` or zeros) or `projection_lower`/`projection_upper`
/// (a box), the same for every estimator kind that takes one.
fn projection_set(
    radius: Option<f64>,
    bounds: &Option<(Vec<f64>, Vec<f64>)>,
    theta0: Option<&[f64]>,
    n: usize,
) -> Option<ParameterSet<f64>> {
    if let Some(radius) = radius {
        let zeros = vec![0.0; n];
        return Some(ParameterSet::ball(theta0.unwrap_or(&zeros), radius));
    }
    bounds
        .as_ref()
        .map(|(lower, upper)| ParameterSet::box_set(lower, upper))
}

/// Builds the estimator an `[estimator]` section describes, for `n` parameters,
/// with a prior that overrides the section's `theta0`/`p0`.
///
/// A key the section leaves out takes the library's default, from
/// [`selftune_rls::defaults`] (the same as the estimator's builder): λ = 1,
/// P₀ = 10⁴·I, θ₀ = 0; `kalman` R1 = 0.1·I, R2 = 1; `ngrad` γ = 1, bias = ε;
/// `window` L = 200, no prior.
///
/// # Errors
///
/// The estimator crate's [`BuildError`] for an option it refuses.
pub fn build_estimator(
    e: &EstimatorSection,
    n: usize,
    prior: &Prior,
) -> Result<ScenarioEstimator, BuildError> {
    let theta0 = prior.theta0.as_deref().or(e.theta0.as_deref());
    let p0 = |scalar: Option<f64>| match &prior.p0 {
        Some(p0) => Covariance::Matrix(p0),
        None => Covariance::Scalar(scalar.unwrap_or(defaults::INITIAL_COVARIANCE_SCALE)),
    };
    Ok(match &e.method {
        EstimatorMethod::Rls(r) => ScenarioEstimator::Rls(Box::new(rls(r, n, theta0, p0(r.p0))?)),
        EstimatorMethod::Ud(u) => ScenarioEstimator::Ud(Box::new(ud(u, n, theta0, p0(u.p0))?)),
        EstimatorMethod::Kalman(k) => {
            ScenarioEstimator::Kalman(Box::new(kalman(k, n, theta0, p0(k.p0))?))
        }
        EstimatorMethod::Ngrad(g) => ScenarioEstimator::Ngrad(Box::new(ngrad(g, n, theta0)?)),
        EstimatorMethod::Window(w) => {
            ScenarioEstimator::Window(Box::new(window(w, n, theta0, prior.p0.as_deref())?))
        }
        EstimatorMethod::Els(a) | EstimatorMethod::Rml(a) => armax(e, a, n, theta0, p0(a.p0))?,
    })
}

/// `kind = "rls"`.
fn rls(
    r: &RlsSection,
    n: usize,
    theta0: Option<&[f64]>,
    p0: Covariance<'_>,
) -> Result<Rls<f64>, BuildError> {
    let mut b = Rls::builder(n)
        .forgetting_factor(r.forgetting_factor.unwrap_or(defaults::FORGETTING_FACTOR));
    if let Some(t) = theta0 {
        b = b.initial_parameters(t);
    }
    b = match p0 {
        Covariance::Matrix(p) => b.initial_covariance(p),
        Covariance::Scalar(a) => b.initial_covariance_scalar(a),
    };
    if let Some(form) = r.covariance_update {
        b = b.covariance_update(match form {
            CovarianceForm::Joseph => CovarianceUpdate::Joseph,
            CovarianceForm::Symmetric => CovarianceUpdate::Symmetrized,
            CovarianceForm::Standard => CovarianceUpdate::Standard,
        });
    }
    if r.forgetting == Some(ForgettingKind::Directional) {
        b = b.forgetting(Forgetting::Directional);
    }
    if let Some(t) = r.trace_bound {
        b = b.trace_bound(t);
    }
    if let Some(t) = r.constant_trace {
        b = b.constant_trace(t);
    }
    if let Some((min, max)) = r.diagonal_bounds {
        b = b.diagonal_bounds(min, max);
    }
    if let Some(samples) = r.reset_every {
        b = b.covariance_reset(CovarianceReset::Every { samples });
    }
    if let Some(min_trace) = r.reset_below_trace {
        b = b.covariance_reset(CovarianceReset::WhenTraceBelow { min_trace });
    }
    if let Some(w) = r.dead_zone {
        b = b.dead_zone(w);
    }
    if let Some(set) = projection_set(r.projection_radius, &r.projection_box, theta0, n) {
        b = b.projection(set);
    }
    b.build()
}

/// `kind = "ud"`.
fn ud(
    u: &UdSection,
    n: usize,
    theta0: Option<&[f64]>,
    p0: Covariance<'_>,
) -> Result<UdRls<f64>, BuildError> {
    let mut b = UdRls::builder(n)
        .forgetting_factor(u.forgetting_factor.unwrap_or(defaults::FORGETTING_FACTOR));
    if let Some(t) = theta0 {
        b = b.initial_parameters(t);
    }
    b = match p0 {
        Covariance::Matrix(p) => b.initial_covariance(p),
        Covariance::Scalar(a) => b.initial_covariance_scalar(a),
    };
    if let Some(set) = projection_set(u.projection_radius, &u.projection_box, theta0, n) {
        b = b.projection(set);
    }
    b.build()
}

/// `kind = "kalman"`.
fn kalman(
    k: &KalmanSection,
    n: usize,
    theta0: Option<&[f64]>,
    p0: Covariance<'_>,
) -> Result<KalmanEstimator<f64>, BuildError> {
    let mut b = KalmanEstimator::builder(n)
        .process_noise_scalar(k.r1.unwrap_or(defaults::KALMAN_PROCESS_NOISE))
        .measurement_variance(k.r2.unwrap_or(defaults::KALMAN_MEASUREMENT_NOISE));
    if let Some(t) = theta0 {
        b = b.initial_parameters(t);
    }
    b = match p0 {
        Covariance::Matrix(p) => b.initial_covariance(p),
        Covariance::Scalar(a) => b.initial_covariance_scalar(a),
    };
    if let Some(set) = projection_set(k.projection_radius, &k.projection_box, theta0, n) {
        b = b.projection(set);
    }
    b.build()
}

/// `kind = "ngrad"`.
fn ngrad(
    g: &NgradSection,
    n: usize,
    theta0: Option<&[f64]>,
) -> Result<NormalizedGradient<f64>, BuildError> {
    let mut b = NormalizedGradient::builder(n)
        .adaptation_gain(g.gain.unwrap_or(defaults::GRADIENT_GAIN))
        .normalization_bias(
            g.normalization_bias
                .unwrap_or(defaults::GRADIENT_NORMALIZATION_BIAS),
        );
    if let Some(t) = theta0 {
        b = b.initial_parameters(t);
    }
    if let Some(set) = projection_set(g.projection_radius, &g.projection_box, theta0, n) {
        b = b.projection(set);
    }
    b.build()
}

/// `kind = "window"`: the prior is the diagonal of a P₀ matrix (WindowRls
/// takes a diagonal prior), or `p0·I`; none by default.
fn window(
    w: &WindowSection,
    n: usize,
    theta0: Option<&[f64]>,
    prior_p0: Option<&[f64]>,
) -> Result<WindowRls<f64>, BuildError> {
    let mut b =
        WindowRls::builder(n).window_length(w.window_length.unwrap_or(defaults::WINDOW_LENGTH));
    if let Some(t) = theta0 {
        b = b.initial_parameters(t);
    }
    b = match (prior_p0, w.p0) {
        (Some(p), _) => {
            let diag: Vec<f64> = (0..n).map(|i| p[i * n + i]).collect();
            b.prior_covariance_diagonal(&diag)
        }
        (None, Some(a)) => b.prior_covariance_scalar(a),
        (None, None) => b,
    };
    if let Some(c) = w.condition_threshold {
        b = b.condition_threshold(c);
    }
    if let Some(f) = w.form {
        b = b.form(match f {
            WindowFormKind::Auto => selftune_rls::WindowForm::Auto,
            WindowFormKind::Covariance => selftune_rls::WindowForm::Covariance,
            WindowFormKind::Factor => selftune_rls::WindowForm::Factor,
        });
    }
    b.build()
}

/// `kind = "els"` or `"rml"`: the ARMAX orders, then the shared keys.
fn armax(
    e: &EstimatorSection,
    a: &ArmaxEstimatorSection,
    n: usize,
    theta0: Option<&[f64]>,
    p0: Covariance<'_>,
) -> Result<ScenarioEstimator, BuildError> {
    let orders = ArxOrders::armax(e.na, e.nb, a.nc, e.nk)
        .map_err(|_| BuildError::InvalidOption {
            field: "nc",
            reason: "must be between 1 and 32",
        })?
        .with_constant(e.constant);
    if orders.n_parameters() != n {
        return Err(BuildError::LengthMismatch {
            field: "parameters",
            expected: orders.n_parameters(),
            found: n,
        });
    }
    let lambda = a.forgetting_factor.unwrap_or(defaults::FORGETTING_FACTOR);
    macro_rules! armax_builder {
        ($b:expr) => {{
            let mut b = $b.forgetting_factor(lambda);
            if let Some(t) = theta0 {
                b = b.initial_parameters(t);
            }
            b = match p0 {
                Covariance::Matrix(p) => b.initial_covariance(p),
                Covariance::Scalar(s) => b.initial_covariance_scalar(s),
            };
            if let Some(t) = a.trace_bound {
                b = b.trace_bound(t);
            }
            if let Some(w) = a.dead_zone {
                b = b.dead_zone(w);
            }
            b
        }};
    }
    if matches!(e.method, EstimatorMethod::Els(_)) {
        let mut b = armax_builder!(Els::builder(orders));
        if let Some(set) = projection_set(a.projection_radius, &a.projection_box, theta0, n) {
            b = b.projection(set);
        }
        Ok(ScenarioEstimator::Els(Box::new(b.build()?)))
    } else {
        let mut b = armax_builder!(Rml::builder(orders));
        if let Some(r) = a.stability_radius {
            b = b.stability_radius(r);
        }
        Ok(ScenarioEstimator::Rml(Box::new(b.build()?)))
    }
}

/// P₀ from the prior (a matrix) or the section (`p0·I`).
enum Covariance<'a> {
    Matrix(&'a [f64]),
    Scalar(f64),
}

fn scenario_estimator(
    s: &Scenario,
    e: &EstimatorSection,
    n: usize,
    prior: &Prior,
) -> Result<ScenarioEstimator, ScenarioError> {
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
    let b = SelfTuningRegulator::builder(orders, estimator, design)
        .initial_input(start.u0)
        .initial_output(start.y0);
    let b = configure_regulator(s, b, regulator, actuator, start)?;
    let mut reg = b.build().map_err(|err| control_error(s, err))?;
    if regulator.adaptation == Some(AdaptationKind::Frozen) {
        reg.set_adaptation(false);
    }
    Ok(ScenarioController::Regulator(Box::new(reg)))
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

type RegulatorBuilder =
    selftune_control::SelfTuningRegulatorBuilder<ScenarioEstimator, ScenarioDesign, f64>;

/// The regulator's keys of `[controller]`.
fn configure_regulator(
    s: &Scenario,
    mut b: RegulatorBuilder,
    r: &RegulatorSection,
    actuator: Option<Actuator<f64>>,
    start: Start,
) -> Result<RegulatorBuilder, ScenarioError> {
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
