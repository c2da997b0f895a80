//! The direct self-tuner: Åström & Wittenmark's basic direct self-tuning
//! regulator (1973).
//!
//! No model of `A`, `B` or `C` is formed. The estimator fits the `d`-step
//! minimum-variance predictor's polynomials directly,
//!
//! ```text
//! y_{t+d} = R(q⁻¹) u_t + S(q⁻¹) y_t + ε_{t+d}
//! R = r0 + r1 q⁻¹ + … + r_{nr−1} q^{−(nr−1)},   S = s0 + s1 q⁻¹ + … + s_{ns−1} q^{−(ns−1)},
//! ```
//!
//! as the regression `y_t = φ_tᵀ θ + ε_t` with
//!
//! ```text
//! φ_t = [y_{t−d} … y_{t−d−ns+1},  u_{t−d} … u_{t−d−nr+1}],   θ = [s0 … s_{ns−1}, r0 … r_{nr−1}]
//! ```
//!
//! and the input sets the predicted output to the reference,
//! `R̂ u_t + Ŝ y_t = w_t`:
//!
//! ```text
//! u_t = (w_t − Σ_{i<ns} ŝᵢ y_{t−i} − Σ_{1≤j<nr} r̂_j u_{t−j}) / r0.
//! ```
//!
//! `R` and `S` are determined only up to a common factor in closed loop
//! (the law ties `u_t` to `y_t`), so by default `r0` is fixed at a
//! user-given `β0` ([`LeadingCoefficient::Fixed`], as in the 1973 paper):
//! the target is then `y_t − β0 u_{t−d}` and `r0` leaves `θ`. With
//! [`LeadingCoefficient::Estimated`] `r0` is estimated like the rest (the
//! non-uniqueness is then left to the prior and the excitation, exactly as in
//! indirect MV with RLS); at `d = 1` with `ns = na`, `nr = nb` this is plain
//! RLS on an ARX model plus the MV law (`S = −q(A − 1)`, `R = B`), and the
//! crate's test `direct_equals_rls_mv_at_d1` checks that to 1e-12.
//!
//! **The self-tuning property** (Åström & Wittenmark 1973): if the estimates
//! converge and the closed-loop signals are bounded and ergodic, then
//! `r_y(τ) = 0` for `τ = d … d + ns − 1` and `r_yu(τ) = 0` for
//! `τ = d … d + nr − 1`; if moreover `d` is the true delay, `B` is minimum
//! phase, `nr − 1 ≥ nb + d − 2` and `ns − 1 ≥ max(na − 1, nc − d)`, the limit
//! is the minimum-variance controller for the ARMAX plant
//! `A y = q^{−d} B u + C e`, although the noise is coloured and no `C` is
//! estimated. Convergence is not part of the theorem (Ljung 1977 gives a
//! sufficient condition: `(b0/β0)/C − 1/2` strictly positive real). The
//! tests `direct_mv_reaches_the_floor_at_d1` and `…_at_d2` (top-level
//! `tests/mv_floor.rs`) check that the output variance reaches the floor
//! `σ² Σ fᵢ²` of `C = A F + q^{−d} G` (see `docs/control.md`, §1b–1c).
//!
//! # Reference
//!
//! K. J. Åström and B. Wittenmark, "On self tuning regulators",
//! *Automatica* 9 (1973) 185–199; Åström & Wittenmark, *Adaptive Control*,
//! 2nd ed. (1995), §4.4 (Algorithm 4.3).

use alloc::vec;
use alloc::vec::Vec;
use selftune_core::{Controller, Diagnostics, Estimator, EstimatorFlags, Health, Scalar};

use crate::error::{finite, positive, ControlConfigError, RegulatorError};
use crate::history::SignalHistory;
use crate::Actuator;

