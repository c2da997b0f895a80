//! `[supervisor]`: a self-tuning regulator run inside
//! [`Supervised`](selftune_control::supervisor::Supervised) with a PI backup.
//!
//! ```toml
//! [supervisor]
//! backup_kp = 0.732     # the PI baseline of docs/paper.md
//! backup_ti = 0.015     # s
//! band = 2.0            # output unit
//! # optional: the regulator's excitation supervision
//! on_poor_excitation = "pause"   # "continue", or "bound-forgetting"; absent: no excitation monitor
//! excitation_window = 200        # samples
//! excitation_threshold = 1e-4    # the core's one measure (selftune_core::excitation)
//! forgetting_bound = 1.0         # "bound-forgetting": λ ← max(λ, bound) while poor
//! dither = 0.0                   # ±amplitude (input unit) while excitation is poor
//! dither_hold = 1                # samples
//! b0_max = 10.0                  # optional: the model check's bound on |b̂₀|
//! # the outlier gate on the prediction error (docs/control.md, "Supervision")
//! outlier_gate = false           # true: the gate and the burst detector
//! gate_window = 64               # samples (2 … 64): the MAD's window
//! gate_threshold = 5.0           # robust σ
//! gate_max_run = 1               # the longest run of outliers replaced (0 … 64)
//! gate_restore = false           # true: a lasting change's gated samples go back
//! on_burst = "ignore"            # "backup", "pause" or "huber"
//! gate_confirm = ["load_current", "excitation_current", "speed_rpm"]  # confirmation channels
//! gate_unconfirmed_run = 4       # with gate_confirm: unconfirmed outliers held (0 … 64)
//! gate_clip = 1.0                # with gate_confirm: their innovation, robust σ (0: ŷ alone)
//! held_alarm = 1                 # an alarm on the n-th held (repeated) measurement; 0: off
//! learn_floor = true             # the CUSUM's floor from the output's spread; the hand-back rule
//! ```
//!
//! The backup PI tracks what the plant received by back-calculation
//! (`Tt = Ti`). With `[simulation] input_readback = true` it is told the
//! limit-type differences after the actuator faults ([`crate::readback`]);
//! without a readback it is told its own command and freezes its integral
//! while the command has no effect (`selftune_control::pid`'s rule, blocks
//! of `max(5, ⌈10 Ti/Ts⌉)` samples, on errors beyond the supervisor's band).
//!
//! With `[supervisor]` the run's trace gets a `supervisor` column and
//! `metrics.json` a `supervisor` object (see [`SupervisorSummary`](crate::SupervisorSummary)).

use selftune_control::supervisor::{
    ExcitationPolicy, GateConfig, ModelCheck, OnBurst, OnPoorExcitation, Supervised,
    SupervisorConfig,
};
use selftune_control::{Actuator, Pi};

use super::controller::ScenarioController;
use super::reader::{choice, Choice, TableReader};
use super::{EstimatorKind, Scenario, ScenarioError};

/// `[supervisor]` (every time in s; defaults of
/// [`SupervisorConfig::new`](selftune_control::supervisor::SupervisorConfig::new)).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SupervisorSection {
    /// `backup_kp`: the backup PI's gain K (required).
    pub backup_kp: f64,
    /// `backup_ti`: the backup PI's integral time Ti, s (required).
    pub backup_ti: f64,
    /// `band` (`metrics.band`): the output band of the watch.
    pub band: Option<f64>,
    /// `band_time` (2).
    pub band_time: Option<f64>,
    /// `saturation_time` (2).
    pub saturation_time: Option<f64>,
    /// `return_time` (5).
    pub return_time: Option<f64>,
    /// `transfer_time` (0.5).
    pub transfer_time: Option<f64>,
    /// `cusum_threshold` (200).
    pub cusum_threshold: Option<f64>,
    /// `cusum_drift` (4).
    pub cusum_drift: Option<f64>,
    /// `model_check` (true): the regulator checks each new estimate before
    /// use (the last good model): b̂₀ (the `b0_sign`/`b0_min` of
    /// `[controller]`) and, for a GMV or MV law, `B̂ + ρÂ` (of the design's
    /// `Â`, also in an incremental model) inside `radius`.
    pub model_check: bool,
    /// `radius` (1).
    pub radius: Option<f64>,
    /// `b0_max` (none): with `model_check`, the largest `|b̂₀|` a model may
    /// have (`ModelCheck::b0_max`).
    pub b0_max: Option<f64>,
    /// `recheck` (1e-3): the movement of `θ̂` (2-norm) that triggers a new check.
    pub recheck: Option<f64>,
    /// `on_poor_excitation`: with a value, the regulator watches the
    /// excitation of `φ` and pauses, continues, or continues with its
    /// forgetting bounded while it is poor.
    pub on_poor_excitation: Option<PoorExcitationKind>,
    /// `excitation_window` (200 samples, `selftune_core::excitation::DEFAULT_WINDOW`).
    pub excitation_window: Option<usize>,
    /// `excitation_threshold` (1e-4, `selftune_core::excitation::DEFAULT_THRESHOLD`).
    pub excitation_threshold: Option<f64>,
    /// `forgetting_bound` (1, only with `"bound-forgetting"`): the estimator's
    /// forgetting factor while excitation is poor is at least this.
    pub forgetting_bound: Option<f64>,
    /// `dither` (0): the probing dither's amplitude while excitation is poor.
    pub dither: Option<f64>,
    /// `dither_hold` (1 sample).
    pub dither_hold: Option<usize>,
    /// `outlier_gate` (false): the supervisor's outlier gate and burst detector.
    pub outlier_gate: Option<bool>,
    /// `gate_window` (64 samples).
    pub gate_window: Option<usize>,
    /// `gate_threshold` (5).
    pub gate_threshold: Option<f64>,
    /// `gate_max_run` (1 sample, `selftune_control::defaults::GATE_MAX_RUN`).
    pub gate_max_run: Option<usize>,
    /// `gate_restore` (false, `selftune_control::defaults::GATE_RESTORE`).
    pub gate_restore: Option<bool>,
    /// `on_burst` (`"ignore"`).
    pub on_burst: Option<BurstKind>,
    /// `gate_confirm` (none): the plant outputs that confirm an outlier
    /// (`GateConfig::confirm`), by name; resolved against the plant's
    /// output names when the run is built.
    pub gate_confirm: Option<Vec<String>>,
    /// `gate_unconfirmed_run` (4, `selftune_control::defaults::GATE_UNCONFIRMED_RUN`).
    pub gate_unconfirmed_run: Option<usize>,
    /// `gate_clip` (1, `selftune_control::defaults::GATE_CLIP`): the
    /// innovation of an unconfirmed outlier, nominal robust σ.
    pub gate_clip: Option<f64>,

    /// `held_alarm` (1, `SupervisorConfig::held_alarm`; 0: off).
    pub held_alarm: Option<usize>,
    /// `learn_floor` (true, `SupervisorConfig::learn_floor`).
    pub learn_floor: Option<bool>,
}

