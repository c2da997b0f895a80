//! [`ArxRegressor`]: the past of an ARX model, and the regressor `φ_t` built from it.
//!
//! Every user of `φ` builds it here: the estimators' tests, the CLI's
//! `identify`, the ARX plant and the self-tuning regulator. Before the first
//! sample the history is zero (in the chosen variables), as in MATLAB's
//! `recursiveARX`, unless it is [filled](ArxRegressor::fill).

use crate::unrolled::copy_fixed;
use selftune_core::{ArxOrders, ConfigError, OperatingPoint, Scalar};

/// The past outputs and applied inputs of an ARX model, latest first, and the
/// regressor built from them.
///
/// `B` is the buffer type: a fixed array `[T; CAP]` for allocation-free use
/// ([`ArxRegressor::fixed`]), or `Vec<T>` under the `alloc` feature
/// ([`ArxRegressor::new`]) for orders known only at run time. A buffer may be
/// longer than the orders need (a law that reads one lag more, for example);
/// the whole buffer is kept and [`outputs`](Self::outputs) /
/// [`inputs`](Self::inputs) return it.
///
/// Values are stored in the chosen variables: with an [`OperatingPoint`],
/// [`push_output`](Self::push_output) stores `y − y₀` and
/// [`push_input`](Self::push_input) stores `u − u₀`. Pushing and forming `φ`
/// do not allocate.
///
/// # Examples
///
/// ```
/// use selftune_core::ArxOrders;
/// use selftune_kernels::ArxRegressor;
///
/// let orders = ArxOrders::new(2, 2, 1).unwrap();
/// let mut reg = ArxRegressor::<f64, [f64; 8]>::fixed(orders).unwrap();
/// reg.push_output(1.0);
/// reg.push_input(10.0);
/// reg.push_output(2.0);
/// reg.push_input(20.0);
/// let mut phi = [0.0; 4];
/// reg.regressor(&mut phi);
/// // [−y_t, −y_{t−1}, u_t, u_{t−1}] for predicting y_{t+1}
/// assert_eq!(phi, [-2.0, -1.0, 20.0, 10.0]);
/// assert_eq!(&reg.outputs()[..2], &[2.0, 1.0]); // latest first
/// ```
#[derive(Debug, Clone)]
pub struct ArxRegressor<T, B> {
    orders: ArxOrders,
    op: OperatingPoint<T>,
    /// Past outputs, latest first.
    y: B,
    /// Past inputs, latest first.
    u: B,
    /// Pushes since the last clear, saturated at the buffers' lengths.
    filled: (usize, usize),
}

impl<T: Scalar, const CAP: usize> ArxRegressor<T, [T; CAP]> {
    /// A regressor in fixed arrays of capacity `CAP`, absolute variables.
    ///
    /// # Errors
    ///
    /// [`ConfigError::CapacityExceeded`] if `CAP < max(na, nk + nb − 1)`;
    /// [`ConfigError::LengthMismatch`] naming `inputs` for orders with
    /// several inputs (use [`MisoRegressor`](crate::MisoRegressor)).
    pub fn fixed(orders: ArxOrders) -> Result<Self, ConfigError> {
        Self::from_buffers(orders, [T::zero(); CAP], [T::zero(); CAP])
    }
}

#[cfg(feature = "alloc")]
impl<T: Scalar> ArxRegressor<T, alloc::vec::Vec<T>> {
    /// A regressor with run-time sized buffers of exactly the history the
    /// orders need, absolute variables.
    ///
    /// # Errors
    ///
    /// [`ConfigError::LengthMismatch`] naming `inputs` for orders with
    /// several inputs (use [`MisoRegressor`](crate::MisoRegressor)).
    pub fn new(orders: ArxOrders) -> Result<Self, ConfigError> {
        let y = alloc::vec![T::zero(); orders.output_history()];
        let u = alloc::vec![T::zero(); orders.input_history()];
        Self::from_buffers(orders, y, u)
    }
}

