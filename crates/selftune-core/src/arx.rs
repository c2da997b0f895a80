//! The ARX model structure, with MATLAB's names `na`, `nb`, `nk`.
//!
//! ```text
//! A(q⁻¹) y_t = B(q⁻¹) u_{t−nk} + c + e_t
//! A(q⁻¹) = 1 + a1 q⁻¹ + … + a_na q⁻ⁿᵃ
//! B(q⁻¹) = b0 + b1 q⁻¹ + … + b_{nb−1} q^{−(nb−1)}
//! ```
//!
//! written as a linear regression `y_t = φ_tᵀ θ + e_t` with
//!
//! ```text
//! φ_t = [−y_{t−1} … −y_{t−na},  u_{t−nk} … u_{t−nk−nb+1}  (, 1)]
//! θ   = [ a1 … a_na,            b0 … b_{nb−1}             (, c)]
//! ```
//!
//! The constant `c` is optional ([`ArxOrders::with_constant`]). So is an
//! [`OperatingPoint`]: in deviation variables the regression is written in
//! `ỹ = y − y₀` and `ũ = u − u₀`, which keeps the regressor zero-mean around
//! the operating point (in absolute volts the DWIG's regressor is nearly
//! constant and forgetting winds the covariance up).
//!
//! [`ArxRegressor`] keeps the past in two ring buffers. Before the first
//! sample the history is zero (in the chosen variables), as in MATLAB's
//! `recursiveARX`, unless it is [filled](ArxRegressor::fill).
//!
//! The seed's model is `ArxOrders::new(4, 5, 1)`: nine parameters.

use crate::{ConfigError, Scalar};

/// The orders of an ARX model: `na` poles, `nb` coefficients of `B`, `nk` samples of delay.
///
/// # Examples
///
/// ```
/// use selftune_core::ArxOrders;
///
/// let seed = ArxOrders::new(4, 5, 1).unwrap();
/// assert_eq!(seed.n_parameters(), 9);
/// assert_eq!(seed.with_constant(true).n_parameters(), 10);
/// assert_eq!(seed.output_history(), 4);
/// assert_eq!(seed.input_history(), 5); // u_{t−1} … u_{t−5}
/// assert!(ArxOrders::new(4, 0, 1).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ArxOrders {
    na: usize,
    nb: usize,
    nk: usize,
    constant: bool,
}

impl ArxOrders {
    /// Orders `na ≥ 1`, `nb ≥ 1`, `nk ≥ 1`, without a constant term.
    ///
    /// `nk ≥ 1` because a sampled loop with a zero-order hold always has at
    /// least one sample of delay from `u` to `y`.
    ///
    /// # Errors
    ///
    /// [`ConfigError::ZeroOrder`] naming the order that is zero.
    pub const fn new(na: usize, nb: usize, nk: usize) -> Result<Self, ConfigError> {
        if na == 0 {
            return Err(ConfigError::ZeroOrder { field: "na" });
        }
        if nb == 0 {
            return Err(ConfigError::ZeroOrder { field: "nb" });
        }
        if nk == 0 {
            return Err(ConfigError::ZeroOrder { field: "nk" });
        }
        Ok(Self {
            na,
            nb,
            nk,
            constant: false,
        })
    }

    /// The same orders with (`true`) or without a constant term `c`.
    #[must_use]
    pub const fn with_constant(self, constant: bool) -> Self {
        Self { constant, ..self }
    }

    /// The number of poles, `na`.
    pub const fn na(&self) -> usize {
        self.na
    }
    /// The number of `B` coefficients, `nb`.
    pub const fn nb(&self) -> usize {
        self.nb
    }
    /// The input delay in samples, `nk`.
    pub const fn nk(&self) -> usize {
        self.nk
    }
    /// Whether the model has a constant term `c`.
    pub const fn has_constant(&self) -> bool {
        self.constant
    }
    /// The number of parameters, `na + nb (+ 1)`.
    pub const fn n_parameters(&self) -> usize {
        self.na + self.nb + self.constant as usize
    }
    /// How many past outputs the regressor needs, `na`.
    pub const fn output_history(&self) -> usize {
        self.na
    }
    /// How many past inputs the regressor needs, `nk + nb − 1`.
    pub const fn input_history(&self) -> usize {
        self.nk + self.nb - 1
    }
    /// The first sample index with a complete regressor (no zero-padded
    /// history): `max(na, nk + nb − 1)`.
    pub const fn first_complete_sample(&self) -> usize {
        let u = self.nk + self.nb - 1;
        if self.na > u {
            self.na
        } else {
            u
        }
    }
    /// The degree `n = max(na, nk + nb − 1)` of the closed-loop polynomials in `z`.
    pub const fn degree(&self) -> usize {
        self.first_complete_sample()
    }
}

