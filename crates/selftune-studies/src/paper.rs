//! The paper study (`selftune paper`): reruns the seed's study cases over
//! many noise seeds.
//!
//! One command runs (1) the open-loop validation of the seed's figures 3–5,
//! (2) Table I's five (λ, ρ) pairs in two configurations — *closest to the
//! seed* and *recommended* — over many noise seeds in parallel, (3) their
//! metrics as medians and spreads beside the seed's own figures, and (4) the
//! studies beyond the seed (ρ against ρ_crit, model order 4 against 5, a PI
//! baseline at two operating points, harder disturbances, the seed
//! sensitivity of the fine ρ ranking). It writes `report.md`, `table1.csv`,
//! plots (PNG + SVG), CSV traces and the scenario file of every case into
//! the output folder, and prints Table I.
//!
//! The job is planned, executed, then rendered: `Job` holds the plan and the
//! studies (each a `study::Study`: a name and its cases); the execution
//! returns the runs keyed by study and case (`study::Runs`); the report
//! reads them by key and by typed metric (`table::Metric`), never by
//! position. Every number in the report comes from the runs of that
//! invocation; runs are deterministic (each seeds its own generators; results
//! come back in job order whatever the thread count).

mod adaptation;
mod baseline;
mod exec;
pub(crate) mod feedforward;
mod figures;
mod gpc_study;
mod model;
mod open_loop;
mod pi_compare;
mod report;
#[cfg(test)]
mod scenario_tests;
pub mod setup;
mod study;
mod table;
mod verdict;

use std::path::Path;
use std::time::Instant;

use crate::{Progress, Result, StudyError};

use exec::{run_cases, CaseTraces, Identifications, Scale};
use setup::{Case, Disturbance, Operating, Plan, TABLE_I};
use study::{Runs, Study, StudyId};

/// What the paper job runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Options {
    /// A reduced job for tests: short runs (not the seed's time line).
    pub quick: bool,
    /// Noise seeds per case (1, 2, …, `seeds`).
    pub seeds: usize,
}

/// What the command line prints after a job: Table I and the job's figures.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Table I for a terminal (fixed-width columns).
    pub table: String,
    /// The closed-loop runs timed.
    pub closed_loop_runs: usize,
    /// Their mean wall-clock time, s.
    pub mean_run_seconds: f64,
    /// The identification pre-runs.
    pub identification_runs: usize,
    /// The job's wall-clock time, s.
    pub elapsed: f64,
    /// The closed-loop runs that ended early (listed in `report.md`).
    pub ended_early: usize,
    /// All closed-loop runs (adaptive, relay-tuned PI and hand PI).
    pub runs: usize,
}

/// All results of a job, handed to the report.
pub(crate) struct Results {
    plan: Plan,
    validation: Vec<open_loop::Response>,
    scales: Vec<open_loop::Response>,
    far: Operating,
    runs: Runs,
    pi: baseline::PiTuning,
    tuned: &'static crate::relay_pi::TunedPi,
    pi_runs: Vec<(Disturbance, Operating, Vec<exec::Outcome>)>,
    hand_runs: Vec<(Disturbance, Operating, Vec<exec::Outcome>)>,
    gpc: gpc_study::GpcRuns,
    feedforward: feedforward::FfRuns,
    figures: Vec<(Case, u64, u64, figures::CaseFigures)>,
    open_loop_figures: Vec<(Disturbance, String)>,
    adaptation: adaptation::measure::Results,
    closed_loop_runs: usize,
    mean_run_seconds: f64,
    identification_runs: usize,
    elapsed: f64,
}

fn scale_of(scales: &[open_loop::Response], d: Disturbance, op: Operating) -> Scale {
    scales
        .iter()
        .find(|r| r.disturbance == d && r.operating == op)
        .map_or(
            Scale {
                steady: f64::NAN,
                peak: f64::NAN,
            },
            |r| r.scale(),
        )
}

/// What the job runs: the seeds and time line, the adaptive studies, the PI
/// cases and the open-loop scales they are measured against.
struct Job {
    plan: Plan,
    studies: Vec<Study>,
    /// The adaptive cases, each once, in study order.
    cases: Vec<Case>,
    /// The PI baseline's (disturbance, operating point) runs.
    pi_cases: Vec<(Disturbance, Operating)>,
    /// The open-loop scales measured (report order).
    scales: Vec<(Disturbance, Operating)>,
}

