//! The benchmarks of `examples/benchmarks/` (docs/benchmarks.md): each file
//! runs through the library and the prediction the docs state for it is
//! asserted, over several seeds.

use selftune_control::analysis::{closed_loop_radius, rho_crit, RhoCrit, RhoCritOptions};
use selftune_core::{ArxOrders, ArxParameters};
use selftune_sim::scenario::{ControllerLaw, EstimatorMethod, Regulated, Scenario, ScenarioRun};
use selftune_sim::Trace;

const SEEDS: [u64; 5] = [1, 2, 3, 4, 5];

fn load(name: &str) -> Scenario {
    let path = format!(
        "{}/../../examples/benchmarks/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    let src = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    Scenario::from_toml(&src).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn run(s: &Scenario, seed: u64) -> ScenarioRun {
    let r = s.with_seed(seed).run().unwrap();
    assert!(r.result.termination.is_finished(), "seed {seed}");
    r
}

/// The second half of a series.
fn late(v: &[f64]) -> &[f64] {
    &v[v.len() / 2..]
}

/// The fraction of `u` on a limit of `[lo, hi]`.
fn on_limit(u: &[f64], (lo, hi): (f64, f64)) -> f64 {
    let n = u.iter().filter(|&&v| v <= lo || v >= hi).count();
    n as f64 / u.len() as f64
}

const NMP_LIMITS: (f64, f64) = (-10.0, 10.0);

#[test]
fn non_minimum_phase_rho_crit_of_the_true_plant_is_two_thirds() {
    // The independent reference: (1 + ρ) z + (2 − 0.5 ρ) has its root inside
    // the unit circle iff |2 − 0.5ρ| < 1 + ρ, i.e. ρ > 2/3.
    let o = ArxOrders::new(1, 2, 1).unwrap();
    let truth = ArxParameters::new(o, &[-0.5, 1.0, 2.0]).unwrap();
    let r = rho_crit(&truth, &RhoCritOptions::default()).unwrap();
    assert!((r.value() - 2.0 / 3.0).abs() < 1e-5);
}

#[test]
fn non_minimum_phase_minimum_variance_is_unstable() {
    let s = load("nmp_mv.toml");
    for seed in SEEDS {
        let r = run(&s, seed);
        let t = &r.result.trace;
        // "Unstable" with actuator limits: the input sits on a limit for most
        // of the second half (here: at least 90 % of it) and the output swings
        // far from the reference.
        let frac = on_limit(late(&t.input), NMP_LIMITS);
        assert!(frac >= 0.9, "seed {seed}: on a limit {frac}");
        let peak = late(&t.output).iter().fold(0.0_f64, |m, y| m.max(y.abs()));
        assert!(peak > 3.0, "seed {seed}: peak |y| {peak}");
    }
}

#[test]
fn non_minimum_phase_gmv_above_the_estimated_rho_crit_is_stable() {
    let s = load("nmp_gmv.toml");
    let ControllerLaw::Gmv(Regulated { law, .. }) = &s.controller.law else {
        panic!("a gmv benchmark")
    };
    let rho = law.control_penalty.unwrap();
    for seed in SEEDS {
        let r = run(&s, seed);
        let theta = &r.identification.as_ref().unwrap().theta;
        let o = ArxOrders::new(1, 2, 1).unwrap();
        let model = ArxParameters::new(o, theta).unwrap();
        let estimate = rho_crit(&model, &RhoCritOptions::default()).unwrap();
        assert!(
            !matches!(estimate, RhoCrit::Infinite(_)),
            "seed {seed}: a stable model has a finite ρ_crit"
        );
        let crit = estimate.value();
        // The file's ρ is above the estimated ρ_crit (near 2/3) with margin.
        assert!(rho > 1.5 * crit, "seed {seed}: ρ {rho}, ρ_crit {crit}");
        assert!((crit - 2.0 / 3.0).abs() < 0.1, "seed {seed}: ρ_crit {crit}");
        assert!(closed_loop_radius(&theta[..1], &theta[1..], rho).unwrap() < 0.9);
        let t = &r.result.trace;
        assert_eq!(on_limit(&t.input, NMP_LIMITS), 0.0, "seed {seed}");
        let peak = late(&t.output).iter().fold(0.0_f64, |m, y| m.max(y.abs()));
        assert!(peak < 1.5, "seed {seed}: peak |y| {peak}");
    }
}

#[test]
fn non_minimum_phase_pole_placement_is_stable_and_tracks() {
    let s = load("nmp_pp.toml");
    for seed in SEEDS {
        let r = run(&s, seed);
        let t = &r.result.trace;
        assert_eq!(on_limit(&t.input, NMP_LIMITS), 0.0, "seed {seed}");
        let y = late(&t.output);
        let mean = y.iter().sum::<f64>() / y.len() as f64;
        assert!((mean - 1.0).abs() < 0.02, "seed {seed}: mean y {mean}");
        let peak = y.iter().fold(0.0_f64, |m, v| m.max((v - 1.0).abs()));
        assert!(peak < 0.2, "seed {seed}: peak |y − w| {peak}");
    }
}

// ---------------------------------------------------------------------------
// Gain ×5 mid-run: gain5_{pi,frozen,str}.toml

/// The gain step's time, s, and the sample time.
const GAIN_STEP: f64 = 30.0;
const GAIN_TS: f64 = 0.1;

/// `∫|y − w| dt` over `[from, to)`.
fn iae(t: &Trace, from: f64, to: f64) -> f64 {
    (0..t.len())
        .filter(|&k| t.time[k] >= from - 1e-9 && t.time[k] < to - 1e-9)
        .map(|k| (t.output[k] - t.reference[k]).abs() * GAIN_TS)
        .sum()
}

/// The roots of `z² + p z + q` (complex as `(re, im)`).
fn quadratic_roots(p: f64, q: f64) -> [(f64, f64); 2] {
    let d = p * p - 4.0 * q;
    if d >= 0.0 {
        [
            (-p / 2.0 + d.sqrt() / 2.0, 0.0),
            (-p / 2.0 - d.sqrt() / 2.0, 0.0),
        ]
    } else {
        [
            (-p / 2.0, (-d).sqrt() / 2.0),
            (-p / 2.0, -(-d).sqrt() / 2.0),
        ]
    }
}

/// The closed-loop poles of the PI `u = K e + K (Ts/Ti) Σ e` on the plant
/// `y_{t+1} = a y_t + g b u_t`: the roots of
/// `(z − 1)(z − a) + g b K (z − (1 − Ts/Ti))`.
fn pi_loop_poles(a: f64, b: f64, g: f64, k: f64, ts_over_ti: f64) -> [(f64, f64); 2] {
    let gbk = g * b * k;
    quadratic_roots(gbk - 1.0 - a, a - gbk * (1.0 - ts_over_ti))
}

fn radius(roots: [(f64, f64); 2]) -> f64 {
    roots
        .iter()
        .map(|(re, im)| re.hypot(*im))
        .fold(0.0, f64::max)
}

/// The samples after the gain step until `|y − w| < 0.05` for good (up to
/// the next reference step, 5 s later).
fn recovery_samples(t: &Trace) -> usize {
    let ks: Vec<usize> = (0..t.len())
        .filter(|&k| t.time[k] >= GAIN_STEP - 1e-9 && t.time[k] < GAIN_STEP + 5.0 - 1e-9)
        .collect();
    ks.iter()
        .rposition(|&k| (t.output[k] - t.reference[k]).abs() >= 0.05)
        .map_or(0, |i| i + 1)
}

#[test]
fn gain_x5_theory_the_pi_loop_goes_unstable() {
    let s = load("gain5_pi.toml");
    let ControllerLaw::Pi(pi) = &s.controller.law else {
        panic!("a pi benchmark")
    };
    let c = s.simulation.sample_time / pi.ti;
    // the tuning: both poles at 0.7 for the starting gain
    for (re, im) in pi_loop_poles(0.9, 0.1, 1.0, pi.kp, c) {
        assert!((re - 0.7).abs() < 1e-6 && im.abs() < 1e-3, "{re} {im}");
    }
    // ×5: a real pole at −1.41 (an oscillation at the Nyquist frequency)
    let poles = pi_loop_poles(0.9, 0.1, 5.0, pi.kp, c);
    assert!((radius(poles) - 1.4136).abs() < 1e-3, "{poles:?}");
    assert!(poles.iter().any(|&(re, im)| re < -1.0 && im == 0.0));
}

#[test]
fn gain_x5_pi_and_frozen_self_tuner_oscillate_the_self_tuner_recovers() {
    let (pi, frozen, str_) = (
        load("gain5_pi.toml"),
        load("gain5_frozen.toml"),
        load("gain5_str.toml"),
    );
    for seed in SEEDS {
        // The same 20 s of reference (two steps) before and after the gain step.
        let ratio = |t: &Trace| iae(t, 40.0, 60.0) / iae(t, 10.0, 30.0);
        for (name, s) in [("pi", &pi), ("frozen", &frozen)] {
            let r = run(s, seed);
            let t = &r.result.trace;
            let after: Vec<f64> = (0..t.len())
                .filter(|&k| t.time[k] >= 40.0)
                .map(|k| t.command[k])
                .collect();
            // unstable: the input on a limit most of the time, IAE ×20 or more
            let frac = on_limit(&after, (-10.0, 10.0));
            assert!(frac > 0.5, "{name} seed {seed}: on a limit {frac}");
            assert!(
                ratio(t) > 20.0,
                "{name} seed {seed}: IAE ratio {}",
                ratio(t)
            );
        }
        let r = run(&str_, seed);
        let t = &r.result.trace;
        assert!(
            ratio(t) < 1.5,
            "self-tuner seed {seed}: IAE ratio {}",
            ratio(t)
        );
        let n = recovery_samples(t);
        assert!(
            n <= 40,
            "self-tuner seed {seed}: recovered after {n} samples"
        );
        // b̂0 has found the new gain 0.1·5 = 0.5, to within what λ = 0.95 and
        // the equation noise σ² = 1e-4 allow. With forgetting, θ̂_t − θ =
        // R⁻¹ Σ_k λ^{t−k} φ_k e_k, R = Σ_k λ^{t−k} φ_k φ_kᵀ, so (given the
        // regressors, e white) cov θ̂_t = σ² R⁻¹ (Σ_k λ^{2(t−k)} φ_k φ_kᵀ) R⁻¹,
        // computed here from the trace's φ_k = [−y_{k−1}, u_{k−1}] over the
        // samples after the gain step (the older ones weigh λ^300 ≈ 2e-7).
        // The bound is 4 of these standard deviations.
        let b0 = *t.estimates[1].last().unwrap();
        let sd = forgetting_sd_b0(t, 30.0, 0.95, 1e-4);
        assert!(
            (b0 - 0.5).abs() < 4.0 * sd,
            "seed {seed}: b0 {b0}, σ(b̂0) {sd}"
        );
        println!("seed {seed}: b̂0 − 0.5 = {:+.4}, σ = {sd:.4}", b0 - 0.5);
    }
}

/// The standard deviation of b̂0 of a first-order RLS with forgetting `lambda`
/// at the trace's last sample, given its regressors φ_k = [−y_{k−1}, u_{k−1}]
/// for the samples at or after `from` and white equation noise of variance
/// `sigma2`: the (1, 1) entry of σ² R⁻¹ S R⁻¹ with R = Σ λ^{n−k} φφᵀ and
/// S = Σ λ^{2(n−k)} φφᵀ.
fn forgetting_sd_b0(t: &Trace, from: f64, lambda: f64, sigma2: f64) -> f64 {
    let n = t.len() - 1;
    let (mut r, mut q) = ([[0.0f64; 2]; 2], [[0.0f64; 2]; 2]);
    for k in 1..=n {
        if t.time[k] < from - 1e-9 {
            continue;
        }
        let phi = [-t.output[k - 1], t.input[k - 1]];
        let w = lambda.powi((n - k) as i32);
        for i in 0..2 {
            for j in 0..2 {
                r[i][j] += w * phi[i] * phi[j];
                q[i][j] += w * w * phi[i] * phi[j];
            }
        }
    }
    let det = r[0][0] * r[1][1] - r[0][1] * r[1][0];
    let inv = [
        [r[1][1] / det, -r[0][1] / det],
        [-r[1][0] / det, r[0][0] / det],
    ];
    // (R⁻¹ S R⁻¹)_{11} = Σ_ij inv[1][i] S[i][j] inv[j][1]
    let mut v = 0.0;
    for i in 0..2 {
        for j in 0..2 {
            v += inv[1][i] * q[i][j] * inv[j][1];
        }
    }
    (sigma2 * v).sqrt()
}

/// `docs/benchmarks.md`, whose measured tables the `*_table` tests check.
const BENCHMARKS_MD: &str = include_str!("../../docs/benchmarks.md");

/// `lo–hi` of `values`, each with `decimals` decimals (as the docs' tables).
fn span(values: &[f64], decimals: usize) -> String {
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    format!("{lo:.decimals$}–{hi:.decimals$}")
}

/// The cells of the last row of docs/benchmarks.md for file `name`
/// (`| `name` | … |`), after the name.
fn doc_row(name: &str) -> Vec<&'static str> {
    let prefix = format!("| `{name}` |");
    let line = BENCHMARKS_MD
        .lines()
        .rfind(|l| l.starts_with(&prefix))
        .unwrap_or_else(|| panic!("docs/benchmarks.md has no row for {name}"));
    line[prefix.len()..]
        .trim_end_matches('|')
        .split(" | ")
        .map(str::trim)
        .collect()
}

