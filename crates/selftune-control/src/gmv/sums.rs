//! The law's sums over a length known at compile time ([`Const`]) or at
//! run time ([`Unrolled`] up to [`UNROLLED`] terms, [`Long`] beyond), and the
//! `Ĉ` terms of the prediction ([`Noise`]): one body of the law,
//! [`Gmv::compute_nk1`](super::Gmv), serves all three.

use selftune_core::Scalar;
use selftune_kernels::unrolled::{self as kernel, UNROLLED};

/// The length of a sum in the law, known at compile time ([`Const`]) or at
/// run time ([`Unrolled`] up to [`UNROLLED`] terms, [`Long`] beyond): one
/// body of the law, [`Gmv::compute_nk1`], serves all three.
pub(crate) trait Len: Copy {
    /// Whether the length is at most [`UNROLLED`] (then `z` is [`Gmv`]'s
    /// fixed array, not its `Vec`).
    const SHORT: bool;
    /// Whether the length is a compile-time constant ([`Const`]).
    const CONST: bool = false;
    /// The number of terms.
    fn get(self) -> usize;
    /// `Σ_{i<n} pᵢ qᵢ`, from the first product; `None` if a slice is shorter.
    fn dot<T: Scalar>(self, p: &[T], q: &[T]) -> Option<T>;
    /// `Σ_{1≤j<n} pⱼ qⱼ₋₁`, from the first product; `None` if `p` is shorter
    /// than `n` or `q` than `n − 1`.
    fn dot_tail<T: Scalar>(self, p: &[T], q: &[T]) -> Option<T>;
    /// The `Ĉ` terms of the prediction for `n = nc > 0` (see [`Noise`]).
    fn noise<T: Scalar>(self, k: Noise<'_, T>) -> Option<T>;
    /// Whether there are no terms.
    #[inline(always)]
    fn is_zero(self) -> bool {
        self.get() == 0
    }
}

/// A length known to be at least one (`nc` on [`Path::ShortWithC`]): the
/// law skips the test for no `Ĉ` terms.
#[derive(Debug, Clone, Copy)]
pub(super) struct AtLeastOne<L>(pub(super) L);

impl<L: Len> Len for AtLeastOne<L> {
    const SHORT: bool = L::SHORT;
    #[inline(always)]
    fn get(self) -> usize {
        self.0.get()
    }
    #[inline(always)]
    fn dot<T: Scalar>(self, p: &[T], q: &[T]) -> Option<T> {
        self.0.dot(p, q)
    }
    #[inline(always)]
    fn dot_tail<T: Scalar>(self, p: &[T], q: &[T]) -> Option<T> {
        self.0.dot_tail(p, q)
    }
    #[inline(always)]
    fn noise<T: Scalar>(self, k: Noise<'_, T>) -> Option<T> {
        self.0.noise(k)
    }
    #[inline(always)]
    fn is_zero(self) -> bool {
        false
    }
}

/// The operands of the `Ĉ` terms of the prediction, `Σ ĉᵢ y_{t+1−i} +
/// (ρ Σ ĉᵢ v_{t−i} − Σ ĉᵢ z_{t−i})` with `z = w + ρ u*`, newest first.
pub(crate) struct Noise<'a, T> {
    /// `ĉ₁ … ĉ_nc`.
    pub(super) c: &'a [T],
    /// `y_t … y_{t+1−nc}`, or `None` if the history is shorter (cut to
    /// `nc` by the caller, early, so that no history length stays live).
    pub(super) y: Option<&'a [T]>,
    /// `v_{t−1} … v_{t−nc}`, or `None` if the history is shorter.
    pub(super) v: Option<&'a [T]>,
    /// `z_{t−1} … z_{t−nc}`: `z_t` is shifted in once it is read.
    pub(super) z: &'a mut [T],
    /// `z_t`.
    pub(super) z_t: T,
    /// `ρ`.
    pub(super) rho: T,
}

