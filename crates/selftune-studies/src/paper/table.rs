//! Summaries over seeds, `table1.csv` and the terminal table.

use std::path::Path;

use crate::{Result, StudyError};
use selftune_sim::sweep::Summary;

use super::exec::{CaseRuns, Outcome};

/// A metric of a run (typed: a misspelt metric does not compile).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Metric {
    /// `|peak y − w|` after the disturbance (V).
    PeakDeviation,
    /// The peak relative to the open-loop deviation.
    RelativePeak,
    /// `max(y − w, 0)` after the disturbance (V).
    Overshoot,
    /// The settling time into ±1 V (s).
    Settling1V,
    /// The settling time into ±`BAND_FRACTION`·(open-loop steady change) (s).
    SettlingRelative,
    /// The largest excitation voltage after the disturbance (V).
    MaxExcitation,
    /// The mean excitation voltage over the last second (V).
    SteadyExcitation,
    /// `∫(y − w)² dt` after the disturbance (V²·s).
    Ise,
    /// `max |y − w|` from the loop's closing on (V).
    PeakSinceClose,
    /// The largest excitation voltage from the loop's closing on (V).
    MaxExcitationSinceClose,
    /// `∫(y − w)² dt` from the loop's closing on (V²·s).
    IseSinceClose,
    /// The largest trace(P) of the run.
    MaxTraceP,
}

impl Metric {
    /// The metrics of issue 7 §3 (and the figures beside them), in CSV order.
    pub const ALL: [Metric; 12] = [
        Metric::PeakDeviation,
        Metric::RelativePeak,
        Metric::Overshoot,
        Metric::Settling1V,
        Metric::SettlingRelative,
        Metric::MaxExcitation,
        Metric::SteadyExcitation,
        Metric::Ise,
        Metric::PeakSinceClose,
        Metric::MaxExcitationSinceClose,
        Metric::IseSinceClose,
        Metric::MaxTraceP,
    ];

    /// The CSV column stem.
    pub fn key(self) -> &'static str {
        match self {
            Metric::PeakDeviation => "peak_deviation_v",
            Metric::RelativePeak => "relative_peak",
            Metric::Overshoot => "overshoot_v",
            Metric::Settling1V => "settling_1v_s",
            Metric::SettlingRelative => "settling_relative_s",
            Metric::MaxExcitation => "max_excitation_v",
            Metric::SteadyExcitation => "steady_excitation_v",
            Metric::Ise => "ise_v2s",
            Metric::PeakSinceClose => "peak_since_close_v",
            Metric::MaxExcitationSinceClose => "max_excitation_since_close_v",
            Metric::IseSinceClose => "ise_since_close_v2s",
            Metric::MaxTraceP => "max_trace_p",
        }
    }

    /// The value of a run (`None` = not settled / not available).
    pub fn get(self, o: &Outcome) -> Option<f64> {
        match self {
            Metric::PeakDeviation => o.metrics.peak_deviation.map(f64::abs),
            Metric::RelativePeak => o.metrics.relative_peak,
            Metric::Overshoot => Some(o.metrics.overshoot),
            Metric::Settling1V => o.metrics.settling_time_absolute,
            Metric::SettlingRelative => o.metrics.settling_time_relative,
            Metric::MaxExcitation => o.metrics.peak_input,
            Metric::SteadyExcitation => o.metrics.steady_input,
            Metric::Ise => Some(o.metrics.ise),
            Metric::PeakSinceClose => Some(o.peak_since_close),
            Metric::MaxExcitationSinceClose => Some(o.max_input_since_close),
            Metric::IseSinceClose => Some(o.ise_since_close),
            Metric::MaxTraceP => o.trace_p_max,
        }
    }
}

/// The summary of a metric over a case's seeds.
pub fn summary(runs: &CaseRuns, metric: Metric) -> Summary {
    summary_of(&runs.outcomes, metric)
}

/// The summary of a metric over outcomes.
pub fn summary_of(outcomes: &[Outcome], metric: Metric) -> Summary {
    Summary::of(outcomes.iter().map(|o| metric.get(o)))
}

/// `median [q25–q75]` with `digits` decimals; unsettled runs counted.
pub fn fmt_summary(s: &Summary, digits: usize) -> String {
    let f = |v: Option<f64>| v.map_or_else(|| "–".to_string(), |v| format!("{v:.digits$}"));
    let mut out = match s.median {
        Some(_) => format!("{} [{}–{}]", f(s.median), f(s.q25), f(s.q75)),
        None => "–".to_string(),
    };
    if s.missing > 0 {
        out.push_str(&format!(" ({} n/a)", s.missing));
    }
    out
}

