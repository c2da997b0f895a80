//! [`Dwig`]: the DWIG model integrated by fixed-step RK4 behind the sampled `Plant` trait.

use crate::{rk4_step, substeps};
use selftune_core::{Exogenous, IntegrationStep, Plant, PlantErrorKind, SteadyState};

use super::linear::{Linearization, SampledModel};
use super::model::{DwigModel, PowerFlows, N_STATES};
use super::params::{DwigCircuit, DwigParameters};
use super::sensor::{RmsWindow, Sensor};
use super::{check_excitation, write_outputs, EXOGENOUS_NAMES, OUTPUT_NAMES};
use crate::error::Error;

/// The default internal RK4 step, s: the accuracy study of the reference
/// plant (in the repository's reference-plant notes) puts its terminal-voltage
/// error at 5e-5 V (0.13 ppm) on the validation steps; RK4 diverges on this plant near 6e-4 s.
pub const DEFAULT_STEP: f64 = 5e-5;

/// The double-winded induction generator as a sampled plant.
///
/// - input: `excitation_voltage`, U_exc (RMS line-to-line, V; a magnitude:
///   negative or non-finite values are refused);
/// - exogenous signals: `mechanical_torque` (N·m) and `consumer_resistance`
///   (Ω per phase, positive and finite: an open circuit is refused); the
///   other [`CHANGEABLE_PARAMETERS`](super::CHANGEABLE_PARAMETERS) are reached
///   by name through the same methods (a fault's parameter step) but are not
///   listed in `exogenous_names`;
/// - outputs: [`OUTPUT_NAMES`](super::OUTPUT_NAMES), the controlled output
///   `terminal_voltage` first, measured by the chosen [`Sensor`].
///
/// It starts in the steady state of its nominal inputs. [`Plant::step`] holds
/// `u` over `dt` and takes `⌈dt/h⌉` equal RK4 steps of at most `h`
/// ([`DEFAULT_STEP`] unless [set](selftune_core::IntegrationStep::set_integration_step)); it does not
/// allocate (the moving-RMS window is sized at construction for steps down to
/// `h/2`, and regrown only if a hold interval shorter than that is used).
///
/// # Examples
///
/// The seed's first validation case: a +10 % torque step.
///
/// ```
/// use selftune_core::Plant;
/// use selftune_plants::Dwig;
///
/// let mut dwig = Dwig::reference();
/// assert!((dwig.output() - 400.0).abs() < 1e-3);
/// dwig.set_mechanical_torque(39.6).unwrap();
/// for _ in 0..100 { dwig.step(462.0, 0.01).unwrap(); } // 1 s
/// assert!(dwig.output() > 400.5);
/// assert!(dwig.step(-1.0, 0.01).is_err());
/// ```
#[derive(Debug, Clone)]
pub struct Dwig {
    model: DwigModel,
    params: Option<DwigParameters>,
    x: [f64; N_STATES],
    u: f64,
    h: f64,
    /// The last hold interval and its split `(n, dt/n)` into internal steps
    /// (so a loop at a fixed sample time does not redo `⌈dt/h⌉` per call).
    split: Split,
    sensor: Sensor,
    window: RmsWindow,
}

/// A hold interval `dt` and its split into `n` internal steps of `h = dt/n`.
#[derive(Debug, Clone, Copy)]
struct Split {
    dt: f64,
    n: usize,
    h: f64,
}

impl Split {
    /// The split of `dt = h` itself: one step.
    fn single(h: f64) -> Self {
        Self { dt: h, n: 1, h }
    }
}

impl Dwig {
    /// The reference machine at its nominal operating point.
    pub fn reference() -> Self {
        // The reference parameters are valid and have a steady state (tested).
        match Self::new(DwigParameters::default()) {
            Ok(d) => d,
            Err(e) => unreachable!("the reference machine is valid: {e}"),
        }
    }

