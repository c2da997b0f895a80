//! [`Supervised`]: an adaptive controller jacketed by a performance watch and
//! a backup controller, with bumpless transfer.

use alloc::vec;
use alloc::vec::Vec;
#[cfg(not(feature = "std"))]
use num_traits::Float;
use selftune_core::{Controller, Diagnostics, Health};

use super::gate::{GateVerdict, OutlierGate, MAX_GATED_RUN};
use super::{ModelCheck, ModelRejection, OnBurst, SupervisorConfig, SupervisorCounts};
use crate::RegulatorError;

/// The adaptive law's own supervision decisions, reported also while the
/// backup acts.
const ADAPTIVE_DECISIONS: [Health; 4] = [
    Health::MODEL_REJECTED,
    Health::ADAPTATION_PAUSED,
    Health::POORLY_EXCITED,
    Health::PROBING,
];

/// The prediction error the CUSUM takes this sample.
#[derive(Debug, Clone, Copy)]
enum Residual {
    /// The gate's `y − ŷ`.
    Gate(f64),
    /// None (a gated sample, a non-finite measurement).
    Skip,
    /// The estimator's a-priori error (no gate, or no prediction).
    Estimator,
}

/// Which controller acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum SupervisorState {
    /// The adaptive law.
    #[default]
    Adaptive,
    /// The backup controller (after a watch alarm).
    Backup,
}

/// The model check of the adaptive law's estimates: `θ̂ = [a₁…a_na, b₀…]`
/// and the closed loop `B + ρA` of a GMV law.
#[derive(Debug, Clone)]
struct EstimateCheck {
    check: ModelCheck,
    na: usize,
    nb: usize,
    rho: f64,
    /// `B + ρA`, allocated once.
    poly: Vec<f64>,
    /// `θ̂` at the last check.
    checked: Vec<f64>,
    passed: bool,
}

/// An adaptive controller `A` supervised, with a backup `B`.
///
/// The prediction-error scale is learnt over the first `residual_window/10`
/// samples (a plain mean) before the CUSUM runs.
///
/// Each sample both laws compute (the adaptive one keeps estimating while the
/// backup acts; both are told the applied input, so their states stay
/// aligned). The watch raises an alarm on a failed or non-finite adaptive
/// command, the prediction-error CUSUM above its threshold, `|y − w|` outside
/// the band for `band_time`, the adaptive command saturated for
/// `saturation_time`, a run of `held_alarm` held measurements (each bit for
/// bit the one before it), or (with [`with_model_check`](Self::with_model_check))
/// an estimate that fails its [`ModelCheck`]. On an alarm the backup takes
/// over; the CUSUM's scale is frozen while it acts. After `return_time` with
/// `|y − w| ≤ band/2` and no alarm, and (with
/// [`learn_floor`](SupervisorConfig::learn_floor)) a block of `return_time`
/// calm samples whose mean `ε²` is at most the floor, the adaptive law takes
/// back. At each switch the new law's command is offset to
/// the last applied input and the offset decays with `transfer_time`
/// (bumpless transfer). [`health`](Controller::health) adds
/// [`Health::FALLBACK`] while the backup acts.
///
/// A step does not allocate.
#[derive(Debug, Clone)]
pub struct Supervised<A, B> {
    adaptive: A,
    backup: B,
    config: SupervisorConfig,
    model: Option<EstimateCheck>,
    gate: Option<OutlierGate>,
    state: SupervisorState,
    counts: SupervisorCounts,
    scale: f64,
    /// Prediction errors seen (the scale is a plain mean over the first
    /// `residual_window / 10`, and the CUSUM waits for them).
    residuals: u64,
    cusum: f64,
    out_of_band: u64,
    saturated: u64,
    calm: u64,
    in_backup: u64,
    offset: f64,
    last_u: f64,
    health: Health,
    limits: (u64, u64, u64, f64, f64),
    /// The last [`RECENT`] applied inputs (ring position, values).
    inputs: (usize, [f64; RECENT]),
    /// The measurements the gate replaced in the current run of outliers,
    /// oldest first (count, values).
    gated: (usize, [f64; MAX_GATED_RUN]),
    /// The last measurement received (for the held-sample check) and the
    /// run of held ones ending with it.
    last_y: f64,
    held: u32,
    /// The learnt floor: samples and sum of `(y − w)²` in the learning time.
    spread: (u64, f64),
    /// The hand-back's blocks of `return_time` calm samples in the backup:
    /// the current block's (samples, sum of `ε²`), and whether the last
    /// complete one had a mean `ε²` at most the floor.
    calm_errors: (u64, f64, bool),
    /// The learning samples the gate's floor was last raised at.
    gate_floor_at: u64,
}

