//! How well a fixed ARX/ARMAX model fits a record, and how well the record
//! excites it: the fit measures of `selftune identify`.
//!
//! - **NRMSE fit** ([`nrmse_fit`]), in percent, as MATLAB's `compare`:
//!   `fit = 100·(1 − ‖y − ŷ‖₂ / ‖y − ȳ‖₂)`; 100 for a perfect model, 0 for
//!   the mean, negative for worse than the mean, undefined (`None`) when the
//!   output has no variance.
//! - **Predictions** ([`predictions`]) of a fixed model
//!   `A(q⁻¹) y_t = B(q⁻¹) u_{t−nk} (+ bias) + C(q⁻¹) ε_t`:
//!   the one-step predictor `ŷ_{t|t−1} = y_t − ε_t`, with the residuals
//!   filtered by `C` (`C ε = A y − B u − bias`, zero before the first
//!   sample), and the noise-free free-run simulation `A ŷ = B u (+ bias)`,
//!   fed the measured outputs before the first complete regressor
//!   `t < max(na, nk + nb − 1)` (it starts from the data's state, not from
//!   zero history, as `compare` does).
//! - **Excitation** ([`excitation`]) by the project's one measure
//!   ([`selftune_kernels::persistent_excitation`]): `m = 1/κ_F`, the inverse Frobenius
//!   condition number `κ_F = ‖S‖_F ‖S⁻¹‖_F` of the information matrix of the
//!   column-scaled regressors `S = (ΦD)ᵀ(ΦD)` of the complete rows; the exact
//!   `κ₂(S)` beside it as a cross-check (`κ₂ ≤ κ_F ≤ n·κ₂`); and the
//!   numerical rank of `ΦD` ([`numerical_rank`]: singular values above
//!   `max(N, n)·ε·σ_max`), the refusal rule of batch least squares.
//!
//! # Example
//!
//! ```
//! use selftune_rls::validation::{nrmse_fit, predictions};
//! use selftune_core::ArxOrders;
//!
//! // y_t = 0.5 y_{t−1} + u_{t−1}, exactly: both predictions fit 100 %.
//! let u: Vec<f64> = (0..50).map(|t| ((t * 37) % 11) as f64 - 5.0).collect();
//! let mut y = vec![0.0; 50];
//! for t in 1..50 {
//!     y[t] = 0.5 * y[t - 1] + u[t - 1];
//! }
//! let orders = ArxOrders::new(1, 1, 1)?;
//! let (one, sim) = predictions(orders, &[-0.5, 1.0], &u, &y);
//! assert!((nrmse_fit(&y, &one).unwrap() - 100.0).abs() < 1e-9);
//! assert!((nrmse_fit(&y, &sim).unwrap() - 100.0).abs() < 1e-9);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use alloc::format;
use alloc::string::String;
use alloc::vec;
use alloc::vec::Vec;

#[cfg(not(feature = "std"))]
use num_traits::Float as _;
use selftune_core::{ArxOrders, ConfigError};
use selftune_kernels::persistent_excitation::{ExcitationWindow, Window, DEFAULT_THRESHOLD};
use selftune_kernels::{ArxRegressor, MisoRegressor};

use crate::batch::{numerical_rank, Rank};
use crate::excitation::condition_of_information;
use crate::BatchError;

/// Why [`excitation`] could not measure a record.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ValidationError {
    /// The model orders cannot form a regressor.
    #[error("{0}")]
    Orders(ConfigError),
    /// A regressor of the record is not finite (a NaN or an infinity in the data).
    #[error("the excitation cannot be computed: a regressor is not finite")]
    NotFinite,
    /// The exact condition number could not be computed.
    #[error("the excitation cannot be computed: {0}")]
    Condition(BatchError),
    /// The numerical rank could not be computed.
    #[error("the rank cannot be computed: {0}")]
    Rank(BatchError),
}

/// `100·(1 − ‖y − ŷ‖/‖y − ȳ‖)`, the NRMSE fit in percent.
///
/// Returns `None` where it is undefined: an output without variance
/// (`‖y − ȳ‖ = 0`) or with a non-finite value. A prediction that diverges
/// gives a non-finite or very negative fit, not `None`.
///
/// # Panics
///
/// Never; `yhat` shorter than `y` is compared over its own length.
pub fn nrmse_fit(y: &[f64], yhat: &[f64]) -> Option<f64> {
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let num: f64 = y.iter().zip(yhat).map(|(a, b)| (a - b).powi(2)).sum();
    let den: f64 = y.iter().map(|a| (a - mean).powi(2)).sum();
    if den == 0.0 || !den.is_finite() {
        return None;
    }
    Some(100.0 * (1.0 - (num / den).sqrt()))
}

