//! The ARX and ARMAX model structures, with MATLAB's names `na`, `nb`, `nc`, `nk`.
//!
//! ```text
//! A(q⁻¹) y_t = B(q⁻¹) u_{t−nk} + bias + C(q⁻¹) e_t
//! A(q⁻¹) = 1 + a1 q⁻¹ + … + a_na q⁻ⁿᵃ
//! B(q⁻¹) = b0 + b1 q⁻¹ + … + b_{nb−1} q^{−(nb−1)}
//! C(q⁻¹) = 1 + c1 q⁻¹ + … + c_nc q⁻ⁿᶜ
//! ```
//!
//! With `nc = 0` (`C = 1`, [`ArxOrders::new`]) this is the ARX model, written
//! as a linear regression `y_t = φ_tᵀ θ + e_t` with
//!
//! ```text
//! φ_t = [−y_{t−1} … −y_{t−na},  u_{t−nk} … u_{t−nk−nb+1}  (, 1)]
//! θ   = [ a1 … a_na,            b0 … b_{nb−1}             (, bias)]
//! ```
//!
//! With `nc ≥ 1` ([`ArxOrders::armax`]) θ carries C's coefficients after B's
//! and before the bias, `θ = [a1 … a_na, b0 … b_{nb−1}, c1 … c_nc (, bias)]`.
//! The regressor `selftune_kernels::ArxRegressor` forms is still the ARX
//! part above, of length [`ArxOrders::n_regressors`]; the entries that
//! multiply `c1 … c_nc` are past noise estimates (residuals), which only an
//! ARMAX estimator knows, so the estimator keeps them (see `selftune-rls`'s
//! ELS and RML estimators).
//!
//! The constant `bias` is optional ([`ArxOrders::with_constant`]); the names
//! of θ's entries come from [`ArxOrders::parameter_name`]. So is an
//! [`OperatingPoint`]: in deviation variables the regression is written in
//! `ỹ = y − y₀` and `ũ = u − u₀`, which keeps the regressor zero-mean around
//! the operating point (in absolute volts the DWIG's regressor is nearly
//! constant and forgetting winds the covariance up).
//!
//! `selftune_kernels::ArxRegressor` keeps the past and forms `φ_t`.
//!
//! # Several inputs (MISO)
//!
//! [`ArxOrders::miso`] gives each of up to [`MAX_INPUTS`] inputs its own
//! `nb_i` and `nk_i` (MATLAB's `recursiveARX` with `nb`, `nk` vectors):
//!
//! ```text
//! A(q⁻¹) y_t = B_1(q⁻¹) u_{1,t−nk_1} + … + B_m(q⁻¹) u_{m,t−nk_m} + bias + C(q⁻¹) e_t
//! φ_t = [−y_{t−1} … −y_{t−na},  u_{1,t−nk_1} … u_{1,t−nk_1−nb_1+1},  …,  u_{m,t−nk_m} …  (, 1)]
//! θ   = [ a1 … a_na,            b0_1 … b_{nb_1−1}_1,                  …,  b0_m …        (, c…)(, bias)]
//! ```
//!
//! `nb_i = 0` leaves input `i` out (no entry); `nk_i = 0` lets it act in the
//! sample it is measured (a measured disturbance). Input 0 is the manipulated
//! input `u`: [`ArxOrders::nb`], [`ArxOrders::nk`], [`ArxParameters::b`]
//! are its. `selftune_kernels::MisoRegressor` forms this `φ_t`.
//!
//! The seed's model is `ArxOrders::new(4, 5, 1)`: nine parameters.

use crate::parameter_name::ParameterName;
use crate::{ConfigError, Scalar};

