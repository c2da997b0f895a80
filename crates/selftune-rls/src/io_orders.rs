//! The orders of the input–output models: [`OeOrders`] (output error, per
//! input `nb`, `nf`, `nk`) and [`BjOrders`] (Box–Jenkins: the plant's
//! [`OeOrders`] with the noise model's `nc`, `nd`).
//!
//! ```text
//! OE:  y = Σ_i (B_i/F_i) u_i(t − nk_i) + e
//! BJ:  y = Σ_i (B_i/F_i) u_i(t − nk_i) + (C/D) e
//! ```
//!
//! Both estimators ([`Oe`](crate::Oe), [`Bj`](crate::Bj)) and their shared
//! recursion lay out `θ` from these orders; the types live here so that the
//! recursion does not depend on either estimator.

use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;
use selftune_core::ArxOrders;

use crate::BuildError;

/// The orders of an output-error model, per input: `nb ≥ 0`, `0 ≤ nf ≤`
/// [`MAX_NF`](Self::MAX_NF), `nk ≥ 0` (MATLAB's `[nb nf nk]`, one row per
/// input).
///
/// An input with `nb = 0` is left out (and then needs `nf = 0`); `nk = 0`
/// lets an input act at once (a measured disturbance).
///
/// # Examples
///
/// ```
/// use selftune_rls::oe::OeOrders;
///
/// let siso = OeOrders::siso(2, 2, 1)?;
/// assert_eq!((siso.n_inputs(), siso.n_parameters()), (1, 4));
/// let miso = OeOrders::new(&[2, 1], &[1, 1], &[1, 0])?;
/// assert_eq!(miso.n_parameters(), 5);
/// assert_eq!(miso.parameter_names(), ["b0_u1", "b1_u1", "b0_u2", "f1_u1", "f1_u2"]);
/// assert!(OeOrders::new(&[1, 1], &[1], &[1, 1]).is_err());
/// assert!(OeOrders::new(&[0], &[1], &[1]).is_err()); // F without B
/// # Ok::<(), selftune_rls::BuildError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct OeOrders {
    /// `(nb, nf, nk)` per input.
    inputs: Vec<(usize, usize, usize)>,
}

impl OeOrders {
    /// The largest `nf` accepted (the projection's limit,
    /// [`ArxOrders::MAX_NC`]).
    pub const MAX_NF: usize = ArxOrders::MAX_NC;

    /// Single-input orders (MATLAB's `recursiveOE([nb nf nk])`).
    ///
    /// # Errors
    ///
    /// As [`new`](Self::new).
    pub fn siso(nb: usize, nf: usize, nk: usize) -> Result<Self, BuildError> {
        Self::new(&[nb], &[nf], &[nk])
    }

    /// Orders for `nb.len()` inputs, `nb`, `nf` and `nk` given per input.
    ///
    /// # Errors
    ///
    /// [`BuildError::LengthMismatch`] if `nf` or `nk` is not as long as `nb`
    /// (or `nb` is empty: `expected` 1); [`BuildError::InvalidOption`]
    /// naming `nb` if every `nb` is 0, `nf` if an `nf` exceeds
    /// [`MAX_NF`](Self::MAX_NF) or an input with `nb = 0` has `nf > 0`.
    pub fn new(nb: &[usize], nf: &[usize], nk: &[usize]) -> Result<Self, BuildError> {
        if nb.is_empty() {
            return Err(BuildError::LengthMismatch {
                field: "nb",
                expected: 1,
                found: 0,
            });
        }
        for (field, v) in [("nf", nf), ("nk", nk)] {
            if v.len() != nb.len() {
                return Err(BuildError::LengthMismatch {
                    field,
                    expected: nb.len(),
                    found: v.len(),
                });
            }
        }
        if nb.iter().all(|&b| b == 0) {
            return Err(BuildError::InvalidOption {
                field: "nb",
                reason: "at least one input needs nb >= 1",
            });
        }
        for (&b, &f) in nb.iter().zip(nf) {
            if f > Self::MAX_NF {
                return Err(BuildError::InvalidOption {
                    field: "nf",
                    reason: "nf must be at most OeOrders::MAX_NF (32)",
                });
            }
            if b == 0 && f > 0 {
                return Err(BuildError::InvalidOption {
                    field: "nf",
                    reason: "an input with nb = 0 is left out and must have nf = 0",
                });
            }
        }
        let inputs = (0..nb.len()).map(|i| (nb[i], nf[i], nk[i])).collect();
        Ok(Self { inputs })
    }

