//! The control law and one whole regulator step beside hand-written baselines
//! in the same run (issue 4 §4).
//!
//! - `law/hand_written`: the GMV law (14) for ARX(4,5,1) as two dot products
//!   (length 4 each, plus `b₀`) and a division on fixed arrays: orders known
//!   at compile time, no checks;
//! - `law/hand_written_guarded`: the same with the checks any law needs (the
//!   orders it was written for, no division by a tiny or NaN `b₀ + ρ`, no
//!   non-finite output);
//! - `law/hand_written_slices`: the same law written by hand for orders known
//!   only at run time (`θ` and the histories as slices, iterator sums), no
//!   checks: the like-for-like baseline of a law that takes its orders from
//!   the model, as `Gmv` does;
//! - `law/hand_written_model_u_star`, `law/hand_written_slices_model_u_star`:
//!   the fixed-array and the slice law with `u* = A(1) w / B(1)` (two more
//!   sums and a division), the baselines of `law/gmv_model_u_star`;
//! - `law/gmv_fixed_u_star`, `law/gmv_model_u_star`: `selftune_control::Gmv`
//!   through the `Design` trait (orders check, `u*`, gain guard, NaN guard);
//! - `law/gmv_fixed_u_star_with_view`: the same, building the `ArxParameters`
//!   view from the orders and `θ` every call, as the regulator does;
//! - `law/fixed_order_gmv_fixed_u_star`, `law/fixed_order_gmv_model_u_star`:
//!   `selftune_control::FixedOrderGmv<f64, 4, 5>`, the same law with the
//!   orders known at compile time, the library's counterpart of the
//!   fixed-array baselines (with all of `Gmv`'s guards);
//! - `step/hand_written_rls_plus_law`: one sample of a hand-written loop —
//!   shift the history, plain RLS update with forgetting (n = 9, `[[f64; 9]; 9]`,
//!   no checks, no diagnostics), then the law;
//! - `step/regulator_gmv_rls`: `SelfTuningRegulator<Rls, Gmv>` `control` +
//!   `applied` for ARX(4,5,1) in deviation variables with the DWIG actuator,
//!   a `b₀` projection and `u*` from the model;
//! - `step/regulator_fixed_order_gmv_rls`: the same regulator with
//!   `FixedOrderGmv<f64, 4, 5>`;
//! - `step/regulator_pole_placement_rls`, `step/pi`: the other designs, for scale;
//! - `pid/hand_written`: one PID sample written by hand with the features of
//!   `selftune_control::Pid` (set-point weights `b`, `c`, a backward-Euler
//!   derivative filter, backward-Euler integral, back-calculation anti-windup
//!   on the input received at `applied`, the actuator's range with a
//!   saturation flag, a finiteness check), beside `pid/pid`, the library's
//!   `control` + `applied` (issue 27 §12: at most 1.2×).
//!
//! - `mrac_step/hand_written_state_feedback_n2_p6`,
//!   `mrac_step/state_feedback_mrac_n2_p6`: one direct state-feedback MRAC
//!   step (n = 2, the six wing-rock regressors, Euler, no modification) by
//!   hand on fixed arrays, and by `selftune_control::mrac::StateFeedbackMrac`
//!   through `control_with_outputs` + `applied` (issue 28 §8: ≤ 1.5×).
//!
//! Run: `cargo bench -p selftune --bench control -- --warm-up-time 1 --measurement-time 3`
//!
//! `CONTROL_BENCH_PAIRED=rounds cargo bench -p selftune --bench control`
//! instead interleaves the law workloads and the three GMV step workloads round
//! by round in a rotating order (each round 2²¹ calls of each law and 2¹⁶
//! samples of each step, timed with a wall clock) and prints the
//! median time per call and the medians of the per-round ratios, so that a
//! change of load or clock hits all alike. Round 0 is discarded (warm-up).
//! Every law is one `#[inline(never)]` function, so an instruction count per
//! call is load-independent:
//! `CONTROL_BENCH_PAIRED=1 valgrind --tool=callgrind target/release/deps/control-<hash>`,
//! then `callgrind_annotate` (each law runs 2 × 2²¹ times; `gmv_law` serves two
//! workloads, so 4 × 2²¹).

// The baselines are written as plain indexed loops on purpose.
#![allow(clippy::needless_range_loop)]
use std::hint::black_box;

mod common;

use criterion::{criterion_group, Criterion};
use selftune::control::{
    Actuator, B0Projection, Design, DesignInput, DesignSetup, FixedOrderGmv, Gmv, Pi,
    PolePlacement, SelfTuningRegulator, UStar,
};
use selftune::core::{ArxOrders, ArxParameters, Controller, OperatingPoint};
use selftune::rls::Rls;

/// The DWIG's excitation source as an actuator (the range comes from the plant).
fn dwig_actuator() -> Actuator {
    let (lo, hi) = selftune::plants::dwig::EXCITATION_VOLTAGE_RANGE;
    Actuator::new(lo, hi).unwrap()
}

const LAMBDA: f64 = 0.995;
const RHO: f64 = 0.0725;
const N: usize = 9;
const THETA: [f64; N] = [-1.2, 0.4, -0.1, 0.02, 0.3, 0.1, 0.05, 0.02, 0.01];

/// Seeded pseudo-random measurements around 400 V and a dither for the applied
/// input (precomputed: no RNG in the timed loop). White measurements and a
/// white dither keep the regressor persistently exciting in closed loop, so
/// forgetting cannot wind `P` up to overflow over the millions of iterations
/// criterion runs, which would leave only the rejected-update path to time;
/// each step bench asserts afterwards that no update was rejected.
fn measurements() -> (Vec<f64>, Vec<f64>) {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    let y = (0..1024)
        .map(|_| 400.0 + rng.random_range(-1.0..1.0))
        .collect();
    let d = (0..1024).map(|_| rng.random_range(-1.0..1.0)).collect();
    (y, d)
}

/// The law by hand: u = (w − Σ −aᵢ y_{t+1−i} − Σ_{j≥1} b_j v_{t−j} + ρ u*) / (b₀ + ρ).
#[inline(always)]
fn law_body(theta: &[f64; N], y: &[f64; 4], v: &[f64; 4], w: f64, u_star: f64) -> f64 {
    let mut p = 0.0;
    for i in 0..4 {
        p -= theta[i] * y[i];
    }
    for j in 0..4 {
        p += theta[5 + j] * v[j];
    }
    (w - p + RHO * u_star) / (theta[4] + RHO)
}

