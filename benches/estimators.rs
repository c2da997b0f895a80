//! The estimator updates beside a plain hand-written RLS baseline in the same run.
//!
//! - `rls_update/hand_written/n`: RLS with forgetting on `[[f64; N]; N]`, no
//!   checks, no diagnostics (the baseline);
//! - `rls_update/selftune/n`: `selftune_rls::Rls` (standard form) through the
//!   `Estimator` trait: sample checks, exact symmetry, diagnostics;
//! - `rls_update/faer_kernels/n`: the same update built from faer `matmul`
//!   calls on `Mat` (what the per-step path would cost on faer's kernels);
//! - `rls_update/window/9`: `selftune_rls::WindowRls`, finite-history least
//!   squares over the last 200 samples in its default automatic form (on
//!   these white regressors it runs on the covariance form)
//!   (target: ≤ 3× `rls_update/selftune/9`); `rls_update/window_factor/9`:
//!   the same in `WindowForm::Factor` (Givens update, Saunders downdate);
//! - `variants/*/n`: UD, Kalman, directional forgetting, trace bound, Joseph,
//!   normalized gradient.
//!
//! - `armax/{rls,els,rml}/n`: the ARMAX estimators (issue 14 §6) beside
//!   `Rls::update` at the same number of parameters, n = 6 (ARMAX(2,2,2,1))
//!   and n = 9 (ARMAX(3,3,3,1)); targets ELS ≤ 1.3×, RML ≤ 2× `rls`.
//!
//! - `miso/{selftune_miso,selftune_siso,hand_written}/12` (issue 30 §6): one
//!   sample of recursive identification *including forming φ*, n = 12:
//!   `MisoRegressor` (na = 4, nb = [5, 3], nk = [1, 0]) + `Rls::update`;
//!   `ArxRegressor` (na = 6, nb = 6, nk = 1) + `Rls::update`; and the same
//!   MISO sample in plain loops over arrays (history shifts, φ, the
//!   hand-written RLS above). Targets: `selftune_miso` ≤ 1.3×
//!   `selftune_siso` and ≤ 1.5× `hand_written`.
//!
//! Run: `cargo bench -p selftune --bench estimators -- --warm-up-time 1 --measurement-time 3`
//!
//! `MISO_BENCH_PAIRED=rounds cargo bench -p selftune --bench estimators`
//! instead times the three `miso` workloads interleaved round by round and
//! prints the medians of the per-round ratios (see `miso_paired`).
use std::hint::black_box;

use criterion::{criterion_group, BenchmarkId, Criterion};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use selftune::core::{ArxOrders, Estimator, InputOrders};
use selftune::kernels::{ArxRegressor, MisoRegressor};
use selftune::rls::{
    CovarianceUpdate, Els, Forgetting, KalmanEstimator, NormalizedGradient, Rls, RlsError, Rml,
    UdRls, WindowForm, WindowRls,
};

const LAMBDA: f64 = 0.995;
const SAMPLES: usize = 512;

/// A plain RLS with forgetting on fixed-size arrays: the baseline.
struct HandRls<const N: usize> {
    theta: [f64; N],
    p: [[f64; N]; N],
    lambda: f64,
}

impl<const N: usize> HandRls<N> {
    fn new(alpha: f64, lambda: f64) -> Self {
        let mut p = [[0.0; N]; N];
        for (i, row) in p.iter_mut().enumerate() {
            row[i] = alpha;
        }
        Self {
            theta: [0.0; N],
            p,
            lambda,
        }
    }

    #[inline(never)]
    fn update(&mut self, phi: &[f64; N], y: f64) -> f64 {
        let mut g = [0.0; N];
        for (gi, row) in g.iter_mut().zip(&self.p) {
            *gi = row.iter().zip(phi).map(|(a, b)| a * b).sum();
        }
        let r: f64 = phi.iter().zip(&g).map(|(a, b)| a * b).sum();
        let eps = y - self.theta.iter().zip(phi).map(|(a, b)| a * b).sum::<f64>();
        let inv_s = 1.0 / (self.lambda + r);
        let inv_l = 1.0 / self.lambda;
        for (t, gi) in self.theta.iter_mut().zip(&g) {
            *t += gi * inv_s * eps;
        }
        for (row, gi) in self.p.iter_mut().zip(&g) {
            for (pij, gj) in row.iter_mut().zip(&g) {
                *pij = (*pij - gi * gj * inv_s) * inv_l;
            }
        }
        eps
    }
}