impl<T: Scalar> Noise<'_, T> {
    /// The `Ĉ` terms with `N = nc` known at compile time: straight-line sums
    /// and an `N − 1` move shift of `z`, with the additions of [`kernel::dot`]
    /// in the order of the slice version ([`Noise::terms`]), so its result
    /// bit for bit. `None` (and `z` not shifted) when `v` is shorter than
    /// `N`; `None` (with `z` shifted) when `y` is.
    #[inline(always)]
    fn terms_fixed<const N: usize>(self) -> Option<T> {
        let cy = self.y.and_then(|y| kernel::dot_fixed::<T, N>(self.c, y));
        let cv = kernel::dot_fixed::<T, N>(self.c, self.v?)?;
        let z = <&mut [T; N]>::try_from(self.z.get_mut(..N)?).ok()?;
        let cz = kernel::dot_fixed::<T, N>(self.c, &z[..])?;
        for i in (1..N).rev() {
            z[i] = z[i - 1];
        }
        if let Some(z0) = z.first_mut() {
            *z0 = self.z_t;
        }
        Some(cy? + (self.rho * cv - cz))
    }

    /// [`Noise::terms_fixed`] for any `nc` (the loops of [`kernel::dot`]).
    #[inline(always)]
    fn terms(self, n: usize) -> Option<T> {
        let cy = match (self.c.get(..n), self.y.and_then(|y| y.get(..n))) {
            (Some(c), Some(y)) => Some(kernel::dot(c, y)),
            _ => None,
        };
        let past = self.past(n)?;
        Some(cy? + past)
    }

    /// Only the past of `ρ Ĉ v − Ĉ z` (`y` is not read), then `z_t` shifted
    /// in; `None` (and `z` not shifted) when `v` is shorter than `n`.
    #[inline(always)]
    pub(super) fn past(self, n: usize) -> Option<T> {
        let c = self.c.get(..n)?;
        let cv = kernel::dot(c, self.v?.get(..n)?);
        let z = self.z.get_mut(..n)?;
        let cz = kernel::dot(c, z);
        z.copy_within(..n.saturating_sub(1), 1);
        if let Some(z0) = z.first_mut() {
            *z0 = self.z_t;
        }
        Some(self.rho * cv - cz)
    }
}

/// A length known at compile time (straight-line sums, no dispatch).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Const<const N: usize>;

impl<const N: usize> Len for Const<N> {
    const SHORT: bool = N <= UNROLLED;
    const CONST: bool = true;
    #[inline(always)]
    fn get(self) -> usize {
        N
    }
    #[inline(always)]
    fn dot<T: Scalar>(self, p: &[T], q: &[T]) -> Option<T> {
        kernel::dot_fixed::<T, N>(p, q)
    }
    #[inline(always)]
    fn dot_tail<T: Scalar>(self, p: &[T], q: &[T]) -> Option<T> {
        kernel::dot_tail_fixed::<T, N>(p, q)
    }
    #[inline(always)]
    fn noise<T: Scalar>(self, k: Noise<'_, T>) -> Option<T> {
        k.terms_fixed::<N>()
    }
}

/// A run-time length of at most [`UNROLLED`] terms: the compile-time bodies
/// behind one jump on the length.
#[derive(Debug, Clone, Copy)]
pub(super) struct Unrolled(pub(super) usize);

impl Len for Unrolled {
    const SHORT: bool = true;
    #[inline(always)]
    fn get(self) -> usize {
        self.0
    }
    #[inline(always)]
    fn dot<T: Scalar>(self, p: &[T], q: &[T]) -> Option<T> {
        kernel::dot_n(self.0, p, q)
    }
    #[inline(always)]
    fn dot_tail<T: Scalar>(self, p: &[T], q: &[T]) -> Option<T> {
        kernel::dot_n(self.0.checked_sub(1)?, p.get(1..)?, q)
    }
    /// All three sums and the shift behind one jump on `nc`; `None` beyond
    /// [`UNROLLED`].
    #[inline(always)]
    fn noise<T: Scalar>(self, k: Noise<'_, T>) -> Option<T> {
        match self.0 {
            1 => k.terms_fixed::<1>(),
            2 => k.terms_fixed::<2>(),
            3 => k.terms_fixed::<3>(),
            4 => k.terms_fixed::<4>(),
            5 => k.terms_fixed::<5>(),
            6 => k.terms_fixed::<6>(),
            7 => k.terms_fixed::<7>(),
            8 => k.terms_fixed::<8>(),
            // (beyond `UNROLLED` the law takes the `Long` path)
            _ => None,
        }
    }
}

/// Any run-time length: the loop of [`kernel::dot`].
#[derive(Debug, Clone, Copy)]
pub(super) struct Long(pub(super) usize);

impl Len for Long {
    const SHORT: bool = false;
    #[inline(always)]
    fn get(self) -> usize {
        self.0
    }
    #[inline(always)]
    fn dot<T: Scalar>(self, p: &[T], q: &[T]) -> Option<T> {
        Some(kernel::dot(p.get(..self.0)?, q.get(..self.0)?))
    }
    #[inline(always)]
    fn dot_tail<T: Scalar>(self, p: &[T], q: &[T]) -> Option<T> {
        let n = self.0.checked_sub(1)?;
        Some(kernel::dot(p.get(1..1 + n)?, q.get(..n)?))
    }
    #[inline(always)]
    fn noise<T: Scalar>(self, k: Noise<'_, T>) -> Option<T> {
        k.terms(self.0)
    }
}
