//! Running cases over seeds in parallel: the identification pre-runs (one per
//! configuration, model order, operating point and seed, shared by every λ, ρ
//! and disturbance), the closed-loop runs and the figures of each run.
//!
//! Jobs go through `selftune_sim::sweep::par_map`, which returns results in
//! the jobs' order, and every run seeds its own generators: the output does
//! not depend on the number of threads.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::Instant;

use crate::{Result, StudyError};
use selftune_plants::dwig::EXCITATION_VOLTAGE_RANGE;
use selftune_sim::scenario::{Identification, Scenario};
use selftune_sim::sweep::par_map;
use selftune_sim::{LoopMetrics, MetricsConfig, SimResult, Trace};

use super::model::{check, ModelCheck};
use super::setup::{Case, Pair, Plan, TABLE_I};

/// Counts closed-loop runs and the time they take (each on its own thread).
#[derive(Debug, Default)]
pub struct RunStats {
    runs: AtomicUsize,
    nanos: AtomicU64,
}

impl RunStats {
    /// Times `f` as one closed-loop run.
    pub fn time<T>(&self, f: impl FnOnce() -> T) -> T {
        let start = Instant::now();
        let out = f();
        let ns = u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX);
        self.nanos.fetch_add(ns, Ordering::Relaxed);
        self.runs.fetch_add(1, Ordering::Relaxed);
        out
    }

    /// The number of runs timed.
    pub fn runs(&self) -> usize {
        self.runs.load(Ordering::Relaxed)
    }

    /// The mean time of one run (s).
    pub fn mean_seconds(&self) -> f64 {
        let n = self.runs().max(1) as f64;
        self.nanos.load(Ordering::Relaxed) as f64 * 1e-9 / n
    }
}

/// The open-loop effect of a disturbance (the scale of the closed-loop figures).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    /// The steady-state change of the terminal voltage (V).
    pub steady: f64,
    /// The peak deviation (V, signed).
    pub peak: f64,
}

/// The figures of one closed-loop run.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The noise seed.
    pub seed: u64,
    /// How the run ended.
    pub termination: String,
    /// Whether it ran to the end.
    pub finished: bool,
    /// The library's metrics from the disturbance on.
    pub metrics: LoopMetrics,
    /// `max |y − w|` from the loop's closing on (V).
    pub peak_since_close: f64,
    /// The largest excitation voltage from the loop's closing on (V).
    pub max_input_since_close: f64,
    /// `∫(y − w)² dt` from the loop's closing on (V²·s).
    pub ise_since_close: f64,
    /// trace(P) when the loop closes.
    pub trace_p_close: Option<f64>,
    /// The largest trace(P) of the run.
    pub trace_p_max: Option<f64>,
    /// A burst: the run ended early, the command reached an end of the
    /// excitation source's range, or `|y − w|`
    /// exceeded the burst threshold after the loop closed.
    pub burst: bool,
    /// The final model against the law.
    pub model_final: Option<ModelCheck>,
}

/// A case's runs over the seeds, and its identification models.
#[derive(Debug, Clone)]
pub struct CaseRuns {
    /// The case.
    pub case: Case,
    /// One outcome per seed, in seed order.
    pub outcomes: Vec<Outcome>,
    /// The identified model of each seed against the law (θ₀).
    pub models_initial: Vec<Option<ModelCheck>>,
}

impl CaseRuns {
    /// The seed whose `ISE since closing` is nearest the median, and the worst seed.
    pub fn typical_and_worst(&self) -> (u64, u64) {
        let mut scores: Vec<(f64, u64)> =
            self.outcomes.iter().map(|o| (score(o), o.seed)).collect();
        scores.sort_by(|a, b| a.0.total_cmp(&b.0));
        let median = scores[scores.len() / 2].0;
        let typical = scores
            .iter()
            .min_by(|a, b| (a.0 - median).abs().total_cmp(&(b.0 - median).abs()))
            .map_or(1, |s| s.1);
        let worst = scores.last().map_or(1, |s| s.1);
        (typical, worst)
    }

    /// The number of bursts.
    pub fn bursts(&self) -> usize {
        self.outcomes.iter().filter(|o| o.burst).count()
    }

    /// The pair of Table I with this case's λ and ρ, if any.
    pub fn pair(&self) -> Option<&'static Pair> {
        TABLE_I
            .iter()
            .find(|p| p.lambda == self.case.lambda && p.rho == self.case.rho)
    }
}

/// A run's score for picking typical and worst seeds: ISE since closing
/// (a run that ended early counts as infinitely bad).
pub fn score(o: &Outcome) -> f64 {
    if o.finished {
        o.ise_since_close
    } else {
        f64::INFINITY
    }
}

/// The burst threshold on `|y − w|` (V) for a disturbance of open-loop scale `s`:
/// twice the open-loop peak, and at least 2 V.
pub fn burst_threshold(s: Scale) -> f64 {
    (2.0 * s.peak.abs()).max(2.0)
}

