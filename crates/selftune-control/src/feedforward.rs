//! Feedforward from measured disturbances: the predictable part of `v`.
//!
//! A MISO model ([`ArxOrders::miso`](selftune_core::ArxOrders::miso)) with
//! the manipulated input `u` as input 0 and measured disturbances
//! `v_1 … v_{m−1}` as the others reads
//!
//! ```text
//! A y_t = q^{−d} B u_t + Σ_i q^{−k_i} D_i v_{i,t} + C e_t        (d = nk_0 ≥ 1, k_i = nk_i ≥ 0)
//! ```
//!
//! With the `d`-step predictor identity `C = A F + q^{−d} G` (`deg F = d − 1`,
//! [`carma_predictor_polynomials`](crate::poly::carma_predictor_polynomials)),
//!
//! ```text
//! C ŷ_{t+d|t} = G y_t + F B u_t + Σ_i F D_i v_{i, t+d−k_i}
//! y_{t+d} − ŷ_{t+d|t} = F e_{t+d}        when every k_i ≥ d
//! ```
//!
//! (Åström & Wittenmark, *Computer-Controlled Systems*, ch. 4 and
//! *Adaptive Control*, §4.2: the minimum-variance law with a measurable
//! disturbance.) The law then cancels the whole `D_i v_i` term: when every
//! `k_i ≥ d`, the values `v_{i,t+d−k_i−j}` it needs are known at `t`, and
//! the output variance under minimum variance is the floor of `e` alone,
//! `σ_e² Σ_{j<d} f_j²`.
//!
//! **A measured signal whose future is unknown is held.** When `k_i < d` the
//! terms `(F D_i)_j v_{i,t+d−k_i−j}` with `j < d − k_i` lie in the future. No
//! model of `v` is assumed; each future value is taken equal to the last
//! measured one, `v̄_{i,t+s} = v_{i,t}` for `s > 0`: right for steps and slow
//! changes (a prime mover's torque), and in an incremental model
//! (`v = Δ` of the signal) the same rule is a zero future increment. Over a
//! horizon of `N` samples (GPC) the same held values enter every
//! prediction. The output error then gains the unpredictable part of `v`,
//! for a white `v` of variance `σ_v²` (deviation variables, `m = d − k_i`):
//!
//! ```text
//! σ_v² [ Σ_{j<m} (F D_i)_j² + (Σ_{j<m} (F D_i)_j)² ]
//! ```
//!
//! (the future values' own terms, and the held `v_{i,t}` standing in for
//! them); tests/it/feedforward.rs checks both identities on known plants.
//!
//! The laws: [`Gmv`](crate::Gmv) adds the held `Σ F D_i v̄_i` to its
//! prediction (the gain `b̂₀ + ρ` is unchanged: `B̂` is not inverted, so the
//! DWIG's non-minimum-phase model is served with ρ above ρ_crit);
//! [`Gpc`](crate::Gpc) adds the held `D̂ v̄` to its free response;
//! [`PolePlacement`](crate::PolePlacement) adds a feedforward term that
//! removes `D̂ v` from the output prediction (see each law's docs).

use selftune_core::Scalar;

use crate::design::DesignInput;

