//! Running the study and what each run measures (prediction errors, windows, the interval measures).

use super::scenarios::*;
use super::*;

/// The one-step prediction errors `ε_k = Δy_k − φ_kᵀ θ̂_{k−1}` of the
/// incremental ARX(`na`, `nb`, 1) model whose estimates the trace records,
/// with `φ_k = [−Δy_{k−1} … −Δy_{k−na}, Δu_{k−1} … Δu_{k−nb}]` on the
/// measurement and the applied input (the regulator's regressor; an operating
/// point cancels in the differences). NaN where the regressor or θ̂ is missing.
pub fn prediction_errors(t: &Trace, na: usize, nb: usize) -> Vec<f64> {
    let n = t.len();
    let mut e = vec![f64::NAN; n];
    if t.estimates.len() < na + nb {
        return e;
    }
    let dy = |k: usize| t.measurement[k] - t.measurement[k - 1];
    let du = |k: usize| t.input[k] - t.input[k - 1];
    for (k, ek) in e.iter_mut().enumerate().skip(na.max(nb) + 1) {
        let mut pred = 0.0;
        for i in 1..=na {
            pred -= t.estimates[i - 1][k - 1] * dy(k - i);
        }
        for j in 0..nb {
            pred += t.estimates[na + j][k - 1] * du(k - 1 - j);
        }
        *ek = dy(k) - pred;
    }
    e
}

/// The trailing mean of `e²` over `w` samples (NaN until `w` finite values
/// are in the window, or where one is missing).
pub fn windowed_mean_square(e: &[f64], w: usize) -> Vec<f64> {
    let w = w.max(1);
    let mut out = vec![f64::NAN; e.len()];
    for (k, o) in out.iter_mut().enumerate().skip(w - 1) {
        let window = &e[k + 1 - w..=k];
        if window.iter().all(|v| v.is_finite()) {
            *o = window.iter().map(|v| v * v).sum::<f64>() / w as f64;
        }
    }
    out
}

/// The first time in `[from, to)` at which `ms` is within `tolerance` of
/// `reference` (`ms ≤ (1 + tolerance)·reference`), if any.
pub fn time_within(
    time: &[f64],
    ms: &[f64],
    reference: f64,
    tolerance: f64,
    from: f64,
    to: f64,
) -> Option<f64> {
    time.iter()
        .zip(ms)
        .find(|&(&t, &m)| t >= from - 1e-9 && t < to - 1e-9 && m <= (1.0 + tolerance) * reference)
        .map(|(&t, _)| t)
}

