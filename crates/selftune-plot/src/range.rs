//! Axis ranges that any finite data can have, and tick labels.
//!
//! plotters computes its tick positions from `end − start`; with an infinite end
//! (a padded range past `f64::MAX`) or an infinite span (ends of opposite sign near
//! `±f64::MAX`) that loop never ends. An [`AxisRange`] keeps the numbers plotters sees
//! small: data whose magnitude reaches [`AxisRange::SCALED_FROM`] are shown divided
//! by a power of ten, which the axis label states.

/// A padded axis range in display units: the data are shown as `v / 10^exponent`.
///
/// `lo < hi`, both finite, and `hi − lo` finite and below `10⁶` whenever the range
/// was scaled, so plotters' tick computation always terminates.
///
/// # Examples
///
/// Data near `f64::MAX` get a range in units of `10³⁰⁸`:
///
/// ```
/// use selftune_plot::AxisRange;
///
/// let r = AxisRange::of([-1.7e308, 1.7e308].iter().copied()).unwrap();
/// assert_eq!(r.exponent, 308);
/// assert!(r.lo.is_finite() && r.hi.is_finite() && (r.hi - r.lo).is_finite());
/// assert!(r.lo <= -1.7 && r.hi >= 1.7);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisRange {
    /// The lower end, in display units.
    pub lo: f64,
    /// The upper end, in display units.
    pub hi: f64,
    /// The data are shown divided by `10^exponent` (0: as they are).
    pub exponent: i32,
}

impl AxisRange {
    /// Data whose largest magnitude reaches this are shown in units of a power of ten.
    pub const SCALED_FROM: f64 = 1e6;

    /// The range of the finite values of `values`, padded by 5 % of the span on each
    /// side (a flat series by `10⁻³·(1 + |v|)`); `None` if no value is finite.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Option<Self> {
        let (lo, hi) = values
            .into_iter()
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        (lo <= hi).then(|| Self::spanning(lo, hi))
    }

    /// The padded range of `[lo, hi]` (finite, `lo ≤ hi`; otherwise `[0, 1]`).
    pub fn spanning(lo: f64, hi: f64) -> Self {
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Self {
                lo: 0.0,
                hi: 1.0,
                exponent: 0,
            };
        }
        let m = lo.abs().max(hi.abs());
        let exponent = if m >= Self::SCALED_FROM {
            // m ≤ f64::MAX < 1e309, so the exponent is at most 308 and 10^exponent is finite.
            m.log10().floor() as i32
        } else {
            0
        };
        let scale = 10f64.powi(exponent);
        // |lo|, |hi| ≤ 10·scale: the scaled span is at most 20, never infinite.
        let (lo, hi) = (lo / scale, hi / scale);
        if hi - lo < 1e-12 * (1.0 + lo.abs()) {
            let pad = 1e-3 * (1.0 + lo.abs());
            return Self {
                lo: lo - pad,
                hi: hi + pad,
                exponent,
            };
        }
        let pad = 0.05 * (hi - lo);
        Self {
            lo: lo - pad,
            hi: hi + pad,
            exponent,
        }
    }

    /// The factor `10^exponent` the data are divided by.
    pub fn scale(&self) -> f64 {
        10f64.powi(self.exponent)
    }

    /// `v` in display units.
    pub fn to_display(&self, v: f64) -> f64 {
        v / self.scale()
    }

    /// The suffix for the axis label: empty, or ` (×10^e)`.
    pub fn label_suffix(&self) -> String {
        if self.exponent == 0 {
            String::new()
        } else {
            format!(" (×1e{})", self.exponent)
        }
    }

    /// The tick label of `v` (display units) on this axis: see [`tick_label`].
    pub fn tick(&self, v: f64) -> String {
        tick_label(v, self.hi - self.lo)
    }
}

/// A tick label for `v` on an axis spanning `span`: enough decimals for ticks a tenth
/// of the span apart, and never `-0` (a negative zero or a value that rounds to zero
/// reads `0`).
///
/// # Examples
///
/// ```
/// use selftune_plot::tick_label;
///
/// assert_eq!(tick_label(-1e-17, 1.0), "0.0");
/// assert_eq!(tick_label(-0.0, 400.0), "0");
/// assert_eq!(tick_label(1.0033, 0.0066), "1.0033");
/// assert_eq!(tick_label(350.0, 400.0), "350");
/// ```
pub fn tick_label(v: f64, span: f64) -> String {
    let decimals = if span.is_finite() && span > 0.0 {
        (1.0 - span.log10().floor()).clamp(0.0, 12.0) as usize
    } else {
        3
    };
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// plotters' float key-point loop, reduced to the quantity it needs finite.
    fn plotters_safe(r: &AxisRange) -> bool {
        let span = r.hi - r.lo;
        r.lo.is_finite()
            && r.hi.is_finite()
            && span.is_finite()
            && span > 0.0
            && span * 10.0 < 1e300
    }

    #[test]
    fn any_finite_data_gives_a_finite_range_that_covers_it() {
        let big = f64::MAX;
        let cases: [&[f64]; 8] = [
            &[0.0, big],
            &[-big, big],
            &[-big, -big / 2.0],
            &[big, big],
            &[1.72e308, 1.76e308, -0.8],
            &[f64::MIN_POSITIVE, 5e-324],
            &[-0.82, 1.7691992411597761e308],
            &[1.0, 2.0],
        ];
        for data in cases {
            let r = AxisRange::of(data.iter().copied()).unwrap();
            assert!(plotters_safe(&r), "{data:?} → {r:?}");
            for &v in data {
                let d = r.to_display(v);
                assert!(r.lo <= d && d <= r.hi, "{v} outside {r:?}");
            }
        }
    }

    #[test]
    fn small_data_are_not_scaled_and_padded_by_five_percent() {
        let r = AxisRange::of([0.0, 10.0]).unwrap();
        assert_eq!(r.exponent, 0);
        assert!((r.lo + 0.5).abs() < 1e-12 && (r.hi - 10.5).abs() < 1e-12);
        assert_eq!(AxisRange::of([f64::NAN, f64::INFINITY]), None);
    }

    #[test]
    fn huge_data_are_shown_in_units_of_a_power_of_ten() {
        let r = AxisRange::of([0.0, 3.0e307]).unwrap();
        assert_eq!(r.exponent, 307);
        assert_eq!(r.label_suffix(), " (×1e307)");
        assert!((r.to_display(3.0e307) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn no_negative_zero_tick() {
        for span in [1e-3, 0.02, 1.0, 7.0, 400.0, 1e5] {
            for v in [-0.0, -1e-15, -1e-9] {
                assert!(!tick_label(v, span).starts_with('-'), "{v} at span {span}");
            }
        }
        assert_eq!(tick_label(-0.5, 2.0), "-0.5");
    }
}
