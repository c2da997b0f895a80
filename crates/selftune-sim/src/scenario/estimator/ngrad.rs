//! `kind = "ngrad"`: the normalized gradient ([`selftune_rls::NormalizedGradient`]);
//! no covariance (so no `p0`) and no forgetting factor.

use selftune_rls::{defaults, BuildError, NormalizedGradient};

use super::{read_projection_box, BuildContext, EstimatorSpec};
use crate::scenario::writer::TableWriter;
use crate::scenario::reader::TableReader;
use crate::scenario::ScenarioError;

/// `[estimator]` with `kind = "ngrad"`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NgradSection {
    /// `gain` γ ([`GRADIENT_GAIN`](selftune_rls::defaults::GRADIENT_GAIN)).
    pub gain: Option<f64>,
    /// `normalization_bias` ([`GRADIENT_NORMALIZATION_BIAS`](selftune_rls::defaults::GRADIENT_NORMALIZATION_BIAS)).
    pub normalization_bias: Option<f64>,
    /// `projection_radius`: θ̂ is projected onto the ball of this radius
    /// around θ₀ (the identification's fit, `theta0` or zeros) after each
    /// update (none); the same key as for `kind = "rls"`.
    pub projection_radius: Option<f64>,
    /// `projection_lower` and `projection_upper`: θ̂ is projected onto this
    /// box after each update (none; both or neither).
    pub projection_box: Option<(Vec<f64>, Vec<f64>)>,
}

impl EstimatorSpec for NgradSection {
    const NAME: &'static str = "ngrad";
    const KEYS: &'static [&'static str] = &[
        "gain",
        "normalization_bias",
        "projection_radius",
        "projection_lower",
        "projection_upper",
    ];
    type Estimator = NormalizedGradient<f64>;

    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError> {
        Ok(Self {
            gain: t.positive("gain")?,
            normalization_bias: t.non_negative("normalization_bias")?,
            projection_radius: t.positive("projection_radius")?,
            projection_box: read_projection_box(t)?,
        })
    }

    fn write(&self, w: &mut TableWriter) {
        w.put("gain", &self.gain);
        w.put("normalization_bias", &self.normalization_bias);
        w.put("projection_radius", &self.projection_radius);
        super::write_projection_box(w, &self.projection_box);
    }

    fn build(&self, at: &BuildContext<'_>) -> Result<NormalizedGradient<f64>, BuildError> {
        let mut b = NormalizedGradient::builder(at.n)
            .adaptation_gain(self.gain.unwrap_or(defaults::GRADIENT_GAIN))
            .normalization_bias(
                self.normalization_bias
                    .unwrap_or(defaults::GRADIENT_NORMALIZATION_BIAS),
            );
        if let Some(t) = at.theta0 {
            b = b.initial_parameters(t);
        }
        if let Some(set) = at.projection(self.projection_radius, &self.projection_box) {
            b = b.projection(set);
        }
        b.build()
    }
}
