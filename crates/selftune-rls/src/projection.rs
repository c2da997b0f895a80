//! Parameter projection onto a prior set: after each update `θ̂` is replaced
//! by the nearest point (Euclidean) of a box or a ball.
//!
//! A robustness modification of adaptive control (Ioannou & Sun, *Robust
//! Adaptive Control*, 1996, §4.11.3 and §8.5.4; Goodwin & Sin 1984, §3.7):
//! with unmodelled dynamics or bounded disturbances the estimate of plain
//! least squares can drift without bound, and a controller designed on a
//! drifted model can destabilize the loop. Keeping `θ̂` in a set known to
//! contain the true parameters (from a prior identification, physics, a
//! datasheet) bounds the drift by construction. The projection is applied
//! after the update and before the covariance guards; `P` is not changed.
//! Both projections are closed forms:
//!
//! ```text
//! box  [l, u]:       θᵢ ← min(max(θᵢ, lᵢ), uᵢ)
//! ball (θ₀, r):      θ  ← θ₀ + (θ − θ₀)·r/‖θ − θ₀‖   when ‖θ − θ₀‖ > r
//! ```
//!
//! The projection is Euclidean, not in the metric of `P⁻¹` that the
//! textbook convergence proofs of projected least squares use (Goodwin &
//! Sin §3.7): for a box with a non-diagonal `P` the projected estimator
//! can lose the monotone decrease of `(θ̂ − θ)ᵀP⁻¹(θ̂ − θ)`, but `θ̂` stays
//! in the set whatever the data, which is the property the robust designs
//! rely on. Turn it on with
//! [`RlsBuilder::projection`](crate::RlsBuilder::projection), and the same
//! `projection` of [`UdRlsBuilder`](crate::UdRlsBuilder),
//! [`KalmanBuilder`](crate::KalmanBuilder),
//! [`NormalizedGradientBuilder`](crate::NormalizedGradientBuilder) and
//! [`ElsBuilder`](crate::ElsBuilder): every estimator whose `θ̂` is its own
//! recursive state (scenario keys `projection_radius`, or `projection_lower`
//! and `projection_upper`, of `[estimator] kind = "rls"`, `"ud"`, `"kalman"`,
//! `"ngrad"` and `"els"`). The sliding window's estimate is the solution of
//! its window, not a state a projection could move, and RML projects `Ĉ`
//! onto its stability region after each step, which a second projection
//! would undo, so those two take none.

use alloc::vec::Vec;
use selftune_core::Scalar;

use crate::BuildError;

/// A closed convex set the estimate is projected onto after each update.
///
/// # Examples
///
/// ```
/// use selftune_rls::ParameterSet;
///
/// let cube = ParameterSet::box_set(&[-1.0, 0.0], &[1.0, 2.0]);
/// let mut theta = [3.0, -0.5];
/// assert!(cube.project(&mut theta)); // moved
/// assert_eq!(theta, [1.0, 0.0]);
///
/// let ball = ParameterSet::<f64>::ball(&[0.0, 0.0], 1.0);
/// let mut theta = [3.0_f64, 4.0]; // ‖θ‖ = 5
/// ball.project(&mut theta);
/// assert!((theta[0] - 0.6).abs() < 1e-15 && (theta[1] - 0.8).abs() < 1e-15);
/// assert!(!ball.project(&mut theta)); // already inside: untouched
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ParameterSet<T> {
    /// `lower ≤ θ ≤ upper`, element by element.
    Box {
        /// The lower bounds (one per parameter).
        lower: Vec<T>,
        /// The upper bounds (one per parameter), `≥ lower`.
        upper: Vec<T>,
    },
    /// `‖θ − center‖₂ ≤ radius`.
    Ball {
        /// The centre (one entry per parameter), typically the prior `θ₀`.
        center: Vec<T>,
        /// The radius, `> 0`.
        radius: T,
    },
}

impl<T: Scalar> ParameterSet<T> {
    /// The box `lower ≤ θ ≤ upper` (checked when the estimator is built).
    pub fn box_set(lower: &[T], upper: &[T]) -> Self {
        Self::Box {
            lower: lower.to_vec(),
            upper: upper.to_vec(),
        }
    }

    /// The ball `‖θ − center‖ ≤ radius` (checked when the estimator is built).
    pub fn ball(center: &[T], radius: T) -> Self {
        Self::Ball {
            center: center.to_vec(),
            radius,
        }
    }

    /// The number of parameters the set is defined for.
    pub fn len(&self) -> usize {
        match self {
            Self::Box { lower, .. } => lower.len(),
            Self::Ball { center, .. } => center.len(),
        }
    }

