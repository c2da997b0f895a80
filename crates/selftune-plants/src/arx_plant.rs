//! A discrete ARX or ARMAX plant with known parameters: the workhorse of
//! property tests and examples, since an estimator run on it must recover θ.
//!
//! ```text
//! A(q⁻¹) y_t = B(q⁻¹) u_{t−nk} + bias + d + C(q⁻¹) e_t,   e_t ~ N(0, σ²) (optional, seeded)
//! ```
//!
//! with θ laid out as in [`ArxParameters`]
//! (`[a1…a_na, b0…b_{nb−1}, c1…c_nc(, bias)]`), `d` the exogenous signal
//! `offset` (a step load disturbance, zero by default) and `B` scaled by the
//! exogenous signal `gain` (1 by default: a scenario `[[event]]` with
//! `signal = "gain"`, `scale = 5` makes the plant five times as sensitive). The ARX plant is the
//! `nc = 0` case (`C = 1`, [`ArxOrders::new`]); ARMAX orders come from
//! [`ArxOrders::armax`], and `C` must have every root inside the unit circle.
//! One [`Plant::step`] is one sample: `dt` must equal the plant's sample time.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use selftune_core::{ArxOrders, ArxParameters, Exogenous, Plant, PlantErrorKind, SteadyState};
use selftune_kernels::ArxRegressor;

use crate::error::{positive, Error, ParameterError};

/// A discrete ARX/ARMAX plant `A(q⁻¹) y = B(q⁻¹) u_{t−nk} + bias + d + C(q⁻¹) e` with known θ.
///
/// It starts at rest (zero history) unless put into a steady state with
/// [`SteadyState::initialize_steady_state`].
///
/// # Examples
///
/// ```
/// use selftune_core::{ArxOrders, Plant, SteadyState};
/// use selftune_plants::ArxPlant;
///
/// // y_t = 0.5 y_{t−1} + 2 u_{t−1}: static gain 4.
/// let orders = ArxOrders::new(1, 1, 1).unwrap();
/// let mut p = ArxPlant::new(orders, &[-0.5, 2.0], 0.01).unwrap();
/// p.step(1.0, 0.01).unwrap();
/// assert_eq!(p.output(), 2.0);
/// p.step(1.0, 0.01).unwrap();
/// assert_eq!(p.output(), 3.0);
/// assert_eq!(p.steady_input(4.0).unwrap(), 1.0);
/// assert!(p.step(1.0, 0.02).is_err()); // one step is one sample
///
/// // ARMAX: C = 1 + 0.5 q⁻¹ colours the noise; C = 1 + 2 q⁻¹ is refused.
/// let armax = ArxOrders::armax(1, 1, 1, 1).unwrap();
/// assert!(ArxPlant::new(armax, &[-0.5, 2.0, 0.5], 0.01).is_ok());
/// assert!(ArxPlant::new(armax, &[-0.5, 2.0, 2.0], 0.01).is_err());
/// ```
#[derive(Debug, Clone)]
pub struct ArxPlant {
    orders: ArxOrders,
    theta: Vec<f64>,
    regressor: ArxRegressor<f64, Vec<f64>>,
    phi: Vec<f64>,
    sample_time: f64,
    y: f64,
    offset: f64,
    /// The factor on `B` (the exogenous signal `gain`, 1 by default).
    gain: f64,
    noise: Option<(Normal<f64>, ChaCha8Rng)>,
    /// `e_{t−1} … e_{t−nc}`, newest first (empty for ARX).
    noise_history: Vec<f64>,
}

impl ArxPlant {
    /// The plant with `orders`, parameters `theta` and the sample time `sample_time` (s).
    ///
    /// # Errors
    ///
    /// [`Error::Parameter`] naming `theta` (wrong length or a non-finite entry),
    /// `c` (a noise polynomial with a root on or outside the unit circle,
    /// Schur–Cohn test) or `sample_time` (not positive and finite).
    pub fn new(orders: ArxOrders, theta: &[f64], sample_time: f64) -> Result<Self, Error> {
        let Ok(params) = ArxParameters::new(orders, theta) else {
            return Err(ParameterError::new(
                "theta",
                theta.len() as f64,
                "must have na + nb + nc (+1 with a constant) entries",
            )
            .into());
        };
        if let Some(v) = theta.iter().copied().find(|v| !v.is_finite()) {
            return Err(ParameterError::new("theta", v, "every entry must be finite").into());
        }
        let mut c = vec![1.0];
        c.extend_from_slice(params.c());
        if !selftune_kernels::schur_cohn::is_schur_stable(&c, 1.0) {
            return Err(ParameterError::new(
                "c",
                params.c().first().copied().unwrap_or(0.0),
                "the noise polynomial C must have every root inside the unit circle",
            )
            .into());
        }
        positive("sample_time", sample_time)?;
        let regressor = ArxRegressor::new(orders)
            .map_err(|_| ParameterError::new("orders", 0.0, "the regressor could not be built"))?;
        Ok(Self {
            orders,
            theta: theta.to_vec(),
            regressor,
            phi: vec![0.0; orders.n_regressors()],
            sample_time,
            y: 0.0,
            offset: 0.0,
            gain: 1.0,
            noise: None,
            noise_history: vec![0.0; orders.nc()],
        })
    }

