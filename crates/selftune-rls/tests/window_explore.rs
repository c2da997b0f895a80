//! temporary measurements
use faer::prelude::SolveLstsq;
use faer::Mat;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use selftune_core::Estimator;
use selftune_rls::{WindowForm, WindowRls};

fn fit(n: usize, est: &WindowRls<f64>) -> (Vec<f64>, f64) {
    let rows = est.window_fill();
    let a = Mat::<f64>::from_fn(rows, n, |i, j| est.window_sample(i).0[j]);
    let b = Mat::<f64>::from_fn(rows, 1, |i, _| est.window_sample(i).1);
    let sol = a.qr().solve_lstsq(&b);
    let s = a.singular_values().unwrap();
    ((0..n).map(|i| sol[(i, 0)]).collect(), s[0] / s[s.len() - 1])
}
fn rel(a: &[f64], b: &[f64]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    let den: f64 = b.iter().map(|x| x * x).sum();
    (num / den).sqrt()
}

#[test]
#[ignore]
fn explore_arx() {
    let (na, nb, l) = (4usize, 5usize, 60usize);
    let n = na + nb;
    let a = [-1.2, 0.5, 0.1, -0.05];
    let b = [0.3, 0.2, -0.1, 0.05, 0.02];
    for (name, form, every) in [
        ("cov L", WindowForm::Covariance, l),
        ("cov 2L", WindowForm::Covariance, 2 * l),
        ("cov 4L", WindowForm::Covariance, 4 * l),
        ("cov 16L", WindowForm::Covariance, 16 * l),
        ("cov inf", WindowForm::Covariance, usize::MAX),
        ("factor 4L", WindowForm::Factor, 4 * l),
    ] {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut est = WindowRls::builder(n)
            .window_length(l)
            .form(form)
            .refactor_every(every)
            .build()
            .unwrap();
        let (mut yh, mut uh) = (vec![0.0; na], vec![0.0; nb]);
        let (mut w1, mut w2, mut we, mut wk) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for t in 0..10_000 {
            let u = if rng.random_bool(0.3) { -uh[0] } else { uh[0] } + 0.0;
            let u = if u == 0.0 { 1.0 } else { u };
            uh.rotate_right(1);
            uh[0] = u;
            let phi: Vec<f64> = yh.iter().map(|v| -v).chain(uh.iter().copied()).collect();
            let y = -a.iter().zip(&yh).map(|(p, q)| p * q).sum::<f64>()
                + b.iter().zip(&uh).map(|(p, q)| p * q).sum::<f64>()
                + 0.01 * rng.random_range(-1.0..1.0);
            est.update(&phi, y).unwrap();
            yh.rotate_right(1);
            yh[0] = y;
            if t < 2 * l || t % 7 != 0 {
                continue;
            }
            let (r, k) = fit(n, &est);
            let e = rel(est.parameters(), &r);
            we = we.max(e);
            wk = wk.max(k);
            w1 = w1.max(e / (k * f64::EPSILON));
            w2 = w2.max(e / (k * k * f64::EPSILON));
        }
        println!(
            "{name}: worst {we:e}, e/(κε) {w1:.1}, e/(κ²ε) {w2:.3}, max κ {wk:.0}, refactors {}",
            est.refactorizations()
        );
    }
}

#[test]
#[ignore]
fn explore_drift() {
    // well-conditioned but long: n = 3, L = 25, 1e6 samples; and moderately conditioned
    for (label, weak) in [("well", 1.0), ("weak 1e-2", 1e-2), ("weak 1e-3", 1e-3)] {
        for every in [25usize, 100, 400, 1600, usize::MAX] {
            let (n, l) = (3, 25);
            let mut rng = ChaCha8Rng::seed_from_u64(15);
            let mut est = WindowRls::builder(n)
                .window_length(l)
                .refactor_every(every)
                .build()
                .unwrap();
            let mut worst: f64 = 0.0;
            let mut last: f64 = 0.0;
            for t in 0..200_000 {
                let u: f64 = rng.random_range(-1.0..1.0);
                let phi = vec![
                    u,
                    u + weak * rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                ];
                let y = phi[0] + phi[1] - phi[2] + 0.1 * rng.random_range(-1.0..1.0);
                est.update(&phi, y).unwrap();
                if t > l && t % 97 == 0 {
                    let (r, _) = fit(n, &est);
                    let e = rel(est.parameters(), &r);
                    worst = worst.max(e);
                    last = e;
                }
            }
            println!(
                "{label} every {every}: worst {worst:e}, last {last:e}, refactors {}",
                est.refactorizations()
            );
        }
    }
}
