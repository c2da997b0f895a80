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

use faer::Mat;
use selftune_core::Scalar;

/// `out = P φ`, column by column.
#[inline]
pub(crate) fn mat_vec<T: Scalar>(p: &Mat<T>, phi: &[T], out: &mut [T]) {
    out.fill(T::zero());
    for (j, &pj) in phi.iter().enumerate() {
        let col = p.col_as_slice(j);
        for (o, &c) in out.iter_mut().zip(col) {
            *o = *o + c * pj;
        }
    }
}

/// `aᵀ b`.
#[inline]
pub(crate) fn dot<T: Scalar>(a: &[T], b: &[T]) -> T {
    a.iter().zip(b).fold(T::zero(), |s, (&x, &y)| s + x * y)
}

/// `P ← (P − c·g gᵀ)·scale`, exactly symmetric for a symmetric `P`.
#[inline]
pub(crate) fn sym_rank1<T: Scalar>(p: &mut Mat<T>, g: &[T], c: T, scale: T) {
    for (j, &gj) in g.iter().enumerate() {
        let col = p.col_as_slice_mut(j);
        let cg = gj;
        for (pij, &gi) in col.iter_mut().zip(g) {
            *pij = (*pij - (gi * cg) * c) * scale;
        }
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
