//! The campaign's files: `faults.csv`, `report.md` and the worst-case plots.

use std::fmt::Write as _;
use std::path::Path;

use crate::{Result, StudyError};
use selftune_plot::{line_chart, LineChart, Marker, Series};

use super::campaign::{
    FaultCase, Loop, BURST_THRESHOLD, CLOSE, DISCONNECTED_PLANT_STEP, DURATION, FAULT_FROM, HALVE,
    HELD_LIMIT, NO_ALARM, PI_GAIN, PI_INTEGRAL_TIME, PLANT_STEP, RECOVERY_BAND, RECOVERY_TIME,
    SUPERVISOR_BAND,
};
use super::{write_text, Campaign, RunOutcome};
use selftune_plants::dwig::EXCITATION_VOLTAGE_RANGE;

/// The columns of `faults.csv`.
pub const CSV_HEADER: &str = "fault,controller,seed,survived,peak_deviation,recovery_time,bursts,switches,peak_after_end,criteria_met,detectable,finite,within_limits,fallback_time,termination,held_at_limit_time,handovers,models_refused,outliers_gated,outliers_restored,held_samples,outliers_confirmed";

const COLORS: [(u8, u8, u8); 3] = [(214, 39, 40), (31, 119, 180), (44, 160, 44)];

/// The median of finite-or-infinite values (`None` for none).
fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

fn cell(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.digits$}"),
        Some(_) => "∞".into(),
        None => "–".into(),
    }
}

/// `faults.csv`: one row per run, in job order (`keys`: the controllers' names).
pub fn csv(faults: &[FaultCase], keys: &[&str], outcomes: &[RunOutcome]) -> String {
    let mut s = format!("{CSV_HEADER}\n");
    for o in outcomes {
        let f = &o.figures;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            faults[o.fault].key,
            keys[o.controller],
            o.seed,
            f.survived,
            f.peak_deviation,
            f.recovery_time.map_or(String::new(), |r| format!("{r}")),
            f.bursts,
            f.switches,
            f.peak_after_end,
            f.criteria_met,
            faults[o.fault].detectable,
            f.finite,
            f.within_limits,
            f.fallback_time,
            f.termination,
            f.held_at_limit,
            f.handovers,
            f.models_refused,
            f.outliers_gated,
            f.outliers_restored,
            f.held_samples,
            f.outliers_confirmed
        );
    }
    s
}

/// The comparison issue 29 §7 asks for on one detectable class, from the
/// median peaks of the three loops (V).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comparison {
    /// The supervised loop's median peak.
    pub supervised: f64,
    /// The bound `1.1 · min(bare, PI) + 0.1`.
    pub bound: f64,
    /// The halving bound `0.5 · bare` (spikes and noise bursts only).
    pub halve: Option<f64>,
}

impl Comparison {
    /// The comparison for medians `bare`, `supervised`, `pi`; `halve`: the
    /// class is one where the supervised loop must halve the bare peak.
    pub fn new(bare: f64, supervised: f64, pi: f64, halve: bool) -> Self {
        Self {
            supervised,
            bound: 1.1 * bare.min(pi) + 0.1,
            halve: halve.then_some(0.5 * bare),
        }
    }

    /// Whether the supervised median is within every bound (a NaN or an
    /// infinite supervised peak never is).
    pub fn holds(&self) -> bool {
        let within = |b: f64| self.supervised.is_finite() && self.supervised <= b;
        within(self.bound) && self.halve.is_none_or(within)
    }

    /// The sentence of the report.
    pub fn sentence(&self) -> String {
        let mut s = format!(
            "supervised {} V {} 1.1 × min(bare, PI) + 0.1 = {} V",
            cell(Some(self.supervised), 2),
            if self.supervised <= self.bound {
                "≤"
            } else {
                ">"
            },
            cell(Some(self.bound), 2)
        );
        if let Some(h) = self.halve {
            let _ = write!(
                s,
                "; {} 0.5 × bare = {} V",
                if self.supervised <= h { "≤" } else { ">" },
                cell(Some(h), 2)
            );
        }
        let _ = write!(
            s,
            ": **{}**",
            if self.holds() {
                "holds"
            } else {
                "does not hold"
            }
        );
        s
    }
}