/// The RLS update built from faer kernels (`matmul`, `zip!`) on `Mat`.
struct FaerRls {
    theta: Mat<f64>,
    p: Mat<f64>,
    phi: Mat<f64>,
    g: Mat<f64>,
    scalar: Mat<f64>,
    lambda: f64,
}

impl FaerRls {
    fn new(n: usize, alpha: f64, lambda: f64) -> Self {
        Self {
            theta: Mat::zeros(n, 1),
            p: Mat::from_fn(n, n, |i, j| if i == j { alpha } else { 0.0 }),
            phi: Mat::zeros(n, 1),
            g: Mat::zeros(n, 1),
            scalar: Mat::zeros(1, 1),
            lambda,
        }
    }

    #[inline(never)]
    fn update(&mut self, phi: &[f64], y: f64) -> f64 {
        self.phi.col_as_slice_mut(0).copy_from_slice(phi);
        matmul(
            &mut self.g,
            Accum::Replace,
            &self.p,
            &self.phi,
            1.0,
            Par::Seq,
        );
        matmul(
            &mut self.scalar,
            Accum::Replace,
            self.phi.transpose(),
            &self.g,
            1.0,
            Par::Seq,
        );
        let r = self.scalar[(0, 0)];
        matmul(
            &mut self.scalar,
            Accum::Replace,
            self.phi.transpose(),
            &self.theta,
            1.0,
            Par::Seq,
        );
        let eps = y - self.scalar[(0, 0)];
        let inv_s = 1.0 / (self.lambda + r);
        self.scalar[(0, 0)] = eps * inv_s;
        matmul(
            &mut self.theta,
            Accum::Add,
            &self.g,
            &self.scalar,
            1.0,
            Par::Seq,
        );
        matmul(
            &mut self.p,
            Accum::Add,
            &self.g,
            self.g.transpose(),
            -inv_s,
            Par::Seq,
        );
        let inv_l = 1.0 / self.lambda;
        faer::zip!(self.p.as_mut()).for_each(|faer::unzip!(x)| *x *= inv_l);
        eps
    }
}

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

fn bench_estimator(
    c: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    n: usize,
    mut est: impl Estimator<f64, Error = RlsError>,
) {
    let (phi, y) = data(n);
    let mut k = 0;
    c.bench_function(BenchmarkId::new(name, n), |b| {
        b.iter(|| {
            k = (k + 1) % SAMPLES;
            black_box(est.update(black_box(&phi[k * n..(k + 1) * n]), black_box(y[k])))
        })
    });
}

macro_rules! hand {
    ($group:expr, $n:literal) => {{
        let (phi, y) = data($n);
        let rows: Vec<[f64; $n]> = phi
            .chunks($n)
            .map(|r| <[f64; $n]>::try_from(r).unwrap())
            .collect();
        let mut est = HandRls::<$n>::new(1e4, LAMBDA);
        let mut k = 0;
        $group.bench_function(BenchmarkId::new("hand_written", $n), |b| {
            b.iter(|| {
                k = (k + 1) % SAMPLES;
                black_box(est.update(black_box(&rows[k]), black_box(y[k])))
            })
        });
    }};
}