/// The mean of the finite `e²` over `[from, to)`.
pub(super) fn mean_square(time: &[f64], e: &[f64], from: f64, to: f64) -> f64 {
    let (s, n) = time
        .iter()
        .zip(e)
        .filter(|&(&t, v)| t >= from - 1e-9 && t < to - 1e-9 && v.is_finite())
        .fold((0.0, 0usize), |(s, n), (_, v)| (s + v * v, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        s / n as f64
    }
}

/// `∫ f(y − w) dt` over `[from, to)` by the trapezoid rule.
pub(super) fn integral(t: &Trace, from: f64, to: f64, f: impl Fn(f64) -> f64) -> f64 {
    let mut sum = 0.0;
    for k in 1..t.len() {
        if t.time[k - 1] >= from - 1e-9 && t.time[k] <= to + 1e-9 {
            let a = f(t.output[k - 1] - t.reference[k - 1]);
            let b = f(t.output[k] - t.reference[k]);
            sum += 0.5 * (a + b) * (t.time[k] - t.time[k - 1]);
        }
    }
    sum
}

/// The figures of one run of a study.
#[derive(Debug, Clone)]
pub struct Measured {
    /// The noise seed.
    pub seed: u64,
    /// The job's figures of the run (burst, peak, settling, ISE from the
    /// torque step at the plan's step time).
    pub outcome: Outcome,
    /// `∫(y − w)² dt` from the loop's closing to the torque step (V²·s).
    pub ise_before_step: f64,
    /// `∫|y − w| dt` per interval of the drift plan (V·s; the drift study).
    pub iae: Vec<f64>,
    /// The mean-square one-step prediction error from the loop's closing to
    /// the torque step (self-tuning runs).
    pub pe_before_step: Option<f64>,
    /// The windowed mean-square one-step prediction error (self-tuning runs).
    pub pe_windowed: Option<Vec<f64>>,
    /// The time axis (s).
    pub time: Vec<f64>,
    /// The terminal voltage (V).
    pub output: Vec<f64>,
}

/// The measures of a run's trace `t`, whose job figures are `outcome`.
pub(super) fn measure(
    plan: &Plan,
    study: Study,
    arm: Arm,
    t: &Trace,
    outcome: Outcome,
) -> Measured {
    let case = base_case();
    let iae = if study == Study::Drift {
        let d = DriftPlan::of(plan);
        (0..d.intervals())
            .map(|i| {
                let a = i as f64 * d.interval;
                integral(t, a, a + d.interval, f64::abs)
            })
            .collect()
    } else {
        Vec::new()
    };
    let (pe_before_step, pe_windowed) = if arm == Arm::Pi {
        (None, None)
    } else {
        let e = prediction_errors(t, case.na, case.nb);
        let w = (PE_WINDOW / Config::Recommended.sample_time()).round() as usize;
        (
            Some(mean_square(&t.time, &e, plan.close, plan.step)),
            Some(windowed_mean_square(&e, w)),
        )
    };
    Measured {
        seed: outcome.seed,
        outcome,
        ise_before_step: integral(t, plan.close, plan.step, |e| e * e),
        iae,
        pe_before_step,
        pe_windowed,
        time: t.time.clone(),
        output: t.output.clone(),
    }
}

/// The runs of one controller in one study, in seed order.
#[derive(Debug, Clone)]
pub struct ArmRuns {
    /// The controller.
    pub arm: Arm,
    /// One per seed.
    pub runs: Vec<Measured>,
}

/// Everything the section reports.
#[derive(Debug, Clone)]
pub struct Results {
    /// Each study's runs per controller.
    pub studies: Vec<(Study, Vec<ArmRuns>)>,
    /// The drift's time line.
    pub drift: DriftPlan,
    /// The plots (relative paths), per study.
    pub plots: Vec<(Study, String)>,
}

impl Results {
    /// The runs of a study's controller (empty if none).
    pub fn runs(&self, study: Study, arm: Arm) -> &[Measured] {
        self.studies
            .iter()
            .filter(|(s, _)| *s == study)
            .flat_map(|(_, a)| a.iter())
            .find(|a| a.arm == arm)
            .map_or(&[], |a| a.runs.as_slice())
    }
}

/// How a study's run is set up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Start {
    /// No prior (cold start, PI).
    None,
    /// The job's identification of the nominal machine.
    Nominal,
    /// The identification on the wrong machine.
    Wrong,
}

