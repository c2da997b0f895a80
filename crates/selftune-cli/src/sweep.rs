//! `selftune sweep`: a scenario over a grid of (λ, ρ) and seeds, in parallel
//! ([`selftune_studies::sweep`] runs it and summarizes it).
//!
//! `--shard i/N` runs the i-th of N contiguous blocks of the job list and
//! writes its rows of `runs.csv` with a `shard.json` that describes the grid;
//! `selftune merge` (`crate::merge`) joins the shards into the files one
//! unsharded sweep writes, byte for byte.
//!
//! A sweep in which some runs end early still writes every file (the
//! `termination` column of `runs.csv`, the `finished` count of `sweep.csv`)
//! and exits with [`status::ENDED_EARLY`](crate::status::ENDED_EARLY).

use std::path::PathBuf;

use anyhow::{anyhow, Context, Result};
use clap::Args;
use selftune_sim::budget::check_size;
use selftune_sim::scenario::Scenario;
use selftune_sim::sweep::{Range, Shard};
use selftune_studies::sweep::{fnv1a, write_runs, write_summary, Grid, Outcome, METRICS};

use crate::atomic::Staged;
use crate::output::{plot_files, PLOT_EXTS};
use selftune_plot::{heat_map, HeatMap};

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
    /// The output folder (default: selftune-out/sweep); refused if not empty, unless --force.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write into a non-empty output folder, replacing or removing the files
    /// of a previous sweep (runs.csv, sweep.csv, shard.json, the heat maps).
    #[arg(long)]
    pub force: bool,
    /// Worker threads, from 1 to the machine's available parallelism (default: all of it).
    #[arg(long, value_parser = parse_threads)]
    pub threads: Option<usize>,
    /// Skip the heat maps.
    #[arg(long)]
    pub no_plots: bool,
    /// Run only the i-th of N parts of the grid × seeds (`i/N`, 1 ≤ i ≤ N)
    /// and write its runs.csv and shard.json; `selftune merge` joins the parts.
    #[arg(long)]
    pub shard: Option<Shard>,
}

/// The most worker threads: the available parallelism (at least 1).
pub(crate) fn max_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// `--threads`: a whole number from 1 to [`max_threads`].
pub(crate) fn parse_threads(s: &str) -> Result<usize, String> {
    let max = max_threads();
    let n: usize = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a whole number"))?;
    if n == 0 || n > max {
        return Err(format!(
            "{n} is out of range: from 1 to {max}, the available parallelism of this machine"
        ));
    }
    Ok(n)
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

/// The grid of the arguments.
fn grid_of(args: &SweepArgs, base: &Scenario) -> Grid {
    Grid::of(args.lambda, args.rho, base.simulation.seed, args.seeds)
}

/// Runs the identification pre-runs (one per seed the jobs need) and the
/// jobs `part` of the grid, in parallel on `--threads` threads.
fn execute(
    args: &SweepArgs,
    base: &Scenario,
    grid: &Grid,
    part: std::ops::Range<usize>,
) -> Result<Vec<Outcome>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .context("starting the worker threads")?;
    let bar = selftune_studies::progress::Terminal::shown(true);
    pool.install(|| selftune_studies::sweep::execute(base, grid, part, &bar))
        .map_err(|e| anyhow::Error::new(e).context(args.scenario.display().to_string()))
}

/// The heat maps: `(metric index, title)`.
const HEAT_MAPS: [(usize, &str); 4] = [
    (0, "median |peak deviation| after the disturbance"),
    (1, "median settling time (absolute band), s"),
    (4, "median ISE"),
    (5, "median peak input after the disturbance"),
];

fn heat_stem(m: usize) -> String {
    format!("heat_{}", METRICS[m])
}

/// The files a sweep (or a merge) may write.
pub(crate) fn owned_files() -> Vec<String> {
    let stems: Vec<String> = HEAT_MAPS.iter().map(|(m, _)| heat_stem(*m)).collect();
    let stems: Vec<&str> = stems.iter().map(String::as_str).collect();
    let mut v: Vec<String> = ["runs.csv", "sweep.csv", SHARD_FILE]
        .iter()
        .map(|s| s.to_string())
        .collect();
    v.extend(plot_files(&stems));
    v
}

