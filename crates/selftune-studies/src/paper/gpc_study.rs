//! The GPC comparison (issue 15 §3): adaptive GPC beside the GMV law and the
//! PI baseline, in the recommended configuration, under the torque step and
//! the harder disturbances.
//!
//! GPC runs the recommended configuration's scenario of the best Table I pair
//! with only the `[controller]` law changed (same estimator, λ, identification
//! pre-run, trace bound, actuator, noise and events), so the comparison
//! isolates the law. Its tuning is fixed by a rule stated before any run
//! ([`GpcTuning::from_rule`]) and uses no closed-loop result: the output
//! horizon covers the dead time plus the dominant time constant of the
//! PI's open-loop fit, two planned moves, and the move penalty `ρ·b̂₀` of the
//! recommended ρ with each seed's identified `b̂₀` — the value that makes GPC
//! with `N₁ = N₂ = 1`, `N_u = 1` exactly the GMV law the other column runs.

use std::fmt::Write as _;

use crate::{Result, StudyError};
use selftune_sim::scenario::{ControllerLaw, GpcSection, Regulated, Scenario};
use selftune_sim::sweep::par_map;

use super::baseline::PiTuning;
use super::exec::{outcome, Identifications, Outcome, RunStats, Scale};
use super::setup::{Case, Config, Disturbance, Plan};
use super::study::{best_pair, StudyId, HARDER};
use super::table::{summary_of, Metric};
use super::{scale_of, Results};

/// The disturbances of the comparison, in report order.
pub const DISTURBANCES: [Disturbance; 4] =
    [Disturbance::TorqueStep, HARDER[0], HARDER[1], HARDER[2]];

/// GPC's horizons, by the stated rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpcTuning {
    /// `N₁` (the model's delay, one sample).
    pub n1: usize,
    /// `N₂`: `⌈(θ + τ)/T_s⌉` of the PI's fit, clamped to `[5, 100]`.
    pub n2: usize,
    /// `N_u`.
    pub nu: usize,
}

impl GpcTuning {
    /// The rule: `N₁ = 1`; `N₂ = ⌈(θ + τ)/T_s⌉` (dead time plus dominant
    /// time constant of the open-loop fit, in samples of the recommended
    /// configuration), clamped to `[5, 100]`; `N_u = 2`.
    pub fn from_rule(fit: &PiTuning) -> Self {
        let ts = Config::Recommended.sample_time();
        let n2 = ((fit.theta + fit.tau) / ts).ceil();
        let n2 = if n2.is_finite() {
            (n2 as usize).clamp(5, 100)
        } else {
            5
        };
        Self { n1: 1, n2, nu: 2 }
    }
}

/// The GPC runs of the comparison.
#[derive(Debug, Clone)]
pub struct GpcRuns {
    /// The tuning used.
    pub tuning: GpcTuning,
    /// The move penalties `ρ·b̂₀` over the seeds (min, max).
    pub move_penalty: (f64, f64),
    /// One entry per disturbance of [`DISTURBANCES`], outcomes in seed order.
    pub runs: Vec<(Disturbance, Vec<Outcome>)>,
}

/// The recommended case of the best pair under `d` (GMV's case).
fn gmv_case(d: Disturbance) -> Case {
    Case {
        disturbance: d,
        ..Case::table1(Config::Recommended, best_pair())
    }
}

/// The scenario of GPC for `d` and a seed: GMV's with the law changed (the
/// regulator's keys, the limits and every other section kept).
///
/// # Errors
///
/// If GMV's scenario no longer has a GMV law (a bug).
pub fn scenario(
    plan: &Plan,
    tuning: GpcTuning,
    d: Disturbance,
    seed: u64,
    move_penalty: f64,
) -> Result<Scenario> {
    let case = gmv_case(d);
    let mut s = case.scenario(plan, seed);
    let ControllerLaw::Gmv(gmv) = &s.controller.law else {
        return Err(StudyError::Plan(format!(
            "the GMV scenario of {} changed its law",
            case.key()
        )));
    };
    s.controller.law = ControllerLaw::Gpc(Regulated {
        law: GpcSection {
            n1: Some(tuning.n1),
            n2: Some(tuning.n2),
            nu: Some(tuning.nu),
            move_penalty: Some(move_penalty),
            ..GpcSection::default()
        },
        regulator: gmv.regulator.clone(),
    });
    Ok(s)
}