fn rls_update(c: &mut Criterion) {
    let mut group = c.benchmark_group("rls_update");
    for n in [4usize, 9, 16, 32] {
        match n {
            4 => hand!(group, 4),
            9 => hand!(group, 9),
            16 => hand!(group, 16),
            _ => hand!(group, 32),
        }
        let est = Rls::builder(n).forgetting_factor(LAMBDA).build().unwrap();
        bench_estimator(&mut group, "selftune", n, est);
        if n == 9 {
            // finite-history least squares (L = 200, MATLAB's default), beside
            // `Rls::update` in the same group: target ≤ 3× it
            let est = WindowRls::builder(n).window_length(200).build().unwrap();
            bench_estimator(&mut group, "window", n, est);
            let est = WindowRls::builder(n)
                .window_length(200)
                .form(WindowForm::Factor)
                .build()
                .unwrap();
            bench_estimator(&mut group, "window_factor", n, est);
        }
        let (phi, y) = data(n);
        let mut est = FaerRls::new(n, 1e4, LAMBDA);
        let mut k = 0;
        group.bench_function(BenchmarkId::new("faer_kernels", n), |b| {
            b.iter(|| {
                k = (k + 1) % SAMPLES;
                black_box(est.update(black_box(&phi[k * n..(k + 1) * n]), black_box(y[k])))
            })
        });
    }
    group.finish();
}

fn variants(c: &mut Criterion) {
    let mut group = c.benchmark_group("variants");
    for n in [4usize, 9, 16, 32] {
        match n {
            4 => hand!(group, 4),
            9 => hand!(group, 9),
            16 => hand!(group, 16),
            _ => hand!(group, 32),
        }
        let rls = || Rls::builder(n).forgetting_factor(LAMBDA);
        bench_estimator(
            &mut group,
            "ud",
            n,
            UdRls::builder(n).forgetting_factor(LAMBDA).build().unwrap(),
        );
        bench_estimator(
            &mut group,
            "kalman",
            n,
            KalmanEstimator::builder(n)
                .process_noise_scalar(1e-4)
                .build()
                .unwrap(),
        );
        bench_estimator(
            &mut group,
            "directional",
            n,
            rls().forgetting(Forgetting::Directional).build().unwrap(),
        );
        bench_estimator(
            &mut group,
            "trace_bound",
            n,
            rls().trace_bound(1e4 * n as f64).build().unwrap(),
        );
        bench_estimator(
            &mut group,
            "joseph",
            n,
            rls()
                .covariance_update(CovarianceUpdate::Joseph)
                .build()
                .unwrap(),
        );
        bench_estimator(
            &mut group,
            "normalized_gradient",
            n,
            NormalizedGradient::builder(n).build().unwrap(),
        );
    }
    group.finish();
}

/// [`bench_estimator`] for an estimator of `n` parameters fed `nr`-entry regressors.
fn bench_armax(
    c: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    n: usize,
    nr: usize,
    mut est: impl Estimator<f64, Error = RlsError>,
) {
    let (phi, y) = data(nr);
    let mut k = 0;
    c.bench_function(BenchmarkId::new(name, n), |b| {
        b.iter(|| {
            k = (k + 1) % SAMPLES;
            black_box(est.update(black_box(&phi[k * nr..(k + 1) * nr]), black_box(y[k])))
        })
    });
}

/// ELS and RML beside `Rls` at the same number of parameters. The ARMAX
/// estimators take the ARX part of φ (`n − nc` entries) of a nearly
/// noise-free regression, so `Ĉ` stays near 1 and RML's projection does not
/// act: the figures are the per-step cost of the histories, the filter and
/// the Schur–Cohn check.
fn armax(c: &mut Criterion) {
    let mut group = c.benchmark_group("armax");
    for (order, n) in [(2usize, 6usize), (3, 9)] {
        let orders = ArxOrders::armax(order, order, order, 1).unwrap();
        assert_eq!(orders.n_parameters(), n);
        bench_estimator(
            &mut group,
            "rls",
            n,
            Rls::builder(n).forgetting_factor(LAMBDA).build().unwrap(),
        );
        let els = Els::builder(orders)
            .forgetting_factor(LAMBDA)
            .build()
            .unwrap();
        bench_armax(&mut group, "els", n, orders.n_regressors(), els);
        let rml = Rml::builder(orders)
            .forgetting_factor(LAMBDA)
            .build()
            .unwrap();
        bench_armax(&mut group, "rml", n, orders.n_regressors(), rml);
    }
    group.finish();
}

