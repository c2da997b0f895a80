//! The ARX and ARMAX model structures, with MATLAB's names `na`, `nb`, `nc`, `nk`.
//!
//! ```text
//! A(q⁻¹) y_t = B(q⁻¹) u_{t−nk} + bias + C(q⁻¹) e_t
//! A(q⁻¹) = 1 + a1 q⁻¹ + … + a_na q⁻ⁿᵃ
//! B(q⁻¹) = b0 + b1 q⁻¹ + … + b_{nb−1} q^{−(nb−1)}
//! C(q⁻¹) = 1 + c1 q⁻¹ + … + c_nc q⁻ⁿᶜ
//! ```
//!
//! With `nc = 0` (`C = 1`, [`ArxOrders::new`]) this is the ARX model, written
//! as a linear regression `y_t = φ_tᵀ θ + e_t` with
//!
//! ```text
//! φ_t = [−y_{t−1} … −y_{t−na},  u_{t−nk} … u_{t−nk−nb+1}  (, 1)]
//! θ   = [ a1 … a_na,            b0 … b_{nb−1}             (, bias)]
//! ```
//!
//! With `nc ≥ 1` ([`ArxOrders::armax`]) θ carries C's coefficients after B's
//! and before the bias, `θ = [a1 … a_na, b0 … b_{nb−1}, c1 … c_nc (, bias)]`.
//! The regressor [`ArxRegressor`](crate::ArxRegressor) forms is still the ARX
//! part above, of length [`ArxOrders::n_regressors`]; the entries that
//! multiply `c1 … c_nc` are past noise estimates (residuals), which only an
//! ARMAX estimator knows, so the estimator keeps them (see `selftune-rls`'s
//! ELS and RML estimators).
//!
//! The constant `bias` is optional ([`ArxOrders::with_constant`]); the names
//! of θ's entries come from [`ArxOrders::parameter_name`]. So is an
//! [`OperatingPoint`]: in deviation variables the regression is written in
//! `ỹ = y − y₀` and `ũ = u − u₀`, which keeps the regressor zero-mean around
//! the operating point (in absolute volts the DWIG's regressor is nearly
//! constant and forgetting winds the covariance up).
//!
//! [`ArxRegressor`](crate::ArxRegressor) keeps the past and forms `φ_t`.
//!
//! The seed's model is `ArxOrders::new(4, 5, 1)`: nine parameters.

use crate::{ConfigError, Scalar};

/// The orders of an ARX or ARMAX model: `na` poles, `nb` coefficients of `B`,
/// `nc` coefficients of the noise polynomial `C` (0 for ARX), `nk` samples of delay.
///
/// # Examples
///
/// ```
/// use selftune_core::ArxOrders;
///
/// let seed = ArxOrders::new(4, 5, 1).unwrap();
/// assert_eq!(seed.n_parameters(), 9);
/// assert_eq!(seed.nc(), 0);
/// assert_eq!(seed.with_constant(true).n_parameters(), 10);
/// assert_eq!(seed.output_history(), 4);
/// assert_eq!(seed.input_history(), 5); // u_{t−1} … u_{t−5}
/// assert!(ArxOrders::new(4, 0, 1).is_err());
///
/// // ARMAX(2, 2, 2, 1): θ = [a1 a2 b0 b1 c1 c2], φ's ARX part has 4 entries.
/// let armax = ArxOrders::armax(2, 2, 2, 1).unwrap();
/// assert_eq!(armax.n_parameters(), 6);
/// assert_eq!(armax.n_regressors(), 4);
/// assert!(ArxOrders::armax(2, 2, ArxOrders::MAX_NC + 1, 1).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ArxOrders {
    na: usize,
    nb: usize,
    nc: usize,
    nk: usize,
    constant: bool,
}

impl ArxOrders {
    /// The largest noise order `nc` [`armax`](Self::armax) accepts, 32 (the
    /// order cap the scenarios and the CLI apply to `na` and `nb`).
    ///
    /// The cap keeps `C` within the stack buffer of the allocation-free
    /// stability test [`is_schur_stable`](crate::poly::is_schur_stable).
    pub const MAX_NC: usize = 32;

