//! The DWIG's steady state.
//!
//! At a fixed electrical speed ω the flux equations are linear: `dψ/dt = 0` is
//! a 6×6 solve (per winding k, with w = ω1 for the stator and ω1 − ω for the
//! rotor, `−R_k (Γψ_d)_k + w ψ_qk + u_dk = 0`, `−R_k (Γψ_q)_k − w ψ_dk = 0`).
//! The speed then follows from the scalar torque balance
//! `h(ω) = Te(ω) + F ω/p − T_m = 0`, solved by bisection on the *stable branch*:
//! the interval around ω1 between the motoring and the generating pull-out
//! speeds, where `Te + F ω/p` rises with ω (so a speed-up brakes the shaft).
//! The balance has a second, unstable root beyond the pull-out speed (near
//! 718 rad/s for the reference machine) that is never returned.

use super::model::{DwigModel, N_STATES};
use crate::error::Error;

/// Solves `a·x = b` for a 6×6 system by Gaussian elimination with partial pivoting.
fn solve6(mut a: [[f64; 6]; 6], mut b: [f64; 6]) -> Option<[f64; 6]> {
    for col in 0..6 {
        let mut piv = col;
        for r in col + 1..6 {
            if a[r][col].abs() > a[piv][col].abs() {
                piv = r;
            }
        }
        if a[piv][col] == 0.0 || !a[piv][col].is_finite() {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for r in col + 1..6 {
            let f = a[r][col] / a[col][col];
            if f != 0.0 {
                for c in col..6 {
                    a[r][c] -= f * a[col][c];
                }
                b[r] -= f * b[col];
            }
        }
    }
    let mut x = [0.0; 6];
    for r in (0..6).rev() {
        let mut s = b[r];
        for c in r + 1..6 {
            s -= a[r][c] * x[c];
        }
        x[r] = s / a[r][r];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

impl DwigModel {
    /// The steady-state fluxes at the fixed electrical speed `omega` with the
    /// excitation voltage `u`, and the state they make with `omega`.
    pub fn steady_state_at_speed(&self, u: f64, omega: f64) -> Option<[f64; N_STATES]> {
        let g = &self.gamma;
        let w = [self.w1, self.w1, self.w1 - omega];
        // Unknowns ordered as the state: [ψd1, ψq1, ψd2, ψq2, ψdr, ψqr].
        let mut a = [[0.0; 6]; 6];
        let mut b = [0.0; 6];
        for k in 0..3 {
            for j in 0..3 {
                a[2 * k][2 * j] = -self.r[k] * g[k][j];
                a[2 * k + 1][2 * j + 1] = -self.r[k] * g[k][j];
            }
            a[2 * k][2 * k + 1] = w[k];
            a[2 * k + 1][2 * k] = -w[k];
        }
        b[2] = -super::model::SQRT_2_3 * u;
        let psi = solve6(a, b)?;
        let mut x = [0.0; N_STATES];
        x[..6].copy_from_slice(&psi);
        x[6] = omega;
        Some(x)
    }

    /// `Te(ω) + F ω/p`: the braking torque at steady fluxes, N·m.
    fn braking_torque(&self, u: f64, omega: f64) -> Option<f64> {
        let x = self.steady_state_at_speed(u, omega)?;
        Some(self.electromagnetic_torque(&x) + self.f_over_p * omega)
    }

    /// The extremum of the braking torque on one side of ω1 (`dir = +1`:
    /// generating, the maximum; `dir = −1`: motoring, the minimum), as
    /// `(ω, torque)`. Scans in slip steps of 0.5 % up to |slip| = 1, then
    /// refines by golden-section search.
    fn pull_out(&self, u: f64, dir: f64) -> Option<(f64, f64)> {
        let w1 = self.w1;
        let s = |om: f64| self.braking_torque(u, om).map(|t| dir * t);
        let step = 0.005 * w1;
        let mut prev = (w1, s(w1)?);
        let mut best = None;
        for k in 1..=200 {
            let om = w1 + dir * step * k as f64;
            let t = s(om)?;
            if t < prev.1 {
                best = Some(k);
                break;
            }
            prev = (om, t);
        }
        let k = best? as f64;
        // The maximum of dir·T lies in [k−2, k] slip steps from ω1.
        let (mut lo, mut hi) = (w1 + dir * step * (k - 2.0).max(0.0), w1 + dir * step * k);
        let gr = 0.618_033_988_749_894_8;
        let mut c = hi - gr * (hi - lo);
        let mut d = lo + gr * (hi - lo);
        let (mut fc, mut fd) = (s(c)?, s(d)?);
        for _ in 0..80 {
            if fc > fd {
                hi = d;
                d = c;
                fd = fc;
                c = hi - gr * (hi - lo);
                fc = s(c)?;
            } else {
                lo = c;
                c = d;
                fc = fd;
                d = lo + gr * (hi - lo);
                fd = s(d)?;
            }
        }
        let om = 0.5 * (lo + hi);
        Some((om, dir * s(om)?))
    }

    /// The steady state for the excitation voltage `u` at the consumer
    /// resistance and torque in force, on the stable branch.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidInput`] for a negative or non-finite `u`;
    /// [`Error::NoSteadyState`] when the torque lies outside the range the
    /// stable branch can balance (beyond the pull-out torque at this
    /// excitation, or when `u = 0`).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_plants::Dwig;
    ///
    /// let dwig = Dwig::reference();
    /// let x = dwig.model().steady_state(462.0).unwrap();
    /// assert!((x[6] - 319.905569).abs() < 1e-5); // ω, rad/s
    /// ```
    pub fn steady_state(&self, u: f64) -> Result<[f64; N_STATES], Error> {
        super::check_excitation(u)?;
        if u == 0.0 {
            return Err(Error::NoSteadyState {
                reason: "without excitation (U_exc = 0) the machine is not magnetized",
            });
        }
        let fail = Error::NoSteadyState {
            reason: "the linear flux equations are singular at this speed",
        };
        let (w_gen, t_gen) = self.pull_out(u, 1.0).ok_or(Error::NoSteadyState {
            reason: "no generating pull-out torque found within slip −100 %",
        })?;
        let (w_mot, t_mot) = self.pull_out(u, -1.0).ok_or(Error::NoSteadyState {
            reason: "no motoring pull-out torque found within slip +100 %",
        })?;
        let tm = self.tm;
        if tm >= t_gen {
            return Err(Error::NoSteadyState {
                reason: "the mechanical torque exceeds the pull-out torque at this excitation",
            });
        }
        if tm <= t_mot {
            return Err(Error::NoSteadyState {
                reason: "the load torque exceeds the motoring pull-out torque at this excitation",
            });
        }
        // h is increasing on [w_mot, w_gen]: bisection.
        let (mut lo, mut hi) = (w_mot, w_gen);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            let h = self.braking_torque(u, mid).ok_or(fail)? - tm;
            if h > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        self.steady_state_at_speed(u, 0.5 * (lo + hi)).ok_or(fail)
    }

    /// The excitation voltage whose steady state has the terminal voltage `y`
    /// (RMS line-to-line, V), at the consumer resistance and torque in force.
    ///
    /// At a fixed speed the terminal voltage is proportional to `U_exc`, so the
    /// iteration `U ← U·y/y(U)` converges in a few steps (the speed depends on
    /// `U_exc` only weakly).
    ///
    /// # Errors
    ///
    /// [`Error::InvalidInput`] naming `terminal_voltage` for a non-positive or
    /// non-finite `y`; [`Error::NoSteadyState`] when `y` is unreachable (the
    /// torque exceeds the pull-out torque on the way).
    pub fn steady_input(&self, y: f64) -> Result<f64, Error> {
        if !(y > 0.0 && y.is_finite()) {
            return Err(Error::InvalidInput {
                name: "terminal_voltage",
                value: y,
                requirement: "a requested terminal voltage must be positive and finite",
            });
        }
        // Start from the fixed-speed estimate at the current nominal excitation scale.
        let mut u = self.circuit.excitation_voltage.max(1.0);
        let mut prev = f64::NAN;
        for _ in 0..60 {
            let x = self.steady_state(u)?;
            let yu = self.terminal_voltage(&x);
            if yu.is_nan() || yu <= 0.0 {
                break;
            }
            let next = u * y / yu;
            if (next - u).abs() <= 1e-13 * u || next == prev {
                return Ok(next);
            }
            prev = u;
            u = next;
        }
        Err(Error::NoSteadyState {
            reason: "the excitation voltage for this terminal voltage did not converge",
        })
    }
}
