//! “Does it tune itself?” — what adapting buys on the DWIG (issue 19 §1).
//!
//! Four studies, each over the job's noise seeds and each with three
//! controllers on the same seeds ([`Arm`]):
//!
//! - **adaptive** — the recommended configuration at the seed's best pair
//!   (the Table I case: RLS λ = 0.995, ρ = 0.0725, ARX(4,5,1), deviation
//!   variables, incremental model, trace bound, b̂₀ ≥ 1e-3);
//! - **frozen** — the same law from the same starting model with
//!   `[controller] adaptation = "frozen"` (the estimator never updates);
//! - **PI** — the job's PI baseline, relay-tuned (it has no model: its runs are the
//!   same in the cold-start, wrong-prior and nominal studies).
//!
//! The studies ([`Study`]): a **cold start** (no identification pre-run;
//! θ₀ = 0, P₀ = [`cold_p0`]·I), a **wrong prior** (the starting model
//! identified on the reference machine with [`WRONG_MACHINE`]'s parameters
//! changed, then run on the nominal machine), a **drift** (the consumer
//! resistance drifting ×[`DRIFT_FACTOR`] with torque steps on top) and the
//! **nominal** torque step of Table I. Each study's [`Verdict`] is computed
//! from its medians: adaptation *pays* when it lowers the study's metric by at
//! least [`PAYS`] against the frozen loop, *costs* when it raises it by as much,
//! and otherwise makes no difference (for the nominal study: the two
//! *coincide* when they agree within [`COINCIDE`]).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use crate::{Result, StudyError};
use selftune_plants::dwig::EXCITATION_VOLTAGE_RANGE;
use selftune_plants::DwigParameters;
use selftune_plot::{line_chart, LineChart, Marker, Series};
use selftune_sim::scenario::{Identification, Scenario};
use selftune_sim::sweep::{par_map, Summary};
use selftune_sim::Trace;

use super::baseline::SAMPLE_TIME as PI_SAMPLE_TIME;
use super::exec::{outcome, CaseTraces, Identifications, Outcome, RunStats, Scale};
use super::figures::quartiles;
use super::setup::{Case, Config, Disturbance, Plan, TRACE_BOUND};
use super::study::best_pair;
use super::table::{fmt_summary, Metric};
use crate::relay_pi::PiGains;

pub(crate) mod measure;
pub(crate) mod plots;
pub(crate) mod render;
pub(crate) mod scenarios;
pub(crate) mod verdict;

/// Cold start: P₀ = `cold_p0()`·I around θ₀ = 0 — the largest P₀ the
/// recommended configuration admits (its trace bound refuses a larger
/// trace(P₀)): what a user without a model sets in it.
pub fn cold_p0() -> f64 {
    let c = base_case();
    TRACE_BOUND / (c.na + c.nb) as f64
}

/// Wrong prior: the machine the starting model is identified on — the
/// reference machine with these parameters multiplied by these factors.
pub const WRONG_MACHINE: [(&str, f64); 3] =
    [("inertia", 2.0), ("r1", 1.5), ("consumer_resistance", 0.7)];

/// Drift: the consumer resistance ends at this multiple of its nominal value.
pub const DRIFT_FACTOR: f64 = 1.5;

/// The trailing window of the prediction error's mean square (s).
pub const PE_WINDOW: f64 = 0.5;

/// Cold start: "identified" once the windowed mean-square one-step prediction
/// error is within this fraction of the well-identified loop's.
pub const PE_TOLERANCE: f64 = 0.10;

/// Adaptation pays (costs) when it lowers (raises) a study's metric by at
/// least this fraction of the frozen loop's.
pub const PAYS: f64 = 0.10;

/// The nominal study: adaptive and frozen coincide within this fraction.
pub const COINCIDE: f64 = 0.01;

/// A study of the section.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Study {
    /// No identification pre-run.
    ColdStart,
    /// The starting model identified on a different machine.
    WrongPrior,
    /// A slowly drifting consumer resistance with torque steps on top.
    Drift,
    /// Table I's torque step at the nominal point.
    Nominal,
}

impl Study {
    /// Every study, in report order.
    pub const ALL: [Study; 4] = [
        Study::ColdStart,
        Study::WrongPrior,
        Study::Drift,
        Study::Nominal,
    ];

    /// A file-name friendly name.
    pub fn key(self) -> &'static str {
        match self {
            Study::ColdStart => "cold_start",
            Study::WrongPrior => "wrong_prior",
            Study::Drift => "drift",
            Study::Nominal => "nominal",
        }
    }

    /// The name in the report.
    pub fn label(self) -> &'static str {
        match self {
            Study::ColdStart => "Cold start",
            Study::WrongPrior => "Wrong prior",
            Study::Drift => "Drift",
            Study::Nominal => "Nominal",
        }
    }
}

/// The controller of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Arm {
    /// The recommended self-tuner.
    Adaptive,
    /// The same law and starting model, adaptation off.
    Frozen,
    /// The PI baseline.
    Pi,
}

impl Arm {
    /// Every controller, in report order.
    pub const ALL: [Arm; 3] = [Arm::Adaptive, Arm::Frozen, Arm::Pi];

    /// A file-name friendly name.
    pub fn key(self) -> &'static str {
        match self {
            Arm::Adaptive => "adaptive",
            Arm::Frozen => "frozen",
            Arm::Pi => "pi",
        }
    }
}

/// The drift study's time line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriftPlan {
    /// The run's length (s); R_c drifts linearly from the loop's closing to it.
    pub duration: f64,
    /// The IAE is reported per interval of this length (s).
    pub interval: f64,
    /// The first torque step (s).
    pub first_step: f64,
    /// Torque steps alternate +10 % and back every `step_every` s.
    pub step_every: f64,
}

impl DriftPlan {
    /// Two minutes (per-minute IAE, a torque step every 20 s) for the full
    /// job; 8 s in 4 s intervals for `--quick`.
    pub fn of(plan: &Plan) -> Self {
        if plan.quick {
            Self {
                duration: 8.0,
                interval: 4.0,
                first_step: plan.step,
                step_every: 2.0,
            }
        } else {
            Self {
                duration: 120.0,
                interval: 60.0,
                first_step: plan.step,
                step_every: 20.0,
            }
        }
    }

    /// The number of IAE intervals.
    pub fn intervals(self) -> usize {
        (self.duration / self.interval).round() as usize
    }

    /// The torque steps' times and factors (+10 %, then back, alternating).
    pub fn steps(self) -> Vec<(f64, f64)> {
        let mut out = Vec::new();
        let mut t = self.first_step;
        let mut up = true;
        while t < self.duration - 1e-9 {
            out.push((t, if up { 1.1 } else { 1.0 / 1.1 }));
            up = !up;
            t += self.step_every;
        }
        out
    }
}

/// The case every adaptive and frozen run starts from: the recommended
/// configuration at the seed's best pair, Table I's torque step.
pub fn base_case() -> Case {
    Case::table1(Config::Recommended, best_pair())
}

#[cfg(test)]
mod tests;
