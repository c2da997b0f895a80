//! Stage 3's model supervision: which model the design may use.
//!
//! One mechanism for every check of a new estimate before use:
//!
//! - without a [`ModelCheck`] (the default) only the noise polynomial `Ĉ` of
//!   an ARMAX model is checked, every sample, as before: a `Ĉ` that is not
//!   Schur stable is replaced by the last stable one
//!   ([`NoiseModelCheck`], [`Health::PROJECTED`]);
//! - with a [`ModelCheck`] ([`model_check`](super::SelfTuningRegulatorBuilder::model_check))
//!   the design's copy of `θ̂` is checked only when it moved by more than the
//!   check's [`recheck_threshold`](ModelCheck::recheck_threshold) (2-norm)
//!   since the last check: `b̂₀`'s sign and size, the law's closed-loop
//!   polynomial `B̂ + ρÂ` (when the design has a penalty `ρ`; with `ρ = 0`,
//!   minimum variance, `B̂` alone) inside the check's radius, and `Ĉ` Schur
//!   stable. A model that fails `b̂₀` or the closed loop is not used: the
//!   design gets the **last good model** ([`Health::MODEL_REJECTED`]), or,
//!   before any model passed, the regulator holds its input
//!   ([`Health::FALLBACK`] as well). A `Ĉ` that fails alone is replaced as
//!   without a check. Between checks the last verdict stands: a sample costs
//!   the distance `‖θ̂ − θ̂_checked‖²` (`n` multiply–adds and one comparison),
//!   plus a copy of the last good model while one is in force.
//!
//! - with an [`ExcitationPolicy`] ([`excitation`](super::SelfTuningRegulatorBuilder::excitation))
//!   stage 2 feeds `φ_t` to an [`ExcitationMonitor`] (also while the
//!   estimator is not updated), the health says when the data excite the
//!   model poorly ([`Health::POORLY_EXCITED`]), the update is skipped while
//!   they do with [`OnPoorExcitation::Pause`] ([`Health::ADAPTATION_PAUSED`]),
//!   and a configured dither of `±amplitude` is added to the design's command
//!   meanwhile ([`Health::PROBING`]). Without a policy stage 2 costs one
//!   branch.
//!
//! Both model counts are of samples: [`model_rejections`](Supervision::model_rejections)
//! the samples on which the design did not get the estimate (or got nothing),
//! [`noise_rejections`](Supervision::noise_rejections) the samples whose
//! `Ĉ` was replaced.

use alloc::vec;
use alloc::vec::Vec;
use selftune_core::{ArxOrders, Estimator, Forgetting, Health, Scalar};

use super::noise::NoiseModelCheck;
use super::options::Prbs;
use super::variables::ModelVariables;
use super::{Feed, SelfTuningRegulator, SelfTuningRegulatorBuilder};
use crate::design::Design;
use crate::supervisor::{ExcitationMonitor, ExcitationPolicy, ModelCheck, OnPoorExcitation};
use crate::ControlConfigError;

/// What the design gets this sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Verdict {
    /// The estimate, as it is.
    Estimate,
    /// The estimate with the last stable `Ĉ`.
    NoiseReplaced,
    /// The last good model.
    LastGood,
    /// Nothing: no model has passed yet (the regulator holds its input).
    NoModel,
}

impl Verdict {
    /// The health flags of the verdict.
    #[inline]
    pub(crate) fn health(self) -> Health {
        match self {
            Self::Estimate => Health::NONE,
            Self::NoiseReplaced => Health::PROJECTED,
            Self::LastGood => Health::MODEL_REJECTED,
            Self::NoModel => Health::MODEL_REJECTED | Health::FALLBACK,
        }
    }
}

/// Sets an estimator's forgetting factor; returns the one it replaced (the
/// estimator unchanged if it refused the value).
pub(crate) type ForgettingHook<E, T> = fn(&mut E, T) -> T;

/// The hook of an estimator with [`Forgetting`].
fn swap_forgetting<T: Scalar, E: Forgetting<T>>(estimator: &mut E, lambda: T) -> T {
    let old = estimator.forgetting_factor();
    // a refused value leaves the factor as it was
    let _ = estimator.set_forgetting_factor(lambda);
    old
}

