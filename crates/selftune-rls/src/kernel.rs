//! Tight loops over faer column slices for the per-step updates.
//!
//! faer's kernels carry a fixed overhead of tens of nanoseconds per call, which
//! dominates at the sizes of an adaptive loop (`n ≤ 32`). The per-step algebra
//! is therefore written here as plain loops over `Mat::col_as_slice`, which the
//! compiler vectorizes; factorizations and batch work use faer's kernels.
//!
//! Symmetry is kept *exactly*: every symmetric update evaluates element
//! `(i, j)` with the same floating-point expression as `(j, i)` (products are
//! commutative in IEEE arithmetic), so a symmetric `P` stays bit-for-bit
//! symmetric.
//!
//! The size dispatch and the short dot product are the shared kernels of
//! `selftune_kernels::unrolled`, which the control laws use too.

use faer::Mat;
use selftune_core::Scalar;

/// The size dispatch of the shared kernels: `$fixed::<T, N>` for `n` in
/// `1..=16`, `$dynamic` otherwise.
pub(crate) use selftune_kernels::unrolled::dispatch;

/// `out = P φ`, column by column (`P` is `n × n`, `n = phi.len() = out.len()`).
#[inline]
pub(crate) fn mat_vec<T: Scalar>(p: &Mat<T>, phi: &[T], out: &mut [T]) {
    dispatch!(phi.len(), mat_vec_fixed, mat_vec_dyn, (p, phi, out))
}

fn mat_vec_dyn<T: Scalar>(p: &Mat<T>, phi: &[T], out: &mut [T]) {
    out.fill(T::zero());
    for (j, &pj) in phi.iter().enumerate() {
        let col = p.col_as_slice(j);
        for (o, &c) in out.iter_mut().zip(col) {
            *o = *o + c * pj;
        }
    }
}

#[inline]
fn mat_vec_fixed<T: Scalar, const N: usize>(p: &Mat<T>, phi: &[T], out: &mut [T]) {
    if out.len() != N {
        return mat_vec_dyn(p, phi, out);
    }
    let Ok(phi_n) = <&[T; N]>::try_from(phi) else {
        return mat_vec_dyn(p, phi, out);
    };
    let mut acc = [T::zero(); N];
    for (j, &pj) in phi_n.iter().enumerate() {
        let Ok(col) = <&[T; N]>::try_from(p.col_as_slice(j)) else {
            return mat_vec_dyn(p, phi, out);
        };
        for (a, &c) in acc.iter_mut().zip(col) {
            *a = *a + c * pj;
        }
    }
    out.copy_from_slice(&acc);
}

/// `aᵀ b`, summed from zero (`0 + a₀b₀ + …`), the shared kernel's.
#[inline]
pub(crate) fn dot<T: Scalar>(a: &[T], b: &[T]) -> T {
    selftune_kernels::unrolled::dot_from(T::zero(), a, b)
}

/// `P ← (P − c·g gᵀ)·scale`, exactly symmetric for a symmetric `P`.
#[inline]
pub(crate) fn sym_rank1<T: Scalar>(p: &mut Mat<T>, g: &[T], c: T, scale: T) {
    dispatch!(g.len(), sym_rank1_fixed, sym_rank1_dyn, (p, g, c, scale))
}

fn sym_rank1_dyn<T: Scalar>(p: &mut Mat<T>, g: &[T], c: T, scale: T) {
    for (j, &gj) in g.iter().enumerate() {
        let col = p.col_as_slice_mut(j);
        for (pij, &gi) in col.iter_mut().zip(g) {
            *pij = (*pij - (gi * gj) * c) * scale;
        }
    }
}

#[inline]
fn sym_rank1_fixed<T: Scalar, const N: usize>(p: &mut Mat<T>, g: &[T], c: T, scale: T) {
    let Ok(g_n) = <&[T; N]>::try_from(g) else {
        return sym_rank1_dyn(p, g, c, scale);
    };
    if p.nrows() != N || p.ncols() != N {
        return sym_rank1_dyn(p, g, c, scale);
    }
    for (j, &gj) in g_n.iter().enumerate() {
        let Ok(col) = <&mut [T; N]>::try_from(p.col_as_slice_mut(j)) else {
            return;
        };
        for (pij, &gi) in col.iter_mut().zip(g_n) {
            *pij = (*pij - (gi * gj) * c) * scale;
        }
    }
}

/// What one RLS step reports for its diagnostics (assembled by the general
/// path; the fused path, [`plain_step`], leaves the last three to the
/// estimator's deferred diagnostics).
#[derive(Debug, Clone, Copy)]
pub(crate) struct PlainStep<T> {
    /// `r = φᵀ P φ` (before the update).
    pub(crate) r: T,
    /// `Σ (Δθᵢ)²`.
    pub(crate) step_norm2: T,
    /// `y − φᵀ θ̂` after the update.
    pub(crate) a_posteriori: T,
    /// `trace(P)` after the update.
    pub(crate) trace: T,
}

