//! Plants: sampled processes a loop drives, and continuous-time models an
//! integrator turns into one.
//!
//! A [`Plant`] is advanced with a zero-order hold: [`Plant::step`] holds the
//! input `u` constant over an interval `dt` and integrates the plant over it
//! with the plant's own internal step. Outputs are read into a caller's slice;
//! one of them is the *controlled output* the loop measures.
//!
//! Exogenous signals (disturbances and operating conditions such as the DWIG's
//! `mechanical_torque` and `consumer_resistance`) are read and changed by name,
//! so a scenario file can schedule them without knowing the plant's type.
//!
//! A [`ContinuousPlant`] gives only `dx/dt = f(x, u)`; [`Rk4`] integrates it
//! with the classical fourth-order Runge–Kutta method at a fixed step,
//!
//! ```text
//! k1 = f(x, u)            k2 = f(x + h/2·k1, u)
//! k3 = f(x + h/2·k2, u)   k4 = f(x + h·k3, u)
//! x ← x + h/6·(k1 + 2k2 + 2k3 + k4),
//! ```
//!
//! splitting each hold interval `dt` into `⌈dt/h⌉` equal steps.

use crate::Scalar;

/// The error a [`Plant`] returns.
pub trait PlantError: core::fmt::Debug {
    /// The kind of error, for generic code.
    fn kind(&self) -> PlantErrorKind;
}

/// What went wrong in a plant, independent of the implementation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum PlantErrorKind {
    /// No signal of that name.
    UnknownSignal,
    /// A signal or parameter value is out of its range (or not finite).
    InvalidValue,
    /// The input is out of the plant's range (or not finite).
    InvalidInput,
    /// The hold interval or the integration step is not positive and finite.
    InvalidStep,
    /// The state became non-finite: the integration diverged.
    NonFiniteState,
    /// The operation is not supported by this plant.
    Unsupported,
    /// Another error.
    Other,
}

impl PlantError for core::convert::Infallible {
    fn kind(&self) -> PlantErrorKind {
        match *self {}
    }
}

impl PlantError for PlantErrorKind {
    fn kind(&self) -> PlantErrorKind {
        *self
    }
}

impl core::fmt::Display for PlantErrorKind {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            PlantErrorKind::UnknownSignal => "unknown signal",
            PlantErrorKind::InvalidValue => "invalid value",
            PlantErrorKind::InvalidInput => "invalid input",
            PlantErrorKind::InvalidStep => "step must be positive and finite",
            PlantErrorKind::NonFiniteState => "the state became non-finite",
            PlantErrorKind::Unsupported => "not supported by this plant",
            PlantErrorKind::Other => "plant error",
        })
    }
}

impl core::error::Error for PlantErrorKind {}

/// A sampled process driven with a zero-order hold.
///
/// Required: [`step`](Self::step), [`output`](Self::output),
/// [`outputs`](Self::outputs) and [`output_names`](Self::output_names). Plants
/// with exogenous signals override the signal methods; the defaults report no
/// signal.
///
/// # Contract
///
/// - `step` with a non-finite or out-of-range `u`, or a `dt` that is not
///   positive and finite, returns an error and leaves the state untouched.
/// - `output()` equals `outputs()[controlled_output()]`.
/// - `step` does not allocate.
///
/// # Examples
///
/// A first-order lag `τ·dy/dt = K·u − y`, solved exactly over each interval:
///
/// ```
/// use selftune_core::{Plant, PlantErrorKind};
///
/// struct Lag { y: f64, tau: f64, gain: f64 }
/// impl Plant for Lag {
///     type Error = PlantErrorKind;
///     fn step(&mut self, u: f64, dt: f64) -> Result<(), Self::Error> {
///         if !u.is_finite() { return Err(PlantErrorKind::InvalidInput); }
///         if !(dt > 0.0 && dt.is_finite()) { return Err(PlantErrorKind::InvalidStep); }
///         let a = (-dt / self.tau).exp();
///         self.y = a * self.y + (1.0 - a) * self.gain * u;
///         Ok(())
///     }
///     fn output(&self) -> f64 { self.y }
///     fn outputs(&self, out: &mut [f64]) { out[0] = self.y; }
///     fn output_names(&self) -> &[&'static str] { &["y"] }
/// }
///
/// let mut p = Lag { y: 0.0, tau: 1.0, gain: 2.0 };
/// for _ in 0..1000 { p.step(1.0, 0.01).unwrap(); }
/// assert!((p.output() - 2.0 * (1.0 - (-10.0f64).exp())).abs() < 1e-12);
/// assert_eq!(p.step(f64::NAN, 0.01), Err(PlantErrorKind::InvalidInput));
/// ```
pub trait Plant<T: Scalar = f64> {
    /// The error `step` and the signal setters return.
    type Error: PlantError;

