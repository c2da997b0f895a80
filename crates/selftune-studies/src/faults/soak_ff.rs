//! The measured torque fed forward on the soak's changes (issue 30 §4):
//! `selftune faults --soak --feedforward`.
//!
//! `selftune paper` §8 ([`crate::paper`]'s feedforward study) compares the
//! paper's one +10 % torque step with and without the torque fed forward.
//! This is the same comparison on the soak's changes: every 10 minutes a
//! torque (×[0.9, 1.1]) or a load (R_c ×[0.8, 1.25]) change drawn per seed
//! ([`schedule`](super::soak::schedule)), over hours, adaptive throughout.
//!
//! # The loops
//!
//! Besides the soak's own loops ([`LOOPS`](super::soak::LOOPS): the
//! recommended loop, unsupervised and supervised), three loops of
//! [`MisoLoop::ALL`], each the soak's unsupervised scenario (the same seed,
//! noise, readback and changes) with the estimator and pre-run of
//! `examples/scenarios/dwig_torque_feedforward.toml` (§8's feedforward file):
//!
//! - **MISO, torque not given** ([`MisoLoop::NotGiven`]): `A Δy = B Δu +
//!   D ΔT_m + e`, `inputs = ["u", "torque"]`, `nb = [5, 2]`, `nk = [1, 0]`,
//!   the pre-run with a ±[`DISTURBANCE_AMPLITUDE`] PRBS on the torque, and the
//!   measured-signal channel off (the law holds `T_m` at its first value):
//!   §8's control;
//! - **MISO, torque fed forward** ([`MisoLoop::Feedforward`]): the same with
//!   the channel on — the GMV law cancels the predictable part of `D̂ v`;
//! - **MISO, torque and load fed forward** ([`MisoLoop::FeedforwardLoad`]):
//!   `inputs = ["u", "torque", "load"]`, `nb = [5, 2, 2]`, `nk = [1, 0, 0]`,
//!   the pre-run's PRBS on both (the same amplitude in each signal's units:
//!   1.8 N·m is 5 % of T_m, 1.8 Ω is 5.6 % of R_c). The torque cannot tell
//!   the law anything about a load change; only a measured load can.
//!
//! # Why inside the soak, and why behind a flag
//!
//! Inside the soak, because the comparison is the soak's changes: the same
//! schedule, seeds and noise, the soak's unsupervised run as the recommended
//! reference (not run twice), and the soak's burst and blow-up count applied
//! to the new loops too, so a feedforward that destabilized a 4-hour run
//! would show. Behind `--feedforward`, because the three loops cost about
//! 1.1–1.5× the soak's CPU again (1 h × 20 seeds, release, a shared 2-core
//! machine: 223 s of CPU with the flag, 89–107 s without), and the soak without the flag — what `.ci/run`'s CLI
//! test runs — stays what it was: the same files, byte for byte, at the same
//! cost.
//!
//! # The figures of a change
//!
//! §8's figures (`figures_from` of `paper/feedforward.rs`): from the change's time `c` on, over
//! [`SPAN`] (§8's span, its run's end minus its step: 10 s), of the
//! measurement's `y − w`: the peak of `|y − w|`, the ISE `Σ (y − w)² T_s`,
//! and the settling time, the last time in the span the 0.1 s moving mean of
//! `y − w` is outside ±0.05 V (§8's `SETTLE_BAND`), minus `c`. The runs keep no trace:
//! an observer keeps the samples of `[c − PRE, c + SPAN]` (the moving mean
//! reads 0.1 s back) and measures them when the span is over. A change whose
//! span the run does not reach has no figures.
//!
//! # The verdict
//!
//! Per change kind (torque, load) and comparison `a − b`, the paired
//! differences of a figure over every change of that kind on every seed
//! (same seed, same change). With `q₁, m, q₃` their quartiles and median
//! ([`quantiles`]), `a` **lowers** the figure when `q₃ < 0` (at least three
//! changes in four lower) and `m < −min`; it **raises** it when `q₁ > 0` and
//! `m > min`; otherwise there is **no clear difference** ([`judge`]). `min` is
//! §8's `MIN_EFFECT` (2 mV) for the peak and 0 for the ISE. The changes of
//! one run are not independent samples (a run carries its model from one to
//! the next), which is why the rule asks for a majority of the changes and
//! not a standard error.

use std::fmt::Write as _;

use super::campaign::Loop;
use std::path::Path;