/// An excitation policy as the builder holds it, with the forgetting hook
/// when [`OnPoorExcitation::BoundForgetting`] was selected (only possible
/// for an estimator with [`Forgetting`]).
#[derive(Debug, Clone)]
pub(crate) struct ExcitationSetup<T, E> {
    policy: ExcitationPolicy<T>,
    hook: Option<ForgettingHook<E, T>>,
}

impl<T, E> ExcitationSetup<T, E> {
    /// A policy without the forgetting hook.
    pub(crate) fn plain(policy: ExcitationPolicy<T>) -> Self {
        Self { policy, hook: None }
    }
}

/// The excitation part: the monitor on `φ`, the policy, the dither.
#[derive(Debug, Clone)]
struct ExcitationWatch<T, E> {
    policy: ExcitationPolicy<T>,
    monitor: ExcitationMonitor<T>,
    /// Sets the estimator's `λ` ([`OnPoorExcitation::BoundForgetting`]).
    hook: Option<ForgettingHook<E, T>>,
    /// The estimator's own `λ` while the bound is in force.
    saved_forgetting: Option<T>,
    bounded_samples: u64,
    /// `φ_t` for the monitor (also while the estimator is not updated).
    phi: Vec<T>,
    poor: bool,
    prbs: Prbs,
    poor_samples: u64,
    paused_samples: u64,
    probing_samples: u64,
}

impl<T: Scalar, E> ExcitationWatch<T, E> {
    /// [`Supervision::watch_excitation`] with a policy.
    #[inline(never)]
    fn watch(
        &mut self,
        vars: &ModelVariables<T>,
        arx: &mut Feed<E, T>,
        complete: bool,
        adapting: bool,
        health: &mut Health,
    ) -> bool
    where
        E: Estimator<T>,
    {
        let w = self;
        if complete {
            vars.regressor(arx.regressor(), &mut w.phi);
            w.poor = w.monitor.update(&w.phi);
        }
        if !w.poor {
            // before the first evaluation nothing is known: a bound in force
            // stays (a reset keeps it), nothing is counted
            if w.monitor.is_evaluated() {
                if let (Some(lambda), Some(hook)) = (w.saved_forgetting.take(), w.hook) {
                    hook(arx.estimator_mut(), lambda);
                }
            }
            return false;
        }
        health.insert(Health::POORLY_EXCITED);
        w.poor_samples += 1;
        match w.policy.action() {
            OnPoorExcitation::Pause => {
                if adapting {
                    health.insert(Health::ADAPTATION_PAUSED);
                    w.paused_samples += 1;
                }
                true
            }
            OnPoorExcitation::BoundForgetting(_) => {
                if let Some(hook) = w.hook {
                    w.bound_forgetting(hook, arx.estimator_mut());
                    if adapting {
                        health.insert(Health::FORGETTING_BOUNDED);
                        w.bounded_samples += 1;
                    }
                }
                false
            }
            _ => false,
        }
    }

    /// Raises the estimator's `λ` to the bound, once per poor stretch (the
    /// estimator's own `λ` is kept to restore).
    #[inline]
    fn bound_forgetting(&mut self, hook: ForgettingHook<E, T>, estimator: &mut E) {
        if self.saved_forgetting.is_none() {
            let bound = self.policy.forgetting_bound();
            let own = hook(estimator, bound);
            if own > bound {
                // never lower λ: the bound only raises it
                hook(estimator, own);
            }
            self.saved_forgetting = Some(own);
        }
    }
}

/// The regulator's supervision (see the [module](self)).
#[derive(Debug, Clone)]
pub(crate) struct Supervision<T, E> {
    /// The excitation monitor, if configured.
    excitation: Option<ExcitationWatch<T, E>>,
    /// The configured check; `None`: only `Ĉ`, every sample.
    check: Option<ModelCheck<T>>,
    /// The last stable `Ĉ` and its count.
    noise: NoiseModelCheck<T>,
    /// The design's `θ` at the last full check (NaN: none yet).
    checked: Vec<T>,
    /// The design's `θ` of the last model that passed (`None` before one
    /// has, or after a reset).
    last_good: Option<Vec<T>>,
    /// The buffer of `last_good` while it holds no model (allocated once, at
    /// construction: keeping a model moves it in, a reset moves it back).
    spare: Vec<T>,
    /// The verdict of the last full check, repeated until `θ̂` moves.
    verdict: Verdict,
    /// `B̂ + ρÂ`.
    closed_loop: Vec<T>,
    /// The Schur–Cohn recursion's buffer.
    scratch: Vec<T>,
    /// Samples on which the design did not get the estimate.
    rejections: u64,
}