/// A printed number of the docs (`2,061`, `0.056`, `9.8·10⁷`, `4·10⁻¹⁴`):
/// its value and half a unit of its last printed digit.
fn printed_number(text: &str) -> (f64, f64) {
    let (mantissa, exponent) = match text.split_once("·10") {
        Some((m, e)) => {
            let e: String = e
                .chars()
                .map(|c| match c {
                    '⁻' => '-',
                    c => "⁰¹²³⁴⁵⁶⁷⁸⁹"
                        .chars()
                        .position(|d| d == c)
                        .map_or(c, |d| char::from(b'0' + d as u8)),
                })
                .collect();
            (
                m,
                e.parse::<i32>()
                    .unwrap_or_else(|_| panic!("exponent in {text:?}")),
            )
        }
        None => (text, 0),
    };
    let mantissa = mantissa.replace(',', "");
    let decimals = mantissa.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
    let value: f64 = mantissa
        .parse()
        .unwrap_or_else(|_| panic!("a number in docs/benchmarks.md: {text:?}"));
    let scale = 10f64.powi(exponent);
    (value * scale, 0.5 * 10f64.powi(-decimals) * scale)
}

/// Whether a cell of the docs states `values` (one per seed): the cell's
/// text before any ` (` is one number per seed (`2, 2, 1, 1, 3`), a range
/// `lo – hi` or `lo–hi` of them, or one number all of them round to; each
/// printed number within half a unit of its last digit (plus 1e-12 relative).
fn check_cell(name: &str, cell: &str, values: &[f64]) {
    let text = cell.split(" (").next().unwrap_or(cell).trim_matches('*');
    let text = text.split(" on every seed").next().unwrap_or(text);
    let numbers: Vec<(f64, f64)> = if text.contains(", ") && !text.contains('–') {
        text.split(", ").map(printed_number).collect()
    } else {
        text.split('–').map(|p| printed_number(p.trim())).collect()
    };
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let want: Vec<f64> = match numbers.len() {
        1 => vec![lo, hi],
        2 => vec![lo, hi],
        n if n == values.len() => values.to_vec(),
        n => panic!("{name}: {n} numbers in {cell:?}"),
    };
    let numbers = if numbers.len() == 1 {
        vec![numbers[0]; 2]
    } else {
        numbers
    };
    for ((printed, half), got) in numbers.iter().zip(&want) {
        assert!(
            (printed - got).abs() <= half + 1e-12 * got.abs(),
            "{name}: docs/benchmarks.md says {cell:?}, the code gives {values:?}"
        );
    }
}