/// The law by hand with a given `u*`.
#[inline(never)]
fn hand_law(theta: &[f64; N], y: &[f64; 4], v: &[f64; 4], w: f64, u_star: f64) -> f64 {
    law_body(theta, y, v, w, u_star)
}

/// The law by hand with `u*` from the model: `u* = A(1) w / B(1)` (no constant).
#[inline(never)]
fn hand_law_model_u_star(theta: &[f64; N], y: &[f64; 4], v: &[f64; 4], w: f64) -> f64 {
    let a1 = 1.0 + theta[0] + theta[1] + theta[2] + theta[3];
    let b1 = theta[4] + theta[5] + theta[6] + theta[7] + theta[8];
    law_body(theta, y, v, w, a1 * w / b1)
}

/// The law by hand with the safeguards issue 4 asks of any law, on the same
/// fixed arrays as `hand_law`: the model's orders checked against the
/// structure the law was set up for (three integer comparisons), no division
/// by a tiny or NaN `b₀ + ρ`, no NaN or infinite output.
#[inline(never)]
fn hand_law_guarded(
    orders: &(usize, usize, usize),
    theta: &[f64; N],
    y: &[f64; 4],
    v: &[f64; 4],
    w: f64,
    u_star: f64,
) -> Option<f64> {
    if *orders != (4, 5, 1) {
        return None;
    }
    let gain = theta[4] + RHO;
    if gain.is_nan() || gain.abs() < 1e-9 {
        return None;
    }
    let u = law_body(theta, y, v, w, u_star);
    u.is_finite().then_some(u)
}

/// The law by hand for orders known only at run time, as one would write it
/// for a model read from a file: `θ = [a₁ … a_na, b₀ … b_{nb−1}]` and the
/// histories as slices, the sums as iterator folds (what `hand_law` does on
/// fixed arrays), no checks.
#[inline(never)]
fn hand_law_slices(theta: &[f64], na: usize, y: &[f64], v: &[f64], w: f64, u_star: f64) -> f64 {
    let (a, b) = theta.split_at(na);
    let p = b[1..].iter().zip(v).map(|(b, v)| b * v).sum::<f64>()
        - a.iter().zip(y).map(|(a, y)| a * y).sum::<f64>();
    (w - p + RHO * u_star) / (b[0] + RHO)
}

/// [`hand_law_slices`] with `u* = A(1) w / B(1)` (no constant), the sums as
/// iterator folds.
#[inline(never)]
fn hand_law_slices_model_u_star(theta: &[f64], na: usize, y: &[f64], v: &[f64], w: f64) -> f64 {
    let (a, b) = theta.split_at(na);
    let a1 = 1.0 + a.iter().sum::<f64>();
    let b1 = b.iter().sum::<f64>();
    let p = b[1..].iter().zip(v).map(|(b, v)| b * v).sum::<f64>()
        - a.iter().zip(y).map(|(a, y)| a * y).sum::<f64>();
    (w - p + RHO * a1 * w / b1) / (b[0] + RHO)
}

/// One law step as one out-of-line call returning the input, like `hand_law`.
#[inline(never)]
fn gmv_law(law: &mut Gmv<f64>, x: &DesignInput<'_, f64>) -> Option<f64> {
    law.compute(x).input
}

/// [`gmv_law`] for `u*` from the model, as a separate symbol so that an
/// instruction count separates the two strategies.
#[inline(never)]
fn gmv_law_model(law: &mut Gmv<f64>, x: &DesignInput<'_, f64>) -> Option<f64> {
    // (`or` keeps the linker from merging it with `gmv_law`; on the timed
    // path `input` is always `Some`)
    let a = law.compute(x);
    a.input.or(a.u_star)
}

/// [`gmv_law`] with the orders known at compile time.
#[inline(never)]
fn fixed_order_law(law: &mut FixedOrderGmv<f64, 4, 5>, x: &DesignInput<'_, f64>) -> Option<f64> {
    law.compute(x).input
}

/// [`gmv_law_model`] with the orders known at compile time.
#[inline(never)]
fn fixed_order_law_model(
    law: &mut FixedOrderGmv<f64, 4, 5>,
    x: &DesignInput<'_, f64>,
) -> Option<f64> {
    let a = law.compute(x);
    a.input.or(a.u_star)
}

/// The data every law workload reads: ARX(4,5,1) parameters and histories.
struct LawData {
    model: ArxParameters<'static, f64>,
    y: [f64; 5],
    y4: [f64; 4],
    v: [f64; 4],
}

impl LawData {
    fn new() -> Self {
        let o = ArxOrders::new(4, 5, 1).unwrap();
        Self {
            model: ArxParameters::new(o, &THETA).unwrap(),
            y: [0.5, 0.4, -0.2, 0.1, 0.0],
            y4: [0.5, 0.4, -0.2, 0.1],
            v: [1.0, -0.5, 0.25, 0.1],
        }
    }
}

/// A law `D` set up for ARX(4,5,1) in absolute variables.
fn started<D: Design<f64>>(u_star: UStar<f64>, wrap: impl FnOnce(Gmv<f64>) -> D) -> D {
    let gmv = Gmv::builder()
        .control_penalty(RHO)
        .u_star(u_star)
        .build()
        .unwrap();
    let mut law = wrap(gmv);
    law.start(&DesignSetup {
        orders: ArxOrders::new(4, 5, 1).unwrap(),
        incremental: false,
        operating_point: OperatingPoint::absolute(),
        initial_input: 0.0,
    })
    .unwrap();
    law
}

impl Laws {
    fn new() -> Self {
        Self {
            fixed: started(UStar::Fixed(0.0), |g| g),
            from_model: started(UStar::Model, |g| g),
            fixed_order: started(UStar::Fixed(0.0), FixedOrderGmv::new),
            fixed_order_model: started(UStar::Model, FixedOrderGmv::new),
        }
    }
}