impl<T: Scalar, B: AsRef<[T]> + AsMut<[T]>> ArxRegressor<T, B> {
    /// A regressor over caller-provided buffers (their contents are cleared to zero).
    ///
    /// # Errors
    ///
    /// [`ConfigError::LengthMismatch`] naming `inputs` for orders with
    /// several inputs (use [`MisoRegressor`](crate::MisoRegressor)),
    /// [`ConfigError::CapacityExceeded`] if a buffer is shorter than the
    /// history the orders need.
    pub fn from_buffers(orders: ArxOrders, mut y: B, mut u: B) -> Result<Self, ConfigError> {
        if !orders.is_siso() {
            return Err(ConfigError::LengthMismatch {
                field: "inputs",
                expected: 1,
                found: orders.n_inputs(),
            });
        }
        let (ny, nu) = (y.as_ref().len(), u.as_ref().len());
        if ny < orders.output_history() {
            return Err(ConfigError::CapacityExceeded {
                field: "na",
                needed: orders.output_history(),
                capacity: ny,
            });
        }
        if nu < orders.input_history() {
            return Err(ConfigError::CapacityExceeded {
                field: "nb",
                needed: orders.input_history(),
                capacity: nu,
            });
        }
        y.as_mut().fill(T::zero());
        u.as_mut().fill(T::zero());
        Ok(Self {
            orders,
            op: OperatingPoint::absolute(),
            y,
            u,
            filled: (0, 0),
        })
    }

    /// The same regressor in deviation variables around `op`.
    #[must_use]
    pub fn with_operating_point(mut self, op: OperatingPoint<T>) -> Self {
        self.op = op;
        self
    }

    /// The orders.
    pub fn orders(&self) -> ArxOrders {
        self.orders
    }

    /// The operating point (the origin for absolute variables).
    pub fn operating_point(&self) -> OperatingPoint<T> {
        self.op
    }

    /// Records a measured output `y_t` (stored as `y_t − y₀`).
    #[inline]
    pub fn push_output(&mut self, y: T) {
        let v = y - self.op.y0;
        self.filled.0 = push_front(self.y.as_mut(), v, self.filled.0);
    }

    /// Records an applied input `u_t` (stored as `u_t − u₀`).
    #[inline]
    pub fn push_input(&mut self, u: T) {
        let v = u - self.op.u0;
        self.filled.1 = push_front(self.u.as_mut(), v, self.filled.1);
    }

    /// Replaces the output recorded `lag` pushes ago (`0`: the latest) by
    /// `y` (stored as `y − y₀`, as [`push_output`](Self::push_output)
    /// would have): a supervisor that passed a prediction in place of a
    /// measurement it took for an outlier puts the measurement back once it
    /// proves to be a lasting change. The history's length and fill are
    /// unchanged.
    ///
    /// Returns `false`, changing nothing, if no push is stored at `lag`.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_core::ArxOrders;
    /// use selftune_kernels::ArxRegressor;
    ///
    /// let mut reg = ArxRegressor::<f64, [f64; 4]>::fixed(ArxOrders::new(2, 1, 1).unwrap()).unwrap();
    /// reg.push_output(1.0);
    /// reg.push_output(2.0);
    /// assert!(reg.replace_output(1, 5.0));
    /// assert_eq!(&reg.outputs()[..2], &[2.0, 5.0]);
    /// assert!(!reg.replace_output(2, 5.0)); // only two pushes so far
    /// ```
    pub fn replace_output(&mut self, lag: usize, y: T) -> bool {
        replace_at(self.y.as_mut(), self.filled.0, lag, y - self.op.y0)
    }

    /// Replaces the input recorded `lag` pushes ago (`0`: the latest) by `u`
    /// (stored as `u − u₀`): the input the plant was measured to receive, in
    /// place of the one the controller commanded. As
    /// [`replace_output`](Self::replace_output), `false` if no push is
    /// stored at `lag`.
    pub fn replace_input(&mut self, lag: usize, u: T) -> bool {
        replace_at(self.u.as_mut(), self.filled.1, lag, u - self.op.u0)
    }

    /// The stored outputs in the regressor's variables, latest first
    /// (`outputs()[k]` is `k` samples before the latest).
    #[inline]
    pub fn outputs(&self) -> &[T] {
        self.y.as_ref()
    }

    /// The stored inputs in the regressor's variables, latest first.
    #[inline]
    pub fn inputs(&self) -> &[T] {
        self.u.as_ref()
    }

    /// The output `lag` samples before the latest, in the regressor's variables
    /// (`0` is the latest). Zero beyond the stored history.
    pub fn output_lag(&self, lag: usize) -> T {
        self.outputs().get(lag).copied().unwrap_or_else(T::zero)
    }

    /// The input `lag` samples before the latest, in the regressor's variables
    /// (`0` is the latest). Zero beyond the stored history.
    pub fn input_lag(&self, lag: usize) -> T {
        self.inputs().get(lag).copied().unwrap_or_else(T::zero)
    }

