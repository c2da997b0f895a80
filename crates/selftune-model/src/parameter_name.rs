//! The names of θ's entries: [`ParameterName`] (`a1`, `b0`, `c1`, `bias`,
//! and per input `b0_u2`) and [`LabelledName`] (with the caller's input
//! names, `b0_torque`). [`ArxOrders::parameter_name`](crate::ArxOrders::parameter_name)
//! gives an entry's name.

/// The name of an entry of an ARX or ARMAX θ; `Display` writes `a1`, `b0`, `c1` or `bias`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ParameterName {
    /// `a_i`, `i = 1 … na`.
    A(usize),
    /// `b_j`, `j = 0 … nb − 1`.
    B(usize),
    /// `c_k`, `k = 1 … nc` (the noise polynomial's coefficients).
    C(usize),
    /// The constant term.
    Bias,
    /// `b_lag` of input `input` (0-based) in a model with several inputs;
    /// `Display` writes `b{lag}_u{input + 1}`, [`labelled`](Self::labelled)
    /// `b{lag}_{name}`.
    InputB {
        /// The input, 0-based (input 0 is the manipulated input).
        input: usize,
        /// The lag `j` of `b_j`, `0 … nb_i − 1`.
        lag: usize,
    },
}

impl ParameterName {
    /// The name with the caller's input names: `b0_torque` for
    /// [`InputB`](Self::InputB) `{ input: 1, lag: 0 }` and
    /// `inputs = ["u", "torque"]`; every other name (and an input without a
    /// name in `inputs`) is written as by `Display`.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_model::{ArxOrders, InputOrders};
    ///
    /// let o = ArxOrders::miso(1, &[InputOrders::new(2, 1), InputOrders::new(1, 0)], 0)?;
    /// let names: Vec<String> = (0..o.n_parameters())
    ///     .map(|i| o.parameter_name(i).labelled(&["u", "torque"]).to_string())
    ///     .collect();
    /// assert_eq!(names, ["a1", "b0_u", "b1_u", "b0_torque"]);
    /// assert_eq!(o.parameter_name(3).to_string(), "b0_u2");
    /// # Ok::<(), selftune_model::ConfigError>(())
    /// ```
    pub fn labelled<'a, S: AsRef<str>>(self, inputs: &'a [S]) -> LabelledName<'a, S> {
        LabelledName { name: self, inputs }
    }
}

impl core::fmt::Display for ParameterName {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ParameterName::A(i) => write!(f, "a{i}"),
            ParameterName::B(j) => write!(f, "b{j}"),
            ParameterName::C(k) => write!(f, "c{k}"),
            ParameterName::Bias => f.write_str("bias"),
            ParameterName::InputB { input, lag } => write!(f, "b{lag}_u{}", input + 1),
        }
    }
}

/// A [`ParameterName`] written with the caller's input names; see
/// [`ParameterName::labelled`].
#[derive(Debug, Clone, Copy)]
pub struct LabelledName<'a, S> {
    name: ParameterName,
    inputs: &'a [S],
}

impl<S: AsRef<str>> core::fmt::Display for LabelledName<'_, S> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.name {
            ParameterName::InputB { input, lag } => match self.inputs.get(input) {
                Some(n) => write!(f, "b{lag}_{}", n.as_ref()),
                None => self.name.fmt(f),
            },
            other => other.fmt(f),
        }
    }
}
