//! The `T`-filter with `T = Ĉ`: GPC's free response from the CARIMA model
//! `Ā y = q^{−d} B̂ Δu + Ĉ e` (Clarke, Mohtadi & Tuffs 1987, part II;
//! Camacho & Bordons §4.3).
//!
//! The output and the moves are filtered by `1/Ĉ`, `y_f = y/Ĉ`,
//! `Δu_f = Δu/Ĉ`, so the filtered model `Ā y_f = q^{−d} B̂ Δu_f + e` has a
//! white equation error. The free response (every future move zero) is that
//! model run forward from the filtered past — future `Δu_f` continue by the
//! filter's own recursion with zero input, `Δu_f(t+k) = −Σ ĉᵢ Δu_f(t+k−i)` —
//! and mapped back, `f_{t+j} = Ĉ ŷ_f(t+j)` (the known `y_f` where `j ≤ i`).
//! This is the textbook predictor `F_j y_f(t) + Γ_j Δu_f(t−1)` with
//! `Ĉ = E_j Ā + q^{−j} F_j`, `E_j B′ = G′_j Ĉ + q^{−j} Γ_j`, without solving
//! the two Diophantine equations every sample. The forced response (the
//! impulse response of `q^{−d} B̂ / Ā`) does not depend on `Ĉ`.
//!
//! The filter states are the design's: [`update`](TFilter::update) advances
//! them by one sample from `y_t` and `Δu_{t−1}` (the regulator calls the
//! design once per sample). They start at rest at the first values seen
//! (`y_f = y/Ĉ(1)`), so a plant at rest has a flat free response. A `Ĉ` with
//! a root on or outside the circle of radius [`T_FILTER_RADIUS`] (or not
//! finite) is not used: the last one inside is (`T = 1` before any). The
//! regulator already replaces a `Ĉ` that is not Schur stable; the margin
//! matters because `1/Ĉ` with a root near the unit circle is nearly an
//! integrator: the filter states then drift with every change of `Ĉ`, and the
//! loop with them. (An incremental model fitted to a plant with stationary
//! noise `C e` sees `C (1 − q⁻¹) e`, so its `Ĉ` heads for such a root.)

use alloc::vec;
use alloc::vec::Vec;
use selftune_core::Scalar;
use selftune_kernels::schur_cohn::is_schur_stable_in;

/// The radius `Ĉ`'s roots must be inside for the `T`-filter to use it.
pub const T_FILTER_RADIUS: f64 = 0.9;

/// The filter states and buffers of the `T`-filtered free response.
#[derive(Debug, Clone, Default)]
pub(super) struct TFilter<T> {
    /// `ĉ₁ … ĉ_nc` in use (the last stable one; zeros: `T = 1`).
    c: Vec<T>,
    /// `[1, ĉ₁ …]` and the scratch of the stability test.
    poly: Vec<T>,
    scratch: Vec<T>,
    /// `y_f(t), y_f(t−1), …`, newest first (`max(na, nc + 1)` values).
    yf: Vec<T>,
    /// `Δu_f(t−1), Δu_f(t−2), …`, newest first (`max(past, nc + 1)` values).
    uf: Vec<T>,
    /// `y_f` chronologically: the past, then the predictions.
    yb: Vec<T>,
    /// `Δu_f` chronologically: the past, then the zero-input continuation.
    ub: Vec<T>,
    /// Whether the states hold a past (else the next update starts at rest).
    started: bool,
    /// [`T_FILTER_RADIUS`] in `T`.
    radius: T,
}

impl<T: Scalar> TFilter<T> {
    /// Buffers for `Ā` of degree `na`, `past = nk + nb − 2` past moves in
    /// the model's recursion, `nc` noise coefficients and horizon `n2`.
    pub(super) fn new(na: usize, past: usize, nc: usize, n2: usize) -> Self {
        let ly = na.max(nc + 1);
        let lu = past.max(nc + 1);
        Self {
            c: vec![T::zero(); nc],
            poly: vec![T::zero(); nc + 1],
            scratch: vec![T::zero(); nc + 1],
            yf: vec![T::zero(); ly],
            uf: vec![T::zero(); lu],
            yb: vec![T::zero(); ly + n2],
            ub: vec![T::zero(); lu + n2],
            started: false,
            radius: T::from(T_FILTER_RADIUS).unwrap_or_else(T::one),
        }
    }

