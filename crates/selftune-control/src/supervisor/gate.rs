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
//!   0.1 s: `docs/control.md`). The burst ends when fewer than a quarter
//!   of the samples since it began (the last `N` at most, and at least
//!   `span`) are outliers, or at a block whose robust scale is at most
//!   `2σ₀` (the centre may have moved). While it lasts the nominal centre
//!   and scale are frozen.
//!
//! `σ₀`'s floor is the larger of `σ_min` and what the supervisor learnt
//! ([`OutlierGate::raise_floor`]: with `learn_floor`, the root of the mean
//! `(y − w)²` over its learning samples — the output's own fault-free
//! spread). A prediction error inside the output's spread costs no
//! regulation; on the DWIG loop the model's one-step errors are about
//! 0.2 mV and `k·σ_min` is 5 mV, so a plant drift (the R_c ramp's 7 mV
//! error bias) was an outlier run after run; with the learnt floor the
//! threshold is about 0.2 V.
//!
//! # Confirmation (analytical redundancy)
//!
//! A spike and the first sample of a step are the same observation on `y`
//! alone. The plant's other outputs tell them apart: a fault of the sensor
//! moves only its own reading, a real change of the output moves the
//! physically coupled outputs in the same sample. With
//! [`GateConfig::confirm`] (bit `i`: `outputs[i]` of
//! [`Controller::control_with_outputs`](selftune_core::Controller::control_with_outputs))
//! each channel's sample-to-sample change `Δx_t = x_t − x_{t−1}` is kept in
//! a ring of `N` beside the errors; every `N` samples one channel in turn
//! (each one every `N·channels` samples) renews its median `m_c` and scale
//! `s_c = max(1.4826·MAD, floor)` from its last `N` changes, the floor
//! [`CONFIRM_RELATIVE_FLOOR`]`·|x|` (at least [`CONFIRM_ABSOLUTE_FLOOR`]:
//! it guards only a channel that does not move at all — the DWIG's
//! fault-free relative scales are 2·10⁻⁵ to 10⁻²). A channel **sees** a
//! sample when `|Δx_t − m_c| > k·s_c` (the same `k`). Then:
//!
//! - an outlier of `ε` at the **head** of its run (its first sample,
//!   outside a burst) that a channel sees is **confirmed**: it and the rest
//!   of its run pass at once ([`GateVerdict::Confirmed`]). Only the head
//!   can be confirmed: from the second sample on, the channels show the
//!   laws' answer to the first too (an input move moves the excitation
//!   current in the same sample), and a noise burst confirmed itself that
//!   way;
//! - an **unconfirmed** outlier is a fault of the sensor
//!   ([`GateVerdict::Clipped`]): the laws get `ŷ + m₀ ± c·σ₀`
//!   ([`GateConfig::clip`], `c = 1`: a typical error's worth, Huber's ψ
//!   at one σ), the estimator skips the update, while its unconfirmed run
//!   is at most `unconfirmed_run` (default `span`, so that a burst is
//!   found before its samples reach the laws) or a burst is in force; an
//!   unconfirmed run longer than that passes (a lasting change no channel
//!   saw). `c = 0` (the prediction alone) left the laws blind through a
//!   burst and the campaign's noise, NaN, quantization and intermittent
//!   runs went to 196 V; `c = k` let each clipped sample move the input by
//!   a 5σ answer, whose echo in the channels confirmed the noise burst.
//!
//! Without channel data (no channels, [`Controller::control`](selftune_core::Controller::control)
//! instead of `control_with_outputs`, no learnt channel scale yet) the gate
//! decides on `ε` alone, as above. The gate knows no other cause of a
//! prediction error: a model far from the plant makes a reference step's
//! errors unconfirmed outliers too, and the estimator then skips the
//! samples it needs (the DWIG campaign's model is identified first).
//!
//! The per-sample cost is a ring write, two bit masks and one comparison,
//! plus a subtraction, a ring write and one comparison per channel; the
//! blocks' selections are amortized over their `N` samples.

use alloc::vec;
use alloc::vec::Vec;

use crate::defaults;

/// An outlier of this sample: its Huber weight `kσ₀/|ε − m₀|`, its clipped
/// innovation `m₀ ± min(clip, k)·σ₀`, and whether it flips a lobe's sign.
#[derive(Debug, Clone, Copy)]
struct Outlier {
    weight: f64,
    clipped: f64,
    flip: bool,
}

/// The longest run of gated outliers (`gate_max_run`) the supervisor accepts.
pub const MAX_GATED_RUN: usize = 64;