/// Input records for the MISO bench: `u` binary, `v` smooth, `y` from a
/// stable two-input plant.
fn miso_data() -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut u, mut v, mut y) = (vec![0.0; SAMPLES], vec![0.0; SAMPLES], vec![0.0; SAMPLES]);
    for t in 1..SAMPLES {
        u[t] = if rng.random::<bool>() { 1.0 } else { -1.0 };
        v[t] = 0.9 * v[t - 1] + rng.random_range(-0.5..0.5);
        y[t] = 0.6 * y[t - 1] + 0.5 * u[t - 1] + 0.8 * v[t] + 0.01 * rng.random_range(-1.0..1.0);
    }
    (u, v, y)
}

/// One MISO sample in plain loops: shift the histories, form
/// `φ = [−y_{t−1..t−4}, u_{t−1..t−5}, v_{t..t−2}]`, the hand-written RLS.
struct HandMiso {
    y: [f64; 4],
    /// `u_t … u_{t−5}` (nk + nb = 6 values)
    u: [f64; 6],
    /// `v_t … v_{t−2}` (nk + nb = 3 values)
    v: [f64; 3],
    phi: [f64; 12],
    rls: HandRls<12>,
}

impl HandMiso {
    #[inline(never)]
    fn step(&mut self, u: f64, v: f64, y: f64) -> f64 {
        self.u.copy_within(..5, 1);
        self.u[0] = u;
        self.v.copy_within(..2, 1);
        self.v[0] = v;
        for i in 0..4 {
            self.phi[i] = -self.y[i];
        }
        self.phi[4..9].copy_from_slice(&self.u[1..6]);
        self.phi[9..12].copy_from_slice(&self.v);
        let eps = self.rls.update(&self.phi, y);
        self.y.copy_within(..3, 1);
        self.y[0] = y;
        eps
    }
}

/// One MISO sample through the library: `MisoRegressor` + `Rls::update`.
struct LibMiso {
    est: Rls,
    reg: MisoRegressor<f64, [f64; 16]>,
    phi: [f64; 12],
}

impl LibMiso {
    fn new() -> Self {
        let orders =
            ArxOrders::miso(4, &[InputOrders::new(5, 1), InputOrders::new(3, 0)], 0).unwrap();
        assert_eq!(orders.n_parameters(), 12);
        Self {
            est: Rls::builder(12).forgetting_factor(LAMBDA).build().unwrap(),
            reg: MisoRegressor::fixed(orders).unwrap(),
            phi: [0.0; 12],
        }
    }

    #[inline(never)]
    fn sample(&mut self, u: f64, v: f64, y: f64) -> f64 {
        self.reg.push_inputs(&[u, v]);
        self.reg.regressor(&mut self.phi);
        let e = self.est.update(&self.phi, y).unwrap_or(f64::NAN);
        self.reg.push_output(y);
        e
    }
}

/// One single-input sample through the library, the same n = 12:
/// `ArxRegressor` (na = 6, nb = 6, nk = 1) + `Rls::update`.
struct LibSiso {
    est: Rls,
    reg: ArxRegressor<f64, [f64; 16]>,
    phi: [f64; 12],
}

impl LibSiso {
    fn new() -> Self {
        Self {
            est: Rls::builder(12).forgetting_factor(LAMBDA).build().unwrap(),
            reg: ArxRegressor::fixed(ArxOrders::new(6, 6, 1).unwrap()).unwrap(),
            phi: [0.0; 12],
        }
    }

    #[inline(never)]
    fn sample(&mut self, u: f64, y: f64) -> f64 {
        self.reg.regressor(&mut self.phi);
        let e = self.est.update(&self.phi, y).unwrap_or(f64::NAN);
        self.reg.push_output(y);
        self.reg.push_input(u);
        e
    }
}

fn hand_miso() -> HandMiso {
    HandMiso {
        y: [0.0; 4],
        u: [0.0; 6],
        v: [0.0; 3],
        phi: [0.0; 12],
        rls: HandRls::<12>::new(1e4, LAMBDA),
    }
}

