//! The closed loop against the bare plant, in the same run.
//!
//! - `bare_plant`: the DWIG stepped by hand for 15 s (1500 holds of 10 ms,
//!   100 RK4 steps of 1e-4 s each, the moving-RMS sensor), constant input.
//! - `open_loop_runner`: the same through the runner (recording every sample).
//! - `closed_loop_str`: the runner with an ARX(4,5,1) self-tuning regulator
//!   (RLS λ = 0.995 + GMV law (14), deviation variables), input noise of
//!   variance 0.01 and the +10 % torque step at 5 s: estimation, law, noise,
//!   events and recording on top of the same plant integration.
//!
//! The loop's overhead is `closed_loop_str / bare_plant − 1` (target < 5 %).
//!
//! Criterion times the benches one after the other, so a change of machine
//! load between them shows up as overhead. Two other modes skip criterion:
//!
//! - `SIM_BENCH_PAIRED=rounds` interleaves six workloads round by round in a
//!   rotating order, each timed with a wall clock, and prints the median of the
//!   per-round ratios to the bare plant, so a load change hits all alike:
//!   `bare_plant`; `replay_plant` (the bare plant driven by the closed loop's
//!   recorded input and torque step: the same trajectory without the loop);
//!   `closed_loop_str`; the same without recording; and `hand_written_str`, a
//!   minimal self-tuning regulator written by hand on fixed arrays (plain
//!   RLS and the law, no checks, no diagnostics, recording only `y` and `u`),
//!   the floor of what any closed loop costs in place; and the same recording
//!   by hand the 28 columns the runner records.
//! - `SIM_BENCH_ONCE=bare|open|closed|replay|hand` (optionally with
//!   `SIM_BENCH_RUNS=n`, default 2) runs that workload `n` times inside
//!   `measured_*` functions, for a load-independent instruction count:
//!   `valgrind --tool=callgrind --collect-atstart=no
//!   '--toggle-collect=*measured_*' target/release/deps/sim-<hash>`.

// The hand-written baseline is written as plain indexed loops on purpose.
#![allow(clippy::needless_range_loop)]
use criterion::{criterion_group, BatchSize, Criterion};
use selftune::core::{Exogenous, Plant, SteadyState};
use selftune::plants::{Dwig, Sensor};
use selftune::sim::scenario::{Scenario, ScenarioSimulation};
use selftune::sim::SimResult;
use std::hint::black_box;

const SCENARIO: &str = r#"
[simulation]
duration = 15.0
sample_time = 0.01
plant_step = 1e-4
seed = 1
[plant]
model = "dwig"
sensor = "moving-rms"
[controller]
kind = "gmv"
control_penalty = 0.0725
variables = "deviation"
reference = 400.0
[estimator]
kind = "rls"
na = 4
nb = 5
nk = 1
forgetting_factor = 0.995
p0 = 0.01
theta0 = [-1.0995, 0.1613, 0.3601, -0.1090, 0.2380, 0.0880, -0.2084, 0.0389, 0.0950]
[noise]
variance = 0.01
[[event]]
time = 5.0
signal = "mechanical_torque"
scale = 1.1
"#;

const OPEN_LOOP: &str = r#"
[simulation]
duration = 15.0
sample_time = 0.01
plant_step = 1e-4
[plant]
model = "dwig"
sensor = "moving-rms"
[controller]
kind = "open-loop"
"#;

fn reference_plant() -> Dwig {
    let mut plant = Dwig::reference()
        .with_sensor(Sensor::MovingRms)
        .with_integration_step(1e-4)
        .expect("a valid step");
    plant
        .initialize_steady_state(462.0)
        .expect("a steady state");
    plant
}

#[inline(never)]
fn measured_bare(mut p: Dwig) -> f64 {
    for _ in 0..1500 {
        p.step(black_box(462.0), 0.01).expect("a valid input");
    }
    black_box(p.output())
}

/// The bare plant driven by a recorded input sequence, with the torque step
/// of the closed loop at 5 s: the same plant trajectory without the loop.
#[inline(never)]
fn measured_replay(mut p: Dwig, inputs: &[f64], torque: f64) -> f64 {
    for (k, &u) in inputs.iter().enumerate() {
        if k == 500 {
            p.set_exogenous("mechanical_torque", 1.1 * torque)
                .expect("a known signal");
        }
        p.step(black_box(u), 0.01).expect("a valid input");
    }
    black_box(p.output())
}

