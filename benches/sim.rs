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

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use selftune::core::{Plant, SteadyState};
use selftune::plants::{Dwig, Sensor};
use selftune::sim::scenario::Scenario;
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

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("sim_15s");
    group.sample_size(10);

    let mut plant = Dwig::reference()
        .with_sensor(Sensor::MovingRms)
        .with_integration_step(1e-4)
        .expect("a valid step");
    plant
        .initialize_steady_state(462.0)
        .expect("a steady state");
    group.bench_function("bare_plant", |b| {
        b.iter_batched(
            || plant.clone(),
            |mut p| {
                for _ in 0..1500 {
                    p.step(black_box(462.0), 0.01).expect("a valid input");
                }
                black_box(p.output())
            },
            BatchSize::LargeInput,
        )
    });

    let open = Scenario::from_toml(OPEN_LOOP).expect("a valid scenario");
    group.bench_function("open_loop_runner", |b| {
        b.iter_batched(
            || open.simulation(None).expect("a valid scenario"),
            |sim| black_box(sim.run().expect("a run")),
            BatchSize::LargeInput,
        )
    });

    let closed = Scenario::from_toml(SCENARIO).expect("a valid scenario");
    let check = closed.run().expect("a run");
    assert!(check.result.termination.is_finished());
    group.bench_function("closed_loop_str", |b| {
        b.iter_batched(
            || closed.simulation(None).expect("a valid scenario"),
            |sim| black_box(sim.run().expect("a run")),
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
