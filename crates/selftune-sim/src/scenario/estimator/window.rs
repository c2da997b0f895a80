//! `kind = "window"`: finite-history (sliding-window) least squares
//! ([`selftune_rls::WindowRls`]). Its θ̂ is computed from the window, so it
//! takes no projection; it has no forgetting factor (it forgets a sample
//! after `window_length`).

use selftune_rls::{defaults, BuildError, WindowForm, WindowRls};

use super::{BuildContext, EstimatorSpec};
use crate::scenario::writer::TableWriter;
use crate::scenario::reader::{library_choice, TableReader};
use crate::scenario::ScenarioError;

/// `[estimator]` with `kind = "window"`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WindowSection {
    /// `window_length` L in samples, at least n + 1 and at most 10⁶
    /// ([`WINDOW_LENGTH`](selftune_rls::defaults::WINDOW_LENGTH)).
    pub window_length: Option<usize>,
    /// `p0`: a fixed regularizing prior P₀ = p0·I around `theta0`, added to the
    /// window's information matrix (none).
    pub p0: Option<f64>,
    /// `condition_threshold`: the condition estimate above which the estimate
    /// is held (the library's default).
    pub condition_threshold: Option<f64>,
    /// `form`: the numerical form of the finite history (`"auto"`, the
    /// library's default [`WindowForm::Auto`](selftune_rls::WindowForm::Auto)).
    pub form: Option<WindowForm>,
}

library_choice!(WindowForm {
    WindowForm::Auto = "auto",
    WindowForm::Covariance = "covariance",
    WindowForm::Factor = "factor",
});

impl EstimatorSpec for WindowSection {
    const NAME: &'static str = "window";
    const KEYS: &'static [&'static str] = &["window_length", "p0", "condition_threshold", "form"];
    const WITHOUT_PROJECTION: Option<&'static str> = Some("computes θ̂ from its window");
    type Estimator = WindowRls<f64>;

    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError> {
        Ok(Self {
            window_length: t.usize_in("window_length", 2, 1_000_000)?,
            p0: t.positive("p0")?,
            condition_threshold: t.f64_where(
                "condition_threshold",
                |c| c > 1.0,
                "must be greater than 1",
            )?,
            form: t.choice("form")?,
        })
    }

    /// The prior is the diagonal of a P₀ matrix (WindowRls takes a diagonal
    /// prior), or `p0·I`; none by default.
    fn write(&self, w: &mut TableWriter) {
        w.put("window_length", &self.window_length);
        w.put("p0", &self.p0);
        w.put("condition_threshold", &self.condition_threshold);
        w.choice("form", self.form);
    }

    fn build(&self, at: &BuildContext<'_>) -> Result<WindowRls<f64>, BuildError> {
        let n = at.n;
        let mut b = WindowRls::builder(n)
            .window_length(self.window_length.unwrap_or(defaults::WINDOW_LENGTH));
        if let Some(t) = at.theta0 {
            b = b.initial_parameters(t);
        }
        b = match (at.prior_p0, self.p0) {
            (Some(p), _) => {
                let diag: Vec<f64> = (0..n).map(|i| p[i * n + i]).collect();
                b.prior_covariance_diagonal(&diag)
            }
            (None, Some(a)) => b.prior_covariance_scalar(a),
            (None, None) => b,
        };
        if let Some(c) = self.condition_threshold {
            b = b.condition_threshold(c);
        }
        if let Some(f) = self.form {
            b = b.form(f);
        }
        b.build()
    }
}
