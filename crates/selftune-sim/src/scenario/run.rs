//! Turning a [`Scenario`] into runs: the identification pre-run, the main run, its metrics.

use selftune_core::{OperatingPoint, Plant};
use selftune_rls::batch;

use super::controller::{build_controller, labelled_names, orders, ScenarioController};
use super::plant::{build_plant, ScenarioPlant};
use super::start::Start;
use super::{
    IdentificationSection, NoiseEntryKind, PlantModel, Prior, Scenario, ScenarioError,
    VariablesKind,
};
use crate::{
    Event, EventAction, Law, LoopMetrics, MetricsConfig, NoiseEntry, NoiseSpec, PrbsSpec, Signal,
    SimResult, Simulation, Target, Trace,
};
use selftune_core::Exogenous;

/// The simulation a scenario builds (add observers, then [`Simulation::run`]).
pub type ScenarioSimulation = Simulation<'static, ScenarioPlant, ScenarioController>;

/// The result of the identification pre-run.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Identification {
    /// The batch least-squares estimate θ̂ (the main run's θ₀).
    pub theta: Vec<f64>,
    /// The P₀ handed to the estimator, row-major.
    pub p0: Vec<f64>,
    /// The batch covariance σ̂²(ΦᵀΦ)⁻¹, row-major.
    pub covariance: Vec<f64>,
    /// σ̂², the residual variance.
    pub residual_variance: f64,
    /// The rows used.
    pub rows: usize,
    /// cond(Φ).
    pub condition_number: f64,
    /// The names of the parameters.
    pub parameter_names: Vec<String>,
    /// The open-loop traces of the pre-run.
    pub trace: Trace,
}

/// A scenario's run: the identification (if any), the traces and the metrics.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ScenarioRun {
    /// The identification pre-run.
    pub identification: Option<Identification>,
    /// The main run.
    pub result: SimResult,
    /// Its metrics.
    pub metrics: LoopMetrics,
}

/// A seed for a derived stream (the identification run's noise), far from the
/// user's seed sequence.
fn derived_seed(seed: u64, stream: u64) -> u64 {
    seed.wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(stream.wrapping_mul(0xD1B5_4A32_D192_ED03))
}

impl Scenario {
    fn noise_spec(&self) -> Result<Option<NoiseSpec>, ScenarioError> {
        self.noise
            .as_ref()
            .map(|n| {
                let entry = match n.entry {
                    NoiseEntryKind::Measurement => NoiseEntry::Measurement,
                    _ => NoiseEntry::Input,
                };
                // The file gives the variance σ²; the runner takes σ.
                let std_dev = n.variance.sqrt();
                NoiseSpec::with_std_dev(std_dev, n.seed.unwrap_or(self.simulation.seed), entry)
                    .map_err(|e| self.error_at("noise.variance", e.to_string()))
            })
            .transpose()
    }

    fn limits(&self) -> Option<(f64, f64)> {
        self.controller.limits.or(match self.plant.model() {
            PlantModel::Dwig => Some(selftune_plants::dwig::EXCITATION_VOLTAGE_RANGE),
            _ => None,
        })
    }

    fn events(&self, plant: &ScenarioPlant) -> Result<Vec<Event>, ScenarioError> {
        self.events
            .iter()
            .enumerate()
            .map(|(i, e)| {
                let signal = match e.signal.as_str() {
                    "reference" => Signal::Reference,
                    "input" => Signal::Input,
                    name if name == plant.input_name() => Signal::Input,
                    name if plant.exogenous_names().contains(&name) => {
                        Signal::Exogenous(name.to_string())
                    }
                    name => {
                        return Err(self.error_at(
                            &format!("event[{i}].signal"),
                            format!(
                                "unknown signal \"{name}\" (expected \"reference\", \"{}\" or one of: {})",
                                plant.input_name(),
                                plant.exogenous_names().join(", ")
                            ),
                        ))
                    }
                };
                if signal == Signal::Input && self.controller.law.held_input().is_none() {
                    return Err(self.error_at(
                        &format!("event[{i}].signal"),
                        format!("the input `{}` can only be scheduled in an open-loop run", e.signal),
                    ));
                }
                let target = match (e.value, e.scale) {
                    (Some(v), _) => Target::Value(v),
                    (None, Some(f)) => Target::Scale(f),
                    (None, None) => {
                        return Err(self.error_at(&format!("event[{i}]"), "needs `value` or `scale`"))
                    }
                };
                let action = match (e.end, target) {
                    (Some(end), target) => EventAction::Ramp { end, target },
                    (None, Target::Value(v)) => EventAction::Set(v),
                    (None, Target::Scale(f)) => EventAction::Scale(f),
                };
                Ok(Event {
                    time: e.time,
                    signal,
                    action,
                })
            })
            .collect()
    }

