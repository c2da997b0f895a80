//! `kind = "els"`: extended least squares for an ARMAX model
//! ([`selftune_rls::Els`]): `nc` noise coefficients `c1 … c_nc` in θ (after
//! `b…`, before `bias`).

use selftune_rls::{BuildError, Els};

use super::{
    armax_orders, read_lambda, read_projection_box, BuildContext, EstimatorSpec,
};
use crate::scenario::writer::TableWriter;
use crate::scenario::reader::TableReader;
use crate::scenario::ScenarioError;

/// `[estimator]` with `kind = "els"`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ElsSection {
    /// `nc` (required, 1 to 32): the order of the noise polynomial `C`.
    pub nc: usize,
    /// `forgetting_factor` λ ([`FORGETTING_FACTOR`](selftune_rls::defaults::FORGETTING_FACTOR)).
    pub forgetting_factor: Option<f64>,
    /// `p0`: P₀ = p0·I ([`INITIAL_COVARIANCE_SCALE`](selftune_rls::defaults::INITIAL_COVARIANCE_SCALE)).
    pub p0: Option<f64>,
    /// `trace_bound`: an upper bound on trace(P) (none).
    pub trace_bound: Option<f64>,
    /// `dead_zone`: no update when |ε| is below it (none).
    pub dead_zone: Option<f64>,
    /// `projection_radius`: θ̂ is projected onto the ball of this radius
    /// around θ₀ (the identification's fit, `theta0` or zeros) after each
    /// update (none).
    pub projection_radius: Option<f64>,
    /// `projection_lower` and `projection_upper`: θ̂ is projected onto this
    /// box after each update (none; both or neither).
    pub projection_box: Option<(Vec<f64>, Vec<f64>)>,
}

impl EstimatorSpec for ElsSection {
    const NAME: &'static str = "els";
    const KEYS: &'static [&'static str] = &[
        "nc",
        "forgetting_factor",
        "p0",
        "trace_bound",
        "dead_zone",
        "projection_radius",
        "projection_lower",
        "projection_upper",
    ];
    type Estimator = Els<f64>;

    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError> {
        Ok(Self {
            nc: super::read_nc(t)?,
            forgetting_factor: read_lambda(t)?,
            p0: t.positive("p0")?,
            trace_bound: t.positive("trace_bound")?,
            dead_zone: t.non_negative("dead_zone")?,
            projection_radius: t.positive("projection_radius")?,
            projection_box: read_projection_box(t)?,
        })
    }

    fn write(&self, w: &mut TableWriter) {
        w.put("nc", &self.nc);
        w.put("forgetting_factor", &self.forgetting_factor);
        w.put("p0", &self.p0);
        w.put("trace_bound", &self.trace_bound);
        w.put("dead_zone", &self.dead_zone);
        w.put("projection_radius", &self.projection_radius);
        super::write_projection_box(w, &self.projection_box);
    }

    fn build(&self, at: &BuildContext<'_>) -> Result<Els<f64>, BuildError> {
        let orders = armax_orders(at, self.nc)?;
        let mut b = super::armax_builder!(Els::builder(orders), self, at);
        if let Some(set) = at.projection(self.projection_radius, &self.projection_box) {
            b = b.projection(set);
        }
        b.build()
    }

    fn noise_order(&self) -> usize {
        self.nc
    }

    super::forgetting_capability!(Els<f64>);
}
