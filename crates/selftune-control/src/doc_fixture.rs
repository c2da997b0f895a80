//! The fixture of this crate's examples (hidden from the docs; not part of
//! the API).
//!
//! An example brings it in with one hidden line,
//! `# use selftune_control::doc_fixture::*;`: the [`KnownModel`] estimator
//! (a known, fixed θ, which keeps the examples' numbers exact) and the
//! [`Estimator`] trait its accessors need.

pub use crate::KnownModel;
pub use selftune_core::Estimator;

use alloc::vec;
use alloc::vec::Vec;
use selftune_core::{EstimatorErrorKind, Forgetting};

/// Plain recursive least squares with exponential forgetting `λ` (the
/// textbook update, `P` full), for the examples and tests of
/// [`Forgetting`]: this crate does not depend on `selftune-rls`.
#[derive(Debug, Clone)]
pub struct ForgettingLs {
    theta: Vec<f64>,
    p: Vec<f64>,
    g: Vec<f64>,
    lambda: f64,
    p0: f64,
    updates: u64,
}

impl ForgettingLs {
    /// `n` parameters, `θ₀ = 0`, `P₀ = p0·I`, forgetting factor `lambda`.
    pub fn new(n: usize, lambda: f64, p0: f64) -> Self {
        let mut p = vec![0.0; n * n];
        (0..n).for_each(|i| p[i * n + i] = p0);
        Self {
            theta: vec![0.0; n],
            p,
            g: vec![0.0; n],
            lambda,
            p0,
            updates: 0,
        }
    }

    /// `trace P`.
    pub fn trace_p(&self) -> f64 {
        let n = self.theta.len();
        (0..n).map(|i| self.p[i * n + i]).sum()
    }

    /// Sets `θ̂` (a test's starting estimate).
    pub fn parameters_mut_for_tests(&mut self, theta: [f64; 2]) {
        self.theta.copy_from_slice(&theta);
    }

    /// The updates since construction or the last reset.
    pub fn updates(&self) -> u64 {
        self.updates
    }
}

impl Estimator for ForgettingLs {
    type Error = EstimatorErrorKind;
    fn update(&mut self, phi: &[f64], y: f64) -> Result<f64, Self::Error> {
        let n = self.theta.len();
        if phi.len() != n {
            return Err(EstimatorErrorKind::DimensionMismatch);
        }
        if !(y.is_finite() && phi.iter().all(|p| p.is_finite())) {
            return Err(EstimatorErrorKind::NonFiniteSample);
        }
        let e = y - self.predict(phi);
        for i in 0..n {
            self.g[i] = (0..n).map(|j| self.p[i * n + j] * phi[j]).sum();
        }
        let s = self.lambda + phi.iter().zip(&self.g).map(|(a, b)| a * b).sum::<f64>();
        for i in 0..n {
            self.theta[i] += self.g[i] / s * e;
            for j in 0..n {
                self.p[i * n + j] = (self.p[i * n + j] - self.g[i] * self.g[j] / s) / self.lambda;
            }
        }
        self.updates += 1;
        Ok(e)
    }
    fn parameters(&self) -> &[f64] {
        &self.theta
    }
    fn reset(&mut self) {
        *self = Self::new(self.theta.len(), self.lambda, self.p0);
    }
}

impl Forgetting for ForgettingLs {
    fn forgetting_factor(&self) -> f64 {
        self.lambda
    }
    fn set_forgetting_factor(&mut self, lambda: f64) -> Result<(), Self::Error> {
        if !(lambda > 0.0 && lambda <= 1.0) {
            return Err(EstimatorErrorKind::Other);
        }
        self.lambda = lambda;
        Ok(())
    }
}
