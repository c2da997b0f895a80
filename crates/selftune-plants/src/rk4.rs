//! The one fixed-step classical Runge–Kutta integrator of every continuous plant.
//!
//! ```text
//! k1 = f(x, u)            k2 = f(x + h/2·k1, u)
//! k3 = f(x + h/2·k2, u)   k4 = f(x + h·k3, u)
//! x ← x + h/6·(k1 + 2k2 + 2k3 + k4),
//! ```
//!
//! [`rk4_step`] is the step on fixed arrays (the DWIG's hot loop and [`Rk4`]
//! both call it); [`substeps`] splits a hold interval `dt` into `⌈dt/h⌉` equal
//! steps; [`Rk4`] wraps a [`ContinuousPlant`] into a sampled plant.

use selftune_core::{Exogenous, IntegrationStep, Plant, PlantErrorKind, Scalar, SteadyState};

use crate::{ContinuousPlant, Equilibrium};

/// One classical RK4 step of `dx/dt = f(x)` from `x` over `h` (the input held
/// constant is captured by `f`).
///
/// The stages live on the stack and `f` is inlined: for a const `N` this is
/// the code a hand-written step gives.
///
/// # Examples
///
/// ```
/// use selftune_plants::rk4_step;
///
/// let mut x = [1.0];
/// for _ in 0..100 { rk4_step(|x: &[f64; 1], dx: &mut [f64; 1]| dx[0] = -x[0], &mut x, 0.01); }
/// assert!((x[0] - (-1.0f64).exp()).abs() < 1e-9);
/// ```
#[inline(always)]
pub fn rk4_step<T: Scalar, const N: usize>(f: impl Fn(&[T; N], &mut [T; N]), x: &mut [T; N], h: T) {
    let two = T::one() + T::one();
    let half = h / two;
    let (mut k1, mut k2, mut k3, mut k4) = (
        [T::zero(); N],
        [T::zero(); N],
        [T::zero(); N],
        [T::zero(); N],
    );
    f(x, &mut k1);
    let t: [T; N] = core::array::from_fn(|i| x[i] + half * k1[i]);
    f(&t, &mut k2);
    let t: [T; N] = core::array::from_fn(|i| x[i] + half * k2[i]);
    f(&t, &mut k3);
    let t: [T; N] = core::array::from_fn(|i| x[i] + h * k3[i]);
    f(&t, &mut k4);
    let sixth = h / (two + two + two);
    for i in 0..N {
        x[i] = x[i] + sixth * (k1[i] + two * (k2[i] + k3[i]) + k4[i]);
    }
}

/// Splits a hold interval `dt` into `n = ⌈dt/h⌉` equal steps of at most `h`
/// (with a relative slack of 1e-9, so `dt = 100·h` gives exactly 100 steps).
///
/// Returns `(n, dt/n)`, or `None` if `dt` or `h` is not positive and finite.
///
/// # Examples
///
/// ```
/// use selftune_plants::substeps;
///
/// assert_eq!(substeps(0.01, 1e-4), Some((100, 0.01 / 100.0)));
/// assert_eq!(substeps(0.01, 0.0), None);
/// ```
pub fn substeps<T: Scalar>(dt: T, h: T) -> Option<(usize, T)> {
    let ok = |v: T| v > T::zero() && v.is_finite();
    if !ok(dt) || !ok(h) {
        return None;
    }
    let slack = T::from(1e-9).unwrap_or_else(T::epsilon);
    let n = (dt / h - slack).ceil().max(T::one());
    let n_usize = n.to_usize()?;
    Some((n_usize, dt / n))
}

/// A [`ContinuousPlant`] with `N` states integrated by fixed-step classical RK4.
///
/// # Examples
///
/// ```
/// use selftune_core::{Plant, PlantErrorKind};
/// use selftune_plants::{ContinuousPlant, Rk4};
///
/// /// A double integrator, position measured.
/// struct Cart;
/// impl ContinuousPlant<f64, 2> for Cart {
///     type Error = PlantErrorKind;
///     fn derivative(&self, x: &[f64; 2], u: f64, dx: &mut [f64; 2]) { dx[0] = x[1]; dx[1] = u; }
///     fn output(&self, x: &[f64; 2], _u: f64) -> f64 { x[0] }
///     fn outputs(&self, x: &[f64; 2], _u: f64, out: &mut [f64]) { out.copy_from_slice(x); }
///     fn output_names(&self) -> &[&'static str] { &["position", "velocity"] }
/// }
///
/// let mut p = Rk4::new(Cart, [0.0, 0.0], 1e-3).unwrap();
/// p.step(1.0, 1.0).unwrap(); // x = t²/2 exactly for RK4
/// assert!((p.output() - 0.5).abs() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct Rk4<P, T, const N: usize> {
    model: P,
    x: [T; N],
    u: T,
    h: T,
}

