//! The controllers a scenario can build, behind one enum
//! ([`ScenarioController`]; the designs of its self-tuning regulators are
//! [`ScenarioDesign`]); the estimators are [`super::super::estimator`]'s.
//!
//! One dispatch style for the whole scenario layer: an enum with one variant
//! per implementation and [`delegate!`](super::super::delegate) forwarding
//! each trait method to the variant (static dispatch, no allocation per step).
//! A controller kind that builds a controller type of its own adds a variant
//! here (and to `ctrl!` and the `Debug` arms); a kind that builds an existing
//! type (a PI, a regulator with a new design) adds nothing here but its
//! design's variant.

use selftune_control::{Action, ControlConfigError};
use selftune_control::{Design, DesignInput, DesignSetup, Gmv, Gpc, Pi, PolePlacement};
use selftune_control::{DirectMv, SelfTuningRegulator};
use selftune_core::{Controller, ControllerError, ControllerErrorKind, Diagnostics, Health};

use crate::scenario::{ForgettingEstimator, ScenarioEstimator};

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
        crate::scenario::delegate!($self, ScenarioDesign { Gmv, PolePlacement, Gpc }, $d => $e)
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
        crate::scenario::delegate!($self, ScenarioController { Regulator, Pi, Supervised, ForgettingRegulator, SupervisedForgetting, DirectMv, Mrac, StateMrac, Pid, Autotune }, $c => $e)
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
