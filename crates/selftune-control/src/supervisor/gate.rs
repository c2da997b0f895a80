//! The outlier gate on the prediction error `ε_t = y_t − ŷ_t` (a Hampel
//! filter with a block-recomputed scale), and the burst detector built on it.
//!
//! # The maths
//!
//! The last `N` prediction errors (all of them, gated or not) are kept in a
//! ring. Every `N` samples (a block) their median `m` and median absolute
//! deviation `MAD = med |ε_i − m|` are computed (two selections, `O(N)`), and
//! `σ = 1.4826·MAD` is the robust scale (for Gaussian errors `σ` estimates
//! the standard deviation; the median ignores up to half the window, so a
//! spike or a transient shorter than `N/2` samples does not move it). When
//! no burst is in force, `(m, σ)` become the **nominal** centre and scale
//! `(m₀, σ₀)`, floored at `σ_min` (a lasting shift of the error's level
//! longer than `N/2` samples is so learnt as the new centre). Before the
//! first block nothing is gated.
//!
//! A sample is an **outlier** when `|ε_t − m₀| > k·σ₀`. With the default
//! `k = 5` a Gaussian error is an outlier with probability `5.7·10⁻⁷` (one
//! sample in 29 min at 100 Hz); a false gate costs one sample's measurement
//! replaced by the prediction and one skipped update.
//!
//! - An outlier at the head of a run of at most `max_run` consecutive
//!   outliers (default 1: an isolated one) is **gated**: the laws get `ŷ_t`
//!   and the estimator skips the update. The next outlier of the run passes
//!   through: a step of the plant or the load is a lasting change, and the
//!   law must see it. With [`GateConfig::restore`] the supervisor then puts
//!   the gated measurements back into the adaptive law's history
//!   ([`Controller::revise_measurement`](selftune_core::Controller::revise_measurement)).
//! - A **burst** begins when two outliers of opposite signs fall within
//!   `span` samples of each other (default 4), the new one at least a
//!   quarter of the previous same-signed lobe's peak ([`BURST_LOBE_RATIO`]:
//!   a zero-mean noise has lobes of one size; a damped transient's second
//!   lobe is far smaller — on the DWIG's +10 % torque step the innovation
//!   is 0.108 V, then −0.015 V), or when more than `N/2` of
//!   the last `N` samples are outliers with both signs present (each sign at
//!   least a quarter of them: the window's robust scale has risen above
//!   `k·σ₀`, the MAD's breakdown at a half). Both say the errors are a
//!   zero-mean noise, not the one-signed transient of a load step, nor an
//!   isolated spike. The first rule finds a white burst of `σ ≫ k·σ₀` within
//!   2–3 samples (the bare loop's excursion under such a burst peaks within
//!   0.1 s: `docs/control.md`). The burst ends when fewer than `N/4` of the
//!   last `N` samples are outliers, or at a block whose robust scale is at
//!   most `2σ₀` (the centre may have moved). While it lasts the nominal
//!   centre and scale are frozen.
//!
//! The per-sample cost is a ring write, two bit masks and one comparison;
//! the block's selections are amortized over its `N` samples.

use alloc::vec;
use alloc::vec::Vec;

use crate::defaults;

/// The longest run of gated outliers (`gate_max_run`) the supervisor accepts.
pub const MAX_GATED_RUN: usize = 64;

/// Two opposite lobes of outliers are a burst's only if the new one is at
/// least `1/BURST_LOBE_RATIO` of the previous one's peak (see the module).
pub const BURST_LOBE_RATIO: f64 = 4.0;

/// `1/Φ⁻¹(3/4)`: the MAD of a Gaussian times this is its standard deviation.
pub const MAD_TO_SIGMA: f64 = 1.482_602_218_505_602;

/// The gate's settings (see the [module](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GateConfig {
    /// The window `N` of prediction errors, samples (2 … 64).
    pub window: usize,
    /// The threshold `k` on `|ε − m₀|/σ₀`.
    pub threshold: f64,
    /// The longest run of consecutive outliers that is gated.
    pub max_run: u32,
    /// The smallest nominal scale `σ_min` (output unit).
    pub scale_floor: f64,
    /// Two outliers of opposite signs within this many samples begin a burst.
    pub span: u32,
    /// Whether the gated measurements of a run of outliers that outlives
    /// `max_run` (a lasting change) go back into the adaptive law's history
    /// ([`Controller::revise_measurement`](selftune_core::Controller::revise_measurement)).
    pub restore: bool,
}

impl Default for GateConfig {
    fn default() -> Self {
        Self {
            window: defaults::GATE_WINDOW,
            threshold: defaults::GATE_THRESHOLD,
            max_run: defaults::GATE_MAX_RUN,
            scale_floor: defaults::GATE_SCALE_FLOOR,
            span: defaults::GATE_BURST_SPAN,
            restore: defaults::GATE_RESTORE,
        }
    }
}

