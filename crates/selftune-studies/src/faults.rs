//! The fault campaign and the soak (`selftune faults`): every fault class of
//! `docs/faults.md` on a loop, under a set of controllers, over seeds; and the
//! long soak of the DWIG loop.
//!
//! A [`Campaign`] is a plant (the fault-free scenario its loops share, as a
//! function of the seed and the RK4 step), a set of controllers (each turns
//! that scenario into its loop), a list of fault classes ([`FaultCase`]) and
//! the criteria a run is judged by ([`Criteria`]). [`Campaign::dwig`] is the
//! campaign the command line runs: the paper's recommended DWIG loop,
//! unsupervised, supervised and with the PI baseline, over every class of
//! `docs/faults.md`. [`Campaign::run`] returns one [`RunOutcome`] per
//! (class, controller, seed), in that order; [`write_report`] writes
//! `faults.csv`, `report.md` (the fault × controller table and the
//! definitions) and `plots/` (the worst seed of each controller, per fault).
//!
//! The runs go in parallel (rayon); results are collected in job order, so
//! the files do not depend on the number of threads. A run that ends early
//! is a result of the campaign (a row with `survived = false`), not an error.
//!
//! # Examples
//!
//! A PI on a first-order plant with a sensor bias and a sensor spike train:
//!
//! ```
//! use std::sync::Arc;
//! use selftune_studies::faults::{Campaign, Controller, Criteria, FaultCase, Plant};
//! use selftune_studies::Silent;
//!
//! let plant = Plant {
//!     // The first-order plant is solved exactly: it has no RK4 step to set.
//!     scenario: Arc::new(|seed, _plant_step| {
//!         format!(
//!             "[simulation]\nduration = 20.0\nsample_time = 0.1\nseed = {seed}\n\n\
//!              [plant]\nmodel = \"fopdt\"\ngain = 1.0\ntime_constant = 1.0\ndead_time = 0.0\n\n\
//!              [controller]\nkind = \"pi\"\nkp = 0.5\nti = 1.0\nlimits = [-10.0, 10.0]\nreference = 1.0\n\n"
//!         )
//!     }),
//!     input_range: (-10.0, 10.0),
//! };
//! let campaign = Campaign {
//!     plant,
//!     controllers: vec![Controller::unchanged("pi", false)],
//!     classes: vec![FaultCase::new(
//!         "sensor-spike",
//!         "spikes of +5 every 0.5 s, 6–8 s",
//!         "[[fault]]\nkind = \"sensor-spike\"\nfrom = 6.0\nuntil = 8.0\namplitude = 5.0\nperiod = 0.5\n",
//!         8.0,
//!         0.01,
//!     )],
//!     criteria: Criteria { input_range: (-10.0, 10.0), ..Criteria::dwig() },
//! };
//! let runs = campaign.run(&[1, 2], &Silent)?;
//! assert_eq!(runs.len(), 2);
//! assert!(runs.iter().all(|r| r.figures.finished));
//! # Ok::<(), selftune_studies::StudyError>(())
//! ```

pub mod campaign;
mod report;
pub mod soak;
pub mod soak_change;
pub mod soak_ff;

use std::collections::BTreeMap;
use std::path::Path;

use std::sync::Arc;

use selftune_sim::scenario::{Identification, Scenario, ScenarioController};
use selftune_sim::sweep::par_map;

use crate::{Progress, Result, StudyError};
pub use campaign::{FaultCase, Loop, RunFigures};
pub use report::write as write_report;

/// The fault-free scenario of a campaign's loop, from the seed and the RK4
/// step: TOML text that every controller turns into its loop.
pub type ScenarioFn = Arc<dyn Fn(u64, f64) -> String + Send + Sync>;

/// How a controller turns the plant's fault-free scenario into its loop.
pub type LoopFn = Arc<dyn Fn(&str) -> String + Send + Sync>;

/// The plant of a campaign.
#[derive(Clone)]
pub struct Plant {
    /// The fault-free scenario of a run for `(seed, plant_step)`: the
    /// `[simulation]` (with that `seed` and `plant_step`), `[plant]`,
    /// `[noise]`… and a `[controller]` (and for an adaptive loop
    /// `[estimator]` and `[identification]`) that the [`Controller`]s may
    /// keep or replace. A fault class's tables are appended to it.
    pub scenario: ScenarioFn,
    /// The actuator's range `(lo, hi)` (the ends included): what
    /// [`Criteria::input_range`] is for the DWIG.
    pub input_range: (f64, f64),
}

impl std::fmt::Debug for Plant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Plant")
            .field("input_range", &self.input_range)
            .finish_non_exhaustive()
    }
}

/// One controller (loop) of a campaign.
#[derive(Clone)]
pub struct Controller {
    /// The name in `faults.csv`'s `controller` column.
    pub key: String,
    /// Whether the loop starts from an identification pre-run. The adaptive
    /// controllers of a campaign share one pre-run per seed and RK4 step,
    /// that of the first adaptive controller's fault-free scenario (the
    /// pre-run does not see the faults).
    pub adaptive: bool,
    /// Turns the plant's fault-free scenario into this loop's.
    pub scenario: LoopFn,
}