/// How the direct self-tuner treats `r0`, the leading coefficient of `R`.
///
/// # Examples
///
/// ```
/// use selftune_control::direct::LeadingCoefficient;
///
/// let fixed = LeadingCoefficient::Fixed(0.5); // β0
/// assert_eq!(fixed.estimated_parameters(), 0);
/// assert_eq!(LeadingCoefficient::<f64>::Estimated.estimated_parameters(), 1);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum LeadingCoefficient<T> {
    /// `r0 = β0`, not estimated (Åström & Wittenmark 1973); `β0 ≠ 0` should
    /// have the sign of `b0` and about its size.
    Fixed(T),
    /// `r0` estimated with the rest of `θ` (its prior is the estimator's).
    Estimated,
}

impl<T> LeadingCoefficient<T> {
    /// How many entries of `θ` this choice adds (0 or 1).
    pub fn estimated_parameters(&self) -> usize {
        match self {
            LeadingCoefficient::Fixed(_) => 0,
            LeadingCoefficient::Estimated => 1,
        }
    }
}

/// Builds a [`DirectMv`]; see [`DirectMv::builder`]. Setters store, [`build`](Self::build) validates.
#[derive(Debug, Clone)]
pub struct DirectMvBuilder<E, T> {
    estimator: E,
    nr: usize,
    ns: usize,
    d: usize,
    leading: LeadingCoefficient<T>,
    actuator: Actuator<T>,
    min_gain: T,
    initial_input: T,
    initial_output: Option<T>,
}

/// The direct self-tuning regulator (see the [module docs](self)).
///
/// Generic over any [`Estimator`] with `ns + nr` parameters (`ns + nr − 1`
/// with `r0` fixed), behind the core [`Controller`] trait, with the
/// regulator's safeguards: the [`Actuator`]'s range and rate limit, a
/// non-finite measurement held ([`Health::MEASUREMENT_REJECTED`]), a
/// near-zero `r̂0` or a non-finite input answered by holding the last applied
/// input ([`Health::FALLBACK`]), rejected estimator updates counted.
///
/// # Examples
///
/// `y_{t+1} = 0.9 y_t + 0.5 u_t` has `S = 0.9`, `R = 0.5`; with `r0 = β0 = 0.5`
/// fixed and the right `ŝ0` as the prior, the first input is deadbeat:
///
/// ```
/// use selftune_control::direct::{DirectMv, LeadingCoefficient};
/// use selftune_control::KnownModel;
/// use selftune_core::Controller;
///
/// let estimator = KnownModel::new(&[0.9])?; // θ = [s0] (r0 fixed)
/// let mut c = DirectMv::builder(estimator)
///     .orders(1, 1, 1)
///     .leading(LeadingCoefficient::Fixed(0.5))
///     .build()?;
/// let u = c.control(1.0, 0.0)?; // (w − 0.9·0) / 0.5
/// assert_eq!(u, 2.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct DirectMv<E, T: Scalar = f64> {
    estimator: E,
    nr: usize,
    ns: usize,
    d: usize,
    leading: LeadingCoefficient<T>,
    actuator: Actuator<T>,
    min_gain: T,
    initial_input: T,
    initial_output: Option<T>,
    /// `y_{t−1} … y_{t−d−ns+1}` before `y_t` is recorded, newest first.
    outputs: SignalHistory<T>,
    /// `u_{t−1} … u_{t−d−nr+1}`, newest first.
    inputs: SignalHistory<T>,
    phi: Vec<T>,
    filled_outputs: usize,
    filled_inputs: usize,
    last_output: Option<T>,
    last_applied: T,
    last_command: T,
    pending: bool,
    adaptation: bool,
    health: Health,
    samples: u64,
    rejected_updates: u64,
}

impl<E: Estimator<T>, T: Scalar> DirectMvBuilder<E, T> {
    /// `nr` coefficients of `R`, `ns` of `S`, the horizon `d` (default 2, 2, 1).
    pub fn orders(mut self, nr: usize, ns: usize, d: usize) -> Self {
        (self.nr, self.ns, self.d) = (nr, ns, d);
        self
    }

    /// How `r0` is treated (default [`LeadingCoefficient::Fixed`]`(1)`).
    pub fn leading(mut self, leading: LeadingCoefficient<T>) -> Self {
        self.leading = leading;
        self
    }

