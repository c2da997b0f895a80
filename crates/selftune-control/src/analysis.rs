//! Analysis of an estimated ARX model: poles, zeros, the minimum-phase check
//! and the critical control penalty `ρ_crit`.
//!
//! Roots are the eigenvalues of companion matrices, computed with faer. The
//! poles are the roots of `z^na A(z⁻¹)`, the zeros those of `z^{nb−1} B(z⁻¹)`
//! (a leading `b0 = 0` lowers the degree: a zero moves to infinity, i.e. an
//! extra sample of delay).
//!
//! With a fixed `u*` the GMV law (14) closes the loop with the characteristic
//! polynomial `B + ρA` (see [`Gmv`](crate::Gmv)). Its roots in `z` are those of
//! `z^n (B + ρA)(z⁻¹)`, `n = max(na, nb − 1)`, and
//!
//! ```text
//! ρ_crit = inf { ρ ≥ 0 : for every ρ′ ≥ ρ all roots of z^n (B + ρ′A)(z⁻¹) lie strictly inside |z| = 1 }.
//! ```
//!
//! As `ρ → ∞` the roots tend to the poles of `A` (and the origin), so
//! `ρ_crit = +∞` when `A` has a root on or outside the unit circle — an
//! unstable model, or the root at 1 of an incremental model `(1 − q⁻¹) A`.
//! Otherwise [`rho_crit`] scans a logarithmic grid, finds the largest grid
//! point where the loop is unstable and bisects between it and the next
//! (stable) grid point to a stated relative tolerance. An instability window
//! narrower than one grid step above that point would be missed; the default
//! grid has 40 points per decade. Zeros on the unit circle are common (a
//! one-cycle moving-RMS sensor puts them at −1 and ±j for 4 samples per
//! window): then plain minimum variance (`ρ = 0`) is not stable and `ρ_crit`
//! says how much penalty the law needs.

use alloc::vec;
use alloc::vec::Vec;
use faer::Mat;
#[cfg(not(feature = "std"))]
use num_traits::Float;
use selftune_core::ArxParameters;

/// A root in the complex plane.
///
/// # Examples
///
/// ```
/// use selftune_control::analysis::roots;
///
/// let r = roots(&[1.0, 0.0, 4.0])?; // z² + 4: z = ±2j
/// assert_eq!(r.len(), 2);
/// assert!(r.iter().all(|z| z.re.abs() < 1e-12 && (z.im.abs() - 2.0).abs() < 1e-12));
/// assert!((r[0].im + r[1].im).abs() < 1e-12); // a conjugate pair
/// # Ok::<(), selftune_control::analysis::AnalysisError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Root {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Root {
    /// `|z|`.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::analysis::Root;
    ///
    /// assert_eq!(Root { re: 3.0, im: -4.0 }.modulus(), 5.0);
    /// assert_eq!(Root::default().modulus(), 0.0);
    /// ```
    pub fn modulus(&self) -> f64 {
        self.re.hypot(self.im)
    }
}

/// Why an analysis failed.
///
/// # Examples
///
/// ```
/// use selftune_control::analysis::{rho_crit, roots, AnalysisError, RhoCritOptions};
/// use selftune_core::{ArxOrders, ArxParameters};
///
/// assert_eq!(roots(&[1.0, f64::NAN]), Err(AnalysisError::NonFinite));
/// let model = ArxParameters::new(ArxOrders::new(1, 1, 1)?, &[-0.5, 1.0])?;
/// let coarse = RhoCritOptions { points_per_decade: 1, ..RhoCritOptions::default() };
/// let err = rho_crit(&model, &coarse).unwrap_err();
/// assert_eq!(err, AnalysisError::InvalidOption("points_per_decade"));
/// assert_eq!(err.to_string(), "invalid analysis option `points_per_decade`");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum AnalysisError {
    /// A coefficient is NaN or infinite.
    #[error("a polynomial coefficient is not finite")]
    NonFinite,
    /// The eigenvalue iteration did not converge.
    #[error("the eigenvalue computation did not converge")]
    NoConvergence,
    /// An option is out of range (a tolerance ≤ 0, a grid with too few points).
    #[error("invalid analysis option `{0}`")]
    InvalidOption(&'static str),
}

