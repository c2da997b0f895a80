//! [`MisoRegressor`]: the past of a model with several inputs (MISO ARX), and
//! the regressor `φ_t` built from it once per sample.
//!
//! For [`ArxOrders::miso`] orders with inputs `u_1 … u_m` (input 0 first in
//! the code, `u_1` in the formulas):
//!
//! ```text
//! φ_t = [−y_{t−1} … −y_{t−na},  u_{1,t−nk_1} … u_{1,t−nk_1−nb_1+1},  …,  u_{m,t−nk_m} … u_{m,t−nk_m−nb_m+1}  (, 1)]
//! ```
//!
//! an input with `nb_i = 0` has no entry. This is the ARX part of the
//! regressor; an ARMAX estimator (ELS, RML) appends its residuals itself.
//!
//! # The order of a sample
//!
//! An input with `nk_i = 0` enters `φ_t` with its value *at* `t`, so the
//! inputs of sample `t` must be recorded before `φ_t` is formed. The
//! regressor follows MATLAB's `step(recursiveARX, y_t, u_t)`:
//!
//! 1. [`push_inputs(&[u_{1,t}, …, u_{m,t}])`](MisoRegressor::push_inputs),
//! 2. [`regressor(&mut φ)`](MisoRegressor::regressor) forms `φ_t`, the regressor of `y_t`,
//! 3. the estimator's update with `(φ_t, y_t)`,
//! 4. [`push_output(y_t)`](MisoRegressor::push_output).
//!
//! (The SISO [`ArxRegressor`](crate::ArxRegressor), whose `nk ≥ 1`, is
//! pushed `y_t, u_t` and then forms the regressor of `y_{t+1}`; both give
//! the same `φ` for the same data.) An input with `nk_i ≥ 1` does not enter
//! `φ_t` with its value at `t`; the value pushed at step 1 is first read
//! at `t + nk_i`.
//!
//! Before the first sample the history is zero (in the chosen variables),
//! unless it is [filled](MisoRegressor::fill). Pushing and forming `φ` do
//! not allocate; with fixed arrays ([`MisoRegressor::fixed`]) nothing
//! allocates at all.

use crate::arx_regressor::{copy, negate, negate_fixed, push_front};
use crate::unrolled::copy_fixed;
use selftune_core::arx::MAX_INPUTS;
use selftune_core::{ArxOrders, ConfigError, Scalar};

/// The past outputs and inputs of a MISO ARX model, latest first, and the
/// regressor built from them; see the [module docs](self) for the order of
/// a sample.
///
/// `B` is the buffer type: `[T; CAP]` ([`fixed`](Self::fixed)), or `Vec<T>`
/// under the `alloc` feature ([`new`](Self::new)). The input buffer holds
/// every input's history one after the other: input `i` keeps
/// `nk_i + nb_i` values (none for `nb_i = 0`).
///
/// # Examples
///
/// `y_t = 0.5 y_{t−1} + 2 u_{t−1} + 3 v_t` (nb = [1, 1], nk = [1, 0]):
///
/// ```
/// use selftune_core::{ArxOrders, InputOrders};
/// use selftune_kernels::MisoRegressor;
///
/// let orders = ArxOrders::miso(1, &[InputOrders::new(1, 1), InputOrders::new(1, 0)], 0)?;
/// let mut reg = MisoRegressor::<f64, [f64; 4]>::fixed(orders)?;
/// let mut phi = [0.0; 3];
/// reg.push_inputs(&[1.0, 10.0]); // u_0, v_0
/// reg.push_output(7.0); // y_0
/// reg.push_inputs(&[2.0, 20.0]); // u_1, v_1
/// reg.regressor(&mut phi); // φ_1 = [−y_0, u_0, v_1]
/// assert_eq!(phi, [-7.0, 1.0, 20.0]);
/// assert_eq!(reg.input_history(1), &[20.0, 10.0][..1]);
/// # Ok::<(), selftune_core::ConfigError>(())
/// ```
#[derive(Debug, Clone)]
pub struct MisoRegressor<T, B> {
    orders: ArxOrders,
    y0: T,
    u0: [T; MAX_INPUTS],
    /// Past outputs, latest first.
    y: B,
    /// Every input's history, latest first, input `i` at
    /// `start[i]..start[i + 1]`.
    u: B,
    start: [usize; MAX_INPUTS + 1],
    /// Per input: `nb_i`, and where `φ`'s entries start in `u` (`start[i] + nk_i`),
    /// unpacked from the orders once.
    nb: [usize; MAX_INPUTS],
    from: [usize; MAX_INPUTS],
    /// The longest input history: the pushes that make the inputs complete.
    longest: usize,
    /// Pushes since the last clear, saturated: outputs, input samples.
    filled: (usize, usize),
}