    /// The same plant with Gaussian equation noise `e_t ~ N(0, std_dev²)`
    /// drawn from a ChaCha8 generator seeded with `seed`.
    ///
    /// # Errors
    ///
    /// [`Error::Parameter`] naming `noise_std_dev` if it is negative or not finite.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_core::{ArxOrders, Plant};
    /// use selftune_plants::ArxPlant;
    ///
    /// let o = ArxOrders::new(1, 1, 1).unwrap();
    /// let run = |seed| {
    ///     let mut p = ArxPlant::new(o, &[-0.5, 1.0], 1.0).unwrap().with_noise(0.1, seed).unwrap();
    ///     (0..10).map(|_| { p.step(1.0, 1.0).unwrap(); p.output() }).collect::<Vec<_>>()
    /// };
    /// assert_eq!(run(7), run(7)); // deterministic
    /// assert_ne!(run(7), run(8));
    /// ```
    pub fn with_noise(mut self, std_dev: f64, seed: u64) -> Result<Self, Error> {
        crate::error::non_negative("noise_std_dev", std_dev)?;
        let normal = Normal::new(0.0, std_dev).map_err(|_| {
            ParameterError::new("noise_std_dev", std_dev, "must be non-negative and finite")
        })?;
        self.noise = Some((normal, ChaCha8Rng::seed_from_u64(seed)));
        Ok(self)
    }

    /// The orders.
    pub fn orders(&self) -> ArxOrders {
        self.orders
    }

    /// The true parameters θ.
    pub fn theta(&self) -> &[f64] {
        &self.theta
    }

    /// The sample time, s.
    pub fn sample_time(&self) -> f64 {
        self.sample_time
    }

    fn parameters(&self) -> ArxParameters<'_, f64> {
        // The length was checked at construction.
        match ArxParameters::new(self.orders, &self.theta) {
            Ok(p) => p,
            Err(_) => unreachable!("θ's length is checked in ArxPlant::new"),
        }
    }

    fn constant(&self) -> f64 {
        self.parameters().bias().unwrap_or(0.0) + self.offset
    }
}

impl Plant<f64> for ArxPlant {
    type Error = Error;

