//! Runs a scenario file and prints what happened.
//!
//! ```text
//! cargo run --release --example scenario -- examples/scenarios/table1_case3.toml
//! ```
//!
//! The file is read with `Scenario::from_toml` (errors name the key and its
//! line), the identification pre-run (if the file has one) gives the
//! regulator its prior, an observer counts the samples where the actuator
//! saturated, and the metrics of the run are printed.

use std::error::Error;

use selftune::core::Health;
use selftune::sim::scenario::Scenario;
use selftune::sim::{LoopMetrics, Observer, Record};

/// Counts the samples where the controller reported a saturated command.
#[derive(Default)]
struct Saturations {
    samples: usize,
    saturated: usize,
}

impl Observer for Saturations {
    fn observe(&mut self, r: &Record<'_>) {
        self.samples += 1;
        if r.health.contains(Health::SATURATED) {
            self.saturated += 1;
        }
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    let path = std::env::args().nth(1).unwrap_or_else(|| {
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../examples/scenarios/table1_case3.toml"
        )
        .to_string()
    });
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{path}: {e}"))?;
    let scenario = Scenario::from_toml(&text).map_err(|e| format!("{path}: {e}"))?;

    let identification = scenario.identify()?;
    if let Some(id) = &identification {
        println!(
            "identification: {} rows, σ̂² = {:.3e}, θ₀ = {:?}",
            id.rows,
            id.residual_variance,
            id.theta
                .iter()
                .map(|v| format!("{v:.4}"))
                .collect::<Vec<_>>()
        );
    }
    let mut saturations = Saturations::default();
    let result = scenario
        .simulation(identification.as_ref())?
        .observer(&mut saturations, 1)
        .run()?;
    let metrics = LoopMetrics::compute(&result.trace, scenario.metrics_config());

    let t = &result.trace;
    println!("{path}: {} after {} samples", result.termination, t.len());
    println!(
        "  output {:.4} → {:.4}, input {:.2} → {:.2}",
        t.output[0],
        t.output[t.len() - 1],
        t.input[0],
        t.input[t.len() - 1]
    );
    println!(
        "  after t = {} s: peak deviation {:?}, settling (±{}) {:?} s, ISE {:.4}, peak input {:?}",
        metrics.config.from,
        metrics.peak_deviation,
        metrics.config.band_absolute,
        metrics.settling_time_absolute,
        metrics.ise,
        metrics.peak_input
    );
    println!(
        "  saturated in {} of {} samples",
        saturations.saturated, saturations.samples
    );
    Ok(())
}
