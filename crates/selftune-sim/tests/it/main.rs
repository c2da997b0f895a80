//! The integration tests of this crate, one module per file, in one test
//! binary (one link against faer instead of one per file; issue 25 §7).
//! Run one file's tests with `cargo test -p selftune-sim --test it <file>::`.

#[cfg(feature = "scenario")]
mod forwarding;
mod linear_scenarios;
mod mrac_scenarios;
mod robust;
#[cfg(feature = "scenario")]
mod scenario_roundtrip;
