//! `[controller] kind = "direct-mv"`: the direct self-tuner
//! ([`selftune_control::DirectMv`], Åström & Wittenmark 1973), with the
//! estimator of `[estimator]` for its own `ns + nr − 1 (+ 1)` parameters.

use selftune_control::{DirectMv, LeadingCoefficient};

use super::regulator::{estimator_section, scenario_estimator};
use super::{control_error, ControllerContext, ControllerSpec, ScenarioController};
use crate::scenario::reader::TableReader;
use crate::scenario::{Scenario, ScenarioError};

/// `[controller]` with `kind = "direct-mv"`: the direct self-tuner's
/// predictor `y_{t+d} = R u_t + S y_t + ε`.
#[derive(Debug, Clone, PartialEq)]
pub struct DirectMvSection {
    /// `nr` (2): the coefficients of `R`.
    pub nr: usize,
    /// `ns` (2): the coefficients of `S`.
    pub ns: usize,
    /// `d` (1): the prediction horizon (the plant's delay).
    pub d: usize,
    /// `beta0`: `r0` fixed at this value; required unless `estimate_r0`.
    pub beta0: Option<f64>,
    /// `estimate_r0` (false): estimate `r0` instead of fixing it.
    pub estimate_r0: bool,
}

impl DirectMvSection {
    /// The number of estimated parameters, `ns + nr − 1 (+ 1 with r0 estimated)`.
    pub fn n_parameters(&self) -> usize {
        self.ns + self.nr - 1 + usize::from(self.estimate_r0)
    }

    /// The names of θ's entries: `s0 … s_{ns−1}`, then `r0 … r_{nr−1}`
    /// (from `r1` when `r0` is fixed).
    pub fn parameter_names(&self) -> Vec<String> {
        let first = usize::from(!self.estimate_r0);
        (0..self.ns)
            .map(|i| format!("s{i}"))
            .chain((first..self.nr).map(|j| format!("r{j}")))
            .collect()
    }
}

impl ControllerSpec for DirectMvSection {
    const NAME: &'static str = "direct-mv";
    const KEYS: &'static [&'static str] = &["nr", "ns", "d", "beta0", "estimate_r0"];
    const NEEDS_ESTIMATOR: bool = true;
    const MINIMAL: &'static str = "beta0 = 1.0\n";

    /// The orders, and `beta0` or `estimate_r0 = true` (one of the two).
    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError> {
        let section = Self {
            nr: t.usize_in("nr", 1, 32)?.unwrap_or(2),
            ns: t.usize_in("ns", 1, 32)?.unwrap_or(2),
            d: t.usize_in("d", 1, 32)?.unwrap_or(1),
            beta0: t.f64_where("beta0", |b| b != 0.0, "must not be zero")?,
            estimate_r0: t.bool("estimate_r0")?.unwrap_or(false),
        };
        match (section.beta0.is_some(), section.estimate_r0) {
            (false, false) => {
                let line = t.line_if_present("kind").unwrap_or(t.line());
                return Err(ScenarioError {
                    line,
                    key: t.key_path("kind"),
                    message: "`direct-mv` needs `controller.beta0` (r0 fixed) or \
                              `controller.estimate_r0 = true`"
                        .into(),
                });
            }
            (true, true) => {
                return Err(t.error_here(
                    "beta0",
                    "`beta0` fixes r0; it cannot be combined with `estimate_r0 = true`",
                ))
            }
            _ => {}
        }
        Ok(section)
    }

    fn build(&self, at: &ControllerContext<'_>) -> Result<ScenarioController, ScenarioError> {
        let s = at.scenario;
        let e = estimator_section(s)?;
        let estimator = scenario_estimator(s, e, self.n_parameters(), at.prior)?;
        let leading = match (self.estimate_r0, self.beta0) {
            (false, Some(b)) => LeadingCoefficient::Fixed(b),
            _ => LeadingCoefficient::Estimated,
        };
        let mut b = DirectMv::builder(estimator)
            .orders(self.nr, self.ns, self.d)
            .leading(leading)
            .initial_input(at.start.u0)
            .initial_output(at.start.y0);
        if let Some(a) = at.actuator {
            b = b.actuator(a);
        }
        let c = b.build().map_err(|err| control_error(s, err))?;
        Ok(ScenarioController::DirectMv(Box::new(c)))
    }

    /// `direct-mv` estimates R and S: no identification pre-run.
    fn check(&self, s: &Scenario) -> Result<(), ScenarioError> {
        if s.identification.is_some() {
            return Err(s.error_at(
                "identification",
                "`direct-mv` estimates R and S, not an ARX model: it takes no identification pre-run",
            ));
        }
        Ok(())
    }

    fn n_parameters(&self) -> Option<usize> {
        Some(DirectMvSection::n_parameters(self))
    }

    fn estimate_names(
        &self,
        _s: &Scenario,
        _controller: &ScenarioController,
    ) -> Result<Vec<String>, ScenarioError> {
        Ok(self.parameter_names())
    }
}
