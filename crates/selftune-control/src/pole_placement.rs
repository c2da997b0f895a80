//! Indirect pole placement: an RST law with integral action, redesigned every sample.
//!
//! For the model `A y_t = q^{−d} B u_t` (`d = nk`) the law
//! `R u_t = T w_t − S y_t` with `R = (1 − q⁻¹) R'` (integral action) gives the
//! closed-loop characteristic polynomial `A Δ R' + q^{−d} B S`. The design
//! solves the Diophantine equation
//!
//! ```text
//! A(q⁻¹) (1 − q⁻¹) R'(q⁻¹) + q^{−d} B(q⁻¹) S(q⁻¹) = P(q⁻¹)
//! deg R' = d + nb − 2,   deg S = na,   deg P ≤ na + d + nb − 1
//! ```
//!
//! as a square Sylvester system of `na + d + nb` equations, factored with
//! faer's partial-pivoting LU (in place, preallocated scratch: no allocation
//! per sample). It has a unique solution exactly when `AΔ` and `B` are coprime;
//! a near-common factor (a pivot below `tolerance` relative to the largest)
//! is reported as [`FallbackReason::SingularDesign`]. `T = S(1)` (a constant)
//! makes `y = w` in steady state whatever the model error, because `R(1) = 0`.
//! The closed-loop response to `w` is `q^{−d} B S(1) / P`: the zeros of `B` are
//! kept, not cancelled, so non-minimum-phase models are fine (unlike minimum
//! variance).
//!
//! With measured inputs (a MISO model `A y = q^{−d} B u + Σ q^{−k_i} D_i v_i`,
//! see [`feedforward`](crate::feedforward)) the law adds the static
//! feedforward `u_ff = −Σ (D̂_i(1)/B̂(1)) v_i` through `R`:
//! `R u = T w − S y + R u_ff`, so the response to `v` becomes
//! `R (q^{−k} D̂ − q^{−d} B̂ g) / P` (zero gain at 1 twice over); the
//! dynamics of `B̂` are not inverted.

use alloc::vec;
use alloc::vec::Vec;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::lu::partial_pivoting::{factor, solve};
use faer::{Mat, Par};
use selftune_core::ArxOrders;

use crate::design::{Action, Design, DesignInput, DesignSetup, FallbackReason};
use crate::error::{positive, ControlConfigError};

/// Indirect pole placement with integral action (a [`Design`]).
///
/// # Examples
///
/// The Diophantine solution for a known second-order model; the closed loop
/// then has the requested characteristic polynomial:
///
/// ```
/// use selftune_control::{Design, DesignInput, DesignSetup, PolePlacement};
/// use selftune_core::{ArxOrders, ArxParameters, OperatingPoint};
///
/// let orders = ArxOrders::new(2, 2, 1)?;
/// let mut pp = PolePlacement::builder().closed_loop_poles(&[0.5, 0.5])?.build()?;
/// pp.start(&DesignSetup { orders, incremental: false, operating_point: OperatingPoint::absolute(), initial_input: 0.0 })?;
/// let theta = [-1.5, 0.7, 1.0, 0.5];
/// let x = DesignInput { model: ArxParameters::new(orders, &theta)?, outputs: &[0.0; 3], inputs: &[0.0; 2], reference: 1.0, measured: &[] };
/// assert!(pp.compute(&x).input.is_some());
/// // A Δ R' + q⁻¹ B S = P = (1 − 0.5 q⁻¹)² (padded with zeros)
/// let (r, s) = (pp.r_prime(), pp.s());
/// assert_eq!((r.len(), s.len()), (2, 3));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct PolePlacement {
    p: Vec<f64>,
    tolerance: f64,
    // work, sized by `start`
    orders: Option<ArxOrders>,
    n: usize,
    sylvester: Mat<f64>,
    rhs: Mat<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    scratch: MemBuffer,
    scratch_req: StackReq,
    a_delta: Vec<f64>,
    r_prime: Vec<f64>,
    s: Vec<f64>,
}

impl core::fmt::Debug for PolePlacement {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("PolePlacement")
            .field("characteristic", &self.p)
            .field("tolerance", &self.tolerance)
            .field("orders", &self.orders)
            .field("r_prime", &self.r_prime)
            .field("s", &self.s)
            .finish_non_exhaustive()
    }
}