/// The names of [`Supervised`]'s signals ([`Controller::signal_names`]): its
/// cumulative counts, each the [`SupervisorCounts`] field of that name.
pub const SIGNAL_NAMES: [&str; 5] = [
    "outliers_gated",
    "outliers_confirmed",
    "outliers_restored",
    "held_samples",
    "models_rejected",
];

/// The depth of the ring of recent inputs.
const RECENT: usize = 16;

impl<A: Controller, B: Controller> Supervised<A, B> {
    /// Supervises `adaptive` with `backup`, starting on the adaptive law at
    /// the input `u0` (the input in force).
    ///
    /// # Errors
    ///
    /// [`ControlConfigError::NotPositive`](crate::ControlConfigError::NotPositive)
    /// for a threshold that is not positive and finite, or a non-finite `u0`.
    pub fn new(
        adaptive: A,
        backup: B,
        config: SupervisorConfig,
        u0: f64,
    ) -> Result<Self, crate::ControlConfigError> {
        config.validate()?;
        if !u0.is_finite() {
            return Err(crate::ControlConfigError::NonFinite { field: "u0" });
        }
        let samples = |t: f64| (t / config.sample_time).ceil().max(1.0) as u64;
        let limits = (
            samples(config.band_time),
            samples(config.saturation_time),
            samples(config.return_time),
            1.0 / config.residual_window,
            (-config.sample_time / config.transfer_time).exp(),
        );
        Ok(Self {
            adaptive,
            backup,
            config,
            model: None,
            gate: config.gate.map(OutlierGate::new),
            state: SupervisorState::Adaptive,
            counts: SupervisorCounts::default(),
            scale: f64::NAN,
            residuals: 0,
            cusum: 0.0,
            out_of_band: 0,
            saturated: 0,
            calm: 0,
            in_backup: 0,
            offset: 0.0,
            last_u: u0,
            health: Health::NONE,
            limits,
            inputs: (0, [u0; RECENT]),
            gated: (0, [0.0; MAX_GATED_RUN]),
            last_y: f64::NAN,
            held: 0,
            spread: (0, 0.0),
            calm_errors: (0, 0.0, false),
            gate_floor_at: 0,
        })
    }

    /// Checks the adaptive law's estimates `θ̂ = [a₁…a_na, b₀…b_{nb−1}, …]`
    /// with `check` on `b̂₀` and the closed loop `B + ρA` of a GMV law
    /// (`rho = ρ`), re-checked when `θ̂` moved by more than the check's
    /// threshold. A failed check is an alarm (the backup acts).
    ///
    /// # Panics
    ///
    /// If `na + nb` exceeds the adaptive law's number of estimates.
    #[must_use]
    #[track_caller]
    pub fn with_model_check(mut self, check: ModelCheck, na: usize, nb: usize, rho: f64) -> Self {
        let n = self.adaptive.estimates().len();
        assert!(na + nb <= n && nb >= 1, "θ̂ has na + nb estimates at least");
        self.model = Some(EstimateCheck {
            check,
            na,
            nb,
            rho,
            poly: vec![0.0; (na + 1).max(nb)],
            checked: vec![f64::NAN; na + nb],
            passed: true,
        });
        self
    }

    /// Which law acts.
    pub fn state(&self) -> SupervisorState {
        self.state
    }

    /// The counts so far.
    pub fn counts(&self) -> SupervisorCounts {
        self.counts
    }

    /// The adaptive law.
    pub fn adaptive(&self) -> &A {
        &self.adaptive
    }

    /// The adaptive law, mutably (to drive or reconfigure it directly).
    pub fn adaptive_mut(&mut self) -> &mut A {
        &mut self.adaptive
    }

    /// The backup law.
    pub fn backup(&self) -> &B {
        &self.backup
    }

