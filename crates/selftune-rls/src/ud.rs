//! Bierman's UD-factorized RLS.
//!
//! The covariance is kept as `P = U D Uᵀ` with `U` unit upper triangular and
//! `D` diagonal, never as `P` itself. With `f = Uᵀφ`, `v = D f` and
//! `α₀ = λ`, each step runs, for `j = 1 … n`,
//!
//! ```text
//! α_j  = α_{j−1} + f_j v_j
//! D_j ← D_j α_{j−1} / (α_j λ)
//! U_ij ← U_ij − (f_j/α_{j−1}) k_i,   k_i ← k_i + U_ij v_j   (i < j, old U_ij in k)
//! k_j  = v_j
//! ```
//!
//! then `K = k/α_n`, `θ̂ ← θ̂ + K ε`. `D` stays positive whenever the data are
//! finite (each factor `α_{j−1}/α_j` is positive), so `P` stays positive
//! definite even in `f32`, where the standard form can lose definiteness
//! (Bierman, *Factorization Methods for Discrete Sequential Estimation*, 1977,
//! ch. V; Ljung & Söderström, *Theory and Practice of Recursive
//! Identification*, 1983, §6.2). `U, D` are initialized from faer's LDLᵀ
//! factorization of `P₀` (of the reversed matrix, which turns `L D Lᵀ` into
//! `U D Uᵀ`), computed in `f64`.

use alloc::vec;
use alloc::vec::Vec;
use faer::{Mat, Side};
use selftune_core::{Covariance, Diagnostics, Estimator, EstimatorFlags, Freeze, Scalar};

use crate::build_checks::{prior_setters, Prior, ResolvedPrior};
use crate::kernel::{self, dot, from_f64, to_f64};
use crate::projection::ParameterSet;
use crate::{BuildError, RlsError};

/// Builds a [`UdRls`]; see [`UdRls::builder`].
///
/// Defaults: `λ` =
/// [`defaults::FORGETTING_FACTOR`](crate::defaults::FORGETTING_FACTOR) (1),
/// `θ₀ = 0`, `P₀ = α·I` with `α` =
/// [`defaults::INITIAL_COVARIANCE_SCALE`](crate::defaults::INITIAL_COVARIANCE_SCALE)
/// (10⁴); see the [table of defaults](crate::defaults).
#[derive(Debug, Clone)]
#[must_use]
pub struct UdRlsBuilder<T: Scalar = f64> {
    n: usize,
    prior: Prior<T>,
    projection: Option<ParameterSet<T>>,
}

impl<T: Scalar> UdRlsBuilder<T> {
    /// Projects `θ̂` onto `set` after every update (none by default), as
    /// [`RlsBuilder::projection`](crate::RlsBuilder::projection): `θ₀` must
    /// lie in the set, a step the projection changed is flagged
    /// [`PROJECTED`](selftune_core::EstimatorFlags::PROJECTED).
    pub fn projection(mut self, set: ParameterSet<T>) -> Self {
        self.projection = Some(set);
        self
    }
    prior_setters!(forgetting: prior);
    prior_setters!(initial_parameters: prior);
    prior_setters!(initial_covariance: prior);

    /// Validates and builds; `U D Uᵀ = P₀` by faer's LDLᵀ.
    ///
    /// # Errors
    ///
    /// As [`RlsBuilder::build`](crate::RlsBuilder::build) for `n`, `λ`, `θ₀`
    /// and `P₀`; [`BuildError::NotPositiveDefinite`] if the LDLᵀ factorization
    /// yields a non-positive pivot.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_core::Covariance;
    /// use selftune_rls::UdRls;
    ///
    /// let est: UdRls = UdRls::builder(2)
    ///     .initial_covariance(&[4.0, 1.0, 1.0, 2.0])
    ///     .build()?;
    /// let mut p = [0.0; 4];
    /// est.covariance(&mut p);
    /// for (a, b) in p.iter().zip([4.0, 1.0, 1.0, 2.0]) { assert!((a - b).abs() < 1e-12); }
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn build(self) -> Result<UdRls<T>, BuildError> {
        let n = self.n;
        if n == 0 {
            return Err(BuildError::ZeroParameters);
        }
        let ResolvedPrior { lambda, theta0, p0 } = self.prior.resolve(n)?;
        let (u0, d0) = ud_factor(&p0)?;
        if let Some(set) = &self.projection {
            set.validate(n, &theta0)?;
        }
        let prev = vec![T::zero(); if self.projection.is_some() { n } else { 0 }];
        Ok(UdRls {
            projection: self.projection,
            prev,
            weighted: vec![T::zero(); n],
            lambda,
            theta0: theta0.clone(),
            u0: u0.clone(),
            d0: d0.clone(),
            theta: theta0,
            u: u0,
            d: d0,
            f: vec![T::zero(); n],
            v: vec![T::zero(); n],
            k: vec![T::zero(); n],
            ra: vec![T::zero(); 2 * (n + 1)],
            samples: 0,
            adapting: true,
            diag: Diagnostics::new(),
        })
    }
}

