//! Section 5b of the report: the relay-tuned PI (`crate::relay_pi::tuned`)
//! beside the hand gains it replaced (`crate::relay_pi::HAND`), over the same
//! seeds, disturbances and operating points, with a verdict computed from the
//! numbers in the table.
//!
//! **The rule.** For each row (a disturbance at an operating point) the two
//! sides are compared by their burst counts first: fewer bursts is better.
//! With equal counts, by the medians of the peak `|Δy|` and of the ISE
//! (`paper::table::Metric::{PeakDeviation, Ise}`, the outcomes of
//! `paper::exec::outcome`): a side is *better* when neither median is
//! higher and at least one is lower by more than [`TIE`] (relative),
//! *worse* the other way round, *the same* when both are within [`TIE`],
//! and *mixed* when one median is lower and the other higher (or one is
//! missing). The overall verdict: the relay-tuned PI is better when it is
//! better or the same in every row and better in at least one; worse
//! symmetrically; the same when every row is the same; otherwise mixed.

use std::fmt::Write as _;

use super::exec::Outcome;
use super::setup::op_label;
use super::table::{summary_of, Metric};
use super::Results;
use crate::relay_pi::{TunedPi, FINE_SAMPLE_TIME, HAND, LOOP_SAMPLE_TIME};

/// Medians closer than this (relative) count as equal.
pub const TIE: f64 = 0.01;

/// One side of a row: bursts and medians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Side {
    /// Runs with a burst.
    pub bursts: usize,
    /// Runs.
    pub runs: usize,
    /// The median peak `|Δy|` after the disturbance, V.
    pub peak: Option<f64>,
    /// The median ISE after the disturbance, V²s.
    pub ise: Option<f64>,
}

impl Side {
    /// The side of `outcomes`.
    pub fn of(outcomes: &[Outcome]) -> Self {
        Self {
            bursts: outcomes.iter().filter(|o| o.burst).count(),
            runs: outcomes.len(),
            peak: summary_of(outcomes, Metric::PeakDeviation).median,
            ise: summary_of(outcomes, Metric::Ise).median,
        }
    }
}

/// How the relay-tuned side of a row compares with the hand gains.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Better (see the [module](self)).
    Better,
    /// Worse.
    Worse,
    /// Within [`TIE`] on both medians, the same bursts.
    Same,
    /// One median lower, the other higher, or a median missing.
    Mixed,
}

impl Verdict {
    /// The word in the table.
    pub fn word(self) -> &'static str {
        match self {
            Verdict::Better => "better",
            Verdict::Worse => "worse",
            Verdict::Same => "the same",
            Verdict::Mixed => "mixed",
        }
    }
}

/// `−1` when `a` is lower than `b` by more than [`TIE`] (relative), `+1`
/// when higher, 0 within it.
fn order(a: f64, b: f64) -> i8 {
    let scale = a.abs().max(b.abs());
    if (a - b).abs() <= TIE * scale {
        0
    } else if a < b {
        -1
    } else {
        1
    }
}

/// The row's verdict for `tuned` against `hand` (see the [module](self)).
pub fn compare(tuned: Side, hand: Side) -> Verdict {
    // Burst fractions, compared without division: b_t/n_t against b_h/n_h.
    let (bt, bh) = (tuned.bursts * hand.runs, hand.bursts * tuned.runs);
    if bt != bh {
        return if bt < bh {
            Verdict::Better
        } else {
            Verdict::Worse
        };
    }
    let (Some(pt), Some(ph), Some(it), Some(ih)) = (tuned.peak, hand.peak, tuned.ise, hand.ise)
    else {
        return Verdict::Mixed;
    };
    match (order(pt, ph), order(it, ih)) {
        (0, 0) => Verdict::Same,
        (p, i) if p <= 0 && i <= 0 => Verdict::Better,
        (p, i) if p >= 0 && i >= 0 => Verdict::Worse,
        _ => Verdict::Mixed,
    }
}

/// The overall verdict of the rows (see the [module](self)).
pub fn overall(rows: &[Verdict]) -> Verdict {
    let has = |v: Verdict| rows.contains(&v);
    if rows.is_empty() || has(Verdict::Mixed) || (has(Verdict::Better) && has(Verdict::Worse)) {
        Verdict::Mixed
    } else if has(Verdict::Better) {
        Verdict::Better
    } else if has(Verdict::Worse) {
        Verdict::Worse
    } else {
        Verdict::Same
    }
}

