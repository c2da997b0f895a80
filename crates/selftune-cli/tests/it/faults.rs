//! `selftune faults`: per fault class, what the unsupervised loop does wrong
//! and that the supervised loop survives it (where that is so; the classes
//! where it is not are said so in `docs/faults.md`), and the files do not
//! depend on the number of threads.
//!
//! Each test runs the campaign for one fault with few seeds through the
//! binary (`--only FAULT --seeds N`) and reads `faults.csv`.

use std::path::{Path, PathBuf};
use std::process::Command;

#[derive(Debug, Clone)]
struct Row {
    controller: String,
    seed: u64,
    survived: bool,
    peak: f64,
    recovery: Option<f64>,
    bursts: usize,
    switches: usize,
    criteria_met: bool,
    finite: bool,
    within_limits: bool,
}

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "selftune-faults-test-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn selftune(args: &[&str], out: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_selftune"))
        .arg("faults")
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .expect("the selftune binary runs")
}

/// Runs `--only fault --seeds seeds` and returns the rows of `faults.csv`.
fn campaign(fault: &str, seeds: usize) -> Vec<Row> {
    let out = out_dir(fault);
    let o = selftune(&["--only", fault, "--seeds", &seeds.to_string()], &out);
    let code = o.status.code();
    assert!(
        code == Some(0) || code == Some(3),
        "selftune faults failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = std::fs::read_to_string(out.join("faults.csv")).expect("faults.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let rows = lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            assert_eq!(c[col("fault")], fault);
            Row {
                controller: c[col("controller")].to_string(),
                seed: c[col("seed")].parse().unwrap(),
                survived: c[col("survived")].parse().unwrap(),
                peak: c[col("peak_deviation")].parse().unwrap(),
                recovery: c[col("recovery_time")].parse().ok(),
                bursts: c[col("bursts")].parse().unwrap(),
                switches: c[col("switches")].parse().unwrap(),
                criteria_met: c[col("criteria_met")].parse().unwrap(),
                finite: c[col("finite")].parse().unwrap(),
                within_limits: c[col("within_limits")].parse().unwrap(),
            }
        })
        .collect::<Vec<_>>();
    assert_eq!(rows.len(), 3 * seeds, "{text}");
    let _ = std::fs::remove_dir_all(&out);
    rows
}

fn of<'a>(rows: &'a [Row], controller: &str) -> Vec<&'a Row> {
    rows.iter().filter(|r| r.controller == controller).collect()
}

/// A 2 s sensor dropout (6–8 s): the bare regulator keeps adapting on the
/// frozen reading and, when the sensor comes back, the output runs far from
/// the set point — a burst (seeds 1 and 2: 11.7 V and 8.1 V; over seeds 1–10
/// the median is 11.1 V, from 1.1 V to 29 V); supervised, the watch hands
/// over to the PI and back (two switches) and the same seeds peak at 4.7 V
/// and 5.4 V (the median of seeds 1–10: 4.4 V, lower than bare on every seed).
#[test]
fn a_sensor_dropout_throws_the_bare_loop_off_and_the_supervised_loop_survives() {
    let rows = campaign("sensor-dropout", 2);
    let bare = of(&rows, "unsupervised");
    for r in &bare {
        assert!(r.peak > 8.0 && r.bursts >= 1, "{r:?}");
        assert_eq!(r.switches, 0, "{r:?}");
    }
    for (r, b) in of(&rows, "supervised").iter().zip(&bare) {
        assert_eq!(r.seed, b.seed);
        assert!(r.survived && r.peak < 0.7 * b.peak, "{r:?} against {b:?}");
        assert_eq!(r.switches, 2, "handed over and back: {r:?}");
        assert!(r.finite && r.within_limits, "{r:?}");
    }
}