    /// The outlier gate, if configured.
    pub fn gate(&self) -> Option<&OutlierGate> {
        self.gate.as_ref()
    }

    /// The prediction-error CUSUM statistic `S`.
    pub fn cusum(&self) -> f64 {
        self.cusum
    }

    /// Runs the model check if `θ̂` moved enough; `false` if it fails.
    fn model_ok(&mut self) -> bool {
        let Some(m) = &mut self.model else {
            return true;
        };
        let theta = self.adaptive.estimates();
        let n = m.na + m.nb;
        let moved = theta[..n]
            .iter()
            .zip(&m.checked)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>();
        // NaN (the first sample) re-checks.
        if moved.sqrt() <= m.check.recheck_threshold() {
            return m.passed;
        }
        m.checked.copy_from_slice(&theta[..n]);
        m.poly.iter_mut().for_each(|c| *c = 0.0);
        for (j, &b) in theta[m.na..n].iter().enumerate() {
            m.poly[j] += b;
        }
        m.poly[0] += m.rho;
        for (j, &a) in theta[..m.na].iter().enumerate() {
            m.poly[j + 1] += m.rho * a;
        }
        let result: Result<(), ModelRejection> = m.check.check(theta[m.na], &[&m.poly]);
        m.passed = result.is_ok();
        if !m.passed {
            self.counts.models_rejected += 1;
        }
        m.passed
    }

    /// The outlier gate for the measurement `y`: the measurement both laws
    /// get (the adaptive law's prediction for a gated outlier), this
    /// sample's residual for the CUSUM, the gate's health, and whether a
    /// burst raises an alarm. The adaptive law is told the weight of its
    /// next update (0 for a gated sample or a paused burst).
    #[inline]
    fn apply_gate(&mut self, y: f64, outputs: &[f64]) -> (f64, Residual, Health, bool) {
        let Some(gate) = &mut self.gate else {
            return (y, Residual::Estimator, Health::NONE, false);
        };
        // the channels learn every sample, the prediction or not
        let confirmed = gate.observe_outputs(outputs);
        let Some(predicted) = self.adaptive.predicted_measurement() else {
            return (y, Residual::Estimator, Health::NONE, false);
        };
        let e = y - predicted;
        if !e.is_finite() {
            // a non-finite measurement: the laws' own rules apply (and the
            // lags of the gated samples would shift: they stay as gated)
            self.gated.0 = 0;
            return (y, Residual::Skip, Health::NONE, false);
        }
        let was_burst = gate.in_burst();
        let verdict = gate.observe_confirmed(e, confirmed);
        let in_burst = gate.in_burst();
        let (run, restore) = (gate.run(), gate.config().restore);
        match verdict {
            GateVerdict::Confirmed => {
                self.counts.outliers_confirmed += 1;
                if in_burst {
                    self.count_burst(was_burst);
                }
                if restore && self.gated.0 > 0 {
                    self.restore_gated();
                } else {
                    self.gated.0 = 0;
                }
                (y, Residual::Gate(e), Health::NONE, false)
            }
            GateVerdict::Clipped(innovation) => {
                let alarm = in_burst && {
                    self.count_burst(was_burst);
                    self.config.on_burst == OnBurst::Backup
                };
                self.hold_gated(y);
                (
                    predicted + innovation,
                    Residual::Skip,
                    Health::OUTLIER_GATED,
                    alarm,
                )
            }
            GateVerdict::Pass => {
                if run > 0 && restore {
                    // an outlier past the gated head of its run: a lasting
                    // change, so the gated samples were measurements too
                    self.restore_gated();
                } else {
                    self.gated.0 = 0;
                }
                (y, Residual::Gate(e), Health::NONE, false)
            }
            GateVerdict::Gated => {
                self.hold_gated(y);
                (predicted, Residual::Skip, Health::OUTLIER_GATED, false)
            }
            GateVerdict::Burst(huber) => {
                let (health, alarm) = self.burst_sample(huber, was_burst);
                // the CUSUM keeps watching a burst it does not hand over for
                (y, Residual::Gate(e), health, alarm)
            }
        }
    }

