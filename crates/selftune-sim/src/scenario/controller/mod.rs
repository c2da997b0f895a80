//! `[controller]`: the keys every kind shares, and one file per controller
//! kind.
//!
//! Each kind is one type, its section ([`PiSection`], [`MracSection`],
//! [`Regulated<GmvSection>`](Regulated), …), in a file of its own
//! (`controller/<kind>.rs`). The type implements `ControllerSpec`: its
//! spelling (`NAME`), its keys (`KEYS`), how it reads and checks them from
//! the table, how it builds its controller, and the capabilities it has (a
//! self-tuning regulator's keys, a control penalty ρ, an input it holds in
//! open loop, a number of estimated parameters of its own: an `Option`,
//! never a stand-in value). As argmin's executor never matches on a solver,
//! nothing outside this module matches on a kind: the one table of kinds,
//! `controller_kinds!` at the end of this file, generates [`ControllerKind`]
//! (the `kind` spellings), [`ControllerLaw`] (a section per kind) and the
//! dispatch between them.
//!
//! The self-tuning regulator kinds (gmv, mv, pole-placement, gpc) share the
//! regulator's keys and plumbing (`controller/regulator.rs`): each
//! implements only its law (`RegulatorLaw`: its keys and its design) and its
//! section is [`Regulated<L>`](Regulated). The controllers built are
//! [`ScenarioController`]'s variants (`controller/scenario_controller.rs`).
//!
//! A new controller kind is one new file (its section and its
//! `ControllerSpec`) and one row of the table; a kind that builds a
//! controller type no other kind builds also adds that type's variant to
//! [`ScenarioController`].
//!
//! The reader refuses the keys a kind does not take: the reader's `finish`
//! lists those it asked for, which are the shared keys and the kind's `KEYS`
//! (a test checks that each kind's reader asks for exactly its `KEYS`).

use selftune_control::{Actuator, ControlConfigError};

use super::reader::{Choice, TableReader};
use super::start::Start;
use super::{required, ControllerSection, Prior, Scenario, ScenarioError};

mod regulator;
mod scenario_controller;

pub(crate) use regulator::{labelled_names, orders, siso_orders};
pub use regulator::{parameter_names, AdaptationKind, Regulated, RegulatorSection, VariablesKind};
pub use scenario_controller::{
    ControllerFailure, ForgettingRegulator, ScenarioController, ScenarioDesign, ScenarioRegulator,
};

/// One controller kind: its section's keys, read and checked from
/// `[controller]`, and the controller they build.
///
/// Implemented by each kind's section; the table `controller_kinds!` lists
/// the implementations.
pub(crate) trait ControllerSpec: Sized {
    /// The spelling of `controller.kind`.
    const NAME: &'static str;
    /// The kind's own keys, in the order [`read`](Self::read) reads them
    /// (a test checks the two agree).
    const KEYS: &'static [&'static str];
    /// Whether the kind is a self-tuning regulator: it reads the
    /// regulator's keys after its own, and can carry measured inputs and a
    /// supervisor.
    const REGULATOR: bool = false;
    /// Whether the kind needs an `[estimator]` section.
    const NEEDS_ESTIMATOR: bool = false;
    /// Whether the run's trace has a health column (a controller whose
    /// health tells the stages of its experiment apart).
    const HEALTH_COLUMN: bool = false;
    /// The kind's required keys with a value: the smallest table its
    /// reader accepts (the test of `KEYS` reads it).
    const MINIMAL: &'static str = "";

    /// Reads and checks the kind's keys (the shared keys are read before).
    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError>;

    /// Builds the controller.
    fn build(&self, at: &ControllerContext<'_>) -> Result<ScenarioController, ScenarioError>;

    /// Checks the kind against the rest of the scenario (after the reader).
    fn check(&self, _s: &Scenario) -> Result<(), ScenarioError> {
        Ok(())
    }

    /// The regulator's keys of a self-tuning regulator kind.
    fn regulator(&self) -> Option<&RegulatorSection> {
        None
    }

    /// `Some(value)` for a kind without feedback that holds its input
    /// (`value` itself `None`: the initial input); `None` for a controller.
    fn held_input(&self) -> Option<Option<f64>> {
        None
    }

    /// `Some(control_penalty)` (itself `None` when left at its default) for
    /// a kind with a control penalty ρ; `None` for a kind without one.
    fn control_penalty(&self) -> Option<Option<f64>> {
        None
    }

    /// Sets ρ; `false` (and nothing changed) for a kind without one.
    fn set_control_penalty(&mut self, _rho: f64) -> bool {
        false
    }

    /// The number of parameters of the estimator of `[estimator]`, if the
    /// kind sets it itself; `None`: the ARX model of `[estimator]`.
    fn n_parameters(&self) -> Option<usize> {
        None
    }

    /// The names of the estimates the run records: by default θ's of the
    /// ARX model of `[estimator]` (none without one).
    fn estimate_names(
        &self,
        s: &Scenario,
        _controller: &ScenarioController,
    ) -> Result<Vec<String>, ScenarioError> {
        s.estimator
            .as_ref()
            .map(|e| orders(s, e).map(|o| labelled_names(s, o)))
            .transpose()
            .map(Option::unwrap_or_default)
    }
}

