//! The studies whose tables are in `docs/reference-plant.md`. Ignored by
//! default (they print tables and take a few seconds in release); run with
//!
//! ```text
//! cargo test -p selftune-plants --release --test studies -- --ignored --nocapture
//! ```
//!
//! Each study still asserts what the docs claim about it.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use selftune_core::Plant;
use selftune_plants::{Dwig, Sensor};

const U0: f64 = 462.0;

/// A change made at the step; returns the input held after it.
type Change = fn(&mut Dwig) -> f64;

/// The three open-loop validation cases: (name, change at the step).
fn cases() -> [(&'static str, Change); 3] {
    [
        ("mechanical torque +10 %", |d| {
            d.set_mechanical_torque(1.1 * 36.0).unwrap();
            U0
        }),
        ("consumer resistance +10 %", |d| {
            d.set_consumer_resistance(1.1 * 32.0).unwrap();
            U0
        }),
        ("excitation voltage +10 %", |_| 1.1 * U0),
    ]
}

/// Runs `t_after` seconds after the change, recording the instantaneous
/// terminal voltage every `rec` seconds.
fn trace(h: f64, change: Change, t_after: f64, rec: f64) -> Vec<f64> {
    let mut d = Dwig::reference().with_integration_step(h).unwrap();
    let u = change(&mut d);
    let n = (t_after / rec).round() as usize;
    let mut y = Vec::with_capacity(n);
    for _ in 0..n {
        d.step(u, rec).unwrap();
        y.push(d.instantaneous_voltage());
    }
    y
}

#[test]
#[ignore = "a study: prints the accuracy table of docs/reference-plant.md"]
fn rk4_accuracy_study() {
    let steps = [1e-5, 2e-5, 5e-5, 1e-4, 2e-4];
    let h_ref = 1e-6;
    // Recording every 1 ms (a multiple of every step) over the first 0.5 s
    // after the step, where the transients are.
    let rec = 1e-3;
    println!("| step h (s) | torque +10 %: max |Δy| (V) | Rc +10 %: max |Δy| (V) | U_exc +10 %: max |Δy| (V) | error ratio to the previous step |");
    println!("|---|---|---|---|---|");
    let refs: Vec<Vec<f64>> = cases()
        .iter()
        .map(|(_, c)| trace(h_ref, *c, 0.5, rec))
        .collect();
    let mut prev: Option<f64> = None;
    for h in steps {
        let errs: Vec<f64> = cases()
            .iter()
            .zip(&refs)
            .map(|((_, c), r)| {
                let y = trace(h, *c, 0.5, rec);
                y.iter()
                    .zip(r)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
            })
            .collect();
        let worst = errs.iter().copied().fold(0.0, f64::max);
        let ratio = prev
            .map(|p| format!("{:.1}", worst / p))
            .unwrap_or_else(|| "–".into());
        println!(
            "| {h:.0e} | {:.2e} | {:.2e} | {:.2e} | {ratio} |",
            errs[0], errs[1], errs[2]
        );
        prev = Some(worst);
        if h <= 5e-5 {
            assert!(worst < 1e-3, "h = {h}: {worst} V");
        }
    }
    // The stability limit of classical RK4 on this plant.
    for h in [4e-4, 5e-4, 6e-4, 7e-4] {
        let mut d = Dwig::reference().with_integration_step(h).unwrap();
        d.set_consumer_resistance(35.2).unwrap();
        let ok = (0..100).all(|_| d.step(U0, 0.01).is_ok()) && (d.output() - 402.6).abs() < 5.0;
        println!("h = {h:.0e}: {}", if ok { "stable" } else { "diverges" });
    }
}

#[test]
#[ignore = "a study: prints the open-loop validation table of docs/reference-plant.md"]
fn open_loop_validation_responses() {
    // Each a step at t = 5 s of a 15 s run, recorded every 1 ms.
    println!("| case | sensor | y before (V) | y final (V) | Δy steady (V) | Δy (p.u.) | peak Δy (V) | peak at (s) | Δ speed (rpm) | P_exc after (W) |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (name, change) in cases() {
        for sensor in [Sensor::Instantaneous, Sensor::MovingRms] {
            let mut d = Dwig::reference().with_sensor(sensor);
            let mut out = [0.0; 12];
            let rec = 1e-3;
            for _ in 0..5000 {
                d.step(U0, rec).unwrap();
            }
            let y0 = d.output();
            d.outputs(&mut out);
            let rpm0 = out[1];
            let u = change(&mut d);
            let (mut peak, mut t_peak) = (0.0f64, 0.0);
            for k in 0..10_000 {
                d.step(u, rec).unwrap();
                let dy = d.output() - y0;
                if dy.abs() > peak.abs() {
                    peak = dy;
                    t_peak = 5.0 + (k + 1) as f64 * rec;
                }
            }
            let y1 = d.output();
            d.outputs(&mut out);
            let ss = d.steady_outputs(u).unwrap();
            assert!(
                (y1 - ss[0]).abs() < 1e-6,
                "{name}: {y1} vs steady {}",
                ss[0]
            );
            println!(
                "| {name} | {sensor:?} | {y0:.4} | {y1:.4} | {:+.4} | {:.5} | {peak:+.4} | {t_peak:.3} | {:+.3} | {:.1} |",
                y1 - y0,
                y1 / y0,
                out[1] - rpm0,
                out[7]
            );
        }
    }
}

/// Least-squares ARX(4,5,1) fit of the sampled linear model driven by a
/// seeded white input: what an estimator should find on this plant without noise.
#[test]
#[ignore = "a study: prints the sampled models and their ARX(4,5,1) projections"]
fn sampled_models_and_their_arx_projection() {
    let lin = Dwig::reference().linearize().unwrap();
    println!("continuous eigenvalues (1/s):");
    for e in lin.eigenvalues().unwrap() {
        println!("  {e:.2}");
    }
    println!(
        "continuous static gain: {:.6} V/V",
        lin.static_gain().unwrap()
    );
    for ts in [0.005, 0.01] {
        for sensor in [Sensor::Instantaneous, Sensor::MovingRms] {
            let m = lin.sample(ts, sensor).unwrap();
            println!(
                "\nTs = {ts} s, {sensor:?}: order {}, static gain {:.6}",
                m.order(),
                m.static_gain()
            );
            let show = |v: &[selftune_plants::Root]| {
                v.iter()
                    .filter(|r| r.norm() > 1e-3)
                    .map(|r| format!("{r:.4}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            println!("  poles (|p| > 1e-3): {}", show(m.poles()));
            println!("  zeros (|z| > 1e-3): {}", show(m.zeros()));
            // ARX(4,5,1) projection.
            let n = 20_000;
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            let du: Vec<f64> = (0..n)
                .map(|_| if rng.random::<bool>() { 1.0 } else { -1.0 })
                .collect();
            let mut dy = vec![0.0; n];
            m.simulate(&du, &mut dy);
            let (na, nb) = (4usize, 5usize);
            let p = na + nb;
            let mut ata = faer::Mat::<f64>::zeros(p, p);
            let mut atb = faer::Mat::<f64>::zeros(p, 1);
            let mut phi = vec![0.0; p];
            for t in 10..n {
                for i in 0..na {
                    phi[i] = -dy[t - 1 - i];
                }
                for j in 0..nb {
                    phi[na + j] = du[t - 1 - j];
                }
                for i in 0..p {
                    atb[(i, 0)] += phi[i] * dy[t];
                    for j in 0..p {
                        ata[(i, j)] += phi[i] * phi[j];
                    }
                }
            }
            let llt = ata
                .llt(faer::Side::Lower)
                .expect("the white input excites every direction");
            let theta = faer::linalg::solvers::Solve::solve(&llt, &atb);
            let th: Vec<f64> = (0..p).map(|i| theta[(i, 0)]).collect();
            let mut sse = 0.0;
            let mut sy = 0.0;
            for t in 10..n {
                let mut pred = 0.0;
                for i in 0..na {
                    pred -= th[i] * dy[t - 1 - i];
                }
                for j in 0..nb {
                    pred += th[na + j] * du[t - 1 - j];
                }
                sse += (dy[t] - pred).powi(2);
                sy += dy[t].powi(2);
            }
            // The zeros of the fitted B(z) = b0 z⁴ + … + b4 (companion matrix).
            let comp = faer::Mat::<f64>::from_fn(nb - 1, nb - 1, |i, j| {
                if i == 0 {
                    -th[na + 1 + j] / th[na]
                } else if j + 1 == i {
                    1.0
                } else {
                    0.0
                }
            });
            let bz = comp.eigenvalues().expect("a 4×4 eigenvalue problem");
            println!(
                "  zeros of the fitted B: {}",
                bz.iter()
                    .map(|z| format!("{:.4}{:+.4}j (|z| = {:.4})", z.re, z.im, z.re.hypot(z.im)))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            let a1 = 1.0 + th[..na].iter().sum::<f64>();
            let b1: f64 = th[na..].iter().sum();
            println!(
                "  ARX(4,5,1) on a ±1 V PRBS: a = {:?}\n                             b = {:?}\n  gain B(1)/A(1) = {:.4}, one-step residual {:.2e} of the output variance",
                th[..na].iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>(),
                th[na..].iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>(),
                b1 / a1,
                sse / sy
            );
        }
    }
}