    /// The metrics configuration: `[metrics]`, `from` defaulting to the first event's time.
    pub fn metrics_config(&self) -> MetricsConfig {
        let m = &self.metrics;
        MetricsConfig {
            from: m.from.unwrap_or_else(|| {
                self.events
                    .iter()
                    .map(|e| e.time)
                    .fold(None, |a: Option<f64>, t| Some(a.map_or(t, |a| a.min(t))))
                    .unwrap_or(0.0)
            }),
            band_absolute: m.band,
            band_fraction: m.band_fraction,
            open_loop_deviation: m.open_loop_deviation,
            steady_window: m.steady_window,
        }
    }

    /// Runs the identification pre-run of `[identification]`: a separate
    /// open-loop run from the same initial steady state with a PRBS of
    /// `±amplitude` around the initial input (plus the scenario's noise unless
    /// `noise = false`), then batch least squares on it in the estimator's
    /// variables. `None` without an `[identification]` section.
    ///
    /// # Errors
    ///
    /// A [`ScenarioError`] if the plant cannot be built, the section needs an
    /// `[estimator]`, or the fit fails (for example a rank-deficient regressor).
    pub fn identify(&self) -> Result<Option<Identification>, ScenarioError> {
        let Some(id) = &self.identification else {
            return Ok(None);
        };
        let e = self
            .estimator
            .as_ref()
            .ok_or_else(|| self.error_at("identification", "needs an [estimator] section"))?;
        let orders = orders(self, e)?;
        if orders.nc() > 0 {
            return Err(self.error_at(
                "identification",
                format!(
                    "the identification run fits an ARX model by batch least squares; \
                     estimator kind `{}` (nc = {}) starts from its own prior instead: \
                     leave [identification] out",
                    e.kind(),
                    orders.nc()
                ),
            ));
        }
        let (trace, y0, u0, v) = self.identification_run(id)?;
        let (u, y, op) = self.identification_data(&trace, y0, u0);
        let failed = |err: selftune_rls::BatchError| {
            self.error_at(
                "identification",
                format!("batch least squares failed: {err}"),
            )
        };
        let n = orders.n_parameters();
        let (fit, covariance) = if orders.is_siso() {
            let fit = batch::fit_arx(orders, &u, &y, op).map_err(failed)?;
            let cov = fit.covariance.clone();
            (fit, cov)
        } else if id.disturbance_amplitude.is_some() {
            // the measured inputs in the same variables as u
            let v: Vec<Vec<f64>> = v.iter().map(|v| self.model_signal(v)).collect();
            let mut inputs: Vec<&[f64]> = vec![&u];
            inputs.extend(v.iter().map(Vec::as_slice));
            let mut u0s = vec![0.0; orders.n_inputs()];
            u0s[0] = op.u0;
            let fit = batch::fit_miso(orders, &inputs, &y, op.y0, &u0s).map_err(failed)?;
            let cov = fit.covariance.clone();
            (fit, cov)
        } else {
            // v constant in the pre-run: the SISO part from the data, D̂ = 0
            let siso = super::controller::siso_orders(self, orders)?;
            let fit = batch::fit_arx(siso, &u, &y, op).map_err(failed)?;
            let (theta, cov) =
                extend_prior(orders, siso, &fit.theta, &fit.covariance, id.disturbance_p0);
            let mut fit = fit;
            fit.theta = theta;
            (fit, cov)
        };
        let p0 = match id.p0 {
            Some(alpha) => (0..n * n)
                .map(|i| if i % (n + 1) == 0 { alpha } else { 0.0 })
                .collect(),
            None => covariance.iter().map(|v| v * id.p0_scale).collect(),
        };
        Ok(Some(Identification {
            theta: fit.theta.clone(),
            p0,
            covariance,
            residual_variance: fit.residual_variance,
            rows: fit.rows,
            condition_number: fit.condition_number,
            parameter_names: labelled_names(self, orders),
            trace,
        }))
    }