impl Controller {
    /// A controller that runs the plant's scenario as it is.
    pub fn unchanged(key: impl Into<String>, adaptive: bool) -> Self {
        Self {
            key: key.into(),
            adaptive,
            scenario: Arc::new(str::to_string),
        }
    }
}

impl std::fmt::Debug for Controller {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Controller")
            .field("key", &self.key)
            .field("adaptive", &self.adaptive)
            .finish_non_exhaustive()
    }
}

/// What a run is judged by (see [`RunFigures`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Criteria {
    /// The actuator's range `(lo, hi)`: the command and the input must stay
    /// inside it (the ends included); a command at an end is a burst.
    pub input_range: (f64, f64),
    /// When the loop closes, s (bursts and holds count from here).
    pub close: f64,
    /// When every fault starts, s (the peak is measured from here).
    pub fault_from: f64,
    /// The recovery band on `|y − w|`.
    pub recovery_band: f64,
    /// The time allowed after the fault ends to be back inside the band, s.
    pub recovery_time: f64,
    /// The burst threshold on `|y − w|`.
    pub burst_threshold: f64,
    /// The longest a command may be held at a range end, s.
    pub held_limit: f64,
}

impl Criteria {
    /// The DWIG campaign's criteria (the constants of [`campaign`]).
    pub fn dwig() -> Self {
        Self {
            input_range: selftune_plants::dwig::EXCITATION_VOLTAGE_RANGE,
            close: campaign::CLOSE,
            fault_from: campaign::FAULT_FROM,
            recovery_band: campaign::RECOVERY_BAND,
            recovery_time: campaign::RECOVERY_TIME,
            burst_threshold: campaign::BURST_THRESHOLD,
            held_limit: campaign::HELD_LIMIT,
        }
    }
}

/// A fault campaign: a plant, its controllers, the fault classes and the
/// criteria.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// The plant.
    pub plant: Plant,
    /// The controllers, in report order.
    pub controllers: Vec<Controller>,
    /// The fault classes, in report order.
    pub classes: Vec<FaultCase>,
    /// What a run is judged by.
    pub criteria: Criteria,
}

impl Default for Campaign {
    /// [`Campaign::dwig`].
    fn default() -> Self {
        Self::dwig()
    }
}

impl Campaign {
    /// Keeps only the classes named in `keys` (every class when `keys` is
    /// empty), in report order.
    ///
    /// # Errors
    ///
    /// [`StudyError::Options`] naming the first key that is not a class and
    /// listing the classes; the campaign is then unchanged.
    pub fn retain_classes(&mut self, keys: &[String]) -> Result<()> {
        let known: Vec<&str> = self.classes.iter().map(|f| f.key).collect();
        if let Some(name) = keys.iter().find(|n| !known.contains(&n.as_str())) {
            return Err(StudyError::Options(format!(
                "unknown fault `{name}`; the faults are {}",
                known.join(", ")
            )));
        }
        if !keys.is_empty() {
            self.classes.retain(|f| keys.iter().any(|n| n == f.key));
        }
        Ok(())
    }

    /// The campaign `selftune faults` runs: the paper's recommended DWIG loop
    /// ([`campaign::base_toml`]) under the three [`Loop`]s, over every fault
    /// class of `docs/faults.md` ([`campaign::faults`]).
    pub fn dwig() -> Self {
        let controllers = Loop::ALL
            .into_iter()
            .map(|l| Controller {
                key: l.key().to_string(),
                adaptive: l.adaptive(),
                scenario: Arc::new(move |base| campaign::loop_toml(l, base)),
            })
            .collect();
        Self {
            plant: Plant {
                scenario: Arc::new(campaign::base_toml),
                input_range: selftune_plants::dwig::EXCITATION_VOLTAGE_RANGE,
            },
            controllers,
            classes: campaign::faults(),
            criteria: Criteria::dwig(),
        }
    }

    /// The scenario (TOML) of one run: controller `controller` on class
    /// `class` with `seed`.
    ///
    /// # Panics
    ///
    /// If `class` or `controller` is out of range.
    pub fn scenario(&self, class: usize, controller: usize, seed: u64) -> String {
        let f = &self.classes[class];
        let base = (self.plant.scenario)(seed, f.plant_step);
        format!(
            "{}{}",
            (self.controllers[controller].scenario)(&base),
            f.toml
        )
    }

