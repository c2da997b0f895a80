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
//!   kernels of [`selftune_kernels::unrolled`] (the regulator's history is a
//!   [`selftune_kernels::ArxRegressor`], its stability checks
//!   [`selftune_kernels::schur_cohn`], its excitation monitor
//!   [`selftune_kernels::persistent_excitation`]). [`Gpc`] is adaptive generalized
//!   predictive control on the incremental (CARIMA) model, with amplitude and
//!   rate limits solved as a small QP.
//! - [`SelfTuningRegulator`]: any [`Estimator`](selftune_core::Estimator)
//!   composed with any [`Design`], behind the core [`Controller`](selftune_core::Controller)
//!   trait, with actuator and rate limits, a `b̂₀` projection, fallbacks,
//!   warm-up, freezing, deviation variables, a bias term or an incremental model.
//!   Its options are [`WarmUp`], [`B0Projection`] and [`FallbackPolicy`];
//!   [`SelfTuningRegulatorBuilder::build`] validates them; the stages of one
//!   sample are listed on [`SelfTuningRegulator`].
//! - [`DirectMv`]: the direct self-tuner (Åström & Wittenmark 1973), which
//!   estimates the minimum-variance predictor's `R`, `S` directly with any
//!   estimator, behind the same [`Controller`](selftune_core::Controller) trait.
//! - [`Pi`]: a fixed-gain discrete PI with anti-windup, the non-adaptive baseline;
//!   [`Pid`]: the PID (forms P, PI, PD, PID, derivative filter, set-point weights,
//!   two anti-windups, three discretizations, bumpless gain changes).
//! - [`autotune`]: relay auto-tuning that certifies gains before committing them.
//! - [`supervisor`]: the model checks (a Schur–Cohn test on a list of
//!   polynomials), the excitation monitor, and [`Supervised`](supervisor::Supervised):
//!   a performance watch with bumpless fallback to a backup controller.
//! - [`analysis`]: poles, zeros, the minimum-phase check and `ρ_crit`.
//! - [`poly`]: the polynomial identities (the d-step predictor).
//!
//! Nothing here depends on an estimator or plant crate: the regulator is
//! generic over the core traits. Each law's page gives its formula; choosing
//! `ρ` from [`analysis::rho_crit`] is in the facade's tuning guide
//! (`selftune::tuning`).
//!
//! # Features
//!
//! - `std` (default): the standard library. Without it the crate is
//!   `#![no_std]` and needs only `alloc` (and a global allocator); faer then
//!   uses only the SIMD the target is compiled for (no run-time detection),
//!   and the float functions come from `libm`.
//!
//! # Example
//!
//! See [`SelfTuningRegulator`].
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![deny(rustdoc::broken_intra_doc_links)]

extern crate alloc;

pub mod actuator;
pub mod analysis;
pub mod autotune;
pub mod defaults;
pub mod design;
pub mod direct;
#[doc(hidden)]
pub mod doc_fixture;
mod error;
pub mod feedforward;
pub mod gmv;
pub mod gpc;
pub mod history;
pub mod known;
pub mod mrac;
pub mod pi;
pub mod pid;
pub mod pole_placement;
pub mod poly;
pub mod regulator;
pub mod supervisor;

#[doc(inline)]
pub use actuator::Actuator;
#[doc(inline)]
pub use design::{Action, Design, DesignInput, DesignSetup, FallbackReason};
#[doc(inline)]
pub use direct::{DirectMv, DirectMvBuilder, LeadingCoefficient};
#[doc(inline)]
pub use error::{ControlConfigError, RegulatorError};
#[doc(inline)]
pub use gmv::{FixedOrderGmv, Gmv, GmvBuilder, UStar};
#[doc(inline)]
pub use gpc::{Gpc, GpcBuilder, T_FILTER_RADIUS};
#[doc(inline)]
pub use history::SignalHistory;
#[doc(inline)]
pub use known::KnownModel;
#[doc(inline)]
pub use pi::{Pi, PiBuilder};
#[doc(inline)]
pub use pid::{Pid, PidBuilder};
#[doc(inline)]
pub use pole_placement::{PolePlacement, PolePlacementBuilder};
#[doc(inline)]
pub use regulator::{
    B0Projection, B0Sign, FallbackPolicy, SelfTuningRegulator, SelfTuningRegulatorBuilder, WarmUp,
    WarmUpInput,
};
