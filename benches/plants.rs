//! Plant benchmarks: one DWIG RK4 step and one simulated second (20,000 steps
//! of 5e-5 s), each beside a hand-written fixed-array RK4 of the same
//! equations in the same run, plus the simple plants, and a third-order
//! transfer-function plant step beside a hand-written zero-order-hold state
//! update `x ← Φ x + Γ u`, `y = C x` on fixed arrays (issue 27 §12: ≤ 1.5×).
//!
//! `cargo bench -p selftune --bench plants -- --warm-up-time 1 --measurement-time 3`
//!
//! `PLANTS_BENCH_PAIRED=rounds cargo bench -p selftune --bench plants`
//! instead interleaves the transfer-function workloads (the baseline, the
//! plant without and with the dead time) round by round in a rotating order,
//! each round 2¹⁶ steps of each timed with a wall clock, and prints the
//! median time per step and the median of the per-round ratios to the
//! baseline, so that a change of load or clock hits all alike (round 0 is
//! discarded). Each workload's loop is one `#[inline(never)]` function with
//! the step inlined in it, as in the criterion benches, so an instruction
//! count per step is load-independent:
//! `PLANTS_BENCH_PAIRED=1 valgrind --tool=callgrind target/release/deps/plants-<hash>`,
//! then `callgrind_annotate` (each loop runs 2 × 2¹⁶ steps).

use std::hint::black_box;

mod common;

use criterion::{criterion_group, Criterion};
use selftune::core::{ArxOrders, Plant, SteadyState};
use selftune::plants::{
    expm, ArxPlant, DcMotorModel, DcMotorParameters, Dwig, DwigParameters, Fopdt, Sensor,
    TransferFunctionPlant,
};

/// The baseline: the DWIG's equations on plain arrays, hand-written.
struct Baseline {
    g: [[f64; 3]; 3],
    r: [f64; 3],
    w1: f64,
    p: f64,
    p_over_j: f64,
    f_over_p: f64,
    tm: f64,
}

impl Baseline {
    fn new() -> Self {
        let c = DwigParameters::default().circuit().unwrap();
        Self {
            g: c.inductance.inverse().unwrap(),
            r: [c.r1 + c.consumer_resistance, c.r2, c.r3],
            w1: 2.0 * std::f64::consts::PI * c.frequency,
            p: f64::from(c.pole_pairs),
            p_over_j: f64::from(c.pole_pairs) / c.inertia,
            f_over_p: c.friction / f64::from(c.pole_pairs),
            tm: c.mechanical_torque,
        }
    }

    #[inline(always)]
    fn f(&self, x: &[f64; 7], u: f64) -> [f64; 7] {
        let g = &self.g;
        let id = |k: usize| g[k][0] * x[0] + g[k][1] * x[2] + g[k][2] * x[4];
        let iq = |k: usize| g[k][0] * x[1] + g[k][1] * x[3] + g[k][2] * x[5];
        let (id0, iq0, id1, iq1, id2, iq2) = (id(0), iq(0), id(1), iq(1), id(2), iq(2));
        let wr = self.w1 - x[6];
        let te = 1.5 * self.p * (x[4] * iq2 - x[5] * id2);
        [
            -self.r[0] * id0 + self.w1 * x[1],
            -self.r[0] * iq0 - self.w1 * x[0],
            0.816_496_580_927_726 * u - self.r[1] * id1 + self.w1 * x[3],
            -self.r[1] * iq1 - self.w1 * x[2],
            -self.r[2] * id2 + wr * x[5],
            -self.r[2] * iq2 - wr * x[4],
            self.p_over_j * (self.tm - te - self.f_over_p * x[6]),
        ]
    }