/// The law workloads, in the order they are reported. One call of workload
/// `k` with reference `w` is [`law_call`]; criterion and the paired mode
/// both loop over it.
const LAWS: [&str; 10] = [
    "hand_written",
    "hand_written_guarded",
    "hand_written_slices",
    "hand_written_model_u_star",
    "hand_written_slices_model_u_star",
    "gmv_fixed_u_star",
    "gmv_model_u_star",
    "gmv_fixed_u_star_with_view",
    "fixed_order_gmv_fixed_u_star",
    "fixed_order_gmv_model_u_star",
];

/// The laws of `LAWS`: `u*` fixed and `u*` from the model, with run-time
/// and with compile-time orders.
struct Laws {
    fixed: Gmv<f64>,
    from_model: Gmv<f64>,
    fixed_order: FixedOrderGmv<f64, 4, 5>,
    fixed_order_model: FixedOrderGmv<f64, 4, 5>,
}

/// One call of workload `K` (an index into [`LAWS`]) with reference `w`
/// (written into `x` for the `Gmv` workloads); a const parameter, so that
/// each timed loop is monomorphic.
#[inline(always)]
fn law_call<const K: usize>(d: &LawData, laws: &mut Laws, x: &mut DesignInput<'_, f64>, w: f64) {
    x.reference = w;
    match K {
        0 => {
            black_box(hand_law(
                black_box(&THETA),
                black_box(&d.y4),
                black_box(&d.v),
                w,
                0.0,
            ));
        }
        1 => {
            black_box(hand_law_guarded(
                black_box(&(4, 5, 1)),
                black_box(&THETA),
                black_box(&d.y4),
                black_box(&d.v),
                w,
                0.0,
            ));
        }
        2 => {
            black_box(hand_law_slices(
                black_box(&THETA[..]),
                black_box(4),
                black_box(&d.y[..]),
                black_box(&d.v[..]),
                w,
                0.0,
            ));
        }
        3 => {
            black_box(hand_law_model_u_star(
                black_box(&THETA),
                black_box(&d.y4),
                black_box(&d.v),
                w,
            ));
        }
        4 => {
            black_box(hand_law_slices_model_u_star(
                black_box(&THETA[..]),
                black_box(4),
                black_box(&d.y[..]),
                black_box(&d.v[..]),
                w,
            ));
        }
        5 => {
            black_box(gmv_law(&mut laws.fixed, black_box(&*x)));
        }
        6 => {
            black_box(gmv_law_model(&mut laws.from_model, black_box(&*x)));
        }
        8 => {
            black_box(fixed_order_law(&mut laws.fixed_order, black_box(&*x)));
        }
        9 => {
            black_box(fixed_order_law_model(
                &mut laws.fixed_order_model,
                black_box(&*x),
            ));
        }
        _ => {
            // the view built every call from the orders and θ, as the regulator does
            let x = DesignInput {
                model: ArxParameters::new(d.model.orders(), black_box(&THETA)).unwrap(),
                outputs: black_box(&d.y),
                inputs: black_box(&d.v),
                reference: w,
                measured: &[],
            };
            black_box(gmv_law(&mut laws.fixed, &x));
        }
    }
}

/// `n` calls of workload `K` with a reference rising by `1e-9` per call: the
/// one timed loop, out of line, that criterion (`iter_custom`) and the paired
/// mode both run, so that both time the same machine code.
#[inline(never)]
fn run_law<const K: usize>(n: u64, d: &LawData, laws: &mut Laws) {
    // one input, built once; each call only writes the reference (the
    // regulator inlines `compute` and builds it in registers)
    let mut x = DesignInput {
        model: d.model,
        outputs: &d.y,
        inputs: &d.v,
        reference: 0.0,
        measured: &[],
    };
    let mut w = 0.0;
    for _ in 0..n {
        w += 1e-9;
        law_call::<K>(d, laws, &mut x, w);
    }
}

/// Criterion for workload `K`.
fn bench_law_k<const K: usize>(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    d: &LawData,
    laws: &mut Laws,
) {
    g.bench_function(LAWS[K], |bch| {
        bch.iter_custom(|iters| {
            let s = std::time::Instant::now();
            run_law::<K>(iters, d, laws);
            s.elapsed()
        })
    });
}

fn bench_law(c: &mut Criterion) {
    let d = LawData::new();
    let mut laws = Laws::new();
    let mut g = c.benchmark_group("law");
    bench_law_k::<0>(&mut g, &d, &mut laws);
    bench_law_k::<1>(&mut g, &d, &mut laws);
    bench_law_k::<2>(&mut g, &d, &mut laws);
    bench_law_k::<3>(&mut g, &d, &mut laws);
    bench_law_k::<4>(&mut g, &d, &mut laws);
    bench_law_k::<5>(&mut g, &d, &mut laws);
    bench_law_k::<6>(&mut g, &d, &mut laws);
    bench_law_k::<7>(&mut g, &d, &mut laws);
    bench_law_k::<8>(&mut g, &d, &mut laws);
    bench_law_k::<9>(&mut g, &d, &mut laws);
    g.finish();
}

/// One sample of a hand-written STR: history shift, RLS update, law.
struct HandLoop {
    theta: [f64; N],
    p: [[f64; N]; N],
    y: [f64; 5], // y_t … y_{t−4} (deviation variables)
    v: [f64; 5], // v_{t−1} … v_{t−5}
}

impl HandLoop {
    fn new() -> Self {
        let mut p = [[0.0; N]; N];
        for (i, row) in p.iter_mut().enumerate() {
            row[i] = 100.0;
        }
        Self {
            theta: THETA,
            p,
            y: [0.0; 5],
            v: [0.0; 5],
        }
    }