    /// The open-loop pre-run with its PRBS (and the noise, if it has one):
    /// its trace, and the output and input it started from.
    fn identification_run(&self, id: &IdentificationSection) -> Result<PreRun, ScenarioError> {
        let (plant, u0) = build_plant(self)?;
        let y0 = plant.output();
        let (events, v) = self.disturbance_prbs(id, &plant)?;
        let sim_err = |key: &str, e: crate::SimError| self.error_at(key, e.to_string());
        let prbs = self.identification_prbs(id)?;
        let mut sim = Simulation::<_, ScenarioController>::with_law(
            plant,
            Law::Open { value: u0 },
            self.simulation.sample_time,
        )
        .map_err(|e| sim_err("identification", e))?
        .duration(id.duration)
        .prbs(prbs)
        .events(events);
        if let Some((lo, hi)) = self.limits() {
            sim = sim.input_limits(lo, hi);
        }
        if id.noise {
            if let Some(n) = self.noise_spec()? {
                sim = sim.noise(n.with_seed(derived_seed(n.seed(), 1)));
            }
        }
        let result = sim.run().map_err(|e| sim_err("identification", e))?;
        if !result.termination.is_finished() {
            return Err(self.error_at(
                "identification",
                format!("the pre-run did not finish: {}", result.termination),
            ));
        }
        let n = result.trace.input.len();
        let v = v.into_iter().map(|mut v| {
            v.truncate(n);
            v
        });
        Ok((result.trace, y0, u0, v.collect()))
    }

    /// The pre-run's PRBS on the measured inputs (`identification.disturbance_amplitude`)
    /// as events, and each measured input's value at every sample (constant
    /// without it).
    fn disturbance_prbs(
        &self,
        id: &IdentificationSection,
        plant: &ScenarioPlant,
    ) -> Result<(Vec<crate::Event>, Vec<Vec<f64>>), ScenarioError> {
        let Some(inputs) = &self.estimator_inputs else {
            return Ok((Vec::new(), Vec::new()));
        };
        let ts = self.simulation.sample_time;
        let n = (id.duration / ts + 1e-9).floor() as usize + 1;
        let hold = self.hold_samples("identification.hold", id.hold)?;
        let mut events = Vec::new();
        let mut values = Vec::new();
        for (i, signal) in inputs.signals().into_iter().enumerate() {
            let v0 = selftune_core::Exogenous::exogenous(plant, signal).map_err(|e| {
                self.error_at(
                    "estimator.inputs",
                    format!("the plant has no signal `{signal}`: {e}"),
                )
            })?;
            let Some(amp) = id.disturbance_amplitude else {
                values.push(vec![v0; n]);
                continue;
            };
            let seed = derived_seed(self.simulation.seed, 100 + i as u64);
            let mut g = PrbsSpec::new(amp, hold, seed)
                .and_then(|p| p.with_order(id.order))
                .map_err(|e| self.error_at("identification.disturbance_amplitude", e.to_string()))?
                .generator();
            let mut last = f64::NAN;
            let mut vs = Vec::with_capacity(n);
            for k in 0..n {
                let v = v0 + g.value(k as u64);
                if v != last {
                    events.push(crate::Event::set(
                        k as f64 * ts,
                        crate::events::Signal::Exogenous(signal.to_string()),
                        v,
                    ));
                    last = v;
                }
                vs.push(v);
            }
            values.push(vs);
        }
        Ok((events, values))
    }

