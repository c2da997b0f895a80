//! Online estimators of models linear in their parameters, `y_t = φ_tᵀ θ + e_t`:
//! recursive least squares and its robust variants, Kalman-filter estimation,
//! normalized gradient (`selftune-rls`). The protocol (what `update` may
//! assume, what a rejected sample leaves, what `reset` restores) is on
//! [`Estimator`]'s page.

use crate::Scalar;

crate::macros::error_kind! {
    /// The error an [`Estimator`] returns: `Debug` and `Display`, so a runner
    /// reports it as a sentence.
    pub trait EstimatorError;
    /// What went wrong in an estimator, independent of the implementation.
    pub enum EstimatorErrorKind {
        /// `φ` or `y` held a NaN or an infinity; the state is unchanged.
        NonFiniteSample => "the sample is not finite",
        /// `φ` (or an output slice) has the wrong length.
        DimensionMismatch => "the regressor has the wrong length",
        /// The update would have produced a non-finite or indefinite state; it was not applied.
        NumericalFailure => "the update failed numerically",
        /// Another error.
        Other => "estimator error",
    }
}

crate::macros::flag_set! {
    /// Per-step flags an estimator raises (a small bit set).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_core::EstimatorFlags;
    ///
    /// let f = EstimatorFlags::GUARD_ACTIVE | EstimatorFlags::POORLY_EXCITED;
    /// assert!(f.contains(EstimatorFlags::GUARD_ACTIVE));
    /// assert!(!f.contains(EstimatorFlags::RESET));
    /// ```
    pub struct EstimatorFlags: u16 {
        /// An anti-windup guard (a trace or diagonal bound, a constant trace, a
        /// variable forgetting factor) changed the update this step.
        GUARD_ACTIVE = 0,
        /// The regressor carried little new information (for example a small
        /// `φᵀPφ`, or a small eigenvalue of the information matrix).
        POORLY_EXCITED = 1,
        /// The covariance was reset this step.
        RESET = 2,
        /// Adaptation is disabled: the error was computed, nothing was updated.
        FROZEN = 3,
        /// The prediction error lay inside the dead zone: nothing was updated.
        DEAD_ZONE = 4,
        /// A finite-history estimator's window is not full yet: the estimate
        /// is the growing-window fit.
        WINDOW_FILLING = 5,
        /// The estimate was held (not refitted): the information matrix was
        /// too ill-conditioned to fit.
        HELD = 6,
        /// The estimate was projected back into its admissible set this step
        /// (recursive maximum likelihood: the noise polynomial `Ĉ` into the
        /// stability region).
        PROJECTED = 7,
    }
}

/// What an estimator reports about its last update.
///
/// Fields an implementation does not compute are `None`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub struct Diagnostics<T> {
    /// The number of samples accepted since construction or the last reset.
    pub samples: u64,
    /// The a-priori prediction error `y − φᵀθ̂_{t−1}`.
    pub a_priori_error: T,
    /// The a-posteriori error `y − φᵀθ̂_t`; for least squares `|a posteriori| ≤ |a priori|`.
    pub a_posteriori_error: T,
    /// The trace of the covariance `P`, if there is one.
    pub trace_p: Option<T>,
    /// `‖θ̂_t − θ̂_{t−1}‖₂`.
    pub delta_theta_norm: T,
    /// The excitation `φᵀPφ` (or the implementation's measure of it), if computed.
    pub excitation: Option<T>,
    /// The forgetting factor in force this step, if there is one.
    pub forgetting_factor: Option<T>,
    /// Flags raised this step.
    pub flags: EstimatorFlags,
}

impl<T: Scalar> Diagnostics<T> {
    /// Diagnostics with every error zero and no optional field.
    pub fn new() -> Self {
        Self {
            samples: 0,
            a_priori_error: T::zero(),
            a_posteriori_error: T::zero(),
            trace_p: None,
            delta_theta_norm: T::zero(),
            excitation: None,
            forgetting_factor: None,
            flags: EstimatorFlags::NONE,
        }
    }
}

