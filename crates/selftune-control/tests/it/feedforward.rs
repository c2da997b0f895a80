//! Feedforward from a measured disturbance against closed forms: the
//! minimum-variance identity of Åström & Wittenmark (ch. 4).
//!
//! The plant `A y = q^{−d} B u + q^{−k} D v + C e`, with `v` a measured white
//! input and `e` white noise, runs under the self-tuning regulator with the
//! known model (`KnownModel`, so the law is exactly minimum variance) and
//! the GMV law at `ρ = 0`. With `k ≥ d` the output variance is the floor of
//! `e` alone, `σ_e² Σ_{j<d} f_j²` (`C = A F + q^{−d} G`); with `k < d` the
//! held future of `v` adds `σ_v² [Σ_{j<m} (FD)_j² + (Σ_{j<m} (FD)_j)²]`,
//! `m = d − k` (`C = 1` there, so that part is not filtered by `1/C`).
//!
//! Tolerances: `N = 200 000` samples after a transient; the sample variance
//! of these short-memory processes has a relative standard error of about
//! `√(2(1 + 2Σρ_k²)/N)`, below 0.6 % here, so a 3 % band is more than 5 SE.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use selftune_control::{Gmv, KnownModel, SelfTuningRegulator};
use selftune_core::{ArxOrders, Controller, InputOrders};

const N: usize = 200_000;
const SKIP: usize = 1_000;

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random());
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// The plant's polynomials (`A = 1 + a1 q⁻¹`; `b`, `dv` without their delays).
struct Plant {
    a1: f64,
    b: [f64; 2],
    d: usize,
    dv: [f64; 2],
    k: usize,
    c1: f64,
    sigma_e: f64,
    sigma_v: f64,
}

/// Runs the plant under MV; `feedforward` gives the law the model with `D`
/// (the MISO regulator, `v` given every sample), otherwise the SISO model
/// without it. Returns the output variance after the transient.
fn output_variance(p: &Plant, feedforward: bool, seed: u64) -> f64 {
    let nc = usize::from(p.c1 != 0.0);
    let mut theta = vec![p.a1, p.b[0], p.b[1]];
    let orders = if feedforward {
        theta.extend_from_slice(&p.dv);
        ArxOrders::miso(1, &[InputOrders::new(2, p.d), InputOrders::new(2, p.k)], nc).unwrap()
    } else {
        ArxOrders::armax(1, 2, nc, p.d).unwrap()
    };
    if nc == 1 {
        theta.push(p.c1);
    }
    let est = KnownModel::armax(orders, &theta).unwrap();
    let mut reg = SelfTuningRegulator::builder(orders, est, Gmv::minimum_variance())
        .build()
        .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let total = N + SKIP;
    let (mut y, mut u, mut v, mut e) = (
        vec![0.0; total],
        vec![0.0; total],
        vec![0.0; total],
        vec![0.0; total],
    );
    let at = |x: &[f64], t: usize, lag: usize| if t >= lag { x[t - lag] } else { 0.0 };
    let (mut sum, mut sum2) = (0.0, 0.0);
    for t in 0..total {
        e[t] = p.sigma_e * normal(&mut rng);
        v[t] = p.sigma_v * normal(&mut rng);
        y[t] = -p.a1 * at(&y, t, 1)
            + p.b[0] * at(&u, t, p.d)
            + p.b[1] * at(&u, t, p.d + 1)
            + p.dv[0] * at(&v, t, p.k)
            + p.dv[1] * at(&v, t, p.k + 1)
            + e[t]
            + p.c1 * at(&e, t, 1);
        if feedforward {
            reg.measured_disturbances(&[v[t]]);
        }
        u[t] = reg.control(0.0, y[t]).unwrap();
        reg.applied(u[t]);
        if t >= SKIP {
            sum += y[t];
            sum2 += y[t] * y[t];
        }
    }
    let mean = sum / N as f64;
    sum2 / N as f64 - mean * mean
}

/// `F` of `C = A F + q^{−d} G` for `A = 1 + a1 q⁻¹`, `C = 1 + c1 q⁻¹`, by
/// long division: `f0 = 1`, `f1 = c1 − a1`, `f_j = −a1 f_{j−1}` after.
fn f_poly(a1: f64, c1: f64, d: usize) -> Vec<f64> {
    let mut f = vec![1.0];
    for j in 1..d {
        let next = if j == 1 { c1 - a1 } else { -a1 * f[j - 1] };
        f.push(next);
    }
    f
}