choice! {
    /// `on_burst` of `[supervisor]`.
    pub enum BurstKind {
        /// `"backup"`: hand over to the backup and pause the adaptation.
        Backup = "backup",
        /// `"pause"`: pause the adaptation, the adaptive law acts.
        Pause = "pause",
        /// `"huber"`: Huber weights on the update, the adaptive law acts.
        Huber = "huber",
        /// `"ignore"`: count the burst only.
        Ignore = "ignore",
    }
}

choice! {
    /// `on_poor_excitation` of `[supervisor]`.
    pub enum PoorExcitationKind {
        /// `"continue"`: keep adapting (the health says so).
        Continue = "continue",
        /// `"pause"`: skip the estimator's update while excitation is poor.
        Pause = "pause",
        /// `"bound-forgetting"`: keep adapting with the forgetting factor
        /// raised to `forgetting_bound` while excitation is poor (rls, ud,
        /// els, rml only: the other estimators have no forgetting factor).
        BoundForgetting = "bound-forgetting",
    }
}

pub(crate) fn read_supervisor(
    mut t: TableReader<'_, '_>,
) -> Result<SupervisorSection, ScenarioError> {
    let kp = t.f64("backup_kp")?;
    let ti = t.positive("backup_ti")?;
    let (Some(backup_kp), Some(backup_ti)) = (kp, ti) else {
        let key = if kp.is_none() {
            "backup_kp"
        } else {
            "backup_ti"
        };
        return Err(t.error_here(key, "is required (the backup PI)"));
    };
    let s = SupervisorSection {
        backup_kp,
        backup_ti,
        band: t.positive("band")?,
        band_time: t.positive("band_time")?,
        saturation_time: t.positive("saturation_time")?,
        return_time: t.positive("return_time")?,
        transfer_time: t.positive("transfer_time")?,
        cusum_threshold: t.positive("cusum_threshold")?,
        cusum_drift: t.positive("cusum_drift")?,
        model_check: t.bool("model_check")?.unwrap_or(true),
        radius: t.positive("radius")?,
        b0_max: t.positive("b0_max")?,
        recheck: t.non_negative("recheck")?,
        on_poor_excitation: t.choice("on_poor_excitation")?,
        excitation_window: t.usize_in("excitation_window", 2, 1 << 20)?,
        excitation_threshold: t.f64_where(
            "excitation_threshold",
            |v| (0.0..=1.0).contains(&v),
            "must be in [0, 1]",
        )?,
        forgetting_bound: t.f64_where(
            "forgetting_bound",
            |v| v > 0.0 && v <= 1.0,
            "must be in (0, 1]",
        )?,
        dither: t.non_negative("dither")?,
        dither_hold: t.usize_in("dither_hold", 1, 1 << 20)?,
        outlier_gate: t.bool("outlier_gate")?,
        gate_window: t.usize_in("gate_window", 2, 64)?,
        gate_threshold: t.positive("gate_threshold")?,
        gate_max_run: t.usize_in("gate_max_run", 0, 64)?,
        gate_restore: t.bool("gate_restore")?,
        on_burst: t.choice("on_burst")?,
        gate_confirm: t.string_array("gate_confirm")?,
        gate_unconfirmed_run: t.usize_in("gate_unconfirmed_run", 0, 64)?,
        gate_clip: t.non_negative("gate_clip")?,
        held_alarm: t.usize_in("held_alarm", 0, u32::MAX as usize)?,
        learn_floor: t.bool("learn_floor")?,
    };
    check_dependent_keys(&s, &t)?;
    t.finish()?;
    Ok(s)
}

