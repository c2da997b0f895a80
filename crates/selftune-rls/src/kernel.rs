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

/// Calls the fixed-size instance `$fixed::<N>` for `n` in `1..=16` (the sizes
/// of adaptive loops, where a compile-time length lets the compiler unroll and
/// vectorize without remainder handling), `$dynamic` otherwise.
macro_rules! dispatch_impl {
    ($n:expr, $fixed:ident, $dynamic:ident, ($($arg:expr),*)) => {
        match $n {
            1 => $fixed::<T, 1>($($arg),*),
            2 => $fixed::<T, 2>($($arg),*),
            3 => $fixed::<T, 3>($($arg),*),
            4 => $fixed::<T, 4>($($arg),*),
            5 => $fixed::<T, 5>($($arg),*),
            6 => $fixed::<T, 6>($($arg),*),
            7 => $fixed::<T, 7>($($arg),*),
            8 => $fixed::<T, 8>($($arg),*),
            9 => $fixed::<T, 9>($($arg),*),
            10 => $fixed::<T, 10>($($arg),*),
            11 => $fixed::<T, 11>($($arg),*),
            12 => $fixed::<T, 12>($($arg),*),
            13 => $fixed::<T, 13>($($arg),*),
            14 => $fixed::<T, 14>($($arg),*),
            15 => $fixed::<T, 15>($($arg),*),
            16 => $fixed::<T, 16>($($arg),*),
            _ => $dynamic($($arg),*),
        }
    };
}
pub(crate) use dispatch_impl as dispatch;

/// `out = P φ`, column by column (`P` is `n × n`, `n = phi.len() = out.len()`).
#[inline]
pub(crate) fn mat_vec<T: Scalar>(p: &Mat<T>, phi: &[T], out: &mut [T]) {
    dispatch_impl!(phi.len(), mat_vec_fixed, mat_vec_dyn, (p, phi, out))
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

/// `aᵀ b`.
#[inline]
pub(crate) fn dot<T: Scalar>(a: &[T], b: &[T]) -> T {
    a.iter().zip(b).fold(T::zero(), |s, (&x, &y)| s + x * y)
}

/// `P ← (P − c·g gᵀ)·scale`, exactly symmetric for a symmetric `P`.
#[inline]
pub(crate) fn sym_rank1<T: Scalar>(p: &mut Mat<T>, g: &[T], c: T, scale: T) {
    dispatch_impl!(g.len(), sym_rank1_fixed, sym_rank1_dyn, (p, g, c, scale))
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
