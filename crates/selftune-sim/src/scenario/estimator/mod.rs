//! `[estimator]`: the model structure every kind shares, and one file per
//! estimator kind.
//!
//! Each kind is one type, its section ([`RlsSection`], [`KalmanSection`], …),
//! in a file of its own (`estimator/<kind>.rs`). The type implements
//! [`EstimatorSpec`]: its spelling ([`NAME`](EstimatorSpec::NAME)), its keys
//! ([`KEYS`](EstimatorSpec::KEYS)), how it reads and checks them from the
//! table, how it builds its estimator, and the capabilities it has (a noise
//! order, a forgetting factor λ: an `Option`, never a stand-in value). As
//! argmin's executor never matches on a solver, nothing outside this module
//! matches on a kind: the one table of kinds, `estimator_kinds!` at the
//! end of this file, generates [`EstimatorKind`] (the `kind` spellings),
//! [`EstimatorMethod`] (a section per kind), [`ScenarioEstimator`] (an
//! estimator per kind) and the dispatch between them.
//!
//! A new estimator kind is one new file (its section and its
//! `EstimatorSpec`) and one row of that table. Its keys become `selftune
//! identify` flags (`--forgetting-factor` for `forgetting_factor`) through
//! [`EstimatorMethod::from_flags`], which reads them with the same reader.
//!
//! The reader refuses the keys a kind does not take (the reader's `finish`
//! lists those it does), and three keys of other kinds with the reason: `nc`
//! (an ARX kind estimates `C = 1`), `stability_radius`, and the projection
//! keys of a kind whose θ̂ is not its own state
//! ([`WITHOUT_PROJECTION`](EstimatorSpec::WITHOUT_PROJECTION)).

use selftune_core::{ArxOrders, Diagnostics, Estimator, Freeze};
use selftune_rls::{defaults, BuildError, ParameterSet, RlsError};

use super::reader::{Choice, LineMap, Lines, TableReader};
use super::writer::TableWriter;
use super::{measured, EstimatorInputs, ScenarioError, MAX_ORDER};

/// One estimator kind: its section's keys, read and checked from
/// `[estimator]`, and the estimator they build.
///
/// Implemented by each kind's section; the table `estimator_kinds!` lists
/// the implementations.
pub(crate) trait EstimatorSpec: Sized {
    /// The spelling of `estimator.kind`.
    const NAME: &'static str;
    /// The kind's own keys, in the order [`read`](Self::read) reads them
    /// (the flags of `selftune identify`; a test checks the two agree).
    const KEYS: &'static [&'static str];
    /// Why the kind takes no projection keys (its θ̂ is not its own state),
    /// or `None` if it takes them.
    const WITHOUT_PROJECTION: Option<&'static str> = None;
    /// The estimator the section builds.
    type Estimator;

    /// Reads and checks the kind's keys (the shared keys are read before).
    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError>;

    /// Writes the kind's keys (the reverse of [`read`](Self::read); a
    /// `None` field is left out).
    fn write(&self, w: &mut TableWriter);

    /// Builds the estimator.
    fn build(&self, at: &BuildContext<'_>) -> Result<Self::Estimator, BuildError>;

    /// The noise order `nc` (0: an ARX model, `C = 1`).
    fn noise_order(&self) -> usize {
        0
    }

    /// `Some(forgetting_factor)` (itself `None` when left at its default)
    /// for a kind with a forgetting factor λ; `None` for a kind without one.
    fn forgetting_factor(&self) -> Option<Option<f64>> {
        None
    }

    /// Sets λ; `false` (and nothing changed) for a kind without one.
    fn set_forgetting_factor(&mut self, _lambda: f64) -> bool {
        false
    }

    /// The estimator's forgetting factor, if the kind has one.
    fn forgetting(_estimator: &Self::Estimator) -> Option<&DynForgetting> {
        None
    }

    /// [`forgetting`](Self::forgetting), to change λ.
    fn forgetting_mut(_estimator: &mut Self::Estimator) -> Option<&mut DynForgetting> {
        None
    }
}

/// An estimator's forgetting factor, as the kinds with one expose it.
pub type DynForgetting = dyn selftune_core::Forgetting<f64, Error = RlsError>;