impl GateConfig {
    pub(crate) fn validate(&self) -> Result<(), crate::ControlConfigError> {
        if self.max_run as usize > MAX_GATED_RUN {
            return Err(crate::ControlConfigError::OutOfRange {
                field: "gate_max_run",
                range: "0 … 64",
                value: f64::from(self.max_run),
            });
        }
        if !(2..=64).contains(&self.window) {
            return Err(crate::ControlConfigError::NotPositive {
                field: "gate_window (2 … 64)",
                value: self.window as f64,
            });
        }
        for (field, value) in [
            ("gate_threshold", self.threshold),
            ("gate_scale_floor", self.scale_floor),
        ] {
            if !(value > 0.0 && value.is_finite()) {
                return Err(crate::ControlConfigError::NotPositive { field, value });
            }
        }
        Ok(())
    }
}

/// What the gate decided for one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GateVerdict {
    /// The measurement is used.
    Pass,
    /// An isolated outlier: the prediction replaces it, the update is skipped.
    Gated,
    /// A noise burst is in force; the value is this sample's Huber weight
    /// `min(1, k·σ₀/|ε − m₀|)`.
    Burst(f64),
}

/// The outlier gate and burst detector (see the [module](self)).
#[derive(Debug, Clone)]
pub struct OutlierGate {
    config: GateConfig,
    ring: Vec<f64>,
    scratch: Vec<f64>,
    pos: usize,
    seen: u64,
    /// Bit `i` of the ring position: an outlier above / below the centre.
    above: u64,
    below: u64,
    run: u32,
    /// The sign of the last outlier (0: none yet), the samples since it, and
    /// the largest `|ε − m₀|` of the outliers since the sign last changed.
    last_sign: i8,
    since_outlier: u32,
    lobe_peak: f64,
    median: f64,
    mad: f64,
    nominal: Option<(f64, f64)>,
    burst: bool,
}

impl OutlierGate {
    /// A gate with `config` (validated by the supervisor).
    pub fn new(config: GateConfig) -> Self {
        let n = config.window;
        Self {
            config,
            ring: vec![0.0; n],
            scratch: vec![0.0; n],
            pos: 0,
            seen: 0,
            above: 0,
            below: 0,
            run: 0,
            last_sign: 0,
            since_outlier: u32::MAX,
            lobe_peak: 0.0,
            median: f64::NAN,
            mad: f64::NAN,
            nominal: None,
            burst: false,
        }
    }

    /// The settings.
    pub fn config(&self) -> &GateConfig {
        &self.config
    }

    /// The median of the last complete block's window (NaN before one).
    pub fn median(&self) -> f64 {
        self.median
    }

    /// The MAD of the last complete block's window (NaN before one).
    pub fn mad(&self) -> f64 {
        self.mad
    }

    /// The nominal centre and scale `(m₀, σ₀)`, once learnt.
    pub fn nominal(&self) -> Option<(f64, f64)> {
        self.nominal
    }

    /// Whether a burst is in force.
    pub fn in_burst(&self) -> bool {
        self.burst
    }

    /// The number of consecutive outliers ending with the last observed
    /// sample (0: it was no outlier).
    pub fn run(&self) -> u32 {
        self.run
    }

    /// The number of outliers among the last `N` samples.
    pub fn outliers_in_window(&self) -> u32 {
        (self.above | self.below).count_ones()
    }

    /// Forgets everything (back to construction).
    pub fn reset(&mut self) {
        *self = Self::new(self.config);
    }

    /// Takes this sample's prediction error `e = y − ŷ` (finite) and decides.
    #[inline]
    pub fn observe(&mut self, e: f64) -> GateVerdict {
        let n = self.config.window;
        let bit = 1u64 << self.pos;
        self.above &= !bit;
        self.below &= !bit;
        self.ring[self.pos] = e;
        let mut outlier = false;
        let mut weight = 1.0;
        let mut flip = false;
        if let Some((m0, s0)) = self.nominal {
            let d = e - m0;
            let limit = self.config.threshold * s0;
            if d.abs() > limit {
                outlier = true;
                weight = limit / d.abs();
                let sign = if d > 0.0 {
                    self.above |= bit;
                    1
                } else {
                    self.below |= bit;
                    -1
                };
                let size = d.abs();
                if self.last_sign == sign {
                    self.lobe_peak = self.lobe_peak.max(size);
                } else {
                    flip = self.last_sign == -sign
                        && self.since_outlier < self.config.span
                        && size * BURST_LOBE_RATIO >= self.lobe_peak;
                    self.lobe_peak = size;
                }
                self.last_sign = sign;
                self.since_outlier = 0;
            }
        }
        if !outlier {
            self.since_outlier = self.since_outlier.saturating_add(1);
        }
        self.run = if outlier { self.run + 1 } else { 0 };
        let count = self.outliers_in_window() as usize;
        if self.burst {
            if 4 * count < n {
                self.burst = false;
            }
        } else {
            let (up, down) = (
                self.above.count_ones() as usize,
                self.below.count_ones() as usize,
            );
            if flip || (2 * count > n && 4 * up >= count && 4 * down >= count) {
                self.burst = true;
            }
        }
        self.pos += 1;
        self.seen += 1;
        if self.pos == n {
            self.pos = 0;
            self.block();
        }
        if self.burst {
            GateVerdict::Burst(weight)
        } else if outlier && self.run <= self.config.max_run {
            GateVerdict::Gated
        } else {
            GateVerdict::Pass
        }
    }