    /// ARX orders `na ≥ 1`, `nb ≥ 1`, `nk ≥ 1` (`nc = 0`), without a constant term.
    ///
    /// `nk ≥ 1` because a sampled loop with a zero-order hold always has at
    /// least one sample of delay from `u` to `y`.
    ///
    /// # Errors
    ///
    /// [`ConfigError::ZeroOrder`] naming the order that is zero.
    pub const fn new(na: usize, nb: usize, nk: usize) -> Result<Self, ConfigError> {
        Self::armax(na, nb, 0, nk)
    }

    /// ARMAX orders `na ≥ 1`, `nb ≥ 1`, `0 ≤ nc ≤` [`MAX_NC`](Self::MAX_NC),
    /// `nk ≥ 1`, without a constant term; `armax(na, nb, 0, nk)` equals
    /// [`new(na, nb, nk)`](Self::new).
    ///
    /// # Errors
    ///
    /// [`ConfigError::ZeroOrder`] naming the order that is zero,
    /// [`ConfigError::OrderTooLarge`] for `nc > MAX_NC`.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_core::{ArxOrders, ConfigError};
    ///
    /// assert_eq!(ArxOrders::armax(4, 5, 0, 1), ArxOrders::new(4, 5, 1));
    /// assert_eq!(
    ///     ArxOrders::armax(1, 1, 33, 1),
    ///     Err(ConfigError::OrderTooLarge { field: "nc", max: 32 })
    /// );
    /// ```
    pub const fn armax(na: usize, nb: usize, nc: usize, nk: usize) -> Result<Self, ConfigError> {
        if na == 0 {
            return Err(ConfigError::ZeroOrder { field: "na" });
        }
        if nb == 0 {
            return Err(ConfigError::ZeroOrder { field: "nb" });
        }
        if nk == 0 {
            return Err(ConfigError::ZeroOrder { field: "nk" });
        }
        if nc > Self::MAX_NC {
            return Err(ConfigError::OrderTooLarge {
                field: "nc",
                max: Self::MAX_NC,
            });
        }
        Ok(Self {
            na,
            nb,
            nc,
            nk,
            constant: false,
        })
    }

    /// The same orders with (`true`) or without a constant term `bias`.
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
    /// The number of coefficients of the noise polynomial `C`, `nc` (0 for ARX).
    pub const fn nc(&self) -> usize {
        self.nc
    }
    /// Whether the model is ARX (`nc = 0`, `C = 1`).
    pub const fn is_arx(&self) -> bool {
        self.nc == 0
    }
    /// The same `na`, `nb`, `nk` and constant with `nc = 0`: the ARX part.
    #[must_use]
    pub const fn arx_part(self) -> Self {
        Self { nc: 0, ..self }
    }
    /// The input delay in samples, `nk`.
    pub const fn nk(&self) -> usize {
        self.nk
    }
    /// Whether the model has a constant term `bias`.
    pub const fn has_constant(&self) -> bool {
        self.constant
    }
    /// The number of parameters, the length of θ: `na + nb + nc (+ 1)`.
    pub const fn n_parameters(&self) -> usize {
        self.na + self.nb + self.nc + self.constant as usize
    }
    /// The length of the ARX part of the regressor that
    /// [`ArxRegressor`](crate::ArxRegressor) forms, `na + nb (+ 1)`: equal to
    /// [`n_parameters`](Self::n_parameters) for ARX, `nc` shorter for ARMAX.
    pub const fn n_regressors(&self) -> usize {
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

    /// The name of θ's entry `index`: `a1 … a_na`, `b0 … b_{nb−1}`,
    /// `c1 … c_nc`, `bias` (MATLAB's names; the one naming used by traces,
    /// scenarios and `identify`).
    ///
    /// # Panics
    ///
    /// If `index >= n_parameters()`.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_core::ArxOrders;
    ///
    /// let o = ArxOrders::new(2, 1, 1).unwrap().with_constant(true);
    /// let names: Vec<String> = (0..o.n_parameters()).map(|i| o.parameter_name(i).to_string()).collect();
    /// assert_eq!(names, ["a1", "a2", "b0", "bias"]);
    ///
    /// let o = ArxOrders::armax(1, 1, 2, 1).unwrap().with_constant(true);
    /// let names: Vec<String> = (0..o.n_parameters()).map(|i| o.parameter_name(i).to_string()).collect();
    /// assert_eq!(names, ["a1", "b0", "c1", "c2", "bias"]);
    /// ```
    #[track_caller]
    pub fn parameter_name(&self, index: usize) -> ParameterName {
        assert!(
            index < self.n_parameters(),
            "parameter index {index} out of range for {} parameters",
            self.n_parameters()
        );
        if index < self.na {
            ParameterName::A(index + 1)
        } else if index < self.na + self.nb {
            ParameterName::B(index - self.na)
        } else if index < self.na + self.nb + self.nc {
            ParameterName::C(index - self.na - self.nb + 1)
        } else {
            ParameterName::Bias
        }
    }
}

/// The name of an entry of an ARX or ARMAX θ; `Display` writes `a1`, `b0`, `c1` or `bias`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ParameterName {
    /// `a_i`, `i = 1 … na`.
    A(usize),
    /// `b_j`, `j = 0 … nb − 1`.
    B(usize),
    /// `c_k`, `k = 1 … nc` (the noise polynomial's coefficients).
    C(usize),
    /// The constant term.
    Bias,
}