/// The hand-written sample forms the same φ as `MisoRegressor`, and the
/// same estimate to rounding.
fn check_hand_miso(u: &[f64], v: &[f64], y: &[f64]) {
    let (mut lib, mut hand) = (LibMiso::new(), hand_miso());
    for t in 0..SAMPLES {
        lib.sample(u[t], v[t], y[t]);
        hand.step(u[t], v[t], y[t]);
        assert_eq!(hand.phi, lib.phi, "t = {t}");
    }
    for (a, b) in lib.est.parameters().iter().zip(&hand.rls.theta) {
        assert!((a - b).abs() < 1e-6, "{a} vs {b}");
    }
}

fn miso(c: &mut Criterion) {
    let mut group = c.benchmark_group("miso");
    let (u, v, y) = miso_data();
    check_hand_miso(&u, &v, &y);
    let mut lib = LibMiso::new();
    let mut k = 0;
    group.bench_function(BenchmarkId::new("selftune_miso", 12), |b| {
        b.iter(|| {
            k = (k + 1) % SAMPLES;
            black_box(lib.sample(black_box(u[k]), black_box(v[k]), black_box(y[k])))
        })
    });
    let mut siso = LibSiso::new();
    let mut k = 0;
    group.bench_function(BenchmarkId::new("selftune_siso", 12), |b| {
        b.iter(|| {
            k = (k + 1) % SAMPLES;
            black_box(siso.sample(black_box(u[k]), black_box(y[k])))
        })
    });
    let mut hand = hand_miso();
    let mut k = 0;
    group.bench_function(BenchmarkId::new("hand_written", 12), |b| {
        b.iter(|| {
            k = (k + 1) % SAMPLES;
            black_box(hand.step(black_box(u[k]), black_box(v[k]), black_box(y[k])))
        })
    });
    group.finish();
}

/// `MISO_BENCH_PAIRED=rounds`: the three MISO workloads interleaved round
/// by round in a rotating order (each round 2¹⁶ samples of each, timed with
/// a wall clock); prints the median time per sample and the medians of the
/// per-round ratios, so that a change of load hits all three alike. Round 0
/// is discarded (warm-up). Each sample is one `#[inline(never)]` function,
/// so `MISO_BENCH_PAIRED=1 valgrind --tool=callgrind <bench binary>` then
/// `callgrind_annotate` gives load-independent instruction counts
/// (2 × 2¹⁶ calls of each).
fn miso_paired(rounds: usize) {
    const STEPS: usize = 1 << 16;
    let (u, v, y) = miso_data();
    check_hand_miso(&u, &v, &y);
    let (mut lib, mut siso, mut hand) = (LibMiso::new(), LibSiso::new(), hand_miso());
    let mut t: [Vec<f64>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    for r in 0..=rounds {
        for i in 0..3 {
            let w = (r + i) % 3;
            let start = std::time::Instant::now();
            let mut acc = 0.0;
            for s in 0..STEPS {
                let k = s % SAMPLES;
                acc += match w {
                    0 => lib.sample(black_box(u[k]), black_box(v[k]), black_box(y[k])),
                    1 => siso.sample(black_box(u[k]), black_box(y[k])),
                    _ => hand.step(black_box(u[k]), black_box(v[k]), black_box(y[k])),
                };
            }
            black_box(acc);
            let ns = start.elapsed().as_secs_f64() * 1e9 / STEPS as f64;
            if r > 0 {
                t[w].push(ns);
            }
        }
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let ratio = |a: usize, b: usize| median(t[a].iter().zip(&t[b]).map(|(x, y)| x / y).collect());
    println!("rounds: {rounds} (2^16 samples of each per round)");
    for (w, name) in [
        "miso/selftune_miso/12",
        "miso/selftune_siso/12",
        "miso/hand_written/12",
    ]
    .iter()
    .enumerate()
    {
        println!("{name}: median {:.1} ns/sample", median(t[w].clone()));
    }
    println!(
        "median per-round ratio miso / siso: {:.3} (target <= 1.3)",
        ratio(0, 1)
    );
    println!(
        "median per-round ratio miso / hand: {:.3} (target <= 1.5)",
        ratio(0, 2)
    );
}

criterion_group!(benches, rls_update, variants, armax, miso);

fn main() {
    if let Ok(rounds) = std::env::var("MISO_BENCH_PAIRED") {
        miso_paired(rounds.parse().expect("MISO_BENCH_PAIRED=<rounds>"));
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