/// `Σ_i Σ_j Σ_l f_l D_{i,j} v̄_{i,t+d−k_i−j−l}` with `d = f.len() ≥ 1`: the
/// measured inputs' part of `C ŷ_{t+d|t}` (`F = 1` for `d = 1`), each future
/// value held (see the [module docs](self)): `v_{i,t}` in deviation
/// variables, a zero increment when `incremental`.
///
/// `None` when the history in [`DesignInput::measured`] is shorter than the
/// orders need. Zero for a single-input model. Does not allocate.
pub(crate) fn held_prediction<T: Scalar>(
    f: &[T],
    x: &DesignInput<'_, T>,
    incremental: bool,
) -> Option<T> {
    let o = x.model.orders();
    let d = f.len();
    let mut sum = T::zero();
    for i in 1..o.n_inputs() {
        let dcoef = x.model.b_of(i);
        if dcoef.is_empty() {
            continue;
        }
        let hist = x.measured_history(i)?;
        let k = o.nk_of(i);
        for (j, &dj) in dcoef.iter().enumerate() {
            for (l, &fl) in f.iter().enumerate() {
                // v at t + d − k − j − l: lag k + j + l − d behind t
                let lag = (k + j + l) as isize - d as isize;
                let v = if lag >= 0 {
                    hist[lag as usize]
                } else if incremental {
                    continue;
                } else {
                    hist[0]
                };
                sum = sum + fl * dj * v;
            }
        }
    }
    Some(sum)
}

/// `Σ_i D̂_i(1) v_{i,t}`: the measured inputs' steady-state contribution
/// with each held at its value at `t` (deviation variables; zero in an
/// incremental model, whose held increments are zero). `None` when the
/// history is too short.
pub(crate) fn held_level<T: Scalar>(x: &DesignInput<'_, T>, incremental: bool) -> Option<T> {
    let o = x.model.orders();
    let mut sum = T::zero();
    if incremental {
        return Some(sum);
    }
    for i in 1..o.n_inputs() {
        let dcoef = x.model.b_of(i);
        if dcoef.is_empty() {
            continue;
        }
        let v = *x.measured_history(i)?.first()?;
        let d1 = dcoef.iter().fold(T::zero(), |s, &c| s + c);
        sum = sum + d1 * v;
    }
    Some(sum)
}

#[cfg(test)]
mod tests {
    use super::*;
    use selftune_core::{ArxOrders, ArxParameters, InputOrders};

    fn input<'a>(orders: ArxOrders, theta: &'a [f64], measured: &'a [f64]) -> DesignInput<'a, f64> {
        DesignInput {
            model: ArxParameters::new(orders, theta).unwrap(),
            outputs: &[0.0; 4],
            inputs: &[0.0; 4],
            reference: 0.0,
            measured,
        }
    }

    /// d = 1, k = 0: D₀ v_{t+1} (held: v_t) + D₁ v_t; d = 2, k = 1 with
    /// F = [1, f1]: the held v_{t+1} and the known past, by hand.
    #[test]
    fn the_held_sum_matches_the_hand_expansion() {
        let o = ArxOrders::miso(1, &[InputOrders::new(1, 1), InputOrders::new(2, 0)], 0).unwrap();
        let theta = [-0.5, 1.0, 0.3, 0.2];
        let x = input(o, &theta, &[3.0, 2.0]);
        let s = held_prediction(&[1.0], &x, false).unwrap();
        assert!((s - (0.3 * 3.0 + 0.2 * 3.0)).abs() < 1e-15);
        // incremental: the future increment is zero
        let s = held_prediction(&[1.0], &x, true).unwrap();
        assert!((s - 0.2 * 3.0).abs() < 1e-15);
        let o = ArxOrders::miso(1, &[InputOrders::new(1, 2), InputOrders::new(2, 1)], 0).unwrap();
        let x = input(o, &theta, &[3.0, 2.0, 1.0]);
        // F D = [0.3, 0.2 + 0.3 f1, 0.2 f1] on v_{t+1} (held v_t), v_t, v_{t−1}
        let f1 = 0.5;
        let s = held_prediction(&[1.0, f1], &x, false).unwrap();
        let expect = 0.3 * 3.0 + (0.2 + 0.3 * f1) * 3.0 + 0.2 * f1 * 2.0;
        assert!((s - expect).abs() < 1e-15);
        assert_eq!(
            held_prediction(&[1.0, f1], &input(o, &theta, &[3.0]), false),
            None
        );
        assert!((held_level(&x, false).unwrap() - 0.5 * 3.0).abs() < 1e-15);
    }
}
