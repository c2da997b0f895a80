//! Every default of the PID and the auto-tuner, in one place.
//!
//! The scenario layer and the CLI read these constants; nothing else spells
//! a default value.

/// The PID's derivative filter `N` (`Tf = Td/N`); 10 is the book's usual value
/// (Åström & Hägglund 2006, §3.3: 2–20).
pub const DERIVATIVE_FILTER: f64 = 10.0;

/// The relay experiment's half-periods that must agree (`cycles`).
pub const RELAY_CYCLES: usize = 6;
/// The largest `cycles` (the fixed history of the relay experiment).
pub const RELAY_MAX_CYCLES: usize = 32;
/// The relative agreement of period and amplitude (`tolerance`).
pub const RELAY_TOLERANCE: f64 = 0.02;
/// The relay bias as a fraction of the relay amplitude when `relay_bias` is
/// not given: it makes the input's mean non-zero so the static gain follows.
pub const RELAY_BIAS_FRACTION: f64 = 0.25;
/// The fewest samples per oscillation period the experiment accepts: below
/// it the continuous-time describing function and rules do not apply.
pub const RELAY_MIN_SAMPLES_PER_PERIOD: f64 = 20.0;

/// The margin on `K·Ku` a first-order-plus-dead-time fit must exceed
/// (`K·Ku > 1 + margin`; at 1 the time constant is 0).
pub const FIT_GAIN_MARGIN: f64 = 0.05;
/// Above this `K·Ku` (a lag-dominant FOPDT, `T/L` above about 13) the process is
/// treated as integrating: the relay cannot tell the two apart.
pub const FIT_INTEGRATING_KKU: f64 = 20.0;
/// Below this fraction of `|d|` the biased relay's mean input is too small to
/// give a static gain: the relay has cancelled its bias, the process integrates.
pub const FIT_INTEGRATING_MEAN_INPUT: f64 = 0.02;
/// The static-gain step (run when the mean input is below
/// [`FIT_INTEGRATING_MEAN_INPUT`]): its size as a fraction of `d`.
pub const GAIN_STEP_FRACTION: f64 = 0.5;
/// The longest static-gain step, in relay periods `Tu`: a step that has not
/// settled by then is an integrator's.
pub const GAIN_STEP_MAX_PERIODS: usize = 30;

/// The certificate's bound on the maximum sensitivity `Ms`.
pub const MAX_SENSITIVITY: f64 = 2.0;
/// The frequency grid of the certificate: points per decade.
pub const GRID_POINTS_PER_DECADE: usize = 200;
/// The grid spans `ω_u · 10^{−3}` to `ω_u · 10^{2}`.
pub const GRID_DECADES_BELOW: f64 = 3.0;
/// See [`GRID_DECADES_BELOW`].
pub const GRID_DECADES_ABOVE: f64 = 2.0;
/// The closed-loop step settles when `|y − w|` stays within this fraction of
/// the step over the last quarter of the horizon.
pub const SETTLE_BAND: f64 = 0.02;
/// The settle horizon in units of `T + L + Ti + Td` (FOPDT) or `L + Ti + Td`
/// (integrating).
pub const SETTLE_HORIZON: f64 = 40.0;

/// The SIMC closed-loop time constant `τc` as a multiple of `L` (Skogestad 2003: `τc = L`).
pub const SIMC_TAU_C: f64 = 1.0;
/// The phase-margin design's `Ti/Td` ratio (Åström & Hägglund 1984: 4).
pub const PHASE_MARGIN_TI_TD: f64 = 4.0;

/// The supervisor's outlier gate: the window `N` of prediction errors whose
/// median and MAD give the robust scale, samples (recomputed every `N`
/// samples; at most 64). 64 samples: a spike or a transient shorter than 32
/// samples does not move the median (the MAD's breakdown at a half), and a
/// noise burst is recognized after 32 samples (0.32 s at Ts = 10 ms).
pub const GATE_WINDOW: usize = 64;
/// The gate's threshold `k` on `|ε − m₀|/σ₀` (robust standard deviations):
/// a Gaussian prediction error exceeds 5σ with probability 5.7·10⁻⁷.
pub const GATE_THRESHOLD: f64 = 5.0;
/// The longest run of consecutive outliers the gate replaces: 1, an
/// isolated outlier; the second of a run is a lasting change and passes.
pub const GATE_MAX_RUN: u32 = 1;
/// The smallest nominal scale σ₀ of the prediction error (output unit):
/// `√residual_floor` of the supervisor's CUSUM scale (1e-6).
pub const GATE_SCALE_FLOOR: f64 = 1e-3;
/// Two outliers of opposite signs within this many samples begin a noise
/// burst (a spike is one-signed and isolated; a load step's transient is
/// one-signed).
pub const GATE_BURST_SPAN: u32 = 4;
/// Whether the gated measurements of a run that proves a lasting change go
/// back into the adaptive law's history: `false`, by the campaign's numbers
/// (`docs/control.md`: no class gains, the sensor dropout loses 1 V).
pub const GATE_RESTORE: bool = false;
/// With confirmation channels, the longest run of unconfirmed outliers the
/// gate clips outside a noise burst: the burst rule's span, so that a
/// zero-mean burst is recognized before its samples reach the law (a
/// lasting one-signed change no channel sees passes after it).
pub const GATE_UNCONFIRMED_RUN: u32 = GATE_BURST_SPAN;
/// With confirmation channels, the innovation an unconfirmed outlier passes
/// to the laws, in nominal robust σ: 1, a typical error's worth (0, the
/// prediction alone, leaves the laws blind through a long burst; `k`, the
/// threshold, lets each clipped sample move the input by a 5σ answer).
pub const GATE_CLIP: f64 = 1.0;