/// The measured numbers of docs/benchmarks.md ("Gain ×5"), seeds 1–5,
/// recomputed and compared with the table's cells, so the table cannot
/// drift from the code: the IAE ranges before and after the change (three
/// decimals below 10, two above, as printed there), the self-tuner's range
/// of per-seed ratios and its recovery in samples.
#[test]
fn gain_x5_table() {
    for name in ["gain5_pi", "gain5_frozen", "gain5_str"] {
        let s = load(&format!("{name}.toml"));
        let (mut before, mut after, mut ratio, mut recovery) = (vec![], vec![], vec![], vec![]);
        for seed in SEEDS {
            let t = run(&s, seed).result.trace;
            let (b, a) = (iae(&t, 10.0, 30.0), iae(&t, 40.0, 60.0));
            before.push(b);
            after.push(a);
            ratio.push(a / b);
            recovery.push(recovery_samples(&t) as f64);
        }
        let decimals = |v: &[f64]| if v[0] < 10.0 { 3 } else { 2 };
        let row = format!(
            "| `{name}` | {} | {} |",
            span(&before, decimals(&before)),
            span(&after, decimals(&after))
        );
        assert!(
            BENCHMARKS_MD.contains(&row),
            "docs/benchmarks.md lacks the row {row}"
        );
        if name == "gain5_str" {
            let cells = doc_row(name);
            check_cell(name, cells[2], &ratio);
            let after = format!("back within ±0.05 after **{} samples**", span(&recovery, 0));
            assert!(
                cells[3].starts_with(&after),
                "docs/benchmarks.md lacks {after}"
            );
        }
    }
}

