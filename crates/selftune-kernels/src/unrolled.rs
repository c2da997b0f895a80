//! The small-`n` kernels: short dot products, sums, the one fixed-size copy
//! ([`copy_fixed`]) and the size dispatch (`dispatch!`),
//! shared by the regressors of this crate, the estimators (`selftune-rls`)
//! and the control laws (`selftune-control`).
//!
//! They live here so that the implementation crates share one copy without
//! depending on each other. They are building blocks for those crates, not
//! a stable interface for users: they may change in any minor release.
//!
//! Every sum is evaluated left to right with a single accumulator, so its
//! result is that of the plain loop, bit for bit: unrolling and compile-time
//! lengths remove loop overhead, never reorder an addition. The sums "from
//! the first product" (`p₀q₀ + p₁q₁ + …`) start without a leading `0 +`,
//! which would lengthen the dependency chain by one addition and turn a
//! `−0.0` sum into `+0.0`.

use selftune_core::Scalar;

/// The longest sums [`dot_n`] and [`sum_n`] unroll.
pub const UNROLLED: usize = 8;

/// `start + Σ pᵢ qᵢ` over the shorter of the two slices, left to right.
///
/// Unrolled by four with a single accumulator: the additions (and so the
/// result, bit for bit) are those of the plain loop.
#[inline(always)]
pub fn dot_from<T: Scalar>(start: T, p: &[T], q: &[T]) -> T {
    let n = p.len().min(q.len());
    let (p, q) = (&p[..n], &q[..n]);
    let (pc, qc) = (p.chunks_exact(4), q.chunks_exact(4));
    let (pr, qr) = (pc.remainder(), qc.remainder());
    let mut s = start;
    for (p4, q4) in pc.zip(qc) {
        s = s + p4[0] * q4[0];
        s = s + p4[1] * q4[1];
        s = s + p4[2] * q4[2];
        s = s + p4[3] * q4[3];
    }
    for (&pi, &qi) in pr.iter().zip(qr) {
        s = s + pi * qi;
    }
    s
}

/// `Σ pᵢ qᵢ` over the shorter of the two slices, from the first product;
/// zero for empty slices.
#[inline(always)]
pub fn dot<T: Scalar>(p: &[T], q: &[T]) -> T {
    match (p.split_first(), q.split_first()) {
        (Some((&p0, p)), Some((&q0, q))) => dot_from(p0 * q0, p, q),
        _ => T::zero(),
    }
}

/// `Σ pᵢ qᵢ` over the first `N` entries, from the first product, or `None`
/// if either slice is shorter.
#[inline(always)]
pub fn dot_fixed<T: Scalar, const N: usize>(p: &[T], q: &[T]) -> Option<T> {
    let p = <&[T; N]>::try_from(p.get(..N)?).ok()?;
    let q = <&[T; N]>::try_from(q.get(..N)?).ok()?;
    if N == 0 {
        return Some(T::zero());
    }
    let mut s = p[0] * q[0];
    for i in 1..N {
        s = s + p[i] * q[i];
    }
    Some(s)
}

/// `Σ_{1 ≤ j < N} pⱼ qⱼ₋₁` (the tail of `p` against the start of `q`), from
/// the first product, or `None` if `p` is shorter than `N` or `q` than `N − 1`.
#[inline(always)]
pub fn dot_tail_fixed<T: Scalar, const N: usize>(p: &[T], q: &[T]) -> Option<T> {
    let p = <&[T; N]>::try_from(p.get(..N)?).ok()?;
    if N <= 1 {
        return Some(T::zero());
    }
    let q = q.get(..N - 1)?;
    let mut s = p[1] * q[0];
    for j in 2..N {
        s = s + p[j] * q[j - 1];
    }
    Some(s)
}

/// [`dot`] over the first `n ≤ UNROLLED` entries as a fully unrolled body
/// behind one jump, or `None` if either slice is shorter than `n` (or
/// `n > UNROLLED`): the additions of [`dot`], so its result bit for bit.
#[inline(always)]
pub fn dot_n<T: Scalar>(n: usize, p: &[T], q: &[T]) -> Option<T> {
    match n {
        0 => Some(T::zero()),
        1 => dot_fixed::<T, 1>(p, q),
        2 => dot_fixed::<T, 2>(p, q),
        3 => dot_fixed::<T, 3>(p, q),
        4 => dot_fixed::<T, 4>(p, q),
        5 => dot_fixed::<T, 5>(p, q),
        6 => dot_fixed::<T, 6>(p, q),
        7 => dot_fixed::<T, 7>(p, q),
        8 => dot_fixed::<T, 8>(p, q),
        _ => None,
    }
}

/// `start + Σ pᵢ`, left to right (unrolled by four, as [`dot_from`]).
#[inline(always)]
pub fn sum_from<T: Scalar>(start: T, p: &[T]) -> T {
    let pc = p.chunks_exact(4);
    let pr = pc.remainder();
    let mut s = start;
    for p4 in pc {
        s = s + p4[0];
        s = s + p4[1];
        s = s + p4[2];
        s = s + p4[3];
    }
    for &pi in pr {
        s = s + pi;
    }
    s
}

/// `start + Σ pᵢ` over the first `N` entries, or `None` if `p` is shorter.
#[inline(always)]
pub fn sum_fixed<T: Scalar, const N: usize>(start: T, p: &[T]) -> Option<T> {
    let p = <&[T; N]>::try_from(p.get(..N)?).ok()?;
    let mut s = start;
    for pi in p {
        s = s + *pi;
    }
    Some(s)
}

