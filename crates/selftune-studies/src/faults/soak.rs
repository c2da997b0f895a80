//! `selftune faults --soak`: the recommended loop for 4 simulated hours per
//! seed, a torque or load change every 10 minutes, the seed's input noise.
//!
//! The changes are drawn per seed (a SplitMix64 stream of the seed): each is
//! a mechanical torque or a consumer resistance, set to its nominal value
//! times a factor in [0.9, 1.1] (torque) or [0.8, 1.25] (resistance). The
//! runs keep no trace: an observer collects the figures sample by sample.
//!
//! A **burst** is an excursion of `|y − w|` beyond 2 V or of the command to a
//! range end after the loop closes. A burst that starts within
//! [`EXPLAINED`] (the campaign's recovery time, 6 s) of a scheduled change
//! (or of the loop closing) is a **disturbance response**; one that starts
//! later is a **blow-up**: nothing scheduled explains it. A command held at a
//! range end for more than [`HELD_LIMIT`] is a blow-up whenever it happens
//! (lost regulation), and so is a run that ends early.
//!
//! With `feedforward` ([`soak_ff::run`](super::soak_ff::run), `selftune faults --soak --feedforward`)
//! the soak also runs the loops of [`soak_ff`](super::soak_ff) — the measured
//! torque fed forward, and its controls — on the same seeds and changes, and
//! measures every change; see there.

use std::cell::RefCell;
use std::fmt::Write as _;
use std::path::Path;
use std::rc::Rc;

use crate::{Progress, Result, StudyError};
use selftune_core::Health;
use selftune_plants::dwig::{CONSUMER_RESISTANCE, EXCITATION_VOLTAGE_RANGE, MECHANICAL_TORQUE};
use selftune_plants::DwigParameters;
use selftune_sim::scenario::Scenario;
use selftune_sim::sweep::par_map;
use selftune_sim::{Observer, Record, Termination, Trace};

use super::campaign::{self, Loop, BURST_THRESHOLD, CLOSE, HELD_LIMIT, PLANT_STEP, RECOVERY_TIME};
use super::soak_change::{ChangeFigures, MisoLoop, Observe, Windows};
use super::write_text;

/// The soak's length by default, h.
pub const HOURS: f64 = 4.0;
/// A burst starting within this time of a scheduled change is explained by
/// it, s (the campaign's recovery time).
pub const EXPLAINED: f64 = RECOVERY_TIME;
/// The time between changes, s (10 min).
pub const PERIOD: f64 = 600.0;
/// The header of the soak's table (its two lines, each ended by a newline).
pub(super) const TABLE_HEADER: &str = "| controller | runs ended early | blow-ups (total) | disturbance responses (total) | bursts (total) | runs with a burst | max trace(P) (max over seeds) | max \\|y − w\\| after a change: worst (V) | median of the per-run medians (V) | time in fallback (total, s) |\n|---|---|---|---|---|---|---|---|---|---|\n";
/// The loops of the soak.
pub const LOOPS: [Loop; 2] = [Loop::Unsupervised, Loop::Supervised];

/// A loop of the soak: one of [`LOOPS`], or (with the feedforward
/// comparison) one of [`MisoLoop::ALL`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SoakLoop {
    /// A loop of the campaign ([`LOOPS`]).
    Campaign(Loop),
    /// A loop with the measured torque in its model ([`soak_ff`](super::soak_ff)).
    Miso(MisoLoop),
}

impl SoakLoop {
    /// The name in `soak.csv`, `soak_changes.csv` and `soak.md`.
    pub fn key(self) -> &'static str {
        match self {
            SoakLoop::Campaign(l) => l.key(),
            SoakLoop::Miso(l) => l.key(),
        }
    }
}

