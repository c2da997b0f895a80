//! `selftune paper`: the paper study of [`selftune_studies::paper`], written
//! into a staged output folder (whole or not at all), Table I printed.

use std::path::PathBuf;

use anyhow::{anyhow, Result};
use selftune_studies::paper::{self, Options};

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

/// Runs the paper job.
///
/// # Errors
///
/// If the output folder cannot be written, a run cannot be set up, or a
/// plot fails. A run that bursts or diverges is a result of the study, listed
/// in the report; if a closed-loop run ended early the job still writes
/// everything, then returns [`EndedEarly`](crate::status::EndedEarly)
/// (exit status 3).
pub fn run(args: &PaperArgs) -> Result<()> {
    let seeds = args.seeds.unwrap_or(if args.quick { 2 } else { 20 });
    if seeds == 0 {
        return Err(anyhow!("--seeds must be at least 1"));
    }
    selftune_sim::budget::check_size("--seeds", seeds as f64).map_err(|e| anyhow!("{e}"))?;
    let staging = crate::atomic::StagedTree::open(&args.out)?;
    let options = Options {
        quick: args.quick,
        seeds,
    };
    let bar = selftune_studies::progress::Terminal::shown(!args.quick);
    let summary = paper::run(&options, staging.path(), &bar)?;
    print!("{}", summary.table);
    println!(
        "{} closed-loop runs ({:.1} ms each on average) + {} identification pre-runs in {:.1} s → {}",
        summary.closed_loop_runs,
        summary.mean_run_seconds * 1e3,
        summary.identification_runs,
        summary.elapsed,
        args.out.join("report.md").display()
    );
    staging.commit()?;
    crate::status::check_runs(
        "paper",
        summary.ended_early,
        summary.runs,
        "listed in report.md under “Runs that ended early”",
    )
}
