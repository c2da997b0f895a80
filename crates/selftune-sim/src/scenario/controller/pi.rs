//! `[controller] kind = "pi"`: a fixed-gain PI ([`selftune_control::Pi`]),
//! starting from the initial input.

use selftune_control::Pi;

use super::{control_error, ControllerContext, ControllerSpec, ScenarioController};
use crate::scenario::reader::TableReader;
use crate::scenario::ScenarioError;

/// `[controller]` with `kind = "pi"`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PiSection {
    /// `kp`: the proportional gain K (required).
    pub kp: f64,
    /// `ti`: the integral time Ti, s (required).
    pub ti: f64,
    /// `tracking_time`: the anti-windup tracking time Tt, s (default Ti).
    pub tracking_time: Option<f64>,
}

impl ControllerSpec for PiSection {
    const NAME: &'static str = "pi";
    const KEYS: &'static [&'static str] = &["kp", "ti", "tracking_time"];
    const MINIMAL: &'static str = "kp = 1.0\nti = 1.0\n";

    /// `kp` and `ti` (required), `tracking_time`.
    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError> {
        let kp = t.f64("kp")?;
        let ti = t.positive("ti")?;
        let tracking_time = t.positive("tracking_time")?;
        let (Some(kp), Some(ti)) = (kp, ti) else {
            let key = if kp.is_none() { "kp" } else { "ti" };
            let line = t.line_if_present("kind").unwrap_or(t.line());
            return Err(ScenarioError {
                line,
                key: t.key_path("kind"),
                message: format!("a PI needs `controller.{key}`"),
            });
        };
        Ok(Self {
            kp,
            ti,
            tracking_time,
        })
    }

    fn build(&self, at: &ControllerContext<'_>) -> Result<ScenarioController, ScenarioError> {
        let start = at.start;
        let mut b = Pi::builder(self.kp, self.ti, start.sample_time).bias(start.u0);
        if let Some(tt) = self.tracking_time {
            b = b.tracking_time(tt);
        }
        if let Some(a) = at.actuator {
            b = b.actuator(a);
        }
        let pi = b.build().map_err(|err| control_error(at.scenario, err))?;
        Ok(ScenarioController::Pi(Box::new(pi)))
    }
}