/// The roots of `c0 zᵐ + c1 z^{m−1} + … + c_m` (highest power first).
///
/// Leading zero coefficients are dropped (roots at infinity are not returned);
/// an all-zero or constant polynomial has no roots. The roots are the
/// eigenvalues of the companion matrix in the order faer returns them (no
/// particular order; sort them if the order matters).
///
/// # Errors
///
/// [`AnalysisError::NonFinite`] for a NaN/infinite coefficient,
/// [`AnalysisError::NoConvergence`] if faer's eigenvalue solver fails.
///
/// # Examples
///
/// ```
/// use selftune_control::analysis::roots;
///
/// let r = roots(&[1.0, -3.0, 2.0])?; // (z − 1)(z − 2)
/// let mut re: Vec<f64> = r.iter().map(|z| z.re).collect();
/// re.sort_by(f64::total_cmp);
/// assert!((re[0] - 1.0).abs() < 1e-12 && (re[1] - 2.0).abs() < 1e-12);
/// # Ok::<(), selftune_control::analysis::AnalysisError>(())
/// ```
pub fn roots(coefficients: &[f64]) -> Result<Vec<Root>, AnalysisError> {
    if coefficients.iter().any(|c| !c.is_finite()) {
        return Err(AnalysisError::NonFinite);
    }
    let first = match coefficients.iter().position(|&c| c != 0.0) {
        Some(i) => i,
        None => return Ok(Vec::new()),
    };
    let c = &coefficients[first..];
    let m = c.len() - 1;
    if m == 0 {
        return Ok(Vec::new());
    }
    if m == 1 {
        return Ok(vec![Root {
            re: -c[1] / c[0],
            im: 0.0,
        }]);
    }
    // Companion matrix: first row −c_k/c0, ones on the sub-diagonal.
    let companion = Mat::<f64>::from_fn(m, m, |i, j| {
        if i == 0 {
            -c[j + 1] / c[0]
        } else if i == j + 1 {
            1.0
        } else {
            0.0
        }
    });
    let ev = companion
        .eigenvalues()
        .map_err(|_| AnalysisError::NoConvergence)?;
    Ok(ev.iter().map(|z| Root { re: z.re, im: z.im }).collect())
}

/// The largest root modulus of `c0 zᵐ + … + c_m`; `+∞` when the leading
/// coefficient vanishes but a lower one does not (a root at infinity).
fn spectral_radius_of(c: &[f64]) -> Result<f64, AnalysisError> {
    let scale = c.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
    if scale == 0.0 {
        return Ok(0.0);
    }
    if c[0].abs() <= 1e-14 * scale && c.len() > 1 {
        return Ok(f64::INFINITY);
    }
    Ok(roots(c)?.iter().fold(0.0_f64, |s, z| s.max(z.modulus())))
}

/// Roots as `selftune identify` prints them: a real root with 5 decimals, a
/// complex one as `re±imj (|z| = modulus)`, comma-separated; `"none"` for
/// no root.
///
/// # Examples
///
/// ```
/// use selftune_control::analysis::{format_roots, Root};
///
/// assert_eq!(format_roots(&[]), "none");
/// let r = [Root { re: 0.5, im: 0.0 }, Root { re: 0.0, im: -0.5 }];
/// assert_eq!(format_roots(&r), "0.50000, 0.00000-0.50000j (|z| = 0.50000)");
/// ```
pub fn format_roots(roots: &[Root]) -> alloc::string::String {
    use alloc::string::ToString;
    if roots.is_empty() {
        return "none".to_string();
    }
    let shown: Vec<alloc::string::String> = roots
        .iter()
        .map(|r| {
            if r.im.abs() < 1e-12 {
                alloc::format!("{:.5}", r.re)
            } else {
                alloc::format!("{:.5}{:+.5}j (|z| = {:.5})", r.re, r.im, r.modulus())
            }
        })
        .collect();
    shown.join(", ")
}