    /// A block is complete: the window's median and MAD, and the nominal
    /// centre and scale outside a burst.
    #[inline(never)]
    fn block(&mut self) {
        self.scratch.copy_from_slice(&self.ring);
        let median = median_in(&mut self.scratch);
        for (s, &e) in self.scratch.iter_mut().zip(&self.ring) {
            *s = (e - median).abs();
        }
        let mad = median_in(&mut self.scratch);
        self.median = median;
        self.mad = mad;
        if let (true, Some((_, s0))) = (self.burst, self.nominal) {
            // the window's scale is back to twice the nominal one at most:
            // the burst is over whatever the centre (a shift of the error's
            // level is no burst)
            if MAD_TO_SIGMA * mad <= 2.0 * s0 {
                self.burst = false;
            }
        }
        if !self.burst && median.is_finite() && mad.is_finite() {
            let s = (MAD_TO_SIGMA * mad).max(self.config.scale_floor);
            self.nominal = Some((median, s));
        }
    }
}

/// The median of `v` (the mean of the two middle values for an even length),
/// reordering `v`; NaN for an empty slice.
pub(crate) fn median_in(v: &mut [f64]) -> f64 {
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    let (_, hi, _) = v.select_nth_unstable_by(n / 2, f64::total_cmp);
    let hi = *hi;
    if n % 2 == 1 {
        return hi;
    }
    // the largest of the lower half
    let lo = v[..n / 2].iter().copied().fold(f64::NEG_INFINITY, f64::max);
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sort-based median, written independently of `median_in`.
    fn sorted_median(v: &[f64]) -> f64 {
        let mut s = v.to_vec();
        s.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let n = s.len();
        if n % 2 == 1 {
            s[n / 2]
        } else {
            (s[n / 2 - 1] + s[n / 2]) / 2.0
        }
    }

    /// A deterministic pseudo-random sequence in (−1, 1).
    fn noise(k: u64) -> f64 {
        let x = k
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((x >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn the_mad_is_the_sorted_median_of_the_absolute_deviations() {
        for n in [7usize, 32, 64] {
            let mut g = OutlierGate::new(GateConfig {
                window: n,
                ..GateConfig::default()
            });
            let mut last = Vec::new();
            for k in 0..(3 * n as u64) {
                let e = 0.1 * noise(k) + if k % 17 == 0 { 5.0 } else { 0.0 };
                g.observe(e);
                last.push(e);
            }
            let w = &last[last.len() - n..];
            let med = sorted_median(w);
            let dev: Vec<f64> = w.iter().map(|e| (e - med).abs()).collect();
            assert_eq!(g.median(), med, "n = {n}");
            assert_eq!(g.mad(), sorted_median(&dev), "n = {n}");
            let (m0, s0) = g.nominal().unwrap();
            assert_eq!((m0, s0), (med, MAD_TO_SIGMA * sorted_median(&dev)));
        }
    }

    #[test]
    fn an_isolated_outlier_is_gated_a_step_passes_and_a_burst_is_found() {
        let mut g = OutlierGate::new(GateConfig::default());
        let n = GateConfig::default().window as u64;
        let mut k = 0;
        let mut step = |g: &mut OutlierGate, extra: f64| {
            k += 1;
            g.observe(0.01 * noise(k) + extra)
        };
        for _ in 0..n {
            assert_eq!(step(&mut g, 0.0), GateVerdict::Pass, "nothing learnt yet");
        }
        assert!(g.nominal().is_some());
        assert_eq!(step(&mut g, 20.0), GateVerdict::Gated);
        assert_eq!(step(&mut g, 0.0), GateVerdict::Pass);
        // a lasting one-signed change: the first sample gated, the rest pass,
        // and no burst (one sign only)
        assert_eq!(step(&mut g, 1.0), GateVerdict::Gated);
        for _ in 0..n {
            assert_eq!(step(&mut g, 1.0), GateVerdict::Pass);
        }
        assert!(!g.in_burst());
        // back to zero mean, then a zero-mean burst of σ ≈ 1: found within
        // N/2 + a few samples
        for _ in 0..3 * n {
            step(&mut g, 0.0);
        }
        let mut found = None;
        for i in 0..n {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            if let GateVerdict::Burst(w) = step(&mut g, sign * (1.0 + noise(i))) {
                assert!(w > 0.0 && w <= 1.0);
                found.get_or_insert(i);
            }
        }
        let found = found.expect("a burst");
        assert!(found <= n / 2 + 4, "found after {found} samples");
        // it ends once the window is mostly clean again
        let mut ended = None;
        for i in 0..2 * n {
            if step(&mut g, 0.0) == GateVerdict::Pass && ended.is_none() {
                ended = Some(i);
            }
        }
        let ended = ended.expect("the burst ends");
        assert!(ended >= n / 2 && ended <= n, "ended after {ended}");
    }

    #[test]
    fn median_in_handles_even_and_odd_lengths() {
        assert_eq!(median_in(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median_in(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median_in(&mut []).is_nan());
    }
}