    /// Whether the set is defined for no parameter (never true of a set an
    /// estimator accepted).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether `theta` lies in the set (for a ball, to within a few rounding
    /// errors of the sphere).
    ///
    /// # Panics
    ///
    /// If `theta.len() != self.len()`.
    #[track_caller]
    pub fn contains(&self, theta: &[T]) -> bool {
        assert_eq!(theta.len(), self.len(), "θ and the set differ in length");
        match self {
            Self::Box { lower, upper } => theta
                .iter()
                .zip(lower.iter().zip(upper))
                .all(|(&t, (&l, &u))| t >= l && t <= u),
            Self::Ball { center, radius } => distance_squared(theta, center) <= ball_bound(*radius),
        }
    }

    /// Replaces `theta` by its Euclidean projection onto the set, in place and
    /// without allocating; returns whether it moved.
    ///
    /// # Panics
    ///
    /// If `theta.len() != self.len()`.
    #[track_caller]
    pub fn project(&self, theta: &mut [T]) -> bool {
        assert_eq!(theta.len(), self.len(), "θ and the set differ in length");
        match self {
            Self::Box { lower, upper } => {
                let mut moved = false;
                for (t, (&l, &u)) in theta.iter_mut().zip(lower.iter().zip(upper)) {
                    let c = t.max(l).min(u);
                    moved |= c != *t;
                    *t = c;
                }
                moved
            }
            Self::Ball { center, radius } => {
                let d2 = distance_squared(theta, center);
                if d2 <= ball_bound(*radius) {
                    return false;
                }
                let f = *radius / d2.sqrt();
                for (t, &c) in theta.iter_mut().zip(center) {
                    *t = c + (*t - c) * f;
                }
                true
            }
        }
    }

    /// After an unprojected step from `prev` to `theta`: projects `theta`
    /// and returns whether it moved and the squared norm of the projected
    /// step `‖θ − prev‖²` (`step_norm2` unchanged when it did not move).
    pub(crate) fn after_step(&self, theta: &mut [T], prev: &[T], step_norm2: T) -> (bool, T) {
        if self.project(theta) {
            let s = theta
                .iter()
                .zip(prev)
                .fold(T::zero(), |s, (&t, &p)| s + (t - p) * (t - p));
            (true, s)
        } else {
            (false, step_norm2)
        }
    }

    /// Checks the set for `n` parameters and the initial estimate `theta0`.
    pub(crate) fn validate(&self, n: usize, theta0: &[T]) -> Result<(), BuildError> {
        const FIELD: &str = "projection";
        let invalid = |reason| {
            Err(BuildError::InvalidOption {
                field: FIELD,
                reason,
            })
        };
        match self {
            Self::Box { lower, upper } => {
                crate::covariance::check_len(FIELD, n, lower.len())?;
                crate::covariance::check_len(FIELD, n, upper.len())?;
                if lower.iter().chain(upper).any(|v| !v.is_finite()) {
                    return Err(BuildError::NonFinite { field: FIELD });
                }
                if lower.iter().zip(upper).any(|(l, u)| l > u) {
                    return invalid("every lower bound must be at most its upper bound");
                }
            }
            Self::Ball { center, radius } => {
                crate::covariance::check_len(FIELD, n, center.len())?;
                if center.iter().any(|v| !v.is_finite()) || !radius.is_finite() {
                    return Err(BuildError::NonFinite { field: FIELD });
                }
                if *radius <= T::zero() {
                    return invalid("the radius must be positive");
                }
            }
        }
        if !self.contains(theta0) {
            return invalid("the initial parameters must lie in the set");
        }
        Ok(())
    }
}

/// `r²` widened by a few rounding errors, so a point the projection put on
/// the sphere counts as inside (the projection is idempotent).
fn ball_bound<T: Scalar>(radius: T) -> T {
    let eight: T = crate::kernel::from_f64(8.0);
    radius * radius * (T::one() + eight * T::epsilon())
}

