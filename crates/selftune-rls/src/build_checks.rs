//! The checks and resolutions every estimator builder shares: the forgetting
//! factor from a value or a time constant (`λ = exp(−Ts/T_f)`), the initial
//! parameters `θ₀` from a vector or from initial polynomials (MATLAB's
//! `InitialA`/`InitialB`/`InitialC`), non-negative options, and a fresh
//! estimator's diagnostics (`tr P₀`, `λ`).

use alloc::vec;
use alloc::vec::Vec;
use faer::Mat;
use selftune_core::{ArxOrders, ConfigError, Diagnostics, Scalar};

use crate::kernel::{to_f64, trace};
use crate::BuildError;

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

/// The `initial_polynomials` setter of a builder with a `theta0: Theta0<T>` field.
macro_rules! initial_polynomials_setter {
    () => {
        /// The initial estimate `θ₀` from polynomials, as MATLAB's
        /// `InitialA`, `InitialB` (one row per input, without its `nk`
        /// leading zeros) and `InitialC`: `a = [a1 … a_na]`, `b[i]` of
        /// length `nb_i`, `c = [c1 … c_nc]` (empty for ARX), the constant 0;
        /// laid out by [`ArxOrders::assemble_theta`](selftune_core::ArxOrders::assemble_theta).
        /// Replaces an earlier `initial_parameters`.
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
            self.theta0 = Some(crate::build_checks::theta0_from_polynomials(
                orders, a, b, c,
            ));
            self
        }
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