/// `[estimator]`: the model structure every kind shares, and the kind's keys.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorSection {
    /// `na` (4).
    pub na: usize,
    /// `nb` (5).
    pub nb: usize,
    /// `nk` (1).
    pub nk: usize,
    /// `constant` (false): a bias term `bias` in the model.
    pub constant: bool,
    /// `theta0`: θ₀ (zeros).
    pub theta0: Option<Vec<f64>>,
    /// `kind` (`"rls"`) and its keys.
    pub method: EstimatorMethod,
}

impl Default for EstimatorSection {
    fn default() -> Self {
        Self {
            na: 4,
            nb: 5,
            nk: 1,
            constant: false,
            theta0: None,
            method: EstimatorMethod::Rls(RlsSection::default()),
        }
    }
}

impl EstimatorSection {
    /// The kind.
    pub fn kind(&self) -> EstimatorKind {
        self.method.kind()
    }

    /// The noise order `nc` (0 for the ARX kinds).
    pub fn nc(&self) -> usize {
        self.method.noise_order()
    }

    /// The forgetting factor λ (`None` for a kind without one or left at its default).
    pub fn forgetting_factor(&self) -> Option<f64> {
        self.method.forgetting_factor().flatten()
    }

    /// Sets λ of an estimator with a forgetting factor (`rls`, `ud`, `els`,
    /// `rml`); `false` (and nothing changed) for another kind.
    pub fn set_forgetting_factor(&mut self, lambda: f64) -> bool {
        self.method.set_forgetting_factor(lambda)
    }
}

pub(super) fn read_estimator(
    mut t: TableReader<'_, '_>,
) -> Result<(EstimatorSection, Option<EstimatorInputs>), ScenarioError> {
    let kind = t.choice("kind")?.unwrap_or(EstimatorKind::Rls);
    let na = t.usize_in("na", 1, MAX_ORDER)?.unwrap_or(4);
    let (nb, nk, inputs) = measured::read_inputs(&mut t)?;
    let mut e = EstimatorSection {
        na,
        nb,
        nk,
        constant: t.bool("constant")?.unwrap_or(false),
        theta0: t.f64_array("theta0")?,
        ..EstimatorSection::default()
    };
    refuse_keys_of_other_kinds(&t, kind)?;
    e.method = EstimatorMethod::read(&mut t, kind)?;
    t.finish()?;
    Ok((e, inputs))
}

impl EstimatorMethod {
    /// Reads a kind's keys from flags, with the reader of `[estimator]`: the
    /// keys of `selftune identify`, so that its flags and the scenario keys
    /// are one list. Each value is written as on a command line: a number,
    /// `true` or `false`, a TOML array (`[1, 2]`), or else a string.
    ///
    /// # Errors
    ///
    /// A [`ScenarioError`] naming the key (`line` 0): a key the kind does not
    /// take, a value of the wrong type or out of range, a missing required
    /// key (`nc` of els and rml).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_sim::scenario::{EstimatorKind, EstimatorMethod};
    ///
    /// let m = EstimatorMethod::from_flags(EstimatorKind::Rls, &[("forgetting_factor", "0.99")])?;
    /// let EstimatorMethod::Rls(r) = m else { unreachable!() };
    /// assert_eq!(r.forgetting_factor, Some(0.99));
    /// let err = EstimatorMethod::from_flags(EstimatorKind::Rls, &[("r1", "1")]).unwrap_err();
    /// assert_eq!(err.key, "r1");
    /// # Ok::<(), selftune_sim::scenario::ScenarioError>(())
    /// ```
    pub fn from_flags(kind: EstimatorKind, flags: &[(&str, &str)]) -> Result<Self, ScenarioError> {
        let mut src = String::new();
        for (key, value) in flags {
            if !key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                return Err(ScenarioError::new(*key, "not a key of [estimator]"));
            }
            src.push_str(&format!("{key} = {}\n", toml_value(value)));
        }
        let at_key = |mut e: ScenarioError| {
            e.line = 0;
            e
        };
        let doc = toml::de::DeTable::parse(&src).map_err(|e| {
            let line = e.span().map_or(0, |s| Lines::new(&src).line(s.start));
            let key = flags.get(line.saturating_sub(1)).map_or("", |(k, _)| *k);
            ScenarioError::new(key, e.message().lines().next().unwrap_or("invalid value"))
        })?;
        let lines = Lines::new(&src);
        let mut seen = LineMap::new();
        let mut t = TableReader::new(&lines, "", doc.get_ref(), doc.span(), &mut seen);
        refuse_keys_of_other_kinds(&t, kind).map_err(at_key)?;
        let method = Self::read(&mut t, kind).map_err(at_key)?;
        t.finish().map_err(at_key)?;
        Ok(method)
    }
}