/// The fit line of a report: the NRMSE fits ([`nrmse_fit`]) of the
/// one-step predictions `one` and the simulation `sim` of `y`, the record
/// from sample `from` on (the simulation started from the measured outputs
/// before it); "undefined" when `y` has no variance, "— (diverges)" for a
/// simulation that does not stay finite.
pub fn fit_report(y: &[f64], one: &[f64], sim: &[f64], from: usize) -> String {
    let shown = |f: Option<f64>| match f {
        Some(f) if f.is_finite() => format!("{f:.2} %"),
        Some(_) => "— (diverges)".into(),
        None => "undefined".into(),
    };
    match nrmse_fit(y, one) {
        None => {
            format!("  fit (NRMSE): undefined (the output has no variance after sample {from})")
        }
        one => format!(
            "  fit (NRMSE): one-step prediction {}, simulation {} (started from the measured \
             outputs before sample {from})",
            shown(one),
            shown(nrmse_fit(y, sim))
        ),
    }
}

/// What [`excitation`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct Excitation {
    /// The one measure `m` (`0`: a direction without excitation).
    pub measure: f64,
    /// The exact `κ₂` (`∞` when singular), a cross-check.
    pub kappa: f64,
    /// The numerical rank of the column-scaled regressors (the refusal rule).
    pub rank: Rank,
}

/// The excitation of the record `(u, y)` for a model of `orders`, over the
/// whole record (the regressors of the complete rows): the one measure `m`
/// (poor below [`DEFAULT_THRESHOLD`]), the exact `κ₂` of the same matrix by
/// faer's eigenvalues (`m ≤ 1/κ₂ ≤ n·m`), and the numerical rank.
///
/// # Errors
///
/// [`ValidationError::NotFinite`] if a regressor is not finite;
/// [`ValidationError::Orders`], [`ValidationError::Condition`] or
/// [`ValidationError::Rank`] if the orders or the numerics fail.
pub fn excitation(orders: ArxOrders, u: &[f64], y: &[f64]) -> Result<Excitation, ValidationError> {
    let n = orders.n_parameters();
    let mut reg = ArxRegressor::<f64, Vec<f64>>::new(orders).map_err(ValidationError::Orders)?;
    let mut phi = vec![0.0; n];
    let mut rows = Vec::with_capacity(n * y.len().saturating_sub(orders.first_complete_sample()));
    let storage = vec![0.0; ExcitationWindow::<f64, Vec<f64>>::storage_len(n)];
    let mut w =
        ExcitationWindow::new(n, Window::Unbounded, storage).map_err(ValidationError::Orders)?;
    for (t, (&ut, &yt)) in u.iter().zip(y).enumerate() {
        if t >= orders.first_complete_sample() {
            reg.regressor(&mut phi);
            if !w.add(&phi) {
                return Err(ValidationError::NotFinite);
            }
            rows.extend_from_slice(&phi);
        }
        reg.push_output(yt);
        reg.push_input(ut);
    }
    let kappa = condition_of_information(w.matrix(), n).map_err(ValidationError::Condition)?;
    let rank = numerical_rank(&rows, n).map_err(ValidationError::Rank)?;
    Ok(Excitation {
        measure: w.measure(),
        kappa,
        rank,
    })
}

impl Excitation {
    /// A sentence stating the rank, the singular values and the tolerance.
    pub fn rank_statement(&self) -> String {
        let sv: Vec<String> = self
            .rank
            .singular_values
            .iter()
            .map(|v| format!("{v:.3e}"))
            .collect();
        format!(
            "the column-scaled regressor matrix Φ has numerical rank {} of {} (singular values \
             [{}]; tolerance max(N, n)·ε·σ_max = {:.3e})",
            self.rank.rank,
            self.rank.columns,
            sv.join(", "),
            self.rank.tolerance
        )
    }

    /// The report's two lines (`selftune identify` prints them): the
    /// excitation, `κ_F` against `1/DEFAULT_THRESHOLD` with the exact `κ₂`
    /// beside it, and the identifiability ([`rank_statement`](Self::rank_statement)).
    pub fn report(&self) -> [String; 2] {
        let limit = 1.0 / DEFAULT_THRESHOLD;
        let (kappa_f, kappa) = (self.frobenius_condition(), self.kappa);
        [
            format!(
                "  excitation: condition number of the scaled information matrix ΦᵀΦ {kappa_f:.3e} \
                 (κ_F = ‖S‖_F‖S⁻¹‖_F; {} {limit:e}; exact κ₂ {kappa:.3e})",
                if self.is_poor() { "poor: above" } else { "good: at most" }
            ),
            format!("  identifiability: {}", self.rank_statement()),
        ]
    }