/// Runs the section's studies. The adaptive nominal runs are Table I's
/// (their traces, `table_traces`, and figures, `table_outcomes`, come from
/// the main runs); the PI runs once
/// for the three studies that share Table I's torque step.
///
/// # Errors
///
/// If a scenario cannot be set up or a trace is missing (a failure during a
/// run is a result, not an error).
pub fn run(
    plan: &Plan,
    ids: &Identifications,
    table_traces: &CaseTraces,
    table_outcomes: &[Outcome],
    pi: PiGains,
    scale: Scale,
    stats: &RunStats,
) -> Result<Results> {
    let case = base_case();
    let wrong = wrong_identifications(plan)?;
    let jobs = jobs(plan);
    let done = par_map(
        &jobs,
        |&(study, arm, seed, start)| -> Result<Measured> {
            let s = match arm {
                Arm::Pi => scenarios::pi(plan, study, pi, seed),
                _ => scenarios::regulator(plan, study, arm, seed)?,
            };
            let i = plan.seeds.iter().position(|&x| x == seed).unwrap_or(0);
            let id = match start {
                Start::None => None,
                Start::Nominal => Some(ids.get(&(case.ident_key(), seed)).ok_or_else(|| {
                    StudyError::plan(format!("no identification of seed {seed}"))
                })?),
                Start::Wrong => Some(&wrong[i]),
            };
            let err = |e: selftune_sim::scenario::ScenarioError| {
                StudyError::scenario(format!("{} {} (seed {seed})", study.key(), arm.key()), e)
            };
            let sim = s.simulation(id).map_err(err)?;
            let r = stats.time(|| sim.run()).map_err(|e| {
                StudyError::run(format!("{} {} (seed {seed})", study.key(), arm.key()), e)
            })?;
            let o = outcome(plan, None, seed, &r, scale);
            Ok(measure(plan, study, arm, &r.trace, o))
        },
        &|| {},
    );
    let mut by: BTreeMap<(Study, Arm), Vec<Measured>> = BTreeMap::new();
    for ((study, arm, _, _), m) in jobs.iter().zip(done) {
        by.entry((*study, *arm)).or_default().push(m?);
    }
    by.insert(
        (Study::Nominal, Arm::Adaptive),
        nominal_runs(plan, &case, table_traces, table_outcomes)?,
    );
    // The PI of the studies that share Table I's torque step is the nominal one.
    let pi_nominal = by
        .get(&(Study::Nominal, Arm::Pi))
        .cloned()
        .unwrap_or_default();
    by.insert((Study::ColdStart, Arm::Pi), pi_nominal.clone());
    by.insert((Study::WrongPrior, Arm::Pi), pi_nominal);
    let studies = Study::ALL
        .iter()
        .map(|&s| {
            let arms = Arm::ALL
                .iter()
                .map(|&arm| ArmRuns {
                    arm,
                    runs: by.remove(&(s, arm)).unwrap_or_default(),
                })
                .collect();
            (s, arms)
        })
        .collect();
    Ok(Results {
        studies,
        drift: DriftPlan::of(plan),
        plots: Vec::new(),
    })
}

/// The wrong machine's identifications, one per seed.
fn wrong_identifications(plan: &Plan) -> Result<Vec<Identification>> {
    par_map(
        &plan.seeds,
        |&seed| -> Result<Identification> {
            let s = wrong_machine_scenario(plan, seed)?;
            let mut id = s
                .identify()
                .map_err(|e| {
                    StudyError::run(format!("wrong-prior identification (seed {seed})"), e)
                })?
                .ok_or_else(|| StudyError::plan("wrong-prior scenario: no identification"))?;
            id.trace = Trace::default();
            Ok(id)
        },
        &|| {},
    )
    .into_iter()
    .collect::<Result<Vec<_>>>()
}

/// The runs to make: (study, controller, seed, starting model); the nominal
/// adaptive loop is Table I's (not rerun), and the PI runs once for the
/// studies that share Table I's torque step.
fn jobs(plan: &Plan) -> Vec<(Study, Arm, u64, Start)> {
    let mut jobs: Vec<(Study, Arm, u64, Start)> = Vec::new();
    for study in Study::ALL {
        for arm in Arm::ALL {
            let start = match (study, arm) {
                (_, Arm::Pi) if study != Study::Drift && study != Study::Nominal => continue,
                (Study::Nominal, Arm::Adaptive) => continue,
                (_, Arm::Pi) | (Study::ColdStart, _) => Start::None,
                (Study::WrongPrior, _) => Start::Wrong,
                _ => Start::Nominal,
            };
            jobs.extend(plan.seeds.iter().map(|&s| (study, arm, s, start)));
        }
    }
    jobs
}

/// The adaptive nominal loop: Table I's case (its traces and figures, no rerun).
fn nominal_runs(
    plan: &Plan,
    case: &Case,
    table_traces: &CaseTraces,
    table_outcomes: &[Outcome],
) -> Result<Vec<Measured>> {
    let traces = table_traces
        .get(&case.key())
        .filter(|t| t.len() == plan.seeds.len())
        .ok_or_else(|| StudyError::plan(format!("no traces of every seed of {}", case.key())))?;
    if table_outcomes.len() != traces.len() {
        return Err(StudyError::Plan(format!(
            "Table I's {} has {} outcomes for {} traces",
            case.key(),
            table_outcomes.len(),
            traces.len()
        )));
    }
    Ok(traces
        .iter()
        .zip(table_outcomes)
        .map(|(t, o)| measure(plan, Study::Nominal, Arm::Adaptive, t, o.clone()))
        .collect())
}
