//! Building a [`Scenario`] in Rust, without TOML.
//!
//! Every section is plain data with public fields, and each section with
//! defaults implements [`Default`] with the values its reader gives a key
//! the file leaves out ([`SimulationSection::default`],
//! [`NoiseSection::default`], [`EstimatorSection::default`],
//! [`IdentificationSection::default`], [`MetricsSection::default`], …;
//! the estimator kinds' `None` fields take [`selftune_rls::defaults`] when
//! built). So the defaults have one source, the one the reader uses, and a
//! scenario is built with struct literals and `..Default::default()`:
//! [`Scenario::new`] takes the two required sections (`[plant]`,
//! `[controller]`) and gives the others their defaults; the optional
//! sections are `Option` fields set afterwards.
//!
//! No builder type: a builder would repeat every field of every section as
//! a setter (about 250 of them) and a struct literal already says which key
//! is set. What a literal cannot do is checked by
//! [`Scenario::checked`], which applies the reader's own checks (ranges,
//! relations between sections, the schedule, the faults) by reading
//! [`to_toml`](Scenario::to_toml)'s text back: one validator, the
//! reader, for files and for values. A scenario built in code need not be
//! checked to run, but an invalid one fails when it is built
//! ([`Scenario::run`], [`Scenario::simulation`]) or runs with what the
//! value says.
//!
//! A scenario and its file are the same value: `Scenario::from_toml(&s.to_toml())`
//! equals `s` for every scenario read from a file and every scenario the
//! studies build (the integration test `scenario_roundtrip`). Equality
//! ignores where a key was in the file (the line map, an event's or a
//! fault's `line`).
//!
//! The example is on [`Scenario::new`].

use super::*;
use crate::Target;

impl Scenario {
    /// A scenario of `plant` and `controller`, every other section at its
    /// default (the values a file without them reads to): `[simulation]`
    /// and `[metrics]` at [`Default`], no `[estimator]`, noise, PRBS,
    /// identification, reference, supervisor, events or faults.
    ///
    /// Each section's `Default` is what its reader gives a key a file leaves
    /// out (one source of the defaults), so a scenario is a struct literal per
    /// section with `..Default::default()`; [`checked`](Self::checked)
    /// applies the reader's checks to it. The repository's scenario
    /// reference ("Building a scenario in Rust") has the rules.
    ///
    /// # Examples
    ///
    /// A first-order plant under a PI (its zero on the plant's pole), a set-point step at 2 s:
    ///
    /// ```
    /// use selftune_sim::scenario::{
    ///     ControllerLaw, ControllerSection, EventSection, FopdtSection, PiSection, PlantSection,
    ///     Scenario, SimulationSection,
    /// };
    /// use selftune_sim::Target;
    ///
    /// let mut s = Scenario::new(
    ///     PlantSection::Fopdt(FopdtSection { gain: 2.0, time_constant: 0.5, ..Default::default() }),
    ///     ControllerSection {
    ///         reference: Some(0.0),
    ///         law: ControllerLaw::Pi(PiSection { kp: 0.4, ti: 0.5, tracking_time: None }),
    ///         ..Default::default()
    ///     },
    /// );
    /// s.simulation = SimulationSection { duration: 6.0, ..Default::default() };
    /// s.events.push(EventSection::new(2.0, "reference", Target::Value(1.0)));
    /// let s = s.checked()?;
    ///
    /// let run = s.run()?;
    /// let y = *run.result.trace.output.last().unwrap();
    /// assert!((y - 1.0).abs() < 0.02, "settled at the new set point: {y}");
    /// // the same run as a file
    /// assert_eq!(Scenario::from_toml(&s.to_toml())?, s);
    /// # Ok::<(), selftune_sim::scenario::ScenarioError>(())
    /// ```
    pub fn new(plant: PlantSection, controller: ControllerSection) -> Self {
        Self {
            simulation: SimulationSection::default(),
            plant,
            controller,
            reference: None,
            estimator: None,
            noise: None,
            prbs: None,
            identification: None,
            metrics: MetricsSection::default(),
            events: Vec::new(),
            faults: Vec::new(),
            supervisor: None,
            estimator_inputs: None,
            lines: LineMap::new(),
        }
    }