impl Clone for PolePlacement {
    /// A copy with its own (fresh) scratch buffer.
    fn clone(&self) -> Self {
        Self {
            p: self.p.clone(),
            tolerance: self.tolerance,
            orders: self.orders,
            n: self.n,
            sylvester: self.sylvester.clone(),
            rhs: self.rhs.clone(),
            perm: self.perm.clone(),
            perm_inv: self.perm_inv.clone(),
            scratch: MemBuffer::new(self.scratch_req),
            scratch_req: self.scratch_req,
            a_delta: self.a_delta.clone(),
            r_prime: self.r_prime.clone(),
            s: self.s.clone(),
        }
    }
}

/// Builds a [`PolePlacement`]; see [`PolePlacement::builder`].
///
/// # Examples
///
/// ```
/// use selftune_control::PolePlacement;
///
/// let pp = PolePlacement::builder()
///     .closed_loop_poles(&[0.5, 0.5])?
///     .tolerance(1e-12)
///     .build()?;
/// // P = (1 − 0.5 q⁻¹)²
/// assert_eq!(pp.characteristic(), &[1.0, -1.0, 0.25]);
/// # Ok::<(), selftune_control::ControlConfigError>(())
/// ```
#[derive(Debug, Clone)]
pub struct PolePlacementBuilder {
    p: Vec<f64>,
    tolerance: f64,
}

impl PolePlacementBuilder {
    /// The desired closed-loop poles (real, in the `z` plane), `P = Π (1 − pᵢ q⁻¹)`.
    /// Poles beyond those given are placed at the origin (deadbeat observer).
    /// It replaces an earlier [`characteristic`](Self::characteristic): the last
    /// of the two calls wins.
    ///
    /// # Errors
    ///
    /// [`ControlConfigError::OutOfRange`] naming `closed_loop_poles` for a pole
    /// that is not strictly inside the unit circle (or not finite).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{ControlConfigError, PolePlacement};
    ///
    /// let pp = PolePlacement::builder().closed_loop_poles(&[0.5, -0.25])?.build()?;
    /// // P = (1 − 0.5 q⁻¹)(1 + 0.25 q⁻¹)
    /// assert_eq!(pp.characteristic(), &[1.0, -0.25, -0.125]);
    /// let err = PolePlacement::builder().closed_loop_poles(&[0.5, 1.0]).unwrap_err();
    /// assert_eq!(
    ///     err,
    ///     ControlConfigError::OutOfRange { field: "closed_loop_poles", range: "(−1, 1)", value: 1.0 }
    /// );
    /// # Ok::<(), ControlConfigError>(())
    /// ```
    pub fn closed_loop_poles(mut self, poles: &[f64]) -> Result<Self, ControlConfigError> {
        let mut p = vec![1.0];
        for &z in poles {
            if !z.is_finite() || z.abs() >= 1.0 {
                return Err(ControlConfigError::OutOfRange {
                    field: "closed_loop_poles",
                    range: "(−1, 1)",
                    value: z,
                });
            }
            let mut next = vec![0.0; p.len() + 1];
            crate::poly::mul(&p, &[1.0, -z], &mut next);
            p = next;
        }
        self.p = p;
        Ok(self)
    }

    /// The desired characteristic polynomial `P = 1 + p1 q⁻¹ + …` directly
    /// (complex pole pairs, an observer polynomial already multiplied in).
    /// It replaces the poles of an earlier [`closed_loop_poles`](Self::closed_loop_poles):
    /// the last of the two calls wins.
    ///
    /// # Errors
    ///
    /// [`ControlConfigError::Unsupported`], whose message names
    /// `characteristic`, if it is empty or does not start with 1;
    /// [`ControlConfigError::NonFinite`] naming `characteristic` for a NaN or
    /// infinite coefficient.
    ///
    /// # Examples
    ///
    /// The complex pair `0.5 ± 0.5i`, `P = 1 − q⁻¹ + 0.5 q⁻²`:
    ///
    /// ```
    /// use selftune_control::{ControlConfigError, PolePlacement};
    ///
    /// let pp = PolePlacement::builder().characteristic(&[1.0, -1.0, 0.5])?.build()?;
    /// assert_eq!(pp.characteristic(), &[1.0, -1.0, 0.5]);
    /// let not_monic = PolePlacement::builder().characteristic(&[2.0, -1.0]).unwrap_err();
    /// assert!(matches!(not_monic, ControlConfigError::Unsupported(_)));
    /// let nan = PolePlacement::builder().characteristic(&[1.0, f64::NAN]).unwrap_err();
    /// assert_eq!(nan, ControlConfigError::NonFinite { field: "characteristic" });
    /// # Ok::<(), ControlConfigError>(())
    /// ```
    pub fn characteristic(mut self, p: &[f64]) -> Result<Self, ControlConfigError> {
        if p.first() != Some(&1.0) {
            return Err(ControlConfigError::Unsupported(
                "`characteristic` must be monic: its first coefficient must be 1",
            ));
        }
        if p.iter().any(|v| !v.is_finite()) {
            return Err(ControlConfigError::NonFinite {
                field: "characteristic",
            });
        }
        self.p = p.to_vec();
        Ok(self)
    }

