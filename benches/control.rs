//! The control law and one whole regulator step beside hand-written baselines
//! in the same run (issue 4 §4).
//!
//! - `law/hand_written`: the GMV law (14) for ARX(4,5,1) as two dot products
//!   (length 4 each, plus `b₀`) and a division on fixed arrays;
//! - `law/hand_written_model_u_star`: the same with `u* = A(1) w / B(1)` (two
//!   more sums and a division), the baseline of `law/gmv_model_u_star`;
//! - `law/gmv_fixed_u_star`, `law/gmv_model_u_star`: `selftune_control::Gmv`
//!   through the `Design` trait (orders check, `u*`, gain guard, NaN guard);
//! - `step/hand_written_rls_plus_law`: one sample of a hand-written loop —
//!   shift the history, plain RLS update with forgetting (n = 9, `[[f64; 9]; 9]`,
//!   no checks, no diagnostics), then the law;
//! - `step/regulator_gmv_rls`: `SelfTuningRegulator<Rls, Gmv>` `control` +
//!   `applied` for ARX(4,5,1) in deviation variables with the DWIG actuator,
//!   a `b₀` projection and `u*` from the model;
//! - `step/regulator_pole_placement_rls`, `step/pi`: the other designs, for scale.
//!
//! Run: `cargo bench -p selftune --bench control -- --warm-up-time 1 --measurement-time 3`

// The baselines are written as plain indexed loops on purpose.
#![allow(clippy::needless_range_loop)]
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use selftune::control::{
    Actuator, B0Projection, Design, DesignInput, DesignSetup, Gmv, Pi, PolePlacement,
    SelfTuningRegulator, UStar,
};
use selftune::core::{ArxOrders, ArxParameters, Controller, OperatingPoint};
use selftune::rls::Rls;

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

/// One law step as one out-of-line call returning the input, like `hand_law`.
#[inline(never)]
fn gmv_law(law: &mut Gmv<f64>, x: &DesignInput<'_, f64>) -> Option<f64> {
    law.compute(x).input
}

fn bench_law(c: &mut Criterion) {
    let o = ArxOrders::new(4, 5, 1).unwrap();
    let y = [0.5, 0.4, -0.2, 0.1, 0.0];
    let v = [1.0, -0.5, 0.25, 0.1];
    let mut g = c.benchmark_group("law");
    g.bench_function("hand_written", |bch| {
        let y4 = [y[0], y[1], y[2], y[3]];
        let mut w = 0.0;
        bch.iter(|| {
            w += 1e-9;
            black_box(hand_law(
                black_box(&THETA),
                black_box(&y4),
                black_box(&v),
                w,
                0.0,
            ))
        })
    });
    g.bench_function("hand_written_model_u_star", |bch| {
        let y4 = [y[0], y[1], y[2], y[3]];
        let mut w = 0.0;
        bch.iter(|| {
            w += 1e-9;
            black_box(hand_law_model_u_star(
                black_box(&THETA),
                black_box(&y4),
                black_box(&v),
                w,
            ))
        })
    });
    g.bench_function("hand_written_guarded", |bch| {
        let y4 = [y[0], y[1], y[2], y[3]];
        let mut w = 0.0;
        bch.iter(|| {
            w += 1e-9;
            black_box(hand_law_guarded(
                black_box(&(4, 5, 1)),
                black_box(&THETA),
                black_box(&y4),
                black_box(&v),
                w,
                0.0,
            ))
        })
    });
    for (name, u_star) in [
        ("gmv_fixed_u_star", UStar::Fixed(0.0)),
        ("gmv_model_u_star", UStar::Model),
    ] {
        let mut law = Gmv::builder()
            .control_penalty(RHO)
            .u_star(u_star)
            .build()
            .unwrap();
        law.start(&DesignSetup {
            orders: o,
            incremental: false,
            operating_point: OperatingPoint::absolute(),
            initial_input: 0.0,
        })
        .unwrap();
        let model = ArxParameters::new(o, &THETA).unwrap();
        g.bench_function(name, |bch| {
            let mut x = DesignInput {
                model,
                outputs: &y,
                inputs: &v,
                reference: 0.0,
            };
            bch.iter(|| {
                x.reference += 1e-9;
                black_box(gmv_law(&mut law, black_box(&x)))
            })
        });
        if matches!(u_star, UStar::Fixed(_)) {
            // the same, building the `ArxParameters` view every call (as the regulator does)
            g.bench_function("gmv_fixed_u_star_with_view", |bch| {
                let mut w = 0.0;
                bch.iter(|| {
                    w += 1e-9;
                    let x = DesignInput {
                        model: ArxParameters::new(o, black_box(&THETA)).unwrap(),
                        outputs: black_box(&y),
                        inputs: black_box(&v),
                        reference: w,
                    };
                    black_box(gmv_law(&mut law, &x))
                })
            });
        }
    }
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
    g.bench_function("regulator_gmv_rls", |bch| {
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
        let mut reg = SelfTuningRegulator::builder(o, est, law)
            .operating_point(op)
            .actuator(Actuator::dwig())
            .b0_projection(B0Projection::positive(1e-3).unwrap())
            .initial_input(462.0)
            .initial_output(400.0)
            .build()
            .unwrap();
        let mut k = 0;
        bch.iter(|| {
            k = (k + 1) & 1023;
            let u = reg.control(400.0, black_box(ys[k])).unwrap();
            let u = (u + dither[k]).clamp(0.0, 700.0);
            reg.applied(u);
            black_box(u)
        });
        assert_eq!(
            reg.rejected_updates(),
            0,
            "the bench timed rejected updates"
        );
    });
    g.bench_function("regulator_pole_placement_rls", |bch| {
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
        let mut reg = SelfTuningRegulator::builder(o, est, pp)
            .operating_point(op)
            .actuator(Actuator::dwig())
            .initial_input(462.0)
            .initial_output(400.0)
            .build()
            .unwrap();
        let mut k = 0;
        bch.iter(|| {
            k = (k + 1) & 1023;
            let u = reg.control(400.0, black_box(ys[k])).unwrap();
            let u = (u + dither[k]).clamp(0.0, 700.0);
            reg.applied(u);
            black_box(u)
        });
        assert_eq!(
            reg.rejected_updates(),
            0,
            "the bench timed rejected updates"
        );
    });
    g.bench_function("pi", |bch| {
        let mut pi = Pi::builder(0.5, 0.1, 0.005)
            .bias(462.0)
            .actuator(Actuator::dwig())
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

criterion_group!(benches, bench_law, bench_step);
criterion_main!(benches);