    /// Holds `u` over `dt` seconds and advances the plant.
    ///
    /// # Errors
    ///
    /// A non-finite or out-of-range input ([`PlantErrorKind::InvalidInput`]), a
    /// bad `dt` ([`PlantErrorKind::InvalidStep`]), or a diverged integration
    /// ([`PlantErrorKind::NonFiniteState`]).
    fn step(&mut self, u: T, dt: T) -> Result<(), Self::Error>;

    /// The controlled output (what the loop's sensor reports).
    fn output(&self) -> T;

    /// Writes every output into `out`, in the order of
    /// [`output_names`](Self::output_names).
    ///
    /// # Panics
    ///
    /// Implementations may panic if `out.len() != self.n_outputs()`.
    fn outputs(&self, out: &mut [T]);

    /// The names of the outputs (for example `terminal_voltage`, `speed_rpm`).
    fn output_names(&self) -> &[&'static str];

    /// The number of outputs.
    fn n_outputs(&self) -> usize {
        self.output_names().len()
    }

    /// The index of the controlled output in [`output_names`](Self::output_names); 0 by default.
    fn controlled_output(&self) -> usize {
        0
    }

    /// The name of the (single) input; `"u"` by default.
    fn input_name(&self) -> &'static str {
        "u"
    }

    /// The names of the exogenous signals that can be read and changed during a run.
    fn exogenous_names(&self) -> &[&'static str] {
        &[]
    }

    /// The value of an exogenous signal.
    ///
    /// # Errors
    ///
    /// [`PlantErrorKind::UnknownSignal`] for a name not in
    /// [`exogenous_names`](Self::exogenous_names) (the default for every name).
    fn exogenous(&self, name: &str) -> Result<T, PlantErrorKind> {
        let _ = name;
        Err(PlantErrorKind::UnknownSignal)
    }

    /// Changes an exogenous signal; it takes effect from the next `step`.
    ///
    /// # Errors
    ///
    /// [`PlantErrorKind::UnknownSignal`] for an unknown name,
    /// [`PlantErrorKind::InvalidValue`] for a value out of range or not finite.
    fn set_exogenous(&mut self, name: &str, value: T) -> Result<(), PlantErrorKind> {
        let _ = (name, value);
        Err(PlantErrorKind::UnknownSignal)
    }

    /// The internal integration step, `None` for a plant solved exactly.
    fn integration_step(&self) -> Option<T> {
        None
    }

    /// Changes the internal integration step.
    ///
    /// # Errors
    ///
    /// [`PlantErrorKind::InvalidStep`] for a step that is not positive and
    /// finite; [`PlantErrorKind::Unsupported`] where the plant has none (the default).
    fn set_integration_step(&mut self, h: T) -> Result<(), PlantErrorKind> {
        let _ = h;
        Err(PlantErrorKind::Unsupported)
    }
}

/// A plant with a computable steady state.
///
/// # Examples
///
/// See [`Rk4`], which implements it for every [`Equilibrium`] model.
pub trait SteadyState<T: Scalar = f64>: Plant<T> {
    /// Puts the plant into its steady state for the constant input `u` and the
    /// current exogenous signals.
    ///
    /// # Errors
    ///
    /// An invalid input, or no stable steady state exists.
    fn initialize_steady_state(&mut self, u: T) -> Result<(), Self::Error>;

    /// The constant input whose steady state has the controlled output `y`.
    ///
    /// # Errors
    ///
    /// No such input exists (out of range, or the output is unreachable).
    fn steady_input(&self, y: T) -> Result<T, Self::Error>;
}

/// A continuous-time model `dx/dt = f(x, u)` with outputs `y = g(x, u)`.
///
/// [`Rk4`] turns it into a [`Plant`].
pub trait ContinuousPlant<T: Scalar = f64> {
    /// The error the input check and the signal setters return.
    type Error: PlantError;

    /// The state dimension.
    fn n_states(&self) -> usize;

    /// Writes `f(x, u)` into `dx`.
    fn derivative(&self, x: &[T], u: T, dx: &mut [T]);

    /// The controlled output `g(x, u)[controlled]`.
    fn output(&self, x: &[T], u: T) -> T;

    /// Writes every output `g(x, u)` into `out`.
    fn outputs(&self, x: &[T], u: T, out: &mut [T]);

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

