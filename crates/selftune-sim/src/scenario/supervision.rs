//! `[supervisor]`: a self-tuning regulator run inside
//! [`Supervised`](selftune_control::supervisor::Supervised) with a PI backup.
//!
//! ```toml
//! [supervisor]
//! backup_kp = 0.732     # the PI baseline of docs/paper.md
//! backup_ti = 0.015     # s
//! band = 2.0            # output unit
//! ```

use selftune_control::supervisor::{ModelCheck, Supervised, SupervisorConfig};
use selftune_control::{Actuator, Pi};

use super::controller::ScenarioController;
use super::reader::TableReader;
use super::{Scenario, ScenarioError};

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
    /// `model_check` (true): for a GMV or MV law, check b̂₀ (the
    /// `b0_sign`/`b0_min` of `[controller]`) and `B + ρA` (of `Â`, also in
    /// an incremental model) inside `radius`.
    pub model_check: bool,
    /// `radius` (1).
    pub radius: Option<f64>,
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
    };
    t.finish()?;
    Ok(s)
}

impl Scenario {
    /// The controller, wrapped in the supervisor when the file has `[supervisor]`.
    pub(crate) fn supervise(
        &self,
        c: ScenarioController,
        u0: f64,
        limits: Option<(f64, f64)>,
    ) -> Result<ScenarioController, ScenarioError> {
        let Some(sup) = &self.supervisor else {
            return Ok(c);
        };
        let ScenarioController::Regulator(reg) = c else {
            return Err(self.error_at(
                "supervisor",
                "a supervisor needs an adaptive controller (gmv, mv or pole-placement)",
            ));
        };
        let ts = self.simulation.sample_time;
        let err = |key: &str, e: selftune_control::ControlConfigError| {
            self.error_at(&format!("supervisor.{key}"), e.to_string())
        };
        let mut pi = Pi::builder(sup.backup_kp, sup.backup_ti, ts).bias(u0);
        if let Some((lo, hi)) = limits {
            let a = Actuator::new(lo, hi).map_err(|e| err("backup_kp", e))?;
            pi = pi.actuator(a);
        }
        let pi = pi.build().map_err(|e| err("backup_kp", e))?;
        let d = SupervisorConfig::new(ts, sup.band.unwrap_or(self.metrics.band));
        let config = SupervisorConfig {
            band_time: sup.band_time.unwrap_or(d.band_time),
            saturation_time: sup.saturation_time.unwrap_or(d.saturation_time),
            return_time: sup.return_time.unwrap_or(d.return_time),
            transfer_time: sup.transfer_time.unwrap_or(d.transfer_time),
            cusum_threshold: sup.cusum_threshold.unwrap_or(d.cusum_threshold),
            cusum_drift: sup.cusum_drift.unwrap_or(d.cusum_drift),
            ..d
        };
        let orders = reg.orders();
        let mut s = Supervised::new(*reg, pi, config, u0).map_err(|e| err("band", e))?;
        // For a pole-placement design `B + ρA` is not its closed loop: no model check.
        let gmv = matches!(
            self.controller.kind(),
            super::ControllerKind::Gmv | super::ControllerKind::Mv
        );
        if sup.model_check && gmv {
            let r = self.controller.regulator();
            let mut check = ModelCheck::new().radius(sup.radius.unwrap_or(1.0));
            match r.and_then(|r| r.b0_sign) {
                Some(super::B0SignKind::Positive) => check = check.b0_sign(1.0),
                Some(super::B0SignKind::Negative) => check = check.b0_sign(-1.0),
                _ => {}
            }
            check = check.b0_min(r.and_then(|r| r.b0_min).unwrap_or(0.0));
            // B + ρA of the GMV law (ρ = 0 for mv: B alone).
            let rho = self.controller.control_penalty().unwrap_or(0.0);
            s = s.with_model_check(check, orders.na(), orders.nb(), rho);
        }
        Ok(ScenarioController::Supervised(Box::new(s)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    /// Without an alarm the supervisor adds nothing: the same trace, sample
    /// for sample, as the bare regulator (the recommended loop, a +10 %
    /// torque step at 5 s).
    #[test]
    fn without_an_alarm_the_supervised_loop_is_the_bare_loop() {
        let torque = "[[event]]\ntime = 5.0\nsignal = \"mechanical_torque\"\nscale = 1.1\n";
        let bare = recommended(torque).run().unwrap().result.trace;
        let sup = recommended(&format!("{SUPERVISOR}{torque}")).run().unwrap();
        let t = &sup.result.trace;
        let differ =
            (0..t.len()).find(|&k| t.output[k] != bare.output[k] || t.input[k] != bare.input[k]);
        assert_eq!(differ, None, "the traces differ from this sample");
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

    #[test]
    fn a_supervisor_needs_an_adaptive_law_and_its_backup() {
        let pi = "[plant]\nmodel = \"dwig\"\n[controller]\nkind = \"pi\"\nkp = 1.0\nti = 1.0\n";
        let err = Scenario::from_toml(&format!("{pi}{SUPERVISOR}")).unwrap_err();
        assert_eq!(err.key, "supervisor", "{err}");
        let err = Scenario::from_toml(&format!("{pi}[supervisor]\nbackup_ti = 1.0\n")).unwrap_err();
        assert_eq!(err.key, "supervisor.backup_kp", "{err}");
    }
}
