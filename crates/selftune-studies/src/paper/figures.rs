//! The plots (PNG + SVG) and CSV traces, in the style of the seed's figures:
//! terminal voltage, excitation voltage and parameter estimates against time.
//!
//! Every closed-loop figure has a zoom panel on the disturbance (from half a second
//! before it to two seconds after), markers for when the loop closes and when the
//! disturbance hits, and the reference; the voltage and excitation figures show the
//! median and the interquartile band over all seeds, and the worst seed as a thin line.

use std::path::{Path, PathBuf};

use crate::{Result, StudyError};
use selftune_plot::{line_chart, Band, LineChart, Marker, Series};
use selftune_sim::Trace;

use super::open_loop::Response;
use crate::write_trace;

/// The files of one case's figures (relative to the output folder).
#[derive(Debug, Clone)]
pub struct CaseFigures {
    /// Terminal voltage: median and interquartile band over the seeds, worst seed.
    pub voltage: String,
    /// Excitation voltage: median and interquartile band over the seeds, worst seed.
    pub excitation: String,
    /// Parameter estimates, typical seed.
    pub parameters_typical: String,
    /// Parameter estimates, worst seed.
    pub parameters_worst: String,
    /// The CSV traces (typical, worst).
    pub traces: (String, String),
}

/// When the loop closes and when the disturbance hits (s).
#[derive(Debug, Clone, Copy)]
pub struct Events {
    /// The end of the warm-up.
    pub close: f64,
    /// The disturbance.
    pub step: f64,
}

impl Events {
    /// The zoom window: half a second before the disturbance to two seconds after.
    fn zoom(self) -> (f64, f64) {
        (self.step - 0.5, self.step + 2.0)
    }

    fn markers(self, disturbance: &str) -> Vec<Marker> {
        let mut m = Vec::new();
        if self.close > 0.0 {
            m.push(Marker {
                x: self.close,
                label: format!("loop closes (t = {} s)", self.close),
            });
        }
        m.push(Marker {
            x: self.step,
            label: format!("{disturbance} (t = {} s)", self.step),
        });
        m
    }
}

const MEDIAN: (u8, u8, u8) = (31, 119, 180);
const WORST: (u8, u8, u8) = (214, 39, 40);
const REFERENCE: (u8, u8, u8) = (0, 0, 0);

fn plot(stem: &Path, chart: &LineChart<'_>) -> Result<()> {
    line_chart(stem, chart).map_err(StudyError::plot(stem.display()))
}

/// Figures 3–5: the per-unit terminal voltage of one disturbance, both sensors, with a
/// zoom on the step at `step` (s). The axis range comes from the bulk of the samples:
/// the instantaneous sensor's isolated spikes are clipped at the frame, and the legend
/// says how many.
///
/// # Errors
///
/// If a file cannot be written.
pub fn open_loop(
    dir: &Path,
    stem: &str,
    title: &str,
    step: f64,
    responses: &[&Response],
) -> Result<String> {
    let pu: Vec<Vec<f64>> = responses
        .iter()
        .map(|r| r.trace.output.iter().map(|y| y / r.y0).collect())
        .collect();
    // The moving RMS first, the instantaneous sensor on top of it in a lighter tint:
    // both stay visible where they overlap.
    let mut order: Vec<usize> = (0..responses.len()).collect();
    order.sort_by_key(|&i| responses[i].sensor == "instantaneous");
    let mut chart = LineChart::new(
        title,
        "time (s)",
        "terminal voltage (p.u. of the pre-step value)",
    );
    chart.series = order
        .iter()
        .map(|&i| {
            let r = responses[i];
            let s = Series::new(
                format!("terminal voltage ({} sensor)", r.sensor),
                &r.trace.time,
                &pu[i],
            );
            if r.sensor == "instantaneous" {
                s.color((255, 127, 14))
            } else {
                s.color(MEDIAN)
            }
        })
        .collect();
    chart.markers = vec![Marker {
        x: step,
        label: format!("disturbance (t = {step} s)"),
    }];
    chart.zoom = Some((step - 0.5, step + 2.0));
    chart.robust_y = true;
    plot(&dir.join("plots").join(stem), &chart)?;
    Ok(format!("plots/{stem}.png"))
}

fn rel(p: PathBuf, dir: &Path) -> String {
    p.strip_prefix(dir)
        .unwrap_or(&p)
        .to_string_lossy()
        .replace('\\', "/")
}