    /// A measured signal of the pre-run in the regulator's variables, as
    /// [`identification_data`](Self::identification_data) converts the input:
    /// increments, deviations from its first value, or absolute values.
    fn model_signal(&self, v: &[f64]) -> Vec<f64> {
        let regulator = self.controller.regulator();
        let incremental = regulator.is_some_and(|r| r.incremental);
        let deviation = regulator.is_some_and(|r| r.variables == Some(VariablesKind::Deviation));
        if incremental {
            std::iter::once(0.0)
                .chain(v.windows(2).map(|w| w[1] - w[0]))
                .collect()
        } else if deviation {
            let v0 = v.first().copied().unwrap_or(0.0);
            v.iter().map(|x| x - v0).collect()
        } else {
            v.to_vec()
        }
    }

    /// The pre-run's data in the regulator's variables: increments for an
    /// incremental law, deviations from `(y0, u0)`, or absolute values.
    fn identification_data(
        &self,
        trace: &crate::Trace,
        y0: f64,
        u0: f64,
    ) -> (Vec<f64>, Vec<f64>, OperatingPoint<f64>) {
        let regulator = self.controller.regulator();
        let incremental = regulator.is_some_and(|r| r.incremental);
        let deviation = regulator.is_some_and(|r| r.variables == Some(VariablesKind::Deviation));
        if incremental {
            let d = |v: &[f64]| -> Vec<f64> {
                std::iter::once(0.0)
                    .chain(v.windows(2).map(|w| w[1] - w[0]))
                    .collect()
            };
            (
                d(&trace.input),
                d(&trace.measurement),
                OperatingPoint::absolute(),
            )
        } else if deviation {
            (
                trace.input.clone(),
                trace.measurement.clone(),
                OperatingPoint { y0, u0 },
            )
        } else {
            (
                trace.input.clone(),
                trace.measurement.clone(),
                OperatingPoint::absolute(),
            )
        }
    }