    /// The number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.inputs.len()
    }

    /// `nb` of input `i`.
    ///
    /// # Panics
    ///
    /// If `i ≥ n_inputs()`.
    pub fn nb(&self, i: usize) -> usize {
        self.inputs[i].0
    }

    /// `nf` of input `i`.
    ///
    /// # Panics
    ///
    /// If `i ≥ n_inputs()`.
    pub fn nf(&self, i: usize) -> usize {
        self.inputs[i].1
    }

    /// `nk` of input `i`.
    ///
    /// # Panics
    ///
    /// If `i ≥ n_inputs()`.
    pub fn nk(&self, i: usize) -> usize {
        self.inputs[i].2
    }

    /// `Σ (nb_i + nf_i)`, the length of `θ`.
    pub fn n_parameters(&self) -> usize {
        self.inputs.iter().map(|&(b, f, _)| b + f).sum()
    }

    /// The names of `θ`'s entries in order: `b0 … f1 …` for one input,
    /// `b0_u1 …, b0_u2 …, f1_u1 …, f1_u2 …` (the core's default input names)
    /// for several.
    pub fn parameter_names(&self) -> Vec<alloc::string::String> {
        BjOrders::from(self.clone()).parameter_names()
    }
}

/// The orders of a Box–Jenkins model: the plant's [`OeOrders`] (per input
/// `nb`, `nf`, `nk`) and the noise model's `nc`, `nd` (each at most
/// [`ArxOrders::MAX_NC`]).
///
/// # Examples
///
/// ```
/// use selftune_rls::bj::BjOrders;
///
/// let o = BjOrders::siso(2, 1, 1, 1, 1)?; // MATLAB's [nb nc nd nf nk]
/// assert_eq!(o.n_parameters(), 5);
/// assert_eq!(o.parameter_names(), ["b0", "b1", "c1", "d1", "f1"]);
/// assert!(BjOrders::siso(1, 33, 0, 1, 1).is_err());
/// # Ok::<(), selftune_rls::BuildError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct BjOrders {
    plant: OeOrders,
    nc: usize,
    nd: usize,
}

impl From<OeOrders> for BjOrders {
    /// The output-error model as Box–Jenkins with `C = D = 1`.
    fn from(plant: OeOrders) -> Self {
        Self {
            plant,
            nc: 0,
            nd: 0,
        }
    }
}

impl BjOrders {
    /// Single-input orders in MATLAB's order, `recursiveBJ([nb nc nd nf nk])`.
    ///
    /// # Errors
    ///
    /// As [`OeOrders::siso`] and [`new`](Self::new).
    pub fn siso(nb: usize, nc: usize, nd: usize, nf: usize, nk: usize) -> Result<Self, BuildError> {
        Self::new(OeOrders::siso(nb, nf, nk)?, nc, nd)
    }

    /// The plant's orders with the noise model's `nc`, `nd`.
    ///
    /// # Errors
    ///
    /// [`BuildError::InvalidOption`] naming `nc` or `nd` above
    /// [`ArxOrders::MAX_NC`].
    pub fn new(plant: OeOrders, nc: usize, nd: usize) -> Result<Self, BuildError> {
        for (field, v) in [("nc", nc), ("nd", nd)] {
            if v > ArxOrders::MAX_NC {
                return Err(BuildError::InvalidOption {
                    field,
                    reason: "must be at most ArxOrders::MAX_NC (32)",
                });
            }
        }
        Ok(Self { plant, nc, nd })
    }

    /// The plant's orders.
    pub fn plant(&self) -> &OeOrders {
        &self.plant
    }

    /// `nc`.
    pub fn nc(&self) -> usize {
        self.nc
    }

    /// `nd`.
    pub fn nd(&self) -> usize {
        self.nd
    }

    /// The length of `θ`.
    pub fn n_parameters(&self) -> usize {
        self.plant.n_parameters() + self.nc + self.nd
    }

    /// The names of `θ`'s entries in order (`b…, c…, d…, f…`), with the
    /// input as a suffix (`b0_u2`, the core's default input names of
    /// [`ParameterName`](selftune_core::ParameterName)) when there are
    /// several inputs.
    pub fn parameter_names(&self) -> Vec<String> {
        let m = self.plant.n_inputs();
        let suffix = |i: usize| {
            if m == 1 {
                String::new()
            } else {
                format!("_u{}", i + 1)
            }
        };
        let mut names = Vec::with_capacity(self.n_parameters());
        for i in 0..m {
            names.extend((0..self.plant.nb(i)).map(|k| format!("b{k}{}", suffix(i))));
        }
        names.extend((1..=self.nc).map(|k| format!("c{k}")));
        names.extend((1..=self.nd).map(|k| format!("d{k}")));
        for i in 0..m {
            names.extend((1..=self.plant.nf(i)).map(|k| format!("f{k}{}", suffix(i))));
        }
        names
    }
}
