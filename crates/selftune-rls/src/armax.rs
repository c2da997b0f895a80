//! What the ARMAX estimators [`Els`](crate::Els) and [`Rml`](crate::Rml) share:
//! the residual history that completes the regressor, and the options they
//! forward to the [`RlsBuilder`](crate::RlsBuilder) of their inner [`Rls`](crate::Rls).
//!
//! The caller passes the ARX part of the regressor,
//! `φ_arx = [−y_{t−1} … −y_{t−na}, u_{t−nk} … u_{t−nk−nb+1} (, 1)]`
//! (length [`ArxOrders::n_regressors`], as
//! [`ArxRegressor`](selftune_core::ArxRegressor) forms it); the estimator
//! inserts its own past residuals to form the full ARMAX regressor
//!
//! ```text
//! φ_t = [−y_{t−1} … −y_{t−na}, u_{t−nk} … u_{t−nk−nb+1}, ε̄_{t−1} … ε̄_{t−nc} (, 1)]
//! θ   = [ a1 … a_na,           b0 … b_{nb−1},            c1 … c_nc          (, bias)]
//! ```
//!
//! with `ε̄_t = y_t − φ_tᵀ θ̂_t` the a-posteriori residual.

use alloc::vec;
use alloc::vec::Vec;
use selftune_core::{ArxOrders, Scalar};

use crate::kernel;
use crate::RlsError;

/// The residual history `ε̄_{t−1} … ε̄_{t−nc}` and the full-regressor scratch.
#[derive(Debug, Clone)]
pub(crate) struct ResidualHistory<T> {
    pub(crate) orders: ArxOrders,
    /// Newest first: `resid[k] = ε̄_{t−1−k}`.
    pub(crate) resid: Vec<T>,
    /// Scratch: the full regressor `φ_t` (length `n_parameters`).
    pub(crate) phi: Vec<T>,
}

impl<T: Scalar> ResidualHistory<T> {
    pub(crate) fn new(orders: ArxOrders) -> Self {
        Self {
            orders,
            resid: vec![T::zero(); orders.nc()],
            phi: vec![T::zero(); orders.n_parameters()],
        }
    }

    /// The sample checks: `φ_arx` of length `n_regressors`, everything finite.
    #[inline]
    pub(crate) fn check(&self, phi_arx: &[T], y: T) -> Result<(), RlsError> {
        kernel::check_sample(self.orders.n_regressors(), phi_arx, y)
    }

    /// Writes the full regressor `[φ_arx[..na+nb], ε̄…, φ_arx[na+nb..]]` into `self.phi`.
    #[inline]
    pub(crate) fn assemble(&mut self, phi_arx: &[T]) {
        let ab = self.orders.na() + self.orders.nb();
        let nc = self.orders.nc();
        self.phi[..ab].copy_from_slice(&phi_arx[..ab]);
        self.phi[ab..ab + nc].copy_from_slice(&self.resid);
        self.phi[ab + nc..].copy_from_slice(&phi_arx[ab..]);
    }

    /// Shifts `ε̄_t` into the history.
    #[inline]
    pub(crate) fn push(&mut self, residual: T) {
        if let Some(last) = self.resid.len().checked_sub(1) {
            self.resid.copy_within(..last, 1);
            self.resid[0] = residual;
        }
    }

    /// `φ_tᵀ θ` for the full regressor formed from `phi_arx` and the history,
    /// without touching the scratch; a `phi_arx` of the wrong length is
    /// truncated as [`Estimator::predict`](selftune_core::Estimator::predict) documents.
    pub(crate) fn predict(&self, theta: &[T], phi_arx: &[T]) -> T {
        let ab = self.orders.na() + self.orders.nb();
        let nc = self.orders.nc();
        let ab_part = kernel::dot(
            &theta[..ab.min(phi_arx.len())],
            &phi_arx[..ab.min(phi_arx.len())],
        );
        let c_part = kernel::dot(&theta[ab..ab + nc], &self.resid);
        let tail = if phi_arx.len() > ab {
            kernel::dot(&theta[ab + nc..], &phi_arx[ab..])
        } else {
            T::zero()
        };
        ab_part + c_part + tail
    }

    /// The coefficients `c1 … c_nc` of `θ`.
    pub(crate) fn c_of<'a>(&self, theta: &'a [T]) -> &'a [T] {
        let ab = self.orders.na() + self.orders.nb();
        &theta[ab..ab + self.orders.nc()]
    }

    pub(crate) fn clear(&mut self) {
        self.resid.fill(T::zero());
    }
}

/// `C = [1, c1 … c_nc]` on the stack, for the Schur–Cohn test.
#[inline]
pub(crate) fn with_leading_one<T: Scalar>(c: &[T]) -> ([T; ArxOrders::MAX_NC + 1], usize) {
    let mut buf = [T::zero(); ArxOrders::MAX_NC + 1];
    let n = c.len().min(ArxOrders::MAX_NC);
    buf[0] = T::one();
    buf[1..=n].copy_from_slice(&c[..n]);
    (buf, n + 1)
}

/// Whether `C(q⁻¹) = 1 + c1 q⁻¹ + … + c_nc q⁻ⁿᶜ` has every root inside `|z| < radius`.
#[inline]
pub(crate) fn c_is_stable<T: Scalar>(c: &[T], radius: T) -> bool {
    let (buf, len) = with_leading_one(c);
    selftune_core::poly::is_schur_stable(&buf[..len], radius)
}

