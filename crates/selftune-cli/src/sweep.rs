//! `selftune sweep`: a scenario over a grid of (λ, ρ) and seeds, in parallel.
//!
//! Each grid point runs once per seed (`simulation.seed`, `+1`, …). With an
//! `[identification]` section the pre-run depends only on the seed, so it runs
//! once per seed and its prior is shared by the grid. Results are collected in
//! job order, so the files do not depend on the number of threads.

use std::path::PathBuf;

use anyhow::{anyhow, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use selftune_sim::scenario::Identification;
use selftune_sim::sweep::{par_map, Range, Summary};
use selftune_sim::LoopMetrics;

use crate::output::ensure_dir;
use crate::plot::{heat_map, HeatMap};

/// Arguments of `selftune sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The scenario file (an adaptive controller with an [estimator]).
    pub scenario: PathBuf,
    /// The forgetting factors, `A:B:N` (N points from A to B).
    #[arg(long)]
    pub lambda: Range,
    /// The control penalties ρ, `A:B:N`.
    #[arg(long)]
    pub rho: Range,
    /// Noise seeds per grid point.
    #[arg(long, default_value_t = 1)]
    pub seeds: u64,
    /// The output folder (default: selftune-out/sweep).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Skip the heat maps.
    #[arg(long)]
    pub no_plots: bool,
}

/// The figures a sweep summarizes, by column name.
const METRICS: [&str; 9] = [
    "peak_deviation",
    "settling_time_absolute",
    "settling_time_relative",
    "iae",
    "ise",
    "peak_input",
    "steady_input",
    "input_total_variation",
    "max_trace_p",
];

fn figures(m: &LoopMetrics) -> [Option<f64>; 9] {
    [
        m.peak_deviation.map(f64::abs),
        m.settling_time_absolute,
        m.settling_time_relative,
        Some(m.iae),
        Some(m.ise),
        m.peak_input,
        m.steady_input,
        Some(m.input_total_variation),
        m.max_trace_p,
    ]
}

struct Job {
    i: usize,
    j: usize,
    seed_index: usize,
    seed: u64,
}

struct Outcome {
    termination: String,
    figures: [Option<f64>; 9],
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, |v| v.to_string())
}

