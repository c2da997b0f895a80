//! Several inputs in `[estimator]`: the manipulated input and measured
//! disturbances (`inputs = ["u", "torque"]`, `nb = [5, 2]`, `nk = [1, 0]`).
//!
//! Input 0 is the manipulated input (its name only labels the `B` columns);
//! every other input is a measured disturbance, an exogenous signal of the
//! plant the runner reads every sample and gives the controller
//! ([`Simulation::measured_signals`](crate::Simulation::measured_signals)).
//! A name is the plant's signal name, or one of these aliases:
//!
//! | name | signal |
//! |---|---|
//! | `torque` | `mechanical_torque` (the DWIG's prime-mover torque T_m) |
//! | `load` | `consumer_resistance` (the DWIG's consumer resistance R_c) |
//!
//! `nb` and `nk` are one value per input, or a single value for every
//! input; with one input (no `inputs` key) they stay `nb ≥ 1`, `nk ≥ 1`. A
//! measured input may have `nk = 0` (it acts in the sample it is measured)
//! and `nb = 0` (left out of the model).

use selftune_core::{ArxOrders, InputOrders};

use super::reader::{ScenarioError, TableReader};
use super::MAX_ORDER;

/// The inputs of a MISO `[estimator]`: names and orders, input 0 first.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorInputs {
    /// The names as the file gives them (input 0 first).
    pub names: Vec<String>,
    /// `(nb, nk)` per input.
    pub orders: Vec<InputOrders>,
}

impl EstimatorInputs {
    /// The plant signals of the measured inputs (inputs 1 …), aliases resolved.
    pub fn signals(&self) -> Vec<&str> {
        self.names[1..].iter().map(|n| signal_of(n)).collect()
    }

    /// The model orders for `na`, `nc` and a constant.
    ///
    /// # Errors
    ///
    /// The core's refusal as a message.
    pub fn arx_orders(&self, na: usize, nc: usize, constant: bool) -> Result<ArxOrders, String> {
        ArxOrders::miso(na, &self.orders, nc)
            .map(|o| o.with_constant(constant))
            .map_err(|e| e.to_string())
    }
}

/// The plant signal a measured input's name stands for: `torque` →
/// `mechanical_torque` (the DWIG's T_m), `load` → `consumer_resistance`
/// (R_c), any other name itself.
///
/// # Examples
///
/// ```
/// use selftune_sim::scenario::signal_of;
///
/// assert_eq!(signal_of("torque"), "mechanical_torque");
/// assert_eq!(signal_of("consumer_resistance"), "consumer_resistance");
/// ```
pub fn signal_of(name: &str) -> &str {
    match name {
        "torque" => selftune_plants::dwig::MECHANICAL_TORQUE,
        "load" => selftune_plants::dwig::CONSUMER_RESISTANCE,
        other => other,
    }
}

/// Reads `inputs`, `nb` and `nk` of `[estimator]`: `(nb₀, nk₀, inputs)`,
/// `inputs` `None` for one input.
///
/// # Errors
///
/// A [`ScenarioError`] naming `estimator.nb` or `estimator.nk` when a list's
/// length differs from the number of inputs, `estimator.inputs` for fewer
/// than two names or a repeated name, or the key of an order out of range.
pub(super) fn read_inputs(
    t: &mut TableReader<'_, '_>,
) -> Result<(usize, usize, Option<EstimatorInputs>), ScenarioError> {
    let names = t.string_array("inputs")?;
    let several = names.as_ref().is_some_and(|n| n.len() > 1);
    let lo = usize::from(!several);
    let nb = t.usize_list_in("nb", lo, MAX_ORDER)?;
    let nk = t.usize_list_in("nk", lo, MAX_ORDER)?;
    let Some(names) = names.filter(|_| several) else {
        let one = |v: Option<Vec<usize>>, key: &str, default: usize| match v.as_deref() {
            None => Ok(default),
            Some([x]) => Ok(*x),
            Some(list) => Err(t.error_at_key(
                key,
                format!(
                    "has {} values for one input (give `inputs = [..]` for several)",
                    list.len()
                ),
            )),
        };
        return Ok((one(nb, "nb", 5)?, one(nk, "nk", 1)?, None));
    };
    let m = names.len();
    for (i, n) in names.iter().enumerate() {
        if names[..i].contains(n) {
            return Err(t.error_at_key("inputs", format!("names `{n}` twice")));
        }
    }
    let per_input = |v: Option<Vec<usize>>, key: &str, default: usize| match v {
        None => Ok(vec![default; m]),
        Some(list) if list.len() == 1 => Ok(vec![list[0]; m]),
        Some(list) if list.len() == m => Ok(list),
        Some(list) => Err(t.error_at_key(
            key,
            format!("has {} values for the {m} inputs {names:?}", list.len()),
        )),
    };
    let nb = per_input(nb, "nb", 5)?;
    let nk = per_input(nk, "nk", 1)?;
    if nb[0] == 0 || nk[0] == 0 {
        return Err(t.error_at_key(
            if nb[0] == 0 { "nb" } else { "nk" },
            "the manipulated input (the first of `inputs`) needs nb ≥ 1 and nk ≥ 1",
        ));
    }
    let orders = nb
        .iter()
        .zip(&nk)
        .map(|(&nb, &nk)| InputOrders::new(nb, nk))
        .collect();
    Ok((nb[0], nk[0], Some(EstimatorInputs { names, orders })))
}