/// The history input `i` needs: `nk_i + nb_i` values, none for `nb_i = 0`.
fn history_of(orders: &ArxOrders, i: usize) -> usize {
    let io = orders.input(i);
    if io.nb == 0 {
        0
    } else {
        io.nk + io.nb
    }
}

/// The total input history, `Σ (nk_i + nb_i)` over the inputs with `nb_i ≥ 1`.
fn input_history(orders: &ArxOrders) -> usize {
    (0..orders.n_inputs()).map(|i| history_of(orders, i)).sum()
}

impl<T: Scalar, const CAP: usize> MisoRegressor<T, [T; CAP]> {
    /// A regressor in fixed arrays of capacity `CAP` (outputs and inputs
    /// each), absolute variables.
    ///
    /// # Errors
    ///
    /// [`ConfigError::CapacityExceeded`] naming `na` if `CAP < na`, naming
    /// `nb` if `CAP < Σ (nk_i + nb_i)`.
    pub fn fixed(orders: ArxOrders) -> Result<Self, ConfigError> {
        Self::from_buffers(orders, [T::zero(); CAP], [T::zero(); CAP])
    }
}

#[cfg(feature = "alloc")]
impl<T: Scalar> MisoRegressor<T, alloc::vec::Vec<T>> {
    /// A regressor with run-time sized buffers of exactly the history the
    /// orders need, absolute variables.
    ///
    /// # Errors
    ///
    /// None today (the buffers are sized from the orders); the `Result`
    /// keeps the signature of [`fixed`](MisoRegressor::fixed).
    pub fn new(orders: ArxOrders) -> Result<Self, ConfigError> {
        let y = alloc::vec![T::zero(); orders.na()];
        let u = alloc::vec![T::zero(); input_history(&orders)];
        Self::from_buffers(orders, y, u)
    }
}

impl<T: Scalar, B: AsRef<[T]> + AsMut<[T]>> MisoRegressor<T, B> {
    /// A regressor over caller-provided buffers (cleared to zero). The
    /// output buffer may be longer than `na` (one more value gives
    /// [`differenced_regressor`](Self::differenced_regressor) its `y_{t−na−1}`).
    ///
    /// # Errors
    ///
    /// [`ConfigError::CapacityExceeded`] naming `na` or `nb` if a buffer is
    /// shorter than the history the orders need.
    pub fn from_buffers(orders: ArxOrders, mut y: B, mut u: B) -> Result<Self, ConfigError> {
        let (ny, nu) = (y.as_ref().len(), u.as_ref().len());
        if ny < orders.na() {
            return Err(ConfigError::CapacityExceeded {
                field: "na",
                needed: orders.na(),
                capacity: ny,
            });
        }
        let needed = input_history(&orders);
        if nu < needed {
            return Err(ConfigError::CapacityExceeded {
                field: "nb",
                needed,
                capacity: nu,
            });
        }
        let mut start = [needed; MAX_INPUTS + 1];
        start[0] = 0;
        let (mut nb, mut from, mut longest) = ([0; MAX_INPUTS], [0; MAX_INPUTS], 0);
        for (i, io) in orders.inputs().enumerate() {
            let h = history_of(&orders, i);
            start[i + 1] = start[i] + h;
            nb[i] = io.nb;
            from[i] = start[i] + io.nk;
            longest = longest.max(h);
        }
        y.as_mut().fill(T::zero());
        u.as_mut().fill(T::zero());
        Ok(Self {
            orders,
            y0: T::zero(),
            u0: [T::zero(); MAX_INPUTS],
            y,
            u,
            start,
            nb,
            from,
            longest,
            filled: (0, 0),
        })
    }

