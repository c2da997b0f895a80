//! The studies behind `selftune paper` and `selftune faults`, as a library.
//!
//! What lives where:
//!
//! - [`paper`]: the seed paper's study, planned, executed and rendered — the
//!   open-loop validation of its figures 3–5, Table I's five (λ, ρ) pairs in
//!   two configurations over many noise seeds, and the studies beyond the seed
//!   (ρ against ρ_crit, model order, the PI baseline, harder disturbances, the
//!   adaptation study, GPC). [`paper::run`] writes `report.md`, `table1.csv`,
//!   plots, traces and scenarios into a folder and returns what the command
//!   line prints.
//! - [`faults`]: the fault campaign ([`faults::Campaign`]: a plant, a set of
//!   controllers and a list of fault classes; [`faults::Campaign::dwig`] is
//!   the recommended DWIG loop the command line runs) and the long soak.
//! - [`relay_pi`]: the relay-tuned PI on the DWIG that the paper's PI baseline
//!   and the campaign's backup share.
//! - [`sweep`]: a scenario over a grid of (λ, ρ) and seeds, and the summary
//!   of each grid point (`selftune sweep` and `selftune merge`).
//!
//! Every study is deterministic: each run seeds its own generators and the
//! parallel runs (rayon) come back in job order, so the files do not depend on
//! the number of threads. A study writes into a folder its caller gives (the
//! command line stages it and publishes it whole: that, exit codes and argument
//! parsing stay in `selftune-cli`). Progress is reported through the
//! [`Progress`] trait ([`Silent`] reports nothing; [`progress::Terminal`]
//! draws a bar on a terminal and plain lines off one, on stderr). Failures are
//! [`StudyError`]s; a run that bursts, diverges or ends early is a result of a
//! study, never an error.
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![deny(rustdoc::broken_intra_doc_links)]

use std::path::{Path, PathBuf};

pub mod faults;
pub mod paper;
pub mod progress;
pub mod relay_pi;
pub mod sweep;

/// What a study could not do.
///
/// The message of each variant names what failed; a wrapped library error is
/// its [`source`](std::error::Error::source).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// A scenario the study builds could not be read or set up (for the
    /// studies' own scenarios, a bug; for a [`faults::Campaign`], a plant or
    /// controller that does not make a valid scenario).
    #[error("{what}: {message}")]
    Scenario {
        /// The scenario (study, case, seed).
        what: String,
        /// The scenario layer's message.
        message: String,
    },
    /// A simulation (a closed-loop or open-loop run, an identification
    /// pre-run) could not run.
    #[error("{what}: {message}")]
    Run {
        /// The run (study, case, seed).
        what: String,
        /// The simulator's message.
        message: String,
    },
    /// A design step failed: a PI tuning rule, a relay experiment, a
    /// steady state of the plant.
    #[error("{what}: {message}")]
    Design {
        /// The design step.
        what: String,
        /// Why it failed.
        message: String,
    },
    /// The plan is inconsistent: a case without its open-loop scale, traces
    /// or identification (a bug in the study).
    #[error("{0}")]
    Plan(String),
    /// The study's options are out of range (seeds, hours, run counts).
    #[error("{0}")]
    Options(String),
    /// A folder could not be created.
    #[error("cannot create the folder {}", path.display())]
    CreateDir {
        /// The folder.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A text file (report, CSV, scenario) could not be written.
    #[error("writing {}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A CSV table could not be written.
    #[error("writing {}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The CSV writer's error.
        #[source]
        source: csv::Error,
    },
    /// A trace could not be written as CSV.
    #[error("writing {}", path.display())]
    Trace {
        /// The file.
        path: PathBuf,
        /// The trace writer's error.
        #[source]
        source: selftune_plot::TraceCsvError,
    },
    /// An identification pre-run of a sweep failed (the simulator's message).
    #[error("identification: {0}")]
    SweepIdentification(String),
    /// A run of a sweep could not be set up or run (the simulator's message).
    #[error("{0}")]
    SweepRun(String),
    /// A figure could not be drawn or written.
    #[error("plotting {what}")]
    Plot {
        /// The figure (its file stem).
        what: String,
        /// The plotting library's error.
        #[source]
        source: selftune_plot::PlotError,
    },
}

impl StudyError {
    /// A [`StudyError::Scenario`].
    pub(crate) fn scenario(what: impl Into<String>, e: impl std::fmt::Display) -> Self {
        Self::Scenario {
            what: what.into(),
            message: e.to_string(),
        }
    }

    /// A [`StudyError::Run`].
    pub(crate) fn run(what: impl Into<String>, e: impl std::fmt::Display) -> Self {
        Self::Run {
            what: what.into(),
            message: e.to_string(),
        }
    }

    /// A [`StudyError::Design`].
    pub(crate) fn design(what: impl Into<String>, e: impl std::fmt::Display) -> Self {
        Self::Design {
            what: what.into(),
            message: e.to_string(),
        }
    }

    /// A [`StudyError::Plan`].
    pub(crate) fn plan(what: impl Into<String>) -> Self {
        Self::Plan(what.into())
    }

    /// A [`StudyError::Csv`] naming `path`.
    pub(crate) fn csv(path: &Path) -> impl FnOnce(csv::Error) -> Self + '_ {
        move |source| Self::Csv {
            path: path.to_path_buf(),
            source,
        }
    }

    /// A [`StudyError::Plot`] naming `what`.
    pub(crate) fn plot(
        what: impl std::fmt::Display,
    ) -> impl FnOnce(selftune_plot::PlotError) -> Self {
        let what = what.to_string();
        move |source| Self::Plot { what, source }
    }
}

/// The result of a study step.
pub type Result<T, E = StudyError> = std::result::Result<T, E>;

/// How a study reports its progress: a count of runs done out of a total.
///
/// A study calls [`start`](Progress::start) once per batch of runs (from the
/// thread that plans it), [`tick`](Progress::tick) once per run (from any
/// worker thread), then [`finish`](Progress::finish). Every method has a
/// no-op default.
pub trait Progress: Sync {
    /// A batch of `total` runs named `label` begins.
    fn start(&self, label: &str, total: usize) {
        let _ = (label, total);
    }
    /// One run is done.
    fn tick(&self) {}
    /// The batch is done.
    fn finish(&self) {}
}

/// A [`Progress`] that reports nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Progress for Silent {}

/// Creates `dir` (and its parents).
///
/// # Errors
///
/// [`StudyError::CreateDir`] if it cannot be created.
pub(crate) fn ensure_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|source| StudyError::CreateDir {
        path: dir.to_path_buf(),
        source,
    })
}

/// Writes `text` to `path`.
///
/// # Errors
///
/// [`StudyError::Write`] naming `path`.
pub(crate) fn write_text(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|source| StudyError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes a trace as CSV (the plotting crate's format: header first, empty
/// cells where a value does not exist).
///
/// # Errors
///
/// [`StudyError::Trace`] naming `path`.
pub(crate) fn write_trace(path: &Path, trace: &selftune_sim::Trace) -> Result<()> {
    selftune_plot::write_trace_file(path, trace).map_err(|source| StudyError::Trace {
        path: path.to_path_buf(),
        source,
    })
}