/// A boxed section is its kind (a large section stays out of line in
/// [`ControllerLaw`]).
impl<T: ControllerSpec> ControllerSpec for Box<T> {
    const NAME: &'static str = T::NAME;
    const KEYS: &'static [&'static str] = T::KEYS;
    const REGULATOR: bool = T::REGULATOR;
    const NEEDS_ESTIMATOR: bool = T::NEEDS_ESTIMATOR;
    const HEALTH_COLUMN: bool = T::HEALTH_COLUMN;
    const MINIMAL: &'static str = T::MINIMAL;

    fn read(t: &mut TableReader<'_, '_>) -> Result<Self, ScenarioError> {
        T::read(t).map(Box::new)
    }
    fn build(&self, at: &ControllerContext<'_>) -> Result<ScenarioController, ScenarioError> {
        (**self).build(at)
    }
    fn check(&self, s: &Scenario) -> Result<(), ScenarioError> {
        (**self).check(s)
    }
    fn regulator(&self) -> Option<&RegulatorSection> {
        (**self).regulator()
    }
    fn held_input(&self) -> Option<Option<f64>> {
        (**self).held_input()
    }
    fn control_penalty(&self) -> Option<Option<f64>> {
        (**self).control_penalty()
    }
    fn set_control_penalty(&mut self, rho: f64) -> bool {
        (**self).set_control_penalty(rho)
    }
    fn n_parameters(&self) -> Option<usize> {
        (**self).n_parameters()
    }
    fn estimate_names(
        &self,
        s: &Scenario,
        controller: &ScenarioController,
    ) -> Result<Vec<String>, ScenarioError> {
        (**self).estimate_names(s, controller)
    }
}

/// What a kind's [`build`](ControllerSpec::build) is given.
pub(crate) struct ControllerContext<'a> {
    /// The scenario (its `[estimator]`, `reference`, `rate_limit`, …).
    pub scenario: &'a Scenario,
    /// The start of the run.
    pub start: Start,
    /// The estimator's prior (an identification run's).
    pub prior: &'a Prior,
    /// The actuator of `limits` and `rate_limit`, if limited.
    pub actuator: Option<Actuator<f64>>,
}

/// A library's refusal of a controller's configuration, at `controller`.
pub(crate) fn control_error(s: &Scenario, e: ControlConfigError) -> ScenarioError {
    s.error_at("controller", e.to_string())
}

/// The actuator of `[controller]` (`limits`, `rate_limit`), if limited.
fn actuator(s: &Scenario, start: Start) -> Result<Option<Actuator<f64>>, ScenarioError> {
    let Some((lo, hi)) = start.limits else {
        return Ok(None);
    };
    let mut a =
        Actuator::new(lo, hi).map_err(|err| s.error_at("controller.limits", err.to_string()))?;
    if let Some(rate) = s.controller.rate_limit {
        a = a
            .with_rate_limit(rate * start.sample_time)
            .map_err(|err| s.error_at("controller.rate_limit", err.to_string()))?;
    }
    Ok(Some(a))
}

/// Builds the feedback controller of `[controller]` (not open loop).
pub(crate) fn build_controller(
    s: &Scenario,
    start: Start,
    prior: &Prior,
) -> Result<ScenarioController, ScenarioError> {
    let at = ControllerContext {
        scenario: s,
        start,
        prior,
        actuator: actuator(s, start)?,
    };
    s.controller.law.build(&at)
}

