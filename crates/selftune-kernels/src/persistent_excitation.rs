//! How well data excite a model: one measure for the whole project.
//!
//! The information matrix of the regressors `φ_t ∈ ℝⁿ` over a window is
//! `R_t = λ_w R_{t−1} + φ_t φ_tᵀ` (an exponential window of about
//! `N = 1/(1 − λ_w)` samples, [`Window::Samples`]; `λ_w = 1`, the whole
//! record, [`Window::Unbounded`]). The measure is the inverse Frobenius
//! condition number of its unit-diagonal scaling:
//!
//! ```text
//! S = D^{−1/2} R D^{−1/2},  D = diag(R),      m(R) = 1 / (‖S‖_F ‖S⁻¹‖_F)
//! ```
//!
//! The scaling makes `m` independent of the signals' units (a regressor of
//! volts beside a constant 1 is not "poor" for that). Since
//! `λ_max ≤ ‖S‖_F ≤ √n λ_max` and `1/λ_min ≤ ‖S⁻¹‖_F ≤ √n/λ_min`,
//!
//! ```text
//! m ≤ 1/κ₂(S) = λ_min(S)/λ_max(S) ≤ n·m
//! ```
//!
//! so `m` is `1/κ₂` within a factor `n`, without an eigen-decomposition: a
//! Cholesky factor `S = LLᵀ`, `L⁻¹`, and `‖S⁻¹‖_F = ‖L⁻ᵀL⁻¹‖_F`, about `n³/2`
//! multiply–adds. `m = 1` for `n = 1`; `m = 1/n` for orthogonal regressors;
//! `m = 0` when `S` is not positive definite (a direction without
//! excitation: a regressor always zero, or a constant input making two
//! lagged inputs equal), when `R` is not finite, or when `‖S⁻¹‖_F` overflows.
//!
//! Poor excitation is `m <` [`DEFAULT_THRESHOLD`] `= 10⁻⁴` by default:
//! `κ₂(S) > 10⁴` is always poor, `κ₂(S) < 10⁴/n` never. At `κ₂(S) = 10⁴` the
//! least-excited (scaled) direction carries `10⁻⁴` of the information of the
//! best one, so the variance of its estimate is `10⁴` times larger (and an
//! online window of `N` samples needs about `N·ln 10` samples of a constant
//! input to lose a decade of `m`: a threshold much lower would flag a
//! constant stretch only after many windows). The monitor's default window
//! is [`DEFAULT_WINDOW`] `= 200` samples.
//!
//! [`ExcitationWindow`] keeps `R` (its lower triangle) and the measure's
//! scratch in storage the caller provides (`3n²` values,
//! [`ExcitationWindow::storage_len`]); [`add`](ExcitationWindow::add) and
//! [`measure`](ExcitationWindow::measure) do not allocate.
//!
//! ## Reference
//!
//! L. Ljung, *System Identification: Theory for the User*, 2nd ed., §13.2
//! (persistence of excitation); G. H. Golub and C. F. Van Loan, *Matrix
//! Computations*, 4th ed., §2.3.2 (the norm inequalities) and §4.2 (Cholesky).

use num_traits::Float;

use selftune_core::ConfigError;

/// The measure below which data excite a model poorly: `10⁻⁴` (see the
/// [module](self)).
pub const DEFAULT_THRESHOLD: f64 = 1.0e-4;

/// The default window of an online monitor: 200 samples.
pub const DEFAULT_WINDOW: usize = 200;

/// The window of an [`ExcitationWindow`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Window {
    /// Exponential forgetting `λ_w = 1 − 1/N` (`N ≥ 1` samples).
    Samples(usize),
    /// Every sample with weight 1 (a batch record).
    Unbounded,
}