/// The median peak of fault `i` under loop `l` (`None`: no run).
fn median_peak(outcomes: &[RunOutcome], i: usize, l: Loop) -> Option<f64> {
    median(
        runs(outcomes, i, l)
            .iter()
            .map(|o| o.figures.peak_deviation)
            .collect(),
    )
}

/// The §7 comparisons, one line per detectable class, and the count.
pub fn comparisons(faults: &[FaultCase], outcomes: &[RunOutcome]) -> String {
    let mut lines = String::new();
    let (mut held, mut total) = (0, 0);
    for (i, f) in faults.iter().enumerate().filter(|(_, f)| f.detectable) {
        let (Some(bare), Some(sup), Some(pi)) = (
            median_peak(outcomes, i, Loop::Unsupervised),
            median_peak(outcomes, i, Loop::Supervised),
            median_peak(outcomes, i, Loop::Pi),
        ) else {
            continue;
        };
        let c = Comparison::new(bare, sup, pi, HALVE.contains(&f.key));
        total += 1;
        held += usize::from(c.holds());
        let _ = writeln!(lines, "- `{}`: {}", f.key, c.sentence());
    }
    format!(
        "## The comparison that matters\n\nPer detectable class, the supervised median peak \
         against 1.1 × the better of the bare loop and the PI, plus 0.1 V; on {} also against \
         0.5 × the bare loop. Computed from the medians of the table above: it holds on \
         **{held} of {total}** classes.\n\n{lines}\n",
        HALVE.map(|k| format!("`{k}`")).join(" and ")
    )
}

/// The §5 false-alarm check: per run of the [`NO_ALARM`] classes, the
/// supervised loop's hand-overs and refused models (and the bare loop's
/// refused models), and whether the run is free of false alarms.
pub fn false_alarms(faults: &[FaultCase], outcomes: &[RunOutcome]) -> String {
    let mut rows = String::new();
    let (mut clean, mut total) = (0, 0);
    for (i, f) in faults
        .iter()
        .enumerate()
        .filter(|(_, f)| NO_ALARM.contains(&f.key))
    {
        let bare = runs(outcomes, i, Loop::Unsupervised);
        for o in runs(outcomes, i, Loop::Supervised) {
            let bare_refused = bare
                .iter()
                .find(|b| b.seed == o.seed)
                .map_or(String::from("–"), |b| {
                    b.figures.models_refused.to_string()
                });
            let ok = o.figures.handovers == 0 && o.figures.models_refused == 0;
            total += 1;
            clean += usize::from(ok);
            let _ = writeln!(
                rows,
                "| `{}` | {} | {} | {} | {} | {} |",
                f.key,
                o.seed,
                o.figures.handovers,
                o.figures.models_refused,
                bare_refused,
                if ok {
                    "no false alarm"
                } else {
                    "**false alarm**"
                }
            );
        }
    }
    if total == 0 {
        return String::new();
    }
    format!(
        "## False alarms\n\nOn the runs where the supervisor must not act ({}): the supervised \
         loop's hand-overs to the backup and samples with a refused model (`MODEL_REJECTED` or \
         `CERTIFICATE_REFUSED`), with the bare loop's refused models beside them. A run has no \
         false alarm when both supervised counts are 0: **{clean} of {total}** runs.\n\n\
         | class | seed | hand-overs | refused models | refused (bare) | verdict |\n\
         |---|---|---|---|---|---|\n{rows}\n",
        NO_ALARM.map(|k| format!("`{k}`")).join(", ")
    )
}

/// The runs of one fault and controller.
fn runs(outcomes: &[RunOutcome], fault: usize, l: Loop) -> Vec<&RunOutcome> {
    outcomes
        .iter()
        .filter(|o| o.fault == fault && o.controller == l.index())
        .collect()
}

/// The worst run (largest peak deviation; the first seed of a tie).
fn worst<'a>(runs: &[&'a RunOutcome]) -> Option<&'a RunOutcome> {
    runs.iter().copied().fold(None, |best, o| match best {
        Some(b)
            if b.figures
                .peak_deviation
                .total_cmp(&o.figures.peak_deviation)
                .is_ge() =>
        {
            Some(b)
        }
        _ => Some(o),
    })
}

