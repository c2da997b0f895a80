//! `selftune paper`: the slot of the paper job (issue 7).
//!
//! Not built yet: the paper helper replaces this module. The entry point and
//! its arguments are fixed so the CLI's shape does not change.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::Args;

/// Arguments of `selftune paper`.
#[derive(Debug, Args)]
pub struct PaperArgs {
    /// The output folder (default: selftune-out/paper).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs the paper job.
pub fn run(args: PaperArgs) -> Result<()> {
    let _ = args.out.unwrap_or_else(|| crate::default_out("paper"));
    bail!("`selftune paper` is not yet implemented")
}
