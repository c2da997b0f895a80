//! What the output-error and Box–Jenkins estimators ([`Oe`](crate::Oe),
//! [`Bj`](crate::Bj)) and the batch prediction-error fit ([`pem`](crate::pem))
//! share: the layout of `θ`, the regressor formed from the estimator's own
//! signals, and the gradient filter.
//!
//! For `m` inputs, `θ = [B_1 … B_m, c1 … c_nc, d1 … d_nd, F_1 … F_m]`
//! (MATLAB's polynomial order `B, C, D, F`), with `B_i = b0 … b_{nb_i−1}` and
//! `F_i = f1 … f_{nf_i}`. The regressor is
//!
//! ```text
//! φ_t = [u_i(t−nk_i) … u_i(t−nk_i−nb_i+1) (each i), ε̄_{t−1} … ε̄_{t−nc},
//!        −v_{t−1} … −v_{t−nd}, −w_i(t−1) … −w_i(t−nf_i) (each i)]
//! ```
//!
//! with `w_i = (B̂_i/F̂_i) u_i` the simulated output of input `i`,
//! `v = y − Σ w_i` the noise estimate and `ε̄ = y − φᵀθ̂` the residual, all
//! a-posteriori (with the `θ̂` of the step that produced them). The gradient
//! of the prediction error `ψ = −∂ε/∂θ` is `φ` filtered: the entries of input
//! `i` by `D̂/(Ĉ F̂_i)`, the noise entries by `1/Ĉ`.

use alloc::vec;
use alloc::vec::Vec;
use selftune_core::Scalar;

use selftune_core::{Estimator, EstimatorFlags};

use crate::armax;
use crate::io_orders::BjOrders;
use crate::kernel;
use crate::rls_builder::RlsBuilder;
use crate::rml::project_noise_polynomial;
use crate::{BuildError, Rls, RlsError};

/// `owner` of a noise entry (`c…`, `d…`).
const NOISE: usize = usize::MAX;

/// The positions of every block of `θ` for given orders.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    pub(crate) orders: BjOrders,
    /// Per input: where `B_i` starts in `θ`.
    pub(crate) b_off: Vec<usize>,
    /// Per input: where `F_i` starts in `θ`.
    pub(crate) f_off: Vec<usize>,
    /// Per input: where its past inputs start in `u_past` (length `nk + nb − 1`).
    u_off: Vec<usize>,
    u_len: Vec<usize>,
    /// Per input: where its past simulated outputs start in `w_past` (length `nf`).
    w_off: Vec<usize>,
    pub(crate) c_off: usize,
    pub(crate) d_off: usize,
    pub(crate) n: usize,
    /// Per `θ` entry: the input it belongs to, or [`NOISE`].
    owner: Vec<usize>,
    /// Depth of the `1/F̂` filter history: `max(nf_i, nd)`.
    lz: usize,
}

impl Layout {
    pub(crate) fn new(orders: &BjOrders) -> Self {
        let plant = orders.plant();
        let m = plant.n_inputs();
        let (mut b_off, mut f_off, mut u_off, mut u_len, mut w_off) = (
            Vec::with_capacity(m),
            Vec::with_capacity(m),
            Vec::with_capacity(m),
            Vec::with_capacity(m),
            Vec::with_capacity(m),
        );
        let nb_total: usize = (0..m).map(|i| plant.nb(i)).sum();
        let c_off = nb_total;
        let d_off = c_off + orders.nc();
        let mut f_at = d_off + orders.nd();
        let (mut b_at, mut u_at, mut w_at) = (0, 0, 0);
        let mut owner = Vec::new();
        let mut lz = orders.nd();
        for i in 0..m {
            let (nb, nf, nk) = (plant.nb(i), plant.nf(i), plant.nk(i));
            b_off.push(b_at);
            b_at += nb;
            owner.extend(core::iter::repeat_n(i, nb));
            let ul = if nb == 0 { 0 } else { nk + nb - 1 };
            u_off.push(u_at);
            u_len.push(ul);
            u_at += ul;
            w_off.push(w_at);
            w_at += nf;
            lz = lz.max(nf);
        }
        owner.extend(core::iter::repeat_n(NOISE, orders.nc() + orders.nd()));
        for i in 0..m {
            f_off.push(f_at);
            f_at += plant.nf(i);
            owner.extend(core::iter::repeat_n(i, plant.nf(i)));
        }
        Self {
            orders: orders.clone(),
            b_off,
            f_off,
            u_off,
            u_len,
            w_off,
            c_off,
            d_off,
            n: f_at,
            owner,
            lz,
        }
    }