    #[inline(always)]
    fn step(&self, x: &mut [f64; 7], u: f64, h: f64) {
        let add = |a: &[f64; 7], b: &[f64; 7], s: f64| {
            std::array::from_fn::<f64, 7, _>(|i| a[i] + s * b[i])
        };
        let k1 = self.f(x, u);
        let k2 = self.f(&add(x, &k1, h / 2.0), u);
        let k3 = self.f(&add(x, &k2, h / 2.0), u);
        let k4 = self.f(&add(x, &k3, h), u);
        for i in 0..7 {
            x[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
    }
}

fn dwig(c: &mut Criterion) {
    let h = 5e-5;
    let base = Baseline::new();
    let x0 = *Dwig::reference().state();

    let mut g = c.benchmark_group("dwig_rk4_step");
    let mut x = x0;
    g.bench_function("baseline", |b| {
        b.iter(|| {
            base.step(black_box(&mut x), black_box(462.0), black_box(h));
        })
    });
    let mut d = Dwig::reference();
    g.bench_function("selftune_instantaneous", |b| {
        b.iter(|| d.step(black_box(462.0), black_box(h)))
    });
    let mut d = Dwig::reference().with_sensor(Sensor::MovingRms);
    g.bench_function("selftune_moving_rms", |b| {
        b.iter(|| d.step(black_box(462.0), black_box(h)))
    });
    g.finish();

    let mut g = c.benchmark_group("dwig_one_second");
    g.sample_size(20);
    g.bench_function("baseline_20000_steps", |b| {
        b.iter(|| {
            let mut x = x0;
            for _ in 0..20_000 {
                base.step(&mut x, black_box(462.0), h);
            }
            black_box(x)
        })
    });
    for (name, sensor) in [
        ("selftune_instantaneous", Sensor::Instantaneous),
        ("selftune_moving_rms", Sensor::MovingRms),
    ] {
        let mut d = Dwig::reference().with_sensor(sensor);
        g.bench_function(name, |b| {
            b.iter(|| {
                // 200 samples of Ts = 5 ms, 100 internal steps each.
                for _ in 0..200 {
                    d.step(black_box(462.0), 0.005).unwrap();
                }
                black_box(d.output())
            })
        });
    }
    g.finish();
}

fn simple(c: &mut Criterion) {
    let mut g = c.benchmark_group("simple_plants");
    let o = ArxOrders::new(4, 5, 1).unwrap();
    let theta = [-1.6, 1.1, -0.58, 0.21, 0.45, -0.59, 0.36, -0.26, 0.11];
    let mut arx = ArxPlant::new(o, &theta, 0.005)
        .unwrap()
        .with_noise(0.1, 1)
        .unwrap();
    g.bench_function("arx_4_5_1_noisy_step", |b| {
        b.iter(|| arx.step(black_box(1.0), 0.005))
    });
    let mut f = Fopdt::new(2.0, 1.0, 0.5, 0.01).unwrap();
    let mut k = 0u32;
    g.bench_function("fopdt_step_changing_input", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            f.step(black_box(f64::from(k % 7)), 0.01)
        })
    });
    let mut m = DcMotorModel::new(DcMotorParameters::default())
        .unwrap()
        .into_plant(1e-4)
        .unwrap();
    m.initialize_steady_state(12.0).unwrap();
    g.bench_function("dc_motor_10ms_hold", |b| {
        b.iter(|| m.step(black_box(12.0), 0.01))
    });
    g.finish();
}

/// The baseline of the linear plants: `x ← Φ x + Γ u`, `y = C x` on fixed
/// arrays, `Φ` and `Γ` precomputed (the top blocks of `exp([[A, B], [0, 0]]·h)`).
struct Zoh3 {
    phi: [[f64; 3]; 3],
    gamma: [f64; 3],
    c: [f64; 3],
    x: [f64; 3],
    y: f64,
}

impl Zoh3 {
    fn of(p: &TransferFunctionPlant, h: f64) -> Self {
        let ss = p.state_space();
        let (a, b) = (ss.a(), ss.b());
        let mut m = [0.0; 16];
        for i in 0..3 {
            for j in 0..3 {
                m[i * 4 + j] = a[i * 3 + j] * h;
            }
            m[i * 4 + 3] = b[i] * h;
        }
        let e = expm(&m, 4);
        Self {
            phi: std::array::from_fn(|i| std::array::from_fn(|j| e[i * 4 + j])),
            gamma: std::array::from_fn(|i| e[i * 4 + 3]),
            c: std::array::from_fn(|i| ss.c()[i]),
            x: [0.0; 3],
            y: 0.0,
        }
    }

    #[inline(always)]
    fn step(&mut self, u: f64) {
        let x = self.x;
        for i in 0..3 {
            self.x[i] = self.phi[i][0] * x[0]
                + self.phi[i][1] * x[1]
                + self.phi[i][2] * x[2]
                + self.gamma[i] * u;
        }
        self.y = self.c[0] * self.x[0] + self.c[1] * self.x[1] + self.c[2] * self.x[2];
    }
}

