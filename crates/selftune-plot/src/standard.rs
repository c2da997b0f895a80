//! The standard figures of one run.

use std::path::Path;

use selftune_sim::Trace;

use crate::chart::{line_chart, LineChart, Series};
use crate::error::PlotError;

/// The standard figures of `trace` by file stem: `output` (with the reference),
/// `input` and `parameters` (empty without an estimator).
pub fn standard_charts<'a>(
    trace: &'a Trace,
    output_unit: &str,
    input_name: &str,
) -> [(&'static str, LineChart<'a>); 3] {
    let mut out = LineChart::new(
        "Output and reference",
        "time (s)",
        format!("output {output_unit}"),
    );
    out.series = vec![
        Series::new("output", &trace.time, &trace.output).color((31, 119, 180)),
        Series::new("reference", &trace.time, &trace.reference).color((0, 0, 0)),
    ];
    let mut input = LineChart::new(format!("Input ({input_name})"), "time (s)", input_name);
    input.series = vec![Series::new("", &trace.time, &trace.input)];
    let mut params = LineChart::new("Parameter estimates", "time (s)", "estimate");
    params.series = trace
        .parameter_names
        .iter()
        .zip(&trace.estimates)
        .map(|(name, col)| Series::new(name.clone(), &trace.time, col))
        .collect();
    [("output", out), ("input", input), ("parameters", params)]
}

/// Writes the `output` (with the reference), `input` and — with an estimator —
/// `parameters` figures of `trace` into `dir`, each as PNG and SVG.
///
/// # Errors
///
/// As [`line_chart`].
pub fn standard_plots(
    dir: &Path,
    trace: &Trace,
    output_unit: &str,
    input_name: &str,
) -> Result<(), PlotError> {
    for (stem, chart) in standard_charts(trace, output_unit, input_name) {
        line_chart(&dir.join(stem), &chart)?;
    }
    Ok(())
}