    fn n_inputs(&self) -> usize {
        self.b_off.len()
    }

    fn u_total(&self) -> usize {
        self.u_len.iter().sum()
    }

    fn w_total(&self) -> usize {
        (0..self.n_inputs())
            .map(|i| self.orders.plant().nf(i))
            .sum()
    }

    /// `F̂_i` of `θ` (without its leading 1).
    #[inline]
    pub(crate) fn f_of<'a, T>(&self, theta: &'a [T], i: usize) -> &'a [T] {
        let o = self.f_off[i];
        &theta[o..o + self.orders.plant().nf(i)]
    }

    /// `Ĉ` of `θ` (without its leading 1).
    #[inline]
    pub(crate) fn c_of<'a, T>(&self, theta: &'a [T]) -> &'a [T] {
        &theta[self.c_off..self.d_off]
    }

    /// `D̂` of `θ` (without its leading 1).
    #[inline]
    fn d_of<'a, T>(&self, theta: &'a [T]) -> &'a [T] {
        &theta[self.d_off..self.d_off + self.orders.nd()]
    }
}

/// The signals an output-error or Box–Jenkins predictor keeps, and its
/// scratch (`φ_t`, `ψ_t`).
#[derive(Debug, Clone)]
pub(crate) struct IoState<T> {
    pub(crate) layout: Layout,
    /// Per input, newest first: `u_i(t−1) … u_i(t−nk_i−nb_i+1)`.
    u_past: Vec<T>,
    /// Per input, newest first: `w_i(t−1) … w_i(t−nf_i)`.
    w_past: Vec<T>,
    /// `ε̄_{t−1} … ε̄_{t−nc}`.
    e_past: Vec<T>,
    /// `v_{t−1} … v_{t−nd}`.
    v_past: Vec<T>,
    /// `z_{t−1} … z_{t−lz}` (rows of `n`): `φ` through `1/F̂_i` (plant
    /// entries), `φ` itself (noise entries).
    z_hist: Vec<T>,
    /// `ψ_{t−1} … ψ_{t−nc}` (rows of `n`).
    psi_hist: Vec<T>,
    /// Scratch: `φ_t`, `z_t`, `ψ_t`.
    pub(crate) phi: Vec<T>,
    z: Vec<T>,
    pub(crate) psi: Vec<T>,
}

impl<T: Scalar> IoState<T> {
    pub(crate) fn new(orders: &BjOrders) -> Self {
        let layout = Layout::new(orders);
        let n = layout.n;
        Self {
            u_past: vec![T::zero(); layout.u_total()],
            w_past: vec![T::zero(); layout.w_total()],
            e_past: vec![T::zero(); orders.nc()],
            v_past: vec![T::zero(); orders.nd()],
            z_hist: vec![T::zero(); layout.lz * n],
            psi_hist: vec![T::zero(); orders.nc() * n],
            phi: vec![T::zero(); n],
            z: vec![T::zero(); n],
            psi: vec![T::zero(); n],
            layout,
        }
    }

    /// The `k`-th regressor entry of input `i`'s `B` block at time `t`,
    /// `u_i(t − nk_i − k)`, with `u` the current sample.
    #[inline]
    fn u_lag(&self, u: &[T], i: usize, k: usize) -> T {
        let j = self.layout.orders.plant().nk(i) + k;
        if j == 0 {
            u[i]
        } else {
            self.u_past[self.layout.u_off[i] + j - 1]
        }
    }

    /// Writes `φ_t` (from the current inputs `u`, one per input, and the
    /// histories) into the scratch.
    #[inline]
    pub(crate) fn load(&mut self, u: &[T]) {
        let l = &self.layout;
        let plant = l.orders.plant();
        for i in 0..l.n_inputs() {
            for k in 0..plant.nb(i) {
                self.phi[l.b_off[i] + k] = self.u_lag(u, i, k);
            }
            let w = &self.w_past[l.w_off[i]..l.w_off[i] + plant.nf(i)];
            for (p, &wk) in self.phi[l.f_off[i]..].iter_mut().zip(w) {
                *p = -wk;
            }
        }
        kernel::copy_short(&mut self.phi[l.c_off..l.d_off], &self.e_past);
        for (p, &vk) in self.phi[l.d_off..].iter_mut().zip(&self.v_past) {
            *p = -vk;
        }
    }