    /// The relative pivot tolerance below which the Sylvester system counts as
    /// singular (default `1e-9`). It is checked by [`build`](Self::build).
    ///
    /// # Examples
    ///
    /// `A = 1 − 0.5 q⁻¹` and `B = 1 − 0.4999 q⁻¹` nearly share a root: the
    /// default tolerance still solves the design, a coarse one refuses it.
    ///
    /// ```
    /// use selftune_control::{Design, DesignInput, DesignSetup, FallbackReason, PolePlacement};
    /// use selftune_core::{ArxOrders, ArxParameters, OperatingPoint};
    ///
    /// let orders = ArxOrders::new(1, 2, 1)?;
    /// let setup = DesignSetup { orders, incremental: false, operating_point: OperatingPoint::absolute(), initial_input: 0.0 };
    /// let theta = [-0.5, 1.0, -0.4999];
    /// let x = DesignInput { model: ArxParameters::new(orders, &theta)?, outputs: &[0.0; 2], inputs: &[0.0; 2], reference: 1.0, measured: &[] };
    /// let mut fine = PolePlacement::builder().build()?;
    /// fine.start(&setup)?;
    /// assert!(fine.compute(&x).input.is_some());
    /// let mut coarse = PolePlacement::builder().tolerance(1e-2).build()?;
    /// coarse.start(&setup)?;
    /// assert_eq!(coarse.compute(&x).fallback, Some(FallbackReason::SingularDesign));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }

    /// Validates and builds.
    ///
    /// # Errors
    ///
    /// [`ControlConfigError::NotPositive`] naming `tolerance`
    /// ([`ControlConfigError::NonFinite`] if it is not finite).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::{ControlConfigError, PolePlacement};
    ///
    /// assert!(PolePlacement::builder().tolerance(1e-6).build().is_ok());
    /// let err = PolePlacement::builder().tolerance(0.0).build().unwrap_err();
    /// assert_eq!(err, ControlConfigError::NotPositive { field: "tolerance", value: 0.0 });
    /// let err = PolePlacement::builder().tolerance(f64::NAN).build().unwrap_err();
    /// assert_eq!(err, ControlConfigError::NonFinite { field: "tolerance" });
    /// ```
    pub fn build(self) -> Result<PolePlacement, ControlConfigError> {
        positive("tolerance", self.tolerance)?;
        Ok(PolePlacement {
            p: self.p,
            tolerance: self.tolerance,
            orders: None,
            n: 0,
            sylvester: Mat::zeros(0, 0),
            rhs: Mat::zeros(0, 1),
            perm: Vec::new(),
            perm_inv: Vec::new(),
            scratch: MemBuffer::new(StackReq::EMPTY),
            scratch_req: StackReq::EMPTY,
            a_delta: Vec::new(),
            r_prime: Vec::new(),
            s: Vec::new(),
        })
    }
}

impl PolePlacement {
    /// A builder with all closed-loop poles at the origin (deadbeat) and tolerance `1e-9`.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::PolePlacement;
    ///
    /// let pp = PolePlacement::builder().build()?;
    /// assert_eq!(pp.characteristic(), &[1.0]); // P = 1: deadbeat
    /// assert!(pp.r_prime().is_empty() && pp.s().is_empty()); // no design before `start`
    /// # Ok::<(), selftune_control::ControlConfigError>(())
    /// ```
    pub fn builder() -> PolePlacementBuilder {
        PolePlacementBuilder {
            p: vec![1.0],
            tolerance: 1e-9,
        }
    }