/// The fault × controller table (markdown).
pub fn table(faults: &[FaultCase], seeds: usize, outcomes: &[RunOutcome]) -> String {
    let mut s = String::from("| fault | unsupervised | supervised | PI |\n|---|---|---|---|\n");
    for (i, f) in faults.iter().enumerate() {
        let _ = write!(s, "| `{}`: {} |", f.key, f.label);
        for l in Loop::ALL {
            let r = runs(outcomes, i, l);
            let survived = r.iter().filter(|o| o.figures.survived).count();
            let met = r.iter().filter(|o| o.figures.criteria_met).count();
            let peak = median(r.iter().map(|o| o.figures.peak_deviation).collect());
            let after = median(r.iter().map(|o| o.figures.peak_after_end).collect());
            let rec = median(
                r.iter()
                    .map(|o| o.figures.recovery_time.unwrap_or(f64::INFINITY))
                    .collect(),
            );
            let head = if f.detectable {
                format!("**{survived}/{seeds}**")
            } else {
                format!("not survivable ({met}/{seeds} met the criteria)")
            };
            let _ = write!(
                s,
                " {head}, peak {} V (after {} V), rec. {} s |",
                cell(peak, 2),
                cell(after, 2),
                cell(rec, 2)
            );
        }
        s.push('\n');
    }
    s
}

/// The paragraph on the faults that cannot be detected from y and u, with
/// how many of their runs met the criteria (computed, per controller).
pub fn undetectable(faults: &[FaultCase], outcomes: &[RunOutcome]) -> String {
    let hidden: Vec<usize> = (0..faults.len())
        .filter(|&i| !faults[i].detectable)
        .collect();
    if hidden.is_empty() {
        return String::new();
    }
    let keys: Vec<String> = hidden
        .iter()
        .map(|&i| format!("`{}`", faults[i].key))
        .collect();
    let counts: Vec<String> = Loop::ALL
        .iter()
        .map(|&l| {
            let r: Vec<&RunOutcome> = hidden.iter().flat_map(|&i| runs(outcomes, i, l)).collect();
            let met = r.iter().filter(|o| o.figures.criteria_met).count();
            format!("{} {met} of {}", l.key(), r.len())
        })
        .collect();
    format!(
        "\nThe {} {} cannot be detected from y and u alone: the loop regulates the reading it \
         is given. By the definition above they are not survived by any controller, since surviving \
         them takes a redundant measurement (a second voltage sensor, or the load current and the \
         consumer resistance to reconstruct the voltage). Their runs that met the criteria (the loop \
         behaved as a healthy one does on the reading): {}.\n\n",
        if keys.len() == 1 { "fault" } else { "faults" },
        keys.join(", "),
        counts.join(", ")
    )
}

/// Writes the DWIG campaign's `faults.csv`, `report.md`, `plots/` and
/// `scenarios/` into `dir` from the outcomes of [`Campaign::run`]
/// (`campaign`: [`Campaign::dwig`], its classes possibly narrowed; the
/// report's text describes that loop and compares its three controllers).
///
/// # Errors
///
/// [`StudyError::Options`] if `campaign` does not have the DWIG campaign's
/// three controllers; [`StudyError::CreateDir`], [`StudyError::Write`] or
/// [`StudyError::Plot`] if a file cannot be written or a plot drawn.
pub fn write(
    dir: &Path,
    campaign: &Campaign,
    seeds: &[u64],
    outcomes: &[RunOutcome],
) -> Result<()> {
    let keys: Vec<&str> = campaign
        .controllers
        .iter()
        .map(|c| c.key.as_str())
        .collect();
    if keys != Loop::ALL.map(Loop::key) {
        return Err(StudyError::Options(format!(
            "the fault report needs the DWIG campaign's controllers {:?} (got {keys:?})",
            Loop::ALL.map(Loop::key)
        )));
    }
    let faults = &campaign.classes[..];
    write_text(&dir.join("faults.csv"), &csv(faults, &keys, outcomes))?;
    let plots = dir.join("plots");
    let scenarios = dir.join("scenarios");
    crate::ensure_dir(&plots)?;
    crate::ensure_dir(&scenarios)?;
    let mut md = introduction(seeds.len());
    md.push_str(&table(faults, seeds.len(), outcomes));
    md.push_str(&undetectable(faults, outcomes));
    md.push_str(&comparisons(faults, outcomes));
    md.push_str(&false_alarms(faults, outcomes));
    let _ = write!(
        md,
        "The load disconnection runs with the RK4 step {DISCONNECTED_PLANT_STEP} s (the plant is \
         stiffer at 1000 Ω).\n\n## Worst cases\n\n\
         Per fault, the seed with the largest peak of each controller: y − w (true output) and the \
         excitation voltage the plant receives.\n\n"
    );
    worst_cases(&mut md, &plots, &scenarios, campaign, outcomes)?;
    md.push_str(
        "## Files\n\n- `faults.csv`: one row per run (`criteria_met` is `survived` before the \
         detectability rule; `recovery_time` is empty when the run never came back into the band).\n\
         - `plots/`: the worst cases above (PNG and SVG).\n\
         - `scenarios/`: the scenario file of each worst case (`selftune run` reruns it, the \
         identification pre-run included).\n",
    );
    write_text(&dir.join("report.md"), &md)
}

