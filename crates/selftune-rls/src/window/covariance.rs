//! The covariance form of [`WindowRls`](super::WindowRls) (the default):
//! `P = M⁻¹` and `θ̂` kept directly, the new sample added by the RLS update at
//! λ = 1 and the leaving one removed by the same update at weight −1 (one
//! fused kernel, [`kernel::window_slide`]), with re-factorization from the
//! stored window on a schedule, when a downdate is refused and around held
//! stretches. While held, `M` itself is kept (rank-one add and subtract) and
//! tested by a Cholesky factorization every sample.

use alloc::vec;
use alloc::vec::Vec;
use faer::Mat;
use selftune_core::Scalar;

use super::triangular::{
    back_substitute, distance2, inverse_gram, inverse_gram_in_place, invert_upper,
};
use super::{Ring, Slide, WindowConfig};
use crate::kernel::{self, copy_short, dot};

/// The state of the covariance form.
#[derive(Debug, Clone)]
pub(super) struct CovarianceForm<T> {
    /// `P = M⁻¹` of the window (valid while not `held`).
    p: Mat<T>,
    /// `M` (column-major, both triangles): maintained while `held`, rebuilt
    /// by every re-factorization.
    m: Vec<T>,
    /// Scratch: the Cholesky factor `R` of `M` (`RᵀR = M`, upper, column-major).
    chol: Vec<T>,
    /// Scratch: `R⁻¹`, then `R⁻¹R⁻ᵀ`.
    inv: Vec<T>,
    /// Scratch: `Φᵀ Y + P₀⁻¹θ₀`, then the solution of a re-factorization.
    b: Vec<T>,
    /// Scratch: `θ̂` before the step (restored if the step is held).
    prev: Vec<T>,
    /// Scratch: `1/diag(R)` of `chol`.
    inv_diag: Vec<T>,
    /// Scratch for the kernels.
    g: Vec<T>,
    h: Vec<T>,
    /// `tr(M)`: the prior's trace plus `Σ ‖φ‖²` over the window, kept as a
    /// running sum between re-factorizations.
    trace_m: T,
    /// Whether the window is held: `P` is not kept, `M` is.
    held: bool,
}

impl<T: Scalar> CovarianceForm<T> {
    pub(super) fn new(n: usize) -> Self {
        Self {
            p: Mat::from_fn(n, n, |_, _| T::zero()),
            m: vec![T::zero(); n * n],
            chol: vec![T::zero(); n * n],
            inv: vec![T::zero(); n * n],
            b: vec![T::zero(); n],
            prev: vec![T::zero(); n],
            inv_diag: vec![T::zero(); n],
            g: vec![T::zero(); n],
            h: vec![T::zero(); n],
            trace_m: T::zero(),
            held: true,
        }
    }

    /// Restores the prior (an empty window); returns the condition estimate
    /// (infinite without a prior). `theta` is set to `θ₀` by the caller.
    pub(super) fn reset(&mut self, config: &WindowConfig<T>, ring: &Ring<T>) -> T {
        self.refactor(config, ring)
    }

    /// Rebuilds `M = P₀⁻¹ + ΦᵀΦ` and `b = P₀⁻¹θ₀ + ΦᵀY` from the stored
    /// window (`O(L n²)`, no allocation), factors `M = RᵀR` and, if that
    /// succeeds, forms `P = R⁻¹R⁻ᵀ` and the fit `R⁻¹R⁻ᵀb` (by two triangular
    /// solves, in `b`). Returns `ĉ = tr(M)·tr(P)`, infinite when `M` is not
    /// positive definite in floating point; `held` is set when `ĉ` is above
    /// the threshold (then `M` is the state).
    #[inline(never)]
    fn refactor(&mut self, config: &WindowConfig<T>, ring: &Ring<T>) -> T {
        let n = self.b.len();
        let m = &mut self.m;
        m.fill(T::zero());
        for (i, (&pi, &ti)) in config.prior_inv.iter().zip(&config.theta0).enumerate() {
            m[i * n + i] = pi;
            self.b[i] = pi * ti;
        }
        // the window is a set: the slots in storage order
        for (row, &y) in ring.phis.chunks_exact(n).zip(&ring.ys).take(ring.len) {
            kernel::gram_slide(m, &mut self.b, row, y, row, T::zero());
        }
        self.trace_m = diagonal_sum(n, m);
        let c = self.cholesky_condition();
        if c <= config.threshold {
            // θ = R⁻¹R⁻ᵀ b
            let r = &self.chol;
            for j in 0..n {
                let col = &r[j * n..(j + 1) * n];
                self.b[j] = (self.b[j] - dot(&col[..j], &self.b[..j])) * self.inv_diag[j];
            }
            back_substitute(n, r, &self.inv_diag, &mut self.b);
            inverse_gram(n, r, &mut self.inv);
            for j in 0..n {
                self.p
                    .col_as_slice_mut(j)
                    .copy_from_slice(&self.inv[j * n..(j + 1) * n]);
            }
            self.held = false;
        } else {
            self.held = true;
        }
        c
    }