/// The poles of the model: the roots of `z^na A(z⁻¹)`.
///
/// # Errors
///
/// As [`roots`].
///
/// # Examples
///
/// ```
/// use selftune_control::analysis::poles;
/// use selftune_core::{ArxOrders, ArxParameters};
///
/// let o = ArxOrders::new(2, 1, 1)?;
/// let theta = [-1.2, 0.32, 1.0]; // A = (1 − 0.4 q⁻¹)(1 − 0.8 q⁻¹)
/// let mut p: Vec<f64> = poles(&ArxParameters::new(o, &theta)?)?.iter().map(|z| z.re).collect();
/// p.sort_by(f64::total_cmp);
/// assert!((p[0] - 0.4).abs() < 1e-12 && (p[1] - 0.8).abs() < 1e-12);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn poles(model: &ArxParameters<'_, f64>) -> Result<Vec<Root>, AnalysisError> {
    let mut c = vec![1.0];
    c.extend_from_slice(model.a());
    roots(&c)
}

/// The zeros of the model: the roots of `z^{nb−1} B(z⁻¹)`.
///
/// # Errors
///
/// As [`roots`].
///
/// # Examples
///
/// ```
/// use selftune_control::analysis::zeros;
/// use selftune_core::{ArxOrders, ArxParameters};
///
/// let o = ArxOrders::new(1, 2, 1)?;
/// let theta = [-0.5, 1.0, 1.0]; // B = 1 + q⁻¹: a zero at −1
/// let z = zeros(&ArxParameters::new(o, &theta)?)?;
/// assert!((z[0].re + 1.0).abs() < 1e-12);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn zeros(model: &ArxParameters<'_, f64>) -> Result<Vec<Root>, AnalysisError> {
    roots(model.b())
}

/// Whether every zero lies strictly inside the unit circle, with a margin:
/// `|z| < 1 − margin` (`margin ≥ 0`; use a small margin such as `1e-9` to
/// count zeros numerically on the circle as non-minimum-phase).
///
/// A `b0 = 0` model (a zero at infinity in this parametrization) is reported
/// as not minimum-phase, since the law (14) would divide by `b0`.
///
/// # Errors
///
/// As [`roots`].
///
/// # Examples
///
/// ```
/// use selftune_control::analysis::is_minimum_phase;
/// use selftune_core::{ArxOrders, ArxParameters};
///
/// let o = ArxOrders::new(1, 2, 1)?;
/// assert!(is_minimum_phase(&ArxParameters::new(o, &[-0.5, 1.0, 0.5])?, 0.0)?);
/// assert!(!is_minimum_phase(&ArxParameters::new(o, &[-0.5, 1.0, 1.0])?, 1e-9)?); // zero at −1
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn is_minimum_phase(
    model: &ArxParameters<'_, f64>,
    margin: f64,
) -> Result<bool, AnalysisError> {
    let b = model.b();
    if b[0] == 0.0 {
        return Ok(false);
    }
    Ok(zeros(model)?.iter().all(|z| z.modulus() < 1.0 - margin))
}

/// The largest closed-loop root modulus of `z^n (B + ρA)(z⁻¹)`, `n = max(na, nb − 1)`.
///
/// # Errors
///
/// As [`roots`].
///
/// # Examples
///
/// ```
/// use selftune_control::analysis::closed_loop_radius;
/// // B = 1 + q⁻¹ (zero at −1), A = 1 − 0.5 q⁻¹: ρ = 0 puts a root on the circle.
/// let r0 = closed_loop_radius(&[-0.5], &[1.0, 1.0], 0.0)?;
/// assert!((r0 - 1.0).abs() < 1e-12);
/// assert!(closed_loop_radius(&[-0.5], &[1.0, 1.0], 0.5)? < 1.0);
/// # Ok::<(), selftune_control::analysis::AnalysisError>(())
/// ```
pub fn closed_loop_radius(a: &[f64], b: &[f64], rho: f64) -> Result<f64, AnalysisError> {
    let n = a.len().max(b.len().saturating_sub(1));
    let mut c = vec![0.0; n + 1];
    for (k, bk) in b.iter().enumerate() {
        c[k] += bk;
    }
    c[0] += rho;
    for (k, ak) in a.iter().enumerate() {
        c[k + 1] += rho * ak;
    }
    spectral_radius_of(&c)
}

