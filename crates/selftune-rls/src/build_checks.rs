//! The checks and resolutions every estimator builder shares: the one
//! [`Prior`] (`λ`, `θ₀`, `P₀` as given to the setters, resolved and
//! validated in one place) with its setters [`prior_setters!`], the
//! forgetting factor from a value or a time constant (`λ = 1 − Ts/τ`), the
//! initial parameters `θ₀` from a vector or from initial polynomials
//! (MATLAB's `InitialA`/`InitialB`/`InitialC`), non-negative options, and a
//! fresh estimator's diagnostics (`tr P₀`, `λ`).

use alloc::vec;
use alloc::vec::Vec;
use faer::Mat;
use selftune_core::{ArxOrders, ConfigError, Diagnostics, Scalar};

use crate::covariance::InitialCovariance;
use crate::defaults;
use crate::kernel::{from_f64, to_f64, trace};
use crate::BuildError;

/// The prior of an estimator builder as its setters left it: the forgetting
/// factor `λ`, the initial estimate `θ₀` and the initial covariance `P₀`.
///
/// RLS, UD, Kalman (without `λ`: its `λ` stays the default 1, never read)
/// and, through their inner RLS builder, ELS, RML, OE and BJ take all three;
/// the sliding window takes `θ₀` only (its regularizing prior covariance is
/// its own). The defaults are the [table of defaults](crate::defaults)':
/// `λ = 1`, `θ₀ = 0`, `P₀ = 10⁴·I`.
#[derive(Debug, Clone)]
pub(crate) struct Prior<T> {
    pub(crate) lambda: LambdaSpec<T>,
    pub(crate) theta0: Theta0<T>,
    pub(crate) p0: InitialCovariance<T>,
}

/// A [`Prior`] resolved and validated for `n` parameters.
pub(crate) struct ResolvedPrior<T: Scalar> {
    pub(crate) lambda: T,
    pub(crate) theta0: Vec<T>,
    pub(crate) p0: Mat<T>,
}

impl<T: Scalar> Prior<T> {
    /// The defaults: `λ` = [`defaults::FORGETTING_FACTOR`], `θ₀ = 0`,
    /// `P₀ = α·I` with `α` = [`defaults::INITIAL_COVARIANCE_SCALE`].
    pub(crate) fn new() -> Self {
        Self {
            lambda: LambdaSpec::Value(from_f64(defaults::FORGETTING_FACTOR)),
            theta0: None,
            p0: InitialCovariance::Scalar(from_f64(defaults::INITIAL_COVARIANCE_SCALE)),
        }
    }

    /// `θ₀` validated for `n` parameters (zeros if none was given).
    pub(crate) fn theta0(&self, n: usize) -> Result<Vec<T>, BuildError> {
        resolve_theta0(self.theta0.as_ref(), n)
    }

    /// `λ`, `θ₀` and `P₀` validated for `n` parameters, in that order (the
    /// first error found is the one reported).
    pub(crate) fn resolve(&self, n: usize) -> Result<ResolvedPrior<T>, BuildError> {
        let lambda = resolve_lambda(self.lambda)?;
        let theta0 = self.theta0(n)?;
        let p0 = self.p0.build(n, "initial_covariance")?;
        Ok(ResolvedPrior { lambda, theta0, p0 })
    }
}