    /// A DWIG from the equivalent-circuit parameters, started in the steady
    /// state of the parameters' nominal inputs.
    ///
    /// # Errors
    ///
    /// [`Error::Parameter`] naming an invalid field; [`Error::NoSteadyState`]
    /// when the nominal inputs have no stable steady state.
    pub fn new(params: DwigParameters) -> Result<Self, Error> {
        let circuit = params.circuit()?;
        let mut d = Self::from_circuit(circuit)?;
        d.params = Some(params);
        Ok(d)
    }

    /// A DWIG from the inductance-matrix form, started in the steady state of
    /// the circuit's nominal inputs.
    ///
    /// # Errors
    ///
    /// As [`new`](Self::new).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_core::Plant;
    /// use selftune_plants::{Dwig, DwigParameters};
    ///
    /// let circuit = DwigParameters::default().circuit().unwrap();
    /// let a = Dwig::from_circuit(circuit).unwrap();
    /// let b = Dwig::reference();
    /// assert!((a.output() - b.output()).abs() < 1e-9);
    /// ```
    pub fn from_circuit(circuit: DwigCircuit) -> Result<Self, Error> {
        let model = DwigModel::new(circuit)?;
        let u = circuit.excitation_voltage;
        let x = model.steady_state(u)?;
        let period = 1.0 / circuit.frequency;
        let window = RmsWindow::new(period, DEFAULT_STEP, model.terminal_voltage_sq(&x))?;
        Ok(Self {
            model,
            params: None,
            x,
            u,
            h: DEFAULT_STEP,
            split: Split::single(DEFAULT_STEP),
            sensor: Sensor::Instantaneous,
            window,
        })
    }

    /// The same plant with the sensor `sensor` (the window is filled from the current state).
    #[must_use]
    pub fn with_sensor(mut self, sensor: Sensor) -> Self {
        self.set_sensor(sensor);
        self
    }

    /// Chooses the sensor; the moving-RMS window is filled from the current state.
    pub fn set_sensor(&mut self, sensor: Sensor) {
        self.sensor = sensor;
        self.window.fill(self.model.terminal_voltage_sq(&self.x));
    }

    /// The same plant with the internal step `h`.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidStep`] for an `h` that is not positive and finite;
    /// [`Error::StepTooSmall`] for an `h` whose moving-RMS window (one supply
    /// period in steps of `h / 2`) would exceed
    /// [`MAX_RMS_WINDOW`](super::MAX_RMS_WINDOW) entries (nothing is
    /// allocated, the plant is unchanged).
    pub fn with_integration_step(mut self, h: f64) -> Result<Self, Error> {
        self.set_step(h)?;
        Ok(self)
    }

    fn set_step(&mut self, h: f64) -> Result<(), Error> {
        if !(h > 0.0 && h.is_finite()) {
            return Err(Error::InvalidStep { value: h });
        }
        // Sized (or refused) first: a refused step leaves the plant unchanged.
        self.window
            .reserve_for(h / 2.0)
            .map_err(|smallest| Error::StepTooSmall {
                value: h,
                smallest: 2.0 * smallest,
            })?;
        self.h = h;
        self.split = Split::single(h);
        Ok(())
    }

    /// The sensor in use.
    pub fn sensor(&self) -> Sensor {
        self.sensor
    }

    /// The continuous model (with the exogenous signals in force).
    pub fn model(&self) -> &DwigModel {
        &self.model
    }

    /// The equivalent-circuit parameters this plant was built from, if it
    /// was built from them (not from an inductance matrix).
    pub fn parameters(&self) -> Option<&DwigParameters> {
        self.params.as_ref()
    }

    /// The inductance-matrix form (nominal inputs as built).
    pub fn circuit(&self) -> &DwigCircuit {
        self.model.circuit()
    }

    /// The state `[ψd1, ψq1, ψd2, ψq2, ψdr, ψqr, ω]` (Wb, rad/s).
    pub fn state(&self) -> &[f64; N_STATES] {
        &self.x
    }