/// The keys that only act with another: `forgetting_bound` with
/// `on_poor_excitation = "bound-forgetting"`, the excitation keys with an
/// `on_poor_excitation`, the confirmation keys with `outlier_gate = true`.
fn check_dependent_keys(
    s: &SupervisorSection,
    t: &TableReader<'_, '_>,
) -> Result<(), ScenarioError> {
    if s.forgetting_bound.is_some()
        && s.on_poor_excitation != Some(PoorExcitationKind::BoundForgetting)
    {
        return Err(t.error_here(
            "forgetting_bound",
            "is used only with on_poor_excitation = \"bound-forgetting\"",
        ));
    }
    let excitation_keys = s.excitation_window.is_some()
        || s.excitation_threshold.is_some()
        || s.dither.is_some()
        || s.dither_hold.is_some();
    if excitation_keys && s.on_poor_excitation.is_none() {
        return Err(t.error_here(
            "on_poor_excitation",
            "is required with the excitation keys (\"pause\", \"continue\" or \"bound-forgetting\")",
        ));
    }
    let confirm_key = if s.gate_confirm.is_some() {
        Some("gate_confirm")
    } else if s.gate_unconfirmed_run.is_some() {
        Some("gate_unconfirmed_run")
    } else {
        s.gate_clip.map(|_| "gate_clip")
    };
    if let (Some(key), false) = (confirm_key, s.outlier_gate == Some(true)) {
        return Err(t.error_here(key, "is used only with outlier_gate = true"));
    }
    Ok(())
}

impl Scenario {
    /// The controller, wrapped in the supervisor when the file has `[supervisor]`.
    ///
    /// `outputs` are the plant's output names and `controlled` the index of
    /// the controlled one (`gate_confirm` is resolved against them).
    pub(crate) fn supervise(
        &self,
        c: ScenarioController,
        u0: f64,
        limits: Option<(f64, f64)>,
        outputs: &[&str],
        controlled: usize,
    ) -> Result<ScenarioController, ScenarioError> {
        let Some(sup) = &self.supervisor else {
            return Ok(c);
        };
        if !matches!(
            c,
            ScenarioController::Regulator(_) | ScenarioController::ForgettingRegulator(_)
        ) {
            return Err(self.error_at(
                "supervisor",
                format!(
                    "a supervisor needs an adaptive controller ({})",
                    super::ControllerKind::regulators_listed()
                ),
            ));
        }
        let ts = self.simulation.sample_time;
        let err = |key: &str, e: selftune_control::ControlConfigError| {
            self.error_at(&format!("supervisor.{key}"), e.to_string())
        };
        let band = sup.band.unwrap_or(self.metrics.band);
        let pi = self.backup_pi(sup, u0, band, limits)?;
        let mut config = supervisor_config(sup, ts, band);
        if let Some(gate) = &mut config.gate {
            gate.confirm = self.confirmation_mask(sup, outputs, controlled)?;
        }
        let check = self.model_check(sup);
        let excitation = excitation_policy(sup);
        // The regulator's own checks: a rejected model is replaced by the last
        // good one (not an alarm); B̂ + ρÂ only for a law with a penalty (GMV, MV).
        let set = |e| err("on_poor_excitation", e);
        match (c, excitation) {
            (ScenarioController::ForgettingRegulator(mut reg), Some(policy)) => {
                let bound = sup.forgetting_bound.unwrap_or(1.0);
                reg.set_supervision_bounding_forgetting(check, policy, bound)
                    .map_err(set)?;
                let s = Supervised::new(*reg, pi, config, u0).map_err(|e| err("band", e))?;
                Ok(ScenarioController::SupervisedForgetting(Box::new(s)))
            }
            (ScenarioController::Regulator(mut reg), excitation) => {
                if self.bounds_forgetting() {
                    return Err(self.no_forgetting_factor());
                }
                reg.set_supervision(check, excitation).map_err(set)?;
                let s = Supervised::new(*reg, pi, config, u0).map_err(|e| err("band", e))?;
                Ok(ScenarioController::Supervised(Box::new(s)))
            }
            _ => Err(self.error_at("supervisor", "no regulator to supervise")),
        }
    }

    /// `gate_confirm` as the bit mask of `GateConfig::confirm`: each name
    /// one of the plant's `outputs`, not the controlled output (0 without
    /// the key).
    fn confirmation_mask(
        &self,
        sup: &SupervisorSection,
        outputs: &[&str],
        controlled: usize,
    ) -> Result<u32, ScenarioError> {
        let key = "supervisor.gate_confirm";
        let mut mask = 0u32;
        for name in sup.gate_confirm.iter().flatten() {
            let Some(i) = outputs.iter().position(|o| o == name) else {
                return Err(self.error_at(
                    key,
                    format!(
                        "the plant has no output `{name}` (it has: {})",
                        outputs.join(", ")
                    ),
                ));
            };
            if i == controlled {
                return Err(self.error_at(
                    key,
                    format!("`{name}` is the controlled output: it cannot confirm itself"),
                ));
            }
            if i >= selftune_control::supervisor::MAX_CONFIRM_OUTPUT {
                return Err(self.error_at(
                    key,
                    format!(
                        "`{name}` is output {i}: confirmation channels are the first {}",
                        selftune_control::supervisor::MAX_CONFIRM_OUTPUT
                    ),
                ));
            }
            mask |= 1 << i;
        }
        Ok(mask)
    }

    /// Whether the supervisor bounds the forgetting factor while excitation
    /// is poor (`on_poor_excitation = "bound-forgetting"`).
    pub(crate) fn bounds_forgetting(&self) -> bool {
        self.supervisor.as_ref().and_then(|s| s.on_poor_excitation)
            == Some(PoorExcitationKind::BoundForgetting)
    }

