//! Control laws for self-tuning regulators: generalized minimum variance (the
//! seed's law (14)), minimum variance, pole placement, a PI baseline, and the
//! analysis of an estimated model.
//!
//! The pieces:
//!
//! - [`Design`]: from ARX parameters and the signal history to an input. Two
//!   adaptive designs implement it: [`Gmv`] (generalized minimum variance with
//!   control penalty `ρ` and a steady-state input [`UStar`]; `ρ = 0` is plain
//!   minimum variance) and [`PolePlacement`] (indirect RST with integral action);
//!   [`FixedOrderGmv`] is [`Gmv`]'s one body of the law with the orders known
//!   at compile time (a name, not a copy); the short sums are the shared
//!   kernels of `selftune_core::kernel`. [`Gpc`] is adaptive generalized
//!   predictive control on the incremental (CARIMA) model, with amplitude and
//!   rate limits solved as a small QP.
//! - [`SelfTuningRegulator`]: any [`Estimator`](selftune_core::Estimator)
//!   composed with any [`Design`], behind the core [`Controller`](selftune_core::Controller)
//!   trait, with actuator and rate limits, a `b̂₀` projection, fallbacks,
//!   warm-up, freezing, deviation variables, a bias term or an incremental model.
//!   Its parts: `regulator/variables.rs` (every conversion between the
//!   plant's variables and the model's), `regulator/options.rs` (warm-up,
//!   projection, fallback), `regulator/builder.rs` (validation), and the
//!   stages of one sample in `regulator/mod.rs`.
//! - [`DirectMv`]: the direct self-tuner (Åström & Wittenmark 1973), which
//!   estimates the minimum-variance predictor's `R`, `S` directly with any
//!   estimator, behind the same [`Controller`](selftune_core::Controller) trait.
//! - [`Pi`]: a fixed-gain discrete PI with anti-windup, the non-adaptive baseline.
//! - [`supervisor`]: the model checks (a Schur–Cohn test on a list of
//!   polynomials), the excitation monitor, and [`Supervised`](supervisor::Supervised):
//!   a performance watch with bumpless fallback to a backup controller.
//! - [`analysis`]: poles, zeros, the minimum-phase check and `ρ_crit`.
//! - [`poly`]: the polynomial identities (the d-step predictor).
//!
//! Nothing here depends on an estimator or plant crate: the regulator is
//! generic over the core traits. The maths is in `docs/control.md`.
//!
//! # Example
//!
//! See [`SelfTuningRegulator`].
#![forbid(unsafe_code)]
#![deny(missing_docs)]

extern crate alloc;

pub mod actuator;
pub mod analysis;
pub mod design;
pub mod direct;
#[doc(hidden)]
pub mod doc_fixture;
mod error;
pub mod gmv;
pub mod gpc;
pub mod history;
pub mod known;
pub mod pi;
pub mod pole_placement;
pub mod poly;
pub mod regulator;
pub mod supervisor;

pub use actuator::Actuator;
pub use design::{Action, Design, DesignInput, DesignSetup, FallbackReason};
pub use direct::{DirectMv, DirectMvBuilder, LeadingCoefficient};
pub use error::{ControlConfigError, RegulatorError};
pub use gmv::{FixedOrderGmv, Gmv, GmvBuilder, UStar};
pub use gpc::{Gpc, GpcBuilder};
pub use history::SignalHistory;
pub use known::KnownModel;
pub use pi::{Pi, PiBuilder};
pub use pole_placement::{PolePlacement, PolePlacementBuilder};
pub use regulator::{
    B0Projection, B0Sign, FallbackPolicy, SelfTuningRegulator, SelfTuningRegulatorBuilder, WarmUp,
    WarmUpInput,
};
