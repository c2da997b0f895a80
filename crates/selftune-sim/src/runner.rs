//! The runner: a plant, a law, a sample time and a schedule, stepped to the end.
//!
//! Each sample `k` at `t_k = k·Ts` the runner
//!
//! 1. applies the events due at `t_k` and advances any reference ramp; the
//!    reference is its level plus the [`Waveform`] at `t_k`;
//! 2. reads the plant's outputs; the controller sees `y_k` (+ measurement noise,
//!    through the sensor [`Fault`]s in force);
//! 3. asks the law for a command `u_c` (`Controller::control(w_k, y_k)`, or the
//!    open-loop value), adds the PRBS and the input noise and clamps the sum to
//!    the input limits (`u_k`); the actuator [`Fault`]s in force then change
//!    what the plant receives (`r_k`), and the controller is told the input
//!    (`Controller::applied`): `u_k`, or with an
//!    [input readback](Simulation::input_readback) `r_k` where the difference
//!    is of the limit type ([`readback`](crate::readback));
//! 4. records the sample and hands it to the observers;
//! 5. holds the input over `[t_k, t_{k+1})` (zero-order hold) and steps the
//!    plant, splitting the interval at the internal step where an event
//!    falls, or stepping one internal step at a time while a ramp of a plant
//!    signal or of the open-loop input is in progress.
//!
//! A run ends [`Finished`](Termination::Finished) after the sample at
//! `t = duration`, or early when the output leaves the divergence bound
//! ([`Diverged`](Termination::Diverged)), when a state, output or command is
//! not finite ([`NonFinite`](Termination::NonFinite)), or when the plant
//! refuses an input or the controller fails ([`Failed`](Termination::Failed));
//! the traces up to that sample are kept.
//!
//! A run that reaches its end may still have done nothing useful: a law that
//! spends more than [`STALL_SHARE`](crate::metrics::STALL_SHARE) of the samples
//! after the loop closed in fallback (holding its input instead of
//! controlling) has *stalled*. The runner counts those samples whether or not
//! it records the traces ([`SimResult::fallback`]), and
//! [`SimResult::termination_detail`] says so after the termination reason.
//!
//! The traces are allocated once, before the first sample: the loop itself
//! does not allocate (a counting-allocator test of the repository checks that
//! the allocations of a run do not grow with its duration).

use selftune_core::{Controller, Exogenous, Health, IntegrationStep, Plant, PlantError};
use selftune_core::{PlantErrorKind, SteadyState};
use selftune_plants::substeps;

use crate::events::{ActiveRamp, Event, Signal};
use crate::fault::{Fault, FaultInjector};
use crate::metrics::FallbackSummary;
use crate::noise::{NoiseEntry, NoiseSpec, PrbsSpec};
use crate::record::{Observer, Record, SimResult, Termination, Trace};
use crate::reference::Waveform;
use crate::SimError;

mod loop_state;

/// The law of a run: an open-loop input, or a feedback controller.
#[derive(Debug, Clone)]
pub enum Law<C> {
    /// Holds an input value (changed by [`Signal::Input`] events).
    Open {
        /// The input in force.
        value: f64,
    },
    /// A feedback controller.
    Closed(C),
}

impl<C> Law<C> {
    /// The controller of a closed loop, `None` for an open one.
    pub fn into_controller(self) -> Option<C> {
        match self {
            Law::Closed(c) => Some(c),
            Law::Open { .. } => None,
        }
    }
}

/// The controller type of an open-loop run: it has no values and is never called.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OpenLoop {}

impl Controller for OpenLoop {
    type Error = core::convert::Infallible;
    fn control(&mut self, _: f64, _: f64) -> Result<f64, Self::Error> {
        match *self {}
    }
    fn applied(&mut self, _: f64) {
        match *self {}
    }
}

struct Observed<'a> {
    observer: Box<dyn Observer + 'a>,
    every: usize,
}

