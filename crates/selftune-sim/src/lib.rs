//! The closed-loop simulator of selftune: runner, events, noise, observers, metrics, scenario files and sweeps.
#![forbid(unsafe_code)]
#![deny(missing_docs)]