    /// The desired characteristic polynomial `P`.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::PolePlacement;
    ///
    /// let pp = PolePlacement::builder().closed_loop_poles(&[0.75])?.build()?;
    /// assert_eq!(pp.characteristic(), &[1.0, -0.75]);
    /// # Ok::<(), selftune_control::ControlConfigError>(())
    /// ```
    pub fn characteristic(&self) -> &[f64] {
        &self.p
    }

    /// `R'` of the last design (`R = (1 − q⁻¹) R'`), `r'_0 = 1`.
    ///
    /// # Examples
    ///
    /// For `y_{t+1} = 0.5 y_t + 0.5 u_t` (`na = nb = nk = 1`) `R'` has degree
    /// `nk + nb − 2 = 0`:
    ///
    /// ```
    /// use selftune_control::{Design, DesignInput, DesignSetup, PolePlacement};
    /// use selftune_core::{ArxOrders, ArxParameters, OperatingPoint};
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut pp = PolePlacement::builder().closed_loop_poles(&[0.5])?.build()?;
    /// pp.start(&DesignSetup { orders, incremental: false, operating_point: OperatingPoint::absolute(), initial_input: 0.0 })?;
    /// let theta = [-0.5, 0.5];
    /// # let x = DesignInput { model: ArxParameters::new(orders, &theta)?, outputs: &[0.0; 2], inputs: &[0.0], reference: 1.0, measured: &[] };
    /// # assert!(pp.compute(&x).input.is_some());
    /// // … after one `compute` with this model:
    /// assert_eq!(pp.r_prime().len(), 1);
    /// approx::assert_abs_diff_eq!(pp.r_prime()[0], 1.0, epsilon = 1e-12);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn r_prime(&self) -> &[f64] {
        &self.r_prime
    }

    /// `S` of the last design.
    ///
    /// # Examples
    ///
    /// For `y_{t+1} = 0.5 y_t + 0.5 u_t` and `P = 1 − 0.5 q⁻¹` the identity
    /// `(1 − 0.5 q⁻¹)(1 − q⁻¹)·1 + q⁻¹·0.5·(s₀ + s₁ q⁻¹) = P` gives `S = 2 − q⁻¹`,
    /// and the first input from rest towards `w = 1` is `S(1)·w / r'₀ = 1`:
    ///
    /// ```
    /// use selftune_control::{Design, DesignInput, DesignSetup, PolePlacement};
    /// use selftune_core::{ArxOrders, ArxParameters, OperatingPoint};
    ///
    /// let orders = ArxOrders::new(1, 1, 1)?;
    /// let mut pp = PolePlacement::builder().closed_loop_poles(&[0.5])?.build()?;
    /// pp.start(&DesignSetup { orders, incremental: false, operating_point: OperatingPoint::absolute(), initial_input: 0.0 })?;
    /// let theta = [-0.5, 0.5];
    /// let x = DesignInput { model: ArxParameters::new(orders, &theta)?, outputs: &[0.0; 2], inputs: &[0.0], reference: 1.0, measured: &[] };
    /// let u = pp.compute(&x).input.unwrap();
    /// approx::assert_abs_diff_eq!(pp.s(), &[2.0, -1.0][..], epsilon = 1e-12);
    /// approx::assert_abs_diff_eq!(u, 1.0, epsilon = 1e-12);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn s(&self) -> &[f64] {
        &self.s
    }

    /// Solves the Diophantine equation for `Â`, `B̂` and delay `d` into
    /// `r_prime`/`s`. Returns false if the system is (nearly) singular.
    fn solve(&mut self, a: &[f64], b: &[f64], d: usize) -> bool {
        let (na, nb, n) = (a.len(), b.len(), self.n);
        let nr = d + nb - 1; // coefficients of R'
                             // A Δ = (1 + a1 q⁻¹ + …)(1 − q⁻¹)
        let mut prev = 1.0;
        self.a_delta[0] = 1.0;
        for (i, &ai) in a.iter().enumerate() {
            self.a_delta[i + 1] = ai - prev;
            prev = ai;
        }
        self.a_delta[na + 1] = -prev;
        let m = &mut self.sylvester;
        m.fill(0.0);
        for j in 0..nr {
            for (i, &c) in self.a_delta.iter().enumerate() {
                m[(i + j, j)] = c;
            }
        }
        for k in 0..=na {
            for (i, &c) in b.iter().enumerate() {
                m[(d + i + k, nr + k)] = c;
            }
        }
        let mut max_entry: f64 = 0.0;
        for j in 0..n {
            for &v in m.col_as_slice(j) {
                max_entry = max_entry.max(v.abs());
            }
        }
        if !(max_entry.is_finite() && max_entry > 0.0) {
            return false;
        }
        for i in 0..n {
            self.rhs[(i, 0)] = self.p.get(i).copied().unwrap_or(0.0);
        }
        let stack = MemStack::new(&mut self.scratch);
        let (_, perm) = factor::lu_in_place(
            m.as_mut(),
            &mut self.perm,
            &mut self.perm_inv,
            Par::Seq,
            stack,
            Default::default(),
        );
        let mut min_pivot = f64::INFINITY;
        for i in 0..n {
            min_pivot = min_pivot.min(m[(i, i)].abs());
        }
        if min_pivot.is_nan() || min_pivot <= self.tolerance * max_entry {
            return false;
        }
        let stack = MemStack::new(&mut self.scratch);
        solve::solve_in_place(
            m.as_ref(),
            m.as_ref(),
            perm,
            self.rhs.as_mut(),
            Par::Seq,
            stack,
        );
        for j in 0..nr {
            self.r_prime[j] = self.rhs[(j, 0)];
        }
        for k in 0..=na {
            self.s[k] = self.rhs[(nr + k, 0)];
        }
        self.r_prime.iter().chain(&self.s).all(|v| v.is_finite())
    }
}

