//! The regulator's options: warm-up, `b₀` projection, fallback policy.

use selftune_core::Scalar;

use crate::error::{finite, non_negative, ControlConfigError};

/// What the regulator does when the design returns no input (a near-zero
/// `|b̂₀ + ρ|`, a singular design, a non-finite result).
///
/// # Examples
///
/// With `b̂₀ = 0` and `ρ = 0` the law cannot divide; the default holds the last input:
///
/// ```
/// use selftune_control::{FallbackPolicy, Gmv, SelfTuningRegulator};
/// use selftune_core::{ArxOrders, Controller, Health};
/// # use selftune_control::doc_fixture::*; // KnownModel: a known, fixed θ, so the numbers are exact
///
/// assert_eq!(FallbackPolicy::default(), FallbackPolicy::Hold);
/// let orders = ArxOrders::new(1, 1, 1)?;
/// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.0])?, Gmv::minimum_variance())
///     .initial_input(1.0)
///     .build()?;
/// assert_eq!(reg.control(1.0, 0.0)?, 1.0);
/// assert!(reg.health().contains(Health::FALLBACK));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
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
///
/// # Examples
///
/// ```
/// use selftune_control::{B0Projection, B0Sign};
///
/// let free = B0Projection::new(B0Sign::Free, 0.1)?;
/// assert_eq!(free.sign(), B0Sign::Free);
/// let (mut small, mut large) = (-0.01, -2.0);
/// assert!(free.apply(&mut small));
/// assert_eq!(small, -0.1); // the sign of the estimate is kept
/// assert!(!free.apply(&mut large));
/// assert_eq!(large, -2.0);
/// # Ok::<(), selftune_control::ControlConfigError>(())
/// ```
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
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{B0Projection, B0Sign, ControlConfigError};
    ///
    /// let p = B0Projection::new(B0Sign::Negative, 0.5)?;
    /// assert_eq!((p.sign(), p.min_magnitude()), (B0Sign::Negative, 0.5));
    /// let err = B0Projection::new(B0Sign::Positive, -1.0).unwrap_err();
    /// assert_eq!(err, ControlConfigError::Negative { field: "min_magnitude", value: -1.0 });
    /// let err = B0Projection::new(B0Sign::Free, f64::NAN).unwrap_err();
    /// assert_eq!(err, ControlConfigError::NonFinite { field: "min_magnitude" });
    /// # Ok::<(), selftune_control::ControlConfigError>(())
    /// ```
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
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::B0Projection;
    ///
    /// let p = B0Projection::positive(0.05)?;
    /// let (mut zero, mut right) = (0.0, 0.2);
    /// assert!(p.apply(&mut zero));
    /// assert_eq!(zero, 0.05);
    /// assert!(!p.apply(&mut right));
    /// assert_eq!(right, 0.2);
    /// # Ok::<(), selftune_control::ControlConfigError>(())
    /// ```
    pub fn positive(min_magnitude: T) -> Result<Self, ControlConfigError> {
        Self::new(B0Sign::Positive, min_magnitude)
    }

    /// `b̂₀ ≤ −min_magnitude`.
    ///
    /// # Errors
    ///
    /// As [`new`](Self::new).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::B0Projection;
    ///
    /// let p = B0Projection::negative(0.1)?;
    /// let (mut wrong, mut right) = (0.5, -2.0);
    /// assert!(p.apply(&mut wrong));
    /// assert_eq!(wrong, -0.1);
    /// assert!(!p.apply(&mut right));
    /// assert_eq!(right, -2.0);
    /// assert!(B0Projection::negative(-0.1).is_err());
    /// # Ok::<(), selftune_control::ControlConfigError>(())
    /// ```
    pub fn negative(min_magnitude: T) -> Result<Self, ControlConfigError> {
        Self::new(B0Sign::Negative, min_magnitude)
    }

    /// No projection (the default).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::B0Projection;
    ///
    /// let p = B0Projection::<f64>::none();
    /// assert_eq!(p, B0Projection::default());
    /// for b0 in [-3.0, 0.0, 1e-12] {
    ///     let mut b = b0;
    ///     assert!(!p.apply(&mut b));
    ///     assert_eq!(b, b0);
    /// }
    /// ```
    pub fn none() -> Self {
        Self {
            sign: B0Sign::Free,
            min_magnitude: T::zero(),
        }
    }

    /// The enforced sign.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{B0Projection, B0Sign};
    ///
    /// assert_eq!(B0Projection::positive(0.1)?.sign(), B0Sign::Positive);
    /// assert_eq!(B0Projection::negative(0.1)?.sign(), B0Sign::Negative);
    /// assert_eq!(B0Projection::<f64>::none().sign(), B0Sign::Free);
    /// # Ok::<(), selftune_control::ControlConfigError>(())
    /// ```
    pub fn sign(&self) -> B0Sign {
        self.sign
    }

    /// The minimum magnitude.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::B0Projection;
    ///
    /// assert_eq!(B0Projection::negative(0.2)?.min_magnitude(), 0.2);
    /// assert_eq!(B0Projection::<f64>::none().min_magnitude(), 0.0);
    /// # Ok::<(), selftune_control::ControlConfigError>(())
    /// ```
    pub fn min_magnitude(&self) -> T {
        self.min_magnitude
    }

    /// Projects `b0` in place; returns whether it changed. A NaN `b0` is left
    /// as it is (there is nothing to project; the design's gain guard then
    /// falls back), and is not reported as changed.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{B0Projection, B0Sign};
    ///
    /// let p = B0Projection::new(B0Sign::Free, 0.1)?;
    /// let (mut zero, mut small, mut large) = (0.0, -0.05, 0.3);
    /// assert!(p.apply(&mut zero));
    /// assert_eq!(zero, 0.1); // zero counts as positive
    /// assert!(p.apply(&mut small));
    /// assert_eq!(small, -0.1);
    /// assert!(!p.apply(&mut large));
    /// assert_eq!(large, 0.3);
    /// # Ok::<(), selftune_control::ControlConfigError>(())
    /// ```
    #[inline]
    pub fn apply(&self, b0: &mut T) -> bool {
        if b0.is_nan() {
            // nothing to project: the design's gain guard falls back
            return false;
        }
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
///
/// # Examples
///
/// ```
/// use selftune_control::{WarmUp, WarmUpInput};
///
/// assert_eq!(WarmUp::hold(50, 2.0)?.input(), WarmUpInput::Hold(2.0));
/// match WarmUp::prbs(100, 462.0, 20.0, 5, 7)?.input() {
///     WarmUpInput::Prbs { center, amplitude, hold, seed } => {
///         assert_eq!((center, amplitude, hold, seed), (462.0, 20.0, 5, 7));
///     }
///     other => panic!("not a PRBS: {other:?}"),
/// }
/// # Ok::<(), selftune_control::ControlConfigError>(())
/// ```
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
        /// The seed (a `u64`, as the simulator's seeds); scrambled into the
        /// register's (non-zero) initial state, so that small and nearby seeds
        /// give unrelated sequences.
        seed: u64,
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
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{WarmUp, WarmUpInput};
    ///
    /// let w = WarmUp::<f64>::none();
    /// assert_eq!(w.samples(), 0);
    /// assert_eq!(w.input(), WarmUpInput::Hold(0.0));
    /// assert_eq!(w, WarmUp::default());
    /// ```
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
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{ControlConfigError, WarmUp, WarmUpInput};
    ///
    /// let w = WarmUp::hold(200, 462.0)?;
    /// assert_eq!((w.samples(), w.input()), (200, WarmUpInput::Hold(462.0)));
    /// let err = WarmUp::hold(200, f64::NAN).unwrap_err();
    /// assert_eq!(err, ControlConfigError::NonFinite { field: "warm_up_input" });
    /// # Ok::<(), selftune_control::ControlConfigError>(())
    /// ```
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
    ///
    /// # Examples
    ///
    /// In a regulator the warm-up input alternates between `center ± amplitude`,
    /// each level held `hold` samples:
    ///
    /// ```
    /// use selftune_control::{ControlConfigError, Gmv, SelfTuningRegulator, WarmUp};
    /// use selftune_core::{ArxOrders, Controller};
    /// # use selftune_control::doc_fixture::*; // KnownModel: a known, fixed θ, so the numbers are exact
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .warm_up(WarmUp::prbs(400, 462.0, 20.0, 4, 0x2545_F491)?)
    ///     .build()?;
    /// let u: Vec<f64> = (0..400).map(|_| reg.control(462.0, 0.0)).collect::<Result<_, _>>()?;
    /// assert!(u.chunks(4).all(|level| level.iter().all(|&v| v == level[0])));
    /// assert!(u.contains(&442.0) && u.contains(&482.0));
    /// assert!(u.iter().all(|&v| v == 442.0 || v == 482.0));
    /// let err = WarmUp::prbs(400, 462.0, 20.0, 0, 1).unwrap_err();
    /// assert_eq!(err, ControlConfigError::NotPositive { field: "hold", value: 0.0 });
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn prbs(
        samples: u64,
        center: T,
        amplitude: T,
        hold: u32,
        seed: u64,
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
    ///
    /// # Examples
    ///
    /// The regulator applies the warm-up input for exactly `samples` samples:
    ///
    /// ```
    /// use selftune_control::{Gmv, SelfTuningRegulator, WarmUp};
    /// use selftune_core::{ArxOrders, Controller};
    /// # use selftune_control::doc_fixture::*; // KnownModel: a known, fixed θ, so the numbers are exact
    ///
    /// let w = WarmUp::hold(3, 0.5)?;
    /// assert_eq!(w.samples(), 3);
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .warm_up(w)
    ///     .build()?;
    /// let u: Vec<f64> = (0..4).map(|_| reg.control(1.0, 0.0)).collect::<Result<_, _>>()?;
    /// assert_eq!(u, [0.5, 0.5, 0.5, 2.0]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// The warm-up input.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{WarmUp, WarmUpInput};
    ///
    /// assert_eq!(WarmUp::hold(3, 0.5)?.input(), WarmUpInput::Hold(0.5));
    /// assert!(matches!(WarmUp::prbs(3, 0.5, 0.1, 1, 9)?.input(), WarmUpInput::Prbs { hold: 1, .. }));
    /// # Ok::<(), selftune_control::ControlConfigError>(())
    /// ```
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
    pub(crate) fn new(seed: u64) -> Self {
        // The seed is scrambled (a multiplication by an odd 64-bit constant,
        // a bijection, then its top 31 bits): used as the register directly,
        // a small seed such as 1 starts with 27 equal levels and excites
        // nothing for the first 27 holds.
        // (`seed + 1` wraps only for `u64::MAX`, which then scrambles as 0;
        // seeds below 2³² give the sequences of the former `u32` seed)
        let mixed = seed.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let s = (mixed >> 33) as u32 & 0x7FFF_FFFF;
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
    fn small_seeds_start_exciting_at_once() {
        // Unscrambled, seed 1 started with 27 equal levels and seed 7 with 25.
        for seed in 0..256 {
            let mut p = Prbs::new(seed);
            let first: alloc::vec::Vec<bool> = (0..12).map(|_| p.next(1)).collect();
            assert!(
                first.contains(&true) && first.contains(&false),
                "seed {seed}: the first 12 levels are all equal"
            );
        }
    }

    #[test]
    fn nan_b0_is_left_for_the_design() {
        for p in [
            B0Projection::none(),
            B0Projection::positive(0.1).unwrap(),
            B0Projection::negative(0.1).unwrap(),
        ] {
            let mut b0 = f64::NAN;
            assert!(!p.apply(&mut b0));
            assert!(b0.is_nan());
        }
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