fn floor(p: &Plant) -> f64 {
    let f = f_poly(p.a1, p.c1, p.d);
    p.sigma_e * p.sigma_e * f.iter().map(|x| x * x).sum::<f64>()
}

/// `σ_v² [Σ_{j<m} (FD)_j² + (Σ_{j<m} (FD)_j)²]`, `m = d − k`.
fn unpredictable(p: &Plant) -> f64 {
    let m = p.d.saturating_sub(p.k);
    let f = f_poly(p.a1, p.c1, p.d);
    let fd: Vec<f64> = (0..m)
        .map(|j| {
            (0..=j)
                .filter(|&l| l < f.len() && j - l < 2)
                .map(|l| f[l] * p.dv[j - l])
                .sum()
        })
        .collect();
    let (s2, s): (f64, f64) = (fd.iter().map(|x| x * x).sum(), fd.iter().sum());
    p.sigma_v * p.sigma_v * (s2 + s * s)
}

fn assert_close(found: f64, expected: f64, what: &str) {
    let rel = (found / expected - 1.0).abs();
    eprintln!("{what}: variance {found:.5}, closed form {expected:.5}");
    assert!(
        rel < 0.03,
        "{what}: variance {found:.5}, closed form {expected:.5} ({:.2} %)",
        100.0 * rel
    );
}

/// `k ≥ d` on an ARMAX plant: feedforward leaves the floor of `e` alone.
/// Mutation caught: the feedforward term dropped from the GMV prediction
/// (`+ ff * T::zero()` in `compute_miso`: variance 1.58 against the floor 0.199).
#[test]
fn with_a_delay_at_least_the_inputs_mv_reaches_the_floor_of_e() {
    for (k, seed) in [(2, 11), (3, 12)] {
        let p = Plant {
            a1: -0.7,
            b: [1.0, 0.5],
            d: 2,
            dv: [0.8, 0.3],
            k,
            c1: 0.4,
            sigma_e: 0.3,
            sigma_v: 1.0,
        };
        let expected = floor(&p);
        assert!((expected - 0.09 * (1.0 + 1.1 * 1.1)).abs() < 1e-12);
        assert_close(
            output_variance(&p, true, seed),
            expected,
            &format!("k = {k}"),
        );
        // without the measured input the same law sees v as noise
        let without = output_variance(&p, false, seed);
        assert!(without > 5.0 * expected, "without feedforward {without}");
    }
}

/// `k < d` (`C = 1`): the floor plus the held future's part, for `m = 1`
/// and `m = 2`. Mutations caught: a zero instead of the held value for the
/// future in `held_prediction` (`k = 1`: 0.774 against 1.414); the
/// feedforward term dropped (`k = 1`: 1.562).
#[test]
fn with_a_shorter_delay_the_held_future_of_v_adds_its_closed_form() {
    for (k, seed) in [(1, 21), (0, 22)] {
        let p = Plant {
            a1: -0.7,
            b: [1.0, 0.5],
            d: 2,
            dv: [0.8, 0.3],
            k,
            c1: 0.0,
            sigma_e: 0.3,
            sigma_v: 1.0,
        };
        let expected = floor(&p) + unpredictable(&p);
        if k == 1 {
            assert!((expected - (0.09 * 1.49 + 1.28)).abs() < 1e-12);
        }
        assert_close(
            output_variance(&p, true, seed),
            expected,
            &format!("k = {k}"),
        );
    }
}

/// A plant `A y = q⁻¹ B u + D v + e` with `v` a measured piecewise-constant
/// signal (a new N(0, 1) level every 40 samples: steps, the case "held" is
/// made for), under an incremental regulator with the known model, `law`
/// built for the MISO model (`D` known, `v` given every sample) or for the
/// SISO one (`v` unmeasured). Returns the output variance.
fn step_disturbance_variance<D: selftune_control::Design>(
    law: D,
    feedforward: bool,
    incremental: bool,
    seed: u64,
) -> f64 {
    let (a1, b, dv) = (-0.8, [0.5, 0.3], [0.6, 0.4]);
    let mut theta = vec![a1, b[0], b[1]];
    let orders = if feedforward {
        theta.extend_from_slice(&dv);
        ArxOrders::miso(1, &[InputOrders::new(2, 1), InputOrders::new(2, 0)], 0).unwrap()
    } else {
        ArxOrders::new(1, 2, 1).unwrap()
    };
    let est = KnownModel::new(&theta).unwrap();
    let mut reg = SelfTuningRegulator::builder(orders, est, law)
        .incremental(incremental)
        .build()
        .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = 20_000;
    let (mut y, mut u, mut v) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let at = |x: &[f64], t: usize, lag: usize| if t >= lag { x[t - lag] } else { 0.0 };
    let mut level = 0.0;
    let mut sum2 = 0.0;
    for t in 0..n {
        if t % 40 == 0 {
            level = normal(&mut rng);
        }
        v[t] = level;
        let e = 0.05 * normal(&mut rng);
        y[t] = -a1 * at(&y, t, 1)
            + b[0] * at(&u, t, 1)
            + b[1] * at(&u, t, 2)
            + dv[0] * v[t]
            + dv[1] * at(&v, t, 1)
            + e;
        if feedforward {
            reg.measured_disturbances(&[v[t]]);
        }
        u[t] = reg.control(0.0, y[t]).unwrap();
        reg.applied(u[t]);
        if t >= SKIP {
            sum2 += y[t] * y[t];
        }
    }
    sum2 / (n - SKIP) as f64
}