impl Design<f64> for PolePlacement {
    /// # Errors
    ///
    /// [`ControlConfigError::Unsupported`] for an incremental model (the design
    /// has its own integral action) or a `P` of degree above `na + nk + nb − 1`.
    fn start(&mut self, setup: &DesignSetup<f64>) -> Result<(), ControlConfigError> {
        if setup.incremental {
            return Err(ControlConfigError::Unsupported(
                "pole placement has its own integral action: use a non-incremental model",
            ));
        }
        let o = setup.orders;
        let n = o.na() + o.nk() + o.nb();
        if self.p.len() > n {
            return Err(ControlConfigError::Unsupported(
                "the characteristic polynomial has more poles than na + nk + nb − 1",
            ));
        }
        self.orders = Some(o);
        self.n = n;
        self.sylvester = Mat::zeros(n, n);
        self.rhs = Mat::zeros(n, 1);
        self.perm = vec![0; n];
        self.perm_inv = vec![0; n];
        self.scratch_req =
            factor::lu_in_place_scratch::<usize, f64>(n, n, Par::Seq, Default::default())
                .or(solve::solve_in_place_scratch::<usize, f64>(n, 1, Par::Seq));
        self.scratch = MemBuffer::new(self.scratch_req);
        self.a_delta = vec![0.0; o.na() + 2];
        self.r_prime = vec![0.0; o.nk() + o.nb() - 1];
        self.s = vec![0.0; o.na() + 1];
        Ok(())
    }

    fn compute(&mut self, x: &DesignInput<'_, f64>) -> Action<f64> {
        let o = x.model.orders();
        if self.orders != Some(o)
            || x.outputs.len() < self.s.len()
            || x.inputs.len() < self.r_prime.len()
        {
            return Action::fallback(FallbackReason::NotStarted, None);
        }
        if !self.solve(x.model.a(), x.model.b(), o.nk()) {
            return Action::fallback(FallbackReason::SingularDesign, None);
        }
        let (y, v) = (x.outputs, x.inputs);
        let t0: f64 = self.s.iter().sum();
        // Δu_t = (t0 w − Σ s_i y_{t−i} − Σ_{j≥1} r'_j Δu_{t−j}) / r'_0
        let mut acc = t0 * x.reference;
        for (si, yi) in self.s.iter().zip(y) {
            acc -= si * yi;
        }
        for j in 1..self.r_prime.len() {
            let du = v[j - 1] - v[j];
            acc -= self.r_prime[j] * du;
        }
        let Some(ff) = self.feedforward(x) else {
            return Action::fallback(FallbackReason::NotStarted, None);
        };
        let du = (acc + ff) / self.r_prime[0];
        let u = v[0] + du;
        if !u.is_finite() {
            return Action::fallback(FallbackReason::NonFinite, None);
        }
        Action::input(u, None)
    }
}