    /// Forgets the past and `Ĉ` (back to `T = 1` until a stable one comes).
    pub(super) fn reset(&mut self) {
        self.c.fill(T::zero());
        self.started = false;
    }

    /// Takes `Ĉ` if its roots are inside [`T_FILTER_RADIUS`], and advances the filters by one
    /// sample: `y_f(t) = y_t − Σ ĉᵢ y_f(t−i)`, `Δu_f(t−1) = Δu_{t−1} − Σ ĉᵢ
    /// Δu_f(t−1−i)`, from `outputs = [y_t, y_{t−1}, …]` and `inputs =
    /// [Δu_{t−1}, …]` (both non-empty). The first time (or after a reset) the
    /// past is taken as at rest at each given value, `y_f(t−i) = y_{t−i} /
    /// Ĉ(1)` (the oldest value repeated). `false` (and a restart next time)
    /// if a filtered value is not finite.
    pub(super) fn update(&mut self, c: &[T], outputs: &[T], inputs: &[T]) -> bool {
        self.poly[0] = T::one();
        self.poly[1..].copy_from_slice(c);
        if c.iter().all(|v| v.is_finite())
            && is_schur_stable_in(&self.poly, self.radius, &mut self.scratch)
        {
            self.c.copy_from_slice(c);
        }
        if !self.started {
            // Ĉ(1) > 0 for a stable Ĉ
            let c1 = self.c.iter().fold(T::one(), |s, &v| s + v);
            let at = |s: &[T], i: usize| s[i.min(s.len() - 1)] / c1;
            for (i, v) in self.yf.iter_mut().enumerate() {
                *v = at(outputs, i + 1);
            }
            for (i, v) in self.uf.iter_mut().enumerate() {
                *v = at(inputs, i + 1);
            }
        }
        let (y_t, du_prev) = (outputs[0], inputs[0]);
        let c = &self.c;
        let yf = c.iter().zip(&self.yf).fold(y_t, |s, (&ci, &v)| s - ci * v);
        let uf = c
            .iter()
            .zip(&self.uf)
            .fold(du_prev, |s, (&ci, &v)| s - ci * v);
        if !(yf.is_finite() && uf.is_finite()) {
            self.started = false;
            return false;
        }
        self.yf.rotate_right(1);
        self.yf[0] = yf;
        self.uf.rotate_right(1);
        self.uf[0] = uf;
        self.started = true;
        true
    }

    /// The free response `f[1..=n2]` of `Ā`, `B̂` (delay `nk`) from the
    /// filtered past; `f[0]` is not written.
    pub(super) fn free_response(&mut self, a: &[T], b: &[T], nk: usize, f: &mut [T]) {
        let (ly, lu) = (self.yf.len(), self.uf.len());
        let n2 = self.yb.len() - ly;
        for (i, &v) in self.yf.iter().enumerate() {
            self.yb[ly - 1 - i] = v;
        }
        for (i, &v) in self.uf.iter().enumerate() {
            self.ub[lu - 1 - i] = v;
        }
        // Δu_f(t + k) with every future move zero
        for k in 0..n2 {
            let p = lu + k;
            self.ub[p] = self
                .c
                .iter()
                .enumerate()
                .fold(T::zero(), |s, (i, &ci)| s - ci * self.ub[p - 1 - i]);
        }
        for (j, fj) in f.iter_mut().enumerate().take(n2 + 1).skip(1) {
            let p = ly - 1 + j;
            let mut v = T::zero();
            for (i, &ai) in a.iter().enumerate() {
                v = v - ai * self.yb[p - 1 - i];
            }
            // Δu_f(t + j − nk − m) sits at ub[lu + j − nk − m] (≥ lu − past ≥ 0)
            for (m, &bm) in b.iter().enumerate() {
                v = v + bm * self.ub[lu + j - nk - m];
            }
            self.yb[p] = v;
            *fj = self
                .c
                .iter()
                .enumerate()
                .fold(v, |s, (i, &ci)| s + ci * self.yb[p - 1 - i]);
        }
    }
}