    /// The warning for data that do not excite `model` in every direction
    /// (rank deficient) or excite it poorly, `None` for well-exciting data.
    pub fn warning(&self, model: &str) -> Option<String> {
        let (limit, kappa_f) = (1.0 / DEFAULT_THRESHOLD, self.frobenius_condition());
        if !self.rank.is_full() {
            Some(format!(
                "the data do not excite {model} in every direction: {}; the estimates keep \
                 their prior there",
                self.rank_statement()
            ))
        } else if self.is_poor() {
            Some(format!(
                "the data excite {model} poorly (condition number {kappa_f:.3e} above \
                 {limit:e}): the least-excited direction's estimate has about {kappa_f:.1e} \
                 times the variance of the best one"
            ))
        } else {
            None
        }
    }

    /// Whether the data excite the model poorly: `m` below the threshold.
    pub fn is_poor(&self) -> bool {
        self.measure < DEFAULT_THRESHOLD
    }

    /// `κ_F = 1/m`, the condition number the verdict compares with
    /// `1/DEFAULT_THRESHOLD`.
    pub fn frobenius_condition(&self) -> f64 {
        if self.measure > 0.0 {
            1.0 / self.measure
        } else {
            f64::INFINITY
        }
    }
}

/// The one-step predictions and the free-run simulation of a fixed model
/// `theta` (`[a…, b…, c…(, bias)]`, as the estimators order it), one of each
/// per sample of the record `(u, y)`.
///
/// The simulation is fed the measured outputs before the first complete row
/// (`t < max(na, nk + nb − 1)`), then its own: it starts from the data's
/// initial state, not from zero history (MATLAB's `compare` starts from the
/// data too).
///
/// For ARMAX orders the one-step predictor is `ŷ_t = y_t − ε_t` with the
/// residuals `C ε = A y − B u − bias` (zero before the first sample); the
/// simulation is noise-free, so `C` does not enter it.
///
/// Orders that cannot form a regressor give NaN everywhere.
///
/// # Panics
///
/// If `theta` is shorter than `orders.n_parameters()`.
pub fn predictions(orders: ArxOrders, theta: &[f64], u: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let (ab, nc) = (orders.na() + orders.nb(), orders.nc());
    // θ of the ARX part, [a…, b…(, bias)], aligned with the regressor
    let arx: Vec<f64> = theta[..ab]
        .iter()
        .chain(&theta[ab + nc..])
        .copied()
        .collect();
    let c = &theta[ab..ab + nc];
    let mut resid = vec![0.0; nc];
    let dot = |phi: &[f64]| phi.iter().zip(&arx).map(|(p, t)| p * t).sum::<f64>();
    let mut phi = vec![0.0; orders.n_regressors()];
    let (mut r1, mut r2) = match (
        ArxRegressor::<f64, Vec<f64>>::new(orders),
        ArxRegressor::<f64, Vec<f64>>::new(orders),
    ) {
        (Ok(a), Ok(b)) => (a, b),
        _ => return (vec![f64::NAN; y.len()], vec![f64::NAN; y.len()]),
    };
    let (mut one, mut sim) = (Vec::with_capacity(y.len()), Vec::with_capacity(y.len()));
    let from = orders.first_complete_sample();
    for (t, (&ut, &yt)) in u.iter().zip(y).enumerate() {
        r1.regressor(&mut phi);
        let pred = dot(&phi) + c.iter().zip(&resid).map(|(c, e)| c * e).sum::<f64>();
        one.push(pred);
        if nc > 0 {
            resid.rotate_right(1);
            resid[0] = yt - pred;
        }
        r2.regressor(&mut phi);
        let s = if t < from { yt } else { dot(&phi) };
        sim.push(s);
        r1.push_output(yt);
        r1.push_input(ut);
        r2.push_output(if s.is_finite() { s } else { f64::NAN });
        r2.push_input(ut);
    }
    (one, sim)
}

/// One regressor per sample of a record of several inputs (the orders'
/// [`n_inputs`](ArxOrders::n_inputs) columns), in [`MisoRegressor`]'s order:
/// the inputs of sample `t` are pushed before `φ_t` is formed (an input with
/// `nk = 0` enters `φ_t`), the output after.
struct Record<'a> {
    reg: MisoRegressor<f64, Vec<f64>>,
    inputs: &'a [&'a [f64]],
    ut: Vec<f64>,
}