/// The scenario file of GPC for `d` and a seed: GMV's comment line and
/// [`scenario`]'s TOML.
///
/// # Errors
///
/// As [`scenario`].
pub fn scenario_file(
    plan: &Plan,
    tuning: GpcTuning,
    d: Disturbance,
    seed: u64,
    move_penalty: f64,
) -> Result<String> {
    let comment =
        gmv_case(d)
            .describe(plan)
            .replacen("# selftune paper:", "# selftune paper (GPC):", 1);
    Ok(comment + &scenario(plan, tuning, d, seed, move_penalty)?.to_toml())
}

/// Runs GPC under [`DISTURBANCES`] over the plan's seeds, from GMV's
/// identification pre-runs (already in `ids`), and writes the scenario file
/// of each disturbance (seed 1, its `ρ·b̂₀`) as `scenarios/gpc_<case>.toml`.
///
/// # Errors
///
/// If an identification is missing or a run cannot be set up.
pub fn run(
    plan: &Plan,
    fit: &PiTuning,
    ids: &Identifications,
    scale: &(dyn Fn(Disturbance) -> Scale + Sync),
    stats: &RunStats,
    out: &std::path::Path,
) -> Result<GpcRuns> {
    let tuning = GpcTuning::from_rule(fit);
    let rho = best_pair().rho;
    let penalty = |seed: u64| -> Result<f64> {
        let c = gmv_case(Disturbance::TorqueStep);
        let id = ids.get(&(c.ident_key(), seed)).ok_or_else(|| {
            StudyError::plan(format!("no identification of {} seed {seed}", c.key()))
        })?;
        let b0 = id.theta.get(c.na).copied().unwrap_or(f64::NAN).abs();
        Ok(rho * b0)
    };
    let penalties = plan
        .seeds
        .iter()
        .map(|&s| penalty(s))
        .collect::<Result<Vec<_>>>()?;
    let lo = penalties.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = penalties.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let jobs: Vec<(Disturbance, usize)> = DISTURBANCES
        .iter()
        .flat_map(|&d| (0..plan.seeds.len()).map(move |i| (d, i)))
        .collect();
    let results = par_map(
        &jobs,
        |&(d, i)| -> Result<Outcome> {
            let seed = plan.seeds[i];
            let s = scenario(plan, tuning, d, seed, penalties[i])?;
            let id = &ids[&(gmv_case(d).ident_key(), seed)];
            let fail = |e: &dyn std::fmt::Display| {
                StudyError::run(format!("GPC {} (seed {seed})", d.key()), e)
            };
            let sim = s.simulation(Some(id)).map_err(|e| fail(&e))?;
            let result = stats.time(|| sim.run()).map_err(|e| fail(&e))?;
            Ok(outcome(plan, None, seed, &result, scale(d)))
        },
        &|| {},
    );
    let mut runs: Vec<(Disturbance, Vec<Outcome>)> =
        DISTURBANCES.iter().map(|&d| (d, Vec::new())).collect();
    for ((d, _), r) in jobs.iter().zip(results) {
        if let Some(entry) = runs.iter_mut().find(|x| x.0 == *d) {
            entry.1.push(r?);
        }
    }
    for d in DISTURBANCES {
        let path = out
            .join("scenarios")
            .join(format!("gpc_{}.toml", gmv_case(d).key()));
        crate::write_text(&path, &scenario_file(plan, tuning, d, 1, penalties[0])?)?;
    }
    Ok(GpcRuns {
        tuning,
        move_penalty: (lo, hi),
        runs,
    })
}

/// One disturbance's medians for the verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Compared {
    /// The disturbance.
    pub disturbance: Disturbance,
    /// GMV's median ISE after the disturbance (V²s).
    pub gmv_ise: f64,
    /// GPC's.
    pub gpc_ise: f64,
    /// GMV's bursts.
    pub gmv_bursts: usize,
    /// GPC's.
    pub gpc_bursts: usize,
}