/// `P = U D Uᵀ` from faer's LDLᵀ of `J P J` (`J` the exchange matrix), in `f64`.
fn ud_factor<T: Scalar>(p: &Mat<T>) -> Result<(Mat<T>, Vec<T>), BuildError> {
    let n = p.ncols();
    let rev = Mat::from_fn(n, n, |i, j| to_f64(p.col_as_slice(n - 1 - j)[n - 1 - i]));
    let ldlt = rev
        .ldlt(Side::Lower)
        .map_err(|_| BuildError::NotPositiveDefinite {
            field: "initial_covariance",
        })?;
    let l = ldlt.L();
    let dd = ldlt.D();
    let dcol = dd.column_vector();
    let d: Vec<f64> = (0..n).map(|i| dcol[n - 1 - i]).collect();
    if d.iter().any(|&v| v.is_nan() || v <= 0.0 || v.is_infinite()) {
        return Err(BuildError::NotPositiveDefinite {
            field: "initial_covariance",
        });
    }
    // U = J L J: U[i][j] = L[n−1−i][n−1−j], unit upper triangular
    let u = Mat::from_fn(n, n, |i, j| {
        if i == j {
            T::one()
        } else if i < j {
            from_f64(l[(n - 1 - i, n - 1 - j)])
        } else {
            T::zero()
        }
    });
    Ok((u, d.into_iter().map(from_f64).collect()))
}

/// RLS with exponential forgetting in Bierman's UD factorization `P = U D Uᵀ`.
///
/// Numerically the most robust form here: `P` stays positive definite by
/// construction, also in `f32`. Costs about the same as [`Rls`](crate::Rls)
/// per step (`≈ 1.5 n²` multiply-adds); allocates nothing in `update`.
///
/// # Examples
///
/// ```
/// use selftune_core::Estimator;
/// use selftune_rls::UdRls;
///
/// let mut est = UdRls::<f32>::builder(2).forgetting_factor(0.99).build()?;
/// for t in 0..300 {
///     let phi = [1.0f32, ((t % 7) as f32) - 3.0];
///     est.update(&phi, 0.5 * phi[0] + 1.5 * phi[1])?;
/// }
/// assert!((est.parameters()[1] - 1.5).abs() < 1e-3);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct UdRls<T: Scalar = f64> {
    lambda: T,
    theta0: Vec<T>,
    u0: Mat<T>,
    d0: Vec<T>,
    theta: Vec<T>,
    u: Mat<T>,
    d: Vec<T>,
    f: Vec<T>,
    v: Vec<T>,
    k: Vec<T>,
    /// Scratch: `α_j` then `1/α_j`, `j = 0 … n`.
    ra: Vec<T>,
    samples: u64,
    adapting: bool,
    diag: Diagnostics<T>,
    projection: Option<ParameterSet<T>>,
    /// Scratch: `θ̂` before a projected step (empty without a projection).
    prev: Vec<T>,
    /// Scratch: `√w φ` of a weighted update.
    weighted: Vec<T>,
}

