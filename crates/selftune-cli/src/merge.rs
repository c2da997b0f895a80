//! `selftune merge DIR…`: joins the shards of a sweep (`sweep --shard i/N`)
//! into the `runs.csv`, `sweep.csv` and heat maps one unsharded sweep writes.
//!
//! Every shard folder holds its rows of `runs.csv` and a `shard.json` with
//! the grid. The shards must describe the same grid and cover `1/N … N/N`
//! once each (in any order on the command line); every row must be the
//! grid's job at its place. The values are read back from the CSV cells,
//! which are shortest round-trip decimals, so the summaries are computed
//! from the same numbers as in the unsharded run and the files are
//! byte-identical.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use clap::Args;
use selftune_sim::sweep::{Range, Shard};

use crate::atomic::Staged;
use crate::sweep::{ended_early, owned_files, write_all, SHARD_FILE};
use selftune_studies::sweep::{runs_header, Grid, Outcome, METRICS};

/// Arguments of `selftune merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shard folders (each written by `selftune sweep --shard i/N`).
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// The output folder (default: selftune-out/sweep); refused if not empty, unless --force.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write into a non-empty output folder, replacing or removing the files of a previous sweep.
    #[arg(long)]
    pub force: bool,
    /// Skip the heat maps.
    #[arg(long)]
    pub no_plots: bool,
}

/// One shard folder, read.
struct Part {
    dir: PathBuf,
    grid: serde_json::Value,
    shard: Shard,
    rows: Vec<csv::StringRecord>,
}

fn range(v: &serde_json::Value, key: &str, dir: &Path) -> Result<Range> {
    let r = &v[key];
    let start = r["start"].as_f64();
    let end = r["end"].as_f64();
    let n = r["n"].as_u64();
    match (start, end, n) {
        (Some(start), Some(end), Some(n)) => format!("{start}:{end}:{n}")
            .parse()
            .map_err(|e| anyhow!("{}: `{key}`: {e}", dir.join(SHARD_FILE).display())),
        _ => bail!("{}: no `{key}` range", dir.join(SHARD_FILE).display()),
    }
}

fn read_part(dir: &Path) -> Result<Part> {
    let json_path = dir.join(SHARD_FILE);
    let text = std::fs::read_to_string(&json_path)
        .with_context(|| format!("cannot read {} (not a shard folder?)", json_path.display()))?;
    let json: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| anyhow!("{}: not valid JSON: {e}", json_path.display()))?;
    let int = |k: &str| {
        json[k]
            .as_u64()
            .ok_or_else(|| anyhow!("{}: no whole number `{k}`", json_path.display()))
    };
    let shard: Shard = format!("{}/{}", int("shard")?, int("shards")?)
        .parse()
        .map_err(|e| anyhow!("{}: {e}", json_path.display()))?;
    let mut grid = json.clone();
    if let Some(o) = grid.as_object_mut() {
        o.remove("shard");
        o.remove("scenario");
    }
    let runs = dir.join("runs.csv");
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_path(&runs)
        .with_context(|| format!("cannot read {}", runs.display()))?;
    let header = reader
        .headers()
        .map_err(|e| anyhow!("{}: line 1: {e}", runs.display()))?
        .clone();
    if header.iter().collect::<Vec<_>>() != runs_header() {
        bail!(
            "{}: line 1: not the header of a sweep's runs.csv",
            runs.display()
        );
    }
    let rows = reader
        .records()
        .enumerate()
        .map(|(k, r)| r.map_err(|e| anyhow!("{}: line {}: {e}", runs.display(), k + 2)))
        .collect::<Result<Vec<_>>>()?;
    Ok(Part {
        dir: dir.to_path_buf(),
        grid,
        shard,
        rows,
    })
}