/// `limits = [low, high]`.
fn limits(t: &mut TableReader<'_, '_>) -> Result<Option<(f64, f64)>, ScenarioError> {
    match t.f64_array("limits")? {
        None => Ok(None),
        Some(v) if v.len() == 2 && v[0] < v[1] => Ok(Some((v[0], v[1]))),
        Some(_) => Err(t.error_here("limits", "must be [low, high] with low < high")),
    }
}

/// Reads `[controller]`: the shared keys, then the kind's.
pub(super) fn read_controller(
    mut t: TableReader<'_, '_>,
) -> Result<ControllerSection, ScenarioError> {
    let kind = required(t.choice::<ControllerKind>("kind")?, &t, "kind")?;
    let reference = t.f64("reference")?;
    let limits = limits(&mut t)?;
    let rate_limit = t.positive("rate_limit")?;
    let law = ControllerLaw::read(&mut t, kind)?;
    t.finish()?;
    Ok(ControllerSection {
        reference,
        limits,
        rate_limit,
        law,
    })
}

impl ControllerKind {
    /// The kind spelled `name` in `controller.kind`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::CHOICES
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, k)| *k)
    }

    /// The kind's own keys of `[controller]` (not the shared `kind`,
    /// `reference`, `limits`, `rate_limit`), in reading order: a regulator
    /// kind's law keys, then the regulator's.
    pub fn keys(self) -> Vec<&'static str> {
        let mut keys = self.own_keys().to_vec();
        if self.has_regulator() {
            keys.extend_from_slice(regulator::REGULATOR_KEYS);
        }
        keys
    }

    /// The spellings of the self-tuning regulator kinds, in order.
    pub fn regulators() -> Vec<&'static str> {
        let kinds = Self::CHOICES.iter().filter(|(_, k)| k.has_regulator());
        kinds.map(|(n, _)| *n).collect()
    }

    /// [`regulators`](Self::regulators) as a message lists them:
    /// "gmv, mv, pole-placement or gpc".
    pub fn regulators_listed() -> String {
        let regulators = Self::regulators();
        match regulators.split_last() {
            Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
            _ => regulators.join(", "),
        }
    }
}

