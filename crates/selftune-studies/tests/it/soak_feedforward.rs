//! The soak's feedforward comparison on a short soak-like schedule: a change
//! every 20 s over 100 s (four changes per seed, torque or load as the soak
//! draws them) on ten seeds, the MISO loop with the measured torque withheld
//! and fed forward (`selftune_studies::faults::soak_ff`).

use selftune_plants::dwig::MECHANICAL_TORQUE;
use selftune_studies::faults::soak::{run_one, SoakLoop, SoakRun};
use selftune_studies::faults::soak_ff::{judge, Effect, MisoLoop, SPAN};

const DURATION: f64 = 100.0;
const PERIOD: f64 = 20.0;
const SEEDS: std::ops::RangeInclusive<u64> = 1..=10;

fn run(seed: u64, l: MisoLoop) -> SoakRun {
    run_one(seed, SoakLoop::Miso(l), DURATION, PERIOD, true, true).expect("the run")
}

/// Peak, ISE and settling time of the recorded trace over `[c, c + SPAN]`,
/// computed here from the trace's columns: the largest `|y − w|`, the sum of
/// `(y − w)² Ts`, and the last time the mean of the ten samples up to it is
/// outside ±0.05 V (`c` if never), minus `c`.
fn from_trace(r: &SoakRun, c: f64) -> [f64; 3] {
    let t = r.trace.as_ref().expect("recorded");
    let ts = t.time[1] - t.time[0];
    let e: Vec<f64> = t
        .measurement
        .iter()
        .zip(&t.reference)
        .map(|(y, w)| y - w)
        .collect();
    let inside = |k: usize| t.time[k] >= c - 1e-9 && t.time[k] <= c + SPAN + 1e-9;
    let (mut peak, mut ise, mut settled) = (0.0f64, 0.0, c);
    for k in (0..e.len()).filter(|&k| inside(k)) {
        peak = peak.max(e[k].abs());
        ise += e[k] * e[k] * ts;
        let mean: f64 = e[k - 9..=k].iter().sum::<f64>() / 10.0;
        if mean.abs() > 0.05 {
            settled = t.time[k];
        }
    }
    [peak, ise, settled - c]
}

/// The two loops share seed, pre-run and changes; only the channel differs.
/// So:
/// - up to the first torque change the two runs are the same sample for
///   sample (the torque is constant, the law's held value is the measured
///   one), and after it they differ (the feedforward acts);
/// - on the torque changes the feedforward lowers the ISE by the study's rule
///   (`judge`: three changes in four or more lower, the median below 0), and
///   the total ISE over them;
/// - every change's figures, in both loops, are those recomputed from the
///   recorded trace.
///
/// The peak is not asserted: on these changes (torque ×[0.9, 1.1]) the
/// noise dominates it, and the feedforward lowers some peaks and raises
/// others (see docs/faults.md).
///
/// Mutations caught: the feedforward loop's channel switched off (its
/// `measured_signals` emptied as for `NotGiven`, `run_one`) — the runs are
/// the same after the torque change and no ISE is lower; the observer
/// keeping the samples of the next change's span (`Windows::sample` closing
/// a span at its start instead of its end) or reading `output` instead of
/// `measurement` — the figures differ from the trace's.
#[test]
fn the_torque_fed_forward_lowers_the_torque_changes_ise() {
    let mut ise_diffs = Vec::new();
    let (mut ise_ff, mut ise_ng) = (0.0, 0.0);
    for seed in SEEDS {
        let ng = run(seed, MisoLoop::NotGiven);
        let ff = run(seed, MisoLoop::Feedforward);
        assert!(ff.finished && ng.finished, "seed {seed}");
        assert_eq!(ff.changes.len(), 4);
        for r in [&ng, &ff] {
            for c in &r.changes {
                let f = c.figures.expect("measured");
                let re = from_trace(r, c.time);
                for j in 0..3 {
                    assert!(
                        (f[j] - re[j]).abs() <= 1e-12 * (1.0 + re[j].abs()),
                        "seed {seed}, change at {} s, figure {j}: {} against the trace's {}",
                        c.time,
                        f[j],
                        re[j]
                    );
                }
            }
        }
        let first = ff.changes.iter().find(|c| c.signal == MECHANICAL_TORQUE);
        let (tf, tn) = (ff.trace.as_ref().unwrap(), ng.trace.as_ref().unwrap());
        if let Some(first) = first {
            let k = tf
                .time
                .iter()
                .position(|&t| t >= first.time - 1e-9)
                .unwrap();
            assert!(
                tf.measurement[..=k] == tn.measurement[..=k],
                "seed {seed}: the runs differ before the first torque change"
            );
            assert!(
                tf.measurement[k..] != tn.measurement[k..],
                "seed {seed}: the feedforward changes nothing after the torque change"
            );
        } else {
            assert!(tf.measurement == tn.measurement, "seed {seed}");
        }
        for (a, b) in ff.changes.iter().zip(&ng.changes) {
            assert_eq!((a.time, a.signal, a.value), (b.time, b.signal, b.value));
            if a.signal == MECHANICAL_TORQUE {
                let (fa, fb) = (a.figures.unwrap(), b.figures.unwrap());
                ise_diffs.push(fa[1] - fb[1]);
                ise_ff += fa[1];
                ise_ng += fb[1];
            }
        }
    }
    assert!(ise_diffs.len() >= 8, "{} torque changes", ise_diffs.len());
    assert_eq!(judge(&ise_diffs, 0.0), Effect::Lowers, "{ise_diffs:?}");
    assert!(
        ise_ff < ise_ng,
        "ISE {ise_ff} fed forward, {ise_ng} withheld"
    );
}
