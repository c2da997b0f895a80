//! A scenario over a grid of forgetting factors λ and control penalties ρ and
//! over seeds (`selftune sweep`), and its summary per grid point.
//!
//! The jobs are in grid order: λ, then ρ, then the seed ([`Grid`]). Each grid
//! point runs once per seed (`simulation.seed`, `+1`, …). With an
//! `[identification]` section the pre-run depends only on the seed, so it
//! runs once per seed and its prior is shared by the grid. Results are
//! collected in job order ([`selftune_sim::sweep::par_map`]), so the files do
//! not depend on the number of threads; [`execute`] runs on the rayon pool it
//! is called from.
//!
//! A grid point's summary ([`write_summary`]) is, per metric of [`METRICS`],
//! the median, the quartiles, the extremes and the count of runs without the
//! figure ([`Summary`]), over its seeds.

use std::ops::Range;
use std::path::Path;

use selftune_sim::scenario::{Identification, Scenario};
use selftune_sim::sweep::{par_map, Summary};
use selftune_sim::LoopMetrics;

use crate::{Progress, Result, StudyError};

/// The figures a sweep summarizes, by column name.
pub const METRICS: [&str; 9] = [
    "peak_deviation",
    "settling_time_absolute",
    "settling_time_relative",
    "iae",
    "ise",
    "peak_input",
    "steady_input",
    "input_total_variation",
    "max_trace_p",
];

/// The figures of [`METRICS`] of one run (`|peak deviation|`).
fn figures(m: &LoopMetrics) -> [Option<f64>; 9] {
    [
        m.peak_deviation.map(f64::abs),
        m.settling_time_absolute,
        m.settling_time_relative,
        Some(m.iae),
        Some(m.ise),
        m.peak_input,
        m.steady_input,
        Some(m.input_total_variation),
        m.max_trace_p,
    ]
}

/// One run of the grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Job {
    /// The index of its λ.
    pub i: usize,
    /// The index of its ρ.
    pub j: usize,
    /// The index of its seed.
    pub seed_index: usize,
    /// Its seed.
    pub seed: u64,
}

/// What a run leaves.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// How it ended (`"finished"`, or the termination's name).
    pub termination: String,
    /// Its figures, in the order of [`METRICS`].
    pub figures: [Option<f64>; 9],
}

/// A figure as a CSV cell: the shortest round-trip decimal, empty for none.
pub fn opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, |v| v.to_string())
}

/// The grid and its runs, in job order (λ, then ρ, then the seed).
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// The forgetting factors.
    pub lambdas: Vec<f64>,
    /// The control penalties.
    pub rhos: Vec<f64>,
    /// The seeds.
    pub seeds: Vec<u64>,
    /// The runs.
    pub jobs: Vec<Job>,
}

impl Grid {
    /// The grid of `lambda × rho × seeds` seeds from `first_seed` (the
    /// caller checks that the last seed does not wrap).
    pub fn of(
        lambda: selftune_sim::sweep::Range,
        rho: selftune_sim::sweep::Range,
        first_seed: u64,
        seeds: u64,
    ) -> Self {
        let lambdas = lambda.points();
        let rhos = rho.points();
        let seeds: Vec<u64> = (0..seeds).map(|s| first_seed + s).collect();
        let jobs = (0..lambdas.len())
            .flat_map(|i| (0..rhos.len()).map(move |j| (i, j)))
            .flat_map(|(i, j)| {
                seeds
                    .iter()
                    .enumerate()
                    .map(move |(seed_index, &seed)| Job {
                        i,
                        j,
                        seed_index,
                        seed,
                    })
            })
            .collect();
        Self {
            lambdas,
            rhos,
            seeds,
            jobs,
        }
    }
}

/// Runs one grid point with one seed.
fn run_job(
    base: &Scenario,
    grid: &Grid,
    job: &Job,
    identifications: &[Option<Identification>],
) -> Result<Outcome, String> {
    let mut s = base.with_seed(job.seed);
    if let Some(e) = &mut s.estimator {
        e.set_forgetting_factor(grid.lambdas[job.i]);
    }
    s.controller.set_control_penalty(grid.rhos[job.j]);
    let id = identifications.get(job.seed_index).and_then(|o| o.as_ref());
    let result = s
        .simulation(id)
        .map_err(|e| e.to_string())?
        .run()
        .map_err(|e| e.to_string())?;
    let metrics = LoopMetrics::compute(&result.trace, s.metrics_config());
    Ok(Outcome {
        termination: result.termination.name().to_string(),
        figures: figures(&metrics),
    })
}