/// Why `ρ_crit` is infinite.
///
/// # Examples
///
/// ```
/// use selftune_control::analysis::{rho_crit, NoCriticalPenalty, RhoCrit, RhoCritOptions};
/// use selftune_core::{ArxOrders, ArxParameters};
///
/// let o = ArxOrders::new(1, 1, 1)?;
/// let opts = RhoCritOptions::default();
/// let unstable = ArxParameters::new(o, &[-1.5, 1.0])?; // pole at 1.5
/// let integrator = ArxParameters::new(o, &[-1.0, 1.0])?; // pole at 1
/// let slow = ArxParameters::new(o, &[-0.9, 1.0])?; // pole at 0.9
/// use NoCriticalPenalty::{PoleOutsideMargin, RootOnUnitCircle, UnstableModel};
/// assert_eq!(rho_crit(&unstable, &opts)?, RhoCrit::Infinite(UnstableModel));
/// assert_eq!(rho_crit(&integrator, &opts)?, RhoCrit::Infinite(RootOnUnitCircle));
/// // stable, but |0.9| is outside a margin of 0.2 (|z| < 0.8 required)
/// let margin = RhoCritOptions { stability_margin: 0.2, ..opts };
/// assert_eq!(rho_crit(&slow, &margin)?, RhoCrit::Infinite(PoleOutsideMargin));
/// assert!(rho_crit(&slow, &opts)?.value().is_finite());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum NoCriticalPenalty {
    /// `A` has a root outside the unit circle: no penalty stabilizes the loop for all large ρ.
    UnstableModel,
    /// `A` has a root on the unit circle (within the root tolerance), e.g. the
    /// integrator of an incremental model: the roots approach the circle as ρ → ∞.
    RootOnUnitCircle,
    /// `A` is stable but has a root `r` with `1 − stability_margin ≤ |r| < 1`
    /// ([`RhoCritOptions::stability_margin`]): as ρ → ∞ the closed-loop roots
    /// approach the roots of `A`, which the margin excludes.
    PoleOutsideMargin,
}

/// The result of [`rho_crit`].
///
/// # Examples
///
/// The bracket of a non-minimum-phase model (`ρ_crit = 2/3`, see [`rho_crit`]):
///
/// ```
/// use selftune_control::analysis::{closed_loop_radius, rho_crit, RhoCrit, RhoCritOptions};
/// use selftune_core::{ArxOrders, ArxParameters};
///
/// let model = ArxParameters::new(ArxOrders::new(1, 2, 1)?, &[-0.5, 1.0, 2.0])?;
/// let r = rho_crit(&model, &RhoCritOptions::default())?;
/// let RhoCrit::Finite { value, lower, upper } = r else {
///     panic!("a stable A has a finite ρ_crit");
/// };
/// assert!(lower < value && value == upper && upper - lower <= 1e-6 * upper);
/// assert!(closed_loop_radius(model.a(), model.b(), lower)? >= 1.0);
/// assert!(closed_loop_radius(model.a(), model.b(), upper)? < 1.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RhoCrit {
    /// `ρ_crit` is finite: the loop is stable for every `ρ > upper` (on the grid
    /// and by the limit argument) and unstable at `lower`; `value = upper`.
    /// When the loop is stable on the whole grid, `lower = upper = value = 0`.
    Finite {
        /// The estimate (the stable end of the bracket).
        value: f64,
        /// A penalty at which the loop is unstable or marginal (`0` if only `ρ = 0` is).
        lower: f64,
        /// A penalty above which the loop is stable.
        upper: f64,
    },
    /// No finite penalty stabilizes the loop for all larger penalties.
    Infinite(NoCriticalPenalty),
}