    /// Every measured input of `[estimator] inputs` is a signal of the plant.
    fn check_measured_signals(
        &self,
        plant: &impl selftune_core::Exogenous,
    ) -> Result<(), ScenarioError> {
        let Some(inputs) = &self.estimator_inputs else {
            return Ok(());
        };
        let known = plant.exogenous_names();
        for (name, signal) in inputs.names[1..].iter().zip(inputs.signals()) {
            if !known.contains(&signal) {
                return Err(self.error_at(
                    "estimator.inputs",
                    format!(
                        "the plant has no signal `{name}` (it has: {})",
                        known.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Builds the main run (with the prior of `identification`, if given): the
    /// plant at its steady state, the law, the events, the noise, the PRBS and
    /// the limits. Add observers to it, then run it.
    ///
    /// # Errors
    ///
    /// A [`ScenarioError`] naming the key whose value the plant, the
    /// estimator, the controller or the runner refused.
    pub fn simulation(
        &self,
        identification: Option<&Identification>,
    ) -> Result<ScenarioSimulation, ScenarioError> {
        let (plant, u0) = build_plant(self)?;
        let y0 = plant.output();
        self.check_measured_signals(&plant)?;
        let mut events = self.events(&plant)?;
        events.extend(self.fault_events(&plant)?);
        let ts = self.simulation.sample_time;
        let limits = self.limits();
        let sim_err = |key: &str, e: crate::SimError| self.error_at(key, e.to_string());
        let (law, names) = if let Some(value) = self.controller.law.held_input() {
            let value = value.unwrap_or(u0);
            (Law::Open { value }, Vec::new())
        } else {
            let prior = identification.map_or_else(Prior::default, |id| Prior {
                theta0: Some(id.theta.clone()),
                p0: Some(id.p0.clone()),
            });
            let start = Start {
                y0,
                u0,
                sample_time: ts,
                limits,
            };
            let c = build_controller(self, start, &prior)?;
            let c = self.supervise(
                c,
                u0,
                limits,
                plant.output_names(),
                plant.controlled_output(),
            )?;
            let names = self.controller.law.estimate_names(self, &c)?;
            (Law::Closed(c), names)
        };
        let mut sim = Simulation::with_law(plant, law, ts)
            .map_err(|e| sim_err("simulation", e))?
            .duration(self.simulation.duration)
            .events(events)
            .faults(self.injected_faults()?)
            .parameter_names(names);
        if let Some(inputs) = &self.estimator_inputs {
            sim = sim.measured_signals(inputs.signals());
        }
        // The reader checked these values: the setters cannot refuse them.
        if let Some(w) = self.controller.reference {
            sim = sim.reference(w);
        }
        if let Some(r) = &self.reference {
            if let Some(w) = r.offset {
                sim = sim.reference(w);
            }
            sim = sim.reference_waveform(r.waveform);
        }
        if let Some((lo, hi)) = limits {
            sim = sim.input_limits(lo, hi);
        }
        if let Some(b) = self.simulation.divergence_bound {
            sim = sim.divergence_bound(b);
        }
        sim = sim.input_readback(self.simulation.input_readback);
        if let Some(n) = self.noise_spec()? {
            sim = sim.noise(n);
        }
        if let Some(spec) = self.prbs_spec()? {
            sim = sim.prbs(spec);
        }
        Ok(sim)
    }

    /// Runs the scenario: the identification pre-run if there is one, then the
    /// main run from its prior, then the metrics.
    ///
    /// # Errors
    ///
    /// As [`identify`](Self::identify) and [`simulation`](Self::simulation).
    pub fn run(&self) -> Result<ScenarioRun, ScenarioError> {
        let identification = self.identify()?;
        let mut result = self
            .simulation(identification.as_ref())?
            .run()
            .map_err(|e| self.error_at("event", e.to_string()))?;
        result.trace.supervised = self.supervisor.is_some();
        result.trace.health_column = self.controller.kind().health_column();
        let metrics = LoopMetrics::of_run(&result, self.metrics_config());
        Ok(ScenarioRun {
            identification,
            result,
            metrics,
        })
    }

    /// Runs the scenario as [`run`](Self::run) does and hands the controller
    /// back (`None` for an open loop), so a caller can read what it reports
    /// after the run — the auto-tuner's experiment and certificate.
    ///
    /// # Errors
    ///
    /// As [`run`](Self::run).
    pub fn run_keeping_controller(
        &self,
    ) -> Result<(ScenarioRun, Option<ScenarioController>), ScenarioError> {
        let identification = self.identify()?;
        let (result, controller) = self
            .simulation(identification.as_ref())?
            .run_keeping_controller();
        let mut result = result.map_err(|e| self.error_at("event", e.to_string()))?;
        result.trace.supervised = self.supervisor.is_some();
        result.trace.health_column = self.controller.kind().health_column();
        let metrics = LoopMetrics::of_run(&result, self.metrics_config());
        Ok((
            ScenarioRun {
                identification,
                result,
                metrics,
            },
            controller,
        ))
    }

    /// A copy with the seed (of the run, its noise and its PRBS) replaced.
    #[must_use]
    pub fn with_seed(&self, seed: u64) -> Self {
        let mut s = self.clone();
        s.simulation.seed = seed;
        if let Some(n) = &mut s.noise {
            n.seed = None;
        }
        if let Some(p) = &mut s.prbs {
            p.seed = None;
        }
        s
    }
}

impl Scenario {
    /// The `[prbs]` section as the runner's [`PrbsSpec`], in samples of
    /// `simulation.sample_time`: the hold a whole number of samples, the
    /// window from the first sample at or after `start` to the first at or
    /// after `end` (the samples the runner's times `k·Ts` fall in).
    ///
    /// # Errors
    ///
    /// A [`ScenarioError`] at `prbs.hold` for a hold that is not a whole
    /// number of samples, at `prbs.end` for a window that holds no sample.
    pub(crate) fn prbs_spec(&self) -> Result<Option<PrbsSpec>, ScenarioError> {
        let Some(p) = &self.prbs else {
            return Ok(None);
        };
        let hold = self.hold_samples("prbs.hold", p.hold)?;
        let seed = p.seed.unwrap_or(self.simulation.seed);
        let mut spec = PrbsSpec::new(p.amplitude, hold, seed)
            .and_then(|s| s.with_order(p.order))
            .map_err(|e| self.error_at("prbs", e.to_string()))?;
        if p.start > 0.0 || p.end.is_some() {
            let ts = self.simulation.sample_time;
            let end = p.end.map_or(u64::MAX, |e| first_sample_at(e, ts));
            spec = spec
                .with_window(first_sample_at(p.start, ts), end)
                .map_err(|_| {
                    self.error_at(
                        "prbs.end",
                        "the window from `start` to `end` holds no sample of `simulation.sample_time`",
                    )
                })?;
        }
        Ok(Some(spec))
    }

    /// The identification pre-run's PRBS, in samples of `simulation.sample_time`.
    ///
    /// # Errors
    ///
    /// A [`ScenarioError`] at `identification.hold` for a hold that is not a
    /// whole number of samples.
    pub(crate) fn identification_prbs(
        &self,
        id: &IdentificationSection,
    ) -> Result<PrbsSpec, ScenarioError> {
        let hold = self.hold_samples("identification.hold", id.hold)?;
        PrbsSpec::new(id.amplitude, hold, self.simulation.seed)
            .and_then(|p| p.with_order(id.order))
            .map_err(|e| self.error_at("identification", e.to_string()))
    }

    /// A hold of the file (s) in samples of `simulation.sample_time`: the one
    /// conversion of a PRBS hold from seconds.
    fn hold_samples(&self, key: &str, hold: f64) -> Result<u32, ScenarioError> {
        let ts = self.simulation.sample_time;
        let n = hold / ts;
        let m = n.round();
        if m >= 1.0 && m <= f64::from(u32::MAX) && (n - m).abs() <= 1e-9 * m {
            return Ok(m as u32);
        }
        Err(self.error_at(
            key,
            format!(
                "{hold} s is not a whole number of samples of `simulation.sample_time` \
                 ({ts} s): it is {n:.3} samples"
            ),
        ))
    }
}

/// The first sample `k` whose time `k·ts` is at or after `t` (`u64::MAX` for
/// an infinite `t`), by the runner's own expression for the time of a sample.
fn first_sample_at(t: f64, ts: f64) -> u64 {
    if !t.is_finite() {
        return u64::MAX;
    }
    let mut k = (t / ts).ceil().max(0.0) as u64;
    while k > 0 && (k - 1) as f64 * ts >= t {
        k -= 1;
    }
    while (k as f64) * ts < t {
        k += 1;
    }
    k
}

/// The pre-run's trace, the output and input it started from, and each
/// measured input's value at every sample.
type PreRun = (crate::Trace, f64, f64, Vec<Vec<f64>>);

/// The prior of a MISO model from a fit of its SISO part: θ₀ with `D̂ = 0`,
/// and `P₀` with the SISO block and `p_d · I` for every `D` coefficient
/// (no cross terms).
fn extend_prior(
    orders: selftune_core::ArxOrders,
    siso: selftune_core::ArxOrders,
    theta: &[f64],
    cov: &[f64],
    p_d: f64,
) -> (Vec<f64>, Vec<f64>) {
    let n = orders.n_parameters();
    let m = siso.n_parameters();
    // where each SISO entry goes: a…, b… of input 0 in place, then (after
    // the measured inputs' B) the constant
    let ab = siso.na() + siso.nb();
    let map = |j: usize| if j < ab { j } else { j + (n - m) };
    let mut th = vec![0.0; n];
    let mut p = vec![0.0; n * n];
    for j in 0..m {
        th[map(j)] = theta[j];
        for k in 0..m {
            p[map(j) * n + map(k)] = cov[j * m + k];
        }
    }
    for i in 1..orders.n_inputs() {
        for j in orders.b_range(i) {
            p[j * n + j] = p_d;
        }
    }
    (th, p)
}