    /// Replaces the state; the moving-RMS window is filled from it.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidSignal`] naming `state` for a non-finite entry.
    pub fn set_state(&mut self, x: [f64; N_STATES]) -> Result<(), Error> {
        if let Some(v) = x.iter().copied().find(|v| !v.is_finite()) {
            return Err(Error::InvalidSignal {
                name: "state",
                value: v,
                requirement: "every state must be finite",
            });
        }
        self.x = x;
        self.window.fill(self.model.terminal_voltage_sq(&x));
        Ok(())
    }

    /// The excitation voltage held during the last step (initially the nominal one).
    pub fn excitation_voltage(&self) -> f64 {
        self.u
    }

    /// The mechanical torque in force, N·m.
    pub fn mechanical_torque(&self) -> f64 {
        self.model.tm
    }

    /// Changes the mechanical torque (from the next step).
    ///
    /// # Errors
    ///
    /// [`Error::InvalidSignal`] for a non-finite value.
    pub fn set_mechanical_torque(&mut self, tm: f64) -> Result<(), Error> {
        if !tm.is_finite() {
            return Err(Error::InvalidSignal {
                name: "mechanical_torque",
                value: tm,
                requirement: "must be finite",
            });
        }
        self.model.set_tm(tm);
        Ok(())
    }

    /// The consumer resistance in force, Ω.
    pub fn consumer_resistance(&self) -> f64 {
        self.model.rc
    }

    /// Changes the consumer resistance (from the next step; the terminal
    /// voltage jumps with it since i1 is continuous).
    ///
    /// # Errors
    ///
    /// [`Error::OpenCircuit`] for `+∞`; [`Error::InvalidSignal`] for a value
    /// that is not positive and finite.
    pub fn set_consumer_resistance(&mut self, rc: f64) -> Result<(), Error> {
        if rc == f64::INFINITY {
            return Err(Error::OpenCircuit);
        }
        if !(rc > 0.0 && rc.is_finite()) {
            return Err(Error::InvalidSignal {
                name: "consumer_resistance",
                value: rc,
                requirement: "must be positive and finite",
            });
        }
        self.model.set_rc(rc);
        Ok(())
    }

    /// A parameter of [`CHANGEABLE_PARAMETERS`](super::CHANGEABLE_PARAMETERS)
    /// in force, by its key (`None` for another key, or for a table parameter
    /// of a plant built [`from_circuit`](Self::from_circuit)).
    pub fn parameter(&self, key: &str) -> Option<f64> {
        match key {
            "mechanical_torque" => return Some(self.model.tm),
            "consumer_resistance" => return Some(self.model.rc),
            _ => {}
        }
        let p = self.params.as_ref()?;
        Some(match key {
            "r1" => p.r1,
            "r2" => p.r2,
            "r3" => p.r3,
            "leakage1" => p.leakage1,
            "leakage2" => p.leakage2,
            "leakage3" => p.leakage3,
            "mutual_leakage" => p.mutual_leakage,
            "magnetizing" => p.magnetizing,
            "turns_ratio" => p.turns_ratio,
            "inertia" => p.inertia,
            "friction" => p.friction,
            _ => return None,
        })
    }