/// The orders of an ARX or ARMAX model: `na` poles, `nb` coefficients of `B`,
/// `nc` coefficients of the noise polynomial `C` (0 for ARX), `nk` samples of delay.
///
/// # Examples
///
/// ```
/// use selftune_model::ArxOrders;
///
/// let seed = ArxOrders::new(4, 5, 1).unwrap();
/// assert_eq!(seed.n_parameters(), 9);
/// assert_eq!(seed.nc(), 0);
/// assert_eq!(seed.with_constant(true).n_parameters(), 10);
/// assert_eq!(seed.output_history(), 4);
/// assert_eq!(seed.input_history(), 5); // u_{t−1} … u_{t−5}
/// assert!(ArxOrders::new(4, 0, 1).is_err());
///
/// // ARMAX(2, 2, 2, 1): θ = [a1 a2 b0 b1 c1 c2], φ's ARX part has 4 entries.
/// let armax = ArxOrders::armax(2, 2, 2, 1).unwrap();
/// assert_eq!(armax.n_parameters(), 6);
/// assert_eq!(armax.n_regressors(), 4);
/// assert!(ArxOrders::armax(2, 2, ArxOrders::MAX_NC + 1, 1).is_err());
/// ```
#[derive(Debug, Clone, Copy, Eq)]
pub struct ArxOrders {
    na: usize,
    /// `nb` of input 0 (the manipulated input).
    nb: usize,
    nc: usize,
    /// `nk` of input 0.
    nk: usize,
    /// `nb` and `nk` of inputs 1 … 7, one byte each (byte `i − 1` for input
    /// `i`, zero beyond `n_inputs`; [`MAX_INPUT_ORDER`](Self::MAX_INPUT_ORDER)
    /// = 255): the orders stay 56 bytes and compare in a few words, which
    /// the control laws do with every model.
    more_nb: u64,
    more_nk: u64,
    /// `Σ nb` over the inputs (at most 8 · 255): where `C` starts in θ, after `na`.
    nb_total: u16,
    n_inputs: u8,
    constant: bool,
}

/// Field by field, without `nb_total` (a function of the others): the
/// control laws compare the orders with every model.
impl PartialEq for ArxOrders {
    #[inline]
    fn eq(&self, other: &Self) -> bool {
        self.na == other.na
            && self.nb == other.nb
            && self.nc == other.nc
            && self.nk == other.nk
            && self.constant == other.constant
            && self.more_nb == other.more_nb
            && self.more_nk == other.more_nk
            && self.n_inputs == other.n_inputs
    }
}

/// The fields [`PartialEq`] compares.
impl core::hash::Hash for ArxOrders {
    fn hash<H: core::hash::Hasher>(&self, state: &mut H) {
        (self.na, self.nb, self.nc, self.nk, self.constant).hash(state);
        (self.more_nb, self.more_nk, self.n_inputs).hash(state);
    }
}

/// The largest number of inputs an [`ArxOrders`] carries, 8: the orders stay
/// `Copy` and fixed-size (no allocation, `no_std` without `alloc`).
pub const MAX_INPUTS: usize = 8;

/// The orders of one input of a MISO model: `nb` coefficients of its
/// polynomial `B_i`, `nk` samples of delay.
///
/// `nb = 0` leaves the input out of the model (no entry in θ or φ);
/// `nk = 0` lets the input act in the same sample (a measured disturbance
/// measured with `y`). See [`ArxOrders::miso`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct InputOrders {
    /// The number of coefficients `b0 … b_{nb−1}` (0: the input is left out).
    pub nb: usize,
    /// The delay in samples (0: the input acts in the same sample).
    pub nk: usize,
}

impl InputOrders {
    /// `nb` coefficients, `nk` samples of delay.
    pub const fn new(nb: usize, nk: usize) -> Self {
        Self { nb, nk }
    }
}

impl ArxOrders {
    /// The largest noise order `nc` [`armax`](Self::armax) accepts, 32 (the
    /// order cap the scenarios and the CLI apply to `na` and `nb`).
    ///
    /// The cap keeps `C` within the stack buffer of the allocation-free
    /// stability test `selftune_kernels::schur_cohn::is_schur_stable`.
    pub const MAX_NC: usize = 32;

    /// The largest `nb` and `nk` of one input [`miso`](Self::miso) accepts
    /// with several inputs, 255: far beyond any model the estimators fit;
    /// each fits in a byte, so the orders stay small to copy.
    pub const MAX_INPUT_ORDER: usize = u8::MAX as usize;

    /// The largest number of inputs, [`MAX_INPUTS`] (8).
    pub const MAX_INPUTS: usize = MAX_INPUTS;

    /// ARX orders `na ≥ 1`, `nb ≥ 1`, `nk ≥ 1` (`nc = 0`), without a constant term.
    ///
    /// `nk ≥ 1` because a sampled loop with a zero-order hold always has at
    /// least one sample of delay from `u` to `y`.
    ///
    /// # Errors
    ///
    /// [`ConfigError::ZeroOrder`] naming the order that is zero.
    pub const fn new(na: usize, nb: usize, nk: usize) -> Result<Self, ConfigError> {
        Self::armax(na, nb, 0, nk)
    }