/// The measure `m(R)` of the [module](self) of the symmetric `n × n` matrix
/// whose lower triangle is in `info` (row-major; the upper part is not
/// read). `scratch` holds `2n²` values.
///
/// # Panics
///
/// If `info` has fewer than `n²` or `scratch` fewer than `2n²` elements.
///
/// # Examples
///
/// ```
/// use selftune_kernels::persistent_excitation::excitation_measure;
///
/// let mut scratch = [0.0; 8];
/// // Orthogonal regressors, whatever their scale: 1/n.
/// assert_eq!(excitation_measure(&[1.0, 0.0, 0.0, 100.0], 2, &mut scratch), 0.5);
/// // Correlation 0.5: eigenvalues 1.5 and 0.5, 1/κ₂ = 1/3; m within a factor 2 below.
/// let m = excitation_measure(&[4.0, 0.0, 1.0, 1.0], 2, &mut scratch);
/// assert!(m <= 1.0 / 3.0 && 2.0 * m >= 1.0 / 3.0);
/// // Rank one: no excitation along the difference.
/// assert_eq!(excitation_measure(&[1.0, 0.0, 1.0, 1.0], 2, &mut scratch), 0.0);
/// ```
#[track_caller]
pub fn excitation_measure<T: Float>(info: &[T], n: usize, scratch: &mut [T]) -> T {
    assert!(
        info.len() >= n * n && scratch.len() >= 2 * n * n,
        "an n × n matrix and 2n² of scratch"
    );
    if n == 0 {
        return T::zero();
    }
    let (l, inv) = scratch.split_at_mut(n * n);
    // S = D^{-1/2} R D^{-1/2}, lower triangle, into `inv` (its rows are free until L⁻¹).
    for i in 0..n {
        let d = info[i * n + i];
        if !(d > T::zero() && d.is_finite()) {
            return T::zero();
        }
        inv[i] = d.sqrt().recip();
    }
    if n == 1 {
        return T::one();
    }
    let mut norm_s = T::zero();
    for i in 0..n {
        for j in 0..=i {
            let s = info[i * n + j] * inv[i] * inv[j];
            l[i * n + j] = s;
            norm_s = norm_s + if i == j { s * s } else { (s + s) * s };
        }
    }
    if !norm_s.is_finite() {
        return T::zero();
    }
    // Cholesky S = L Lᵀ in place (lower triangle of `l`).
    for j in 0..n {
        let mut d = l[j * n + j];
        for k in 0..j {
            d = d - l[j * n + k] * l[j * n + k];
        }
        if d.is_nan() || d <= T::zero() {
            return T::zero();
        }
        let djj = d.sqrt();
        l[j * n + j] = djj;
        for i in (j + 1)..n {
            let mut s = l[i * n + j];
            for k in 0..j {
                s = s - l[i * n + k] * l[j * n + k];
            }
            l[i * n + j] = s / djj;
        }
    }
    // M = L⁻¹ (lower triangular), column by column.
    for j in 0..n {
        inv[j * n + j] = l[j * n + j].recip();
        for i in (j + 1)..n {
            let mut s = T::zero();
            for k in j..i {
                s = s + l[i * n + k] * inv[k * n + j];
            }
            inv[i * n + j] = -s / l[i * n + i];
        }
    }
    // ‖S⁻¹‖_F² = Σ_ij (MᵀM)_ij², (MᵀM)_ij = Σ_{k ≥ max(i, j)} M_ki M_kj.
    let mut norm_inv = T::zero();
    for i in 0..n {
        for j in 0..=i {
            let mut s = T::zero();
            for k in i..n {
                s = s + inv[k * n + i] * inv[k * n + j];
            }
            norm_inv = norm_inv + if i == j { s * s } else { (s + s) * s };
        }
    }
    let m = (norm_s * norm_inv).sqrt().recip();
    if m.is_finite() && m > T::zero() {
        m.min(T::one())
    } else {
        T::zero()
    }
}

/// A windowed information matrix of `n` regressors and its
/// [`excitation_measure`], in caller-provided storage `S` (a `Vec`, an
/// array, a mutable slice: [`storage_len`](Self::storage_len) values).
///
/// # Examples
///
/// ```
/// use selftune_kernels::persistent_excitation::{ExcitationWindow, Window, DEFAULT_THRESHOLD};
///
/// let mut w = ExcitationWindow::new(2, Window::Samples(100), [0.0; 12])?;
/// for _ in 0..200 {
///     w.add(&[1.0, 1.0]); // the same direction every sample
/// }
/// assert!(w.measure() < DEFAULT_THRESHOLD);
/// for t in 0..200 {
///     w.add(&[1.0, if t % 3 == 0 { 1.0 } else { -1.0 }]);
/// }
/// assert!(w.measure() > 0.1);
/// # Ok::<(), selftune_core::ConfigError>(())
/// ```
#[derive(Debug, Clone)]
pub struct ExcitationWindow<T, S> {
    n: usize,
    forgetting: T,
    storage: S,
}

impl<T: Float, S: AsRef<[T]> + AsMut<[T]>> ExcitationWindow<T, S> {
    /// The values of storage `n` regressors need: `3n²` (`R` and the
    /// measure's scratch).
    pub const fn storage_len(n: usize) -> usize {
        3 * n * n
    }

    /// The empty window (`R = 0`) of `n` regressors; the storage is zeroed.
    ///
    /// # Errors
    ///
    /// [`ConfigError::ZeroOrder`] for `n = 0` or `Window::Samples(0)`;
    /// [`ConfigError::LengthMismatch`] if `storage` holds fewer than
    /// [`storage_len`](Self::storage_len)`(n)` values.
    pub fn new(n: usize, window: Window, mut storage: S) -> Result<Self, ConfigError> {
        if n == 0 {
            return Err(ConfigError::ZeroOrder { field: "n" });
        }
        let forgetting = match window {
            Window::Samples(0) => return Err(ConfigError::ZeroOrder { field: "window" }),
            Window::Samples(samples) => {
                T::one() - T::from(samples).map_or_else(T::zero, |s: T| s.recip())
            }
            Window::Unbounded => T::one(),
        };
        let found = storage.as_ref().len();
        if found < Self::storage_len(n) {
            return Err(ConfigError::LengthMismatch {
                field: "storage",
                expected: Self::storage_len(n),
                found,
            });
        }
        storage.as_mut().iter_mut().for_each(|v| *v = T::zero());
        Ok(Self {
            n,
            forgetting,
            storage,
        })
    }

