//! `[controller] kind = "pole-placement"`: indirect pole placement with
//! integral action on the self-tuning regulator
//! ([`selftune_control::PolePlacement`]).

use selftune_control::PolePlacement;

use super::regulator::RegulatorLaw;
use super::{control_error, ControllerContext, ScenarioDesign};
use crate::scenario::reader::TableReader;
use crate::scenario::ScenarioError;

/// The pole-placement law's keys of `[controller]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PolePlacementSection {
    /// `poles`: desired closed-loop poles (real, in z, inside the unit
    /// circle; default all at 0).
    pub poles: Option<Vec<f64>>,
}

impl RegulatorLaw for PolePlacementSection {
    const NAME: &'static str = "pole-placement";
    const KEYS: &'static [&'static str] = &["poles"];

    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError> {
        let poles = t.f64_array("poles")?;
        if poles.iter().flatten().any(|p| p.abs() >= 1.0) {
            return Err(t.error_here("poles", "every pole must lie inside the unit circle"));
        }
        Ok(Self { poles })
    }

    fn design(&self, at: &ControllerContext<'_>) -> Result<ScenarioDesign, ScenarioError> {
        let s = at.scenario;
        let mut b = PolePlacement::builder();
        if let Some(p) = &self.poles {
            b = b
                .closed_loop_poles(p)
                .map_err(|err| s.error_at("controller.poles", err.to_string()))?;
        }
        let law = b.build().map_err(|err| control_error(s, err))?;
        Ok(ScenarioDesign::PolePlacement(Box::new(law)))
    }
}
