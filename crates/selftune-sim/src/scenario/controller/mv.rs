//! `[controller] kind = "mv"`: minimum variance, the GMV law with ρ = 0
//! (`control_penalty` is an unknown key).

use super::gmv::{gmv_design, read_u_star};
use super::regulator::RegulatorLaw;
use super::{ControllerContext, ScenarioDesign, UStarKind};
use crate::scenario::reader::TableReader;
use crate::scenario::ScenarioError;

/// The MV law's keys of `[controller]` (`kind = "mv"`): GMV's without ρ.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MvSection {
    /// `u_star` (`"model"`).
    pub u_star: Option<UStarKind>,
    /// `u_star_value`: the fixed u* (default: the initial input).
    pub u_star_value: Option<f64>,
    /// `u_star_time_constant`, s (1): the low-pass of a filtered u*.
    pub u_star_time_constant: Option<f64>,
}

impl RegulatorLaw for MvSection {
    const NAME: &'static str = "mv";
    const KEYS: &'static [&'static str] = &["u_star", "u_star_value", "u_star_time_constant"];

    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError> {
        let (u_star, u_star_value, u_star_time_constant) = read_u_star(t)?;
        Ok(Self {
            u_star,
            u_star_value,
            u_star_time_constant,
        })
    }

    fn design(&self, at: &ControllerContext<'_>) -> Result<ScenarioDesign, ScenarioError> {
        let u_star = (self.u_star, self.u_star_value, self.u_star_time_constant);
        gmv_design(at, 0.0, u_star)
    }
}