impl<T: Scalar, E: Estimator<T>> Supervision<T, E> {
    /// The supervision of a design model of `orders` (the design's orders)
    /// and an estimator with `n_regressors` regressors.
    ///
    /// # Errors
    ///
    /// The excitation policy's [`monitor`](ExcitationPolicy::monitor) error;
    /// [`ControlConfigError::Unsupported`] for [`OnPoorExcitation::BoundForgetting`]
    /// without the estimator's hook.
    pub(crate) fn new(
        orders: ArxOrders,
        n_regressors: usize,
        check: Option<ModelCheck<T>>,
        excitation: Option<ExcitationSetup<T, E>>,
    ) -> Result<Self, ControlConfigError> {
        let n = orders.n_parameters();
        let len = (orders.na() + 1).max(orders.nb());
        let excitation = match excitation {
            Some(ExcitationSetup { policy, hook }) => Some(ExcitationWatch {
                monitor: policy.monitor(n_regressors)?,
                hook: match policy.action() {
                    OnPoorExcitation::BoundForgetting(_) => {
                        Some(hook.ok_or(ControlConfigError::Unsupported(
                            "bounded forgetting needs an estimator with a forgetting factor",
                        ))?)
                    }
                    _ => None,
                },
                saved_forgetting: None,
                bounded_samples: 0,
                policy,
                phi: vec![T::zero(); n_regressors],
                poor: false,
                prbs: Prbs::new(1),
                poor_samples: 0,
                paused_samples: 0,
                probing_samples: 0,
            }),
            None => None,
        };
        Ok(Self {
            excitation,
            check,
            noise: NoiseModelCheck::new(orders.nc()),
            checked: vec![T::nan(); n],
            last_good: None,
            spare: vec![T::zero(); n],
            verdict: Verdict::Estimate,
            closed_loop: vec![T::zero(); len],
            scratch: vec![T::zero(); len.max(orders.nc() + 1)],
            rejections: 0,
        })
    }

    /// Stage 2's hook: with an excitation policy, `φ_t` (when the history is
    /// `complete`) enters the monitor, and the health says whether the data
    /// excite the model; whether the estimator's update is to be skipped
    /// ([`OnPoorExcitation::Pause`] while poor, counted when `adapting`).
    /// With [`OnPoorExcitation::BoundForgetting`] the estimator's `λ` is
    /// raised to the bound when the data become poor and restored when they
    /// no longer are. Without a policy: `false`, nothing else (one branch,
    /// inlined into the regulator's step; the policy's work is out of line).
    #[inline(always)]
    pub(crate) fn watch_excitation(
        &mut self,
        vars: &ModelVariables<T>,
        arx: &mut Feed<E, T>,
        complete: bool,
        adapting: bool,
        health: &mut Health,
    ) -> bool {
        match &mut self.excitation {
            None => false,
            Some(w) => w.watch(vars, arx, complete, adapting, health),
        }
    }

    /// Restores the estimator's own forgetting factor if a bound is in
    /// force (before the supervision is replaced).
    pub(crate) fn restore_forgetting(&mut self, estimator: &mut E) {
        if let Some(w) = &mut self.excitation {
            if let (Some(lambda), Some(hook)) = (w.saved_forgetting.take(), w.hook) {
                hook(estimator, lambda);
            }
        }
    }

    /// Stage 4's hook: the probing dither to add to the design's command
    /// (0 unless a dither is configured and excitation is poor).
    #[inline]
    pub(crate) fn dither(&mut self, health: &mut Health) -> T {
        let Some(w) = &mut self.excitation else {
            return T::zero();
        };
        let a = w.policy.dither_amplitude();
        if !w.poor || a == T::zero() {
            return T::zero();
        }
        health.insert(Health::PROBING);
        w.probing_samples += 1;
        if w.prbs.next(w.policy.dither_hold()) {
            a
        } else {
            -a
        }
    }

