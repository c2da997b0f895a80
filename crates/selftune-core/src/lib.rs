//! The traits of selftune: [`Plant`], [`Estimator`] and [`Controller`].
//!
//! A self-tuning loop has three parts. A **plant** is sampled with a zero-order
//! hold: the loop holds an input `u` over an interval `Ts`, the plant advances
//! and reports its outputs. An **estimator** fits a model that is linear in its
//! parameters, `y_t = φ_tᵀ θ + e_t`, one sample at a time. A **controller** turns a
//! reference and a measurement into an input and is then told the input the
//! plant really received (after saturation and any injected noise), so that an
//! adaptive law learns from what the plant saw.
//!
//! This crate holds the contracts and the small, allocation-free types at
//! their boundary: `#![no_std]`, no `unsafe`, `num-traits` (through
//! `selftune-model`) alone, so a controller written against it runs on a
//! microcontroller as well as in the simulator. No linear-algebra type
//! crosses these traits.
//!
//! # What lives where
//!
//! - [`plant`]: [`Plant`] and its capabilities [`Exogenous`],
//!   [`IntegrationStep`] and [`SteadyState`];
//! - [`estimator`]: [`Estimator`], its capabilities [`Covariance`],
//!   [`Forgetting`], [`Freeze`] and [`InputOutputEstimator`], [`Diagnostics`]
//!   and [`EstimatorFlags`];
//! - [`controller`]: [`Controller`] and [`Health`];
//! - from `selftune-model`, re-exported at the paths they had before the split:
//!   [`arx`] ([`ArxOrders`], [`InputOrders`], [`ArxParameters`],
//!   [`OperatingPoint`]), [`parameter_name`], [`error`] ([`ConfigError`]) and
//!   [`Scalar`].
//!
//! The algorithms shared by several implementation crates (regressors,
//! recursive wrappers, the Schur–Cohn test, the excitation measure, small-`n`
//! kernels) live in `selftune-kernels`; estimators in `selftune-rls`, laws
//! and the regulator in `selftune-control`, plants in `selftune-plants`. A
//! missing capability is a compile error: a plant without exogenous signals
//! does not implement [`Exogenous`].
//!
//! # Errors
//!
//! Each trait has an associated error type whose [`kind`](PlantError::kind)
//! returns a `#[non_exhaustive]` kind enum, in the style of `embedded-hal`:
//! generic code matches on kinds, implementations keep rich error types.
//! [`core::convert::Infallible`] implements every error trait, so a plant that
//! cannot fail says `type Error = Infallible`.
//!
//! # Example
//!
//! A controller that holds a constant input, driven by hand:
//!
//! ```
//! use core::convert::Infallible;
//! use selftune_core::Controller;
//!
//! struct Hold(f64);
//! impl Controller for Hold {
//!     type Error = Infallible;
//!     fn control(&mut self, _reference: f64, _measurement: f64) -> Result<f64, Infallible> {
//!         Ok(self.0)
//!     }
//!     fn applied(&mut self, _u: f64) {}
//! }
//!
//! let mut c = Hold(462.0);
//! assert_eq!(c.control(400.0, 399.0).unwrap(), 462.0);
//! ```
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![deny(rustdoc::broken_intra_doc_links)]

#[cfg(feature = "alloc")]
extern crate alloc;

pub mod controller;
pub mod estimator;
mod macros;
pub mod plant;

#[doc(inline)]
pub use selftune_model::{arx, error, parameter_name};
#[doc(inline)]
pub use selftune_model::{
    ArxOrders, ArxParameters, ConfigError, InputOrders, LabelledName, OperatingPoint,
    ParameterName, Scalar,
};

#[doc(inline)]
pub use controller::{Controller, ControllerError, ControllerErrorKind, Health};
#[doc(inline)]
pub use estimator::{
    Covariance, Diagnostics, Estimator, EstimatorError, EstimatorErrorKind, EstimatorFlags,
    Forgetting, Freeze, InputOutputEstimator, Weighting,
};
#[doc(inline)]
pub use plant::{Exogenous, IntegrationStep, Plant, PlantError, PlantErrorKind, SteadyState};