    #[inline(never)]
    fn step(&mut self, w: f64, y_meas: f64, dither: f64) -> f64 {
        let y_new = y_meas - 400.0;
        // regressor φ_t = [−y_{t−1} … −y_{t−4}, v_{t−1} … v_{t−5}]
        let mut phi = [0.0; N];
        for i in 0..4 {
            phi[i] = -self.y[i];
        }
        phi[4..9].copy_from_slice(&self.v);
        // RLS
        let mut g = [0.0; N];
        for (gi, row) in g.iter_mut().zip(&self.p) {
            *gi = row.iter().zip(&phi).map(|(a, b)| a * b).sum();
        }
        let r: f64 = phi.iter().zip(&g).map(|(a, b)| a * b).sum();
        let eps = y_new - self.theta.iter().zip(&phi).map(|(a, b)| a * b).sum::<f64>();
        let inv_s = 1.0 / (LAMBDA + r);
        for (t, gi) in self.theta.iter_mut().zip(&g) {
            *t += gi * inv_s * eps;
        }
        let inv_l = 1.0 / LAMBDA;
        for i in 0..N {
            for j in 0..N {
                self.p[i][j] = (self.p[i][j] - g[i] * g[j] * inv_s) * inv_l;
            }
        }
        // push y_t
        self.y.copy_within(0..4, 1);
        self.y[0] = y_new;
        // law (u* from the model: A(1) w / B(1))
        let a1 = 1.0 + self.theta[..4].iter().sum::<f64>();
        let b1: f64 = self.theta[4..].iter().sum();
        let u_star = a1 * (w - 400.0) / b1;
        let y4 = [self.y[0], self.y[1], self.y[2], self.y[3]];
        let v4 = [self.v[0], self.v[1], self.v[2], self.v[3]];
        let v_new = hand_law(&self.theta, &y4, &v4, w - 400.0, u_star);
        let u = (v_new + 462.0 + dither).clamp(0.0, 700.0);
        // applied
        self.v.copy_within(0..4, 1);
        self.v[0] = u - 462.0;
        u
    }
}

/// The regulator of `step/regulator_gmv_rls`: RLS + GMV for ARX(4,5,1) in
/// deviation variables, DWIG actuator, `b₀` projection, `u*` from the model;
/// `wrap` turns the law into the design (`|g| g` or `FixedOrderGmv::new`).
fn gmv_regulator<D: Design<f64>>(
    wrap: impl FnOnce(Gmv<f64>) -> D,
) -> SelfTuningRegulator<Rls<f64>, D> {
    let est = Rls::builder(N)
        .forgetting_factor(LAMBDA)
        .initial_parameters(&THETA)
        .initial_covariance_scalar(100.0)
        .build()
        .unwrap();
    let law = Gmv::builder()
        .control_penalty(RHO)
        .u_star(UStar::Model)
        .build()
        .unwrap();
    SelfTuningRegulator::builder(ArxOrders::new(4, 5, 1).unwrap(), est, wrap(law))
        .operating_point(OperatingPoint::new(400.0, 462.0).unwrap())
        .actuator(dwig_actuator())
        .b0_projection(B0Projection::positive(1e-3).unwrap())
        .initial_input(462.0)
        .initial_output(400.0)
        .build()
        .unwrap()
}

/// `n` samples of the hand-written loop (paired mode); ns per sample.
#[inline(never)]
fn time_hand_steps(n: usize, h: &mut HandLoop, ys: &[f64], dither: &[f64]) -> f64 {
    let s = std::time::Instant::now();
    for i in 0..n {
        let k = i & 1023;
        black_box(h.step(400.0, black_box(ys[k]), dither[k]));
    }
    s.elapsed().as_secs_f64() * 1e9 / n as f64
}

/// `n` samples of the GMV regulator (paired mode); ns per sample.
#[inline(never)]
fn time_regulator_steps<D: Design<f64>>(
    n: usize,
    reg: &mut SelfTuningRegulator<Rls<f64>, D>,
    ys: &[f64],
    dither: &[f64],
) -> f64 {
    let s = std::time::Instant::now();
    for i in 0..n {
        let k = i & 1023;
        let u = reg.control(400.0, black_box(ys[k])).unwrap();
        let u = (u + dither[k]).clamp(0.0, 700.0);
        reg.applied(u);
        black_box(u);
    }
    s.elapsed().as_secs_f64() * 1e9 / n as f64
}

/// [`time_regulator_steps`] for `step/regulator_gmv_rls`, as its own symbol
/// so that an instruction count (inclusive) separates the two regulators.
#[inline(never)]
fn time_gmv_regulator_steps(
    n: usize,
    reg: &mut SelfTuningRegulator<Rls<f64>, Gmv<f64>>,
    ys: &[f64],
    dither: &[f64],
) -> f64 {
    time_regulator_steps(n, reg, ys, dither)
}

/// [`time_regulator_steps`] for `step/regulator_fixed_order_gmv_rls`.
#[inline(never)]
fn time_fixed_order_regulator_steps(
    n: usize,
    reg: &mut SelfTuningRegulator<Rls<f64>, FixedOrderGmv<f64, 4, 5>>,
    ys: &[f64],
    dither: &[f64],
) -> f64 {
    time_regulator_steps(n, reg, ys, dither)
}

/// Criterion for one regulator: `control` + `applied` per sample.
fn bench_regulator<D: Design<f64>>(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    mut reg: SelfTuningRegulator<Rls<f64>, D>,
    ys: &[f64],
    dither: &[f64],
) {
    g.bench_function(name, |bch| {
        let mut k = 0;
        bch.iter(|| {
            k = (k + 1) & 1023;
            let u = reg.control(400.0, black_box(ys[k])).unwrap();
            let u = (u + dither[k]).clamp(0.0, 700.0);
            reg.applied(u);
            black_box(u)
        });
    });
    assert_eq!(
        reg.rejected_updates(),
        0,
        "the bench timed rejected updates"
    );
}

fn bench_step(c: &mut Criterion) {
    let (ys, dither) = measurements();
    let o = ArxOrders::new(4, 5, 1).unwrap();
    let mut g = c.benchmark_group("step");
    g.bench_function("hand_written_rls_plus_law", |bch| {
        let mut h = HandLoop::new();
        let mut k = 0;
        bch.iter(|| {
            k = (k + 1) & 1023;
            black_box(h.step(400.0, black_box(ys[k]), dither[k]))
        });
        assert!(
            h.p.iter().flatten().all(|v| v.is_finite()),
            "P overflowed: the bench timed non-finite arithmetic"
        );
    });
    let op = OperatingPoint::new(400.0, 462.0).unwrap();
    bench_regulator(
        &mut g,
        "regulator_gmv_rls",
        gmv_regulator(|g| g),
        &ys,
        &dither,
    );
    bench_regulator(
        &mut g,
        "regulator_fixed_order_gmv_rls",
        gmv_regulator(FixedOrderGmv::<f64, 4, 5>::new),
        &ys,
        &dither,
    );
    let est = Rls::builder(N)
        .forgetting_factor(LAMBDA)
        .initial_parameters(&THETA)
        .initial_covariance_scalar(100.0)
        .build()
        .unwrap();
    let pp = PolePlacement::builder()
        .closed_loop_poles(&[0.7, 0.7])
        .unwrap()
        .build()
        .unwrap();
    let pp_reg = SelfTuningRegulator::builder(o, est, pp)
        .operating_point(op)
        .actuator(dwig_actuator())
        .initial_input(462.0)
        .initial_output(400.0)
        .build()
        .unwrap();
    bench_regulator(&mut g, "regulator_pole_placement_rls", pp_reg, &ys, &dither);
    g.bench_function("pi", |bch| {
        let mut pi = Pi::builder(0.5, 0.1, 0.005)
            .bias(462.0)
            .actuator(dwig_actuator())
            .build()
            .unwrap();
        let mut k = 0;
        bch.iter(|| {
            k = (k + 1) & 1023;
            let u = pi.control(400.0, black_box(ys[k])).unwrap();
            pi.applied(u);
            black_box(u)
        })
    });
    g.finish();
}

