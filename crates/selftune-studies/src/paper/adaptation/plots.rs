//! The study's figures.

use super::measure::*;
use super::*;

pub(super) const COLORS: [(u8, u8, u8); 3] = [(31, 119, 180), (214, 39, 40), (44, 160, 44)];

/// The median over seeds of a column of each controller's runs.
pub(super) fn medians(
    runs: &[Measured],
    column: impl Fn(&Measured) -> Option<&[f64]>,
) -> [Vec<f64>; 2] {
    let light: Vec<Trace> = runs
        .iter()
        .filter_map(|m| {
            let mut t = Trace::default();
            t.time.clone_from(&m.time);
            t.output = column(m)?.to_vec();
            Some(t)
        })
        .collect();
    let refs: Vec<&Trace> = light.iter().collect();
    let [time, _, q50, _] = quartiles(&refs, |t| &t.output);
    [time, q50]
}

/// The plots of the section: per study the terminal voltage's median over
/// seeds of each controller, and for the cold start the windowed prediction
/// error's median. Returns the PNG paths (relative to `dir`).
///
/// # Errors
///
/// If a file cannot be written.
pub fn plots(dir: &Path, r: &Results, plan: &Plan) -> Result<Vec<(Study, String)>> {
    let mut out = Vec::new();
    let markers = |study: Study| markers(r, plan, study);
    for study in Study::ALL {
        let curves: Vec<(Arm, [Vec<f64>; 2])> = Arm::ALL
            .iter()
            .map(|&a| (a, medians(r.runs(study, a), |m| Some(m.output.as_slice()))))
            .collect();
        let mut chart = LineChart::new(
            format!(
                "Does it tune itself? {}: terminal voltage, median over {} seeds",
                study.label(),
                plan.seeds.len()
            ),
            "time (s)",
            "terminal voltage (V)",
        );
        chart.series = curves
            .iter()
            .zip(COLORS)
            .map(|((a, [t, y]), c)| Series::new(a.key(), t, y).color(c))
            .collect();
        chart.markers = markers(study);
        let last = r.drift.steps().last().map_or(plan.step, |x| x.0);
        let at = if study == Study::Drift {
            last
        } else {
            plan.step
        };
        chart.zoom = Some((at - 0.5, at + 2.0));
        chart.robust_y = true;
        let stem = format!("adaptation_{}", study.key());
        line_chart(&dir.join("plots").join(&stem), &chart).map_err(StudyError::plot(&stem))?;
        out.push((study, format!("plots/{stem}.png")));
    }
    out.push(prediction_error_plot(dir, r, plan)?);
    Ok(out)
}

/// The loop's closing and the torque steps of a study.
fn markers(r: &Results, plan: &Plan, study: Study) -> Vec<Marker> {
    let mut m = vec![Marker {
        x: plan.close,
        label: format!("loop closes (t = {} s)", plan.close),
    }];
    if study == Study::Drift {
        m.extend(r.drift.steps().into_iter().map(|(t, f)| Marker {
            x: t,
            label: if f > 1.0 {
                "T_m +10 %".to_string()
            } else {
                "T_m back".to_string()
            },
        }));
    } else {
        m.push(Marker {
            x: plan.step,
            label: format!("T_m +10 % (t = {} s)", plan.step),
        });
    }
    m
}

/// The cold start's prediction error against the well-identified loop's.
fn prediction_error_plot(dir: &Path, r: &Results, plan: &Plan) -> Result<(Study, String)> {
    fn pe(m: &Measured) -> Option<&[f64]> {
        m.pe_windowed.as_deref()
    }
    let curves = [
        (
            "adaptive, cold start",
            medians(r.runs(Study::ColdStart, Arm::Adaptive), pe),
        ),
        (
            "frozen at θ₀, cold start",
            medians(r.runs(Study::ColdStart, Arm::Frozen), pe),
        ),
        (
            "adaptive after the pre-run (well identified)",
            medians(r.runs(Study::Nominal, Arm::Adaptive), pe),
        ),
    ];
    let mut chart = LineChart::new(
        format!("Cold start: mean-square one-step prediction error over {PE_WINDOW} s, median over {} seeds (frozen at θ₀: off the scale, see the table)", plan.seeds.len()),
        "time (s)",
        "mean square of ε (V²)",
    );
    chart.series = curves
        .iter()
        .zip(COLORS)
        .map(|((label, [t, y]), c)| Series::new(*label, t, y).color(c))
        .collect();
    chart.markers = markers(r, plan, Study::ColdStart);
    chart.x_range = Some((0.0, plan.step));
    chart.robust_y = true;
    let stem = "adaptation_cold_start_prediction_error";
    line_chart(&dir.join("plots").join(stem), &chart).map_err(StudyError::plot(&stem))?;
    Ok((Study::ColdStart, format!("plots/{stem}.png")))
}
