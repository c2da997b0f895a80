//! `[controller] kind = "open-loop"`: a held input, no controller.

use super::{ControllerContext, ControllerSpec, ScenarioController};
use crate::scenario::reader::TableReader;
use crate::scenario::ScenarioError;

/// `[controller]` with `kind = "open-loop"`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct OpenLoopSection {
    /// `value`: the input held (default: the plant's nominal input).
    pub value: Option<f64>,
}

impl ControllerSpec for OpenLoopSection {
    const NAME: &'static str = "open-loop";
    const KEYS: &'static [&'static str] = &["value"];

    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError> {
        Ok(Self {
            value: t.f64("value")?,
        })
    }

    /// # Errors
    ///
    /// Always: an open loop has no controller (the run holds
    /// [`held_input`](ControllerSpec::held_input)).
    fn build(&self, at: &ControllerContext<'_>) -> Result<ScenarioController, ScenarioError> {
        Err(at
            .scenario
            .error_at("controller.kind", "an open loop has no controller"))
    }

    fn held_input(&self) -> Option<Option<f64>> {
        Some(self.value)
    }
}