/// A configured run, in the builder style of argmin's `Executor`.
///
/// # Examples
///
/// A first-order lag in open loop, its input stepped at t = 1 s (events need
/// the plant's [`Exogenous`] capability, here with no signal of its own):
///
/// ```
/// use selftune_core::{Exogenous, Plant, PlantErrorKind};
/// use selftune_sim::{Event, Signal, Simulation};
///
/// struct Lag { y: f64 }
/// impl Plant for Lag {
///     type Error = PlantErrorKind;
///     fn step(&mut self, u: f64, dt: f64) -> Result<(), PlantErrorKind> {
///         let a = (-dt).exp();
///         self.y = a * self.y + (1.0 - a) * u;
///         Ok(())
///     }
///     fn output(&self) -> f64 { self.y }
///     fn outputs(&self, out: &mut [f64]) { out[0] = self.y; }
///     fn output_names(&self) -> &[&'static str] { &["y"] }
/// }
/// impl Exogenous for Lag {
///     fn exogenous_names(&self) -> &[&'static str] { &[] }
///     fn exogenous(&self, _: &str) -> Result<f64, PlantErrorKind> { Err(PlantErrorKind::UnknownSignal) }
///     fn set_exogenous(&mut self, _: &str, _: f64) -> Result<(), PlantErrorKind> {
///         Err(PlantErrorKind::UnknownSignal)
///     }
/// }
///
/// let result = Simulation::open_loop(Lag { y: 0.0 }, 0.0, 0.01)?
///     .duration(6.0)
///     .event(Event::set(1.0, Signal::Input, 2.0))
///     .run()?;
/// assert!(result.termination.is_finished());
/// let y = &result.trace.output;
/// assert_eq!(y.len(), 601);
/// assert!((y[600] - 2.0 * (1.0 - (-5.0f64).exp())).abs() < 1e-9);
/// # Ok::<(), selftune_sim::SimError>(())
/// ```
pub struct Simulation<'a, P, C> {
    plant: P,
    law: Law<C>,
    sample_time: f64,
    duration: f64,
    reference: Option<f64>,
    waveform: Waveform,
    events: Vec<Event>,
    noise: Option<NoiseSpec>,
    prbs: Option<PrbsSpec>,
    input_limits: Option<(f64, f64)>,
    divergence_bound: Option<f64>,
    observers: Vec<Observed<'a>>,
    parameter_names: Option<Vec<String>>,
    record: bool,
    invalid: Option<SimError>,
    /// The plant's exogenous signals, set by the event methods (which need [`Exogenous`]).
    signals: Option<Signals<P>>,
    faults: Vec<Fault>,
    input_readback: bool,
    /// The exogenous signals read every sample and given to the controller
    /// ([`measured_signals`](Simulation::measured_signals)).
    measured_signals: Vec<String>,
}

/// How the runner reaches a plant's exogenous signals: captured where `P: Exogenous`
/// is known (the event methods), so a plant without signals still runs.
struct Signals<P> {
    names: fn(&P) -> &[&'static str],
    get: fn(&P, &str) -> Result<f64, PlantErrorKind>,
    set: fn(&mut P, &str, f64) -> Result<(), PlantErrorKind>,
}

impl<P> Clone for Signals<P> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<P> Copy for Signals<P> {}

impl<P: Exogenous> Signals<P> {
    fn of() -> Self {
        Self {
            names: |p| p.exogenous_names(),
            get: |p, name| p.exogenous(name),
            set: |p, name, v| p.set_exogenous(name, v),
        }
    }
}

fn check_positive(field: &'static str, v: f64) -> Result<f64, SimError> {
    if v > 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(SimError::setting(field, "must be positive and finite"))
    }
}

impl<'a, P: Plant> Simulation<'a, P, OpenLoop> {
    /// An open-loop run holding `input`; `sample_time` is the recording interval (s).
    ///
    /// # Errors
    ///
    /// [`SimError::InvalidSetting`] for a non-finite `input` or a `sample_time`
    /// that is not positive and finite.
    pub fn open_loop(plant: P, input: f64, sample_time: f64) -> Result<Self, SimError> {
        if !input.is_finite() {
            return Err(SimError::setting("input", "must be finite"));
        }
        Self::with_law(plant, Law::Open { value: input }, sample_time)
    }
}