/// The setters of a builder's [`Prior`] at the field path given (`prior`, or
/// `rls.prior` for a builder around an [`RlsBuilder`](crate::RlsBuilder)),
/// written once for every builder; each group is one call inside the
/// builder's `impl`:
///
/// - `forgetting: path`: `forgetting_factor`, `forgetting_time_constant`;
/// - `initial_parameters: path` (optionally `, "more doc"`):
///   `initial_parameters`, `initial_polynomials`;
/// - `initial_covariance: path`: `initial_covariance_scalar`,
///   `initial_covariance_diagonal`, `initial_covariance`;
/// - `polynomials_into: field`: `initial_polynomials` alone, into a
///   `Theta0<T>` field (the normalized gradient's own `θ₀`).
macro_rules! prior_setters {
    (forgetting: $($f:ident).+) => {
        /// The forgetting factor `λ ∈ (0, 1]` (`1`, the default: no
        /// forgetting). The memory is about `1/(1 − λ)` samples.
        pub fn forgetting_factor(mut self, lambda: T) -> Self {
            self.$($f).+.lambda = crate::build_checks::LambdaSpec::Value(lambda);
            self
        }

        /// The forgetting factor from a time constant: `λ = 1 − Ts/τ`
        /// (`0 < Ts < τ`), a memory of about `τ` seconds.
        pub fn forgetting_time_constant(mut self, sample_time: T, time_constant: T) -> Self {
            self.$($f).+.lambda = crate::build_checks::LambdaSpec::TimeConstant {
                sample_time,
                time_constant,
            };
            self
        }
    };
    (initial_parameters: $($f:ident).+ $(, $more:literal)?) => {
        /// The initial estimate `θ₀` (one finite entry per parameter; default
        /// zeros). Replaces an earlier `initial_polynomials`.
        $(#[doc = ""] #[doc = $more])?
        pub fn initial_parameters(mut self, theta0: &[T]) -> Self {
            self.$($f).+.theta0 = Some(Ok(theta0.to_vec()));
            self
        }

        crate::build_checks::prior_setters!(polynomials_into: $($f).+.theta0);
    };
    (polynomials_into: $($f:ident).+) => {
        /// The initial estimate `θ₀` from polynomials, as MATLAB's
        /// `InitialA`, `InitialB` (one row per input, without its `nk`
        /// leading zeros) and `InitialC`: `a = [a1 … a_na]`, `b[i]` of
        /// length `nb_i`, `c = [c1 … c_nc]` (empty for ARX), the constant 0;
        /// laid out by [`ArxOrders::assemble_theta`](selftune_core::ArxOrders::assemble_theta).
        /// `orders` are normally the estimator's own. Replaces an earlier
        /// `initial_parameters`.
        ///
        /// `build` reports a polynomial of the wrong length
        /// ([`BuildError::LengthMismatch`](crate::BuildError::LengthMismatch)
        /// naming `a`, `b`, `b_i` or `c`), a non-finite one
        /// ([`BuildError::NonFinite`](crate::BuildError::NonFinite)), and
        /// orders whose `n_parameters()` is not the estimator's `n`
        /// (`LengthMismatch` naming `initial_parameters`).
        pub fn initial_polynomials(
            mut self,
            orders: selftune_core::ArxOrders,
            a: &[T],
            b: &[&[T]],
            c: &[T],
        ) -> Self {
            self.$($f).+ = Some(crate::build_checks::theta0_from_polynomials(
                orders, a, b, c,
            ));
            self
        }
    };
    (initial_covariance: $($f:ident).+) => {
        /// `P₀ = α·I` with `α > 0` (default `α` =
        /// [`INITIAL_COVARIANCE_SCALE`](crate::defaults::INITIAL_COVARIANCE_SCALE)).
        pub fn initial_covariance_scalar(mut self, alpha: T) -> Self {
            self.$($f).+.p0 = crate::covariance::InitialCovariance::Scalar(alpha);
            self
        }

        /// `P₀ = diag(d)` with every `dᵢ > 0`.
        pub fn initial_covariance_diagonal(mut self, d: &[T]) -> Self {
            self.$($f).+.p0 = crate::covariance::InitialCovariance::Diagonal(d.to_vec());
            self
        }

        /// A full `P₀`, row-major `n × n`, symmetric positive definite
        /// (checked by a faer Cholesky factorization).
        pub fn initial_covariance(mut self, p0_row_major: &[T]) -> Self {
            self.$($f).+.p0 = crate::covariance::InitialCovariance::Full(p0_row_major.to_vec());
            self
        }
    };
}
pub(crate) use prior_setters;

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum LambdaSpec<T> {
    Value(T),
    TimeConstant { sample_time: T, time_constant: T },
}

/// Resolves and validates a forgetting factor.
pub(crate) fn resolve_lambda<T: Scalar>(spec: LambdaSpec<T>) -> Result<T, BuildError> {
    let lambda = match spec {
        LambdaSpec::Value(l) => l,
        LambdaSpec::TimeConstant {
            sample_time,
            time_constant,
        } => {
            let ok = sample_time.is_finite()
                && time_constant.is_finite()
                && sample_time > T::zero()
                && time_constant > sample_time;
            if !ok {
                return Err(BuildError::InvalidTimeConstant {
                    sample_time: to_f64(sample_time),
                    time_constant: to_f64(time_constant),
                });
            }
            T::one() - sample_time / time_constant
        }
    };
    if !(lambda > T::zero() && lambda <= T::one()) {
        return Err(BuildError::InvalidForgettingFactor {
            value: to_f64(lambda),
        });
    }
    Ok(lambda)
}

/// A builder's `θ₀` as given: by `initial_parameters` (`Ok`), or by
/// `initial_polynomials` (its assembly's result, reported by `build`).
pub(crate) type Theta0<T> = Option<Result<Vec<T>, BuildError>>;

/// `θ₀` from `A₀`, one `B₀` per input and `C₀` ([`ArxOrders::assemble_theta`],
/// bias 0), its errors as [`BuildError`]s naming `initial_polynomials`' fields.
pub(crate) fn theta0_from_polynomials<T: Scalar>(
    orders: ArxOrders,
    a: &[T],
    b: &[&[T]],
    c: &[T],
) -> Result<Vec<T>, BuildError> {
    let mut theta = vec![T::zero(); orders.n_parameters()];
    orders
        .assemble_theta(a, b, c, T::zero(), &mut theta)
        .map_err(|e| match e {
            ConfigError::LengthMismatch {
                field,
                expected,
                found,
            } => BuildError::LengthMismatch {
                field,
                expected,
                found,
            },
            ConfigError::NonFinite { field } => BuildError::NonFinite { field },
            _ => BuildError::InvalidOption {
                field: "initial_polynomials",
                reason: "the polynomials do not fit the orders",
            },
        })?;
    Ok(theta)
}

/// The `initial_polynomials` setter of a builder with a `theta0: Theta0<T>`
/// field of its own (the normalized gradient's): [`prior_setters!`]'s.
macro_rules! initial_polynomials_setter {
    () => {
        crate::build_checks::prior_setters!(polynomials_into: theta0);
    };
}
pub(crate) use initial_polynomials_setter;

/// Validates `θ₀` (or zeros).
pub(crate) fn resolve_theta0<T: Scalar>(
    theta0: Option<&Result<Vec<T>, BuildError>>,
    n: usize,
) -> Result<Vec<T>, BuildError> {
    match theta0 {
        None => Ok(vec![T::zero(); n]),
        Some(Err(e)) => Err(e.clone()),
        Some(Ok(t)) => {
            crate::covariance::check_len("initial_parameters", n, t.len())?;
            if t.iter().any(|v| !v.is_finite()) {
                return Err(BuildError::NonFinite {
                    field: "initial_parameters",
                });
            }
            Ok(t.clone())
        }
    }
}

/// Validates an optional non-negative scalar option.
pub(crate) fn check_nonneg<T: Scalar>(v: T, field: &'static str) -> Result<(), BuildError> {
    if !v.is_finite() {
        return Err(BuildError::NonFinite { field });
    }
    if v < T::zero() {
        return Err(BuildError::InvalidOption {
            field,
            reason: "must be non-negative",
        });
    }
    Ok(())
}

/// Diagnostics of a fresh estimator.
pub(crate) fn fresh_diagnostics<T: Scalar>(p: &Mat<T>, lambda: Option<T>) -> Diagnostics<T> {
    let mut d = Diagnostics::new();
    d.trace_p = Some(trace(p));
    d.forgetting_factor = lambda;
    d
}