    /// The number of regressors.
    pub fn n(&self) -> usize {
        self.n
    }

    /// `λ_w` (1 for [`Window::Unbounded`]).
    pub fn forgetting(&self) -> T {
        self.forgetting
    }

    /// `R ← λ_w R + φφᵀ` (the lower triangle: `n(n+1)/2` multiply–adds); a
    /// `φ` with a NaN or an infinity is skipped. Returns whether `φ` was added.
    ///
    /// # Panics
    ///
    /// If `phi.len()` is not `n`.
    #[track_caller]
    pub fn add(&mut self, phi: &[T]) -> bool {
        let n = self.n;
        assert_eq!(phi.len(), n, "the regressor's length");
        if !phi.iter().all(|p| p.is_finite()) {
            return false;
        }
        let r = &mut self.storage.as_mut()[..n * n];
        let lw = self.forgetting;
        for (i, &pi) in phi.iter().enumerate() {
            let row = &mut r[i * n..i * n + i + 1];
            for (rij, &pj) in row.iter_mut().zip(phi) {
                *rij = lw * *rij + pi * pj;
            }
        }
        true
    }

    /// The [`excitation_measure`] of `R` now.
    pub fn measure(&mut self) -> T {
        let n = self.n;
        let (r, scratch) = self.storage.as_mut().split_at_mut(n * n);
        excitation_measure(r, n, scratch)
    }

    /// `R`, row-major `n × n`: its lower triangle (the upper part is 0).
    pub fn matrix(&self) -> &[T] {
        &self.storage.as_ref()[..self.n * self.n]
    }

    /// Forgets the data (`R = 0`).
    pub fn reset(&mut self) {
        let n = self.n;
        self.storage.as_mut()[..n * n]
            .iter_mut()
            .for_each(|v| *v = T::zero());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 2×2 in closed form: eigenvalues `1 ± c` of the correlation matrix
    /// `[[1, c], [c, 1]]`, `1/κ₂ = (1 − |c|)/(1 + |c|)`; `‖S‖_F² = 2 + 2c²`,
    /// `‖S⁻¹‖_F² = (2 + 2c²)/(1 − c²)²`, so `m = (1 − c²)/(2 + 2c²)`.
    #[test]
    fn two_by_two_in_closed_form() {
        let mut scratch = [0.0f64; 8];
        for &(a, b, c) in &[
            (2.0f64, 0.5, 1.0),
            (1.0, 0.0, 1.0),
            (5.0, 2.0, 1.0),
            (1.0, 0.999, 1.0),
            (1e6, -3.0, 1e-5),
        ] {
            let m = excitation_measure(&[a, 0.0, b, c], 2, &mut scratch);
            let r = b / (a * c).sqrt();
            let want = (1.0 - r * r) / (2.0 + 2.0 * r * r);
            assert!((m - want).abs() < 1e-12 * want.max(1e-3), "{m} vs {want}");
            let inv_cond = (1.0 - r.abs()) / (1.0 + r.abs());
            assert!(m <= inv_cond + 1e-15 && 2.0 * m >= inv_cond - 1e-15);
        }
        assert_eq!(excitation_measure(&[0.0; 4], 2, &mut scratch), 0.0);
        assert_eq!(
            excitation_measure(&[f64::NAN, 0.0, 0.0, 1.0], 2, &mut scratch),
            0.0
        );
        assert_eq!(excitation_measure(&[3.0], 1, &mut scratch), 1.0);
        assert_eq!(excitation_measure::<f64>(&[], 0, &mut scratch), 0.0);
    }

    #[test]
    fn the_window_validates_and_forgets() {
        let e = ExcitationWindow::<f64, _>::new(0, Window::Unbounded, [0.0; 3]);
        assert_eq!(e.unwrap_err(), ConfigError::ZeroOrder { field: "n" });
        let e = ExcitationWindow::<f64, _>::new(2, Window::Samples(0), [0.0; 12]);
        assert_eq!(e.unwrap_err(), ConfigError::ZeroOrder { field: "window" });
        let e = ExcitationWindow::<f64, _>::new(2, Window::Unbounded, [0.0; 11]);
        assert!(matches!(
            e,
            Err(ConfigError::LengthMismatch { expected: 12, .. })
        ));
        let mut w = ExcitationWindow::new(2, Window::Samples(4), [1.0f32; 12]).unwrap();
        assert_eq!(w.forgetting(), 0.75);
        assert!(w.add(&[1.0, 2.0]));
        assert!(w.add(&[1.0, 2.0]));
        assert!(!w.add(&[f32::NAN, 2.0]));
        assert_eq!(w.matrix(), &[1.75, 0.0, 3.5, 7.0]);
        w.reset();
        assert_eq!(w.matrix(), &[0.0; 4]);
        assert_eq!(w.measure(), 0.0);
    }
}
