//! The run in progress: [`LoopState`] steps the plant and the law sample by
//! sample (the steps 1–5 of the [runner](super)), fires the events and
//! ramps, and records the traces.

use super::*;

impl<P: Plant, C: Controller> Simulation<'_, P, C> {
    /// Runs the simulation with its events: the trace allocated, the loop
    /// state built, every sample stepped; the controller handed back.
    pub(super) fn execute(self, events: Vec<Event>) -> (Result<SimResult, SimError>, Option<C>) {
        let parameter_names = match self.estimate_names() {
            Ok(names) => names,
            Err(e) => return (Err(e), self.law.into_controller()),
        };
        let n_samples = self.n_samples();
        let trace = self.empty_trace(n_samples, parameter_names);
        let Simulation {
            plant,
            law,
            sample_time,
            duration: _,
            reference,
            waveform,
            noise,
            prbs,
            input_limits,
            divergence_bound,
            observers,
            record,
            signals,
            faults,
            input_readback,
            measured_signals,
            ..
        } = self;
        let w0 = reference.unwrap_or_else(|| plant.output());
        let granularity = plant.integration_step().unwrap_or(sample_time);
        let Some((n_sub, h_sub)) = substeps(sample_time, granularity) else {
            let e = SimError::setting("plant_step", "must be positive and finite");
            return (Err(e), law.into_controller());
        };
        let mut state = LoopState {
            plant,
            law,
            trace,
            record,
            observers,
            slots: Vec::with_capacity(events.len()),
            ramps: Vec::with_capacity(events.len()),
            events,
            next_event: 0,
            reference: w0,
            waveform,
            noise: noise.map(|n| (n.entry(), n.source())),
            prbs: prbs.map(|p| p.generator()),
            input_limits,
            divergence_bound,
            outputs: Vec::new(),
            measured: Vec::new(),
            signal_values: Vec::new(),
            sample_time,
            n_sub,
            h_sub,
            signals,
            faults: FaultInjector::new(&faults, sample_time),
            readback: input_readback.then(crate::readback::Readback::default),
            fallback: FallbackSummary::default(),
            measured_values: vec![0.0; measured_signals.len()],
            measured_signals,
        };
        state.outputs = vec![0.0; state.plant.n_outputs()];
        state.measured = vec![0.0; state.plant.n_outputs()];
        state.signal_values = vec![f64::NAN; state.trace.signal_names.len()];
        state.assign_slots();
        let termination = state.run(n_samples);
        for o in state.observers.iter_mut() {
            o.observer.finish(&termination);
        }
        let result = SimResult {
            termination,
            trace: state.trace,
            sample_time,
            fallback: state.fallback,
        };
        (Ok(result), state.law.into_controller())
    }
}

/// The mutable state of a run in progress.
pub(super) struct LoopState<'a, P, C> {
    pub(super) plant: P,
    pub(super) law: Law<C>,
    pub(super) trace: Trace,
    pub(super) record: bool,
    pub(super) observers: Vec<Observed<'a>>,
    pub(super) events: Vec<Event>,
    /// The slot (index into `ramps`' `slot`) of each event's signal.
    pub(super) slots: Vec<usize>,
    pub(super) ramps: Vec<ActiveRamp>,
    pub(super) next_event: usize,
    /// The reference's level (what the reference events change).
    pub(super) reference: f64,
    /// The reference's periodic part.
    pub(super) waveform: Waveform,
    pub(super) noise: Option<(NoiseEntry, crate::noise::NoiseSource)>,
    pub(super) prbs: Option<crate::noise::Prbs>,
    pub(super) input_limits: Option<(f64, f64)>,
    pub(super) divergence_bound: Option<f64>,
    pub(super) outputs: Vec<f64>,
    /// The outputs as the controller sees them: the controlled one measured.
    pub(super) measured: Vec<f64>,
    /// The controller's signals this sample.
    pub(super) signal_values: Vec<f64>,
    pub(super) sample_time: f64,
    pub(super) n_sub: usize,
    pub(super) h_sub: f64,
    pub(super) signals: Option<Signals<P>>,
    pub(super) faults: FaultInjector,
    /// The input readback's classifier (`None`: no readback).
    pub(super) readback: Option<crate::readback::Readback>,
    /// The closed-loop samples and those in fallback.
    pub(super) fallback: FallbackSummary,
    /// The measured-signal channel: the exogenous signals given to the
    /// controller every sample, and their values this sample.
    pub(super) measured_signals: Vec<String>,
    pub(super) measured_values: Vec<f64>,
}