impl RhoCrit {
    /// The value, `f64::INFINITY` for [`RhoCrit::Infinite`].
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::analysis::{NoCriticalPenalty, RhoCrit};
    ///
    /// let finite = RhoCrit::Finite { value: 0.5, lower: 0.4999, upper: 0.5 };
    /// assert_eq!(finite.value(), 0.5);
    /// let none = RhoCrit::Infinite(NoCriticalPenalty::UnstableModel);
    /// assert_eq!(none.value(), f64::INFINITY);
    /// ```
    pub fn value(&self) -> f64 {
        match *self {
            RhoCrit::Finite { value, .. } => value,
            RhoCrit::Infinite(_) => f64::INFINITY,
        }
    }
}

/// Options of [`rho_crit`].
///
/// # Examples
///
/// A stability margin asks for every closed-loop root inside `|z| < 0.8`; for
/// `A = 1 − 0.5 q⁻¹`, `B = 1 + 2 q⁻¹` that is `|2 − 0.5ρ| < 0.8 (1 + ρ)`, i.e.
/// `ρ > 12/13` instead of `ρ > 2/3`:
///
/// ```
/// use selftune_control::analysis::{rho_crit, RhoCritOptions};
/// use selftune_core::{ArxOrders, ArxParameters};
///
/// let model = ArxParameters::new(ArxOrders::new(1, 2, 1)?, &[-0.5, 1.0, 2.0])?;
/// let opts = RhoCritOptions::default();
/// assert_eq!((opts.points_per_decade, opts.stability_margin), (40, 0.0));
/// assert!((rho_crit(&model, &opts)?.value() - 2.0 / 3.0).abs() < 1e-5);
/// let margin = RhoCritOptions { stability_margin: 0.2, ..opts };
/// assert!((rho_crit(&model, &margin)?.value() - 12.0 / 13.0).abs() < 1e-5);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RhoCritOptions {
    /// Grid points per decade (default 40, at least 2).
    pub points_per_decade: usize,
    /// The grid spans `[low, high] · s` with `s = max |b_i|` (default `1e-8`, `1e8`);
    /// `high` is extended tenfold up to six times while the loop is unstable there.
    pub low: f64,
    /// See [`low`](Self::low).
    pub high: f64,
    /// Bisection stops when `upper − lower ≤ relative_tolerance · upper` (default `1e-6`).
    pub relative_tolerance: f64,
    /// A pole of `A` with `|z| ≥ 1 − root_tolerance` counts as on or outside the
    /// circle (default `1e-9`).
    pub root_tolerance: f64,
    /// The loop counts as stable when every closed-loop root has
    /// `|z| < 1 − stability_margin` (default 0: strictly inside, to the
    /// accuracy of the eigenvalues, about `1e-12` for the orders used here).
    /// A positive margin gives the penalty that puts every root inside the
    /// circle of radius `1 − margin`.
    pub stability_margin: f64,
}

impl Default for RhoCritOptions {
    fn default() -> Self {
        Self {
            points_per_decade: 40,
            low: 1e-8,
            high: 1e8,
            relative_tolerance: 1e-6,
            root_tolerance: 1e-9,
            stability_margin: 0.0,
        }
    }
}

