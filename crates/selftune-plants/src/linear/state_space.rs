//! The sampled state-space plant: exact zero-order hold and an exact dead time.

use selftune_core::{Exogenous, Plant, PlantErrorKind, SteadyState};

use super::delay::DelayLine;
use super::error::{check_finite, ModelError};
use super::model::Model;
use super::zoh::ZohCache;
use crate::error::{non_negative, positive, Error, ParameterError};

/// The delay ring's room when no sample time is given (it grows if needed).
const DEFAULT_RING: usize = 16;

/// The largest order stepped on fixed arrays when there is no dead time.
const SMALL: usize = 4;

/// The discretization of the last hold length of a small plant without dead
/// time, copied out of the cache into fixed arrays with `C`: the step then
/// runs on compile-time sizes (no lookup, no bounds checks, no dispatch on
/// the order but a loop of `n` columns).
#[derive(Debug, Clone)]
struct Hot {
    /// The hold length of `phi` and `gamma` (NaN: none yet).
    h: f64,
    /// The order `n` (the arrays are zero past it).
    n: usize,
    /// `Φ` by columns (`phi[j][i] = Φᵢⱼ`): row `i`'s sums for two `i` at a
    /// time then load as one vector.
    phi: [[f64; SMALL]; SMALL],
    gamma: [f64; SMALL],
    c: [f64; SMALL],
}

/// A continuous, strictly proper SISO plant
/// `dx/dt = A x + B (u(t − L) + d)`, `y = C x`, sampled exactly.
///
/// Each hold is integrated by its zero-order-hold discretization
/// `x ← Φ x + Γ u` (the matrix exponential of `[[A, B], [0, 0]]·h`, cached
/// for the hold lengths last used); the dead time `L ≥ 0` (any value) delays
/// the held input exactly, a hold over which the delayed input switches being
/// split at the switching instant. The exogenous signal `disturbance` is `d`,
/// a load disturbance at the input (not delayed, zero by default). The one
/// output is `y`, the input `u`. The plant starts at rest (`x = 0`, the delay
/// line holding `u = 0`).
///
/// # Examples
///
/// A mass on a spring with damping, `ÿ + 0.4 ẏ + y = u`, after a unit step:
///
/// ```
/// use selftune_core::Plant;
/// use selftune_plants::StateSpacePlant;
///
/// let a = vec![vec![0.0, 1.0], vec![-1.0, -0.4]];
/// let mut p = StateSpacePlant::new(a, vec![0.0, 1.0], vec![1.0, 0.0])?;
/// for _ in 0..100 { p.step(1.0, 0.05)?; }
/// // y(t) = 1 − e^{−ζt}(cos ω_d t + ζ/ω_d sin ω_d t), ζ = 0.2, ω_d = √(1 − ζ²)
/// let (z, wd, t) = (0.2_f64, (1.0 - 0.04_f64).sqrt(), 5.0);
/// let exact = 1.0 - (-z * t).exp() * ((wd * t).cos() + z / wd * (wd * t).sin());
/// assert!((p.output() - exact).abs() < 1e-12);
/// # Ok::<(), selftune_plants::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct StateSpacePlant {
    model: Model,
    dead_time: f64,
    /// The state of a plant of order `n ≤ SMALL`, inline (its first `n`
    /// entries; the rest are ±0 and never read): a caller's loop reaches it
    /// without a pointer; the small step stores it whole and loads its `n`
    /// entries one by one.
    xs: [f64; SMALL],
    /// The state of a larger plant (empty for `n ≤ SMALL`).
    x: Vec<f64>,
    next: Vec<f64>,
    y: f64,
    disturbance: f64,
    line: DelayLine,
    zoh: ZohCache,
    hot: Hot,
}

/// The builder of a [`StateSpacePlant`]: infallible setters, one [`build`](Self::build).
#[derive(Debug, Clone)]
#[must_use]
pub struct StateSpaceBuilder {
    a: Vec<Vec<f64>>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: f64,
    dead_time: f64,
    sample_time: Option<f64>,
}