/// The sentence of the overall verdict.
pub fn sentence(v: Verdict, rows: &[Verdict]) -> String {
    let count = |x: Verdict| rows.iter().filter(|&&r| r == x).count();
    let tally = format!(
        "better in {}, worse in {}, the same in {}, mixed in {} of {} rows",
        count(Verdict::Better),
        count(Verdict::Worse),
        count(Verdict::Same),
        count(Verdict::Mixed),
        rows.len()
    );
    let head = match v {
        Verdict::Better => {
            "the relay-tuned PI is at least as good as the hand gains in every row and better in some"
        }
        Verdict::Worse => {
            "the relay-tuned PI is no better than the hand gains in any row and worse in some"
        }
        Verdict::Same => "the relay-tuned PI and the hand gains perform the same",
        Verdict::Mixed => "neither gain set is better in every row",
    };
    format!("**Verdict: {head}** ({tally}).")
}

fn fmt(x: Option<f64>, digits: usize) -> String {
    x.map_or_else(|| "–".to_string(), |v| format!("{v:.digits$}"))
}

/// How the gains were found, for the report.
fn provenance(t: &TunedPi, s: &mut String) {
    let lr = &t.loop_rate;
    let spp = lr
        .samples_per_period
        .map_or_else(|| "–".to_string(), |v| format!("{v:.1}"));
    let _ = write!(
        s,
        "The gains come from a relay experiment the job runs on the DWIG (`relay_pi` in selftune-cli; d = 60 V, bias d/4, \
         hysteresis 2 V, tolerance 5 %, the moving-RMS sensor, measurement noise 0.01 V², seed 1). At the loop's own \
         Ts = {} ms the relay oscillates at {spp} samples a period (amplitude {:.2} V) — the discrete loop's limit cycle, \
         hold and sampling included, quantized to whole samples — and the auto-tuner ",
        LOOP_SAMPLE_TIME * 1e3,
        lr.amplitude
    );
    match (&lr.refusal, lr.committed) {
        (Some(why), _) => {
            let _ = write!(s, "refuses it: {why}. ");
        }
        (None, Some(g)) => {
            let _ = write!(
                s,
                "certifies K = {:.3}, Ti = {:.4} s there, used as they are. ",
                g.kp, g.ti
            );
        }
        (None, None) => {
            let _ = write!(s, "did not finish. ");
        }
    }
    if let Some(f) = &t.fine {
        let r = &f.relay;
        let (re, im) = r.nyquist_point();
        let c = &f.certificate;
        let _ = write!(
            s,
            "So the experiment runs at Ts = {} ms: a = {:.2} V, Tu = {:.1} ms ({:.0} samples), Ku = {:.2}, Nyquist point \
             {re:.4} {im:+.4}i at {:.1} rad/s, static gain {}; the FOPDT fit K = {:.3}, T = {:.1} ms, L = {:.1} ms (AMIGO PI \
             for a 1 ms loop: K = {:.3}, Ti = {:.4} s). For the {} ms loop the hold adds Ts/2 to the dead time (L = {:.1} ms); \
             AMIGO PI on that model: **K = {:.3}, Ti = {:.4} s**, certified at Ts = {} ms against the model and the measured \
             point seen through the hold, (1 − e^{{−iωTs}})/(iωTs): gain margin {:.2}, phase margin {:.1}°, Ms {:.2}, at the measured point {:.2} (limit 2.0).",
            FINE_SAMPLE_TIME * 1e3,
            r.amplitude,
            r.period * 1e3,
            r.period / FINE_SAMPLE_TIME,
            r.ultimate_gain(),
            r.frequency(),
            fmt(r.static_gain(), 3),
            f.model.gain(),
            f.model.time_constant().unwrap_or(f64::NAN) * 1e3,
            f.model.dead_time() * 1e3,
            f.at_fine_rate.kp,
            f.at_fine_rate.ti,
            LOOP_SAMPLE_TIME * 1e3,
            f.design_model.dead_time() * 1e3,
            t.gains.kp,
            t.gains.ti,
            LOOP_SAMPLE_TIME * 1e3,
            c.gain_margin,
            c.phase_margin_deg,
            c.max_sensitivity,
            c.measured_point_sensitivity
        );
    }
}