impl core::fmt::Display for ParameterName {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ParameterName::A(i) => write!(f, "a{i}"),
            ParameterName::B(j) => write!(f, "b{j}"),
            ParameterName::C(k) => write!(f, "c{k}"),
            ParameterName::Bias => f.write_str("bias"),
        }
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

/// A read-only view of an ARX or ARMAX parameter vector `θ = [a…, b…, c…(, bias)]`.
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
/// assert_eq!(p.bias(), Some(0.25));
/// assert_eq!(p.a_at_one(), 0.5);
/// assert_eq!(p.b_at_one(), 1.5);
/// assert_eq!(p.static_gain(), Some(3.0));
/// assert!(p.c().is_empty());
///
/// let armax = ArxOrders::armax(1, 1, 1, 1).unwrap().with_constant(true);
/// let theta = [-0.5, 1.0, 0.3, 0.25];
/// let p = ArxParameters::new(armax, &theta).unwrap();
/// assert_eq!(p.c(), &[0.3]);
/// assert_eq!(p.bias(), Some(0.25));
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
    /// `c1 … c_nc` (the leading 1 of `C` is implicit; empty for ARX).
    pub fn c(&self) -> &'a [T] {
        let o = self.orders;
        &self.theta[o.na + o.nb..o.na + o.nb + o.nc]
    }
    /// The constant `bias`, if the model has one.
    pub fn bias(&self) -> Option<T> {
        let o = self.orders;
        o.constant.then(|| self.theta[o.na + o.nb + o.nc])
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orders_reject_zero() {
        assert_eq!(
            ArxOrders::new(1, 1, 0),
            Err(ConfigError::ZeroOrder { field: "nk" })
        );
        assert!(OperatingPoint::new(f64::NAN, 0.0).is_err());
    }

    #[test]
    fn nc_zero_is_arx_and_nc_is_capped() {
        let arx = ArxOrders::new(3, 2, 2).unwrap().with_constant(true);
        let same = ArxOrders::armax(3, 2, 0, 2).unwrap().with_constant(true);
        assert_eq!(arx, same);
        assert_eq!(arx.n_parameters(), arx.n_regressors());
        let o = ArxOrders::armax(3, 2, 32, 2).unwrap().with_constant(true);
        assert_eq!(o.n_parameters(), 3 + 2 + 32 + 1);
        assert_eq!(o.n_regressors(), 3 + 2 + 1);
        assert_eq!(o.arx_part(), arx);
        assert_eq!(o.parameter_name(5), ParameterName::C(1));
        assert_eq!(o.parameter_name(36), ParameterName::C(32));
        assert_eq!(o.parameter_name(37), ParameterName::Bias);
        assert_eq!(
            ArxOrders::armax(3, 2, 33, 2),
            Err(ConfigError::OrderTooLarge {
                field: "nc",
                max: 32
            })
        );
        // the zero-order checks come first, as for ARX
        assert_eq!(
            ArxOrders::armax(0, 2, 33, 2),
            Err(ConfigError::ZeroOrder { field: "na" })
        );
    }
}
