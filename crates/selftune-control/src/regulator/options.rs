//! The regulator's options: warm-up, `b₀` projection, fallback policy.

use selftune_core::Scalar;

use crate::error::{finite, non_negative, ControlConfigError};

/// What the regulator does when the design returns no input (a near-zero
/// `|b̂₀ + ρ|`, a singular design, a non-finite result).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum FallbackPolicy {
    /// Hold the last applied input (the default).
    #[default]
    Hold,
    /// Apply the design's `u*` when it has one, else hold.
    UStar,
}

/// The sign a parameter projection enforces on `b̂₀`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum B0Sign {
    /// `b̂₀ ≥ min_magnitude`.
    Positive,
    /// `b̂₀ ≤ −min_magnitude`.
    Negative,
    /// Either sign, `|b̂₀| ≥ min_magnitude` (the sign of the estimate is kept;
    /// zero counts as positive).
    Free,
}

/// A projection of `b̂₀` onto a sign and a minimum magnitude, applied to the
/// copy of `θ̂` the design uses (the estimator's own `θ̂` is left alone: the
/// core `Estimator` trait has no setter, and the projection is a property of
/// the design, not of the fit).
///
/// # Examples
///
/// ```
/// use selftune_control::B0Projection;
///
/// let p = B0Projection::positive(0.01)?;
/// let mut b0 = -0.3;
/// assert!(p.apply(&mut b0));
/// assert_eq!(b0, 0.01);
/// let mut b0 = 0.2;
/// assert!(!p.apply(&mut b0));
/// # Ok::<(), selftune_control::ControlConfigError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct B0Projection<T = f64> {
    sign: B0Sign,
    min_magnitude: T,
}

impl<T: Scalar> B0Projection<T> {
    /// `b̂₀` of sign `sign` and magnitude at least `min_magnitude ≥ 0`.
    ///
    /// # Errors
    ///
    /// [`ControlConfigError`] naming `min_magnitude` if it is negative or not finite.
    pub fn new(sign: B0Sign, min_magnitude: T) -> Result<Self, ControlConfigError> {
        non_negative("min_magnitude", min_magnitude.to_f64().unwrap_or(f64::NAN))?;
        Ok(Self {
            sign,
            min_magnitude,
        })
    }

    /// `b̂₀ ≥ min_magnitude` (the seed's law needs `b̂₀ > 0` for its two-term criterion).
    ///
    /// # Errors
    ///
    /// As [`new`](Self::new).
    pub fn positive(min_magnitude: T) -> Result<Self, ControlConfigError> {
        Self::new(B0Sign::Positive, min_magnitude)
    }

    /// `b̂₀ ≤ −min_magnitude`.
    ///
    /// # Errors
    ///
    /// As [`new`](Self::new).
    pub fn negative(min_magnitude: T) -> Result<Self, ControlConfigError> {
        Self::new(B0Sign::Negative, min_magnitude)
    }

    /// No projection (the default).
    pub fn none() -> Self {
        Self {
            sign: B0Sign::Free,
            min_magnitude: T::zero(),
        }
    }

    /// The enforced sign.
    pub fn sign(&self) -> B0Sign {
        self.sign
    }

    /// The minimum magnitude.
    pub fn min_magnitude(&self) -> T {
        self.min_magnitude
    }

    /// Projects `b0` in place; returns whether it changed.
    #[inline]
    pub fn apply(&self, b0: &mut T) -> bool {
        let m = self.min_magnitude;
        let new = match self.sign {
            B0Sign::Positive => b0.max(m),
            B0Sign::Negative => b0.min(-m),
            B0Sign::Free => {
                if b0.abs() >= m {
                    *b0
                } else if *b0 < T::zero() {
                    -m
                } else {
                    m
                }
            }
        };
        let changed = new != *b0;
        *b0 = new;
        changed
    }
}

impl<T: Scalar> Default for B0Projection<T> {
    fn default() -> Self {
        Self::none()
    }
}

/// The input the regulator applies while it warms up (identifies without acting).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum WarmUpInput<T> {
    /// Hold this input (absolute units). An excitation the loop adds to the
    /// applied input passes through to the estimator, which learns from
    /// [`applied`](selftune_core::Controller::applied).
    Hold(T),
    /// A pseudo-random binary sequence `center ± amplitude`, each level held
    /// for `hold` samples, from a 31-bit maximal-length LFSR seeded with `seed`.
    Prbs {
        /// The mean level (absolute units).
        center: T,
        /// The half peak-to-peak amplitude.
        amplitude: T,
        /// Samples per level (≥ 1).
        hold: u32,
        /// The LFSR seed (0 is replaced by 1).
        seed: u32,
    },
}

