//! `kind = "ud"`: Bierman's UD-factorized RLS ([`selftune_rls::UdRls`]).

use selftune_rls::{defaults, BuildError, UdRls};

use super::{read_lambda, read_projection_box, BuildContext, EstimatorSpec};
use crate::scenario::writer::TableWriter;
use crate::scenario::reader::TableReader;
use crate::scenario::ScenarioError;

/// `[estimator]` with `kind = "ud"`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UdSection {
    /// `forgetting_factor` λ ([`FORGETTING_FACTOR`](selftune_rls::defaults::FORGETTING_FACTOR)).
    pub forgetting_factor: Option<f64>,
    /// `p0`: P₀ = p0·I ([`INITIAL_COVARIANCE_SCALE`](selftune_rls::defaults::INITIAL_COVARIANCE_SCALE)).
    pub p0: Option<f64>,
    /// `projection_radius`: θ̂ is projected onto the ball of this radius
    /// around θ₀ (the identification's fit, `theta0` or zeros) after each
    /// update (none); the same key as for `kind = "rls"`.
    pub projection_radius: Option<f64>,
    /// `projection_lower` and `projection_upper`: θ̂ is projected onto this
    /// box after each update (none; both or neither).
    pub projection_box: Option<(Vec<f64>, Vec<f64>)>,
}

impl EstimatorSpec for UdSection {
    const NAME: &'static str = "ud";
    const KEYS: &'static [&'static str] = &[
        "forgetting_factor",
        "p0",
        "projection_radius",
        "projection_lower",
        "projection_upper",
    ];
    type Estimator = UdRls<f64>;

    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError> {
        Ok(Self {
            forgetting_factor: read_lambda(t)?,
            p0: t.positive("p0")?,
            projection_radius: t.positive("projection_radius")?,
            projection_box: read_projection_box(t)?,
        })
    }

    fn write(&self, w: &mut TableWriter) {
        w.put("forgetting_factor", &self.forgetting_factor);
        w.put("p0", &self.p0);
        w.put("projection_radius", &self.projection_radius);
        super::write_projection_box(w, &self.projection_box);
    }

    fn build(&self, at: &BuildContext<'_>) -> Result<UdRls<f64>, BuildError> {
        let b = UdRls::builder(at.n).forgetting_factor(
            self.forgetting_factor
                .unwrap_or(defaults::FORGETTING_FACTOR),
        );
        let mut b = super::prior!(b, at, self.p0);
        if let Some(set) = at.projection(self.projection_radius, &self.projection_box) {
            b = b.projection(set);
        }
        b.build()
    }

    super::forgetting_capability!(UdRls<f64>);
}