impl Job {
    /// Plans the job with the far operating point `far`.
    ///
    /// # Errors
    ///
    /// If a case or a PI run has no open-loop scale in the plan.
    fn new(plan: Plan, far: Operating) -> Result<Self> {
        let nominal = Operating::Nominal;
        let scales = vec![
            (Disturbance::TorqueStep, nominal),
            (Disturbance::ResistanceUp, nominal),
            (Disturbance::ResistanceDown, nominal),
            (Disturbance::TorqueRamp, nominal),
            (Disturbance::TorqueStep, far),
        ];
        let pi_cases = vec![
            (Disturbance::TorqueStep, nominal),
            (Disturbance::TorqueStep, far),
            (Disturbance::ResistanceUp, nominal),
            (Disturbance::ResistanceDown, nominal),
            (Disturbance::TorqueRamp, nominal),
        ];
        let studies = study::all(far);
        let cases = study::distinct_cases(&studies);
        for c in &cases {
            if !scales.contains(&(c.disturbance, c.operating)) {
                return Err(StudyError::plan(format!(
                    "no open-loop scale for the case {}",
                    c.key()
                )));
            }
        }
        if let Some((d, op)) = pi_cases.iter().find(|x| !scales.contains(x)) {
            return Err(StudyError::plan(format!(
                "no open-loop scale for the PI run {} {}",
                d.key(),
                op.key()
            )));
        }
        Ok(Self {
            plan,
            studies,
            cases,
            pi_cases,
            scales,
        })
    }

    /// The number of closed-loop runs (the PI cases twice: the relay-tuned
    /// and the hand gains).
    fn closed_loop_runs(&self) -> usize {
        (self.cases.len() + 2 * self.pi_cases.len()) * self.plan.seeds.len()
    }
}

/// The adaptive runs and the PI baseline of a job.
struct Executed {
    runs: Runs,
    /// The traces of the figure cases (Table I), from the main runs.
    traces: CaseTraces,
    ids: Identifications,
    pi: baseline::PiTuning,
    tuned: &'static crate::relay_pi::TunedPi,
    pi_runs: Vec<(Disturbance, Operating, Vec<exec::Outcome>)>,
    hand_runs: Vec<(Disturbance, Operating, Vec<exec::Outcome>)>,
}

/// Writes the scenario file (seed 1) of every adaptive case.
fn write_scenarios(job: &Job, out: &Path) -> Result<()> {
    for c in &job.cases {
        let path = out.join("scenarios").join(format!("{}.toml", c.key()));
        crate::write_text(&path, &c.scenario_file(&job.plan, 1))?;
    }
    Ok(())
}

/// Runs every adaptive case and the PI baseline over the plan's seeds.
fn execute(
    job: &Job,
    validation: &[open_loop::Response],
    scales: &[open_loop::Response],
    stats: &exec::RunStats,
    bar: &dyn Progress,
) -> Result<Executed> {
    let plan = &job.plan;
    let tick = || bar.tick();
    let scale = |c: &Case| scale_of(scales, c.disturbance, c.operating);
    let mut ids = Identifications::new();
    // The figures draw every seed of each Table I case: keep those traces.
    let figure_cases: Vec<String> = job
        .studies
        .iter()
        .filter(|s| s.id == StudyId::TableI)
        .flat_map(|s| s.cases.iter().map(Case::key))
        .collect();
    let keep = |c: &Case| figure_cases.contains(&c.key());
    let (all, traces) = run_cases(plan, &job.cases, &scale, &mut ids, stats, &keep, &tick)?;
    let runs = Runs::collect(&job.studies, all)?;

    let excitation_rms = validation
        .iter()
        .find(|r| r.disturbance == Disturbance::ExcitationStep && r.sensor == "moving-rms")
        .ok_or_else(|| StudyError::plan("no excitation step response"))?;
    let pi = baseline::tune(plan, excitation_rms)?;
    let tuned = crate::relay_pi::tuned()?;
    let (mut pi_runs, mut hand_runs) = (Vec::new(), Vec::new());
    for &(d, op) in &job.pi_cases {
        let sc = scale_of(scales, d, op);
        let o = baseline::run(plan, tuned.gains, d, op, sc, stats)?;
        let h = baseline::run(plan, crate::relay_pi::HAND, d, op, sc, stats)?;
        for _ in 0..2 * plan.seeds.len() {
            bar.tick();
        }
        pi_runs.push((d, op, o));
        hand_runs.push((d, op, h));
    }
    Ok(Executed {
        runs,
        traces,
        ids,
        pi,
        tuned,
        pi_runs,
        hand_runs,
    })
}