    /// Changes a parameter of [`CHANGEABLE_PARAMETERS`](super::CHANGEABLE_PARAMETERS)
    /// from the next step (a fault: a winding's resistance, an inductance, the
    /// inertia...). The state (the fluxes and the speed) is kept; the currents
    /// follow the new inductances at once. The model's Γ = L⁻¹ is recomputed
    /// (no allocation).
    ///
    /// # Errors
    ///
    /// [`Error::UnknownSignal`] for another key, or a table parameter of a
    /// plant built [`from_circuit`](Self::from_circuit); [`Error::Parameter`]
    /// when the changed table is invalid (the plant is then unchanged); as
    /// [`set_mechanical_torque`](Self::set_mechanical_torque) and
    /// [`set_consumer_resistance`](Self::set_consumer_resistance).
    pub fn set_parameter(&mut self, key: &str, value: f64) -> Result<(), Error> {
        match key {
            "mechanical_torque" => return self.set_mechanical_torque(value),
            "consumer_resistance" => return self.set_consumer_resistance(value),
            _ => {}
        }
        let unknown = Error::UnknownSignal {
            known: "the keys of CHANGEABLE_PARAMETERS (for a plant built from its parameters)",
        };
        let Some(mut p) = self.params else {
            return Err(unknown);
        };
        let field = match key {
            "r1" => &mut p.r1,
            "r2" => &mut p.r2,
            "r3" => &mut p.r3,
            "leakage1" => &mut p.leakage1,
            "leakage2" => &mut p.leakage2,
            "leakage3" => &mut p.leakage3,
            "mutual_leakage" => &mut p.mutual_leakage,
            "magnetizing" => &mut p.magnetizing,
            "turns_ratio" => &mut p.turns_ratio,
            "inertia" => &mut p.inertia,
            "friction" => &mut p.friction,
            _ => return Err(unknown),
        };
        *field = value;
        let mut model = DwigModel::new(p.circuit()?)?;
        model.set_rc(self.model.rc);
        model.set_tm(self.model.tm);
        self.model = model;
        self.params = Some(p);
        Ok(())
    }

    /// The power flows at the current state and input.
    pub fn power_flows(&self) -> PowerFlows {
        self.model.power_flows(&self.x, self.u)
    }

    /// The stored energy W_mag + W_kin at the current state, J.
    pub fn stored_energy(&self) -> f64 {
        self.model.stored_energy(&self.x)
    }

    /// The steady state for the excitation voltage `u` and the exogenous
    /// signals in force (see [`DwigModel::steady_state`]); the plant is not changed.
    ///
    /// # Errors
    ///
    /// As [`DwigModel::steady_state`].
    pub fn steady_state(&self, u: f64) -> Result<[f64; N_STATES], Error> {
        self.model.steady_state(u)
    }

    /// All outputs of the steady state for `u`, in the order of [`OUTPUT_NAMES`](super::OUTPUT_NAMES).
    ///
    /// # Errors
    ///
    /// As [`DwigModel::steady_state`].
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_plants::Dwig;
    ///
    /// let y = Dwig::reference().steady_outputs(462.0).unwrap();
    /// assert!((y[0] - 399.9999).abs() < 1e-3);     // terminal_voltage, V
    /// assert!((y[1] - 1527.4366).abs() < 1e-3);    // speed_rpm
    /// assert!((y[2] - 35.5201).abs() < 1e-3);      // electromagnetic_torque, N·m
    /// ```
    pub fn steady_outputs(&self, u: f64) -> Result<[f64; OUTPUT_NAMES.len()], Error> {
        let x = self.model.steady_state(u)?;
        let mut out = [0.0; OUTPUT_NAMES.len()];
        let y = self.model.terminal_voltage(&x);
        write_outputs(&self.model, &x, u, y, &mut out);
        Ok(out)
    }

    /// The linearization at the steady state of the current excitation
    /// voltage and exogenous signals.
    ///
    /// # Errors
    ///
    /// As [`DwigModel::steady_state`].
    pub fn linearize(&self) -> Result<Linearization, Error> {
        let x = self.model.steady_state(self.u)?;
        Ok(self.model.linearize(&x, self.u))
    }

    /// The sampled linear model from the excitation voltage to this plant's
    /// sensor at the sample time `ts`, around the steady state of the current
    /// inputs (see [`Linearization::sample`]).
    ///
    /// # Errors
    ///
    /// As [`linearize`](Self::linearize) and [`Linearization::sample`].
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_plants::{Dwig, Sensor};
    ///
    /// let m = Dwig::reference().sampled_model(0.01).unwrap();
    /// assert_eq!(m.order(), 7);
    /// assert!(m.poles().iter().all(|p| p.norm() < 1.0));
    /// assert!((m.static_gain() - 0.85).abs() < 0.1); // about 0.85 V per volt of excitation
    /// ```
    pub fn sampled_model(&self, ts: f64) -> Result<SampledModel, Error> {
        self.linearize()?.sample(ts, self.sensor)
    }

