//! The automatic form: the covariance form while the window is well
//! conditioned, the factor form while it is not.
//!
//! The covariance form's error is about `κ₂(Φ)²·ε`, the factor form's about
//! `κ₂(Φ)·ε`, at about a third of the cost. While `ĉ = tr(M)·tr(M⁻¹) ≤ S`
//! (the [form switch](super::WindowRlsBuilder::form_switch)) `κ₂(M) = κ₂(Φ)²
//! ≤ S`, so the covariance form's error is within `√S·κ₂(Φ)·ε` (times its
//! constant): the estimator keeps the covariance form's speed where that
//! costs no accuracy worth having, and hands over to the factor form (a
//! re-factorization of `R` from the stored window, `O(L n²)`) as soon as a
//! fit's `ĉ` exceeds `S`. It hands back after at least `L` samples on the
//! factor form (the factor form's inverse iteration has converged by then)
//! when the factor form's estimate is at or below `S/2` and the exact
//! `tr(M)·tr(M⁻¹)` of a fresh covariance re-factorization is at or below
//! `S/4` (hysteresis: no switching back and forth on a window near `S`).
//! A window held on the factor form (`ĉ` above the hold threshold) is handed
//! to the covariance form's held state after `L` samples if a re-factorization
//! confirms the hold: there the kept `M` is tested exactly each sample.

use super::covariance::CovarianceForm;
use super::factor::FactorForm;
use super::triangular::distance2;
use super::{Ring, Slide, WindowConfig};
use crate::kernel::copy_short;
use alloc::vec;
use alloc::vec::Vec;
use selftune_core::Scalar;

/// The state of the automatic form: both forms, and which one is in use.
#[derive(Debug, Clone)]
pub(super) struct AutoForm<T> {
    pub(super) cov: CovarianceForm<T>,
    pub(super) factor: FactorForm<T>,
    /// Whether the factor form is in use.
    pub(super) on_factor: bool,
    /// Samples on the factor form since the hand-over (or since the last
    /// refused hand-back).
    dwell: usize,
    /// Hand-overs in either direction since construction or the last reset.
    pub(super) switches: u64,
    /// Scratch: `θ̂` before the step.
    before: Vec<T>,
}

impl<T: Scalar> AutoForm<T> {
    pub(super) fn new(n: usize) -> Self {
        Self {
            cov: CovarianceForm::new(n),
            factor: FactorForm::new(n),
            on_factor: false,
            dwell: 0,
            switches: 0,
            before: vec![T::zero(); n],
        }
    }

    /// Restores the prior (an empty window) on the covariance form.
    pub(super) fn reset(&mut self, config: &WindowConfig<T>, ring: &Ring<T>) -> T {
        self.factor.reset(config);
        self.on_factor = false;
        self.dwell = 0;
        self.switches = 0;
        self.cov.reset(config, ring)
    }

    /// One step on the form in use, then the hand-over test.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn step(
        &mut self,
        config: &WindowConfig<T>,
        ring: &mut Ring<T>,
        theta: &mut [T],
        phi: &[T],
        y: T,
        eps: T,
        held: bool,
        fitted: bool,
    ) -> Slide<T> {
        if !self.on_factor {
            return self.covariance_step(config, ring, theta, phi, y, eps);
        }
        let s = self.factor.step(config, ring, theta, phi, y, held, fitted);
        self.factor_handover(config, ring, s)
    }

    /// One step on the covariance form; on a window too ill-conditioned for
    /// it (`κ̂ > form_switch`), the fit again by the factor, which the
    /// estimator then stays on.
    fn covariance_step(
        &mut self,
        config: &WindowConfig<T>,
        ring: &mut Ring<T>,
        theta: &mut [T],
        phi: &[T],
        y: T,
        eps: T,
    ) -> Slide<T> {
        copy_short(&mut self.before, theta);
        let s = self.cov.step(config, ring, theta, phi, y, eps);
        if !(s.fit && s.condition > config.form_switch) {
            return s;
        }
        // the normal equations of a window with κ₂(M) up to ĉ > S: fit
        // it again by the factor, and stay on the factor form
        if !self.factor.refit(config, ring, theta) {
            // the factor of a window the covariance form fitted is
            // singular only at rounding level: keep that fit
            return s;
        }
        ring.since_refactor = 0;
        ring.refactorizations += 1;
        self.on_factor = true;
        self.dwell = 0;
        self.switches += 1;
        Slide {
            condition: s.condition,
            refactored: true,
            fit: true,
            step2: distance2(theta, &self.before),
        }
    }

    /// After a step on the factor form: the hand-over back to the
    /// covariance form when the window confirms a hold, or a well-conditioned
    /// window (`κ̂ ≤ form_switch/4` on the refactorized normal equations).
    fn factor_handover(
        &mut self,
        config: &WindowConfig<T>,
        ring: &mut Ring<T>,
        s: Slide<T>,
    ) -> Slide<T> {
        self.dwell += 1;
        if !s.fit {
            if self.dwell < ring.window_length {
                return s;
            }
            // held on the factor form: the covariance form's held state (the
            // kept M, tested exactly by its Cholesky factor each sample) is
            // cheaper and does not re-factorize on the factor form's
            // unconverged estimates; hand over if the window confirms the hold
            let c = self.cov.refactor_counted(config, ring);
            self.dwell = 0;
            if self.cov.is_fitted() {
                return Slide {
                    refactored: true,
                    ..s
                };
            }
            self.on_factor = false;
            self.switches += 1;
            return Slide {
                condition: c,
                refactored: true,
                ..s
            };
        }
        let half = config.form_switch / (T::one() + T::one());
        if !(s.fit && self.dwell >= ring.window_length && s.condition <= half) {
            return s;
        }
        // a candidate for the covariance form: confirm on the window
        let c = self.cov.refactor_counted(config, ring);
        if self.cov.is_fitted() && c <= half / (T::one() + T::one()) {
            // θ̂ keeps the factor form's fit; P is fresh
            self.on_factor = false;
            self.switches += 1;
            return Slide {
                condition: c,
                refactored: true,
                ..s
            };
        }
        self.dwell = 0;
        Slide {
            refactored: true,
            ..s
        }
    }
}