/// [`run_law`] timed; nanoseconds per call.
fn time_law<const K: usize>(n: u64, d: &LawData, laws: &mut Laws) -> f64 {
    let s = std::time::Instant::now();
    run_law::<K>(n, d, laws);
    s.elapsed().as_secs_f64() * 1e9 / n as f64
}

/// `CONTROL_BENCH_PAIRED=rounds`: see the crate docs.
fn paired(rounds: usize) {
    const CALLS: u64 = 1 << 21;
    let d = LawData::new();
    let mut laws = Laws::new();
    let (ys, dither) = measurements();
    let mut hand = HandLoop::new();
    let mut reg = gmv_regulator(|g| g);
    let mut reg_fixed = gmv_regulator(FixedOrderGmv::<f64, 4, 5>::new);
    const STEPS: usize = 1 << 16;
    // the law workloads, then the three steps
    const HAND_STEP: usize = LAWS.len();
    const REG_STEP: usize = HAND_STEP + 1;
    const REG_FIXED_STEP: usize = HAND_STEP + 2;
    let t = common::interleave(rounds, LAWS.len() + 3, |k| match k {
        HAND_STEP => time_hand_steps(STEPS, &mut hand, &ys, &dither),
        REG_STEP => time_gmv_regulator_steps(STEPS, &mut reg, &ys, &dither),
        REG_FIXED_STEP => time_fixed_order_regulator_steps(STEPS, &mut reg_fixed, &ys, &dither),
        0 => time_law::<0>(CALLS, &d, &mut laws),
        1 => time_law::<1>(CALLS, &d, &mut laws),
        2 => time_law::<2>(CALLS, &d, &mut laws),
        3 => time_law::<3>(CALLS, &d, &mut laws),
        4 => time_law::<4>(CALLS, &d, &mut laws),
        5 => time_law::<5>(CALLS, &d, &mut laws),
        6 => time_law::<6>(CALLS, &d, &mut laws),
        7 => time_law::<7>(CALLS, &d, &mut laws),
        8 => time_law::<8>(CALLS, &d, &mut laws),
        _ => time_law::<9>(CALLS, &d, &mut laws),
    });
    assert_eq!(
        reg.rejected_updates() + reg_fixed.rejected_updates(),
        0,
        "the bench timed rejected updates"
    );
    assert!(
        hand.p.iter().flatten().all(|v| v.is_finite()),
        "P overflowed"
    );
    let names: Vec<&str> = LAWS
        .iter()
        .copied()
        .chain([
            "step/hand_written_rls_plus_law",
            "step/regulator_gmv_rls",
            "step/regulator_fixed_order_gmv_rls",
        ])
        .collect();
    for (name, times) in names.iter().zip(&t) {
        println!(
            "{name:34} {:6.2} ns/call (median of {rounds})",
            common::median(times)
        );
    }
    let ratio = |a: usize, b: usize| common::median_ratio(&t[a], &t[b]);
    let pairs = [
        (5, 0),
        (5, 1),
        (5, 2),
        (6, 3),
        (6, 4),
        (7, 5),
        (8, 0),
        (8, 1),
        (9, 3),
        (8, 5),
        (REG_STEP, HAND_STEP),
        (REG_FIXED_STEP, HAND_STEP),
    ];
    for (a, b) in pairs {
        println!("{:>26} / {:34} {:.3}", names[a], names[b], ratio(a, b));
    }
}

/// The supervisor's cost (issue 16): a `Supervised` step around the
/// `Rls` + `Gmv` regulator, beside the bare regulator in the same group. On
/// `no_recheck` θ̂ never moves enough to re-run the model check (the
/// threshold is infinite); on `full_check` every sample runs it (threshold 0:
/// `B + ρA` built and the Schur–Cohn test).
fn bench_supervisor(c: &mut Criterion) {
    use selftune::control::supervisor::{ModelCheck, Supervised, SupervisorConfig};
    let (ys, dither) = measurements();
    let mut g = c.benchmark_group("supervisor");
    bench_regulator(
        &mut g,
        "regulator_gmv_rls",
        gmv_regulator(|g| g),
        &ys,
        &dither,
    );
    // The regulator's own model check (the last good model, stage 3's hook):
    // `regulator_check_no_recheck` never re-checks after the first sample
    // (threshold ∞: the distance test only), `regulator_check_full` checks
    // `b̂₀` and `B̂ + ρÂ` (Schur–Cohn, degree 5) every sample; the
    // excitation monitor (9 × 9 information matrix, measure every 10
    // samples) in `regulator_excitation`.
    {
        use selftune::control::supervisor::ExcitationPolicy;
        let checked = |recheck: f64| {
            let mut reg = gmv_regulator(|g| g);
            let check = ModelCheck::new().b0_sign(1.0).recheck(recheck);
            reg.set_supervision(Some(check), None).unwrap();
            reg
        };
        for (name, recheck) in [
            ("regulator_check_no_recheck", f64::INFINITY),
            ("regulator_check_full", 0.0),
        ] {
            bench_regulator(&mut g, name, checked(recheck), &ys, &dither);
        }
        let mut reg = gmv_regulator(|g| g);
        reg.set_supervision(None, Some(ExcitationPolicy::new()))
            .unwrap();
        bench_regulator(&mut g, "regulator_excitation", reg, &ys, &dither);
    }
    // `no_recheck` and `full_check` with the outlier gate (the default
    // since issue 29: the adaptive law's prediction, the gate's ring and
    // its block MAD); `no_recheck_no_gate` without it.
    for (name, recheck, gate) in [
        ("no_recheck", f64::INFINITY, true),
        ("full_check", 0.0, true),
        ("no_recheck_no_gate", f64::INFINITY, false),
    ] {
        let pi = Pi::builder(0.5, 0.2, 0.01)
            .bias(462.0)
            .actuator(dwig_actuator())
            .build()
            .unwrap();
        // A wide band: the bench times the watch, not the backup.
        // (a burst on the synthetic measurement is counted, not handed over:
        // the bench times the watch, not the backup)
        let mut config = SupervisorConfig {
            on_burst: selftune::control::supervisor::OnBurst::Ignore,
            gate: Some(Default::default()),
            ..SupervisorConfig::new(0.01, 1e6)
        };
        if !gate {
            config.gate = None;
        }
        let check = ModelCheck::new().b0_sign(1.0).recheck(recheck);
        let mut sup = Supervised::new(gmv_regulator(|g| g), pi, config, 462.0)
            .unwrap()
            .with_model_check(check, 4, 5, RHO);
        g.bench_function(name, |bch| {
            let mut k = 0;
            bch.iter(|| {
                k = (k + 1) & 1023;
                let u = sup.control(400.0, black_box(ys[k])).unwrap();
                let u = (u + dither[k]).clamp(0.0, 700.0);
                sup.applied(u);
                black_box(u)
            });
        });
        assert_eq!(sup.counts().switches, 0, "the bench timed a switch");
    }
    g.finish();
}

