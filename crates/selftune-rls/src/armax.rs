//! What the ARMAX estimators [`Els`](crate::Els) and [`Rml`](crate::Rml) share:
//! the residual history that completes the regressor, and the options they
//! forward to the [`RlsBuilder`](crate::RlsBuilder) of their inner [`Rls`](crate::Rls).
//!
//! The caller passes the ARX part of the regressor,
//! `φ_arx = [−y_{t−1} … −y_{t−na}, u_{t−nk} … u_{t−nk−nb+1} (, 1)]`
//! (length [`ArxOrders::n_regressors`], as
//! [`ArxRegressor`](selftune_kernels::ArxRegressor) forms it); the estimator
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

use crate::kernel::{self, from_f64};
use crate::RlsError;

/// The full regressor `φ_t`, whose `nc` residual entries are the history
/// `ε̄_{t−1} … ε̄_{t−nc}` between steps: [`load`](Self::load) writes only the
/// ARX entries around them and [`push`](Self::push) shifts them, so the
/// history is never copied into the regressor.
#[derive(Debug, Clone)]
pub(crate) struct ResidualHistory<T> {
    pub(crate) orders: ArxOrders,
    /// `na + Σ nb_i`: where the residual entries start.
    ab: usize,
    /// `[φ_arx[..na+nb], ε̄_{t−1} … ε̄_{t−nc}, φ_arx[na+nb..]]`; the ARX entries
    /// are scratch (the last sample's), the residual entries are state.
    pub(crate) phi: Vec<T>,
}

impl<T: Scalar> ResidualHistory<T> {
    pub(crate) fn new(orders: ArxOrders) -> Self {
        Self {
            orders,
            ab: orders.na() + orders.nb_total(),
            phi: vec![T::zero(); orders.n_parameters()],
        }
    }

    /// The residual history `ε̄_{t−1} … ε̄_{t−nc}`, newest first.
    #[inline]
    pub(crate) fn resid(&self) -> &[T] {
        &self.phi[self.ab..self.ab + self.orders.nc()]
    }

    /// Forms the full regressor `[φ_arx[..na+nb], ε̄…, φ_arx[na+nb..]]` in
    /// `self.phi` and checks the sample, as [`kernel::check_sample`] does for
    /// [`Rls`](crate::Rls): `φ_arx` of length `n_regressors`, then every entry
    /// of `φ` (the history included) and `y` finite. On an error only the ARX
    /// entries (scratch) may have been written.
    #[inline(always)]
    pub(crate) fn load(&mut self, phi_arx: &[T], y: T) -> Result<(), RlsError> {
        let nr = self.orders.n_regressors();
        if phi_arx.len() != nr {
            return Err(RlsError::DimensionMismatch {
                expected: nr,
                found: phi_arx.len(),
            });
        }
        let (ab, rest) = (self.ab, self.ab + self.orders.nc());
        kernel::copy_short(&mut self.phi[..ab], &phi_arx[..ab]);
        kernel::copy_short(&mut self.phi[rest..], &phi_arx[ab..]);
        kernel::check_sample(self.phi.len(), &self.phi, y)
    }

    /// Shifts `ε̄_t` into the history.
    #[inline]
    pub(crate) fn push(&mut self, residual: T) {
        let nc = self.orders.nc();
        kernel::shift_in(&mut self.phi[self.ab..self.ab + nc], residual);
    }

    /// `φ_tᵀ θ` for the full regressor formed from `phi_arx` and the history,
    /// without touching the scratch; a `phi_arx` of the wrong length is
    /// truncated as [`Estimator::predict`](selftune_core::Estimator::predict) documents.
    pub(crate) fn predict(&self, theta: &[T], phi_arx: &[T]) -> T {
        let ab = self.ab;
        let nc = self.orders.nc();
        let ab_part = kernel::dot(
            &theta[..ab.min(phi_arx.len())],
            &phi_arx[..ab.min(phi_arx.len())],
        );
        let c_part = kernel::dot(&theta[ab..ab + nc], self.resid());
        let tail = if phi_arx.len() > ab {
            kernel::dot(&theta[ab + nc..], &phi_arx[ab..])
        } else {
            T::zero()
        };
        ab_part + c_part + tail
    }

    /// The coefficients `c1 … c_nc` of `θ`.
    #[inline]
    pub(crate) fn c_of<'a>(&self, theta: &'a [T]) -> &'a [T] {
        &theta[self.ab..self.ab + self.orders.nc()]
    }

    /// Where `c1 … c_nc` stand in `θ`.
    #[inline]
    pub(crate) fn c_range(&self) -> core::ops::Range<usize> {
        self.ab..self.ab + self.orders.nc()
    }

    pub(crate) fn clear(&mut self) {
        self.phi.fill(T::zero());
    }
}

