//! Kalman-filter estimation of random-walk parameters.
//!
//! The parameters are modelled as a random walk observed through the
//! regression, `θ_{t+1} = θ_t + w_t`, `y_t = φ_tᵀθ_t + e_t` with
//! `cov(w) = R1`, `var(e) = R2`. The Kalman filter is
//!
//! ```text
//! g = P φ,   s = R2 + φᵀ g,   K = g / s
//! θ̂ ← θ̂ + K ε
//! P ← P − g gᵀ / s + R1
//! ```
//!
//! `R1` replaces forgetting: it keeps the gain alive along the directions it
//! names, at a bounded rate, instead of inflating all of `P` (MATLAB's
//! `EstimationMethod = 'KalmanFilter'`; Ljung, *System Identification*, §11.2;
//! Åström & Wittenmark, *Adaptive Control*, §2.3). With `R1 = 0` and `P₀`
//! scaled by `R2` it is RLS with `λ = 1`.

use alloc::vec;
use alloc::vec::Vec;
use faer::Mat;
use selftune_core::{Covariance, Diagnostics, Estimator, EstimatorFlags, Freeze, Scalar};

use crate::build_checks::{fresh_diagnostics, prior_setters, Prior, ResolvedPrior};
use crate::covariance::{self, check_len};
use crate::defaults;
use crate::kernel::{self, dot, from_f64, mat_vec, sym_rank1, trace};
use crate::projection::ParameterSet;
use crate::{BuildError, RlsError};

#[derive(Debug, Clone)]
enum ProcessNoise<T> {
    Scalar(T),
    Diagonal(Vec<T>),
    Full(Vec<T>),
}

/// Builds a [`KalmanEstimator`]; see [`KalmanEstimator::builder`].
///
/// Defaults (MATLAB's): `θ₀ = 0`, `P₀ = α·I` with `α` =
/// [`defaults::INITIAL_COVARIANCE_SCALE`] (10⁴), `R1 = r₁·I` with `r₁` =
/// [`defaults::KALMAN_PROCESS_NOISE`] (0.1), `R2` =
/// [`defaults::KALMAN_MEASUREMENT_NOISE`] (1); see the
/// [table of defaults](crate::defaults).
#[derive(Debug, Clone)]
#[must_use]
pub struct KalmanBuilder<T: Scalar = f64> {
    n: usize,
    /// `θ₀` and `P₀` (its `λ` stays the default 1: the filter does not forget).
    prior: Prior<T>,
    r1: ProcessNoise<T>,
    r2: T,
    projection: Option<ParameterSet<T>>,
}

impl<T: Scalar> KalmanBuilder<T> {
    /// Projects `θ̂` onto `set` after every update (none by default), as
    /// [`RlsBuilder::projection`](crate::RlsBuilder::projection): `θ₀` must
    /// lie in the set, a step the projection changed is flagged
    /// [`PROJECTED`](selftune_core::EstimatorFlags::PROJECTED); `P` is not
    /// changed.
    pub fn projection(mut self, set: ParameterSet<T>) -> Self {
        self.projection = Some(set);
        self
    }
    prior_setters!(initial_parameters: prior);
    prior_setters!(initial_covariance: prior);
    /// `R1 = q·I`, `q ≥ 0`.
    pub fn process_noise_scalar(mut self, q: T) -> Self {
        self.r1 = ProcessNoise::Scalar(q);
        self
    }
    /// `R1 = diag(q)`, every `qᵢ ≥ 0`.
    pub fn process_noise_diagonal(mut self, q: &[T]) -> Self {
        self.r1 = ProcessNoise::Diagonal(q.to_vec());
        self
    }
    /// A full `R1`, row-major, symmetric positive semi-definite.
    pub fn process_noise(mut self, r1_row_major: &[T]) -> Self {
        self.r1 = ProcessNoise::Full(r1_row_major.to_vec());
        self
    }
    /// The measurement-noise variance `R2 > 0`.
    pub fn measurement_variance(mut self, r2: T) -> Self {
        self.r2 = r2;
        self
    }

