//! The names a self-tuning loop needs, in one import: `use selftune::prelude::*;`.
//!
//! The traits ([`Plant`], [`Estimator`], [`Controller`] and their
//! capabilities), the ARX model types, the estimators, the laws and the
//! regulator, and the simulator's builder and results. Everything else stays
//! in its crate's module ([`crate::rls`], [`crate::control`], …).
//!
//! # Examples
//!
//! ```
//! use selftune::prelude::*;
//!
//! let orders = ArxOrders::new(1, 1, 1)?;
//! let est = Rls::builder(2).initial_parameters(&[-0.9, 0.1]).build()?;
//! let mut reg = SelfTuningRegulator::builder(orders, est, Gmv::minimum_variance()).build()?;
//! let u: f64 = reg.control(1.0, 0.0)?;
//! reg.applied(u);
//! assert!(u.is_finite());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! With the feature `csv`, the prelude has the trace writer too (and with
//! `plot`, `standard_plots`):
//!
//! ```
//! # #[cfg(feature = "csv")] {
//! use selftune::plants::Fopdt;
//! use selftune::prelude::*;
//!
//! let plant = Fopdt::new(1.0, 0.2, 0.0, 0.01)?;
//! let result = Simulation::open_loop(plant, 0.5, 0.01)?.duration(0.1).run()?;
//! let mut csv = Vec::new();
//! write_trace(&mut csv, &result.trace)?;
//! assert_eq!(csv.iter().filter(|&&b| b == b'\n').count(), 1 + result.trace.len());
//! # }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub use selftune_core::{
    ArxOrders, ArxParameters, Controller, Covariance, Estimator, Exogenous, Freeze, Health,
    IntegrationStep, OperatingPoint, Plant, SteadyState,
};
pub use selftune_kernels::{ArxRegressor, ArxStep, RecursiveArx};

pub use selftune_rls::{KalmanEstimator, NormalizedGradient, Rls, UdRls, WindowRls};

pub use selftune_control::{
    Actuator, B0Projection, FallbackPolicy, Gmv, Pi, PolePlacement, SelfTuningRegulator, UStar,
    WarmUp,
};

#[cfg(feature = "plot")]
pub use selftune_plot::standard_plots;
#[cfg(feature = "csv")]
pub use selftune_plot::{write_trace, write_trace_file};
pub use selftune_sim::metrics::FallbackSummary;
#[cfg(feature = "scenario")]
pub use selftune_sim::scenario::Scenario;
pub use selftune_sim::{
    Event, LoopMetrics, MetricsConfig, NoiseSpec, Observer, PrbsSpec, Record, Signal, SimResult,
    Simulation, Termination, Trace,
};