    /// The scenario with every check of [`Scenario::from_toml`] applied: each
    /// value in its range, the relations between sections, the schedule and
    /// the faults (a fault's noise seed set from `simulation.seed`, as a
    /// file's is).
    ///
    /// # Errors
    ///
    /// The [`ScenarioError`] the file [`to_toml`](Self::to_toml) writes would
    /// give, naming the key (its `line` 0: the value has no file).
    pub fn checked(self) -> Result<Self, ScenarioError> {
        let mut s = Scenario::from_toml(&self.to_toml()).map_err(|mut e| {
            e.line = 0;
            e
        })?;
        s.lines = LineMap::new();
        for e in &mut s.events {
            e.line = 0;
        }
        for f in &mut s.faults {
            f.line = 0;
        }
        Ok(s)
    }
}

/// Equal scenarios describe the same run: where their keys stood in a file
/// (the line map) does not count.
impl PartialEq for Scenario {
    fn eq(&self, other: &Self) -> bool {
        let Self {
            simulation,
            plant,
            controller,
            reference,
            estimator,
            noise,
            prbs,
            identification,
            metrics,
            events,
            faults,
            supervisor,
            estimator_inputs,
            lines: _,
        } = self;
        *simulation == other.simulation
            && *plant == other.plant
            && *controller == other.controller
            && *reference == other.reference
            && *estimator == other.estimator
            && *noise == other.noise
            && *prbs == other.prbs
            && *identification == other.identification
            && *metrics == other.metrics
            && *events == other.events
            && *faults == other.faults
            && *supervisor == other.supervisor
            && *estimator_inputs == other.estimator_inputs
    }
}

impl EventSection {
    /// An event at `time` (s) setting `signal` to `target` (a value, or a
    /// scale of the value in force); a step, made a ramp by
    /// [`ending`](Self::ending).
    pub fn new(time: f64, signal: impl Into<String>, target: Target) -> Self {
        let (value, scale) = match target {
            Target::Value(v) => (Some(v), None),
            Target::Scale(s) => (None, Some(s)),
        };
        Self {
            time,
            signal: signal.into(),
            value,
            scale,
            end: None,
            line: 0,
        }
    }

    /// The event as a ramp from its `time` to `end` (s).
    pub fn ending(self, end: f64) -> Self {
        Self {
            end: Some(end),
            ..self
        }
    }
}

/// An event is its keys: its line in the file does not count.
impl PartialEq for EventSection {
    fn eq(&self, o: &Self) -> bool {
        (self.time, &self.signal, self.value, self.scale, self.end)
            == (o.time, &o.signal, o.value, o.scale, o.end)
    }
}

/// A fault is its keys: its line in the file does not count.
impl PartialEq for FaultSection {
    fn eq(&self, o: &Self) -> bool {
        (&self.action, self.from, self.until) == (&o.action, o.from, o.until)
    }
}

impl DwigSection {
    /// Sets a parameter of the reference machine's table (a key of
    /// [`DWIG_KEYS`]), kept in the order of [`DWIG_KEYS`] (the order a file
    /// reads to).
    ///
    /// # Errors
    ///
    /// A [`ScenarioError`] at `plant.<key>` for a key that is not in [`DWIG_KEYS`].
    pub fn set_parameter(&mut self, key: &str, value: f64) -> Result<(), ScenarioError> {
        let rank = |k: &str| DWIG_KEYS.iter().position(|d| *d == k);
        let Some(at) = rank(key) else {
            return Err(ScenarioError::new(
                format!("plant.{key}"),
                format!(
                    "not a parameter of the DWIG (it has: {})",
                    DWIG_KEYS.join(", ")
                ),
            ));
        };
        self.parameters.retain(|(k, _)| *k != DWIG_KEYS[at]);
        let i = self
            .parameters
            .partition_point(|(k, _)| rank(k).is_some_and(|r| r < at));
        self.parameters.insert(i, (DWIG_KEYS[at], value));
        Ok(())
    }

    /// [`set_parameter`](Self::set_parameter) for a chain of settings.
    ///
    /// # Errors
    ///
    /// As [`set_parameter`](Self::set_parameter).
    pub fn with_parameter(mut self, key: &str, value: f64) -> Result<Self, ScenarioError> {
        self.set_parameter(key, value)?;
        Ok(self)
    }
}
