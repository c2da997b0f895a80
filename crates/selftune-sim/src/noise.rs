//! Seeded excitation noise and the PRBS identification input.
//!
//! **Noise.** The seed excites its loop with "a stochastic noise with variance
//! σ² = 0.01". [`NoiseSpec`] is given the standard deviation σ (as
//! `selftune_plants::ArxPlant::with_noise` and `rand_distr::Normal` are; a
//! scenario file's `[noise] variance` is converted with `√` when read) and
//! draws one Gaussian sample `n_k ~ N(0, σ²)` per
//! sample interval from a `ChaCha8Rng` seeded with `seed`, held over the
//! interval, and adds it either to the plant input (the plant receives
//! `u_k + n_k` and the controller is told exactly that through
//! `Controller::applied`) or to the measurement (the controller sees
//! `y_k + n_k`; the recorded `output` stays the plant's).
//!
//! **PRBS.** [`PrbsSpec`] is a maximal-length pseudo-random binary sequence
//! from an `order`-bit Fibonacci linear-feedback shift register: period
//! `2^order − 1` holds, each of `hold` samples, values `±amplitude`. It is
//! added to the input (around the operating point in an open-loop
//! identification run, or as a probing signal in closed loop). Like the
//! regulator's warm-up PRBS (`selftune_control::WarmUp::prbs`) it counts in
//! samples with a `u64` seed; a scenario file gives the hold in seconds and
//! it is converted once, checked to be a whole number of samples.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::SimError;

/// Where the excitation noise enters the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum NoiseEntry {
    /// Added to the plant input (the controller is told the noisy input it applied).
    #[default]
    Input,
    /// Added to the measurement the controller sees.
    Measurement,
}

/// A seeded white Gaussian noise of standard deviation σ.
///
/// # Examples
///
/// ```
/// use selftune_sim::{NoiseEntry, NoiseSpec};
///
/// let spec = NoiseSpec::with_std_dev(0.1, 7, NoiseEntry::Input).unwrap(); // σ² = 0.01
/// let mut a = spec.source();
/// let mut b = spec.source();
/// assert_eq!(a.sample(), b.sample()); // same seed, same sequence
/// assert!(NoiseSpec::with_std_dev(-1.0, 7, NoiseEntry::Input).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseSpec {
    std_dev: f64,
    seed: u64,
    entry: NoiseEntry,
}

impl NoiseSpec {
    /// Noise of standard deviation `std_dev` (σ, in the unit of the signal it enters).
    ///
    /// # Errors
    ///
    /// [`SimError::InvalidSetting`] naming `std_dev` if it is negative or not finite.
    pub fn with_std_dev(std_dev: f64, seed: u64, entry: NoiseEntry) -> Result<Self, SimError> {
        if !(std_dev >= 0.0 && std_dev.is_finite()) {
            return Err(SimError::setting(
                "std_dev",
                "must be finite and non-negative",
            ));
        }
        Ok(Self {
            std_dev,
            seed,
            entry,
        })
    }

    /// σ.
    pub fn std_dev(&self) -> f64 {
        self.std_dev
    }
    /// The seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }
    /// Where it enters.
    pub fn entry(&self) -> NoiseEntry {
        self.entry
    }
    /// The same noise with another seed.
    #[must_use]
    pub fn with_seed(self, seed: u64) -> Self {
        Self { seed, ..self }
    }

    /// A fresh generator at the start of the sequence.
    pub fn source(&self) -> NoiseSource {
        NoiseSource {
            rng: ChaCha8Rng::seed_from_u64(self.seed),
            // σ is finite and non-negative: `Normal::new` cannot fail.
            normal: Normal::new(0.0, self.std_dev).ok(),
        }
    }
}

/// The running generator of a [`NoiseSpec`].
#[derive(Debug, Clone)]
pub struct NoiseSource {
    rng: ChaCha8Rng,
    normal: Option<Normal<f64>>,
}

impl NoiseSource {
    /// The next sample.
    pub fn sample(&mut self) -> f64 {
        match &self.normal {
            Some(n) => n.sample(&mut self.rng),
            None => 0.0,
        }
    }
}

/// Feedback taps (1-based, counted from the output end) of maximal-length
/// Fibonacci LFSRs, for orders 2 to 20.
const TAPS: [&[u32]; 19] = [
    &[2, 1],
    &[3, 2],
    &[4, 3],
    &[5, 3],
    &[6, 5],
    &[7, 6],
    &[8, 6, 5, 4],
    &[9, 5],
    &[10, 7],
    &[11, 9],
    &[12, 11, 10, 4],
    &[13, 12, 11, 8],
    &[14, 13, 12, 2],
    &[15, 14],
    &[16, 15, 13, 4],
    &[17, 14],
    &[18, 11],
    &[19, 18, 17, 14],
    &[20, 17],
];

/// A maximal-length PRBS of `±amplitude` switching every `hold` samples.
///
/// # Examples
///
/// The identification input of the paper job: ±5 V held 5 samples (50 ms at
/// `Ts` = 10 ms).
///
/// ```
/// use selftune_sim::PrbsSpec;
///
/// let prbs = PrbsSpec::new(5.0, 5, 1).unwrap();
/// let mut g = prbs.generator();
/// let v0 = g.value(0);
/// assert!(v0 == 5.0 || v0 == -5.0);
/// assert_eq!(g.value(4), v0); // held for 5 samples
/// assert_eq!(prbs.period(), 2047 * 5);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrbsSpec {
    amplitude: f64,
    hold: u32,
    order: u32,
    seed: u64,
    start: u64,
    end: u64,
}