    /// `φ_tᵀθ` for the current inputs `u`, without touching the scratch.
    pub(crate) fn predict(&self, u: &[T], theta: &[T]) -> T {
        let l = &self.layout;
        let plant = l.orders.plant();
        let mut acc = T::zero();
        for i in 0..l.n_inputs().min(u.len()) {
            for k in 0..plant.nb(i) {
                acc = acc + theta[l.b_off[i] + k] * self.u_lag(u, i, k);
            }
            let w = &self.w_past[l.w_off[i]..l.w_off[i] + plant.nf(i)];
            acc = acc - kernel::dot(l.f_of(theta, i), w);
        }
        acc = acc + kernel::dot(l.c_of(theta), &self.e_past);
        acc - kernel::dot(l.d_of(theta), &self.v_past)
    }

    /// `ψ_t` from `φ_t` (in the scratch) with the polynomials of `theta`:
    /// `z = φ/F̂_i` (plant entries), `ψ = (z + Σ d̂_k z_{t−k}) − Σ ĉ_k ψ_{t−k}`
    /// (plant) or `ψ = φ − Σ ĉ_k ψ_{t−k}` (noise). Whether `ψ` is finite.
    #[inline]
    pub(crate) fn filter(&mut self, theta: &[T]) -> bool {
        let l = &self.layout;
        let n = l.n;
        let c = l.c_of(theta);
        let d = l.d_of(theta);
        for j in 0..n {
            let owner = l.owner[j];
            let mut z = self.phi[j];
            let mut psi;
            if owner == NOISE {
                psi = z;
            } else {
                for (k, &fk) in l.f_of(theta, owner).iter().enumerate() {
                    z = z - fk * self.z_hist[k * n + j];
                }
                psi = z;
                for (k, &dk) in d.iter().enumerate() {
                    psi = psi + dk * self.z_hist[k * n + j];
                }
            }
            for (k, &ck) in c.iter().enumerate() {
                psi = psi - ck * self.psi_hist[k * n + j];
            }
            self.z[j] = z;
            self.psi[j] = psi;
        }
        self.psi.iter().all(|v| v.is_finite())
    }

    /// After a step: the a-posteriori signals with `theta` (`θ̂_t`), shifted
    /// into the histories with `u_t`, and (`filtered`) `z_t`, `ψ_t`. Returns
    /// the a-posteriori residual `ε̄_t = y − φ_tᵀθ̂_t`.
    #[inline]
    pub(crate) fn commit(&mut self, u: &[T], theta: &[T], y: T, filtered: bool) -> T {
        let l = &self.layout;
        let plant = l.orders.plant();
        let n = l.n;
        let mut w_sum = T::zero();
        for (i, &ui) in u.iter().enumerate().take(l.n_inputs()) {
            let (bo, nb) = (l.b_off[i], plant.nb(i));
            let (fo, nf) = (l.f_off[i], plant.nf(i));
            let w = kernel::dot(&theta[bo..bo + nb], &self.phi[bo..bo + nb])
                + kernel::dot(&theta[fo..fo + nf], &self.phi[fo..fo + nf]);
            w_sum = w_sum + w;
            let wo = l.w_off[i];
            kernel::shift_in(&mut self.w_past[wo..wo + nf], w);
            let uo = l.u_off[i];
            kernel::shift_in(&mut self.u_past[uo..uo + l.u_len[i]], ui);
        }
        let post = y - kernel::dot(theta, &self.phi);
        kernel::shift_in(&mut self.e_past, post);
        kernel::shift_in(&mut self.v_past, y - w_sum);
        if filtered {
            shift_row(&mut self.z_hist, &self.z, n);
            shift_row(&mut self.psi_hist, &self.psi, n);
        }
        post
    }

    pub(crate) fn clear(&mut self) {
        for v in [
            &mut self.u_past,
            &mut self.w_past,
            &mut self.e_past,
            &mut self.v_past,
            &mut self.z_hist,
            &mut self.psi_hist,
        ] {
            v.fill(T::zero());
        }
    }
}