fn linear(c: &mut Criterion) {
    let h = 0.01;
    let mut g = c.benchmark_group("transfer_function_step");
    // (s + 2)/(s + 1)³, realised in controllable canonical form.
    let mut p = tf3(h, 0.0);
    let mut base = Zoh3::of(&p, h);
    let mut k = 0u32;
    g.bench_function("baseline_zoh_3", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            base.step(black_box(f64::from(k % 7)));
            black_box(base.y)
        })
    });
    g.bench_function("selftune_3", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            p.step(black_box(f64::from(k % 7)), black_box(h)).unwrap();
            black_box(p.output())
        })
    });
    // A dead time of 2.37 samples: every step integrates two segments.
    let mut p = tf3(h, 0.0237);
    g.bench_function("selftune_3_dead_time_2.37_samples", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            p.step(black_box(f64::from(k % 7)), black_box(h)).unwrap();
            black_box(p.output())
        })
    });
    g.finish();
}

/// The third-order plant of the `transfer_function_step` group,
/// `(s + 2)/(s + 1)³` sampled at `h`, with a dead time of `dead_time`.
fn tf3(h: f64, dead_time: f64) -> TransferFunctionPlant {
    TransferFunctionPlant::builder(vec![1.0, 2.0], vec![1.0, 3.0, 3.0, 1.0])
        .dead_time(dead_time)
        .sample_time(h)
        .build()
        .unwrap()
}

/// `steps` baseline steps with the input of the criterion bench (the
/// counter `k` carried between batches), the loop that
/// `transfer_function_step/baseline_zoh_3` times.
#[inline(never)]
fn run_zoh3(steps: usize, base: &mut Zoh3, k: &mut u32) -> f64 {
    let mut y = 0.0;
    for _ in 0..steps {
        *k = k.wrapping_add(1);
        base.step(black_box(f64::from(*k % 7)));
        y = black_box(base.y);
    }
    y
}

/// `steps` plant steps, the loop that `transfer_function_step/selftune_3`
/// times.
#[inline(never)]
fn run_tf(steps: usize, p: &mut TransferFunctionPlant, h: f64, k: &mut u32) -> f64 {
    let mut y = 0.0;
    for _ in 0..steps {
        *k = k.wrapping_add(1);
        p.step(black_box(f64::from(*k % 7)), black_box(h)).unwrap();
        y = black_box(p.output());
    }
    y
}

/// [`run_tf`] for the plant with the dead time, a function of its own so
/// that an instruction count separates the two plants (the doubled return
/// value, outside the loop, keeps the two from being merged).
#[inline(never)]
fn run_tf_dead_time(steps: usize, p: &mut TransferFunctionPlant, h: f64, k: &mut u32) -> f64 {
    let mut y = 0.0;
    for _ in 0..steps {
        *k = k.wrapping_add(1);
        p.step(black_box(f64::from(*k % 7)), black_box(h)).unwrap();
        y = black_box(p.output());
    }
    2.0 * y
}

/// `f` timed; nanoseconds per step of `steps`.
fn ns_per_step(steps: usize, f: impl FnOnce() -> f64) -> f64 {
    let s = std::time::Instant::now();
    black_box(f());
    s.elapsed().as_secs_f64() * 1e9 / steps as f64
}

/// `PLANTS_BENCH_PAIRED=rounds`: see the crate docs.
fn paired(rounds: usize) {
    const STEPS: usize = 1 << 16;
    let h = 0.01;
    let mut p = tf3(h, 0.0);
    let mut base = Zoh3::of(&p, h);
    let mut pd = tf3(h, 0.0237);
    let mut k = 0u32;
    let t = common::interleave(rounds, 3, |w| match w {
        0 => ns_per_step(STEPS, || run_zoh3(STEPS, &mut base, &mut k)),
        1 => ns_per_step(STEPS, || run_tf(STEPS, &mut p, h, &mut k)),
        _ => ns_per_step(STEPS, || run_tf_dead_time(STEPS, &mut pd, h, &mut k)),
    });
    let names = [
        "transfer_function_step/baseline_zoh_3",
        "transfer_function_step/selftune_3",
        "transfer_function_step/selftune_3_dead_time_2.37_samples",
    ];
    for (name, times) in names.iter().zip(&t) {
        println!(
            "{name:58} {:6.2} ns/step (median of {rounds})",
            common::median(times)
        );
    }
    for w in 1..3 {
        println!(
            "{:>58} / baseline_zoh_3 {:.3} (median of the per-round ratios)",
            names[w],
            common::median_ratio(&t[w], &t[0])
        );
    }
}

criterion_group!(benches, dwig, simple, linear);

fn main() {
    if let Ok(rounds) = std::env::var("PLANTS_BENCH_PAIRED") {
        paired(rounds.parse().expect("PLANTS_BENCH_PAIRED=<rounds>"));
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