/// The scheduled changes of a soak of `duration` s with one every `period`
/// s for `seed`: `(time, signal, new value)`, the signal
/// [`MECHANICAL_TORQUE`] or [`CONSUMER_RESISTANCE`]. The soak itself has
/// `period` = [`PERIOD`]; the draws do not depend on `period`.
pub fn schedule(seed: u64, duration: f64, period: f64) -> Vec<(f64, &'static str, f64)> {
    let p = DwigParameters::default();
    let mut state = seed ^ 0x5EED_50A4_0000_0000;
    let mut next = move || {
        // SplitMix64.
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let n = (duration / period).round() as usize;
    (1..n)
        .map(|i| {
            let t = i as f64 * period;
            if next() < 0.5 {
                let f = 0.9 + 0.2 * next();
                (t, MECHANICAL_TORQUE, p.mechanical_torque * f)
            } else {
                let f = 0.8 + 0.45 * next();
                (t, CONSUMER_RESISTANCE, p.consumer_resistance * f)
            }
        })
        .collect()
}

/// The scenario of one soak run: the loop `l` for `duration` s with a
/// change every `period` s ([`schedule`]), `seed`'s noise and pre-run.
///
/// # Errors
///
/// [`StudyError`] if a [`MisoLoop`] cannot be made from the recommended
/// loop's text (a bug: the text changed).
pub fn scenario_toml(seed: u64, l: SoakLoop, duration: f64, period: f64) -> Result<String> {
    match l {
        SoakLoop::Campaign(c) => Ok(campaign_toml(seed, c, duration, period)),
        SoakLoop::Miso(m) => {
            m.scenario_toml(&campaign_toml(seed, Loop::Unsupervised, duration, period))
        }
    }
}

fn campaign_toml(seed: u64, l: Loop, duration: f64, period: f64) -> String {
    let mut s = campaign::base_toml(seed, PLANT_STEP).replacen(
        &format!("duration = {:?}\n", campaign::DURATION),
        &format!("duration = {duration:?}\n"),
        1,
    );
    if l == Loop::Supervised {
        s.push_str(&campaign::supervisor_toml());
    }
    for (t, signal, value) in schedule(seed, duration, period) {
        let _ = write!(
            s,
            "[[event]]\ntime = {t:?}\nsignal = \"{signal}\"\nvalue = {value:?}\n"
        );
    }
    s
}

/// The figures of one soak run.
#[derive(Debug, Clone, Default)]
pub(super) struct SoakStats {
    changes: Vec<f64>,
    bursts: usize,
    in_burst: bool,
    /// Bursts no scheduled change explains, holds at a range end beyond
    /// HELD_LIMIT, and an early end.
    blowups: usize,
    /// Bursts within EXPLAINED of a change (or of the loop closing).
    responses: usize,
    /// Samples in a row with the command at a range end.
    held: usize,
    /// Whether the burst in progress counts as a blow-up already.
    burst_blew: bool,
    max_trace_p: f64,
    /// max |y − w| in each interval between changes (the first: from closing).
    max_dev: Vec<f64>,
    fallback: usize,
    samples: usize,
    non_finite: bool,
    ts: f64,
    termination: String,
    finished: bool,
}

struct Collect(Rc<RefCell<SoakStats>>);

impl SoakStats {
    /// One sample: its time, `y − w`, the command and the input.
    fn sample(&mut self, time: f64, e: f64, command: f64, input: f64) {
        let (lo, hi) = EXCITATION_VOLTAGE_RANGE;
        self.samples += 1;
        self.non_finite |= !(e.is_finite() && input.is_finite() && command.is_finite());
        if time < CLOSE - 1e-9 {
            return;
        }
        let at_end = command <= lo || command >= hi;
        let burst = campaign::outside(e, BURST_THRESHOLD) || at_end;
        let i = self.changes.partition_point(|&c| c <= time + 1e-9);
        if burst && !self.in_burst {
            self.bursts += 1;
            // The last scheduled change at or before now (the closing if none).
            let since = time - if i == 0 { CLOSE } else { self.changes[i - 1] };
            self.burst_blew = since > EXPLAINED + 1e-9;
            if self.burst_blew {
                self.blowups += 1;
            } else {
                self.responses += 1;
            }
        }
        self.in_burst = burst;
        self.held = if at_end { self.held + 1 } else { 0 };
        // The first sample beyond HELD_LIMIT at a range end: a blow-up
        // (once per burst: a burst already counted as one is not counted again).
        let ts = self.ts;
        let beyond = |n: usize| n as f64 * ts > HELD_LIMIT + 1e-9;
        if beyond(self.held) && !beyond(self.held - 1) && !self.burst_blew {
            self.blowups += 1;
            self.burst_blew = true;
        }
        let d = if e.is_finite() {
            e.abs()
        } else {
            f64::INFINITY
        };
        if self.max_dev[i] < d {
            self.max_dev[i] = d;
        }
    }
}

impl Observer for Collect {
    fn observe(&mut self, r: &Record<'_>) {
        let mut s = self.0.borrow_mut();
        s.sample(r.time, r.output - r.reference, r.command, r.input);
        if let Some(p) = r.diagnostics.and_then(|d| d.trace_p) {
            if p.is_nan() || p > s.max_trace_p {
                s.max_trace_p = p;
            }
        }
        s.fallback += usize::from(r.health.contains(Health::BACKUP));
    }

    fn finish(&mut self, t: &Termination) {
        let mut s = self.0.borrow_mut();
        s.termination = t.name().to_string();
        s.finished = t.is_finished();
        if !s.finished {
            s.bursts += 1;
            s.blowups += 1;
        }
    }
}

/// One soak run, as [`run_one`] makes it, with its trace on request.
#[derive(Debug, Clone)]
pub struct SoakRun {
    /// The figures of each scheduled change, in time order (`None` for a
    /// change without its figures: measured only with `windows`).
    pub changes: Vec<ChangeFigures>,
    /// The run reached its end.
    pub finished: bool,
    /// The bursts (see the [module](self)).
    pub bursts: usize,
    /// The blow-ups (see the [module](self)).
    pub blowups: usize,
    /// The trace, if asked for.
    pub trace: Option<Trace>,
    pub(super) stats: SoakStats,
}

/// Runs one soak run of the loop `l` for `duration` s with a change every
/// `period` s and `seed`: the figures of every change if `windows`
/// ([`soak_ff`](super::soak_ff)'s measure), and the whole trace if `record`
/// (a 4-hour run's trace is about 1.4 M samples per signal).
///
/// # Errors
///
/// If the scenario cannot be made or read, or its pre-run or run fails.
pub fn run_one(
    seed: u64,
    l: SoakLoop,
    duration: f64,
    period: f64,
    windows: bool,
    record: bool,
) -> Result<SoakRun> {
    let what = format!("soak, {} (seed {seed})", l.key());
    let s = Scenario::from_toml(&scenario_toml(seed, l, duration, period)?)
        .map_err(|e| StudyError::scenario("the soak's scenario (a bug)", e))?;
    let id = s
        .identify()
        .map_err(|e| StudyError::run(format!("soak identification (seed {seed})"), e))?;
    let scheduled = schedule(seed, duration, period);
    let changes: Vec<f64> = scheduled.iter().map(|c| c.0).collect();
    let stats = Rc::new(RefCell::new(SoakStats {
        max_dev: vec![0.0; changes.len() + 1],
        changes: changes.clone(),
        ts: s.simulation.sample_time,
        ..SoakStats::default()
    }));
    let mut sim = s
        .simulation(id.as_ref())
        .map_err(|e| StudyError::scenario(format!("soak (seed {seed})"), e))?;
    if l == SoakLoop::Miso(MisoLoop::NotGiven) {
        sim = sim.measured_signals(std::iter::empty::<String>());
    }
    let figures = Rc::new(RefCell::new(Windows::new(
        if windows { changes } else { Vec::new() },
        s.simulation.sample_time,
    )));
    sim = sim.record(record).observer(Collect(Rc::clone(&stats)), 1);
    if windows {
        sim = sim.observer(Observe(Rc::clone(&figures)), 1);
    }
    let result = sim.run().map_err(|e| StudyError::run(&what, e))?;
    let stats = stats.borrow().clone();
    let measured = figures.borrow_mut().finish();
    let changes = scheduled
        .iter()
        .enumerate()
        .map(|(i, &(time, signal, value))| ChangeFigures {
            time,
            signal,
            value,
            figures: measured.get(i).copied().flatten(),
        })
        .collect();
    Ok(SoakRun {
        changes,
        finished: stats.finished,
        bursts: stats.bursts,
        blowups: stats.blowups,
        trace: record.then_some(result.trace),
        stats,
    })
}

/// Runs the soak of `hours` simulated hours over `seeds` and writes
/// `soak.csv` and `soak.md` into `dir`; the number of runs that ended early.
///
/// # Errors
///
/// If a run cannot be set up or a file cannot be written.
pub fn run(seeds: &[u64], hours: f64, dir: &Path, progress: &dyn Progress) -> Result<usize> {
    let (_, all) = run_loops(seeds, hours * 3600.0, &campaign_loops(), false, progress)?;
    let md = write_table(seeds, hours, dir, &all)?;
    write_text(&dir.join("soak.md"), &md)?;
    Ok(all.iter().filter(|r| !r.finished).count())
}

/// The number of runs per seed of [`run`] (or, with `feedforward`, of
/// [`soak_ff::run`](super::soak_ff::run)).
pub fn runs_per_seed(feedforward: bool) -> usize {
    LOOPS.len() + if feedforward { MisoLoop::ALL.len() } else { 0 }
}

/// A run of the soak: its seed and loop.
pub(super) type Job = (u64, SoakLoop);

/// The runs of `loops` on every seed (`windows`: with each change's
/// figures), in job order: the jobs `(seed, loop)` and their runs.
///
/// # Errors
///
/// If a run cannot be set up.
pub(super) fn run_loops(
    seeds: &[u64],
    duration: f64,
    loops: &[SoakLoop],
    windows: bool,
    progress: &dyn Progress,
) -> Result<(Vec<Job>, Vec<SoakRun>)> {
    let jobs: Vec<Job> = loops
        .iter()
        .flat_map(|&l| seeds.iter().map(move |&s| (s, l)))
        .collect();
    progress.start("soak", jobs.len());
    let all: Vec<SoakRun> = par_map(
        &jobs,
        |&(s, l)| run_one(s, l, duration, PERIOD, windows, false),
        &|| progress.tick(),
    )
    .into_iter()
    .collect::<Result<_>>()?;
    progress.finish();
    Ok((jobs, all))
}

/// The soak's own loops ([`LOOPS`]) as [`SoakLoop`]s.
pub(super) fn campaign_loops() -> Vec<SoakLoop> {
    LOOPS.iter().map(|&l| SoakLoop::Campaign(l)).collect()
}

/// `soak.csv` (written) and the table of `soak.md` (returned) from the runs
/// of [`LOOPS`], the first `LOOPS.len() × seeds.len()` of `all`.
///
/// # Errors
///
/// If `soak.csv` cannot be written.
pub(super) fn write_table(
    seeds: &[u64],
    hours: f64,
    dir: &Path,
    all: &[SoakRun],
) -> Result<String> {
    let duration = hours * 3600.0;
    let n_campaign = LOOPS.len() * seeds.len();
    let results: Vec<SoakStats> = all[..n_campaign].iter().map(|r| r.stats.clone()).collect();
    let jobs: Vec<(u64, Loop)> = LOOPS
        .iter()
        .flat_map(|&l| seeds.iter().map(move |&s| (s, l)))
        .collect();
    let mut csv = String::from(
        "controller,seed,bursts,blowups,disturbance_responses,max_trace_p,max_deviation_after_change_max,max_deviation_after_change_median,fallback_time,non_finite,termination\n",
    );
    for ((seed, l), r) in jobs.iter().zip(&results) {
        let after = &r.max_dev[1..];
        let _ = writeln!(
            csv,
            "{},{seed},{},{},{},{},{},{},{},{},{}",
            l.key(),
            r.bursts,
            r.blowups,
            r.responses,
            r.max_trace_p,
            after.iter().copied().fold(0.0, f64::max),
            median(after),
            r.fallback as f64 * r.ts,
            r.non_finite,
            r.termination
        );
    }
    write_text(&dir.join("soak.csv"), &csv)?;
    let mut md = format!(
        "# Soak\n\nThe recommended loop for {hours} h per seed ({} seeds), a torque (×[0.9, 1.1]) or load \
         (R_c ×[0.8, 1.25]) change every {} min drawn per seed, the seed's input noise (variance \
         0.01 V²). Bursts: |y − w| > {BURST_THRESHOLD} V or the command at a range end after the \
         loop closes (plus one for a run that ended early). A burst that starts within \
         {EXPLAINED} s of a scheduled change (or of the loop closing) is a **disturbance \
         response**; a later one is a **blow-up** (nothing scheduled explains it), and so is a \
         command held at a range end for more than {HELD_LIMIT} s and a run that ended early. \
         Max |y − w| after a change: in each \
         10-minute interval after a change, the largest deviation; then the largest and the median \
         over the {} changes of a run.\n\n{TABLE_HEADER}",
        seeds.len(),
        PERIOD / 60.0,
        ((duration / PERIOD).round() as usize).saturating_sub(1)
    );
    for l in LOOPS {
        let rs: Vec<&SoakStats> = jobs
            .iter()
            .zip(&results)
            .filter(|(j, _)| j.1 == l)
            .map(|(_, r)| r)
            .collect();
        table_row(&mut md, l.key(), &rs);
    }
    Ok(md)
}

/// One row of the soak's table: the aggregates of the runs `rs` of a loop.
pub(super) fn table_row(md: &mut String, key: &str, rs: &[&SoakStats]) {
    let early = rs.iter().filter(|r| !r.finished).count();
    let bursts: usize = rs.iter().map(|r| r.bursts).sum();
    let blowups: usize = rs.iter().map(|r| r.blowups).sum();
    let responses: usize = rs.iter().map(|r| r.responses).sum();
    let with = rs.iter().filter(|r| r.bursts > 0).count();
    let tp = rs.iter().map(|r| r.max_trace_p).fold(0.0, f64::max);
    let worst = rs
        .iter()
        .flat_map(|r| r.max_dev[1..].iter().copied())
        .fold(0.0, f64::max);
    let med: Vec<f64> = rs.iter().map(|r| median(&r.max_dev[1..])).collect();
    let fb: f64 = rs.iter().map(|r| r.fallback as f64 * r.ts).sum();
    let _ = writeln!(
            md,
            "| {} | {early}/{} | {blowups} | {responses} | {bursts} | {with}/{} | {tp:.3} | {worst:.2} | {:.2} | {fb:.1} |",
            key,
            rs.len(),
            rs.len(),
            median(&med)
        );
}

/// The median (NaN for none).
fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feeds a hand-made run at 0.1 s to the figures: `e(t)` the deviation,
    /// `c(t)` the command, one change at 600 s.
    fn observe(e: impl Fn(f64) -> f64, c: impl Fn(f64) -> f64, end: f64) -> SoakStats {
        let mut stats = SoakStats {
            changes: vec![600.0],
            max_dev: vec![0.0; 2],
            ts: 0.1,
            ..SoakStats::default()
        };
        let n = (end / 0.1).round() as usize;
        for k in 0..=n {
            let time = k as f64 * 0.1;
            stats.sample(time, e(time), c(time), c(time));
        }
        stats
    }

    /// Bursts within 6 s of the closing or of the change are disturbance
    /// responses; one at 620 s (20 s after the change) is a blow-up; a
    /// command held at 700 V for 1.5 s inside an explained burst is one,
    /// for 0.9 s it is not; a hold inside a burst already a blow-up counts once.
    #[test]
    fn bursts_are_split_into_responses_and_blow_ups() {
        let pulse = |t: f64, at: f64| (at..at + 0.5).contains(&t);
        let r = observe(
            |t| {
                if pulse(t, 2.0) || pulse(t, 603.0) || pulse(t, 620.0) {
                    3.0
                } else {
                    0.0
                }
            },
            |_| 400.0,
            700.0,
        );
        assert_eq!((r.bursts, r.responses, r.blowups), (3, 2, 1), "{r:?}");
        let held = |len: f64, at: f64| {
            observe(
                |_| 0.0,
                |t| {
                    if (at..at + len - 1e-9).contains(&t) {
                        700.0
                    } else {
                        400.0
                    }
                },
                700.0,
            )
        };
        let r = held(1.5, 601.0);
        assert_eq!((r.bursts, r.responses, r.blowups), (1, 1, 1), "{r:?}");
        let r = held(0.9, 601.0);
        assert_eq!((r.bursts, r.responses, r.blowups), (1, 1, 0), "{r:?}");
        let r = held(1.5, 650.0);
        assert_eq!((r.bursts, r.responses, r.blowups), (1, 0, 1), "{r:?}");
    }
}
