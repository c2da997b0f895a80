//! The integration tests of this crate, one module per file, in one test
//! binary (one link against faer instead of one per file; issue 25 §7).
//! Run one file's tests with `cargo test -p <crate> --test it <file>::`.

mod atomic;
mod autotune;
mod cli;
mod error_messages;
mod faults;
mod golden;
mod identifiability;
mod identify_checks;
mod identify_miso;
mod paper;
mod paper_values;
mod plot_hang;
mod robust;