/// The scenario of a case and seed ([`Case::scenario`]).
///
/// # Errors
///
/// None today: the `Result` is kept for the callers' `?` (a case's scenario
/// is checked against the reader by the studies' round-trip test).
pub fn scenario(plan: &Plan, case: &Case, seed: u64) -> Result<Scenario> {
    Ok(case.scenario(plan, seed))
}

fn identify(plan: &Plan, case: &Case, seed: u64) -> Result<Identification> {
    let s = scenario(plan, case, seed)?;
    let mut id = s
        .identify()
        .map_err(|e| StudyError::run(format!("identification of {} (seed {seed})", case.key()), e))?
        .ok_or_else(|| StudyError::plan(format!("{}: no identification section", case.key())))?;
    id.trace = Trace::default();
    Ok(id)
}

/// Runs one case and seed from its identification, keeping the traces.
///
/// # Errors
///
/// If the scenario cannot be built or the run cannot start.
pub fn run_one(plan: &Plan, case: &Case, seed: u64, id: &Identification) -> Result<SimResult> {
    let s = scenario(plan, case, seed)?;
    s.simulation(Some(id))
        .map_err(|e| StudyError::run(format!("{} (seed {seed})", case.key()), e))?
        .run()
        .map_err(|e| StudyError::run(format!("{} (seed {seed})", case.key()), e))
}

/// The metrics configuration of a case.
pub fn metrics_config(plan: &Plan, scale: Scale) -> MetricsConfig {
    MetricsConfig {
        from: plan.step,
        band_absolute: 1.0,
        band_fraction: BAND_FRACTION,
        open_loop_deviation: Some(scale.steady),
        steady_window: 1.0,
    }
}

/// The relative settling band, as a fraction of the open-loop steady change.
pub const BAND_FRACTION: f64 = 0.5;

/// The figures of a run.
pub fn outcome(
    plan: &Plan,
    case: Option<&Case>,
    seed: u64,
    result: &SimResult,
    scale: Scale,
) -> Outcome {
    let t = &result.trace;
    let metrics = LoopMetrics::compute(t, metrics_config(plan, scale));
    let k0 = t.time.partition_point(|&x| x < plan.close - 1e-9);
    let SinceClose {
        peak,
        umax,
        at_limit,
        ise,
    } = since_close(t, plan.close);
    let trace_p_close = t.trace_p.get(k0).copied().flatten();
    let trace_p_max = t.trace_p.iter().flatten().copied().reduce(f64::max);
    let finished = result.termination.is_finished();
    let theta_final: Vec<f64> = t
        .estimates
        .iter()
        .filter_map(|c| c.last().copied())
        .collect();
    let model_final =
        case.and_then(|c| check(&theta_final, c.na, c.nb, c.config.incremental(), c.rho));
    Outcome {
        seed,
        termination: result.termination.to_string(),
        finished,
        metrics,
        peak_since_close: peak,
        max_input_since_close: umax,
        ise_since_close: ise,
        trace_p_close,
        trace_p_max,
        burst: !finished || at_limit || peak > burst_threshold(scale),
        model_final,
    }
}

/// The figures of a trace from the loop's closing on (samples at
/// `t ≥ close`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct SinceClose {
    /// `max |y − w|`.
    peak: f64,
    /// The largest input.
    umax: f64,
    /// Whether the command reached an end of the excitation range.
    at_limit: bool,
    /// `∫ (y − w)² dt` by the trapezoidal rule.
    ise: f64,
}

fn since_close(t: &Trace, close: f64) -> SinceClose {
    let k0 = t.time.partition_point(|&x| x < close - 1e-9);
    let (lo, hi) = EXCITATION_VOLTAGE_RANGE;
    let mut f = SinceClose {
        peak: 0.0,
        umax: f64::NEG_INFINITY,
        at_limit: false,
        ise: 0.0,
    };
    for k in k0..t.len() {
        let e = t.output[k] - t.reference[k];
        f.peak = f.peak.max(e.abs());
        f.umax = f.umax.max(t.input[k]);
        f.at_limit |= t.command[k] <= lo || t.command[k] >= hi;
        if k > k0 {
            let e0 = t.output[k - 1] - t.reference[k - 1];
            f.ise += 0.5 * (e * e + e0 * e0) * (t.time[k] - t.time[k - 1]);
        }
    }
    f
}

/// The identifications of a set of cases, keyed by `(ident_key, seed)`.
pub type Identifications = HashMap<(String, u64), Identification>;

/// The traces kept from the main runs, keyed by [`Case::key`], in seed order.
pub type CaseTraces = HashMap<String, Vec<Trace>>;