enum Stop {
    NonFinite(&'static str),
    Failed(String),
}

impl<P: Plant, C: Controller> LoopState<'_, P, C> {
    /// One slot per event (events on the same signal share a ramp slot by
    /// cancelling each other's ramps: see `fire`).
    pub(super) fn assign_slots(&mut self) {
        for i in 0..self.events.len() {
            let slot = (0..i)
                .find(|&j| self.events[j].signal == self.events[i].signal)
                .unwrap_or(i);
            self.slots.push(slot);
        }
    }

    fn value_of(&self, signal: &Signal) -> f64 {
        match signal {
            Signal::Exogenous(name) => self
                .signals
                .and_then(|s| (s.get)(&self.plant, name).ok())
                .unwrap_or(f64::NAN),
            Signal::Input => match self.law {
                Law::Open { value } => value,
                Law::Closed(_) => f64::NAN,
            },
            Signal::Reference => self.reference,
        }
    }

    fn set_value(&mut self, event: usize, v: f64) -> Result<(), Stop> {
        match &self.events[event].signal {
            Signal::Exogenous(name) => {
                let set = self
                    .signals
                    .map_or(Err(PlantErrorKind::UnknownSignal), |s| {
                        (s.set)(&mut self.plant, name, v)
                    });
                set.map_err(|kind| Stop::Failed(format!("the plant refused {name} = {v}: {kind}")))
            }
            Signal::Input => {
                if let Law::Open { value } = &mut self.law {
                    *value = v;
                }
                Ok(())
            }
            Signal::Reference => {
                self.reference = v;
                Ok(())
            }
        }
    }

    /// Applies every event due at `t` (and the ramps' values at `t`).
    fn fire_due(&mut self, t: f64) -> Result<(), Stop> {
        let tol = 1e-9 * self.sample_time;
        while self.next_event < self.events.len() && self.events[self.next_event].time <= t + tol {
            let i = self.next_event;
            self.next_event += 1;
            let slot = self.slots[i];
            self.ramps.retain(|r| r.slot != slot);
            let current = self.value_of(&self.events[i].signal);
            match self.events[i].action {
                crate::EventAction::Set(v) => self.set_value(i, v)?,
                crate::EventAction::Scale(s) => self.set_value(i, s * current)?,
                crate::EventAction::Ramp { end, target } => self.ramps.push(ActiveRamp {
                    slot,
                    start: self.events[i].time,
                    end,
                    from: current,
                    to: target.resolve(current),
                }),
            }
        }
        // Ramps keep the slot's first event index; `set_value` only needs the signal.
        let mut j = 0;
        while j < self.ramps.len() {
            let r = self.ramps[j];
            let v = r.value_at(t);
            let event = self.first_event_of_slot(r.slot);
            self.set_value(event, v)?;
            if t + tol >= r.end {
                self.ramps.swap_remove(j);
            } else {
                j += 1;
            }
        }
        Ok(())
    }

    fn first_event_of_slot(&self, slot: usize) -> usize {
        slot
    }

    /// Whether a ramp in progress changes the plant or the open-loop input.
    fn plant_ramp_active(&self) -> bool {
        self.ramps
            .iter()
            .any(|r| !matches!(self.events[r.slot].signal, Signal::Reference))
    }

    fn clamp(&self, u: f64) -> f64 {
        match self.input_limits {
            Some((lo, hi)) => u.clamp(lo, hi),
            None => u,
        }
    }

    fn plant_step(&mut self, u: f64, dt: f64) -> Result<(), Stop> {
        self.plant.step(u, dt).map_err(|e| match e.kind() {
            PlantErrorKind::NonFiniteState => Stop::NonFinite("plant state"),
            kind => Stop::Failed(format!("the plant refused the input {u}: {kind}")),
        })
    }

    /// Holds the input over `[t, t + Ts)`; `extra` is the PRBS plus input noise.
    fn advance(&mut self, t: f64, command: f64, extra: f64, u: f64) -> Result<(), Stop> {
        let t_next = t + self.sample_time;
        let tol = 1e-9 * self.sample_time;
        let event_inside =
            self.next_event < self.events.len() && self.events[self.next_event].time < t_next - tol;
        if !event_inside && !self.plant_ramp_active() {
            return self.plant_step(u, self.sample_time);
        }
        let mut m = 0;
        while m < self.n_sub {
            let tm = t + m as f64 * self.h_sub;
            if m > 0 {
                self.fire_due(tm)?;
            }
            // The input in force: an open-loop value may have changed at tm.
            let u_now = match self.law {
                Law::Open { value } if value != command => {
                    self.faults.actuate(t, self.clamp(value + extra))
                }
                _ => u,
            };
            let steps = if self.plant_ramp_active() {
                1
            } else if self.next_event < self.events.len()
                && self.events[self.next_event].time < t_next - tol
            {
                let te = self.events[self.next_event].time;
                let mi = ((te - t) / self.h_sub - 1e-9).ceil() as usize;
                mi.clamp(m + 1, self.n_sub) - m
            } else {
                self.n_sub - m
            };
            self.plant_step(u_now, steps as f64 * self.h_sub)?;
            m += steps;
        }
        Ok(())
    }

