//! [`Scenario::to_toml`]: a scenario as the file the reader reads back to
//! the same value.
//!
//! Every section is written with its keys in the reader's order; a key
//! whose field is `None` is left out (the reader gives it its default), a
//! field with a plain value is written even at its default (so a written
//! file shows what runs). The `[controller]` section is written by
//! `write_controller.rs`, the kinds of `[estimator]` by their own files
//! ([`EstimatorSpec`](super::estimator) `write`).
//!
//! Two fields are not keys of their own: a fault's noise seed is
//! [`fault_seed`](super::faults) of `simulation.seed` and the fault's
//! place (a fault built in code with another seed does not round-trip),
//! and a `sensor-noise` fault is written by its `variance = σ²`
//! (`sqrt(fl(σ²)) = σ` in IEEE arithmetic, so σ reads back exactly).

use super::writer::TableWriter;
use super::*;
use crate::fault::FaultKind;
use crate::{Target, Waveform};

impl Scenario {
    /// The scenario as TOML text that [`Scenario::from_toml`] reads back to
    /// an equal value (`Scenario::from_toml(&s.to_toml()) == Ok(s)` for a
    /// scenario read from a file or built by
    /// [`Scenario::new`](Scenario::new) and checked).
    ///
    /// Floats are written in their shortest exact spelling, so every number
    /// reads back bit for bit. Comments and the order of keys of the
    /// original file are not kept.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_sim::scenario::Scenario;
    ///
    /// let s = Scenario::from_toml(
    ///     "[plant]\nmodel = \"dwig\"\n[controller]\nkind = \"open-loop\"\nvalue = 462.0\n",
    /// )?;
    /// let text = s.to_toml();
    /// assert!(text.contains("value = 462.0"));
    /// assert_eq!(Scenario::from_toml(&text)?, s);
    /// # Ok::<(), selftune_sim::scenario::ScenarioError>(())
    /// ```
    pub fn to_toml(&self) -> String {
        let mut w = TableWriter::default();
        write_simulation(&mut w, &self.simulation);
        write_plant(&mut w, &self.plant);
        self.controller.write(&mut w);
        if let Some(r) = &self.reference {
            write_reference(&mut w, r);
        }
        if let Some(e) = &self.estimator {
            write_estimator(&mut w, e, self.estimator_inputs.as_ref());
        }
        if let Some(n) = &self.noise {
            write_noise(&mut w, n);
        }
        if let Some(p) = &self.prbs {
            write_prbs(&mut w, p);
        }
        if let Some(i) = &self.identification {
            write_identification(&mut w, i);
        }
        write_metrics(&mut w, &self.metrics);
        if let Some(s) = &self.supervisor {
            write_supervisor(&mut w, s);
        }
        for e in &self.events {
            write_event(&mut w, e);
        }
        for f in &self.faults {
            write_fault(&mut w, f);
        }
        w.finish()
    }
}

fn write_simulation(w: &mut TableWriter, s: &SimulationSection) {
    w.table("simulation");
    w.put("duration", &s.duration);
    w.put("sample_time", &s.sample_time);
    w.put("plant_step", &s.plant_step);
    w.put("seed", &s.seed);
    w.put("divergence_bound", &s.divergence_bound);
    w.put("input_readback", &s.input_readback);
}