/// The options an ARMAX builder forwards to the [`RlsBuilder`](crate::RlsBuilder)
/// of its inner [`Rls`](crate::Rls), one line each (the validation stays in
/// `RlsBuilder::build`).
macro_rules! forward_rls_options {
    () => {
        /// The forgetting factor `λ ∈ (0, 1]`; see
        /// [`RlsBuilder::forgetting_factor`](crate::RlsBuilder::forgetting_factor).
        pub fn forgetting_factor(mut self, lambda: T) -> Self {
            self.rls = self.rls.forgetting_factor(lambda);
            self
        }
        /// `λ = 1 − Ts/τ`; see
        /// [`RlsBuilder::forgetting_time_constant`](crate::RlsBuilder::forgetting_time_constant).
        pub fn forgetting_time_constant(mut self, sample_time: T, time_constant: T) -> Self {
            self.rls = self
                .rls
                .forgetting_time_constant(sample_time, time_constant);
            self
        }
        /// The initial estimate `θ₀` (length `n_parameters()`, `c…` included); see
        /// [`RlsBuilder::initial_parameters`](crate::RlsBuilder::initial_parameters).
        pub fn initial_parameters(mut self, theta0: &[T]) -> Self {
            self.rls = self.rls.initial_parameters(theta0);
            self
        }
        /// `P₀ = α·I`; see
        /// [`RlsBuilder::initial_covariance_scalar`](crate::RlsBuilder::initial_covariance_scalar).
        pub fn initial_covariance_scalar(mut self, alpha: T) -> Self {
            self.rls = self.rls.initial_covariance_scalar(alpha);
            self
        }
        /// `P₀ = diag(d)`; see
        /// [`RlsBuilder::initial_covariance_diagonal`](crate::RlsBuilder::initial_covariance_diagonal).
        pub fn initial_covariance_diagonal(mut self, d: &[T]) -> Self {
            self.rls = self.rls.initial_covariance_diagonal(d);
            self
        }
        /// A full `P₀`, row-major; see
        /// [`RlsBuilder::initial_covariance`](crate::RlsBuilder::initial_covariance).
        pub fn initial_covariance(mut self, p0_row_major: &[T]) -> Self {
            self.rls = self.rls.initial_covariance(p0_row_major);
            self
        }
        /// How the covariance update is evaluated; see
        /// [`RlsBuilder::covariance_update`](crate::RlsBuilder::covariance_update).
        pub fn covariance_update(mut self, form: crate::CovarianceUpdate) -> Self {
            self.rls = self.rls.covariance_update(form);
            self
        }
        /// Exponential or directional forgetting; see
        /// [`RlsBuilder::forgetting`](crate::RlsBuilder::forgetting).
        pub fn forgetting(mut self, forgetting: crate::Forgetting) -> Self {
            self.rls = self.rls.forgetting(forgetting);
            self
        }
        /// An anti-windup guard on `P`; see [`RlsBuilder::guard`](crate::RlsBuilder::guard).
        pub fn guard(mut self, guard: crate::Guard<T>) -> Self {
            self.rls = self.rls.guard(guard);
            self
        }
        /// Shorthand for [`Guard::TraceBound`](crate::Guard::TraceBound).
        pub fn trace_bound(mut self, max_trace: T) -> Self {
            self.rls = self.rls.trace_bound(max_trace);
            self
        }
        /// When to reset `P` to `P₀`; see
        /// [`RlsBuilder::covariance_reset`](crate::RlsBuilder::covariance_reset).
        pub fn covariance_reset(mut self, reset: crate::CovarianceReset<T>) -> Self {
            self.rls = self.rls.covariance_reset(reset);
            self
        }
        /// A dead zone on the a-priori error; see
        /// [`RlsBuilder::dead_zone`](crate::RlsBuilder::dead_zone).
        pub fn dead_zone(mut self, width: T) -> Self {
            self.rls = self.rls.dead_zone(width);
            self
        }
        /// The poorly-excited threshold; see
        /// [`RlsBuilder::excitation_threshold`](crate::RlsBuilder::excitation_threshold).
        pub fn excitation_threshold(mut self, threshold: T) -> Self {
            self.rls = self.rls.excitation_threshold(threshold);
            self
        }
    };
}
pub(crate) use forward_rls_options;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assemble_puts_c_after_b_and_before_bias() {
        let o = ArxOrders::armax(2, 1, 2, 1).unwrap().with_constant(true);
        let mut h = ResidualHistory::<f64>::new(o);
        h.push(5.0);
        h.push(6.0); // ε̄_{t−1} = 6, ε̄_{t−2} = 5
        h.assemble(&[1.0, 2.0, 3.0, 1.0]);
        assert_eq!(h.phi, [1.0, 2.0, 3.0, 6.0, 5.0, 1.0]);
        let theta = [0.5, 0.25, 2.0, 0.1, 0.01, 10.0];
        let full: f64 = h.phi.iter().zip(&theta).map(|(a, b)| a * b).sum();
        assert!((h.predict(&theta, &[1.0, 2.0, 3.0, 1.0]) - full).abs() < 1e-12);
        assert_eq!(h.c_of(&theta), &[0.1, 0.01]);
    }
}
