//! The printed lines and the CSV file of a residual analysis
//! ([`selftune_rls::residuals`]): `selftune identify`'s report and `--resid FILE`.

use std::path::Path;

use anyhow::{Context, Result};
use selftune_rls::residuals::{Validation, Verdict};

/// The printed lines: one per lag range.
pub fn report(v: &Validation) -> Vec<String> {
    let m = v.max_lag as isize;
    let line = |what: &str, r: Verdict| {
        format!(
            "  residuals {what}: {} (largest |ρ| = {:.3} at lag {}, 99 % bound {:.3}, N = {})",
            if r.pass { "pass" } else { "FAIL" },
            r.largest,
            r.at,
            v.bound,
            v.samples
        )
    };
    vec![
        line(&format!("whiteness, lags 1…{m}"), v.whiteness()),
        line(
            &format!("× input, lags 0…{m} (input effect missed)"),
            v.cross_range(0, m),
        ),
        line(
            &format!("× input, lags −{m}…−1 (feedback)"),
            v.cross_range(-m, -1),
        ),
    ]
}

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