/// Runs the identification pre-runs (one per seed the jobs need) and the
/// jobs `part` of the grid of the scenario `base`, in parallel on the current
/// rayon pool; one outcome per job of `part`, in job order. `progress` counts
/// the pre-runs and the runs (the batch `"sweep"`).
///
/// # Errors
///
/// [`StudyError::SweepIdentification`] if a pre-run fails;
/// [`StudyError::SweepRun`] if a run cannot be set up or run (a run that
/// ends early is an outcome, not an error).
pub fn execute(
    base: &Scenario,
    grid: &Grid,
    part: Range<usize>,
    progress: &dyn Progress,
) -> Result<Vec<Outcome>> {
    let jobs = &grid.jobs[part];
    let mut needed = vec![false; grid.seeds.len()];
    for j in jobs {
        needed[j.seed_index] = base.identification.is_some();
    }
    let id_seeds: Vec<Option<u64>> = grid
        .seeds
        .iter()
        .zip(&needed)
        .map(|(&s, &n)| n.then_some(s))
        .collect();
    // the runs: the identification pre-runs needed, then the grid's jobs
    let pre_runs = id_seeds.iter().flatten().count();
    progress.start("sweep", jobs.len() + pre_runs);
    let tick = || progress.tick();
    let identifications: Vec<Option<Identification>> = par_map(
        &id_seeds,
        |seed| match seed {
            Some(seed) => {
                let id = base.with_seed(*seed).identify().map_err(|e| e.to_string());
                progress.tick();
                id
            }
            None => Ok(None),
        },
        &|| {},
    )
    .into_iter()
    .collect::<Result<Vec<_>, String>>()
    .map_err(StudyError::SweepIdentification)?;
    let outcomes: Vec<Result<Outcome, String>> = par_map(
        jobs,
        |job| run_job(base, grid, job, &identifications),
        &tick,
    );
    progress.finish();
    outcomes
        .into_iter()
        .collect::<Result<_, _>>()
        .map_err(StudyError::SweepRun)
}

/// The header of `runs.csv`.
pub fn runs_header() -> Vec<&'static str> {
    let mut header = vec!["lambda", "rho", "seed", "termination"];
    header.extend(METRICS);
    header
}

/// Writes `runs.csv` of the jobs `part` of the grid (one row per run) to
/// `tmp`; errors name `path` (the file's final name).
///
/// # Errors
///
/// [`StudyError::Csv`] or [`StudyError::Write`] naming `path`.
pub fn write_runs(
    tmp: &Path,
    path: &Path,
    grid: &Grid,
    part: Range<usize>,
    outcomes: &[Outcome],
) -> Result<()> {
    let mut w = csv::Writer::from_path(tmp).map_err(StudyError::csv(path))?;
    w.write_record(runs_header())
        .map_err(StudyError::csv(path))?;
    for (job, o) in grid.jobs[part].iter().zip(outcomes) {
        let mut row = vec![
            grid.lambdas[job.i].to_string(),
            grid.rhos[job.j].to_string(),
            job.seed.to_string(),
            o.termination.clone(),
        ];
        row.extend(o.figures.iter().map(|v| opt(*v)));
        w.write_record(&row).map_err(StudyError::csv(path))?;
    }
    w.flush().map_err(|source| StudyError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// The median of each metric at each grid point, `[metric][λ][ρ]` (NaN
/// where no run has the figure).
pub type Medians = Vec<Vec<Vec<f64>>>;

/// Writes `sweep.csv` (medians and spreads per grid point, from the outcomes
/// of every job in order) to `tmp`, errors naming `path`; returns the median
/// grid of each metric.
///
/// # Errors
///
/// [`StudyError::Csv`] or [`StudyError::Write`] naming `path`.
pub fn write_summary(
    tmp: &Path,
    path: &Path,
    grid: &Grid,
    outcomes: &[Outcome],
) -> Result<Medians> {
    let mut w = csv::Writer::from_path(tmp).map_err(StudyError::csv(path))?;
    let mut header: Vec<String> = ["lambda", "rho", "seeds", "finished"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for m in METRICS {
        for s in ["median", "q25", "q75", "min", "max", "missing"] {
            header.push(format!("{m}_{s}"));
        }
    }
    w.write_record(&header).map_err(StudyError::csv(path))?;
    let per_point = grid.seeds.len();
    let mut medians =
        vec![vec![vec![f64::NAN; grid.rhos.len()]; grid.lambdas.len()]; METRICS.len()];
    for (p, chunk) in outcomes.chunks(per_point).enumerate() {
        let job = &grid.jobs[p * per_point];
        let finished = chunk.iter().filter(|o| o.termination == "finished").count();
        let mut row = vec![
            grid.lambdas[job.i].to_string(),
            grid.rhos[job.j].to_string(),
            per_point.to_string(),
            finished.to_string(),
        ];
        for (m, g) in medians.iter_mut().enumerate() {
            let s = Summary::of(chunk.iter().map(|o| o.figures[m]));
            g[job.i][job.j] = s.median.unwrap_or(f64::NAN);
            for v in [s.median, s.q25, s.q75, s.min, s.max] {
                row.push(opt(v));
            }
            row.push(s.missing.to_string());
        }
        w.write_record(&row).map_err(StudyError::csv(path))?;
    }
    w.flush().map_err(|source| StudyError::Write {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(medians)
}

/// The 64-bit FNV-1a hash of `bytes` (the scenario file a shard ran, so
/// that shards of different scenario files are not merged).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_its_published_test_vectors() {
        // From the FNV reference (draft-eastlake-fnv): "" and "a".
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    }
}