    /// The excitation counts: samples poorly excited, paused, probing.
    pub(crate) fn excitation_counts(&self) -> Option<(u64, u64, u64)> {
        self.excitation
            .as_ref()
            .map(|w| (w.poor_samples, w.paused_samples, w.probing_samples))
    }

    /// Samples adapted with the forgetting factor bounded.
    pub(crate) fn forgetting_bounded_samples(&self) -> Option<u64> {
        self.excitation.as_ref().map(|w| w.bounded_samples)
    }

    /// The monitor's last measure.
    pub(crate) fn excitation_measure(&self) -> Option<T> {
        self.excitation.as_ref().map(|w| w.monitor.measure())
    }

    /// The configured check.
    pub(crate) fn model_check(&self) -> Option<&ModelCheck<T>> {
        self.check.as_ref()
    }

    /// Checks the design's `theta` of a model of `orders` for a law with
    /// penalty `rho`; replaces it (in place) by what the design may use.
    #[inline]
    pub(crate) fn supervise(
        &mut self,
        theta: &mut [T],
        orders: ArxOrders,
        rho: Option<T>,
        incremental: bool,
    ) -> Verdict {
        let (na, nb, nc) = (orders.na(), orders.nb(), orders.nc());
        // (`Ĉ` after every input's `B̂`: `na + nb` for one input)
        let c_from = orders.c_range().start;
        let Some(check) = self.check else {
            let c = &mut theta[c_from..c_from + nc];
            return if self.noise.check(c) {
                Verdict::NoiseReplaced
            } else {
                Verdict::Estimate
            };
        };
        let mut moved = T::zero();
        for (a, b) in theta.iter().zip(&self.checked) {
            let d = *a - *b;
            moved = moved + d * d;
        }
        let threshold = check.recheck_threshold();
        // NaN (no check yet, or a non-finite θ̂) re-checks
        if moved <= threshold * threshold {
            return self.repeat(theta, c_from, nc);
        }
        self.checked.copy_from_slice(theta);
        self.verdict = self.full_check(&check, theta, (na, nb, nc), c_from, rho, incremental);
        self.count(self.verdict);
        self.verdict
    }

    /// The last verdict, applied to this sample's `theta`.
    #[inline]
    fn repeat(&mut self, theta: &mut [T], c_from: usize, nc: usize) -> Verdict {
        match self.verdict {
            Verdict::Estimate => {}
            Verdict::NoiseReplaced => {
                self.noise.replace(&mut theta[c_from..c_from + nc]);
            }
            Verdict::LastGood => {
                if let Some(good) = &self.last_good {
                    theta.copy_from_slice(good);
                }
            }
            Verdict::NoModel => {}
        }
        self.count(self.verdict);
        self.verdict
    }

    #[inline]
    fn count(&mut self, verdict: Verdict) {
        if matches!(verdict, Verdict::LastGood | Verdict::NoModel) {
            self.rejections += 1;
        }
    }

    /// `b̂₀`, `B̂ + ρÂ` and `Ĉ`.
    fn full_check(
        &mut self,
        check: &ModelCheck<T>,
        theta: &mut [T],
        (na, nb, nc): (usize, usize, usize),
        c_from: usize,
        rho: Option<T>,
        incremental: bool,
    ) -> Verdict {
        let b0 = theta[na];
        let gain = if check.requires_gain_sign() {
            // B̂(1), and Â(1): 1 + Σ aₖ, or from Ā = (1 − q⁻¹)Â: −Σ k āₖ
            let b1 = theta[na..na + nb].iter().fold(T::zero(), |s, &b| s + b);
            let a1 = if incremental {
                theta[..na]
                    .iter()
                    .enumerate()
                    .fold(T::zero(), |s, (k, &a)| {
                        s - T::from(k + 1).unwrap_or_else(T::one) * a
                    })
            } else {
                theta[..na].iter().fold(T::one(), |s, &a| s + a)
            };
            check.check_gain(b1, a1)
        } else {
            Ok(())
        };
        let passed = match rho {
            Some(rho) => {
                // B̂ + ρÂ, Â = 1 + a₁q⁻¹ + … (θ holds a₁ … a_na, b₀ … b_{nb−1})
                let p = &mut self.closed_loop;
                p.fill(T::zero());
                for (pj, &b) in p.iter_mut().zip(&theta[na..na + nb]) {
                    *pj = b;
                }
                p[0] = p[0] + rho;
                for (pj, &a) in p[1..].iter_mut().zip(&theta[..na]) {
                    *pj = *pj + rho * a;
                }
                check.check_in(b0, &[p], &mut self.scratch)
            }
            None => check.check_in(b0, &[], &mut self.scratch),
        };
        if passed.is_err() || gain.is_err() {
            if let Some(good) = &self.last_good {
                theta.copy_from_slice(good);
                return Verdict::LastGood;
            }
            return Verdict::NoModel;
        }
        let replaced = self.noise.check(&mut theta[c_from..c_from + nc]);
        let good = self
            .last_good
            .get_or_insert_with(|| core::mem::take(&mut self.spare));
        good.copy_from_slice(theta);
        if replaced {
            Verdict::NoiseReplaced
        } else {
            Verdict::Estimate
        }
    }

