//! The integration tests of this crate, one module per file, in one test
//! binary. Run one file's tests with `cargo test -p selftune-studies --test it <file>::`.

mod campaign;
mod scenario_roundtrip;
mod soak_feedforward;
