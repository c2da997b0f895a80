//! `[controller] kind = "mrac"`: model-reference adaptive control
//! ([`selftune_control::mrac`]), read and built here.
//!
//! ```toml
//! [controller]
//! kind = "mrac"
//! law = "lyapunov"                  # "mit" | "lyapunov" | "output-feedback" | "state-feedback"
//! reference_model = { numerator = [2.0], denominator = [1.0, 2.0] }
//! adaptation_gain = 1.0             # γ
//! initial_gains = [0.0, 0.0]        # [kr, ky] (first-order form)
//! modification = "sigma"            # "none" | "sigma" | "e" | "dead-zone" | "projection"
//! sigma = 0.5
//! ```
//!
//! The output laws take `reference_model`, `order`, `relative_degree`,
//! `filter_pole`, `initial_gains`, `initial_rho`; the state-feedback law
//! takes `am` (row-major), `bm`, `b`, `q`, `structure` (`"direct"` |
//! `"indirect"`), `regressor` (`"states"` | `"rbf"` | `"wing-rock"`, with
//! `rbf_centers` flattened, `n` per centre, and `rbf_width`),
//! `adaptation_gain_kx`, `adaptation_gain_kr`, `adaptation_gain_theta`
//! (each overriding `adaptation_gain` for its block), `initial_kx`,
//! `initial_kr`, `initial_theta`, `initial_reference_state`,
//! `baseline_kx`, `baseline_kr`. Every law takes `modification`, `sigma`
//! (σ- and e-modification), `dead_zone`, `bounds` (`[min, max]` for every
//! gain, or `[min₁, max₁, min₂, max₂, …]` one pair per gain),
//! `projection_tolerance`, `normalization` (α of `α + φᵀφ`),
//! `high_frequency_gain_sign` (±1), `scheme` (`"euler"` | `"heun"`) and
//! `substeps`. A key left out takes the library's default
//! ([`selftune_control::mrac::defaults`]).
//!
//! The state-feedback law reads the plant's outputs as its state (the first
//! `n`), through `control_with_outputs`: measurement noise and sensor faults
//! reach only the controlled output, the other states are read as the plant
//! gives them.

use selftune_control::mrac::{
    defaults, Law, Modification, Mrac, MracConfigError, Regressor, Scheme, StateFeedbackMrac,
    StateLaw,
};

use super::{ControllerContext, ControllerSpec, ScenarioController};
use crate::scenario::reader::{choice, TableReader};
use crate::scenario::{Scenario, ScenarioError};

choice! {
    /// `controller.law` of `kind = "mrac"`.
    pub enum MracLawKind {
        /// `"mit"`: the MIT rule with the sensitivity filters.
        Mit = "mit",
        /// `"lyapunov"`: the Lyapunov rule (SPR model, relative degree one).
        Lyapunov = "lyapunov",
        /// `"output-feedback"`: the augmented-error law, any relative degree.
        OutputFeedback = "output-feedback",
        /// `"state-feedback"`: state-feedback MRAC (`am`, `bm`, `b`).
        StateFeedback = "state-feedback",
    }
}

choice! {
    /// `controller.modification`.
    pub enum ModificationKind {
        /// `"none"`.
        None = "none",
        /// `"sigma"`: σ-modification (`sigma`).
        Sigma = "sigma",
        /// `"e"`: e-modification (`sigma`).
        E = "e",
        /// `"dead-zone"`: a dead zone on the error (`dead_zone`).
        DeadZone = "dead-zone",
        /// `"projection"`: smooth projection onto `bounds`.
        Projection = "projection",
    }
}

choice! {
    /// `controller.regressor` of the state-feedback law.
    pub enum RegressorKind {
        /// `"states"`: `φ(x) = x`.
        States = "states",
        /// `"rbf"`: Gaussian radial basis functions (`rbf_centers`, `rbf_width`).
        Rbf = "rbf",
        /// `"wing-rock"`: `[1, θ, p, |θ|p, |p|p, θ³]`.
        WingRock = "wing-rock",
    }
}