impl StateSpaceBuilder {
    /// The direct feedthrough `d` (0): anything else is refused by `build`
    /// (a plant's output cannot depend on the input of the same instant).
    pub fn d(mut self, d: f64) -> Self {
        self.d = d;
        self
    }

    /// The dead time `L`, s (0): any non-negative value.
    pub fn dead_time(mut self, dead_time: f64) -> Self {
        self.dead_time = dead_time;
        self
    }

    /// The nominal hold interval, s: the delay line is preallocated for holds
    /// down to it, so steps of that length never allocate (without it the
    /// line starts with room for 16 holds and grows when needed).
    pub fn sample_time(mut self, sample_time: f64) -> Self {
        self.sample_time = Some(sample_time);
        self
    }

    /// Checks the model and builds the plant at rest.
    ///
    /// # Errors
    ///
    /// [`Error::Model`] naming the key: an empty `a`, a non-square `a`, `b` or
    /// `c` of another length, a non-finite entry, `d ≠ 0`
    /// ([`ModelError::DirectFeedthrough`]). [`Error::Parameter`] for a
    /// negative or non-finite `dead_time`, a `sample_time` that is not
    /// positive and finite, or a dead time of 10⁷ sample times or more.
    pub fn build(self) -> Result<StateSpacePlant, Error> {
        let model = Model::state_space(&self.a, &self.b, &self.c, self.d)?;
        StateSpacePlant::from_model(model, self.dead_time, self.sample_time)
    }
}

impl StateSpacePlant {
    /// The builder of the plant `dx/dt = A x + B u`, `y = C x`: `a` by rows
    /// (`n` rows of `n`), `b` and `c` of `n` entries each.
    pub fn builder(a: Vec<Vec<f64>>, b: Vec<f64>, c: Vec<f64>) -> StateSpaceBuilder {
        StateSpaceBuilder {
            a,
            b,
            c,
            d: 0.0,
            dead_time: 0.0,
            sample_time: None,
        }
    }

    /// The plant without dead time: `builder(a, b, c).build()`.
    ///
    /// # Errors
    ///
    /// As [`StateSpaceBuilder::build`].
    pub fn new(a: Vec<Vec<f64>>, b: Vec<f64>, c: Vec<f64>) -> Result<Self, Error> {
        Self::builder(a, b, c).build()
    }

    pub(crate) fn from_model(
        model: Model,
        dead_time: f64,
        sample_time: Option<f64>,
    ) -> Result<Self, Error> {
        non_negative("dead_time", dead_time)?;
        let ring = match sample_time {
            Some(ts) => {
                positive("sample_time", ts)?;
                let holds = (dead_time / ts).ceil();
                if holds >= 1e7 {
                    return Err(ParameterError::new(
                        "dead_time",
                        dead_time,
                        "must be under 10⁷ sample times",
                    )
                    .into());
                }
                holds as usize + 4
            }
            None => DEFAULT_RING,
        };
        let n = model.n;
        let mut c = [0.0; SMALL];
        for (ci, mi) in c.iter_mut().zip(&model.c) {
            *ci = *mi;
        }
        Ok(Self {
            hot: Hot {
                h: f64::NAN,
                n,
                phi: [[0.0; SMALL]; SMALL],
                gamma: [0.0; SMALL],
                c,
            },
            dead_time,
            xs: [0.0; SMALL],
            x: if n > SMALL { vec![0.0; n] } else { Vec::new() },
            next: vec![0.0; n],
            y: 0.0,
            disturbance: 0.0,
            line: DelayLine::new(dead_time, if dead_time > 0.0 { ring } else { 0 }, 0.0),
            zoh: ZohCache::new(n),
            model,
        })
    }

    /// The number of states `n`.
    pub fn order(&self) -> usize {
        self.model.n
    }
    /// `A`, row-major `n×n`.
    pub fn a(&self) -> &[f64] {
        &self.model.a
    }
    /// `B`.
    pub fn b(&self) -> &[f64] {
        &self.model.b
    }
    /// `C`.
    pub fn c(&self) -> &[f64] {
        &self.model.c
    }
    /// The dead time `L`, s.
    pub fn dead_time(&self) -> f64 {
        self.dead_time
    }
    /// The state `x`.
    pub fn state(&self) -> &[f64] {
        let n = self.model.n;
        if n <= SMALL {
            &self.xs[..n]
        } else {
            &self.x
        }
    }