/// `C = [1, c1 … c_nc]` on the stack, for the Schur–Cohn test.
#[inline]
fn with_leading_one<T: Scalar>(c: &[T]) -> ([T; ArxOrders::MAX_NC + 1], usize) {
    let mut buf = [T::zero(); ArxOrders::MAX_NC + 1];
    let n = c.len().min(ArxOrders::MAX_NC);
    buf[0] = T::one();
    buf[1..=n].copy_from_slice(&c[..n]);
    (buf, n + 1)
}

/// Whether `C(q⁻¹) = 1 + c1 q⁻¹ + … + c_nc q⁻ⁿᶜ` has every root inside
/// `|z| < radius`: the cheap sufficient test [`c_is_surely_stable`] first,
/// the Schur–Cohn recursion only when it does not decide.
#[inline]
pub(crate) fn c_is_stable<T: Scalar>(c: &[T], radius: T) -> bool {
    if c_is_surely_stable(c, radius) {
        return true;
    }
    let (buf, len) = with_leading_one(c);
    let mut scratch = [T::zero(); ArxOrders::MAX_NC + 1];
    selftune_kernels::schur_cohn::is_schur_stable_in(&buf[..len], radius, &mut scratch[..len])
}

/// A sufficient condition for `C` to have every root inside `|z| < ρ`:
/// `Σ |c_k| ρ⁻ᵏ < 1`. For `|z| ≥ ρ`,
/// `|Σ c_k z^{nc−k}| ≤ |z|^{nc} Σ |c_k| |z|⁻ᵏ ≤ |z|^{nc} Σ |c_k| ρ⁻ᵏ < |z|^{nc}`,
/// so `z^{nc} + Σ c_k z^{nc−k}` has no root there (Rouché's bound).
///
/// Evaluated without a division as `Σ |c_k| ρ^{nc−k} < ρ^{nc}` (Horner), with
/// a margin of `128 ε` for the rounding of at most `2·MAX_NC` operations,
/// so a `true` holds for the exact coefficients. `false` says nothing (and
/// is the answer for a non-finite `c` or a `ρ` that is not positive and finite).
#[inline(always)]
pub(crate) fn c_is_surely_stable<T: Scalar>(c: &[T], radius: T) -> bool {
    if !(radius.is_finite() && radius > T::zero()) {
        return false;
    }
    let (mut acc, mut rho_n) = (T::zero(), T::one());
    for &ck in c {
        acc = acc * radius + ck.abs();
        rho_n = rho_n * radius;
    }
    let margin = T::one() - from_f64::<T>(128.0) * T::epsilon();
    acc < rho_n * margin
}
/// The options an ARMAX builder forwards to the [`RlsBuilder`](crate::RlsBuilder)
/// of its inner [`Rls`](crate::Rls), one line each (the validation stays in
/// `RlsBuilder::build`); the prior's setters write its
/// [`Prior`](crate::build_checks::Prior) directly.
macro_rules! forward_rls_options {
    () => {
        crate::build_checks::prior_setters!(forgetting: rls.prior);
        crate::build_checks::prior_setters!(
            initial_parameters: rls.prior,
            "`θ₀` has an entry for every entry of this estimator's `θ` (`c1 … c_nc` included)."
        );
        crate::build_checks::prior_setters!(initial_covariance: rls.prior);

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

/// The accessors an ARMAX estimator (`inner: Rls<T>`, `hist:
/// ResidualHistory<T>`) has over the shared state, inside its inherent
/// `impl`; `$stable_doc` documents `noise_polynomial_is_stable`.
macro_rules! armax_accessors {
    ($stable_doc:literal) => {
        /// The orders.
        pub fn orders(&self) -> ArxOrders {
            self.hist.orders
        }

        /// The residual history `ε̄_{t−1} … ε̄_{t−nc}`, newest first.
        pub fn residual_history(&self) -> &[T] {
            self.hist.resid()
        }

        /// `b̂0 … b̂_{nb_i−1}` of input `input` (MATLAB's `B` row without
        /// its `nk` leading zeros; empty for `nb_i = 0`); input 0 is the
        /// only input of a SISO model.
        ///
        /// # Panics
        ///
        /// If `input >= orders().n_inputs()`.
        #[track_caller]
        pub fn b_of(&self, input: usize) -> &[T] {
            &self.inner.parameters()[self.hist.orders.b_range(input)]
        }

        /// `ĉ1 … ĉ_nc`, the estimated noise polynomial without its leading 1.
        pub fn noise_polynomial(&self) -> &[T] {
            self.hist.c_of(self.inner.parameters())
        }

        #[doc = $stable_doc]
        pub fn noise_polynomial_is_stable(&self) -> bool {
            crate::armax::c_is_stable(self.noise_polynomial(), T::one())
        }

        /// The configured forgetting factor `λ`.
        pub fn forgetting_factor(&self) -> T {
            self.inner.forgetting_factor()
        }

        /// The covariance `P` (`n_parameters()²`), a read-only view.
        pub fn covariance_matrix(&self) -> crate::MatrixView<'_, T> {
            self.inner.covariance_matrix()
        }
    };
}
pub(crate) use armax_accessors;

/// The [`Estimator`](selftune_core::Estimator) methods an ARMAX estimator
/// shares (all but `update` and `reset`), inside its `impl Estimator`.
macro_rules! armax_estimator_methods {
    () => {
        fn parameters(&self) -> &[T] {
            self.inner.parameters()
        }

        fn n_regressors(&self) -> usize {
            self.hist.orders.n_regressors()
        }

        /// The one-step prediction `φᵀθ̂` with the ARX part `phi` and the
        /// residual history.
        fn predict(&self, phi: &[T]) -> T {
            self.hist.predict(self.inner.parameters(), phi)
        }

        fn residual(&self, phi: &[T], y: T) -> T {
            y - self.predict(phi)
        }

        fn diagnostics(&self) -> Diagnostics<T> {
            self.inner.diagnostics()
        }
    };
}
pub(crate) use armax_estimator_methods;

/// `Covariance` and `Freeze` of an ARMAX estimator `$name`, from its inner
/// [`Rls`](crate::Rls); `$freeze_doc` says what a frozen one still does.
macro_rules! armax_covariance_and_freeze {
    ($name:ident, $freeze_doc:literal) => {
        impl<T: Scalar> Covariance<T> for $name<T> {
            /// # Panics
            ///
            /// If `out.len() != n_parameters()²`.
            fn covariance(&self, out: &mut [T]) {
                self.inner.covariance(out);
            }
        }

        impl<T: Scalar> Freeze<T> for $name<T> {
            #[doc = $freeze_doc]
            fn set_adaptation(&mut self, enabled: bool) {
                self.inner.set_adaptation(enabled);
            }

            fn adaptation_enabled(&self) -> bool {
                self.inner.adaptation_enabled()
            }
        }
    };
}
pub(crate) use armax_covariance_and_freeze;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn load_puts_c_after_b_and_before_bias() {
        let o = ArxOrders::armax(2, 1, 2, 1).unwrap().with_constant(true);
        let mut h = ResidualHistory::<f64>::new(o);
        h.push(5.0);
        h.push(6.0); // ε̄_{t−1} = 6, ε̄_{t−2} = 5
        assert_eq!(h.resid(), [6.0, 5.0]);
        h.load(&[1.0, 2.0, 3.0, 1.0], 0.5).unwrap();
        assert_eq!(h.phi, [1.0, 2.0, 3.0, 6.0, 5.0, 1.0]);
        let theta = [0.5, 0.25, 2.0, 0.1, 0.01, 10.0];
        let full: f64 = h.phi.iter().zip(&theta).map(|(a, b)| a * b).sum();
        assert!((h.predict(&theta, &[1.0, 2.0, 3.0, 1.0]) - full).abs() < 1e-12);
        assert_eq!(h.c_of(&theta), &[0.1, 0.01]);
        // a bad sample leaves the history alone
        assert!(h.load(&[1.0, f64::NAN, 3.0, 1.0], 0.5).is_err());
        assert!(h.load(&[1.0, 2.0, 3.0], 0.5).is_err());
        assert_eq!(h.resid(), [6.0, 5.0]);
    }

    /// The cheap test never says "stable" where Schur–Cohn says "unstable",
    /// and it decides the polynomials well inside the region.
    #[test]
    fn the_sufficient_test_agrees_with_schur_cohn() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(99);
        let mut uniform = || rng.random_range(0.0..1.0);
        let (mut decided, mut tried) = (0, 0);
        for nc in 1..=8 {
            for _ in 0..2_000 {
                let scale = 2.0 * uniform();
                let c: Vec<f64> = (0..nc).map(|_| scale * (2.0 * uniform() - 1.0)).collect();
                for radius in [1.0, 0.99, 0.5] {
                    let (buf, len) = with_leading_one(&c);
                    let exact = selftune_kernels::schur_cohn::is_schur_stable(&buf[..len], radius);
                    let cheap = c_is_surely_stable(&c, radius);
                    assert!(!cheap || exact, "{c:?} at {radius}");
                    assert_eq!(c_is_stable(&c, radius), exact, "{c:?} at {radius}");
                    tried += 1;
                    decided += usize::from(cheap);
                }
            }
        }
        assert!(decided > tried / 10, "{decided} of {tried}");
        // the bound itself: 1 − 0.9 q⁻¹ is stable at ρ = 1 and decided,
        // at ρ = 0.9 it has its root on the circle and is not
        assert!(c_is_surely_stable(&[-0.9], 1.0));
        assert!(!c_is_surely_stable(&[-0.9], 0.9));
        assert!(!c_is_stable(&[-0.9], 0.9));
        assert!(!c_is_surely_stable(&[f64::NAN], 1.0));
        assert!(!c_is_surely_stable(&[0.1], -1.0));
        assert!(c_is_surely_stable::<f64>(&[], 1.0));
        assert!(c_is_surely_stable(&[0.5f32, 0.2], 0.99));
    }
}