/// The parameters of a DWIG or a DC motor (keys of the plants crate's tables).
fn write_parameters(w: &mut TableWriter, parameters: &[(&'static str, f64)]) {
    for (key, value) in parameters {
        w.put(key, value);
    }
}

fn write_plant(w: &mut TableWriter, p: &PlantSection) {
    w.table("plant");
    w.choice("model", Some(p.model()));
    match p {
        PlantSection::Dwig(d) => {
            w.choice("sensor", d.sensor);
            w.put("initial_state", &d.initial_state);
            write_parameters(w, &d.parameters);
        }
        PlantSection::Arx(a) => {
            w.put("a", &a.a);
            w.put("b", &a.b);
            w.put("nk", &a.nk);
            w.put("bias", &a.bias);
            w.put("noise_variance", &a.noise_variance);
            w.put("noise_seed", &a.noise_seed);
            w.put("initial_input", &a.initial_input);
        }
        PlantSection::Armax(a) => {
            w.put("a", &a.a);
            w.put("b", &a.b);
            w.put("c", &a.c);
            w.put("nk", &a.nk);
            w.put("bias", &a.bias);
            w.put("noise_variance", &a.noise_variance);
            w.put("noise_seed", &a.noise_seed);
            w.put("initial_input", &a.initial_input);
        }
        PlantSection::Fopdt(f) => {
            w.put("gain", &f.gain);
            w.put("time_constant", &f.time_constant);
            w.put("dead_time", &f.dead_time);
            w.put("initial_input", &f.initial_input);
        }
        PlantSection::TransferFunction(t) => {
            w.put("numerator", &t.numerator);
            w.put("denominator", &t.denominator);
            w.put("dead_time", &t.dead_time);
            w.put("initial_input", &t.initial_input);
            w.put("initial_state", &t.initial_state);
        }
        PlantSection::StateSpace(s) => {
            w.put("a", &s.a);
            w.put("b", &s.b);
            w.put("c", &s.c);
            w.put("d", &s.d);
            w.put("dead_time", &s.dead_time);
            w.put("initial_input", &s.initial_input);
            w.put("initial_state", &s.initial_state);
        }
        PlantSection::DcMotor(d) => {
            w.put("initial_state", &d.initial_state);
            w.put("initial_input", &d.initial_input);
            write_parameters(w, &d.parameters);
        }
        PlantSection::WingRock(r) => {
            w.put("initial_state", &r.initial_state);
            w.put("initial_input", &r.initial_input);
        }
    }
}

fn write_reference(w: &mut TableWriter, r: &ReferenceSection) {
    w.table("reference");
    w.choice("kind", Some(r.kind));
    w.put("offset", &r.offset);
    match r.waveform {
        Waveform::Constant => {}
        Waveform::Square { amplitude, period } => {
            w.put("amplitude", &amplitude);
            w.put("period", &period);
        }
        Waveform::Sine {
            amplitude,
            angular_frequency,
        } => {
            w.put("amplitude", &amplitude);
            w.put("angular_frequency", &angular_frequency);
        }
    }
}

/// `[estimator]`: the shared keys (`inputs` with per-input `nb` and `nk`
/// for several inputs), then the kind's own.
fn write_estimator(w: &mut TableWriter, e: &EstimatorSection, inputs: Option<&EstimatorInputs>) {
    w.table("estimator");
    w.choice("kind", Some(e.kind()));
    w.put("na", &e.na);
    match inputs {
        Some(inputs) => {
            w.put("inputs", &inputs.names);
            let nb: Vec<usize> = inputs.orders.iter().map(|o| o.nb).collect();
            let nk: Vec<usize> = inputs.orders.iter().map(|o| o.nk).collect();
            w.put("nb", &nb);
            w.put("nk", &nk);
        }
        None => {
            w.put("nb", &e.nb);
            w.put("nk", &e.nk);
        }
    }
    w.put("constant", &e.constant);
    w.put("theta0", &e.theta0);
    e.method.write(w);
}

fn write_noise(w: &mut TableWriter, n: &NoiseSection) {
    w.table("noise");
    w.put("variance", &n.variance);
    w.choice("entry", Some(n.entry));
    w.put("seed", &n.seed);
}

fn write_prbs(w: &mut TableWriter, p: &PrbsSection) {
    w.table("prbs");
    w.put("amplitude", &p.amplitude);
    w.put("hold", &p.hold);
    w.put("order", &p.order);
    w.put("start", &p.start);
    w.put("end", &p.end);
    w.put("seed", &p.seed);
}

fn write_identification(w: &mut TableWriter, i: &IdentificationSection) {
    w.table("identification");
    w.put("duration", &i.duration);
    w.put("amplitude", &i.amplitude);
    w.put("hold", &i.hold);
    w.put("order", &i.order);
    w.put("p0_scale", &i.p0_scale);
    w.put("p0", &i.p0);
    w.put("noise", &i.noise);
    w.put("disturbance_amplitude", &i.disturbance_amplitude);
    w.put("disturbance_p0", &i.disturbance_p0);
}

fn write_metrics(w: &mut TableWriter, m: &MetricsSection) {
    w.table("metrics");
    w.put("from", &m.from);
    w.put("band", &m.band);
    w.put("band_fraction", &m.band_fraction);
    w.put("open_loop_deviation", &m.open_loop_deviation);
    w.put("steady_window", &m.steady_window);
}

fn write_supervisor(w: &mut TableWriter, s: &SupervisorSection) {
    w.table("supervisor");
    w.put("backup_kp", &s.backup_kp);
    w.put("backup_ti", &s.backup_ti);
    w.put("band", &s.band);
    w.put("band_time", &s.band_time);
    w.put("saturation_time", &s.saturation_time);
    w.put("return_time", &s.return_time);
    w.put("transfer_time", &s.transfer_time);
    w.put("cusum_threshold", &s.cusum_threshold);
    w.put("cusum_drift", &s.cusum_drift);
    w.put("model_check", &s.model_check);
    w.put("radius", &s.radius);
    w.put("b0_max", &s.b0_max);
    w.put("recheck", &s.recheck);
    w.choice("on_poor_excitation", s.on_poor_excitation);
    w.put("excitation_window", &s.excitation_window);
    w.put("excitation_threshold", &s.excitation_threshold);
    w.put("forgetting_bound", &s.forgetting_bound);
    w.put("dither", &s.dither);
    w.put("dither_hold", &s.dither_hold);
    w.put("outlier_gate", &s.outlier_gate);
    w.put("gate_window", &s.gate_window);
    w.put("gate_threshold", &s.gate_threshold);
    w.put("gate_max_run", &s.gate_max_run);
    w.put("gate_restore", &s.gate_restore);
    w.put("gate_confirm", &s.gate_confirm);
    w.put("gate_unconfirmed_run", &s.gate_unconfirmed_run);
    w.put("gate_clip", &s.gate_clip);
    w.choice("on_burst", s.on_burst);
    w.put("held_alarm", &s.held_alarm);
    w.put("learn_floor", &s.learn_floor);
}

fn write_event(w: &mut TableWriter, e: &EventSection) {
    w.array_table("event");
    w.put("time", &e.time);
    w.put("signal", &e.signal);
    w.put("value", &e.value);
    w.put("scale", &e.scale);
    w.put("end", &e.end);
}

fn write_fault(w: &mut TableWriter, f: &FaultSection) {
    w.array_table("fault");
    let kind = match &f.action {
        FaultAction::Injected(k) => injected_name(k),
        FaultAction::Parameter { .. } => FaultKindName::Parameter,
        FaultAction::LoadDisconnection { .. } => FaultKindName::LoadDisconnection,
    };
    w.choice("kind", Some(kind));
    w.put("from", &f.from);
    w.put("until", &f.until);
    match &f.action {
        FaultAction::Injected(k) => write_injected(w, k),
        FaultAction::Parameter {
            parameter,
            target,
            ramp,
        } => {
            w.put("parameter", parameter);
            match target {
                Target::Value(v) => w.put("value", v),
                Target::Scale(s) => w.put("scale", s),
            }
            w.put("ramp", ramp);
        }
        FaultAction::LoadDisconnection { resistance } => w.put("resistance", resistance),
    }
}

/// The `kind` of a fault the runner injects.
fn injected_name(k: &FaultKind) -> FaultKindName {
    use FaultKindName as N;
    match k {
        FaultKind::SensorNan => N::SensorNan,
        FaultKind::SensorDropout => N::SensorDropout,
        FaultKind::SensorStuck { .. } => N::SensorStuck,
        FaultKind::SensorBias { .. } => N::SensorBias,
        FaultKind::SensorSpike { .. } => N::SensorSpike,
        FaultKind::SensorNoise { .. } => N::SensorNoise,
        FaultKind::ActuatorStuck { .. } => N::ActuatorStuck,
        FaultKind::ActuatorGain { .. } => N::ActuatorGain,
        FaultKind::ActuatorLimits { .. } => N::ActuatorLimits,
        FaultKind::SensorDelay { .. } => N::SensorDelay,
        FaultKind::SensorQuantization { .. } => N::SensorQuantization,
        FaultKind::ActuatorRateLimit { .. } => N::ActuatorRateLimit,
        FaultKind::SensorIntermittent { .. } => N::SensorIntermittent,
    }
}

/// The keys of a fault the runner injects (its seed is not a key).
fn write_injected(w: &mut TableWriter, k: &FaultKind) {
    match *k {
        FaultKind::SensorNan | FaultKind::SensorDropout => {}
        FaultKind::SensorStuck { value } | FaultKind::ActuatorStuck { value } => {
            w.put("value", &value)
        }
        FaultKind::SensorBias { bias } => w.put("bias", &bias),
        FaultKind::SensorSpike { amplitude, period } => {
            w.put("amplitude", &amplitude);
            w.put("period", &period);
        }
        FaultKind::SensorNoise { std_dev, .. } => w.put("variance", &(std_dev * std_dev)),
        FaultKind::ActuatorGain { gain } => w.put("gain", &gain),
        FaultKind::ActuatorLimits { low, high } => w.pair("limits", Some((low, high))),
        FaultKind::SensorDelay { samples } => w.put("samples", &samples),
        FaultKind::SensorQuantization { step } => w.put("step", &step),
        FaultKind::ActuatorRateLimit { rate } => w.put("rate", &rate),
        FaultKind::SensorIntermittent { length, rate, .. } => {
            w.put("length", &length);
            w.put("rate", &rate);
        }
    }
}