    /// `ĉ = tr(M)·tr(M⁻¹)` of the kept `M` by its Cholesky factor (in
    /// `chol`; `1/diag(R)` in `inv_diag`): `tr(M⁻¹) = ‖R⁻¹‖_F²`. Infinite when the
    /// factorization fails (`M` not positive definite in floating point).
    /// `O(n³/3)`.
    fn cholesky_condition(&mut self) -> T {
        let n = self.b.len();
        let Some(tr_inv) = cholesky_trace_inverse(n, &self.m, &mut self.chol, &mut self.inv) else {
            return T::infinity();
        };
        for (d, k) in self.inv_diag.iter_mut().zip(0..n) {
            *d = T::one() / self.chol[k * n + k];
        }
        let c = self.trace_m * tr_inv;
        if c.is_finite() {
            c
        } else {
            T::infinity()
        }
    }

    /// One step: adds `(φ, y)` (`ε = y − φᵀθ̂`), removes the sample leaving
    /// the window, and writes the fit into `theta` unless the window is too
    /// ill-conditioned (then `theta` is unchanged).
    pub(super) fn step(
        &mut self,
        config: &WindowConfig<T>,
        ring: &mut Ring<T>,
        theta: &mut [T],
        phi: &[T],
        y: T,
        eps: T,
    ) -> Slide<T> {
        let full = ring.is_full();
        ring.since_refactor += 1;
        let scheduled = ring.since_refactor >= config.refactor_every;
        if self.held {
            return self.held_step(config, ring, theta, phi, y);
        }
        copy_short(&mut self.prev, theta);
        let (old, y_old) = ring.oldest();
        let trace_p = if full {
            kernel::window_slide(
                &mut self.p,
                theta,
                phi,
                eps,
                old,
                y_old,
                config.min_pivot,
                &mut self.g,
                &mut self.h,
            )
        } else {
            kernel::plain_step(
                &mut self.p,
                theta,
                phi,
                eps,
                T::one(),
                &mut self.g,
                &mut self.h,
                None,
            )
            .map(|(_, tr)| tr)
        };
        let leaving = if full { dot(old, old) } else { T::zero() };
        ring.push(phi, y);
        let condition = match trace_p {
            Some(tr) if !scheduled => {
                self.trace_m = self.trace_m + dot(phi, phi) - leaving;
                tr * self.trace_m
            }
            // a refused downdate, or the schedule
            _ => T::nan(),
        };
        if condition <= config.threshold {
            return Slide {
                condition,
                refactored: false,
                fit: true,
                step_norm2: distance2(theta, &self.prev),
            };
        }
        // refused, scheduled, or the recursion's estimate is above the
        // threshold: the fresh fit of the window decides
        let condition = self.refactor_counted(config, ring);
        let fit = !self.held;
        let mut step_norm2 = T::zero();
        if fit {
            copy_short(theta, &self.b);
            step_norm2 = distance2(theta, &self.prev);
        } else {
            copy_short(theta, &self.prev);
        }
        Slide {
            condition,
            refactored: true,
            fit,
            step_norm2,
        }
    }

    /// A step while held: `M` is updated by `φφᵀ − φ_oφ_oᵀ` and tested by its
    /// Cholesky factor; a passing test is confirmed by a re-factorization.
    fn held_step(
        &mut self,
        config: &WindowConfig<T>,
        ring: &mut Ring<T>,
        theta: &mut [T],
        phi: &[T],
        y: T,
    ) -> Slide<T> {
        let n = theta.len();
        // the window is full before this sample enters it: the oldest leaves
        let w = if ring.is_full() { T::one() } else { T::zero() };
        // a re-factorization is due this sample (counted by the caller)
        let scheduled = ring.since_refactor >= config.refactor_every;
        kernel::gram_slide(&mut self.m, &mut [], phi, y, ring.oldest().0, w);
        ring.push(phi, y);
        let test = if scheduled {
            T::nan()
        } else {
            self.trace_m = diagonal_sum(n, &self.m);
            self.cholesky_condition()
        };
        if test > config.threshold {
            return Slide {
                condition: test,
                refactored: false,
                fit: false,
                step_norm2: T::zero(),
            };
        }
        // the kept M passes (or the schedule is due): confirm on the window
        let condition = self.refactor_counted(config, ring);
        let fit = !self.held;
        let mut step_norm2 = T::zero();
        if fit {
            step_norm2 = distance2(theta, &self.b);
            copy_short(theta, &self.b);
        }
        Slide {
            condition,
            refactored: true,
            fit,
            step_norm2,
        }
    }