/// A sensor bias and a sensor stuck at the set point read "healthy" to any
/// supervisor that sees only y and u: the loop regulates the false reading.
/// They count as not survivable for every controller, and the figures agree:
/// with a +5 V bias the true output stays about 5 V off (measured 5.2–7.6 V
/// peak), and with the sensor stuck at the set point the +10 % torque step
/// at 10 s is never corrected (the run never comes back into the band).
#[test]
fn faults_no_supervisor_can_see_are_not_survivable() {
    for fault in ["sensor-bias", "sensor-stuck"] {
        let rows = campaign(fault, 1);
        for r in &rows {
            assert!(!r.survived && !r.criteria_met, "{fault}: {r:?}");
            assert!(
                r.recovery.is_none_or(|t| t > 6.0),
                "{fault}: not back in the band in time: {r:?}"
            );
            assert!(r.finite, "{fault}: {r:?}");
        }
        if fault == "sensor-bias" {
            assert!(rows.iter().all(|r| r.peak > 4.5), "{rows:?}");
        }
    }
}

/// Without a fault nothing happens: every loop survives, the supervisor
/// never switches and its run is the bare run (the same peak to the bit).
#[test]
fn without_a_fault_the_supervisor_never_switches() {
    let rows = campaign("none", 2);
    assert!(rows.iter().all(|r| r.survived && r.bursts == 0), "{rows:?}");
    let bare = of(&rows, "unsupervised");
    let sup = of(&rows, "supervised");
    for (b, s) in bare.iter().zip(&sup) {
        assert_eq!(b.seed, s.seed);
        assert_eq!(s.switches, 0, "{s:?}");
        assert_eq!(b.peak.to_bits(), s.peak.to_bits(), "{b:?} {s:?}");
    }
}

fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("a folder") {
            let p = e.expect("an entry").path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_path_buf();
                out.push((rel, std::fs::read(&p).expect("a file")));
            }
        }
    }
    out.sort();
    out
}

