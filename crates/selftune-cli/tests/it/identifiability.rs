//! `selftune identify` refuses only numerically rank-deficient data (issue 26
//! §1): white-noise, PRBS and multi-sine records fit by default at orders up
//! to na = nb = 10 and match a least-squares solution computed here by faer's
//! QR on a regressor matrix built here; a nearly collinear pair of columns
//! (1e-14 apart) is refused with its rank.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use faer::prelude::*;
use faer::Mat;

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("selftune-ident-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub(super) fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A reproducible white sequence on (−1, 1) (xorshift).
pub(super) fn white(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        })
        .collect()
}

/// A maximum-length PRBS of ±1 from the 11-bit register x¹¹ + x⁹ + 1 (period 2047).
fn prbs(n: usize) -> Vec<f64> {
    let mut r: u16 = 0x5a5;
    (0..n)
        .map(|_| {
            let bit = ((r >> 10) ^ (r >> 8)) & 1;
            r = ((r << 1) | bit) & 0x7ff;
            if bit == 1 {
                1.0
            } else {
                -1.0
            }
        })
        .collect()
}

/// A sum of 16 sines at distinct frequencies with Schroeder phases
/// (persistently exciting of order 32, more than 20 parameters).
fn multisine(n: usize) -> Vec<f64> {
    let k = 16;
    (0..n)
        .map(|t| {
            (1..=k)
                .map(|i| {
                    let f = 0.45 * i as f64 / k as f64; // cycles per sample, < 0.5
                    let phase = -std::f64::consts::PI * (i * (i - 1)) as f64 / k as f64;
                    (2.0 * std::f64::consts::PI * f * t as f64 + phase).sin()
                })
                .sum::<f64>()
                / (k as f64).sqrt()
        })
        .collect()
}

/// `A(q⁻¹) = ∏(1 − pᵢ q⁻¹)` for real poles `pᵢ`: `[a1 … a_na]`.
fn a_from_poles(poles: &[f64]) -> Vec<f64> {
    let mut c = vec![1.0];
    for &p in poles {
        let mut next = vec![0.0; c.len() + 1];
        for (i, &v) in c.iter().enumerate() {
            next[i] += v;
            next[i + 1] -= p * v;
        }
        c = next;
    }
    c[1..].to_vec()
}

/// The ARX system `A y = B u_{t−1} + e` with a white equation error `e` of
/// `noise` times the noise-free output's standard deviation (the ARX model's
/// own noise, so least squares is consistent): `(θ = [a…, b…], y)`.
fn simulate(a: &[f64], b: &[f64], u: &[f64], noise: f64) -> (Vec<f64>, Vec<f64>) {
    let run = |e: &[f64]| {
        let at = |v: &[f64], t: usize, k: usize| if t >= k { v[t - k] } else { 0.0 };
        let mut y = vec![0.0; u.len()];
        for t in 0..u.len() {
            let ar: f64 = a
                .iter()
                .enumerate()
                .map(|(i, ai)| ai * at(&y, t, i + 1))
                .sum();
            let ma: f64 = b
                .iter()
                .enumerate()
                .map(|(j, bj)| bj * at(u, t, j + 1))
                .sum();
            y[t] = -ar + ma + e[t];
        }
        y
    };
    let clean = run(&vec![0.0; u.len()]);
    let mean = clean.iter().sum::<f64>() / clean.len() as f64;
    let sd = (clean.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / clean.len() as f64).sqrt();
    // white on (−1, 1) has standard deviation 1/√3
    let e: Vec<f64> = white(u.len(), 99)
        .iter()
        .map(|w| noise * sd * 3f64.sqrt() * w)
        .collect();
    (a.iter().chain(b).copied().collect(), run(&e))
}

fn write_data(dir: &Path, name: &str, u: &[f64], y: &[f64]) -> PathBuf {
    let mut t = String::from("u,y\n");
    for (u, y) in u.iter().zip(y) {
        t.push_str(&format!("{u},{y}\n"));
    }
    let p = dir.join(name);
    std::fs::write(&p, t).unwrap();
    p
}

