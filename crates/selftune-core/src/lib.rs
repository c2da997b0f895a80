//! The traits of selftune: [`Plant`], [`Estimator`] and [`Controller`], and the
//! ARX model structure they share.
//!
//! A self-tuning loop has three parts. A **plant** is sampled with a zero-order
//! hold: the loop holds an input `u` over an interval `Ts`, the plant advances
//! and reports its outputs. An **estimator** fits a model that is linear in its
//! parameters, `y_t = φ_tᵀ θ + e_t`, one sample at a time. A **controller** turns a
//! reference and a measurement into an input and is then told the input the
//! plant really received (after saturation and any injected noise), so that an
//! adaptive law learns from what the plant saw.
//!
//! This crate holds only the contracts and the small, allocation-free types
//! at their boundary. It is `#![no_std]`, forbids `unsafe` and depends on
//! `num-traits` alone, so a controller written against it runs on a
//! microcontroller as well as in the simulator. No type of a linear-algebra
//! crate crosses these traits.
//!
//! # What lives where
//!
//! - [`plant`]: [`Plant`] and its capabilities [`Exogenous`] (signals by name),
//!   [`IntegrationStep`] (a changeable internal step) and [`SteadyState`];
//! - [`estimator`]: [`Estimator`] and its capabilities [`Covariance`],
//!   [`Forgetting`] and [`Freeze`], with [`Diagnostics`] and [`EstimatorFlags`];
//!   [`InputOutputEstimator`] for the estimators that form their regressor
//!   from `u` and `y` themselves (output error, Box–Jenkins);
//! - [`controller`]: [`Controller`] and [`Health`];
//! - [`arx`]: the model structure [`ArxOrders`] (ARX, ARMAX with `nc`, and
//!   several inputs with [`InputOrders`]), the parameter view
//!   [`ArxParameters`] and [`OperatingPoint`];
//! - [`parameter_name`]: the names of θ's entries ([`ParameterName`]);
//! - [`error`]: [`ConfigError`], refused configurations of these types.
//!
//! The algorithms that compute with these types and are shared by several
//! implementation crates (the regressors `ArxRegressor` and `MisoRegressor`,
//! the recursive wrappers `RecursiveArx` and `RecursiveMiso`, the
//! Schur–Cohn test, the excitation measure, the small-`n` kernels) live in
//! `selftune-kernels`. The implementations live elsewhere: estimators in
//! `selftune-rls`, laws and the regulator in `selftune-control`, plants and
//! their RK4 integrator in `selftune-plants`. A missing capability is a
//! compile error: a plant without exogenous signals simply does not
//! implement [`Exogenous`].
//!
//! Every trait is generic over the scalar `T: num_traits::Float`, `f64` by
//! default, so `f32` targets work.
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

pub mod arx;
pub mod controller;
pub mod error;
pub mod estimator;
mod flags;
pub mod parameter_name;
pub mod plant;

#[doc(inline)]
pub use arx::{ArxOrders, ArxParameters, InputOrders, OperatingPoint};
#[doc(inline)]
pub use controller::{Controller, ControllerError, ControllerErrorKind, Health};
#[doc(inline)]
pub use error::ConfigError;
#[doc(inline)]
pub use estimator::{
    Covariance, Diagnostics, Estimator, EstimatorError, EstimatorErrorKind, EstimatorFlags,
    Forgetting, Freeze, InputOutputEstimator, Weighting,
};
pub use parameter_name::{LabelledName, ParameterName};
#[doc(inline)]
pub use plant::{Exogenous, IntegrationStep, Plant, PlantError, PlantErrorKind, SteadyState};

/// The scalar every selftune trait is generic over: `f64` by default, `f32` on small targets.
///
/// It is `num_traits::Float` plus the bounds the implementations need; it is
/// implemented for every such type.
pub trait Scalar: num_traits::Float + core::fmt::Debug + Default + 'static {}
impl<T: num_traits::Float + core::fmt::Debug + Default + 'static> Scalar for T {}
