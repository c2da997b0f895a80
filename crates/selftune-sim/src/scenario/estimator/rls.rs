//! `kind = "rls"`: recursive least squares ([`selftune_rls::Rls`]), with its
//! forgetting (exponential or directional), its covariance form and its
//! guards on P (a trace bound, a constant trace, diagonal bounds, resets).

use selftune_rls::{defaults, BuildError, CovarianceReset, CovarianceUpdate, Forgetting, Rls};

use super::{read_lambda, read_projection_box, BuildContext, EstimatorSpec};
use crate::scenario::writer::TableWriter;
use crate::scenario::reader::{library_choice, TableReader};
use crate::scenario::ScenarioError;

/// `[estimator]` with `kind = "rls"`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RlsSection {
    /// `forgetting_factor` λ ([`FORGETTING_FACTOR`](selftune_rls::defaults::FORGETTING_FACTOR)).
    pub forgetting_factor: Option<f64>,
    /// `forgetting` (`"exponential"`).
    pub forgetting: Option<Forgetting>,
    /// `p0`: P₀ = p0·I ([`INITIAL_COVARIANCE_SCALE`](selftune_rls::defaults::INITIAL_COVARIANCE_SCALE)).
    pub p0: Option<f64>,
    /// `covariance_update` (`"standard"`).
    pub covariance_update: Option<CovarianceUpdate>,
    /// `trace_bound`: an upper bound on trace(P) (none).
    pub trace_bound: Option<f64>,
    /// `constant_trace`: keep trace(P) at this value (none).
    pub constant_trace: Option<f64>,
    /// `diagonal_min` and `diagonal_max`: keep every diagonal entry of P in
    /// `[min, max]` (none; both or neither). At most one of `trace_bound`,
    /// `constant_trace` and these bounds (they are one guard on P).
    pub diagonal_bounds: Option<(f64, f64)>,
    /// `reset_every`: reset P to P₀ every this many accepted samples (none).
    pub reset_every: Option<u64>,
    /// `reset_below_trace`: reset P to P₀ whenever trace(P) falls below this
    /// value (none; not with `reset_every`).
    pub reset_below_trace: Option<f64>,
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

library_choice!(Forgetting {
    Forgetting::Exponential = "exponential",
    Forgetting::Directional = "directional",
});

library_choice!(CovarianceUpdate {
    CovarianceUpdate::Standard = "standard",
    CovarianceUpdate::Symmetrized = "symmetric",
    CovarianceUpdate::Joseph = "joseph",
});