/// The Table I pair of a case's λ and ρ (`""` if none).
fn pair_name(case: &Case) -> &'static str {
    TABLE_I
        .iter()
        .find(|p| p.lambda == case.lambda && p.rho == case.rho)
        .map_or("", |p| p.case)
}

/// The figures of the typical and the worst seed of every Table I case, from
/// the traces of its main runs (`traces`, in seed order).
fn case_figures(
    plan: &Plan,
    out: &Path,
    runs: &Runs,
    traces: &CaseTraces,
) -> Result<Vec<(Case, u64, u64, figures::CaseFigures)>> {
    let jobs: Vec<(Case, u64, u64)> = runs
        .study(StudyId::TableI)
        .iter()
        .map(|r| {
            let (t, w) = r.typical_and_worst();
            (r.case, t, w)
        })
        .collect();
    let rendered = selftune_sim::sweep::par_map(
        &jobs,
        |(case, t, w)| -> Result<figures::CaseFigures> {
            // Every seed's trace: the figures show their quartiles.
            let all = traces
                .get(&case.key())
                .filter(|a| a.len() == plan.seeds.len())
                .ok_or_else(|| {
                    StudyError::plan(format!("no traces of every seed of {}", case.key()))
                })?;
            let of = |seed: u64| {
                let i = plan.seeds.iter().position(|&s| s == seed);
                i.map(|i| &all[i]).ok_or_else(|| {
                    StudyError::plan(format!("seed {seed} is not among the plan's seeds"))
                })
            };
            let (rt, rw) = (of(*t)?, of(*w)?);
            let traces: Vec<&selftune_sim::Trace> = all.iter().collect();
            let pair = pair_name(case);
            let title = format!(
                "{} case {pair} (λ = {}, ρ = {})",
                case.config.label(),
                case.lambda,
                case.rho
            );
            let stem = format!("{}_case{pair}", case.config.key());
            let events = figures::Events {
                close: plan.close,
                step: plan.step,
            };
            figures::case(out, &stem, &title, events, &traces, (*t, rt), (*w, rw))
        },
        &|| {},
    );
    jobs.iter()
        .zip(rendered)
        .map(|((case, t, w), f)| Ok((*case, *t, *w, f?)))
        .collect()
}

/// The section "Does it tune itself?": its runs, plots and `adaptation.csv`.
fn adaptation_study(
    plan: &Plan,
    out: &Path,
    scales: &[open_loop::Response],
    done: &Executed,
    stats: &exec::RunStats,
) -> Result<adaptation::measure::Results> {
    let torque = scale_of(scales, Disturbance::TorqueStep, Operating::Nominal);
    let base = adaptation::base_case();
    let table = done
        .runs
        .table(base.config, pair_name(&base))
        .ok_or_else(|| StudyError::plan(format!("no Table I runs of {}", base.key())))?;
    let mut a = adaptation::measure::run(
        plan,
        &done.ids,
        &done.traces,
        &table.outcomes,
        done.tuned.gains,
        torque,
        stats,
    )?;
    a.plots = adaptation::plots::plots(out, &a, plan)?;
    adaptation::render::write_csv(&out.join("adaptation.csv"), &a, plan)?;
    Ok(a)
}

/// Figures 3–5 and the open-loop traces.
fn open_loop_figures(
    out: &Path,
    step: f64,
    validation: &[open_loop::Response],
) -> Result<Vec<(Disturbance, String)>> {
    let mut list = Vec::new();
    for (d, stem, title) in [
        (
            Disturbance::TorqueStep,
            "fig3_torque",
            "Open loop: mechanical torque +10 % (seed fig. 3)",
        ),
        (
            Disturbance::ResistanceUp,
            "fig4_resistance",
            "Open loop: consumer resistance +10 % (seed fig. 4)",
        ),
        (
            Disturbance::ExcitationStep,
            "fig5_excitation",
            "Open loop: excitation voltage +10 % (seed fig. 5)",
        ),
    ] {
        let rs: Vec<&open_loop::Response> =
            validation.iter().filter(|r| r.disturbance == d).collect();
        list.push((d, figures::open_loop(out, stem, title, step, &rs)?));
        for r in &rs {
            crate::write_trace(
                &out.join("traces")
                    .join(format!("open_loop_{}_{}.csv", d.key(), r.sensor)),
                &r.trace,
            )?;
        }
    }
    Ok(list)
}

