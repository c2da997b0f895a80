//! Adaptive generalized predictive control (Clarke, Mohtadi & Tuffs 1987) on
//! the regulator's incremental (CARIMA) model, with amplitude and rate limits
//! on the input solved as a small QP.
//!
//! The model is the one a [`SelfTuningRegulator`](crate::SelfTuningRegulator)
//! with an incremental model gives its design: `Ā(q⁻¹) y_t = q^{−d} B̂(q⁻¹)
//! Δu_t` with `Ā = (1 − q⁻¹) Â` (the CARIMA model `Â Δy = q^{−d} B̂ Δu + e`,
//! `T = 1`), or with the [`T`-filter](GpcBuilder::t_filter) and a model
//! with a noise polynomial `Ĉ` (ELS/RML) `Â Δy = q^{−d} B̂ Δu + Ĉ e`,
//! `T = Ĉ`. Each sample, from the current `Ā`, `B̂` (and `Ĉ`):
//!
//! - the impulse response `h_k` of `q^{−d} B̂ / Ā` (`Δu → y`, i.e. the step
//!   response of `q^{−d} B̂ / Â`), `k = 0 … N₂`, by the model's recursion;
//! - the free response `f_{t+j}`, `j = 1 … N₂`: the model run forward from
//!   the measured history with all future moves zero; with the `T`-filter,
//!   from the history filtered by `1/Ĉ` and mapped back by `Ĉ` (the optimal
//!   predictor of the model with coloured noise, `gpc/tfilter.rs`);
//! - the reference `r_{t+j} = w` or, with a reference trajectory of time
//!   constant `τ` samples, `r_{t+j} = w − αʲ (w − y_t)`, `α = e^{−1/τ}`;
//! - the moves `x = (Δu_t, …, Δu_{t+N_u−1})` minimizing
//!
//! ```text
//! J = Σ_{j=N₁}^{N₂} (f_{t+j} + (G x)_j − r_{t+j})² + λ Σ_{i<N_u} x_i²,     G_{ji} = h_{j−i},
//! ```
//!
//! with `λ` the [`move_penalty`](GpcBuilder::move_penalty): unconstrained,
//! `x = (GᵀG + λI)⁻¹ Gᵀ (r − f)` by a hand-written `N_u × N_u` Cholesky over
//! preallocated storage. With [input limits](GpcBuilder::input_limits) or a
//! [rate limit](GpcBuilder::rate_limit) the constraints on every move,
//! `|x_i| ≤ Δ` and `u_min ≤ u_{t−1} + x_0 + … + x_i ≤ u_max`, make it a QP
//! over the `N_u` moves, solved by a small primal active-set method
//! (`gpc/qp.rs`). If the unconstrained solution satisfies the constraints it
//! is used as is, so with inactive constraints the constrained law equals the
//! unconstrained one exactly. Only the first move `Δu_t = x_0` is applied
//! (receding horizon).
//!
//! With `N₁ = N₂ = d`, `N_u = 1` and `T = 1` the law is
//! `Δu_t = b̂₀ (w − f_{t+d}) / (b̂₀² + λ)`: the incremental GMV law (14) with
//! `u* = 0` and `ρ = λ / b̂₀`, and minimum variance for `λ = 0`. With
//! `T = Ĉ` it is GMV with `Ĉ` for a fixed model (and with `λ = 0` it reaches
//! the `d`-step minimum-variance floor of a plant with coloured noise).
//!
//! ## Reference
//!
//! D. W. Clarke, C. Mohtadi, P. S. Tuffs, "Generalized predictive control —
//! Part I. The basic algorithm", *Automatica* 23(2), 137–148 (1987);
//! E. F. Camacho, C. Bordons, *Model Predictive Control*, 2nd ed. (Springer,
//! 2007), ch. 4 (GPC) and ch. 7 (constraints); D. W. Clarke, C. Mohtadi,
//! P. S. Tuffs, "Generalized predictive control — Part II. Extensions and
//! interpretations", *Automatica* 23(2), 149–160 (1987), for the `T`-filter.

use alloc::vec;
use alloc::vec::Vec;
use selftune_core::{ArxOrders, Scalar};

