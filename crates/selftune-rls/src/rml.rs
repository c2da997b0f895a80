//! Recursive maximum likelihood (RML, the recursive prediction-error method
//! for ARMAX; MATLAB's `rarmax`, `recursiveARMAX`).
//!
//! The regressor `φ_t` is ELS's (past outputs, inputs and a-posteriori
//! residuals, see [`Els`](crate::Els)); the gain uses the gradient of the
//! prediction error instead, `ψ_t = φ_t / Ĉ(q⁻¹)`:
//!
//! ```text
//! ψ_t = φ_t − ĉ1 ψ_{t−1} − … − ĉ_nc ψ_{t−nc}     (Ĉ from θ̂_{t−1})
//! ε_t = y_t − φ_tᵀ θ̂_{t−1}                       a-priori error (returned by `update`)
//! P_t = (P_{t−1} − P_{t−1} ψ_t ψ_tᵀ P_{t−1} / (λ + ψ_tᵀ P_{t−1} ψ_t)) / λ
//! θ̂_t = θ̂_{t−1} + P_t ψ_t ε_t
//! Ĉ_t projected into |z| < ρ (below)
//! ε̄_t = y_t − φ_tᵀ θ̂_t                           a-posteriori residual, shifted into φ_{t+1}
//! ```
//!
//! (Ljung, *System Identification*, 2nd ed., §11.4–11.7; Ljung & Söderström,
//! *Theory and Practice of Recursive Identification*, 1983, §3.7.) The
//! covariance step is [`Rls`]'s, with all its options: it runs on `ψ_t` with
//! the target `ψ_tᵀθ̂_{t−1} + ε_t`, whose a-priori error is `ε_t`.
//!
//! RML converges to the true parameters (locally, and globally for
//! `nc = 1`) without ELS's positive-real condition on `C`; it needs the
//! filter `1/Ĉ` to be stable at every step.
//!
//! # The projection
//!
//! After each update, if `Ĉ_t` fails the Schur–Cohn test
//! [`is_schur_stable`](selftune_kernels::schur_cohn::is_schur_stable) with radius
//! `ρ` ([`RmlBuilder::stability_radius`], default
//! [`defaults::RML_STABILITY_RADIUS`] = 0.99), its roots are contracted
//! radially, `Ĉ(q⁻¹) ← Ĉ(μ q⁻¹)`, i.e. `ĉ_k ← μᵏ ĉ_k`, which maps every root
//! `z_i` to `μ z_i`. `μ ∈ [0, 1)` is the largest value (by bisection on the
//! Schur–Cohn test, to 2⁻⁴⁰) for which the contracted `Ĉ` passes, so the
//! largest root lands just inside `|z| = ρ` and the directions of the roots
//! are kept. No root finder is used, the step allocates nothing, and `P` is
//! left alone. The step is flagged
//! [`PROJECTED`](selftune_core::EstimatorFlags::PROJECTED). MATLAB's `rarmax`
//! reflects unstable roots (`z → 1/z̄`) instead, which needs the roots.
//!
//! The check costs little per step: it is skipped when `θ̂` did not move
//! (frozen, dead zone), and the sufficient bound `Σ |ĉ_k| ρ⁻ᵏ < 1` (every
//! root inside `|z| < ρ` by Rouché) decides it before Schur–Cohn runs.

use alloc::vec;
use alloc::vec::Vec;
use selftune_core::{
    ArxOrders, Covariance, Diagnostics, Estimator, EstimatorFlags, Freeze, Scalar,
};

use crate::armax::{
    self, armax_accessors, armax_covariance_and_freeze, armax_estimator_methods,
    forward_rls_options, ResidualHistory,
};
use crate::defaults;
use crate::kernel::{self, from_f64};
use crate::rls_builder::RlsBuilder;
use crate::{BuildError, Rls, RlsError};

/// Bisection steps of the projection: `μ` to within `2⁻⁴⁰`.
const PROJECTION_STEPS: usize = 40;

