//! The algorithms that selftune's estimators and control laws share: the
//! regressors, the recursive wrappers, the stability test of a polynomial,
//! the excitation measure and the small-`n` kernels.
//!
//! [`selftune_core`] holds the contracts ([`Plant`](selftune_core::Plant),
//! [`Estimator`], [`Controller`](selftune_core::Controller)) and re-exports
//! the model types they name ([`ArxOrders`](selftune_core::ArxOrders),
//! [`ArxParameters`](selftune_core::ArxParameters), …, defined in
//! `selftune-model`); this crate takes both through the core. The code that
//! *computes* with those types, and is needed by more than one
//! implementation crate, lives here, so that `selftune-rls`,
//! `selftune-control` and `selftune-plants` share one copy without depending
//! on each other. Like the core, this crate is `#![no_std]`, forbids
//! `unsafe` and depends on `num-traits` (and the core) alone.
//!
//! # What lives where
//!
//! - [`arx_regressor`]: [`ArxRegressor`], the past of an ARX model and the
//!   one regressor `φ_t = [−y_{t−1} … −y_{t−na}, u_{t−nk} … u_{t−nk−nb+1} (, 1)]`
//!   every user builds;
//! - [`miso_regressor`]: [`MisoRegressor`], the same for several inputs
//!   (one `nb_i`, `nk_i` per input, `nk_i = 0` allowed);
//! - [`recursive_arx`]: [`RecursiveArx`], a regressor and any
//!   [`Estimator`] stepped with `(y, u)`, the operating point handled on
//!   both sides (MATLAB's `step(recursiveARX, y, u)`);
//! - [`recursive_miso`]: [`RecursiveMiso`], the same with several inputs;
//! - [`schur_cohn`]: the Schur–Cohn (Jury) stability test of a polynomial
//!   in `q⁻¹`, for noise polynomials and closed loops, without allocation;
//! - [`persistent_excitation`]: the one excitation measure of the project
//!   (a windowed information matrix and a bound on its inverse condition
//!   number);
//! - [`unrolled`]: short dot products and sums evaluated left to right (bit
//!   for bit the plain loop's), the one fixed-size copy
//!   [`copy_fixed`](unrolled::copy_fixed) and the size dispatch
//!   `unrolled::dispatch!` for `n = 1 … 16`.
//!
//! # Features
//!
//! `alloc` (default): run-time sized buffers (`Vec`) for the regressors and
//! the recursive wrappers; without it every type works on fixed arrays.
//!
//! # Example
//!
//! The regressor of `y_t = 0.5 y_{t−1} + 2 u_{t−1}`, formed from a short record:
//!
//! ```
//! use selftune_core::ArxOrders;
//! use selftune_kernels::ArxRegressor;
//!
//! let mut reg = ArxRegressor::<f64, [f64; 2]>::fixed(ArxOrders::new(1, 1, 1)?)?;
//! reg.push_output(3.0); // y_0
//! reg.push_input(1.0); // u_0
//! let mut phi = [0.0; 2];
//! reg.regressor(&mut phi); // φ_1 = [−y_0, u_0]
//! assert_eq!(phi, [-3.0, 1.0]);
//! # Ok::<(), selftune_core::ConfigError>(())
//! ```
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![deny(rustdoc::broken_intra_doc_links)]

#[cfg(feature = "alloc")]
extern crate alloc;

#[cfg(doc)]
use selftune_core::Estimator;

pub mod arx_regressor;
pub mod miso_regressor;
pub mod persistent_excitation;
pub mod recursive_arx;
pub mod recursive_miso;
pub mod schur_cohn;
pub mod unrolled;

#[doc(inline)]
pub use arx_regressor::ArxRegressor;
#[doc(inline)]
pub use miso_regressor::MisoRegressor;
#[doc(inline)]
pub use recursive_arx::{ArxStep, RecursiveArx, RecursiveArxError};
#[doc(inline)]
pub use recursive_miso::RecursiveMiso;