choice! {
    /// `controller.structure` of the state-feedback law.
    pub enum StructureKind {
        /// `"direct"`: adapt the gains.
        Direct = "direct",
        /// `"indirect"`: estimate the plant, derive the gains.
        Indirect = "indirect",
    }
}

choice! {
    /// `controller.scheme`: how the adaptation law is integrated over a period.
    pub enum SchemeKind {
        /// `"euler"`: forward Euler (the default).
        Euler = "euler",
        /// `"heun"`: Heun's method (second order).
        Heun = "heun",
    }
}

/// `kind = "mrac"`: the keys (each field names its key); `None` takes the
/// library's default.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MracSection {
    /// `law` (required).
    pub law: Option<MracLawKind>,
    /// `reference_model = { numerator, denominator }` (output laws).
    pub reference_model: Option<(Vec<f64>, Vec<f64>)>,
    /// `am`, row-major `n×n` (state feedback).
    pub am: Option<Vec<f64>>,
    /// `bm` (state feedback).
    pub bm: Option<Vec<f64>>,
    /// `b`, the plant's input direction (state feedback; default `bm`).
    pub b: Option<Vec<f64>>,
    /// `q` of `Amᵀ P + P Am = −Q` (row-major; default `I`).
    pub q: Option<Vec<f64>>,
    /// `structure`.
    pub structure: Option<StructureKind>,
    /// `regressor`.
    pub regressor: Option<RegressorKind>,
    /// `rbf_centers`, flattened.
    pub rbf_centers: Option<Vec<f64>>,
    /// `rbf_width`.
    pub rbf_width: Option<f64>,
    /// `adaptation_gain`: γ.
    pub adaptation_gain: Option<f64>,
    /// `adaptation_gain_kx`: Γx (1, `n` or `n²` entries).
    pub adaptation_gain_kx: Option<Vec<f64>>,
    /// `adaptation_gain_kr`: γr.
    pub adaptation_gain_kr: Option<f64>,
    /// `adaptation_gain_theta`: Γθ (1, `p` or `p²` entries).
    pub adaptation_gain_theta: Option<Vec<f64>>,
    /// `initial_gains` (output laws).
    pub initial_gains: Option<Vec<f64>>,
    /// `initial_rho` (output feedback).
    pub initial_rho: Option<f64>,
    /// `order` of the output laws (1: `u = kr r + ky y`).
    pub order: Option<usize>,
    /// `relative_degree` the reference model must have.
    pub relative_degree: Option<usize>,
    /// `filter_pole` λ of the output-feedback filters.
    pub filter_pole: Option<f64>,
    /// `initial_kx`.
    pub initial_kx: Option<Vec<f64>>,
    /// `initial_kr`.
    pub initial_kr: Option<f64>,
    /// `initial_theta`.
    pub initial_theta: Option<Vec<f64>>,
    /// `initial_reference_state`.
    pub initial_reference_state: Option<Vec<f64>>,
    /// `baseline_kx`.
    pub baseline_kx: Option<Vec<f64>>,
    /// `baseline_kr`.
    pub baseline_kr: Option<f64>,
    /// `modification`.
    pub modification: Option<ModificationKind>,
    /// `sigma`.
    pub sigma: Option<f64>,
    /// `dead_zone`.
    pub dead_zone: Option<f64>,
    /// `bounds`, flattened pairs.
    pub bounds: Option<Vec<f64>>,
    /// `projection_tolerance`.
    pub projection_tolerance: Option<f64>,
    /// `normalization`.
    pub normalization: Option<f64>,
    /// `high_frequency_gain_sign`.
    pub high_frequency_gain_sign: Option<f64>,
    /// `scheme`.
    pub scheme: Option<SchemeKind>,
    /// `substeps`.
    pub substeps: Option<usize>,
}

