//! `selftune run SCENARIO.toml --out DIR`.

use std::fs;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use selftune_sim::scenario::{PlantModel, Scenario};

use crate::output::{ensure_dir, standard_plots, write_json, write_trace};

/// Arguments of `selftune run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario file (TOML; see docs/scenarios.md).
    pub scenario: PathBuf,
    /// The output folder (default: selftune-out/run).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Skip the plots (write only trace.csv and metrics.json).
    #[arg(long)]
    pub no_plots: bool,
}

/// Reads a scenario file; errors name the file, the line and the key.
pub fn load_scenario(path: &std::path::Path) -> Result<Scenario> {
    let src =
        fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    Scenario::from_toml(&src).with_context(|| format!("{}", path.display()))
}

/// Runs `selftune run`.
pub fn run(args: RunArgs) -> Result<()> {
    let scenario = load_scenario(&args.scenario)?;
    let out = args.out.unwrap_or_else(|| crate::default_out("run"));
    let run = scenario
        .run()
        .with_context(|| format!("{}", args.scenario.display()))?;
    ensure_dir(&out)?;
    let trace = &run.result.trace;
    write_trace(&out.join("trace.csv"), trace)?;
    let identification = run.identification.as_ref().map(|id| {
        serde_json::json!({
            "parameter_names": id.parameter_names,
            "theta": id.theta,
            "residual_variance": id.residual_variance,
            "rows": id.rows,
            "condition_number": id.condition_number,
        })
    });
    if let Some(id) = &run.identification {
        write_trace(&out.join("identification.csv"), &id.trace)?;
    }
    let termination = &run.result.termination;
    let json = serde_json::json!({
        "scenario": args.scenario.display().to_string(),
        "termination": termination.name(),
        "termination_detail": termination.to_string(),
        "samples": trace.len(),
        "sample_time": run.result.sample_time,
        "metrics": serde_json::to_value(&run.metrics).context("serializing the metrics")?,
        "identification": identification,
    });
    write_json(&out.join("metrics.json"), &json)?;
    if !args.no_plots {
        let input_name = if scenario.plant.model() == PlantModel::Dwig {
            "excitation_voltage (V)"
        } else {
            "input"
        };
        let unit = if scenario.plant.model() == PlantModel::Dwig {
            "(V)"
        } else {
            ""
        };
        standard_plots(&out, trace, unit, input_name)?;
    }
    let m = &run.metrics;
    let fmt = |v: Option<f64>| v.map_or_else(|| "—".to_string(), |v| format!("{v:.4}"));
    say!(
        "{}: {} ({} samples) → {}",
        args.scenario.display(),
        termination,
        trace.len(),
        out.display()
    );
    say!(
        "  peak deviation {}  settling (±{}) {} s  ISE {:.4}  peak input {}  steady input {}",
        fmt(m.peak_deviation),
        m.config.band_absolute,
        fmt(m.settling_time_absolute),
        m.ise,
        fmt(m.peak_input),
        fmt(m.steady_input)
    );
    Ok(())
}
