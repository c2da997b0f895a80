//! The CSV file of a residual analysis ([`selftune_rls::residuals`]):
//! `selftune identify --resid FILE` (the printed lines are
//! [`Validation::report`]'s).

use std::path::Path;

use anyhow::{Context, Result};
use selftune_rls::residuals::Validation;

/// Writes `lag,autocorrelation,cross_correlation,bound` for `τ = −M … M`
/// (the autocorrelation is even: `ρ_e(−τ) = ρ_e(τ)`) to `tmp`; errors name `path`.
pub fn write_csv(v: &Validation, tmp: &Path, path: &Path) -> Result<()> {
    let ctx = || format!("writing {}", path.display());
    let mut w = csv::Writer::from_path(tmp).with_context(ctx)?;
    w.write_record(["lag", "autocorrelation", "cross_correlation", "bound"])
        .with_context(ctx)?;
    let m = v.max_lag as isize;
    for t in -m..=m {
        w.write_record([
            t.to_string(),
            v.auto[t.unsigned_abs()].to_string(),
            v.cross[(t + m) as usize].to_string(),
            v.bound.to_string(),
        ])
        .with_context(ctx)?;
    }
    w.flush().with_context(ctx)
}
