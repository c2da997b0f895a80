//! The one source of every estimator default.
//!
//! The library builders, the scenario files of `selftune-sim` and the CLI's
//! `selftune identify` all read these constants, so the same method name gives
//! the same estimator everywhere. Where MATLAB's online estimators
//! (`recursiveARX`, `recursiveLS`) have a default, it is MATLAB's.
//!
//! | quantity | constant | value | MATLAB |
//! |---|---|---|---|
//! | initial covariance `P₀ = α·I` | [`INITIAL_COVARIANCE_SCALE`] | 10⁴ | `InitialParameterCovariance` = 10000 |
//! | forgetting factor λ | [`FORGETTING_FACTOR`] | 1 | `ForgettingFactor` = 1 |
//! | Kalman parameter random walk `R1 = r₁·I` | [`KALMAN_PROCESS_NOISE`] | 0.1 | `ProcessNoiseCovariance` = 0.1 |
//! | Kalman measurement variance `R2` | [`KALMAN_MEASUREMENT_NOISE`] | 1 | (the innovations are scaled by 1) |
//! | normalized gradient gain γ | [`GRADIENT_GAIN`] | 1 | `AdaptationGain` = 1 |
//! | normalized gradient bias `b` | [`GRADIENT_NORMALIZATION_BIAS`] | `f64::EPSILON` | `NormalizationBias` = eps |
//! | poorly-excited threshold on `φᵀPφ` | [`EXCITATION_THRESHOLD`] | 10⁻⁶ | — |
//! | finite-history window length `L` | [`WINDOW_LENGTH`] | 200 | `WindowLength` = 200 |
//! | window: hold above `ĉ ∈ [κ₂(M), n²κ₂(M)]` | [`WINDOW_CONDITION_LIMIT`] | 10¹⁰ (`f64`) | — |
//! | window: `κ(M)·ε` kept below `1/margin` | [`WINDOW_ROUNDING_MARGIN`] | 100 (sets the `f32` threshold, ≈ 8.4·10⁴) | — |
//! | window: re-factorize every `k·L` samples | [`WINDOW_REFACTOR_INTERVAL`] | 4 | — |
//! | window (`Auto` form): covariance form while `tr(M)·tr(M⁻¹)` is at or below | [`WINDOW_FORM_SWITCH`] | 10³ | — |
//! | window: refuse a downdate with pivot `1 − φ_oᵀPφ_o` at or below | [`WINDOW_DOWNDATE_PIVOT`] | 10⁻³ | — |
//! | RML: `Ĉ`'s roots kept inside `|z| < ρ` | [`RML_STABILITY_RADIUS`] | 0.99 | (`rarmax` reflects roots outside `|z| = 1`) |
//!
//! ELS and RML ([`Els`](crate::Els), [`Rml`](crate::Rml)) take every RLS
//! default above (P₀, λ, the excitation threshold) for their
//! `na + nb + nc (+1)` parameters.

/// The default `α` of `P₀ = α·I` (MATLAB's `InitialParameterCovariance`).
pub const INITIAL_COVARIANCE_SCALE: f64 = 1.0e4;
/// The default forgetting factor λ (no forgetting; MATLAB's `ForgettingFactor`).
pub const FORGETTING_FACTOR: f64 = 1.0;
/// The default Kalman parameter random-walk variance `r₁` of `R1 = r₁·I`
/// (MATLAB's `ProcessNoiseCovariance`).
pub const KALMAN_PROCESS_NOISE: f64 = 0.1;
/// The default Kalman measurement variance `R2`.
pub const KALMAN_MEASUREMENT_NOISE: f64 = 1.0;
/// The default normalized-gradient adaptation gain γ (MATLAB's `AdaptationGain`).
pub const GRADIENT_GAIN: f64 = 1.0;
/// The default normalized-gradient normalization bias (MATLAB's
/// `NormalizationBias`, `eps`).
pub const GRADIENT_NORMALIZATION_BIAS: f64 = f64::EPSILON;
/// The default threshold on `φᵀPφ` below which a sample is flagged poorly
/// exciting.
pub const EXCITATION_THRESHOLD: f64 = 1.0e-6;
/// The default finite-history window length `L` in samples (MATLAB's
/// `WindowLength`).
pub const WINDOW_LENGTH: usize = 200;
/// The largest condition estimate `ĉ` at which a
/// [`WindowRls`](crate::WindowRls) still fits; above it the estimate is held.
/// `ĉ` is `tr(M)·tr(M⁻¹)` of the window's information matrix `M` in the
/// covariance form (exactly, to rounding) and `n·tr(M)·μ` in the
/// factor form; both lie in `[κ₂(M), n²κ₂(M)]`.
pub const WINDOW_CONDITION_LIMIT: f64 = 1.0e10;
/// The default condition threshold is also at most `1/(margin·ε)` with `ε`
/// the scalar's machine epsilon, so that the recursive fit's rounding error,
/// about `κ(M)·ε`, stays below `1/margin` (this is what sets the `f32`
/// threshold, about 8.4·10⁴; in `f64` the limit of 10¹⁰ is the smaller).
pub const WINDOW_ROUNDING_MARGIN: f64 = 100.0;
/// A [`WindowRls`](crate::WindowRls) rebuilds its state from the stored
/// window every `WINDOW_REFACTOR_INTERVAL · L` samples, which bounds the
/// accumulation of rounding errors (they never leave the window by
/// themselves). Chosen from measurements (n = 9, L = 200): a
/// re-factorization costs about 68 000 instructions, 86 per step amortized
/// at this interval (5 % of a step; 4× that at every `L`), and on the
/// drifting run of the tests (`the_schedule_keeps_the_covariance_form_from_drifting`)
/// the worst error is 3·10⁻¹¹ at every `L`, 8·10⁻¹¹ at `4L`, 2.4·10⁻⁹
/// without re-factorization.
pub const WINDOW_REFACTOR_INTERVAL: usize = 4;
/// The covariance form of a [`WindowRls`](crate::WindowRls) refuses to
/// remove a sample whose downdate pivot `d = 1 − φ_oᵀPφ_o` (the ratio
/// `det(M_new)/det(M)`, in `(0, 1]` exactly) is not above this, and
/// re-factorizes from the stored window instead: the downdate divides by `d`,
/// so it amplifies the rounding of `P` by up to `1/d`.
pub const WINDOW_DOWNDATE_PIVOT: f64 = 1.0e-3;
/// The default projection radius `ρ` of [`Rml`](crate::Rml): after every
/// update the estimated noise polynomial `Ĉ` is contracted until its roots lie
/// inside `|z| < ρ`, so the filter `1/Ĉ` decays at least as fast as `ρᵗ`.
pub const RML_STABILITY_RADIUS: f64 = 0.99;

/// The automatic window form's switch `S`: the covariance form while the
/// window's `tr(M)·tr(M⁻¹) ≤ S`, the factor form above. `κ₂(Φ) ≤ √S ≈ 32`
/// there, so the covariance form's `κ₂(Φ)²·ε` error stays within
/// `32·κ₂(Φ)·ε` (times its measured constant, 1.4–3.8), while a
/// well-excited window of white regressors (`tr(M)·tr(M⁻¹) ≈ n²` to `1.5n²`;
/// about 90 for the `rls_update` bench's n = 9, L = 200) runs on the faster
/// covariance form with margin.
pub const WINDOW_FORM_SWITCH: f64 = 1.0e3;