    /// Validates and builds.
    ///
    /// # Errors
    ///
    /// As [`RlsBuilder::build`](crate::RlsBuilder::build) for `n`, `θ₀`, `P₀`;
    /// for `R1`: [`BuildError::LengthMismatch`], [`BuildError::NonFinite`],
    /// [`BuildError::NotSymmetric`], [`BuildError::NotPositiveDefinite`] (not
    /// positive semi-definite, by faer's eigenvalues); for `R2`:
    /// [`BuildError::NonFinite`] or [`BuildError::InvalidOption`] if `R2 ≤ 0`.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_rls::{KalmanEstimator, BuildError};
    ///
    /// let est: Result<KalmanEstimator, _> = KalmanEstimator::builder(2)
    ///     .process_noise_diagonal(&[1e-4, 0.0])
    ///     .measurement_variance(0.01)
    ///     .build();
    /// assert!(est.is_ok());
    /// let bad = KalmanEstimator::<f64>::builder(2).measurement_variance(0.0).build();
    /// assert!(matches!(bad, Err(BuildError::InvalidOption { .. })));
    /// ```
    pub fn build(self) -> Result<KalmanEstimator<T>, BuildError> {
        let n = self.n;
        if n == 0 {
            return Err(BuildError::ZeroParameters);
        }
        let ResolvedPrior { theta0, p0, .. } = self.prior.resolve(n)?;
        let field = "process_noise";
        let (r1, r1_diagonal) = match &self.r1 {
            ProcessNoise::Scalar(q) => {
                crate::build_checks::check_nonneg(*q, field)?;
                let q = *q;
                (
                    Mat::from_fn(n, n, |i, j| if i == j { q } else { T::zero() }),
                    true,
                )
            }
            ProcessNoise::Diagonal(q) => {
                check_len(field, n, q.len())?;
                for &v in q {
                    crate::build_checks::check_nonneg(v, field)?;
                }
                (
                    Mat::from_fn(n, n, |i, j| if i == j { q[i] } else { T::zero() }),
                    true,
                )
            }
            ProcessNoise::Full(m) => {
                check_len(field, n * n, m.len())?;
                let r1 = covariance::symmetric_from_row_major(m, n, field)?;
                covariance::check_positive_semidefinite(&r1, field)?;
                (r1, false)
            }
        };
        if !self.r2.is_finite() {
            return Err(BuildError::NonFinite {
                field: "measurement_variance",
            });
        }
        if self.r2 <= T::zero() {
            return Err(BuildError::InvalidOption {
                field: "measurement_variance",
                reason: "must be positive",
            });
        }
        let diag = fresh_diagnostics(&p0, None);
        if let Some(set) = &self.projection {
            set.validate(n, &theta0)?;
        }
        let prev = vec![T::zero(); if self.projection.is_some() { n } else { 0 }];
        Ok(KalmanEstimator {
            projection: self.projection,
            prev,
            weighted: vec![T::zero(); n],
            theta0: theta0.clone(),
            p0: p0.clone(),
            r1,
            r1_diagonal,
            r2: self.r2,
            theta: theta0,
            p: p0,
            g: vec![T::zero(); n],
            samples: 0,
            adapting: true,
            diag,
        })
    }
}

/// Kalman-filter estimation of random-walk parameters (process covariance
/// `R1`, measurement variance `R2`); see the [module docs](crate::kalman).
///
/// # Examples
///
/// Tracking a drifting gain:
///
/// ```
/// use selftune_core::Estimator;
/// use selftune_rls::KalmanEstimator;
///
/// let mut est = KalmanEstimator::builder(1)
///     .process_noise_scalar(1e-3)
///     .measurement_variance(1e-2)
///     .build()?;
/// for t in 0..2000 {
///     let b = 1.0 + 0.0005 * t as f64; // slowly drifting parameter
///     let phi = [if t % 2 == 0 { 1.0 } else { -1.0 }];
///     est.update(&phi, b * phi[0])?;
/// }
/// assert!((est.parameters()[0] - 2.0).abs() < 0.01);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct KalmanEstimator<T: Scalar = f64> {
    theta0: Vec<T>,
    p0: Mat<T>,
    r1: Mat<T>,
    r1_diagonal: bool,
    r2: T,
    theta: Vec<T>,
    p: Mat<T>,
    g: Vec<T>,
    samples: u64,
    adapting: bool,
    diag: Diagnostics<T>,
    projection: Option<ParameterSet<T>>,
    /// Scratch: `θ̂` before a projected step (empty without a projection).
    prev: Vec<T>,
    /// Scratch: `√w φ` of a weighted update.
    weighted: Vec<T>,
}

impl<T: Scalar> KalmanEstimator<T> {
    /// A builder for `n` parameters; see [`KalmanBuilder`].
    pub fn builder(n: usize) -> KalmanBuilder<T> {
        KalmanBuilder {
            n,
            prior: Prior::new(),
            r1: ProcessNoise::Scalar(from_f64(defaults::KALMAN_PROCESS_NOISE)),
            r2: from_f64(defaults::KALMAN_MEASUREMENT_NOISE),
            projection: None,
        }
    }