/// A minimal self-tuning regulator written by hand on fixed arrays (the
/// baseline of the closed loop's own cost): deviation variables around
/// (400 V, 462 V), plain RLS with λ = 0.995 on `[[f64; 9]; 9]`, the law (14)
/// with `u*` from the model, the 0–700 V clamp. No checks, no diagnostics.
struct HandStr {
    theta: [f64; 9],
    p: [[f64; 9]; 9],
    y: [f64; 4], // y_{t−1} … y_{t−4}
    v: [f64; 5], // v_{t−1} … v_{t−5}
    started: bool,
}

impl HandStr {
    const LAMBDA: f64 = 0.995;
    const RHO: f64 = 0.0725;

    fn new() -> Self {
        let mut p = [[0.0; 9]; 9];
        for (i, row) in p.iter_mut().enumerate() {
            row[i] = 0.01;
        }
        Self {
            theta: [
                -1.0995, 0.1613, 0.3601, -0.1090, 0.2380, 0.0880, -0.2084, 0.0389, 0.0950,
            ],
            p,
            y: [0.0; 4],
            v: [0.0; 5],
            started: false,
        }
    }

    #[inline(never)]
    fn control(&mut self, w: f64, y_meas: f64) -> f64 {
        let yt = y_meas - 400.0;
        let w = w - 400.0;
        if !self.started {
            self.y = [yt; 4];
            self.started = true;
        }
        let mut phi = [0.0; 9];
        for i in 0..4 {
            phi[i] = -self.y[i];
        }
        phi[4..9].copy_from_slice(&self.v);
        let mut g = [0.0; 9];
        for (gi, row) in g.iter_mut().zip(&self.p) {
            *gi = row.iter().zip(&phi).map(|(a, b)| a * b).sum();
        }
        let r: f64 = phi.iter().zip(&g).map(|(a, b)| a * b).sum();
        let eps = yt - self.theta.iter().zip(&phi).map(|(a, b)| a * b).sum::<f64>();
        let inv_s = 1.0 / (Self::LAMBDA + r);
        for (t, gi) in self.theta.iter_mut().zip(&g) {
            *t += gi * inv_s * eps;
        }
        let inv_l = 1.0 / Self::LAMBDA;
        for i in 0..9 {
            for j in 0..9 {
                self.p[i][j] = (self.p[i][j] - g[i] * g[j] * inv_s) * inv_l;
            }
        }
        self.y.copy_within(0..3, 1);
        self.y[0] = yt;
        let th = &self.theta;
        let a1 = 1.0 + th[0] + th[1] + th[2] + th[3];
        let b1 = th[4] + th[5] + th[6] + th[7] + th[8];
        let u_star = a1 * w / b1;
        let mut pred = 0.0;
        for i in 0..4 {
            pred -= th[i] * self.y[i];
        }
        for j in 0..4 {
            pred += th[5 + j] * self.v[j];
        }
        let v = (w - pred + Self::RHO * u_star) / (th[4] + Self::RHO);
        (v + 462.0).clamp(0.0, 700.0)
    }

    fn applied(&mut self, u: f64) {
        self.v.copy_within(0..4, 1);
        self.v[0] = u - 462.0;
    }
}

/// The bare plant in a closed loop with [`HandStr`], the same input noise
/// (σ² = 0.01, ChaCha8), the torque step at 5 s, recording `y` and `u`.
#[inline(never)]
fn measured_hand_loop(mut p: Dwig, torque: f64, y_rec: &mut Vec<f64>, u_rec: &mut Vec<f64>) -> f64 {
    use rand::SeedableRng;
    use rand_distr::Distribution;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let noise = rand_distr::Normal::new(0.0, 0.1).expect("a valid deviation");
    let mut c = HandStr::new();
    y_rec.clear();
    u_rec.clear();
    for k in 0..1500 {
        if k == 500 {
            p.set_exogenous("mechanical_torque", 1.1 * torque)
                .expect("a known signal");
        }
        let y = p.output();
        let u = (c.control(400.0, y) + noise.sample(&mut rng)).clamp(0.0, 700.0);
        c.applied(u);
        y_rec.push(y);
        u_rec.push(u);
        p.step(u, 0.01).expect("a valid input");
    }
    black_box(p.output())
}

