//! The plots (PNG + SVG) and CSV traces, in the style of the seed's figures:
//! terminal voltage, excitation voltage and parameter estimates against time.

use std::path::{Path, PathBuf};

use anyhow::Result;
use selftune_sim::Trace;

use super::open_loop::Response;
use crate::output::write_trace;
use crate::plot::{line_chart, LineChart, Series};

/// The files of one case's figures (relative to the output folder).
#[derive(Debug, Clone)]
pub struct CaseFigures {
    /// Terminal voltage, typical and worst seed.
    pub voltage: String,
    /// Excitation voltage, typical and worst seed.
    pub excitation: String,
    /// Parameter estimates, typical seed.
    pub parameters_typical: String,
    /// Parameter estimates, worst seed.
    pub parameters_worst: String,
    /// The CSV traces (typical, worst).
    pub traces: (String, String),
}

/// Figures 3–5: the per-unit terminal voltage of one disturbance, both sensors.
///
/// # Errors
///
/// If a file cannot be written.
pub fn open_loop(dir: &Path, stem: &str, title: &str, responses: &[&Response]) -> Result<String> {
    let pu: Vec<Vec<f64>> = responses
        .iter()
        .map(|r| r.trace.output.iter().map(|y| y / r.y0).collect())
        .collect();
    let series = responses
        .iter()
        .zip(&pu)
        .map(|(r, y)| Series {
            label: format!("terminal voltage ({} sensor)", r.sensor),
            x: &r.trace.time,
            y,
        })
        .collect();
    line_chart(
        &dir.join("plots").join(stem),
        &LineChart {
            title: title.into(),
            x_label: "time (s)".into(),
            y_label: "terminal voltage (p.u. of the pre-step value)".into(),
            series,
        },
    )?;
    Ok(format!("plots/{stem}.png"))
}

fn rel(p: PathBuf, dir: &Path) -> String {
    p.strip_prefix(dir)
        .unwrap_or(&p)
        .to_string_lossy()
        .replace('\\', "/")
}

/// The figures of one closed-loop case from its typical and worst traces.
///
/// # Errors
///
/// If a file cannot be written.
pub fn case(
    dir: &Path,
    stem: &str,
    title: &str,
    typical: (u64, &Trace),
    worst: (u64, &Trace),
) -> Result<CaseFigures> {
    let plots = dir.join("plots");
    let label = |what: &str, seed: u64| format!("{what} seed {seed}");
    let (ts, tt) = typical;
    let (ws, wt) = worst;
    let voltage = plots.join(format!("{stem}_voltage"));
    line_chart(
        &voltage,
        &LineChart {
            title: format!("{title}: terminal voltage"),
            x_label: "time (s)".into(),
            y_label: "terminal voltage (V)".into(),
            series: vec![
                Series {
                    label: label("worst", ws),
                    x: &wt.time,
                    y: &wt.output,
                },
                Series {
                    label: label("typical", ts),
                    x: &tt.time,
                    y: &tt.output,
                },
            ],
        },
    )?;
    let excitation = plots.join(format!("{stem}_excitation"));
    line_chart(
        &excitation,
        &LineChart {
            title: format!("{title}: excitation voltage"),
            x_label: "time (s)".into(),
            y_label: "excitation voltage (V)".into(),
            series: vec![
                Series {
                    label: label("worst", ws),
                    x: &wt.time,
                    y: &wt.input,
                },
                Series {
                    label: label("typical", ts),
                    x: &tt.time,
                    y: &tt.input,
                },
            ],
        },
    )?;
    let params = |trace: &Trace, which: &str, seed: u64| -> Result<PathBuf> {
        let p = plots.join(format!("{stem}_parameters_{which}"));
        line_chart(
            &p,
            &LineChart {
                title: format!("{title}: parameter estimates, {which} seed {seed}"),
                x_label: "time (s)".into(),
                y_label: "estimate".into(),
                series: trace
                    .parameter_names
                    .iter()
                    .zip(&trace.estimates)
                    .map(|(n, e)| Series {
                        label: n.clone(),
                        x: &trace.time,
                        y: e,
                    })
                    .collect(),
            },
        )?;
        Ok(p)
    };
    let pt = params(tt, "typical", ts)?;
    let pw = params(wt, "worst", ws)?;
    let traces = dir.join("traces");
    let csv_t = traces.join(format!("{stem}_typical_seed{ts}.csv"));
    let csv_w = traces.join(format!("{stem}_worst_seed{ws}.csv"));
    write_trace(&csv_t, tt)?;
    write_trace(&csv_w, wt)?;
    let png = |p: PathBuf| rel(p.with_extension("png"), dir);
    Ok(CaseFigures {
        voltage: png(voltage),
        excitation: png(excitation),
        parameters_typical: png(pt),
        parameters_worst: png(pw),
        traces: (rel(csv_t, dir), rel(csv_w, dir)),
    })
}