    /// ARMAX orders `na ≥ 1`, `nb ≥ 1`, `0 ≤ nc ≤` [`MAX_NC`](Self::MAX_NC),
    /// `nk ≥ 1`, without a constant term; `armax(na, nb, 0, nk)` equals
    /// [`new(na, nb, nk)`](Self::new).
    ///
    /// # Errors
    ///
    /// [`ConfigError::ZeroOrder`] naming the order that is zero,
    /// [`ConfigError::OrderTooLarge`] for `nc > MAX_NC`.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_model::{ArxOrders, ConfigError};
    ///
    /// assert_eq!(ArxOrders::armax(4, 5, 0, 1), ArxOrders::new(4, 5, 1));
    /// assert_eq!(
    ///     ArxOrders::armax(1, 1, 33, 1),
    ///     Err(ConfigError::OrderTooLarge { field: "nc", max: 32 })
    /// );
    /// ```
    pub const fn armax(na: usize, nb: usize, nc: usize, nk: usize) -> Result<Self, ConfigError> {
        if na == 0 {
            return Err(ConfigError::ZeroOrder { field: "na" });
        }
        if nb == 0 {
            return Err(ConfigError::ZeroOrder { field: "nb" });
        }
        if nk == 0 {
            return Err(ConfigError::ZeroOrder { field: "nk" });
        }
        if nc > Self::MAX_NC {
            return Err(ConfigError::OrderTooLarge {
                field: "nc",
                max: Self::MAX_NC,
            });
        }
        Ok(Self {
            na,
            nb,
            nc,
            nk,
            // (a SISO nb beyond u16 is kept exactly in `nb`; `nb_total`
            // is only read for several inputs, see `nb_total()`)
            nb_total: 0,
            more_nb: 0,
            more_nk: 0,
            n_inputs: 1,
            constant: false,
        })
    }