/// [`measured_hand_loop`] recording what the runner records, by hand: 28
/// columns of `f64` allocated for the run (time, reference, output,
/// measurement, command, input, the 12 plant outputs, the 9 estimates,
/// trace(P)), pushed every sample.
#[inline(never)]
fn measured_hand_loop_recorded(mut p: Dwig, torque: f64) -> [Vec<f64>; 28] {
    use rand::SeedableRng;
    use rand_distr::Distribution;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let noise = rand_distr::Normal::new(0.0, 0.1).expect("a valid deviation");
    let mut c = HandStr::new();
    let mut cols: [Vec<f64>; 28] = std::array::from_fn(|_| Vec::with_capacity(1500));
    let mut outs = [0.0; 12];
    for k in 0..1500 {
        if k == 500 {
            p.set_exogenous("mechanical_torque", 1.1 * torque)
                .expect("a known signal");
        }
        let y = p.output();
        p.outputs(&mut outs);
        let command = c.control(400.0, y);
        let u = (command + noise.sample(&mut rng)).clamp(0.0, 700.0);
        c.applied(u);
        let mut row = [0.0; 28];
        row[..6].copy_from_slice(&[k as f64 * 0.01, 400.0, y, y, command, u]);
        row[6..18].copy_from_slice(&outs);
        row[18..27].copy_from_slice(&c.theta);
        row[27] = (0..9).map(|i| c.p[i][i]).sum();
        for (col, &v) in cols.iter_mut().zip(&row) {
            col.push(v);
        }
        p.step(u, 0.01).expect("a valid input");
    }
    cols
}

#[inline(never)]
fn measured_run(sim: ScenarioSimulation) -> SimResult {
    sim.run().expect("a run")
}