/// `true` when `r = φᵀPφ` may be used: `0 ≤ r < ∞` (NaN fails). The same
/// test as `r.is_finite() && !(r < 0)`, as two comparisons: generic
/// `is_finite` followed by `r < 0` compiled to a ~20-instruction integer
/// classification of the bits on x86-64.
#[inline(always)]
pub(crate) fn usable_excitation<T: Scalar>(r: T) -> bool {
    r >= T::zero() && r <= T::max_value()
}

/// One whole RLS step with exponential forgetting and the standard covariance
/// update, fused over arrays of a compile-time length for `n ≤ 16`:
/// `g = Pφ`, `r = φᵀg`, `K = g/(λ + r)` (into `k`), `θ ← θ + Kε`,
/// `P ← (P − g gᵀ/(λ + r))/λ`; returns `r` and `trace P` after the
/// update (summed in the update's pass). With `save = Some((x, out))`
/// it also copies `x` into `out` (the regressor a deferred a-posteriori
/// error needs, `φ` or RML's `ψ`: the copy costs a few stores here, where
/// the length is known at compile time).
///
/// Each quantity is evaluated with the same expressions in the same order as
/// the separate kernels ([`mat_vec`], [`dot`], [`sym_rank1`]), so the
/// results are the same bit for bit; fusing only removes the run-time
/// lengths and the per-call checks. Nothing else is computed: the
/// diagnostics the step used to compute every sample besides `trace P`
/// (`Σ (Δθᵢ)²`, the a-posteriori error) are left to the caller, which
/// computes them from `k`, `θ` and the saved regressor when they are asked
/// for. `g` is scratch (its
/// contents afterwards are unspecified). `None`, with `P`, `θ` and `k`
/// untouched, when `r` is negative or not finite.
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn plain_step<T: Scalar>(
    p: &mut Mat<T>,
    theta: &mut [T],
    phi: &[T],
    eps: T,
    lambda: T,
    g: &mut [T],
    k: &mut [T],
    save: Option<(&[T], &mut [T])>,
) -> Option<(T, T)> {
    dispatch!(
        phi.len(),
        plain_step_fixed,
        plain_step_dyn,
        (p, theta, phi, eps, lambda, g, k, save)
    )
}

#[allow(clippy::too_many_arguments)]
fn plain_step_dyn<T: Scalar>(
    p: &mut Mat<T>,
    theta: &mut [T],
    phi: &[T],
    eps: T,
    lambda: T,
    g: &mut [T],
    k: &mut [T],
    save: Option<(&[T], &mut [T])>,
) -> Option<(T, T)> {
    mat_vec_dyn(p, phi, g);
    let r = dot(phi, g);
    if !usable_excitation(r) {
        return None;
    }
    let inv_s = T::one() / (lambda + r);
    let inv_l = T::one() / lambda;
    for (ki, &gi) in k.iter_mut().zip(g.iter()) {
        *ki = gi * inv_s;
    }
    sym_rank1_dyn(p, g, inv_s, inv_l);
    for (t, &ki) in theta.iter_mut().zip(k.iter()) {
        *t = *t + ki * eps;
    }
    if let Some((x, out)) = save {
        out.copy_from_slice(x);
    }
    Some((r, trace(p)))
}

#[inline]
#[allow(clippy::too_many_arguments)]
fn plain_step_fixed<T: Scalar, const N: usize>(
    p: &mut Mat<T>,
    theta: &mut [T],
    phi: &[T],
    eps: T,
    lambda: T,
    g: &mut [T],
    k: &mut [T],
    save: Option<(&[T], &mut [T])>,
) -> Option<(T, T)> {
    let (Ok(phi_n), Ok(theta_n), Ok(k_n), true, true) = (
        <&[T; N]>::try_from(phi),
        <&mut [T; N]>::try_from(&mut *theta),
        <&mut [T; N]>::try_from(&mut *k),
        p.nrows() == N,
        p.ncols() == N,
    ) else {
        return plain_step_dyn(p, theta, phi, eps, lambda, g, k, save);
    };
    // g = P φ, column by column
    let mut gn = [T::zero(); N];
    for (j, &pj) in phi_n.iter().enumerate() {
        let Ok(col) = <&[T; N]>::try_from(p.col_as_slice(j)) else {
            return plain_step_dyn(p, theta, phi, eps, lambda, g, k, save);
        };
        for (a, &c) in gn.iter_mut().zip(col) {
            *a = *a + c * pj;
        }
    }
    let r = phi_n
        .iter()
        .zip(&gn)
        .fold(T::zero(), |s, (&x, &gi)| s + x * gi);
    if !usable_excitation(r) {
        return None;
    }
    let inv_s = T::one() / (lambda + r);
    let inv_l = T::one() / lambda;
    for ((ki, t), &gi) in k_n.iter_mut().zip(theta_n.iter_mut()).zip(&gn) {
        *ki = gi * inv_s;
        *t = *t + *ki * eps;
    }
    let mut tr = T::zero();
    for (j, &gj) in gn.iter().enumerate() {
        let Ok(col) = <&mut [T; N]>::try_from(p.col_as_slice_mut(j)) else {
            return None;
        };
        for (pij, &gi) in col.iter_mut().zip(&gn) {
            *pij = (*pij - (gi * gj) * inv_s) * inv_l;
        }
        tr = tr + col[j];
    }
    if let Some((x, out)) = save {
        match (<&[T; N]>::try_from(x), <&mut [T; N]>::try_from(&mut *out)) {
            (Ok(x), Ok(o)) => *o = *x,
            _ => out.copy_from_slice(x),
        }
    }
    Some((r, tr))
}