    /// The measurement variance `R2`.
    pub fn measurement_variance(&self) -> T {
        self.r2
    }

    /// The covariance `P`, a read-only view (exactly symmetric).
    pub fn covariance_matrix(&self) -> crate::MatrixView<'_, T> {
        crate::MatrixView::new(&self.p)
    }
}

impl<T: Scalar> Estimator<T> for KalmanEstimator<T> {
    type Error = RlsError;

    /// One Kalman step.
    ///
    /// # Errors
    ///
    /// [`RlsError::DimensionMismatch`], [`RlsError::NonFiniteSample`],
    /// [`RlsError::NumericalFailure`] if `φᵀPφ` is negative or not finite; the
    /// state is then unchanged.
    fn update(&mut self, phi: &[T], y: T) -> Result<T, RlsError> {
        let n = self.theta.len();
        let eps = match kernel::begin_step(&self.theta, phi, y, self.adapting, &mut self.diag)? {
            kernel::Begin::Frozen(eps) => return Ok(eps),
            kernel::Begin::Adapt(eps) => eps,
        };
        mat_vec(&self.p, phi, &mut self.g);
        let r = dot(phi, &self.g);
        if !r.is_finite() || r < T::zero() {
            return Err(RlsError::NumericalFailure {
                reason: "phi'P phi is negative or not finite",
            });
        }
        let inv_s = T::one() / (self.r2 + r);
        if self.projection.is_some() {
            self.prev.copy_from_slice(&self.theta);
        }
        let mut step_norm2 = T::zero();
        for (t, &g) in self.theta.iter_mut().zip(&self.g) {
            let d = g * inv_s * eps;
            *t = *t + d;
            step_norm2 = step_norm2 + d * d;
        }
        let mut projected = false;
        if let Some(set) = &self.projection {
            (projected, step_norm2) = set.after_step(&mut self.theta, &self.prev, step_norm2);
        }
        sym_rank1(&mut self.p, &self.g, inv_s, T::one());
        if self.r1_diagonal {
            for j in 0..n {
                let q = self.r1.col_as_slice(j)[j];
                let v = &mut self.p.col_as_slice_mut(j)[j];
                *v = *v + q;
            }
        } else {
            for j in 0..n {
                let q = self.r1.col_as_slice(j);
                for (v, &qij) in self.p.col_as_slice_mut(j).iter_mut().zip(q) {
                    *v = *v + qij;
                }
            }
        }
        self.samples += 1;
        let d = &mut self.diag;
        d.samples = self.samples;
        d.a_priori_error = eps;
        d.a_posteriori_error = y - dot(&self.theta, phi);
        d.trace_p = Some(trace(&self.p));
        d.delta_theta_norm = step_norm2.sqrt();
        d.excitation = Some(r);
        d.flags = if projected {
            EstimatorFlags::PROJECTED
        } else {
            EstimatorFlags::NONE
        };
        Ok(eps)
    }

    fn parameters(&self) -> &[T] {
        &self.theta
    }

    fn reset(&mut self) {
        self.theta.copy_from_slice(&self.theta0);
        for j in 0..self.p.ncols() {
            self.p
                .col_as_slice_mut(j)
                .copy_from_slice(self.p0.col_as_slice(j));
        }
        self.samples = 0;
        self.diag = fresh_diagnostics(&self.p, None);
    }
    fn diagnostics(&self) -> Diagnostics<T> {
        self.diag
    }

    // √w scaling is the measurement variance R₂/w; w = 0 skips the whole
    // step, the random walk's `+ R₁` included (a paused adaptation).
    crate::kernel::exact_weighted_update!();
}

impl<T: Scalar> Covariance<T> for KalmanEstimator<T> {
    /// # Panics
    ///
    /// If `out.len() != n²`.
    fn covariance(&self, out: &mut [T]) {
        let n = self.theta.len();
        assert_eq!(out.len(), n * n, "covariance output must hold n² values");
        kernel::copy_row_major(&self.p, out);
    }
}

impl<T: Scalar> Freeze<T> for KalmanEstimator<T> {
    fn set_adaptation(&mut self, enabled: bool) {
        self.adapting = enabled;
    }

    fn adaptation_enabled(&self) -> bool {
        self.adapting
    }
}