impl<'a, P: Plant, C: Controller> Simulation<'a, P, C> {
    /// A closed-loop run of `controller` on `plant` sampled every `sample_time` seconds.
    ///
    /// # Examples
    ///
    /// A plant of your own (a heated room, exactly ARX(1,1,1) when sampled
    /// every 60 s) under a generalized-minimum-variance self-tuning regulator
    /// that identifies for 20 samples under a PRBS, then follows the set
    /// point up by 1 K:
    ///
    /// ```
    /// use core::convert::Infallible;
    /// use selftune_control::{Actuator, Gmv, SelfTuningRegulator, UStar, WarmUp};
    /// use selftune_core::{ArxOrders, OperatingPoint, Plant};
    /// use selftune_rls::Rls;
    /// use selftune_sim::{Event, Signal, Simulation};
    /// # use selftune_core::{Exogenous, PlantErrorKind};
    ///
    /// /// `T_{k+1} − 20 = 0.9 (T_k − 20) + 4e-4 (u_k − 500)`: °C and W.
    /// struct Room { t: f64 }
    /// impl Plant for Room {
    ///     type Error = Infallible;
    ///     fn step(&mut self, u: f64, _dt: f64) -> Result<(), Infallible> {
    ///         self.t = 20.0 + 0.9 * (self.t - 20.0) + 4e-4 * (u - 500.0);
    ///         Ok(())
    ///     }
    ///     fn output(&self) -> f64 { self.t }
    ///     fn outputs(&self, out: &mut [f64]) { out[0] = self.t; }
    ///     fn output_names(&self) -> &[&'static str] { &["temperature"] }
    /// }
    /// # impl Exogenous for Room { // reference events need the capability; a room has no signals
    /// #     fn exogenous_names(&self) -> &[&'static str] { &[] }
    /// #     fn exogenous(&self, _: &str) -> Result<f64, PlantErrorKind> { Err(PlantErrorKind::UnknownSignal) }
    /// #     fn set_exogenous(&mut self, _: &str, _: f64) -> Result<(), PlantErrorKind> { Err(PlantErrorKind::UnknownSignal) }
    /// # }
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let law = Gmv::builder()
    ///     .control_penalty(4e-4) // ρ = b₀: see the facade's tuning guide
    ///     .u_star(UStar::Model) // u* from the model: no offset
    ///     .build()?;
    /// let regulator = SelfTuningRegulator::builder(orders, Rls::builder(2).build()?, law)
    ///     .operating_point(OperatingPoint::new(20.0, 500.0)?)
    ///     .actuator(Actuator::new(0.0, 2000.0)?)
    ///     .warm_up(WarmUp::prbs(20, 500.0, 100.0, 1, 7)?)
    ///     .build()?;
    /// let result = Simulation::closed_loop(Room { t: 20.0 }, regulator, 60.0)?
    ///     .duration(60.0 * 100.0)
    ///     .reference(20.0)
    ///     .event(Event::set(60.0 * 40.0, Signal::Reference, 21.0))
    ///     .run()?;
    /// assert!(result.termination.is_finished() && !result.is_stalled());
    /// let t = &result.trace;
    /// assert!((t.output[t.len() - 1] - 21.0).abs() < 1e-3);
    /// assert!((t.estimates[1][t.len() - 1] - 4e-4).abs() < 1e-7); // b̂₀
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`SimError::InvalidSetting`] for a `sample_time` that is not positive and finite.
    pub fn closed_loop(plant: P, controller: C, sample_time: f64) -> Result<Self, SimError> {
        Self::with_law(plant, Law::Closed(controller), sample_time)
    }

    /// A run with an explicit [`Law`].
    ///
    /// # Errors
    ///
    /// As [`closed_loop`](Self::closed_loop).
    pub fn with_law(plant: P, law: Law<C>, sample_time: f64) -> Result<Self, SimError> {
        let sample_time = check_positive("sample_time", sample_time)?;
        Ok(Self {
            plant,
            law,
            sample_time,
            duration: 10.0,
            reference: None,
            waveform: Waveform::Constant,
            events: Vec::new(),
            noise: None,
            prbs: None,
            input_limits: None,
            divergence_bound: None,
            observers: Vec::new(),
            parameter_names: None,
            record: true,
            invalid: None,
            signals: None,
            faults: Vec::new(),
            input_readback: false,
            measured_signals: Vec::new(),
        })
    }

    /// Keeps the first invalid setting for [`run`](Self::run) to report.
    fn invalid(mut self, error: Result<(), SimError>) -> Self {
        if let (None, Err(e)) = (&self.invalid, error) {
            self.invalid = Some(e);
        }
        self
    }

    /// The simulated time (s); 10 s by default. The last sample is at `duration`.
    ///
    /// It must be positive and finite: [`run`](Self::run) reports
    /// [`SimError::InvalidSetting`] otherwise (and the setting is not applied).
    #[must_use]
    pub fn duration(mut self, duration: f64) -> Self {
        match check_positive("duration", duration) {
            Ok(d) => {
                self.duration = d;
                self
            }
            Err(e) => self.invalid(Err(e)),
        }
    }

    /// The initial reference; by default the plant's output at the start.
    ///
    /// [`run`](Self::run) reports [`SimError::InvalidSetting`] for a non-finite value.
    #[must_use]
    pub fn reference(mut self, w: f64) -> Self {
        if !w.is_finite() {
            return self.invalid(Err(SimError::setting("reference", "must be finite")));
        }
        self.reference = Some(w);
        self
    }

    /// A periodic part added to the reference every sample: `w_k = level_k +
    /// a·s(t_k)`, the level being the initial [`reference`](Self::reference)
    /// as changed by the reference events (see [`Waveform`]).
    #[must_use]
    pub fn reference_waveform(mut self, waveform: Waveform) -> Self {
        self.waveform = waveform;
        self
    }

    /// Adds excitation noise.
    #[must_use]
    pub fn noise(mut self, noise: NoiseSpec) -> Self {
        self.noise = Some(noise);
        self
    }

    /// Adds a PRBS to the input.
    #[must_use]
    pub fn prbs(mut self, prbs: PrbsSpec) -> Self {
        self.prbs = Some(prbs);
        self
    }

    /// Clamps the input the plant receives (after noise and PRBS) to
    /// `[low, high]`: the plant's actuator saturation, which the runner owns.
    ///
    /// A controller's own range (`selftune_control::Actuator`) limits its
    /// command before noise and PRBS are added; this clamp limits what the
    /// plant physically receives. A scenario sets both from one key,
    /// `controller.limits`. [`run`](Self::run) reports
    /// [`SimError::InvalidSetting`] naming `input_limits` unless `low < high`,
    /// both finite.
    #[must_use]
    pub fn input_limits(mut self, low: f64, high: f64) -> Self {
        if !(low.is_finite() && high.is_finite() && low < high) {
            return self.invalid(Err(SimError::setting(
                "input_limits",
                "must be finite with low < high",
            )));
        }
        self.input_limits = Some((low, high));
        self
    }

    /// Ends the run as [`Diverged`](Termination::Diverged) when `|y| > bound`.
    ///
    /// [`run`](Self::run) reports [`SimError::InvalidSetting`] unless positive
    /// (it may be infinite).
    #[must_use]
    pub fn divergence_bound(mut self, bound: f64) -> Self {
        if bound.partial_cmp(&0.0) != Some(core::cmp::Ordering::Greater) {
            return self.invalid(Err(SimError::setting(
                "divergence_bound",
                "must be positive",
            )));
        }
        self.divergence_bound = Some(bound);
        self
    }

    /// Adds an observer called every `every` samples (and at the end).
    ///
    /// `every = 0` is taken as 1.
    #[must_use]
    pub fn observer(mut self, observer: impl Observer + 'a, every: usize) -> Self {
        self.observers.push(Observed {
            observer: Box::new(observer),
            every: every.max(1),
        });
        self
    }

    /// Names the controller's parameters in the trace. By default they are named from
    /// the controller's [`model_orders`](selftune_core::Controller::model_orders)
    /// (`a1…, b0…`), or `theta1…` if it has none.
    ///
    /// A list of another length than the controller's estimates makes
    /// [`run`](Self::run) fail with [`SimError::InvalidSetting`] naming `parameter_names`.
    #[must_use]
    pub fn parameter_names(mut self, names: Vec<String>) -> Self {
        self.parameter_names = Some(names);
        self
    }

    /// Adds sensor and actuator faults (see [`Fault`]): a sensor fault
    /// changes the measurement the controller reads, an actuator fault the
    /// input the plant receives (recorded as `input`; the controller is told
    /// the input it commanded, unless [`input_readback`](Self::input_readback)
    /// is on). Plant faults are [`event`](Self::event)s.
    #[must_use]
    pub fn faults(mut self, faults: impl IntoIterator<Item = Fault>) -> Self {
        self.faults.extend(faults);
        self
    }

    /// Whether the plant's input is measured (default `false`): with `true`
    /// the controller is told the input after the actuator faults where the
    /// difference is of the limit type (a saturation, a stuck actuator, a
    /// cut range, a rate limit) and the input it commanded otherwise (a gain
    /// loss): the rule and why are in [`readback`](crate::readback). With
    /// `false` it is told the input it commanded (clamped to the input
    /// limits), as a plant without a measured input allows. Without faults
    /// the two are the same, bit for bit.
    #[must_use]
    pub fn input_readback(mut self, readback: bool) -> Self {
        self.input_readback = readback;
        self
    }

    /// Keeps (`true`, the default) or drops the traces; observers are called either way.
    #[must_use]
    pub fn record(mut self, record: bool) -> Self {
        self.record = record;
        self
    }

    /// The plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// The plant, mutably (to change a signal or the state before the run).
    pub fn plant_mut(&mut self) -> &mut P {
        &mut self.plant
    }

    /// The number of samples a run records: `⌊duration/Ts⌋ + 1`.
    pub fn n_samples(&self) -> usize {
        (self.duration / self.sample_time + 1e-9).floor() as usize + 1
    }

    fn validate_events(&self) -> Result<Vec<Event>, SimError> {
        let mut events = self.events.clone();
        for e in &events {
            let invalid = |reason: String| SimError::InvalidEvent {
                time: e.time,
                reason,
            };
            e.validate().map_err(invalid)?;
            match &e.signal {
                Signal::Input if matches!(self.law, Law::Closed(_)) => {
                    return Err(invalid(format!(
                        "the input `{}` can only be scheduled in an open-loop run",
                        self.plant.input_name()
                    )));
                }
                Signal::Exogenous(name) => {
                    let known = self
                        .signals
                        .map(|s| ((s.get)(&self.plant, name), (s.names)(&self.plant)));
                    if let Some((Ok(_), _)) = known {
                        continue;
                    }
                    let names = known.map_or(&[][..], |(_, n)| n);
                    return Err(invalid(format!(
                        "the plant has no signal `{name}` (it has: {})",
                        names.join(", ")
                    )));
                }
                _ => {}
            }
        }
        // A stable sort keeps the file's order for events at the same time.
        events.sort_by(|a, b| a.time.total_cmp(&b.time));
        Ok(events)
    }

    /// Runs to the end.
    ///
    /// # Errors
    ///
    /// The first invalid setting ([`SimError::InvalidSetting`], or
    /// [`SimError::Plant`] for a refused `plant_step`);
    /// [`SimError::InvalidEvent`] for an event on an unknown signal, an input
    /// event in closed loop or bad event numbers; a recorded run of more
    /// samples than [`SIZE_LIMIT`](crate::budget::SIZE_LIMIT). Failures during the run are
    /// not errors: see [`Termination`].
    pub fn run(self) -> Result<SimResult, SimError> {
        self.run_keeping_controller().0
    }

    /// Runs to the end, as [`run`](Self::run), and hands the controller back
    /// (`None` for an open-loop run), so the caller can read what it reports
    /// after the run (an auto-tuner's certificate, a supervisor's counts).
    ///
    /// The controller comes back whether or not the run was valid: on an
    /// invalid setting it is returned untouched.
    ///
    /// # Errors
    ///
    /// The first member of the pair: as [`run`](Self::run).
    pub fn run_keeping_controller(mut self) -> (Result<SimResult, SimError>, Option<C>) {
        let checked = match self.invalid.take() {
            Some(e) => Err(e),
            None => self.checked_events(),
        };
        match checked {
            Ok(events) => self.execute(events),
            Err(e) => (Err(e), self.law.into_controller()),
        }
    }

    /// The events, sorted and validated, and the recording budget checked.
    fn checked_events(&self) -> Result<Vec<Event>, SimError> {
        for name in &self.measured_signals {
            let known = self
                .signals
                .map(|s| ((s.get)(&self.plant, name), (s.names)(&self.plant)));
            if let Some((Ok(_), _)) = known {
                continue;
            }
            let names = known.map_or(&[][..], |(_, n)| n);
            return Err(SimError::setting(
                "measured_signals",
                format!(
                    "the plant has no signal `{name}` (it has: {})",
                    names.join(", ")
                ),
            ));
        }
        let events = self.validate_events()?;
        if self.record {
            let samples = (self.duration / self.sample_time + 1e-9).floor() + 1.0;
            crate::budget::check_size("the samples to record", samples)
                .map_err(|e| SimError::setting("duration", e))?;
        }
        Ok(events)
    }

    /// The names of the controller's estimates: given, from the controller's
    /// own names, from its model orders, or `theta1…`.
    fn estimate_names(&self) -> Result<Vec<String>, SimError> {
        let (n_params, orders, own) = match &self.law {
            Law::Closed(c) => (c.estimates().len(), c.model_orders(), c.estimate_names()),
            Law::Open { .. } => (0, None, &[][..]),
        };
        Ok(match &self.parameter_names {
            Some(names) if names.len() != n_params => {
                return Err(SimError::setting(
                    "parameter_names",
                    format!(
                        "{} names given for the controller's {n_params} parameters",
                        names.len()
                    ),
                ))
            }
            Some(names) => names.clone(),
            None if !own.is_empty() && own.len() == n_params => {
                own.iter().map(|s| s.to_string()).collect()
            }
            // The controller's model orders name its estimates (`a1…, b0…`).
            None => match orders.filter(|o| o.n_parameters() == n_params) {
                Some(o) => (0..n_params)
                    .map(|j| o.parameter_name(j).to_string())
                    .collect(),
                None => (1..=n_params).map(|j| format!("theta{j}")).collect(),
            },
        })
    }

    /// The run's trace before its first sample: the plant's output names,
    /// the estimate names, the controller's signal names, and room for every
    /// sample when the run records.
    fn empty_trace(&self, n_samples: usize, parameter_names: Vec<String>) -> Trace {
        let output_names: Vec<String> = self
            .plant
            .output_names()
            .iter()
            .map(|s| s.to_string())
            .collect();
        let signal_names: Vec<String> = match &self.law {
            Law::Closed(c) => c.signal_names().iter().map(|s| s.to_string()).collect(),
            Law::Open { .. } => Vec::new(),
        };
        let capacity = if self.record { n_samples } else { 0 };
        Trace::with_capacity(capacity, output_names, parameter_names, signal_names)
    }
}

