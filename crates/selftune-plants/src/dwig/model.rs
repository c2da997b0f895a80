//! The DWIG's continuous-time equations in the common-axis form of the spec.
//!
//! State `x = [ψd1, ψq1, ψd2, ψq2, ψdr, ψqr, ω]`; per axis `i = Γ ψ` with
//! `Γ = L⁻¹` computed once. With `J(vd, vq) = (−vq, vd)`:
//!
//! ```text
//! dψ1/dt = −(R1 + Rc) i1 − ω1 J ψ1
//! dψ2/dt = u2 − R2 i2 − ω1 J ψ2          u2 = (√(2/3)·U_exc, 0)
//! dψr/dt = −Rr ir − (ω1 − ω) J ψr
//! Te     = 1.5 p (ψdr iqr − ψqr idr)
//! dω/dt  = (p/J_m) (T_m − Te − F ω/p)
//! ```

use selftune_core::PlantErrorKind;

use crate::ContinuousPlant;

use super::params::DwigCircuit;
use crate::error::ParameterError;

/// The number of states of the DWIG model.
pub const N_STATES: usize = 7;

/// √(2/3): from an RMS line-to-line voltage to the dq amplitude.
pub(crate) const SQRT_2_3: f64 = 0.816_496_580_927_726;
/// √(3/2): from a dq amplitude to an RMS line-to-line value.
pub(crate) const SQRT_3_2: f64 = 1.224_744_871_391_589;

/// The names of the DWIG's states, in the order of [`DwigModel`]'s state vector.
pub const STATE_NAMES: [&str; N_STATES] = [
    "psi_d1", "psi_q1", "psi_d2", "psi_q2", "psi_dr", "psi_qr", "omega",
];

/// The DWIG's right-hand side `f(x, u)` with its exogenous signals
/// (`consumer_resistance`, `mechanical_torque`).
///
/// This is the continuous model [`Dwig`](crate::Dwig) integrates; use it
/// directly for your own integrator or analysis. Its controlled output is the
/// instantaneous terminal voltage √(3/2)·Rc·|i1| (RMS line-to-line, V).
///
/// # Examples
///
/// ```
/// use selftune_plants::{ContinuousPlant, Dwig, DwigModel};
///
/// let dwig = Dwig::reference();
/// let model: &DwigModel = dwig.model();
/// let mut dx = [0.0f64; 7];
/// model.derivative(dwig.state(), 462.0, &mut dx);
/// // At the operating point every derivative vanishes.
/// assert!(dx.iter().all(|d| d.abs() < 1e-6));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct DwigModel {
    pub(crate) circuit: DwigCircuit,
    /// Γ = L⁻¹.
    pub(crate) gamma: [[f64; 3]; 3],
    /// ω1 = 2π f1.
    pub(crate) w1: f64,
    /// p as a float.
    pub(crate) p: f64,
    /// [R1 + Rc, R2, Rr].
    pub(crate) r: [f64; 3],
    /// p / J_m.
    pub(crate) p_over_j: f64,
    /// F / p.
    pub(crate) f_over_p: f64,
    pub(crate) rc: f64,
    pub(crate) tm: f64,
}

impl DwigModel {
    /// The model of `circuit` at its nominal consumer resistance and torque.
    ///
    /// # Errors
    ///
    /// A [`ParameterError`] naming the first invalid field.
    pub fn new(circuit: DwigCircuit) -> Result<Self, ParameterError> {
        circuit.validate()?;
        let gamma = circuit.inductance.inverse()?;
        let p = f64::from(circuit.pole_pairs);
        let rc = circuit.consumer_resistance;
        Ok(Self {
            circuit,
            gamma,
            w1: 2.0 * core::f64::consts::PI * circuit.frequency,
            p,
            r: [circuit.r1 + rc, circuit.r2, circuit.r3],
            p_over_j: p / circuit.inertia,
            f_over_p: circuit.friction / p,
            rc,
            tm: circuit.mechanical_torque,
        })
    }

    /// The circuit (its `consumer_resistance` and `mechanical_torque` are the nominal values).
    pub fn circuit(&self) -> &DwigCircuit {
        &self.circuit
    }

    /// The inverse inductance matrix Γ = L⁻¹ (computed once).
    pub fn inverse_inductance(&self) -> &[[f64; 3]; 3] {
        &self.gamma
    }

    /// The consumer resistance in force, Ω.
    pub fn consumer_resistance(&self) -> f64 {
        self.rc
    }

    /// The mechanical torque in force, N·m.
    pub fn mechanical_torque(&self) -> f64 {
        self.tm
    }

    /// The synchronous electrical angular frequency ω1 = 2π·f1, rad/s.
    pub fn synchronous_speed(&self) -> f64 {
        self.w1
    }

    pub(crate) fn set_rc(&mut self, rc: f64) {
        self.rc = rc;
        self.r[0] = self.circuit.r1 + rc;
    }

    pub(crate) fn set_tm(&mut self, tm: f64) {
        self.tm = tm;
    }