use super::soak::{self, table_row, SoakLoop, SoakRun, SoakStats, TABLE_HEADER};
pub use super::soak_change::{
    ChangeFigures, ChangeKind, MisoLoop, DISTURBANCE_AMPLITUDE, PRE, SPAN,
};
use super::write_text;
use crate::paper::feedforward::{MIN_EFFECT, SETTLE_BAND};
use crate::{Progress, Result};

/// The 25 %, 50 % and 75 % quantiles of `v` (linear interpolation between
/// the order statistics, as R's type 7); NaN for an empty `v`.
pub fn quantiles(v: &[f64]) -> (f64, f64, f64) {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let q = |p: f64| -> f64 {
        if s.is_empty() {
            return f64::NAN;
        }
        let h = p * (s.len() - 1) as f64;
        let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
        s[lo] + (h - lo as f64) * (s[hi] - s[lo])
    };
    (q(0.25), q(0.5), q(0.75))
}

/// What a comparison `a − b` shows (see the [module](self)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Effect {
    /// `a` lowers the figure.
    Lowers,
    /// `a` raises the figure.
    Raises,
    /// Neither.
    Unclear,
}

/// The verdict on paired differences `a − b` of a figure with the smallest
/// effect `min` (see the [module](self)); [`Effect::Unclear`] for none.
pub fn judge(diffs: &[f64], min: f64) -> Effect {
    let (q1, m, q3) = quantiles(diffs);
    if q3 < 0.0 && m < -min {
        Effect::Lowers
    } else if q1 > 0.0 && m > min {
        Effect::Raises
    } else {
        Effect::Unclear
    }
}

/// The loops of the comparison tables, in report order.
const COMPARED: [SoakLoop; 4] = [
    SoakLoop::Campaign(Loop::Unsupervised),
    SoakLoop::Miso(MisoLoop::NotGiven),
    SoakLoop::Miso(MisoLoop::Feedforward),
    SoakLoop::Miso(MisoLoop::FeedforwardLoad),
];

fn label(l: SoakLoop) -> &'static str {
    match l {
        SoakLoop::Campaign(Loop::Unsupervised) => "recommended (the soak's unsupervised loop)",
        SoakLoop::Campaign(_) => "",
        SoakLoop::Miso(MisoLoop::NotGiven) => "MISO, torque not given",
        SoakLoop::Miso(MisoLoop::Feedforward) => "MISO, torque fed forward",
        SoakLoop::Miso(MisoLoop::FeedforwardLoad) => "MISO, torque and load fed forward",
    }
}

/// The comparisons `a − b`, in report order: `(name, a, b)`.
const COMPARISONS: [(&str, SoakLoop, SoakLoop); 4] = [
    (
        "torque fed forward − not given",
        SoakLoop::Miso(MisoLoop::Feedforward),
        SoakLoop::Miso(MisoLoop::NotGiven),
    ),
    (
        "torque fed forward − recommended",
        SoakLoop::Miso(MisoLoop::Feedforward),
        SoakLoop::Campaign(Loop::Unsupervised),
    ),
    (
        "torque and load fed forward − torque fed forward",
        SoakLoop::Miso(MisoLoop::FeedforwardLoad),
        SoakLoop::Miso(MisoLoop::Feedforward),
    ),
    (
        "torque and load fed forward − recommended",
        SoakLoop::Miso(MisoLoop::FeedforwardLoad),
        SoakLoop::Campaign(Loop::Unsupervised),
    ),
];

/// The paired differences of one comparison on one kind of change.
#[derive(Debug, Clone, PartialEq)]
pub struct Paired {
    /// The kind of change.
    pub kind: ChangeKind,
    /// The index into the comparisons (`0` torque fed forward − not given,
    /// `1` − recommended, `2` torque and load − torque, `3` torque and load −
    /// recommended).
    pub comparison: usize,
    /// Per figure (peak V, ISE V²·s, settling s) the differences `a − b`,
    /// one per change measured in both runs.
    pub diffs: [Vec<f64>; 3],
}

/// The figures of the changes of `kind` of loop `l` over the runs: one
/// `Vec` per figure.
fn pooled(runs: &[(u64, SoakLoop, &SoakRun)], l: SoakLoop, kind: ChangeKind) -> [Vec<f64>; 3] {
    let mut out: [Vec<f64>; 3] = Default::default();
    for (_, _, r) in runs.iter().filter(|x| x.1 == l) {
        for f in r
            .changes
            .iter()
            .filter(|c| ChangeKind::of(c.signal) == Some(kind))
            .filter_map(|c| c.figures)
        {
            for j in 0..3 {
                out[j].push(f[j]);
            }
        }
    }
    out
}