use crate::design::{Action, Design, DesignInput, DesignSetup, FallbackReason};
use crate::ControlConfigError;

mod qp;
mod tfilter;

pub use tfilter::T_FILTER_RADIUS;

use qp::ActiveSetQp;
use tfilter::TFilter;

/// The builder of a [`Gpc`]: infallible setters, one fallible
/// [`build`](Self::build).
#[derive(Debug, Clone)]
pub struct GpcBuilder<T = f64> {
    n1: usize,
    n2: usize,
    nu: usize,
    move_penalty: T,
    tau: Option<T>,
    limits: Option<(T, T)>,
    rate: Option<T>,
    level: Option<T>,
    t_filter: bool,
}

impl<T: Scalar> GpcBuilder<T> {
    /// The output horizons `N₁ ≤ N₂` (samples; default `1`, `10`).
    pub fn horizons(mut self, n1: usize, n2: usize) -> Self {
        self.n1 = n1;
        self.n2 = n2;
        self
    }

    /// The control horizon `N_u` (moves; default `1`).
    pub fn control_horizon(mut self, nu: usize) -> Self {
        self.nu = nu;
        self
    }

    /// The move penalty `λ ≥ 0` on `Δu²` (default `0`). Not the forgetting
    /// factor, and not the GMV control penalty `ρ` (here `λ = ρ·b̂₀`).
    pub fn move_penalty(mut self, lambda: T) -> Self {
        self.move_penalty = lambda;
        self
    }

    /// A first-order reference trajectory with time constant `τ > 0` samples:
    /// `r_{t+j} = w − αʲ (w − y_t)`, `α = e^{−1/τ}`. Default: none (`r = w`).
    pub fn reference_time_constant(mut self, tau_samples: T) -> Self {
        self.tau = Some(tau_samples);
        self
    }

    /// Amplitude limits `u_min < u_max` on the plant input over the whole
    /// control horizon (absolute units). Default: none.
    pub fn input_limits(mut self, u_min: T, u_max: T) -> Self {
        self.limits = Some((u_min, u_max));
        self
    }

    /// A rate limit `|Δu| ≤ Δ` per sample on every move. Default: none.
    pub fn rate_limit(mut self, max_step: T) -> Self {
        self.rate = Some(max_step);
        self
    }

    /// The plant input before the first sample, for the amplitude limits (the
    /// design integrates the applied increments from it). Default: the
    /// operating point's `u₀` given to [`start`](Design::start).
    pub fn initial_input_level(mut self, u: T) -> Self {
        self.level = Some(u);
        self
    }

    /// The `T`-filter with `T = Ĉ` (default off): when the model has a noise
    /// polynomial `Ĉ` (an ELS or RML estimator), the free response is the
    /// optimal predictor of `Â Δy = q^{−d} B̂ Δu + Ĉ e`, from `y` and `Δu`
    /// filtered by `1/Ĉ`. A `Ĉ` with a root outside the circle of radius
    /// [`T_FILTER_RADIUS`] is not used (the last one inside is; `T = 1`
    /// before any). Without `Ĉ` (`nc = 0`) it changes nothing.
    ///
    /// With the filter the design keeps the filter states: each
    /// [`compute`](Design::compute) advances them by one sample (call it once
    /// per sample, as the regulator does).
    pub fn t_filter(mut self, on: bool) -> Self {
        self.t_filter = on;
        self
    }