/// Writes `table1.csv`: one row per configuration and pair, with `seeds`,
/// `bursts` and, per metric, `_median`, `_q25`, `_q75`, `_min`, `_max` and
/// `_missing` (runs where the figure does not exist, e.g. never settled).
///
/// # Errors
///
/// If the file cannot be written.
pub fn write_csv(path: &Path, rows: &[CaseRuns]) -> Result<()> {
    let mut w = csv::Writer::from_path(path).map_err(StudyError::csv(path))?;
    let mut header: Vec<String> = [
        "configuration",
        "case",
        "lambda",
        "rho",
        "sample_time_s",
        "seeds",
        "bursts",
        "seed_comment",
        "seed_overshoot_v",
        "seed_settling_s",
        "seed_max_excitation_v",
        "seed_steady_excitation_v",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for m in Metric::ALL {
        for s in ["median", "q25", "q75", "min", "max", "missing"] {
            header.push(format!("{}_{s}", m.key()));
        }
    }
    w.write_record(&header).map_err(StudyError::csv(path))?;
    let cell = |v: Option<f64>| v.map_or_else(String::new, |v| format!("{v}"));
    for r in rows {
        let pair = r.pair();
        let mut row = vec![
            r.case.config.key().to_string(),
            pair.map_or("", |p| p.case).to_string(),
            format!("{}", r.case.lambda),
            format!("{}", r.case.rho),
            format!("{}", r.case.config.sample_time()),
            r.outcomes.len().to_string(),
            r.bursts().to_string(),
            pair.map_or("", |p| p.comment).to_string(),
            cell(pair.map(|p| p.seed.overshoot)),
            pair.map_or("", |p| p.seed.settling).to_string(),
            cell(pair.and_then(|p| p.seed.spike)),
            cell(pair.and_then(|p| p.seed.steady)),
        ];
        for m in Metric::ALL {
            let s = summary(r, m);
            row.extend([
                cell(s.median),
                cell(s.q25),
                cell(s.q75),
                cell(s.min),
                cell(s.max),
                s.missing.to_string(),
            ]);
        }
        w.write_record(&row).map_err(StudyError::csv(path))?;
    }
    w.flush().map_err(|source| StudyError::Write {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(())
}

/// The Table I comparison as Markdown rows (one table per configuration).
pub fn markdown(rows: &[CaseRuns]) -> String {
    let mut s = String::from(
        "| case | λ | ρ | seed says | seed: overshoot / settling / U_exc | bursts | peak \\|Δy\\| (V) | ×open loop | settling ±1 V (s) | settling ±½·open loop (s) | max U_exc after step (V) | steady U_exc (V) | ISE (V²s) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let Some(p) = r.pair() else { continue };
        let seed_u = match (p.seed.spike, p.seed.steady) {
            (Some(v), _) => format!("spikes {v:.0} V"),
            (None, Some(v)) => format!("settles at {v:.0} V"),
            _ => "–".into(),
        };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {:.0} V / {} s / {} | {}/{} | {} | {} | {} | {} | {} | {} | {} |\n",
            p.case,
            p.lambda,
            p.rho,
            p.comment,
            p.seed.overshoot,
            p.seed.settling,
            seed_u,
            r.bursts(),
            r.outcomes.len(),
            fmt_summary(&summary(r, Metric::PeakDeviation), 2),
            fmt_summary(&summary(r, Metric::RelativePeak), 2),
            fmt_summary(&summary(r, Metric::Settling1V), 2),
            fmt_summary(&summary(r, Metric::SettlingRelative), 2),
            fmt_summary(&summary(r, Metric::MaxExcitation), 1),
            fmt_summary(&summary(r, Metric::SteadyExcitation), 1),
            fmt_summary(&summary(r, Metric::Ise), 3),
        ));
    }
    s
}

/// The table for the terminal.
pub fn terminal(rows: &[CaseRuns]) -> String {
    let mut s = format!(
        "{:<12} {:<4} {:>6} {:>7} {:>7} {:>22} {:>20} {:>20} {:>16}\n",
        "config",
        "case",
        "λ",
        "ρ",
        "bursts",
        "peak |Δy| V",
        "settle ±1 V s",
        "max U_exc V",
        "ISE V²s"
    );
    for r in rows {
        let case = r.pair().map_or("", |p| p.case);
        let short = |metric: Metric, d: usize| {
            let m = summary(r, metric);
            let f = |v: Option<f64>| v.map_or_else(|| "–".to_string(), |v| format!("{v:.d$}"));
            format!("{} [{}–{}]", f(m.median), f(m.q25), f(m.q75))
        };
        s.push_str(&format!(
            "{:<12} {:<4} {:>6} {:>7} {:>7} {:>22} {:>20} {:>20} {:>16}\n",
            r.case.config.key(),
            case,
            r.case.lambda,
            r.case.rho,
            format!("{}/{}", r.bursts(), r.outcomes.len()),
            short(Metric::PeakDeviation, 2),
            short(Metric::Settling1V, 2),
            short(Metric::MaxExcitation, 1),
            short(Metric::Ise, 3),
        ));
    }
    s
}

/// The compact row of figures used by the studies beyond Table I.
pub(super) fn row(label: &str, outcomes: &[Outcome]) -> String {
    let bursts = outcomes.iter().filter(|o| o.burst).count();
    format!(
        "| {label} | {bursts}/{} | {} | {} | {} | {} | {} | {} |\n",
        outcomes.len(),
        fmt_summary(&summary_of(outcomes, Metric::PeakDeviation), 2),
        fmt_summary(&summary_of(outcomes, Metric::Settling1V), 2),
        fmt_summary(&summary_of(outcomes, Metric::SettlingRelative), 2),
        fmt_summary(&summary_of(outcomes, Metric::MaxExcitation), 1),
        fmt_summary(&summary_of(outcomes, Metric::SteadyExcitation), 1),
        fmt_summary(&summary_of(outcomes, Metric::Ise), 3),
    )
}

pub(super) const ROW_HEAD: &str = "| bursts | peak \\|Δy\\| (V) | settling ±1 V (s) | settling ±½·open loop (s) | max U_exc after step (V) | steady U_exc (V) | ISE (V²s) |\n";
pub(super) const ROW_RULE: &str = "|---|---|---|---|---|---|---|";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summaries_print_median_and_quartiles() {
        let s = Summary::of([Some(1.0), Some(2.0), Some(3.0), None]);
        assert_eq!(fmt_summary(&s, 1), "2.0 [1.5–2.5] (1 n/a)");
        assert_eq!(fmt_summary(&Summary::of([None]), 2), "– (1 n/a)");
    }
}
