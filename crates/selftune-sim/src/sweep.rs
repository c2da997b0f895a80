//! Parallel, deterministic sweeps and their summaries.
//!
//! [`par_map`] runs a closure over a list of jobs on rayon's pool (with the
//! `parallel` feature; one after the other without it) and returns
//! the results **in the jobs' order**, so the output does not depend on the
//! number of threads or on scheduling (each job seeds its own RNG; nothing is
//! shared). A progress callback is called once per finished job (the CLI
//! drives an indicatif bar with it). [`Summary`] gives the median and the
//! spread of a metric over seeds.

#[cfg(feature = "parallel")]
use rayon::prelude::*;

use crate::SimError;

/// A parameter range `A:B:N`: `N` points from `A` to `B` inclusive.
///
/// Parsing refuses an `N` above [`SIZE_LIMIT`](crate::budget::SIZE_LIMIT).
///
/// # Examples
///
/// ```
/// use selftune_sim::sweep::Range;
///
/// let r: Range = "0.99:0.995:3".parse().unwrap();
/// assert_eq!(r.points().len(), 3);
/// assert!((r.points()[1] - 0.9925).abs() < 1e-12);
/// assert_eq!("1:2:1".parse::<Range>().unwrap().points(), vec![1.0]);
/// assert!("1:2".parse::<Range>().is_err());
/// // More points than the size budget are refused before any is made.
/// assert!("0:1:1000000000000".parse::<Range>().is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// The first point.
    pub start: f64,
    /// The last point.
    pub end: f64,
    /// The number of points (≥ 1).
    pub n: usize,
}

impl Range {
    /// The points, `start + i·(end − start)/(n − 1)`; one point is `start`.
    pub fn points(&self) -> Vec<f64> {
        if self.n == 1 {
            return vec![self.start];
        }
        (0..self.n)
            .map(|i| self.start + (self.end - self.start) * i as f64 / (self.n - 1) as f64)
            .collect()
    }
}

impl core::str::FromStr for Range {
    type Err = SimError;
    fn from_str(s: &str) -> Result<Self, SimError> {
        let bad = |reason: &str| SimError::setting("range", format!("`{s}`: {reason}"));
        let parts: Vec<&str> = s.split(':').collect();
        if parts.len() != 3 {
            return Err(bad("expected A:B:N"));
        }
        let num = |p: &str| -> Result<f64, SimError> {
            p.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(&format!("`{p}` is not a finite number")))
        };
        let (start, end) = (num(parts[0])?, num(parts[1])?);
        let n: usize = parts[2]
            .trim()
            .parse()
            .ok()
            .filter(|&n| n >= 1)
            .ok_or_else(|| bad("N must be an integer ≥ 1"))?;
        crate::budget::check_size("N points", n as f64).map_err(|e| bad(&e))?;
        Ok(Self { start, end, n })
    }
}

/// One of `count` disjoint parts of a sweep's jobs, `index/count` with
/// `1 ≤ index ≤ count` (a scheduler's array task: Slurm's
/// `--array=1-count` gives `index = $SLURM_ARRAY_TASK_ID`).
///
/// The parts are contiguous blocks of the job list in job order, as equal as
/// they can be; together they cover every job once, so concatenating the
/// parts' rows in index order gives the unsharded list.
///
/// # Examples
///
/// ```
/// use selftune_sim::sweep::Shard;
///
/// let parts: Vec<_> = (1..=3)
///     .map(|i| format!("{i}/3").parse::<Shard>().unwrap().jobs(10))
///     .collect();
/// assert_eq!(parts, vec![0..3, 3..6, 6..10]);
/// assert!("0/3".parse::<Shard>().is_err());
/// assert!("4/3".parse::<Shard>().is_err());
/// assert!("1-3".parse::<Shard>().is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// The part, from 1.
    pub index: usize,
    /// The number of parts (≥ 1).
    pub count: usize,
}

impl Shard {
    /// The whole job list as one part.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// The jobs (indices into a list of `total`) of this part.
    pub fn jobs(&self, total: usize) -> core::ops::Range<usize> {
        let at = |i: usize| ((total as u128 * i as u128) / self.count as u128) as usize;
        at(self.index - 1)..at(self.index)
    }
}

