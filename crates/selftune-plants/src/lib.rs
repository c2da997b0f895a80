//! Plants for selftune: the double-winded induction generator (DWIG) of the
//! seed paper, and small plants that show the [`Plant`](selftune_core::Plant)
//! traits are general.
//!
//! - [`Dwig`]: the 7th-order DWIG reference plant (six flux linkages and the
//!   rotor speed), integrated by fixed-step RK4, with its operating-point
//!   solver, linearization and sampled linear model.
//! - [`ArxPlant`]: a discrete ARX plant with known θ and optional seeded noise.
//! - [`Fopdt`]: first order plus dead time, solved exactly.
//! - [`DcMotor`]: a DC motor, [`Rk4`] over [`DcMotorModel`].
//! - [`StateSpacePlant`], [`TransferFunctionPlant`]: continuous linear
//!   models with a dead time of any length, simulated exactly (zero-order
//!   hold by the matrix exponential [`expm`]).
//!
//! # What lives where
//!
//! - `rk4`: the one integrator of every continuous plant — [`rk4_step`] on
//!   fixed arrays, [`substeps`] (a hold interval split into equal steps) and
//!   [`Rk4`], which turns a [`ContinuousPlant`] into a sampled plant;
//! - `continuous`: [`ContinuousPlant`] (`dx/dt = f(x, u)` with `N` states) and
//!   [`Equilibrium`];
//! - [`dwig`]: the reference plant (model, parameters, sensor, steady state,
//!   linearization), stepped by the same [`rk4_step`];
//! - `arx_plant`, `fopdt`, `dc_motor`: the small plants; `error`: their errors;
//! - `linear`: the continuous linear plants (model, delay line, cached
//!   discretization, the state update); `expm`: the matrix exponential.
//!
//! Every plant implements [`Plant`](selftune_core::Plant),
//! [`Exogenous`](selftune_core::Exogenous) and
//! [`SteadyState`](selftune_core::SteadyState); the DWIG and [`Rk4`] also
//! [`IntegrationStep`](selftune_core::IntegrationStep). Errors are typed
//! ([`Error`], [`ParameterError`]) and map onto the core's
//! [`PlantErrorKind`](selftune_core::PlantErrorKind). The ARX plant forms
//! its regressor with [`selftune_kernels::ArxRegressor`] and checks its noise
//! polynomial with [`selftune_kernels::schur_cohn`], the estimators' own code.
//!
//! # Example
//!
//! ```
//! use selftune_core::{Exogenous, Plant, SteadyState};
//! use selftune_plants::{Dwig, Sensor};
//!
//! let mut dwig = Dwig::reference().with_sensor(Sensor::MovingRms);
//! let u = dwig.steady_input(400.0).unwrap();   // ≈ 462 V of excitation
//! dwig.initialize_steady_state(u).unwrap();
//! dwig.set_exogenous("consumer_resistance", 35.2).unwrap(); // +10 % Rc
//! for _ in 0..100 { dwig.step(u, 0.005).unwrap(); }       // 0.5 s at Ts = 5 ms
//! assert!((dwig.output() - 402.63).abs() < 0.01);
//! ```
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![deny(rustdoc::broken_intra_doc_links)]
// Dense numerical kernels index several matrices in lockstep; index loops read best there.
#![allow(clippy::needless_range_loop)]

mod arx_plant;
mod continuous;
mod dc_motor;
pub mod dwig;
mod error;
mod expm;
mod fopdt;
mod linalg;
mod linear;
mod rk4;
pub mod rk4_region;
mod wing_rock;

pub use arx_plant::ArxPlant;
pub use continuous::{ContinuousPlant, Equilibrium};
pub use dc_motor::{DcMotor, DcMotorModel, DcMotorParameters};
#[doc(inline)]
pub use dwig::{
    Dwig, DwigCircuit, DwigModel, DwigParameters, InductanceMatrix, Linearization, PowerFlows,
    SampledModel, Sensor, CHANGEABLE_PARAMETERS, DEFAULT_STEP, EXOGENOUS_NAMES, N_STATES,
    OUTPUT_NAMES, STATE_NAMES,
};
pub use error::{Error, ParameterError};
pub use expm::expm;
pub use fopdt::Fopdt;
pub use linalg::Root;
pub use linear::{
    ModelError, StateSpaceBuilder, StateSpacePlant, TransferFunctionBuilder, TransferFunctionPlant,
    MAX_ORDER,
};
pub use rk4::{rk4_step, substeps, Rk4};
pub use wing_rock::{WingRock, WING_ROCK_L_DELTA, WING_ROCK_WEIGHTS};