    /// The actuator range and rate limit (default unlimited).
    pub fn actuator(mut self, actuator: Actuator<T>) -> Self {
        self.actuator = actuator;
        self
    }

    /// The smallest `|r0|` the law divides by (default `1e-9`).
    pub fn min_gain(mut self, min_gain: T) -> Self {
        self.min_gain = min_gain;
        self
    }

    /// The input applied before the first sample (default 0).
    pub fn initial_input(mut self, u: T) -> Self {
        self.initial_input = u;
        self
    }

    /// Fills the history as if the plant had rested at this output and the
    /// initial input forever, so the estimator updates from the first sample
    /// (default: an empty history; the estimator waits until it is complete).
    /// The same option as the regulator's
    /// [`initial_output`](crate::SelfTuningRegulatorBuilder::initial_output).
    pub fn initial_output(mut self, y: T) -> Self {
        self.initial_output = Some(y);
        self
    }

    /// Validates and builds the controller.
    ///
    /// # Errors
    ///
    /// [`ControlConfigError::OutOfRange`] naming `nr`, `ns` or `d` when one
    /// is zero; [`ControlConfigError::NotPositive`] naming `min_gain`;
    /// [`ControlConfigError::NonFinite`] naming `beta0` or `initial_input`;
    /// [`ControlConfigError::OutOfRange`] naming `beta0` for `|β0|` below
    /// `min_gain`; [`ControlConfigError::ParameterCount`] when the estimator
    /// does not have `ns + nr` (`ns + nr − 1` with `r0` fixed) parameters.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::direct::{DirectMv, LeadingCoefficient};
    /// use selftune_control::{ControlConfigError, KnownModel};
    ///
    /// let est = || KnownModel::new(&[0.0; 3]).unwrap();
    /// assert!(DirectMv::builder(est()).orders(2, 2, 1).build().is_ok()); // 2 + 2 − 1
    /// let err = DirectMv::builder(est()).orders(2, 2, 0).build().unwrap_err();
    /// assert!(matches!(err, ControlConfigError::OutOfRange { field: "d", .. }));
    /// let err = DirectMv::builder(est()).orders(2, 2, 1).leading(LeadingCoefficient::Estimated).build();
    /// assert_eq!(err.unwrap_err(), ControlConfigError::ParameterCount { expected: 4, found: 3 });
    /// let err = DirectMv::builder(est()).orders(2, 2, 1).leading(LeadingCoefficient::Fixed(0.0)).build();
    /// assert!(matches!(err.unwrap_err(), ControlConfigError::OutOfRange { field: "beta0", .. }));
    /// ```
    pub fn build(self) -> Result<DirectMv<E, T>, ControlConfigError> {
        for (field, v) in [("nr", self.nr), ("ns", self.ns), ("d", self.d)] {
            if v == 0 {
                return Err(ControlConfigError::OutOfRange {
                    field,
                    range: "≥ 1",
                    value: 0.0,
                });
            }
        }
        let min_gain = positive("min_gain", f64_of(self.min_gain))?;
        finite("initial_input", f64_of(self.initial_input))?;
        if let Some(y) = self.initial_output {
            finite("initial_output", f64_of(y))?;
        }
        if let LeadingCoefficient::Fixed(b) = self.leading {
            let b = finite("beta0", f64_of(b))?;
            if b.abs() < min_gain {
                return Err(ControlConfigError::OutOfRange {
                    field: "beta0",
                    range: "|β0| ≥ min_gain",
                    value: b,
                });
            }
        }
        let expected = self.ns + self.nr - 1 + self.leading.estimated_parameters();
        let found = self.estimator.n_parameters();
        if found != expected {
            return Err(ControlConfigError::ParameterCount { expected, found });
        }
        let mut c = DirectMv {
            estimator: self.estimator,
            nr: self.nr,
            ns: self.ns,
            d: self.d,
            leading: self.leading,
            actuator: self.actuator,
            min_gain: self.min_gain,
            initial_input: self.actuator.clamp(self.initial_input),
            initial_output: self.initial_output,
            outputs: SignalHistory::new(self.d + self.ns - 1, T::zero()),
            inputs: SignalHistory::new(self.d + self.nr - 1, T::zero()),
            phi: vec![T::zero(); expected],
            filled_outputs: 0,
            filled_inputs: 0,
            last_output: None,
            last_applied: T::zero(),
            last_command: T::zero(),
            pending: false,
            adaptation: true,
            health: Health::NONE,
            samples: 0,
            rejected_updates: 0,
        };
        c.restore();
        Ok(c)
    }
}