    /// MISO orders (several inputs, MATLAB's `recursiveARX` with `nb` and
    /// `nk` vectors): `na ≥ 1` poles, one [`InputOrders`] per input, `nc`
    /// noise coefficients (0 for ARX), without a constant term.
    ///
    /// ```text
    /// A(q⁻¹) y_t = Σ_i B_i(q⁻¹) u_{i, t−nk_i} + bias + C(q⁻¹) e_t
    /// θ = [a1 … a_na, b0_1 … b_{nb_1−1}_1, …, b0_m … , c1 … c_nc (, bias)]
    /// ```
    ///
    /// The rules, checked in this order:
    ///
    /// - `na ≥ 1`; `1 ≤ inputs.len() ≤` [`MAX_INPUTS`];
    /// - every `nb_i` and `nk_i` at most [`MAX_INPUT_ORDER`](Self::MAX_INPUT_ORDER);
    ///   `nb_i = 0` leaves input `i` out, but at least one `nb_i ≥ 1`;
    /// - `nk_i = 0` is allowed for every input (as MATLAB's identification
    ///   allows). A *controller* needs `nk ≥ 1` on the manipulated input,
    ///   input 0 (the loop cannot act on the sample it measures): that rule
    ///   belongs to the control laws, not to the model structure. With one
    ///   input the SISO rule holds: `miso(na, &[InputOrders::new(nb, nk)], nc)`
    ///   with `nb ≥ 1` and `nk ≥ 1` equals [`armax(na, nb, nc, nk)`](Self::armax),
    ///   and `nk = 0` or `nb = 0` with one input is refused, so every
    ///   single-input `ArxOrders` has `nb ≥ 1`, `nk ≥ 1` as before;
    /// - `nc ≤` [`MAX_NC`](Self::MAX_NC).
    ///
    /// Input 0 is the manipulated input `u`: [`nb`](Self::nb) and
    /// [`nk`](Self::nk) are its orders.
    ///
    /// # Errors
    ///
    /// - [`ConfigError::ZeroOrder`] naming `na`, `inputs` (none given), `nb`
    ///   (every `nb_i` zero, or the only input's) or `nk` (the only input's);
    /// - [`ConfigError::OrderTooLarge`] naming `inputs` (more than
    ///   [`MAX_INPUTS`]), `nb`, `nk` or `nc`.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_model::{ArxOrders, ConfigError, InputOrders};
    ///
    /// // u with nb = 2, nk = 1; a measured disturbance v with nb = 1, nk = 0
    /// let o = ArxOrders::miso(2, &[InputOrders::new(2, 1), InputOrders::new(1, 0)], 0)?;
    /// assert_eq!((o.n_inputs(), o.nb_total(), o.n_parameters()), (2, 3, 5));
    /// assert_eq!((o.nb_of(1), o.nk_of(1)), (1, 0));
    /// assert_eq!(o.b_range(1), 4..5); // θ = [a1 a2 b0_1 b1_1 b0_2]
    /// assert_eq!(
    ///     ArxOrders::miso(2, &[InputOrders::new(0, 1), InputOrders::new(0, 0)], 0),
    ///     Err(ConfigError::ZeroOrder { field: "nb" })
    /// );
    /// // one input: the SISO constructor's rules and value
    /// assert_eq!(ArxOrders::miso(4, &[InputOrders::new(5, 1)], 0), ArxOrders::new(4, 5, 1));
    /// assert!(ArxOrders::miso(4, &[InputOrders::new(5, 0)], 0).is_err());
    /// # Ok::<(), ConfigError>(())
    /// ```
    pub const fn miso(na: usize, inputs: &[InputOrders], nc: usize) -> Result<Self, ConfigError> {
        if na == 0 {
            return Err(ConfigError::ZeroOrder { field: "na" });
        }
        let m = inputs.len();
        if m == 0 {
            return Err(ConfigError::ZeroOrder { field: "inputs" });
        }
        if m > MAX_INPUTS {
            return Err(ConfigError::OrderTooLarge {
                field: "inputs",
                max: MAX_INPUTS,
            });
        }
        if m == 1 {
            return Self::armax(na, inputs[0].nb, nc, inputs[0].nk);
        }
        let (mut more_nb, mut more_nk) = (0u64, 0u64);
        let (mut i, mut nb_total) = (0, 0);
        while i < m {
            let io = inputs[i];
            if io.nb > Self::MAX_INPUT_ORDER {
                return Err(ConfigError::OrderTooLarge {
                    field: "nb",
                    max: Self::MAX_INPUT_ORDER,
                });
            }
            if io.nk > Self::MAX_INPUT_ORDER {
                return Err(ConfigError::OrderTooLarge {
                    field: "nk",
                    max: Self::MAX_INPUT_ORDER,
                });
            }
            if i > 0 {
                // (both at most MAX_INPUT_ORDER = u8::MAX: checked above)
                more_nb |= (io.nb as u64) << (8 * (i - 1));
                more_nk |= (io.nk as u64) << (8 * (i - 1));
            }
            nb_total += io.nb;
            i += 1;
        }
        if nb_total == 0 {
            return Err(ConfigError::ZeroOrder { field: "nb" });
        }
        if nc > Self::MAX_NC {
            return Err(ConfigError::OrderTooLarge {
                field: "nc",
                max: Self::MAX_NC,
            });
        }
        Ok(Self {
            na,
            nb: inputs[0].nb,
            nc,
            nk: inputs[0].nk,
            nb_total: nb_total as u16,
            more_nb,
            more_nk,
            n_inputs: m as u8,
            constant: false,
        })
    }

    /// [`miso`](Self::miso) from separate `nb` and `nk` lists (the shape of
    /// MATLAB's `[na nb nk]` with vectors, and of the scenario keys).
    ///
    /// # Errors
    ///
    /// [`ConfigError::LengthMismatch`] naming `nk` if `nk.len() != nb.len()`
    /// (checked first, before anything else), then those of [`miso`](Self::miso).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_model::{ArxOrders, ConfigError};
    ///
    /// let o = ArxOrders::from_lists(4, &[5, 3], &[1, 0], 0)?;
    /// assert_eq!(o.n_parameters(), 12);
    /// assert_eq!(
    ///     ArxOrders::from_lists(4, &[5, 3], &[1], 0),
    ///     Err(ConfigError::LengthMismatch { field: "nk", expected: 2, found: 1 })
    /// );
    /// # Ok::<(), ConfigError>(())
    /// ```
    pub fn from_lists(
        na: usize,
        nb: &[usize],
        nk: &[usize],
        nc: usize,
    ) -> Result<Self, ConfigError> {
        if nk.len() != nb.len() {
            return Err(ConfigError::LengthMismatch {
                field: "nk",
                expected: nb.len(),
                found: nk.len(),
            });
        }
        if nb.len() > MAX_INPUTS {
            return Err(ConfigError::OrderTooLarge {
                field: "inputs",
                max: MAX_INPUTS,
            });
        }
        let mut buf = [InputOrders { nb: 0, nk: 0 }; MAX_INPUTS];
        for (slot, (&b, &k)) in buf.iter_mut().zip(nb.iter().zip(nk)) {
            *slot = InputOrders { nb: b, nk: k };
        }
        Self::miso(na, &buf[..nb.len()], nc)
    }

