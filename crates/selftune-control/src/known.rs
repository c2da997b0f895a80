//! An [`Estimator`] that does not estimate: a known, fixed model.
//!
//! Composed with a design in a [`SelfTuningRegulator`](crate::SelfTuningRegulator)
//! it gives that design's fixed-gain controller for a model known in advance
//! (certainty equivalence with the true parameters), with all of the
//! regulator's safeguards: actuator limits, the `b₀` projection, fallbacks,
//! the health report. It is the reference a self-tuning loop is compared
//! with, and the estimator of this crate's examples, whose numbers it keeps
//! exact.

use alloc::vec::Vec;
use selftune_core::{ArxOrders, ConfigError, Estimator, EstimatorErrorKind, Scalar};

/// A fixed parameter vector `θ` behind the [`Estimator`] trait.
///
/// [`update`](Estimator::update) checks the sample, returns the a-priori
/// error `y − φᵀθ` and counts the call; `θ` never moves (change it with
/// [`parameters_mut`](Self::parameters_mut)). [`reset`](Estimator::reset)
/// clears the count.
///
/// # Examples
///
/// ```
/// use selftune_control::KnownModel;
/// use selftune_core::{Estimator, EstimatorErrorKind};
///
/// let mut m = KnownModel::new(&[-0.5, 0.5])?; // y_{t+1} = 0.5 y_t + 0.5 u_t
/// assert_eq!(m.update(&[-2.0, 1.0], 2.5), Ok(1.0)); // 2.5 − (1.0 + 0.5)
/// assert_eq!((m.parameters(), m.updates()), (&[-0.5, 0.5][..], 1));
/// assert_eq!(m.update(&[f64::NAN, 1.0], 2.5), Err(EstimatorErrorKind::NonFiniteSample));
/// assert_eq!(m.update(&[1.0], 2.5), Err(EstimatorErrorKind::DimensionMismatch));
/// assert_eq!(m.updates(), 1);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct KnownModel<T = f64> {
    theta: Vec<T>,
    /// The length of `φ` that `update` takes (`θ`'s length but for an ARMAX
    /// model, whose `c1 … c_nc` have no regressor entries here).
    n_regressors: usize,
    /// `na + nb` of an ARMAX model (`θ`'s length otherwise).
    n_ab: usize,
    updates: u64,
}

impl<T: Scalar> KnownModel<T> {
    /// The model `θ` (in the order of the regressor, e.g. the ARX
    /// `[a₁ … a_na, b₀ … b_{nb−1} (, c)]`).
    ///
    /// # Errors
    ///
    /// [`ConfigError::LengthMismatch`] naming `theta` for an empty `θ`,
    /// [`ConfigError::NonFinite`] naming `theta` for a NaN or infinite entry.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::KnownModel;
    /// use selftune_core::ConfigError;
    ///
    /// assert_eq!(KnownModel::new(&[-0.9, 0.5])?.updates(), 0);
    /// assert_eq!(KnownModel::new(&[f64::NAN]), Err(ConfigError::NonFinite { field: "theta" }));
    /// assert!(KnownModel::<f64>::new(&[]).is_err());
    /// # Ok::<(), ConfigError>(())
    /// ```
    pub fn new(theta: &[T]) -> Result<Self, ConfigError> {
        if theta.is_empty() {
            return Err(ConfigError::LengthMismatch {
                field: "theta",
                expected: 1,
                found: 0,
            });
        }
        if theta.iter().any(|v| !v.is_finite()) {
            return Err(ConfigError::NonFinite { field: "theta" });
        }
        Ok(Self {
            theta: theta.to_vec(),
            n_regressors: theta.len(),
            n_ab: theta.len(),
            updates: 0,
        })
    }

    /// A known ARMAX model: `θ = [a…, b…, c1 … c_nc (, bias)]` of `orders`,
    /// whose [`update`](Estimator::update) takes the ARX part of the
    /// regressor (`orders.n_regressors()` entries, as the regulator passes
    /// it) and returns the ARX part's error `y − φᵀθ_ARX` (the known `Ĉ` is
    /// for the design; this estimator keeps no residual history).
    ///
    /// # Errors
    ///
    /// As [`new`](Self::new), and [`ConfigError::LengthMismatch`] naming
    /// `theta` when it does not have `orders.n_parameters()` entries.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::KnownModel;
    /// use selftune_core::{ArxOrders, Estimator};
    ///
    /// let o = ArxOrders::armax(1, 1, 1, 1)?;
    /// let mut m = KnownModel::armax(o, &[-0.5, 0.5, 0.7])?;
    /// assert_eq!(m.n_regressors(), 2);
    /// assert_eq!(m.update(&[-2.0, 1.0], 2.5), Ok(1.0)); // 2.5 − (1.0 + 0.5)
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn armax(orders: ArxOrders, theta: &[T]) -> Result<Self, ConfigError> {
        if theta.len() != orders.n_parameters() {
            return Err(ConfigError::LengthMismatch {
                field: "theta",
                expected: orders.n_parameters(),
                found: theta.len(),
            });
        }
        let mut m = Self::new(theta)?;
        m.n_regressors = orders.n_regressors();
        m.n_ab = orders.c_range().start;
        Ok(m)
    }

    /// How many samples [`update`](Estimator::update) accepted since the
    /// construction or the last reset.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::KnownModel;
    /// use selftune_core::Estimator;
    ///
    /// let mut m = KnownModel::new(&[0.5])?;
    /// assert_eq!(m.update(&[1.0], 1.0), Ok(0.5));
    /// assert_eq!(m.update(&[2.0], 1.0), Ok(0.0));
    /// assert_eq!(m.updates(), 2);
    /// m.reset();
    /// assert_eq!(m.updates(), 0);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// `θ`, to change the model by hand (a new operating point, a test of a
    /// wrong model). Non-finite values written here are the caller's to avoid:
    /// the designs fall back on them, the estimator does not check again.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::KnownModel;
    /// use selftune_core::Estimator;
    ///
    /// let mut m = KnownModel::new(&[-0.9, 0.5])?;
    /// m.parameters_mut()[1] = 0.25;
    /// assert_eq!(m.parameters(), &[-0.9, 0.25]);
    /// # Ok::<(), selftune_core::ConfigError>(())
    /// ```
    pub fn parameters_mut(&mut self) -> &mut [T] {
        &mut self.theta
    }
}

impl<T: Scalar> Estimator<T> for KnownModel<T> {
    type Error = EstimatorErrorKind;

    fn update(&mut self, phi: &[T], y: T) -> Result<T, Self::Error> {
        if phi.len() != self.n_regressors {
            return Err(EstimatorErrorKind::DimensionMismatch);
        }
        if !y.is_finite() || phi.iter().any(|v| !v.is_finite()) {
            return Err(EstimatorErrorKind::NonFiniteSample);
        }
        self.updates += 1;
        if self.n_regressors == self.theta.len() {
            return Ok(self.residual(phi, y));
        }
        // the ARX part: θ's a…, b… against φ's first entries, and a bias
        // (θ's last entry) against φ's last
        let mut s = T::zero();
        for (p, t) in phi[..self.n_ab].iter().zip(&self.theta) {
            s = s + *p * *t;
        }
        if self.n_ab < self.n_regressors {
            s = s + phi[self.n_ab] * self.theta[self.theta.len() - 1];
        }
        Ok(y - s)
    }

    fn n_regressors(&self) -> usize {
        self.n_regressors
    }

    fn parameters(&self) -> &[T] {
        &self.theta
    }

    fn reset(&mut self) {
        self.updates = 0;
    }
}
