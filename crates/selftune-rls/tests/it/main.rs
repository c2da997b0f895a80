//! The integration tests of this crate, one module per file, in one test
//! binary (one link against faer instead of one per file; issue 25 §7).
//! Run one file's tests with `cargo test -p <crate> --test it <file>::`.

mod api;
mod armax;
mod bj;
mod common;
mod deferred;
mod forgetting;
mod miso;
mod oe;
mod pem;
mod prior;
mod properties;
mod robust;
mod weighted;
mod window;