    /// A gated (or clipped) measurement `y`: counted, the adaptive law's
    /// next update skipped, and `y` kept for a later restore.
    #[inline]
    fn hold_gated(&mut self, y: f64) {
        self.counts.outliers_gated += 1;
        self.adaptive.weight_next_update(0.0);
        let (n, values) = &mut self.gated;
        if let Some(slot) = values.get_mut(*n) {
            *slot = y;
            *n += 1;
        }
    }

    /// A sample of a burst (the gate's Huber weight `huber`): what
    /// `on_burst` does with the adaptive law's update, the health it
    /// reports and whether it raises an alarm. A burst's samples are noise:
    /// the gated predictions before it stay.
    #[inline]
    fn burst_sample(&mut self, huber: f64, was_burst: bool) -> (Health, bool) {
        self.gated.0 = 0;
        self.count_burst(was_burst);
        let (weight, alarm) = match self.config.on_burst {
            OnBurst::Backup => (0.0, true),
            OnBurst::Pause => (0.0, false),
            OnBurst::Huber => (huber, false),
            OnBurst::Ignore => (1.0, false),
        };
        let mut health = Health::NONE;
        if weight < 1.0 {
            self.adaptive.weight_next_update(weight);
            health = Health::ADAPTATION_PAUSED;
        }
        (health, alarm)
    }

    /// One sample: the held check, the gate, both laws, the watch and the
    /// switch (see [`Controller::control`]).
    fn step(&mut self, w: f64, y: f64, outputs: Option<&[f64]>) -> Result<f64, RegulatorError> {
        if !w.is_finite() {
            return Err(RegulatorError::NonFiniteReference);
        }
        let held_alarm = self.held_check(y);
        let measured = y;
        let (y, residual, gate_health, burst_alarm) = self.apply_gate(y, outputs.unwrap_or(&[]));
        // While the backup acts it gets the measurement itself: the gate's
        // prediction is the adaptive model's, which the hand-over distrusts
        // (the adaptive law, still estimating, gets the gated value).
        let yb = match self.state {
            SupervisorState::Backup => measured,
            SupervisorState::Adaptive => y,
        };
        let (ua, ub) = match outputs {
            Some(o) => (
                self.adaptive.control_with_outputs(w, y, o),
                self.backup.control_with_outputs(w, yb, o),
            ),
            None => (self.adaptive.control(w, y), self.backup.control(w, yb)),
        };
        let ua = ua.ok().filter(|u| u.is_finite());
        let ub = ub.ok().filter(|u| u.is_finite());
        let alarm = self.alarm(w, y, ua.is_some(), residual) || burst_alarm || held_alarm;
        self.raise_gate_floor();
        let decay = self.limits.4;
        let previous = self.state;
        self.switch(alarm, ua.is_some(), (y - w).abs());
        let raw = match self.state {
            SupervisorState::Adaptive => ua,
            SupervisorState::Backup => ub,
        };
        self.health = Health::NONE;
        let u = match raw {
            Some(raw) => {
                if self.state != previous {
                    self.counts.switches += 1;
                    // Bumpless: start the new law from the input in force;
                    // for a burst, the input in force before its evidence
                    // (the gate's span and run): the adaptive law may have
                    // answered the burst's first samples already.
                    let from = if burst_alarm && self.state == SupervisorState::Backup {
                        self.input_before_burst()
                    } else {
                        self.last_u
                    };
                    self.offset = from - raw;
                } else {
                    self.offset *= decay;
                }
                raw + self.offset
            }
            None => {
                self.health.insert(Health::FALLBACK);
                self.last_u
            }
        };
        self.report_health(gate_health);
        self.last_u = u;
        Ok(u)
    }

    /// The gate's `σ₀` is at least the output's own fault-free spread (the
    /// CUSUM's learnt floor, as a standard deviation), raised each time
    /// that floor is learnt anew.
    #[inline]
    fn raise_gate_floor(&mut self) {
        if self.config.learn_floor && self.spread.0 != self.gate_floor_at {
            self.gate_floor_at = self.spread.0;
            let floor = self.floor().sqrt();
            if let Some(g) = &mut self.gate {
                g.raise_floor(floor);
            }
        }
    }