fn identify(data: &Path, out: &Path, na: usize, nb: usize) -> Output {
    Command::new(env!("CARGO_BIN_EXE_selftune"))
        .args(["identify", "--method", "batch", "--nk", "1"])
        .args(["--na", &na.to_string(), "--nb", &nb.to_string()])
        .arg("--data")
        .arg(data)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// The estimate in the last row of identify's output.
fn estimate(out: &Path, n: usize) -> Vec<f64> {
    let t = std::fs::read_to_string(out).unwrap();
    let last = t.lines().last().unwrap();
    let cells: Vec<f64> = last.split(',').map(|c| c.parse().unwrap()).collect();
    cells[1..=n].to_vec()
}

/// Least squares on rows `t ≥ max(na, nb)` of `[−y_{t−1} … −y_{t−na}, u_{t−1} … u_{t−nb}]`,
/// by faer's QR.
fn reference(na: usize, nb: usize, u: &[f64], y: &[f64]) -> Vec<f64> {
    let first = na.max(nb);
    let rows = y.len() - first;
    let phi = Mat::from_fn(rows, na + nb, |r, j| {
        let t = r + first;
        if j < na {
            -y[t - j - 1]
        } else {
            u[t - (j - na) - 1]
        }
    });
    let rhs = Mat::from_fn(rows, 1, |r, _| y[r + first]);
    let sol = phi.qr().solve_lstsq(&rhs);
    (0..na + nb).map(|i| sol[(i, 0)]).collect()
}

fn poles(na: usize) -> Vec<f64> {
    (0..na).map(|i| 0.85 - 0.15 * i as f64).collect()
}

fn b_coefficients(nb: usize) -> Vec<f64> {
    (0..nb)
        .map(|j| if j % 2 == 0 { 1.0 } else { -0.5 } / (j + 1) as f64)
        .collect()
}

/// White noise, PRBS and a multi-sine at na = nb ∈ {2, 5, 10}: each fits by
/// default (exit 0, full rank reported) and matches the QR solution of this
/// file to 1e-9 (relative).
#[test]
fn well_posed_records_fit_by_default_and_match_an_independent_qr_solution() {
    let dir = temp("inputs");
    let n_rows = 2000;
    for (name, u) in [
        ("white", white(n_rows, 7)),
        ("prbs", prbs(n_rows)),
        ("multisine", multisine(n_rows)),
    ] {
        for order in [2, 5, 10] {
            let (_, y) = simulate(
                &a_from_poles(&poles(order)),
                &b_coefficients(order),
                &u,
                0.01,
            );
            let data = write_data(&dir, &format!("{name}{order}.csv"), &u, &y);
            let out = dir.join(format!("{name}{order}.out.csv"));
            let o = identify(&data, &out, order, order);
            assert!(
                o.status.success(),
                "{name}, order {order}: {}",
                text(&o.stderr)
            );
            let full = format!("numerical rank {n} of {n}", n = 2 * order);
            assert!(text(&o.stdout).contains(&full), "{}", text(&o.stdout));
            let got = estimate(&out, 2 * order);
            let want = reference(order, order, &u, &y);
            let scale = want.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            for (g, w) in got.iter().zip(&want) {
                assert!(
                    (g - w).abs() <= 1e-9 * scale,
                    "{name}, order {order}: {got:?} vs {want:?}"
                );
            }
        }
    }
}

/// The issue's case: 3,000 rows of ARX(4, 5, 1) driven by white noise, a
/// noise of 1 % of the output. It fits (it was refused for κ_F > 10⁴), within
/// 2 % of the largest true parameter, and the report states full rank with
/// the singular values.
#[test]
fn the_issues_arx_4_5_1_white_noise_record_fits_by_default() {
    let dir = temp("issue");
    let u = white(3000, 21);
    let a = a_from_poles(&[0.9, 0.8, 0.6, -0.3]);
    let b = [1.0, 0.5, -0.3, 0.2, 0.1];
    let (theta, y) = simulate(&a, &b, &u, 0.01);
    let data = write_data(&dir, "issue.csv", &u, &y);
    let out = dir.join("o.csv");
    let o = identify(&data, &out, 4, 5);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s = text(&o.stdout);
    let line = s.lines().find(|l| l.contains("identifiability:")).unwrap();
    println!("{line}");
    println!("{}", s.lines().find(|l| l.contains("excitation:")).unwrap());
    assert!(line.contains("numerical rank 9 of 9"), "{line}");
    let got = estimate(&out, 9);
    let scale = theta.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (g, t) in got.iter().zip(&theta) {
        assert!((g - t).abs() < 0.02 * scale, "{got:?} vs {theta:?}");
    }
}

/// Two regressor columns equal to 1e-14 (an input whose lags differ by
/// 1e-14 relative: `u_t = 1 + 10⁻¹⁴·w_t` with nb = 2): refused, with the rank.
#[test]
fn a_nearly_collinear_pair_of_columns_is_refused_with_its_rank() {
    let dir = temp("collinear");
    let u: Vec<f64> = white(400, 5).iter().map(|w| 1.0 + 1e-14 * w).collect();
    let (_, y) = simulate(&[-0.8], &[0.5, 0.2], &u, 0.01);
    let data = write_data(&dir, "c.csv", &u, &y);
    let o = identify(&data, &dir.join("o.csv"), 1, 2);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stdout));
    let e = text(&o.stderr);
    assert!(e.contains("numerical rank 2 of 3"), "{e}");
    assert!(e.contains("singular values ["), "{e}");
}

/// `--out` that is not a regular file (issue 26 §2): a link to `/dev/full`
/// fails with exit 1 naming the path given (ENOSPC), and the device stays a
/// device; a link to `/dev/stdout` gets the CSV on the command's stdout and
/// stays a link.
#[cfg(target_os = "linux")]
#[test]
fn an_output_that_is_not_a_regular_file_is_written_directly() {
    use std::os::unix::fs::{symlink, FileTypeExt};
    let dir = temp("devices");
    let u = white(300, 3);
    let (_, y) = simulate(&[-0.5], &[1.0], &u, 0.01);
    let data = write_data(&dir, "d.csv", &u, &y);
    let link = dir.join("full.csv");
    symlink("/dev/full", &link).unwrap();
    let o = identify(&data, &link, 1, 1);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stdout));
    let e = text(&o.stderr);
    assert!(e.contains("full.csv") && e.contains("No space left"), "{e}");
    assert!(std::fs::metadata("/dev/full")
        .unwrap()
        .file_type()
        .is_char_device());
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    // /dev/stdout through a link in the temporary folder (a broken rule run
    // as root must not be able to replace the real /dev/stdout)
    let out = dir.join("stdout.csv");
    symlink("/dev/stdout", &out).unwrap();
    let o = identify(&data, &out, 1, 1);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("k,a1,b0,error"),
        "{}",
        text(&o.stdout)
    );
    assert!(std::fs::symlink_metadata(&out)
        .unwrap()
        .file_type()
        .is_symlink());
}
