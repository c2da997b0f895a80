//! Plants: sampled processes a loop drives with a zero-order hold.
//! [`Plant::step`] holds the input `u` over an interval `dt`; the outputs are
//! read into a caller's slice, one of them the *controlled output* the loop
//! measures. Optional capabilities are extension traits ([`Exogenous`]: the
//! DWIG's `mechanical_torque` scheduled by name; [`IntegrationStep`];
//! [`SteadyState`]), so a plant that lacks one is a compile error where it is
//! needed, not a failure at run time.

use crate::Scalar;

crate::macros::error_kind! {
    /// The error a [`Plant`] returns: `Debug` and `Display`, so a runner
    /// reports it as a sentence.
    pub trait PlantError;
    /// What went wrong in a plant, independent of the implementation.
    pub enum PlantErrorKind {
        /// No signal of that name.
        UnknownSignal => "unknown signal",
        /// A signal or parameter value is out of its range (or not finite).
        InvalidValue => "invalid value",
        /// The input is out of the plant's range (or not finite).
        InvalidInput => "invalid input",
        /// The hold interval or the integration step is not positive and finite.
        InvalidStep => "step must be positive and finite",
        /// The state became non-finite: the integration diverged.
        NonFiniteState => "the state became non-finite",
        /// Another error.
        Other => "plant error",
    }
}

/// A sampled process driven with a zero-order hold.
///
/// Required: [`step`](Self::step), [`output`](Self::output),
/// [`outputs`](Self::outputs) and [`output_names`](Self::output_names).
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
    /// The error `step` returns.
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

    /// The internal integration step, `None` (the default) for a plant solved
    /// exactly over any interval. A runner that splits a hold interval (at an
    /// event, along a ramp) splits it no finer than this.
    fn integration_step(&self) -> Option<T> {
        None
    }
}

/// A plant with exogenous signals (disturbances, operating conditions) read
/// and changed by name.
///
/// # Examples
///
/// ```
/// use selftune_core::{Exogenous, Plant, PlantErrorKind};
///
/// struct Offset { y: f64, d: f64 }
/// impl Plant for Offset {
///     type Error = PlantErrorKind;
///     fn step(&mut self, u: f64, _dt: f64) -> Result<(), PlantErrorKind> { self.y = u + self.d; Ok(()) }
///     fn output(&self) -> f64 { self.y }
///     fn outputs(&self, out: &mut [f64]) { out[0] = self.y; }
///     fn output_names(&self) -> &[&'static str] { &["y"] }
/// }
/// impl Exogenous for Offset {
///     fn exogenous_names(&self) -> &[&'static str] { &["offset"] }
///     fn exogenous(&self, name: &str) -> Result<f64, PlantErrorKind> {
///         if name == "offset" { Ok(self.d) } else { Err(PlantErrorKind::UnknownSignal) }
///     }
///     fn set_exogenous(&mut self, name: &str, v: f64) -> Result<(), PlantErrorKind> {
///         if name != "offset" { return Err(PlantErrorKind::UnknownSignal); }
///         self.d = v;
///         Ok(())
///     }
/// }
///
/// let mut p = Offset { y: 0.0, d: 0.0 };
/// p.set_exogenous("offset", 0.5).unwrap();
/// p.step(1.0, 0.1).unwrap();
/// assert_eq!(p.output(), 1.5);
/// assert_eq!(p.exogenous("torque"), Err(PlantErrorKind::UnknownSignal));
/// ```
pub trait Exogenous<T: Scalar = f64>: Plant<T> {
    /// The names of the signals that can be read and changed during a run.
    fn exogenous_names(&self) -> &[&'static str];

    /// The value of a signal.
    ///
    /// # Errors
    ///
    /// [`PlantErrorKind::UnknownSignal`] for a name not in
    /// [`exogenous_names`](Self::exogenous_names).
    fn exogenous(&self, name: &str) -> Result<T, PlantErrorKind>;

    /// Changes a signal; it takes effect from the next `step`.
    ///
    /// # Errors
    ///
    /// [`PlantErrorKind::UnknownSignal`] for an unknown name,
    /// [`PlantErrorKind::InvalidValue`] for a value out of range or not finite.
    fn set_exogenous(&mut self, name: &str, value: T) -> Result<(), PlantErrorKind>;
}

/// A plant whose internal integration step can be changed; it reports the
/// step in force through [`Plant::integration_step`].
pub trait IntegrationStep<T: Scalar = f64>: Plant<T> {
    /// Changes the internal integration step.
    ///
    /// # Errors
    ///
    /// [`PlantErrorKind::InvalidStep`] for a step that is not positive and finite.
    fn set_integration_step(&mut self, h: T) -> Result<(), PlantErrorKind>;
}

/// A plant with a computable steady state.
///
/// # Examples
///
/// `selftune_plants::Dwig` and the plants' `Rk4` over an equilibrium model
/// implement it.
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

macro_rules! forward {
    ($($ptr:ty),*) => {$(
        impl<T: Scalar, P: Plant<T> + ?Sized> Plant<T> for $ptr {
            type Error = P::Error;
            crate::macros::forward_methods! {
                fn step(&mut self, u: T, dt: T) -> Result<(), Self::Error>;
                fn output(&self) -> T;
                fn outputs(&self, out: &mut [T]);
                fn output_names(&self) -> &[&'static str];
                fn n_outputs(&self) -> usize;
                fn controlled_output(&self) -> usize;
                fn input_name(&self) -> &'static str;
                fn integration_step(&self) -> Option<T>;
            }
        }

        impl<T: Scalar, P: Exogenous<T> + ?Sized> Exogenous<T> for $ptr {
            crate::macros::forward_methods! {
                fn exogenous_names(&self) -> &[&'static str];
                fn exogenous(&self, name: &str) -> Result<T, PlantErrorKind>;
                fn set_exogenous(&mut self, name: &str, value: T) -> Result<(), PlantErrorKind>;
            }
        }

        impl<T: Scalar, P: IntegrationStep<T> + ?Sized> IntegrationStep<T> for $ptr {
            crate::macros::forward_methods! {
                fn set_integration_step(&mut self, h: T) -> Result<(), PlantErrorKind>;
            }
        }

        impl<T: Scalar, P: SteadyState<T> + ?Sized> SteadyState<T> for $ptr {
            crate::macros::forward_methods! {
                fn initialize_steady_state(&mut self, u: T) -> Result<(), Self::Error>;
                fn steady_input(&self, y: T) -> Result<T, Self::Error>;
            }
        }
    )*};
}

forward!(&mut P);
#[cfg(feature = "alloc")]
forward!(alloc::boxed::Box<P>);