    /// [`refactor`](Self::refactor), counted and restarting the schedule.
    pub(super) fn refactor_counted(&mut self, config: &WindowConfig<T>, ring: &mut Ring<T>) -> T {
        ring.since_refactor = 0;
        ring.refactorizations += 1;
        self.refactor(config, ring)
    }

    /// Whether `P` and the last re-factorization's fit are valid (not held).
    pub(super) fn is_fitted(&self) -> bool {
        !self.held
    }

    /// `M⁻¹` of the current window into `out` (row-major): `P`, or while held
    /// the inverse of the kept `M` by its Cholesky factor (`false` if that
    /// fails).
    pub(super) fn covariance(&self, out: &mut [T]) -> bool {
        if !self.held {
            kernel::copy_row_major(&self.p, out);
            return true;
        }
        let n = self.b.len();
        if !cholesky_upper(n, &self.m, out) {
            return false;
        }
        inverse_gram_in_place(n, out);
        true
    }
}

/// `Σ m_ii` of the column-major `n × n` matrix `m`.
fn diagonal_sum<T: Scalar>(n: usize, m: &[T]) -> T {
    (0..n).fold(T::zero(), |s, i| s + m[i * n + i])
}

/// The Cholesky factor `R` (`RᵀR = M`, upper triangular, column-major, zeros
/// below the diagonal) of the symmetric column-major `m` (its upper triangle
/// is read); `false` when `M` is not positive definite in floating point (a
/// pivot not positive or not finite).
fn cholesky_upper<T: Scalar>(n: usize, m: &[T], r: &mut [T]) -> bool {
    kernel::dispatch!(n, cholesky_fixed, cholesky_dyn, (n, m, r))
}

#[inline(always)]
fn cholesky_fixed<T: Scalar, const N: usize>(_n: usize, m: &[T], r: &mut [T]) -> bool {
    cholesky_dyn(N, m, r)
}

#[inline(always)]
fn cholesky_dyn<T: Scalar>(n: usize, m: &[T], r: &mut [T]) -> bool {
    let (m, r) = (&m[..n * n], &mut r[..n * n]);
    r.fill(T::zero());
    for j in 0..n {
        // column j of R: R_ij = (M_ij − Σ_{k<i} R_ki R_kj)/R_ii for i < j
        for i in 0..j {
            let s = m[j * n + i] - dot(&r[i * n..i * n + i], &r[j * n..j * n + i]);
            r[j * n + i] = s / r[i * n + i];
        }
        let col = &r[j * n..j * n + j];
        let d = m[j * n + j] - dot(col, col);
        if !(d > T::zero() && d.is_finite()) {
            return false;
        }
        r[j * n + j] = d.sqrt();
    }
    true
}

/// The Cholesky factor `R` of `m` into `r` ([`cholesky_upper`]) and
/// `tr(M⁻¹) = ‖R⁻¹‖_F²` (`R⁻¹` into `inv`), or `None` when `M` is not
/// positive definite in floating point.
fn cholesky_trace_inverse<T: Scalar>(n: usize, m: &[T], r: &mut [T], inv: &mut [T]) -> Option<T> {
    if !cholesky_upper(n, m, r) {
        return None;
    }
    invert_upper(n, r, inv);
    Some(inv.iter().fold(T::zero(), |a, &v| a + v * v))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `cholesky_upper` against the definition `RᵀR = M`, and its refusal of
    /// a singular matrix.
    #[test]
    fn cholesky_factors_and_refuses_a_singular_matrix() {
        let n = 3;
        let m = [4.0, 2.0, -2.0, 2.0, 5.0, 1.0, -2.0, 1.0, 6.0];
        let mut r = [0.0; 9];
        assert!(cholesky_upper(n, &m, &mut r));
        for i in 0..n {
            for j in 0..n {
                let v: f64 = (0..n).map(|k| r[i * n + k] * r[j * n + k]).sum();
                assert!((v - m[j * n + i]).abs() < 1e-14, "({i},{j})");
            }
        }
        // tr(M⁻¹) of this M by hand (cofactors 29, 20, 16; det = 64)
        let mut inv = [0.0; 9];
        let tr = cholesky_trace_inverse(n, &m, &mut r, &mut inv).unwrap();
        assert!((tr - (29.0 + 20.0 + 16.0) / 64.0).abs() < 1e-14, "{tr}");
        // rank one
        let s = [1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 3.0, 6.0, 9.0];
        assert!(!cholesky_upper(n, &s, &mut r));
        assert!(cholesky_trace_inverse(n, &s, &mut r, &mut inv).is_none());
    }
}