/// Per sample, the quartiles (25 %, 50 %, 75 %) of `column` over `traces` (only the
/// traces that reach that sample and have a finite value there), on the time grid of
/// the longest trace.
pub fn quartiles(traces: &[&Trace], column: impl Fn(&Trace) -> &[f64]) -> [Vec<f64>; 4] {
    let longest = traces.iter().max_by_key(|t| t.len());
    let time = longest.map_or_else(Vec::new, |t| t.time.clone());
    let mut q = [Vec::new(), Vec::new(), Vec::new()];
    let mut at = Vec::with_capacity(traces.len());
    for k in 0..time.len() {
        at.clear();
        at.extend(
            traces
                .iter()
                .filter_map(|t| column(t).get(k).copied())
                .filter(|v| v.is_finite()),
        );
        at.sort_by(f64::total_cmp);
        for (j, p) in [0.25, 0.5, 0.75].into_iter().enumerate() {
            q[j].push(if at.is_empty() {
                f64::NAN
            } else {
                let pos = p * (at.len() - 1) as f64;
                let i = pos.floor() as usize;
                let i1 = (i + 1).min(at.len() - 1);
                at[i] + (at[i1] - at[i]) * (pos - i as f64)
            });
        }
    }
    let [q25, q50, q75] = q;
    [time, q25, q50, q75]
}

/// One signal of a case over its seeds: the interquartile band, the median, the worst
/// seed and (for the output) the reference.
#[allow(clippy::too_many_arguments)]
fn seeds_figure(
    stem: &Path,
    title: String,
    y_label: &str,
    events: Events,
    all: &[&Trace],
    worst: (u64, &Trace),
    column: fn(&Trace) -> &[f64],
    reference: bool,
) -> Result<()> {
    let [time, q25, q50, q75] = quartiles(all, column);
    let mut chart = LineChart::new(title, "time (s)", y_label);
    chart.bands = vec![Band {
        label: format!("interquartile range over {} seeds", all.len()),
        x: &time,
        lo: &q25,
        hi: &q75,
        color: MEDIAN,
    }];
    // The reference below the curves, the median on top; the zoom's range follows the
    // seeds' bulk (the worst seed is clipped there, and the legend says so).
    if reference {
        chart
            .series
            .push(Series::new("reference", &worst.1.time, &worst.1.reference).color(REFERENCE));
    }
    chart.series.push(
        Series::new(
            format!("worst seed {}", worst.0),
            &worst.1.time,
            column(worst.1),
        )
        .color(WORST)
        .light()
        .outside_zoom_range(),
    );
    chart
        .series
        .push(Series::new("median", &time, &q50).color(MEDIAN));
    chart.markers = events.markers("disturbance");
    chart.zoom = Some(events.zoom());
    plot(stem, &chart)
}

/// The figures of one closed-loop case from the traces of all its seeds (`all`), its
/// typical and its worst seed.
///
/// # Errors
///
/// If a file cannot be written.
pub fn case(
    dir: &Path,
    stem: &str,
    title: &str,
    events: Events,
    all: &[&Trace],
    typical: (u64, &Trace),
    worst: (u64, &Trace),
) -> Result<CaseFigures> {
    let plots = dir.join("plots");
    let (ts, tt) = typical;
    let (ws, wt) = worst;
    let voltage = plots.join(format!("{stem}_voltage"));
    seeds_figure(
        &voltage,
        format!("{title}: terminal voltage"),
        "terminal voltage (V)",
        events,
        all,
        worst,
        |t| &t.output,
        true,
    )?;
    let excitation = plots.join(format!("{stem}_excitation"));
    seeds_figure(
        &excitation,
        format!("{title}: excitation voltage"),
        "excitation voltage (V)",
        events,
        all,
        worst,
        |t| &t.input,
        false,
    )?;
    let params = |trace: &Trace, which: &str, seed: u64| -> Result<PathBuf> {
        let p = plots.join(format!("{stem}_parameters_{which}"));
        let mut chart = LineChart::new(
            format!("{title}: parameter estimates, {which} seed {seed}"),
            "time (s)",
            "estimate",
        );
        chart.series = trace
            .parameter_names
            .iter()
            .zip(&trace.estimates)
            .map(|(n, e)| Series::new(n.clone(), &trace.time, e))
            .collect();
        chart.markers = events.markers("disturbance");
        chart.zoom = Some(events.zoom());
        plot(&p, &chart)?;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quartiles_over_seeds_match_a_sorted_column() {
        let mk = |v: &[f64]| {
            let mut t = Trace::default();
            t.time = (0..v.len()).map(|k| k as f64).collect();
            t.output = v.to_vec();
            t
        };
        // Sample 0: {4, 1, 3, 2, 5} → 2, 3, 4; sample 1 is NaN in one seed, missing in another.
        let a = mk(&[4.0, 1.0]);
        let b = mk(&[1.0, f64::NAN]);
        let c = mk(&[3.0, 3.0]);
        let d = mk(&[2.0]);
        let e = mk(&[5.0, 5.0]);
        let [time, q25, q50, q75] = quartiles(&[&a, &b, &c, &d, &e], |t| &t.output);
        assert_eq!(time, [0.0, 1.0]);
        assert_eq!((q25[0], q50[0], q75[0]), (2.0, 3.0, 4.0));
        // {1, 3, 5}: 2, 3, 4 by linear interpolation.
        assert_eq!((q25[1], q50[1], q75[1]), (2.0, 3.0, 4.0));
    }
}
