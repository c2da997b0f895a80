//! Continuous linear plants, simulated exactly between samples.
//!
//! `dx/dt = A x + B (u(t − L) + d)`, `y = C x` (strictly proper: `Plant::output()`
//! has no `u`, so a direct feedthrough would be an algebraic loop). Over a
//! hold of length `h` with constant input the state moves exactly by the
//! zero-order hold `x ← Φ x + Γ u`, `[[Φ, Γ], [0, 1]] = exp([[A, B], [0, 0]]·h)`
//! ([`expm`](crate::expm), Higham's scaling and squaring with Padé
//! approximants); a dead time `L` of any length delays the held input
//! exactly, and a hold over which the delayed input switches is split at the
//! switching instant.
//!
//! - [`StateSpacePlant`]: `A`, `B`, `C` given;
//! - [`TransferFunctionPlant`]: numerator and denominator in descending
//!   powers of `s`, realised in controllable canonical form;
//! - [`ModelError`]: why a model was refused, naming its key.
//!
//! A plant with a pole at `s = 0` (an integrator) has no steady state:
//! `has_steady_state()` says so, and
//! [`initialize_steady_state`](selftune_core::SteadyState::initialize_steady_state)
//! returns [`Error::NoSteadyState`](crate::Error::NoSteadyState); start it at
//! rest or with `set_state`.

mod delay;
mod error;
mod model;
mod state_space;
mod state_update;
mod transfer_function;
mod zoh;

pub use error::ModelError;
pub use state_space::{StateSpaceBuilder, StateSpacePlant};
pub use transfer_function::{TransferFunctionBuilder, TransferFunctionPlant};

/// The largest order (number of states) of a linear plant.
pub const MAX_ORDER: usize = 64;