impl ControllerSpec for MracSection {
    const NAME: &'static str = "mrac";
    const KEYS: &'static [&'static str] = &[
        "law",
        "reference_model",
        "am",
        "bm",
        "b",
        "q",
        "structure",
        "regressor",
        "rbf_centers",
        "rbf_width",
        "adaptation_gain",
        "adaptation_gain_kx",
        "adaptation_gain_kr",
        "adaptation_gain_theta",
        "initial_gains",
        "initial_rho",
        "order",
        "relative_degree",
        "filter_pole",
        "initial_kx",
        "initial_kr",
        "initial_theta",
        "initial_reference_state",
        "baseline_kx",
        "baseline_kr",
        "modification",
        "sigma",
        "dead_zone",
        "bounds",
        "projection_tolerance",
        "normalization",
        "high_frequency_gain_sign",
        "scheme",
        "substeps",
    ];
    const MINIMAL: &'static str = "law = \"mit\"\n";

    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError> {
        read_mrac(t)
    }

    fn build(&self, at: &ControllerContext<'_>) -> Result<ScenarioController, ScenarioError> {
        build_mrac(at.scenario, self, at.start.sample_time)
    }

    /// The controller's own names of its adapted gains.
    fn estimate_names(
        &self,
        _s: &Scenario,
        controller: &ScenarioController,
    ) -> Result<Vec<String>, ScenarioError> {
        let names = selftune_core::Controller::estimate_names(controller);
        Ok(names.iter().map(|n| n.to_string()).collect())
    }
}

/// Reads the keys of `kind = "mrac"` from `[controller]`.
fn read_mrac(t: &mut TableReader<'_, '_>) -> Result<MracSection, ScenarioError> {
    let law = t.choice::<MracLawKind>("law")?;
    if law.is_none() {
        return Err(t.error_at_key("kind", "`mrac` needs `controller.law`"));
    }
    let reference_model = match t.table("reference_model")? {
        Some(mut m) => {
            let num = m.f64_array("numerator")?;
            let den = m.f64_array("denominator")?;
            let (Some(num), Some(den)) = (num, den) else {
                return Err(m.error_here(
                    "numerator",
                    "`reference_model` needs `numerator` and `denominator`",
                ));
            };
            m.finish()?;
            Some((num, den))
        }
        None => None,
    };
    Ok(MracSection {
        law,
        reference_model,
        am: t.f64_array("am")?,
        bm: t.f64_array("bm")?,
        b: t.f64_array("b")?,
        q: t.f64_array("q")?,
        structure: t.choice("structure")?,
        regressor: t.choice("regressor")?,
        rbf_centers: t.f64_array("rbf_centers")?,
        rbf_width: t.f64("rbf_width")?,
        adaptation_gain: t.f64("adaptation_gain")?,
        adaptation_gain_kx: t.f64_array("adaptation_gain_kx")?,
        adaptation_gain_kr: t.f64("adaptation_gain_kr")?,
        adaptation_gain_theta: t.f64_array("adaptation_gain_theta")?,
        initial_gains: t.f64_array("initial_gains")?,
        initial_rho: t.f64("initial_rho")?,
        order: t.usize_in("order", 1, 15)?,
        relative_degree: t.usize_in("relative_degree", 1, 15)?,
        filter_pole: t.f64("filter_pole")?,
        initial_kx: t.f64_array("initial_kx")?,
        initial_kr: t.f64("initial_kr")?,
        initial_theta: t.f64_array("initial_theta")?,
        initial_reference_state: t.f64_array("initial_reference_state")?,
        baseline_kx: t.f64_array("baseline_kx")?,
        baseline_kr: t.f64("baseline_kr")?,
        modification: t.choice("modification")?,
        sigma: t.f64("sigma")?,
        dead_zone: t.f64("dead_zone")?,
        bounds: t.f64_array("bounds")?,
        projection_tolerance: t.f64("projection_tolerance")?,
        normalization: t.f64("normalization")?,
        high_frequency_gain_sign: t.f64("high_frequency_gain_sign")?,
        scheme: t.choice("scheme")?,
        substeps: t.usize_in("substeps", 1, 1000)?,
    })
}

