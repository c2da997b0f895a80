//! The per-step cost of [`WindowRls`](selftune_rls::WindowRls) beside
//! `Rls::update` at n = 9, as a workload for callgrind (instruction counts do
//! not depend on the load of the machine, wall-clock ratios do).
//!
//! Each workload runs behind its own `#[inline(never)]` function, so
//! `callgrind_annotate --inclusive=yes` gives its instructions per call:
//!
//! ```text
//! cargo build --profile bench -p selftune-rls --example window_cost
//! valgrind --tool=callgrind --callgrind-out-file=/tmp/cg.window.out \
//!     target/release/examples/window_cost
//! callgrind_annotate --inclusive=yes /tmp/cg.window.out | grep _step
//! ```
//!
//! - `rls9_step`: `Rls::update`, n = 9, λ = 0.995 (the bench's `selftune/9`);
//! - `window9_step`: `WindowRls`, n = 9, L = 200, the default form and
//!   schedule (the bench's `window/9`, same data: 512 uniform regressors
//!   cycled);
//! - `window9_bare_step`: the same without scheduled re-factorization
//!   (`refactor_every(usize::MAX)`): the difference to `window9_step` is the
//!   amortized cost of the schedule;
//! - `window9_covariance_step`: the same data in [`WindowForm::Covariance`]
//!   (the default [`WindowForm::Auto`] runs on it here: the difference is the
//!   automatic form's hand-over test);
//! - `window9_factor_step`: the same data in [`WindowForm::Factor`];
//! - `window9_held_step`: a window that stays ill-conditioned (the last four
//!   regressors are 10⁻⁷ of the others' size), so every sample is held.
use std::hint::black_box;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use selftune_core::Estimator;
use selftune_rls::{Rls, RlsError, WindowForm, WindowRls};

const LAMBDA: f64 = 0.995;
const SAMPLES: usize = 512;
const STEPS: usize = 20_000;
const N: usize = 9;
const L: usize = 200;

/// The bench's data: `SAMPLES` regressors of length `n`, uniform on (−1, 1),
/// and `y = φᵀθ + 0.01·uniform`; the entries from `weak` on are scaled by
/// `scale`.
fn data(n: usize, weak: usize, scale: f64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let theta: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let mut phi: Vec<f64> = (0..SAMPLES * n)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    for row in phi.chunks_mut(n) {
        for v in &mut row[weak..] {
            *v *= scale;
        }
    }
    let y = phi
        .chunks(n)
        .map(|row| {
            row.iter().zip(&theta).map(|(a, b)| a * b).sum::<f64>()
                + 0.01 * rng.random_range(-1.0..1.0)
        })
        .collect();
    (phi, y)
}

/// One `#[inline(never)]` wrapper per workload, each with its own tag so that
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
    rls9_step: Rls<f64> = 1;
    window9_step: WindowRls<f64> = 2;
    window9_bare_step: WindowRls<f64> = 3;
    window9_factor_step: WindowRls<f64> = 4;
    window9_held_step: WindowRls<f64> = 5;
    window9_covariance_step: WindowRls<f64> = 6;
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
    let well = data(N, N, 1.0);
    let weak = data(N, 5, 1e-7);
    let window = || WindowRls::builder(N).window_length(L);
    let mut sum = run(
        Rls::builder(N).forgetting_factor(LAMBDA).build()?,
        &well,
        rls9_step,
    );
    sum += run(window().build()?, &well, window9_step);
    let bare = window().refactor_every(usize::MAX).build()?;
    sum += run(bare, &well, window9_bare_step);
    let covariance = window().form(WindowForm::Covariance).build()?;
    sum += run(covariance, &well, window9_covariance_step);
    let factor = window().form(WindowForm::Factor).build()?;
    sum += run(factor, &well, window9_factor_step);
    let mut held = window().build()?;
    sum += run(held.clone(), &weak, window9_held_step);
    for k in 0..L {
        held.update(&weak.0[k * N..(k + 1) * N], weak.1[k])?;
    }
    println!(
        "{STEPS} steps per workload; checksum {sum}; the ill-conditioned window is held: {}, \
         re-factorizations of the default form over {STEPS} well-excited steps: see the tests",
        held.is_held()
    );
    Ok(())
}
