//! The study's section of report.md and adaptation.csv.

use super::measure::*;
use super::verdict::*;
use super::*;

pub(super) fn summ(runs: &[Measured], f: impl Fn(&Measured) -> Option<f64>) -> Summary {
    Summary::of(runs.iter().map(f))
}

pub(super) fn bursts(runs: &[Measured]) -> String {
    format!(
        "{}/{}",
        runs.iter().filter(|m| m.outcome.burst).count(),
        runs.len()
    )
}

/// A metric's value in a run.
type Getter = Box<dyn Fn(&Measured) -> Option<f64>>;

/// One metric of the CSV and the tables.
pub(super) struct Column {
    key: String,
    label: String,
    digits: usize,
    get: Getter,
}

pub(super) fn column(
    key: &str,
    label: &str,
    digits: usize,
    get: impl Fn(&Measured) -> Option<f64> + 'static,
) -> Column {
    Column {
        key: key.to_string(),
        label: label.to_string(),
        digits,
        get: Box::new(get),
    }
}

/// The columns of a study (the cold start's identification time is added by the caller).
pub(super) fn columns(study: Study, drift: DriftPlan) -> Vec<Column> {
    let mut c = Vec::new();
    if study == Study::Drift {
        let n = drift.intervals();
        for i in 0..n {
            let (a, b) = (i as f64 * drift.interval, (i + 1) as f64 * drift.interval);
            c.push(column(
                &format!("iae_{a}_{b}s_vs"),
                &format!("IAE {a}–{b} s (V·s)"),
                3,
                move |m| m.iae.get(i).copied(),
            ));
        }
        c.push(column("iae_total_vs", "IAE total (V·s)", 3, |m| {
            Some(m.iae.iter().sum())
        }));
        c.push(column(
            "peak_since_close_v",
            "peak \\|Δy\\| since closing (V)",
            3,
            |m| Some(m.outcome.peak_since_close),
        ));
    } else {
        c.push(column(
            "ise_before_step_v2s",
            "ISE closing→step (V²s)",
            4,
            |m| Some(m.ise_before_step),
        ));
        c.push(column(
            "peak_deviation_v",
            "peak \\|Δy\\| after step (V)",
            3,
            |m| Metric::PeakDeviation.get(&m.outcome),
        ));
        c.push(column("ise_v2s", "ISE after step (V²s)", 4, |m| {
            Metric::Ise.get(&m.outcome)
        }));
        c.push(column(
            "max_excitation_since_close_v",
            "max U_exc since closing (V)",
            1,
            |m| Some(m.outcome.max_input_since_close),
        ));
    }
    c.push(column("trace_p_close", "trace(P) at closing", 6, |m| {
        m.outcome.trace_p_close
    }));
    c.push(column("max_trace_p", "max trace(P)", 4, |m| {
        m.outcome.trace_p_max
    }));
    c
}

/// The section "Does it tune itself?" of `report.md`.
pub fn render(r: &Results, plan: &Plan, s: &mut String) {
    render_intro(r, plan, s);
    let reference = r.runs(Study::Nominal, Arm::Adaptive).to_vec();
    for study in Study::ALL {
        let runs = Arm::ALL.map(|a| r.runs(study, a));
        let times: Vec<Vec<Option<f64>>> = runs
            .iter()
            .map(|x| identified_times(plan, x, &reference))
            .collect();
        render_table(r, study, runs, &times, &reference, s);
        let v = verdict(study, runs);
        let _ = writeln!(s, "\n{}\n", v.text());
        render_note(study, runs, &times, s);
        for (p_study, path) in &r.plots {
            if *p_study == study {
                let _ = writeln!(s, "![]({path})\n");
            }
        }
    }
}