impl core::fmt::Display for Shard {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl core::str::FromStr for Shard {
    type Err = SimError;
    fn from_str(s: &str) -> Result<Self, SimError> {
        let bad = |reason: &str| SimError::setting("shard", format!("`{s}`: {reason}"));
        let (i, n) = s.split_once('/').ok_or_else(|| bad("expected i/N"))?;
        let int = |p: &str| p.trim().parse::<usize>().ok();
        let (index, count) = match (int(i), int(n)) {
            (Some(i), Some(n)) => (i, n),
            _ => return Err(bad("expected i/N with whole numbers")),
        };
        if count == 0 || index == 0 || index > count {
            return Err(bad("i must be between 1 and N"));
        }
        crate::budget::check_size("N shards", count as f64).map_err(|e| bad(&e))?;
        Ok(Self { index, count })
    }
}

/// Maps `f` over `jobs` in parallel; results come back in the jobs' order.
/// `progress` is called (from the worker threads) after each job.
///
/// Without the `parallel` feature (rayon) the jobs run one after the other,
/// with the same results.
///
/// # Examples
///
/// ```
/// use selftune_sim::sweep::par_map;
///
/// let out = par_map(&[1, 2, 3], |x| x * 10, &|| {});
/// assert_eq!(out, vec![10, 20, 30]);
/// ```
pub fn par_map<J, O, F>(jobs: &[J], f: F, progress: &(dyn Fn() + Sync)) -> Vec<O>
where
    J: Sync,
    O: Send,
    F: Fn(&J) -> O + Sync,
{
    let run = |j| {
        let o = f(j);
        progress();
        o
    };
    #[cfg(feature = "parallel")]
    return jobs.par_iter().map(run).collect();
    #[cfg(not(feature = "parallel"))]
    return jobs.iter().map(run).collect();
}

/// The median and spread of a metric over seeds (non-finite values and
/// `None`s are counted as missing).
///
/// Quantiles use linear interpolation between order statistics (type 7, as
/// numpy's default).
///
/// # Examples
///
/// ```
/// use selftune_sim::sweep::Summary;
///
/// let s = Summary::of([Some(1.0), Some(3.0), None, Some(2.0), Some(f64::NAN)]);
/// assert_eq!((s.count, s.missing), (3, 2));
/// assert_eq!(s.median, Some(2.0));
/// assert_eq!((s.min, s.max), (Some(1.0), Some(3.0)));
/// assert_eq!(s.q25, Some(1.5));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Summary {
    /// Finite values.
    pub count: usize,
    /// Missing or non-finite values.
    pub missing: usize,
    /// The median.
    pub median: Option<f64>,
    /// The 25 % quantile.
    pub q25: Option<f64>,
    /// The 75 % quantile.
    pub q75: Option<f64>,
    /// The smallest value.
    pub min: Option<f64>,
    /// The largest value.
    pub max: Option<f64>,
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

impl Summary {
    /// Summarizes the values.
    pub fn of(values: impl IntoIterator<Item = Option<f64>>) -> Self {
        let mut missing = 0;
        let mut v: Vec<f64> = Vec::new();
        for x in values {
            match x {
                Some(x) if x.is_finite() => v.push(x),
                _ => missing += 1,
            }
        }
        if v.is_empty() {
            return Self {
                missing,
                ..Self::default()
            };
        }
        v.sort_by(f64::total_cmp);
        Self {
            count: v.len(),
            missing,
            median: Some(quantile(&v, 0.5)),
            q25: Some(quantile(&v, 0.25)),
            q75: Some(quantile(&v, 0.75)),
            min: v.first().copied(),
            max: v.last().copied(),
        }
    }

    /// The interquartile range `q75 − q25`.
    pub fn iqr(&self) -> Option<f64> {
        Some(self.q75? - self.q25?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(feature = "parallel")]
    #[test]
    fn par_map_is_ordered_and_thread_count_independent() {
        let jobs: Vec<u64> = (0..200).collect();
        let f = |j: &u64| {
            use rand::{Rng, SeedableRng};
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(*j);
            (0..100).map(|_| rng.random::<f64>()).sum::<f64>()
        };
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| par_map(&jobs, f, &|| {}));
        let two = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap()
            .install(|| par_map(&jobs, f, &|| {}));
        assert_eq!(one, two);
        let count = std::sync::atomic::AtomicUsize::new(0);
        par_map(&jobs, f, &|| {
            count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        });
        assert_eq!(count.into_inner(), 200);
    }

    #[test]
    fn summary_of_nothing_is_empty() {
        let s = Summary::of([None, Some(f64::INFINITY)]);
        assert_eq!((s.count, s.missing, s.median), (0, 2, None));
        assert_eq!(Summary::of([Some(4.0)]).iqr(), Some(0.0));
        assert!("a:1:2".parse::<Range>().is_err());
        assert!("0:1:0".parse::<Range>().is_err());
    }

    #[test]
    fn shards_cover_every_job_once_in_order() {
        for total in [0, 1, 2, 7, 100, 101] {
            for count in 1..=7 {
                let all: Vec<usize> = (1..=count)
                    .flat_map(|index| Shard { index, count }.jobs(total))
                    .collect();
                assert_eq!(all, (0..total).collect::<Vec<_>>(), "{total} in {count}");
            }
        }
        assert_eq!("2/5".parse::<Shard>().unwrap().to_string(), "2/5");
        assert!("1/0".parse::<Shard>().is_err());
        assert!("a/2".parse::<Shard>().is_err());
    }
}