/// GPC on the incremental model of the seed's orders (n = 9 estimated
/// parameters: the design sees `Ā = (1 − q⁻¹)Â` of degree 5 and 5 `b`s),
/// `N₁ = 1`, `N₂ = 10`, `N_u = 3`, `λ = 0.1`: one design step.
mod gpc_bench {
    pub const NA: usize = 5;
    pub const NB: usize = 5;
    pub const N2: usize = 10;
    pub const NU: usize = 3;
    pub const LAMBDA: f64 = 0.1;

    /// The same algorithm as `selftune_control::Gpc` (impulse response, free
    /// response, `GᵀG + λI`, `Gᵀ(w − f)`, 3 × 3 Cholesky), by hand over fixed
    /// arrays, `nk = 1`, `N₁ = 1`, no constraints, no checks.
    #[inline(never)]
    pub fn hand_gpc(theta: &[f64; NA + NB], y: &[f64; NA + 1], v: &[f64; NB - 1], w: f64) -> f64 {
        let (a, b) = theta.split_at(NA);
        let mut h = [0.0; N2 + 1];
        for k in 1..=N2 {
            let mut s = if k - 1 < NB { b[k - 1] } else { 0.0 };
            for i in 0..NA.min(k) {
                s -= a[i] * h[k - 1 - i];
            }
            h[k] = s;
        }
        let mut yb = [0.0; NA + N2];
        for i in 0..NA {
            yb[NA - 1 - i] = y[i];
        }
        let mut vb = [0.0; NB - 1];
        for i in 0..NB - 1 {
            vb[NB - 2 - i] = v[i];
        }
        let mut e = [0.0; N2];
        for j in 1..=N2 {
            let p = NA - 1 + j;
            let mut s = 0.0;
            for i in 0..NA {
                s -= a[i] * yb[p - 1 - i];
            }
            for m in 0..NB {
                let q = NB - 1 + j;
                if q > m && q - 1 - m < NB - 1 {
                    s += b[m] * vb[q - 1 - m];
                }
            }
            yb[p] = s;
            e[j - 1] = w - s;
        }
        let mut hm = [[0.0; NU]; NU];
        let mut g = [0.0; NU];
        for i in 0..NU {
            for j in (1.max(i))..=N2 {
                g[i] += h[j - i] * e[j - 1];
            }
            for k in 0..=i {
                let mut s = 0.0;
                for j in (1.max(i))..=N2 {
                    s += h[j - i] * h[j - k];
                }
                hm[i][k] = s;
                hm[k][i] = s;
            }
            hm[i][i] += LAMBDA;
        }
        let mut l = [[0.0; NU]; NU];
        for i in 0..NU {
            for j in 0..=i {
                let mut s = hm[i][j];
                for k in 0..j {
                    s -= l[i][k] * l[j][k];
                }
                l[i][j] = if i == j { s.sqrt() } else { s / l[j][j] };
            }
        }
        let mut x = [0.0; NU];
        for i in 0..NU {
            let mut s = g[i];
            for k in 0..i {
                s -= l[i][k] * x[k];
            }
            x[i] = s / l[i][i];
        }
        for i in (0..NU).rev() {
            let mut s = x[i];
            for k in i + 1..NU {
                s -= l[k][i] * x[k];
            }
            x[i] = s / l[i][i];
        }
        x[0]
    }
}

fn bench_gpc(c: &mut Criterion) {
    use gpc_bench::*;
    use selftune::control::Gpc;
    let a = [-1.2, 0.4, -0.1, 0.02];
    let mut theta = [0.0; NA + NB];
    let mut prev = 1.0;
    for i in 0..4 {
        theta[i] = a[i] - prev;
        prev = a[i];
    }
    theta[4] = -prev;
    theta[5..].copy_from_slice(&[0.3, 0.1, 0.05, 0.02, 0.01]);
    let y = [400.0, 399.5, 399.8, 400.2, 400.1, 399.9];
    let v = [0.5, -0.2, 0.1, 0.0];
    let o = ArxOrders::new(NA, NB, 1).unwrap();
    let mut gpc = Gpc::builder()
        .horizons(1, N2)
        .control_horizon(NU)
        .move_penalty(LAMBDA)
        .build()
        .unwrap();
    gpc.start(&DesignSetup {
        orders: o,
        incremental: true,
        operating_point: OperatingPoint::absolute(),
        initial_input: 0.0,
    })
    .unwrap();
    let x = DesignInput {
        model: ArxParameters::new(o, &theta).unwrap(),
        outputs: &y,
        inputs: &v,
        reference: 401.0,
        measured: &[],
    };
    let (lib, hand) = (
        gpc.compute(&x).input.unwrap(),
        hand_gpc(&theta, &y, &v, 401.0),
    );
    assert!(
        (lib - hand).abs() <= 1e-9 * hand.abs().max(1.0),
        "{lib} vs {hand}"
    );
    let mut g = c.benchmark_group("gpc");
    let mut k = 0u32;
    g.bench_function("selftune/n9_n2_10_nu3", |bch| {
        bch.iter(|| {
            k = k.wrapping_add(1);
            let x = DesignInput {
                model: ArxParameters::new(o, black_box(&theta)).unwrap(),
                outputs: black_box(&y),
                inputs: black_box(&v),
                reference: 401.0 + f64::from(k & 7) * 1e-3,
                measured: &[],
            };
            gpc.compute(&x).input
        })
    });
    g.bench_function("hand_written/n9_n2_10_nu3", |bch| {
        bch.iter(|| {
            k = k.wrapping_add(1);
            hand_gpc(
                black_box(&theta),
                black_box(&y),
                black_box(&v),
                401.0 + f64::from(k & 7) * 1e-3,
            )
        })
    });
    g.finish();
}