/// [`sum_from`] with a fully unrolled body for `p.len() ≤ UNROLLED`: the same
/// additions in the same order, so the same result bit for bit.
#[inline(always)]
pub fn sum_n<T: Scalar>(start: T, p: &[T]) -> T {
    let fixed = match p.len() {
        0 => Some(start),
        1 => sum_fixed::<T, 1>(start, p),
        2 => sum_fixed::<T, 2>(start, p),
        3 => sum_fixed::<T, 3>(start, p),
        4 => sum_fixed::<T, 4>(start, p),
        5 => sum_fixed::<T, 5>(start, p),
        6 => sum_fixed::<T, 6>(start, p),
        7 => sum_fixed::<T, 7>(start, p),
        8 => sum_fixed::<T, 8>(start, p),
        _ => None,
    };
    match fixed {
        Some(s) => s,
        None => sum_from(start, p),
    }
}

/// Calls `$fixed::<T, N>(args)` for `$n` in `1..=16` (the sizes of adaptive
/// loops, where a compile-time length lets the compiler unroll and vectorize
/// without remainder handling), `$dynamic(args)` otherwise. `T` is the
/// caller's scalar type parameter.
#[doc(hidden)]
#[macro_export]
macro_rules! __kernel_dispatch {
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
pub use crate::__kernel_dispatch as dispatch;

/// `dst = src` for `N` values (equal lengths): register moves, not a
/// `memcpy` call (whose wide loads would wait for the stores just before, of
/// `θ̂` by an estimator, say). Any other length falls back to
/// `copy_from_slice`.
///
/// # Panics
///
/// If the lengths differ.
#[inline(always)]
#[track_caller]
pub fn copy_fixed<T: Copy, const N: usize>(dst: &mut [T], src: &[T]) {
    match (<&mut [T; N]>::try_from(&mut *dst), <&[T; N]>::try_from(src)) {
        (Ok(d), Ok(s)) => *d = *s,
        _ => dst.copy_from_slice(src),
    }
}

/// `dst = src` (equal lengths) through [`copy_fixed`] for `1..=16` values.
///
/// # Panics
///
/// If the lengths differ.
#[inline]
#[track_caller]
pub fn copy_short<T: Copy>(dst: &mut [T], src: &[T]) {
    assert_eq!(dst.len(), src.len(), "copy_short: lengths differ");
    if !src.is_empty() {
        dispatch!(src.len(), copy_fixed, copy_slice, (dst, src));
    }
}

/// `dst = src` by `copy_from_slice` (the fallback of [`copy_short`]).
#[inline]
#[track_caller]
fn copy_slice<T: Copy>(dst: &mut [T], src: &[T]) {
    dst.copy_from_slice(src);
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::vec::Vec;

    /// Every unrolled or fixed-length sum equals the plain loop bit for bit.
    #[test]
    fn unrolled_sums_equal_the_loop_bit_for_bit() {
        // irrational-ish values so that the order of the additions matters
        let p: Vec<f64> = (0..12).map(|i| (i as f64 * 0.731).sin() * 1e3).collect();
        let q: Vec<f64> = (0..12).map(|i| (i as f64 * 1.37).cos() / 7.0).collect();
        for n in 0..=11 {
            // from the first product, as `dot` documents
            let mut products = p[..n].iter().zip(&q).map(|(a, b)| a * b);
            let looped = products
                .next()
                .map_or(0.0, |first| products.fold(first, |s, x| s + x));
            if n <= UNROLLED {
                assert_eq!(
                    dot_n(n, &p, &q).unwrap().to_bits(),
                    looped.to_bits(),
                    "n = {n}"
                );
            } else {
                assert_eq!(dot_n(n, &p, &q), None, "n = {n}");
            }
            if (1..=UNROLLED).contains(&n) {
                assert_eq!(dot_n(n, &p[..n], &q[..n - 1]), None, "n = {n}");
                assert_eq!(dot_n(n, &p[..n - 1], &q[..n]), None, "n = {n}");
            }
            assert_eq!(dot(&p[..n], &q).to_bits(), looped.to_bits(), "n = {n}");
            let from_zero = p[..n].iter().zip(&q).fold(0.5, |s, (a, b)| s + a * b);
            assert_eq!(dot_from(0.5, &p[..n], &q).to_bits(), from_zero.to_bits());
            let summed = p[..n].iter().fold(0.5, |s, a| s + a);
            assert_eq!(sum_n(0.5, &p[..n]).to_bits(), summed.to_bits(), "n = {n}");
            assert_eq!(sum_from(0.5, &p[..n]).to_bits(), summed.to_bits());
        }
        // the tail of `p` against the start of `q`
        let tail: f64 = (2..5).fold(p[1] * q[0], |s, j| s + p[j] * q[j - 1]);
        assert_eq!(
            dot_tail_fixed::<f64, 5>(&p, &q).unwrap().to_bits(),
            tail.to_bits()
        );
        assert_eq!(dot_tail_fixed::<f64, 5>(&p, &q[..3]), None);
        assert_eq!(dot_tail_fixed::<f64, 1>(&p, &[]), Some(0.0));
    }

    #[test]
    fn dispatch_reaches_the_fixed_and_the_dynamic_bodies() {
        fn fixed<T: Scalar, const N: usize>(x: T) -> (usize, bool) {
            (N + usize::from(x != x), true)
        }
        fn dynamic<T: Scalar>(x: T) -> (usize, bool) {
            (usize::from(x != x), false)
        }
        fn run<T: Scalar>(n: usize) -> (usize, bool) {
            dispatch!(n, fixed, dynamic, (T::zero()))
        }
        assert_eq!(run::<f64>(1), (1, true));
        assert_eq!(run::<f64>(16), (16, true));
        assert_eq!(run::<f64>(17), (0, false));
        assert_eq!(run::<f64>(0), (0, false));
    }
}
