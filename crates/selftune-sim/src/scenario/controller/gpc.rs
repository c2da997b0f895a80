//! `[controller] kind = "gpc"`: generalized predictive control on the
//! self-tuning regulator's incremental model ([`selftune_control::Gpc`]).

use selftune_control::Gpc;

use super::regulator::RegulatorLaw;
use super::{control_error, ControllerContext, ScenarioDesign};
use crate::scenario::reader::TableReader;
use crate::scenario::ScenarioError;

/// The GPC law's keys of `[controller]` (`kind = "gpc"`). The law plans its
/// moves within `controller.limits` and `controller.rate_limit` (a QP over the
/// `nu` moves).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GpcSection {
    /// `n1`: the first predicted sample in the cost (1).
    pub n1: Option<usize>,
    /// `n2`: the last predicted sample in the cost (10).
    pub n2: Option<usize>,
    /// `nu`: the number of planned moves (1).
    pub nu: Option<usize>,
    /// `move_penalty` λ on Δu² (0).
    pub move_penalty: Option<f64>,
    /// `reference_time_constant`, s: a first-order reference trajectory (none).
    pub reference_time_constant: Option<f64>,
    /// `t_filter`: the `T`-filter with the estimator's `Ĉ` (false; acts only
    /// with an ELS or RML estimator, `nc > 0`).
    pub t_filter: Option<bool>,
}

impl RegulatorLaw for GpcSection {
    const NAME: &'static str = "gpc";
    const KEYS: &'static [&'static str] = &[
        "n1",
        "n2",
        "nu",
        "move_penalty",
        "reference_time_constant",
        "t_filter",
    ];

    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError> {
        Ok(Self {
            n1: t.usize_in("n1", 1, 1000)?,
            n2: t.usize_in("n2", 1, 1000)?,
            nu: t.usize_in("nu", 1, 32)?,
            move_penalty: t.non_negative("move_penalty")?,
            reference_time_constant: t.positive("reference_time_constant")?,
            t_filter: t.bool("t_filter")?,
        })
    }

    /// The law's horizons and move penalty, the reference trajectory's time
    /// constant converted to samples, and the actuator's limits
    /// (`rate_limit` per second → per sample) as its QP constraints,
    /// integrated from the initial input.
    fn design(&self, at: &ControllerContext<'_>) -> Result<ScenarioDesign, ScenarioError> {
        let (s, start) = (at.scenario, at.start);
        let mut b = Gpc::builder()
            .horizons(self.n1.unwrap_or(1), self.n2.unwrap_or(10))
            .control_horizon(self.nu.unwrap_or(1))
            .move_penalty(self.move_penalty.unwrap_or(0.0))
            .t_filter(self.t_filter.unwrap_or(false))
            .initial_input_level(start.u0);
        if let Some(tau) = self.reference_time_constant {
            b = b.reference_time_constant(tau / start.sample_time);
        }
        if let Some((lo, hi)) = start.limits {
            b = b.input_limits(lo, hi);
        }
        if let Some(rate) = s.controller.rate_limit {
            b = b.rate_limit(rate * start.sample_time);
        }
        let law = b.build().map_err(|err| control_error(s, err))?;
        Ok(ScenarioDesign::Gpc(Box::new(law)))
    }
}
