//! A permanent-magnet DC motor: a small physical plant built on this crate's
//! [`Rk4`] and the [`ContinuousPlant`]/[`Equilibrium`] traits.
//!
//! ```text
//! L di/dt = V − R i − K ω          (armature)
//! J dω/dt = K i − b ω − T_load     (shaft)
//! ```
//!
//! Input: the armature voltage `V`; controlled output: the speed ω (rad/s);
//! exogenous: `load_torque`. Steady state: `ω = (K V − R T) / (R b + K²)`.

use selftune_core::PlantErrorKind;

use crate::{ContinuousPlant, Equilibrium, Rk4};

use crate::error::{non_negative, positive, Error};

/// The parameters of a DC motor (SI units).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DcMotorParameters {
    /// R, armature resistance, Ω.
    pub resistance: f64,
    /// L, armature inductance, H.
    pub inductance: f64,
    /// K, torque and back-EMF constant, N·m/A = V·s/rad.
    pub motor_constant: f64,
    /// J, rotor inertia, kg·m².
    pub inertia: f64,
    /// b, viscous friction, N·m·s/rad.
    pub friction: f64,
    /// T_load, the initial load torque, N·m.
    pub load_torque: f64,
}

impl Default for DcMotorParameters {
    /// A small 24 V servo motor (about 240 rad/s at 24 V, τ_m ≈ 40 ms, τ_e ≈ 1 ms).
    fn default() -> Self {
        Self {
            resistance: 1.0,
            inductance: 1e-3,
            motor_constant: 0.1,
            inertia: 4e-4,
            friction: 1e-5,
            load_torque: 0.0,
        }
    }
}

/// The DC motor's continuous model `dx/dt = f(x, V)`, `x = [i, ω]`.
///
/// # Examples
///
/// ```
/// use selftune_core::{Plant, SteadyState};
/// use selftune_plants::{DcMotorModel, DcMotorParameters};
///
/// let mut motor = DcMotorModel::new(DcMotorParameters::default()).unwrap().into_plant(1e-4).unwrap();
/// motor.initialize_steady_state(12.0).unwrap();
/// let w12 = motor.output();
/// for _ in 0..100 { motor.step(24.0, 0.01).unwrap(); } // 1 s at 24 V
/// assert!((motor.output() - 2.0 * w12).abs() < 1e-6 * w12); // linear: twice the speed
/// let v = motor.steady_input(100.0).unwrap();
/// assert!(v > 0.0 && v < 24.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DcMotorModel {
    p: DcMotorParameters,
}

/// The DC motor as a sampled plant: RK4 at a fixed internal step.
pub type DcMotor = Rk4<DcMotorModel, f64, 2>;

impl DcMotorModel {
    /// The model of a motor with the parameters `p`.
    ///
    /// # Errors
    ///
    /// [`Error::Parameter`] naming a non-positive resistance, inductance,
    /// motor constant or inertia, a negative friction or a non-finite load.
    pub fn new(p: DcMotorParameters) -> Result<Self, Error> {
        positive("resistance", p.resistance)?;
        positive("inductance", p.inductance)?;
        positive("motor_constant", p.motor_constant)?;
        positive("inertia", p.inertia)?;
        non_negative("friction", p.friction)?;
        crate::error::finite("load_torque", p.load_torque)?;
        Ok(Self { p })
    }

    /// The parameters (with the load torque in force).
    pub fn parameters(&self) -> &DcMotorParameters {
        &self.p
    }

    /// The sampled plant with internal step `h`, at rest.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidStep`] for an `h` that is not positive and finite.
    pub fn into_plant(self, h: f64) -> Result<DcMotor, Error> {
        Rk4::new(self, [0.0, 0.0], h).map_err(|_| Error::InvalidStep { value: h })
    }
}

impl ContinuousPlant<f64, 2> for DcMotorModel {
    type Error = PlantErrorKind;

    #[inline]
    fn derivative(&self, x: &[f64; 2], u: f64, dx: &mut [f64; 2]) {
        let p = &self.p;
        dx[0] = (u - p.resistance * x[0] - p.motor_constant * x[1]) / p.inductance;
        dx[1] = (p.motor_constant * x[0] - p.friction * x[1] - p.load_torque) / p.inertia;
    }

    fn output(&self, x: &[f64; 2], _u: f64) -> f64 {
        x[1]
    }

    fn outputs(&self, x: &[f64; 2], _u: f64, out: &mut [f64]) {
        out[0] = x[1];
        out[1] = x[0];
    }

    fn output_names(&self) -> &[&'static str] {
        &["speed", "current"]
    }

    fn exogenous_names(&self) -> &[&'static str] {
        &["load_torque"]
    }

    fn exogenous(&self, name: &str) -> Result<f64, PlantErrorKind> {
        match name {
            "load_torque" => Ok(self.p.load_torque),
            _ => Err(PlantErrorKind::UnknownSignal),
        }
    }

    fn set_exogenous(&mut self, name: &str, value: f64) -> Result<(), PlantErrorKind> {
        match name {
            "load_torque" if value.is_finite() => {
                self.p.load_torque = value;
                Ok(())
            }
            "load_torque" => Err(PlantErrorKind::InvalidValue),
            _ => Err(PlantErrorKind::UnknownSignal),
        }
    }
}

impl Equilibrium<f64, 2> for DcMotorModel {
    fn equilibrium(&self, u: f64, x: &mut [f64; 2]) -> Result<(), PlantErrorKind> {
        let p = &self.p;
        let k = p.motor_constant;
        let w = (k * u - p.resistance * p.load_torque) / (p.resistance * p.friction + k * k);
        x[0] = (u - k * w) / p.resistance;
        x[1] = w;
        Ok(())
    }

    fn steady_input(&self, y: f64) -> Result<f64, PlantErrorKind> {
        if !y.is_finite() {
            return Err(PlantErrorKind::InvalidValue);
        }
        let p = &self.p;
        let i = (p.friction * y + p.load_torque) / p.motor_constant;
        Ok(p.resistance * i + p.motor_constant * y)
    }
}