/// Recursive maximum likelihood for ARMAX orders (`nc` from [`ArxOrders::armax`]).
///
/// Fed exactly as [`Els`](crate::Els) and [`Rls`]: the ARX part of the
/// regressor (length [`n_regressors`](Estimator::n_regressors)) and `y`; the
/// estimator owns the residual history and the filtered regressors `ψ`.
/// With `nc = 0`, `ψ = φ` and it is [`Rls`] on the same data.
///
/// # Examples
///
/// ```
/// use selftune_core::{ArxOrders, Estimator, EstimatorFlags};
/// use selftune_rls::Rml;
///
/// let orders = ArxOrders::armax(1, 1, 1, 1)?;
/// let mut est = Rml::builder(orders).forgetting_factor(0.999).build()?;
/// assert_eq!((est.n_regressors(), est.n_parameters()), (2, 3));
/// est.update(&[0.0, 1.0], 1.0)?;
/// assert!(est.noise_polynomial_is_stable());
/// assert!(!est.diagnostics().flags.contains(EstimatorFlags::PROJECTED));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Rml<T: Scalar = f64> {
    inner: Rls<T>,
    hist: ResidualHistory<T>,
    /// `ψ_{t−1} … ψ_{t−nc}`, `nc` rows of `n` in a ring: `ψ_{t−1−k}` is row
    /// `(head + k) mod nc`.
    psi_hist: Vec<T>,
    head: usize,
    /// Scratch: `ψ_t`.
    psi: Vec<T>,
    /// Scratch: `ĉ` of `θ̂_{t−1}`, for the step norm of a projected step.
    c_prev: Vec<T>,
    radius: T,
    projections: u64,
}

/// Builds an [`Rml`]; see [`Rml::builder`].
///
/// Every option of [`RlsBuilder`] with its defaults (the
/// [table of defaults](crate::defaults)), plus the projection's radius.
#[derive(Debug, Clone)]
#[must_use]
pub struct RmlBuilder<T: Scalar = f64> {
    orders: ArxOrders,
    rls: RlsBuilder<T>,
    radius: T,
}

impl<T: Scalar> Rml<T> {
    /// A builder for the ARMAX orders `orders`.
    pub fn builder(orders: ArxOrders) -> RmlBuilder<T> {
        RmlBuilder {
            orders,
            rls: RlsBuilder::new(orders.n_parameters()),
            radius: from_f64(defaults::RML_STABILITY_RADIUS),
        }
    }

    armax_accessors!(
        "Whether `Ĉ` has every root strictly inside the unit circle (always, \
         after the projection: inside `|z| < ρ`)."
    );

    /// The projection radius `ρ`.
    pub fn stability_radius(&self) -> T {
        self.radius
    }

    /// How many steps projected `Ĉ` since construction or the last reset.
    pub fn projections(&self) -> u64 {
        self.projections
    }

    /// `ψ_t = φ_t − Σ ĉ_k ψ_{t−k}` into the scratch (`nc ≥ 1`), `k`
    /// ascending; whether every entry is finite.
    #[inline]
    fn filter(&mut self) -> bool {
        let c = self.hist.c_of(self.inner.parameters());
        let args = (&mut self.psi[..], &self.hist.phi[..], &self.psi_hist[..]);
        kernel::dispatch!(
            args.0.len(),
            filter_fixed,
            filter_dyn,
            (args.0, args.1, args.2, c, self.head)
        )
    }

    /// Writes `ψ_t` over the oldest row, `ψ_{t−nc}`, which becomes `ψ_{t−1}`'s.
    #[inline]
    fn push_psi(&mut self) {
        let n = self.psi.len();
        let nc = self.hist.orders.nc();
        self.head = if self.head == 0 {
            nc - 1
        } else {
            self.head - 1
        };
        let h = self.head;
        kernel::copy_short(&mut self.psi_hist[h * n..(h + 1) * n], &self.psi);
    }

