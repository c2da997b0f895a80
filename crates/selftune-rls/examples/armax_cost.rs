//! The per-step cost of the ARMAX estimators beside `Rls::update`, as a
//! workload for callgrind (instruction counts do not depend on the load of
//! the machine, wall-clock ratios do).
//!
//! Each estimator's `update` runs behind its own `#[inline(never)]` function,
//! so `callgrind_annotate --inclusive=yes` gives its instructions per call:
//!
//! ```text
//! cargo build --profile bench -p selftune-rls --example armax_cost
//! valgrind --tool=callgrind --callgrind-out-file=/tmp/cg.armax.out \
//!     target/release/examples/armax_cost
//! callgrind_annotate --inclusive=yes --tree=calling /tmp/cg.armax.out | grep _step
//! ```
//!
//! The workloads are those of the `armax` group of `benches/estimators.rs`
//! (n = 6: ARMAX(2,2,2,1), n = 9: ARMAX(3,3,3,1); a nearly noise-free
//! regression on uniform data, so `Ĉ` stays small), plus RML on data whose
//! `C = 1 + 1.6 q⁻¹ + 0.8 q⁻²` is far from the origin, where the cheap
//! stability test does not decide and Schur–Cohn runs (`rml6_far_c_step`).
use std::hint::black_box;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use selftune_core::{ArxOrders, Estimator};
use selftune_rls::{Els, Rls, RlsError, Rml};

const LAMBDA: f64 = 0.995;
const SAMPLES: usize = 512;
const STEPS: usize = 20_000;

/// The bench's data: `SAMPLES` regressors of length `n`, uniform on (−1, 1),
/// and `y = φᵀθ + 0.01·uniform`.
fn data(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let theta: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let phi: Vec<f64> = (0..SAMPLES * n)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let y = phi
        .chunks(n)
        .map(|row| {
            row.iter().zip(&theta).map(|(a, b)| a * b).sum::<f64>()
                + 0.01 * rng.random_range(-1.0..1.0)
        })
        .collect();
    (phi, y)
}

/// ARMAX(2,2,2,1) data with `C = 1 + 1.6 q⁻¹ + 0.8 q⁻²`: the ARX part of φ
/// (`[−y_{t−1}, −y_{t−2}, u_{t−1}, u_{t−2}]`) and y.
fn far_c_data() -> (Vec<f64>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (a, b, c) = ([-1.5, 0.7], [1.0, 0.5], [1.6, 0.8]);
    let (mut y, mut u, mut e) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    let (mut phi, mut ys) = (Vec::new(), Vec::new());
    for _ in 0..4 * SAMPLES {
        let et: f64 = 0.3 * rng.random_range(-1.0..1.0);
        let row = [-y[0], -y[1], u[0], u[1]];
        let yt =
            -a[0] * y[0] - a[1] * y[1] + b[0] * u[0] + b[1] * u[1] + et + c[0] * e[0] + c[1] * e[1];
        phi.extend_from_slice(&row);
        ys.push(yt);
        y = [yt, y[0]];
        e = [et, e[0]];
        let ut = if rng.random_range(0.0..1.0) < 0.5 {
            -1.0
        } else {
            1.0
        };
        u = [ut, u[0]];
    }
    (phi, ys)
}

/// One `#[inline(never)]` wrapper a workload, each with its own tag so that
/// the compiler does not merge the identical bodies into one symbol.
macro_rules! steps {
    ($($name:ident: $est:ty = $tag:literal;)*) => {$(
        #[inline(never)]
        fn $name(est: &mut $est, phi: &[f64], y: f64) -> Result<f64, RlsError> {
            black_box($tag);
            est.update(phi, y)
        }
    )*};
}

steps! {
    rls6_step: Rls<f64> = 1;
    els6_step: Els<f64> = 2;
    rml6_step: Rml<f64> = 3;
    rls9_step: Rls<f64> = 4;
    els9_step: Els<f64> = 5;
    rml9_step: Rml<f64> = 6;
    rml6_far_c_step: Rml<f64> = 7;
}

/// Runs `step` over the rows of `(phi, y)` cyclically, `STEPS` times.
fn run<E>(
    mut est: E,
    (phi, y): &(Vec<f64>, Vec<f64>),
    step: fn(&mut E, &[f64], f64) -> Result<f64, RlsError>,
) -> f64 {
    let nr = phi.len() / y.len();
    let mut acc = 0.0;
    for k in 0..STEPS {
        let k = k % y.len();
        acc += step(&mut est, &phi[k * nr..(k + 1) * nr], y[k]).expect("a valid step");
    }
    acc
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut sum = 0.0;
    let (o6, o9) = (ArxOrders::armax(2, 2, 2, 1)?, ArxOrders::armax(3, 3, 3, 1)?);
    let rls = |n| Rls::builder(n).forgetting_factor(LAMBDA).build();
    let els = |o| Els::builder(o).forgetting_factor(LAMBDA).build();
    let rml = |o| Rml::builder(o).forgetting_factor(LAMBDA).build();
    sum += run(rls(6)?, &data(6), rls6_step);
    sum += run(els(o6)?, &data(o6.n_regressors()), els6_step);
    sum += run(rml(o6)?, &data(o6.n_regressors()), rml6_step);
    sum += run(rls(9)?, &data(9), rls9_step);
    sum += run(els(o9)?, &data(o9.n_regressors()), els9_step);
    sum += run(rml(o9)?, &data(o9.n_regressors()), rml9_step);
    let est = run(rml(o6)?, &far_c_data(), rml6_far_c_step);
    println!(
        "{STEPS} steps per estimator and size; checksum {}",
        sum + est
    );
    Ok(())
}