    /// Bounded forgetting asked of an estimator kind without a forgetting factor.
    fn no_forgetting_factor(&self) -> ScenarioError {
        let kind = self.estimator.as_ref().map_or("rls", |e| e.kind().name());
        let with: Vec<&str> = EstimatorKind::CHOICES
            .iter()
            .filter(|(_, k)| k.has_forgetting_factor())
            .map(|(n, _)| *n)
            .collect();
        let (last, first) = with.split_last().map_or(("", &[][..]), |(l, f)| (*l, f));
        self.error_at(
            "supervisor.on_poor_excitation",
            format!(
                "\"bound-forgetting\" needs an estimator with a forgetting factor ({} or \
                 {last}); estimator.kind = \"{kind}\" has none",
                first.join(", ")
            ),
        )
    }

    /// The backup PI: the file's gains at the sample time, biased to the
    /// input in force, inside the limits; without a readback it freezes its
    /// integral while the command has no effect.
    fn backup_pi(
        &self,
        sup: &SupervisorSection,
        u0: f64,
        band: f64,
        limits: Option<(f64, f64)>,
    ) -> Result<Pi, ScenarioError> {
        let ts = self.simulation.sample_time;
        let err = |key: &str, e: selftune_control::ControlConfigError| {
            self.error_at(&format!("supervisor.{key}"), e.to_string())
        };
        let mut pi = Pi::builder(sup.backup_kp, sup.backup_ti, ts).bias(u0);
        if !self.simulation.input_readback {
            // No readback: the backup is told its own command, and freezes its
            // integral while the command has no effect (selftune_control::pid).
            pi = pi.no_effect(backup_effect_window(sup.backup_ti, ts), band);
        }
        if let Some((lo, hi)) = limits {
            let a = Actuator::new(lo, hi).map_err(|e| err("backup_kp", e))?;
            pi = pi.actuator(a);
        }
        pi.build().map_err(|e| err("backup_kp", e))
    }

    /// The regulator's model check from `[supervisor]` (`None` without
    /// `model_check`): the radius, the signs of b̂₀ and of the static gain,
    /// the re-check threshold and b̂₀'s minimum.
    fn model_check(&self, sup: &SupervisorSection) -> Option<ModelCheck> {
        sup.model_check.then(|| {
            let r = self.controller.regulator();
            let mut check = ModelCheck::new().radius(sup.radius.unwrap_or(1.0));
            match r.and_then(|r| r.b0_sign) {
                Some(selftune_control::B0Sign::Positive) => {
                    check = check.b0_sign(1.0).gain_sign(1.0)
                }
                Some(selftune_control::B0Sign::Negative) => {
                    check = check.b0_sign(-1.0).gain_sign(-1.0)
                }
                _ => {}
            }
            if let Some(moved) = sup.recheck {
                check = check.recheck(moved);
            }
            check
                .b0_min(r.and_then(|r| r.b0_min).unwrap_or(0.0))
                .b0_max(sup.b0_max.unwrap_or(f64::INFINITY))
        })
    }
}

/// The supervisor's thresholds: the file's, or the defaults for the sample
/// time and the band; the outlier gate only with `outlier_gate = true`.
fn supervisor_config(sup: &SupervisorSection, ts: f64, band: f64) -> SupervisorConfig {
    let d = SupervisorConfig::new(ts, band);
    SupervisorConfig {
        band_time: sup.band_time.unwrap_or(d.band_time),
        saturation_time: sup.saturation_time.unwrap_or(d.saturation_time),
        return_time: sup.return_time.unwrap_or(d.return_time),
        transfer_time: sup.transfer_time.unwrap_or(d.transfer_time),
        cusum_threshold: sup.cusum_threshold.unwrap_or(d.cusum_threshold),
        cusum_drift: sup.cusum_drift.unwrap_or(d.cusum_drift),
        gate: if sup.outlier_gate.unwrap_or(false) {
            Some(d.gate.unwrap_or_default()).map(|g| GateConfig {
                window: sup.gate_window.unwrap_or(g.window),
                threshold: sup.gate_threshold.unwrap_or(g.threshold),
                max_run: sup.gate_max_run.map_or(g.max_run, |r| r as u32),
                restore: sup.gate_restore.unwrap_or(g.restore),
                unconfirmed_run: sup
                    .gate_unconfirmed_run
                    .map_or(g.unconfirmed_run, |r| r as u32),
                clip: sup.gate_clip.unwrap_or(g.clip),
                ..g
            })
        } else {
            None
        },
        on_burst: match sup.on_burst {
            None => d.on_burst,
            Some(BurstKind::Backup) => OnBurst::Backup,
            Some(BurstKind::Pause) => OnBurst::Pause,
            Some(BurstKind::Huber) => OnBurst::Huber,
            Some(BurstKind::Ignore) => OnBurst::Ignore,
        },
        held_alarm: sup.held_alarm.map_or(d.held_alarm, |n| n as u32),
        learn_floor: sup.learn_floor.unwrap_or(d.learn_floor),
        ..d
    }
}

/// The regulator's excitation policy from `[supervisor]` (`None` without
/// `on_poor_excitation`).
fn excitation_policy(sup: &SupervisorSection) -> Option<ExcitationPolicy> {
    sup.on_poor_excitation.map(|kind| {
        let mut p = ExcitationPolicy::new().on_poor(match kind {
            PoorExcitationKind::Pause => OnPoorExcitation::Pause,
            _ => OnPoorExcitation::Continue,
        });
        if let Some(w) = sup.excitation_window {
            p = p.window(w);
        }
        if let Some(th) = sup.excitation_threshold {
            p = p.threshold(th);
        }
        let hold = sup.dither_hold.unwrap_or(1).min(u32::MAX as usize) as u32;
        p.dither(sup.dither.unwrap_or(0.0), hold)
    })
}