impl<P: ContinuousPlant<T, N>, T: Scalar, const N: usize> Rk4<P, T, N> {
    /// Wraps `model` with the initial state `x0` and the internal step `h`.
    ///
    /// # Errors
    ///
    /// [`PlantErrorKind::InvalidStep`] for an `h` that is not positive and
    /// finite; [`PlantErrorKind::InvalidValue`] for a non-finite `x0`.
    pub fn new(model: P, x0: [T; N], h: T) -> Result<Self, PlantErrorKind> {
        if !(h > T::zero() && h.is_finite()) {
            return Err(PlantErrorKind::InvalidStep);
        }
        if x0.iter().any(|v| !v.is_finite()) {
            return Err(PlantErrorKind::InvalidValue);
        }
        Ok(Self {
            model,
            x: x0,
            u: T::zero(),
            h,
        })
    }

    /// The model.
    pub fn model(&self) -> &P {
        &self.model
    }

    /// The state.
    pub fn state(&self) -> &[T; N] {
        &self.x
    }

    /// Replaces the state.
    ///
    /// # Errors
    ///
    /// [`PlantErrorKind::InvalidValue`] for a non-finite state.
    pub fn set_state(&mut self, x: [T; N]) -> Result<(), PlantErrorKind> {
        if x.iter().any(|v| !v.is_finite()) {
            return Err(PlantErrorKind::InvalidValue);
        }
        self.x = x;
        Ok(())
    }

    /// The input held during the last step.
    pub fn last_input(&self) -> T {
        self.u
    }
}

impl<P: ContinuousPlant<T, N>, T: Scalar, const N: usize> Plant<T> for Rk4<P, T, N> {
    type Error = PlantErrorKind;

    fn step(&mut self, u: T, dt: T) -> Result<(), PlantErrorKind> {
        self.model.check_input(u)?;
        let (n, h) = substeps(dt, self.h).ok_or(PlantErrorKind::InvalidStep)?;
        let mut x = self.x;
        let model = &self.model;
        for _ in 0..n {
            rk4_step(|x, dx| model.derivative(x, u, dx), &mut x, h);
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(PlantErrorKind::NonFiniteState);
        }
        self.x = x;
        self.u = u;
        Ok(())
    }

    fn output(&self) -> T {
        self.model.output(&self.x, self.u)
    }

    fn outputs(&self, out: &mut [T]) {
        self.model.outputs(&self.x, self.u, out)
    }

    fn output_names(&self) -> &[&'static str] {
        self.model.output_names()
    }

    fn controlled_output(&self) -> usize {
        self.model.controlled_output()
    }

    fn integration_step(&self) -> Option<T> {
        Some(self.h)
    }
}

impl<P: ContinuousPlant<T, N>, T: Scalar, const N: usize> Exogenous<T> for Rk4<P, T, N> {
    fn exogenous_names(&self) -> &[&'static str] {
        self.model.exogenous_names()
    }

    fn exogenous(&self, name: &str) -> Result<T, PlantErrorKind> {
        self.model.exogenous(name)
    }

    fn set_exogenous(&mut self, name: &str, value: T) -> Result<(), PlantErrorKind> {
        self.model.set_exogenous(name, value)
    }
}

impl<P: ContinuousPlant<T, N>, T: Scalar, const N: usize> IntegrationStep<T> for Rk4<P, T, N> {
    fn set_integration_step(&mut self, h: T) -> Result<(), PlantErrorKind> {
        if !(h > T::zero() && h.is_finite()) {
            return Err(PlantErrorKind::InvalidStep);
        }
        self.h = h;
        Ok(())
    }
}

impl<P, T, const N: usize> SteadyState<T> for Rk4<P, T, N>
where
    P: Equilibrium<T, N>,
    P::Error: Into<PlantErrorKind>,
    T: Scalar,
{
    fn initialize_steady_state(&mut self, u: T) -> Result<(), PlantErrorKind> {
        self.model.check_input(u)?;
        let mut x = self.x;
        self.model.equilibrium(u, &mut x).map_err(Into::into)?;
        self.set_state(x)?;
        self.u = u;
        Ok(())
    }

    fn steady_input(&self, y: T) -> Result<T, PlantErrorKind> {
        self.model.steady_input(y).map_err(Into::into)
    }
}