/// Pass 1 of Bierman's update: `f = Uᵀφ`, `v = D f`, `r = φᵀPφ = fᵀv`, and the
/// reciprocals `1/α_j` of the prefix sums `α_j = λ + Σ_{i<j} f_i v_i` (all
/// independent divisions, so they pipeline). Nothing of the state is written.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn ud_pass1<T: Scalar>(
    n: usize,
    u: &Mat<T>,
    d: &[T],
    phi: &[T],
    lambda: T,
    f: &mut [T],
    v: &mut [T],
    ra: &mut [T],
) -> T {
    let (al, ra) = ra.split_at_mut(n + 1);
    let mut alpha = lambda;
    al[0] = alpha;
    for j in 0..n {
        let col = &u.col_as_slice(j)[..j];
        let fj = phi[j] + dot(col, &phi[..j]);
        f[j] = fj;
        v[j] = d[j] * fj;
        alpha = alpha + fj * v[j];
        al[j + 1] = alpha;
    }
    for (r, &a) in ra[..=n].iter_mut().zip(al.iter()) {
        *r = T::one() / a;
    }
    alpha - lambda
}

/// Pass 2: updates `U`, `D` and the unnormalized gain `k` (see the module docs).
/// `ra` holds `α_0 … α_n` then `1/α_0 … 1/α_n`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn ud_pass2<T: Scalar>(
    n: usize,
    u: &mut Mat<T>,
    d: &mut [T],
    f: &[T],
    v: &[T],
    ra: &[T],
    inv_lambda: T,
    k: &mut [T],
) {
    let (al, ra) = ra.split_at(n + 1);
    for j in 0..n {
        let (fj, vj) = (f[j], v[j]);
        // D_j ← D_j α_{j−1}/(α_j λ), in 0-based indices α_j/α_{j+1}
        d[j] = d[j] * (al[j] * ra[j + 1]) * inv_lambda;
        let mu = -fj * ra[j];
        let col = &mut u.col_as_slice_mut(j)[..j];
        for (uij, ki) in col.iter_mut().zip(&mut k[..j]) {
            let old = *uij;
            *uij = old + mu * *ki;
            *ki = *ki + old * vj;
        }
        k[j] = vj;
    }
}

/// Both passes with a compile-time `n` (`N`), so the triangular loops unroll.
#[allow(clippy::too_many_arguments)]
fn ud_fixed<T: Scalar, const N: usize>(
    u: &mut Mat<T>,
    d: &mut [T],
    phi: &[T],
    lambda: T,
    f: &mut [T],
    v: &mut [T],
    ra: &mut [T],
    k: &mut [T],
) -> Option<T> {
    let r = ud_pass1(N, u, d, phi, lambda, f, v, ra);
    if !r.is_finite() {
        return None;
    }
    ud_pass2(N, u, d, f, v, ra, T::one() / lambda, k);
    Some(ra[2 * N + 1])
}

#[allow(clippy::too_many_arguments)]
fn ud_dyn<T: Scalar>(
    u: &mut Mat<T>,
    d: &mut [T],
    phi: &[T],
    lambda: T,
    f: &mut [T],
    v: &mut [T],
    ra: &mut [T],
    k: &mut [T],
) -> Option<T> {
    let n = phi.len();
    let r = ud_pass1(n, u, d, phi, lambda, f, v, ra);
    if !r.is_finite() {
        return None;
    }
    ud_pass2(n, u, d, f, v, ra, T::one() / lambda, k);
    Some(ra[2 * n + 1])
}

impl<T: Scalar> UdRls<T> {
    /// A builder for `n` parameters; see [`UdRlsBuilder`].
    pub fn builder(n: usize) -> UdRlsBuilder<T> {
        UdRlsBuilder {
            n,
            prior: Prior::new(),
            projection: None,
        }
    }

    /// The forgetting factor `λ`.
    pub fn forgetting_factor(&self) -> T {
        self.lambda
    }

    /// The diagonal factor `D` (every element positive).
    pub fn d(&self) -> &[T] {
        &self.d
    }

    /// The unit upper triangular factor `U`, a read-only view.
    pub fn u(&self) -> crate::MatrixView<'_, T> {
        crate::MatrixView::new(&self.u)
    }

    fn trace(&self) -> T {
        // trace(U D Uᵀ) = Σ_j d_j Σ_{i≤j} U_ij²
        let mut t = T::zero();
        for (j, &dj) in self.d.iter().enumerate() {
            let col = &self.u.col_as_slice(j)[..j];
            t = t + dj * (T::one() + dot(col, col));
        }
        t
    }
}