/// `ρ_crit` of the model (see the [module docs](self)).
///
/// When the loop is unstable or marginal only at `ρ = 0` (for example zeros
/// exactly on the unit circle that move inside for any `ρ > 0`), the result
/// is the bracket `[0, low·s]` (`value = low·s`): `ρ_crit` is zero to the
/// resolution of the grid.
///
/// # Errors
///
/// [`AnalysisError::InvalidOption`] for bad options; otherwise as [`roots`].
///
/// # Examples
///
/// ```
/// use selftune_control::analysis::{rho_crit, RhoCrit, RhoCritOptions};
/// use selftune_core::{ArxOrders, ArxParameters};
///
/// // A = 1 − 0.5 q⁻¹, B = 1 + 2 q⁻¹ (non-minimum-phase zero at −2):
/// // the root of (1+ρ) z + (2 − 0.5ρ) is inside iff |2 − 0.5ρ| < 1 + ρ ⇔ ρ > 2/3.
/// let o = ArxOrders::new(1, 2, 1)?;
/// let model = ArxParameters::new(o, &[-0.5, 1.0, 2.0])?;
/// let r = rho_crit(&model, &RhoCritOptions::default())?;
/// assert!((r.value() - 2.0 / 3.0).abs() < 1e-5);
/// // An integrating (incremental) model has no critical penalty.
/// let inc = ArxParameters::new(o, &[-1.0, 1.0, 2.0])?;
/// assert!(matches!(rho_crit(&inc, &RhoCritOptions::default())?, RhoCrit::Infinite(_)));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn rho_crit(
    model: &ArxParameters<'_, f64>,
    options: &RhoCritOptions,
) -> Result<RhoCrit, AnalysisError> {
    let o = options;
    validate_rho_crit_options(o)?;
    let limit = 1.0 - o.stability_margin;
    let (a, b) = (model.a(), model.b());
    if a.iter().chain(b).any(|v| !v.is_finite()) {
        return Err(AnalysisError::NonFinite);
    }
    let pole_radius = poles(model)?
        .iter()
        .fold(0.0_f64, |s, z| s.max(z.modulus()));
    if pole_radius > 1.0 + o.root_tolerance {
        return Ok(RhoCrit::Infinite(NoCriticalPenalty::UnstableModel));
    }
    if pole_radius >= 1.0 - o.root_tolerance {
        return Ok(RhoCrit::Infinite(NoCriticalPenalty::RootOnUnitCircle));
    }
    if pole_radius >= limit {
        return Ok(RhoCrit::Infinite(NoCriticalPenalty::PoleOutsideMargin));
    }
    let stable =
        |rho: f64| -> Result<bool, AnalysisError> { Ok(closed_loop_radius(a, b, rho)? < limit) };

    let s = b.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let s = if s > 0.0 { s } else { 1.0 };
    let mut high = o.high * s;
    let mut extensions = 0;
    while !stable(high)? {
        if extensions == 6 {
            // Cannot happen for a strictly stable A in exact arithmetic; report
            // the numerically marginal case as a root on the circle.
            return Ok(RhoCrit::Infinite(NoCriticalPenalty::RootOnUnitCircle));
        }
        high *= 10.0;
        extensions += 1;
    }
    let (upper, found) = scan_down(&stable, o.low * s, high, o.points_per_decade)?;
    let Some(lower) = found else {
        if stable(0.0)? {
            return Ok(RhoCrit::Finite {
                value: 0.0,
                lower: 0.0,
                upper: 0.0,
            });
        }
        // Unstable (or marginal, e.g. zeros on the circle) at ρ = 0 only,
        // stable on the whole grid: ρ_crit lies in [0, low·s]. Below the
        // grid the roots sit within rounding of the circle, so the bracket
        // is reported as is rather than bisected into noise.
        return Ok(RhoCrit::Finite {
            value: upper,
            lower: 0.0,
            upper,
        });
    };
    let (lower, upper) = bisect(&stable, lower, upper, o.relative_tolerance)?;
    Ok(RhoCrit::Finite {
        value: upper,
        lower,
        upper,
    })
}

/// The options' ranges, each refused with its name.
fn validate_rho_crit_options(o: &RhoCritOptions) -> Result<(), AnalysisError> {
    if o.points_per_decade < 2 {
        return Err(AnalysisError::InvalidOption("points_per_decade"));
    }
    if !(o.low > 0.0 && o.high > o.low && o.high.is_finite()) {
        return Err(AnalysisError::InvalidOption("low/high"));
    }
    if !(o.relative_tolerance > 0.0 && o.relative_tolerance < 1.0) {
        return Err(AnalysisError::InvalidOption("relative_tolerance"));
    }
    if !(o.root_tolerance >= 0.0 && o.root_tolerance < 1.0) {
        return Err(AnalysisError::InvalidOption("root_tolerance"));
    }
    if !(o.stability_margin >= 0.0 && o.stability_margin < 1.0) {
        return Err(AnalysisError::InvalidOption("stability_margin"));
    }
    Ok(())
}

