//! `selftune paper`: reproduces the seed's study cases, honestly.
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
//! Every number in the report comes from the runs of that invocation; runs
//! are deterministic (each seeds its own generators; results come back in
//! job order whatever the thread count).

mod baseline;
mod exec;
mod figures;
mod model;
mod open_loop;
mod report;
mod setup;
mod table;

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{anyhow, Result};
use indicatif::{ProgressBar, ProgressStyle};

use exec::{run_cases, CaseRuns, Identifications, Scale};
use setup::{Case, Config, Disturbance, Operating, Plan, TABLE_I};

/// Arguments of `selftune paper`.
#[derive(Debug, Clone, clap::Args)]
pub struct PaperArgs {
    /// Output folder for report.md, table1.csv, plots, traces and scenarios.
    #[arg(long, default_value = "paper-out")]
    pub out: PathBuf,
    /// Noise seeds per case (default 20; 2 with --quick).
    #[arg(long)]
    pub seeds: Option<usize>,
    /// A reduced job for tests: 2 seeds and short runs (not the seed's time line).
    #[arg(long)]
    pub quick: bool,
}

/// All results of a job, handed to the report.
pub(crate) struct Results {
    plan: Plan,
    validation: Vec<open_loop::Response>,
    scales: Vec<open_loop::Response>,
    far: Operating,
    table: Vec<CaseRuns>,
    sensitivity: Vec<CaseRuns>,
    order4: Vec<CaseRuns>,
    far_runs: Vec<CaseRuns>,
    harder: Vec<CaseRuns>,
    pi: baseline::PiTuning,
    pi_runs: Vec<(Disturbance, Operating, Vec<exec::Outcome>)>,
    figures: Vec<(Case, u64, u64, figures::CaseFigures)>,
    open_loop_figures: Vec<(Disturbance, String)>,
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

/// Runs the paper job.
///
/// # Errors
///
/// If the output folder cannot be written, a run cannot be set up, or a
/// plot fails. A run that bursts or diverges is a result, not an error.
pub fn run(args: &PaperArgs) -> Result<()> {
    let start = Instant::now();
    let seeds = args.seeds.unwrap_or(if args.quick { 2 } else { 20 });
    if seeds == 0 {
        return Err(anyhow!("--seeds must be at least 1"));
    }
    let plan = Plan::new(args.quick, seeds);
    let out = &args.out;
    for sub in ["", "plots", "traces", "scenarios"] {
        crate::output::ensure_dir(&out.join(sub))?;
    }

    // (1) open loop, and the scale of every disturbance.
    let validation = open_loop::validation(&plan)?;
    let far = open_loop::far_point()?;
    let nominal = Operating::Nominal;
    let needed = [
        (Disturbance::TorqueStep, nominal),
        (Disturbance::ResistanceUp, nominal),
        (Disturbance::ResistanceDown, nominal),
        (Disturbance::TorqueRamp, nominal),
        (Disturbance::TorqueStep, far),
    ];
    let scales = open_loop::scales(&plan, &needed)?;

    // (2) Table I and (4) the cases beyond it.
    let table_cases: Vec<Case> = Config::ALL
        .iter()
        .flat_map(|&c| TABLE_I.iter().map(move |p| Case::table1(c, p)))
        .collect();
    let best = &TABLE_I[2];
    let sensitivity_cases: Vec<Case> = [0.0720, 0.0730, 0.0750]
        .iter()
        .map(|&rho| Case {
            lambda: 0.990,
            rho,
            ..Case::table1(Config::Closest, best)
        })
        .collect();
    let order4_cases: Vec<Case> = Config::ALL
        .iter()
        .flat_map(|&c| {
            [&TABLE_I[2], &TABLE_I[4]].map(|p| Case {
                na: 3,
                nb: 4,
                ..Case::table1(c, p)
            })
        })
        .collect();
    let far_cases: Vec<Case> = Config::ALL
        .iter()
        .map(|&c| Case {
            operating: far,
            ..Case::table1(c, best)
        })
        .collect();
    let harder_list = [
        Disturbance::ResistanceUp,
        Disturbance::ResistanceDown,
        Disturbance::TorqueRamp,
    ];
    let harder_cases: Vec<Case> = Config::ALL
        .iter()
        .flat_map(|&c| {
            harder_list.map(|d| Case {
                disturbance: d,
                ..Case::table1(c, best)
            })
        })
        .collect();
    let groups = [
        &table_cases,
        &sensitivity_cases,
        &order4_cases,
        &far_cases,
        &harder_cases,
    ];
    let all: Vec<Case> = groups.iter().flat_map(|g| g.iter().copied()).collect();
    for c in &all {
        if !needed.contains(&(c.disturbance, c.operating)) {
            return Err(anyhow!("no open-loop scale for the case {}", c.key()));
        }
        let path = out.join("scenarios").join(format!("{}.toml", c.key()));
        std::fs::write(&path, c.scenario_toml(&plan, 1))
            .map_err(|e| anyhow!("writing {}: {e}", path.display()))?;
    }
    let pi_list = [
        (Disturbance::TorqueStep, nominal),
        (Disturbance::TorqueStep, far),
        (Disturbance::ResistanceUp, nominal),
        (Disturbance::ResistanceDown, nominal),
        (Disturbance::TorqueRamp, nominal),
    ];
    let total = (all.len() + pi_list.len()) * plan.seeds.len();
    let bar = if args.quick {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(total as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} closed-loop runs {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let stats = exec::RunStats::default();
    let tick = || bar.inc(1);
    let scale = |c: &Case| scale_of(&scales, c.disturbance, c.operating);
    let mut ids = Identifications::new();
    let mut runs = run_cases(&plan, &all, &scale, &mut ids, &stats, &tick)?;
    let identification_runs = ids.len();
    let mut take = |n: usize| -> Vec<CaseRuns> { runs.drain(..n).collect() };
    let table = take(table_cases.len());
    let sensitivity = take(sensitivity_cases.len());
    let order4 = take(order4_cases.len());
    let far_runs = take(far_cases.len());
    let harder = take(harder_cases.len());

    let excitation_rms = validation
        .iter()
        .find(|r| r.disturbance == Disturbance::ExcitationStep && r.sensor == "moving-rms")
        .ok_or_else(|| anyhow!("no excitation step response"))?;
    let pi = baseline::tune(&plan, excitation_rms)?;
    let mut pi_runs = Vec::new();
    for (d, op) in pi_list {
        let o = baseline::run(&plan, pi, d, op, scale_of(&scales, d, op), &stats)?;
        bar.inc(plan.seeds.len() as u64);
        pi_runs.push((d, op, o));
    }
    bar.finish_and_clear();

    // (5) figures: typical and worst seed of every Table I case.
    let jobs: Vec<(Case, u64, u64)> = table
        .iter()
        .map(|r| {
            let (t, w) = r.typical_and_worst();
            (r.case, t, w)
        })
        .collect();
    let plan_ref = &plan;
    let ids_ref = &ids;
    let rendered = selftune_sim::sweep::par_map(
        &jobs,
        |(case, t, w)| -> Result<figures::CaseFigures> {
            let id = |s: u64| &ids_ref[&(case.ident_key(), s)];
            let rt = exec::run_one(plan_ref, case, *t, id(*t))?;
            let rw = exec::run_one(plan_ref, case, *w, id(*w))?;
            let pair = TABLE_I
                .iter()
                .find(|p| p.lambda == case.lambda && p.rho == case.rho)
                .map_or("", |p| p.case);
            let title = format!(
                "{} case {pair} (λ = {}, ρ = {})",
                case.config.label(),
                case.lambda,
                case.rho
            );
            let stem = format!("{}_case{pair}", case.config.key());
            figures::case(out, &stem, &title, (*t, &rt.trace), (*w, &rw.trace))
        },
        &|| {},
    );
    let mut figure_list = Vec::new();
    for ((case, t, w), f) in jobs.iter().zip(rendered) {
        figure_list.push((*case, *t, *w, f?));
    }
    let mut open_loop_figures = Vec::new();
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
        open_loop_figures.push((d, figures::open_loop(out, stem, title, &rs)?));
        for r in &rs {
            crate::output::write_trace(
                &out.join("traces")
                    .join(format!("open_loop_{}_{}.csv", d.key(), r.sensor)),
                &r.trace,
            )?;
        }
    }

    table::write_csv(&out.join("table1.csv"), &table)?;
    let results = Results {
        plan,
        validation,
        scales,
        far,
        table,
        sensitivity,
        order4,
        far_runs,
        harder,
        pi,
        pi_runs,
        figures: figure_list,
        open_loop_figures,
        closed_loop_runs: stats.runs(),
        mean_run_seconds: stats.mean_seconds(),
        identification_runs,
        elapsed: start.elapsed().as_secs_f64(),
    };
    let text = report::render(&results);
    let path = out.join("report.md");
    std::fs::write(&path, text).map_err(|e| anyhow!("writing {}: {e}", path.display()))?;
    print!("{}", table::terminal(&results.table));
    println!(
        "{} closed-loop runs ({:.1} ms each on average) + {} identification pre-runs + {} reruns for the plots in {:.1} s → {}",
        results.closed_loop_runs,
        results.mean_run_seconds * 1e3,
        results.identification_runs,
        2 * results.figures.len(),
        results.elapsed,
        path.display()
    );
    Ok(())
}