impl PrbsSpec {
    /// A PRBS of order 11 (period 2047 holds of `hold` samples) from the
    /// first sample on; `seed` picks the register's initial state.
    ///
    /// # Errors
    ///
    /// [`SimError::InvalidSetting`] naming `amplitude` (negative or not finite)
    /// or `hold` (zero).
    pub fn new(amplitude: f64, hold: u32, seed: u64) -> Result<Self, SimError> {
        if !(amplitude >= 0.0 && amplitude.is_finite()) {
            return Err(SimError::setting(
                "amplitude",
                "must be finite and non-negative",
            ));
        }
        if hold == 0 {
            return Err(SimError::setting("hold", "must be at least one sample"));
        }
        Ok(Self {
            amplitude,
            hold,
            order: 11,
            seed,
            start: 0,
            end: u64::MAX,
        })
    }

    /// The register length (2 to 20): the period is `2^order − 1` holds.
    ///
    /// # Errors
    ///
    /// [`SimError::InvalidSetting`] naming `order` outside 2..=20.
    pub fn with_order(self, order: u32) -> Result<Self, SimError> {
        if !(2..=20).contains(&order) {
            return Err(SimError::setting("order", "must be between 2 and 20"));
        }
        Ok(Self { order, ..self })
    }

    /// Active only for the samples `start ≤ k < end` (zero outside); the
    /// first hold starts at `start`.
    ///
    /// # Errors
    ///
    /// [`SimError::InvalidSetting`] naming `end` unless `start < end`.
    pub fn with_window(self, start: u64, end: u64) -> Result<Self, SimError> {
        if end <= start {
            return Err(SimError::setting("end", "must be after `start`"));
        }
        Ok(Self { start, end, ..self })
    }

    /// The amplitude.
    pub fn amplitude(&self) -> f64 {
        self.amplitude
    }
    /// The hold, in samples.
    pub fn hold(&self) -> u32 {
        self.hold
    }
    /// The register length.
    pub fn order(&self) -> u32 {
        self.order
    }
    /// The period of the sequence, in samples.
    pub fn period(&self) -> u64 {
        ((1u64 << self.order) - 1) * u64::from(self.hold)
    }

    /// A generator at the start of the sequence.
    pub fn generator(&self) -> Prbs {
        let mask = (1u32 << self.order) - 1;
        let mut state =
            (rand::Rng::random::<u32>(&mut ChaCha8Rng::seed_from_u64(self.seed))) & mask;
        if state == 0 {
            state = 1;
        }
        Prbs {
            spec: *self,
            taps: TAPS[(self.order - 2) as usize],
            state,
            index: 0,
        }
    }
}

/// The running generator of a [`PrbsSpec`]; query it at non-decreasing samples.
#[derive(Debug, Clone)]
pub struct Prbs {
    spec: PrbsSpec,
    taps: &'static [u32],
    state: u32,
    index: u64,
}

impl Prbs {
    fn shift(&mut self) {
        let n = self.spec.order;
        let bit = self
            .taps
            .iter()
            .fold(0, |acc, &t| acc ^ (self.state >> (n - t)));
        self.state = (self.state >> 1) | ((bit & 1) << (n - 1));
    }

    /// The current bit (`true` for `+amplitude`).
    pub fn bit(&self) -> bool {
        self.state & 1 == 1
    }

    /// The value at sample `k`; samples must not decrease between calls.
    pub fn value(&mut self, k: u64) -> f64 {
        let s = self.spec;
        if k < s.start || k >= s.end {
            return 0.0;
        }
        let j = (k - s.start) / u64::from(s.hold);
        while self.index < j {
            self.shift();
            self.index += 1;
        }
        if self.bit() {
            s.amplitude
        } else {
            -s.amplitude
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_order_has_maximal_period() {
        for order in 2..=16u32 {
            let spec = PrbsSpec::new(1.0, 1, 3).unwrap().with_order(order).unwrap();
            let mut g = spec.generator();
            let start = g.state;
            let mut n = 0u64;
            loop {
                g.shift();
                n += 1;
                if g.state == start {
                    break;
                }
                assert!(n < 1 << 17);
            }
            assert_eq!(n, (1u64 << order) - 1, "order {order}");
        }
    }

    #[test]
    fn prbs_is_balanced_and_windowed() {
        let spec = PrbsSpec::new(5.0, 5, 9).unwrap().with_order(7).unwrap();
        let mut g = spec.generator();
        let ones = (0..127).filter(|&j| g.value(j * 5 + 1) > 0.0).count();
        // a maximal-length sequence has 2^(n−1) ones per period
        assert_eq!(ones, 64);
        let w = spec.with_window(100, 200).unwrap();
        let mut g = w.generator();
        assert_eq!(g.value(50), 0.0);
        assert_eq!(g.value(100).abs(), 5.0);
        assert_eq!(g.value(200), 0.0);
        assert!(spec.with_order(1).is_err());
        assert!(spec.with_window(3, 3).is_err());
        assert!(PrbsSpec::new(1.0, 0, 1).is_err());
    }

    #[test]
    fn noise_has_the_requested_variance() {
        let spec = NoiseSpec::with_std_dev(0.1, 42, NoiseEntry::Measurement).unwrap();
        let mut s = spec.source();
        let n = 40_000;
        let xs: Vec<f64> = (0..n).map(|_| s.sample()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        assert!(mean.abs() < 3e-3, "mean {mean}");
        assert!((var - 0.01).abs() < 5e-4, "variance {var}");
        let mut z = NoiseSpec::with_std_dev(0.0, 1, NoiseEntry::Input)
            .unwrap()
            .source();
        assert_eq!(z.sample(), 0.0);
    }
}