/// GPC with `v` in the free response (held: zero future increments)
/// against the same GPC on the SISO model, on the same plant and seeds.
/// Mutation caught: `held_increments` returning zero (the free response
/// without `v`: the two laws' variances then agree).
#[test]
fn gpc_feedforward_lowers_the_output_variance() {
    let gpc = || {
        selftune_control::Gpc::builder()
            .horizons(1, 10)
            .control_horizon(3)
            .move_penalty(0.05)
            .build()
            .unwrap()
    };
    for seed in [31, 32] {
        let with = step_disturbance_variance(gpc(), true, true, seed);
        let without = step_disturbance_variance(gpc(), false, true, seed);
        eprintln!("seed {seed}: output variance with {with:.5}, without {without:.5}");
        assert!(
            with < 0.75 * without,
            "seed {seed}: with {with:.5}, without {without:.5}"
        );
    }
}

/// Pole placement with the static feedforward through `R` against the same
/// RST law on the SISO model. Mutation caught: `feedforward` returning
/// `Some(0.0)` for every model (the variances then agree).
#[test]
fn pole_placement_feedforward_lowers_the_output_variance() {
    let pp = || {
        selftune_control::PolePlacement::builder()
            .closed_loop_poles(&[0.5, 0.5])
            .unwrap()
            .build()
            .unwrap()
    };
    for seed in [41, 42] {
        let with = step_disturbance_variance(pp(), true, false, seed);
        let without = step_disturbance_variance(pp(), false, false, seed);
        eprintln!("seed {seed}: output variance with {with:.5}, without {without:.5}");
        assert!(
            with < 0.75 * without,
            "seed {seed}: with {with:.5}, without {without:.5}"
        );
    }
}

/// `predicted_measurement` includes `D̂ v`: with the known model
/// `y_t = 0.5 y_{t−1} + 2 u_{t−1} + 3 v_t + v_{t−1}` the prediction after
/// `v_t` is given is the hand-computed `φ_tᵀθ`, and a sample without
/// `measured_disturbances` holds the last value. Mutation caught: the
/// MISO branch of `predicted_measurement` replaced by the SISO `φ` (no `v`
/// terms: 0.5·1 + 2·0.25 = 1.0 instead of 10.0).
#[test]
fn the_prediction_includes_the_measured_disturbance() {
    let orders = ArxOrders::miso(1, &[InputOrders::new(1, 1), InputOrders::new(2, 0)], 0).unwrap();
    let est = KnownModel::new(&[-0.5, 2.0, 3.0, 1.0]).unwrap();
    // the history filled as at rest at y = u = v = 0
    let mut reg = SelfTuningRegulator::builder(orders, est, Gmv::minimum_variance())
        .initial_output(0.0)
        .build()
        .unwrap();
    // t = 0: y = 1, u = 0.25, v = 2
    reg.measured_disturbances(&[2.0]);
    let _ = reg.control(0.0, 1.0).unwrap();
    reg.applied(0.25);
    // t = 1: v = 3 → ŷ_1 = 0.5·1 + 2·0.25 + 3·3 + 1·2
    reg.measured_disturbances(&[3.0]);
    let p: f64 = reg.predicted_measurement().unwrap();
    assert!((p - (0.5 + 0.5 + 9.0 + 2.0)).abs() < 1e-12, "ŷ = {p}");
    let _ = reg.control(0.0, 12.0).unwrap();
    reg.applied(0.0);
    // t = 2 without a value: v held at 3 → ŷ_2 = 0.5·12 + 0 + 3·3 + 1·3
    let p: f64 = reg.predicted_measurement().unwrap();
    assert!((p - (6.0 + 9.0 + 3.0)).abs() < 1e-12, "ŷ = {p}");
}
