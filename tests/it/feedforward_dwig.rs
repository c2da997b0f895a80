//! The DWIG's torque as a measured disturbance (issue 30 §4, §5): the
//! paper's +10 % torque step at 5 s on the recommended loop
//! (`table1_recommended_case3.toml`), adaptive, without and with
//! feedforward (`dwig_torque_feedforward.toml`: the same loop, the model
//! `A Δy = B Δu + D ΔT_m + e`, nb = [5, 2], nk = [1, 0], the pre-run's PRBS
//! on the torque), over 20 seeds.
//!
//! Print the table with
//! `cargo test -p selftune --features scenario --test it feedforward_dwig:: -- --nocapture`.
//!
//! Measured on the trace from the step (5 s) on: the peak of `|y − w|`; the
//! ISE `Σ (y − w)² T_s`; the settling time,
//! the last time the 0.1 s moving mean of `y − w` is outside
//! `SETTLE_BAND` = 0.05 V, after the step (the scenario's 1 V band is never
//! left: the step's peak is about 0.15 V, and the noise alone reaches about
//! 0.09 V sample by sample, so the band is on the moving mean).

use selftune::sim::scenario::Scenario;

const WITHOUT: &str = include_str!("../../examples/scenarios/table1_recommended_case3.toml");
const WITH: &str = include_str!("../../examples/scenarios/dwig_torque_feedforward.toml");
const SEEDS: u64 = 20;
const SETTLE_BAND: f64 = 0.05;
const STEP: f64 = 5.0;
/// The smallest mean lowering of the peak that counts, V.
const MIN_EFFECT: f64 = 0.002;

/// `[peak |y − w|, ISE, settling time]` of one seed, from the step on;
/// `channel`: whether the loop gives the controller the measured torque
/// (off: the MISO model's `v` is held at its first value, no feedforward,
/// the pre-run and the prior unchanged).
fn metrics(text: &str, seed: u64, channel: bool) -> [f64; 3] {
    let s = Scenario::from_toml(text).unwrap().with_seed(seed);
    let id = s.identify().unwrap();
    let mut sim = s.simulation(id.as_ref()).unwrap();
    if !channel {
        sim = sim.measured_signals(std::iter::empty::<String>());
    }
    let result = sim.run().unwrap();
    assert!(
        result.termination.is_finished(),
        "seed {seed}: {}",
        result.termination
    );
    let tr = &result.trace;
    let e: Vec<f64> = (0..tr.time.len())
        .map(|k| tr.measurement[k] - tr.reference[k])
        .collect();
    let from = tr.time.iter().position(|&t| t >= STEP - 1e-9).unwrap();
    let peak = e[from..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let w = 10;
    let mut settled = STEP;
    for k in from..e.len() {
        let mean = e[k + 1 - w..=k].iter().sum::<f64>() / w as f64;
        if mean.abs() > SETTLE_BAND {
            settled = tr.time[k];
        }
    }
    let ts = tr.time[1] - tr.time[0];
    let ise = e[from..].iter().map(|v| v * v * ts).sum::<f64>();
    [peak, ise, settled - STEP]
}

fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1.0);
    (m, v.sqrt())
}

/// Feedforward lowers the mean peak deviation of the torque step against
/// the same MISO loop without the measured-signal channel (the same model,
/// pre-run, prior and noise: only `v` given or not), paired over the 20
/// seeds: the mean paired difference is more than two standard errors and
/// more than 2 mV below zero. The SISO recommended loop is printed beside
/// them. Mutation caught: the held feedforward term dropped from GMV's
/// MISO prediction (`+ ff * T::zero()`: the two MISO loops then differ by
/// −0.00000 V).
#[test]
fn torque_feedforward_lowers_the_peak_of_the_torque_step() {
    let (mut without, mut with, mut off) = (Vec::new(), Vec::new(), Vec::new());
    for seed in 1..=SEEDS {
        without.push(metrics(WITHOUT, seed, true));
        with.push(metrics(WITH, seed, true));
        off.push(metrics(WITH, seed, false));
    }
    let col = |r: &[[f64; 3]], j: usize| r.iter().map(|m| m[j]).collect::<Vec<_>>();
    eprintln!("20 seeds, +10 % T_m at 5 s, mean ± sd:");
    eprintln!(
        "{:<22}{:>18}{:>22}{:>20}",
        "", "peak |y − w| (V)", "ISE (V² s)", "settling (s)"
    );
    for (name, r) in [
        ("recommended (SISO)", &without),
        ("MISO, channel off", &off),
        ("MISO, feedforward", &with),
    ] {
        let (p, ps) = mean_sd(&col(r, 0));
        let (i, is) = mean_sd(&col(r, 1));
        let (t, ts) = mean_sd(&col(r, 2));
        eprintln!("{name:<22}{p:>10.4} ± {ps:<6.4}{i:>12.5} ± {is:<8.5}{t:>10.3} ± {ts:<6.3}");
    }
    let paired = |a: &[[f64; 3]], b: &[[f64; 3]], j: usize| {
        let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x[j] - y[j]).collect();
        let (m, sd) = mean_sd(&d);
        (m, sd / (SEEDS as f64).sqrt())
    };
    let mut verdict = (0.0, 0.0);
    for (name, a, b) in [
        ("feedforward − SISO", &with, &without),
        ("feedforward − channel off", &with, &off),
        ("channel off − SISO", &off, &without),
    ] {
        let (dp, sp) = paired(a, b, 0);
        let (di, si) = paired(a, b, 1);
        let (dt, st) = paired(a, b, 2);
        eprintln!(
            "paired {name:<26} peak {dp:+.4} V ({:+.1} SE), ISE {di:+.5} ({:+.1} SE), settling {dt:+.3} s ({:+.1} SE)",
            dp / sp,
            di / si,
            dt / st.max(1e-12),
        );
        if name == "feedforward − channel off" {
            verdict = (dp, sp);
        }
    }
    // the feedforward itself: the same model, prior and noise, v given or not
    let (d, se) = verdict;
    // more than two standard errors below zero, and by at least 2 mV
    // (a loop whose feedforward does nothing differs by micro-volts with
    // a micro-volt SE: the significance alone would not catch it)
    assert!(
        d < -2.0 * se && d < -MIN_EFFECT,
        "feedforward does not lower the peak: {d:+.5} V, SE {se:.5}"
    );
}