/// The backup's no-effect block without an input readback, samples: ten
/// integral times (the time the PI's integral needs to move the command by
/// ten times the error's proportional part), at least 5 samples.
pub(crate) fn backup_effect_window(ti: f64, ts: f64) -> usize {
    ((10.0 * ti / ts).ceil() as usize).max(5)
}

#[cfg(test)]
mod tests {
    use super::*;
    use selftune_core::Health;

    /// The paper's recommended DWIG loop (examples/scenarios/table1_recommended_case3.toml)
    /// without its torque event, with `extra` appended.
    pub(crate) fn recommended(extra: &str) -> Scenario {
        let base = include_str!("../../../../examples/scenarios/table1_recommended_case3.toml");
        let base = &base[..base.find("[[event]]").unwrap()];
        Scenario::from_toml(&format!("{base}{extra}")).unwrap()
    }

    const SUPERVISOR: &str = "[supervisor]\nbackup_kp = 0.732\nbackup_ti = 0.015\nband = 2.0\n";

    fn peak(run: &crate::scenario::ScenarioRun, from: f64) -> f64 {
        let t = &run.result.trace;
        let k0 = (from / run.result.sample_time) as usize;
        (k0..t.len())
            .map(|k| (t.output[k] - t.reference[k]).abs())
            .fold(0.0, f64::max)
    }

    /// Without an alarm and without the outlier gate the supervisor adds
    /// nothing: the same trace, sample for sample, as the bare regulator
    /// (the recommended loop, a +10 % torque step at 5 s). With the gate
    /// (the default) the step's first prediction error is replaced (one
    /// sample), no hand-over follows, and the peak stays within 0.1 V of
    /// the bare loop's.
    #[test]
    fn without_an_alarm_the_supervised_loop_is_the_bare_loop() {
        let torque = "[[event]]\ntime = 5.0\nsignal = \"mechanical_torque\"\nscale = 1.1\n";
        let bare_run = recommended(torque).run().unwrap();
        let bare = &bare_run.result.trace;
        let sup = recommended(&format!("{SUPERVISOR}{torque}")).run().unwrap();
        let t = &sup.result.trace;
        let differ =
            (0..t.len()).find(|&k| t.output[k] != bare.output[k] || t.input[k] != bare.input[k]);
        assert_eq!(differ, None, "the traces differ from this sample");
        let gated = recommended(&format!("{SUPERVISOR}outlier_gate = true\n{torque}"))
            .run()
            .unwrap();
        let m = gated.metrics.supervisor.unwrap();
        assert_eq!(m.switches, 0, "{m:?}");
        let (pb, pg) = (peak(&bare_run, 4.9), peak(&gated, 4.9));
        assert!(pg <= pb + 0.1, "gated {pg} vs bare {pb}");
    }

    /// A 2 s sensor dropout at 6 s (the last measurement held): the bare
    /// regulator keeps adapting on the frozen reading and the output runs
    /// 11.7 V from the set point (measured); supervised, the watch hands over
    /// to the PI and the peak stays below 5 V.
    #[test]
    fn a_sensor_dropout_is_survived_only_supervised() {
        let f = "[[fault]]\nkind = \"sensor-dropout\"\nfrom = 6.0\nuntil = 8.0\n";
        let bare = recommended(f).run().unwrap();
        let sup = recommended(&format!("{SUPERVISOR}{f}")).run().unwrap();
        assert!(peak(&bare, 5.9) > 10.0, "bare: {}", peak(&bare, 5.9));
        assert!(peak(&sup, 5.9) < 5.0, "supervised: {}", peak(&sup, 5.9));
        let t = &sup.result.trace;
        let fallback = |k: usize| t.health[k].contains(selftune_core::Health::FALLBACK);
        assert!(
            !fallback(590) && fallback(700),
            "the backup acts during the fault"
        );
        assert!(!fallback(t.len() - 1), "and hands back after it");
        // Bumpless: |Δu| at each switch within the bare loop's largest
        // step-to-step change before the fault plus 5 V.
        let normal = bare.result.trace.input[200..590]
            .windows(2)
            .map(|p| (p[1] - p[0]).abs())
            .fold(0.0, f64::max);
        for k in 1..t.len() {
            if fallback(k) != fallback(k - 1) {
                let jump = (t.input[k] - t.input[k - 1]).abs();
                assert!(
                    jump <= normal + 5.0,
                    "switch at {k}: |Δu| = {jump}, normal {normal}"
                );
            }
        }
    }

    /// The scenario's controller enum forwards the gate's two contract
    /// methods (issue 29 §1): the supervised regulator predicts once its
    /// history is complete and honours the update weight; a PI does neither.
    #[test]
    fn the_scenario_controller_forwards_the_prediction_and_the_weight() {
        use super::super::controller::build_controller;
        use super::super::start::Start;
        use super::super::Prior;
        use selftune_core::Controller;
        let s = recommended(&format!("{SUPERVISOR}outlier_gate = true\n"));
        let start = Start {
            y0: 400.0,
            u0: 462.0,
            sample_time: 0.01,
            limits: Some((0.0, 700.0)),
        };
        let mut p0 = vec![0.0; 81];
        for i in 0..9 {
            p0[i * 10] = 0.1;
        }
        let prior = Prior {
            theta0: Some(vec![-0.8, 0.0, 0.0, 0.0, 0.5, 0.1, 0.0, 0.0, 0.0]),
            p0: Some(p0),
        };
        let c = build_controller(&s, start, &prior).unwrap();
        let mut c = s
            .supervise(
                c,
                462.0,
                start.limits,
                &selftune_plants::dwig::OUTPUT_NAMES,
                0,
            )
            .unwrap();
        assert!(matches!(c, ScenarioController::Supervised(_)));
        for _ in 0..20 {
            let u = c.control(400.0, 400.0).unwrap();
            c.applied(u);
        }
        assert!(c.predicted_measurement().is_some());
        assert!(c.weight_next_update(0.0));
        assert!(c.revise_measurement(0, 400.0));
        assert!(c.measured_input(462.0));
        let pi = "[plant]\nmodel = \"dwig\"\n[controller]\nkind = \"pi\"\nkp = 1.0\nti = 1.0\n";
        let s = Scenario::from_toml(pi).unwrap();
        let mut c = build_controller(&s, start, &Prior::default()).unwrap();
        assert_eq!(c.predicted_measurement(), None);
        assert!(!c.weight_next_update(0.0));
        assert!(!c.revise_measurement(0, 400.0));
        assert!(!c.measured_input(462.0));
    }