/// The library error, at the key it names.
fn config_error(s: &Scenario, e: MracConfigError) -> ScenarioError {
    let key = match &e {
        MracConfigError::NonFinite { key }
        | MracConfigError::NotPositive { key, .. }
        | MracConfigError::UnstableModel { key }
        | MracConfigError::ImproperModel { key, .. }
        | MracConfigError::RelativeDegree { key, .. }
        | MracConfigError::NotPositiveReal { key }
        | MracConfigError::Degenerate { key }
        | MracConfigError::BoundsReversed { key, .. }
        | MracConfigError::WrongSize { key, .. }
        | MracConfigError::OutOfRange { key, .. }
        | MracConfigError::Lyapunov { key } => *key,
        _ => "kind",
    };
    s.error_at(&format!("controller.{key}"), e.to_string())
}

impl MracSection {
    fn modification(&self, s: &Scenario) -> Result<Modification<f64>, ScenarioError> {
        let need = |key: &str, v: Option<f64>| {
            v.ok_or_else(|| {
                s.error_at(
                    "controller.modification",
                    format!("this modification needs `controller.{key}`"),
                )
            })
        };
        Ok(match self.modification.unwrap_or(ModificationKind::None) {
            ModificationKind::None => Modification::None,
            ModificationKind::Sigma => Modification::Sigma(need("sigma", self.sigma)?),
            ModificationKind::E => Modification::E(need("sigma", self.sigma)?),
            ModificationKind::DeadZone => {
                Modification::DeadZone(need("dead_zone", self.dead_zone)?)
            }
            ModificationKind::Projection => Modification::Projection(
                self.projection_tolerance
                    .unwrap_or(defaults::PROJECTION_TOLERANCE),
            ),
        })
    }

    fn bounds(&self, s: &Scenario) -> Result<Vec<(f64, f64)>, ScenarioError> {
        let b = self.bounds.as_deref().unwrap_or(&[]);
        if b.len() % 2 != 0 {
            return Err(s.error_at(
                "controller.bounds",
                "needs pairs: [min, max] or [min1, max1, min2, max2, …]",
            ));
        }
        Ok(b.chunks(2).map(|p| (p[0], p[1])).collect())
    }

    fn scheme(&self) -> (Scheme, usize) {
        let scheme = match self.scheme {
            Some(SchemeKind::Heun) => Scheme::Heun,
            _ => defaults::SCHEME,
        };
        (scheme, self.substeps.unwrap_or(defaults::SUBSTEPS))
    }
}

/// Builds the controller of `kind = "mrac"` at the control period `ts`.
fn build_mrac(
    s: &Scenario,
    m: &MracSection,
    ts: f64,
) -> Result<ScenarioController, ScenarioError> {
    let err = |e| config_error(s, e);
    let modification = m.modification(s)?;
    let bounds = m.bounds(s)?;
    let (scheme, substeps) = m.scheme();
    let sign = m
        .high_frequency_gain_sign
        .unwrap_or(defaults::HIGH_FREQUENCY_GAIN_SIGN);
    let gamma = m.adaptation_gain.unwrap_or(defaults::ADAPTATION_GAIN);
    let law = match m.law {
        Some(MracLawKind::Mit) => Law::Mit,
        Some(MracLawKind::Lyapunov) => Law::Lyapunov,
        Some(MracLawKind::OutputFeedback) => Law::AugmentedError,
        _ => return build_state_feedback(s, m, ts, modification, &bounds),
    };
    let Some((num, den)) = &m.reference_model else {
        return Err(s.error_at(
            "controller.reference_model",
            "this law needs `reference_model = { numerator = [..], denominator = [..] }`",
        ));
    };
    let mut b = Mrac::<f64>::builder(num, den, ts)
        .law(law)
        .adaptation_gain(gamma)
        .order(m.order.unwrap_or(1))
        .filter_pole(m.filter_pole.unwrap_or(defaults::FILTER_POLE))
        .initial_rho(m.initial_rho.unwrap_or(defaults::INITIAL_RHO))
        .modification(modification)
        .bounds(&bounds)
        .high_frequency_gain_sign(sign)
        .scheme(scheme, substeps);
    if let Some(g) = &m.initial_gains {
        b = b.initial_gains(g);
    }
    if let Some(n) = m.relative_degree {
        b = b.relative_degree(n);
    }
    if let Some(a) = m.normalization {
        b = b.normalization(a);
    }
    let c = b.build::<f64>().map_err(err)?;
    Ok(ScenarioController::Mrac(Box::new(c)))
}