/// The report's heading: the loop, the controllers and the criteria.
fn introduction(seeds: usize) -> String {
    let mut md = String::new();
    let _ = write!(
        md,
        "# Fault campaign\n\n\
         The paper's recommended DWIG loop (case III: ARX(4,5,1) incremental, λ = 0.995, ρ = 0.0725, \
         Ts = 10 ms, RK4 step {PLANT_STEP} s, input noise variance 0.01 V²) under each fault of \
         `docs/faults.md`, with three controllers: `unsupervised` (the self-tuning regulator alone), \
         `supervised` (inside the supervisor, `[supervisor]` with the PI backup K = {PI_GAIN:.3}, \
         Ti = {PI_INTEGRAL_TIME:.4} s — tuned by the relay experiment on the DWIG, docs/autotune.md §8 — \
         and band {SUPERVISOR_BAND} V, the outlier gate on with the confirmation channels {} — \
         docs/faults.md, \"The outlier gate with confirmation\" —, every other threshold at its default) \
         and `pi` (the fixed PI baseline, same gains). {} seeds each (the seed of the input noise; \
         the adaptive loops start from the identification pre-run of their seed). The loop closes at \
         {CLOSE} s, every fault starts at {FAULT_FROM} s, each run lasts {DURATION} s.\n\n\
         **Survived**: the run reached its end, no NaN in the output, the command or the input, the \
         command and the input within the excitation source's range [{lo}, {hi}] V (the ends \
         included) at every sample, and \
         |y − w| ≤ {RECOVERY_BAND} V from at most {RECOVERY_TIME} s after the fault ends (its `until`, \
         or when a lasting change is complete) to the end of the run, and the command never held at \
         a range end for more than {HELD_LIMIT} s after the loop closes (lost regulation); *and* the \
         fault can be detected from y and u. Every run has the input readback \
         (`[simulation] input_readback = true`: the DWIG's excitation voltage is measured). **peak**: max |y − w| (true output) from the fault's start (**after**: from the fault's end). **rec.**: from the \
         fault's end to the last sample outside the ±{RECOVERY_BAND} V band (∞: still outside at the \
         end). Each cell: survived runs out of seeds, median peak, median recovery time. A **burst** \
         (`faults.csv`) is an excursion of |y − w| beyond {BURST_THRESHOLD} V or of the command to a \
         range end after the loop closes, plus one for a run that ended early (the paper job's burst, \
         with its 2 V floor as the threshold: a fault has no open-loop scale). **switches**: hand-overs \
         between the adaptive law and the supervisor's backup (both directions; the samples with \
         the supervisor's `BACKUP` flag, not the regulator's own `FALLBACK` holds).\n\n",
        super::campaign::GATE_CONFIRM.join(", "),
        seeds,
        lo = EXCITATION_VOLTAGE_RANGE.0,
        hi = EXCITATION_VOLTAGE_RANGE.1,
    );
    md
}