    #[test]
    fn a_supervisor_needs_an_adaptive_law_and_its_backup() {
        let pi = "[plant]\nmodel = \"dwig\"\n[controller]\nkind = \"pi\"\nkp = 1.0\nti = 1.0\n";
        let err = Scenario::from_toml(&format!("{pi}{SUPERVISOR}")).unwrap_err();
        assert_eq!(err.key, "supervisor", "{err}");
        let err = Scenario::from_toml(&format!("{pi}[supervisor]\nbackup_ti = 1.0\n")).unwrap_err();
        assert_eq!(err.key, "supervisor.backup_kp", "{err}");
    }

    /// The supervisor's decisions reach the trace and the metrics: with
    /// `[supervisor]` the 2 s dropout's hand-over and hand-back are two
    /// switches, counted from the health column as the trace shows them;
    /// without it the metrics have no `supervisor` entry.
    #[test]
    fn the_supervisor_state_and_counts_are_recorded() {
        let f = "[[fault]]\nkind = \"sensor-dropout\"\nfrom = 6.0\nuntil = 8.0\n";
        let bare = recommended(f).run().unwrap();
        assert!(!bare.result.trace.supervised);
        assert_eq!(bare.metrics.supervisor, None);
        let sup = recommended(&format!("{SUPERVISOR}{f}")).run().unwrap();
        let t = &sup.result.trace;
        assert!(t.supervised);
        let m = sup.metrics.supervisor.unwrap();
        let states: Vec<&str> = t
            .health
            .iter()
            .map(|h| crate::supervisor_state(*h))
            .collect();
        let switches = states
            .windows(2)
            .filter(|p| (p[0] == "backup") != (p[1] == "backup"))
            .count();
        assert_eq!(m.switches, switches as u64);
        assert_eq!(m.switches, 2, "to the backup and back");
        let backup = states.iter().filter(|s| **s == "backup").count() as u64;
        assert_eq!(m.backup_samples, backup);
        assert!(backup > 0);
        assert!((m.backup_time - backup as f64 * sup.result.sample_time).abs() < 1e-9);
        assert_eq!(states[0], "adaptive");
    }

    /// A radius of 1e-3 for `B̂ + ρÂ` on the recommended loop: no estimate
    /// passes the regulator's check (nor the prior), the adaptive law holds
    /// its input and the watch hands over to the PI from the first sample; the
    /// metrics count every sample as rejected.
    #[test]
    fn a_model_that_never_passes_hands_over_to_the_backup() {
        let sup = recommended(&format!("{SUPERVISOR}radius = 1e-3\n"))
            .run()
            .unwrap();
        let m = sup.metrics.supervisor.unwrap();
        let n = sup.result.trace.len() as u64;
        assert_eq!(m.models_rejected, n, "{m:?}");
        assert_eq!(m.backup_samples, n, "{m:?}");
        assert_eq!(m.switches, 1);
        let t = &sup.result.trace;
        assert!(t
            .health
            .iter()
            .all(|h| crate::supervisor_state(*h) == "backup"));
        // with the default radius the same loop never rejects a model
        let ok = recommended(SUPERVISOR)
            .run()
            .unwrap()
            .metrics
            .supervisor
            .unwrap();
        assert_eq!((ok.models_rejected, ok.switches), (0, 0), "{ok:?}");
        // b̂₀ ≈ 0.24 on this loop: a bound of 1e-3 refuses every model, a
        // bound of 10 none
        let low = recommended(&format!("{SUPERVISOR}b0_max = 1e-3\n"))
            .run()
            .unwrap()
            .metrics
            .supervisor
            .unwrap();
        assert_eq!(low.models_rejected, n, "{low:?}");
        let high = recommended(&format!("{SUPERVISOR}b0_max = 10.0\n"))
            .run()
            .unwrap()
            .metrics
            .supervisor
            .unwrap();
        assert_eq!(high.models_rejected, 0, "{high:?}");
    }

