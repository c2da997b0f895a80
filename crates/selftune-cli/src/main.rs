//! The `selftune` command line.
fn main() {}