/// A command-line value as a TOML value: an integer, a float (Rust's
/// spelling, so `.5` and `1e4` are numbers), a boolean, an array as
/// written, or else a quoted string.
fn toml_value(text: &str) -> String {
    let text = text.trim();
    if let Ok(i) = text.parse::<i64>() {
        return i.to_string();
    }
    if let Ok(f) = text.parse::<f64>() {
        return match f {
            f if f.is_nan() => "nan".into(),
            f if f.is_infinite() => if f > 0.0 { "inf" } else { "-inf" }.into(),
            f => format!("{f:?}"),
        };
    }
    if matches!(text, "true" | "false") || (text.starts_with('[') && !text.contains('\n')) {
        return text.to_string();
    }
    format!("{text:?}")
}

/// `forgetting_factor` in (0, 1].
fn read_lambda(t: &mut TableReader<'_, '_>) -> Result<Option<f64>, ScenarioError> {
    t.f64_where(
        "forgetting_factor",
        |l| l > 0.0 && l <= 1.0,
        "must be in (0, 1]",
    )
}

/// `nc` (required, 1 to [`ArxOrders::MAX_NC`]), the ARMAX kinds' noise order.
fn read_nc(t: &mut TableReader<'_, '_>) -> Result<usize, ScenarioError> {
    let nc = t.usize_in("nc", 1, ArxOrders::MAX_NC)?;
    super::required(nc, t, "nc")
}

impl EstimatorKind {
    /// The kind spelled `name` in `estimator.kind`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::CHOICES
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, k)| *k)
    }

    /// Every kind's keys, once each, in the kinds' order (the estimator
    /// flags of `selftune identify`).
    pub fn all_keys() -> Vec<&'static str> {
        let mut keys: Vec<&'static str> = Vec::new();
        for (_, kind) in Self::CHOICES {
            for key in kind.keys() {
                if !keys.contains(key) {
                    keys.push(key);
                }
            }
        }
        keys
    }

    /// The spellings of the kinds whose keys include `key`, in order.
    pub fn taking(key: &str) -> Vec<&'static str> {
        let kinds = Self::CHOICES
            .iter()
            .filter(|(_, k)| k.keys().contains(&key));
        kinds.map(|(n, _)| *n).collect()
    }
}

/// The kinds whose keys include `key`, as `"a" or "b"`, or `a, b` with `quote` false.
fn kinds_with(key: &str, quote: bool) -> String {
    let names = EstimatorKind::taking(key);
    if quote {
        let quoted: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
        quoted.join(" or ")
    } else {
        names.join(", ")
    }
}