/// Shifts the rows (of `n`) of `hist` one place towards the past and writes
/// `row` first; nothing for an empty history.
#[inline]
fn shift_row<T: Scalar>(hist: &mut [T], row: &[T], n: usize) {
    if hist.len() >= n && n > 0 {
        let last = hist.len() - n;
        hist.copy_within(..last, n);
        hist[..n].copy_from_slice(row);
    }
}

/// How the recursive estimators form the gain's regressor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum RecursionForm {
    /// The recursive prediction-error method (MATLAB's `recursiveOE`,
    /// `recursiveBJ`): the gain from the gradient `ψ = φ` filtered by
    /// `D̂/(Ĉ F̂_i)` (plant entries) and `1/Ĉ` (noise entries), with `F̂_i`
    /// and `Ĉ` projected stable. Converges without a positive-real condition.
    #[default]
    PredictionError,
    /// The pseudo-linear regression (`ψ = φ`, no filter): cheaper, but output
    /// error converges only if `1/F − ½` is strictly positive real (for BJ,
    /// the analogous condition on `D/(C F)`).
    PseudoLinear,
}

/// The recursive engine of [`Oe`](crate::Oe) and [`Bj`](crate::Bj): the
/// signals and an inner [`Rls`] that steps on `ψ` with the a-priori error.
#[derive(Debug, Clone)]
pub(crate) struct Recursive<T: Scalar> {
    pub(crate) inner: Rls<T>,
    pub(crate) state: IoState<T>,
    form: RecursionForm,
    radius: T,
    projections: u64,
    /// `ŷ_t` of the last accepted sample.
    last_prediction: T,
}

impl<T: Scalar> Recursive<T> {
    /// Builds the engine; checks the radius and that the initial `F̂_i` and
    /// `Ĉ` lie inside it.
    pub(crate) fn build(
        orders: &BjOrders,
        rls: RlsBuilder<T>,
        radius: T,
        form: RecursionForm,
    ) -> Result<Self, BuildError> {
        if !radius.is_finite() {
            return Err(BuildError::NonFinite {
                field: "stability_radius",
            });
        }
        if !(radius > T::zero() && radius <= T::one()) {
            return Err(BuildError::InvalidOption {
                field: "stability_radius",
                reason: "must lie in (0, 1]",
            });
        }
        let inner = rls.build()?;
        let state = IoState::new(orders);
        let l = &state.layout;
        let theta = inner.parameters();
        let stable = (0..orders.plant().n_inputs())
            .all(|i| armax::c_is_stable(l.f_of(theta, i), radius))
            && armax::c_is_stable(l.c_of(theta), radius);
        if !stable {
            return Err(BuildError::InvalidOption {
                field: "initial_parameters",
                reason: "the initial F (and C) must have every root inside the stability radius",
            });
        }
        Ok(Self {
            inner,
            state,
            form,
            radius,
            projections: 0,
            last_prediction: T::zero(),
        })
    }

    pub(crate) fn n_inputs(&self) -> usize {
        self.state.layout.orders.plant().n_inputs()
    }

    pub(crate) fn form(&self) -> RecursionForm {
        self.form
    }

    pub(crate) fn radius(&self) -> T {
        self.radius
    }

    pub(crate) fn projections(&self) -> u64 {
        self.projections
    }

    pub(crate) fn last_prediction(&self) -> T {
        self.last_prediction
    }

