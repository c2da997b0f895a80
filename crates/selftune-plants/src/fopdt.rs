//! A continuous first-order-plus-dead-time plant, solved exactly.
//!
//! ```text
//! τ dy/dt = K u(t − L) − y + d
//! ```
//!
//! With a zero-order hold the delayed input `u(t − L)` is piecewise constant,
//! so each piece is integrated exactly: `y ← a y + (1 − a)(K u + d)`,
//! `a = exp(−Δt/τ)`. The dead time is a delay line of the input's switching
//! instants, preallocated at construction for hold intervals down to the
//! nominal sample time (a constant input adds no entry).

use std::collections::VecDeque;

use selftune_core::{Exogenous, Plant, PlantErrorKind, SteadyState};

use crate::error::{non_negative, positive, Error, ParameterError};

/// A first-order-plus-dead-time plant `τ dy/dt = K u(t − L) − y + d`.
///
/// The exogenous signal `disturbance` is `d` (an input disturbance in output
/// units, zero by default).
///
/// # Examples
///
/// ```
/// use selftune_core::{Plant, SteadyState};
/// use selftune_plants::Fopdt;
///
/// // K = 2, τ = 1 s, L = 0.5 s, sampled at 0.1 s.
/// let mut p = Fopdt::new(2.0, 1.0, 0.5, 0.1).unwrap();
/// p.initialize_steady_state(0.0).unwrap();
/// for _ in 0..5 { p.step(1.0, 0.1).unwrap(); }
/// assert!(p.output().abs() < 1e-12);          // still inside the dead time
/// for _ in 0..10 { p.step(1.0, 0.1).unwrap(); }
/// let exact = 2.0 * (1.0 - (-1.0f64).exp());  // one time constant after the delay
/// assert!((p.output() - exact).abs() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct Fopdt {
    gain: f64,
    tau: f64,
    dead_time: f64,
    t: f64,
    y: f64,
    disturbance: f64,
    /// (time the input took this value, value), oldest first.
    switches: VecDeque<(f64, f64)>,
}

impl Fopdt {
    /// The plant with static gain `gain`, time constant `time_constant` (s) and
    /// dead time `dead_time` (s), its delay line sized for hold intervals of
    /// `sample_time` (s). It starts at rest (`y = 0`, `u = 0`).
    ///
    /// # Errors
    ///
    /// [`Error::Parameter`] naming the field: a non-finite `gain`, a
    /// non-positive `time_constant` or `sample_time`, a negative `dead_time`.
    pub fn new(
        gain: f64,
        time_constant: f64,
        dead_time: f64,
        sample_time: f64,
    ) -> Result<Self, Error> {
        crate::error::finite("gain", gain)?;
        positive("time_constant", time_constant)?;
        non_negative("dead_time", dead_time)?;
        positive("sample_time", sample_time)?;
        let cap = (dead_time / sample_time).ceil();
        if cap.is_nan() || cap >= 1e7 {
            return Err(ParameterError::new(
                "dead_time",
                dead_time,
                "must be under 10⁷ sample times",
            )
            .into());
        }
        let mut switches = VecDeque::with_capacity(cap as usize + 4);
        switches.push_back((f64::NEG_INFINITY, 0.0));
        Ok(Self {
            gain,
            tau: time_constant,
            dead_time,
            t: 0.0,
            y: 0.0,
            disturbance: 0.0,
            switches,
        })
    }

    /// The static gain K.
    pub fn gain(&self) -> f64 {
        self.gain
    }
    /// The time constant τ, s.
    pub fn time_constant(&self) -> f64 {
        self.tau
    }
    /// The dead time L, s.
    pub fn dead_time(&self) -> f64 {
        self.dead_time
    }

    /// Integrates exactly from `self.t` to `t_end` with the delayed input.
    fn advance(&mut self, t_end: f64) {
        let mut t = self.t;
        while t < t_end {
            // The delayed input at t is the last switch that reached the
            // output at or before t (arrival = switch time + L; the same
            // expression decides popping and the segment's end, so every
            // segment is strictly positive).
            while self.switches.len() > 1 && self.switches[1].0 + self.dead_time <= t {
                self.switches.pop_front();
            }
            let u = self.switches[0].1;
            // It holds until the next switch arrives at the output.
            let next = self
                .switches
                .get(1)
                .map_or(f64::INFINITY, |(ts, _)| ts + self.dead_time);
            let seg_end = next.min(t_end);
            let a = (-(seg_end - t) / self.tau).exp();
            let target = self.gain * u + self.disturbance;
            self.y = a * self.y + (1.0 - a) * target;
            t = seg_end;
        }
        self.t = t_end;
    }
}

impl Plant<f64> for Fopdt {
    type Error = Error;

    fn step(&mut self, u: f64, dt: f64) -> Result<(), Error> {
        if !u.is_finite() {
            return Err(Error::InvalidInput {
                name: "u",
                value: u,
                requirement: "must be finite",
            });
        }
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(Error::InvalidStep { value: dt });
        }
        if self.switches.back().map(|s| s.1) != Some(u) {
            self.switches.push_back((self.t, u));
        }
        self.advance(self.t + dt);
        Ok(())
    }

    fn output(&self) -> f64 {
        self.y
    }

    fn outputs(&self, out: &mut [f64]) {
        out[0] = self.y;
    }

    fn output_names(&self) -> &[&'static str] {
        &["y"]
    }
}

impl Exogenous<f64> for Fopdt {
    fn exogenous_names(&self) -> &[&'static str] {
        &["disturbance"]
    }

    fn exogenous(&self, name: &str) -> Result<f64, PlantErrorKind> {
        crate::error::get_signal(name, "disturbance", self.disturbance)
    }

    fn set_exogenous(&mut self, name: &str, value: f64) -> Result<(), PlantErrorKind> {
        crate::error::set_signal(name, "disturbance", &mut self.disturbance, value)
    }
}

impl SteadyState<f64> for Fopdt {
    /// Rests the plant at `u` forever: `y = K u + d`, the delay line full of `u`.
    fn initialize_steady_state(&mut self, u: f64) -> Result<(), Error> {
        if !u.is_finite() {
            return Err(Error::InvalidInput {
                name: "u",
                value: u,
                requirement: "must be finite",
            });
        }
        self.switches.clear();
        self.switches.push_back((f64::NEG_INFINITY, u));
        self.y = self.gain * u + self.disturbance;
        Ok(())
    }

    fn steady_input(&self, y: f64) -> Result<f64, Error> {
        if self.gain == 0.0 || !y.is_finite() {
            return Err(Error::NoSteadyState {
                reason: "a zero gain or a non-finite output",
            });
        }
        Ok((y - self.disturbance) / self.gain)
    }
}