impl<'a, P: Exogenous, C: Controller> Simulation<'a, P, C> {
    /// Adds a scheduled event.
    #[must_use]
    pub fn event(mut self, event: Event) -> Self {
        self.signals = Some(Signals::of());
        self.events.push(event);
        self
    }

    /// The measured-signal channel: every sample, before the controller's
    /// `control`, the runner reads these exogenous signals of the plant (at
    /// the sample instant, after the events due then) and gives their values,
    /// in this order, to [`Controller::measured_disturbances`] — the measured
    /// disturbances of a feedforward law.
    ///
    /// [`run`](Self::run) reports [`SimError::InvalidSetting`] naming
    /// `measured_signals` for a name the plant does not have.
    #[must_use]
    pub fn measured_signals<S: Into<String>>(mut self, names: impl IntoIterator<Item = S>) -> Self {
        self.signals = Some(Signals::of());
        self.measured_signals = names.into_iter().map(Into::into).collect();
        self
    }

    /// Adds scheduled events.
    #[must_use]
    pub fn events(mut self, events: impl IntoIterator<Item = Event>) -> Self {
        self.signals = Some(Signals::of());
        self.events.extend(events);
        self
    }
}

impl<'a, P: IntegrationStep, C: Controller> Simulation<'a, P, C> {
    /// The plant's internal integration step (s), set on the plant at once.
    ///
    /// [`run`](Self::run) reports [`SimError::Plant`] if the plant refused it
    /// (not positive and finite).
    #[must_use]
    pub fn plant_step(mut self, h: f64) -> Self {
        let result = self
            .plant
            .set_integration_step(h)
            .map_err(|kind| SimError::Plant {
                what: format!("plant_step = {h}"),
                kind,
            });
        self.invalid(result)
    }
}