/// The description of a shard's grid, beside its `runs.csv`.
pub(crate) const SHARD_FILE: &str = "shard.json";

/// Writes the whole sweep's files (`runs.csv`, `sweep.csv`, the heat maps)
/// into the staged folder.
pub(crate) fn write_all(
    stage: &mut Staged,
    grid: &Grid,
    outcomes: &[Outcome],
    plots: bool,
) -> Result<()> {
    let out = stage.dir().to_path_buf();
    let tmp = stage.file("runs.csv");
    write_runs(
        &tmp,
        &out.join("runs.csv"),
        grid,
        0..grid.jobs.len(),
        outcomes,
    )?;
    let tmp = stage.file("sweep.csv");
    let medians = write_summary(&tmp, &out.join("sweep.csv"), grid, outcomes)?;
    if plots {
        for (m, title) in HEAT_MAPS {
            let stem = stage.stem(&heat_stem(m), &PLOT_EXTS);
            heat_map(
                &stem,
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
    }
    Ok(())
}

/// The error of a sweep whose runs ended early (the files are written).
pub(crate) fn ended_early(what: &str, outcomes: &[Outcome]) -> Result<()> {
    let early = outcomes
        .iter()
        .filter(|o| o.termination != "finished")
        .count();
    crate::status::check_runs(
        what,
        early,
        outcomes.len(),
        "the termination column of runs.csv says how",
    )
}

/// The grid of a shard, as `shard.json` records it.
pub(crate) fn shard_json(
    args: &SweepArgs,
    base: &Scenario,
    shard: Shard,
) -> Result<serde_json::Value> {
    let range = |r: &Range| serde_json::json!({"start": r.start, "end": r.end, "n": r.n});
    let source = std::fs::read(&args.scenario)
        .with_context(|| format!("cannot read {}", args.scenario.display()))?;
    Ok(serde_json::json!({
        "scenario": args.scenario.display().to_string(),
        "scenario_fnv1a": format!("{:016x}", fnv1a(&source)),
        "lambda": range(&args.lambda),
        "rho": range(&args.rho),
        "first_seed": base.simulation.seed,
        "seeds": args.seeds,
        "shard": shard.index,
        "shards": shard.count,
    }))
}

/// Runs `selftune sweep`.
pub fn run(args: SweepArgs) -> Result<()> {
    let base = crate::run::load_scenario(&args.scenario)?;
    check(&args, &base)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| crate::default_out("sweep"));
    // The folder is checked before any run starts.
    let mut stage = Staged::open(&out, &owned_files(), args.force)?;
    let grid = grid_of(&args, &base);
    let shard = args.shard.unwrap_or(Shard::WHOLE);
    let part = shard.jobs(grid.jobs.len());
    let outcomes = execute(&args, &base, &grid, part.clone())?;
    let what = args.scenario.display().to_string();
    if let Some(shard) = args.shard {
        let tmp = stage.file("runs.csv");
        write_runs(&tmp, &out.join("runs.csv"), &grid, part.clone(), &outcomes)?;
        let tmp = stage.file(SHARD_FILE);
        crate::output::write_json_to(
            &tmp,
            &out.join(SHARD_FILE),
            &shard_json(&args, &base, shard)?,
        )?;
        stage.commit()?;
        say!(
            "{what}: shard {shard}: runs {}–{} of {} → {}",
            part.start + 1,
            part.end,
            grid.jobs.len(),
            out.display()
        );
        return ended_early(&what, &outcomes);
    }
    write_all(&mut stage, &grid, &outcomes, !args.no_plots)?;
    stage.commit()?;
    let finished = outcomes
        .iter()
        .filter(|o| o.termination == "finished")
        .count();
    say!(
        "{}: {} runs ({} λ × {} ρ × {} seeds), {} finished → {}",
        what,
        outcomes.len(),
        grid.lambdas.len(),
        grid.rhos.len(),
        grid.seeds.len(),
        finished,
        out.display()
    );
    ended_early(&what, &outcomes)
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