    /// One step; see the module docs of [`oe`](crate::oe). With `adapt =
    /// false` (a paused, weight-0 sample) the signals advance as in a frozen
    /// step and `θ̂`, `P` stay.
    #[inline]
    pub(crate) fn update(&mut self, u: &[T], y: T, adapt: bool) -> Result<T, RlsError> {
        let m = self.n_inputs();
        if u.len() != m {
            return Err(RlsError::DimensionMismatch {
                expected: m,
                found: u.len(),
            });
        }
        if !y.is_finite() || u.iter().any(|v| !v.is_finite()) {
            return Err(RlsError::NonFiniteSample);
        }
        self.state.load(u);
        let eps = y - kernel::dot(self.inner.parameters(), &self.state.phi);
        if !eps.is_finite() {
            return Err(RlsError::NumericalFailure {
                reason: "the prediction is not finite",
            });
        }
        let filtered = self.form == RecursionForm::PredictionError;
        if filtered && !self.state.filter(self.inner.parameters()) {
            return Err(RlsError::NumericalFailure {
                reason: "the regressor filtered by D/(C F) is not finite",
            });
        }
        let moved = if !adapt {
            let d = self.inner.diagnostics_mut();
            d.a_priori_error = eps;
            d.a_posteriori_error = eps;
            d.delta_theta_norm = T::zero();
            d.excitation = None;
            d.flags = EstimatorFlags::NONE;
            false
        } else if filtered {
            let (psi, phi) = (&self.state.psi, &self.state.phi);
            self.inner.step_checked(psi, eps, phi, y)?
        } else {
            let phi = &self.state.phi;
            self.inner.step_checked(phi, eps, phi, y)?
        };
        if moved {
            self.project(y);
        }
        self.state.commit(u, self.inner.parameters(), y, filtered);
        self.last_prediction = y - eps;
        Ok(eps)
    }

    /// Projects every `F̂_i` and `Ĉ` back inside `|z| < ρ` (radial contraction,
    /// [`project_noise_polynomial`]); corrects the diagnostics if it did.
    #[inline]
    fn project(&mut self, y: T) {
        let l = &self.state.layout;
        let plant = l.orders.plant();
        let radius = self.radius;
        let theta = self.inner.parameters_mut();
        let mut any = false;
        for i in 0..plant.n_inputs() {
            let o = l.f_off[i];
            let f = &mut theta[o..o + plant.nf(i)];
            if !armax::c_is_surely_stable(f, radius) {
                any |= project_noise_polynomial(f, radius);
            }
        }
        let c = &mut theta[l.c_off..l.d_off];
        if !armax::c_is_surely_stable(c, radius) {
            any |= project_noise_polynomial(c, radius);
        }
        if any {
            self.projections += 1;
            let post = y - kernel::dot(self.inner.parameters(), &self.state.phi);
            let d = self.inner.diagnostics_mut();
            d.flags |= EstimatorFlags::PROJECTED;
            d.a_posteriori_error = post;
        }
    }

    /// `ŷ_t` for the inputs `u` (no update).
    pub(crate) fn predict(&self, u: &[T]) -> T {
        self.state.predict(u, self.inner.parameters())
    }

    pub(crate) fn reset(&mut self) {
        self.inner.reset();
        self.state.clear();
        self.projections = 0;
        self.last_prediction = T::zero();
    }
}