/// An online estimator of `θ` in `y_t = φ_tᵀ θ + e_t`.
///
/// Required: [`update`](Self::update), [`parameters`](Self::parameters) and
/// [`reset`](Self::reset); the rest is provided (an implementation that
/// reports [`diagnostics`](Self::diagnostics) overrides it). A covariance, a
/// freeze switch and a changeable `λ` are the extension traits
/// [`Covariance`], [`Freeze`] and [`Forgetting`].
///
/// # Protocol
///
/// Implementations uphold, and the tests of `selftune-rls` check:
/// - `update` assumes nothing of its sample: a NaN or infinite `φ` or `y`
///   returns an error and leaves the whole state untouched; a `φ` whose
///   length is not [`n_regressors`](Self::n_regressors) (a programming
///   error) returns [`EstimatorErrorKind::DimensionMismatch`], never a panic;
/// - [`parameters`](Self::parameters) reflects the last successful update;
/// - [`reset`](Self::reset) restores the state the estimator was built with
///   (`θ₀`, `P₀`, counters);
/// - a covariance, where there is one, is symmetric and positive definite;
/// - `update` does not allocate.
///
/// For a plain regression `φ` and `θ̂` have the same length. An ARMAX
/// estimator (extended least squares, recursive maximum likelihood) keeps the
/// past residuals that multiply `c1 … c_nc` itself: it takes the ARX part of
/// `φ` ([`ArxOrders::n_regressors`](crate::ArxOrders::n_regressors) entries),
/// its `θ̂` has `nc` more, and it overrides [`predict`](Self::predict) and
/// [`residual`](Self::residual) to include its residual history. An
/// output-error or Box–Jenkins estimator takes the current inputs `u_t` as
/// `φ`: see [`InputOutputEstimator`].
///
/// # Examples
///
/// A gradient estimator written against the trait, with the provided
/// prediction helper:
///
/// ```
/// use selftune_core::{Estimator, EstimatorErrorKind};
///
/// struct Lms { theta: [f64; 2], gain: f64 }
/// impl Estimator for Lms {
///     type Error = EstimatorErrorKind;
///     fn update(&mut self, phi: &[f64], y: f64) -> Result<f64, Self::Error> {
///         if phi.len() != 2 { return Err(EstimatorErrorKind::DimensionMismatch); }
///         if !y.is_finite() || phi.iter().any(|v| !v.is_finite()) {
///             return Err(EstimatorErrorKind::NonFiniteSample);
///         }
///         let e = y - self.predict(phi);
///         for (t, p) in self.theta.iter_mut().zip(phi) { *t += self.gain * e * p; }
///         Ok(e)
///     }
///     fn parameters(&self) -> &[f64] { &self.theta }
///     fn reset(&mut self) { self.theta = [0.0; 2]; }
/// }
///
/// let mut est = Lms { theta: [0.0; 2], gain: 0.5 };
/// for k in 0..200 {
///     let phi = [1.0, if k % 2 == 0 { 1.0 } else { -1.0 }];
///     let y = 2.0 * phi[0] - 1.0 * phi[1];
///     est.update(&phi, y).unwrap();
/// }
/// assert!((est.parameters()[0] - 2.0).abs() < 1e-9);
/// assert!(est.update(&[f64::NAN, 0.0], 1.0).is_err());
/// ```
pub trait Estimator<T: Scalar = f64> {
    /// The error `update` returns.
    type Error: EstimatorError;

    /// Takes one sample: forms the a-priori error `y − φᵀθ̂`, updates the
    /// estimate and returns that error.
    ///
    /// # Errors
    ///
    /// A non-finite `φ` or `y` ([`EstimatorErrorKind::NonFiniteSample`]) or a
    /// `φ` of the wrong length ([`EstimatorErrorKind::DimensionMismatch`]): the
    /// state is left untouched.
    fn update(&mut self, phi: &[T], y: T) -> Result<T, Self::Error>;

    /// The current estimate `θ̂`.
    fn parameters(&self) -> &[T];

    /// Restores the state the estimator was built with: `θ̂`, `P` and the
    /// sample count. Configuration is kept: `λ` ([`Forgetting`]) and whether
    /// adaptation is enabled ([`Freeze`]), so a frozen estimator stays frozen.
    fn reset(&mut self);