/// The relative change of the median ISE that counts as a difference.
pub const MATERIAL: f64 = 0.10;

/// The verdict sentence, from the numbers: GPC helps if its median ISE is at
/// least [`MATERIAL`] lower than GMV's on every disturbance with no more
/// bursts, does not help if it is at least that much higher on every one (or
/// it bursts more often), and is otherwise counted disturbance by
/// disturbance.
pub fn verdict(rows: &[Compared]) -> String {
    let changes: Vec<f64> = rows
        .iter()
        .map(|c| c.gpc_ise / c.gmv_ise - 1.0)
        .filter(|v| v.is_finite())
        .collect();
    if changes.is_empty() || changes.len() < rows.len() {
        return "**GPC against GMV: not decided** (a median ISE is missing or zero).".into();
    }
    let (lo, hi) = changes
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let more_bursts = rows.iter().any(|c| c.gpc_bursts > c.gmv_bursts);
    let pct = |a: f64, b: f64| format!("{:.0}–{:.0} %", 100.0 * a, 100.0 * b);
    let n = rows.len();
    if hi <= -MATERIAL && !more_bursts {
        format!(
            "**GPC helps on this plant:** its median ISE is {} lower than GMV's on every disturbance, with no more bursts.",
            pct(-hi, -lo)
        )
    } else if lo >= MATERIAL || more_bursts {
        let bursts = if more_bursts {
            " and it bursts more often on at least one"
        } else {
            ""
        };
        format!(
            "**GPC does not help on this plant:** its median ISE is {} of GMV's over the {n} disturbances{bursts}.",
            pct(1.0 + lo, 1.0 + hi)
        )
    } else {
        let worse = changes.iter().filter(|&&v| v >= MATERIAL).count();
        let better = changes.iter().filter(|&&v| v <= -MATERIAL).count();
        format!(
            "**GPC does not clearly help or hurt on this plant:** its median ISE is {} of GMV's; at least {:.0} % higher on \
             {worse} and at least {:.0} % lower on {better} of the {n} disturbances, with no more bursts.",
            pct(1.0 + lo, 1.0 + hi),
            100.0 * MATERIAL,
            100.0 * MATERIAL
        )
    }
}