/// GMV with the noise polynomial C (issue 14 §6): the law for ARMAX(4, 5, 2, 1)
/// beside today's law at the same ARX orders (4, 5, 1), the same θ's
/// `a`, `b`, the same histories; `u*` from the model, ρ = 0.0725.
fn bench_law_with_c(c: &mut Criterion) {
    let mut g = c.benchmark_group("law_with_c");
    let (ys, vs) = measurements();
    let a_b = [-1.2, 0.4, -0.1, 0.02, 0.3, 0.1, 0.05, 0.02, 0.01];
    for (name, nc) in [("gmv_4_5_1", 0usize), ("gmv_with_c_4_5_2_1", 2)] {
        let o = ArxOrders::armax(4, 5, nc, 1).unwrap();
        let mut theta = a_b.to_vec();
        theta.extend([0.5, 0.06].iter().take(nc));
        let mut law = Gmv::builder()
            .control_penalty(0.0725)
            .u_star(UStar::Model)
            .build()
            .unwrap();
        law.start(&DesignSetup::absolute(o)).unwrap();
        g.bench_function(name, |bch| {
            let mut k = 0usize;
            bch.iter(|| {
                k = (k + 1) % (ys.len() - 8);
                let x = DesignInput {
                    model: ArxParameters::new(o, &theta).unwrap(),
                    outputs: &ys[k..k + 5],
                    inputs: &vs[k..k + 5],
                    reference: 400.0,
                    measured: &[],
                };
                let u = black_box(law.compute(black_box(&x)).input);
                law.applied(462.0);
                u
            })
        });
    }
    g.finish();
}

/// A PID sample written by hand: see the crate docs (`pid/hand_written`).
/// Like `Pid` it integrates at `applied`, with the input the plant received
/// (the back-calculation's input), and flags saturation.
struct HandPid {
    kp: f64,
    bi: f64,
    ad: f64,
    bd: f64,
    ao: f64,
    b: f64,
    c: f64,
    lo: f64,
    hi: f64,
    integral: f64,
    derivative: f64,
    last_ed: f64,
    e: f64,
    v: f64,
    saturated: bool,
}

impl HandPid {
    #[allow(clippy::too_many_arguments)]
    fn new(kp: f64, ti: f64, td: f64, n: f64, tt: f64, ts: f64, lo: f64, hi: f64) -> Self {
        let tf = td / n;
        Self {
            kp,
            bi: kp * ts / ti,
            ad: tf / (tf + ts),
            bd: kp * td / (tf + ts),
            ao: ts / tt,
            b: 0.8,
            c: 0.0,
            lo,
            hi,
            integral: 0.0,
            derivative: 0.0,
            last_ed: 0.0,
            e: 0.0,
            v: 0.0,
            saturated: false,
        }
    }
    fn control(&mut self, w: f64, y: f64) -> f64 {
        if !(w.is_finite() && y.is_finite()) {
            return self.lo;
        }
        let e = w - y;
        let ed = self.c * w - y;
        self.derivative = self.ad * self.derivative + self.bd * (ed - self.last_ed);
        self.last_ed = ed;
        let v = self.kp * (self.b * w - y) + self.integral + self.bi * e + self.derivative;
        let u = v.clamp(self.lo, self.hi);
        self.saturated = u != v;
        self.e = e;
        self.v = v;
        u
    }
    fn applied(&mut self, u: f64) {
        self.integral += self.bi * self.e + self.ao * (u - self.v);
    }
}

/// `pid/hand_written` beside `pid/pid` (issue 27 §12).
fn bench_pid(c: &mut Criterion) {
    use selftune::control::pid::{AntiWindup, PidGains};
    use selftune::control::Pid;
    let (ys, _) = measurements();
    let (lo, hi) = selftune::plants::dwig::EXCITATION_VOLTAGE_RANGE;
    let (kp, ti, td, n, tt, ts) = (0.5, 0.1, 0.02, 10.0, 0.05, 0.005);
    let mut g = c.benchmark_group("pid");
    g.bench_function("hand_written", |bch| {
        let mut pid = HandPid::new(kp, ti, td, n, tt, ts, lo, hi);
        let mut k = 0;
        bch.iter(|| {
            k = (k + 1) & 1023;
            let u = pid.control(400.0, black_box(ys[k]));
            pid.applied(u);
            black_box((u, pid.saturated))
        })
    });
    g.bench_function("pid", |bch| {
        let mut pid = Pid::builder(PidGains::new(kp, ti, td), ts)
            .derivative_filter(n)
            .setpoint_weight(0.8)
            .anti_windup(AntiWindup::BackCalculation(Some(tt)))
            .actuator(dwig_actuator())
            .build()
            .unwrap();
        let mut k = 0;
        bch.iter(|| {
            k = (k + 1) & 1023;
            let u = pid.control(400.0, black_box(ys[k])).unwrap();
            pid.applied(u);
            black_box(u)
        })
    });
    g.finish();
}

criterion_group!(
    benches,
    bench_pid,
    bench_law,
    bench_step,
    bench_supervisor,
    bench_gpc,
    bench_law_with_c
);

// ---------------------------------------------------------------------------
// State-feedback MRAC (issue 28 §8): n = 2, the six wing-rock regressors.
// ---------------------------------------------------------------------------