/// An operating point `(y₀, u₀)` for deviation variables `ỹ = y − y₀`, `ũ = u − u₀`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OperatingPoint<T> {
    /// The output at the operating point.
    pub y0: T,
    /// The input at the operating point.
    pub u0: T,
}

impl<T: Scalar> OperatingPoint<T> {
    /// The operating point `(y₀, u₀)`.
    ///
    /// # Errors
    ///
    /// [`ConfigError::NonFinite`] naming `y0` or `u0`.
    pub fn new(y0: T, u0: T) -> Result<Self, ConfigError> {
        if !y0.is_finite() {
            return Err(ConfigError::NonFinite { field: "y0" });
        }
        if !u0.is_finite() {
            return Err(ConfigError::NonFinite { field: "u0" });
        }
        Ok(Self { y0, u0 })
    }

    /// The origin: absolute variables.
    pub fn absolute() -> Self {
        Self {
            y0: T::zero(),
            u0: T::zero(),
        }
    }
}

/// A read-only view of an ARX parameter vector `θ = [a…, b…(, c)]`.
///
/// # Examples
///
/// ```
/// use selftune_core::{ArxOrders, ArxParameters};
///
/// let orders = ArxOrders::new(1, 2, 1).unwrap().with_constant(true);
/// let theta = [-0.5, 1.0, 0.5, 0.25];
/// let p = ArxParameters::new(orders, &theta).unwrap();
/// assert_eq!(p.a(), &[-0.5]);
/// assert_eq!(p.b(), &[1.0, 0.5]);
/// assert_eq!(p.c(), Some(0.25));
/// assert_eq!(p.a_at_one(), 0.5);
/// assert_eq!(p.b_at_one(), 1.5);
/// assert_eq!(p.static_gain(), Some(3.0));
/// ```
#[derive(Debug, Clone, Copy)]
pub struct ArxParameters<'a, T> {
    orders: ArxOrders,
    theta: &'a [T],
}

impl<'a, T: Scalar> ArxParameters<'a, T> {
    /// Views `theta` as the parameters of a model with `orders`.
    ///
    /// # Errors
    ///
    /// [`ConfigError::LengthMismatch`] if `theta.len() != orders.n_parameters()`.
    pub fn new(orders: ArxOrders, theta: &'a [T]) -> Result<Self, ConfigError> {
        if theta.len() != orders.n_parameters() {
            return Err(ConfigError::LengthMismatch {
                field: "theta",
                expected: orders.n_parameters(),
                found: theta.len(),
            });
        }
        Ok(Self { orders, theta })
    }

    /// The orders.
    pub fn orders(&self) -> ArxOrders {
        self.orders
    }
    /// `a1 … a_na` (the leading 1 of `A` is implicit).
    pub fn a(&self) -> &'a [T] {
        &self.theta[..self.orders.na]
    }
    /// `b0 … b_{nb−1}`.
    pub fn b(&self) -> &'a [T] {
        &self.theta[self.orders.na..self.orders.na + self.orders.nb]
    }
    /// The constant `c`, if the model has one.
    pub fn c(&self) -> Option<T> {
        self.orders
            .constant
            .then(|| self.theta[self.orders.na + self.orders.nb])
    }
    /// `A(1) = 1 + Σ aᵢ`.
    pub fn a_at_one(&self) -> T {
        self.a().iter().fold(T::one(), |s, &v| s + v)
    }
    /// `B(1) = Σ bᵢ`.
    pub fn b_at_one(&self) -> T {
        self.b().iter().fold(T::zero(), |s, &v| s + v)
    }
    /// The static gain `B(1)/A(1)`, `None` when `A(1)` is zero or the result is not finite.
    pub fn static_gain(&self) -> Option<T> {
        let g = self.b_at_one() / self.a_at_one();
        g.is_finite().then_some(g)
    }
    /// The whole vector.
    pub fn as_slice(&self) -> &'a [T] {
        self.theta
    }
}

/// The regressor of an ARX model, kept in two ring buffers.
///
/// `B` is the buffer type: a fixed array `[T; CAP]` for allocation-free use
/// ([`ArxRegressor::fixed`]), or `Vec<T>` under the `alloc` feature
/// ([`ArxRegressor::new`]) for orders known only at run time.
///
/// Values are stored in the chosen variables: with an [`OperatingPoint`],
/// [`push_output`](Self::push_output) stores `y − y₀` and
/// [`push_input`](Self::push_input) stores `u − u₀`.
///
/// # Examples
///
/// ```
/// use selftune_core::{ArxOrders, ArxRegressor};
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
/// ```
#[derive(Debug, Clone)]
pub struct ArxRegressor<T, B> {
    orders: ArxOrders,
    op: OperatingPoint<T>,
    y: B,
    u: B,
    /// Index of the most recent output in `y`.
    y_head: usize,
    /// Index of the most recent input in `u`.
    u_head: usize,
}