/// The trait implementations of an input-output estimator `$name` (a struct
/// with `engine: Recursive<T>`), by delegation.
macro_rules! io_estimator_impls {
    ($name:ident) => {
        impl<T: Scalar> selftune_core::Estimator<T> for $name<T> {
            type Error = crate::RlsError;

            /// One step on the current inputs `phi = u_t` (one entry per input,
            /// [`n_regressors`](selftune_core::Estimator::n_regressors) of them)
            /// and the output `y_t`; returns the a-priori prediction error
            /// `ε_t = y_t − ŷ_t`. See the [module docs](self).
            ///
            /// # Errors
            ///
            /// [`RlsError::DimensionMismatch`](crate::RlsError::DimensionMismatch)
            /// if `u.len()` is not the number of inputs,
            /// [`RlsError::NonFiniteSample`](crate::RlsError::NonFiniteSample) for a
            /// NaN or infinite `u` or `y`,
            /// [`RlsError::NumericalFailure`](crate::RlsError::NumericalFailure) if the
            /// prediction or the filtered regressor is not finite or the covariance
            /// step fails; in every case the state (histories included) is unchanged.
            fn update(&mut self, phi: &[T], y: T) -> Result<T, crate::RlsError> {
                self.engine.update(phi, y, true)
            }

            /// [`Weighting::Pause`](selftune_core::Weighting::Pause): `w = 1` is
            /// `update`; any `w < 1` (NaN included) is a paused step — the
            /// simulated outputs and every history still advance with `u_t`,
            /// `y_t` (as in a frozen step), `θ̂` and `P` stay. Skipping the
            /// sample altogether would put the simulation out of step with
            /// time.
            ///
            /// # Errors
            ///
            /// As `update`.
            fn update_weighted(
                &mut self,
                phi: &[T],
                y: T,
                weight: T,
            ) -> Result<T, crate::RlsError> {
                self.engine.update(phi, y, weight >= T::one())
            }

            fn parameters(&self) -> &[T] {
                selftune_core::Estimator::parameters(&self.engine.inner)
            }

            fn reset(&mut self) {
                self.engine.reset();
            }

            /// The number of inputs: `update` takes `u_t`, not a regressor.
            fn n_regressors(&self) -> usize {
                self.engine.n_inputs()
            }

            /// The one-step prediction `ŷ_t` given the current inputs `u_t` (`phi`)
            /// and the estimator's histories. A `phi` shorter than the number of
            /// inputs leaves the missing inputs' terms out.
            fn predict(&self, phi: &[T]) -> T {
                self.engine.predict(phi)
            }

            fn residual(&self, phi: &[T], y: T) -> T {
                y - self.predict(phi)
            }

            fn diagnostics(&self) -> selftune_core::Diagnostics<T> {
                selftune_core::Estimator::diagnostics(&self.engine.inner)
            }
        }

        impl<T: Scalar> selftune_core::InputOutputEstimator<T> for $name<T> {
            fn n_inputs(&self) -> usize {
                self.engine.n_inputs()
            }
        }

        impl<T: Scalar> selftune_core::Covariance<T> for $name<T> {
            /// # Panics
            ///
            /// If `out.len() != n_parameters()²`.
            fn covariance(&self, out: &mut [T]) {
                selftune_core::Covariance::covariance(&self.engine.inner, out);
            }
        }

        impl<T: Scalar> selftune_core::Freeze<T> for $name<T> {
            /// A frozen estimator still simulates its outputs and shifts its
            /// histories, with `θ̂` fixed.
            fn set_adaptation(&mut self, enabled: bool) {
                selftune_core::Freeze::set_adaptation(&mut self.engine.inner, enabled);
            }

            fn adaptation_enabled(&self) -> bool {
                selftune_core::Freeze::adaptation_enabled(&self.engine.inner)
            }
        }

        /// The inner RLS's `λ`, changeable between updates; `reset` keeps it.
        impl<T: Scalar> selftune_core::Forgetting<T> for $name<T> {
            fn forgetting_factor(&self) -> T {
                selftune_core::Forgetting::forgetting_factor(&self.engine.inner)
            }

            /// # Errors
            ///
            /// [`RlsError::InvalidForgettingFactor`](crate::RlsError::InvalidForgettingFactor)
            /// outside `(0, 1]`.
            fn set_forgetting_factor(&mut self, lambda: T) -> Result<(), crate::RlsError> {
                selftune_core::Forgetting::set_forgetting_factor(&mut self.engine.inner, lambda)
            }
        }
    };
}
pub(crate) use io_estimator_impls;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::oe::OeOrders;

    #[test]
    fn the_layout_follows_matlab_order() {
        let plant = OeOrders::new(&[2, 1], &[1, 2], &[1, 0]).unwrap();
        let o = BjOrders::new(plant, 1, 2).unwrap();
        let l = Layout::new(&o);
        assert_eq!(l.b_off, [0, 2]);
        assert_eq!((l.c_off, l.d_off), (3, 4));
        assert_eq!(l.f_off, [6, 7]);
        assert_eq!(l.n, 9);
        assert_eq!(l.owner[..3], [0, 0, 1]);
        assert_eq!(l.owner[6..], [0, 1, 1]);
        assert_eq!(l.lz, 2);
    }

    /// `φ` carries `u_i(t − nk_i − k)`: nk = 0 takes the current sample.
    #[test]
    fn the_regressor_takes_the_delays() {
        let plant = OeOrders::new(&[2, 1], &[0, 0], &[1, 0]).unwrap();
        let mut s = IoState::<f64>::new(&BjOrders::new(plant, 0, 0).unwrap());
        let theta = [0.0; 3];
        for t in 0..3 {
            let u = [t as f64, 10.0 + t as f64];
            s.load(&u);
            s.commit(&u, &theta, 0.0, false);
        }
        s.load(&[3.0, 13.0]);
        assert_eq!(s.phi, [2.0, 1.0, 13.0]);
    }
}
