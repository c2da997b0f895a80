//! Recursive least squares with forgetting and its robust variants, Kalman
//! and gradient estimators, and batch least squares, on faer.
//!
//! Every estimator fits `y_t = φ_tᵀ θ + e_t` one sample at a time and
//! implements [`selftune_core::Estimator`]. A builder's `build` validates the
//! configuration and refuses it with a [`BuildError`]; `update` refuses a
//! sample with an [`RlsError`], the one step error of every estimator here, so
//! a runner can hold `Box<dyn Estimator<f64, Error = RlsError>>`; the
//! [`batch`] functions return a [`BatchError`]. Every default (P₀, λ, the
//! Kalman `R1`/`R2`, the gradient's gain and bias) is defined once, in the
//! [table of defaults](defaults), which the scenario files and the CLI read
//! too.
//!
//! | type | update | covariance |
//! |---|---|---|
//! | [`Rls`] | RLS with exponential or directional forgetting, guards, resets, dead zone, [`projection`] onto a prior set | `P`, exactly symmetric |
//! | [`UdRls`] | Bierman's UD-factorized RLS | `P = U D Uᵀ` |
//! | [`KalmanEstimator`] | Kalman filter for random-walk parameters (`R1`, `R2`) | `P` |
//! | [`NormalizedGradient`] | normalized gradient (adaptation gain, bias) | none |
//! | [`WindowRls`] | exact least squares over the last `L` samples (sliding window) | `(ΦᵀΦ + P₀⁻¹)⁻¹` (kept, or `R⁻¹R⁻ᵀ` in the factor form) |
//! | [`Els`] | ARMAX: extended least squares (past a-posteriori residuals in `φ`) | `P` of the inner [`Rls`] |
//! | [`Rml`] | ARMAX: recursive maximum likelihood (`φ` filtered by `1/Ĉ`, `Ĉ` projected stable) | `P` of the inner [`Rls`] |
//! | [`Oe`] | output error, one `F` per input (gradient filtered by `1/F̂`, `F̂` projected stable) | `P` of the inner [`Rls`] |
//! | [`Bj`] | Box–Jenkins (gradient filtered by `D̂/(Ĉ F̂)`, `F̂` and `Ĉ` projected stable) | `P` of the inner [`Rls`] |
//!
//! The ARMAX estimators are fed as [`Rls`] is, with the ARX part of the
//! regressor (`na + nb (+1)` entries, as
//! [`ArxRegressor`](selftune_kernels::ArxRegressor) forms it); they keep the
//! residual history that multiplies `c1 … c_nc` themselves. [`Oe`] and [`Bj`]
//! form their whole regressor from their own simulated outputs, so they take
//! the current inputs `u_t` instead
//! ([`InputOutputEstimator`](selftune_core::InputOutputEstimator)); [`pem`]
//! fits the same models offline by Levenberg–Marquardt.
//!
//! The regressor, the recursive ARX/MISO wrappers, the Schur–Cohn test, the
//! excitation measure and the small-`n` kernels these estimators use are
//! shared with the control laws and live in [`selftune_kernels`]; the traits
//! they implement are [`selftune_core`]'s.
//!
//! [`batch`] holds offline least squares (faer QR), an ARX fit and the
//! regularized solution RLS computes recursively. A fitted model is judged
//! by [`validation`] (NRMSE fit, one-step and simulated predictions, the
//! excitation of a record) and [`residuals`] (whiteness of the residuals,
//! their independence of the input). Each estimator's page gives
//! its update and its knobs; choosing λ and P₀ is in the facade's tuning guide
//! (`selftune::tuning`).
//!
//! faer does the numerically delicate work (Cholesky and LDLᵀ factorizations
//! of `P₀`, eigenvalues for conditioning, QR for batch problems), always in
//! `f64`; the per-step updates are tight loops over faer's column slices
//! (faer's per-call overhead dominates at `n ≤ 32`), allocate nothing and keep
//! `P` exactly symmetric. faer stays inside: the public API takes and returns
//! slices, and a matrix is read through a [`MatrixView`].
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
//! ```
//! use selftune_core::{Estimator, EstimatorFlags};
//! use selftune_rls::Rls;
//!
//! let mut est = Rls::builder(2)
//!     .forgetting_factor(0.995)
//!     .initial_parameters(&[0.0, 0.0])
//!     .initial_covariance_scalar(1.0e4)
//!     .trace_bound(1.0e5)
//!     .build()?;
//! for t in 0..100 {
//!     let phi = [1.0, (t as f64 * 0.7).sin()];
//!     est.update(&phi, 3.0 * phi[0] - 2.0 * phi[1])?;
//! }
//! assert!((est.parameters()[0] - 3.0).abs() < 1e-4);
//! let d = est.diagnostics();
//! assert!(d.a_posteriori_error.abs() <= d.a_priori_error.abs());
//! assert!(!d.flags.contains(EstimatorFlags::FROZEN));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![deny(rustdoc::broken_intra_doc_links)]

extern crate alloc;

mod armax;
pub mod batch;
pub mod bj;
mod build_checks;
mod covariance;
pub mod defaults;
pub mod els;
mod error;
pub mod excitation;
pub mod gradient;
mod io_model;
mod io_orders;
pub mod kalman;
mod kernel;
mod matrix;
pub mod oe;
pub mod offline;
mod options;
pub mod pem;
pub mod projection;
pub mod residuals;
pub mod rls;
mod rls_builder;
pub mod rml;
pub mod ud;
pub mod validation;
pub mod window;

#[doc(inline)]
pub use els::{Els, ElsBuilder};
#[doc(inline)]
pub use error::{BatchError, BuildError, RlsError};
#[doc(inline)]
pub use gradient::{NormalizedGradient, NormalizedGradientBuilder};
#[doc(inline)]
pub use kalman::{KalmanBuilder, KalmanEstimator};
#[doc(inline)]
pub use matrix::MatrixView;
#[doc(inline)]
pub use options::{CovarianceReset, CovarianceUpdate, Forgetting, Guard};
#[doc(inline)]
pub use projection::ParameterSet;
#[doc(inline)]
pub use rls::Rls;
#[doc(inline)]
pub use rls_builder::RlsBuilder;
#[doc(inline)]
pub use rml::{Rml, RmlBuilder};
#[doc(inline)]
pub use ud::{UdRls, UdRlsBuilder};
#[doc(inline)]
pub use window::{WindowForm, WindowRls, WindowRlsBuilder};
// output error, Box–Jenkins and the batch prediction-error fit (issue 30 §2)
#[doc(inline)]
pub use bj::{Bj, BjBuilder, BjOrders};
#[doc(inline)]
pub use oe::{Oe, OeBuilder, OeOrders, RecursionForm};