    /// The same orders with (`true`) or without a constant term `bias`.
    #[must_use]
    pub const fn with_constant(self, constant: bool) -> Self {
        Self { constant, ..self }
    }

    /// The number of poles, `na`.
    pub const fn na(&self) -> usize {
        self.na
    }
    /// The number of `B` coefficients of input 0 (the manipulated input), `nb`.
    ///
    /// With several inputs θ holds [`nb_total`](Self::nb_total) `B`
    /// coefficients; [`nb_of`](Self::nb_of) gives each input's.
    pub const fn nb(&self) -> usize {
        self.nb
    }
    /// The number of inputs (1 for [`new`](Self::new) and [`armax`](Self::armax)).
    pub const fn n_inputs(&self) -> usize {
        self.n_inputs as usize
    }
    /// Whether the model has one input (SISO).
    pub const fn is_siso(&self) -> bool {
        self.n_inputs == 1
    }
    /// The orders of input `input` (input 0 is the manipulated input).
    ///
    /// # Panics
    ///
    /// If `input >= n_inputs()`.
    #[track_caller]
    pub const fn input(&self, input: usize) -> InputOrders {
        assert!(input < self.n_inputs as usize, "input out of range");
        if input == 0 {
            InputOrders {
                nb: self.nb,
                nk: self.nk,
            }
        } else {
            let shift = 8 * (input as u32 - 1);
            InputOrders {
                nb: ((self.more_nb >> shift) & 0xff) as usize,
                nk: ((self.more_nk >> shift) & 0xff) as usize,
            }
        }
    }
    /// The orders of every input, input 0 first.
    pub fn inputs(&self) -> impl ExactSizeIterator<Item = InputOrders> + '_ {
        (0..self.n_inputs()).map(|i| self.input(i))
    }
    /// `nb` of input `input`.
    ///
    /// # Panics
    ///
    /// If `input >= n_inputs()`.
    #[track_caller]
    pub const fn nb_of(&self, input: usize) -> usize {
        self.input(input).nb
    }
    /// `nk` of input `input`.
    ///
    /// # Panics
    ///
    /// If `input >= n_inputs()`.
    #[track_caller]
    pub const fn nk_of(&self, input: usize) -> usize {
        self.input(input).nk
    }
    /// `Σ nb_i`, the number of `B` coefficients of every input together
    /// (`nb` for one input).
    pub const fn nb_total(&self) -> usize {
        if self.n_inputs == 1 {
            self.nb
        } else {
            self.nb_total as usize
        }
    }
    /// Where `a1 … a_na` stand in θ: `0..na`.
    pub const fn a_range(&self) -> core::ops::Range<usize> {
        0..self.na
    }
    /// Where input `input`'s `b0 … b_{nb_i−1}` stand in θ (empty for `nb_i = 0`).
    ///
    /// # Panics
    ///
    /// If `input >= n_inputs()`.
    #[track_caller]
    pub fn b_range(&self, input: usize) -> core::ops::Range<usize> {
        let nb = self.input(input).nb;
        let start = self.na + (0..input).map(|i| self.input(i).nb).sum::<usize>();
        start..start + nb
    }
    /// Where `c1 … c_nc` stand in θ (empty for ARX).
    pub const fn c_range(&self) -> core::ops::Range<usize> {
        let start = self.na + self.nb_total();
        start..start + self.nc
    }
    /// Where the constant `bias` stands in θ, if the model has one (the last entry).
    pub const fn bias_index(&self) -> Option<usize> {
        if self.constant {
            Some(self.na + self.nb_total() + self.nc)
        } else {
            None
        }
    }
    /// The number of coefficients of the noise polynomial `C`, `nc` (0 for ARX).
    pub const fn nc(&self) -> usize {
        self.nc
    }
    /// Whether the model is ARX (`nc = 0`, `C = 1`).
    pub const fn is_arx(&self) -> bool {
        self.nc == 0
    }
    /// The same `na`, `nb`, `nk` and constant with `nc = 0`: the ARX part.
    #[must_use]
    pub const fn arx_part(self) -> Self {
        Self { nc: 0, ..self }
    }
    /// The delay in samples of input 0 (the manipulated input), `nk`
    /// ([`nk_of`](Self::nk_of) for the others).
    pub const fn nk(&self) -> usize {
        self.nk
    }
    /// Whether the model has a constant term `bias`.
    pub const fn has_constant(&self) -> bool {
        self.constant
    }
    /// The number of parameters, the length of θ: `na + Σ nb_i + nc (+ 1)`.
    pub const fn n_parameters(&self) -> usize {
        self.na + self.nb_total() + self.nc + self.constant as usize
    }
    /// The length of the ARX part of the regressor that
    /// `selftune_kernels::ArxRegressor` (or
    /// `selftune_kernels::MisoRegressor`) forms, `na + Σ nb_i (+ 1)`:
    /// equal to [`n_parameters`](Self::n_parameters) for ARX, `nc` shorter for ARMAX.
    pub const fn n_regressors(&self) -> usize {
        self.na + self.nb_total() + self.constant as usize
    }
    /// How many past outputs the regressor needs, `na`.
    pub const fn output_history(&self) -> usize {
        self.na
    }
    /// How many past values of input 0 the SISO regressor
    /// `selftune_kernels::ArxRegressor` needs, `nk + nb − 1` (0 for
    /// `nb = 0`).
    pub const fn input_history(&self) -> usize {
        (self.nk + self.nb).saturating_sub(1)
    }
    /// The first sample index with a complete regressor (no zero-padded
    /// history): `max(na, nk_i + nb_i − 1)` over the inputs with `nb_i ≥ 1`.
    pub const fn first_complete_sample(&self) -> usize {
        let mut first = self.na;
        let mut i = 0;
        while i < self.n_inputs as usize {
            let io = self.input(i);
            if io.nb > 0 && io.nk + io.nb - 1 > first {
                first = io.nk + io.nb - 1;
            }
            i += 1;
        }
        first
    }
    /// The degree `n = max(na, nk + nb − 1)` of the closed-loop polynomials in `z`.
    pub const fn degree(&self) -> usize {
        self.first_complete_sample()
    }

    /// Writes θ from its polynomials into `theta` (length
    /// [`n_parameters`](Self::n_parameters)): `a = [a1 … a_na]`, one `B` per
    /// input (`b[i]` of length `nb_i`; MATLAB's `InitialB` row without its
    /// `nk` leading zeros), `c = [c1 … c_nc]`, and the constant `bias`
    /// (ignored without a constant term). This is how an initial estimate
    /// `θ₀` per input is given to any estimator's builder
    /// (`initial_parameters(&theta)`). Nothing is written on an error.
    ///
    /// # Errors
    ///
    /// [`ConfigError::LengthMismatch`] naming `theta`, `a`, `b` (the number
    /// of inputs), `b_i` (an input's length) or `c`;
    /// [`ConfigError::NonFinite`] naming the polynomial with a NaN or infinite entry.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_model::{ArxOrders, ArxParameters, InputOrders};
    ///
    /// let o = ArxOrders::miso(1, &[InputOrders::new(2, 1), InputOrders::new(1, 0)], 0)?;
    /// let mut theta0 = [0.0; 4];
    /// o.assemble_theta(&[-0.9], &[&[0.5, 0.25], &[2.0]], &[], 0.0, &mut theta0)?;
    /// assert_eq!(theta0, [-0.9, 0.5, 0.25, 2.0]);
    /// let p = ArxParameters::new(o, &theta0)?;
    /// assert_eq!(p.b_of(1), &[2.0]);
    /// # Ok::<(), selftune_model::ConfigError>(())
    /// ```
    pub fn assemble_theta<T: Scalar>(
        &self,
        a: &[T],
        b: &[&[T]],
        c: &[T],
        bias: T,
        theta: &mut [T],
    ) -> Result<(), ConfigError> {
        let mismatch = |field, expected, found| {
            if expected == found {
                Ok(())
            } else {
                Err(ConfigError::LengthMismatch {
                    field,
                    expected,
                    found,
                })
            }
        };
        mismatch("theta", self.n_parameters(), theta.len())?;
        mismatch("a", self.na, a.len())?;
        mismatch("b", self.n_inputs(), b.len())?;
        for (io, bi) in self.inputs().zip(b) {
            mismatch("b_i", io.nb, bi.len())?;
        }
        mismatch("c", self.nc, c.len())?;
        let finite = |v: &[T]| v.iter().all(|x| x.is_finite());
        if !finite(a) {
            return Err(ConfigError::NonFinite { field: "a" });
        }
        if !b.iter().all(|bi| finite(bi)) {
            return Err(ConfigError::NonFinite { field: "b" });
        }
        if !finite(c) {
            return Err(ConfigError::NonFinite { field: "c" });
        }
        if self.constant && !bias.is_finite() {
            return Err(ConfigError::NonFinite { field: "bias" });
        }
        theta[self.a_range()].copy_from_slice(a);
        for (i, bi) in b.iter().enumerate() {
            theta[self.b_range(i)].copy_from_slice(bi);
        }
        theta[self.c_range()].copy_from_slice(c);
        if let Some(k) = self.bias_index() {
            theta[k] = bias;
        }
        Ok(())
    }

    /// The name of θ's entry `index`: `a1 … a_na`, `b0 … b_{nb−1}`,
    /// `c1 … c_nc`, `bias` (MATLAB's names; the one naming used by traces,
    /// scenarios and `identify`).
    ///
    /// With several inputs the `B` entries are [`ParameterName::InputB`]
    /// (input and lag), written `b0_u1`, `b1_u1`, `b0_u2`, … by `Display`
    /// (MATLAB's default input names `u1`, `u2`, …);
    /// [`ParameterName::labelled`] writes them with the caller's input names,
    /// `b0_torque`. With one input they stay [`ParameterName::B`], `b0`, `b1`.
    ///
    /// # Panics
    ///
    /// If `index >= n_parameters()`.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_model::ArxOrders;
    ///
    /// let o = ArxOrders::new(2, 1, 1).unwrap().with_constant(true);
    /// let names: Vec<String> = (0..o.n_parameters()).map(|i| o.parameter_name(i).to_string()).collect();
    /// assert_eq!(names, ["a1", "a2", "b0", "bias"]);
    ///
    /// let o = ArxOrders::armax(1, 1, 2, 1).unwrap().with_constant(true);
    /// let names: Vec<String> = (0..o.n_parameters()).map(|i| o.parameter_name(i).to_string()).collect();
    /// assert_eq!(names, ["a1", "b0", "c1", "c2", "bias"]);
    /// ```
    #[track_caller]
    pub fn parameter_name(&self, index: usize) -> ParameterName {
        assert!(
            index < self.n_parameters(),
            "parameter index {index} out of range for {} parameters",
            self.n_parameters()
        );
        let b_end = self.na + self.nb_total();
        if index < self.na {
            ParameterName::A(index + 1)
        } else if index < b_end {
            if self.n_inputs == 1 {
                return ParameterName::B(index - self.na);
            }
            let mut start = self.na;
            for (input, io) in self.inputs().enumerate() {
                if index < start + io.nb {
                    return ParameterName::InputB {
                        input,
                        lag: index - start,
                    };
                }
                start += io.nb;
            }
            unreachable!("index < na + Σ nb lies in some input's B")
        } else if index < b_end + self.nc {
            ParameterName::C(index - b_end + 1)
        } else {
            ParameterName::Bias
        }
    }
}