impl<'a> Record<'a> {
    fn new(orders: ArxOrders, inputs: &'a [&'a [f64]]) -> Result<Self, ConfigError> {
        if inputs.len() != orders.n_inputs() {
            return Err(ConfigError::LengthMismatch {
                field: "inputs",
                expected: orders.n_inputs(),
                found: inputs.len(),
            });
        }
        Ok(Self {
            reg: MisoRegressor::new(orders)?,
            inputs,
            ut: vec![0.0; inputs.len()],
        })
    }

    /// Pushes sample `t`'s inputs and forms `φ_t` into `phi`.
    fn phi(&mut self, t: usize, phi: &mut [f64]) {
        for (slot, u) in self.ut.iter_mut().zip(self.inputs) {
            *slot = u.get(t).copied().unwrap_or(f64::NAN);
        }
        self.reg.push_inputs(&self.ut);
        self.reg.regressor(phi);
    }
}

/// [`excitation`] of a record of several inputs (`inputs[i]` is the orders'
/// input `i`); with one input it is [`excitation`] itself.
///
/// # Errors
///
/// As [`excitation`]; [`ValidationError::Orders`] also if
/// `inputs.len() != orders.n_inputs()`.
pub fn excitation_of_record(
    orders: ArxOrders,
    inputs: &[&[f64]],
    y: &[f64],
) -> Result<Excitation, ValidationError> {
    if orders.is_siso() && inputs.len() == 1 {
        return excitation(orders, inputs[0], y);
    }
    let n = orders.n_regressors();
    let mut rec = Record::new(orders, inputs).map_err(ValidationError::Orders)?;
    let mut phi = vec![0.0; n];
    let from = orders.first_complete_sample();
    let mut rows = Vec::with_capacity(n * y.len().saturating_sub(from));
    let storage = vec![0.0; ExcitationWindow::<f64, Vec<f64>>::storage_len(n)];
    let mut w =
        ExcitationWindow::new(n, Window::Unbounded, storage).map_err(ValidationError::Orders)?;
    for (t, &yt) in y.iter().enumerate() {
        rec.phi(t, &mut phi);
        if t >= from {
            if !w.add(&phi) {
                return Err(ValidationError::NotFinite);
            }
            rows.extend_from_slice(&phi);
        }
        rec.reg.push_output(yt);
    }
    let kappa = condition_of_information(w.matrix(), n).map_err(ValidationError::Condition)?;
    let rank = numerical_rank(&rows, n).map_err(ValidationError::Rank)?;
    Ok(Excitation {
        measure: w.measure(),
        kappa,
        rank,
    })
}