/// The report section.
pub fn section(r: &Results, s: &mut String) {
    let g = &r.gpc;
    let t = g.tuning;
    let best = best_pair();
    let _ = writeln!(
        s,
        "\n## 7. Adaptive GPC against GMV and the PI\n\n\
         The recommended configuration (case {}: λ = {}, ρ = {}) with the law changed to generalized predictive control \
         (Clarke, Mohtadi & Tuffs 1987) on the same incremental model, estimator, identification pre-run, actuator range and \
         seeds. Tuning, fixed by rule before any run: N1 = {}, N2 = ⌈(θ + τ)/Ts⌉ = {} (the dead time plus the time constant of \
         the PI's open-loop fit, θ = {:.4} s, τ = {:.4} s, Ts = {} s), Nu = {}, move penalty ρ·b̂₀ with each seed's identified \
         b̂₀ ({:.4}–{:.4} over the seeds; with N1 = N2 = 1, Nu = 1 this penalty makes GPC exactly the GMV law). The GMV and PI rows are those of sections 5–6.\n",
        best.case,
        best.lambda,
        best.rho,
        t.n1,
        t.n2,
        r.pi.theta,
        r.pi.tau,
        Config::Recommended.sample_time(),
        t.nu,
        g.move_penalty.0,
        g.move_penalty.1
    );
    let mut rows = Vec::new();
    for (d, gpc) in &g.runs {
        let sc = scale_of(&r.scales, *d, super::setup::Operating::Nominal);
        let _ = writeln!(
            s,
            "**{}** (open loop: {:+.2} V steady, {:+.2} V peak)\n\n| controller {}|---{}",
            d.label(&r.plan),
            sc.steady,
            sc.peak,
            super::table::ROW_HEAD,
            super::table::ROW_RULE
        );
        if let Some((_, _, o)) = r
            .pi_runs
            .iter()
            .find(|x| x.0 == *d && x.1 == super::setup::Operating::Nominal)
        {
            s.push_str(&super::table::row("PI", o));
        }
        let gmv = r
            .runs
            .study(StudyId::TableI)
            .iter()
            .chain(r.runs.study(StudyId::Harder))
            .find(|x| {
                x.case.config == Config::Recommended
                    && x.case.disturbance == *d
                    && x.pair().is_some_and(|p| p.case == best.case)
            });
        if let Some(x) = gmv {
            s.push_str(&super::table::row("GMV (recommended)", &x.outcomes));
            let ise = |o: &[Outcome]| summary_of(o, Metric::Ise).median.unwrap_or(f64::NAN);
            rows.push(Compared {
                disturbance: *d,
                gmv_ise: ise(&x.outcomes),
                gpc_ise: ise(gpc),
                gmv_bursts: x.bursts(),
                gpc_bursts: gpc.iter().filter(|o| o.burst).count(),
            });
        }
        s.push_str(&super::table::row("GPC (recommended)", gpc));
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "{}\n", verdict(&rows));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(ratios: &[f64], extra_burst: bool) -> Vec<Compared> {
        ratios
            .iter()
            .enumerate()
            .map(|(i, &q)| Compared {
                disturbance: DISTURBANCES[i],
                gmv_ise: 2.0,
                gpc_ise: 2.0 * q,
                gmv_bursts: 0,
                gpc_bursts: usize::from(extra_burst && i == 0),
            })
            .collect()
    }

    #[test]
    fn the_verdict_follows_the_numbers() {
        let v = verdict(&rows(&[0.5, 0.8, 0.7, 0.6], false));
        assert!(v.contains("GPC helps"), "{v}");
        assert!(v.contains("20–50 % lower"), "{v}");
        let v = verdict(&rows(&[1.5, 1.2, 2.0, 1.3], false));
        assert!(v.contains("does not help"), "{v}");
        assert!(v.contains("120–200 %"), "{v}");
        let v = verdict(&rows(&[0.5, 0.8, 0.7, 0.6], true));
        assert!(
            v.contains("does not help") && v.contains("bursts more"),
            "{v}"
        );
        let v = verdict(&rows(&[1.04, 1.29, 1.05, 1.2], false));
        assert!(v.contains("not clearly help or hurt"), "{v}");
        assert!(
            v.contains("104–129 %") && v.contains("higher on 2 and"),
            "{v}"
        );
        assert!(v.contains("lower on 0 of the 4"), "{v}");
        let v = verdict(&rows(&[0.5, f64::NAN, 0.7, 0.6], false));
        assert!(v.contains("not decided"), "{v}");
    }

    #[test]
    fn the_gpc_scenario_is_gmvs_with_the_law_changed() {
        let plan = Plan::new(true, 2);
        let t = GpcTuning {
            n1: 1,
            n2: 30,
            nu: 2,
        };
        let src = scenario_file(&plan, t, Disturbance::TorqueRamp, 3, 0.05).unwrap();
        let s = Scenario::from_toml(&src).unwrap();
        assert_eq!(
            s,
            scenario(&plan, t, Disturbance::TorqueRamp, 3, 0.05).unwrap()
        );
        let gmv = gmv_case(Disturbance::TorqueRamp).scenario(&plan, 3);
        assert_eq!(s.controller.regulator(), gmv.controller.regulator());
        assert_eq!(s.controller.limits, gmv.controller.limits);
        assert_eq!(
            s.controller.kind(),
            selftune_sim::scenario::ControllerKind::Gpc
        );
        assert_eq!(s.events.len(), gmv.events.len());
        assert_eq!(s.simulation.seed, 3);
        let fit = PiTuning {
            k: 1.0,
            tau: 0.2,
            theta: 0.05,
            tau_c: 0.2,
            gain: 1.0,
            integral_time: 0.2,
        };
        assert_eq!(GpcTuning::from_rule(&fit).n2, 25);
    }
}