    /// The d and q currents `[i1, i2, ir]` of the fluxes `x[..6]`.
    #[inline(always)]
    pub fn currents(&self, x: &[f64; N_STATES]) -> ([f64; 3], [f64; 3]) {
        let g = &self.gamma;
        let (pd, pq) = ([x[0], x[2], x[4]], [x[1], x[3], x[5]]);
        let mut id = [0.0; 3];
        let mut iq = [0.0; 3];
        for k in 0..3 {
            id[k] = g[k][0] * pd[0] + g[k][1] * pd[1] + g[k][2] * pd[2];
            iq[k] = g[k][0] * pq[0] + g[k][1] * pq[1] + g[k][2] * pq[2];
        }
        (id, iq)
    }

    /// `f(x, u)` on fixed arrays (the hot path).
    #[inline(always)]
    pub fn rhs(&self, x: &[f64; N_STATES], u: f64, dx: &mut [f64; N_STATES]) {
        let (id, iq) = self.currents(x);
        let ws = self.w1;
        let wr = self.w1 - x[6];
        let r = &self.r;
        dx[0] = -r[0] * id[0] + ws * x[1];
        dx[1] = -r[0] * iq[0] - ws * x[0];
        dx[2] = SQRT_2_3 * u - r[1] * id[1] + ws * x[3];
        dx[3] = -r[1] * iq[1] - ws * x[2];
        dx[4] = -r[2] * id[2] + wr * x[5];
        dx[5] = -r[2] * iq[2] - wr * x[4];
        let te = 1.5 * self.p * (x[4] * iq[2] - x[5] * id[2]);
        dx[6] = self.p_over_j * (self.tm - te - self.f_over_p * x[6]);
    }

    /// The electromagnetic torque Te (positive brakes the shaft), N·m.
    pub fn electromagnetic_torque(&self, x: &[f64; N_STATES]) -> f64 {
        let (id, iq) = self.currents(x);
        1.5 * self.p * (x[4] * iq[2] - x[5] * id[2])
    }

    /// The instantaneous terminal voltage √(3/2)·Rc·|i1| (RMS line-to-line), V.
    #[inline(always)]
    pub fn terminal_voltage(&self, x: &[f64; N_STATES]) -> f64 {
        let g = &self.gamma[0];
        let id = g[0] * x[0] + g[1] * x[2] + g[2] * x[4];
        let iq = g[0] * x[1] + g[1] * x[3] + g[2] * x[5];
        SQRT_3_2 * self.rc * (id * id + iq * iq).sqrt()
    }

    /// The squared instantaneous terminal voltage (3/2)·Rc²·|i1|², V².
    #[inline(always)]
    pub(crate) fn terminal_voltage_sq(&self, x: &[f64; N_STATES]) -> f64 {
        let g = &self.gamma[0];
        let id = g[0] * x[0] + g[1] * x[2] + g[2] * x[4];
        let iq = g[0] * x[1] + g[1] * x[3] + g[2] * x[5];
        1.5 * self.rc * self.rc * (id * id + iq * iq)
    }

    /// The power flows at state `x` with the excitation voltage `u`.
    pub fn power_flows(&self, x: &[f64; N_STATES], u: f64) -> PowerFlows {
        let (id, iq) = self.currents(x);
        let mut dx = [0.0; N_STATES];
        self.rhs(x, u, &mut dx);
        let sq = |k: usize| id[k] * id[k] + iq[k] * iq[k];
        let c = &self.circuit;
        let wm = x[6] / self.p;
        let dwm = dx[6] / self.p;
        let mut dwmag = 0.0;
        for k in 0..3 {
            dwmag += id[k] * dx[2 * k] + iq[k] * dx[2 * k + 1];
        }
        PowerFlows {
            mechanical: self.tm * wm,
            excitation: 1.5 * SQRT_2_3 * u * id[1],
            load: 1.5 * self.rc * sq(0),
            copper: 1.5 * (c.r1 * sq(0) + c.r2 * sq(1) + c.r3 * sq(2)),
            friction: c.friction * wm * wm,
            stored_energy_rate: 1.5 * dwmag + c.inertia * wm * dwm,
        }
    }

    /// The stored energy W_mag + W_kin = 0.75 (i_d·ψ_d + i_q·ψ_q) + ½ J_m ω_m², J.
    pub fn stored_energy(&self, x: &[f64; N_STATES]) -> f64 {
        let (id, iq) = self.currents(x);
        let mut w = 0.0;
        for k in 0..3 {
            w += id[k] * x[2 * k] + iq[k] * x[2 * k + 1];
        }
        let wm = x[6] / self.p;
        0.75 * w + 0.5 * self.circuit.inertia * wm * wm
    }