    /// Whether every stored value comes from a push or a [`fill`](Self::fill)
    /// (no zero padding left from construction or [`clear`](Self::clear)).
    pub fn is_complete(&self) -> bool {
        self.filled.0 >= self.y.as_ref().len() && self.filled.1 >= self.u.as_ref().len()
    }

    /// Writes the regressor for predicting the *next* output into `phi`:
    /// `[−y_t … −y_{t−na+1}, u_{t+1−nk} … u_{t+2−nk−nb}(, 1)]`, where `y_t` and
    /// `u_t` are the latest pushed values.
    ///
    /// # Panics
    ///
    /// If `phi.len() != orders.n_regressors()`.
    #[inline]
    #[track_caller]
    pub fn regressor(&self, phi: &mut [T]) {
        let (na, nb, nk) = self.check(phi);
        // (the buffers hold at least `na` outputs: `from_buffers` checks)
        let (p, y) = (&mut phi[..na], &self.outputs()[..na]);
        crate::unrolled::dispatch!(na, negate_fixed, negate, (p, y));
        self.fill_inputs(phi, na, nb, nk);
    }

    /// Writes the regressor of the *differenced* output, `−Δy_t … −Δy_{t−na+1}`
    /// with `Δy_t = y_t − y_{t−1}`, followed by the inputs as stored (and the 1
    /// of a constant): the regressor of `A(q⁻¹) Δy_t = B(q⁻¹) v_{t−nk}` when the
    /// caller pushes output levels and input increments `v = Δu`.
    ///
    /// # Panics
    ///
    /// If `phi.len() != orders.n_regressors()`, or if the output buffer holds
    /// fewer than `na + 1` values.
    #[inline]
    #[track_caller]
    pub fn differenced_regressor(&self, phi: &mut [T]) {
        let (na, nb, nk) = self.check(phi);
        let y = self.outputs();
        assert!(
            y.len() > na,
            "the differenced regressor needs na + 1 past outputs"
        );
        for (i, p) in phi[..na].iter_mut().enumerate() {
            *p = y[i + 1] - y[i];
        }
        self.fill_inputs(phi, na, nb, nk);
    }

    #[inline]
    #[track_caller]
    fn check(&self, phi: &[T]) -> (usize, usize, usize) {
        let o = self.orders;
        assert_eq!(
            phi.len(),
            o.n_regressors(),
            "regressor length must be na + nb (+1 with a constant)"
        );
        (o.na(), o.nb(), o.nk())
    }

    #[inline(always)]
    fn fill_inputs(&self, phi: &mut [T], na: usize, nb: usize, nk: usize) {
        let (p, u) = (&mut phi[na..na + nb], &self.inputs()[nk - 1..nk - 1 + nb]);
        crate::unrolled::dispatch!(nb, copy_fixed, copy, (p, u));
        if self.orders.has_constant() {
            phi[na + nb] = T::one();
        }
    }

    /// The measurement `y` in the regressor's variables, `y − y₀`.
    pub fn to_model_output(&self, y: T) -> T {
        y - self.op.y0
    }

    /// The input `u` in the regressor's variables, `u − u₀`.
    pub fn to_model_input(&self, u: T) -> T {
        u - self.op.u0
    }

    /// Clears the history to zero (in the regressor's variables).
    pub fn clear(&mut self) {
        self.y.as_mut().fill(T::zero());
        self.u.as_mut().fill(T::zero());
        self.filled = (0, 0);
    }

    /// Fills the history as if the plant had rested at `(y, u)` forever
    /// (absolute values; the operating point is subtracted).
    pub fn fill(&mut self, y: T, u: T) {
        let (dy, du) = (y - self.op.y0, u - self.op.u0);
        self.y.as_mut().fill(dy);
        self.u.as_mut().fill(du);
        self.filled = (self.y.as_ref().len(), self.u.as_ref().len());
    }
}

/// Shifts `buf` one place towards the past and writes `v` as the latest value;
/// returns the saturated push count. Buffers of 1 to 16 values shift as
/// fixed-size arrays (a few register moves, no `memmove` call).
/// `dst = −src`, for `N` values (equal lengths): a few register moves
/// instead of a loop.
#[inline(always)]
pub(crate) fn negate_fixed<T: Scalar, const N: usize>(dst: &mut [T], src: &[T]) {
    match (<&mut [T; N]>::try_from(&mut *dst), <&[T; N]>::try_from(src)) {
        (Ok(d), Ok(s)) => {
            for (d, s) in d.iter_mut().zip(s) {
                *d = -*s;
            }
        }
        _ => negate(dst, src),
    }
}