/// Runs every case over every seed of the plan; `scale` gives each case's
/// open-loop scale; `tick` is called after each job. The traces of the cases
/// `keep` selects are returned too (the figures draw them: no rerun).
///
/// # Errors
///
/// If an identification or a run cannot be set up (a failure during a run is
/// an outcome, not an error).
pub fn run_cases(
    plan: &Plan,
    cases: &[Case],
    scale: &(dyn Fn(&Case) -> Scale + Sync),
    ids: &mut Identifications,
    stats: &RunStats,
    keep: &(dyn Fn(&Case) -> bool + Sync),
    tick: &(dyn Fn() + Sync),
) -> Result<(Vec<CaseRuns>, CaseTraces)> {
    // The missing identifications, one job per key and seed.
    let mut jobs: Vec<(Case, u64)> = Vec::new();
    for case in cases {
        for &seed in &plan.seeds {
            let key = (case.ident_key(), seed);
            if !ids.contains_key(&key) && !jobs.iter().any(|(c, s)| (c.ident_key(), *s) == key) {
                jobs.push((*case, seed));
            }
        }
    }
    let fitted = par_map(&jobs, |(case, seed)| identify(plan, case, *seed), &|| {});
    for ((case, seed), id) in jobs.iter().zip(fitted) {
        ids.insert((case.ident_key(), *seed), id?);
    }
    let ids: &Identifications = ids;
    // The closed-loop runs.
    let runs: Vec<(usize, u64)> = (0..cases.len())
        .flat_map(|i| plan.seeds.iter().map(move |&s| (i, s)))
        .collect();
    let results = par_map(
        &runs,
        |&(i, seed)| -> Result<(Outcome, Option<Trace>)> {
            let case = &cases[i];
            let id = &ids[&(case.ident_key(), seed)];
            let result = stats.time(|| run_one(plan, case, seed, id))?;
            let o = outcome(plan, Some(case), seed, &result, scale(case));
            Ok((o, keep(case).then_some(result.trace)))
        },
        tick,
    );
    let mut out: Vec<CaseRuns> = cases
        .iter()
        .map(|c| CaseRuns {
            case: *c,
            outcomes: Vec::with_capacity(plan.seeds.len()),
            models_initial: plan
                .seeds
                .iter()
                .map(|&s| {
                    let id = &ids[&(c.ident_key(), s)];
                    check(&id.theta, c.na, c.nb, c.config.incremental(), c.rho)
                })
                .collect(),
        })
        .collect();
    let mut traces = CaseTraces::new();
    for ((i, _), r) in runs.iter().zip(results) {
        let (o, trace) = r?;
        out[*i].outcomes.push(o);
        if let Some(t) = trace {
            traces.entry(cases[*i].key()).or_default().push(t);
        }
    }
    Ok((out, traces))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A trace at 400 V around `w = 400` with sample time 0.01 s: error
    /// `e(t)`, command `u(t)` (input = command).
    fn trace(n: usize, e: impl Fn(f64) -> f64, u: impl Fn(f64) -> f64) -> Trace {
        let mut t = Trace::default();
        t.time = (0..n).map(|k| k as f64 * 0.01).collect();
        t.reference = vec![400.0; n];
        t.output = t.time.iter().map(|&x| 400.0 + e(x)).collect();
        t.command = t.time.iter().map(|&x| u(x)).collect();
        t.input = t.command.clone();
        t
    }

    /// `exec::outcome`'s figures against values computed by hand: a 1 V
    /// error pulse on samples 200–249 after the loop closes at 0.5 s has
    /// the trapezoidal ISE `0.01·(0.5 + 49 + 0.5) = 0.5` V²s and peak 1 V; a
    /// 50 V error and a command at the range's end before the closing count
    /// for nothing; the burst threshold is `max(2·|peak|, 2 V)` (the 2 V
    /// floor: an open-loop peak of 0.3 V gives 2 V, not 0.6 V); a command
    /// at either end after the closing is "at the limit".
    #[test]
    fn the_figures_since_the_closing_are_the_hand_computed_ones() {
        let (lo, hi) = EXCITATION_VOLTAGE_RANGE;
        let pulse = |x: f64| {
            if x < 0.5 - 1e-9 {
                50.0
            } else if (200..250).contains(&((x / 0.01).round() as usize)) {
                1.0
            } else {
                0.0
            }
        };
        let t = trace(401, pulse, |x| if x < 0.4 { hi } else { 462.0 });
        let f = since_close(&t, 0.5);
        assert!((f.ise - 0.5).abs() < 1e-12, "ISE {}", f.ise);
        assert_eq!((f.peak, f.umax, f.at_limit), (1.0, 462.0, false));
        let scale = |peak| Scale { steady: 0.2, peak };
        assert_eq!(burst_threshold(scale(0.3)), 2.0);
        assert_eq!(burst_threshold(scale(-1.5)), 3.0);
        for (at, end) in [(1.0, hi), (3.9, lo)] {
            let t = trace(
                401,
                pulse,
                |x| if (x - at).abs() < 1e-9 { end } else { 462.0 },
            );
            let f = since_close(&t, 0.5);
            assert!(f.at_limit, "a command of {end} at {at} s");
        }
    }
}