    /// Validates the configuration.
    ///
    /// # Errors
    ///
    /// [`ControlConfigError::OutOfRange`] for `N₁ = 0`, `N₂ < N₁`, `N_u = 0`
    /// or `N_u > N₂`; [`ControlConfigError::NonFinite`] /
    /// [`ControlConfigError::Negative`] for the move penalty;
    /// [`ControlConfigError::NotPositive`] for `τ` or the rate limit;
    /// [`ControlConfigError::EmptyRange`] for input limits that are not
    /// ordered; [`ControlConfigError::NonFinite`] for any other non-finite value.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{ControlConfigError, Gpc};
    ///
    /// let gpc = Gpc::<f64>::builder().horizons(1, 10).control_horizon(3).move_penalty(0.1).build()?;
    /// assert_eq!(gpc.horizons(), (1, 10, 3));
    /// let err = Gpc::<f64>::builder().horizons(5, 2).build().unwrap_err();
    /// assert!(matches!(err, ControlConfigError::OutOfRange { field: "n2", .. }));
    /// # Ok::<(), ControlConfigError>(())
    /// ```
    pub fn build(self) -> Result<Gpc<T>, ControlConfigError> {
        self.check_horizons()?;
        let lambda = self.move_penalty;
        if !lambda.is_finite() {
            return Err(ControlConfigError::NonFinite {
                field: "move_penalty",
            });
        }
        if lambda < T::zero() {
            return Err(ControlConfigError::Negative {
                field: "move_penalty",
                value: lambda.to_f64().unwrap_or(f64::NAN),
            });
        }
        self.check_input_settings()?;
        let alpha = self.tau.map(|tau| (-T::one() / tau).exp());
        Ok(Gpc {
            n1: self.n1,
            n2: self.n2,
            nu: self.nu,
            lambda,
            alpha,
            limits: self.limits,
            rate: self.rate,
            level_setting: self.level,
            level0: T::zero(),
            level: T::zero(),
            orders: None,
            h: Vec::new(),
            f: Vec::new(),
            ybuf: Vec::new(),
            vbuf: Vec::new(),
            e: Vec::new(),
            hess: Vec::new(),
            chol: Vec::new(),
            g: Vec::new(),
            x: Vec::new(),
            a: Vec::new(),
            b: Vec::new(),
            neg_g: Vec::new(),
            qp: ActiveSetQp::new(0, 0),
            t_filter: self.t_filter,
            tf: None,
        })
    }
    /// `1 ≤ N₁ ≤ N₂ ≤ MAX_HORIZON`, `1 ≤ Nu ≤ min(N₂, MAX_MOVES)`.
    fn check_horizons(&self) -> Result<(), ControlConfigError> {
        let range = |field: &'static str, ok: bool, range: &'static str, v: usize| {
            if ok {
                Ok(())
            } else {
                Err(ControlConfigError::OutOfRange {
                    field,
                    range,
                    value: v as f64,
                })
            }
        };
        range(
            "n1",
            (1..=MAX_HORIZON).contains(&self.n1),
            "[1, 1000]",
            self.n1,
        )?;
        range(
            "n2",
            (self.n1..=MAX_HORIZON).contains(&self.n2),
            "[n1, 1000]",
            self.n2,
        )?;
        range(
            "nu",
            (1..=self.n2.min(MAX_MOVES)).contains(&self.nu),
            "[1, min(n2, 32)]",
            self.nu,
        )
    }

    /// The reference time constant, the rate limit, the input limits and
    /// the initial input level.
    fn check_input_settings(&self) -> Result<(), ControlConfigError> {
        let positive = |field: &'static str, v: Option<T>| match v {
            Some(v) if !v.is_finite() => Err(ControlConfigError::NonFinite { field }),
            Some(v) if v <= T::zero() => Err(ControlConfigError::NotPositive {
                field,
                value: v.to_f64().unwrap_or(f64::NAN),
            }),
            _ => Ok(()),
        };
        positive("reference_time_constant", self.tau)?;
        positive("rate_limit", self.rate)?;
        if let Some((lo, hi)) = self.limits {
            if !(lo.is_finite() && hi.is_finite()) {
                return Err(ControlConfigError::NonFinite {
                    field: "input_limits",
                });
            }
            if lo >= hi {
                return Err(ControlConfigError::EmptyRange {
                    field: "input_limits",
                    min: lo.to_f64().unwrap_or(f64::NAN),
                    max: hi.to_f64().unwrap_or(f64::NAN),
                });
            }
        }
        if let Some(u) = self.level {
            if !u.is_finite() {
                return Err(ControlConfigError::NonFinite {
                    field: "initial_input_level",
                });
            }
        }
        Ok(())
    }
}

/// The longest output horizon `N₂` accepted.
pub const MAX_HORIZON: usize = 1000;
/// The longest control horizon `N_u` accepted.
pub const MAX_MOVES: usize = 32;

