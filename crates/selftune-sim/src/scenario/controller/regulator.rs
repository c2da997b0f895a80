//! The self-tuning regulator's plumbing, shared by every kind built on it
//! (gmv, mv, pole-placement, gpc): its keys of `[controller]`
//! ([`RegulatorSection`], read by one reader), the kind's section as its
//! law's keys plus those ([`Regulated`]), and the regulator around the
//! estimator of `[estimator]` and the law's design.
//!
//! A regulator kind implements [`RegulatorLaw`] (its own keys and its
//! design) and nothing else: the blanket [`ControllerSpec`] of
//! [`Regulated<L>`] reads the regulator's keys after the law's, needs
//! `[estimator]`, and builds the regulator (with bounded forgetting when the
//! supervisor asks for it and the estimator has λ).

use selftune_control::{
    Actuator, B0Projection, B0Sign, FallbackPolicy, SelfTuningRegulator, WarmUp,
};
use selftune_core::{ArxOrders, Estimator, Freeze, OperatingPoint};

use super::scenario_controller::{ScenarioController, ScenarioDesign};
use super::{control_error, ControllerContext, ControllerSpec};
use crate::scenario::reader::{choice, library_choice, TableReader};
use crate::scenario::start::Start;
use crate::scenario::{
    build_estimator, EstimatorSection, Prior, Scenario, ScenarioError, ScenarioEstimator,
};

choice! {
    /// `controller.variables`.
    pub enum VariablesKind {
        /// `"absolute"`: the plant's own variables.
        Absolute = "absolute",
        /// `"deviation"`: deviations from the initial operating point.
        Deviation = "deviation",
    }
}

library_choice!(B0Sign {
    B0Sign::Positive = "positive",
    B0Sign::Negative = "negative",
    B0Sign::Free = "free",
});

library_choice!(FallbackPolicy {
    FallbackPolicy::Hold = "hold",
    FallbackPolicy::UStar = "u-star",
});

choice! {
    /// `controller.adaptation`: whether the regulator updates its estimator.
    pub enum AdaptationKind {
        /// `"on"`: the estimator is updated every sample (the default).
        On = "on",
        /// `"frozen"`: the estimator is never updated; the law acts on the
        /// starting model (θ₀, or the identification pre-run's fit) throughout.
        Frozen = "frozen",
    }
}

/// The self-tuning regulator's keys of `[controller]` (gmv, mv,
/// pole-placement, gpc).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RegulatorSection {
    /// `close_at`, s: the loop identifies without acting before this time.
    pub close_at: Option<f64>,
    /// `variables` (`"absolute"`).
    pub variables: Option<VariablesKind>,
    /// `incremental` (false): an incremental (Δu) model with integral action.
    pub incremental: bool,
    /// `b0_sign`: the sign of b̂₀ the projection keeps (no projection).
    pub b0_sign: Option<B0Sign>,
    /// `b0_min` (0): the smallest |b̂₀| the projection allows.
    pub b0_min: Option<f64>,
    /// `fallback` (`"hold"`).
    pub fallback: Option<FallbackPolicy>,
    /// `adaptation` (`"on"`): `"frozen"` keeps the starting model throughout.
    pub adaptation: Option<AdaptationKind>,
}

/// The keys of [`RegulatorSection`], in reading order: every regulator
/// kind's keys end with these.
pub(crate) const REGULATOR_KEYS: &[&str] = &[
    "close_at",
    "variables",
    "incremental",
    "b0_sign",
    "b0_min",
    "fallback",
    "adaptation",
];

impl RegulatorSection {
    /// Reads the regulator's keys (after the law's).
    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError> {
        Ok(Self {
            close_at: t.non_negative("close_at")?,
            variables: t.choice("variables")?,
            incremental: t.bool("incremental")?.unwrap_or(false),
            b0_sign: t.choice("b0_sign")?,
            b0_min: t.non_negative("b0_min")?,
            fallback: t.choice("fallback")?,
            adaptation: t.choice("adaptation")?,
        })
    }
}

/// `[controller]` of a self-tuning regulator kind: its law's keys and the
/// regulator's.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Regulated<L> {
    /// The law's keys.
    pub law: L,
    /// The regulator's keys.
    pub regulator: RegulatorSection,
}

