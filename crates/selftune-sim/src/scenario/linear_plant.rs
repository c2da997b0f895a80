//! `[plant] model = "transfer-function"` and `model = "state-space"`: the
//! continuous linear plants of [`selftune_plants`] (exact zero-order hold, a
//! dead time of any length), their keys and how they start.
//!
//! A model with a steady state starts there for `initial_input`; one with a
//! pole at `s = 0` (an integrator) has none and starts at rest (`x = 0`, the
//! dead time holding `initial_input`). `initial_state` replaces either.

use selftune_plants::{StateSpacePlant, TransferFunctionPlant};

use super::reader::TableReader;
use super::{required, PlantSection, Scenario, ScenarioError};

/// `[plant]` with `model = "transfer-function"`:
/// `G(s) = e^{−Ls} N(s)/D(s)`, strictly proper.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TransferFunctionSection {
    /// `numerator` (required): `N(s)`'s coefficients in descending powers of s.
    pub numerator: Vec<f64>,
    /// `denominator` (required): `D(s)`'s coefficients in descending powers
    /// of s, the first non-zero; its degree above the numerator's.
    pub denominator: Vec<f64>,
    /// `dead_time` L, s (0): any non-negative value.
    pub dead_time: f64,
    /// `initial_input` (0): the input before the run.
    pub initial_input: f64,
    /// `initial_state`: the controllable-canonical state at t = 0 instead of
    /// the steady state (or the rest).
    pub initial_state: Option<Vec<f64>>,
}

/// `[plant]` with `model = "state-space"`: `dx/dt = A x + B u(t − L)`,
/// `y = C x`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StateSpaceSection {
    /// `a` (required): `A` by rows, `n` rows of `n`.
    pub a: Vec<Vec<f64>>,
    /// `b` (required): `B`, `n` entries.
    pub b: Vec<f64>,
    /// `c` (required): `C`, `n` entries.
    pub c: Vec<f64>,
    /// `d` (0): must be 0 (strictly proper).
    pub d: f64,
    /// `dead_time` L, s (0).
    pub dead_time: f64,
    /// `initial_input` (0).
    pub initial_input: f64,
    /// `initial_state`: `x` at t = 0 instead of the steady state (or the rest).
    pub initial_state: Option<Vec<f64>>,
}

pub(super) fn read_transfer_function(
    t: &mut TableReader<'_, '_>,
) -> Result<PlantSection, ScenarioError> {
    Ok(PlantSection::TransferFunction(TransferFunctionSection {
        numerator: required(t.f64_array("numerator")?, t, "numerator")?,
        denominator: required(t.f64_array("denominator")?, t, "denominator")?,
        dead_time: t.non_negative("dead_time")?.unwrap_or(0.0),
        initial_input: t.f64("initial_input")?.unwrap_or(0.0),
        initial_state: t.f64_array("initial_state")?,
    }))
}

pub(super) fn read_state_space(t: &mut TableReader<'_, '_>) -> Result<PlantSection, ScenarioError> {
    Ok(PlantSection::StateSpace(StateSpaceSection {
        a: required(t.f64_matrix("a")?, t, "a")?,
        b: required(t.f64_array("b")?, t, "b")?,
        c: required(t.f64_array("c")?, t, "c")?,
        d: t.f64("d")?.unwrap_or(0.0),
        dead_time: t.non_negative("dead_time")?.unwrap_or(0.0),
        initial_input: t.f64("initial_input")?.unwrap_or(0.0),
        initial_state: t.f64_array("initial_state")?,
    }))
}

/// A plant-crate error at the key it names (`plant.<key>`), with its line.
fn error(s: &Scenario, e: &selftune_plants::Error) -> ScenarioError {
    let key = match e {
        selftune_plants::Error::Model(m) => m.key(),
        selftune_plants::Error::Parameter(p) => p.field,
        _ => "",
    };
    let key = if key.is_empty() {
        "plant".to_string()
    } else {
        format!("plant.{key}")
    };
    s.error_at(&key, e.to_string())
}

/// A continuous linear plant of the scenario (the scenario's plant enum
/// wraps it).
pub(super) enum LinearPlant {
    /// `model = "transfer-function"`.
    TransferFunction(TransferFunctionPlant),
    /// `model = "state-space"`.
    StateSpace(StateSpacePlant),
}

/// The linear plant of the scenario at its start — the steady state for
/// `initial_input` when it has one, else at rest; then `initial_state` if
/// given — and its initial input. Another model is refused at `plant.model`.
pub(super) fn build(s: &Scenario) -> Result<(LinearPlant, f64), ScenarioError> {
    let ts = s.simulation.sample_time;
    let built = match &s.plant {
        PlantSection::TransferFunction(f) => {
            TransferFunctionPlant::builder(f.numerator.clone(), f.denominator.clone())
                .dead_time(f.dead_time)
                .sample_time(ts)
                .build()
                .and_then(|mut p| {
                    start(
                        p.state_space_mut(),
                        f.initial_input,
                        f.initial_state.as_deref(),
                    )?;
                    Ok((LinearPlant::TransferFunction(p), f.initial_input))
                })
        }
        PlantSection::StateSpace(m) => {
            StateSpacePlant::builder(m.a.clone(), m.b.clone(), m.c.clone())
                .d(m.d)
                .dead_time(m.dead_time)
                .sample_time(ts)
                .build()
                .and_then(|mut p| {
                    start(&mut p, m.initial_input, m.initial_state.as_deref())?;
                    Ok((LinearPlant::StateSpace(p), m.initial_input))
                })
        }
        _ => return Err(s.error_at("plant.model", "is not a continuous linear model")),
    };
    built.map_err(|e| error(s, &e))
}

/// The steady state for `u0` (at rest without one), then `x0` if given.
fn start(
    plant: &mut StateSpacePlant,
    u0: f64,
    x0: Option<&[f64]>,
) -> Result<(), selftune_plants::Error> {
    use selftune_core::SteadyState;
    if plant.has_steady_state() {
        plant.initialize_steady_state(u0)?;
    } else {
        plant.rest(u0);
    }
    match x0 {
        Some(x0) => plant.set_state(x0),
        None => Ok(()),
    }
}