    /// After a step that moved `θ̂`: projects `Ĉ` if it left `|z| < ρ`, and
    /// then corrects the step's diagnostics (the a-posteriori error and the
    /// step norm with the projected `Ĉ`).
    #[inline]
    fn project(&mut self, y: T) {
        let c_range = self.hist.c_range();
        let radius = self.radius;
        let c = &mut self.inner.parameters_mut()[c_range.clone()];
        // the cheap sufficient test decides most steps without Schur–Cohn
        if armax::c_is_surely_stable(c, radius) || !project_noise_polynomial(c, radius) {
            return;
        }
        self.projections += 1;
        // θ̂_t − θ̂_{t−1}: K ε off Ĉ, the projected minus the previous Ĉ on it
        let eps = self.inner.diagnostics().a_priori_error;
        let mut step2 = T::zero();
        for (i, &k) in self.inner.gain().iter().enumerate() {
            let d = if c_range.contains(&i) {
                self.inner.parameters()[i] - self.c_prev[i - c_range.start]
            } else {
                k * eps
            };
            step2 = step2 + d * d;
        }
        let post = y - kernel::dot(self.inner.parameters(), &self.hist.phi);
        let d = self.inner.diagnostics_mut();
        d.flags |= EstimatorFlags::PROJECTED;
        d.delta_theta_norm = step2.sqrt();
        d.a_posteriori_error = post;
    }
}

/// `psi = phi − Σ_k c_k·(row (head + k) mod nc of hist)`, `k` ascending
/// (rows of `phi.len()`); whether every entry of `psi` is finite.
fn filter_dyn<T: Scalar>(psi: &mut [T], phi: &[T], hist: &[T], c: &[T], head: usize) -> bool {
    let n = psi.len();
    psi.copy_from_slice(phi);
    let mut row = head;
    for &ck in c {
        for (p, &h) in psi.iter_mut().zip(&hist[row * n..(row + 1) * n]) {
            *p = *p - ck * h;
        }
        row = if row + 1 == c.len() { 0 } else { row + 1 };
    }
    psi.iter().all(|v| v.is_finite())
}

/// [`filter_dyn`] over arrays of the compile-time length `N` (the same
/// operations in the same order, so the same `ψ` bit for bit).
#[inline(always)]
fn filter_fixed<T: Scalar, const N: usize>(
    psi: &mut [T],
    phi: &[T],
    hist: &[T],
    c: &[T],
    head: usize,
) -> bool {
    let (Ok(out), Ok(&phi_n)) = (<&mut [T; N]>::try_from(&mut *psi), <&[T; N]>::try_from(phi))
    else {
        return filter_dyn(psi, phi, hist, c, head);
    };
    let mut acc = phi_n;
    let mut row = head;
    for &ck in c {
        let Some(Ok(h)) = hist.get(row * N..(row + 1) * N).map(<&[T; N]>::try_from) else {
            return filter_dyn(psi, phi, hist, c, head);
        };
        for (a, &hi) in acc.iter_mut().zip(h) {
            *a = *a - ck * hi;
        }
        row = if row + 1 == c.len() { 0 } else { row + 1 };
    }
    *out = acc;
    acc.iter().all(|v| v.is_finite())
}