/// One step of a sliding window in covariance form: the information matrix
/// `M = P⁻¹` gains the row `φ` and loses the row `φ_o` (`M ← M + φφᵀ −
/// φ_oφ_oᵀ`), and `θ̂` follows exactly, fused over arrays of a compile-time
/// length for `n ≤ 16`:
///
/// ```text
/// g = Pφ, h = Pφ_o                 (one pass over P)
/// s = 1 + φᵀg,  h₊ = h − g·(φ_oᵀg)/s = P₊φ_o,   d = 1 − φ_oᵀh₊
/// θ̂ ← θ̂ + g·ε/s,                  then θ̂ ← θ̂ − h₊·(y_o − φ_oᵀθ̂)/d
/// P ← P − g gᵀ/s + h₊h₊ᵀ/d         (one pass, exactly symmetric)
/// ```
///
/// the RLS update at λ = 1 followed by the same kernel at weight −1
/// (`P₊ = P − g gᵀ/s` is the covariance after adding `φ`). `d` is
/// `det(M_new)/det(M₊)`, in `(0, 1]` in exact arithmetic. Returns `trace(P)`
/// after the step, or `None` with nothing but `g`, `h` written when `φᵀg` is
/// negative or not finite, or when the downdate pivot `d` is not above
/// `min_pivot` (the downdate is then refused).
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn window_slide<T: Scalar>(
    p: &mut Mat<T>,
    theta: &mut [T],
    phi: &[T],
    eps: T,
    old: &[T],
    y_old: T,
    min_pivot: T,
    g: &mut [T],
    h: &mut [T],
) -> Option<T> {
    dispatch!(
        phi.len(),
        window_slide_fixed,
        window_slide_dyn,
        (p, theta, phi, eps, old, y_old, min_pivot, g, h)
    )
}

#[allow(clippy::too_many_arguments)]
fn window_slide_dyn<T: Scalar>(
    p: &mut Mat<T>,
    theta: &mut [T],
    phi: &[T],
    eps: T,
    old: &[T],
    y_old: T,
    min_pivot: T,
    g: &mut [T],
    h: &mut [T],
) -> Option<T> {
    mat_vec_dyn(p, phi, g);
    mat_vec_dyn(p, old, h);
    slide_finish(p, theta, phi, eps, old, y_old, min_pivot, g, h)
}

/// The part of [`window_slide`] after the two products `g`, `h`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn slide_finish<T: Scalar>(
    p: &mut Mat<T>,
    theta: &mut [T],
    phi: &[T],
    eps: T,
    old: &[T],
    y_old: T,
    min_pivot: T,
    g: &[T],
    h: &mut [T],
) -> Option<T> {
    let r = dot(phi, g);
    if !r.is_finite() || r < T::zero() {
        return None;
    }
    let inv_s = T::one() / (T::one() + r);
    let f = dot(old, g) * inv_s;
    for (hi, &gi) in h.iter_mut().zip(g) {
        *hi = *hi - gi * f;
    }
    let d = T::one() - dot(old, h);
    // NaN fails too
    if d.partial_cmp(&min_pivot) != Some(core::cmp::Ordering::Greater) {
        return None;
    }
    let inv_d = T::one() / d;
    let ke = eps * inv_s;
    let mut fit = T::zero();
    for ((t, &gi), &x) in theta.iter_mut().zip(g).zip(old) {
        *t = *t + gi * ke;
        fit = fit + *t * x;
    }
    let kd = (y_old - fit) * inv_d;
    for (t, &hi) in theta.iter_mut().zip(h.iter()) {
        *t = *t - hi * kd;
    }
    let mut tr = T::zero();
    for (j, (&gj, &hj)) in g.iter().zip(h.iter()).enumerate() {
        let col = p.col_as_slice_mut(j);
        for ((pij, &gi), &hi) in col.iter_mut().zip(g).zip(h.iter()) {
            *pij = *pij - (gi * gj) * inv_s + (hi * hj) * inv_d;
        }
        tr = tr + col[j];
    }
    Some(tr)
}