    /// Samples on which the design did not get the estimate.
    pub(crate) fn model_rejections(&self) -> u64 {
        self.rejections
    }

    /// Samples whose `Ĉ` was replaced.
    pub(crate) fn noise_rejections(&self) -> u64 {
        self.noise.rejections()
    }

    /// Forgets every model and the excitation data (back to construction).
    /// A forgetting factor bounded now stays bounded, with the estimator's
    /// own factor saved: after the reset the window is empty and not yet
    /// evaluated, and the factor is restored at the first evaluation that
    /// finds the data exciting.
    pub(crate) fn reset(&mut self) {
        if let Some(w) = &mut self.excitation {
            w.monitor.reset();
            w.poor = false;
            w.prbs.reset();
        }
        self.noise.reset();
        self.checked.fill(T::nan());
        if let Some(good) = self.last_good.take() {
            self.spare = good;
        }
        self.verdict = Verdict::Estimate;
        self.rejections = 0;
    }

    /// Zeroes the counts; the last good model is kept. Without a model check
    /// the last stable `Ĉ` is forgotten too (back to `C = 1`, as the
    /// regulator always did after checking a prior: the `Ĉ` check runs again
    /// at the first sample); with one it is kept, since the check runs again
    /// only when `θ̂` moves.
    pub(crate) fn reset_counts(&mut self) {
        if self.check.is_some() {
            self.noise.reset_count();
        } else {
            self.noise.reset();
        }
        self.rejections = 0;
        if let Some(w) = &mut self.excitation {
            w.poor_samples = 0;
            w.paused_samples = 0;
            w.probing_samples = 0;
            w.bounded_samples = 0;
        }
    }
}