/// Runs `selftune sweep`.
pub fn run(args: SweepArgs) -> Result<()> {
    let base = crate::run::load_scenario(&args.scenario)?;
    if base.estimator.is_none() || base.controller.regulator().is_none() {
        return Err(anyhow!(
            "{}: a sweep needs an adaptive controller with an [estimator] section",
            args.scenario.display()
        ));
    }
    if args.seeds == 0 {
        return Err(anyhow!("--seeds must be at least 1"));
    }
    for (name, r) in [("--lambda", &args.lambda), ("--rho", &args.rho)] {
        let bad = r.points().into_iter().find(|&v| match name {
            "--lambda" => !(v > 0.0 && v <= 1.0),
            _ => v < 0.0,
        });
        if let Some(v) = bad {
            return Err(anyhow!(
                "{name}: {v} is out of range ({})",
                if name == "--lambda" {
                    "λ ∈ (0, 1]"
                } else {
                    "ρ ≥ 0"
                }
            ));
        }
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| crate::default_out("sweep"));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .context("starting the worker threads")?;
    let lambdas = args.lambda.points();
    let rhos = args.rho.points();
    let seeds: Vec<u64> = (0..args.seeds).map(|s| base.simulation.seed + s).collect();
    let jobs: Vec<Job> = (0..lambdas.len())
        .flat_map(|i| (0..rhos.len()).map(move |j| (i, j)))
        .flat_map(|(i, j)| {
            seeds
                .iter()
                .enumerate()
                .map(move |(seed_index, &seed)| Job {
                    i,
                    j,
                    seed_index,
                    seed,
                })
        })
        .collect();
    let n_id = if base.identification.is_some() {
        seeds.len()
    } else {
        0
    };
    let bar = ProgressBar::new((jobs.len() + n_id) as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs  {elapsed} (eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let tick = || bar.inc(1);
    let identifications: Vec<Option<Identification>> = pool
        .install(|| {
            par_map(
                &seeds,
                |&seed| base.with_seed(seed).identify().map_err(|e| e.to_string()),
                &tick,
            )
        })
        .into_iter()
        .collect::<Result<Vec<_>, String>>()
        .map_err(|e| anyhow!("{}: identification: {e}", args.scenario.display()))?;
    let outcomes: Vec<Result<Outcome, String>> = pool.install(|| {
        par_map(
            &jobs,
            |job| {
                let mut s = base.with_seed(job.seed);
                if let Some(e) = &mut s.estimator {
                    e.set_forgetting_factor(lambdas[job.i]);
                }
                s.controller.set_control_penalty(rhos[job.j]);
                let id = identifications.get(job.seed_index).and_then(|o| o.as_ref());
                let result = s
                    .simulation(id)
                    .map_err(|e| e.to_string())?
                    .run()
                    .map_err(|e| e.to_string())?;
                let metrics = LoopMetrics::compute(&result.trace, s.metrics_config());
                Ok(Outcome {
                    termination: result.termination.name().to_string(),
                    figures: figures(&metrics),
                })
            },
            &tick,
        )
    });
    bar.finish_and_clear();
    let outcomes: Vec<Outcome> = outcomes
        .into_iter()
        .collect::<Result<_, _>>()
        .map_err(|e| anyhow!("{}: {e}", args.scenario.display()))?;
    ensure_dir(&out)?;

    // every run
    let runs_path = out.join("runs.csv");
    let ctx = |p: &PathBuf| format!("writing {}", p.display());
    let mut w = csv::Writer::from_path(&runs_path).with_context(|| ctx(&runs_path))?;
    let mut header = vec!["lambda", "rho", "seed", "termination"];
    header.extend(METRICS);
    w.write_record(&header).with_context(|| ctx(&runs_path))?;
    for (job, o) in jobs.iter().zip(&outcomes) {
        let mut row = vec![
            lambdas[job.i].to_string(),
            rhos[job.j].to_string(),
            job.seed.to_string(),
            o.termination.clone(),
        ];
        row.extend(o.figures.iter().map(|v| opt(*v)));
        w.write_record(&row).with_context(|| ctx(&runs_path))?;
    }
    w.flush().with_context(|| ctx(&runs_path))?;

    // medians and spreads per grid point
    let sum_path = out.join("sweep.csv");
    let mut w = csv::Writer::from_path(&sum_path).with_context(|| ctx(&sum_path))?;
    let mut header: Vec<String> = ["lambda", "rho", "seeds", "finished"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for m in METRICS {
        for s in ["median", "q25", "q75", "min", "max", "missing"] {
            header.push(format!("{m}_{s}"));
        }
    }
    w.write_record(&header).with_context(|| ctx(&sum_path))?;
    let per_point = seeds.len();
    let mut medians = vec![vec![vec![f64::NAN; rhos.len()]; lambdas.len()]; METRICS.len()];
    for (p, chunk) in outcomes.chunks(per_point).enumerate() {
        let job = &jobs[p * per_point];
        let finished = chunk.iter().filter(|o| o.termination == "finished").count();
        let mut row = vec![
            lambdas[job.i].to_string(),
            rhos[job.j].to_string(),
            per_point.to_string(),
            finished.to_string(),
        ];
        for (m, grid) in medians.iter_mut().enumerate() {
            let s = Summary::of(chunk.iter().map(|o| o.figures[m]));
            grid[job.i][job.j] = s.median.unwrap_or(f64::NAN);
            for v in [s.median, s.q25, s.q75, s.min, s.max] {
                row.push(opt(v));
            }
            row.push(s.missing.to_string());
        }
        w.write_record(&row).with_context(|| ctx(&sum_path))?;
    }
    w.flush().with_context(|| ctx(&sum_path))?;

    if !args.no_plots {
        for (m, title) in [
            (0, "median |peak deviation| after the disturbance"),
            (1, "median settling time (absolute band), s"),
            (4, "median ISE"),
            (5, "median peak input after the disturbance"),
        ] {
            heat_map(
                &out.join(format!("heat_{}", METRICS[m])),
                &HeatMap {
                    title: title.into(),
                    x_label: "forgetting factor λ".into(),
                    y_label: "control penalty ρ".into(),
                    x: &lambdas,
                    y: &rhos,
                    values: medians[m].clone(),
                },
            )?;
        }
    }
    let finished = outcomes
        .iter()
        .filter(|o| o.termination == "finished")
        .count();
    say!(
        "{}: {} runs ({} λ × {} ρ × {} seeds), {} finished → {}",
        args.scenario.display(),
        outcomes.len(),
        lambdas.len(),
        rhos.len(),
        per_point,
        finished,
        out.display()
    );
    Ok(())
}