/// The one table of controller kinds: each row is a variant, its
/// documentation, its module (declared here, its public items exported) and
/// its section (implementing `ControllerSpec`). It generates
/// [`ControllerKind`], [`ControllerLaw`] and every dispatch between them.
macro_rules! controller_kinds {
    ($( $(#[$doc:meta])* $variant:ident($module:ident => $section:ty), )+) => {
        $( mod $module; pub use $module::*; )+

        /// `controller.kind`.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        #[non_exhaustive]
        pub enum ControllerKind {
            $( $(#[$doc])* $variant, )+
        }

        impl Choice for ControllerKind {
            const CHOICES: &'static [(&'static str, Self)] =
                &[$( (<$section as ControllerSpec>::NAME, Self::$variant) ),+];
        }

        impl core::fmt::Display for ControllerKind {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                f.write_str(Choice::name(*self))
            }
        }

        impl ControllerKind {
            fn own_keys(self) -> &'static [&'static str] {
                match self { $( Self::$variant => <$section as ControllerSpec>::KEYS, )+ }
            }

            /// Whether the kind is a self-tuning regulator (gmv, mv,
            /// pole-placement, gpc: the regulator's keys, measured inputs,
            /// a supervisor).
            pub fn has_regulator(self) -> bool {
                match self { $( Self::$variant => <$section as ControllerSpec>::REGULATOR, )+ }
            }

            /// Whether the controller is a self-tuning regulator or the
            /// direct self-tuner (needs `[estimator]`).
            pub fn is_adaptive(self) -> bool {
                match self { $( Self::$variant => <$section as ControllerSpec>::NEEDS_ESTIMATOR, )+ }
            }

            /// Whether the run's trace has a health column (the auto-tuner's stages).
            pub fn health_column(self) -> bool {
                match self { $( Self::$variant => <$section as ControllerSpec>::HEALTH_COLUMN, )+ }
            }

            /// The smallest body of `[controller]` after `kind` that the
            /// kind's reader accepts: its required keys with a value.
            pub fn minimal_table(self) -> &'static str {
                match self { $( Self::$variant => <$section as ControllerSpec>::MINIMAL, )+ }
            }
        }

        /// `controller.kind` and that kind's keys.
        #[derive(Debug, Clone, PartialEq)]
        #[non_exhaustive]
        pub enum ControllerLaw {
            $( $(#[$doc])* $variant($section), )+
        }

        impl ControllerLaw {
            /// The kind.
            pub fn kind(&self) -> ControllerKind {
                match self { $( Self::$variant(_) => ControllerKind::$variant, )+ }
            }

            /// The self-tuning regulator's keys (`None` for a kind without a regulator).
            pub fn regulator(&self) -> Option<&RegulatorSection> {
                match self { $( Self::$variant(s) => ControllerSpec::regulator(s), )+ }
            }

            /// `Some(value)` for an open loop (the input held, `None`: the
            /// initial input); `None` for a controller.
            pub fn held_input(&self) -> Option<Option<f64>> {
                match self { $( Self::$variant(s) => ControllerSpec::held_input(s), )+ }
            }

            /// `Some(ρ)` (itself `None` when left at its default) for a kind
            /// with a control penalty (gmv); `None` for a kind without one.
            pub fn control_penalty(&self) -> Option<Option<f64>> {
                match self { $( Self::$variant(s) => ControllerSpec::control_penalty(s), )+ }
            }

            /// Sets ρ of a kind with a control penalty; `false` (and
            /// nothing changed) for another kind.
            pub fn set_control_penalty(&mut self, rho: f64) -> bool {
                match self { $( Self::$variant(s) => ControllerSpec::set_control_penalty(s, rho), )+ }
            }

            fn read(t: &mut TableReader<'_, '_>, kind: ControllerKind) -> Result<Self, ScenarioError> {
                Ok(match kind { $( ControllerKind::$variant => Self::$variant(<$section as ControllerSpec>::read(t)?), )+ })
            }

            fn build(&self, at: &ControllerContext<'_>) -> Result<ScenarioController, ScenarioError> {
                match self { $( Self::$variant(s) => ControllerSpec::build(s, at), )+ }
            }

            pub(crate) fn check(&self, s: &Scenario) -> Result<(), ScenarioError> {
                match self { $( Self::$variant(k) => ControllerSpec::check(k, s), )+ }
            }

            pub(crate) fn n_parameters(&self) -> Option<usize> {
                match self { $( Self::$variant(s) => ControllerSpec::n_parameters(s), )+ }
            }

            pub(crate) fn estimate_names(
                &self,
                s: &Scenario,
                controller: &ScenarioController,
            ) -> Result<Vec<String>, ScenarioError> {
                match self { $( Self::$variant(k) => ControllerSpec::estimate_names(k, s, controller), )+ }
            }
        }
    };
}

controller_kinds! {
    /// `"open-loop"`: a held input.
    OpenLoop(open_loop => OpenLoopSection),
    /// `"gmv"`: generalized minimum variance.
    Gmv(gmv => Regulated<GmvSection>),
    /// `"mv"`: minimum variance (GMV with ρ = 0).
    Mv(mv => Regulated<MvSection>),
    /// `"pole-placement"`: indirect pole placement with integral action.
    PolePlacement(pole_placement => Regulated<PolePlacementSection>),
    /// `"pi"`: a fixed-gain PI.
    Pi(pi => PiSection),
    /// `"gpc"`: generalized predictive control (needs `incremental = true`).
    Gpc(gpc => Regulated<GpcSection>),
    /// `"direct-mv"`: the direct self-tuner (Åström & Wittenmark 1973); its
    /// estimator is `[estimator]`'s kind and prior (the section's `na`,
    /// `nb`, `nk` are not used).
    DirectMv(direct_mv => DirectMvSection),
    /// `"mrac"`: model-reference adaptive control (`law`, `reference_model`, …; no `[estimator]`).
    Mrac(mrac => Box<MracSection>),
    /// `"pid"`: a fixed-gain PID.
    Pid(pid => PidSection),
    /// `"autotune"`: a relay experiment, then certified PI/PID gains.
    Autotune(autotune => AutotuneSection),
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::reader::{LineMap, Lines};

    /// Each kind's keys are what its reader reads, in order (so the
    /// unknown-key message, which lists the keys read, lists the kind's
    /// `KEYS`): the reader of each kind reads its smallest table.
    #[test]
    fn each_kinds_keys_are_the_keys_its_reader_reads() {
        for &(name, kind) in ControllerKind::CHOICES {
            let src = kind.minimal_table();
            let doc = toml::de::DeTable::parse(src).unwrap();
            let lines = Lines::new(src);
            let mut seen = LineMap::new();
            let mut t = TableReader::new(&lines, "", doc.get_ref(), doc.span(), &mut seen);
            ControllerLaw::read(&mut t, kind).unwrap_or_else(|e| panic!("kind {name}: {e}"));
            assert_eq!(t.asked(), kind.keys(), "kind {name}");
            t.finish().unwrap_or_else(|e| panic!("kind {name}: {e}"));
        }
    }

    /// The names of the `fn`s and `const`s at the top level of the block
    /// after `header` in this file's source.
    fn items_after(header: &str) -> Vec<String> {
        let src = include_str!("mod.rs");
        let rest = &src[src.find(header).expect("the header")..];
        let mut depth = 0usize;
        let mut names = Vec::new();
        for line in rest.lines() {
            let line = line.trim_start();
            if depth == 1 && !line.starts_with("//") {
                for prefix in ["fn ", "const "] {
                    if let Some(sig) = line.strip_prefix(prefix) {
                        let end = sig.find(|c: char| !(c.is_alphanumeric() || c == '_'));
                        names.push(sig[..end.unwrap_or(sig.len())].to_string());
                    }
                }
            }
            depth += line.matches('{').count();
            depth = depth.saturating_sub(line.matches('}').count());
            if depth == 0 && !names.is_empty() {
                break;
            }
        }
        names.sort();
        names
    }

    /// The boxed section (mrac's) forwards every item of the trait: a
    /// provided method left out would give the boxed kind the default.
    #[test]
    fn a_boxed_section_forwards_every_item() {
        let of_trait = items_after("pub(crate) trait ControllerSpec: Sized {");
        let of_box = items_after("impl<T: ControllerSpec> ControllerSpec for Box<T> {");
        assert!(of_trait.len() >= 14, "{of_trait:?}");
        assert_eq!(of_box, of_trait);
    }

    /// The scenario checks that name the regulator kinds list them from the
    /// table.
    #[test]
    fn the_refusals_name_the_regulator_kinds() {
        let pi = "[plant]\nmodel = \"dwig\"\n[controller]\nkind = \"pi\"\nkp = 1.0\nti = 1.0\n";
        let supervised = format!("{pi}[supervisor]\nbackup_kp = 1.0\nbackup_ti = 1.0\n");
        let e = crate::scenario::Scenario::from_toml(&supervised).unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.message.as_str()),
            (
                "supervisor",
                "`pi` is not adaptive: a supervisor needs gmv, mv, pole-placement or gpc"
            )
        );
        let measured = format!("{pi}[estimator]\ninputs = [\"u\", \"torque\"]\n");
        let e = crate::scenario::Scenario::from_toml(&measured).unwrap_err();
        assert_eq!(
            e.message,
            "measured inputs need a self-tuning regulator (gmv, mv, pole-placement, gpc), not `pi`"
        );
    }

    /// The generated lists name the kinds the hand-written ones did (the
    /// kinds of issue 25's start, in their order; a kind added later may
    /// join a list).
    #[test]
    fn the_generated_lists_are_the_kinds() {
        const BEFORE: [&str; 10] = [
            "open-loop",
            "gmv",
            "mv",
            "pole-placement",
            "pi",
            "gpc",
            "direct-mv",
            "mrac",
            "pid",
            "autotune",
        ];
        let before = |names: Vec<&'static str>| -> Vec<&'static str> {
            names.into_iter().filter(|n| BEFORE.contains(n)).collect()
        };
        let names: Vec<_> = ControllerKind::CHOICES.iter().map(|(n, _)| *n).collect();
        assert_eq!(before(names), BEFORE);
        assert_eq!(
            before(ControllerKind::regulators()),
            ["gmv", "mv", "pole-placement", "gpc"]
        );
        let kinds = |f: fn(ControllerKind) -> bool| -> Vec<&'static str> {
            let chosen = ControllerKind::CHOICES.iter().filter(|(_, k)| f(*k));
            before(chosen.map(|(n, _)| *n).collect())
        };
        assert_eq!(
            kinds(ControllerKind::is_adaptive),
            ["gmv", "mv", "pole-placement", "gpc", "direct-mv"]
        );
        assert_eq!(kinds(ControllerKind::health_column), ["autotune"]);
        assert_eq!(ControllerKind::from_name("pid"), Some(ControllerKind::Pid));
        assert_eq!(ControllerKind::from_name("no-such-kind"), None);
    }
}
