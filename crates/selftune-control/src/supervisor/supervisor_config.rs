//! The supervisor's settings ([`SupervisorConfig`], with what a noise
//! burst does, [`OnBurst`]) and what it counts ([`SupervisorCounts`]), for
//! [`Supervised`](super::Supervised).

use super::gate::GateConfig;

/// What the supervisor counted (for `metrics.json` and the campaign).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SupervisorCounts {
    /// Switches between the laws (both directions).
    pub switches: u64,
    /// Samples with the backup acting.
    pub backup_samples: u64,
    /// Candidate models the [`ModelCheck`](super::ModelCheck) of
    /// [`with_model_check`](super::Supervised::with_model_check) refused, plus the
    /// samples on which the adaptive law reported
    /// [`Health::MODEL_REJECTED`](selftune_core::Health::MODEL_REJECTED) (its own check: the last good model).
    pub models_rejected: u64,
    /// Samples on which the adaptive law reported [`Health::ADAPTATION_PAUSED`](selftune_core::Health::ADAPTATION_PAUSED).
    pub adaptation_paused: u64,
    /// Alarms of the prediction-error CUSUM.
    pub residual_alarms: u64,
    /// Alarms of `|y − w|` outside the band for `band_time`.
    pub band_alarms: u64,
    /// Alarms of the adaptive command saturated for `saturation_time`.
    pub saturation_alarms: u64,
    /// Alarms of a failed or non-finite adaptive command.
    pub non_finite_alarms: u64,
    /// Samples whose measurement the outlier gate replaced by the adaptive
    /// law's prediction ([`Health::OUTLIER_GATED`](selftune_core::Health::OUTLIER_GATED)).
    pub outliers_gated: u64,
    /// Outliers of the prediction error that a confirmation channel saw
    /// change in the same run ([`GateConfig::confirm`]): real changes, used
    /// at once.
    pub outliers_confirmed: u64,
    /// Gated measurements put back into the adaptive law's history
    /// ([`Controller::revise_measurement`](selftune_core::Controller::revise_measurement)) because the run of outliers they
    /// began proved to be a lasting change.
    pub outliers_restored: u64,
    /// Noise bursts the gate found (each one an alarm with
    /// [`OnBurst::Backup`]).
    pub bursts: u64,
    /// Samples inside a noise burst.
    pub burst_samples: u64,
    /// Held measurements: bit for bit equal to the previous one
    /// ([`SupervisorConfig::held_alarm`]).
    pub held_samples: u64,
    /// Alarms of a run of held measurements.
    pub held_alarms: u64,
}

/// What the supervisor does while the outlier gate finds a noise burst
/// (more than half the gate's window outliers, of both signs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum OnBurst {
    /// Hand over to the backup and pause the adaptation (the remedy the
    /// burst measurement points to, but with the detection's latency it
    /// does not pay on the recommended loop: `docs/control.md` "Supervision").
    Backup,
    /// Pause the adaptation; the adaptive law keeps acting.
    Pause,
    /// Huber weights `min(1, k·σ₀/|ε − m₀|)` on the estimator's update; the
    /// adaptive law keeps acting.
    Huber,
    /// Nothing (the burst is counted): the default.
    #[default]
    Ignore,
}

