//! `Rls`'s deferred diagnostics (issue 25, the regulator's overhead): after
//! a step of the fused path the a-posteriori error, `trace P` and `‖Δθ̂‖`
//! are computed when `diagnostics()` is called. Checked bit for bit against
//! an RLS written out here that computes everything eagerly, every sample,
//! with the textbook's expressions in the library's order (sums from zero,
//! left to right; `P ← (P − (gᵢgⱼ)/s)/λ` element by element):
//! the diagnostics read every sample, every third sample, after a frozen
//! step, a skipped (`w = 0`) and a scaled (`0 < w < 1`) weighted update,
//! for a dispatched size (9), a small one (2) and one on the dynamic path (17).

use selftune_core::{Diagnostics, Estimator, EstimatorFlags, Freeze};
use selftune_rls::Rls;

const LAMBDA: f64 = 0.98;
const ALPHA: f64 = 100.0;

/// The eager reference: `θ̂`, `P` (row-major) and the last diagnostics.
struct Eager {
    theta: Vec<f64>,
    p: Vec<Vec<f64>>,
    samples: u64,
    a_priori: f64,
    a_posteriori: f64,
    trace: f64,
    step: f64,
    excitation: Option<f64>,
    flags: EstimatorFlags,
}

fn sum(xs: impl Iterator<Item = f64>) -> f64 {
    xs.fold(0.0, |s, x| s + x)
}

impl Eager {
    fn new(theta0: &[f64]) -> Self {
        let n = theta0.len();
        Self {
            theta: theta0.to_vec(),
            p: (0..n)
                .map(|i| (0..n).map(|j| if i == j { ALPHA } else { 0.0 }).collect())
                .collect(),
            samples: 0,
            a_priori: 0.0,
            a_posteriori: 0.0,
            trace: ALPHA * n as f64,
            step: 0.0,
            excitation: None,
            flags: EstimatorFlags::NONE,
        }
    }

    fn eps(&self, phi: &[f64], y: f64) -> f64 {
        y - sum(self.theta.iter().zip(phi).map(|(t, x)| t * x))
    }

    /// One adapting step on `(φ, y)`.
    fn update(&mut self, phi: &[f64], y: f64) {
        let n = phi.len();
        let eps = self.eps(phi, y);
        let g: Vec<f64> = (0..n)
            .map(|i| sum((0..n).map(|j| self.p[i][j] * phi[j])))
            .collect();
        let r = sum(phi.iter().zip(&g).map(|(x, gi)| x * gi));
        let inv_s = 1.0 / (LAMBDA + r);
        let inv_l = 1.0 / LAMBDA;
        let k: Vec<f64> = g.iter().map(|gi| gi * inv_s).collect();
        for i in 0..n {
            self.theta[i] += k[i] * eps;
            for j in 0..n {
                self.p[i][j] = (self.p[i][j] - (g[i] * g[j]) * inv_s) * inv_l;
            }
        }
        self.samples += 1;
        self.a_priori = eps;
        self.a_posteriori = y - sum(self.theta.iter().zip(phi).map(|(t, x)| t * x));
        self.trace = sum((0..n).map(|i| self.p[i][i]));
        self.step = sum(k.iter().map(|ki| (ki * eps) * (ki * eps))).sqrt();
        self.excitation = Some(r);
        self.flags = EstimatorFlags::NONE;
    }

    /// A step that changes nothing (frozen, or a weight of zero): the
    /// errors are `ε`, no step, `trace P` and the count kept.
    fn still(&mut self, phi: &[f64], y: f64, flags: EstimatorFlags) {
        let eps = self.eps(phi, y);
        self.a_priori = eps;
        self.a_posteriori = eps;
        self.step = 0.0;
        self.excitation = None;
        self.flags = flags;
    }