impl PolePlacement {
    /// The feedforward term of a model with measured inputs, `R′ Δu_ff`
    /// with `Δu_ff = −Σ_i (D̂_i(1)/B̂(1)) Δv_i`: the input that cancels each
    /// measured input's steady-state effect, added to the RST law
    /// (`R u = T w − S y + R u_ff`). The closed loop's response to `v` is
    /// then `R (q^{−k} D̂ − q^{−d} B̂ g) / P`, with a second zero at 1 beside
    /// `R`'s integrator; `B̂` is not inverted. Zero for one input or for
    /// `|B̂(1)|` below 1e-9; `None` when a history is too short.
    fn feedforward(&self, x: &DesignInput<'_, f64>) -> Option<f64> {
        let o = x.model.orders();
        let b1: f64 = x.model.b().iter().sum();
        if o.is_siso() || b1.abs() < 1e-9 {
            return Some(0.0);
        }
        let mut ff = 0.0;
        for i in 1..o.n_inputs() {
            let h = x.measured_history(i)?;
            if h.is_empty() {
                continue;
            }
            let g = x.model.b_of(i).iter().sum::<f64>() / b1;
            for (j, r) in self.r_prime.iter().enumerate() {
                let dv = h.get(j)? - h.get(j + 1)?;
                ff -= g * r * dv;
            }
        }
        Some(ff)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use selftune_core::{ArxParameters, OperatingPoint};

    fn setup(o: ArxOrders) -> DesignSetup<f64> {
        DesignSetup {
            orders: o,
            incremental: false,
            operating_point: OperatingPoint::absolute(),
            initial_input: 0.0,
        }
    }

    #[test]
    fn diophantine_identity_holds() {
        let o = ArxOrders::new(2, 3, 2).unwrap();
        let mut pp = PolePlacement::builder()
            .closed_loop_poles(&[0.3, 0.6, -0.2])
            .unwrap()
            .build()
            .unwrap();
        pp.start(&setup(o)).unwrap();
        let (a, b) = ([-1.1, 0.3], [0.5, -0.9, 0.2]);
        assert!(pp.solve(&a, &b, 2));
        let n = 2 + 2 + 3;
        let mut lhs = vec![0.0; n + 1];
        let a_delta = [1.0, a[0] - 1.0, a[1] - a[0], -a[1]];
        for (j, r) in pp.r_prime().iter().enumerate() {
            for (i, c) in a_delta.iter().enumerate() {
                lhs[i + j] += c * r;
            }
        }
        for (k, s) in pp.s().iter().enumerate() {
            for (i, c) in b.iter().enumerate() {
                lhs[2 + i + k] += c * s;
            }
        }
        for (i, l) in lhs.iter().enumerate() {
            let p = pp.characteristic().get(i).copied().unwrap_or(0.0);
            approx::assert_abs_diff_eq!(*l, p, epsilon = 1e-12);
        }
    }

    #[test]
    fn common_factor_is_singular() {
        let o = ArxOrders::new(1, 2, 1).unwrap();
        let mut pp = PolePlacement::builder().build().unwrap();
        pp.start(&setup(o)).unwrap();
        // A = 1 − 0.5 q⁻¹, B = 1 − 0.5 q⁻¹: common factor
        let theta = [-0.5, 1.0, -0.5];
        let x = DesignInput {
            model: ArxParameters::new(o, &theta).unwrap(),
            outputs: &[0.0; 2],
            inputs: &[0.0; 2],
            reference: 1.0,
            measured: &[],
        };
        assert_eq!(
            pp.compute(&x).fallback,
            Some(FallbackReason::SingularDesign)
        );
        assert!(PolePlacement::builder().closed_loop_poles(&[1.0]).is_err());
        assert!(PolePlacement::builder().characteristic(&[2.0]).is_err());
    }
}