// ---------------------------------------------------------------------------
// Wind-up and bursting: windup_{plain,trace_bound,constant_trace,diagonal_bounds,reset,kalman,directional}.toml

/// The open-loop effect of the benchmark's load step: 0.05/A(1) = 0.05/0.15.
const WINDUP_OPEN_LOOP_PEAK: f64 = 0.05 / 0.15;

/// Samples without the burst condition that end a burst.
const BURST_GAP: usize = 20;

/// Bursts by the paper job's rule (`selftune paper`, `exec::outcome`):
/// `|y − w|` above twice the disturbance's open-loop peak, or the command on
/// an end of the actuator's range; counted as episodes (a burst ends after
/// [`BURST_GAP`] samples without the condition), from sample `from` on.
fn bursts(t: &Trace, open_loop_peak: f64, (lo, hi): (f64, f64), from: usize) -> usize {
    let threshold = 2.0 * open_loop_peak.abs();
    let (mut n, mut quiet) = (0, BURST_GAP);
    for k in from..t.len() {
        let hit = (t.output[k] - t.reference[k]).abs() > threshold
            || t.command[k] <= lo
            || t.command[k] >= hi;
        if hit {
            if quiet >= BURST_GAP {
                n += 1;
            }
            quiet = 0;
        } else {
            quiet += 1;
        }
    }
    n
}

