//! What a long job says while it runs (sweep, paper, faults, soak): the
//! [`Terminal`] implementation of [`crate::Progress`].
//!
//! At its start a job prints how many runs it will make and on how many
//! threads; once the first runs are done (one per thread and at least
//! [`ESTIMATE_FRACTION`] of them, or after [`ESTIMATE_AFTER`]) it prints a
//! rough total time for this machine, `elapsed · total / done`. Runs differ in
//! cost (a paper job's first runs include slower configurations), so an
//! estimate from one run per thread alone could be off by an order of
//! magnitude. On a terminal the progress bar (indicatif) draws
//! as before; off a terminal (a CI log, a job scheduler), where the bar does
//! not draw, a plain line `label: done/total runs, elapsed …, about … left`
//! is printed every [`PLAIN_INTERVAL`]. Everything goes to stderr, so a job's
//! stdout is unchanged. [`Terminal::shown`]`(false)` says nothing (`--quick`).

use std::io::IsTerminal as _;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Mutex, RwLock};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// How often the plain progress line is printed off a terminal.
pub const PLAIN_INTERVAL: Duration = Duration::from_secs(5);

/// The share of the runs after which the total time is estimated (at least
/// one run per thread).
pub const ESTIMATE_FRACTION: f64 = 0.02;

/// The time after which the estimate is printed even if fewer runs than
/// that are done.
pub const ESTIMATE_AFTER: Duration = Duration::from_secs(10);

/// One batch's progress: the bar on a terminal, plain lines off one.
#[derive(Debug)]
pub struct Meter {
    bar: ProgressBar,
    label: String,
    total: u64,
    threads: u64,
    done: AtomicU64,
    start: Instant,
    last_line: Mutex<Instant>,
    plain: bool,
    estimated: AtomicBool,
    quiet: bool,
}

/// `h:mm:ss` (or `m:ss`) of a duration.
pub fn clock(d: Duration) -> String {
    let s = d.as_secs();
    let (h, m, s) = (s / 3600, (s / 60) % 60, s % 60);
    if h > 0 {
        format!("{h}:{m:02}:{s:02}")
    } else {
        format!("{m}:{s:02}")
    }
}

/// The time left at a rate of `elapsed / done`, for `total` runs.
pub fn remaining(elapsed: Duration, done: u64, total: u64) -> Option<Duration> {
    (done > 0).then(|| elapsed.mul_f64(total.saturating_sub(done) as f64 / done as f64))
}

/// The number of finished runs after which the total time is estimated:
/// one per thread and at least [`ESTIMATE_FRACTION`] of `total`, never more
/// than `total`.
pub fn estimate_after_runs(total: u64, threads: u64) -> u64 {
    let share = (total as f64 * ESTIMATE_FRACTION).ceil() as u64;
    threads.max(share).min(total)
}

impl Meter {
    /// Starts the progress of `total` runs of the job `label` on `threads`
    /// worker threads, printing the first line.
    pub fn new(label: &str, total: usize, threads: usize) -> Self {
        let plain = !std::io::stderr().is_terminal();
        let bar = if plain {
            ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::hidden())
        } else {
            ProgressBar::new(total as u64)
        };
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} runs  {elapsed} (eta {eta})")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        let p = Self {
            bar,
            label: label.to_string(),
            total: total as u64,
            threads: threads.max(1) as u64,
            done: AtomicU64::new(0),
            start: Instant::now(),
            last_line: Mutex::new(Instant::now()),
            plain,
            estimated: AtomicBool::new(false),
            quiet: false,
        };
        p.say(&format!(
            "{}: {total} runs on {} threads (a time estimate follows the first {} runs)",
            p.label,
            p.threads,
            estimate_after_runs(p.total, p.threads)
        ));
        p
    }

    /// A progress that says nothing.
    pub fn hidden() -> Self {
        Self {
            bar: ProgressBar::hidden(),
            label: String::new(),
            total: 0,
            threads: 1,
            done: AtomicU64::new(0),
            start: Instant::now(),
            last_line: Mutex::new(Instant::now()),
            plain: false,
            estimated: AtomicBool::new(true),
            quiet: true,
        }
    }

    fn say(&self, line: &str) {
        if !self.quiet {
            self.bar.suspend(|| eprintln!("{line}"));
        }
    }

    /// One run done (callable from any worker thread).
    pub fn inc(&self) {
        self.bar.inc(1);
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        let (estimate, plain) = self.lines_at(done, Instant::now());
        if let Some(line) = estimate {
            self.say(&line);
        }
        if let Some(line) = plain {
            eprintln!("{line}");
        }
    }

    /// What [`inc`](Self::inc) prints when the `done`-th run finishes at
    /// `now`: the one-off time estimate, and (off a terminal) the plain
    /// progress line if [`PLAIN_INTERVAL`] has passed since the last one.
    fn lines_at(&self, done: u64, now: Instant) -> (Option<String>, Option<String>) {
        if self.quiet {
            return (None, None);
        }
        let elapsed = now.saturating_duration_since(self.start);
        let first =
            done >= estimate_after_runs(self.total, self.threads) || elapsed >= ESTIMATE_AFTER;
        let estimate = (first && !self.estimated.swap(true, Ordering::Relaxed)).then(|| {
            let all = elapsed.mul_f64(self.total as f64 / done as f64);
            format!(
                "{}: {done} of {} runs in {}: about {} in all on this machine",
                self.label,
                self.total,
                clock(elapsed),
                clock(all)
            )
        });
        let mut plain = None;
        if self.plain && done < self.total {
            let mut last = match self.last_line.lock() {
                Ok(l) => l,
                Err(poisoned) => poisoned.into_inner(),
            };
            if now.saturating_duration_since(*last) >= PLAIN_INTERVAL {
                *last = now;
                let left = remaining(elapsed, done, self.total)
                    .map_or_else(String::new, |r| format!(", about {} left", clock(r)));
                plain = Some(format!(
                    "{}: {done}/{} runs, {} elapsed{left}",
                    self.label,
                    self.total,
                    clock(elapsed)
                ));
            }
        }
        (estimate, plain)
    }

    /// Clears the bar (the job is done).
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// A study's [`Progress`](crate::Progress) on stderr: one [`Meter`] per
/// batch of runs (or none: [`Terminal::shown`]`(false)`).
#[derive(Debug)]
pub struct Terminal {
    shown: bool,
    current: RwLock<Option<Meter>>,
}