impl<T: Scalar, const CAP: usize> ArxRegressor<T, [T; CAP]> {
    /// A regressor in fixed arrays of capacity `CAP`, absolute variables.
    ///
    /// # Errors
    ///
    /// [`ConfigError::CapacityExceeded`] if `CAP < max(na, nk + nb − 1)`.
    pub fn fixed(orders: ArxOrders) -> Result<Self, ConfigError> {
        Self::from_buffers(orders, [T::zero(); CAP], [T::zero(); CAP])
    }
}

#[cfg(feature = "alloc")]
impl<T: Scalar> ArxRegressor<T, alloc::vec::Vec<T>> {
    /// A regressor with run-time sized buffers, absolute variables.
    ///
    /// # Errors
    ///
    /// None today (the buffers are sized from the orders); the `Result` keeps
    /// the signature of [`fixed`](ArxRegressor::fixed).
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
    /// [`ConfigError::CapacityExceeded`] if a buffer is shorter than the
    /// history the orders need.
    pub fn from_buffers(orders: ArxOrders, mut y: B, mut u: B) -> Result<Self, ConfigError> {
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
            y_head: 0,
            u_head: 0,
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

    fn ny(&self) -> usize {
        self.orders.output_history()
    }

    fn nu(&self) -> usize {
        self.orders.input_history()
    }

    /// Records a measured output `y_t` (stored as `y_t − y₀`).
    pub fn push_output(&mut self, y: T) {
        let n = self.ny();
        self.y_head = if self.y_head + 1 >= n {
            0
        } else {
            self.y_head + 1
        };
        self.y.as_mut()[self.y_head] = y - self.op.y0;
    }

    /// Records an applied input `u_t` (stored as `u_t − u₀`).
    pub fn push_input(&mut self, u: T) {
        let n = self.nu();
        self.u_head = if self.u_head + 1 >= n {
            0
        } else {
            self.u_head + 1
        };
        self.u.as_mut()[self.u_head] = u - self.op.u0;
    }

    /// The output `lag` samples before the latest, in the regressor's variables
    /// (`0` is the latest). Zero beyond the stored history.
    pub fn output_lag(&self, lag: usize) -> T {
        let n = self.ny();
        if lag >= n {
            return T::zero();
        }
        // (`y_head + n − lag` lies in `1..2n`: one subtraction, no division)
        let i = self.y_head + n - lag;
        self.y.as_ref()[if i >= n { i - n } else { i }]
    }

    /// The input `lag` samples before the latest, in the regressor's variables
    /// (`0` is the latest). Zero beyond the stored history.
    pub fn input_lag(&self, lag: usize) -> T {
        let n = self.nu();
        if lag >= n {
            return T::zero();
        }
        let i = self.u_head + n - lag;
        self.u.as_ref()[if i >= n { i - n } else { i }]
    }

    /// Writes the regressor for predicting the *next* output into `phi`:
    /// `[−y_t … −y_{t−na+1}, u_{t+1−nk} … u_{t+2−nk−nb}(, 1)]`, where `y_t` and
    /// `u_t` are the latest pushed values.
    ///
    /// # Panics
    ///
    /// If `phi.len() != orders.n_parameters()`.
    pub fn regressor(&self, phi: &mut [T]) {
        let o = self.orders;
        assert_eq!(
            phi.len(),
            o.n_parameters(),
            "regressor length must be na + nb (+1 with a constant)"
        );
        for (i, p) in phi[..o.na].iter_mut().enumerate() {
            *p = -self.output_lag(i);
        }
        for (j, p) in phi[o.na..o.na + o.nb].iter_mut().enumerate() {
            *p = self.input_lag(o.nk - 1 + j);
        }
        if o.constant {
            phi[o.na + o.nb] = T::one();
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
    }

    /// Fills the history as if the plant had rested at `(y, u)` forever
    /// (absolute values; the operating point is subtracted).
    pub fn fill(&mut self, y: T, u: T) {
        let (dy, du) = (y - self.op.y0, u - self.op.u0);
        self.y.as_mut().fill(dy);
        self.u.as_mut().fill(du);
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

    #[test]
    fn orders_reject_zero() {
        assert_eq!(
            ArxOrders::new(1, 1, 0),
            Err(ConfigError::ZeroOrder { field: "nk" })
        );
        assert!(OperatingPoint::new(f64::NAN, 0.0).is_err());
    }
}
