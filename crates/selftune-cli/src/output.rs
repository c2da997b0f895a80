//! Writing traces (CSV), metrics (JSON) and the standard plots of a run.

use std::fs;
use std::path::Path;

use anyhow::{Context, Result};
use selftune_sim::Trace;

use crate::atomic::Staged;

/// The plots of [`standard_plots`], by stem (each as `.png` and `.svg`).
pub const PLOT_STEMS: [&str; 3] = ["output", "input", "parameters"];

/// The plot formats.
pub const PLOT_EXTS: [&str; 2] = ["png", "svg"];

/// The file names of the plots `stems`, each as PNG and SVG.
pub fn plot_files(stems: &[&str]) -> Vec<String> {
    stems
        .iter()
        .flat_map(|s| PLOT_EXTS.iter().map(move |e| format!("{s}.{e}")))
        .collect()
}

/// Creates `dir` (and its parents).
pub fn ensure_dir(dir: &Path) -> Result<()> {
    fs::create_dir_all(dir).with_context(|| format!("cannot create the folder {}", dir.display()))
}

/// Writes the trace as CSV to `tmp` (the library's [`selftune_plot::write_trace`]);
/// errors name `path` (the file's final name).
pub fn write_trace_to(tmp: &Path, path: &Path, trace: &Trace) -> Result<()> {
    selftune_plot::write_trace_file(tmp, trace)
        .with_context(|| format!("writing {}", path.display()))
}

/// Writes `value` as pretty JSON to `tmp`; errors name `path`.
pub fn write_json_to(tmp: &Path, path: &Path, value: &serde_json::Value) -> Result<()> {
    let text = serde_json::to_string_pretty(value).context("serializing JSON")?;
    fs::write(tmp, text + "\n").with_context(|| format!("writing {}", path.display()))
}

/// Writes the `output`, `input` and `parameters` plots into the staged folder
/// (the library's [`selftune_plot::standard_charts`]).
pub fn standard_plots(
    stage: &mut Staged,
    trace: &Trace,
    output_unit: &str,
    input_name: &str,
) -> Result<()> {
    for (stem, chart) in selftune_plot::standard_charts(trace, output_unit, input_name) {
        let file = stage.stem(stem, &PLOT_EXTS);
        selftune_plot::line_chart(&file, &chart)
            .with_context(|| format!("plotting {}", file.display()))?;
    }
    Ok(())
}