/// Adaptive GPC on the incremental model; see the [module docs](self).
///
/// Implements [`Design`] (so a [`SelfTuningRegulator`](crate::SelfTuningRegulator)
/// runs it with any estimator); [`start`](Design::start) refuses a model that
/// is not incremental. `compute` allocates nothing.
///
/// # Examples
///
/// With `N₁ = N₂ = d = 1`, `N_u = 1` and no move penalty GPC is incremental
/// minimum variance: the move puts the one-step prediction on the reference.
///
/// ```
/// use selftune_control::{Design, DesignInput, DesignSetup, Gpc};
/// use selftune_core::{ArxOrders, ArxParameters, OperatingPoint};
///
/// // Â = 1 − 0.5q⁻¹, B̂ = 2: Ā = (1 − q⁻¹)Â = 1 − 1.5q⁻¹ + 0.5q⁻²
/// let orders = ArxOrders::new(2, 1, 1)?;
/// let theta = [-1.5, 0.5, 2.0];
/// let mut gpc = Gpc::<f64>::builder().horizons(1, 1).build()?;
/// gpc.start(&DesignSetup { orders, incremental: true, ..DesignSetup::absolute(orders) })?;
/// let x = DesignInput {
///     model: ArxParameters::new(orders, &theta)?,
///     outputs: &[1.0, 0.8, 0.0], // y_t, y_{t−1}, …
///     inputs: &[0.0],            // Δu_{t−1}, …
///     reference: 2.0,
///     measured: &[],
/// };
/// // free response f = 1.5·1 − 0.5·0.8 = 1.1; Δu = (2 − 1.1)/2
/// let du = gpc.compute(&x).input.unwrap();
/// assert!((du - 0.45).abs() < 1e-15);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Gpc<T = f64> {
    n1: usize,
    n2: usize,
    nu: usize,
    lambda: T,
    alpha: Option<T>,
    limits: Option<(T, T)>,
    rate: Option<T>,
    level_setting: Option<T>,
    /// The input level at start.
    level0: T,
    /// `u_{t−1}`: the level plus the applied increments.
    level: T,
    orders: Option<ArxOrders>,
    /// The impulse response `h_0 … h_{N₂}`.
    h: Vec<T>,
    /// The free response `f_{t+1} … f_{t+N₂}`.
    f: Vec<T>,
    /// `y` chronologically: the `na` measured values, then the predictions.
    ybuf: Vec<T>,
    /// `Δu` chronologically: the past moves the free response needs, then zeros.
    vbuf: Vec<T>,
    /// `r − f` over `N₁ … N₂`.
    e: Vec<T>,
    /// `GᵀG + λI`, row-major `N_u × N_u`.
    hess: Vec<T>,
    /// Its Cholesky factor (lower, row-major).
    chol: Vec<T>,
    /// `Gᵀ (r − f)`.
    g: Vec<T>,
    /// The moves.
    x: Vec<T>,
    /// The constraints `A x ≤ b` (row-major, `m × N_u`).
    a: Vec<T>,
    b: Vec<T>,
    /// `−Gᵀ(r − f)`, the QP's linear term.
    neg_g: Vec<T>,
    qp: ActiveSetQp<T>,
    /// Whether the `T`-filter was asked for.
    t_filter: bool,
    /// Its states, when asked for and the model has `Ĉ`.
    tf: Option<TFilter<T>>,
}

impl<T: Scalar> Gpc<T> {
    /// A builder; see [`GpcBuilder`].
    pub fn builder() -> GpcBuilder<T> {
        GpcBuilder {
            n1: 1,
            n2: 10,
            nu: 1,
            move_penalty: T::zero(),
            tau: None,
            limits: None,
            rate: None,
            level: None,
            t_filter: false,
        }
    }

    /// `(N₁, N₂, N_u)`.
    pub fn horizons(&self) -> (usize, usize, usize) {
        (self.n1, self.n2, self.nu)
    }

    /// Whether the `T`-filter with `Ĉ` was asked for (it acts only on a model
    /// with a noise polynomial).
    pub fn t_filter(&self) -> bool {
        self.t_filter
    }

    /// The move penalty `λ`.
    pub fn move_penalty(&self) -> T {
        self.lambda
    }

