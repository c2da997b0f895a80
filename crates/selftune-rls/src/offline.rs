//! Offline identification of a logged record: the library half of
//! `selftune identify`, for one input or several.
//!
//! A record is the output `y` and one column per input (`inputs[i][t]`, the
//! orders' input `i`: [`ArxOrders::n_inputs`] columns). Before the first
//! sample the history is zero, as in MATLAB's `recursiveARX`.
//!
//! - [`recursive`] runs an estimator over the record once, sample by sample,
//!   and keeps `θ̂_t` after each sample and the a-priori error
//!   `ε_t = y_t − φ_tᵀθ̂_{t−1}` (for ARMAX orders the estimator keeps the
//!   residual history that multiplies `c₁ … c_nc` itself);
//! - [`batch`] fits once by least squares on the complete rows
//!   (`t ≥ max(na, nkᵢ + nbᵢ − 1)`, the rank rule of
//!   [`numerical_rank`](crate::batch::numerical_rank)) and gives every
//!   sample the fit and its residual `y_t − φ_tᵀθ̂`.
//!
//! With one input the regressor is [`ArxRegressor`]'s, the fit
//! [`fit_arx`]'s; with several, [`MisoRegressor`]'s
//! (`φ = [−y…, u₁ block, u₂ block, …(, 1)]`) and
//! [`fit_miso`]'s.

use alloc::format;
use alloc::string::{String, ToString};
use alloc::vec;
use alloc::vec::Vec;

use selftune_core::{ArxOrders, ConfigError, Estimator, OperatingPoint};
use selftune_kernels::{
    ArxRegressor, MisoRegressor, RecursiveArx, RecursiveArxError, RecursiveMiso,
};

use crate::batch::{fit_arx, fit_miso};
use crate::BatchError;

/// The model's name: `ARX(na, nb, nk)`, with several inputs
/// `ARX(na, [nb…], [nk…])`; with noise coefficients `ARMAX(na, nb, nc, nk)`,
/// with several inputs `ARMAX(na, [nb…], [nk…]) with nc = …`.
pub fn model_name(orders: ArxOrders) -> String {
    if orders.nc() == 0 {
        arx_name(orders)
    } else if orders.is_siso() {
        format!(
            "ARMAX({}, {}, {}, {})",
            orders.na(),
            orders.nb(),
            orders.nc(),
            orders.nk()
        )
    } else {
        arx_name(orders).replacen("ARX(", "ARMAX(", 1) + &format!(" with nc = {}", orders.nc())
    }
}