fn f64_of<T: Scalar>(x: T) -> f64 {
    x.to_f64().unwrap_or(f64::NAN)
}

impl<E: Estimator<T>, T: Scalar> DirectMv<E, T> {
    /// A builder around `estimator`: `nr = ns = 2`, `d = 1`, `r0` fixed at 1,
    /// no actuator limits, `min_gain = 1e-9`, initial input 0.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::direct::DirectMv;
    /// use selftune_control::KnownModel;
    ///
    /// let c = DirectMv::builder(KnownModel::new(&[0.0; 3])?).build()?;
    /// assert_eq!(c.orders(), (2, 2, 1));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn builder(estimator: E) -> DirectMvBuilder<E, T> {
        DirectMvBuilder {
            estimator,
            nr: 2,
            ns: 2,
            d: 1,
            leading: LeadingCoefficient::Fixed(T::one()),
            actuator: Actuator::unlimited(),
            min_gain: T::from(1e-9).unwrap_or_else(T::epsilon),
            initial_input: T::zero(),
            initial_output: None,
        }
    }

    /// `(nr, ns, d)`.
    pub fn orders(&self) -> (usize, usize, usize) {
        (self.nr, self.ns, self.d)
    }

    /// The treatment of `r0`.
    pub fn leading(&self) -> LeadingCoefficient<T> {
        self.leading
    }

    /// The estimator.
    pub fn estimator(&self) -> &E {
        &self.estimator
    }

    /// `Ŝ`'s coefficients `ŝ0 … ŝ_{ns−1}`.
    pub fn s(&self) -> &[T] {
        &self.estimator.parameters()[..self.ns]
    }

    /// `R̂`'s coefficients after `r0`: `r̂1 … r̂_{nr−1}`.
    pub fn r_tail(&self) -> &[T] {
        let p = self.estimator.parameters();
        &p[self.ns + self.leading.estimated_parameters()..]
    }

    /// `r0`: `β0`, or its current estimate.
    pub fn r0(&self) -> T {
        match self.leading {
            LeadingCoefficient::Fixed(b) => b,
            LeadingCoefficient::Estimated => self.estimator.parameters()[self.ns],
        }
    }

    /// Enables or freezes adaptation (the law keeps acting).
    pub fn set_adaptation(&mut self, enabled: bool) {
        self.adaptation = enabled;
    }

    /// Samples handled since the start or the last reset.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// Estimator updates that returned an error.
    pub fn rejected_updates(&self) -> u64 {
        self.rejected_updates
    }

    fn restore(&mut self) {
        let rest = self.initial_output;
        self.outputs.fill(rest.unwrap_or_else(T::zero));
        self.inputs
            .fill(rest.map_or_else(T::zero, |_| self.initial_input));
        let filled = rest.is_some();
        self.filled_outputs = if filled { self.outputs.capacity() } else { 0 };
        self.filled_inputs = if filled { self.inputs.capacity() } else { 0 };
        self.last_output = rest;
        self.last_applied = self.initial_input;
        self.last_command = self.initial_input;
        self.pending = false;
        self.health = Health::NONE;
        self.samples = 0;
        self.rejected_updates = 0;
        self.phi.fill(T::zero());
    }

    fn record_applied(&mut self, u: T) {
        self.inputs.push(u);
        self.filled_inputs = (self.filled_inputs + 1).min(self.inputs.capacity());
        self.last_applied = u;
        self.pending = false;
    }

    /// One estimator update with `y_t` (the history still ends at `t − 1`).
    fn update(&mut self, y: T) {
        let complete = self.filled_outputs >= self.outputs.capacity()
            && self.filled_inputs >= self.inputs.capacity();
        if !(self.adaptation && complete) {
            return;
        }
        let (ns, lag) = (self.ns, self.d - 1);
        for (i, p) in self.phi[..ns].iter_mut().enumerate() {
            *p = self.outputs.lag(lag + i);
        }
        let (target, first) = match self.leading {
            LeadingCoefficient::Fixed(b) => (y - b * self.inputs.lag(lag), 1),
            LeadingCoefficient::Estimated => (y, 0),
        };
        for (j, p) in self.phi[ns..].iter_mut().enumerate() {
            *p = self.inputs.lag(lag + first + j);
        }
        match self.estimator.update(&self.phi, target) {
            Ok(_) => {
                if self
                    .estimator
                    .diagnostics()
                    .flags
                    .contains(EstimatorFlags::GUARD_ACTIVE)
                {
                    self.health.insert(Health::ESTIMATOR_GUARD);
                }
            }
            Err(_) => {
                self.rejected_updates += 1;
                self.health.insert(Health::ESTIMATOR_GUARD);
            }
        }
    }

    /// The law's input with `y_t` recorded at lag 0; `None` for a small
    /// `r0` or a non-finite result.
    fn law(&self, w: T) -> Option<T> {
        let r0 = self.r0();
        if r0.is_nan() || r0.abs() < self.min_gain {
            return None;
        }
        let mut acc = w;
        for (i, &s) in self.s().iter().enumerate() {
            acc = acc - s * self.outputs.lag(i);
        }
        for (j, &r) in self.r_tail().iter().enumerate() {
            acc = acc - r * self.inputs.lag(j);
        }
        let u = acc / r0;
        u.is_finite().then_some(u)
    }

    fn limit(&mut self, command: T) -> T {
        let (mut u, h) = self.actuator.limit(command, self.last_applied);
        self.health.insert(h);
        if !u.is_finite() {
            u = self.actuator.clamp(self.last_applied);
            self.health.insert(Health::FALLBACK);
        }
        self.last_command = u;
        self.pending = true;
        self.samples += 1;
        u
    }
}

