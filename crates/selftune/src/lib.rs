//! selftune: adaptive (self-tuning) control.
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub use selftune_control as control;
pub use selftune_core as core;
pub use selftune_plants as plants;
pub use selftune_rls as rls;
pub use selftune_sim as sim;