/// `dst = −src` (equal lengths).
pub(crate) fn negate<T: Scalar>(dst: &mut [T], src: &[T]) {
    for (d, s) in dst.iter_mut().zip(src) {
        *d = -*s;
    }
}

/// `dst = src` (equal lengths).
pub(crate) fn copy<T: Copy>(dst: &mut [T], src: &[T]) {
    dst.copy_from_slice(src);
}

#[inline]
pub(crate) fn push_front<T: Copy>(buf: &mut [T], v: T, filled: usize) -> usize {
    let n = buf.len();
    crate::unrolled::dispatch!(n, shift_fixed, shift, (buf, v));
    (filled + 1).min(n)
}

#[inline(always)]
fn shift_fixed<T: Copy, const N: usize>(buf: &mut [T], v: T) {
    match <&mut [T; N]>::try_from(&mut *buf) {
        Ok(b) => {
            b.copy_within(..N - 1, 1);
            b[0] = v;
        }
        Err(_) => shift(buf, v),
    }
}

fn shift<T: Copy>(buf: &mut [T], v: T) {
    if let Some(last) = buf.len().checked_sub(1) {
        buf.copy_within(..last, 1);
        buf[0] = v;
    }
}

/// Writes `v` at `lag` of a latest-first buffer with `filled` pushes stored.
fn replace_at<T>(buf: &mut [T], filled: usize, lag: usize, v: T) -> bool {
    match buf.get_mut(lag) {
        Some(slot) if lag < filled => {
            *slot = v;
            true
        }
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regressor_follows_matlab_layout_with_delay() {
        let o = ArxOrders::new(2, 2, 2).unwrap().with_constant(true);
        let mut r = ArxRegressor::<f64, [f64; 4]>::fixed(o).unwrap();
        for t in 1..=5 {
            r.push_output(t as f64);
            r.push_input(10.0 * t as f64);
        }
        let mut phi = [0.0; 5];
        r.regressor(&mut phi);
        // predicting y_6: −y5, −y4, u4, u3, 1
        assert_eq!(phi, [-5.0, -4.0, 40.0, 30.0, 1.0]);
        assert!(r.is_complete());
        r.differenced_regressor(&mut phi);
        // −(y5 − y4), −(y4 − y3), then the inputs as stored
        assert_eq!(phi, [-1.0, -1.0, 40.0, 30.0, 1.0]);
    }

    #[test]
    fn every_buffer_length_keeps_the_latest_values_in_order() {
        // the fixed-size shifts (1 to 16 values) and the general one (17 on)
        let (mut ys, mut us) = ([0.0f64; 18], [0.0f64; 1]);
        for len in 1..=18 {
            let o = ArxOrders::new(len, 1, 1).unwrap();
            let mut r = ArxRegressor::from_buffers(o, &mut ys[..len], &mut us[..]).unwrap();
            for t in 1..=40 {
                r.push_output(f64::from(t));
                r.push_input(-f64::from(t));
            }
            for (k, &y) in r.outputs().iter().enumerate() {
                assert_eq!(y, (40 - k) as f64, "length {len}, lag {k}");
            }
            assert_eq!((r.outputs().len(), r.inputs()), (len, &[-40.0][..]));
        }
    }

    #[test]
    fn deviation_variables_subtract_the_operating_point() {
        let o = ArxOrders::new(1, 1, 1).unwrap();
        let mut r = ArxRegressor::<f64, [f64; 2]>::fixed(o)
            .unwrap()
            .with_operating_point(OperatingPoint::new(400.0, 462.0).unwrap());
        r.push_output(401.0);
        r.push_input(460.0);
        let mut phi = [0.0; 2];
        r.regressor(&mut phi);
        assert_eq!(phi, [-1.0, -2.0]);
        r.fill(400.0, 462.0);
        r.regressor(&mut phi);
        assert_eq!(phi, [0.0, 0.0]);
    }

    #[test]
    fn history_starts_at_zero_and_capacity_is_checked() {
        let o = ArxOrders::new(4, 5, 1).unwrap();
        let r = ArxRegressor::<f64, [f64; 5]>::fixed(o).unwrap();
        let mut phi = [1.0; 9];
        r.regressor(&mut phi);
        assert!(phi.iter().all(|&v| v == 0.0));
        assert!(!r.is_complete());
        let err = ArxRegressor::<f64, [f64; 4]>::fixed(o).unwrap_err();
        assert_eq!(
            err,
            ConfigError::CapacityExceeded {
                field: "nb",
                needed: 5,
                capacity: 4
            }
        );
        assert_eq!(o.first_complete_sample(), 5);
    }
}