fn max_trace(t: &Trace) -> f64 {
    t.trace_p.iter().flatten().copied().fold(0.0, f64::max)
}

/// Bursts per hour and the largest trace(P) of each seed.
fn windup(name: &str) -> Vec<(f64, f64)> {
    let s = load(name);
    SEEDS
        .iter()
        .map(|&seed| {
            let r = run(&s, seed);
            let t = &r.result.trace;
            let hours = s.simulation.duration / 3600.0;
            let b = bursts(t, WINDUP_OPEN_LOOP_PEAK, (-10.0, 10.0), 0) as f64;
            (b / hours, max_trace(t))
        })
        .collect()
}

#[test]
fn windup_plain_forgetting_bursts_and_every_bounded_variant_bursts_less() {
    let plain = windup("windup_plain.toml");
    let total = |v: &[(f64, f64)]| v.iter().map(|x| x.0).sum::<f64>();
    let p = total(&plain);
    let plain_min_trace = plain.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
    // wind-up: trace(P) ≥ 10⁶ on every seed, and bursts on most seeds
    for (seed, (_, tr)) in SEEDS.iter().zip(&plain) {
        assert!(*tr > 1e6, "seed {seed}: max trace(P) {tr}");
    }
    let bursting = plain.iter().filter(|x| x.0 > 0.0).count();
    assert!(bursting >= 4 && p >= 5.0, "plain: {plain:?}");
    for (name, bound) in [
        ("windup_trace_bound.toml", Some(100.0)),
        ("windup_constant_trace.toml", Some(100.0)),
        // every Pᵢᵢ ≤ 10 with n = 6: trace(P) ≤ 60
        ("windup_diagonal_bounds.toml", Some(60.0)),
        // P ← P₀ = I every 100 samples: trace(P) ≤ tr P₀·λ⁻¹⁰⁰
        ("windup_reset.toml", Some(6.0 * 0.95f64.powi(-100))),
        // Kalman: tr P ≤ tr P₀ + k·tr R1 over the 50 + 3600 samples
        ("windup_kalman.toml", Some(6.0 + 3650.0 * 6e-6)),
        ("windup_directional.toml", None),
    ] {
        let v = windup(name);
        // at most a quarter of plain forgetting's bursts
        assert!(total(&v) <= p / 4.0, "{name}: {v:?} vs plain {p}");
        for (seed, (_, tr)) in SEEDS.iter().zip(&v) {
            match bound {
                Some(b) => assert!(*tr <= b * (1.0 + 1e-9), "{name} seed {seed}: trace {tr}"),
                // directional forgetting: no wind-up (10⁴ × below plain's)
                None => assert!(
                    *tr < 1e-4 * plain_min_trace,
                    "{name} seed {seed}: trace {tr}"
                ),
            }
        }
    }
}