    /// The number of parameters, `parameters().len()`.
    fn n_parameters(&self) -> usize {
        self.parameters().len()
    }

    /// The length of the `φ` that [`update`](Self::update) takes: `n_parameters()`
    /// unless the estimator forms part of the regressor itself (an ARMAX
    /// estimator's residual history), then fewer.
    fn n_regressors(&self) -> usize {
        self.n_parameters()
    }

    /// The one-step prediction `φᵀθ̂`.
    ///
    /// # Panics
    ///
    /// Does not panic; a `φ` shorter or longer than `θ̂` is truncated to the
    /// shorter of the two.
    fn predict(&self, phi: &[T]) -> T {
        self.parameters()
            .iter()
            .zip(phi)
            .fold(T::zero(), |acc, (t, p)| acc + *t * *p)
    }

    /// The residual `y − φᵀθ̂` with the current estimate (no update).
    fn residual(&self, phi: &[T], y: T) -> T {
        y - self.predict(phi)
    }

    /// What the estimator reports about its last update.
    fn diagnostics(&self) -> Diagnostics<T> {
        Diagnostics::new()
    }

    /// One sample with the weight `w ∈ [0, 1]` (a NaN or negative weight is
    /// taken as 0, one above 1 as 1), a bounded-influence update such as
    /// Huber's `w = min(1, c/|ε|)`; returns the unweighted a-priori error
    /// `y − φᵀθ̂`. How the weight acts is [`weighting`](Self::weighting):
    ///
    /// - [`Weighting::Exact`] (RLS, UD, Kalman): the update of the weighted
    ///   criterion `Σ λ^{t−k} w_k ε_k²`, by scaling `φ` and `y` with `√w`
    ///   (for the Kalman filter a measurement variance `R₂/w`); `w = 0`
    ///   leaves the state unchanged;
    /// - [`Weighting::Pause`] (the default; ELS, RML, the normalized gradient
    ///   and the window, where a residual history or a window downdate would
    ///   see a `√w`-scaled sample): `w = 1` is [`update`](Self::update), any
    ///   `w < 1` skips the update and returns the residual. An
    ///   [`InputOutputEstimator`] pauses by a frozen step: its simulated
    ///   outputs and histories advance, `θ̂` and `P` stay.
    ///
    /// # Errors
    ///
    /// As [`update`](Self::update): the default's pause passes a sample whose
    /// residual is not finite to `update`, which refuses it unchanged.
    fn update_weighted(&mut self, phi: &[T], y: T, weight: T) -> Result<T, Self::Error> {
        if weight >= T::one() {
            return self.update(phi, y);
        }
        let e = self.residual(phi, y);
        if e.is_finite() {
            Ok(e)
        } else {
            // a non-finite sample: `update` refuses it and changes nothing
            self.update(phi, y)
        }
    }

    /// How [`update_weighted`](Self::update_weighted) acts:
    /// [`Weighting::Pause`] by default.
    fn weighting(&self) -> Weighting {
        Weighting::Pause
    }
}

/// How an estimator honours [`Estimator::update_weighted`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Weighting {
    /// The exact weighted update (`φ`, `y` scaled by `√w`).
    Exact,
    /// A weight below 1 skips the update.
    Pause,
}

/// Clamps an update weight to `[0, 1]` (NaN → 0), the rule of
/// [`Estimator::update_weighted`] and
/// [`Controller::weight_next_update`](crate::Controller::weight_next_update).
///
/// ```
/// use selftune_core::estimator::clamp_weight;
/// assert_eq!(clamp_weight(f64::NAN), 0.0);
/// assert_eq!(clamp_weight(-1.0), 0.0);
/// assert_eq!(clamp_weight(0.25), 0.25);
/// assert_eq!(clamp_weight(7.0), 1.0);
/// ```
#[inline]
pub fn clamp_weight<T: Scalar>(weight: T) -> T {
    if weight > T::zero() {
        weight.min(T::one())
    } else {
        T::zero()
    }
}