    /// The state `x`, mutable.
    fn state_mut(&mut self) -> &mut [f64] {
        let n = self.model.n;
        if n <= SMALL {
            &mut self.xs[..n]
        } else {
            &mut self.x
        }
    }

    /// Whether the plant has a steady state: `A` non-singular, no pole at
    /// `s = 0` (an integrator has none). For an unstable `A` the steady state
    /// is an equilibrium the plant leaves at the smallest perturbation.
    pub fn has_steady_state(&self) -> bool {
        self.model.unit_steady_state.is_some()
    }

    /// The static gain `−C A⁻¹ B` (`None` without a steady state).
    pub fn static_gain(&self) -> Option<f64> {
        self.model
            .unit_steady_state
            .as_ref()
            .map(|x| self.model.output(x))
    }

    /// Replaces the state; the delay line keeps the inputs in flight.
    ///
    /// # Errors
    ///
    /// [`Error::Model`] naming `initial_state`: another length than the
    /// order, or a non-finite entry.
    pub fn set_state(&mut self, x: &[f64]) -> Result<(), Error> {
        if x.len() != self.model.n {
            return Err(ModelError::Length {
                key: "initial_state",
                expected: self.model.n,
                found: x.len(),
            }
            .into());
        }
        check_finite("initial_state", x)?;
        self.state_mut().copy_from_slice(x);
        self.y = self.model.output(self.state());
        Ok(())
    }

    /// Puts the plant at rest: `x = 0`, the delay line holding `u`.
    pub fn rest(&mut self, u: f64) {
        self.state_mut().fill(0.0);
        self.y = 0.0;
        self.line.fill(u);
    }

    /// One segment of constant input `v` over `h`: `next ← Φ next + Γ (v + d)`.
    #[inline]
    fn segment(model: &Model, zoh: &mut ZohCache, next: &mut [f64], h: f64, v: f64) {
        let (phi, gamma) = zoh.get(model, h);
        super::state_update::update(phi, gamma, next, v);
    }

    /// Copies the discretization for holds of `h` into [`Hot`] (small plants
    /// without dead time only).
    #[cold]
    #[inline(never)]
    fn load_hot(&mut self, h: f64) {
        let n = self.model.n;
        let (phi, gamma) = self.zoh.get(&self.model, h);
        for i in 0..n {
            for j in 0..n {
                self.hot.phi[j][i] = phi[i * n + j];
            }
        }
        self.hot.gamma[..n].copy_from_slice(gamma);
        self.hot.h = h;
    }

    /// One step of a plant of order `n ≤ SMALL` without dead time:
    /// `next = Γ v`, then `next += Φ_{·j} x_j` for the `n` columns, then
    /// `y = C next`, on the `SMALL`-wide arrays.
    ///
    /// The rows are `SMALL` wide (`Φ`, `Γ` are zero past `n`, so the rows
    /// past `n` are zeros, stored past `state()` and never read back), the
    /// columns exactly `n`: each state entry is the sum of
    /// [`state_update::update_into`](super::state_update), in the same order, without
    /// padding terms (the same bits). The column loop runs `n` times, a
    /// trip count that never changes (perfectly predicted); a loop of the
    /// order rather than `SMALL` columns with zero padding takes the
    /// padding's last add off the loop-carried chain `x → Φ x`, and each
    /// entry of `x` is loaded alone, from within one of the previous step's
    /// 16-byte stores, which forward to it (steps sized to `n` with
    /// compile-time lengths compiled to a 16-byte load of `x₁, x₂` across
    /// two stores: no forwarding, 2.5× slower; see `benches/README.md`,
    /// "Fourth pass"). The output
    /// sums the `SMALL` entries (`C` is zero past `n`: the same bits as the
    /// model's output, a zero's sign aside).
    ///
    /// The checks: the caller compared `dt` with the hold length of the
    /// copy, which is only ever a valid `dt`. One finiteness test, of the
    /// new output `y`: a non-finite entry of the new state makes `y`
    /// non-finite (`c·∞` is ±∞; `0·∞` and `∞ − ∞` are NaN), so `y` is finite
    /// only when the whole state is (or a sum of finite terms overflowed,
    /// which counts as diverged, as for the DWIG); a non-finite `u` makes
    /// `Γ u` non-finite, and [`small_failure`] tells the two errors apart.
    #[inline(always)]
    fn step_small(&mut self, u: f64) -> Result<(), Error> {
        let hot = &self.hot;
        let v = u + self.disturbance;
        let mut next = [0.0; SMALL];
        for i in 0..SMALL {
            next[i] = hot.gamma[i] * v;
        }
        for (col, xj) in hot.phi.iter().zip(&self.xs).take(hot.n) {
            for i in 0..SMALL {
                next[i] += col[i] * xj;
            }
        }
        let y = hot.c.iter().zip(&next).map(|(c, x)| c * x).sum::<f64>();
        if !y.is_finite() {
            return Err(small_failure(u));
        }
        self.xs = next;
        self.y = y;
        Ok(())
    }
}