    /// The switch between the laws: to the backup on an alarm; back to the
    /// adaptive law after `return_time` calm samples (no alarm, an adaptive
    /// command, `|y − w| ≤ band/2`, `deviation` being `|y − w|`) once the
    /// backup has acted as long and the model predicts well.
    #[inline]
    fn switch(&mut self, alarm: bool, adaptive_ok: bool, deviation: f64) {
        let return_n = self.limits.2;
        match self.state {
            SupervisorState::Adaptive if alarm => {
                self.state = SupervisorState::Backup;
                self.in_backup = 0;
                self.calm = 0;
                self.calm_errors = (0, 0.0, false);
            }
            SupervisorState::Backup => {
                self.in_backup += 1;
                let calm = !alarm && adaptive_ok && deviation <= 0.5 * self.config.band;
                self.calm = if calm { self.calm + 1 } else { 0 };
                if !calm {
                    self.calm_errors = (0, 0.0, false);
                }
                if self.calm >= return_n && self.in_backup >= return_n && self.predicts_well() {
                    self.state = SupervisorState::Adaptive;
                }
            }
            SupervisorState::Adaptive => {}
        }
    }

    /// This sample's health: the backup's flags (and the adaptive law's
    /// decisions meanwhile) while it acts, else the adaptive law's; then
    /// the gate's.
    #[inline]
    fn report_health(&mut self, gate_health: Health) {
        if self.state == SupervisorState::Backup {
            self.counts.backup_samples += 1;
            self.health.insert(Health::FALLBACK | Health::BACKUP);
            self.health.insert(self.backup.health());
            let h = self.adaptive.health();
            for d in ADAPTIVE_DECISIONS {
                if h.contains(d) {
                    self.health.insert(d);
                }
            }
        } else {
            self.health.insert(self.adaptive.health());
        }
        self.health.insert(gate_health);
    }
    #[inline]
    fn count_burst(&mut self, was_burst: bool) {
        self.counts.burst_samples += 1;
        if !was_burst {
            self.counts.bursts += 1;
        }
    }

    /// Puts the measurements of the current run's gated head back into the
    /// adaptive law's history: the last gated sample was the previous call
    /// (lag 0), the first `n − 1` calls before it. The backup keeps what it
    /// got (a PI has no history of measurements to revise).
    #[cold]
    fn restore_gated(&mut self) {
        let (n, values) = self.gated;
        for (i, &y) in values[..n].iter().enumerate() {
            if self.adaptive.revise_measurement(n - 1 - i, y) {
                self.counts.outliers_restored += 1;
            }
        }
        self.gated.0 = 0;
    }

    /// Counts a held measurement (bit for bit the previous one, finite) and
    /// says whether the run of them raises the alarm
    /// ([`SupervisorConfig::held_alarm`]).
    #[inline]
    fn held_check(&mut self, y: f64) -> bool {
        let held = y.is_finite() && y.to_bits() == self.last_y.to_bits();
        self.last_y = y;
        if !held {
            self.held = 0;
            return false;
        }
        self.held = self.held.saturating_add(1);
        self.counts.held_samples += 1;
        let limit = self.config.held_alarm;
        if limit > 0 && self.held >= limit {
            if self.held == limit {
                self.counts.held_alarms += 1;
            }
            true
        } else {
            false
        }
    }

    /// The floor of the CUSUM's scale: `residual_floor`, or with
    /// `learn_floor` the larger of it and the mean of `(y − w)²` over the
    /// learning samples so far.
    fn floor(&self) -> f64 {
        let floor = self.config.residual_floor;
        match self.spread {
            (n, sum) if self.config.learn_floor && n > 0 => floor.max(sum / n as f64),
            _ => floor,
        }
    }

    /// The hand-back's model condition: with `learn_floor`, the adaptive
    /// model's mean `ε²` over the last complete block of `return_time` calm
    /// samples is at most the floor (a model that does not predict the loop
    /// as well as the output's fault-free spread is not given the loop
    /// back); without it, always. An adaptive law that reports no
    /// prediction error (no estimator diagnostics and no gate: no residual
    /// has been seen) cannot be judged by it, and is given the loop back on
    /// the calm time alone, as without `learn_floor`.
    fn predicts_well(&self) -> bool {
        !self.config.learn_floor || self.residuals == 0 || self.calm_errors.2
    }

    /// Keeps `u` in the ring of recent inputs.
    #[inline]
    fn record_input(&mut self, u: f64) {
        self.inputs.0 = (self.inputs.0 + 1) % RECENT;
        self.inputs.1[self.inputs.0] = u;
    }