#[test]
fn the_burst_rule_counts_excursions_and_limits() {
    let mut t = Trace::default();
    for k in 0..200 {
        let e = if (50..55).contains(&k) || (60..62).contains(&k) {
            1.0
        } else {
            0.0
        };
        t.time.push(k as f64);
        t.reference.push(0.0);
        t.output.push(e);
        t.command.push(if k == 150 { 10.0 } else { 0.0 });
    }
    // two excursions 5 samples apart are one burst; the limit is another
    assert_eq!(bursts(&t, 0.4, (-10.0, 10.0), 0), 2);
    assert_eq!(bursts(&t, 0.5, (-10.0, 10.0), 0), 1);
    assert_eq!(bursts(&t, 0.4, (-10.0, 10.0), 100), 1);
}

/// The paper job's rule for one run (`selftune paper`, `exec::outcome` and
/// `exec::burst_threshold`; selftune-cli is a binary, so it is written out
/// here): a run bursts when, from sample `from` on, `max |y − w|` exceeds
/// `max(2·|open-loop peak|, 2)` (the 2 V floor, in the DWIG's volts) or the
/// command reaches an end of the range. It says whether a run bursts; [`bursts`]
/// counts episodes and has no floor (the benchmarks are dimensionless).
fn paper_burst(t: &Trace, open_loop_peak: f64, (lo, hi): (f64, f64), from: usize) -> bool {
    let threshold = (2.0 * open_loop_peak.abs()).max(2.0);
    (from..t.len()).any(|k| {
        (t.output[k] - t.reference[k]).abs() > threshold || t.command[k] <= lo || t.command[k] >= hi
    })
}

