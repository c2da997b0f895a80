//! The fixture of this crate's examples (hidden from the docs; not part of
//! the API).
//!
//! An example brings it in with one hidden line,
//! `# use selftune_control::doc_fixture::*;`: the [`KnownModel`] estimator
//! (a known, fixed θ, which keeps the examples' numbers exact) and the
//! [`Estimator`] trait its accessors need.

pub use crate::KnownModel;
pub use selftune_core::Estimator;
