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
use selftune_core::{ConfigError, Estimator, EstimatorErrorKind, Scalar};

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
            updates: 0,
        })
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
        if phi.len() != self.theta.len() {
            return Err(EstimatorErrorKind::DimensionMismatch);
        }
        if !y.is_finite() || phi.iter().any(|v| !v.is_finite()) {
            return Err(EstimatorErrorKind::NonFiniteSample);
        }
        self.updates += 1;
        Ok(self.residual(phi, y))
    }

    fn parameters(&self) -> &[T] {
        &self.theta
    }

    fn reset(&mut self) {
        self.updates = 0;
    }
}