    /// Runs every class under every controller over `seeds`: one outcome per
    /// (class, controller, seed), in that order.
    ///
    /// # Errors
    ///
    /// [`StudyError::Scenario`] if a run's scenario is not valid (it names
    /// the class, the controller and the seed); [`StudyError::Run`] if an
    /// identification pre-run or a run cannot be set up.
    pub fn run(&self, seeds: &[u64], progress: &dyn Progress) -> Result<Vec<RunOutcome>> {
        let adaptive = self.controllers.iter().position(|c| c.adaptive);
        let mut steps: Vec<f64> = self.classes.iter().map(|f| f.plant_step).collect();
        steps.sort_by(f64::total_cmp);
        steps.dedup();
        let n_ids = if adaptive.is_some() { steps.len() } else { 0 };
        let total = n_ids * seeds.len() + self.classes.len() * self.controllers.len() * seeds.len();
        progress.start("faults", total);
        let tick = || progress.tick();
        let ids = match adaptive {
            Some(c) => self.identifications(c, &steps, seeds, &tick)?,
            None => Identifications::new(),
        };
        let jobs: Vec<Job> = (0..self.classes.len())
            .flat_map(|fault| {
                (0..self.controllers.len()).flat_map(move |controller| {
                    seeds.iter().map(move |&seed| Job {
                        fault,
                        controller,
                        seed,
                    })
                })
            })
            .collect();
        let outcomes = par_map(&jobs, |j| self.run_one(j, &ids), &tick);
        progress.finish();
        outcomes.into_iter().collect()
    }
}

/// One run of the campaign.
#[derive(Debug, Clone, Copy)]
struct Job {
    fault: usize,
    controller: usize,
    seed: u64,
}

/// What a run leaves: its figures and the series of the plots.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The class (index into [`Campaign::classes`]).
    pub fault: usize,
    /// The controller (index into [`Campaign::controllers`]).
    pub controller: usize,
    /// The seed.
    pub seed: u64,
    /// The run's figures.
    pub figures: RunFigures,
    /// The time of each sample, s.
    pub time: Vec<f64>,
    /// `y − w` (the true output) at each sample.
    pub deviation: Vec<f64>,
    /// The input the plant received at each sample.
    pub input: Vec<f64>,
}

/// The identification of each (RK4 step, seed) the adaptive loops need.
type Identifications = BTreeMap<(u64, u64), Identification>;

fn step_key(h: f64) -> u64 {
    h.to_bits()
}

impl Campaign {
    /// Identifies once per seed and RK4 step, from the fault-free scenario of
    /// controller `adaptive` (the pre-run does not see the faults, and is the
    /// same for every adaptive loop).
    fn identifications(
        &self,
        adaptive: usize,
        steps: &[f64],
        seeds: &[u64],
        tick: &(dyn Fn() + Sync),
    ) -> Result<Identifications> {
        let keys: Vec<(f64, u64)> = steps
            .iter()
            .flat_map(|&h| seeds.iter().map(move |&s| (h, s)))
            .collect();
        let ids = par_map(
            &keys,
            |&(h, seed)| -> Result<Identification> {
                let base = (self.plant.scenario)(seed, h);
                let s = Scenario::from_toml(&(self.controllers[adaptive].scenario)(&base))
                    .map_err(|e| StudyError::scenario("the campaign's scenario", e))?;
                let mut id = s
                    .identify()
                    .map_err(|e| StudyError::run(format!("identification (seed {seed})"), e))?
                    .ok_or_else(|| {
                        StudyError::scenario(
                            "the campaign's scenario",
                            "no identification for its adaptive loops",
                        )
                    })?;
                id.trace = selftune_sim::Trace::default();
                Ok(id)
            },
            tick,
        );
        keys.iter()
            .zip(ids)
            .map(|(&(h, s), id)| Ok(((step_key(h), s), id?)))
            .collect()
    }

    fn run_one(&self, j: &Job, ids: &Identifications) -> Result<RunOutcome> {
        let f = &self.classes[j.fault];
        let c = &self.controllers[j.controller];
        let what = || format!("{} / {} / seed {}", f.key, c.key, j.seed);
        let s = Scenario::from_toml(&self.scenario(j.fault, j.controller, j.seed))
            .map_err(|e| StudyError::scenario(what(), e))?;
        let id = if c.adaptive {
            ids.get(&(step_key(f.plant_step), j.seed))
        } else {
            None
        };
        let (result, controller) = s
            .simulation(id)
            .map_err(|e| StudyError::scenario(what(), e))?
            .run_keeping_controller();
        let result = result.map_err(|e| StudyError::run(what(), e))?;
        let mut figures = campaign::figures(f, &self.criteria, &result);
        if let Some(ScenarioController::Supervised(sup)) = &controller {
            figures = figures.with_supervisor_counts(&sup.counts());
        }
        let t = result.trace;
        let deviation = t
            .output
            .iter()
            .zip(&t.reference)
            .map(|(y, w)| y - w)
            .collect();
        Ok(RunOutcome {
            fault: j.fault,
            controller: j.controller,
            seed: j.seed,
            figures,
            time: t.time,
            deviation,
            input: t.input,
        })
    }
}

/// Writes `text` to `path` (inside the output folder).
fn write_text(path: &Path, text: &str) -> Result<()> {
    crate::write_text(path, text)
}
