//! The factor form of [`WindowRls`](super::WindowRls): the upper-triangular
//! Cholesky/QR factor `R` of the information matrix (`RᵀR = M`), updated by
//! Givens rotations (LINPACK `dchud`) and downdated by Saunders' orthogonal
//! downdate (LINPACK `dchdd`), with a warm-started inverse-iteration
//! condition estimate. Also the triangular helpers the covariance form
//! shares.

use alloc::vec;
use alloc::vec::Vec;
use selftune_core::Scalar;

use super::triangular::{back_substitute, distance2, givens_update, saunders_downdate};
use super::{FitState, Ring, Slide, WindowConfig};
use crate::kernel::{dot, from_f64};

/// The state of the factor form.
#[derive(Debug, Clone)]
pub(super) struct FactorForm<T> {
    /// `R` (upper triangular, column-major: `R_ij` at `j·n + i`).
    pub(super) r: Vec<T>,
    /// `z` with `θ̂ = R⁻¹ z`.
    z: Vec<T>,
    /// The unit probe vector of the inverse iteration (the estimated
    /// direction of least excitation).
    probe: Vec<T>,
    /// `1/R_kk` of the current factor.
    inv_diag: Vec<T>,
    /// Scratch: rotation cosines.
    c: Vec<T>,
    /// Scratch: rotation sines (and the downdate's triangular solve).
    s: Vec<T>,
    /// Scratch: the regressor leaving the window, then the solution.
    old: Vec<T>,
}

impl<T: Scalar> FactorForm<T> {
    pub(super) fn new(n: usize) -> Self {
        Self {
            r: vec![T::zero(); n * n],
            z: vec![T::zero(); n],
            probe: vec![T::zero(); n],
            inv_diag: vec![T::zero(); n],
            c: vec![T::zero(); n],
            s: vec![T::zero(); n],
            old: vec![T::zero(); n],
        }
    }

    /// Restores the prior's factor (an empty window); returns the condition
    /// estimate (infinite without a prior).
    pub(super) fn reset(&mut self, config: &WindowConfig<T>) -> T {
        self.r.copy_from_slice(&config.r0);
        self.z.copy_from_slice(&config.z0);
        reset_probe(&mut self.probe);
        if config.has_prior {
            self.condition()
        } else {
            T::infinity()
        }
    }

    /// Rebuilds `R`, `z` from the prior and the stored window.
    #[inline(never)]
    fn refactor(&mut self, config: &WindowConfig<T>, ring: &Ring<T>) {
        let n = self.z.len();
        self.r.copy_from_slice(&config.r0);
        self.z.copy_from_slice(&config.z0);
        for i in 0..ring.len {
            let (phi, y) = ring.sample(i);
            givens_update(
                n,
                &mut self.r,
                &mut self.z,
                phi,
                y,
                &mut self.c,
                &mut self.s,
            );
        }
    }

    /// Rebuilds the factor from the stored window and writes its fit into
    /// `theta` (the caller counts the re-factorization). `false`, with
    /// `theta` unchanged, if the factor is singular.
    pub(super) fn refit(
        &mut self,
        config: &WindowConfig<T>,
        ring: &Ring<T>,
        theta: &mut [T],
    ) -> bool {
        let n = theta.len();
        self.refactor(config, ring);
        if !self.condition().is_finite() {
            return false;
        }
        self.old.copy_from_slice(&self.z);
        back_substitute(n, &self.r, &self.inv_diag, &mut self.old);
        theta.copy_from_slice(&self.old);
        true
    }

    /// One step: adds `(φ, y)`, removes the sample leaving the window, and
    /// writes the fit into `theta` unless the window is too ill-conditioned.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn step(
        &mut self,
        config: &WindowConfig<T>,
        ring: &mut Ring<T>,
        theta: &mut [T],
        phi: &[T],
        y: T,
        fit: FitState,
    ) -> Slide<T> {
        let n = theta.len();
        let full = ring.is_full();
        let y_old = ring.oldest().1;
        if full {
            self.old.copy_from_slice(ring.oldest().0);
        }
        ring.push(phi, y);
        givens_update(
            n,
            &mut self.r,
            &mut self.z,
            phi,
            y,
            &mut self.c,
            &mut self.s,
        );
        ring.since_refactor += 1;
        let mut refactored = false;
        if full
            && !saunders_downdate(
                n,
                &mut self.r,
                &mut self.z,
                &self.old,
                y_old,
                &mut self.c,
                &mut self.s,
            )
        {
            self.refactor(config, ring);
            refactored = true;
        }
        if !refactored && ring.since_refactor >= config.refactor_every {
            self.refactor(config, ring);
            refactored = true;
        }
        let mut cond = self.condition();
        if cond <= config.threshold && fit == FitState::Held && !refactored {
            // leaving a held stretch: the factor was downdated while nearly
            // singular, rebuild it before trusting it
            self.refactor(config, ring);
            refactored = true;
            cond = self.condition();
        }
        if refactored {
            ring.since_refactor = 0;
            ring.refactorizations += 1;
        }
        let fit = cond <= config.threshold;
        let mut step_norm2 = T::zero();
        if fit {
            // θ̂ = R⁻¹ z by back substitution (`inv_diag` is fresh: the
            // condition estimate just ran on this factor)
            self.old.copy_from_slice(&self.z);
            back_substitute(n, &self.r, &self.inv_diag, &mut self.old);
            step_norm2 = distance2(theta, &self.old);
            theta.copy_from_slice(&self.old);
        }
        Slide {
            condition: cond,
            refactored,
            fit,
            step_norm2,
        }
    }

    /// The condition estimate `ĉ = n·tr(M)·μ`: one warm-started step of
    /// inverse iteration on `M = RᵀR` (two triangular solves, `O(n²)`).
    /// Also refreshes `inv_diag`.
    fn condition(&mut self) -> T {
        let n = self.z.len();
        let tr_m = self.r.iter().fold(T::zero(), |a, &v| a + v * v);
        for k in 0..n {
            let d = self.r[k * n + k];
            if d == T::zero() {
                return T::infinity();
            }
            self.inv_diag[k] = T::one() / d;
        }
        // Rᵀ u = v (forward), then R x = u (backward), in `s`
        let x = &mut self.s;
        for j in 0..n {
            let col = &self.r[j * n..(j + 1) * n];
            let v = self.probe[j] - dot(&col[..j], &x[..j]);
            x[j] = v * self.inv_diag[j];
        }
        back_substitute(n, &self.r, &self.inv_diag, x);
        let norm2 = x.iter().fold(T::zero(), |a, &v| a + v * v);
        let mu = norm2.sqrt();
        if !(mu.is_finite() && mu > T::zero()) {
            reset_probe(&mut self.probe);
            return T::infinity();
        }
        let inv = T::one() / mu;
        for (p, &v) in self.probe.iter_mut().zip(x.iter()) {
            *p = v * inv;
        }
        let c = from_f64::<T>(n as f64) * tr_m * mu;
        if c.is_finite() {
            c
        } else {
            T::infinity()
        }
    }
}

/// The probe's starting direction, `(1, …, 1)/√n`.
fn reset_probe<T: Scalar>(probe: &mut [T]) {
    let v = T::one() / from_f64::<T>(probe.len() as f64).sqrt();
    probe.fill(v);
}
