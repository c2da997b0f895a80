//! The options shared by the RLS family: covariance update form, forgetting,
//! anti-windup guards and covariance resetting.

/// How the covariance update `P ← (P − K φᵀP)/λ` is evaluated.
///
/// All forms are algebraically equal and all keep `P` exactly symmetric; they
/// differ in rounding (after the pattern of adskalman's covariance update).
/// For a factorized form that keeps `P` positive definite in low precision,
/// see [`UdRls`](crate::UdRls).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum CovarianceUpdate {
    /// `P ← (P − g gᵀ/s)/λ` with `g = Pφ`, `s = λ + φᵀPφ`, each element
    /// `(i, j)` evaluated by the same expression as `(j, i)`: exactly symmetric
    /// and the cheapest (the default).
    #[default]
    Standard,
    /// The textbook `P ← (P − K (φᵀP))/λ` on every element, then forced
    /// symmetric, `P ← (P + Pᵀ)/2`.
    Symmetrized,
    /// Joseph's form `P ← [(I − Kφᵀ) P (I − Kφᵀ)ᵀ + λ K Kᵀ]/λ`, evaluated in
    /// `O(n²)` as two rank-one corrections, then forced symmetric. A sum of
    /// positive semi-definite terms: more robust to a gain `K` perturbed by
    /// rounding.
    Joseph,
}

/// Where forgetting acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Forgetting {
    /// Exponential forgetting: all of the information is discounted by `λ` each
    /// step (`P⁻¹ ← λ P⁻¹ + φφᵀ`). Winds up along unexcited directions.
    #[default]
    Exponential,
    /// Kulhavý's directional forgetting: only the information along the current
    /// regressor is discounted (`P⁻¹ ← P⁻¹ + β φφᵀ`, `β = λ − (1 − λ)/(φᵀPφ)`),
    /// so unexcited directions keep their information and `P` does not wind up.
    Directional,
}

/// An anti-windup guard on the covariance.
///
/// # Examples
///
/// ```
/// use selftune_rls::{Guard, Rls};
///
/// let est = Rls::builder(2)
///     .forgetting_factor(0.98)
///     .initial_covariance_scalar(10.0)
///     .guard(Guard::TraceBound { max_trace: 100.0 })
///     .build()?;
/// assert_eq!(est.guard(), Guard::TraceBound { max_trace: 100.0 });
/// # Ok::<(), selftune_rls::BuildError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub enum Guard<T> {
    /// No guard (the default).
    #[default]
    None,
    /// After each update `P` is rescaled to `trace(P) = trace` (Goodwin & Sin's
    /// constant-trace algorithm): neither wind-up nor a vanishing gain.
    ConstantTrace {
        /// The trace kept, `> 0`.
        trace: T,
    },
    /// `trace(P) ≤ max_trace`: while the bound would be exceeded the forgetting
    /// factor is raised toward 1 for that step (just enough to keep the bound);
    /// any remaining excess is removed by scaling `P`.
    TraceBound {
        /// The largest trace allowed, `≥ trace(P₀)`.
        max_trace: T,
    },
    /// `min ≤ Pᵢᵢ ≤ max` for every diagonal element, flight-solver style: the
    /// forgetting factor is raised toward 1 while an upper bound would be
    /// exceeded, a diagonal still above `max` is brought down by the congruence
    /// `P ← D P D` (which keeps `P` positive definite), one below `min` is raised
    /// by adding to the diagonal.
    DiagonalBounds {
        /// The smallest diagonal element allowed, `≥ 0`.
        min: T,
        /// The largest diagonal element allowed, `> min`, `≥` every diagonal of `P₀`.
        max: T,
    },
}

/// When the covariance is reset to `P₀` (the estimate `θ̂` is kept).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub enum CovarianceReset<T> {
    /// Never (the default).
    #[default]
    Never,
    /// Every `samples` accepted samples (a schedule), `samples ≥ 1`.
    Every {
        /// The period in samples.
        samples: u64,
    },
    /// Whenever `trace(P)` falls below `min_trace` (the estimator has grown
    /// too sure to track a change), `0 < min_trace < trace(P₀)`.
    WhenTraceBelow {
        /// The trace threshold.
        min_trace: T,
    },
}
