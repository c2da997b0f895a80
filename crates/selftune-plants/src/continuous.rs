//! Continuous-time models `dx/dt = f(x, u)` that [`Rk4`](crate::Rk4) turns into plants.

use selftune_core::{PlantError, PlantErrorKind, Scalar};

/// A continuous-time model `dx/dt = f(x, u)` with `N` states and outputs `y = g(x, u)`.
///
/// [`Rk4`](crate::Rk4) turns it into a [`Plant`](selftune_core::Plant) (and an
/// [`Exogenous`](selftune_core::Exogenous) one: the signal methods default to
/// none). The state is a fixed array, so the integrator's stages stay on the
/// stack and inline into the model's right-hand side.
pub trait ContinuousPlant<T: Scalar, const N: usize> {
    /// The error the equilibrium solver returns.
    type Error: PlantError;

    /// Writes `f(x, u)` into `dx`.
    fn derivative(&self, x: &[T; N], u: T, dx: &mut [T; N]);

    /// The controlled output `g(x, u)[controlled]`.
    fn output(&self, x: &[T; N], u: T) -> T;

    /// Writes every output `g(x, u)` into `out`.
    fn outputs(&self, x: &[T; N], u: T, out: &mut [T]);

    /// The names of the outputs.
    fn output_names(&self) -> &[&'static str];

    /// The index of the controlled output; 0 by default.
    fn controlled_output(&self) -> usize {
        0
    }

    /// Checks an input before it is held.
    ///
    /// # Errors
    ///
    /// The default refuses a non-finite `u` with [`PlantErrorKind::InvalidInput`].
    fn check_input(&self, u: T) -> Result<(), PlantErrorKind> {
        if u.is_finite() {
            Ok(())
        } else {
            Err(PlantErrorKind::InvalidInput)
        }
    }

    /// The names of the exogenous signals; none by default.
    fn exogenous_names(&self) -> &[&'static str] {
        &[]
    }

    /// The value of an exogenous signal.
    ///
    /// # Errors
    ///
    /// [`PlantErrorKind::UnknownSignal`] for a name not in
    /// [`exogenous_names`](Self::exogenous_names) (every name by default).
    fn exogenous(&self, name: &str) -> Result<T, PlantErrorKind> {
        let _ = name;
        Err(PlantErrorKind::UnknownSignal)
    }

    /// Changes an exogenous signal.
    ///
    /// # Errors
    ///
    /// [`PlantErrorKind::UnknownSignal`] for an unknown name (every name by
    /// default), [`PlantErrorKind::InvalidValue`] for a value out of range.
    fn set_exogenous(&mut self, name: &str, value: T) -> Result<(), PlantErrorKind> {
        let _ = (name, value);
        Err(PlantErrorKind::UnknownSignal)
    }
}

/// A continuous model with a computable equilibrium, so [`Rk4`](crate::Rk4)
/// implements [`SteadyState`](selftune_core::SteadyState).
pub trait Equilibrium<T: Scalar, const N: usize>: ContinuousPlant<T, N> {
    /// Writes the equilibrium state for the constant input `u` into `x`.
    ///
    /// # Errors
    ///
    /// No stable equilibrium exists for `u`.
    fn equilibrium(&self, u: T, x: &mut [T; N]) -> Result<(), Self::Error>;

    /// The constant input whose equilibrium has the controlled output `y`.
    ///
    /// # Errors
    ///
    /// The output is unreachable.
    fn steady_input(&self, y: T) -> Result<T, Self::Error>;
}
