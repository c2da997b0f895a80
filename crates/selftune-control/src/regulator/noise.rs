//! The model check of the noise polynomial `Ĉ`: only a Schur-stable `Ĉ`
//! reaches the design.
//!
//! With `C` in the law the closed-loop polynomial is `Ĉ (B + ρA)` even for an
//! exact model (see `docs/control.md`), and the law filters its past through
//! `1/Ĉ`: a `Ĉ` with a root on or outside the unit circle would make the loop
//! unstable. The check is the shared Schur–Cohn recursion
//! ([`selftune_kernels::schur_cohn::is_schur_stable_in`], no root finder, no
//! allocation); a `Ĉ` that fails it (or is not finite) is replaced by the last
//! one that passed, or by `C = 1` before any did, and counted.
//!
//! It is one part of the regulator's model supervision
//! ([`supervision`](super::supervision)): without a model check it runs
//! alone, every sample; with one, after `b̂₀` and the closed loop passed.

use alloc::vec;
use alloc::vec::Vec;
use selftune_core::Scalar;
use selftune_kernels::schur_cohn::is_schur_stable_in;

/// The last good `Ĉ` and the buffers of the stability test.
#[derive(Debug, Clone)]
pub(crate) struct NoiseModelCheck<T> {
    /// `c1 … c_nc` of the last `Ĉ` that passed (zeros: `C = 1`).
    last_good: Vec<T>,
    /// `[1, c1, …, c_nc]` for the test.
    poly: Vec<T>,
    /// The test's scratch buffer.
    scratch: Vec<T>,
    /// How many times a `Ĉ` was replaced.
    rejections: u64,
}

impl<T: Scalar> NoiseModelCheck<T> {
    /// The check for a noise polynomial of order `nc` (nothing to do for 0).
    pub(crate) fn new(nc: usize) -> Self {
        Self {
            last_good: vec![T::zero(); nc],
            poly: vec![T::zero(); nc + 1],
            scratch: vec![T::zero(); nc + 1],
            rejections: 0,
        }
    }

    /// Checks `c = [c1 … c_nc]` in place: keeps a stable `Ĉ` (and remembers
    /// it), replaces any other by the last good one. Whether it replaced.
    #[inline]
    pub(crate) fn check(&mut self, c: &mut [T]) -> bool {
        if c.is_empty() {
            return false;
        }
        self.poly[0] = T::one();
        self.poly[1..].copy_from_slice(c);
        if is_schur_stable_in(&self.poly, T::one(), &mut self.scratch) {
            self.last_good.copy_from_slice(c);
            false
        } else {
            c.copy_from_slice(&self.last_good);
            self.rejections += 1;
            true
        }
    }

    /// Replaces `c` by the last good `Ĉ` without a test (the verdict of a
    /// test on a model that has not moved since), and counts it.
    #[inline]
    pub(crate) fn replace(&mut self, c: &mut [T]) {
        if !c.is_empty() {
            c.copy_from_slice(&self.last_good);
            self.rejections += 1;
        }
    }

    /// How many times a `Ĉ` was replaced since the start or the last reset.
    pub(crate) fn rejections(&self) -> u64 {
        self.rejections
    }

    /// Zeroes the count (the last good `Ĉ` is kept).
    pub(crate) fn reset_count(&mut self) {
        self.rejections = 0;
    }

    /// Forgets the last good `Ĉ` (back to `C = 1`) and the count.
    pub(crate) fn reset(&mut self) {
        self.last_good.fill(T::zero());
        self.rejections = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unstable_c_is_replaced_by_the_last_good_one() {
        let mut check = NoiseModelCheck::<f64>::new(2);
        let mut c = [1.2, 0.5]; // 1 + 1.2 q⁻¹ + 0.5 q⁻²: |z| = √0.5, stable
        assert!(!check.check(&mut c));
        let mut bad = [-2.5, 1.0]; // (1 − 2 q⁻¹)(1 − 0.5 q⁻¹)
        assert!(check.check(&mut bad));
        assert_eq!(bad, [1.2, 0.5]);
        let mut nan = [f64::NAN, 0.0];
        assert!(check.check(&mut nan));
        assert_eq!((nan, check.rejections()), ([1.2, 0.5], 2));
        check.reset();
        let mut bad = [-2.5, 1.0];
        assert!(check.check(&mut bad));
        assert_eq!(bad, [0.0, 0.0]); // C = 1 before any good one
        assert!(!NoiseModelCheck::<f64>::new(0).check(&mut []));
    }
}
