//! `selftune faults`: the fault campaign of [`selftune_studies::faults`] on
//! the DWIG loop ([`Campaign::dwig`]), or (`--soak`) the long soak.
//!
//! The output folder is written whole or not at all
//! ([`crate::atomic::StagedTree`]). A run that ends early is a result of the
//! campaign (a row with `survived = false`), and the exit status says so (3,
//! [`crate::status`]).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{anyhow, Context, Result};
use clap::Args;
use selftune_studies::faults::{soak, soak_ff, Campaign};

/// `selftune faults`.
#[derive(Debug, Args)]
pub struct FaultsArgs {
    /// Noise seeds per fault and controller (default 10; with --soak, 20).
    #[arg(long)]
    pub seeds: Option<usize>,
    /// The output folder (default: selftune-out/faults).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run the soak instead of the campaign: 4 simulated hours per seed with a
    /// torque or load change every 10 minutes (minutes of CPU).
    #[arg(long)]
    pub soak: bool,
    /// With --soak: the simulated hours per seed (default 4).
    #[arg(long)]
    pub hours: Option<f64>,
    /// With --soak: also the measured torque fed forward (three more loops,
    /// about 2–2.5× the CPU), every change measured: `soak_changes.csv` and a
    /// section of `soak.md`.
    #[arg(long)]
    pub feedforward: bool,
    /// Only these faults (comma-separated names of `faults.csv`'s `fault` column).
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
    /// Worker threads, from 1 to the machine's available parallelism (default: all of it).
    #[arg(long, value_parser = crate::sweep::parse_threads)]
    pub threads: Option<usize>,
}

/// Runs `selftune faults`.
///
/// # Errors
///
/// Bad options, an output folder that cannot be written, a run that cannot be
/// set up; [`crate::status::EndedEarly`] when runs ended early (every file
/// written).
pub fn run(args: FaultsArgs) -> Result<()> {
    let start = Instant::now();
    let seeds = args.seeds.unwrap_or(if args.soak { 20 } else { 10 });
    if seeds == 0 {
        return Err(anyhow!("--seeds must be at least 1"));
    }
    selftune_sim::budget::check_size("--seeds", seeds as f64).map_err(|e| anyhow!("{e}"))?;
    let mut campaign = Campaign::dwig();
    campaign
        .retain_classes(&args.only)
        .map_err(|e| anyhow!("--only: {e}"))?;
    if args.soak && !args.only.is_empty() {
        return Err(anyhow!("--only applies to the campaign, not to --soak"));
    }
    if args.hours.is_some() && !args.soak {
        return Err(anyhow!("--hours applies to --soak only"));
    }
    if args.feedforward && !args.soak {
        return Err(anyhow!("--feedforward applies to --soak only"));
    }
    let hours = args.hours.unwrap_or(soak::HOURS);
    // At least one 10-minute change interval, at most a year.
    if !(hours * 3600.0 >= soak::PERIOD && hours <= 8760.0) {
        return Err(anyhow!(
            "--hours must be between {} and 8760 (got {hours})",
            soak::PERIOD / 3600.0
        ));
    }
    let out = args.out.unwrap_or_else(|| crate::default_out("faults"));
    let staging = crate::atomic::StagedTree::open(&out)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .context("starting the worker threads")?;
    let seeds: Vec<u64> = (1..=seeds as u64).collect();
    let bar = selftune_studies::progress::Terminal::shown(true);
    let (early, total) = if args.soak {
        let early = pool.install(|| {
            if args.feedforward {
                soak_ff::run(&seeds, hours, staging.path(), &bar)
            } else {
                soak::run(&seeds, hours, staging.path(), &bar)
            }
        })?;
        (early, seeds.len() * soak::runs_per_seed(args.feedforward))
    } else {
        let outcomes = pool.install(|| campaign.run(&seeds, &bar))?;
        selftune_studies::faults::write_report(staging.path(), &campaign, &seeds, &outcomes)?;
        let early = outcomes.iter().filter(|o| !o.figures.finished).count();
        (early, outcomes.len())
    };
    staging.commit()?;
    say!(
        "{} runs in {:.1} s; wrote {}",
        total,
        start.elapsed().as_secs_f64(),
        out.display()
    );
    let listed = if args.soak {
        "see soak.csv"
    } else {
        "see the termination column of faults.csv"
    };
    crate::status::check_runs("faults", early, total, listed)
}