/// The name of the orders' ARX part: `ARX(na, nb, nk)`, with several inputs
/// `ARX(na, [nb…], [nk…])`.
pub fn arx_name(orders: ArxOrders) -> String {
    if orders.is_siso() {
        return format!("ARX({}, {}, {})", orders.na(), orders.nb(), orders.nk());
    }
    let list = |f: &dyn Fn(usize) -> usize| {
        (0..orders.n_inputs())
            .map(|i| f(i).to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "ARX({}, [{}], [{}])",
        orders.na(),
        list(&|i| orders.nb_of(i)),
        list(&|i| orders.nk_of(i))
    )
}

/// The report's polynomial lines of an estimate `theta` whose entries are
/// named `names`: `A(q⁻¹)`, one `B(q⁻¹)` per input (labelled `of
/// <inputs[i]>` with several), `C(q⁻¹)` with noise coefficients, and the
/// bias with a constant; each coefficient as `name = value` (6 decimals).
///
/// # Panics
///
/// If `theta` or `names` is shorter than `orders.n_parameters()` (an
/// input without a name in `inputs` is not labelled).
pub fn polynomials(
    orders: ArxOrders,
    theta: &[f64],
    names: &[String],
    inputs: &[String],
) -> Vec<String> {
    let terms = |range: core::ops::Range<usize>| {
        names[range.clone()]
            .iter()
            .zip(&theta[range])
            .map(|(n, v)| format!("{n} = {v:.6}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut lines = vec![format!("  A(q⁻¹): {}", terms(orders.a_range()))];
    for i in 0..orders.n_inputs() {
        let label = match inputs.get(i) {
            Some(name) if !orders.is_siso() => format!(" of {name}"),
            _ => String::new(),
        };
        lines.push(format!("  B(q⁻¹){label}: {}", terms(orders.b_range(i))));
    }
    if orders.nc() > 0 {
        lines.push(format!("  C(q⁻¹): {}", terms(orders.c_range())));
    }
    if let Some(i) = orders.bias_index() {
        lines.push(format!("  bias = {:.6}", theta[i]));
    }
    lines
}

/// The single-input model of `A` and the first input's `B` (its poles, and
/// the zeros from that input): the orders and `theta` themselves with one
/// input; `None` when the first input has no coefficient or no delay.
///
/// # Panics
///
/// If `theta` is shorter than `orders.n_parameters()`.
pub fn first_input_model(orders: ArxOrders, theta: &[f64]) -> Option<(ArxOrders, Vec<f64>)> {
    if orders.is_siso() {
        return Some((orders, theta.to_vec()));
    }
    let (nb, nk) = (orders.nb_of(0), orders.nk_of(0));
    let o = ArxOrders::new(orders.na(), nb, nk).ok()?;
    let mut t = theta[..orders.na()].to_vec();
    t.extend_from_slice(&theta[orders.b_range(0)]);
    Some((o, t))
}

/// The estimate after each sample and each sample's error.
#[derive(Debug, Clone, PartialEq)]
pub struct Identified {
    /// `theta[t]`: `θ̂` after sample `t` (batch: the one fit, at every sample).
    pub theta: Vec<Vec<f64>>,
    /// The a-priori error of sample `t` (batch: its residual).
    pub error: Vec<f64>,
}

/// Why a record could not be identified.
#[derive(Debug, Clone, PartialEq)]
pub enum OfflineError<E> {
    /// The orders cannot form a regressor, or the record does not fit them
    /// (`inputs.len() != orders.n_inputs()`, columns of unequal lengths).
    Orders(ConfigError),
    /// The record has a non-finite value at this sample.
    NonFinite {
        /// The sample's index.
        sample: usize,
    },
    /// The estimator refused this sample.
    Estimator {
        /// The sample's index.
        sample: usize,
        /// The estimator's error.
        error: E,
    },
    /// The batch fit failed.
    Batch(BatchError),
}

impl<E: core::fmt::Display> core::fmt::Display for OfflineError<E> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Orders(e) => write!(f, "{e}"),
            Self::NonFinite { sample } => write!(f, "sample {sample}: a value is not finite"),
            Self::Estimator { sample, error } => {
                write!(f, "sample {sample}: the estimator refused it: {error}")
            }
            Self::Batch(e) => write!(f, "batch least squares: {e}"),
        }
    }
}

#[cfg(feature = "std")]
impl<E: core::fmt::Debug + core::fmt::Display> std::error::Error for OfflineError<E> {}

/// Checks that the record fits the orders.
fn check_record<E>(orders: ArxOrders, inputs: &[&[f64]], y: &[f64]) -> Result<(), OfflineError<E>> {
    if inputs.len() != orders.n_inputs() {
        return Err(OfflineError::Orders(ConfigError::LengthMismatch {
            field: "inputs",
            expected: orders.n_inputs(),
            found: inputs.len(),
        }));
    }
    if let Some(u) = inputs.iter().find(|u| u.len() != y.len()) {
        return Err(OfflineError::Orders(ConfigError::LengthMismatch {
            field: "u",
            expected: y.len(),
            found: u.len(),
        }));
    }
    Ok(())
}

/// Runs `estimator` (of `orders.n_parameters()` parameters) over the record
/// once (see the [module](self)).
///
/// # Errors
///
/// [`OfflineError::Orders`] if the record does not fit the orders or the
/// estimator's size, [`OfflineError::NonFinite`] and
/// [`OfflineError::Estimator`] naming the sample.
///
/// # Examples
///
/// ```
/// use selftune_core::{ArxOrders, InputOrders};
/// use selftune_rls::{offline, Rls};
///
/// // y_t = 0.5 y_{t−1} + u_{t−1} − 2 v_t, from rest (zero history)
/// let u: Vec<f64> = (0..200).map(|t| ((t * 37) % 11) as f64 - 5.0).collect();
/// let v: Vec<f64> = (0..200).map(|t| ((t * 13) % 7) as f64 - 3.0).collect();
/// let mut y = vec![-2.0 * v[0]; 200];
/// for t in 1..200 { y[t] = 0.5 * y[t - 1] + u[t - 1] - 2.0 * v[t]; }
/// let orders = ArxOrders::miso(1, &[InputOrders::new(1, 1), InputOrders::new(1, 0)], 0)?;
/// let est = Rls::builder(3).initial_covariance_scalar(1e6).build()?;
/// let run = offline::recursive(est, orders, &[&u, &v], &y)?;
/// let last = run.theta.last().unwrap();
/// for (got, want) in last.iter().zip([-0.5, 1.0, -2.0]) {
///     assert!((got - want).abs() < 1e-4);
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn recursive<E: Estimator<f64>>(
    estimator: E,
    orders: ArxOrders,
    inputs: &[&[f64]],
    y: &[f64],
) -> Result<Identified, OfflineError<E::Error>> {
    check_record(orders, inputs, y)?;
    let mut theta = Vec::with_capacity(y.len());
    let mut error = Vec::with_capacity(y.len());
    let refused = |t: usize, e: RecursiveArxError<E::Error>| match e {
        RecursiveArxError::Estimator(error) => OfflineError::Estimator { sample: t, error },
        _ => OfflineError::NonFinite { sample: t },
    };
    if orders.is_siso() {
        let mut arx = RecursiveArx::new(estimator, orders).map_err(OfflineError::Orders)?;
        for (t, (&ut, &yt)) in inputs[0].iter().zip(y).enumerate() {
            let step = arx.step(yt, ut).map_err(|e| refused(t, e))?;
            theta.push(step.parameters.to_vec());
            error.push(step.error);
        }
    } else {
        let mut miso = RecursiveMiso::new(estimator, orders).map_err(OfflineError::Orders)?;
        let mut ut = vec![0.0; inputs.len()];
        for (t, &yt) in y.iter().enumerate() {
            for (slot, u) in ut.iter_mut().zip(inputs) {
                *slot = u[t];
            }
            let step = miso.step(yt, &ut).map_err(|e| refused(t, e))?;
            theta.push(step.parameters.to_vec());
            error.push(step.error);
        }
    }
    Ok(Identified { theta, error })
}

/// The batch fit of ARX `orders` (`nc = 0`) on the record, with its residual
/// at every sample (see the [module](self)).
///
/// # Errors
///
/// [`OfflineError::Orders`] if the record does not fit the orders,
/// [`OfflineError::Batch`] if the fit fails (rank deficient, too few rows,
/// ARMAX orders).
pub fn batch(
    orders: ArxOrders,
    inputs: &[&[f64]],
    y: &[f64],
) -> Result<Identified, OfflineError<BatchError>> {
    check_record(orders, inputs, y)?;
    let m = inputs.len();
    let fit = if orders.is_siso() {
        fit_arx(orders, inputs[0], y, OperatingPoint::absolute())
    } else {
        fit_miso(orders, inputs, y, 0.0, &vec![0.0; m])
    }
    .map_err(OfflineError::Batch)?;
    let mut phi = vec![0.0; orders.n_regressors()];
    let dot = |phi: &[f64]| phi.iter().zip(&fit.theta).map(|(p, t)| p * t).sum::<f64>();
    let mut error = Vec::with_capacity(y.len());
    if orders.is_siso() {
        let mut reg = ArxRegressor::<f64, Vec<f64>>::new(orders).map_err(OfflineError::Orders)?;
        for (&ut, &yt) in inputs[0].iter().zip(y) {
            reg.regressor(&mut phi);
            error.push(yt - dot(&phi));
            reg.push_output(yt);
            reg.push_input(ut);
        }
    } else {
        let mut reg = MisoRegressor::<f64, Vec<f64>>::new(orders).map_err(OfflineError::Orders)?;
        let mut ut = vec![0.0; m];
        for (t, &yt) in y.iter().enumerate() {
            for (slot, u) in ut.iter_mut().zip(inputs) {
                *slot = u[t];
            }
            reg.push_inputs(&ut);
            reg.regressor(&mut phi);
            error.push(yt - dot(&phi));
            reg.push_output(yt);
        }
    }
    let theta = vec![fit.theta; y.len()];
    Ok(Identified { theta, error })
}