    /// The names of the exogenous signals.
    fn exogenous_names(&self) -> &[&'static str] {
        &[]
    }

    /// The value of an exogenous signal.
    ///
    /// # Errors
    ///
    /// [`PlantErrorKind::UnknownSignal`] by default.
    fn exogenous(&self, name: &str) -> Result<T, PlantErrorKind> {
        let _ = name;
        Err(PlantErrorKind::UnknownSignal)
    }

    /// Changes an exogenous signal.
    ///
    /// # Errors
    ///
    /// [`PlantErrorKind::UnknownSignal`] by default.
    fn set_exogenous(&mut self, name: &str, value: T) -> Result<(), PlantErrorKind> {
        let _ = (name, value);
        Err(PlantErrorKind::UnknownSignal)
    }
}

/// A continuous model with a computable equilibrium, so [`Rk4`] implements [`SteadyState`].
pub trait Equilibrium<T: Scalar = f64>: ContinuousPlant<T> {
    /// Writes the equilibrium state for the constant input `u` into `x`.
    ///
    /// # Errors
    ///
    /// No stable equilibrium exists for `u`.
    fn equilibrium(&self, u: T, x: &mut [T]) -> Result<(), Self::Error>;

    /// The constant input whose equilibrium has the controlled output `y`.
    ///
    /// # Errors
    ///
    /// The output is unreachable.
    fn steady_input(&self, y: T) -> Result<T, Self::Error>;
}

/// The scratch space of one RK4 step for an `N`-state model.
#[derive(Debug, Clone, Copy)]
pub struct Rk4Work<T, const N: usize> {
    k1: [T; N],
    k2: [T; N],
    k3: [T; N],
    k4: [T; N],
    tmp: [T; N],
}

impl<T: Scalar, const N: usize> Default for Rk4Work<T, N> {
    fn default() -> Self {
        let z = [T::zero(); N];
        Self {
            k1: z,
            k2: z,
            k3: z,
            k4: z,
            tmp: z,
        }
    }
}