/// A warm-up phase: for the first `samples` samples the regulator identifies
/// (updates the estimator) but applies [`WarmUpInput`] instead of its law.
///
/// # Examples
///
/// ```
/// use selftune_control::WarmUp;
///
/// let w = WarmUp::hold(200, 462.0)?;
/// assert_eq!(w.samples(), 200);
/// assert!(WarmUp::prbs(100, 462.0, -5.0, 10, 1).is_err());
/// # Ok::<(), selftune_control::ControlConfigError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WarmUp<T = f64> {
    samples: u64,
    input: WarmUpInput<T>,
}

impl<T: Scalar> WarmUp<T> {
    /// No warm-up: the law acts from the first sample (the default).
    pub fn none() -> Self {
        Self {
            samples: 0,
            input: WarmUpInput::Hold(T::zero()),
        }
    }

    /// Hold `input` for `samples` samples.
    ///
    /// # Errors
    ///
    /// [`ControlConfigError::NonFinite`] naming `warm_up_input`.
    pub fn hold(samples: u64, input: T) -> Result<Self, ControlConfigError> {
        finite("warm_up_input", input.to_f64().unwrap_or(f64::NAN))?;
        Ok(Self {
            samples,
            input: WarmUpInput::Hold(input),
        })
    }

    /// A PRBS `center ± amplitude` with levels held `hold` samples, for `samples` samples.
    ///
    /// # Errors
    ///
    /// [`ControlConfigError`] naming `center` (not finite), `amplitude`
    /// (negative or not finite) or `hold` (zero).
    pub fn prbs(
        samples: u64,
        center: T,
        amplitude: T,
        hold: u32,
        seed: u32,
    ) -> Result<Self, ControlConfigError> {
        finite("center", center.to_f64().unwrap_or(f64::NAN))?;
        non_negative("amplitude", amplitude.to_f64().unwrap_or(f64::NAN))?;
        if hold == 0 {
            return Err(ControlConfigError::NotPositive {
                field: "hold",
                value: 0.0,
            });
        }
        Ok(Self {
            samples,
            input: WarmUpInput::Prbs {
                center,
                amplitude,
                hold,
                seed,
            },
        })
    }

    /// The length of the warm-up in samples.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// The warm-up input.
    pub fn input(&self) -> WarmUpInput<T> {
        self.input
    }
}

impl<T: Scalar> Default for WarmUp<T> {
    fn default() -> Self {
        Self::none()
    }
}

/// The PRBS generator state (a 31-bit Fibonacci LFSR, taps 31 and 28).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Prbs {
    state: u32,
    seed: u32,
    count: u32,
}

impl Prbs {
    pub(crate) fn new(seed: u32) -> Self {
        let s = seed & 0x7FFF_FFFF;
        let s = if s == 0 { 1 } else { s };
        Self {
            state: s,
            seed: s,
            count: 0,
        }
    }

    pub(crate) fn reset(&mut self) {
        self.state = self.seed;
        self.count = 0;
    }

    /// The current level (±1), advancing the register every `hold` calls.
    pub(crate) fn next(&mut self, hold: u32) -> bool {
        if self.count == 0 {
            let bit = ((self.state >> 30) ^ (self.state >> 27)) & 1;
            self.state = ((self.state << 1) | bit) & 0x7FFF_FFFF;
        }
        self.count += 1;
        if self.count >= hold {
            self.count = 0;
        }
        self.state & 1 == 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prbs_is_balanced_and_holds_its_levels() {
        let mut p = Prbs::new(7);
        let levels: alloc::vec::Vec<bool> = (0..4000).map(|_| p.next(4)).collect();
        for chunk in levels.chunks(4) {
            assert!(chunk.iter().all(|&b| b == chunk[0]));
        }
        let ones = levels.iter().filter(|&&b| b).count() as f64 / levels.len() as f64;
        assert!((ones - 0.5).abs() < 0.05, "fraction of ones {ones}");
        p.reset();
        assert_eq!(p.next(4), levels[0]);
    }

    #[test]
    fn projection_free_keeps_the_sign() {
        let p = B0Projection::new(B0Sign::Free, 0.1).unwrap();
        let mut b = -0.01;
        assert!(p.apply(&mut b));
        assert_eq!(b, -0.1);
        let n = B0Projection::negative(0.1).unwrap();
        let mut b = 0.5;
        assert!(n.apply(&mut b));
        assert_eq!(b, -0.1);
        assert!(B0Projection::positive(-1.0).is_err());
    }
}