    /// The input applied `span + max_run` samples ago (the last before the
    /// gate's evidence of a burst could begin), capped by the ring.
    fn input_before_burst(&self) -> f64 {
        let back = self
            .gate
            .as_ref()
            .map_or(0, |g| (g.config().span + g.config().max_run) as usize)
            .min(RECENT - 1);
        let (pos, ring) = &self.inputs;
        let v = ring[(pos + RECENT - back) % RECENT];
        if v.is_finite() {
            v
        } else {
            self.last_u
        }
    }

    /// The CUSUM on the normalized prediction error `e2 = ε²` (and the
    /// calm-block mean while the backup acts): whether it alarms.
    fn residual_alarm(&mut self, e2: f64, alpha: f64) -> bool {
        let mut alarm = false;
        if e2.is_finite() {
            let floor = self.floor();
            self.residuals += 1;
            if self.state == SupervisorState::Backup {
                let (_, _, return_n, _, _) = self.limits;
                let (n, sum, _) = &mut self.calm_errors;
                *n += 1;
                *sum += e2;
                if *n >= return_n {
                    self.calm_errors = (0, 0.0, *sum / *n as f64 <= floor);
                }
            }
            let learning = (self.residuals as f64) < 0.1 * self.config.residual_window;
            if self.scale.is_nan() {
                self.scale = e2.max(floor);
            }
            let r = (e2 / self.scale).min(self.config.residual_clip);
            if !learning {
                self.cusum = (self.cusum + r - 1.0 - self.config.cusum_drift).max(0.0);
            }
            let alpha = alpha.max(1.0 / self.residuals as f64);
            if self.cusum > self.config.cusum_threshold {
                self.counts.residual_alarms += 1;
                self.cusum = 0.0;
                alarm = true;
            } else if self.state == SupervisorState::Adaptive {
                // frozen while the backup acts: the fault's errors are
                // not learnt as the new normal
                self.scale = ((1.0 - alpha) * self.scale + alpha * e2).max(floor);
            }
        }
        alarm
    }

    /// The band (`|y − w| > band` for `band_n` samples) and saturation
    /// (`sat_n` saturated samples) watches: whether either alarms.
    fn band_and_saturation_alarms(&mut self, e: f64, band_n: u64, sat_n: u64) -> bool {
        let mut alarm = false;
        if e.is_finite() && e.abs() > self.config.band {
            self.out_of_band += 1;
            if self.out_of_band == band_n {
                self.counts.band_alarms += 1;
                alarm = true;
            }
        } else {
            self.out_of_band = 0;
        }
        if self.adaptive.health().contains(Health::SATURATED) {
            self.saturated += 1;
            if self.saturated == sat_n {
                self.counts.saturation_alarms += 1;
                alarm = true;
            }
        } else {
            self.saturated = 0;
        }
        alarm
    }

    /// The watch's verdict for this sample (and its counts).
    ///
    /// `residual` is this sample's prediction error: `Some(ε)` from the
    /// gate, `None` for a gated sample (the CUSUM skips it), or the
    /// estimator's a-priori error when there is no gate.
    fn alarm(&mut self, w: f64, y: f64, adaptive_ok: bool, residual: Residual) -> bool {
        let (band_n, sat_n, _, alpha, _) = self.limits;
        if !adaptive_ok {
            self.counts.non_finite_alarms += 1;
            return true;
        }
        let mut alarm = false;
        let error = match residual {
            Residual::Gate(e) => Some(e),
            Residual::Skip => None,
            Residual::Estimator => self
                .adaptive
                .estimator_diagnostics()
                .map(|d| d.a_priori_error),
        };
        let d = y - w;
        if (self.spread.0 as f64) < 0.1 * self.config.residual_window && d.is_finite() {
            self.spread.0 += 1;
            self.spread.1 += d * d;
        }
        if let Some(error) = error {
            alarm |= self.residual_alarm(error * error, alpha);
        }
        alarm |= self.band_and_saturation_alarms(y - w, band_n, sat_n);
        if !self.model_ok() {
            alarm = true;
        }
        let h = self.adaptive.health();
        if h.contains(Health::MODEL_REJECTED) {
            self.counts.models_rejected += 1;
            // no model has passed yet: the adaptive law only holds its input
            if h.contains(Health::FALLBACK) {
                alarm = true;
            }
        }
        if h.contains(Health::ADAPTATION_PAUSED) {
            self.counts.adaptation_paused += 1;
        }
        alarm
    }
}