/// Where the two rules should agree they do: with the 2 V floor inactive
/// (`2·|peak| ≥ 2`), "the run bursts" is "at least one episode". Checked on the
/// wind-up benchmark's own traces with y and w scaled by 3 (so the threshold
/// 2·3·0.33 = 2 V clears the floor; scaling both sides keeps every
/// comparison), on every seed of plain forgetting (where bursts happen) and of
/// the trace bound (where they are rare); and where they should not: an
/// excursion of 1.5 with an open-loop peak of 0.5 is an episode but, below the
/// floor, no paper burst.
#[test]
fn the_benchmark_burst_rule_agrees_with_the_papers_where_the_floor_is_inactive() {
    let scale = 3.0;
    let (mut with, mut without) = (0, 0);
    for name in ["windup_plain.toml", "windup_trace_bound.toml"] {
        let s = load(name);
        for seed in SEEDS {
            let t = run(&s, seed).result.trace;
            let episodes = bursts(&t, WINDUP_OPEN_LOOP_PEAK, (-10.0, 10.0), 0);
            let mut scaled = t.clone();
            scaled.output.iter_mut().for_each(|y| *y *= scale);
            scaled.reference.iter_mut().for_each(|w| *w *= scale);
            assert!(2.0 * scale * WINDUP_OPEN_LOOP_PEAK >= 2.0 - 1e-12);
            let paper = paper_burst(&scaled, scale * WINDUP_OPEN_LOOP_PEAK, (-10.0, 10.0), 0);
            assert_eq!(
                paper,
                episodes > 0,
                "{name} seed {seed}: {episodes} episodes"
            );
            if paper {
                with += 1;
            } else {
                without += 1;
            }
        }
    }
    // both outcomes occur, so the agreement is not vacuous
    assert!(with > 0 && without > 0, "{with} bursting, {without} quiet");
    let mut t = Trace::default();
    for k in 0..100 {
        t.time.push(k as f64);
        t.reference.push(0.0);
        t.output.push(if k == 50 { 1.5 } else { 0.0 });
        t.command.push(0.0);
    }
    assert_eq!(bursts(&t, 0.5, (-10.0, 10.0), 0), 1);
    assert!(!paper_burst(&t, 0.5, (-10.0, 10.0), 0));
    t.output[50] = 2.5;
    assert!(paper_burst(&t, 0.5, (-10.0, 10.0), 0));
}

/// The measured numbers of docs/benchmarks.md ("Wind-up and bursting"),
/// recomputed and compared with the table (bursts per hour per seed, the
/// range of max trace(P)), so the table cannot drift from the code.
#[test]
fn windup_table() {
    for name in [
        "windup_plain",
        "windup_trace_bound",
        "windup_constant_trace",
        "windup_diagonal_bounds",
        "windup_reset",
        "windup_kalman",
        "windup_directional",
    ] {
        let runs = windup(&format!("{name}.toml"));
        let row = doc_row(name);
        let bursts: Vec<f64> = runs.iter().map(|r| r.0).collect();
        let trace: Vec<f64> = runs.iter().map(|r| r.1).collect();
        check_cell(name, row[0], &bursts);
        check_cell(name, row[1], &trace);
    }
}

// ---------------------------------------------------------------------------
// The projection keys of a scenario file.