/// An estimator with a covariance `P` (RLS and its variants, the Kalman filter).
///
/// # Examples
///
/// ```
/// use selftune_core::{Covariance, Estimator, EstimatorErrorKind};
///
/// /// Scalar RLS without forgetting: θ̂ = mean of y/φ weighted by φ².
/// struct Scalar1 { theta: [f64; 1], p: f64 }
/// impl Estimator for Scalar1 {
///     type Error = EstimatorErrorKind;
///     fn update(&mut self, phi: &[f64], y: f64) -> Result<f64, Self::Error> {
///         let e = y - self.predict(phi);
///         let k = self.p * phi[0] / (1.0 + phi[0] * self.p * phi[0]);
///         self.theta[0] += k * e;
///         self.p -= k * phi[0] * self.p;
///         Ok(e)
///     }
///     fn parameters(&self) -> &[f64] { &self.theta }
///     fn reset(&mut self) { *self = Scalar1 { theta: [0.0], p: 100.0 }; }
/// }
/// impl Covariance for Scalar1 {
///     fn covariance(&self, out: &mut [f64]) { out[0] = self.p; }
/// }
///
/// let mut est = Scalar1 { theta: [0.0], p: 100.0 };
/// est.update(&[1.0], 2.0).unwrap();
/// let mut p = [0.0];
/// est.covariance(&mut p);
/// assert!((p[0] - 100.0 / 101.0).abs() < 1e-12);
/// ```
pub trait Covariance<T: Scalar = f64>: Estimator<T> {
    /// Copies the covariance `P` (row-major, `n × n`) into `out`, without allocating.
    ///
    /// # Panics
    ///
    /// Implementations panic if `out.len() != n²`.
    fn covariance(&self, out: &mut [T]);
}

/// An estimator whose adaptation can be frozen: a frozen estimator still
/// returns the a-priori error from `update`, raises
/// [`EstimatorFlags::FROZEN`] and changes nothing else. [`Estimator::reset`]
/// keeps it frozen; only [`set_adaptation`](Self::set_adaptation) changes it.
///
/// # Examples
///
/// ```
/// use selftune_core::{Estimator, EstimatorErrorKind, Freeze};
///
/// struct Mean { theta: [f64; 1], n: f64, frozen: bool }
/// impl Estimator for Mean {
///     type Error = EstimatorErrorKind;
///     fn update(&mut self, phi: &[f64], y: f64) -> Result<f64, Self::Error> {
///         let e = y - self.predict(phi);
///         if !self.frozen {
///             self.n += 1.0;
///             self.theta[0] += e / self.n;
///         }
///         Ok(e)
///     }
///     fn parameters(&self) -> &[f64] { &self.theta }
///     fn reset(&mut self) { self.theta = [0.0]; self.n = 0.0; }
/// }
/// impl Freeze for Mean {
///     fn set_adaptation(&mut self, enabled: bool) { self.frozen = !enabled; }
///     fn adaptation_enabled(&self) -> bool { !self.frozen }
/// }
///
/// let mut est = Mean { theta: [0.0], n: 0.0, frozen: false };
/// est.update(&[1.0], 2.0).unwrap();
/// est.set_adaptation(false);
/// assert_eq!(est.update(&[1.0], 4.0).unwrap(), 2.0); // the error, but no update
/// assert_eq!(est.parameters(), &[2.0]);
/// assert!(!est.adaptation_enabled());
/// ```
pub trait Freeze<T: Scalar = f64>: Estimator<T> {
    /// Enables (`true`) or freezes (`false`) adaptation.
    fn set_adaptation(&mut self, enabled: bool);

    /// Whether adaptation is enabled (`true` unless frozen).
    fn adaptation_enabled(&self) -> bool;
}