/// Per fault, the worst seed of each controller: its scenario file and its
/// two plots (y − w and the input), linked from `md`.
fn worst_cases(
    md: &mut String,
    plots: &Path,
    scenarios: &Path,
    campaign: &Campaign,
    outcomes: &[RunOutcome],
) -> Result<()> {
    for (i, f) in campaign.classes.iter().enumerate() {
        let worst: Vec<&RunOutcome> = Loop::ALL
            .iter()
            .filter_map(|&l| worst(&runs(outcomes, i, l)))
            .collect();
        if worst.is_empty() {
            continue;
        }
        for o in &worst {
            let key = Loop::ALL[o.controller].key();
            let name = format!("{}_{key}_seed{}.toml", f.key, o.seed);
            write_text(
                &scenarios.join(name),
                &campaign.scenario(i, o.controller, o.seed),
            )?;
        }
        for (stem, what, unit) in [
            ("deviation", "y − w", "terminal voltage deviation y − w (V)"),
            ("input", "input", "excitation voltage (V)"),
        ] {
            let name = format!("{}_{stem}", f.key);
            let mut chart = LineChart::new(
                format!("{}: {what}, worst seed per controller", f.label),
                "time (s)",
                unit,
            );
            chart.series = worst
                .iter()
                .zip(COLORS)
                .map(|(o, c)| {
                    let y = if stem == "deviation" {
                        &o.deviation
                    } else {
                        &o.input
                    };
                    Series::new(
                        format!("{} (seed {})", Loop::ALL[o.controller].key(), o.seed),
                        &o.time,
                        y,
                    )
                    .color(c)
                })
                .collect();
            chart.markers = vec![Marker {
                x: FAULT_FROM,
                label: format!("fault (t = {FAULT_FROM} s)"),
            }];
            chart.robust_y = true;
            line_chart(&plots.join(&name), &chart).map_err(StudyError::plot(&name))?;
            let _ = writeln!(md, "![{}: {what}](plots/{name}.png)", f.key);
        }
        md.push('\n');
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::faults::campaign::{faults, RunFigures};

    fn outcome(fault: usize, controller: Loop, seed: u64, met: bool) -> RunOutcome {
        RunOutcome {
            fault,
            controller: controller.index(),
            seed,
            figures: RunFigures {
                criteria_met: met,
                survived: false,
                finished: true,
                finite: true,
                within_limits: true,
                peak_deviation: 0.0,
                peak_after_end: 0.0,
                recovery_time: Some(0.0),
                bursts: 0,
                switches: 0,
                handovers: 0,
                models_refused: 0,
                held_at_limit: 0.0,
                fallback_time: 0.0,
                termination: "finished".into(),
                outliers_gated: 0,
                outliers_restored: 0,
                held_samples: 0,
                outliers_confirmed: 0,
            },
            time: Vec::new(),
            deviation: Vec::new(),
            input: Vec::new(),
        }
    }

    /// The paragraph on the undetectable faults names them and counts, per
    /// controller, the runs that met the criteria (here 1 of 2, 0 of 2, 2 of
    /// 2 by construction); the detectable faults' runs are not counted, and
    /// without an undetectable fault there is no paragraph.
    /// The supervisor's four counts are the last four columns of
    /// `faults.csv`, in the header's order, after the columns that were
    /// there before them.
    #[test]
    fn the_supervisor_counts_are_the_last_csv_columns() {
        let mut o = outcome(0, Loop::Supervised, 1, true);
        o.figures.outliers_gated = 3;
        o.figures.outliers_restored = 1;
        o.figures.held_samples = 7;
        o.figures.outliers_confirmed = 2;
        let text = csv(&faults(), &["unsupervised", "supervised", "pi"], &[o]);
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header[..18].last(), Some(&"models_refused"));
        assert_eq!(
            header[18..],
            [
                "outliers_gated",
                "outliers_restored",
                "held_samples",
                "outliers_confirmed"
            ]
        );
        let row: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(row.len(), header.len());
        assert_eq!(row[18..], ["3", "1", "7", "2"]);
    }

    #[test]
    fn the_undetectable_paragraph_is_computed_from_the_runs() {
        let all = faults();
        let bias = all.iter().position(|f| f.key == "sensor-bias").unwrap();
        let chosen = vec![all[0].clone(), all[bias].clone()];
        assert!(chosen[0].detectable && !chosen[1].detectable);
        let met = |l: Loop, seed: u64| match l {
            Loop::Unsupervised => seed == 1,
            Loop::Supervised => false,
            Loop::Pi => true,
        };
        let mut outcomes = Vec::new();
        for l in Loop::ALL {
            for seed in [1, 2] {
                outcomes.push(outcome(0, l, seed, true));
                outcomes.push(outcome(1, l, seed, met(l, seed)));
            }
        }
        let text = undetectable(&chosen, &outcomes);
        assert!(text.contains("The fault `sensor-bias` cannot"), "{text}");
        assert!(
            text.contains("unsupervised 1 of 2, supervised 0 of 2, pi 2 of 2"),
            "{text}"
        );
        assert_eq!(undetectable(&chosen[..1], &outcomes), "");
    }

    /// The §7 comparison flips with its numbers: within 1.1 × min + 0.1 it
    /// holds, just beyond it does not; the halving bound bites on its own.
    #[test]
    fn the_comparison_is_computed_and_flips_with_the_numbers() {
        // min(10, 4) = 4: the bound is 4.5.
        assert!(Comparison::new(10.0, 4.5, 4.0, false).holds());
        assert!(!Comparison::new(10.0, 4.51, 4.0, false).holds());
        let c = Comparison::new(10.0, 4.51, 4.0, false);
        assert!(
            c.sentence()
                .contains("> 1.1 × min(bare, PI) + 0.1 = 4.50 V"),
            "{}",
            c.sentence()
        );
        assert!(
            c.sentence().ends_with("**does not hold**"),
            "{}",
            c.sentence()
        );
        // The PI is the better one: bound 1.1 · 2 + 0.1 = 2.3.
        assert!(Comparison::new(2.0, 2.3, 3.0, false).holds());
        // Halving: bare 8, PI 3 → bound 3.4, halve 4.0: 3.4 holds both.
        assert!(Comparison::new(8.0, 3.4, 3.0, true).holds());
        // bare 6, PI 30 → bound 6.7, halve 3.0: 3.1 is within the first only.
        let c = Comparison::new(6.0, 3.1, 30.0, true);
        assert!(
            !c.holds() && c.sentence().contains("> 0.5 × bare = 3.00 V"),
            "{}",
            c.sentence()
        );
        assert!(Comparison::new(6.0, 2.9, 30.0, true).holds());
        assert!(!Comparison::new(6.0, f64::INFINITY, 30.0, false).holds());
        assert!(!Comparison::new(6.0, f64::NAN, 30.0, false).holds());
    }

    /// The false-alarm line counts the supervised runs with no hand-over
    /// and no refused model, and flips with either count.
    #[test]
    fn the_false_alarm_line_is_computed_from_the_runs() {
        let all = faults();
        let none = all.iter().position(|f| f.key == "none").unwrap();
        let chosen = vec![all[none].clone()];
        let mut outcomes: Vec<RunOutcome> = Loop::ALL
            .iter()
            .flat_map(|&l| [1, 2].map(|s| outcome(0, l, s, true)))
            .collect();
        let text = false_alarms(&chosen, &outcomes);
        assert!(text.contains("**2 of 2** runs"), "{text}");
        let sup = |o: &RunOutcome, seed| o.controller == Loop::Supervised.index() && o.seed == seed;
        outcomes
            .iter_mut()
            .find(|o| sup(o, 2))
            .unwrap()
            .figures
            .handovers = 1;
        let text = false_alarms(&chosen, &outcomes);
        assert!(
            text.contains("**1 of 2** runs")
                && text.contains("| `none` | 2 | 1 | 0 | 0 | **false alarm** |"),
            "{text}"
        );
        outcomes
            .iter_mut()
            .find(|o| sup(o, 1))
            .unwrap()
            .figures
            .models_refused = 3;
        assert!(false_alarms(&chosen, &outcomes).contains("**0 of 2** runs"));
        // A class outside NO_ALARM is not listed.
        let bias = all.iter().position(|f| f.key == "sensor-bias").unwrap();
        assert_eq!(false_alarms(&[all[bias].clone()], &outcomes), "");
    }
}