/// The log grid from `high` (stable) down to `low`, `points_per_decade` a
/// decade: the smallest stable point above the largest unstable one, and
/// that unstable point (`None`: stable on the whole grid).
fn scan_down(
    stable: &impl Fn(f64) -> Result<bool, AnalysisError>,
    low: f64,
    high: f64,
    points_per_decade: usize,
) -> Result<(f64, Option<f64>), AnalysisError> {
    let decades = (high / low).log10();
    let steps = (decades * points_per_decade as f64).ceil() as usize;
    let ratio = (high / low).powf(1.0 / steps as f64);
    let mut upper = high;
    let mut rho = high;
    for _ in 0..steps {
        let next = rho / ratio;
        if !stable(next)? {
            return Ok((upper, Some(next)));
        }
        upper = next;
        rho = next;
    }
    Ok((upper, None))
}

/// Geometric bisection of `[lower, upper]` (unstable, stable) to a relative
/// width `tolerance`.
fn bisect(
    stable: &impl Fn(f64) -> Result<bool, AnalysisError>,
    mut lower: f64,
    mut upper: f64,
    tolerance: f64,
) -> Result<(f64, f64), AnalysisError> {
    while upper - lower > tolerance * upper {
        let mid = (lower * upper).sqrt();
        if stable(mid)? {
            upper = mid;
        } else {
            lower = mid;
        }
    }
    Ok((lower, upper))
}

#[cfg(test)]
mod tests {
    use super::*;
    use selftune_core::ArxOrders;

    #[test]
    fn moving_rms_zeros_on_the_circle_need_a_penalty() {
        // B ∝ 1 + q⁻¹ + q⁻² + q⁻³ (a 4-sample moving average): zeros at −1, ±j.
        let o = ArxOrders::new(1, 4, 1).unwrap();
        let theta = [-0.9, 0.25, 0.25, 0.25, 0.25];
        let m = ArxParameters::new(o, &theta).unwrap();
        let z = zeros(&m).unwrap();
        assert_eq!(z.len(), 3);
        for r in &z {
            approx::assert_abs_diff_eq!(r.modulus(), 1.0, epsilon = 1e-9);
        }
        assert!(!is_minimum_phase(&m, 1e-9).unwrap());
        let r = rho_crit(&m, &RhoCritOptions::default()).unwrap();
        let v = r.value();
        assert!(v.is_finite());
        // check the bracket against the definition
        assert!(closed_loop_radius(m.a(), m.b(), v * 1.001).unwrap() < 1.0);
        assert!(closed_loop_radius(m.a(), m.b(), v * 10.0).unwrap() < 1.0);
        if let RhoCrit::Finite { lower, .. } = r {
            assert!(closed_loop_radius(m.a(), m.b(), lower).unwrap() >= 1.0 - 1e-12);
        }
    }

    #[test]
    fn minimum_phase_stable_model_has_zero_rho_crit() {
        let o = ArxOrders::new(2, 2, 1).unwrap();
        let m = ArxParameters::new(o, &[-1.5, 0.7, 1.0, 0.5]).unwrap();
        assert_eq!(
            rho_crit(&m, &RhoCritOptions::default()).unwrap().value(),
            0.0
        );
        let unstable = ArxParameters::new(o, &[-2.5, 1.0, 1.0, 0.5]).unwrap();
        assert_eq!(
            rho_crit(&unstable, &RhoCritOptions::default()).unwrap(),
            RhoCrit::Infinite(NoCriticalPenalty::UnstableModel)
        );
        assert!(roots(&[f64::NAN, 1.0]).is_err());
        assert!(roots(&[0.0, 0.0]).unwrap().is_empty());
    }
}