/// An estimator whose forgetting factor `λ` can be changed between updates,
/// as a supervisor bounds forgetting while the data excite the model poorly
/// (with `λ = 1` the covariance cannot wind up). An estimator without one (a
/// sliding window, a Kalman filter) does not implement it.
///
/// Contract: [`forgetting_factor`](Self::forgetting_factor) is the factor
/// the next update uses (before a guard raises it for one step); a refused
/// value changes nothing; [`reset`](Estimator::reset) keeps the factor.
///
/// # Examples
///
/// ```
/// use selftune_core::{Estimator, EstimatorErrorKind, Forgetting};
///
/// struct Mean { theta: [f64; 1], lambda: f64, w: f64 }
/// impl Estimator for Mean {
///     type Error = EstimatorErrorKind;
///     fn update(&mut self, phi: &[f64], y: f64) -> Result<f64, Self::Error> {
///         let e = y - self.predict(phi);
///         self.w = self.lambda * self.w + 1.0;
///         self.theta[0] += e / self.w;
///         Ok(e)
///     }
///     fn parameters(&self) -> &[f64] { &self.theta }
///     fn reset(&mut self) { self.theta = [0.0]; self.w = 0.0; }
/// }
/// impl Forgetting for Mean {
///     fn forgetting_factor(&self) -> f64 { self.lambda }
///     fn set_forgetting_factor(&mut self, lambda: f64) -> Result<(), Self::Error> {
///         if !(lambda > 0.0 && lambda <= 1.0) {
///             return Err(EstimatorErrorKind::Other);
///         }
///         self.lambda = lambda;
///         Ok(())
///     }
/// }
///
/// let mut est = Mean { theta: [0.0], lambda: 0.9, w: 0.0 };
/// est.set_forgetting_factor(1.0)?;
/// assert_eq!(est.forgetting_factor(), 1.0);
/// assert!(est.set_forgetting_factor(1.5).is_err());
/// assert_eq!(est.forgetting_factor(), 1.0);
/// # Ok::<(), EstimatorErrorKind>(())
/// ```
pub trait Forgetting<T: Scalar = f64>: Estimator<T> {
    /// The forgetting factor `λ ∈ (0, 1]` the next update uses.
    fn forgetting_factor(&self) -> T;

    /// Sets `λ` for the following updates.
    ///
    /// # Errors
    ///
    /// A `λ` outside `(0, 1]` (or NaN): the implementation's error, the
    /// factor unchanged.
    fn set_forgetting_factor(&mut self, lambda: T) -> Result<(), Self::Error>;
}

/// An estimator that forms its whole regressor from the input and output
/// samples itself: output error (`y = (B/F) u + e`) and Box–Jenkins
/// (`y = (B/F) u + (C/D) e`), whose regressors hold the model's own
/// *simulated* outputs and noise estimates, which no caller can form. The
/// trait says in the type that `φ` is `u_t`: code that forms an ARX
/// regressor asks for [`Estimator`], code that feeds raw samples for this.
///
/// # Contract
///
/// - [`Estimator::update`]`(u, y)` takes the **current inputs** `u_t`
///   ([`n_inputs`](Self::n_inputs) entries, also
///   [`n_regressors`](Estimator::n_regressors)) and `y_t`; the delays `nk`
///   are applied inside (`nk = 0` acts at once). It returns `ε_t = y_t − ŷ_t`.
/// - [`Estimator::predict`]`(u)` is the one-step prediction `ŷ_t` from `u_t`
///   and the histories, before `y_t` is seen.
/// - The rest of the [`Estimator`] protocol holds: a non-finite `u` or `y` is
///   refused with the state (histories included) untouched, a `u` of the
///   wrong length is [`EstimatorErrorKind::DimensionMismatch`], `reset`
///   clears the histories, `update` does not allocate.
///
/// # Examples
///
/// A first-order output-error model `y = b/(1 + f q⁻¹) u_{t−1}` with known
/// parameters, written against the trait:
///
/// ```
/// use selftune_core::{Estimator, EstimatorErrorKind, InputOutputEstimator};
///
/// /// Simulates `w_t = b u_{t−1} − f w_{t−1}`; a fixed model (no adaptation).
/// struct FixedOe { theta: [f64; 2], u1: f64, w1: f64 }
/// impl Estimator for FixedOe {
///     type Error = EstimatorErrorKind;
///     fn update(&mut self, u: &[f64], y: f64) -> Result<f64, Self::Error> {
///         if u.len() != 1 { return Err(EstimatorErrorKind::DimensionMismatch); }
///         if !(y.is_finite() && u[0].is_finite()) {
///             return Err(EstimatorErrorKind::NonFiniteSample);
///         }
///         let w = self.predict(u);
///         (self.u1, self.w1) = (u[0], w);
///         Ok(y - w)
///     }
///     fn parameters(&self) -> &[f64] { &self.theta }
///     fn reset(&mut self) { (self.u1, self.w1) = (0.0, 0.0); }
///     fn n_regressors(&self) -> usize { 1 }
///     fn predict(&self, _u: &[f64]) -> f64 { self.theta[0] * self.u1 - self.theta[1] * self.w1 }
/// }
/// impl InputOutputEstimator for FixedOe {
///     fn n_inputs(&self) -> usize { 1 }
/// }
///
/// let mut m = FixedOe { theta: [0.5, -0.8], u1: 0.0, w1: 0.0 };
/// assert_eq!(m.update_io(&[1.0], 0.0)?, 0.0); // ŷ_0 = 0
/// assert_eq!(m.predict_io(&[0.0]), 0.5); // ŷ_1 = b·u_0
/// assert_eq!(m.update_io(&[0.0], 0.5)?, 0.0);
/// assert!((m.predict_io(&[0.0]) - 0.4).abs() < 1e-15); // 0.8·0.5
/// assert!(m.update_io(&[f64::NAN], 0.0).is_err());
/// # Ok::<(), EstimatorErrorKind>(())
/// ```
pub trait InputOutputEstimator<T: Scalar = f64>: Estimator<T> {
    /// The number of inputs, the length of the `u` that `update` takes.
    fn n_inputs(&self) -> usize;