#[inline]
#[allow(clippy::too_many_arguments)]
fn window_slide_fixed<T: Scalar, const N: usize>(
    p: &mut Mat<T>,
    theta: &mut [T],
    phi: &[T],
    eps: T,
    old: &[T],
    y_old: T,
    min_pivot: T,
    g: &mut [T],
    h: &mut [T],
) -> Option<T> {
    let (Ok(phi_n), Ok(old_n), Ok(theta_n), true, true) = (
        <&[T; N]>::try_from(phi),
        <&[T; N]>::try_from(old),
        <&mut [T; N]>::try_from(&mut *theta),
        p.nrows() == N,
        p.ncols() == N,
    ) else {
        return window_slide_dyn(p, theta, phi, eps, old, y_old, min_pivot, g, h);
    };
    // g = P φ, h = P φ_o, column by column in one pass
    let (mut gn, mut hn) = ([T::zero(); N], [T::zero(); N]);
    for j in 0..N {
        let Ok(col) = <&[T; N]>::try_from(p.col_as_slice(j)) else {
            return None;
        };
        let (pj, oj) = (phi_n[j], old_n[j]);
        for i in 0..N {
            gn[i] = gn[i] + col[i] * pj;
            hn[i] = hn[i] + col[i] * oj;
        }
    }
    let mut r = T::zero();
    let mut c = T::zero();
    for i in 0..N {
        r = r + phi_n[i] * gn[i];
        c = c + old_n[i] * gn[i];
    }
    if !r.is_finite() || r < T::zero() {
        return None;
    }
    let inv_s = T::one() / (T::one() + r);
    let f = c * inv_s;
    let mut ro = T::zero();
    for i in 0..N {
        hn[i] = hn[i] - gn[i] * f;
        ro = ro + old_n[i] * hn[i];
    }
    let d = T::one() - ro;
    // NaN fails too
    if d.partial_cmp(&min_pivot) != Some(core::cmp::Ordering::Greater) {
        return None;
    }
    let inv_d = T::one() / d;
    let ke = eps * inv_s;
    let mut fit = T::zero();
    for i in 0..N {
        theta_n[i] = theta_n[i] + gn[i] * ke;
        fit = fit + theta_n[i] * old_n[i];
    }
    let kd = (y_old - fit) * inv_d;
    for i in 0..N {
        theta_n[i] = theta_n[i] - hn[i] * kd;
    }
    let mut tr = T::zero();
    for j in 0..N {
        let Ok(col) = <&mut [T; N]>::try_from(p.col_as_slice_mut(j)) else {
            return None;
        };
        let (gj, hj) = (gn[j], hn[j]);
        for i in 0..N {
            col[i] = col[i] - (gn[i] * gj) * inv_s + (hn[i] * hj) * inv_d;
        }
        tr = tr + col[j];
    }
    Some(tr)
}

/// `M ← M + φφᵀ − w·φ_oφ_oᵀ` for a column-major `n × n` slice `m` (both
/// triangles, exactly symmetric: element `(i, j)` and `(j, i)` evaluate the
/// same expression), with `w` either one or zero (`φ_o` is then not read:
/// `M ← M + φφᵀ`), and
/// `b ← b + φ·y` when `b` is not empty; fixed-size for `n ≤ 16`.
#[inline]
pub(crate) fn gram_slide<T: Scalar>(m: &mut [T], b: &mut [T], phi: &[T], y: T, old: &[T], w: T) {
    dispatch!(
        phi.len(),
        gram_slide_fixed,
        gram_slide_dyn,
        (m, b, phi, y, old, w)
    )
}

fn gram_slide_dyn<T: Scalar>(m: &mut [T], b: &mut [T], phi: &[T], y: T, old: &[T], w: T) {
    let n = phi.len();
    for (j, col) in m.chunks_exact_mut(n).enumerate() {
        let xj = phi[j];
        if w == T::zero() {
            for (mij, &xi) in col.iter_mut().zip(phi) {
                *mij = *mij + xi * xj;
            }
        } else {
            let oj = old[j] * w;
            for ((mij, &xi), &oi) in col.iter_mut().zip(phi).zip(old) {
                *mij = *mij + xi * xj - oi * oj;
            }
        }
    }
    for (bi, &xi) in b.iter_mut().zip(phi) {
        *bi = *bi + xi * y;
    }
}

