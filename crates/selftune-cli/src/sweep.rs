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
use selftune_sim::budget::check_size;
use selftune_sim::scenario::{Identification, Scenario};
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

/// Refuses a scenario or a grid the sweep cannot run.
fn check(args: &SweepArgs, base: &Scenario) -> Result<()> {
    if base.estimator.is_none() || base.controller.regulator().is_none() {
        return Err(anyhow!(
            "{}: a sweep needs an adaptive controller with an [estimator] section",
            args.scenario.display()
        ));
    }
    if args.seeds == 0 {
        return Err(anyhow!("--seeds must be at least 1"));
    }
    // The sizes before anything is allocated: the grid's runs, and the seeds
    // `seed … seed + seeds − 1` (no wrap past the largest seed).
    let runs = (args.lambda.n as f64) * (args.rho.n as f64) * (args.seeds as f64);
    check_size("the sweep's runs (λ points × ρ points × seeds)", runs)
        .map_err(|e| anyhow!("{e}; use fewer points or --seeds"))?;
    last_seed(base.simulation.seed, args.seeds)?;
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
    Ok(())
}

/// The last of `seeds` seeds from `first`: an error past the largest seed.
pub(crate) fn last_seed(first: u64, seeds: u64) -> Result<u64> {
    first.checked_add(seeds - 1).ok_or_else(|| {
        anyhow!(
            "--seeds {seeds} from the seed {first} passes the largest seed ({})",
            u64::MAX
        )
    })
}

/// The grid and its runs, in job order (λ, then ρ, then the seed).
struct Grid {
    lambdas: Vec<f64>,
    rhos: Vec<f64>,
    seeds: Vec<u64>,
    jobs: Vec<Job>,
}

impl Grid {
    fn new(args: &SweepArgs, base: &Scenario) -> Self {
        let lambdas = args.lambda.points();
        let rhos = args.rho.points();
        // `check` bounded the last seed: the sums do not wrap.
        let seeds: Vec<u64> = (0..args.seeds).map(|s| base.simulation.seed + s).collect();
        let jobs = (0..lambdas.len())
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
        Self {
            lambdas,
            rhos,
            seeds,
            jobs,
        }
    }
}

/// Runs one grid point with one seed.
fn run_job(
    base: &Scenario,
    grid: &Grid,
    job: &Job,
    identifications: &[Option<Identification>],
) -> Result<Outcome, String> {
    let mut s = base.with_seed(job.seed);
    if let Some(e) = &mut s.estimator {
        e.set_forgetting_factor(grid.lambdas[job.i]);
    }
    s.controller.set_control_penalty(grid.rhos[job.j]);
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
}

