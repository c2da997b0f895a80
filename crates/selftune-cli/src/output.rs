//! Writing traces (CSV), metrics (JSON) and the standard plots of a run.

use std::fs;
use std::path::Path;

use anyhow::{Context, Result};
use selftune_sim::Trace;

use crate::atomic::{write_file, Staged};
use crate::plot::{line_chart, LineChart, Series};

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

fn cell(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

/// The trace's CSV header: `time,reference,output,input,<plant outputs>,<parameters>,trace_p`.
pub fn trace_header(trace: &Trace) -> Vec<String> {
    let mut h: Vec<String> = ["time", "reference", "output", "input"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    h.extend(trace.output_names.iter().cloned());
    if !trace.parameter_names.is_empty() {
        h.extend(trace.parameter_names.iter().cloned());
        h.push("trace_p".into());
    }
    h
}

/// Writes the trace as CSV (header first; empty cells where a value does not
/// exist), whole or not at all (a temporary file renamed into place).
pub fn write_trace(path: &Path, trace: &Trace) -> Result<()> {
    write_file(path, |tmp| write_trace_to(tmp, path, trace))
}

/// Writes the trace as CSV to `tmp`; errors name `path` (the file's final name).
pub fn write_trace_to(tmp: &Path, path: &Path, trace: &Trace) -> Result<()> {
    let ctx = || format!("writing {}", path.display());
    let mut w = csv::Writer::from_path(tmp).with_context(ctx)?;
    w.write_record(trace_header(trace)).with_context(ctx)?;
    let mut row: Vec<String> = Vec::new();
    for k in 0..trace.len() {
        row.clear();
        row.push(cell(trace.time[k]));
        row.push(cell(trace.reference[k]));
        row.push(cell(trace.output[k]));
        row.push(cell(trace.input[k]));
        row.extend(trace.outputs.iter().map(|c| cell(c[k])));
        if !trace.parameter_names.is_empty() {
            row.extend(trace.estimates.iter().map(|c| cell(c[k])));
            row.push(trace.trace_p[k].map_or_else(String::new, cell));
        }
        w.write_record(&row).with_context(ctx)?;
    }
    w.flush().with_context(ctx)?;
    Ok(())
}

/// Writes `value` as pretty JSON to `tmp`; errors name `path`.
pub fn write_json_to(tmp: &Path, path: &Path, value: &serde_json::Value) -> Result<()> {
    let text = serde_json::to_string_pretty(value).context("serializing JSON")?;
    fs::write(tmp, text + "\n").with_context(|| format!("writing {}", path.display()))
}

/// Writes the `output`, `input` and `parameters` plots into the staged folder.
pub fn standard_plots(
    stage: &mut Staged,
    trace: &Trace,
    output_unit: &str,
    input_name: &str,
) -> Result<()> {
    line_chart(
        &stage.stem("output", &PLOT_EXTS),
        &LineChart {
            title: "Output and reference".into(),
            x_label: "time (s)".into(),
            y_label: format!("output {output_unit}"),
            series: vec![
                Series {
                    label: "output".into(),
                    x: &trace.time,
                    y: &trace.output,
                },
                Series {
                    label: "reference".into(),
                    x: &trace.time,
                    y: &trace.reference,
                },
            ],
        },
    )?;
    line_chart(
        &stage.stem("input", &PLOT_EXTS),
        &LineChart {
            title: format!("Input ({input_name})"),
            x_label: "time (s)".into(),
            y_label: input_name.into(),
            series: vec![Series {
                label: "input".into(),
                x: &trace.time,
                y: &trace.input,
            }],
        },
    )?;
    let series = trace
        .parameter_names
        .iter()
        .zip(&trace.estimates)
        .map(|(name, col)| Series {
            label: name.clone(),
            x: &trace.time,
            y: col,
        })
        .collect();
    line_chart(
        &stage.stem("parameters", &PLOT_EXTS),
        &LineChart {
            title: "Parameter estimates".into(),
            x_label: "time (s)".into(),
            y_label: "estimate".into(),
            series,
        },
    )?;
    Ok(())
}