/// The paired differences of every comparison on every kind.
pub fn paired(runs: &[(u64, SoakLoop, &SoakRun)]) -> Vec<Paired> {
    let mut out = Vec::new();
    for kind in ChangeKind::ALL {
        for (i, (_, a, b)) in COMPARISONS.iter().enumerate() {
            let mut diffs: [Vec<f64>; 3] = Default::default();
            for (seed, _, ra) in runs.iter().filter(|x| x.1 == *a) {
                let Some((_, _, rb)) = runs.iter().find(|x| x.1 == *b && x.0 == *seed) else {
                    continue;
                };
                for (ca, cb) in ra.changes.iter().zip(&rb.changes) {
                    if ChangeKind::of(ca.signal) != Some(kind) {
                        continue;
                    }
                    if let (Some(fa), Some(fb)) = (ca.figures, cb.figures) {
                        for j in 0..3 {
                            diffs[j].push(fa[j] - fb[j]);
                        }
                    }
                }
            }
            out.push(Paired {
                kind,
                comparison: i,
                diffs,
            });
        }
    }
    out
}

fn effect_words(e: Effect, figure: &str) -> String {
    match e {
        Effect::Lowers => format!("lowers the {figure}"),
        Effect::Raises => format!("raises the {figure}"),
        Effect::Unclear => format!("makes no clear difference to the {figure}"),
    }
}

/// The verdict lines, computed from the paired differences (see the
/// [module](self)).
pub fn verdict(pairs: &[Paired]) -> String {
    let mut s = String::from("**Verdict** (the rule above, on the paired differences):\n\n");
    for p in pairs {
        let (name, ..) = COMPARISONS[p.comparison];
        if p.diffs[0].is_empty() {
            let _ = writeln!(
                s,
                "- {} changes, {name}: no change measured in both.",
                p.kind.label()
            );
            continue;
        }
        let (_, m, _) = quantiles(&p.diffs[0]);
        let (_, mi, _) = quantiles(&p.diffs[1]);
        let _ = writeln!(
            s,
            "- {} changes, {name}: {} (median {:+.1} mV) and {} (median {:+.2e} V²·s).",
            p.kind.label(),
            effect_words(judge(&p.diffs[0], MIN_EFFECT), "peak"),
            1e3 * m,
            effect_words(judge(&p.diffs[1], 0.0), "ISE"),
            mi
        );
    }
    s
}

/// `soak_changes.csv`: one row per change per run.
pub(super) fn changes_csv(runs: &[(u64, SoakLoop, &SoakRun)]) -> String {
    let mut csv = String::from("controller,seed,change,time,signal,value,peak,ise,settling_time\n");
    for (seed, l, r) in runs {
        for (i, c) in r.changes.iter().enumerate() {
            let f = c
                .figures
                .map_or(",,".to_string(), |[p, e, t]| format!("{p},{e},{t}"));
            let _ = writeln!(
                csv,
                "{},{seed},{},{},{},{},{f}",
                l.key(),
                i + 1,
                c.time,
                c.signal,
                c.value
            );
        }
    }
    csv
}

fn cell(v: &[f64], scale: f64, digits: usize) -> String {
    let (q1, m, q3) = quantiles(v);
    format!(
        "{:.d$} [{:.d$}, {:.d$}]",
        scale * m,
        scale * q1,
        scale * q3,
        d = digits
    )
}

