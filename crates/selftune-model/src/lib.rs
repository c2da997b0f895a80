//! The model structure of selftune: the orders of an ARX, ARMAX or MISO
//! model, a read-only view of its parameter vector θ, the names of θ's
//! entries and the operating point of deviation variables.
//!
//! These are data, not contracts: `selftune-core` holds the traits
//! (`Plant`, `Estimator`, `Controller`) and depends on this crate, which it
//! re-exports at the same paths (`selftune_core::ArxOrders`,
//! `selftune_core::arx::MAX_INPUTS`, `selftune_core::ConfigError`, …), so
//! code written against the core never names this crate. Like the core it
//! is `#![no_std]`, forbids `unsafe` and depends on `num-traits` alone; it
//! needs no `alloc`.
//!
//! # What lives where
//!
//! - [`arx`]: [`ArxOrders`] (ARX, ARMAX with `nc`, several inputs with
//!   [`InputOrders`]), the parameter view [`ArxParameters`] and
//!   [`OperatingPoint`];
//! - [`parameter_name`]: the names of θ's entries ([`ParameterName`],
//!   [`LabelledName`]);
//! - [`error`]: [`ConfigError`], refused configurations of these types;
//! - [`Scalar`]: the scalar bound every selftune trait and type is generic over.
//!
//! The algorithms that compute with these types (the regressors, the
//! Schur–Cohn test, …) live in `selftune-kernels`.
//!
//! # Example
//!
//! The seed's model and the names of its parameters:
//!
//! ```
//! use selftune_model::ArxOrders;
//!
//! let orders = ArxOrders::new(4, 5, 1)?;
//! let names: Vec<String> = (0..orders.n_parameters())
//!     .map(|i| orders.parameter_name(i).to_string())
//!     .collect();
//! assert_eq!(names, ["a1", "a2", "a3", "a4", "b0", "b1", "b2", "b3", "b4"]);
//! # Ok::<(), selftune_model::ConfigError>(())
//! ```
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![deny(rustdoc::broken_intra_doc_links)]

pub mod arx;
pub mod error;
pub mod parameter_name;

#[doc(inline)]
pub use arx::{ArxOrders, ArxParameters, InputOrders, OperatingPoint};
#[doc(inline)]
pub use error::ConfigError;
pub use parameter_name::{LabelledName, ParameterName};

/// The scalar every selftune trait is generic over: `f64` by default, `f32` on small targets.
///
/// It is `num_traits::Float` plus the bounds the implementations need; it is
/// implemented for every such type.
pub trait Scalar: num_traits::Float + core::fmt::Debug + Default + 'static {}
impl<T: num_traits::Float + core::fmt::Debug + Default + 'static> Scalar for T {}