/// One classical RK4 step of `model` from `x` over `h` with the input held at `u`.
///
/// # Examples
///
/// ```
/// use selftune_core::{rk4_step, ContinuousPlant, Rk4Work, PlantErrorKind};
///
/// struct Decay;
/// impl ContinuousPlant for Decay {
///     type Error = PlantErrorKind;
///     fn n_states(&self) -> usize { 1 }
///     fn derivative(&self, x: &[f64], _u: f64, dx: &mut [f64]) { dx[0] = -x[0]; }
///     fn output(&self, x: &[f64], _u: f64) -> f64 { x[0] }
///     fn outputs(&self, x: &[f64], _u: f64, out: &mut [f64]) { out[0] = x[0]; }
///     fn output_names(&self) -> &[&'static str] { &["x"] }
/// }
///
/// let mut x = [1.0];
/// let mut work = Rk4Work::default();
/// for _ in 0..100 { rk4_step(&Decay, &mut x, 0.0, 0.01, &mut work); }
/// assert!((x[0] - (-1.0f64).exp()).abs() < 1e-9);
/// ```
#[inline]
#[allow(clippy::needless_range_loop)] // four arrays indexed in lockstep read best by index
pub fn rk4_step<T, P, const N: usize>(
    model: &P,
    x: &mut [T; N],
    u: T,
    h: T,
    work: &mut Rk4Work<T, N>,
) where
    T: Scalar,
    P: ContinuousPlant<T> + ?Sized,
{
    let two = T::one() + T::one();
    let half = h / two;
    let sixth = h / (two + two + two);
    let w = work;
    model.derivative(x, u, &mut w.k1);
    for i in 0..N {
        w.tmp[i] = x[i] + half * w.k1[i];
    }
    model.derivative(&w.tmp, u, &mut w.k2);
    for i in 0..N {
        w.tmp[i] = x[i] + half * w.k2[i];
    }
    model.derivative(&w.tmp, u, &mut w.k3);
    for i in 0..N {
        w.tmp[i] = x[i] + h * w.k3[i];
    }
    model.derivative(&w.tmp, u, &mut w.k4);
    for i in 0..N {
        x[i] = x[i] + sixth * (w.k1[i] + two * (w.k2[i] + w.k3[i]) + w.k4[i]);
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
/// use selftune_core::plant::substeps;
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
/// use selftune_core::{ContinuousPlant, Plant, PlantErrorKind, Rk4};
///
/// /// A double integrator, position measured.
/// struct Cart;
/// impl ContinuousPlant for Cart {
///     type Error = PlantErrorKind;
///     fn n_states(&self) -> usize { 2 }
///     fn derivative(&self, x: &[f64], u: f64, dx: &mut [f64]) { dx[0] = x[1]; dx[1] = u; }
///     fn output(&self, x: &[f64], _u: f64) -> f64 { x[0] }
///     fn outputs(&self, x: &[f64], _u: f64, out: &mut [f64]) { out.copy_from_slice(x); }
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
    work: Rk4Work<T, N>,
}

impl<P: ContinuousPlant<T>, T: Scalar, const N: usize> Rk4<P, T, N> {
    /// Wraps `model` with the initial state `x0` and the internal step `h`.
    ///
    /// # Errors
    ///
    /// [`PlantErrorKind::InvalidStep`] for an `h` that is not positive and
    /// finite; [`PlantErrorKind::InvalidValue`] for a non-finite `x0` or one whose
    /// length differs from `model.n_states()`.
    pub fn new(model: P, x0: [T; N], h: T) -> Result<Self, PlantErrorKind> {
        if !(h > T::zero() && h.is_finite()) {
            return Err(PlantErrorKind::InvalidStep);
        }
        if model.n_states() != N || x0.iter().any(|v| !v.is_finite()) {
            return Err(PlantErrorKind::InvalidValue);
        }
        Ok(Self {
            model,
            x: x0,
            u: T::zero(),
            h,
            work: Rk4Work::default(),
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

impl<P, T, const N: usize> Plant<T> for Rk4<P, T, N>
where
    P: ContinuousPlant<T>,
    T: Scalar,
{
    type Error = PlantErrorKind;

    fn step(&mut self, u: T, dt: T) -> Result<(), PlantErrorKind> {
        self.model.check_input(u)?;
        let (n, h) = substeps(dt, self.h).ok_or(PlantErrorKind::InvalidStep)?;
        let mut x = self.x;
        for _ in 0..n {
            rk4_step(&self.model, &mut x, u, h, &mut self.work);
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

    fn exogenous_names(&self) -> &[&'static str] {
        self.model.exogenous_names()
    }

    fn exogenous(&self, name: &str) -> Result<T, PlantErrorKind> {
        self.model.exogenous(name)
    }

    fn set_exogenous(&mut self, name: &str, value: T) -> Result<(), PlantErrorKind> {
        self.model.set_exogenous(name, value)
    }

    fn integration_step(&self) -> Option<T> {
        Some(self.h)
    }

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
    P: Equilibrium<T>,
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

macro_rules! forward_plant {
    ($($ptr:ty),*) => {$(
        impl<T: Scalar, P: Plant<T> + ?Sized> Plant<T> for $ptr {
            type Error = P::Error;
            fn step(&mut self, u: T, dt: T) -> Result<(), Self::Error> {
                (**self).step(u, dt)
            }
            fn output(&self) -> T {
                (**self).output()
            }
            fn outputs(&self, out: &mut [T]) {
                (**self).outputs(out)
            }
            fn output_names(&self) -> &[&'static str] {
                (**self).output_names()
            }
            fn n_outputs(&self) -> usize {
                (**self).n_outputs()
            }
            fn controlled_output(&self) -> usize {
                (**self).controlled_output()
            }
            fn input_name(&self) -> &'static str {
                (**self).input_name()
            }
            fn exogenous_names(&self) -> &[&'static str] {
                (**self).exogenous_names()
            }
            fn exogenous(&self, name: &str) -> Result<T, PlantErrorKind> {
                (**self).exogenous(name)
            }
            fn set_exogenous(&mut self, name: &str, value: T) -> Result<(), PlantErrorKind> {
                (**self).set_exogenous(name, value)
            }
            fn integration_step(&self) -> Option<T> {
                (**self).integration_step()
            }
            fn set_integration_step(&mut self, h: T) -> Result<(), PlantErrorKind> {
                (**self).set_integration_step(h)
            }
        }
    )*};
}

forward_plant!(&mut P);
#[cfg(feature = "alloc")]
forward_plant!(alloc::boxed::Box<P>);

macro_rules! forward_steady_state {
    ($($ptr:ty),*) => {$(
        impl<T: Scalar, P: SteadyState<T> + ?Sized> SteadyState<T> for $ptr {
            fn initialize_steady_state(&mut self, u: T) -> Result<(), Self::Error> {
                (**self).initialize_steady_state(u)
            }
            fn steady_input(&self, y: T) -> Result<T, Self::Error> {
                (**self).steady_input(y)
            }
        }
    )*};
}

forward_steady_state!(&mut P);
#[cfg(feature = "alloc")]
forward_steady_state!(alloc::boxed::Box<P>);