/// Writes the section of `soak.md`.
pub(super) fn section(
    md: &mut String,
    seeds: usize,
    hours: f64,
    runs: &[(u64, SoakLoop, &SoakRun)],
) {
    let _ = writeln!(
        md,
        "\n## The measured torque fed forward, on the soak's changes\n\n\
         `selftune paper` §8's comparison on every change of the soak ({hours} h, {seeds} seeds): the recommended \
         loop (the unsupervised row above), and three loops made from it with §8's feedforward estimator and pre-run \
         (`examples/scenarios/dwig_torque_feedforward.toml`: A Δy = B Δu + D Δv + e, the pre-run's ±{DISTURBANCE_AMPLITUDE} \
         PRBS on each measured input): v = T_m with the measured torque withheld from the law (nb = [5, 2], \
         nk = [1, 0]); the same with it fed forward (GMV); and v = (T_m, R_c), both fed forward (nb = [5, 2, 2], \
         nk = [1, 0, 0]). The torque tells the law nothing about a load change: only the last loop measures the \
         load. Per change, from the change's time c over {SPAN} s (§8's span): peak |y − w|; ISE Σ(y − w)²Ts; \
         settling, the last time the 0.1 s moving mean of y − w is outside ±{SETTLE_BAND} V, minus c. Median \
         [quartiles] over every change of the kind on every seed.\n\n\
         | change | loop | changes | peak \\|y − w\\| (V) | ISE (V²·s) | settling (s) |\n|---|---|---|---|---|---|"
    );
    for kind in ChangeKind::ALL {
        for l in COMPARED {
            let f = pooled(runs, l, kind);
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} |",
                kind.label(),
                label(l),
                f[0].len(),
                cell(&f[0], 1.0, 4),
                cell(&f[1], 1.0, 5),
                cell(&f[2], 1.0, 3)
            );
        }
    }
    let pairs = paired(runs);
    let _ = writeln!(
        md,
        "\nPaired per change (the same seed and change; a − b): median [quartiles], and in how many changes a's \
         peak is the lower.\n\n\
         | change | a − b | pairs | peak (mV) | a's peak lower | ISE (V²·s) | settling (s) |\n|---|---|---|---|---|---|---|"
    );
    for p in &pairs {
        let (name, ..) = COMPARISONS[p.comparison];
        let lower = p.diffs[0].iter().filter(|d| **d < 0.0).count();
        let (q1, m, q3) = quantiles(&p.diffs[1]);
        let _ = writeln!(
            md,
            "| {} | {name} | {} | {} | {lower}/{} | {m:+.2e} [{q1:+.2e}, {q3:+.2e}] | {} |",
            p.kind.label(),
            p.diffs[0].len(),
            cell(&p.diffs[0], 1e3, 1),
            p.diffs[0].len(),
            cell(&p.diffs[2], 1.0, 3)
        );
    }
    let _ = writeln!(
        md,
        "\nA comparison **lowers** a figure when the upper quartile of its differences is below zero (three changes \
         in four or more lower) and the median below −{:.0} mV for the peak (§8's smallest effect; 0 for the ISE); it \
         **raises** it in the mirror case; otherwise there is no clear difference.\n\n{}",
        1e3 * MIN_EFFECT,
        verdict(&pairs)
    );
    let _ = write!(
        md,
        "The MISO loops' bursts and blow-ups (the definitions above):\n\n{TABLE_HEADER}"
    );
    for m in MisoLoop::ALL {
        let rs: Vec<&SoakStats> = runs
            .iter()
            .filter(|x| x.1 == SoakLoop::Miso(m))
            .map(|x| &x.2.stats)
            .collect();
        table_row(md, m.key(), &rs);
    }
}

/// The soak ([`soak::run`]) with the comparison of this
/// module: the loops of [`MisoLoop::ALL`] on the same seeds and changes
/// beside the soak's own, `soak_changes.csv` (every change of every run) and
/// a section of `soak.md`. `soak.csv` and the table of `soak.md` are the
/// soak's either way; the number of runs that ended early (returned) counts
/// every loop.
///
/// # Errors
///
/// If a run cannot be set up or a file cannot be written.
pub fn run(seeds: &[u64], hours: f64, dir: &Path, progress: &dyn Progress) -> Result<usize> {
    let mut loops = soak::campaign_loops();
    loops.extend(MisoLoop::ALL.iter().map(|&l| SoakLoop::Miso(l)));
    let (jobs, all) = soak::run_loops(seeds, hours * 3600.0, &loops, true, progress)?;
    let mut md = soak::write_table(seeds, hours, dir, &all)?;
    let runs: Vec<(u64, SoakLoop, &SoakRun)> = jobs
        .iter()
        .zip(&all)
        .map(|(&(s, l), r)| (s, l, r))
        .collect();
    write_text(&dir.join("soak_changes.csv"), &changes_csv(&runs))?;
    section(&mut md, seeds.len(), hours, &runs);
    write_text(&dir.join("soak.md"), &md)?;
    Ok(all.iter().filter(|r| !r.finished).count())
}

#[cfg(test)]
mod tests {
    use super::*;
    use selftune_plants::dwig::{CONSUMER_RESISTANCE, MECHANICAL_TORQUE};
    use selftune_sim::scenario::Scenario;

