//! Big jobs and out-of-range sizes on the command line (issue 17, §2 and §7):
//! refused at once with their size and the limit, never an allocation abort.

use std::path::PathBuf;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

const LIMIT: &str = "10000000";

const ARX_GMV: &str = r#"
[simulation]
duration = 2.0
sample_time = 0.1
seed = SEED
[plant]
model = "arx"
a = [-1.2, 0.35]
b = [0.5, 0.25]
initial_input = 1.0
[controller]
kind = "gmv"
control_penalty = 0.1
[estimator]
na = 2
nb = 2
"#;

fn scenario(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("selftune-robust-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("s.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs the binary, which must fail within 10 s with a one-line error.
fn refused(args: &[&str], needles: &[&str]) -> String {
    let start = Instant::now();
    let o: Output = Command::new(env!("CARGO_BIN_EXE_selftune"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        start.elapsed() < Duration::from_secs(10),
        "took {:?}",
        start.elapsed()
    );
    assert!(!o.status.success(), "expected a failure");
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!e.contains("memory allocation"), "{e}");
    assert_eq!(e.trim_end().lines().count(), 1, "not one line: {e:?}");
    for n in needles {
        assert!(e.contains(n), "`{n}` not in {e:?}");
    }
    e
}

#[test]
fn sweep_refuses_more_seeds_than_the_budget() {
    let s = scenario("seeds", &ARX_GMV.replace("SEED", "1"));
    let s = s.to_str().unwrap();
    let args = ["sweep", s, "--lambda", "0.99:1:2", "--rho", "0.1:0.2:2"];
    let mut a = args.to_vec();
    a.extend(["--seeds", "1000000000000", "--no-plots"]);
    refused(&a, &["4000000000000", LIMIT]);
}

#[test]
fn sweep_refuses_a_range_of_more_points_than_the_budget() {
    let s = scenario("lambda", &ARX_GMV.replace("SEED", "1"));
    let s = s.to_str().unwrap();
    let args = [
        "sweep",
        s,
        "--lambda",
        "0.9:1:1000000000000",
        "--rho",
        "0.1:0.2:2",
    ];
    refused(&args, &["--lambda", "1000000000000", LIMIT]);
    // Within the budget each, but not their product.
    let args = [
        "sweep",
        s,
        "--lambda",
        "0.9:1:10000",
        "--rho",
        "0.1:0.2:10000",
    ];
    refused(&args, &["100000000", LIMIT]);
}

#[test]
fn paper_refuses_more_seeds_than_the_budget() {
    let out = scenario("paper", "");
    let out = out.parent().unwrap().join("out");
    refused(
        &[
            "paper",
            "--seeds",
            "1000000000000",
            "--out",
            out.to_str().unwrap(),
        ],
        &["--seeds", LIMIT],
    );
}

#[test]
fn run_refuses_a_duration_beyond_the_budget() {
    let text = ARX_GMV
        .replace("SEED", "1")
        .replace("duration = 2.0", "duration = 1e9");
    let s = scenario("duration", &text);
    let out = s.parent().unwrap().join("out");
    refused(
        &[
            "run",
            s.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--no-plots",
        ],
        &["simulation.duration", "line 3", LIMIT],
    );
}

#[test]
fn a_seed_past_tomls_range_is_refused_and_seeds_do_not_wrap() {
    let s = scenario("seed", &ARX_GMV.replace("SEED", "18446744073709551615"));
    let s = s.to_str().unwrap();
    refused(
        &[
            "sweep",
            s,
            "--lambda",
            "0.99:1:1",
            "--rho",
            "0.1:0.2:1",
            "--seeds",
            "2",
        ],
        &["simulation.seed", "integer range"],
    );
}