    /// [`Estimator::update`] under the name of what it takes: one sample of
    /// the inputs `u_t` and the output `y_t`; returns `y_t − ŷ_t`.
    ///
    /// # Errors
    ///
    /// As [`Estimator::update`].
    fn update_io(&mut self, u: &[T], y: T) -> Result<T, Self::Error> {
        self.update(u, y)
    }

    /// [`Estimator::predict`] under its own name: the prediction `ŷ_t` given
    /// the current inputs `u_t`.
    fn predict_io(&self, u: &[T]) -> T {
        self.predict(u)
    }
}

macro_rules! forward {
    ($($ptr:ty),*) => {$(
        impl<T: Scalar, E: Estimator<T> + ?Sized> Estimator<T> for $ptr {
            type Error = E::Error;
            crate::macros::forward_methods! {
                fn update(&mut self, phi: &[T], y: T) -> Result<T, Self::Error>;
                fn parameters(&self) -> &[T];
                fn reset(&mut self);
                fn n_parameters(&self) -> usize;
                fn n_regressors(&self) -> usize;
                fn predict(&self, phi: &[T]) -> T;
                fn residual(&self, phi: &[T], y: T) -> T;
                fn diagnostics(&self) -> Diagnostics<T>;
                fn update_weighted(&mut self, phi: &[T], y: T, weight: T) -> Result<T, Self::Error>;
                fn weighting(&self) -> Weighting;
            }
        }

        impl<T: Scalar, E: Covariance<T> + ?Sized> Covariance<T> for $ptr {
            crate::macros::forward_methods! {
                fn covariance(&self, out: &mut [T]);
            }
        }

        impl<T: Scalar, E: Forgetting<T> + ?Sized> Forgetting<T> for $ptr {
            crate::macros::forward_methods! {
                fn forgetting_factor(&self) -> T;
                fn set_forgetting_factor(&mut self, lambda: T) -> Result<(), Self::Error>;
            }
        }

        impl<T: Scalar, E: InputOutputEstimator<T> + ?Sized> InputOutputEstimator<T> for $ptr {
            crate::macros::forward_methods! {
                fn n_inputs(&self) -> usize;
                fn update_io(&mut self, u: &[T], y: T) -> Result<T, Self::Error>;
                fn predict_io(&self, u: &[T]) -> T;
            }
        }

        impl<T: Scalar, E: Freeze<T> + ?Sized> Freeze<T> for $ptr {
            crate::macros::forward_methods! {
                fn set_adaptation(&mut self, enabled: bool);
                fn adaptation_enabled(&self) -> bool;
            }
        }
    )*};
}

forward!(&mut E);
#[cfg(feature = "alloc")]
forward!(alloc::boxed::Box<E>);