    /// The Jacobians `∂f/∂x` (row-major) and `∂f/∂u` at `(x, u)`.
    pub fn jacobian(&self, x: &[f64; N_STATES]) -> ([[f64; N_STATES]; N_STATES], [f64; N_STATES]) {
        let g = &self.gamma;
        let (id, iq) = self.currents(x);
        let mut a = [[0.0; N_STATES]; N_STATES];
        let w = [self.w1, self.w1, self.w1 - x[6]];
        for k in 0..3 {
            for j in 0..3 {
                a[2 * k][2 * j] = -self.r[k] * g[k][j];
                a[2 * k + 1][2 * j + 1] = -self.r[k] * g[k][j];
            }
            a[2 * k][2 * k + 1] = w[k];
            a[2 * k + 1][2 * k] = -w[k];
        }
        a[4][6] = -x[5];
        a[5][6] = x[4];
        // Te = 1.5 p (ψdr iqr − ψqr idr)
        let c = 1.5 * self.p;
        for j in 0..3 {
            let mut dte_d = -x[5] * g[2][j];
            let mut dte_q = x[4] * g[2][j];
            if j == 2 {
                dte_d += iq[2];
                dte_q -= id[2];
            }
            a[6][2 * j] = -self.p_over_j * c * dte_d;
            a[6][2 * j + 1] = -self.p_over_j * c * dte_q;
        }
        a[6][6] = -self.p_over_j * self.f_over_p;
        let mut b = [0.0; N_STATES];
        b[2] = SQRT_2_3;
        (a, b)
    }

    /// The gradient of the instantaneous terminal voltage with respect to the state.
    pub fn terminal_voltage_gradient(&self, x: &[f64; N_STATES]) -> [f64; N_STATES] {
        let g = &self.gamma[0];
        let id = g[0] * x[0] + g[1] * x[2] + g[2] * x[4];
        let iq = g[0] * x[1] + g[1] * x[3] + g[2] * x[5];
        let mag = (id * id + iq * iq).sqrt();
        let mut c = [0.0; N_STATES];
        if mag > 0.0 {
            let s = SQRT_3_2 * self.rc / mag;
            for j in 0..3 {
                c[2 * j] = s * id * g[j];
                c[2 * j + 1] = s * iq * g[j];
            }
        }
        c
    }
}

impl ContinuousPlant<f64, N_STATES> for DwigModel {
    type Error = PlantErrorKind;

    #[inline(always)]
    fn derivative(&self, x: &[f64; N_STATES], u: f64, dx: &mut [f64; N_STATES]) {
        self.rhs(x, u, dx);
    }

    fn output(&self, x: &[f64; N_STATES], _u: f64) -> f64 {
        self.terminal_voltage(x)
    }

    fn outputs(&self, x: &[f64; N_STATES], u: f64, out: &mut [f64]) {
        let y = self.terminal_voltage(x);
        super::write_outputs(self, x, u, y, out);
    }

    fn output_names(&self) -> &[&'static str] {
        &super::OUTPUT_NAMES
    }

    fn check_input(&self, u: f64) -> Result<(), PlantErrorKind> {
        if u.is_finite() && u >= 0.0 {
            Ok(())
        } else {
            Err(PlantErrorKind::InvalidInput)
        }
    }

    fn exogenous_names(&self) -> &[&'static str] {
        &super::EXOGENOUS_NAMES
    }

    fn exogenous(&self, name: &str) -> Result<f64, PlantErrorKind> {
        match name {
            "consumer_resistance" => Ok(self.rc),
            "mechanical_torque" => Ok(self.tm),
            _ => Err(PlantErrorKind::UnknownSignal),
        }
    }

    fn set_exogenous(&mut self, name: &str, value: f64) -> Result<(), PlantErrorKind> {
        match name {
            "consumer_resistance" => {
                if !(value > 0.0 && value.is_finite()) {
                    return Err(PlantErrorKind::InvalidValue);
                }
                self.set_rc(value);
                Ok(())
            }
            "mechanical_torque" => {
                if !value.is_finite() {
                    return Err(PlantErrorKind::InvalidValue);
                }
                self.set_tm(value);
                Ok(())
            }
            _ => Err(PlantErrorKind::UnknownSignal),
        }
    }
}

/// The power flows of the DWIG at one instant, W (motor convention for the
/// windings; `excitation` > 0 when the source delivers power into the machine).
///
/// The energy balance `mechanical + excitation = load + copper + friction +
/// stored_energy_rate` holds exactly (up to rounding) because `L = Lᵀ`; see
/// [`balance_residual`](Self::balance_residual).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PowerFlows {
    /// P_m = T_m·ω_m, from the prime mover.
    pub mechanical: f64,
    /// P_exc = 1.5·u2·i2, from the excitation source (negative: it absorbs power).
    pub excitation: f64,
    /// P_load = 1.5·Rc·|i1|², into the consumer.
    pub load: f64,
    /// P_cu = 1.5·Σ R_k·|i_k|², the winding losses.
    pub copper: f64,
    /// P_fric = F·ω_m².
    pub friction: f64,
    /// d/dt (W_mag + W_kin).
    pub stored_energy_rate: f64,
}

impl PowerFlows {
    /// `P_m + P_exc − P_load − P_cu − P_fric − dW/dt`: zero up to rounding.
    pub fn balance_residual(&self) -> f64 {
        self.mechanical + self.excitation
            - self.load
            - self.copper
            - self.friction
            - self.stored_energy_rate
    }
}