/// Runs the paper job and writes its files under `out` (an existing folder,
/// empty or to be overwritten): `report.md`, `table1.csv`, `adaptation.csv`,
/// `plots/`, `traces/` and `scenarios/`.
///
/// Every number in the report comes from the runs of this invocation; the
/// files do not depend on the number of threads. A run that bursts, diverges
/// or ends early is a result of the study, listed in the report (and counted
/// in [`Summary::ended_early`]).
///
/// # Errors
///
/// [`StudyError::Options`] if `seeds` is 0 or the job is too large;
/// [`StudyError::CreateDir`], [`StudyError::Write`], [`StudyError::Csv`],
/// [`StudyError::Trace`] or [`StudyError::Plot`] if a file cannot be written;
/// [`StudyError::Scenario`], [`StudyError::Run`] or [`StudyError::Design`] if
/// a run cannot be set up.
pub fn run(options: &Options, out: &Path, progress: &dyn Progress) -> Result<Summary> {
    if options.seeds == 0 {
        return Err(StudyError::Options(
            "the paper job needs at least one seed".into(),
        ));
    }
    let start = Instant::now();
    for sub in ["", "plots", "traces", "scenarios"] {
        crate::ensure_dir(&out.join(sub))?;
    }
    // Plan: the open-loop runs first (the far point and the scales come from them).
    let plan = Plan::new(options.quick, options.seeds);
    let validation = open_loop::validation(&plan)?;
    let far = open_loop::far_point()?;
    let job = Job::new(plan, far)?;
    selftune_sim::budget::check_size(
        "the paper's runs (cases × seeds)",
        job.closed_loop_runs() as f64,
    )
    .map_err(|e| StudyError::Options(format!("{e}; use fewer --seeds")))?;
    let scales = open_loop::scales(&job.plan, &job.scales)?;
    write_scenarios(&job, out)?;

    // Execute.
    progress.start("paper", job.closed_loop_runs());
    let stats = exec::RunStats::default();
    let done = execute(&job, &validation, &scales, &stats, progress)?;
    progress.finish();
    let figures = case_figures(&job.plan, out, &done.runs, &done.traces)?;
    let adaptation = adaptation_study(&job.plan, out, &scales, &done, &stats)?;
    let gpc_scale = |d: Disturbance| scale_of(&scales, d, Operating::Nominal);
    let gpc = gpc_study::run(&job.plan, &done.pi, &done.ids, &gpc_scale, &stats, out)?;
    let feedforward = feedforward::run(&job.plan, &stats)?;
    drop(done.traces);
    let open_loop_figures = open_loop_figures(out, job.plan.step, &validation)?;

    // Render.
    table::write_csv(&out.join("table1.csv"), done.runs.study(StudyId::TableI))?;
    let results = Results {
        plan: job.plan,
        validation,
        scales,
        far,
        runs: done.runs,
        pi: done.pi,
        tuned: done.tuned,
        pi_runs: done.pi_runs,
        hand_runs: done.hand_runs,
        gpc,
        feedforward,
        figures,
        open_loop_figures,
        adaptation,
        closed_loop_runs: stats.runs(),
        mean_run_seconds: stats.mean_seconds(),
        identification_runs: done.ids.len(),
        elapsed: start.elapsed().as_secs_f64(),
    };
    crate::write_text(&out.join("report.md"), &report::render(&results))?;
    let adaptive = results.runs.iter().flat_map(|(_, g)| g.iter());
    let outcomes = adaptive
        .flat_map(|x| x.outcomes.iter())
        .chain(results.pi_runs.iter().flat_map(|(_, _, o)| o.iter()))
        .chain(results.hand_runs.iter().flat_map(|(_, _, o)| o.iter()));
    let (ended_early, runs) =
        outcomes.fold((0, 0), |(e, t), o| (e + usize::from(!o.finished), t + 1));
    Ok(Summary {
        table: table::terminal(results.runs.study(StudyId::TableI)),
        closed_loop_runs: results.closed_loop_runs,
        mean_run_seconds: results.mean_run_seconds,
        identification_runs: results.identification_runs,
        elapsed: results.elapsed,
        ended_early,
        runs,
    })
}
