//! The verdicts: what adapting buys against the frozen law and the PI, computed from the measures.

use super::measure::*;
use super::*;

/// What adapting does to a metric against another controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Effect {
    /// Lower by this fraction of the other's (at least the margin).
    Lower(f64),
    /// Higher by this fraction of the other's (at least the margin).
    Higher(f64),
    /// Within the margin: the signed relative difference.
    Same(f64),
    /// One of the two has no finite value, or the other's is zero.
    Undefined,
}

/// The effect of `adaptive` against `other` with the relative `margin`.
pub fn effect(adaptive: Option<f64>, other: Option<f64>, margin: f64) -> Effect {
    match (adaptive, other) {
        (Some(a), Some(b)) if a.is_finite() && b.is_finite() && b > 0.0 => {
            let r = a / b - 1.0;
            if r <= -margin {
                Effect::Lower(-r)
            } else if r >= margin {
                Effect::Higher(r)
            } else {
                Effect::Same(r)
            }
        }
        (Some(a), Some(b)) if a == 0.0 && b == 0.0 => Effect::Same(0.0),
        _ => Effect::Undefined,
    }
}

/// The metric a study's verdict is computed on.
#[derive(Debug, Clone, Copy)]
pub struct VerdictMetric {
    /// What it is (in a sentence).
    pub name: &'static str,
    /// Its unit.
    pub unit: &'static str,
    /// Its value in a run.
    pub get: fn(&Measured) -> Option<f64>,
}

/// The metric of each study's verdict: the ISE of the first seconds (cold
/// start), the ISE after the torque step (wrong prior, nominal), the IAE of
/// the last interval (drift: where the drift is largest).
pub fn verdict_metric(study: Study) -> VerdictMetric {
    match study {
        Study::ColdStart => VerdictMetric {
            name: "ISE from the loop's closing to the torque step",
            unit: "V²s",
            get: |m| Some(m.ise_before_step),
        },
        Study::WrongPrior | Study::Nominal => VerdictMetric {
            name: "ISE after the torque step",
            unit: "V²s",
            get: |m| Some(m.outcome.metrics.ise),
        },
        Study::Drift => VerdictMetric {
            name: "IAE of the last interval",
            unit: "V·s",
            get: |m| m.iae.last().copied(),
        },
    }
}

/// A study's verdict, computed from its medians.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// The study.
    pub study: Study,
    /// The median of the verdict metric per controller (adaptive, frozen, PI).
    pub medians: [Option<f64>; 3],
    /// Seeds on which the adaptive loop's metric is below the frozen loop's.
    pub better_seeds: usize,
    /// Seeds compared.
    pub seeds: usize,
    /// Adaptive against frozen.
    pub vs_frozen: Effect,
    /// Adaptive against the PI.
    pub vs_pi: Effect,
}

/// The margin of a study's verdict: [`COINCIDE`] for the nominal study,
/// [`PAYS`] otherwise.
pub fn margin(study: Study) -> f64 {
    if study == Study::Nominal {
        COINCIDE
    } else {
        PAYS
    }
}

/// The verdict of a study from its runs per controller (adaptive, frozen, PI).
pub fn verdict(study: Study, runs: [&[Measured]; 3]) -> Verdict {
    let m = verdict_metric(study);
    let medians = runs.map(|r| Summary::of(r.iter().map(m.get)).median);
    let better_seeds = runs[0]
        .iter()
        .filter_map(|a| {
            let f = runs[1].iter().find(|f| f.seed == a.seed)?;
            Some(((m.get)(a)?, (m.get)(f)?))
        })
        .filter(|(a, f)| a < f)
        .count();
    let margin = margin(study);
    Verdict {
        study,
        medians,
        better_seeds,
        seeds: runs[0].len(),
        vs_frozen: effect(medians[0], medians[1], margin),
        vs_pi: effect(medians[0], medians[2], PAYS),
    }
}

/// Three significant digits.
pub(super) fn sig(v: Option<f64>) -> String {
    match v {
        Some(v) if v.is_finite() && v != 0.0 => {
            let d = (2 - v.abs().log10().floor() as i32).clamp(0, 9) as usize;
            format!("{v:.d$}")
        }
        Some(0.0) => "0".to_string(),
        _ => "n/a".to_string(),
    }
}

impl Verdict {
    /// The verdict in a sentence.
    pub fn text(&self) -> String {
        let m = verdict_metric(self.study);
        let [a, f, p] = self.medians.map(sig);
        let pct = |x: f64| format!("{:.1} %", 100.0 * x);
        let head = match self.vs_frozen {
            Effect::Lower(x) => format!(
                "**adaptation pays**: the adaptive loop's median {} is {} lower than the frozen loop's ({a} against {f} {}; lower on {}/{} seeds)",
                m.name, pct(x), m.unit, self.better_seeds, self.seeds
            ),
            Effect::Higher(x) => format!(
                "**adaptation costs**: the adaptive loop's median {} is {} higher than the frozen loop's ({a} against {f} {}; lower on {}/{} seeds)",
                m.name, pct(x), m.unit, self.better_seeds, self.seeds
            ),
            Effect::Same(x) if self.study == Study::Nominal => format!(
                "**adaptive and frozen coincide**: median {} {a} against {f} {} ({:+.2} %, within ±{})",
                m.name, m.unit, 100.0 * x, pct(COINCIDE)
            ),
            Effect::Same(x) => format!(
                "**adaptation makes no difference**: median {} {a} against {f} {} ({:+.1} %, within ±{})",
                m.name, m.unit, 100.0 * x, pct(PAYS)
            ),
            Effect::Undefined => format!(
                "**no verdict**: the median {} is {a} (adaptive) against {f} (frozen) {}",
                m.name, m.unit
            ),
        };
        let pi = match self.vs_pi {
            Effect::Lower(x) => format!("{} lower than the PI's ({p})", pct(x)),
            Effect::Higher(x) => format!("{} higher than the PI's ({p})", pct(x)),
            Effect::Same(x) => format!(
                "within ±{} of the PI's ({p}, {:+.1} %)",
                pct(PAYS),
                100.0 * x
            ),
            Effect::Undefined => format!("not comparable with the PI's ({p})"),
        };
        format!("{head}; against the PI baseline the adaptive loop is {pi}.")
    }
}

/// The cold start's time to a prediction error within [`PE_TOLERANCE`] of
/// the well-identified loop's (the nominal adaptive loop of the same seed),
/// per run of `runs` (`None`: not within it before the torque step).
pub fn identified_times(
    plan: &Plan,
    runs: &[Measured],
    reference: &[Measured],
) -> Vec<Option<f64>> {
    runs.iter()
        .map(|m| {
            let r = reference
                .iter()
                .find(|r| r.seed == m.seed)?
                .pe_before_step?;
            let ms = m.pe_windowed.as_ref()?;
            time_within(
                &m.time,
                ms,
                r,
                PE_TOLERANCE,
                plan.close + PE_WINDOW,
                plan.step,
            )
        })
        .collect()
}

/// The mean-square one-step prediction error from closing to the step, as a
/// multiple of the well-identified loop's (the same seed's nominal adaptive run).
pub fn pe_ratios(runs: &[Measured], reference: &[Measured]) -> Vec<Option<f64>> {
    runs.iter()
        .map(|m| {
            let r = reference
                .iter()
                .find(|r| r.seed == m.seed)?
                .pe_before_step?;
            Some(m.pe_before_step? / r)
        })
        .collect()
}