    /// Changes the move penalty (for example `λ = ρ·b̂₀` recomputed every
    /// sample); a negative or non-finite value is ignored.
    pub fn set_move_penalty(&mut self, lambda: T) {
        if lambda.is_finite() && lambda >= T::zero() {
            self.lambda = lambda;
        }
    }

    /// The input level `u_{t−1}` the amplitude limits are checked against.
    pub fn input_level(&self) -> T {
        self.level
    }

    /// The planned moves `Δu_t … Δu_{t+N_u−1}` of the last
    /// [`compute`](Design::compute).
    pub fn moves(&self) -> &[T] {
        &self.x
    }

    fn constrained(&self) -> bool {
        self.limits.is_some() || self.rate.is_some()
    }

    /// Whether `x` satisfies the constraints (to a rounding margin).
    fn feasible(&self) -> bool {
        let m = self.b.len();
        let n = self.nu;
        (0..m).all(|i| {
            let ax = self.a[i * n..(i + 1) * n]
                .iter()
                .zip(&self.x)
                .fold(T::zero(), |s, (&r, &v)| s + r * v);
            ax <= self.b[i]
        })
    }

    /// The right-hand sides `b` for the current level.
    fn constraint_bounds(&mut self) {
        let mut k = 0;
        for _ in 0..self.nu {
            if let Some(r) = self.rate {
                self.b[k] = r;
                self.b[k + 1] = r;
                k += 2;
            }
            if let Some((lo, hi)) = self.limits {
                self.b[k] = hi - self.level;
                self.b[k + 1] = self.level - lo;
                k += 2;
            }
        }
    }

    /// A feasible start: each move heads for the amplitude range at the
    /// largest allowed rate, then stays. `false` if the first move cannot
    /// reach the range (the QP is infeasible).
    fn feasible_start(&mut self) -> bool {
        let mut u = self.level;
        let mut ok = true;
        for i in 0..self.nu {
            let target = match self.limits {
                Some((lo, hi)) => u.max(lo).min(hi),
                None => u,
            };
            let mut step = target - u;
            if let Some(r) = self.rate {
                step = step.max(-r).min(r);
            }
            self.x[i] = step;
            u = u + step;
            if i == 0 {
                if let Some((lo, hi)) = self.limits {
                    ok = u >= lo && u <= hi;
                }
            }
        }
        ok
    }
}

impl<T: Scalar> Design<T> for Gpc<T> {
    /// Sizes the buffers for `setup.orders` and sets the input level.
    ///
    /// # Errors
    ///
    /// [`ControlConfigError::Unsupported`] for a model that is not
    /// incremental, or horizons that do not reach the delay (`N₂ − d + 1 <
    /// N_u`: a move would have no effect on the predicted outputs).
    fn start(&mut self, setup: &DesignSetup<T>) -> Result<(), ControlConfigError> {
        if !setup.incremental {
            return Err(ControlConfigError::Unsupported(
                "GPC needs an incremental (CARIMA) model",
            ));
        }
        let o = setup.orders;
        if self.n2 + 1 < o.nk() + self.nu {
            return Err(ControlConfigError::Unsupported(
                "GPC needs n2 − nk + 1 ≥ nu: every move must reach the output horizon",
            ));
        }
        let (na, nb, nk) = (o.na(), o.nb(), o.nk());
        let n2 = self.n2;
        let nu = self.nu;
        self.orders = Some(o);
        self.h = vec![T::zero(); n2 + 1];
        self.f = vec![T::zero(); n2 + 1];
        self.ybuf = vec![T::zero(); na + n2];
        self.vbuf = vec![T::zero(); (nk + nb).saturating_sub(2) + n2];
        self.e = vec![T::zero(); n2 + 1 - self.n1];
        self.hess = vec![T::zero(); nu * nu];
        self.chol = vec![T::zero(); nu * nu];
        self.g = vec![T::zero(); nu];
        self.x = vec![T::zero(); nu];
        self.neg_g = vec![T::zero(); nu];
        let per_move =
            2 * usize::from(self.rate.is_some()) + 2 * usize::from(self.limits.is_some());
        let m = per_move * nu;
        self.a = vec![T::zero(); m * nu];
        self.b = vec![T::zero(); m];
        let mut k = 0;
        for i in 0..nu {
            if self.rate.is_some() {
                self.a[k * nu + i] = T::one();
                self.a[(k + 1) * nu + i] = -T::one();
                k += 2;
            }
            if self.limits.is_some() {
                for j in 0..=i {
                    self.a[k * nu + j] = T::one();
                    self.a[(k + 1) * nu + j] = -T::one();
                }
                k += 2;
            }
        }
        if !o.is_siso() && self.t_filter && o.nc() > 0 {
            return Err(ControlConfigError::Unsupported(
                "GPC feedforward from measured inputs is not implemented with the T-filter",
            ));
        }
        self.qp = ActiveSetQp::new(nu, m);
        self.tf = (self.t_filter && o.nc() > 0)
            .then(|| TFilter::new(na, (nk + nb).saturating_sub(2), o.nc(), n2));
        self.level0 = self.level_setting.unwrap_or(setup.operating_point.u0);
        self.level = self.level0;
        Ok(())
    }