/// Confirmation channels are `outputs[i]` with `i` below this (the bits of
/// [`GateConfig::confirm`]).
pub const MAX_CONFIRM_OUTPUT: usize = 32;

/// Two opposite lobes of outliers are a burst's only if the new one is at
/// least `1/BURST_LOBE_RATIO` of the previous one's peak (see the module).
pub const BURST_LOBE_RATIO: f64 = 4.0;

/// The floor of a confirmation channel's scale relative to its level `|x|`
/// (see the [module](self), "Confirmation").
pub const CONFIRM_RELATIVE_FLOOR: f64 = 1e-9;

/// The absolute floor of a confirmation channel's scale (channel unit).
pub const CONFIRM_ABSOLUTE_FLOOR: f64 = 1e-12;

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
    /// The **confirmation channels** (see the [module](self), "Confirmation"):
    /// bit `i` set makes `outputs[i]` of
    /// [`Controller::control_with_outputs`](selftune_core::Controller::control_with_outputs)
    /// one (indices below [`MAX_CONFIRM_OUTPUT`]). `0`, the default: none,
    /// and the gate decides on the prediction error alone (`max_run`).
    pub confirm: u32,
    /// With confirmation channels: the longest run of **unconfirmed**
    /// outliers whose innovation is clipped outside a noise burst (inside
    /// one, every unconfirmed outlier is). After it the run passes: a
    /// lasting change no channel saw.
    pub unconfirmed_run: u32,
    /// With confirmation channels: the innovation an unconfirmed outlier
    /// passes to the laws, `m₀ ± c·σ₀`, in units of `σ₀` (at most the
    /// threshold `k`; `0`: the prediction `ŷ + m₀` replaces the
    /// measurement).
    pub clip: f64,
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
            confirm: 0,
            unconfirmed_run: defaults::GATE_UNCONFIRMED_RUN,
            clip: defaults::GATE_CLIP,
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
        if self.unconfirmed_run as usize > MAX_GATED_RUN {
            return Err(crate::ControlConfigError::OutOfRange {
                field: "gate_unconfirmed_run",
                range: "0 … 64",
                value: f64::from(self.unconfirmed_run),
            });
        }
        if !(self.clip >= 0.0 && self.clip.is_finite()) {
            return Err(crate::ControlConfigError::NotPositive {
                field: "gate_clip (0 or more)",
                value: self.clip,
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
    /// An outlier a confirmation channel saw change in the same sample: a
    /// real change of the plant, used at once.
    Confirmed,
    /// An outlier no confirmation channel saw (a sensor fault): the laws get
    /// the prediction plus this innovation, `m₀ ± c·σ₀` (`c` =
    /// [`GateConfig::clip`]); the update is skipped.
    Clipped(f64),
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
    /// The confirmation channels, and the position in their rings.
    channels: Vec<Channel>,
    channel_pos: usize,
    /// The run of consecutive unconfirmed outliers ending with the last
    /// observed sample.
    unconfirmed: u32,
    /// Whether a sample of the current run of outliers was confirmed.
    run_confirmed: bool,
    /// The samples since the burst in force began.
    burst_age: u32,
    /// The floor of `σ₀` the supervisor learnt (0: none yet).
    learnt_floor: f64,
    /// The channel whose scale the next channel block renews.
    channel_turn: usize,
}

/// The ring bits of the last `m` positions ending at `pos` (inclusive) of a
/// ring of `n ≤ 64` positions.
#[inline]
fn last_bits(pos: usize, m: usize, n: usize) -> u64 {
    let ones = |k: usize| if k >= 64 { u64::MAX } else { (1u64 << k) - 1 };
    if m >= n {
        return ones(n);
    }
    let start = (pos + n + 1 - m) % n;
    if start + m <= n {
        ones(m) << start
    } else {
        (ones(n - start) << start) | ones(m - (n - start))
    }
}

/// One confirmation channel: its last reading, the ring of its
/// sample-to-sample changes and their nominal centre and scale.
#[derive(Debug, Clone)]
struct Channel {
    index: usize,
    last: f64,
    ring: Vec<f64>,
    nominal: Option<(f64, f64)>,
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
            channels: (0..MAX_CONFIRM_OUTPUT)
                .filter(|i| config.confirm & (1 << i) != 0)
                .map(|index| Channel {
                    index,
                    last: f64::NAN,
                    ring: vec![0.0; n],
                    nominal: None,
                })
                .collect(),
            channel_pos: 0,
            unconfirmed: 0,
            run_confirmed: false,
            burst_age: 0,
            learnt_floor: 0.0,
            channel_turn: 0,
        }
    }

    /// Raises the floor of the nominal scale `σ₀` to `floor` (output unit)
    /// when it is above `scale_floor`, from the next block on and for the
    /// nominal in force: the supervisor's learnt floor (the output's own
    /// fault-free spread, [`SupervisorConfig::learn_floor`](super::SupervisorConfig::learn_floor)).
    /// A non-finite or non-positive `floor` is ignored.
    pub fn raise_floor(&mut self, floor: f64) {
        if floor.is_finite() && floor > 0.0 {
            self.learnt_floor = floor;
            if let Some((_, s)) = &mut self.nominal {
                *s = s.max(floor);
            }
        }
    }

    /// The nominal centre and scale of the sample-to-sample change of the
    /// confirmation channel `outputs[index]`, once learnt.
    pub fn channel_nominal(&self, index: usize) -> Option<(f64, f64)> {
        self.channels
            .iter()
            .find(|c| c.index == index)
            .and_then(|c| c.nominal)
    }

    /// Takes this sample's plant outputs (the slice of
    /// [`Controller::control_with_outputs`](selftune_core::Controller::control_with_outputs)),
    /// before [`observe`](Self::observe), and says whether a confirmation
    /// channel changed by an outlier: `|Δx − m_c| > k·s_c` for at least one
    /// (see the [module](self)). `None` without confirmation channels, or
    /// when no channel has a learnt scale and a finite change this sample
    /// (then the gate decides as without channels).
    #[inline]
    pub fn observe_outputs(&mut self, outputs: &[f64]) -> Option<bool> {
        if self.channels.is_empty() {
            return None;
        }
        let k = self.config.threshold;
        let pos = self.channel_pos;
        let mut seen = false;
        let mut confirmed = false;
        for c in &mut self.channels {
            let x = outputs.get(c.index).copied().unwrap_or(f64::NAN);
            let d = x - c.last;
            c.last = x;
            // a missing or non-finite reading: no change recorded
            c.ring[pos] = if d.is_finite() { d } else { 0.0 };
            if let (true, Some((m, s))) = (d.is_finite(), c.nominal) {
                seen = true;
                confirmed |= (d - m).abs() > k * s;
            }
        }
        self.channel_pos += 1;
        if self.channel_pos == self.config.window {
            self.channel_pos = 0;
            self.channel_block();
        }
        seen.then_some(confirmed)
    }

    /// A block of the channels' changes is complete: one channel's median
    /// and scale `s_c = max(1.4826·MAD, floor)`, the floor
    /// [`CONFIRM_RELATIVE_FLOOR`] times the channel's level `|x|` (at least
    /// [`CONFIRM_ABSOLUTE_FLOOR`]). The channels take their turns, one a
    /// block (each one's scale is of its last `N` changes, renewed every
    /// `N·channels` samples), so that the blocks cost two selections
    /// whatever the number of channels.
    #[inline(never)]
    fn channel_block(&mut self) {
        let turn = self.channel_turn % self.channels.len();
        self.channel_turn = turn + 1;
        if let Some(c) = self.channels.get_mut(turn) {
            self.scratch.copy_from_slice(&c.ring);
            let median = median_in(&mut self.scratch);
            for (s, &d) in self.scratch.iter_mut().zip(&c.ring) {
                *s = (d - median).abs();
            }
            let mad = median_in(&mut self.scratch);
            let level = if c.last.is_finite() {
                c.last.abs()
            } else {
                0.0
            };
            let floor = (CONFIRM_RELATIVE_FLOOR * level).max(CONFIRM_ABSOLUTE_FLOOR);
            if median.is_finite() && mad.is_finite() {
                c.nominal = Some((median, (MAD_TO_SIGMA * mad).max(floor)));
            }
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

    /// Takes this sample's prediction error `e = y − ŷ` (finite) and decides
    /// on it alone (no confirmation: [`observe_confirmed`](Self::observe_confirmed)
    /// with `None`).
    #[inline]
    pub fn observe(&mut self, e: f64) -> GateVerdict {
        self.observe_confirmed(e, None)
    }

    /// Takes this sample's prediction error `e = y − ŷ` (finite) and the
    /// confirmation channels' verdict of this sample
    /// ([`observe_outputs`](Self::observe_outputs)), and decides. With
    /// `None` the rule on `e` alone applies (`max_run`); with `Some(seen)` an
    /// outlier is [`Confirmed`](GateVerdict::Confirmed) when `seen`, else
    /// [`Clipped`](GateVerdict::Clipped) while its unconfirmed run is at
    /// most `unconfirmed_run` or a burst is in force.
    #[inline]
    pub fn observe_confirmed(&mut self, e: f64, confirmed: Option<bool>) -> GateVerdict {
        let n = self.config.window;
        let bit = 1u64 << self.pos;
        self.above &= !bit;
        self.below &= !bit;
        self.ring[self.pos] = e;
        let outlier = self.test_outlier(e, bit);
        if outlier.is_none() {
            self.since_outlier = self.since_outlier.saturating_add(1);
        }
        let is_outlier = outlier.is_some();
        self.run = if is_outlier { self.run + 1 } else { 0 };
        // A run of outliers is confirmed at its head (its first sample,
        // before the laws have answered it: from the second on the channels
        // show the answer too), outside a burst, and is then a real change
        // to its end.
        let head = is_outlier && self.run == 1 && !self.burst;
        self.run_confirmed =
            is_outlier && (self.run_confirmed || (head && confirmed == Some(true)));
        self.unconfirmed = match confirmed {
            Some(_) if is_outlier && !self.run_confirmed => self.unconfirmed.saturating_add(1),
            _ => 0,
        };
        self.track_burst(outlier.is_some_and(|o| o.flip));
        self.pos += 1;
        self.seen += 1;
        if self.pos == n {
            self.pos = 0;
            self.block();
        }
        self.verdict(outlier, confirmed)
    }

    /// The test `|e − m₀| > k·σ₀` against the nominal centre and scale (none
    /// before the first block), with the outlier's sign bit at `bit` and its
    /// lobe (for the burst's sign-flip rule) recorded.
    #[inline]
    fn test_outlier(&mut self, e: f64, bit: u64) -> Option<Outlier> {
        let (m0, s0) = self.nominal?;
        let d = e - m0;
        let limit = self.config.threshold * s0;
        if d.abs() <= limit {
            return None;
        }
        let weight = limit / d.abs();
        let clipped = m0 + (self.config.clip * s0).min(limit).copysign(d);
        let sign = if d > 0.0 {
            self.above |= bit;
            1
        } else {
            self.below |= bit;
            -1
        };
        let size = d.abs();
        let mut flip = false;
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
        Some(Outlier {
            weight,
            clipped,
            flip,
        })
    }

    /// A burst begins on a sign flip or the window's breakdown rule, and
    /// ends by the quarter rule (see the [module](self)).
    #[inline]
    fn track_burst(&mut self, flip: bool) {
        let n = self.config.window;
        let count = self.outliers_in_window() as usize;
        if self.burst {
            // the quarter rule over the samples since the burst began (the
            // last N at most): a burst found by a flip, with few outliers in
            // the window yet, does not end at its next sample
            self.burst_age = self.burst_age.saturating_add(1);
            let m = (self.burst_age as usize).min(n);
            let recent = ((self.above | self.below) & last_bits(self.pos, m, n)).count_ones();
            if m >= self.config.span as usize && 4 * (recent as usize) < m {
                self.burst = false;
            }
        } else {
            let (up, down) = (
                self.above.count_ones() as usize,
                self.below.count_ones() as usize,
            );
            if flip || (2 * count > n && 4 * up >= count && 4 * down >= count) {
                self.burst = true;
                self.burst_age = 1;
            }
        }
    }

    /// The verdict on this sample, once the run, the confirmation and the
    /// burst state are updated.
    #[inline]
    fn verdict(&self, outlier: Option<Outlier>, confirmed: Option<bool>) -> GateVerdict {
        if let (Some(o), Some(_)) = (outlier, confirmed) {
            if self.run_confirmed {
                return GateVerdict::Confirmed;
            }
            if self.burst || self.unconfirmed <= self.config.unconfirmed_run {
                return GateVerdict::Clipped(o.clipped);
            }
        }
        let weight = outlier.map_or(1.0, |o| o.weight);
        if self.burst {
            GateVerdict::Burst(weight)
        } else if confirmed.is_none() && outlier.is_some() && self.run <= self.config.max_run {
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
            let s = (MAD_TO_SIGMA * mad)
                .max(self.config.scale_floor)
                .max(self.learnt_floor);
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

    /// The confirmation rule against a hand computation (window 8, k = 5,
    /// one channel at `outputs[1]`). First block: errors
    /// `[.01, −.01, .02, −.02, .01, −.01, 0, 0]` give `m₀ = 0`, MAD `0.01`,
    /// `σ₀ = 0.014826`, threshold `0.07413`; the channel's changes
    /// `[0 (no previous reading), .1, −.1, .2, −.2, .1, −.1, 0]` give
    /// `m_c = 0`, MAD `0.1`, `s_c = 0.14826`, threshold `0.7413`.
    #[test]
    fn an_outlier_is_confirmed_only_by_a_channel_jump_at_its_head() {
        let config = GateConfig {
            window: 8,
            confirm: 1 << 1,
            ..GateConfig::default()
        };
        let mut g = OutlierGate::new(config);
        let errors = [0.01, -0.01, 0.02, -0.02, 0.01, -0.01, 0.0, 0.0];
        let steps = [0.0, 0.1, -0.1, 0.2, -0.2, 0.1, -0.1, 0.0];
        let mut x = 100.0;
        let mut feed = |g: &mut OutlierGate, e: f64, dx: f64| {
            x += dx;
            let seen = g.observe_outputs(&[0.0, x]);
            (seen, g.observe_confirmed(e, seen))
        };
        for (&e, &dx) in errors.iter().zip(&steps) {
            let (seen, v) = feed(&mut g, e, dx);
            assert_eq!(seen, None, "no channel scale before the first block");
            assert_eq!(v, GateVerdict::Pass);
        }
        let sigma0 = MAD_TO_SIGMA * 0.01;
        assert_eq!(g.nominal(), Some((0.0, sigma0)));
        let (m, s) = g.channel_nominal(1).unwrap();
        assert_eq!(m, 0.0);
        assert!((s - MAD_TO_SIGMA * 0.1).abs() < 1e-12, "{s}");
        // a spike alone (channel change 0.05 < 0.7413): clipped to m₀ + σ₀
        assert_eq!(
            feed(&mut g, 1.0, 0.05),
            (Some(false), GateVerdict::Clipped(sigma0))
        );
        assert_eq!(feed(&mut g, 0.0, 0.0), (Some(false), GateVerdict::Pass));
        // the same spike with the channel jumping (1.0 > 0.7413): passes at
        // once, and the rest of its run with it
        assert_eq!(feed(&mut g, 1.0, 1.0), (Some(true), GateVerdict::Confirmed));
        assert_eq!(
            feed(&mut g, 1.0, 0.0),
            (Some(false), GateVerdict::Confirmed)
        );
        assert_eq!(feed(&mut g, 0.0, 0.0).1, GateVerdict::Pass);
        // a channel jump on the second sample of a run does not confirm it
        // (the laws have answered its head by then): clipped, negative side
        assert_eq!(feed(&mut g, -1.0, 0.0).1, GateVerdict::Clipped(-sigma0));
        assert_eq!(feed(&mut g, -1.0, 1.0).1, GateVerdict::Clipped(-sigma0));
    }

    /// An unconfirmed one-signed run is clipped for `unconfirmed_run`
    /// samples and then passes (a lasting change no channel saw).
    #[test]
    fn an_unconfirmed_run_passes_after_its_limit() {
        let config = GateConfig {
            window: 8,
            confirm: 1 << 1,
            unconfirmed_run: 2,
            ..GateConfig::default()
        };
        let mut g = OutlierGate::new(config);
        // the channel's changes alternate ±0.1 (s_c = 0.148), then stop
        for k in 0..8 {
            let x = if k % 2 == 0 { 0.1 } else { 0.0 };
            let seen = g.observe_outputs(&[0.0, x]);
            g.observe_confirmed(0.01 * noise(100 + k), seen);
        }
        let mut verdicts = Vec::new();
        for _ in 0..4 {
            let seen = g.observe_outputs(&[0.0, 0.0]);
            verdicts.push(g.observe_confirmed(2.0, seen));
        }
        assert!(
            matches!(verdicts[0], GateVerdict::Clipped(_)),
            "{verdicts:?}"
        );
        assert!(
            matches!(verdicts[1], GateVerdict::Clipped(_)),
            "{verdicts:?}"
        );
        assert_eq!(&verdicts[2..], &[GateVerdict::Pass, GateVerdict::Pass]);
    }

    #[test]
    fn the_last_bits_of_a_ring() {
        assert_eq!(last_bits(3, 2, 8), 0b0000_1100);
        assert_eq!(last_bits(1, 3, 8), 0b1000_0011);
        assert_eq!(last_bits(7, 8, 8), 0xff);
        assert_eq!(last_bits(63, 64, 64), u64::MAX);
        assert_eq!(last_bits(0, 1, 64), 1);
    }

    #[test]
    fn median_in_handles_even_and_odd_lengths() {
        assert_eq!(median_in(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median_in(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median_in(&mut []).is_nan());
    }
}