/// The wing-rock reference model (`ωn = 2`, `ζ = 0.5`) and input direction.
const MRAC_AM: [f64; 4] = [0.0, 1.0, -4.0, -2.0];
const MRAC_BM: [f64; 2] = [0.0, 4.0];
const MRAC_TS: f64 = 0.01;
const MRAC_GAMMA: f64 = 0.01;

/// A hand-written direct state-feedback MRAC step on fixed arrays: the
/// reference model's ZOH, `e`, the wing-rock features, `u = θᵀz`,
/// `z = [x, r, −φ]`, and the Euler step `θ ← θ − γ Ts (eᵀPB) z`; no checks.
struct HandMrac {
    phi_m: [[f64; 2]; 2],
    gamma_m: [f64; 2],
    pb: [f64; 2],
    xm: [f64; 2],
    theta: [f64; 9],
    prev_r: f64,
    started: bool,
}

impl HandMrac {
    fn new() -> Self {
        // ZOH of (Am, Bm) by the Taylor series of the augmented exponential.
        let mut aug = [[0.0; 3]; 3];
        for i in 0..2 {
            for j in 0..2 {
                aug[i][j] = MRAC_AM[2 * i + j] * MRAC_TS;
            }
            aug[i][2] = MRAC_BM[i] * MRAC_TS;
        }
        let mut e = [[0.0; 3]; 3];
        let mut term = [[0.0; 3]; 3];
        for i in 0..3 {
            e[i][i] = 1.0;
            term[i][i] = 1.0;
        }
        for k in 1..30 {
            let mut next = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    next[i][j] = (0..3).map(|l| term[i][l] * aug[l][j]).sum::<f64>() / k as f64;
                }
            }
            term = next;
            for i in 0..3 {
                for j in 0..3 {
                    e[i][j] += term[i][j];
                }
            }
        }
        let p = selftune::control::mrac::lyapunov(&MRAC_AM, &[1.0, 0.0, 0.0, 1.0], 2).unwrap();
        HandMrac {
            phi_m: [[e[0][0], e[0][1]], [e[1][0], e[1][1]]],
            gamma_m: [e[0][2], e[1][2]],
            pb: [p[1], p[3]],
            xm: [0.0; 2],
            theta: [0.0; 9],
            prev_r: 0.0,
            started: false,
        }
    }
}

#[inline(never)]
fn hand_mrac_step(h: &mut HandMrac, r: f64, x: &[f64; 2]) -> f64 {
    if h.started {
        let xm = h.xm;
        h.xm = [
            h.phi_m[0][0] * xm[0] + h.phi_m[0][1] * xm[1] + h.gamma_m[0] * h.prev_r,
            h.phi_m[1][0] * xm[0] + h.phi_m[1][1] * xm[1] + h.gamma_m[1] * h.prev_r,
        ];
    }
    h.started = true;
    let e = [x[0] - h.xm[0], x[1] - h.xm[1]];
    let (th, p) = (x[0], x[1]);
    let z = [
        th,
        p,
        r,
        -1.0,
        -th,
        -p,
        -th.abs() * p,
        -p.abs() * p,
        -th * th * th,
    ];
    let mut u = 0.0;
    for i in 0..9 {
        u += h.theta[i] * z[i];
    }
    let s = MRAC_GAMMA * MRAC_TS * (e[0] * h.pb[0] + e[1] * h.pb[1]);
    for i in 0..9 {
        h.theta[i] -= s * z[i];
    }
    h.prev_r = r;
    u
}

#[inline(never)]
fn library_mrac_step(
    c: &mut selftune::control::mrac::StateFeedbackMrac<f64>,
    r: f64,
    x: &[f64; 2],
) -> f64 {
    let u = c.control_with_outputs(r, x[0], x).unwrap_or(0.0);
    c.applied(u);
    u
}

/// A bounded, deterministic state and reference sequence (cycled).
fn mrac_workload() -> Vec<(f64, [f64; 2])> {
    (0..1024)
        .map(|k| {
            let t = k as f64 * MRAC_TS;
            let r = if (k / 256) % 2 == 0 { 0.3 } else { -0.3 };
            (r, [0.3 * (1.3 * t).sin(), 0.39 * (1.3 * t).cos()])
        })
        .collect()
}

fn bench_mrac(c: &mut Criterion) {
    use selftune::control::mrac::{Regressor, StateFeedbackMrac};
    let build = || {
        StateFeedbackMrac::<f64>::builder(&MRAC_AM, &MRAC_BM, &[0.0, 1.0], MRAC_TS)
            .regressor(Regressor::WingRock)
            .adaptation_gain(&[MRAC_GAMMA], MRAC_GAMMA, &[MRAC_GAMMA])
            .initial_reference_state(&[0.0, 0.0])
            .build()
            .unwrap()
    };
    let data = mrac_workload();
    // The two compute the same law: check before timing.
    {
        let (mut lib, mut hand) = (build(), HandMrac::new());
        for (r, x) in data.iter().cycle().take(5000) {
            let (a, b) = (
                library_mrac_step(&mut lib, *r, x),
                hand_mrac_step(&mut hand, *r, x),
            );
            assert!(
                (a - b).abs() <= 1e-9 * (1.0 + b.abs()),
                "library {a} vs hand {b}"
            );
        }
    }
    let mut g = c.benchmark_group("mrac_step");
    g.bench_function("hand_written_state_feedback_n2_p6", |bch| {
        let mut hand = HandMrac::new();
        let mut k = 0usize;
        bch.iter(|| {
            let (r, x) = &data[k & 1023];
            k += 1;
            hand_mrac_step(&mut hand, black_box(*r), black_box(x))
        })
    });
    g.bench_function("state_feedback_mrac_n2_p6", |bch| {
        let mut lib = build();
        let mut k = 0usize;
        bch.iter(|| {
            let (r, x) = &data[k & 1023];
            k += 1;
            library_mrac_step(&mut lib, black_box(*r), black_box(x))
        })
    });
    g.finish();
}

criterion_group!(mrac_benches, bench_mrac);

fn main() {
    if let Ok(rounds) = std::env::var("CONTROL_BENCH_PAIRED") {
        paired(rounds.parse().expect("CONTROL_BENCH_PAIRED=<rounds>"));
        return;
    }
    benches();
    mrac_benches();
    Criterion::default().configure_from_args().final_summary();
}