/// The law of a self-tuning regulator kind: its spelling, its keys and its
/// design. [`Regulated<L>`] makes it a controller kind.
pub(crate) trait RegulatorLaw: Sized {
    /// The spelling of `controller.kind`.
    const NAME: &'static str;
    /// The law's own keys, in the order [`read`](Self::read) reads them.
    const KEYS: &'static [&'static str];

    /// Reads and checks the law's keys (the regulator's are read after).
    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError>;

    /// The law's design.
    fn design(&self, at: &ControllerContext<'_>) -> Result<ScenarioDesign, ScenarioError>;

    /// As [`ControllerSpec::control_penalty`].
    fn control_penalty(&self) -> Option<Option<f64>> {
        None
    }

    /// As [`ControllerSpec::set_control_penalty`].
    fn set_control_penalty(&mut self, _rho: f64) -> bool {
        false
    }
}

impl<L: RegulatorLaw> ControllerSpec for Regulated<L> {
    const NAME: &'static str = L::NAME;
    const KEYS: &'static [&'static str] = L::KEYS;
    const REGULATOR: bool = true;
    const NEEDS_ESTIMATOR: bool = true;

    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError> {
        Ok(Self {
            law: L::read(t)?,
            regulator: RegulatorSection::read(t)?,
        })
    }

    fn build(&self, at: &ControllerContext<'_>) -> Result<ScenarioController, ScenarioError> {
        let design = self.law.design(at)?;
        build_regulator(at, design, &self.regulator)
    }

    fn regulator(&self) -> Option<&RegulatorSection> {
        Some(&self.regulator)
    }

    fn control_penalty(&self) -> Option<Option<f64>> {
        self.law.control_penalty()
    }

    fn set_control_penalty(&mut self, rho: f64) -> bool {
        self.law.set_control_penalty(rho)
    }
}

/// The `[estimator]` section a kind needs.
pub(crate) fn estimator_section(s: &Scenario) -> Result<&EstimatorSection, ScenarioError> {
    s.estimator
        .as_ref()
        .ok_or_else(|| s.error_at("controller.kind", "needs an [estimator] section"))
}

/// The self-tuning regulator of `design` around the estimator of
/// `[estimator]`: with its forgetting factor by type when the supervisor
/// bounds it.
fn build_regulator(
    at: &ControllerContext<'_>,
    design: ScenarioDesign,
    regulator: &RegulatorSection,
) -> Result<ScenarioController, ScenarioError> {
    let s = at.scenario;
    let e = estimator_section(s)?;
    let orders = orders(s, e)?;
    let estimator = scenario_estimator(s, e, orders.n_parameters(), at.prior)?;
    let parts = (orders, design, regulator, at.actuator, at.start);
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

/// θ's names: `a1…, b0…` for one input, `b0_<input>` per input with
/// several (`b0_u, …, b0_torque, …`).
pub(crate) fn labelled_names(s: &Scenario, orders: ArxOrders) -> Vec<String> {
    match &s.estimator_inputs {
        Some(inputs) => (0..orders.n_parameters())
            .map(|i| orders.parameter_name(i).labelled(&inputs.names).to_string())
            .collect(),
        None => parameter_names(orders),
    }
}

/// The estimator of `[estimator]` for `n` parameters, from `prior`.
pub(crate) fn scenario_estimator(
    s: &Scenario,
    e: &EstimatorSection,
    n: usize,
    prior: &Prior,
) -> Result<ScenarioEstimator, ScenarioError> {
    build_estimator(e, n, prior).map_err(|err| s.error_at("estimator", err.to_string()))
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
        let p = B0Projection::new(sign, r.b0_min.unwrap_or(0.0))
            .map_err(|err| s.error_at("controller.b0_min", err.to_string()))?;
        b = b.b0_projection(p);
    }
    if let Some(f) = r.fallback {
        b = b.fallback(f);
    }
    if let Some(close_at) = r.close_at {
        let samples = (close_at / start.sample_time).round() as u64;
        let w = WarmUp::hold(samples, start.u0)
            .map_err(|err| s.error_at("controller.close_at", err.to_string()))?;
        b = b.warm_up(w);
    }
    Ok(b)
}
