//! The measured inputs of a MISO regulator: their history in model
//! variables and the full regressor `φ_t` formed from it and the SISO history.
//!
//! Each sample the loop gives `v_t` ([`Controller::measured_disturbances`](selftune_core::Controller::measured_disturbances))
//! before `control`; a sample without it holds the last values. In model
//! variables a measured value is
//!
//! - *absolute* (the regulator's operating point is the origin): `v` itself;
//! - *deviation*: `v − v₀`, with `v₀` the first value the loop gives (the
//!   plant is taken to start at its operating point, as for `(y₀, u₀)`);
//! - *incremental*: `Δv_t = v_t − v_{t−1}` (the first value's increment is zero).
//!
//! The history of input `i` holds
//! [`measured_segment_len`](crate::design::measured_segment_len) values
//! (at least `nk_i + nb_i`), `v_{i,t}` first: the layout of
//! [`DesignInput::measured`](crate::DesignInput::measured).

use alloc::vec;
use alloc::vec::Vec;
use selftune_core::{ArxOrders, Scalar};

use super::variables::ModelVariables;
use super::History;

/// The measured inputs' state (see the [module docs](self)).
#[derive(Debug, Clone)]
pub(super) struct Measured<T> {
    /// The estimator's (MISO) orders.
    orders: ArxOrders,
    /// The histories, input 1 first, newest first, in model variables.
    values: Vec<T>,
    /// The raw values at `t` and at `t − 1`, and the origin `v₀`.
    raw: Vec<T>,
    prev: Vec<T>,
    origin: Vec<T>,
    /// Whether the origin is the first value given (deviation variables
    /// around an operating point) or zero (absolute variables).
    origin_from_first: bool,
    /// A value was given since the start.
    started: bool,
    /// This sample's values are in the history (given or held).
    given: bool,
    /// The last values given were refused (wrong count or not finite): held.
    pub(super) refused: bool,
    incremental: bool,
    /// Samples recorded, capped at the longest history.
    filled: usize,
    longest: usize,
    /// The full regressor `φ_t` (the ARX part, MISO layout).
    pub(super) phi: Vec<T>,
}

impl<T: Scalar> Measured<T> {
    /// The state for MISO `orders` in `vars`; `None` for a SISO model.
    pub(super) fn new(orders: ArxOrders, vars: &ModelVariables<T>) -> Option<Self> {
        if orders.is_siso() {
            return None;
        }
        let m = orders.n_inputs() - 1;
        let len = crate::design::measured_history_len(orders);
        let longest = (1..orders.n_inputs())
            .map(|i| Self::segment_len(orders, i))
            .max()
            .unwrap_or(0);
        let op = vars.operating_point();
        Some(Self {
            orders,
            values: vec![T::zero(); len],
            raw: vec![T::zero(); m],
            prev: vec![T::zero(); m],
            origin: vec![T::zero(); m],
            origin_from_first: !(op.y0 == T::zero() && op.u0 == T::zero()),
            started: false,
            given: false,
            refused: false,
            incremental: !vars.is_deviation(),
            filled: 0,
            longest,
            phi: vec![T::zero(); orders.n_regressors()],
        })
    }

    fn segment_len(orders: ArxOrders, i: usize) -> usize {
        crate::design::measured_segment_len(orders, i)
    }

    /// The histories, in the layout of [`DesignInput::measured`](crate::DesignInput::measured).
    #[inline]
    pub(super) fn values(&self) -> &[T] {
        &self.values
    }

    /// Whether every history is complete.
    #[inline]
    pub(super) fn complete(&self) -> bool {
        self.filled >= self.longest
    }

    /// The value of measured input `k` (0-based among the measured) in model variables.
    #[inline]
    fn model_value(&self, k: usize) -> T {
        if self.incremental {
            self.raw[k] - self.prev[k]
        } else {
            self.raw[k] - self.origin[k]
        }
    }

    /// Writes this sample's model values at the head of each history,
    /// shifting first if `shift`.
    fn write(&mut self, shift: bool) {
        let mut start = 0;
        for i in 1..self.orders.n_inputs() {
            let len = Self::segment_len(self.orders, i);
            if len == 0 {
                continue;
            }
            let seg = start..start + len;
            if shift {
                self.values
                    .copy_within(seg.start..seg.end - 1, seg.start + 1);
            }
            self.values[seg.start] = self.model_value(i - 1);
            start += len;
        }
        if shift {
            self.filled = (self.filled + 1).min(self.longest);
        }
    }

    /// The loop's values at `t`; `false` (nothing recorded, the last values
    /// held at the next [`ensure`](Self::ensure)) for a wrong count or a
    /// non-finite value.
    pub(super) fn give(&mut self, v: &[T]) -> bool {
        if v.len() != self.raw.len() || v.iter().any(|x| !x.is_finite()) {
            self.refused = true;
            return false;
        }
        self.refused = false;
        if !self.started {
            self.started = true;
            if self.origin_from_first {
                self.origin.copy_from_slice(v);
            }
            self.raw.copy_from_slice(v);
        }
        let shift = !self.given;
        if shift {
            self.prev.copy_from_slice(&self.raw);
        }
        self.raw.copy_from_slice(v);
        self.write(shift);
        self.given = true;
        true
    }

    /// Makes sure this sample's values are in the history: the last values
    /// held when the loop gave none.
    #[inline]
    pub(super) fn ensure(&mut self) {
        if !self.given {
            self.prev.copy_from_slice(&self.raw);
            self.write(true);
            self.given = true;
        }
    }

    /// The sample is over: the next values given start a new one.
    #[inline]
    pub(super) fn end_sample(&mut self) {
        self.given = false;
    }

    /// Forms `φ_t`: the SISO part from `history` (through `vars`), then the
    /// measured inputs' `v_{i,t−nk_i} … v_{i,t−nk_i−nb_i+1}`, then the 1 of a constant.
    #[inline]
    pub(super) fn form(&mut self, vars: &ModelVariables<T>, history: &History<T>) {
        let siso = history.orders().n_regressors();
        vars.regressor(history, &mut self.phi[..siso]);
        let o = self.orders;
        let mut start = 0;
        for i in 1..o.n_inputs() {
            let (nb, nk) = (o.nb_of(i), o.nk_of(i));
            if nb == 0 {
                continue;
            }
            let r = o.b_range(i);
            self.phi[r].copy_from_slice(&self.values[start + nk..start + nk + nb]);
            start += Self::segment_len(o, i);
        }
        if o.has_constant() {
            let n = self.phi.len();
            self.phi[n - 1] = T::one();
        }
    }

    /// The state of construction; `filled` when the history is filled as at rest.
    pub(super) fn restore(&mut self, filled: bool) {
        self.values.fill(T::zero());
        self.raw.fill(T::zero());
        self.prev.fill(T::zero());
        self.origin.fill(T::zero());
        self.started = false;
        self.given = false;
        self.refused = false;
        self.filled = if filled { self.longest } else { 0 };
    }
}
