//! The library half of the `selftune` command line: what its integration
//! tests reach through a public surface. It holds the atomic output writing
//! ([`atomic`]), so that its tests (links, devices, FIFOs, a failed command
//! leaving nothing behind) live in `tests/it` with the other tests of the
//! command line instead of inside `src`. Argument parsing, the subcommands
//! and the exit codes are the binary's (`src/main.rs`).
//!
//! The module stays in this crate rather than in a library crate such as
//! `selftune-studies`: it implements the command line's contract on output
//! folders (`--force`, whole-or-nothing outputs, one-line errors with the
//! path, carried by `anyhow` as every command's errors are), not a study.
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod atomic;