    /// The instantaneous terminal voltage, whatever the sensor, V.
    pub fn instantaneous_voltage(&self) -> f64 {
        self.model.terminal_voltage(&self.x)
    }
}

impl Dwig {
    /// `step` for a hold interval other than the internal step: `n = ⌈dt/h⌉`
    /// equal steps (the split is cached for the next call with the same `dt`).
    #[inline(never)]
    fn hold(&mut self, u: f64, dt: f64) -> Result<(), Error> {
        // `dt == split.dt` is false for a NaN `dt`, which `substeps` refuses.
        if dt != self.split.dt {
            let (n, h) = substeps(dt, self.h).ok_or(Error::InvalidStep { value: dt })?;
            // The window holds steps down to half the internal step; a
            // shorter hold is one step of `dt` and may not fit.
            self.window
                .reserve_for(h)
                .map_err(|smallest| Error::StepTooSmall { value: h, smallest })?;
            self.split = Split { dt, n, h };
        }
        let Split { n, h, .. } = self.split;
        let mut x = self.x;
        match self.sensor {
            Sensor::Instantaneous => {
                for _ in 0..n {
                    rk4(&self.model, &mut x, u, h);
                }
            }
            Sensor::MovingRms => {
                for _ in 0..n {
                    rk4(&self.model, &mut x, u, h);
                    self.window.push(self.model.terminal_voltage_sq(&x), h);
                }
            }
        }
        self.commit(x, u)
    }

    /// Applies the integrated state `x` unless it diverged.
    #[inline(always)]
    fn commit(&mut self, x: [f64; N_STATES], u: f64) -> Result<(), Error> {
        // The sum is finite iff every entry is: a NaN or an infinity propagates
        // through the additions (∞ − ∞ is NaN); entries that are all finite but
        // overflow the sum (|x| ~ 1e308) are divergence too.
        let sum = ((x[0] + x[1]) + (x[2] + x[3])) + ((x[4] + x[5]) + x[6]);
        if !sum.is_finite() {
            return Err(self.diverged());
        }
        self.x = x;
        self.u = u;
        Ok(())
    }

    /// The diverged step is dropped: the moving-RMS window (which saw its
    /// samples) is refilled from the state kept.
    #[cold]
    #[inline(never)]
    fn diverged(&mut self) -> Error {
        self.window.fill(self.model.terminal_voltage_sq(&self.x));
        Error::NonFiniteState
    }
}

/// One RK4 step of the DWIG's equations: the crate's one [`rk4_step`] over
/// [`DwigModel::rhs`], inlined into the hot loop.
#[inline(always)]
fn rk4(m: &DwigModel, x: &mut [f64; N_STATES], u: f64, h: f64) {
    rk4_step(|x, dx| m.rhs(x, u, dx), x, h);
}

impl Plant<f64> for Dwig {
    type Error = Error;

    #[inline(always)]
    fn step(&mut self, u: f64, dt: f64) -> Result<(), Error> {
        check_excitation(u)?;
        if dt != self.h {
            return self.hold(u, dt);
        }
        // One internal step (the common call in a fine-grained loop), kept
        // small enough to inline: no loop, no split, no window sizing (the
        // window is sized for steps down to h/2 whenever h is set).
        let mut x = self.x;
        rk4(&self.model, &mut x, u, dt);
        if self.sensor == Sensor::MovingRms {
            self.window.push(self.model.terminal_voltage_sq(&x), dt);
        }
        self.commit(x, u)
    }