    /// The gate's keys reach its configuration; unset ones take the
    /// defaults of `selftune_control::defaults`, and a wrong type names the key.
    #[test]
    fn the_gate_keys_reach_the_gate() {
        let base = include_str!("../../../../examples/scenarios/table1_recommended_case3.toml");
        let base = &base[..base.find("[[event]]").unwrap()];
        let keys = "outlier_gate = true\ngate_window = 32\ngate_max_run = 2\ngate_restore = true\n";
        let s = Scenario::from_toml(&format!("{base}{SUPERVISOR}{keys}")).unwrap();
        let g = supervisor_config(s.supervisor.as_ref().unwrap(), 0.01, 2.0)
            .gate
            .unwrap();
        assert_eq!((g.window, g.max_run, g.restore), (32, 2, true));
        assert_eq!(g.threshold, selftune_control::defaults::GATE_THRESHOLD);
        let s = Scenario::from_toml(&format!("{base}{SUPERVISOR}outlier_gate = true\n")).unwrap();
        let g = supervisor_config(s.supervisor.as_ref().unwrap(), 0.01, 2.0)
            .gate
            .unwrap();
        assert_eq!(g.restore, selftune_control::defaults::GATE_RESTORE);
        assert_eq!(g.max_run, selftune_control::defaults::GATE_MAX_RUN);
        let err = Scenario::from_toml(&format!("{base}{SUPERVISOR}gate_restore = \"yes\"\n"))
            .unwrap_err();
        assert_eq!(err.key, "supervisor.gate_restore", "{err}");
    }

    /// `gate_confirm` reaches the gate as the bit mask of the named outputs
    /// (the DWIG's `speed_rpm` is output 1, `load_current` 3,
    /// `excitation_current` 4); an unknown name or the controlled output is
    /// a typed error naming the key, and the key needs the gate.
    #[test]
    fn the_confirmation_channels_reach_the_gate() {
        use super::super::controller::build_controller;
        use super::super::start::Start;
        use super::super::Prior;
        let start = Start {
            y0: 400.0,
            u0: 462.0,
            sample_time: 0.01,
            limits: Some((0.0, 700.0)),
        };
        let names = &selftune_plants::dwig::OUTPUT_NAMES;
        let mut p0 = vec![0.0; 81];
        for i in 0..9 {
            p0[i * 10] = 0.1;
        }
        let prior = Prior {
            theta0: Some(vec![-0.8, 0.0, 0.0, 0.0, 0.5, 0.1, 0.0, 0.0, 0.0]),
            p0: Some(p0),
        };
        let keys = "outlier_gate = true\ngate_confirm = [\"load_current\", \"excitation_current\", \"speed_rpm\"]\ngate_unconfirmed_run = 3\ngate_clip = 0.5\n";
        let s = recommended(&format!("{SUPERVISOR}{keys}"));
        let c = build_controller(&s, start, &prior).unwrap();
        let c = s.supervise(c, 462.0, start.limits, names, 0).unwrap();
        let ScenarioController::Supervised(sup) = c else {
            panic!("not supervised");
        };
        let g = sup.gate().unwrap().config();
        assert_eq!(g.confirm, (1 << 1) | (1 << 3) | (1 << 4));
        assert_eq!((g.unconfirmed_run, g.clip), (3, 0.5));
        let bad = "outlier_gate = true\ngate_confirm = [\"load_current\", \"no_such_output\"]\n";
        let s = recommended(&format!("{SUPERVISOR}{bad}"));
        let c = build_controller(&s, start, &prior).unwrap();
        let err = s.supervise(c, 462.0, start.limits, names, 0).unwrap_err();
        assert_eq!(err.key, "supervisor.gate_confirm", "{err}");
        assert!(err.to_string().contains("no_such_output"), "{err}");
        let own = "outlier_gate = true\ngate_confirm = [\"terminal_voltage\"]\n";
        let s = recommended(&format!("{SUPERVISOR}{own}"));
        let c = build_controller(&s, start, &prior).unwrap();
        let err = s.supervise(c, 462.0, start.limits, names, 0).unwrap_err();
        assert_eq!(err.key, "supervisor.gate_confirm", "{err}");
        let base = include_str!("../../../../examples/scenarios/table1_recommended_case3.toml");
        let base = &base[..base.find("[[event]]").unwrap()];
        let err = Scenario::from_toml(&format!(
            "{base}{SUPERVISOR}gate_confirm = [\"load_current\"]\n"
        ))
        .unwrap_err();
        assert_eq!(err.key, "supervisor.gate_confirm", "{err}");
    }

    /// The held-measurement and floor keys reach the configuration; unset,
    /// the library's defaults.
    #[test]
    fn the_held_and_floor_keys_reach_the_supervisor() {
        let base = include_str!("../../../../examples/scenarios/table1_recommended_case3.toml");
        let base = &base[..base.find("[[event]]").unwrap()];
        let keys = "held_alarm = 3\nlearn_floor = false\n";
        let s = Scenario::from_toml(&format!("{base}{SUPERVISOR}{keys}")).unwrap();
        let c = supervisor_config(s.supervisor.as_ref().unwrap(), 0.01, 2.0);
        assert_eq!((c.held_alarm, c.learn_floor), (3, false));
        let s = Scenario::from_toml(&format!("{base}{SUPERVISOR}")).unwrap();
        let c = supervisor_config(s.supervisor.as_ref().unwrap(), 0.01, 2.0);
        let d = SupervisorConfig::new(0.01, 2.0);
        assert_eq!((c.held_alarm, c.learn_floor), (d.held_alarm, d.learn_floor));
    }