    pub(super) fn run(&mut self, n_samples: usize) -> Termination {
        for k in 0..n_samples {
            let t = k as f64 * self.sample_time;
            match self.sample(k, t, k + 1 == n_samples) {
                Ok(None) => {}
                Ok(Some(term)) => return term,
                Err(Stop::NonFinite(what)) => return Termination::NonFinite { time: t, what },
                Err(Stop::Failed(cause)) => return Termination::Failed { time: t, cause },
            }
        }
        Termination::Finished
    }

    /// The law's command: the measured signals first, then `control` with
    /// the measurement in place of the controlled output.
    fn command(&mut self, reference: f64, measurement: f64) -> Result<f64, Stop> {
        let c = match &mut self.law {
            Law::Open { value } => return Ok(*value),
            Law::Closed(c) => c,
        };
        if !self.measured_signals.is_empty() {
            if let Some(sig) = self.signals {
                for (v, name) in self.measured_values.iter_mut().zip(&self.measured_signals) {
                    // (checked before the run: a known signal)
                    *v = (sig.get)(&self.plant, name).unwrap_or(f64::NAN);
                }
            }
            c.measured_disturbances(&self.measured_values);
        }
        self.measured.copy_from_slice(&self.outputs);
        if let Some(m) = self.measured.get_mut(self.plant.controlled_output()) {
            *m = measurement;
        }
        c.control_with_outputs(reference, measurement, &self.measured)
            .map_err(|e| Stop::Failed(format!("the controller failed: {e}")))
    }

    /// Tells the law what the plant received: the limited input, or with a
    /// readback the limit-type differences to `applied` (the integrators)
    /// and every one to `measured_input` (the model).
    fn tell_applied(&mut self, limited: f64, u: f64) {
        if let Law::Closed(c) = &mut self.law {
            match &mut self.readback {
                Some(rb) => {
                    c.applied(rb.applied(limited, u));
                    c.measured_input(u);
                }
                None => c.applied(limited),
            }
        }
    }

    fn sample(&mut self, k: usize, t: f64, last: bool) -> Result<Option<Termination>, Stop> {
        self.fire_due(t)?;
        let y = self.plant.output();
        self.plant.outputs(&mut self.outputs);
        if !y.is_finite() {
            return Err(Stop::NonFinite("output"));
        }
        if let Some(bound) = self.divergence_bound {
            if y.abs() > bound {
                return Ok(Some(Termination::Diverged { time: t, output: y }));
            }
        }
        let (input_noise, measurement_noise) = match &mut self.noise {
            Some((NoiseEntry::Input, src)) => (src.sample(), 0.0),
            Some((NoiseEntry::Measurement, src)) => (0.0, src.sample()),
            None => (0.0, 0.0),
        };
        // The fault hook: the sensor's faults (none: the measurement itself).
        let measurement = self.faults.sense(t, y + measurement_noise);
        let reference = self.reference + self.waveform.value(t);
        let command = self.command(reference, measurement)?;
        if !command.is_finite() {
            return Err(Stop::NonFinite("command"));
        }
        let prbs = self.prbs.as_mut().map_or(0.0, |p| p.value(k as u64));
        let extra = prbs + input_noise;
        let limited = self.clamp(command + extra);
        // The fault hook: the actuator's faults (none: the input itself).
        let u = self.faults.actuate(t, limited);
        self.tell_applied(limited, u);
        let (estimates, diagnostics, health): (&[f64], _, _) = match &self.law {
            Law::Closed(c) => {
                c.signals(&mut self.signal_values);
                (c.estimates(), c.estimator_diagnostics(), c.health())
            }
            Law::Open { .. } => (&[], None, Health::NONE),
        };
        if matches!(self.law, Law::Closed(_)) {
            self.fallback.count(health);
        }
        let record = Record {
            k,
            time: t,
            reference,
            output: y,
            measurement,
            command,
            input: u,
            outputs: &self.outputs,
            estimates,
            signals: &self.signal_values,
            diagnostics,
            health,
        };
        if self.record {
            self.trace.push(&record);
        }
        for o in self.observers.iter_mut() {
            if k % o.every == 0 || last {
                o.observer.observe(&record);
            }
        }
        if !last {
            self.advance(t, command, extra, u)?;
        }
        Ok(None)
    }
}
