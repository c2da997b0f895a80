//! `selftune identify` with several inputs (issue 30 §1): `--u u,v --nb 2,1
//! --nk 1,0`, batch against a least-squares solution computed here by faer's
//! QR on a stacked regressor built here, recursive RLS against the batch fit,
//! the per-input column names, and the flags' errors.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use faer::prelude::*;
use faer::Mat;

// the record's white sequences and the output's text, as the identifiability tests make them
use super::identifiability::{text, white};

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("selftune-miso-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `y_t = 0.6 y_{t−1} − 0.1 y_{t−2} + 1.0 u_{t−1} + 0.4 u_{t−2} − 2.0 v_t + σ e_t`
/// from rest.
fn record(n: usize, sigma: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let (u, v, e) = (white(n, 7), white(n, 11), white(n, 13));
    let mut y = vec![0.0; n];
    let at = |x: &[f64], t: usize, k: usize| if t >= k { x[t - k] } else { 0.0 };
    for t in 0..n {
        y[t] = 0.6 * at(&y, t, 1) - 0.1 * at(&y, t, 2) + at(&u, t, 1) + 0.4 * at(&u, t, 2)
            - 2.0 * v[t]
            + sigma * e[t];
    }
    (u, v, y)
}

fn write(dir: &Path, u: &[f64], v: &[f64], y: &[f64]) -> PathBuf {
    let mut t = String::from("k,u,torque,y\n");
    for k in 0..y.len() {
        t.push_str(&format!("{k},{},{},{}\n", u[k], v[k], y[k]));
    }
    let p = dir.join("d.csv");
    std::fs::write(&p, t).unwrap();
    p
}

fn identify(data: &Path, out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_selftune"))
        .args(["identify", "--u", "u,torque", "--na", "2"])
        .args(extra)
        .arg("--data")
        .arg(data)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// The header and the estimate of the last row.
fn last_row(out: &Path) -> (Vec<String>, Vec<f64>) {
    let t = std::fs::read_to_string(out).unwrap();
    let header = t
        .lines()
        .next()
        .unwrap()
        .split(',')
        .map(String::from)
        .collect();
    let last = t.lines().last().unwrap();
    let cells: Vec<f64> = last.split(',').map(|c| c.parse().unwrap()).collect();
    (header, cells[1..cells.len() - 1].to_vec())
}

/// Least squares on rows `t ≥ first` of `[−y_{t−1}, −y_{t−2}, u_{t−1}, u_{t−2}, v_t]`
/// (zero before the record).
fn reference_from(first: usize, u: &[f64], v: &[f64], y: &[f64]) -> Vec<f64> {
    let rows = y.len() - first;
    let at = |x: &[f64], t: usize, k: usize| if t >= k { x[t - k] } else { 0.0 };
    let phi = Mat::from_fn(rows, 5, |r, j| {
        let t = r + first;
        [-at(y, t, 1), -at(y, t, 2), at(u, t, 1), at(u, t, 2), v[t]][j]
    });
    let rhs = Mat::from_fn(rows, 1, |r, _| y[r + first]);
    let sol = phi.qr().solve_lstsq(&rhs);
    (0..5).map(|i| sol[(i, 0)]).collect()
}

/// The batch fit's rows: the complete ones, `t ≥ 2`.
fn reference(u: &[f64], v: &[f64], y: &[f64]) -> Vec<f64> {
    reference_from(2, u, v, y)
}

#[test]
fn batch_matches_an_independent_qr_solution_and_names_b_per_input() {
    let dir = temp("batch");
    let (u, v, y) = record(2000, 0.05);
    let d = write(&dir, &u, &v, &y);
    let out = dir.join("o.csv");
    let o = identify(
        &d,
        &out,
        &["--nb", "2,1", "--nk", "1,0", "--method", "batch"],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let (header, theta) = last_row(&out);
    assert_eq!(
        header,
        ["k", "a1", "a2", "b0_u", "b1_u", "b0_torque", "error"],
        "the B columns are named per input"
    );
    let want = reference(&u, &v, &y);
    for (i, (g, w)) in theta.iter().zip(&want).enumerate() {
        assert!((g - w).abs() < 1e-9, "θ[{i}] = {g}, QR {w}");
    }
    // near the truth too (σ = 0.05 on 2000 rows)
    for (g, w) in theta.iter().zip([-0.6, 0.1, 1.0, 0.4, -2.0]) {
        assert!((g - w).abs() < 0.02, "{theta:?}");
    }
    let s = text(&o.stdout);
    assert!(s.contains("ARX(2, [2, 1], [1, 0]) by batch"), "{s}");
    assert!(s.contains("B(q⁻¹) of torque: b0_torque = "), "{s}");
}

/// RLS at λ = 1 from P₀ = 10⁸·I minimizes `Σ ε_t² + θᵀP₀⁻¹θ` over every
/// row, the first two with the zero history before the record: the least
/// squares of those rows (QR here) to within the prior's pull, and the batch
/// fit (complete rows only) to within those two rows' noise.
#[test]
fn recursive_rls_at_lambda_one_with_a_large_prior_equals_batch() {
    let dir = temp("rls");
    let (u, v, y) = record(2000, 0.05);
    let d = write(&dir, &u, &v, &y);
    let out = dir.join("o.csv");
    let args = [
        "--nb", "2,1", "--nk", "1,0", "--method", "rls", "--p0", "1e8",
    ];
    let o = identify(&d, &out, &args);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let (_, rls) = last_row(&out);
    let every_row = reference_from(0, &u, &v, &y);
    for (r, w) in rls.iter().zip(&every_row) {
        assert!(
            (r - w).abs() < 1e-6,
            "rls {rls:?}, QR of every row {every_row:?}"
        );
    }
    let o = identify(
        &d,
        &out,
        &["--nb", "2,1", "--nk", "1,0", "--method", "batch"],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let (_, batch) = last_row(&out);
    for (r, b) in rls.iter().zip(&batch) {
        assert!((r - b).abs() < 1e-3, "rls {rls:?}, batch {batch:?}");
    }
}

#[test]
fn one_nb_value_applies_to_every_input_and_nb_zero_leaves_one_out() {
    let dir = temp("lists");
    let (u, v, y) = record(500, 0.0);
    let d = write(&dir, &u, &v, &y);
    let out = dir.join("o.csv");
    // nk defaults to 1 for each input; one nb for both
    let o = identify(&d, &out, &["--nb", "2", "--method", "batch"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let (header, _) = last_row(&out);
    assert_eq!(header[3..7], ["b0_u", "b1_u", "b0_torque", "b1_torque"]);
    // nb = 0 for the torque: its column is left out
    let o = identify(
        &d,
        &out,
        &["--nb", "2,0", "--nk", "1,0", "--method", "batch"],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let (header, _) = last_row(&out);
    assert_eq!(header, ["k", "a1", "a2", "b0_u", "b1_u", "error"]);
}

#[test]
fn list_errors_name_the_flag() {
    let dir = temp("errors");
    let (u, v, y) = record(300, 0.0);
    let d = write(&dir, &u, &v, &y);
    let out = dir.join("o.csv");
    let o = identify(&d, &out, &["--nb", "2,1,1", "--method", "batch"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("--nb has 3 values for 2 inputs"),
        "{}",
        text(&o.stderr)
    );
    let o = identify(
        &d,
        &out,
        &["--nb", "2,1", "--nk", "1,0,0", "--method", "batch"],
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("--nk has 3 values"),
        "{}",
        text(&o.stderr)
    );
    let o = Command::new(env!("CARGO_BIN_EXE_selftune"))
        .args(["identify", "--u", "u,load", "--na", "2", "--nb", "2"])
        .arg("--data")
        .arg(&d)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let e = text(&o.stderr);
    assert!(e.contains("line 1: no column `load`"), "{e}");
    // one input keeps nk ≥ 1
    let o = Command::new(env!("CARGO_BIN_EXE_selftune"))
        .args([
            "identify", "--u", "u", "--na", "2", "--nb", "2", "--nk", "0",
        ])
        .arg("--data")
        .arg(&d)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("--nk 0: with one input"),
        "{}",
        text(&o.stderr)
    );
}