fn distance_squared<T: Scalar>(a: &[T], b: &[T]) -> T {
    a.iter().zip(b).fold(T::zero(), |s, (&x, &y)| {
        let d = x - y;
        s + d * d
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The projection is the closed-form nearest point: checked against a
    /// brute-force search over a fine grid of the set (the independent
    /// reference), and idempotent.
    #[test]
    fn the_projection_is_the_nearest_point_of_the_set() {
        let sets = [
            ParameterSet::box_set(&[-1.0, 0.5], &[1.0, 2.0]),
            ParameterSet::ball(&[0.3, -0.2], 0.7),
        ];
        let points = [
            [3.0, 4.0],
            [-2.0, 1.0],
            [0.1, 0.9],
            [0.0, -3.0],
            [5.0, -5.0],
        ];
        for set in &sets {
            // the grid's points inside the set
            let grid: Vec<[f64; 2]> = (0..=400)
                .flat_map(|i| {
                    (0..=400).map(move |j| [-2.0 + 0.01 * i as f64, -2.0 + 0.01 * j as f64])
                })
                .filter(|p| set.contains(p))
                .collect();
            for p in points {
                let mut q = p;
                let moved = set.project(&mut q);
                assert_eq!(moved, !set.contains(&p), "{p:?}");
                assert!(set.contains(&q), "{p:?} → {q:?}");
                let dq = distance_squared(&p, &q).sqrt();
                let best = grid
                    .iter()
                    .map(|g| distance_squared(&p, g).sqrt())
                    .fold(f64::INFINITY, f64::min);
                // no grid point is nearer (up to the grid's resolution)
                assert!(dq <= best + 1e-12, "{p:?}: {dq} vs grid {best}");
                assert!(best - dq < 0.015, "{p:?}: {dq} vs grid {best}");
                let mut r = q;
                assert!(!set.project(&mut r));
                assert_eq!(r, q);
            }
        }
    }

    /// An `Rls` with a projection equals a hand-written RLS recursion whose
    /// estimate is clamped to the box after each step, and never leaves it.
    #[test]
    fn projected_rls_is_the_clamped_recursion() {
        use crate::Rls;
        use selftune_core::{Estimator, EstimatorFlags};
        let (lo, hi) = ([-1.0, 0.0], [0.0, 1.5]);
        let mut est = Rls::builder(2)
            .forgetting_factor(0.98)
            .initial_covariance_scalar(100.0)
            .projection(ParameterSet::box_set(&lo, &hi))
            .build()
            .unwrap();
        // reference: θ, P by the textbook update
        let (mut th, mut p) = ([0.0_f64; 2], [[100.0_f64, 0.0], [0.0, 100.0]]);
        let mut projected = 0;
        for t in 0..300 {
            let phi = [(t as f64 * 0.3).sin(), 1.0];
            // the data say θ = [−0.5, 2]: b above the box's 1.5
            let y = -0.5 * phi[0] + 2.0 * phi[1];
            let g = [
                p[0][0] * phi[0] + p[0][1] * phi[1],
                p[1][0] * phi[0] + p[1][1] * phi[1],
            ];
            let s = 0.98 + phi[0] * g[0] + phi[1] * g[1];
            let eps = y - th[0] * phi[0] - th[1] * phi[1];
            for i in 0..2 {
                th[i] = (th[i] + g[i] / s * eps).clamp(lo[i], hi[i]);
                for j in 0..2 {
                    p[i][j] = (p[i][j] - g[i] * g[j] / s) / 0.98;
                }
            }
            est.update(&phi, y).unwrap();
            let e = est.parameters();
            assert!(
                (e[0] - th[0]).abs() < 1e-9 && (e[1] - th[1]).abs() < 1e-9,
                "t = {t}"
            );
            assert!(ParameterSet::box_set(&lo, &hi).contains(e));
            projected += usize::from(est.diagnostics().flags.contains(EstimatorFlags::PROJECTED));
        }
        assert!(projected > 100, "the bound on b acts: {projected}");
        assert_eq!(est.parameters()[1], 1.5);
    }

    #[test]
    fn bad_sets_are_refused() {
        let z = [0.0, 0.0];
        let bad = [
            ParameterSet::box_set(&[0.0], &[1.0]),
            ParameterSet::box_set(&[1.0, 0.0], &[0.0, 1.0]),
            ParameterSet::box_set(&[0.5, 0.5], &[1.0, 1.0]),
            ParameterSet::box_set(&[f64::NAN, 0.0], &[1.0, 1.0]),
            ParameterSet::ball(&z, 0.0),
            ParameterSet::ball(&[2.0, 0.0], 1.0),
            ParameterSet::ball(&z, f64::INFINITY),
        ];
        for set in &bad {
            assert!(set.validate(2, &z).is_err(), "{set:?}");
        }
        assert!(ParameterSet::ball(&z, 1.0).validate(2, &z).is_ok());
        assert!(ParameterSet::box_set(&[-1.0, 0.0], &[1.0, 0.0])
            .validate(2, &z)
            .is_ok());
    }
}