impl<E, D, T> SelfTuningRegulator<E, D, T>
where
    T: Scalar,
    E: Estimator<T>,
    D: Design<T>,
{
    /// How many samples the design did not get the estimate because it failed
    /// the [`ModelCheck`] (see
    /// [`model_check`](super::SelfTuningRegulatorBuilder::model_check)): it used the
    /// last good model, or, before any model passed, the input was held. Such
    /// a sample's health has [`Health::MODEL_REJECTED`]. Always 0 without a check.
    ///
    /// # Examples
    ///
    /// A wrong-signed `b̂₀` is refused; the prior passed, so the design keeps it:
    ///
    /// ```
    /// use selftune_control::supervisor::ModelCheck;
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::{ArxOrders, Controller, Health};
    /// # use selftune_control::doc_fixture::*;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .model_check(ModelCheck::new().b0_sign(1.0))
    ///     .build()?;
    /// assert_eq!(reg.control(1.0, 0.0)?, 2.0);
    /// reg.estimator_mut().parameters_mut()[1] = -0.5;
    /// assert_eq!(reg.control(1.0, 0.0)?, 2.0); // still u = w / 0.5
    /// assert!(reg.health().contains(Health::MODEL_REJECTED));
    /// assert_eq!(reg.model_rejections(), 1);
    /// assert_eq!(reg.design_parameters(), &[-0.9, 0.5]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn model_rejections(&self) -> u64 {
        self.supervision.model_rejections()
    }

    /// The excitation supervision's counts since the start or the last
    /// reset, if a policy was set
    /// ([`excitation`](super::SelfTuningRegulatorBuilder::excitation)): samples
    /// poorly excited ([`Health::POORLY_EXCITED`]), with the update paused
    /// ([`Health::ADAPTATION_PAUSED`]), and with the dither on
    /// ([`Health::PROBING`]).
    ///
    /// # Examples
    ///
    /// A constant regressor never excites a first-order model (the measure
    /// stays 0); paused, the estimator is not updated:
    ///
    /// ```
    /// use selftune_control::supervisor::{ExcitationPolicy, OnPoorExcitation};
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::{ArxOrders, Controller, Health};
    /// # use selftune_control::doc_fixture::*;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let policy = ExcitationPolicy::new().every(1).on_poor(OnPoorExcitation::Pause);
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .initial_output(0.0)
    ///     .excitation(policy)
    ///     .build()?;
    /// for _ in 0..5 {
    ///     let u = reg.control(0.0, 0.0)?;
    ///     reg.applied(u);
    /// }
    /// assert!(reg.health().contains(Health::POORLY_EXCITED | Health::ADAPTATION_PAUSED));
    /// assert_eq!(reg.excitation_counts(), Some((5, 5, 0)));
    /// assert_eq!(reg.estimator().updates(), 0);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn excitation_counts(&self) -> Option<(u64, u64, u64)> {
        self.supervision.excitation_counts()
    }

    /// The excitation monitor's last measure (a lower bound on the inverse
    /// condition number of the windowed information matrix of `φ`), if a
    /// policy was set.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::ArxOrders;
    /// # use selftune_control::doc_fixture::*;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .build()?;
    /// assert_eq!(reg.excitation_measure(), None);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn excitation_measure(&self) -> Option<T> {
        self.supervision.excitation_measure()
    }

    /// The model check of new estimates, if one was configured.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::supervisor::ModelCheck;
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::ArxOrders;
    /// # use selftune_control::doc_fixture::*;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, 0.5])?, Gmv::minimum_variance())
    ///     .build()?;
    /// assert!(reg.model_check().is_none());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn model_check(&self) -> Option<&crate::supervisor::ModelCheck<T>> {
        self.supervision.model_check()
    }

    /// Replaces the model check and the excitation policy, as if the
    /// regulator had been built with them (`None`: none; a forgetting factor
    /// bounded by the old policy is restored first), and checks the
    /// current model again (a model that fails becomes "no good model yet":
    /// the input is held until one passes). The counts start again.
    ///
    /// # Errors
    ///
    /// The policy's [`monitor`](ExcitationPolicy::monitor) error; the
    /// regulator is then unchanged.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::supervisor::ModelCheck;
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::{ArxOrders, Controller, Health};
    /// # use selftune_control::doc_fixture::*;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, KnownModel::new(&[-0.9, -0.5])?, Gmv::minimum_variance())
    ///     .build()?;
    /// reg.set_supervision(Some(ModelCheck::new().b0_sign(1.0)), None)?;
    /// assert_eq!(reg.control(1.0, 0.0)?, 0.0); // no good model: the input is held
    /// assert!(reg.health().contains(Health::MODEL_REJECTED));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_supervision(
        &mut self,
        check: Option<ModelCheck<T>>,
        excitation: Option<ExcitationPolicy<T>>,
    ) -> Result<(), ControlConfigError> {
        self.replace_supervision(check, excitation.map(ExcitationSetup::plain))
    }

    fn replace_supervision(
        &mut self,
        check: Option<ModelCheck<T>>,
        excitation: Option<ExcitationSetup<T, E>>,
    ) -> Result<(), ControlConfigError> {
        let s = &self.settings;
        let next = Supervision::new(s.design_orders, s.orders.n_regressors(), check, excitation)?;
        self.supervision
            .restore_forgetting(self.arx.estimator_mut());
        self.supervision = next;
        let _ = self.check_model();
        self.supervision.reset_counts();
        Ok(())
    }
}

impl<E, D, T> SelfTuningRegulator<E, D, T>
where
    T: Scalar,
    E: Estimator<T>,
    D: Design<T>,
{
    /// How many samples adapted with the forgetting factor raised to the
    /// policy's bound ([`OnPoorExcitation::BoundForgetting`],
    /// [`Health::FORGETTING_BOUNDED`]) since the start or the last reset, if
    /// an excitation policy was set (0 for another mode).
    ///
    /// # Examples
    ///
    /// See [`excitation_bounding_forgetting`](SelfTuningRegulatorBuilder::excitation_bounding_forgetting).
    pub fn forgetting_bounded_samples(&self) -> Option<u64> {
        self.supervision.forgetting_bounded_samples()
    }
}