/// The supervisor's thresholds (every time in seconds, converted to samples
/// of `sample_time`). The defaults and their reasons are in `docs/control.md`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupervisorConfig {
    /// The sample time, s.
    pub sample_time: f64,
    /// The output band `|y − w| ≤ band` (output unit).
    pub band: f64,
    /// An alarm after `|y − w| > band` for this long, s (2).
    pub band_time: f64,
    /// An alarm after the adaptive command is saturated this long, s (2).
    pub saturation_time: f64,
    /// The CUSUM's allowance `k` on the normalized squared prediction error
    /// `r = ε²/σ̂²`: `S ← max(0, S + r − 1 − k)` (4).
    pub cusum_drift: f64,
    /// The CUSUM's alarm threshold `h` (400).
    pub cusum_threshold: f64,
    /// `r` is clipped to this before it enters the CUSUM, so that one
    /// outlier (a load step's first sample) cannot raise an alarm alone (25).
    pub residual_clip: f64,
    /// The running scale `σ̂²` of `ε²`: an exponential window of this many samples (1000).
    pub residual_window: f64,
    /// The smallest `σ̂²` (squared output unit) (1e-6).
    pub residual_floor: f64,
    /// Back to the adaptive law after `|y − w| ≤ band/2` this long with no
    /// alarm, s; also the least time in the backup (hysteresis) (5).
    pub return_time: f64,
    /// The bumpless offset decays with this time constant, s (0.5).
    pub transfer_time: f64,
    /// The outlier gate on the prediction error (`None`, the default: no
    /// gate; `Some(GateConfig::default())` turns it on). Off by default
    /// because on the recommended DWIG loop it makes three fault classes
    /// worse (`docs/control.md`, "Supervision").
    pub gate: Option<GateConfig>,
    /// What a noise burst the gate finds does ([`OnBurst::Ignore`]).
    pub on_burst: OnBurst,
    /// An alarm after this many consecutive **held** measurements, each
    /// bit for bit equal to the one before it (`0`: no such alarm) (1). A
    /// held measurement carries no news of the output: a frozen sensor, a
    /// stale bus value, a quantizer whose step exceeds the output's
    /// sample-to-sample movement. On a loop whose healthy measurement
    /// moves every sample (the DWIG's moving RMS of a voltage driven by the
    /// input noise: no held sample in the fault-free runs, `docs/faults.md`)
    /// one is evidence; on a loop with a coarse converter, set `0` or the
    /// longest run its fault-free records show plus one.
    pub held_alarm: u32,
    /// Whether the floor of the CUSUM's scale `σ̂²` is learnt (true): the
    /// larger of `residual_floor` and the mean of `(y − w)²` over the
    /// learning samples (the first `residual_window/10`). A prediction error
    /// smaller than the output's own spread about the set point costs no
    /// regulation; on a loop with a noise-free measurement the model's
    /// one-step errors are far below that spread, and a slow plant drift
    /// (the campaign's R_c ramp: 7 mV) would otherwise raise the alarm.
    /// The same floor decides the hand-back: the backup hands back only
    /// when the adaptive model's mean `ε²` over the calm time is at most it.
    pub learn_floor: bool,
}

impl SupervisorConfig {
    /// The defaults for a sample time and an output band.
    pub fn new(sample_time: f64, band: f64) -> Self {
        Self {
            sample_time,
            band,
            band_time: 2.0,
            saturation_time: 2.0,
            cusum_drift: 4.0,
            cusum_threshold: 400.0,
            residual_clip: 25.0,
            residual_window: 1000.0,
            residual_floor: 1e-6,
            return_time: 5.0,
            transfer_time: 0.5,
            gate: None,
            on_burst: OnBurst::Ignore,
            held_alarm: 1,
            learn_floor: true,
        }
    }

    /// Every time positive and finite, and the gate's own settings.
    pub(super) fn validate(&self) -> Result<(), crate::ControlConfigError> {
        let positive = [
            ("sample_time", self.sample_time),
            ("band", self.band),
            ("band_time", self.band_time),
            ("saturation_time", self.saturation_time),
            ("cusum_threshold", self.cusum_threshold),
            ("residual_window", self.residual_window),
            ("residual_floor", self.residual_floor),
            ("return_time", self.return_time),
            ("transfer_time", self.transfer_time),
            ("cusum_drift", self.cusum_drift),
            ("residual_clip", self.residual_clip),
        ];
        for (field, value) in positive {
            if !(value > 0.0 && value.is_finite()) {
                return Err(crate::ControlConfigError::NotPositive { field, value });
            }
        }
        if let Some(g) = &self.gate {
            g.validate()?;
        }
        Ok(())
    }
}