/// [`predictions`] of a record of several inputs (`inputs[i]` is the
/// orders' input `i`); with one input it is [`predictions`] itself.
///
/// # Panics
///
/// If `theta` is shorter than `orders.n_parameters()`.
pub fn predictions_of_record(
    orders: ArxOrders,
    theta: &[f64],
    inputs: &[&[f64]],
    y: &[f64],
) -> (Vec<f64>, Vec<f64>) {
    if orders.is_siso() && inputs.len() == 1 {
        return predictions(orders, theta, inputs[0], y);
    }
    let (ab, nc) = (orders.na() + orders.nb_total(), orders.nc());
    let arx: Vec<f64> = theta[..ab]
        .iter()
        .chain(&theta[ab + nc..])
        .copied()
        .collect();
    let c = &theta[ab..ab + nc];
    let mut resid = vec![0.0; nc];
    let dot = |phi: &[f64]| phi.iter().zip(&arx).map(|(p, t)| p * t).sum::<f64>();
    let mut phi = vec![0.0; orders.n_regressors()];
    let (mut r1, mut r2) = match (Record::new(orders, inputs), Record::new(orders, inputs)) {
        (Ok(a), Ok(b)) => (a, b),
        _ => return (vec![f64::NAN; y.len()], vec![f64::NAN; y.len()]),
    };
    let (mut one, mut sim) = (Vec::with_capacity(y.len()), Vec::with_capacity(y.len()));
    let from = orders.first_complete_sample();
    for (t, &yt) in y.iter().enumerate() {
        r1.phi(t, &mut phi);
        let pred = dot(&phi) + c.iter().zip(&resid).map(|(c, e)| c * e).sum::<f64>();
        one.push(pred);
        if nc > 0 {
            resid.rotate_right(1);
            resid[0] = yt - pred;
        }
        r2.phi(t, &mut phi);
        let s = if t < from { yt } else { dot(&phi) };
        sim.push(s);
        r1.reg.push_output(yt);
        r2.reg.push_output(if s.is_finite() { s } else { f64::NAN });
    }
    (one, sim)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nrmse_of_a_perfect_and_of_a_mean_model() {
        let y = [1.0, 2.0, 3.0];
        assert_eq!(nrmse_fit(&y, &y), Some(100.0));
        assert_eq!(nrmse_fit(&y, &[2.0; 3]), Some(0.0));
        // Undefined for an output without variance (it was "100 %").
        assert_eq!(nrmse_fit(&[0.0; 3], &[0.0; 3]), None);
    }

    /// Against the closed form: with `ŷ = y + d` for a constant offset `d`,
    /// `‖y − ŷ‖ = d√N` and the fit is `100·(1 − d√N/‖y − ȳ‖)`.
    #[test]
    fn nrmse_of_an_offset_prediction_is_the_closed_form() {
        let y = [1.0, 4.0, 2.0, 7.0, 6.0];
        let mean = 4.0;
        let spread: f64 = y
            .iter()
            .map(|v: &f64| (v - mean).powi(2))
            .sum::<f64>()
            .sqrt();
        let d = 0.5;
        let yhat: Vec<f64> = y.iter().map(|v| v + d).collect();
        let want = 100.0 * (1.0 - d * 5f64.sqrt() / spread);
        assert!((nrmse_fit(&y, &yhat).unwrap() - want).abs() < 1e-12);
    }

    /// ARX(1,1,1) by hand: `y_t = −a y_{t−1} + b u_{t−1}` with `a = −0.8`,
    /// `b = 2`. The one-step prediction of sample t is `0.8 y_{t−1} + 2 u_{t−1}`
    /// (the measured `y`); the simulation feeds back its own output, here
    /// different from `y` because `y` carries an added disturbance at t = 3.
    #[test]
    fn predictions_of_an_arx_model_follow_the_recursions() {
        let u = [1.0, 0.0, -1.0, 2.0, 0.5, 0.0];
        let mut y = [0.0; 6];
        for t in 1..6 {
            y[t] = 0.8 * y[t - 1] + 2.0 * u[t - 1] + if t == 3 { 1.0 } else { 0.0 };
        }
        let orders = ArxOrders::new(1, 1, 1).unwrap();
        let (one, sim) = predictions(orders, &[-0.8, 2.0], &u, &y);
        // sample 0 has no history: the zero regressor predicts 0; the
        // simulation takes the measured y_0 (t < first complete sample = 1).
        assert_eq!((one[0], sim[0]), (0.0, y[0]));
        let mut s = y[0];
        for t in 1..6 {
            let want_one = 0.8 * y[t - 1] + 2.0 * u[t - 1];
            assert!((one[t] - want_one).abs() < 1e-12, "one-step {t}");
            s = 0.8 * s + 2.0 * u[t - 1];
            assert!((sim[t] - s).abs() < 1e-12, "simulation {t}");
        }
        assert!((one[3] - y[3]).abs() > 0.9 && (sim[5] - y[5]).abs() > 0.1);
    }

    /// A record whose input is constant zero after one impulse excites an
    /// ARX(1,1,1) model in one direction only: not full rank, poor. A white
    /// input excites it: full rank, `κ₂ ≤ κ_F ≤ n·κ₂`.
    #[test]
    fn excitation_of_a_dead_and_of_a_white_record() {
        let orders = ArxOrders::new(1, 1, 1).unwrap();
        let zeros = vec![0.0; 200];
        let y: Vec<f64> = (0..200).map(|t| 0.9f64.powi(t)).collect();
        let dead = excitation(orders, &zeros, &y).unwrap();
        assert!(!dead.rank.is_full() && dead.is_poor(), "{dead:?}");
        let mut s = 12345u64;
        let u: Vec<f64> = (0..400)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect();
        let mut y = vec![0.0; 400];
        for t in 1..400 {
            y[t] = 0.5 * y[t - 1] + u[t - 1];
        }
        let good = excitation(orders, &u, &y).unwrap();
        assert!(good.rank.is_full() && !good.is_poor(), "{good:?}");
        let kf = good.frobenius_condition();
        assert!(good.kappa <= kf * (1.0 + 1e-9) && kf <= 2.0 * good.kappa * (1.0 + 1e-9));
        let mut bad = u.clone();
        bad[10] = f64::NAN;
        assert_eq!(
            excitation(orders, &bad, &y).unwrap_err(),
            ValidationError::NotFinite
        );
    }
}