impl<E: Estimator<T>, T: Scalar> Controller<T> for DirectMv<E, T> {
    type Error = RegulatorError;

    /// One sample: the estimator update with `y_t`, then the law.
    ///
    /// # Errors
    ///
    /// [`RegulatorError::NonFiniteReference`] if `reference` is not finite
    /// (the state is then unchanged). A non-finite measurement is held.
    fn control(&mut self, reference: T, measurement: T) -> Result<T, RegulatorError> {
        if !reference.is_finite() {
            return Err(RegulatorError::NonFiniteReference);
        }
        if self.pending {
            self.record_applied(self.last_command);
        }
        self.health = if self.adaptation {
            Health::NONE
        } else {
            Health::FROZEN
        };
        if !measurement.is_finite() {
            self.health.insert(Health::MEASUREMENT_REJECTED);
            // keep the time alignment: repeat the last valid output, not counted
            let held = self.last_output.unwrap_or_else(T::zero);
            self.outputs.push(held);
            return Ok(self.limit(self.last_applied));
        }
        self.update(measurement);
        self.outputs.push(measurement);
        self.filled_outputs = (self.filled_outputs + 1).min(self.outputs.capacity());
        self.last_output = Some(measurement);
        let command = match self.law(reference) {
            Some(u) => u,
            None => {
                self.health.insert(Health::FALLBACK);
                self.last_applied
            }
        };
        Ok(self.limit(command))
    }

    fn applied(&mut self, u: T) {
        if u.is_finite() {
            self.record_applied(u);
        }
    }

    fn reset(&mut self) {
        self.estimator.reset();
        self.restore();
    }

    fn health(&self) -> Health {
        self.health
    }

    fn estimates(&self) -> &[T] {
        self.estimator.parameters()
    }

    fn estimator_diagnostics(&self) -> Option<Diagnostics<T>> {
        Some(self.estimator.diagnostics())
    }
}