#[test]
fn projection_keys_are_read_and_checked() {
    let mut s = load("windup_plain.toml");
    let Some(EstimatorMethod::Rls(r)) = s.estimator.as_ref().map(|e| e.method.clone()) else {
        panic!("an rls benchmark")
    };
    assert_eq!(
        (r.projection_radius, r.projection_box.clone()),
        (None, None)
    );
    let src = std::fs::read_to_string(format!(
        "{}/../../examples/benchmarks/windup_plain.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let with = |keys: &str| {
        Scenario::from_toml(&src.replace(
            "forgetting_factor = 0.95\n",
            &format!("forgetting_factor = 0.95\n{keys}\n"),
        ))
    };
    let ball = with("projection_radius = 0.5").unwrap();
    let Some(EstimatorMethod::Rls(r)) = ball.estimator.as_ref().map(|e| &e.method) else {
        panic!()
    };
    assert_eq!(r.projection_radius, Some(0.5));
    let e = with("projection_lower = [-1.0]").unwrap_err();
    assert!(e.to_string().contains("projection_upper"), "{e}");
    let e = with("projection_radius = 1.0\nprojection_lower = [0.0]\nprojection_upper = [1.0]")
        .unwrap_err();
    assert!(e.to_string().contains("not both"), "{e}");
    // a box of the wrong length is refused when the run is built
    let bad = with("projection_lower = [-1.0]\nprojection_upper = [1.0]").unwrap();
    assert!(bad.run().is_err());
    // the ball around the identification's fit keeps θ̂ within 0.5 of it
    s = ball;
    let r = s.run().unwrap();
    let theta0 = r.identification.as_ref().unwrap().theta.clone();
    let t = &r.result.trace;
    for k in 0..t.len() {
        let d: f64 = (0..theta0.len())
            .map(|i| (t.estimates[i][k] - theta0[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(d <= 0.5 + 1e-9, "sample {k}: ‖θ̂ − θ₀‖ = {d}");
    }
    assert!(t
        .estimator_flags
        .iter()
        .any(|f| f.contains(selftune_core::EstimatorFlags::PROJECTED)));
}

// ---------------------------------------------------------------------------
// Unmodelled dynamics (Rohrs type): rohrs_{plain,projection,dead_zone,trace_bound}.toml

/// The largest `‖θ̂ − θ₀‖` of a run (θ₀: the pre-run's fit), and the mean
/// square of `y − w` over the second half of the run (the measured output
/// carries the noise, `output` does not).
fn drift_and_late_mse(r: &ScenarioRun) -> (f64, f64) {
    let theta0 = &r.identification.as_ref().unwrap().theta;
    let t = &r.result.trace;
    let drift = (0..t.len())
        .map(|k| {
            (0..theta0.len())
                .map(|i| (t.estimates[i][k] - theta0[i]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max);
    let n = t.len() / 2;
    let mse = (n..t.len())
        .map(|k| (t.output[k] - t.reference[k]).powi(2))
        .sum::<f64>()
        / (t.len() - n) as f64;
    (drift, mse)
}

fn rohrs(name: &str) -> Vec<(f64, f64)> {
    let s = load(name);
    SEEDS
        .iter()
        .map(|&seed| {
            let r = run(&s, seed);
            // drift, not (yet) a burst: the input never reaches a limit
            assert_eq!(
                on_limit(&r.result.trace.command, (-10.0, 10.0)),
                0.0,
                "{name} seed {seed}"
            );
            drift_and_late_mse(&r)
        })
        .collect()
}

#[test]
fn unmodelled_dynamics_the_unprotected_estimate_drifts_projection_and_dead_zone_bound_it() {
    let plain = rohrs("rohrs_plain.toml");
    let projection = rohrs("rohrs_projection.toml");
    let dead_zone = rohrs("rohrs_dead_zone.toml");
    let mean =
        |v: &[(f64, f64)], f: fn(&(f64, f64)) -> f64| v.iter().map(f).sum::<f64>() / v.len() as f64;
    for (seed, p) in SEEDS.iter().zip(&plain) {
        // drift: θ̂ moves far from the pre-run's model (θ₀ ≈ [−0.9, 0.1])
        assert!(p.0 > 1.0, "plain seed {seed}: drift {}", p.0);
    }
    for (seed, p) in SEEDS.iter().zip(&projection) {
        assert!(p.0 <= 0.05 + 1e-9, "projection seed {seed}: drift {}", p.0);
    }
    for (seed, p) in SEEDS.iter().zip(&dead_zone) {
        assert!(p.0 < 1.0, "dead zone seed {seed}: drift {}", p.0);
    }
    // bounded P alone does not stop the drift (it slows it)
    for (seed, p) in SEEDS.iter().zip(&rohrs("rohrs_trace_bound.toml")) {
        assert!(p.0 > 1.0, "trace bound seed {seed}: drift {}", p.0);
    }
    // the bounded estimate regulates better: half the late mean-square error
    let (mp, mj, md) = (
        mean(&plain, |x| x.1),
        mean(&projection, |x| x.1),
        mean(&dead_zone, |x| x.1),
    );
    assert!(
        mj < 0.5 * mp && md < 0.5 * mp,
        "mse plain {mp}, projection {mj}, dead zone {md}"
    );
}

/// The measured numbers of docs/benchmarks.md ("Unmodelled dynamics"),
/// recomputed and compared with the table (the drift, the late mean square
/// of `y − w`), so the table cannot drift from the code.
#[test]
fn rohrs_table() {
    for name in [
        "rohrs_plain",
        "rohrs_projection",
        "rohrs_dead_zone",
        "rohrs_trace_bound",
    ] {
        let runs = rohrs(&format!("{name}.toml"));
        let row = doc_row(name);
        let drift: Vec<f64> = runs.iter().map(|r| r.0).collect();
        let mse: Vec<f64> = runs.iter().map(|r| r.1).collect();
        check_cell(name, row[0], &drift);
        check_cell(name, row[1], &mse);
    }
}