/// The section's heading and the studies' definitions.
fn render_intro(r: &Results, plan: &Plan, s: &mut String) {
    let n = plan.seeds.len();
    let d = r.drift;
    let wrong: Vec<String> = WRONG_MACHINE
        .iter()
        .map(|(k, f)| format!("{k} ×{f}"))
        .collect();
    let _ = writeln!(
        s,
        "\n## Does it tune itself?\n\n\
         What adapting buys on this machine. Three controllers on the same {n} seeds: **adaptive** — the recommended configuration \
         at case III (λ = 0.995, ρ = 0.0725); **frozen** — the same law from the same starting model with `[controller] adaptation = \"frozen\"` \
         (the estimator never updates); **PI** — the baseline of section 5. Four studies:\n\n\
         - *Cold start*: no identification pre-run; θ₀ = 0 and P₀ = {p0:.4}·I (trace(P₀) = {TRACE_BOUND}, the largest the recommended \
         configuration's trace bound admits: what a user without a model sets in it), b̂₀ projected to ≥ 1e-3; the loop identifies without acting until it closes at t = {close} s; the torque step at t = {step} s. \
         The frozen loop keeps θ₀. *Identified*: the mean square of the one-step prediction error ε_k = Δy_k − φ_kᵀθ̂_(k−1) over a trailing \
         {PE_WINDOW} s window is within {tol} % of the well-identified loop's (the nominal adaptive loop of the same seed, from closing to the step), \
         searched from t = {from} s (the first window wholly in closed loop) to the step; the time is counted from the start of the run.\n\
         - *Wrong prior*: θ₀ and P₀ from the pre-run on the reference machine with {wrong}, then the run on the nominal machine \
         (Table I's torque step).\n\
         - *Drift*: R_c ramps linearly ×{DRIFT_FACTOR} from t = {close} s to the end of a {dur} s run (the issue's example drifts over 10 minutes; \
         shortened to keep the job fast), with the mechanical torque stepped +10 % and back every {every} s from t = {first} s; the IAE \
         ∫\\|y − w\\| dt per {int} s; the starting model is the nominal pre-run's.\n\
         - *Nominal*: Table I's torque step (the adaptive runs are Table I's case III, recommended).\n\n\
         A verdict per study, computed from the medians: adaptation *pays* when the adaptive loop's metric is at least {pays} % lower than \
         the frozen loop's, *costs* when it is as much higher; in the nominal study the two *coincide* when they agree within {coin} %. \
         Bursts as in the rest of the report. Machine-readable: `adaptation.csv`.\n",
        close = plan.close,
        step = plan.step,
        p0 = cold_p0(),
        tol = 100.0 * PE_TOLERANCE,
        from = plan.close + PE_WINDOW,
        wrong = wrong.join(", "),
        dur = d.duration,
        every = d.step_every,
        first = d.first_step,
        int = d.interval,
        pays = 100.0 * PAYS,
        coin = 100.0 * COINCIDE,
    );
}

/// One study's table: bursts, (cold start) the identification time and the
/// prediction-error ratio, and the study's columns, per controller.
fn render_table(
    r: &Results,
    study: Study,
    runs: [&[Measured]; 3],
    times: &[Vec<Option<f64>>],
    reference: &[Measured],
    s: &mut String,
) {
    let mut cols = columns(study, r.drift);
    let _ = writeln!(s, "### {}\n", study.label());
    let mut head = "| controller | bursts |".to_string();
    let mut rule = "|---|---|".to_string();
    if study == Study::ColdStart {
        head.push_str(&format!(
            " identified (s, within {} %) | PE mean square closing→step (× well-identified) |",
            100.0 * PE_TOLERANCE
        ));
        rule.push_str("---|---|");
    }
    for c in &cols {
        head.push_str(&format!(" {} |", c.label));
        rule.push_str("---|");
    }
    let _ = writeln!(s, "{head}\n{rule}");
    for (i, arm) in Arm::ALL.iter().enumerate() {
        let mut row = format!("| {} | {} |", arm.key(), bursts(runs[i]));
        if study == Study::ColdStart {
            let (t, q) = if *arm == Arm::Pi {
                ("–".to_string(), "–".to_string())
            } else {
                (
                    fmt_summary(&Summary::of(times[i].iter().copied()), 2),
                    fmt_summary(&Summary::of(pe_ratios(runs[i], reference)), 2),
                )
            };
            row.push_str(&format!(" {t} | {q} |"));
        }
        for c in &mut cols {
            row.push_str(&format!(
                " {} |",
                fmt_summary(&summ(runs[i], &c.get), c.digits)
            ));
        }
        let _ = writeln!(s, "{row}");
    }
}

