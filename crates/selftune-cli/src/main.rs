//! The `selftune` command line: `run`, `identify`, `sweep`, `paper` and `faults`.
//!
//! Every failure prints one line, `error: <cause>`, to standard error. The
//! exit status is documented in [`status`]: 0 success, 1 bad input or an
//! unwritable output, 2 a usage error, 3 a run that ended early (its outputs
//! written), 4 an auto-tuner that refused its gains (its outputs written).
#![forbid(unsafe_code)]
#![deny(missing_docs)]

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// `println!` that ignores a closed standard output (`selftune … | head`)
/// instead of panicking.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

use selftune_cli::atomic;

mod autotune;
mod faults;
mod identify;
mod merge;
mod output;
mod paper;
mod resid;
mod run;
mod status;
mod sweep;

/// selftune: adaptive (self-tuning) control, from scenario files and logged data.
#[derive(Debug, Parser)]
#[command(name = "selftune", version, about, long_about = None, after_help = status::HELP)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a scenario file: writes trace.csv, metrics.json and plots (PNG + SVG).
    Run(run::RunArgs),
    /// Relay auto-tuning (`[controller] kind = "autotune"`): writes autotune.json, the run's files and autotune.png/.svg.
    Autotune(autotune::AutotuneArgs),
    /// Identify an ARX model offline from logged data (a CSV with columns u and y).
    Identify(identify::IdentifyArgs),
    /// Sweep a scenario over a grid of forgetting factors and control penalties.
    Sweep(sweep::SweepArgs),
    /// Reproduce the seed paper's study cases (report, tables, plots).
    Paper(paper::PaperArgs),
    /// Merge the shards of a sweep (`sweep --shard i/N`) into one sweep's files.
    Merge(merge::MergeArgs),
    /// Inject every fault class into the recommended DWIG loop, unsupervised, supervised and with PI (or --soak).
    Faults(faults::FaultsArgs),
}

/// The default output folder of a subcommand.
pub(crate) fn default_out(name: &str) -> PathBuf {
    PathBuf::from("selftune-out").join(name)
}

fn main() -> ExitCode {
    // A panic is a bug; still report it on one line.
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown".into());
        eprintln!("error: internal error (a bug): {}", msg.replace('\n', " "));
    }));
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // --help and --version print and succeed; usage errors are one line.
            return match e.kind() {
                clap::error::ErrorKind::DisplayHelp
                | clap::error::ErrorKind::DisplayVersion
                | clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
                    let _ = e.print();
                    if e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
                    {
                        ExitCode::from(status::USAGE)
                    } else {
                        ExitCode::SUCCESS
                    }
                }
                _ => {
                    let text = e.to_string();
                    let first = text
                        .lines()
                        .find(|l| !l.trim().is_empty())
                        .unwrap_or("invalid arguments")
                        .trim_start_matches("error: ");
                    eprintln!("error: {first} (see `selftune --help`)");
                    ExitCode::from(status::USAGE)
                }
            };
        }
    };
    let result = match cli.command {
        Command::Run(a) => run::run(a),
        Command::Autotune(a) => autotune::run(a),
        Command::Identify(a) => identify::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Paper(a) => paper::run(&a),
        Command::Merge(a) => merge::run(a),
        Command::Faults(a) => faults::run(a),
    };
    match result {
        Ok(()) => ExitCode::from(status::SUCCESS),
        Err(e) => {
            let chain: Vec<String> = e.chain().map(|c| c.to_string()).collect();
            eprintln!("error: {}", chain.join(": ").replace('\n', " "));
            status::exit_code(&e)
        }
    }
}