    /// The same regressor in deviation variables around the output `y0`
    /// and the inputs `u0` (one per input): it stores `y − y₀` and `u_i − u_{0,i}`.
    ///
    /// # Errors
    ///
    /// [`ConfigError::LengthMismatch`] naming `u0` if `u0.len() != n_inputs()`,
    /// [`ConfigError::NonFinite`] naming `y0` or `u0`.
    pub fn with_operating_point(mut self, y0: T, u0: &[T]) -> Result<Self, ConfigError> {
        let m = self.orders.n_inputs();
        if u0.len() != m {
            return Err(ConfigError::LengthMismatch {
                field: "u0",
                expected: m,
                found: u0.len(),
            });
        }
        if !y0.is_finite() {
            return Err(ConfigError::NonFinite { field: "y0" });
        }
        if u0.iter().any(|v| !v.is_finite()) {
            return Err(ConfigError::NonFinite { field: "u0" });
        }
        self.y0 = y0;
        self.u0[..m].copy_from_slice(u0);
        Ok(self)
    }

    /// The orders.
    pub fn orders(&self) -> ArxOrders {
        self.orders
    }

    /// The operating point's output `y₀`.
    pub fn output_operating_point(&self) -> T {
        self.y0
    }

    /// The operating point's inputs `u₀`, one per input.
    pub fn input_operating_point(&self) -> &[T] {
        &self.u0[..self.orders.n_inputs()]
    }

    /// Records a measured output `y_t` (stored as `y_t − y₀`).
    #[inline]
    pub fn push_output(&mut self, y: T) {
        let v = y - self.y0;
        self.filled.0 = push_front(self.y.as_mut(), v, self.filled.0);
    }

    /// Records the inputs of one sample, `u[i]` for input `i` (stored as
    /// `u_i − u_{0,i}`); an input with `nb_i = 0` is read and dropped.
    ///
    /// # Panics
    ///
    /// If `u.len() != n_inputs()`.
    #[inline]
    #[track_caller]
    pub fn push_inputs(&mut self, u: &[T]) {
        let m = self.orders.n_inputs();
        assert_eq!(u.len(), m, "push_inputs takes one value per input");
        let buf = self.u.as_mut();
        for i in 0..m {
            let seg = &mut buf[self.start[i]..self.start[i + 1]];
            push_front(seg, u[i] - self.u0[i], 0);
        }
        self.filled.1 = (self.filled.1 + 1).min(self.longest);
    }

    /// The stored outputs in the regressor's variables, latest first.
    #[inline]
    pub fn outputs(&self) -> &[T] {
        self.y.as_ref()
    }

    /// The stored history of input `input` in the regressor's variables,
    /// latest first: `nk_i + nb_i` values (`[0]` is the latest pushed), empty
    /// for `nb_i = 0`.
    ///
    /// # Panics
    ///
    /// If `input >= n_inputs()`.
    #[track_caller]
    pub fn input_history(&self, input: usize) -> &[T] {
        assert!(input < self.orders.n_inputs(), "input {input} out of range");
        &self.u.as_ref()[self.start[input]..self.start[input + 1]]
    }

    /// Whether every value [`regressor`](Self::regressor) reads (`na`
    /// outputs, `nk_i + nb_i` values of each input) comes from a push or a
    /// [`fill`](Self::fill), with no zero padding left from construction or
    /// [`clear`](Self::clear).
    pub fn is_complete(&self) -> bool {
        self.filled.0 >= self.orders.na() && self.filled.1 >= self.longest
    }