    /// Applies `u_t` and produces `y_{t+1}`.
    fn step(&mut self, u: f64, dt: f64) -> Result<(), Error> {
        if !u.is_finite() {
            return Err(Error::InvalidInput {
                name: "u",
                value: u,
                requirement: "must be finite",
            });
        }
        if !(dt.is_finite() && (dt - self.sample_time).abs() <= 1e-9 * self.sample_time) {
            return Err(Error::InvalidStep { value: dt });
        }
        self.regressor.push_input(u);
        let na = self.orders.na();
        let n = na + self.orders.nb();
        let mut phi = core::mem::take(&mut self.phi);
        self.regressor.regressor(&mut phi);
        // B's coefficients times `gain` (exact for the default gain 1, so the
        // output is bit-identical to the unscaled plant's)
        let gain = self.gain;
        let mut y: f64 = phi[..n]
            .iter()
            .zip(&self.theta[..n])
            .enumerate()
            .map(|(i, (p, t))| if i < na { p * t } else { p * (t * gain) })
            .sum();
        self.phi = phi;
        let nc = self.noise_history.len();
        if nc > 0 {
            let c = &self.theta[n..n + nc];
            y += c
                .iter()
                .zip(&self.noise_history)
                .map(|(c, e)| c * e)
                .sum::<f64>();
        }
        y += self.constant();
        let mut e = 0.0;
        if let Some((normal, rng)) = &mut self.noise {
            e = normal.sample(rng);
            y += e;
        }
        if nc > 0 {
            self.noise_history.copy_within(..nc - 1, 1);
            self.noise_history[0] = e;
        }
        self.regressor.push_output(y);
        self.y = y;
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

/// The exogenous signals: `offset` (the load `d`, 0) and `gain` (the factor
/// on `B`, 1).
impl Exogenous<f64> for ArxPlant {
    fn exogenous_names(&self) -> &[&'static str] {
        &["offset", "gain"]
    }

    fn exogenous(&self, name: &str) -> Result<f64, PlantErrorKind> {
        match name {
            "gain" => Ok(self.gain),
            _ => crate::error::get_signal(name, "offset", self.offset),
        }
    }

    fn set_exogenous(&mut self, name: &str, value: f64) -> Result<(), PlantErrorKind> {
        match name {
            "gain" => crate::error::set_signal(name, "gain", &mut self.gain, value),
            _ => crate::error::set_signal(name, "offset", &mut self.offset, value),
        }
    }
}

impl SteadyState<f64> for ArxPlant {
    /// Fills the history as if the plant had rested at `u` forever (noise-free).
    fn initialize_steady_state(&mut self, u: f64) -> Result<(), Error> {
        if !u.is_finite() {
            return Err(Error::InvalidInput {
                name: "u",
                value: u,
                requirement: "must be finite",
            });
        }
        let p = self.parameters();
        let a1 = p.a_at_one();
        if a1 == 0.0 {
            return Err(Error::NoSteadyState {
                reason: "A(1) = 0: the plant integrates",
            });
        }
        let y = (self.gain * p.b_at_one() * u + self.constant()) / a1;
        self.regressor.fill(y, u);
        self.y = y;
        Ok(())
    }

    fn steady_input(&self, y: f64) -> Result<f64, Error> {
        let p = self.parameters();
        let b1 = self.gain * p.b_at_one();
        if b1 == 0.0 || !y.is_finite() {
            return Err(Error::NoSteadyState {
                reason: "B(1) = 0 (no static gain) or a non-finite output",
            });
        }
        Ok((p.a_at_one() * y - self.constant()) / b1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ARMAX plant's output equals `(B u + C e)/A` by a hand recursion,
    /// with `e` recovered from the ARX plant of the same seed (`A e_t = …`).
    #[test]
    fn armax_output_is_the_coloured_recursion() {
        let (a, b, c) = ([-1.5, 0.7], [1.0, 0.5], [-0.5, 0.2]);
        let arx = ArxOrders::new(2, 2, 1).unwrap();
        let armax = ArxOrders::armax(2, 2, 2, 1).unwrap();
        let theta_arx = [a[0], a[1], b[0], b[1]];
        let theta = [a[0], a[1], b[0], b[1], c[0], c[1]];
        let mut p_arx = ArxPlant::new(arx, &theta_arx, 1.0)
            .unwrap()
            .with_noise(0.3, 11)
            .unwrap();
        let mut p = ArxPlant::new(armax, &theta, 1.0)
            .unwrap()
            .with_noise(0.3, 11)
            .unwrap();
        let (mut y, mut ya, mut u, mut e) = ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
        for t in 0..500 {
            let ut = if (t * 7) % 5 < 2 { 1.0 } else { -1.0 };
            p_arx.step(ut, 1.0).unwrap();
            p.step(ut, 1.0).unwrap();
            // shift: index 0 is the newest
            u = [ut, u[0], u[1]];
            ya = [p_arx.output(), ya[0], ya[1]];
            // the ARX plant: A ya = B u + e  ⇒  e_t = A ya − B u
            let et = ya[0] + a[0] * ya[1] + a[1] * ya[2] - b[0] * u[0] - b[1] * u[1];
            e = [et, e[0], e[1]];
            let yt = -a[0] * y[0] - a[1] * y[1]
                + b[0] * u[0]
                + b[1] * u[1]
                + e[0]
                + c[0] * e[1]
                + c[1] * e[2];
            y = [yt, y[0], y[1]];
            assert!((p.output() - yt).abs() < 1e-9, "t = {t}");
        }
    }

    /// `gain = g` is the plant with `B` replaced by `g·B`, sample for sample,
    /// and its steady state has `g` times the static gain.
    #[test]
    fn the_gain_signal_scales_b() {
        let o = ArxOrders::new(2, 2, 1).unwrap();
        let theta = [-1.2, 0.5, 0.3, 0.2];
        let scaled = [-1.2, 0.5, 1.5, 1.0];
        let mut p = ArxPlant::new(o, &theta, 1.0)
            .unwrap()
            .with_noise(0.1, 3)
            .unwrap();
        let mut q = ArxPlant::new(o, &scaled, 1.0)
            .unwrap()
            .with_noise(0.1, 3)
            .unwrap();
        assert_eq!(p.exogenous("gain"), Ok(1.0));
        p.set_exogenous("gain", 5.0).unwrap();
        assert_eq!(p.exogenous_names(), &["offset", "gain"]);
        for t in 0..200 {
            let u = if (t * 7) % 5 < 2 { 1.0 } else { -1.0 };
            p.step(u, 1.0).unwrap();
            q.step(u, 1.0).unwrap();
            assert!((p.output() - q.output()).abs() < 1e-12, "t = {t}");
        }
        // static gain B(1)/A(1) = 0.5/0.3, times 5
        assert!((p.steady_input(5.0 * 0.5 / 0.3).unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(
            p.set_exogenous("gain", f64::NAN),
            Err(PlantErrorKind::InvalidValue)
        );
        assert_eq!(
            p.set_exogenous("gian", 1.0),
            Err(PlantErrorKind::UnknownSignal)
        );
        p.set_exogenous("offset", 2.0).unwrap();
        assert_eq!(
            (p.exogenous("offset"), p.exogenous("gain")),
            (Ok(2.0), Ok(5.0))
        );
    }

    #[test]
    fn an_unstable_noise_polynomial_is_refused() {
        let o = ArxOrders::armax(1, 1, 2, 1).unwrap();
        // C = 1 − 2.5 q⁻¹ + q⁻²: a root at z = 2
        let err = ArxPlant::new(o, &[-0.5, 1.0, -2.5, 1.0], 1.0).unwrap_err();
        assert!(err.to_string().contains("noise polynomial"), "{err}");
        assert!(matches!(&err, Error::Parameter(p) if p.field == "c"));
        assert!(ArxPlant::new(o, &[-0.5, 1.0, -1.5, 0.7], 1.0).is_ok());
    }
}