/// An operating point `(y₀, u₀)` for deviation variables `ỹ = y − y₀`, `ũ = u − u₀`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OperatingPoint<T> {
    /// The output at the operating point.
    pub y0: T,
    /// The input at the operating point.
    pub u0: T,
}

impl<T: Scalar> OperatingPoint<T> {
    /// The operating point `(y₀, u₀)`.
    ///
    /// # Errors
    ///
    /// [`ConfigError::NonFinite`] naming `y0` or `u0`.
    pub fn new(y0: T, u0: T) -> Result<Self, ConfigError> {
        if !y0.is_finite() {
            return Err(ConfigError::NonFinite { field: "y0" });
        }
        if !u0.is_finite() {
            return Err(ConfigError::NonFinite { field: "u0" });
        }
        Ok(Self { y0, u0 })
    }

    /// The origin: absolute variables.
    pub fn absolute() -> Self {
        Self {
            y0: T::zero(),
            u0: T::zero(),
        }
    }
}

/// A read-only view of an ARX or ARMAX parameter vector `θ = [a…, b…, c…(, bias)]`.
///
/// # Examples
///
/// ```
/// use selftune_model::{ArxOrders, ArxParameters};
///
/// let orders = ArxOrders::new(1, 2, 1).unwrap().with_constant(true);
/// let theta = [-0.5, 1.0, 0.5, 0.25];
/// let p = ArxParameters::new(orders, &theta).unwrap();
/// assert_eq!(p.a(), &[-0.5]);
/// assert_eq!(p.b(), &[1.0, 0.5]);
/// assert_eq!(p.bias(), Some(0.25));
/// assert_eq!(p.a_at_one(), 0.5);
/// assert_eq!(p.b_at_one(), 1.5);
/// assert_eq!(p.static_gain(), Some(3.0));
/// assert!(p.c().is_empty());
///
/// let armax = ArxOrders::armax(1, 1, 1, 1).unwrap().with_constant(true);
/// let theta = [-0.5, 1.0, 0.3, 0.25];
/// let p = ArxParameters::new(armax, &theta).unwrap();
/// assert_eq!(p.c(), &[0.3]);
/// assert_eq!(p.bias(), Some(0.25));
/// ```
#[derive(Debug, Clone, Copy)]
pub struct ArxParameters<'a, T> {
    orders: ArxOrders,
    theta: &'a [T],
}