    fn compute(&mut self, x: &DesignInput<'_, T>) -> Action<T> {
        let o = x.model.orders();
        if self.orders != Some(o) {
            return Action::fallback(FallbackReason::NotStarted, None);
        }
        let (na, nb, nk) = (o.na(), o.nb(), o.nk());
        let past = (nk + nb).saturating_sub(2);
        let short = match self.tf {
            Some(_) => x.outputs.is_empty() || x.inputs.is_empty(),
            None => x.outputs.len() < na || x.inputs.len() < past,
        };
        let measured_short = (1..o.n_inputs()).any(|i| x.measured_history(i).is_none());
        if short || measured_short {
            return Action::fallback(FallbackReason::NotStarted, None);
        }
        let (a, b) = (x.model.a(), x.model.b());
        let n2 = self.n2;
        // impulse response of q^{−d} B̂ / Ā
        for k in 0..=n2 {
            let mut v = if k >= nk && k - nk < nb {
                b[k - nk]
            } else {
                T::zero()
            };
            for (i, &ai) in a.iter().enumerate().take(k) {
                v = v - ai * self.h[k - 1 - i];
            }
            self.h[k] = v;
        }
        if let Some(tf) = &mut self.tf {
            if !tf.update(x.model.c(), x.outputs, x.inputs) {
                return Action::fallback(FallbackReason::NonFinite, Some(T::zero()));
            }
            tf.free_response(a, b, nk, &mut self.f);
        } else {
            self.free_response(x, a, b, nk, past);
        }
        self.solve(x.outputs[0], x.reference)
    }

    /// Integrates the applied increment into the input level.
    fn applied(&mut self, v: T) {
        if v.is_finite() {
            self.level = self.level + v;
        }
    }

    fn reset(&mut self) {
        self.level = self.level0;
        if let Some(tf) = &mut self.tf {
            tf.reset();
        }
    }
}

impl<T: Scalar> Gpc<T> {
    /// The free response `f[1..=N₂]` with `T = 1`: the model run forward
    /// from the measured history with zero future moves.
    #[inline]
    fn free_response(&mut self, x: &DesignInput<'_, T>, a: &[T], b: &[T], nk: usize, past: usize) {
        let na = a.len();
        let n2 = self.n2;
        for i in 0..na {
            self.ybuf[na - 1 - i] = x.outputs[i];
        }
        for i in 0..past {
            self.vbuf[past - 1 - i] = x.inputs[i];
        }
        for j in 1..=n2 {
            let p = na - 1 + j;
            let mut v = T::zero();
            for (i, &ai) in a.iter().enumerate() {
                v = v - ai * self.ybuf[p - 1 - i];
            }
            // Δu_{t+j−nk−m} sits at vbuf[past + j − nk − m]; future ones are 0
            for (m, &bm) in b.iter().enumerate() {
                let q = past + j;
                if q >= nk + m && q - nk - m < past {
                    v = v + bm * self.vbuf[q - nk - m];
                }
            }
            // the measured inputs: Δv_{i,t+j−k_i−m}, the future ones zero
            // (each signal held at its value at t)
            v = v + held_increments(x, j);
            self.ybuf[p] = v;
            self.f[j] = v;
        }
    }