/// Runs the identification pre-runs (one per seed) and the grid, in parallel.
fn execute(args: &SweepArgs, base: &Scenario, grid: &Grid) -> Result<Vec<Outcome>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .context("starting the worker threads")?;
    let n_id = if base.identification.is_some() {
        grid.seeds.len()
    } else {
        0
    };
    let bar = ProgressBar::new((grid.jobs.len() + n_id) as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs  {elapsed} (eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let tick = || bar.inc(1);
    let identifications: Vec<Option<Identification>> = pool
        .install(|| {
            par_map(
                &grid.seeds,
                |&seed| base.with_seed(seed).identify().map_err(|e| e.to_string()),
                &tick,
            )
        })
        .into_iter()
        .collect::<Result<Vec<_>, String>>()
        .map_err(|e| anyhow!("{}: identification: {e}", args.scenario.display()))?;
    let outcomes: Vec<Result<Outcome, String>> = pool.install(|| {
        par_map(
            &grid.jobs,
            |job| run_job(base, grid, job, &identifications),
            &tick,
        )
    });
    bar.finish_and_clear();
    outcomes
        .into_iter()
        .collect::<Result<_, _>>()
        .map_err(|e| anyhow!("{}: {e}", args.scenario.display()))
}

fn ctx(p: &std::path::Path) -> String {
    format!("writing {}", p.display())
}

/// `runs.csv`: every run.
fn write_runs(path: &std::path::Path, grid: &Grid, outcomes: &[Outcome]) -> Result<()> {
    let mut w = csv::Writer::from_path(path).with_context(|| ctx(path))?;
    let mut header = vec!["lambda", "rho", "seed", "termination"];
    header.extend(METRICS);
    w.write_record(&header).with_context(|| ctx(path))?;
    for (job, o) in grid.jobs.iter().zip(outcomes) {
        let mut row = vec![
            grid.lambdas[job.i].to_string(),
            grid.rhos[job.j].to_string(),
            job.seed.to_string(),
            o.termination.clone(),
        ];
        row.extend(o.figures.iter().map(|v| opt(*v)));
        w.write_record(&row).with_context(|| ctx(path))?;
    }
    w.flush().with_context(|| ctx(path))
}

/// `sweep.csv`: medians and spreads per grid point; returns the median grid of
/// each metric (`[metric][λ][ρ]`).
fn write_summary(
    path: &std::path::Path,
    grid: &Grid,
    outcomes: &[Outcome],
) -> Result<Vec<Vec<Vec<f64>>>> {
    let mut w = csv::Writer::from_path(path).with_context(|| ctx(path))?;
    let mut header: Vec<String> = ["lambda", "rho", "seeds", "finished"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for m in METRICS {
        for s in ["median", "q25", "q75", "min", "max", "missing"] {
            header.push(format!("{m}_{s}"));
        }
    }
    w.write_record(&header).with_context(|| ctx(path))?;
    let per_point = grid.seeds.len();
    let mut medians =
        vec![vec![vec![f64::NAN; grid.rhos.len()]; grid.lambdas.len()]; METRICS.len()];
    for (p, chunk) in outcomes.chunks(per_point).enumerate() {
        let job = &grid.jobs[p * per_point];
        let finished = chunk.iter().filter(|o| o.termination == "finished").count();
        let mut row = vec![
            grid.lambdas[job.i].to_string(),
            grid.rhos[job.j].to_string(),
            per_point.to_string(),
            finished.to_string(),
        ];
        for (m, g) in medians.iter_mut().enumerate() {
            let s = Summary::of(chunk.iter().map(|o| o.figures[m]));
            g[job.i][job.j] = s.median.unwrap_or(f64::NAN);
            for v in [s.median, s.q25, s.q75, s.min, s.max] {
                row.push(opt(v));
            }
            row.push(s.missing.to_string());
        }
        w.write_record(&row).with_context(|| ctx(path))?;
    }
    w.flush().with_context(|| ctx(path))?;
    Ok(medians)
}

/// The heat maps of four medians.
fn plot(out: &std::path::Path, grid: &Grid, medians: &[Vec<Vec<f64>>]) -> Result<()> {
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
                x: &grid.lambdas,
                y: &grid.rhos,
                values: medians[m].clone(),
            },
        )?;
    }
    Ok(())
}

/// Runs `selftune sweep`.
pub fn run(args: SweepArgs) -> Result<()> {
    let base = crate::run::load_scenario(&args.scenario)?;
    check(&args, &base)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| crate::default_out("sweep"));
    let grid = Grid::new(&args, &base);
    let outcomes = execute(&args, &base, &grid)?;
    ensure_dir(&out)?;
    write_runs(&out.join("runs.csv"), &grid, &outcomes)?;
    let medians = write_summary(&out.join("sweep.csv"), &grid, &outcomes)?;
    if !args.no_plots {
        plot(&out, &grid, &medians)?;
    }
    let finished = outcomes
        .iter()
        .filter(|o| o.termination == "finished")
        .count();
    say!(
        "{}: {} runs ({} λ × {} ρ × {} seeds), {} finished → {}",
        args.scenario.display(),
        outcomes.len(),
        grid.lambdas.len(),
        grid.rhos.len(),
        grid.seeds.len(),
        finished,
        out.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::last_seed;

    #[test]
    fn the_seeds_do_not_wrap_past_the_largest() {
        assert_eq!(last_seed(5, 3).unwrap(), 7);
        assert_eq!(last_seed(u64::MAX, 1).unwrap(), u64::MAX);
        let err = last_seed(u64::MAX, 2).unwrap_err().to_string();
        assert!(err.contains("passes the largest seed"), "{err}");
    }
}