/// The note under a study's verdict: the frozen cold start's failure, or
/// the largest per-seed difference between adaptive and frozen.
fn render_note(study: Study, runs: [&[Measured]; 3], times: &[Vec<Option<f64>>], s: &mut String) {
    match study {
        Study::ColdStart => {
            let f = runs[1];
            let limit = f
                .iter()
                .filter(|m| m.outcome.max_input_since_close >= EXCITATION_VOLTAGE_RANGE.1 - 1e-9)
                .count();
            let never = times[1].iter().filter(|t| t.is_none()).count();
            let _ = writeln!(
                s,
                "The loop frozen at θ₀ = 0 (b̂₀ projected to 1e-3, so the law's gain is that of a plant a thousand times weaker than \
                 any fit): {} of {} seeds burst, {limit} reach the excitation's upper limit, median peak \\|y − w\\| since closing {} V, \
                 median largest U_exc since closing {} V. In {never} of {} seeds its prediction error never comes within {} %.\n",
                f.iter().filter(|m| m.outcome.burst).count(),
                f.len(),
                sig(summ(f, |m| Some(m.outcome.peak_since_close)).median),
                sig(summ(f, |m| Some(m.outcome.max_input_since_close)).median),
                f.len(),
                100.0 * PE_TOLERANCE,
            );
        }
        Study::Nominal | Study::WrongPrior | Study::Drift => {
            let (a, f) = (runs[0], runs[1]);
            let diff = |g: fn(&Measured) -> Option<f64>| {
                a.iter()
                    .filter_map(|x| {
                        let y = f.iter().find(|y| y.seed == x.seed)?;
                        Some((g(x)? - g(y)?).abs())
                    })
                    .fold(0.0f64, f64::max)
            };
            let _ = writeln!(
                s,
                "Per seed, the largest \\|adaptive − frozen\\| difference: peak \\|y − w\\| since closing {} V, {} {} {}.\n",
                sig(Some(diff(|m| Some(m.outcome.peak_since_close)))),
                verdict_metric(study).name,
                sig(Some(diff(verdict_metric(study).get))),
                verdict_metric(study).unit,
            );
        }
    }
}

/// Writes `adaptation.csv`: one row per study, controller and metric with
/// `seeds`, `median`, `q25`, `q75`, `min`, `max` and `missing`.
///
/// # Errors
///
/// If the file cannot be written.
pub fn write_csv(path: &Path, r: &Results, plan: &Plan) -> Result<()> {
    let mut w = csv::Writer::from_path(path).map_err(StudyError::csv(path))?;
    w.write_record([
        "study",
        "controller",
        "metric",
        "seeds",
        "median",
        "q25",
        "q75",
        "min",
        "max",
        "missing",
    ])
    .map_err(StudyError::csv(path))?;
    let reference = r.runs(Study::Nominal, Arm::Adaptive).to_vec();
    let f = |v: Option<f64>| v.map_or_else(String::new, |v| format!("{v:?}"));
    for study in Study::ALL {
        for arm in Arm::ALL {
            let runs = r.runs(study, arm);
            let mut rows: Vec<(String, Summary)> = vec![(
                "bursts".to_string(),
                summ(runs, |m| Some(f64::from(u8::from(m.outcome.burst)))),
            )];
            if study == Study::ColdStart && arm != Arm::Pi {
                rows.push((
                    "identified_s".to_string(),
                    Summary::of(identified_times(plan, runs, &reference)),
                ));
                rows.push((
                    "pe_ratio_to_identified".to_string(),
                    Summary::of(pe_ratios(runs, &reference)),
                ));
            }
            for c in columns(study, r.drift) {
                rows.push((c.key, summ(runs, &c.get)));
            }
            for (metric, x) in rows {
                w.write_record([
                    study.key().to_string(),
                    arm.key().to_string(),
                    metric,
                    runs.len().to_string(),
                    f(x.median),
                    f(x.q25),
                    f(x.q75),
                    f(x.min),
                    f(x.max),
                    x.missing.to_string(),
                ])
                .map_err(StudyError::csv(path))?;
            }
        }
    }
    w.flush().map_err(|source| StudyError::Write {
        path: path.to_path_buf(),
        source,
    })
}