    /// The MISO loops' estimator and pre-run are §8's file's: made from the
    /// soak's scenario, the feedforward loop reads to the same `[estimator]`,
    /// inputs and `[identification]` as `dwig_torque_feedforward.toml`; the
    /// load loop has the load as a third input.
    #[test]
    fn the_miso_loops_are_the_feedforward_file_s_estimator() {
        let file = Scenario::from_toml(crate::paper::feedforward::FEEDFORWARD).unwrap();
        let text = super::super::soak::scenario_toml(
            3,
            SoakLoop::Miso(MisoLoop::Feedforward),
            1200.0,
            600.0,
        )
        .unwrap();
        let s = Scenario::from_toml(&text).unwrap();
        assert_eq!(s.estimator, file.estimator);
        assert_eq!(s.estimator_inputs, file.estimator_inputs);
        assert_eq!(s.identification, file.identification);
        let load = super::super::soak::scenario_toml(
            3,
            SoakLoop::Miso(MisoLoop::FeedforwardLoad),
            1200.0,
            600.0,
        )
        .unwrap();
        let s = Scenario::from_toml(&load).unwrap();
        let inputs = s.estimator_inputs.unwrap();
        assert_eq!(inputs.signals(), [MECHANICAL_TORQUE, CONSUMER_RESISTANCE]);
        // §8's span is its run's end minus its step
        assert!((file.simulation.duration - crate::paper::feedforward::STEP - SPAN).abs() < 1e-12);
        assert!(MisoLoop::Feedforward.scenario_toml("nb = 5\n").is_err());
    }

    /// Quartiles of known sets (R's type 7).
    #[test]
    fn quantiles_of_known_sets() {
        assert_eq!(quantiles(&[3.0, 1.0, 2.0, 4.0, 5.0]), (2.0, 3.0, 4.0));
        assert_eq!(quantiles(&[4.0, 1.0, 2.0, 3.0]), (1.75, 2.5, 3.25));
        assert!(quantiles(&[]).1.is_nan());
    }

    fn pairs(peak: Vec<f64>, ise: Vec<f64>) -> Vec<Paired> {
        let n = peak.len();
        vec![Paired {
            kind: ChangeKind::Torque,
            comparison: 0,
            diffs: [peak, ise, vec![0.0; n]],
        }]
    }

    /// The verdict follows the numbers: most changes 5 mV lower is a
    /// lowering; half of them higher is not, nor a −10 mV median with three
    /// changes in eight higher; a 1 mV median is below the smallest effect;
    /// most higher is a rise; the ISE is judged on its own.
    #[test]
    fn the_verdict_flips_with_the_numbers() {
        let lower = vec![
            -0.005, -0.006, -0.004, -0.005, 0.001, -0.007, -0.005, -0.003,
        ];
        assert_eq!(judge(&lower, MIN_EFFECT), Effect::Lowers);
        let v = verdict(&pairs(lower.clone(), vec![-1e-4; 8]));
        assert!(v.contains("torque fed forward − not given: lowers the peak (median -5.0 mV) and lowers the ISE"), "{v}");
        let half = vec![-0.005, 0.004, -0.006, 0.003, -0.005, 0.006, -0.004, 0.002];
        assert_eq!(judge(&half, MIN_EFFECT), Effect::Unclear);
        // a large median lowering but three changes in eight higher: the
        // upper quartile is above 0
        let most = vec![-0.01, -0.01, -0.01, -0.01, -0.01, 0.001, 0.001, 0.001];
        assert_eq!(judge(&most, MIN_EFFECT), Effect::Unclear);
        let small = vec![-0.001; 8];
        assert_eq!(judge(&small, MIN_EFFECT), Effect::Unclear);
        assert_eq!(judge(&small, 0.0), Effect::Lowers);
        let higher: Vec<f64> = lower.iter().map(|d| -d).collect();
        assert_eq!(judge(&higher, MIN_EFFECT), Effect::Raises);
        let v = verdict(&pairs(higher, vec![1e-4; 8]));
        assert!(
            v.contains("raises the peak (median +5.0 mV) and raises the ISE"),
            "{v}"
        );
        let v = verdict(&pairs(half, vec![0.0; 8]));
        assert!(v.contains("makes no clear difference to the peak"), "{v}");
        assert!(v.contains("makes no clear difference to the ISE"), "{v}");
        assert_eq!(judge(&[], MIN_EFFECT), Effect::Unclear);
    }
}
