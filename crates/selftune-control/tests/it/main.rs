//! The integration tests of this crate, one module per file, in one test
//! binary (one link against faer instead of one per file; issue 25 §7).
//! Run one file's tests with `cargo test -p <crate> --test it <file>::`.

mod armax_law;
mod feedforward;
mod gpc;
mod mrac;
mod properties;
mod supervision_held;