impl<E, D, T> SelfTuningRegulator<E, D, T>
where
    T: Scalar,
    E: Forgetting<T>,
    D: Design<T>,
{
    /// [`set_supervision`](Self::set_supervision) with the excitation policy
    /// of [`excitation_bounding_forgetting`](SelfTuningRegulatorBuilder::excitation_bounding_forgetting):
    /// while excitation is poor, the estimator adapts with `λ ← max(λ, bound)`.
    ///
    /// # Errors
    ///
    /// The policy's [`monitor`](ExcitationPolicy::monitor) error (a bound
    /// outside `(0, 1]` among them); the regulator is then unchanged.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::supervisor::ExcitationPolicy;
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::{ArxOrders, Controller, Forgetting};
    /// # use selftune_control::doc_fixture::*;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut reg = SelfTuningRegulator::builder(orders, ForgettingLs::new(2, 0.95, 100.0), Gmv::minimum_variance())
    ///     .initial_output(0.0)
    ///     .build()?;
    /// reg.set_supervision_bounding_forgetting(None, ExcitationPolicy::new().every(1), 0.999)?;
    /// reg.control(0.0, 0.0)?; // no data yet: poor
    /// assert_eq!(reg.estimator().forgetting_factor(), 0.999);
    /// assert!(reg.set_supervision_bounding_forgetting(None, ExcitationPolicy::new(), 1.5).is_err());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_supervision_bounding_forgetting(
        &mut self,
        check: Option<ModelCheck<T>>,
        policy: ExcitationPolicy<T>,
        bound: T,
    ) -> Result<(), ControlConfigError> {
        let setup = ExcitationSetup {
            policy: policy.bounding_forgetting(bound),
            hook: Some(swap_forgetting::<T, E>),
        };
        self.replace_supervision(check, Some(setup))
    }
}

impl<E, D, T> SelfTuningRegulatorBuilder<E, D, T>
where
    T: Scalar,
    E: Forgetting<T>,
    D: Design<T>,
{
    /// Watches the excitation as [`excitation`](Self::excitation) does, and
    /// while it is poor keeps adapting with the estimator's forgetting
    /// factor raised to `bound` (`λ ← max(λ, bound)`; `bound = 1`: no
    /// forgetting, so the covariance cannot wind up), restored when the
    /// data excite the model again: [`OnPoorExcitation::BoundForgetting`]
    /// in place of the policy's action, [`Health::FORGETTING_BOUNDED`]
    /// meanwhile. Only an estimator with a changeable forgetting factor
    /// ([`Forgetting`]) has this method. The bound is validated by
    /// [`build`](Self::build) (`(0, 1]`).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::supervisor::{ExcitationPolicy, OnPoorExcitation};
    /// use selftune_control::{Gmv, SelfTuningRegulator};
    /// use selftune_core::{ArxOrders, Controller, Forgetting, Health};
    /// # use selftune_control::doc_fixture::*;
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// // any estimator with `Forgetting`: `selftune_rls::Rls`, `UdRls`, `Els`, `Rml`
    /// let est = ForgettingLs::new(2, 0.95, 100.0);
    /// let mut reg = SelfTuningRegulator::builder(orders, est, Gmv::minimum_variance())
    ///     .initial_output(0.0)
    ///     .excitation_bounding_forgetting(ExcitationPolicy::new().every(1), 1.0)
    ///     .build()?;
    /// for _ in 0..5 {
    ///     let u = reg.control(0.0, 0.0)?; // at rest: nothing excites the model
    ///     reg.applied(u);
    /// }
    /// assert!(reg.health().contains(Health::POORLY_EXCITED | Health::FORGETTING_BOUNDED));
    /// assert_eq!(reg.estimator().forgetting_factor(), 1.0);
    /// assert_eq!(reg.forgetting_bounded_samples(), Some(5));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn excitation_bounding_forgetting(mut self, policy: ExcitationPolicy<T>, bound: T) -> Self {
        self.excitation = Some(ExcitationSetup {
            policy: policy.bounding_forgetting(bound),
            hook: Some(swap_forgetting::<T, E>),
        });
        self
    }
}

#[cfg(test)]
mod tests;
