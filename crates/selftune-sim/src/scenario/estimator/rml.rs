//! `kind = "rml"`: recursive maximum likelihood for an ARMAX model
//! ([`selftune_rls::Rml`]): `nc` noise coefficients in θ, `Ĉ` kept inside
//! its stability radius by the estimator itself (so no other projection).

use selftune_rls::{BuildError, Rml};

use super::{armax_orders, read_lambda, BuildContext, EstimatorSpec};
use crate::scenario::writer::TableWriter;
use crate::scenario::reader::TableReader;
use crate::scenario::ScenarioError;

/// `[estimator]` with `kind = "rml"`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RmlSection {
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
    /// `stability_radius`: `Ĉ`'s roots are kept inside it
    /// ([`RML_STABILITY_RADIUS`](selftune_rls::defaults::RML_STABILITY_RADIUS)).
    pub stability_radius: Option<f64>,
}

impl EstimatorSpec for RmlSection {
    const NAME: &'static str = "rml";
    const KEYS: &'static [&'static str] = &[
        "nc",
        "forgetting_factor",
        "p0",
        "trace_bound",
        "dead_zone",
        "stability_radius",
    ];
    const WITHOUT_PROJECTION: Option<&'static str> =
        Some("projects Ĉ onto its stability region itself");
    type Estimator = Rml<f64>;

    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError> {
        Ok(Self {
            nc: super::read_nc(t)?,
            forgetting_factor: read_lambda(t)?,
            p0: t.positive("p0")?,
            trace_bound: t.positive("trace_bound")?,
            dead_zone: t.non_negative("dead_zone")?,
            stability_radius: t.f64_where(
                "stability_radius",
                |r| r > 0.0 && r <= 1.0,
                "must be in (0, 1]",
            )?,
        })
    }

    fn write(&self, w: &mut TableWriter) {
        w.put("nc", &self.nc);
        w.put("forgetting_factor", &self.forgetting_factor);
        w.put("p0", &self.p0);
        w.put("trace_bound", &self.trace_bound);
        w.put("dead_zone", &self.dead_zone);
        w.put("stability_radius", &self.stability_radius);
    }

    fn build(&self, at: &BuildContext<'_>) -> Result<Rml<f64>, BuildError> {
        let orders = armax_orders(at, self.nc)?;
        let mut b = super::armax_builder!(Rml::builder(orders), self, at);
        if let Some(r) = self.stability_radius {
            b = b.stability_radius(r);
        }
        b.build()
    }

    fn noise_order(&self) -> usize {
        self.nc
    }

    super::forgetting_capability!(Rml<f64>);
}
