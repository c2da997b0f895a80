//! The integration tests of selftune-core: one binary, one module per file.

mod controller;
mod estimator;
mod forwarders;
mod orders;