    fn output(&self) -> f64 {
        match self.sensor {
            Sensor::Instantaneous => self.model.terminal_voltage(&self.x),
            Sensor::MovingRms => self.window.rms(),
        }
    }

    /// # Panics
    ///
    /// If `out` is shorter than [`OUTPUT_NAMES`](super::OUTPUT_NAMES).
    fn outputs(&self, out: &mut [f64]) {
        write_outputs(&self.model, &self.x, self.u, self.output(), out);
    }

    fn output_names(&self) -> &[&'static str] {
        &OUTPUT_NAMES
    }

    fn input_name(&self) -> &'static str {
        "excitation_voltage"
    }
    fn integration_step(&self) -> Option<f64> {
        Some(self.h)
    }
}

impl Exogenous<f64> for Dwig {
    fn exogenous_names(&self) -> &[&'static str] {
        &EXOGENOUS_NAMES
    }

    fn exogenous(&self, name: &str) -> Result<f64, PlantErrorKind> {
        match name {
            "mechanical_torque" => Ok(self.model.tm),
            "consumer_resistance" => Ok(self.model.rc),
            // The other changeable parameters, for fault injection (not listed as signals).
            key => self.parameter(key).ok_or(PlantErrorKind::UnknownSignal),
        }
    }

    fn set_exogenous(&mut self, name: &str, value: f64) -> Result<(), PlantErrorKind> {
        match name {
            "mechanical_torque" => self.set_mechanical_torque(value).map_err(Into::into),
            "consumer_resistance" => self.set_consumer_resistance(value).map_err(Into::into),
            key => self.set_parameter(key, value).map_err(Into::into),
        }
    }
}

impl IntegrationStep<f64> for Dwig {
    fn set_integration_step(&mut self, h: f64) -> Result<(), PlantErrorKind> {
        self.set_step(h).map_err(Into::into)
    }
}

impl SteadyState<f64> for Dwig {
    /// Puts the plant into the steady state for `u` (and fills the sensor window).
    fn initialize_steady_state(&mut self, u: f64) -> Result<(), Error> {
        let x = self.model.steady_state(u)?;
        self.x = x;
        self.u = u;
        self.window.fill(self.model.terminal_voltage_sq(&x));
        Ok(())
    }

    fn steady_input(&self, y: f64) -> Result<f64, Error> {
        self.model.steady_input(y)
    }
}

#[cfg(test)]
mod window_bound_tests {
    use super::*;
    use crate::dwig::MAX_RMS_WINDOW;
    use selftune_core::{IntegrationStep, Plant, PlantErrorKind};

    /// A step whose moving-RMS window would pass the bound is a typed error
    /// before anything is allocated (it used to size the buffer at 10⁹
    /// entries and abort), and the plant keeps its step.
    #[test]
    fn a_tiny_step_or_hold_is_refused_not_allocated() {
        let d = Dwig::reference().with_sensor(Sensor::MovingRms);
        let smallest = 2.0 * 0.02 / MAX_RMS_WINDOW as f64;
        match d.clone().with_integration_step(1e-12) {
            Err(Error::StepTooSmall { value, smallest: s }) => {
                assert_eq!(value, 1e-12);
                assert!((s - smallest).abs() < 1e-20, "{s}");
            }
            other => panic!("expected StepTooSmall, got {:?}", other.map(|_| ())),
        }
        // The step just above the bound is accepted.
        assert!(d.clone().with_integration_step(smallest * 1.01).is_ok());
        // Through the core trait (a library user's path): a typed kind.
        let mut e = d.clone();
        assert_eq!(
            e.set_integration_step(1e-12),
            Err(PlantErrorKind::InvalidStep)
        );
        assert_eq!(e.h, DEFAULT_STEP);
        // A hold interval shorter than the window allows: refused, state kept.
        let mut f = d.clone();
        let before = f.output();
        assert!(f.step(462.0, 1e-12).is_err());
        assert_eq!(f.output(), before);
    }
}