impl<A: Controller, B: Controller> Controller for Supervised<A, B> {
    type Error = RegulatorError;

    /// # Errors
    ///
    /// [`RegulatorError::NonFiniteReference`] for a non-finite reference; a
    /// failing adaptive law is an alarm (the backup acts), a failing backup
    /// holds the last input with [`Health::FALLBACK`].
    fn control(&mut self, w: f64, y: f64) -> Result<f64, Self::Error> {
        self.step(w, y, None)
    }

    /// As [`control`](Controller::control), with the plant's outputs: the
    /// outlier gate's confirmation channels ([`GateConfig::confirm`](super::GateConfig::confirm)) read
    /// them, and both laws get them (as measured: the controlled output
    /// in `outputs` is the measurement, not the gated value).
    ///
    /// # Errors
    ///
    /// As [`control`](Controller::control).
    fn control_with_outputs(
        &mut self,
        w: f64,
        y: f64,
        outputs: &[f64],
    ) -> Result<f64, Self::Error> {
        self.step(w, y, Some(outputs))
    }

    fn applied(&mut self, u: f64) {
        self.adaptive.applied(u);
        self.backup.applied(u);
        self.last_u = u;
        self.record_input(u);
    }

    fn reset(&mut self) {
        self.adaptive.reset();
        self.backup.reset();
        self.state = SupervisorState::Adaptive;
        self.cusum = 0.0;
        self.scale = f64::NAN;
        self.residuals = 0;
        self.offset = 0.0;
        self.out_of_band = 0;
        self.saturated = 0;
        self.calm = 0;
        self.gated.0 = 0;
        self.last_y = f64::NAN;
        self.held = 0;
        self.spread = (0, 0.0);
        self.calm_errors = (0, 0.0, false);
        self.gate_floor_at = 0;
        if let Some(g) = &mut self.gate {
            g.reset();
        }
    }

    fn health(&self) -> Health {
        self.health
    }

    /// [`SIGNAL_NAMES`]: the supervisor's cumulative counts (the adaptive
    /// law's own signals, if it has any, are not forwarded; the regulators
    /// a scenario supervises have none).
    fn signal_names(&self) -> &[&'static str] {
        &SIGNAL_NAMES
    }

    /// The counts of [`SIGNAL_NAMES`], as `f64` (exact below 2⁵³).
    fn signals(&self, out: &mut [f64]) {
        let c = &self.counts;
        let values = [
            c.outliers_gated,
            c.outliers_confirmed,
            c.outliers_restored,
            c.held_samples,
            c.models_rejected,
        ];
        for (o, v) in out.iter_mut().zip(values) {
            *o = v as f64;
        }
    }

    fn estimates(&self) -> &[f64] {
        self.adaptive.estimates()
    }

    fn estimator_diagnostics(&self) -> Option<Diagnostics<f64>> {
        self.adaptive.estimator_diagnostics()
    }

    fn model_orders(&self) -> Option<selftune_core::ArxOrders> {
        self.adaptive.model_orders()
    }

    fn predicted_measurement(&mut self) -> Option<f64> {
        self.adaptive.predicted_measurement()
    }

    fn weight_next_update(&mut self, weight: f64) -> bool {
        self.adaptive.weight_next_update(weight)
    }

    /// Forwarded to both laws: the adaptive law keeps its history aligned
    /// while the backup acts, and a backup with feedforward reads them too.
    fn measured_disturbances(&mut self, v: &[f64]) {
        self.adaptive.measured_disturbances(v);
        self.backup.measured_disturbances(v);
    }
    fn revise_measurement(&mut self, lag: usize, measurement: f64) -> bool {
        self.adaptive.revise_measurement(lag, measurement)
    }

    /// Told to both laws.
    fn measured_input(&mut self, u: f64) -> bool {
        let a = self.adaptive.measured_input(u);
        self.backup.measured_input(u) || a
    }
}

#[cfg(test)]
mod tests;