impl EstimatorSpec for RlsSection {
    const NAME: &'static str = "rls";
    const KEYS: &'static [&'static str] = &[
        "forgetting_factor",
        "forgetting",
        "p0",
        "covariance_update",
        "trace_bound",
        "constant_trace",
        "diagonal_min",
        "diagonal_max",
        "reset_every",
        "reset_below_trace",
        "dead_zone",
        "projection_radius",
        "projection_lower",
        "projection_upper",
    ];
    type Estimator = Rls<f64>;

    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError> {
        Ok(Self {
            forgetting_factor: read_lambda(t)?,
            forgetting: t.choice("forgetting")?,
            p0: t.positive("p0")?,
            covariance_update: t.choice("covariance_update")?,
            trace_bound: t.positive("trace_bound")?,
            constant_trace: t.positive("constant_trace")?,
            diagonal_bounds: read_diagonal_bounds(t)?,
            reset_every: read_reset_every(t)?,
            reset_below_trace: t.positive("reset_below_trace")?,
            dead_zone: t.non_negative("dead_zone")?,
            projection_radius: t.positive("projection_radius")?,
            projection_box: read_projection_box(t)?,
        })
    }

    fn write(&self, w: &mut TableWriter) {
        w.put("forgetting_factor", &self.forgetting_factor);
        w.choice("forgetting", self.forgetting);
        w.put("p0", &self.p0);
        w.choice("covariance_update", self.covariance_update);
        w.put("trace_bound", &self.trace_bound);
        w.put("constant_trace", &self.constant_trace);
        if let Some((lo, hi)) = self.diagonal_bounds {
            w.put("diagonal_min", &lo);
            w.put("diagonal_max", &hi);
        }
        w.put("reset_every", &self.reset_every);
        w.put("reset_below_trace", &self.reset_below_trace);
        w.put("dead_zone", &self.dead_zone);
        w.put("projection_radius", &self.projection_radius);
        super::write_projection_box(w, &self.projection_box);
    }

    fn build(&self, at: &BuildContext<'_>) -> Result<Rls<f64>, BuildError> {
        let r = self;
        let b = Rls::builder(at.n)
            .forgetting_factor(r.forgetting_factor.unwrap_or(defaults::FORGETTING_FACTOR));
        let mut b = super::prior!(b, at, r.p0);
        if let Some(form) = r.covariance_update {
            b = b.covariance_update(form);
        }
        if let Some(f) = r.forgetting {
            b = b.forgetting(f);
        }
        if let Some(t) = r.trace_bound {
            b = b.trace_bound(t);
        }
        if let Some(t) = r.constant_trace {
            b = b.constant_trace(t);
        }
        if let Some((min, max)) = r.diagonal_bounds {
            b = b.diagonal_bounds(min, max);
        }
        if let Some(samples) = r.reset_every {
            b = b.covariance_reset(CovarianceReset::Every { samples });
        }
        if let Some(min_trace) = r.reset_below_trace {
            b = b.covariance_reset(CovarianceReset::WhenTraceBelow { min_trace });
        }
        if let Some(w) = r.dead_zone {
            b = b.dead_zone(w);
        }
        if let Some(set) = at.projection(r.projection_radius, &r.projection_box) {
            b = b.projection(set);
        }
        b.build()
    }

    super::forgetting_capability!(Rls<f64>);
}

/// `diagonal_min` and `diagonal_max` (both or neither, `0 < min < max`), and
/// at most one guard on P: `trace_bound`, `constant_trace` or these bounds.
fn read_diagonal_bounds(t: &mut TableReader<'_, '_>) -> Result<Option<(f64, f64)>, ScenarioError> {
    let guards = ["trace_bound", "constant_trace", "diagonal_min"];
    let given: Vec<&str> = guards
        .iter()
        .copied()
        .filter(|k| t.line_if_present(k).is_some())
        .collect();
    if given.len() > 1 {
        return Err(t.error_at_key(
            given[1],
            format!(
                "`{}` and `{}` are both guards on P: give one of `trace_bound`, \
                 `constant_trace` or `diagonal_min`/`diagonal_max`",
                given[0], given[1]
            ),
        ));
    }
    match (t.positive("diagonal_min")?, t.positive("diagonal_max")?) {
        (Some(lo), Some(hi)) if lo < hi => Ok(Some((lo, hi))),
        (Some(_), Some(_)) => Err(t.error_at_key(
            "diagonal_max",
            "`diagonal_max` must be greater than `diagonal_min`",
        )),
        (None, None) => Ok(None),
        (Some(_), None) => Err(t.error_at_key(
            "diagonal_min",
            "`diagonal_min` needs `diagonal_max` (the bounds on P's diagonal)",
        )),
        (None, Some(_)) => Err(t.error_at_key(
            "diagonal_max",
            "`diagonal_max` needs `diagonal_min` (the bounds on P's diagonal)",
        )),
    }
}

/// `reset_every` (at least 1, not with `reset_below_trace`).
fn read_reset_every(t: &mut TableReader<'_, '_>) -> Result<Option<u64>, ScenarioError> {
    if t.line_if_present("reset_every").is_some()
        && t.line_if_present("reset_below_trace").is_some()
    {
        return Err(t.error_at_key(
            "reset_below_trace",
            "give either `reset_every` (a schedule) or `reset_below_trace`, not both",
        ));
    }
    match t.u64("reset_every")? {
        Some(0) => Err(t.error_at_key("reset_every", "`reset_every` must be at least 1")),
        n => Ok(n),
    }
}