/// Projects `C(q⁻¹) = 1 + c1 q⁻¹ + … + c_nc q⁻ⁿᶜ` into `|z| < radius`:
/// `c_k ← μᵏ c_k` with the largest `μ ∈ [0, 1]` (to `2⁻⁴⁰`, by bisection on
/// the Schur–Cohn test) for which the result passes. Returns whether `c`
/// changed (it does not when `C` already passes).
///
/// This is [`Rml`]'s projection; see the [module docs](crate::rml).
///
/// # Panics
///
/// If `c.len() > ArxOrders::MAX_NC`, or if `radius` is not positive and finite.
///
/// # Examples
///
/// ```
/// use selftune_kernels::schur_cohn::is_schur_stable;
/// use selftune_rls::rml::project_noise_polynomial;
///
/// // C = 1 − 2.5 q⁻¹ + q⁻² = (1 − 2 q⁻¹)(1 − 0.5 q⁻¹): roots 2 and 0.5.
/// let mut c = [-2.5, 1.0];
/// assert!(project_noise_polynomial(&mut c, 0.99));
/// assert!(is_schur_stable(&[1.0, c[0], c[1]], 0.99));
/// // μ ≈ 0.99/2: the roots become ≈ 0.99 and ≈ 0.2475
/// assert!((c[1] - (0.99f64 / 2.0).powi(2)).abs() < 1e-9);
/// let mut stable = [0.5];
/// assert!(!project_noise_polynomial(&mut stable, 0.99));
/// assert_eq!(stable, [0.5]);
/// ```
#[track_caller]
pub fn project_noise_polynomial<T: Scalar>(c: &mut [T], radius: T) -> bool {
    assert!(
        c.len() <= ArxOrders::MAX_NC,
        "the noise polynomial has {} coefficients, at most {} are supported",
        c.len(),
        ArxOrders::MAX_NC
    );
    assert!(
        radius.is_finite() && radius > T::zero(),
        "the stability radius must be positive and finite"
    );
    if armax::c_is_stable(c, radius) {
        return false;
    }
    let scaled = |mu: T, out: &mut [T; ArxOrders::MAX_NC]| {
        let mut m = T::one();
        for (o, &ck) in out.iter_mut().zip(c.iter()) {
            m = m * mu;
            *o = ck * m;
        }
    };
    let mut buf = [T::zero(); ArxOrders::MAX_NC];
    let n = c.len();
    let (mut lo, mut hi) = (T::zero(), T::one());
    let half = from_f64::<T>(0.5);
    for _ in 0..PROJECTION_STEPS {
        let mid = (lo + hi) * half;
        if mid <= lo || mid >= hi {
            break;
        }
        scaled(mid, &mut buf);
        if armax::c_is_stable(&buf[..n], radius) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    // lo passes (μ = 0 gives C = 1, which always does).
    scaled(lo, &mut buf);
    c.copy_from_slice(&buf[..n]);
    true
}

impl<T: Scalar> RmlBuilder<T> {
    forward_rls_options!();

    /// The projection radius `ρ ∈ (0, 1]`: after every update `Ĉ`'s roots are
    /// kept inside `|z| < ρ` (default [`defaults::RML_STABILITY_RADIUS`]).
    pub fn stability_radius(mut self, radius: T) -> Self {
        self.radius = radius;
        self
    }

    /// Validates the configuration and builds the estimator.
    ///
    /// # Errors
    ///
    /// Those of [`RlsBuilder::build`] for the `n_parameters()` entries of
    /// the ARMAX `θ`; [`BuildError::InvalidOption`] naming
    /// `stability_radius` if `ρ ∉ (0, 1]`, or `initial_parameters` if the
    /// initial `Ĉ` is not inside `|z| < ρ` (the filter `1/Ĉ` would be
    /// unstable from the first step).
    pub fn build(self) -> Result<Rml<T>, BuildError> {
        let r = self.radius;
        if !r.is_finite() {
            return Err(BuildError::NonFinite {
                field: "stability_radius",
            });
        }
        if !(r > T::zero() && r <= T::one()) {
            return Err(BuildError::InvalidOption {
                field: "stability_radius",
                reason: "must lie in (0, 1]",
            });
        }
        let inner = self.rls.build()?;
        let hist = ResidualHistory::new(self.orders);
        if !armax::c_is_stable(hist.c_of(inner.parameters()), r) {
            return Err(BuildError::InvalidOption {
                field: "initial_parameters",
                reason: "the initial noise polynomial C must have every root inside the stability radius",
            });
        }
        let n = self.orders.n_parameters();
        let nc = self.orders.nc();
        Ok(Rml {
            inner,
            hist,
            psi_hist: vec![T::zero(); nc * n],
            head: 0,
            psi: vec![T::zero(); n],
            c_prev: vec![T::zero(); nc],
            radius: r,
            projections: 0,
        })
    }
}

impl<T: Scalar> Estimator<T> for Rml<T> {
    type Error = RlsError;

    /// One RML step on the ARX part `phi` of the regressor; returns the
    /// a-priori error. See the [module docs](crate::rml).
    ///
    /// # Errors
    ///
    /// [`RlsError::DimensionMismatch`] if `phi.len() != n_regressors()`,
    /// [`RlsError::NonFiniteSample`], or [`RlsError::NumericalFailure`] as
    /// for [`Rls`] (also if the filtered regressor is not finite); in every
    /// case the state (residual and filter histories included) is unchanged.
    fn update(&mut self, phi: &[T], y: T) -> Result<T, RlsError> {
        self.hist.load(phi, y)?;
        let eps = y - kernel::dot(self.inner.parameters(), &self.hist.phi);
        if self.hist.orders.nc() == 0 {
            // ψ = φ: plain RLS, bit for bit.
            let phi = &self.hist.phi;
            self.inner.step_checked(phi, eps, phi, y)?;
            return Ok(eps);
        }
        if !self.filter() {
            return Err(RlsError::NumericalFailure {
                reason: "the regressor filtered by 1/C is not finite",
            });
        }
        kernel::copy_short(&mut self.c_prev, self.hist.c_of(self.inner.parameters()));
        // the gain from ψ, the a-priori error (and the a-posteriori one) of φ
        if self.inner.step_checked(&self.psi, eps, &self.hist.phi, y)? {
            self.project(y);
        }
        let post = self.inner.diagnostics().a_posteriori_error;
        self.push_psi();
        self.hist.push(post);
        Ok(eps)
    }

    fn reset(&mut self) {
        self.inner.reset();
        self.hist.clear();
        self.psi_hist.fill(T::zero());
        self.head = 0;
        self.projections = 0;
    }

    armax_estimator_methods!();
}

armax_covariance_and_freeze!(
    Rml,
    "A frozen RML still shifts its residual and filter histories."
);

/// The inner [`Rls`]'s `λ`, changeable between updates; [`reset`](Estimator::reset) keeps it.
impl<T: Scalar> selftune_core::Forgetting<T> for Rml<T> {
    fn forgetting_factor(&self) -> T {
        selftune_core::Forgetting::forgetting_factor(&self.inner)
    }

    /// # Errors
    ///
    /// [`RlsError::InvalidForgettingFactor`] outside `(0, 1]`.
    fn set_forgetting_factor(&mut self, lambda: T) -> Result<(), RlsError> {
        self.inner.set_forgetting_factor(lambda)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fixed-length filter gives the run-time-length one's `ψ` bit for
    /// bit, for every dispatched length and beyond (17 and 20 run the
    /// dynamic path), from every ring position; a non-finite `ψ` is reported.
    /// The dispatching filter of `Rml::filter`, on plain slices.
    fn filter<T: Scalar>(psi: &mut [T], phi: &[T], hist: &[T], c: &[T], head: usize) -> bool {
        kernel::dispatch!(
            psi.len(),
            filter_fixed,
            filter_dyn,
            (psi, phi, hist, c, head)
        )
    }

    #[test]
    fn fixed_filter_equals_the_dynamic_one_bit_for_bit() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut value = || rng.random_range(-1.0..1.0);
        for n in [1, 2, 5, 6, 9, 16, 17, 20] {
            for nc in 1..=4 {
                let phi: Vec<f64> = (0..n).map(|_| value()).collect();
                let hist: Vec<f64> = (0..n * nc).map(|_| value()).collect();
                let c: Vec<f64> = (0..nc).map(|_| 0.5 * value()).collect();
                for head in 0..nc {
                    let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
                    let ok = filter(&mut a, &phi, &hist, &c, head);
                    assert!(ok && filter_dyn(&mut b, &phi, &hist, &c, head));
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&a), bits(&b), "n = {n}, nc = {nc}, head = {head}");
                    // the textbook sum, row of ψ_{t−1−k} at (head + k) mod nc
                    for i in 0..n {
                        let want =
                            (0..nc).fold(phi[i], |p, k| p - c[k] * hist[((head + k) % nc) * n + i]);
                        assert_eq!(a[i].to_bits(), want.to_bits());
                    }
                }
                let mut bad = hist.clone();
                bad[0] = f64::INFINITY;
                let mut a = vec![0.0; n];
                assert!(!filter(&mut a, &phi, &bad, &c, 0));
            }
        }
    }
}
