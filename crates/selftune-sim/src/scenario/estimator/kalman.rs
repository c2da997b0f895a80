//! `kind = "kalman"`: Kalman-filter estimation of random-walk parameters
//! ([`selftune_rls::KalmanEstimator`]); no forgetting factor (the random
//! walk's variance R1 plays its part).

use selftune_rls::{defaults, BuildError, KalmanEstimator};

use super::{read_projection_box, BuildContext, EstimatorSpec};
use crate::scenario::writer::TableWriter;
use crate::scenario::reader::TableReader;
use crate::scenario::ScenarioError;

/// `[estimator]` with `kind = "kalman"`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct KalmanSection {
    /// `p0`: P₀ = p0·I ([`INITIAL_COVARIANCE_SCALE`](selftune_rls::defaults::INITIAL_COVARIANCE_SCALE)).
    pub p0: Option<f64>,
    /// `r1`: the parameters' random-walk variance ([`KALMAN_PROCESS_NOISE`](selftune_rls::defaults::KALMAN_PROCESS_NOISE)).
    pub r1: Option<f64>,
    /// `r2`: the measurement variance ([`KALMAN_MEASUREMENT_NOISE`](selftune_rls::defaults::KALMAN_MEASUREMENT_NOISE)).
    pub r2: Option<f64>,
    /// `projection_radius`: θ̂ is projected onto the ball of this radius
    /// around θ₀ (the identification's fit, `theta0` or zeros) after each
    /// update (none); the same key as for `kind = "rls"`.
    pub projection_radius: Option<f64>,
    /// `projection_lower` and `projection_upper`: θ̂ is projected onto this
    /// box after each update (none; both or neither).
    pub projection_box: Option<(Vec<f64>, Vec<f64>)>,
}

impl EstimatorSpec for KalmanSection {
    const NAME: &'static str = "kalman";
    const KEYS: &'static [&'static str] = &[
        "p0",
        "r1",
        "r2",
        "projection_radius",
        "projection_lower",
        "projection_upper",
    ];
    type Estimator = KalmanEstimator<f64>;

    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError> {
        Ok(Self {
            p0: t.positive("p0")?,
            r1: t.non_negative("r1")?,
            r2: t.positive("r2")?,
            projection_radius: t.positive("projection_radius")?,
            projection_box: read_projection_box(t)?,
        })
    }

    fn write(&self, w: &mut TableWriter) {
        w.put("p0", &self.p0);
        w.put("r1", &self.r1);
        w.put("r2", &self.r2);
        w.put("projection_radius", &self.projection_radius);
        super::write_projection_box(w, &self.projection_box);
    }

    fn build(&self, at: &BuildContext<'_>) -> Result<KalmanEstimator<f64>, BuildError> {
        let b = KalmanEstimator::builder(at.n)
            .process_noise_scalar(self.r1.unwrap_or(defaults::KALMAN_PROCESS_NOISE))
            .measurement_variance(self.r2.unwrap_or(defaults::KALMAN_MEASUREMENT_NOISE));
        let mut b = super::prior!(b, at, self.p0);
        if let Some(set) = at.projection(self.projection_radius, &self.projection_box) {
            b = b.projection(set);
        }
        b.build()
    }
}