/// The error of a small step whose new state is not finite: a non-finite
/// `u` first (as [`check_step`] would report it), else the state.
#[cold]
#[inline(never)]
fn small_failure(u: f64) -> Error {
    if u.is_finite() {
        Error::NonFiniteState
    } else {
        invalid_step(u, 1.0)
    }
}

#[inline]
fn check_step(u: f64, dt: f64) -> Result<(), Error> {
    // `u·0 + dt·0` is ±0 when both are finite and NaN otherwise: both
    // finiteness tests in three flops (NaN fails `dt > 0` too).
    if !(u * 0.0 + dt * 0.0 == 0.0 && dt > 0.0) {
        return Err(invalid_step(u, dt));
    }
    Ok(())
}

/// The error of a non-finite `u` or of a `dt` that is not positive and finite.
#[cold]
#[inline(never)]
fn invalid_step(u: f64, dt: f64) -> Error {
    if !u.is_finite() {
        Error::InvalidInput {
            name: "u",
            value: u,
            requirement: "must be finite",
        }
    } else {
        Error::InvalidStep { value: dt }
    }
}

impl Plant<f64> for StateSpacePlant {
    type Error = Error;

    // Always inlined: the small path is a few dozen instructions, the rest
    // is out of line in `step_general`.
    #[inline(always)]
    fn step(&mut self, u: f64, dt: f64) -> Result<(), Error> {
        // `hot.h` is NaN but for a small plant without dead time, and then
        // the last valid hold length: equal, `dt` needs no other check.
        if self.hot.h == dt {
            return self.step_small(u);
        }
        self.step_general(u, dt)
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

impl StateSpacePlant {
    /// The step of a larger plant or one with a dead time (out of line, so
    /// that the small path inlines into its caller).
    #[inline(never)]
    fn step_general(&mut self, u: f64, dt: f64) -> Result<(), Error> {
        check_step(u, dt)?;
        if self.dead_time == 0.0 && self.model.n <= SMALL {
            // A new hold length: load its discretization, take the small path.
            self.load_hot(dt);
            return self.step_small(u);
        }
        let n = self.model.n;
        let x: &[f64] = if n <= SMALL { &self.xs[..n] } else { &self.x };
        let (model, zoh, next, d) = (&self.model, &mut self.zoh, &mut self.next, self.disturbance);
        if self.dead_time == 0.0 {
            // One segment: from x into next, without a copy.
            let (phi, gamma) = zoh.get(model, dt);
            super::state_update::update_into(phi, gamma, x, next, u + d);
        } else {
            next.copy_from_slice(x);
            self.line
                .advance(u, dt, |h, v| Self::segment(model, zoh, next, h, v + d));
        }
        // One sum instead of a test per state: it is finite when every state
        // is (a sum that overflows from finite states near f64::MAX counts as
        // diverged too, as for the DWIG).
        if !self.next.iter().sum::<f64>().is_finite() {
            return Err(Error::NonFiniteState);
        }
        if n <= SMALL {
            self.xs[..n].copy_from_slice(&self.next);
        } else {
            core::mem::swap(&mut self.x, &mut self.next);
        }
        self.y = self.model.output(self.state());
        Ok(())
    }
}

impl Exogenous<f64> for StateSpacePlant {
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

impl SteadyState<f64> for StateSpacePlant {
    /// Rests the plant at the constant input `u`: `x = −A⁻¹B (u + d)`, the
    /// delay line full of `u`.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidInput`] for a non-finite `u`; [`Error::NoSteadyState`]
    /// for a plant with a pole at `s = 0` (see
    /// [`has_steady_state`](StateSpacePlant::has_steady_state)).
    fn initialize_steady_state(&mut self, u: f64) -> Result<(), Error> {
        check_step(u, 1.0)?;
        let unit = self
            .model
            .unit_steady_state
            .as_ref()
            .ok_or(NO_STEADY_STATE)?;
        let d = self.disturbance;
        let n = self.model.n;
        let x: &mut [f64] = if n <= SMALL {
            &mut self.xs[..n]
        } else {
            &mut self.x
        };
        for (x, s) in x.iter_mut().zip(unit) {
            *x = s * (u + d);
        }
        self.y = self.model.output(self.state());
        self.line.fill(u);
        Ok(())
    }

    /// `y / K − d`, `K` the static gain.
    ///
    /// # Errors
    ///
    /// [`Error::NoSteadyState`] without a steady state or with a zero static
    /// gain, or for a non-finite `y`.
    fn steady_input(&self, y: f64) -> Result<f64, Error> {
        let k = self.static_gain().ok_or(NO_STEADY_STATE)?;
        if k == 0.0 || !y.is_finite() {
            return Err(Error::NoSteadyState {
                reason: "a zero static gain or a non-finite output",
            });
        }
        Ok(y / k - self.disturbance)
    }
}

/// The error of a plant with a pole at `s = 0`.
const NO_STEADY_STATE: Error = Error::NoSteadyState {
    reason: "the model has a pole at s = 0 (an integrator): it has no steady state; \
             start it at rest or at `initial_state`",
};

#[cfg(test)]
mod tests {
    use super::*;

    /// The fixed-array path of orders 1–4 against the general kernel on the
    /// same model, bit for bit: `x ← Φ x + Γ (u + d)` through the cache and
    /// `state_update::update_into`, `y = C x`, with the hold length switching
    /// (each switch reloads the small path's copy) and a disturbance.
    #[test]
    fn the_small_path_is_bit_identical_to_the_general_kernel() {
        for n in 1..=SMALL {
            // A stable, non-symmetric A with distinct entries.
            let a: Vec<Vec<f64>> = (0..n)
                .map(|i| {
                    (0..n)
                        .map(|j| {
                            if i == j {
                                -1.0 - i as f64
                            } else {
                                0.3 / (1.0 + (i + 2 * j) as f64)
                            }
                        })
                        .collect()
                })
                .collect();
            let b: Vec<f64> = (0..n).map(|i| 1.0 / (1.0 + i as f64)).collect();
            let c: Vec<f64> = (0..n).map(|i| 0.7 - 0.2 * i as f64).collect();
            let mut p = StateSpacePlant::new(a, b, c).unwrap();
            p.set_exogenous("disturbance", 0.125).unwrap();
            let model = p.model.clone();
            let mut zoh = ZohCache::new(n);
            let mut x = vec![0.0; n];
            let mut next = vec![0.0; n];
            for k in 0..200 {
                let u = f64::from(k % 7) - 2.5;
                let dt = if (k / 17) % 2 == 0 { 0.01 } else { 0.037 };
                p.step(u, dt).unwrap();
                let (phi, gamma) = zoh.get(&model, dt);
                super::super::state_update::update_into(phi, gamma, &x, &mut next, u + 0.125);
                core::mem::swap(&mut x, &mut next);
                let y = model.output(&x);
                for (s, r) in p.state().iter().zip(&x) {
                    assert_eq!(s.to_bits(), r.to_bits(), "n = {n}, k = {k}");
                }
                assert_eq!(p.output().to_bits(), y.to_bits(), "n = {n}, k = {k}");
            }
        }
    }
}