    /// Writes `φ_t` (the regressor of the output of the sample whose inputs
    /// were pushed last) into `phi`:
    /// `[−y_{t−1} … −y_{t−na}, u_{i,t−nk_i} … u_{i,t−nk_i−nb_i+1} for each input (, 1)]`.
    ///
    /// # Panics
    ///
    /// If `phi.len() != orders.n_regressors()`.
    #[inline]
    #[track_caller]
    pub fn regressor(&self, phi: &mut [T]) {
        let na = self.check(phi);
        let (p, y) = (&mut phi[..na], &self.outputs()[..na]);
        crate::unrolled::dispatch!(na, negate_fixed, negate, (p, y));
        self.fill_inputs(phi, na);
    }

    /// Writes the regressor of the *differenced* output,
    /// `−Δy_{t−1} … −Δy_{t−na}` with `Δy_s = y_s − y_{s−1}`, followed by the
    /// inputs as stored (and the 1 of a constant): the regressor of
    /// `A(q⁻¹) Δy_t = Σ B_i(q⁻¹) v_{i,t−nk_i}` when the caller pushes output
    /// levels and input increments `v = Δu`.
    ///
    /// # Panics
    ///
    /// If `phi.len() != orders.n_regressors()`, or if the output buffer holds
    /// fewer than `na + 1` values (give [`from_buffers`](Self::from_buffers) one more).
    #[inline]
    #[track_caller]
    pub fn differenced_regressor(&self, phi: &mut [T]) {
        let na = self.check(phi);
        let y = self.outputs();
        assert!(
            y.len() > na,
            "the differenced regressor needs na + 1 past outputs"
        );
        for (i, p) in phi[..na].iter_mut().enumerate() {
            *p = y[i + 1] - y[i];
        }
        self.fill_inputs(phi, na);
    }

    #[inline]
    #[track_caller]
    fn check(&self, phi: &[T]) -> usize {
        assert_eq!(
            phi.len(),
            self.orders.n_regressors(),
            "regressor length must be na + Σ nb (+1 with a constant)"
        );
        self.orders.na()
    }

    #[inline(always)]
    fn fill_inputs(&self, phi: &mut [T], na: usize) {
        let u = self.u.as_ref();
        let mut at = na;
        for i in 0..self.orders.n_inputs() {
            let (nb, from) = (self.nb[i], self.from[i]);
            if nb == 0 {
                continue;
            }
            let (p, src) = (&mut phi[at..at + nb], &u[from..from + nb]);
            crate::unrolled::dispatch!(nb, copy_fixed, copy, (p, src));
            at += nb;
        }
        if self.orders.has_constant() {
            phi[at] = T::one();
        }
    }

    /// Clears the history to zero (in the regressor's variables).
    pub fn clear(&mut self) {
        self.y.as_mut().fill(T::zero());
        self.u.as_mut().fill(T::zero());
        self.filled = (0, 0);
    }