    /// The moves from the free response (unconstrained, or the QP), and the
    /// first one as the action.
    #[inline]
    fn solve(&mut self, y_t: T, w: T) -> Action<T> {
        let (n1, n2, nu) = (self.n1, self.n2, self.nu);
        // r − f over the output horizon
        let mut decay = T::one();
        for j in 1..=n2 {
            if let Some(alpha) = self.alpha {
                decay = decay * alpha;
            }
            if j >= n1 {
                let r = match self.alpha {
                    Some(_) => w - decay * (w - y_t),
                    None => w,
                };
                self.e[j - n1] = r - self.f[j];
            }
        }
        // GᵀG + λI and Gᵀe, G_{ji} = h_{j−i}
        for i in 0..nu {
            let mut s = T::zero();
            for j in n1.max(i)..=n2 {
                s = s + self.h[j - i] * self.e[j - n1];
            }
            self.g[i] = s;
            for k in 0..=i {
                let mut s = T::zero();
                for j in n1.max(i)..=n2 {
                    s = s + self.h[j - i] * self.h[j - k];
                }
                self.hess[i * nu + k] = s;
                self.hess[k * nu + i] = s;
            }
            self.hess[i * nu + i] = self.hess[i * nu + i] + self.lambda;
        }
        if !cholesky_solve(nu, &self.hess, &mut self.chol, &self.g, &mut self.x) {
            return Action::fallback(FallbackReason::SingularDesign, Some(T::zero()));
        }
        if self.constrained() {
            self.constraint_bounds();
            if !self.feasible() {
                for (ng, &g) in self.neg_g.iter_mut().zip(&self.g) {
                    *ng = -g;
                }
                if self.feasible_start() {
                    // a feasible point survives even a stopped iteration
                    let _ = self
                        .qp
                        .solve(&self.hess, &self.neg_g, &self.a, &self.b, &mut self.x);
                }
            }
        }
        let du = self.x[0];
        if !du.is_finite() {
            return Action::fallback(FallbackReason::NonFinite, Some(T::zero()));
        }
        Action::input(du, Some(T::zero()))
    }
}

/// Solves `H x = g` by the Cholesky factor `L` of `H` (`n × n`, row-major,
/// into `l`); `false` if `H` is not numerically positive definite.
fn cholesky_solve<T: Scalar>(n: usize, h: &[T], l: &mut [T], g: &[T], x: &mut [T]) -> bool {
    let scale = (0..n).fold(T::zero(), |s, i| s.max(h[i * n + i].abs()));
    let tiny = scale * T::epsilon() * T::from(n * 4).unwrap_or_else(T::one);
    for i in 0..n {
        for j in 0..=i {
            let mut s = h[i * n + j];
            for k in 0..j {
                s = s - l[i * n + k] * l[j * n + k];
            }
            if i == j {
                if s.is_nan() || s <= tiny {
                    return false;
                }
                l[i * n + i] = s.sqrt();
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
    }
    for i in 0..n {
        let s = (0..i).fold(g[i], |s, k| s - l[i * n + k] * x[k]);
        x[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let s = (i + 1..n).fold(x[i], |s, k| s - l[k * n + i] * x[k]);
        x[i] = s / l[i * n + i];
    }
    true
}

/// `Σ_i Σ_m d_{i,m} Δv_{i,t+j−k_i−m}` over the known increments (lag
/// `k_i + m − j ≥ 0`): the measured inputs' part of the free response
/// `f_{t+j}`, each signal held at its value at `t` (a zero future increment,
/// see [`feedforward`](crate::feedforward)). Zero for one input.
#[inline]
fn held_increments<T: Scalar>(x: &DesignInput<'_, T>, j: usize) -> T {
    let o = x.model.orders();
    let mut sum = T::zero();
    for i in 1..o.n_inputs() {
        let Some(h) = x.measured_history(i) else {
            continue;
        };
        let k = o.nk_of(i);
        for (m, &dm) in x.model.b_of(i).iter().enumerate() {
            if k + m >= j {
                sum = sum + dm * h[k + m - j];
            }
        }
    }
    sum
}