/// Section 5b.
pub fn section(r: &Results, s: &mut String) {
    let _ = writeln!(s, "\n## 5b. The relay-tuned PI against the hand gains\n");
    provenance(r.tuned, s);
    let _ = writeln!(
        s,
        "\n\nBoth PIs run the same seeds, disturbances and operating points (the hand gains: K = {}, Ti = {} s). Medians \
         from the disturbance on; a row's verdict compares bursts first, then the two medians (differences within {:.0} % \
         count as equal).\n\n\
         | disturbance, operating point | bursts relay / hand | peak \\|Δy\\| (V) relay / hand | ISE (V²s) relay / hand | relay-tuned is |\n\
         |---|---|---|---|---|",
        HAND.kp,
        HAND.ti,
        TIE * 100.0
    );
    let mut verdicts = Vec::new();
    for ((d, op, tuned), (dh, oph, hand)) in r.pi_runs.iter().zip(&r.hand_runs) {
        if (d, op) != (dh, oph) {
            continue;
        }
        let (t, h) = (Side::of(tuned), Side::of(hand));
        let v = compare(t, h);
        verdicts.push(v);
        let _ = writeln!(
            s,
            "| {}, {} | {}/{} / {}/{} | {} / {} | {} / {} | {} |",
            d.label(&r.plan),
            op_label(*op),
            t.bursts,
            t.runs,
            h.bursts,
            h.runs,
            fmt(t.peak, 3),
            fmt(h.peak, 3),
            fmt(t.ise, 4),
            fmt(h.ise, 4),
            v.word()
        );
    }
    let _ = writeln!(s, "\n{}", sentence(overall(&verdicts), &verdicts));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn side(bursts: usize, peak: f64, ise: f64) -> Side {
        Side {
            bursts,
            runs: 20,
            peak: Some(peak),
            ise: Some(ise),
        }
    }

    /// The verdict follows the numbers: swapping the sides flips it; bursts
    /// decide before the medians; a 0.5 % difference is a tie, a 5 % one is
    /// not; a lower peak with a higher ISE is mixed; a missing median is mixed.
    #[test]
    fn the_verdict_flips_with_the_numbers() {
        let good = side(0, 0.50, 0.10);
        let bad = side(0, 0.60, 0.12);
        assert_eq!(compare(good, bad), Verdict::Better);
        assert_eq!(compare(bad, good), Verdict::Worse);
        // Bursts first: fewer bursts win even with larger medians.
        assert_eq!(
            compare(side(1, 0.4, 0.05), side(0, 0.6, 0.2)),
            Verdict::Worse
        );
        assert_eq!(
            compare(side(0, 0.6, 0.2), side(1, 0.4, 0.05)),
            Verdict::Better
        );
        // Fractions, not counts: 1/10 is fewer than 3/20.
        let ten = Side {
            runs: 10,
            ..side(1, 0.5, 0.1)
        };
        assert_eq!(compare(ten, side(3, 0.5, 0.1)), Verdict::Better);
        assert_eq!(compare(ten, side(2, 0.5, 0.1)), Verdict::Same);
        // Ties.
        assert_eq!(
            compare(side(0, 0.5, 0.1), side(0, 0.5025, 0.1)),
            Verdict::Same
        );
        assert_eq!(
            compare(side(0, 0.5, 0.1), side(0, 0.525, 0.1)),
            Verdict::Better
        );
        assert_eq!(
            compare(side(0, 0.5, 0.1), side(0, 0.5, 0.105)),
            Verdict::Better
        );
        // Mixed.
        assert_eq!(
            compare(side(0, 0.4, 0.2), side(0, 0.5, 0.1)),
            Verdict::Mixed
        );
        let missing = Side { ise: None, ..good };
        assert_eq!(compare(missing, bad), Verdict::Mixed);
    }

    #[test]
    fn the_overall_verdict_needs_every_row() {
        use Verdict::*;
        assert_eq!(overall(&[Better, Same, Better]), Better);
        assert_eq!(overall(&[Worse, Same]), Worse);
        assert_eq!(overall(&[Same, Same]), Same);
        assert_eq!(overall(&[Better, Worse]), Mixed);
        assert_eq!(overall(&[Better, Mixed]), Mixed);
        assert_eq!(overall(&[]), Mixed);
        let s = sentence(overall(&[Better, Same]), &[Better, Same]);
        assert!(
            s.contains("at least as good") && s.contains("better in 1, worse in 0, the same in 1"),
            "{s}"
        );
        let s = sentence(overall(&[Worse]), &[Worse]);
        assert!(s.contains("no better"), "{s}");
    }
}