    /// Fills the history as if the plant had rested at the output `y` and
    /// the inputs `u` forever (absolute values; the operating point is
    /// subtracted).
    ///
    /// # Panics
    ///
    /// If `u.len() != n_inputs()`.
    #[track_caller]
    pub fn fill(&mut self, y: T, u: &[T]) {
        let m = self.orders.n_inputs();
        assert_eq!(u.len(), m, "fill takes one value per input");
        self.y.as_mut().fill(y - self.y0);
        let buf = self.u.as_mut();
        for i in 0..m {
            buf[self.start[i]..self.start[i + 1]].fill(u[i] - self.u0[i]);
        }
        self.filled = (self.y.as_ref().len(), self.start[m]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ArxRegressor;
    use selftune_core::InputOrders;

    #[test]
    fn one_input_gives_the_siso_regressor() {
        let o = ArxOrders::new(3, 2, 2).unwrap().with_constant(true);
        let mut siso = ArxRegressor::<f64, [f64; 4]>::fixed(o).unwrap();
        let mut miso = MisoRegressor::<f64, [f64; 4]>::fixed(o).unwrap();
        let (mut a, mut b) = ([0.0; 6], [0.0; 6]);
        for t in 0..9 {
            let (y, u) = (f64::from(t).sin(), f64::from(t * t));
            // SISO: push y_t, u_t, then form φ_{t+1}
            siso.push_output(y);
            siso.push_input(u);
            siso.regressor(&mut a);
            // MISO: φ_{t+1} once the inputs of t + 1 are pushed; with
            // nk = 2 the value pushed for t + 1 is not read (NaN)
            miso.push_output(y);
            miso.push_inputs(&[u]);
            let mut next = miso.clone();
            next.push_inputs(&[f64::NAN]);
            next.regressor(&mut b);
            assert_eq!(a, b, "t = {t}");
        }
    }

    #[test]
    fn delays_per_input_and_left_out_inputs() {
        let inputs = [
            InputOrders::new(2, 1),
            InputOrders::new(0, 3),
            InputOrders::new(2, 0),
        ];
        let o = ArxOrders::miso(1, &inputs, 0).unwrap();
        assert_eq!(o.n_regressors(), 5);
        let mut r = MisoRegressor::<f64, [f64; 8]>::fixed(o).unwrap();
        for t in 1..=4 {
            let t = f64::from(t);
            r.push_inputs(&[t, 100.0 * t, 10.0 * t]);
            r.push_output(-t);
        }
        r.push_inputs(&[5.0, 500.0, 50.0]);
        let mut phi = [0.0; 5];
        r.regressor(&mut phi);
        // φ_5 = [−y_4, u_4, u_3, v_5, v_4]; the second input is left out
        assert_eq!(phi, [4.0, 4.0, 3.0, 50.0, 40.0]);
        assert!(r.input_history(1).is_empty());
        assert!(r.is_complete());
    }

    #[test]
    fn differenced_regressor_uses_one_more_output() {
        let o = ArxOrders::miso(2, &[InputOrders::new(1, 1), InputOrders::new(1, 0)], 0).unwrap();
        let mut r = MisoRegressor::from_buffers(o, [0.0f64; 3], [0.0; 3]).unwrap();
        for t in 1..=4 {
            r.push_inputs(&[f64::from(t), 10.0 * f64::from(t)]);
            r.push_output(f64::from(t * t));
        }
        r.push_inputs(&[5.0, 50.0]);
        let mut phi = [0.0; 4];
        r.differenced_regressor(&mut phi);
        // −(y4 − y3), −(y3 − y2), then u_4 and v_5 as stored
        assert_eq!(phi, [-7.0, -5.0, 4.0, 50.0]);
        r.regressor(&mut phi);
        assert_eq!(phi, [-16.0, -9.0, 4.0, 50.0]);
    }

    #[test]
    fn operating_point_fill_and_capacity() {
        let o = ArxOrders::miso(2, &[InputOrders::new(1, 1), InputOrders::new(2, 0)], 0).unwrap();
        let r = MisoRegressor::<f64, [f64; 4]>::fixed(o).unwrap();
        assert!(!r.is_complete());
        let mut r = r.with_operating_point(1.0, &[2.0, 3.0]).unwrap();
        r.fill(1.0, &[2.0, 3.0]);
        let mut phi = [9.0; 5];
        r.regressor(&mut phi);
        assert_eq!(phi, [0.0; 5]);
        assert!(r.is_complete());
        r.push_inputs(&[4.0, 7.0]);
        r.regressor(&mut phi);
        assert_eq!(phi, [0.0, 0.0, 0.0, 4.0, 0.0]);
        assert_eq!(
            MisoRegressor::<f64, [f64; 3]>::fixed(o).unwrap_err(),
            ConfigError::CapacityExceeded {
                field: "nb",
                needed: 4,
                capacity: 3
            }
        );
        let bad = MisoRegressor::<f64, [f64; 4]>::fixed(o).unwrap();
        assert_eq!(
            bad.with_operating_point(0.0, &[0.0]).unwrap_err(),
            ConfigError::LengthMismatch {
                field: "u0",
                expected: 2,
                found: 1
            }
        );
    }
}