impl<T: Scalar> Estimator<T> for UdRls<T> {
    type Error = RlsError;

    /// One Bierman step; see the [module docs](crate::ud).
    ///
    /// # Errors
    ///
    /// [`RlsError::DimensionMismatch`], [`RlsError::NonFiniteSample`], or
    /// [`RlsError::NumericalFailure`] if `φᵀPφ` is not finite; the state is
    /// then unchanged.
    fn update(&mut self, phi: &[T], y: T) -> Result<T, RlsError> {
        let n = self.theta.len();
        let eps = match kernel::begin_step(&self.theta, phi, y, self.adapting, &mut self.diag)? {
            kernel::Begin::Frozen(eps) => return Ok(eps),
            kernel::Begin::Adapt(eps) => eps,
        };
        let lambda = self.lambda;
        let Some(inv) = crate::kernel::dispatch!(
            n,
            ud_fixed,
            ud_dyn,
            (
                &mut self.u,
                &mut self.d,
                phi,
                lambda,
                &mut self.f,
                &mut self.v,
                &mut self.ra,
                &mut self.k
            )
        ) else {
            return Err(RlsError::NumericalFailure {
                reason: "phi'P phi is not finite",
            });
        };
        let r = dot(&self.f, &self.v);
        if self.projection.is_some() {
            self.prev.copy_from_slice(&self.theta);
        }
        let mut step_norm2 = T::zero();
        for (t, &k) in self.theta.iter_mut().zip(&self.k) {
            let d = k * inv * eps;
            *t = *t + d;
            step_norm2 = step_norm2 + d * d;
        }
        let mut projected = false;
        if let Some(set) = &self.projection {
            (projected, step_norm2) = set.after_step(&mut self.theta, &self.prev, step_norm2);
        }
        self.samples += 1;
        let d = &mut self.diag;
        d.samples = self.samples;
        d.a_priori_error = eps;
        d.a_posteriori_error = y - dot(&self.theta, phi);
        d.delta_theta_norm = step_norm2.sqrt();
        d.excitation = Some(r);
        d.forgetting_factor = Some(lambda);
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
        self.d.copy_from_slice(&self.d0);
        for j in 0..self.u.ncols() {
            self.u
                .col_as_slice_mut(j)
                .copy_from_slice(self.u0.col_as_slice(j));
        }
        self.samples = 0;
        self.diag = Diagnostics::new();
    }
    fn diagnostics(&self) -> Diagnostics<T> {
        let mut d = self.diag;
        d.trace_p = Some(self.trace());
        d.forgetting_factor = Some(self.lambda);
        d
    }
    crate::kernel::exact_weighted_update!();
}

impl<T: Scalar> Covariance<T> for UdRls<T> {
    /// `P = U D Uᵀ`, evaluated on the upper triangle and mirrored.
    ///
    /// # Panics
    ///
    /// If `out.len() != n²`.
    fn covariance(&self, out: &mut [T]) {
        let n = self.theta.len();
        assert_eq!(out.len(), n * n, "covariance output must hold n² values");
        for i in 0..n {
            for j in i..n {
                // P_ij = Σ_{k ≥ j} U_ik D_k U_jk
                let mut s = T::zero();
                for k in j..n {
                    let col = self.u.col_as_slice(k);
                    s = s + col[i] * self.d[k] * col[j];
                }
                out[i * n + j] = s;
                out[j * n + i] = s;
            }
        }
    }
}

impl<T: Scalar> Freeze<T> for UdRls<T> {
    fn set_adaptation(&mut self, enabled: bool) {
        self.adapting = enabled;
    }

    fn adaptation_enabled(&self) -> bool {
        self.adapting
    }
}

/// `λ`, changeable between updates; [`reset`](Estimator::reset) keeps it.
impl<T: Scalar> selftune_core::Forgetting<T> for UdRls<T> {
    fn forgetting_factor(&self) -> T {
        self.lambda
    }

    /// # Errors
    ///
    /// [`RlsError::InvalidForgettingFactor`] outside `(0, 1]`.
    fn set_forgetting_factor(&mut self, lambda: T) -> Result<(), RlsError> {
        RlsError::check_forgetting(lambda)?;
        self.lambda = lambda;
        Ok(())
    }
}