#[inline]
fn gram_slide_fixed<T: Scalar, const N: usize>(
    m: &mut [T],
    b: &mut [T],
    phi: &[T],
    y: T,
    old: &[T],
    w: T,
) {
    let (Ok(phi_n), Ok(old_n), true) = (
        <&[T; N]>::try_from(phi),
        <&[T; N]>::try_from(old),
        m.len() == N * N,
    ) else {
        return gram_slide_dyn(m, b, phi, y, old, w);
    };
    for (j, col) in m.chunks_exact_mut(N).enumerate() {
        let Ok(col) = <&mut [T; N]>::try_from(col) else {
            return;
        };
        let xj = phi_n[j];
        if w == T::zero() {
            for i in 0..N {
                col[i] = col[i] + phi_n[i] * xj;
            }
        } else {
            let oj = old_n[j] * w;
            for i in 0..N {
                col[i] = col[i] + phi_n[i] * xj - old_n[i] * oj;
            }
        }
    }
    if let Ok(b) = <&mut [T; N]>::try_from(b) {
        for i in 0..N {
            b[i] = b[i] + phi_n[i] * y;
        }
    }
}

/// `dst ← src` (equal lengths): the shared fixed-size copy
/// (`selftune_kernels::unrolled::copy_fixed`) of a few register moves for
/// `1..=16` entries, where `copy_from_slice` of a run-time length calls `memcpy`.
pub(crate) use selftune_kernels::unrolled::copy_short;

/// Shifts `buf` one place towards the past and writes `v` first (a history,
/// newest first); as a fixed-size array for `1..=16` entries, as
/// `ArxRegressor` shifts its histories. Nothing for an empty `buf`.
#[inline]
pub(crate) fn shift_in<T: Scalar>(buf: &mut [T], v: T) {
    if !buf.is_empty() {
        dispatch!(buf.len(), shift_fixed, shift_dyn, (buf, v));
    }
}

#[inline(always)]
fn shift_fixed<T: Scalar, const N: usize>(buf: &mut [T], v: T) {
    match <&mut [T; N]>::try_from(&mut *buf) {
        Ok(b) => {
            b.copy_within(..N - 1, 1);
            b[0] = v;
        }
        Err(_) => shift_dyn(buf, v),
    }
}

fn shift_dyn<T: Scalar>(buf: &mut [T], v: T) {
    if let Some(last) = buf.len().checked_sub(1) {
        buf.copy_within(..last, 1);
        buf[0] = v;
    }
}

/// `P ← P·s`.
#[inline]
pub(crate) fn scale<T: Scalar>(p: &mut Mat<T>, s: T) {
    for j in 0..p.ncols() {
        for v in p.col_as_slice_mut(j) {
            *v = *v * s;
        }
    }
}

/// `trace(P)`.
#[inline]
pub(crate) fn trace<T: Scalar>(p: &Mat<T>) -> T {
    (0..p.ncols()).fold(T::zero(), |s, j| s + p.col_as_slice(j)[j])
}

/// Replaces `P` by `(P + Pᵀ)/2`, exactly symmetric.
#[inline]
pub(crate) fn symmetrize<T: Scalar>(p: &mut Mat<T>) {
    let half = T::one() / (T::one() + T::one());
    let n = p.ncols();
    for j in 0..n {
        for i in 0..j {
            let a = p.col_as_slice(j)[i];
            let b = p.col_as_slice(i)[j];
            let m = (a + b) * half;
            p.col_as_slice_mut(j)[i] = m;
            p.col_as_slice_mut(i)[j] = m;
        }
    }
}

/// Copies `P` row-major into `out` (`out.len() == n²`, checked by the caller).
pub(crate) fn copy_row_major<T: Scalar>(p: &Mat<T>, out: &mut [T]) {
    let n = p.ncols();
    for j in 0..n {
        for (i, &v) in p.col_as_slice(j).iter().enumerate() {
            out[i * n + j] = v;
        }
    }
}

/// `T` to `f64` (NaN where the conversion fails, which no `Float` does).
#[inline]
pub(crate) fn to_f64<T: Scalar>(v: T) -> f64 {
    v.to_f64().unwrap_or(f64::NAN)
}

/// `f64` to `T` (NaN where the conversion fails, which no `Float` does).
#[inline]
pub(crate) fn from_f64<T: Scalar>(v: f64) -> T {
    T::from(v).unwrap_or_else(T::nan)
}

/// A copy of `P` in `f64`, for faer's factorizations.
pub(crate) fn to_f64_mat<T: Scalar>(p: &Mat<T>) -> Mat<f64> {
    Mat::from_fn(p.nrows(), p.ncols(), |i, j| to_f64(p.col_as_slice(j)[i]))
}

/// How an estimator's step begins, from [`begin_step`].
#[derive(Debug, Clone, Copy)]
pub(crate) enum Begin<T> {
    /// Adaptation is off: the diagnostics record a frozen step with this
    /// a-priori error, and the step is over.
    Frozen(T),
    /// Adapt with this a-priori error.
    Adapt(T),
}