/// One workload `runs` times, outside criterion (for instruction counts).
fn once(which: &str, runs: usize) {
    let plant = reference_plant();
    let open = Scenario::from_toml(OPEN_LOOP).expect("a valid scenario");
    let closed = Scenario::from_toml(SCENARIO).expect("a valid scenario");
    let inputs = closed.run().expect("a run").result.trace.input;
    let torque = plant
        .exogenous("mechanical_torque")
        .expect("a known signal");
    for _ in 0..runs {
        match which {
            "hand" => {
                let (mut y, mut u) = (Vec::with_capacity(1500), Vec::with_capacity(1500));
                black_box(measured_hand_loop(plant.clone(), torque, &mut y, &mut u));
            }
            "replay" => {
                black_box(measured_replay(plant.clone(), &inputs[..1500], torque));
            }
            "bare" => {
                black_box(measured_bare(plant.clone()));
            }
            "open" => {
                let sim = open.simulation(None).expect("a valid scenario");
                black_box(measured_run(sim));
            }
            "closed" => {
                let sim = closed.simulation(None).expect("a valid scenario");
                black_box(measured_run(sim));
            }
            other => panic!("SIM_BENCH_ONCE={other}: expected bare, open, closed, replay or hand"),
        }
    }
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("sim_15s");
    group.sample_size(10);

    let plant = reference_plant();
    group.bench_function("bare_plant", |b| {
        b.iter_batched(|| plant.clone(), measured_bare, BatchSize::LargeInput)
    });

    let open = Scenario::from_toml(OPEN_LOOP).expect("a valid scenario");
    group.bench_function("open_loop_runner", |b| {
        b.iter_batched(
            || open.simulation(None).expect("a valid scenario"),
            |sim| black_box(measured_run(sim)),
            BatchSize::LargeInput,
        )
    });

    let closed = Scenario::from_toml(SCENARIO).expect("a valid scenario");
    let check = closed.run().expect("a run");
    assert!(check.result.termination.is_finished());
    group.bench_function("closed_loop_str", |b| {
        b.iter_batched(
            || closed.simulation(None).expect("a valid scenario"),
            |sim| black_box(measured_run(sim)),
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

criterion_group!(benches, bench);

/// `SIM_BENCH_PAIRED=rounds`: the six workloads interleaved round by round
/// (bare, replay, closed, hand-written, closed without recording,
/// hand-written with full recording, in a rotating order), each timed with a wall clock, so that a change of machine
/// load or clock frequency hits all alike. Prints the median time of each and
/// the medians of the per-round ratios. Round 0 is discarded (warm-up).
fn paired(rounds: usize) {
    use std::time::Instant;
    let plant = reference_plant();
    let closed = Scenario::from_toml(SCENARIO).expect("a valid scenario");
    let inputs = closed.run().expect("a run").result.trace.input;
    let torque = plant
        .exogenous("mechanical_torque")
        .expect("a known signal");
    let (mut y_rec, mut u_rec) = (Vec::with_capacity(1500), Vec::with_capacity(1500));
    let mut t = [
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
    ];
    for r in 0..rounds + 1 {
        let mut round = [0.0; 6];
        for i in 0..6 {
            let w = (r + i) % 6;
            match w {
                5 => {
                    let p = plant.clone();
                    let s = Instant::now();
                    let cols = measured_hand_loop_recorded(p, torque);
                    round[5] = s.elapsed().as_secs_f64();
                    drop(black_box(cols));
                }
                4 => {
                    let sim = closed
                        .simulation(None)
                        .expect("a valid scenario")
                        .record(false);
                    let s = Instant::now();
                    let res = measured_run(sim);
                    round[4] = s.elapsed().as_secs_f64();
                    drop(black_box(res));
                }
                3 => {
                    let p = plant.clone();
                    let s = Instant::now();
                    black_box(measured_hand_loop(p, torque, &mut y_rec, &mut u_rec));
                    round[3] = s.elapsed().as_secs_f64();
                }
                0 => {
                    let p = plant.clone();
                    let s = Instant::now();
                    black_box(measured_bare(p));
                    round[0] = s.elapsed().as_secs_f64();
                }
                1 => {
                    let p = plant.clone();
                    let s = Instant::now();
                    black_box(measured_replay(p, &inputs[..1500], torque));
                    round[1] = s.elapsed().as_secs_f64();
                }
                _ => {
                    let sim = closed.simulation(None).expect("a valid scenario");
                    let s = Instant::now();
                    let res = measured_run(sim);
                    round[2] = s.elapsed().as_secs_f64();
                    drop(black_box(res));
                }
            }
        }
        if r > 0 {
            // round 0 warms the caches and the allocator
            for (v, x) in t.iter_mut().zip(round) {
                v.push(x);
            }
        }
    }
    report_paired(rounds, t);
}

/// Prints the medians of the paired rounds `t` (one vector per workload, in
/// the order of [`paired`]) and the medians of their per-round ratios.
fn report_paired(rounds: usize, mut t: [Vec<f64>; 6]) {
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let mut over_bare: Vec<f64> = (0..rounds).map(|k| t[2][k] / t[0][k] - 1.0).collect();
    let mut over_replay: Vec<f64> = (0..rounds).map(|k| t[2][k] / t[1][k] - 1.0).collect();
    let mut replay_bare: Vec<f64> = (0..rounds).map(|k| t[1][k] / t[0][k] - 1.0).collect();
    let mut hand_bare: Vec<f64> = (0..rounds).map(|k| t[3][k] / t[0][k] - 1.0).collect();
    let mut norec_bare: Vec<f64> = (0..rounds).map(|k| t[4][k] / t[0][k] - 1.0).collect();
    let mut hand_rec_bare: Vec<f64> = (0..rounds).map(|k| t[5][k] / t[0][k] - 1.0).collect();
    let mh = median(&mut t[3]);
    let (mb, mr, mc) = (median(&mut t[0]), median(&mut t[1]), median(&mut t[2]));
    println!("rounds: {rounds}");
    println!("bare_plant       median {:.3} ms", mb * 1e3);
    println!("replay_plant     median {:.3} ms", mr * 1e3);
    println!("closed_loop_str  median {:.3} ms", mc * 1e3);
    println!("hand_written_str median {:.3} ms", mh * 1e3);
    println!(
        "closed, no recording, vs bare median of per-round ratios {:+.2} %",
        100.0 * median(&mut norec_bare)
    );
    println!(
        "hand vs bare     median of per-round ratios {:+.2} %",
        100.0 * median(&mut hand_bare)
    );
    println!(
        "hand, recording 28 columns, vs bare median of per-round ratios {:+.2} %",
        100.0 * median(&mut hand_rec_bare)
    );
    println!(
        "closed vs bare   median of per-round ratios {:+.2} %",
        100.0 * median(&mut over_bare)
    );
    println!(
        "closed vs replay median of per-round ratios {:+.2} %",
        100.0 * median(&mut over_replay)
    );
    println!(
        "replay vs bare   median of per-round ratios {:+.2} %",
        100.0 * median(&mut replay_bare)
    );
}

fn main() {
    if let Ok(rounds) = std::env::var("SIM_BENCH_PAIRED") {
        paired(rounds.parse().expect("SIM_BENCH_PAIRED=<rounds>"));
        return;
    }
    if let Ok(which) = std::env::var("SIM_BENCH_ONCE") {
        let runs = std::env::var("SIM_BENCH_RUNS")
            .ok()
            .and_then(|n| n.parse().ok())
            .unwrap_or(2);
        once(&which, runs);
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
