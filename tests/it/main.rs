//! The facade's integration tests (the top-level `tests/`), one module per
//! file, in one test binary (one link against faer instead of one per file;
//! issue 25 §7). Run one file's tests with
//! `cargo test -p selftune --test it <file>::`.
//!
//! The no-allocation tests share one counting global allocator: its counts
//! are per thread, so the other tests running beside them do not disturb
//! them.

mod counting_alloc;

#[global_allocator]
static GLOBAL: counting_alloc::Counting = counting_alloc::Counting;

mod alloc_control;
mod alloc_estimators;
mod alloc_feedforward;
mod alloc_miso;
mod alloc_mrac;
mod alloc_oe;
mod alloc_plants;
#[cfg(feature = "scenario")]
mod alloc_sim;
#[cfg(feature = "scenario")]
mod benchmarks;
#[cfg(feature = "scenario")]
mod closed_loop;
#[cfg(feature = "scenario")]
mod feedforward_dwig;
mod measured_channel;
mod mv_floor;
mod regulator;
mod supervision_gate;