impl Terminal {
    /// A bar that draws (`shown`) or says nothing.
    pub fn shown(shown: bool) -> Self {
        Self {
            shown,
            current: RwLock::new(None),
        }
    }
}

impl crate::Progress for Terminal {
    fn start(&self, label: &str, total: usize) {
        let p = if self.shown {
            Meter::new(label, total, rayon::current_num_threads())
        } else {
            Meter::hidden()
        };
        *self.current.write().unwrap_or_else(|e| e.into_inner()) = Some(p);
    }

    fn tick(&self) {
        if let Some(p) = &*self.current.read().unwrap_or_else(|e| e.into_inner()) {
            p.inc();
        }
    }

    fn finish(&self) {
        if let Some(p) = &*self.current.read().unwrap_or_else(|e| e.into_inner()) {
            p.finish();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_clock_and_the_remaining_time() {
        assert_eq!(clock(Duration::from_secs(59)), "0:59");
        assert_eq!(clock(Duration::from_secs(3 * 3600 + 62)), "3:01:02");
        // 10 of 40 runs in 30 s: 90 s left
        assert_eq!(
            remaining(Duration::from_secs(30), 10, 40),
            Some(Duration::from_secs(90))
        );
        assert_eq!(remaining(Duration::from_secs(30), 0, 40), None);
    }

    #[test]
    fn the_estimate_waits_for_a_share_of_the_runs() {
        // 600 runs on 2 threads: 12 runs (2 %), not 2.
        assert_eq!(estimate_after_runs(600, 2), 12);
        // few runs: one per thread, never more than the total
        assert_eq!(estimate_after_runs(10, 2), 2);
        assert_eq!(estimate_after_runs(1, 4), 1);
    }

    /// A plain (off-terminal) progress of `total` runs started at `start`.
    fn plain(total: u64, start: Instant) -> Meter {
        Meter {
            bar: ProgressBar::hidden(),
            label: "sweep".to_string(),
            total,
            threads: 2,
            done: AtomicU64::new(0),
            start,
            last_line: Mutex::new(start),
            plain: true,
            estimated: AtomicBool::new(false),
            quiet: false,
        }
    }

    #[test]
    fn off_a_terminal_a_plain_line_every_interval() {
        let t0 = Instant::now();
        let p = plain(1000, t0);
        let at = |s: f64| t0 + Duration::from_secs_f64(s);
        // 1 run after 1 s: neither the estimate (20 runs = 2 % are needed,
        // or 10 s) nor a line (5 s have not passed).
        assert_eq!(p.lines_at(1, at(1.0)), (None, None));
        // 5 s: the first plain line, with the time left at 10 runs per 5 s.
        let (estimate, line) = p.lines_at(10, at(5.0));
        assert_eq!(estimate, None);
        assert_eq!(
            line.as_deref(),
            Some("sweep: 10/1000 runs, 0:05 elapsed, about 8:15 left")
        );
        // 2 s later: too soon for the next line.
        assert_eq!(p.lines_at(14, at(7.0)).1, None);
        // 10 s: the one-off estimate (10 s have passed) and the second line.
        let (estimate, line) = p.lines_at(20, at(10.0));
        assert_eq!(
            estimate.as_deref(),
            Some("sweep: 20 of 1000 runs in 0:10: about 8:20 in all on this machine")
        );
        assert_eq!(
            line.as_deref(),
            Some("sweep: 20/1000 runs, 0:10 elapsed, about 8:10 left")
        );
        // the estimate is said once
        assert_eq!(p.lines_at(40, at(16.0)).0, None);
        // no line for the last run (the job's own summary follows)
        assert_eq!(p.lines_at(1000, at(60.0)).1, None);
        // on a terminal the bar draws and no plain line is printed
        let mut bar = plain(1000, t0);
        bar.plain = false;
        assert_eq!(bar.lines_at(10, at(5.0)).1, None);
        // a hidden progress says nothing
        assert_eq!(Meter::hidden().lines_at(10, at(50.0)), (None, None));
    }
}