/// The keys one kind has and another lacks, refused with the reason (the
/// reader's `finish` refuses keys no kind has).
fn refuse_keys_of_other_kinds(
    t: &TableReader<'_, '_>,
    kind: EstimatorKind,
) -> Result<(), ScenarioError> {
    if !kind.keys().contains(&"nc") && t.line_if_present("nc").is_some() {
        return Err(t.error_at_key(
            "nc",
            format!(
                "`nc` needs kind = {} (kind `{kind}` estimates an ARX model, C = 1)",
                kinds_with("nc", true)
            ),
        ));
    }
    if !kind.keys().contains(&"stability_radius") && t.line_if_present("stability_radius").is_some()
    {
        return Err(t.error_at_key(
            "stability_radius",
            format!(
                "`stability_radius` needs kind = {}",
                kinds_with("stability_radius", true)
            ),
        ));
    }
    if let Some(reason) = kind.without_projection() {
        for key in ["projection_radius", "projection_lower", "projection_upper"] {
            if t.line_if_present(key).is_some() {
                return Err(t.error_at_key(
                    key,
                    format!(
                        "`{key}` needs an estimator whose θ̂ is its own state ({}): kind \
                         `{kind}` {reason}",
                        kinds_with("projection_radius", false)
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// What a kind's [`build`](EstimatorSpec::build) is given: the shared
/// structure, the number of parameters and the prior.
pub(crate) struct BuildContext<'a> {
    /// The section (`na`, `nb`, `nk`, `constant` for the ARMAX kinds).
    pub structure: &'a EstimatorSection,
    /// The number of parameters.
    pub n: usize,
    /// θ₀: the prior's, else the section's `theta0`.
    pub theta0: Option<&'a [f64]>,
    /// P₀ of the prior (row-major `n × n`), overriding the section's `p0`.
    pub prior_p0: Option<&'a [f64]>,
}

/// P₀ from the prior (a matrix) or the section (`p0·I`).
pub(crate) enum Covariance<'a> {
    Matrix(&'a [f64]),
    Scalar(f64),
}

impl<'a> BuildContext<'a> {
    /// P₀: the prior's matrix, else `p0·I` ([`INITIAL_COVARIANCE_SCALE`](defaults::INITIAL_COVARIANCE_SCALE) by default).
    pub fn p0(&self, scalar: Option<f64>) -> Covariance<'a> {
        match self.prior_p0 {
            Some(p0) => Covariance::Matrix(p0),
            None => Covariance::Scalar(scalar.unwrap_or(defaults::INITIAL_COVARIANCE_SCALE)),
        }
    }

    /// The projection set of the keys `projection_radius` (a ball around θ₀:
    /// the prior's, `theta0` or zeros) or `projection_lower`/`projection_upper`
    /// (a box), the same for every estimator kind that takes one.
    pub fn projection(
        &self,
        radius: Option<f64>,
        bounds: &Option<(Vec<f64>, Vec<f64>)>,
    ) -> Option<ParameterSet<f64>> {
        if let Some(radius) = radius {
            let zeros = vec![0.0; self.n];
            return Some(ParameterSet::ball(self.theta0.unwrap_or(&zeros), radius));
        }
        bounds
            .as_ref()
            .map(|(lower, upper)| ParameterSet::box_set(lower, upper))
    }
}

/// θ₀ and P₀ on an estimator builder with `initial_parameters`,
/// `initial_covariance` and `initial_covariance_scalar`.
macro_rules! prior {
    ($b:expr, $at:expr, $p0:expr) => {{
        let mut b = $b;
        if let Some(t) = $at.theta0 {
            b = b.initial_parameters(t);
        }
        match $at.p0($p0) {
            super::Covariance::Matrix(p) => b.initial_covariance(p),
            super::Covariance::Scalar(a) => b.initial_covariance_scalar(a),
        }
    }};
}
pub(crate) use prior;

/// The ARMAX kinds' shared keys on their builder: λ, the prior, the trace
/// bound and the dead zone.
macro_rules! armax_builder {
    ($b:expr, $s:expr, $at:expr) => {{
        let b = $b.forgetting_factor(
            $s.forgetting_factor
                .unwrap_or(selftune_rls::defaults::FORGETTING_FACTOR),
        );
        let mut b = super::prior!(b, $at, $s.p0);
        if let Some(t) = $s.trace_bound {
            b = b.trace_bound(t);
        }
        if let Some(w) = $s.dead_zone {
            b = b.dead_zone(w);
        }
        b
    }};
}
pub(crate) use armax_builder;

/// The forgetting capability of a kind whose section has a
/// `forgetting_factor: Option<f64>` and whose estimator `$e` implements
/// [`Forgetting`](selftune_core::Forgetting): the four
/// [`EstimatorSpec`] methods, written once.
macro_rules! forgetting_capability {
    ($e:ty) => {
        fn forgetting_factor(&self) -> Option<Option<f64>> {
            Some(self.forgetting_factor)
        }

        fn set_forgetting_factor(&mut self, lambda: f64) -> bool {
            self.forgetting_factor = Some(lambda);
            true
        }

        fn forgetting(e: &$e) -> Option<&super::DynForgetting> {
            Some(e)
        }

        fn forgetting_mut(e: &mut $e) -> Option<&mut super::DynForgetting> {
            Some(e)
        }
    };
}
pub(crate) use forgetting_capability;

/// The ARMAX orders of the section with `nc`, which must give `n` parameters.
fn armax_orders(at: &BuildContext<'_>, nc: usize) -> Result<ArxOrders, BuildError> {
    let e = at.structure;
    let orders = ArxOrders::armax(e.na, e.nb, nc, e.nk)
        .map_err(|_| BuildError::InvalidOption {
            field: "nc",
            reason: "must be between 1 and 32",
        })?
        .with_constant(e.constant);
    if orders.n_parameters() != at.n {
        return Err(BuildError::LengthMismatch {
            field: "parameters",
            expected: orders.n_parameters(),
            found: at.n,
        });
    }
    Ok(orders)
}

/// The prior of an estimator: θ₀ and P₀ (row-major), from the scenario or an identification run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Prior {
    /// θ₀.
    pub theta0: Option<Vec<f64>>,
    /// P₀, row-major `n × n`.
    pub p0: Option<Vec<f64>>,
}

/// Builds the estimator an `[estimator]` section describes, for `n` parameters,
/// with a prior that overrides the section's `theta0`/`p0`.
///
/// A key the section leaves out takes the library's default, from
/// [`selftune_rls::defaults`] (the same as the estimator's builder): λ = 1,
/// P₀ = 10⁴·I, θ₀ = 0; `kalman` R1 = 0.1·I, R2 = 1; `ngrad` γ = 1, bias = ε;
/// `window` L = 200, no prior.
///
/// # Errors
///
/// The estimator crate's [`BuildError`] for an option it refuses.
pub fn build_estimator(
    e: &EstimatorSection,
    n: usize,
    prior: &Prior,
) -> Result<ScenarioEstimator, BuildError> {
    let at = BuildContext {
        structure: e,
        n,
        theta0: prior.theta0.as_deref().or(e.theta0.as_deref()),
        prior_p0: prior.p0.as_deref(),
    };
    e.method.build(&at)
}

/// The one table of estimator kinds: each row is a variant, its
/// documentation, its module and section (implementing [`EstimatorSpec`];
/// the row declares the module and exports the section) and its estimator. It generates [`EstimatorKind`], [`EstimatorMethod`],
/// [`ScenarioEstimator`] and every dispatch between them.
macro_rules! estimator_kinds {
    ($( $(#[$doc:meta])* $variant:ident($module:ident::$section:ident => $estimator:ty), )+) => {
        $( mod $module; pub use $module::$section; )+

        /// `estimator.kind`.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        #[non_exhaustive]
        pub enum EstimatorKind {
            $( $(#[$doc])* $variant, )+
        }

        impl Choice for EstimatorKind {
            const CHOICES: &'static [(&'static str, Self)] =
                &[$( (<$section as EstimatorSpec>::NAME, Self::$variant) ),+];
        }

        impl core::fmt::Display for EstimatorKind {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                f.write_str(Choice::name(*self))
            }
        }

        impl EstimatorKind {
            /// The kind's own keys of `[estimator]` (not the shared `na`,
            /// `nb`, `nk`, `inputs`, `constant`, `theta0`), in reading order.
            pub fn keys(self) -> &'static [&'static str] {
                match self { $( Self::$variant => <$section as EstimatorSpec>::KEYS, )+ }
            }

            /// Whether the kind's estimator has a forgetting factor λ.
            pub fn has_forgetting_factor(self) -> bool {
                self.keys().contains(&"forgetting_factor")
            }

            fn without_projection(self) -> Option<&'static str> {
                match self { $( Self::$variant => <$section as EstimatorSpec>::WITHOUT_PROJECTION, )+ }
            }
        }

        /// `estimator.kind` and that kind's keys. A key left out takes the
        /// default of [`selftune_rls::defaults`].
        #[derive(Debug, Clone, PartialEq)]
        #[non_exhaustive]
        pub enum EstimatorMethod {
            $( $(#[$doc])* $variant($section), )+
        }

        impl EstimatorMethod {
            /// The kind.
            pub fn kind(&self) -> EstimatorKind {
                match self { $( Self::$variant(_) => EstimatorKind::$variant, )+ }
            }

            fn read(t: &mut TableReader<'_, '_>, kind: EstimatorKind) -> Result<Self, ScenarioError> {
                Ok(match kind { $( EstimatorKind::$variant => Self::$variant(<$section as EstimatorSpec>::read(t)?), )+ })
            }

            pub(crate) fn write(&self, w: &mut TableWriter) {
                match self { $( Self::$variant(s) => s.write(w), )+ }
            }

            fn build(&self, at: &BuildContext<'_>) -> Result<ScenarioEstimator, BuildError> {
                Ok(match self { $( Self::$variant(s) => ScenarioEstimator::$variant(Box::new(s.build(at)?)), )+ })
            }

            fn noise_order(&self) -> usize {
                match self { $( Self::$variant(s) => s.noise_order(), )+ }
            }

            fn forgetting_factor(&self) -> Option<Option<f64>> {
                match self { $( Self::$variant(s) => EstimatorSpec::forgetting_factor(s), )+ }
            }

            fn set_forgetting_factor(&mut self, lambda: f64) -> bool {
                match self { $( Self::$variant(s) => EstimatorSpec::set_forgetting_factor(s, lambda), )+ }
            }
        }

        /// The estimators a scenario can name (they share the error type [`RlsError`]).
        #[derive(Debug, Clone)]
        #[non_exhaustive]
        pub enum ScenarioEstimator {
            $( $(#[$doc])* $variant(Box<$estimator>), )+
        }

        impl ScenarioEstimator {
            /// The kind.
            pub fn kind(&self) -> EstimatorKind {
                match self { $( Self::$variant(_) => EstimatorKind::$variant, )+ }
            }

            /// The estimator's forgetting factor λ, `None` for a kind
            /// without one (kalman, ngrad, window).
            pub fn forgetting(&self) -> Option<&DynForgetting> {
                match self { $( Self::$variant(e) => <$section as EstimatorSpec>::forgetting(e), )+ }
            }

            /// [`forgetting`](Self::forgetting), to change λ.
            pub fn forgetting_mut(&mut self) -> Option<&mut DynForgetting> {
                match self { $( Self::$variant(e) => <$section as EstimatorSpec>::forgetting_mut(e), )+ }
            }
        }

        macro_rules! estimator {
            ($self_:expr, $e:ident => $body:expr) => {
                super::delegate!($self_, ScenarioEstimator { $($variant),+ }, $e => $body)
            };
        }
    };
}
/// A box's lower and upper corners.
type BoxBounds = (Vec<f64>, Vec<f64>);

/// `projection_lower` and `projection_upper` (both or neither, and not with
/// `projection_radius`).
fn read_projection_box(t: &mut TableReader<'_, '_>) -> Result<Option<BoxBounds>, ScenarioError> {
    match (
        t.f64_array("projection_lower")?,
        t.f64_array("projection_upper")?,
    ) {
        (Some(_), Some(_)) if t.line_if_present("projection_radius").is_some() => Err(t
            .error_at_key(
                "projection_radius",
                "give either `projection_radius` (a ball) or `projection_lower` and \
                 `projection_upper` (a box), not both",
            )),
        (Some(l), Some(u)) => Ok(Some((l, u))),
        (None, None) => Ok(None),
        (Some(_), None) => Err(t.error_at_key(
            "projection_lower",
            "`projection_lower` needs `projection_upper` (the box's other corner)",
        )),
        (None, Some(_)) => Err(t.error_at_key(
            "projection_upper",
            "`projection_upper` needs `projection_lower` (the box's other corner)",
        )),
    }
}

/// `projection_lower` and `projection_upper` of a box (nothing without one).
fn write_projection_box(w: &mut TableWriter, bounds: &Option<BoxBounds>) {
    if let Some((lower, upper)) = bounds {
        w.put("projection_lower", lower);
        w.put("projection_upper", upper);
    }
}

estimator_kinds! {
    /// `"rls"`: recursive least squares.
    Rls(rls::RlsSection => selftune_rls::Rls<f64>),
    /// `"ud"`: Bierman's UD-factorized RLS.
    Ud(ud::UdSection => selftune_rls::UdRls<f64>),
    /// `"kalman"`: Kalman-filter estimation (random-walk parameters).
    Kalman(kalman::KalmanSection => selftune_rls::KalmanEstimator<f64>),
    /// `"ngrad"`: the normalized gradient.
    Ngrad(ngrad::NgradSection => selftune_rls::NormalizedGradient<f64>),
    /// `"window"`: finite-history (sliding-window) least squares.
    Window(window::WindowSection => selftune_rls::WindowRls<f64>),
    /// `"els"`: extended least squares for an ARMAX model (needs `nc`).
    Els(els::ElsSection => selftune_rls::Els<f64>),
    /// `"rml"`: recursive maximum likelihood for an ARMAX model (needs `nc`).
    Rml(rml::RmlSection => selftune_rls::Rml<f64>),
}

impl Estimator<f64> for ScenarioEstimator {
    type Error = RlsError;
    fn update(&mut self, phi: &[f64], y: f64) -> Result<f64, RlsError> {
        estimator!(self, e => e.update(phi, y))
    }
    fn parameters(&self) -> &[f64] {
        estimator!(self, e => e.parameters())
    }
    fn reset(&mut self) {
        estimator!(self, e => e.reset())
    }
    fn n_parameters(&self) -> usize {
        estimator!(self, e => e.n_parameters())
    }
    fn n_regressors(&self) -> usize {
        estimator!(self, e => e.n_regressors())
    }
    fn predict(&self, phi: &[f64]) -> f64 {
        estimator!(self, e => e.predict(phi))
    }
    fn residual(&self, phi: &[f64], y: f64) -> f64 {
        estimator!(self, e => e.residual(phi, y))
    }
    fn diagnostics(&self) -> Diagnostics<f64> {
        estimator!(self, e => e.diagnostics())
    }
    fn update_weighted(&mut self, phi: &[f64], y: f64, weight: f64) -> Result<f64, RlsError> {
        estimator!(self, e => e.update_weighted(phi, y, weight))
    }
    fn weighting(&self) -> selftune_core::Weighting {
        estimator!(self, e => e.weighting())
    }
}

/// Every estimator a scenario names can freeze (the normalized gradient has
/// no covariance, so the enum does not implement `Covariance`).
impl Freeze<f64> for ScenarioEstimator {
    fn set_adaptation(&mut self, enabled: bool) {
        estimator!(self, e => e.set_adaptation(enabled))
    }
    fn adaptation_enabled(&self) -> bool {
        estimator!(self, e => e.adaptation_enabled())
    }
}

/// A [`ScenarioEstimator`] whose kind has a forgetting factor λ (rls, ud,
/// els, rml): the capability as a type, for the regulator's bounded
/// forgetting, which needs [`Forgetting`](selftune_core::Forgetting) of its
/// estimator (a trait bound). Made only by
/// [`ScenarioEstimator::with_forgetting`]; the kinds without λ (kalman,
/// ngrad, window) have no such value, so no stand-in λ exists.
#[derive(Debug, Clone)]
pub struct ForgettingEstimator(ScenarioEstimator);

impl ScenarioEstimator {
    /// The estimator as a [`ForgettingEstimator`] if its kind has a
    /// forgetting factor; itself back otherwise.
    ///
    /// # Errors
    ///
    /// The estimator itself, unchanged, for a kind without λ.
    pub fn with_forgetting(self) -> Result<ForgettingEstimator, Self> {
        if self.forgetting().is_some() {
            Ok(ForgettingEstimator(self))
        } else {
            Err(self)
        }
    }
}

impl ForgettingEstimator {
    /// The estimator.
    pub fn get(&self) -> &ScenarioEstimator {
        &self.0
    }

    /// The estimator, unwrapped.
    pub fn into_inner(self) -> ScenarioEstimator {
        self.0
    }

    /// Its forgetting factor (the kind has one by construction).
    fn lambda(&self) -> &DynForgetting {
        self.0
            .forgetting()
            .expect("a ForgettingEstimator is made only of a kind with λ")
    }
}

impl Estimator<f64> for ForgettingEstimator {
    type Error = RlsError;
    fn update(&mut self, phi: &[f64], y: f64) -> Result<f64, RlsError> {
        self.0.update(phi, y)
    }
    fn parameters(&self) -> &[f64] {
        self.0.parameters()
    }
    fn reset(&mut self) {
        self.0.reset()
    }
    fn n_parameters(&self) -> usize {
        self.0.n_parameters()
    }
    fn n_regressors(&self) -> usize {
        self.0.n_regressors()
    }
    fn predict(&self, phi: &[f64]) -> f64 {
        self.0.predict(phi)
    }
    fn residual(&self, phi: &[f64], y: f64) -> f64 {
        self.0.residual(phi, y)
    }
    fn diagnostics(&self) -> Diagnostics<f64> {
        self.0.diagnostics()
    }
    fn update_weighted(&mut self, phi: &[f64], y: f64, weight: f64) -> Result<f64, RlsError> {
        self.0.update_weighted(phi, y, weight)
    }
    fn weighting(&self) -> selftune_core::Weighting {
        self.0.weighting()
    }
}

impl Freeze<f64> for ForgettingEstimator {
    fn set_adaptation(&mut self, enabled: bool) {
        self.0.set_adaptation(enabled)
    }
    fn adaptation_enabled(&self) -> bool {
        self.0.adaptation_enabled()
    }
}

impl selftune_core::Forgetting<f64> for ForgettingEstimator {
    fn forgetting_factor(&self) -> f64 {
        self.lambda().forgetting_factor()
    }
    fn set_forgetting_factor(&mut self, lambda: f64) -> Result<(), RlsError> {
        self.0
            .forgetting_mut()
            .expect("a ForgettingEstimator is made only of a kind with λ")
            .set_forgetting_factor(lambda)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each kind's `KEYS` is what its reader reads, in order: the flags of
    /// `selftune identify` cannot drift from the scenario keys.
    #[test]
    fn each_kinds_keys_are_the_keys_its_reader_reads() {
        for &(name, kind) in EstimatorKind::CHOICES {
            let src = if kind.keys().contains(&"nc") {
                "nc = 1\n"
            } else {
                ""
            };
            let doc = toml::de::DeTable::parse(src).unwrap();
            let lines = Lines::new(src);
            let mut seen = LineMap::new();
            let mut t = TableReader::new(&lines, "", doc.get_ref(), doc.span(), &mut seen);
            EstimatorMethod::read(&mut t, kind).unwrap();
            assert_eq!(t.asked(), kind.keys(), "kind {name}");
        }
    }

    /// A flag's value is read as the same key of a file would be.
    #[test]
    fn flags_are_read_as_the_files_keys() {
        let m = EstimatorMethod::from_flags(
            EstimatorKind::Rls,
            &[
                ("forgetting_factor", ".5"),
                ("p0", "1e4"),
                ("forgetting", "directional"),
                ("reset_every", "3"),
            ],
        )
        .unwrap();
        let EstimatorMethod::Rls(r) = m else {
            panic!("{m:?}")
        };
        assert_eq!(r.forgetting_factor, Some(0.5));
        assert_eq!(r.p0, Some(1e4));
        assert_eq!(r.forgetting, Some(selftune_rls::Forgetting::Directional));
        assert_eq!(r.reset_every, Some(3));
        let e = EstimatorMethod::from_flags(EstimatorKind::Rls, &[("forgetting_factor", "1.5")])
            .unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.message.as_str()),
            (
                "forgetting_factor",
                "1.5 is out of range: must be in (0, 1]"
            )
        );
        let e = EstimatorMethod::from_flags(EstimatorKind::Window, &[("window_length", "x")])
            .unwrap_err();
        assert_eq!(e.message, "expected an integer, found a string");
        let e = EstimatorMethod::from_flags(EstimatorKind::Els, &[]).unwrap_err();
        assert_eq!((e.key.as_str(), e.message.as_str()), ("nc", "is required"));
        let e = EstimatorMethod::from_flags(EstimatorKind::Kalman, &[("nc", "1")]).unwrap_err();
        assert!(
            e.message.contains("`nc` needs kind = \"els\" or \"rml\""),
            "{e}"
        );
    }
}
