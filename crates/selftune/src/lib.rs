#![doc = include_str!("../../../README.md")]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![deny(rustdoc::broken_intra_doc_links)]

/// Control laws and the self-tuning regulator ([`selftune_control`]).
pub use selftune_control as control;
/// The traits and core types ([`selftune_core`]), and the regressors and
/// recursive wrappers of [`selftune_kernels`] at the paths they had before
/// they moved there (`selftune::core::ArxRegressor` is
/// [`selftune::kernels::ArxRegressor`](crate::kernels::ArxRegressor)).
pub mod core {
    pub use selftune_core::*;
    pub use selftune_kernels::{
        ArxRegressor, ArxStep, MisoRegressor, RecursiveArx, RecursiveArxError, RecursiveMiso,
    };
    // The module paths of the algorithms before they left the core.
    #[doc(hidden)]
    pub use selftune_kernels::{
        arx_regressor as regressor, miso_regressor as miso, persistent_excitation as excitation,
        recursive_arx as recursive, recursive_miso, schur_cohn as poly,
    };
}
/// The algorithms the estimators and the laws share ([`selftune_kernels`]):
/// the ARX and MISO regressors, the recursive wrappers, the Schur–Cohn test,
/// the excitation measure and the small-`n` kernels.
pub use selftune_kernels as kernels;
/// The reference plant and simple plants ([`selftune_plants`]).
pub use selftune_plants as plants;
/// Traces and plots of any run ([`selftune_plot`]): the trace CSV writer with
/// the feature `csv`, line charts and heat maps (PNG and SVG) with `plot`.
#[cfg(any(feature = "csv", feature = "plot"))]
pub use selftune_plot as plot;
/// The estimator family ([`selftune_rls`]).
pub use selftune_rls as rls;
/// The closed-loop simulator ([`selftune_sim`]).
pub use selftune_sim as sim;
/// The studies of `selftune paper` and `selftune faults` as a library
/// ([`selftune_studies`]; feature `studies`): Table I and the studies beyond
/// it, the fault campaign on a plant and controllers of your own, the soak.
#[cfg(feature = "studies")]
pub use selftune_studies as studies;

pub mod prelude;

#[doc = include_str!("../tuning.md")]
pub mod tuning {}