    #[test]
    fn the_excitation_keys_need_a_policy() {
        let base = include_str!("../../../../examples/scenarios/table1_recommended_case3.toml");
        let base = &base[..base.find("[[event]]").unwrap()];
        let err = Scenario::from_toml(&format!("{base}{SUPERVISOR}dither = 1.0\n")).unwrap_err();
        assert_eq!(err.key, "supervisor.on_poor_excitation", "{err}");
        let err = Scenario::from_toml(&format!(
            "{base}{SUPERVISOR}on_poor_excitation = \"stop\"\n"
        ))
        .unwrap_err();
        assert_eq!(err.key, "supervisor.on_poor_excitation", "{err}");
        let ok = Scenario::from_toml(&format!(
            "{base}{SUPERVISOR}on_poor_excitation = \"pause\"\nexcitation_window = 100\ndither = 0.5\n"
        ))
        .unwrap();
        let sup = ok.supervisor.as_ref().unwrap();
        assert_eq!(sup.on_poor_excitation, Some(PoorExcitationKind::Pause));
        assert_eq!((sup.excitation_window, sup.dither), (Some(100), Some(0.5)));
        ok.run().unwrap();
        // The policy acts, on the recommended loop with a +10 % torque step
        // at 5 s (which excites the loop for a while): some samples are poor
        // and some not, and from the first full window on the update is
        // paused and the dither probes on exactly the poor ones.
        let torque = "[[event]]\ntime = 5.0\nsignal = \"mechanical_torque\"\nscale = 1.1\n";
        let keys = "on_poor_excitation = \"pause\"\nexcitation_window = 100\n";
        let run = recommended(&format!("{SUPERVISOR}{keys}dither = 0.5\n{torque}"))
            .run()
            .unwrap();
        let m = run.metrics.supervisor.unwrap();
        let t = &run.result.trace;
        let flagged = |flag: Health| t.health.iter().filter(|h| h.contains(flag)).count() as u64;
        assert!(
            m.poorly_excited > 0 && m.poorly_excited < t.len() as u64,
            "{m:?}"
        );
        assert_eq!(m.poorly_excited, flagged(Health::POORLY_EXCITED));
        assert_eq!(m.probing, flagged(Health::PROBING));
        assert!(m.probing > 0, "{m:?}");
        for (k, h) in t.health.iter().enumerate() {
            let poor = h.contains(Health::POORLY_EXCITED);
            if k < 100 {
                assert!(!h.contains(Health::PROBING), "sample {k}: {h:?}");
                continue;
            }
            assert_eq!(
                h.contains(Health::ADAPTATION_PAUSED),
                poor,
                "sample {k}: {h:?}"
            );
            assert_eq!(h.contains(Health::PROBING), poor, "sample {k}: {h:?}");
        }
        // The dither's amplitude: against the same loop without a dither,
        // the inputs agree up to the first probing sample, where they differ
        // by ±0.5 exactly (the same histories, the same law, plus the dither).
        let plain = recommended(&format!("{SUPERVISOR}{keys}{torque}"))
            .run()
            .unwrap();
        let p = &plain.result.trace;
        let first = (0..t.len())
            .find(|&k| t.health[k].contains(Health::PROBING))
            .unwrap();
        assert!((0..first).all(|k| t.input[k] == p.input[k]));
        let jump = (t.input[first] - p.input[first]).abs();
        assert!((jump - 0.5).abs() < 1e-9, "|Δu| = {jump} at {first}");
    }

    /// `"bound-forgetting"`: on the recommended loop with a threshold of 1
    /// (every sample poor) the estimator adapts throughout with its factor
    /// bounded, counted in the metrics like `adaptation_paused`; refused
    /// for an estimator without a forgetting factor, and `forgetting_bound`
    /// without the mode is refused.
    #[test]
    fn bounded_forgetting_is_counted_and_refused_without_a_forgetting_factor() {
        let keys = "on_poor_excitation = \"bound-forgetting\"\nexcitation_threshold = 1.0\nforgetting_bound = 0.9999\n";
        let run = recommended(&format!("{SUPERVISOR}{keys}")).run().unwrap();
        let m = run.metrics.supervisor.unwrap();
        // poor on every sample from the monitor's first evaluation on (the
        // samples before it have no measure and are not counted)
        let every =
            selftune_control::supervisor::ExcitationPolicy::<f64>::new().evaluation_period();
        let n = run.result.trace.len() as u64 - (every as u64 - 1);
        assert_eq!(m.poorly_excited, n, "{m:?}");
        // every poorly excited sample adapts with the bound in force
        assert_eq!(m.forgetting_bounded, m.poorly_excited, "{m:?}");
        assert_eq!(m.adaptation_paused, 0);
        let t = &run.result.trace;
        let bounded = t
            .health
            .iter()
            .filter(|h| h.contains(selftune_core::Health::FORGETTING_BOUNDED))
            .count() as u64;
        assert_eq!(m.forgetting_bounded, bounded);

        let base = include_str!("../../../../examples/scenarios/table1_recommended_case3.toml");
        let base = &base[..base.find("[[event]]").unwrap()];
        let err = Scenario::from_toml(&format!("{base}{SUPERVISOR}forgetting_bound = 0.99\n"))
            .unwrap_err();
        assert_eq!(err.key, "supervisor.forgetting_bound", "{err}");
        let from = base.find("[estimator]").unwrap();
        let to = from + 1 + base[from + 1..].find("\n[").unwrap();
        for kind in ["kalman", "window"] {
            let window = if kind == "window" {
                "window_length = 50\n"
            } else {
                ""
            };
            let toml = format!(
                "{}[estimator]\nkind = \"{kind}\"\nna = 4\nnb = 5\nnk = 1\n{window}{}{SUPERVISOR}{keys}",
                &base[..from],
                &base[to..]
            );
            let err = Scenario::from_toml(&toml).unwrap().run().unwrap_err();
            let text = err.to_string();
            assert!(
                text.contains("needs an estimator with a forgetting factor"),
                "{text}"
            );
            assert!(text.contains(kind), "{text}");
        }
    }
}
