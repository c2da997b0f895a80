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
//! On a loaded machine wall-clock times drift more between benches than the
//! loop costs; `SIM_BENCH_ONCE=bare|open|closed` (optionally with
//! `SIM_BENCH_RUNS=n`, default 2) skips criterion and runs that workload `n`
//! times inside `measured_*` functions, for a load-independent instruction
//! count: `valgrind --tool=callgrind --collect-atstart=no
//! '--toggle-collect=*measured_*' target/release/deps/sim-<hash>`.

use criterion::{criterion_group, BatchSize, Criterion};
use selftune::core::{Plant, SteadyState};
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

#[inline(never)]
fn measured_run(sim: ScenarioSimulation) -> SimResult {
    sim.run().expect("a run")
}

/// One workload `runs` times, outside criterion (for instruction counts).
fn once(which: &str, runs: usize) {
    let plant = reference_plant();
    let open = Scenario::from_toml(OPEN_LOOP).expect("a valid scenario");
    let closed = Scenario::from_toml(SCENARIO).expect("a valid scenario");
    for _ in 0..runs {
        match which {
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
            other => panic!("SIM_BENCH_ONCE={other}: expected bare, open or closed"),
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

fn main() {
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