impl<'a, P: SteadyState, C: Controller> Simulation<'a, P, C> {
    /// Puts the plant into its steady state for the constant input `u0` (and
    /// its current exogenous signals) before the run.
    ///
    /// # Errors
    ///
    /// [`SimError::Plant`] if the plant has no steady state for `u0`.
    pub fn steady_state(mut self, u0: f64) -> Result<Self, SimError> {
        self.plant
            .initialize_steady_state(u0)
            .map_err(|e| SimError::Plant {
                what: format!("steady state at input {u0}"),
                kind: e.kind(),
            })?;
        Ok(self)
    }
}

impl SimResult {
    /// Whether the law spent more than
    /// [`STALL_SHARE`](crate::metrics::STALL_SHARE) of the samples after the
    /// loop closed in fallback (see [`FallbackSummary`]).
    pub fn is_stalled(&self) -> bool {
        self.fallback.is_stalled()
    }

    /// The termination reason, followed for a stalled run by the fallback
    /// count: `finished; stalled: the law was in fallback for 301 of the 301
    /// samples after the loop closed (100 %)`.
    pub fn termination_detail(&self) -> String {
        if self.is_stalled() {
            format!("{}; stalled: {}", self.termination, self.fallback)
        } else {
            self.termination.to_string()
        }
    }
}