impl<'a, T: Scalar> ArxParameters<'a, T> {
    /// Views `theta` as the parameters of a model with `orders`.
    ///
    /// # Errors
    ///
    /// [`ConfigError::LengthMismatch`] if `theta.len() != orders.n_parameters()`.
    pub fn new(orders: ArxOrders, theta: &'a [T]) -> Result<Self, ConfigError> {
        if theta.len() != orders.n_parameters() {
            return Err(ConfigError::LengthMismatch {
                field: "theta",
                expected: orders.n_parameters(),
                found: theta.len(),
            });
        }
        Ok(Self { orders, theta })
    }

    /// The orders.
    pub fn orders(&self) -> ArxOrders {
        self.orders
    }
    /// `a1 … a_na` (the leading 1 of `A` is implicit).
    pub fn a(&self) -> &'a [T] {
        &self.theta[..self.orders.na]
    }
    /// `b0 … b_{nb−1}` of input 0 (the only input of a SISO model).
    pub fn b(&self) -> &'a [T] {
        &self.theta[self.orders.b_range(0)]
    }
    /// `b0 … b_{nb_i−1}` of input `input` (empty for `nb_i = 0`): MATLAB's
    /// `B` row of that input, without its `nk` leading zeros.
    ///
    /// # Panics
    ///
    /// If `input >= orders.n_inputs()`.
    #[track_caller]
    pub fn b_of(&self, input: usize) -> &'a [T] {
        &self.theta[self.orders.b_range(input)]
    }
    /// `c1 … c_nc` (the leading 1 of `C` is implicit; empty for ARX).
    pub fn c(&self) -> &'a [T] {
        &self.theta[self.orders.c_range()]
    }
    /// The constant `bias`, if the model has one.
    pub fn bias(&self) -> Option<T> {
        self.orders.bias_index().map(|i| self.theta[i])
    }
    /// `A(1) = 1 + Σ aᵢ`.
    pub fn a_at_one(&self) -> T {
        self.a().iter().fold(T::one(), |s, &v| s + v)
    }
    /// `B(1) = Σ bᵢ` of input 0.
    pub fn b_at_one(&self) -> T {
        self.b().iter().fold(T::zero(), |s, &v| s + v)
    }
    /// The static gain of input 0, `B(1)/A(1)`, `None` when `A(1)` is zero
    /// or the result is not finite.
    pub fn static_gain(&self) -> Option<T> {
        let g = self.b_at_one() / self.a_at_one();
        g.is_finite().then_some(g)
    }
    /// The whole vector.
    pub fn as_slice(&self) -> &'a [T] {
        self.theta
    }
}