/// The outcome of a row, checked against the grid's job `k`.
fn outcome(
    part: &Part,
    line: usize,
    row: &csv::StringRecord,
    grid: &Grid,
    k: usize,
) -> Result<Outcome> {
    let at = || format!("{}: line {line}", part.dir.join("runs.csv").display());
    let job = &grid.jobs[k];
    let want = [
        grid.lambdas[job.i].to_string(),
        grid.rhos[job.j].to_string(),
        job.seed.to_string(),
    ];
    if row.len() != 4 + METRICS.len() || (0..3).any(|c| row[c] != want[c]) {
        bail!(
            "{}: expected the run λ = {}, ρ = {}, seed {} of the grid",
            at(),
            want[0],
            want[1],
            want[2]
        );
    }
    let mut figures = [None; 9];
    for (m, f) in figures.iter_mut().enumerate() {
        let cell = &row[4 + m];
        if !cell.is_empty() {
            *f =
                Some(cell.parse::<f64>().map_err(|_| {
                    anyhow!("{}: `{}` = `{cell}` is not a number", at(), METRICS[m])
                })?);
        }
    }
    Ok(Outcome {
        termination: row[3].to_string(),
        figures,
    })
}

/// Runs `selftune merge`.
pub fn run(args: MergeArgs) -> Result<()> {
    let mut parts = args
        .shards
        .iter()
        .map(|d| read_part(d))
        .collect::<Result<Vec<_>>>()?;
    parts.sort_by_key(|p| p.shard.index);
    let first = &parts[0];
    let count = first.shard.count;
    for p in &parts {
        if p.grid != first.grid {
            bail!(
                "{} and {} are shards of different sweeps",
                first.dir.display(),
                p.dir.display()
            );
        }
    }
    let indices: Vec<usize> = parts.iter().map(|p| p.shard.index).collect();
    if indices != (1..=count).collect::<Vec<_>>() {
        let missing: Vec<String> = (1..=count)
            .filter(|i| !indices.contains(i))
            .map(|i| format!("{i}/{count}"))
            .collect();
        if missing.is_empty() {
            bail!("a shard is given twice (each of 1/{count} … {count}/{count} once)");
        }
        bail!("the shards {} are missing", missing.join(", "));
    }
    let g = &first.grid;
    let (lambda, rho) = (
        range(g, "lambda", &first.dir)?,
        range(g, "rho", &first.dir)?,
    );
    let (first_seed, seeds) = match (g["first_seed"].as_u64(), g["seeds"].as_u64()) {
        (Some(f), Some(n)) if n >= 1 => (f, n),
        _ => bail!("{}: no seeds", first.dir.join(SHARD_FILE).display()),
    };
    crate::sweep::last_seed(first_seed, seeds)?;
    let runs = (lambda.n as f64) * (rho.n as f64) * (seeds as f64);
    selftune_sim::budget::check_size("the sweep's runs", runs).map_err(|e| anyhow!("{e}"))?;
    let grid = Grid::of(lambda, rho, first_seed, seeds);
    let out = args.out.unwrap_or_else(|| crate::default_out("sweep"));
    let mut stage = Staged::open(&out, &owned_files(), args.force)?;
    let mut outcomes = Vec::with_capacity(grid.jobs.len());
    for p in &parts {
        let jobs = p.shard.jobs(grid.jobs.len());
        if p.rows.len() != jobs.len() {
            bail!(
                "{}: {} runs, the shard {} has {}",
                p.dir.join("runs.csv").display(),
                p.rows.len(),
                p.shard,
                jobs.len()
            );
        }
        for (n, (row, k)) in p.rows.iter().zip(jobs).enumerate() {
            outcomes.push(outcome(p, n + 2, row, &grid, k)?);
        }
    }
    write_all(&mut stage, &grid, &outcomes, !args.no_plots)?;
    stage.commit()?;
    say!(
        "{} shards: {} runs → {}",
        parts.len(),
        outcomes.len(),
        out.display()
    );
    ended_early("merge", &outcomes)
}
