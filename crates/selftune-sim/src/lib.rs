//! The closed-loop simulator of selftune: runner, events, noise, observers,
//! metrics, scenario files and sweeps.
//!
//! A [`Simulation`] drives a [`Plant`](selftune_core::Plant) with a
//! [`Controller`](selftune_core::Controller) (or an open-loop input) at a
//! sample time `Ts` with a zero-order hold, the plant integrating with its own
//! internal step in between. A schedule of [`Event`]s steps, scales or ramps
//! the plant's exogenous signals, the open-loop input or the reference; a
//! seeded [`NoiseSpec`] adds white noise at the input or the measurement; a
//! [`PrbsSpec`] adds an identification signal. Observers receive a
//! [`Record`] per sample; the run returns a [`SimResult`] with its
//! [`Termination`] reason and the [`Trace`]. [`metrics`] turns traces into
//! figures; [`sweep`] runs grids in parallel, deterministically; [`scenario`]
//! reads TOML scenario files (documented in `docs/scenarios.md`) and runs them.
//!
//! The runner is `f64`: scenarios, noise and metrics are.
//!
//! # Determinism
//!
//! Every random sequence comes from a `ChaCha8Rng` seeded by the scenario, so
//! the same scenario and seed give a bit-identical trace on the same machine.
//! (faer picks SIMD kernels at run time, so compare traces from different
//! machines with a tolerance.)
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod budget;
mod error;
mod events;
mod fault;
pub mod metrics;
mod noise;
mod record;
mod runner;
pub mod scenario;
pub mod sweep;

pub use error::SimError;
pub use events::{Event, EventAction, Signal, Target};
pub use fault::{Fault, FaultKind};
pub use metrics::{LoopMetrics, MetricsConfig};
pub use noise::{NoiseEntry, NoiseSource, NoiseSpec, Prbs, PrbsSpec};
pub use record::{Observer, Record, SimResult, Termination, Trace};
pub use runner::{Law, OpenLoop, Simulation};

#[cfg(test)]
mod runner_tests;