/// The same files, byte for byte, with one worker thread and with two.
#[test]
fn the_files_do_not_depend_on_the_number_of_threads() {
    let args = ["--only", "sensor-dropout,actuator-gain", "--seeds", "2"];
    let (a, b) = (out_dir("threads1"), out_dir("threads2"));
    for (dir, threads) in [(&a, "1"), (&b, "2")] {
        let mut all = args.to_vec();
        all.extend(["--threads", threads]);
        let o = selftune(&all, dir);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let (fa, fb) = (files(&a), files(&b));
    let names: Vec<_> = fa.iter().map(|f| f.0.clone()).collect();
    assert!(
        names.iter().any(|n| n.ends_with("faults.csv"))
            && names.iter().any(|n| n.ends_with("report.md"))
            && names
                .iter()
                .any(|n| n.extension().is_some_and(|e| e == "png")),
        "{names:?}"
    );
    assert_eq!(names, fb.iter().map(|f| f.0.clone()).collect::<Vec<_>>());
    for (x, y) in fa.iter().zip(&fb) {
        assert!(x.1 == y.1, "{} differs", x.0.display());
    }
    let report = std::fs::read_to_string(a.join("report.md")).unwrap();
    assert!(report.contains("| fault | unsupervised | supervised | PI |"));
    assert!(report.contains("**2/2**"), "{report}");
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

/// Bad options are refused with exit code 1 (2 for a usage error) and leave
/// no folder behind.
#[test]
fn bad_options_are_refused() {
    let out = out_dir("bad");
    for (args, code, says) in [
        (
            &["--only", "sensor-typo"][..],
            1,
            "unknown fault `sensor-typo`",
        ),
        (&["--seeds", "0"][..], 1, "--seeds must be at least 1"),
        (
            &["--soak", "--only", "none"][..],
            1,
            "--only applies to the campaign",
        ),
        (&["--threads", "0"][..], 2, "out of range"),
        (&["--hours", "2"][..], 1, "--hours applies to --soak only"),
        (
            &["--soak", "--hours", "0.1"][..],
            1,
            "--hours must be between",
        ),
    ] {
        let o = selftune(args, &out);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} left {}", out.display());
    }
}

/// Every fault class end to end with seed 1 (`--seeds 1`, all 19 classes),
/// each class's counts against what `docs/faults.md`'s table says: three
/// rows per class; survivable for every controller except the two faults no
/// supervisor can see (sensor bias and sensor stuck, survived by none) and
/// the one-sample sensor delay, which takes both adaptive loops out of
/// regulation (survived by the PI only; with seed 1 the supervised loop too
/// loses it: its backup hands back, issue 29); the unsupervised loop and the
/// PI never switch; the supervisor switches an even number of times (it hands
/// back by the end), with time in fallback exactly when it switched, except
/// where the measurement repeats to the end of the run (the sensor stuck,
/// quantization: the held-measurement alarm keeps the backup, one switch);
/// where the table gives the supervised loop the unsupervised loop's figures
/// it never switches and its peak is the bare peak to the bit; where the
/// figures differ it hands over and back once (two switches).
#[test]
fn every_fault_class_gives_the_counts_the_docs_state() {
    const UNSEEN: [&str; 2] = ["sensor-stuck", "sensor-bias"];
    const ADAPTIVE_LOST: [&str; 1] = ["sensor-delay"];
    const STAYS_IN_BACKUP: [&str; 2] = ["sensor-stuck", "sensor-quantization"];
    // the outlier gate with confirmation (issue 29): spikes and the noise
    // burst are gated, no hand-over, below the bare peak; the undetectable
    // bias is gated too and ends above it (docs/faults.md)
    const GATED: [&str; 2] = ["sensor-spike", "sensor-noise"];
    const SAME_AS_BARE: [&str; 8] = [
        "parameter-ramp-rc",
        "none",
        "torque-step",
        "sensor-nan",
        "actuator-gain",
        "parameter-step-lm",
        "parameter-ramp-rr",
        "load-disconnection",
    ];
    const HANDED_OVER: [&str; 5] = [
        "sensor-dropout",
        "actuator-stuck",
        "actuator-limits",
        "sensor-intermittent",
        "actuator-rate-limit",
    ];
    let out = out_dir("all");
    let o = selftune(&["--seeds", "1"], &out);
    assert!(
        matches!(o.status.code(), Some(0) | Some(3)),
        "selftune faults failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = std::fs::read_to_string(out.join("faults.csv")).expect("faults.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let mut classes: Vec<&str> = rows.iter().map(|r| r[col("fault")]).collect();
    classes.dedup();
    assert_eq!(classes.len(), 19, "{classes:?}");
    for class in classes {
        let of = |controller: &str| {
            rows.iter()
                .find(|r| r[col("fault")] == class && r[col("controller")] == controller)
                .unwrap_or_else(|| panic!("{class}: no {controller} row"))
        };
        let (bare, sup, pi) = (of("unsupervised"), of("supervised"), of("pi"));
        let count = |r: &Vec<&str>, c: &str| r[col(c)].parse::<usize>().unwrap();
        let time = |r: &Vec<&str>| r[col("fallback_time")].parse::<f64>().unwrap();
        for r in [bare, sup, pi] {
            let survived: bool = r[col("survived")].parse().unwrap();
            let lost = ADAPTIVE_LOST.contains(&class) && r[col("controller")] != "pi";
            assert_eq!(
                survived,
                !UNSEEN.contains(&class) && !lost,
                "{class}: {r:?}"
            );
            assert!(r[col("finite")] == "true", "{class}: {r:?}");
        }
        for r in [bare, pi] {
            assert_eq!((count(r, "switches"), time(r)), (0, 0.0), "{class}: {r:?}");
        }
        let switches = count(sup, "switches");
        let stays = STAYS_IN_BACKUP.contains(&class);
        // (a lost run — the delay's seed 1, with or without the gate — may
        // end either way: 4 switches before the confirmation channels, 3 with)
        if !ADAPTIVE_LOST.contains(&class) {
            assert_eq!(
                switches % 2,
                usize::from(stays),
                "{class}: handed back by the end unless held: {sup:?}"
            );
        }
        if stays {
            assert_eq!(switches, 1, "{class}: {sup:?}");
        }
        assert_eq!(switches > 0, time(sup) > 0.0, "{class}: {sup:?}");
        if SAME_AS_BARE.contains(&class) {
            assert_eq!(switches, 0, "{class}: {sup:?}");
            assert_eq!(
                sup[col("peak_deviation")],
                bare[col("peak_deviation")],
                "{class}"
            );
        }
        if GATED.contains(&class) {
            assert_eq!(switches, 0, "{class}: {sup:?}");
            let peak = |r: &Vec<&str>| r[col("peak_deviation")].parse::<f64>().unwrap();
            assert!(peak(sup) < 0.5 * peak(bare), "{class}: {sup:?} {bare:?}");
            assert!(count(sup, "outliers_gated") > 0, "{class}: {sup:?}");
        }
        if HANDED_OVER.contains(&class) {
            assert_eq!(switches, 2, "{class}: over and back: {sup:?}");
        }
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// `selftune faults --soak --seeds 1` end to end (two 4-hour runs, about 20 s
/// of CPU in the test profile), its counts checked against what is documented
/// or computed here:
/// - 4 h with a change every 10 min is 4·6 − 1 = 23 changes (the first
///   interval is the one before the first change), as `soak.md` says;
/// - trace(P) is held at the scenario's `trace_bound` = 10 (docs/faults.md:
///   "stayed at its bound 10 in every run"): the maximum is 10 to 1e-12;
/// - nothing ended early, nothing is non-finite (docs/faults.md), the
///   unsupervised loop has no time in the backup (it has none);
/// - a deviation above the 2 V burst threshold after a change is a burst, so
///   max |y − w| > 2 implies bursts ≥ 1; and seed 1's count is within the
///   documented 4–15 per run;
/// - with no time in the backup the supervised run is sample for sample the
///   bare run (docs/scenarios.md), so its row equals the unsupervised one;
/// - `soak.md`'s table rows are the aggregates of `soak.csv`, recomputed here.
#[test]
fn the_soak_runs_and_its_counts_agree_with_the_docs_and_its_csv() {
    let out = out_dir("soak");
    let o = selftune(&["--soak", "--seeds", "1"], &out);
    assert!(
        o.status.success(),
        "selftune faults --soak failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let csv = std::fs::read_to_string(out.join("soak.csv")).expect("soak.csv");
    let md = std::fs::read_to_string(out.join("soak.md")).expect("soak.md");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header,
        [
            "controller",
            "seed",
            "bursts",
            "blowups",
            "disturbance_responses",
            "max_trace_p",
            "max_deviation_after_change_max",
            "max_deviation_after_change_median",
            "fallback_time",
            "non_finite",
            "termination"
        ]
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2, "{csv}");
    let changes = (4.0f64 * 3600.0 / 600.0) as usize - 1;
    assert!(md.contains(&format!("over the {changes} changes")), "{md}");
    for (r, controller) in rows.iter().zip(["unsupervised", "supervised"]) {
        let num = |i: usize| -> f64 { r[i].parse().unwrap() };
        assert_eq!((r[0], r[1]), (controller, "1"));
        let bursts: usize = r[2].parse().unwrap();
        let (blowups, responses): (usize, usize) = (r[3].parse().unwrap(), r[4].parse().unwrap());
        // Every burst is one or the other (a hold beyond 1 s inside a
        // response adds a blow-up: never fewer than the bursts).
        assert!(blowups + responses >= bursts, "{r:?}");
        assert!(
            (num(5) - 10.0).abs() <= 1e-12 * 10.0,
            "max trace(P) {}",
            r[5]
        );
        assert_eq!((r[9], r[10]), ("false", "finished"), "{r:?}");
        assert!(num(7) <= num(6), "median above maximum: {r:?}");
        if num(6) > 2.0 {
            assert!(bursts >= 1, "a deviation of {} V and no burst", r[6]);
        }
        assert!((4..=15).contains(&bursts), "{controller}: {bursts} bursts");
        // the table row, recomputed from the csv row (one seed per loop)
        let row = format!(
            "| {controller} | 0/1 | {blowups} | {responses} | {bursts} | {}/1 | {:.3} | {:.2} | {:.2} | {:.1} |",
            usize::from(bursts > 0),
            num(5),
            num(6),
            num(7),
            num(8)
        );
        assert!(md.contains(&row), "soak.md lacks {row}\n{md}");
    }
    assert_eq!(rows[0][8], "0", "the unsupervised loop has no backup");
    if rows[1][8] == "0" {
        assert_eq!(
            rows[0][2..],
            rows[1][2..],
            "no hand-over, yet the runs differ"
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}