/// The start the covariance estimators share: [`check_sample`] (length
/// `theta.len()`), the a-priori error `ε = y − φᵀθ̂`, and, when `adapting`
/// is off, the frozen step in `diag` (`ε̄ = ε`, no step, `FROZEN`).
///
/// # Errors
///
/// Those of [`check_sample`]; nothing is written then.
#[inline]
pub(crate) fn begin_step<T: Scalar>(
    theta: &[T],
    phi: &[T],
    y: T,
    adapting: bool,
    diag: &mut selftune_core::Diagnostics<T>,
) -> Result<Begin<T>, crate::RlsError> {
    check_sample(theta.len(), phi, y)?;
    let eps = y - dot(theta, phi);
    if adapting {
        return Ok(Begin::Adapt(eps));
    }
    diag.a_priori_error = eps;
    diag.a_posteriori_error = eps;
    diag.delta_theta_norm = T::zero();
    diag.flags = selftune_core::EstimatorFlags::FROZEN;
    Ok(Begin::Frozen(eps))
}

/// The sample checks every estimator makes before touching its state.
#[inline]
pub(crate) fn check_sample<T: Scalar>(n: usize, phi: &[T], y: T) -> Result<(), crate::RlsError> {
    if phi.len() != n {
        return Err(crate::RlsError::DimensionMismatch {
            expected: n,
            found: phi.len(),
        });
    }
    if !y.is_finite() || phi.iter().any(|v| !v.is_finite()) {
        return Err(crate::RlsError::NonFiniteSample);
    }
    Ok(())
}

/// What [`weight_sample`] decided for an exact weighted update.
pub(crate) enum Weighted<T> {
    /// `w = 1`: the plain update.
    Plain,
    /// `w = 0`: no update.
    Skip,
    /// `0 < w < 1`: the update on `√w φ` (in the buffer) and `√w y`, `√w` given.
    Scaled(T),
}

/// The first half of an exact weighted update (`Σ λ^{t−k} w_k ε_k²`): the
/// sample checks, the weight clamped to `[0, 1]`, and for `0 < w < 1` the
/// scaled regressor `√w φ` written into `buf` (`buf.len() == n`).
///
/// # Errors
///
/// [`check_sample`]'s.
#[inline]
pub(crate) fn weight_sample<T: Scalar>(
    n: usize,
    phi: &[T],
    y: T,
    weight: T,
    buf: &mut [T],
) -> Result<Weighted<T>, crate::RlsError> {
    check_sample(n, phi, y)?;
    let w = selftune_core::estimator::clamp_weight(weight);
    if w == T::one() {
        return Ok(Weighted::Plain);
    }
    if w == T::zero() {
        return Ok(Weighted::Skip);
    }
    let s = w.sqrt();
    for (b, &p) in buf.iter_mut().zip(phi) {
        *b = s * p;
    }
    Ok(Weighted::Scaled(s))
}

/// A skipped weighted update (`w = 0`): the diagnostics of a step that
/// changed nothing; returns the a-priori error.
#[inline]
pub(crate) fn skip_step<T: Scalar>(
    theta: &[T],
    phi: &[T],
    y: T,
    diag: &mut selftune_core::Diagnostics<T>,
) -> T {
    let eps = y - dot(theta, phi);
    diag.a_priori_error = eps;
    diag.a_posteriori_error = eps;
    diag.delta_theta_norm = T::zero();
    diag.excitation = None;
    diag.flags = selftune_core::EstimatorFlags::NONE;
    eps
}

/// After an update on `√w`-scaled data: the errors back in `y`'s unit.
#[inline]
pub(crate) fn unscale<T: Scalar>(diag: &mut selftune_core::Diagnostics<T>, s: T) {
    diag.a_priori_error = diag.a_priori_error / s;
    diag.a_posteriori_error = diag.a_posteriori_error / s;
}

