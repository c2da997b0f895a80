//! `[controller] kind = "gmv"`: generalized minimum variance on the
//! self-tuning regulator ([`selftune_control::Gmv`]).

use selftune_control::{Gmv, UStar};

use super::regulator::RegulatorLaw;
use super::{control_error, ControllerContext, ScenarioDesign};
use crate::scenario::reader::{choice, TableReader};
use crate::scenario::ScenarioError;

choice! {
    /// `controller.u_star`: how the GMV law's u* is chosen.
    pub enum UStarKind {
        /// `"model"`: the model's steady input for the reference.
        Model = "model",
        /// `"fixed"`: `u_star_value`.
        Fixed = "fixed",
        /// `"filtered"`: a low-pass of the applied input.
        Filtered = "filtered",
    }
}

/// The GMV law's keys of `[controller]` (`kind = "gmv"`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GmvSection {
    /// `control_penalty` ρ (0).
    pub control_penalty: Option<f64>,
    /// `u_star` (`"model"`).
    pub u_star: Option<UStarKind>,
    /// `u_star_value`: the fixed u* (default: the initial input).
    pub u_star_value: Option<f64>,
    /// `u_star_time_constant`, s (1): the low-pass of a filtered u*.
    pub u_star_time_constant: Option<f64>,
}

impl RegulatorLaw for GmvSection {
    const NAME: &'static str = "gmv";
    const KEYS: &'static [&'static str] = &[
        "control_penalty",
        "u_star",
        "u_star_value",
        "u_star_time_constant",
    ];

    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError> {
        let control_penalty = t.non_negative("control_penalty")?;
        let (u_star, u_star_value, u_star_time_constant) = read_u_star(t)?;
        Ok(Self {
            control_penalty,
            u_star,
            u_star_value,
            u_star_time_constant,
        })
    }

    fn design(&self, at: &ControllerContext<'_>) -> Result<ScenarioDesign, ScenarioError> {
        let u_star = (self.u_star, self.u_star_value, self.u_star_time_constant);
        gmv_design(at, self.control_penalty.unwrap_or(0.0), u_star)
    }

    fn control_penalty(&self) -> Option<Option<f64>> {
        Some(self.control_penalty)
    }

    fn set_control_penalty(&mut self, rho: f64) -> bool {
        self.control_penalty = Some(rho);
        true
    }
}

/// `u_star`, `u_star_value`, `u_star_time_constant`.
pub(super) type UStarKeys = (Option<UStarKind>, Option<f64>, Option<f64>);

/// Reads the u* keys (gmv and mv).
pub(super) fn read_u_star(t: &mut TableReader<'_, '_>) -> Result<UStarKeys, ScenarioError> {
    Ok((
        t.choice("u_star")?,
        t.f64("u_star_value")?,
        t.positive("u_star_time_constant")?,
    ))
}

/// The GMV law with penalty `rho` and the u* of `u_star` (gmv, and mv with ρ = 0).
pub(super) fn gmv_design(
    at: &ControllerContext<'_>,
    rho: f64,
    (u_star, value, time_constant): UStarKeys,
) -> Result<ScenarioDesign, ScenarioError> {
    let start = at.start;
    let strategy = match u_star {
        Some(UStarKind::Fixed) => UStar::Fixed(value.unwrap_or(start.u0)),
        Some(UStarKind::Filtered) => {
            let tau = time_constant.unwrap_or(1.0);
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
        .map_err(|err| control_error(at.scenario, err))?;
    Ok(ScenarioDesign::Gmv(law))
}