    fn check(&self, d: &Diagnostics<f64>, what: &str) {
        let bits = |v: f64| v.to_bits();
        assert_eq!(d.samples, self.samples, "{what}");
        assert_eq!(bits(d.a_priori_error), bits(self.a_priori), "{what}");
        assert_eq!(
            bits(d.a_posteriori_error),
            bits(self.a_posteriori),
            "{what}"
        );
        assert_eq!(d.trace_p.map(bits), Some(bits(self.trace)), "{what}");
        assert_eq!(bits(d.delta_theta_norm), bits(self.step), "{what}");
        assert_eq!(d.excitation.map(bits), self.excitation.map(bits), "{what}");
        assert_eq!(d.forgetting_factor, Some(LAMBDA), "{what}");
        assert_eq!(d.flags, self.flags, "{what}");
    }
}

/// Sample `t` of a deterministic, persistently exciting sequence.
fn sample(t: usize, n: usize) -> (Vec<f64>, f64) {
    let phi: Vec<f64> = (0..n)
        .map(|j| ((((t * 7 + j * 13) % 17) as f64) - 8.0) / 4.0 + 0.01 * j as f64)
        .collect();
    let y = sum(phi
        .iter()
        .enumerate()
        .map(|(j, x)| x * (0.5 - 0.1 * j as f64)))
        + 0.03 * (((t * 5) % 7) as f64 - 3.0);
    (phi, y)
}

fn run(n: usize, read_every: usize) {
    let theta0: Vec<f64> = (0..n).map(|j| 0.1 * j as f64 - 0.2).collect();
    let mut est = Rls::builder(n)
        .forgetting_factor(LAMBDA)
        .initial_parameters(&theta0)
        .initial_covariance_scalar(ALPHA)
        .build()
        .unwrap();
    let mut eager = Eager::new(&theta0);
    for t in 0..120 {
        let (phi, y) = sample(t, n);
        let what = format!("n = {n}, t = {t}, read every {read_every}");
        match t % 10 {
            // frozen: the errors of θ̂ as it is, trace P of the last step
            4 => {
                est.set_adaptation(false);
                est.update(&phi, y).unwrap();
                est.set_adaptation(true);
                eager.still(&phi, y, EstimatorFlags::FROZEN);
            }
            // a weight of zero: nothing moves, trace P of the last step
            7 => {
                est.update_weighted(&phi, y, 0.0).unwrap();
                eager.still(&phi, y, EstimatorFlags::NONE);
            }
            // a weight in (0, 1): the step on √w·φ, √w·y, errors unscaled
            9 => {
                let s = 0.25_f64.sqrt();
                let phi_w: Vec<f64> = phi.iter().map(|x| s * x).collect();
                est.update_weighted(&phi, y, 0.25).unwrap();
                eager.update(&phi_w, s * y);
                eager.a_priori /= s;
                eager.a_posteriori /= s;
            }
            _ => {
                est.update(&phi, y).unwrap();
                eager.update(&phi, y);
            }
        }
        let theta_bits: Vec<u64> = est.parameters().iter().map(|v| v.to_bits()).collect();
        let eager_bits: Vec<u64> = eager.theta.iter().map(|v| v.to_bits()).collect();
        assert_eq!(theta_bits, eager_bits, "{what}");
        if t % read_every == 0 {
            eager.check(&est.diagnostics(), &what);
        }
    }
    eager.check(&est.diagnostics(), "last");
    // reading twice changes nothing; a clone reads the same
    let twice = est.clone();
    eager.check(&twice.diagnostics(), "clone");
    // reset: the fresh diagnostics of the prior
    est.reset();
    let d = est.diagnostics();
    assert_eq!(
        (d.samples, d.trace_p),
        (0, Some(ALPHA * n as f64)),
        "reset, n = {n}"
    );
}

#[test]
fn deferred_diagnostics_equal_the_eager_ones_bit_for_bit() {
    for n in [2, 9, 17] {
        for read_every in [1, 3] {
            run(n, read_every);
        }
    }
}