fn build_state_feedback(
    s: &Scenario,
    m: &MracSection,
    ts: f64,
    modification: Modification<f64>,
    bounds: &[(f64, f64)],
) -> Result<ScenarioController, ScenarioError> {
    let (Some(am), Some(bm)) = (&m.am, &m.bm) else {
        return Err(s.error_at(
            "controller.am",
            "`state-feedback` needs `controller.am` and `controller.bm`",
        ));
    };
    let n = bm.len();
    let regressor = regressor_of(s, m, n)?;
    let gamma = m.adaptation_gain.unwrap_or(defaults::ADAPTATION_GAIN);
    let gx = m.adaptation_gain_kx.clone().unwrap_or_else(|| vec![gamma]);
    let gt = m
        .adaptation_gain_theta
        .clone()
        .unwrap_or_else(|| vec![gamma]);
    let (scheme, substeps) = m.scheme();
    let b_dir = m.b.as_deref().unwrap_or(bm);
    let mut b = StateFeedbackMrac::<f64>::builder(am, bm, b_dir, ts)
        .law(match m.structure {
            Some(StructureKind::Indirect) => StateLaw::Indirect,
            _ => StateLaw::Direct,
        })
        .regressor(regressor)
        .adaptation_gain(&gx, m.adaptation_gain_kr.unwrap_or(gamma), &gt)
        .modification(modification)
        .bounds(bounds)
        .high_frequency_gain_sign(
            m.high_frequency_gain_sign
                .unwrap_or(defaults::HIGH_FREQUENCY_GAIN_SIGN),
        )
        .scheme(scheme, substeps);
    if let Some(q) = &m.q {
        b = b.q(q);
    }
    if m.initial_kx.is_some() || m.initial_kr.is_some() || m.initial_theta.is_some() {
        let kx = m.initial_kx.clone().unwrap_or_else(|| vec![0.0; n]);
        let p = match (&m.initial_theta, m.regressor) {
            (Some(t), _) => t.len(),
            (None, Some(RegressorKind::WingRock)) => 6,
            (None, Some(RegressorKind::Rbf)) => {
                m.rbf_centers.as_ref().map_or(0, |c| c.len() / n.max(1))
            }
            (None, _) => n,
        };
        let th = m.initial_theta.clone().unwrap_or_else(|| vec![0.0; p]);
        b = b.initial_gains(&kx, m.initial_kr.unwrap_or(0.0), &th);
    }
    if let Some(x0) = &m.initial_reference_state {
        b = b.initial_reference_state(x0);
    }
    if m.baseline_kx.is_some() || m.baseline_kr.is_some() {
        let kx = m.baseline_kx.clone().unwrap_or_else(|| vec![0.0; n]);
        b = b.baseline(&kx, m.baseline_kr.unwrap_or(0.0));
    }
    if let Some(a) = m.normalization {
        b = b.normalization(a);
    }
    let c = b.build().map_err(|e| config_error(s, e))?;
    Ok(ScenarioController::StateMrac(Box::new(c)))
}

/// The state-feedback law's regressor from `regressor`, `rbf_centers` (a
/// multiple of the state's n entries) and `rbf_width`.
fn regressor_of(s: &Scenario, m: &MracSection, n: usize) -> Result<Regressor, ScenarioError> {
    Ok(match m.regressor.unwrap_or(RegressorKind::States) {
        RegressorKind::States => Regressor::States,
        RegressorKind::WingRock => Regressor::WingRock,
        RegressorKind::Rbf => {
            let centers = m.rbf_centers.as_deref().unwrap_or(&[]);
            if n == 0 || centers.is_empty() || centers.len() % n != 0 {
                return Err(s.error_at(
                    "controller.rbf_centers",
                    format!("needs a multiple of the state's {n} entries (one centre each)"),
                ));
            }
            Regressor::Rbf {
                centers: centers.chunks(n).map(<[f64]>::to_vec).collect(),
                width: m.rbf_width.unwrap_or(f64::NAN),
            }
        }
    })
}