/// The exact weighted update of an estimator with a `weighted` scratch
/// buffer of `n` values, a `theta` and a `diag` field (RLS, UD, Kalman).
macro_rules! exact_weighted_update {
    () => {
        /// The exact weighted update: `φ` and `y` scaled by `√w`, the
        /// criterion `Σ λ^{t−k} w_k ε_k²`; `w = 0` changes nothing. The
        /// returned error and the diagnostics' errors are unweighted.
        ///
        /// # Errors
        ///
        /// As [`update`](selftune_core::Estimator::update).
        fn update_weighted(&mut self, phi: &[T], y: T, weight: T) -> Result<T, RlsError> {
            use $crate::kernel::{skip_step, unscale, weight_sample, Weighted};
            let mut buf = core::mem::take(&mut self.weighted);
            let out = match weight_sample(self.theta.len(), phi, y, weight, &mut buf) {
                Err(e) => Err(e),
                Ok(Weighted::Plain) => self.update(phi, y),
                Ok(Weighted::Skip) => Ok(skip_step(&self.theta, phi, y, &mut self.diag)),
                Ok(Weighted::Scaled(s)) => self.update(&buf, s * y).map(|e| {
                    unscale(&mut self.diag, s);
                    e / s
                }),
            };
            self.weighted = buf;
            out
        }

        fn weighting(&self) -> selftune_core::Weighting {
            selftune_core::Weighting::Exact
        }
    };
}
pub(crate) use exact_weighted_update;

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The fused fixed-size step gives the separate kernels' results bit for
    /// bit, for every dispatched size and beyond (17 runs the dynamic path).
    #[test]
    fn fused_step_equals_the_separate_kernels_bit_for_bit() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for n in 1..=17 {
            // a random SPD P = A Aᵀ + I, symmetric by construction
            let a = Mat::<f64>::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
            let p0 = Mat::<f64>::from_fn(n, n, |i, j| {
                (0..n).map(|k| a[(i, k)] * a[(j, k)]).sum::<f64>() + f64::from(u8::from(i == j))
            });
            let theta0: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let phi: Vec<f64> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
            let (y, lambda) = (0.3, 0.98);
            let eps = y - dot(&theta0, &phi);

            let (mut p1, mut t1) = (p0.clone(), theta0.clone());
            let (mut g1, mut k1, mut saved) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let (r1, tr1) = plain_step(
                &mut p1,
                &mut t1,
                &phi,
                eps,
                lambda,
                &mut g1,
                &mut k1,
                Some((&phi, &mut saved)),
            )
            .expect("a valid step");

            let (mut p2, mut t2) = (p0.clone(), theta0.clone());
            let (mut g2, mut k2) = (vec![0.0; n], vec![0.0; n]);
            mat_vec(&p2, &phi, &mut g2);
            let r = dot(&phi, &g2);
            let inv_s = 1.0 / (lambda + r);
            for (k, &g) in k2.iter_mut().zip(&g2) {
                *k = g * inv_s;
            }
            sym_rank1(&mut p2, &g2, inv_s, 1.0 / lambda);
            for (t, &k) in t2.iter_mut().zip(&k2) {
                *t += k * eps;
            }
            assert_eq!(r1.to_bits(), r.to_bits(), "n = {n}");
            assert_eq!(tr1.to_bits(), trace(&p2).to_bits(), "n = {n}");
            assert_eq!(t1, t2, "n = {n}");
            assert_eq!(k1, k2, "n = {n}");
            assert_eq!(saved, phi, "n = {n}");
            for j in 0..n {
                for i in 0..n {
                    assert_eq!(p1[(i, j)].to_bits(), p2[(i, j)].to_bits(), "n = {n}");
                    assert_eq!(p1[(i, j)].to_bits(), p1[(j, i)].to_bits(), "n = {n}");
                }
            }
            // without a copy to save, the same step
            let (mut p3, mut t3, mut k3) = (p0.clone(), theta0.clone(), vec![0.0; n]);
            let r3 = plain_step(&mut p3, &mut t3, &phi, eps, lambda, &mut g1, &mut k3, None);
            assert_eq!(r3.map(|(r, _)| r.to_bits()), Some(r.to_bits()), "n = {n}");
            assert_eq!(
                (p3, t3, k3),
                (p1.clone(), t1.clone(), k1.clone()),
                "n = {n}"
            );
        }
    }

    /// The fused sliding-window step against the definition: `P_new` is
    /// `(P⁻¹ + φφᵀ − φ_oφ_oᵀ)⁻¹` (faer's inverse) and `θ̂_new` solves
    /// `M_new θ = P⁻¹θ̂ + φy − φ_o y_o`; the fixed-size and dynamic paths
    /// agree bit for bit, and `P` stays exactly symmetric. A downdate that
    /// would make `M` indefinite is refused with `P` and `θ̂` untouched.
    #[test]
    fn window_slide_equals_the_definition() {
        use faer::linalg::solvers::DenseSolveCore;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for n in 1..=17 {
            // M = AᵀA + I over 3n random rows, P = M⁻¹
            let a = Mat::<f64>::from_fn(3 * n, n, |_, _| rng.random_range(-1.0..1.0));
            let m = Mat::<f64>::from_fn(n, n, |i, j| {
                (0..3 * n).map(|k| a[(k, i)] * a[(k, j)]).sum::<f64>() + f64::from(u8::from(i == j))
            });
            let p0 = m.llt(faer::Side::Lower).unwrap().inverse();
            // exactly symmetric
            let p0 = Mat::<f64>::from_fn(n, n, |i, j| if i <= j { p0[(i, j)] } else { p0[(j, i)] });
            let theta0: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let phi: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            // a row of A leaves: M_new stays positive definite
            let old: Vec<f64> = (0..n).map(|j| a[(0, j)]).collect();
            let (y, y_old) = (0.4, -0.2);
            let eps = y - dot(&theta0, &phi);

            let (mut p1, mut t1) = (p0.clone(), theta0.clone());
            let (mut g, mut h) = (vec![0.0; n], vec![0.0; n]);
            let tr = window_slide(
                &mut p1, &mut t1, &phi, eps, &old, y_old, 1e-3, &mut g, &mut h,
            )
            .expect("a valid step");
            let (mut p2, mut t2) = (p0.clone(), theta0.clone());
            let tr2 = window_slide_dyn(
                &mut p2, &mut t2, &phi, eps, &old, y_old, 1e-3, &mut g, &mut h,
            )
            .expect("a valid step");
            assert_eq!(tr.to_bits(), tr2.to_bits(), "n = {n}");
            assert_eq!(t1, t2, "n = {n}");
            let m_new =
                Mat::<f64>::from_fn(n, n, |i, j| m[(i, j)] + phi[i] * phi[j] - old[i] * old[j]);
            let p_ref = m_new.llt(faer::Side::Lower).unwrap().inverse();
            let rhs: Vec<f64> = (0..n)
                .map(|i| {
                    (0..n).map(|j| m[(i, j)] * theta0[j]).sum::<f64>() + phi[i] * y - old[i] * y_old
                })
                .collect();
            let t_ref: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|j| p_ref[(i, j)] * rhs[j]).sum())
                .collect();
            let scale = (0..n).map(|i| p_ref[(i, i)]).fold(0.0, f64::max);
            let mut tr_ref = 0.0;
            for j in 0..n {
                tr_ref += p_ref[(j, j)];
                for i in 0..n {
                    assert_eq!(p1[(i, j)].to_bits(), p2[(i, j)].to_bits(), "n = {n}");
                    assert_eq!(p1[(i, j)].to_bits(), p1[(j, i)].to_bits(), "n = {n}");
                    assert!(
                        (p1[(i, j)] - p_ref[(i, j)]).abs() < 1e-12 * scale,
                        "n = {n}"
                    );
                }
            }
            assert!((tr - tr_ref).abs() < 1e-12 * tr_ref, "n = {n}");
            for (x, r) in t1.iter().zip(&t_ref) {
                assert!((x - r).abs() < 1e-10, "n = {n}: {x} vs {r}");
            }
            // removing a row far outside the window: refused, untouched
            let big: Vec<f64> = old.iter().map(|v| 100.0 * v + 10.0).collect();
            let (mut p3, mut t3) = (p0.clone(), theta0.clone());
            assert!(
                window_slide(&mut p3, &mut t3, &phi, eps, &big, 0.0, 1e-3, &mut g, &mut h)
                    .is_none(),
                "n = {n}"
            );
            assert_eq!((p3, t3), (p0, theta0), "n = {n}");
        }
    }

    /// `gram_slide` against the plain sums, both weights.
    #[test]
    fn gram_slide_adds_and_removes_rows() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        for n in [1, 4, 9, 17] {
            let m0: Vec<f64> = (0..n * n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let phi: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let old: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            for w in [0.0, 1.0] {
                let (mut m, mut b) = (m0.clone(), vec![1.0; n]);
                gram_slide(&mut m, &mut b, &phi, 2.0, &old, w);
                for j in 0..n {
                    for i in 0..n {
                        let want = m0[j * n + i] + phi[i] * phi[j] - w * old[i] * old[j];
                        assert!((m[j * n + i] - want).abs() < 1e-15, "n = {n}");
                    }
                    assert!((b[j] - (1.0 + 2.0 * phi[j])).abs() < 1e-15);
                }
            }
        }
    }

    #[test]
    fn short_copies_and_shifts_match_the_slice_methods() {
        for n in 0..=20 {
            let src: Vec<f64> = (0..n).map(|i| i as f64 + 0.5).collect();
            let mut dst = vec![0.0; n];
            copy_short(&mut dst, &src);
            assert_eq!(dst, src, "n = {n}");
            let mut want = src.clone();
            if n > 0 {
                want.rotate_right(1);
                want[0] = -1.0;
            }
            shift_in(&mut dst, -1.0);
            assert_eq!(dst, want, "n = {n}");
        }
    }

    #[test]
    fn fused_step_refuses_a_negative_excitation() {
        let mut p = Mat::<f64>::from_fn(2, 2, |i, j| if i == j { -1.0 } else { 0.0 });
        let (mut t, mut g, mut k) = (vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]);
        let before = p.clone();
        let phi = [1.0, 1.0];
        assert!(plain_step(&mut p, &mut t, &phi, 1.0, 0.99, &mut g, &mut k, None).is_none());
        assert_eq!(p, before);
        assert_eq!((t, k), (vec![0.0; 2], vec![0.0; 2]));
        // NaN and +∞ are refused too, −0 is not (as `is_finite() && !(r < 0)`)
        for (r, ok) in [
            (f64::NAN, false),
            (f64::INFINITY, false),
            (-0.0, true),
            (0.0, true),
            (f64::MAX, true),
            (-1e-300, false),
        ] {
            assert_eq!(usable_excitation(r), r.is_finite() && r >= 0.0, "{r}");
            assert_eq!(usable_excitation(r), ok, "{r}");
        }
    }
}
