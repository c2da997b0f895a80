//! The model's variables, and every conversion between them and the plant's.
//!
//! The plant speaks in measured outputs `y` and applied inputs `u` (absolute
//! units); the estimator and the design speak in the model's variables. This
//! module is the one place that knows how the two relate, so the regulator
//! never asks which kind of model it runs.
//!
//! | kind | model output | model input `v` | estimator fits | design sees |
//! |---|---|---|---|---|
//! | absolute | `y` | `u` | `Â y = B̂ v (+ ĉ)` | `Â`, `B̂` |
//! | deviation around `(y₀, u₀)` | `y − y₀` | `u − u₀` | the same | the same |
//! | incremental around `(y₀, u₀)` | `y − y₀` | `Δu_t = u_t − u_{t−1}` | `Â Δy = B̂ Δu (+ Ĉ e)` | `Ā = (1 − q⁻¹) Â`, `B̂` (, `Ĉ` unchanged) |
//!
//! Absolute variables are deviation variables around the origin
//! ([`OperatingPoint::absolute`]): the subtractions of zero are exact, so the
//! two share one code path.

use alloc::vec::Vec;
use selftune_core::{ArxOrders, OperatingPoint, Scalar};
use selftune_kernels::unrolled::{copy_fixed, dispatch};
use selftune_kernels::ArxRegressor;

use crate::design::DesignSetup;
use crate::ControlConfigError;

/// The variables a regulator's model is written in (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum ModelVariables<T> {
    /// `v = u − u₀`, the model's output `y − y₀` (absolute: around the origin).
    Deviation(OperatingPoint<T>),
    /// `v = Δu`; the estimator fits increments, the design sees
    /// `Ā = (1 − q⁻¹) Â` over `y − y₀`, and `u_t = u_{t−1} + Δu_t` integrates
    /// on the applied input.
    Incremental(OperatingPoint<T>),
}

impl<T: Scalar> ModelVariables<T> {
    /// The variables for an estimator of `orders` around `op`, incremental or not.
    ///
    /// # Errors
    ///
    /// [`ControlConfigError::Unsupported`] for an incremental model with a
    /// constant (a constant in `Δy` would be a ramp in `y`).
    pub(crate) fn new(
        op: OperatingPoint<T>,
        incremental: bool,
        orders: ArxOrders,
    ) -> Result<Self, ControlConfigError> {
        match incremental {
            false => Ok(Self::Deviation(op)),
            true if orders.has_constant() => Err(ControlConfigError::Unsupported(
                "an incremental model cannot carry a constant term (it would be a ramp)",
            )),
            true => Ok(Self::Incremental(op)),
        }
    }

    /// The operating point (the origin for absolute variables).
    #[inline]
    pub(crate) fn operating_point(&self) -> OperatingPoint<T> {
        match *self {
            Self::Deviation(op) | Self::Incremental(op) => op,
        }
    }

    /// The orders of the model the design sees: the estimator's, with one
    /// more `a` coefficient in an incremental model (`Ā = (1 − q⁻¹) Â`).
    ///
    /// # Errors
    ///
    /// [`ControlConfigError::Core`] if `na + 1` is refused.
    pub(crate) fn design_orders(&self, orders: ArxOrders) -> Result<ArxOrders, ControlConfigError> {
        match self {
            Self::Deviation(_) => Ok(orders),
            // (`C` is unchanged: `Â Δy = B̂ Δu + Ĉ e` is `Ā y = B̂ Δu + Ĉ e`)
            Self::Incremental(_) if orders.is_siso() => Ok(ArxOrders::armax(
                orders.na() + 1,
                orders.nb(),
                orders.nc(),
                orders.nk(),
            )?),
            // (a measured input's `D̂` is unchanged: `Ā y = B̂ Δu + D̂ Δv + Ĉ e`)
            Self::Incremental(_) => Ok(ArxOrders::miso(
                orders.na() + 1,
                &orders.inputs().collect::<Vec<_>>(),
                orders.nc(),
            )?),
        }
    }

    /// What a design is told before its first sample, for a plant resting at
    /// the applied input `u`.
    pub(crate) fn design_setup(&self, design_orders: ArxOrders, u: T) -> DesignSetup<T> {
        DesignSetup {
            orders: design_orders,
            incremental: matches!(self, Self::Incremental(_)),
            operating_point: self.operating_point(),
            initial_input: self.resting_input(u),
        }
    }

    /// A measured output in model variables, `y − y₀`.
    /// Whether these are deviation (or absolute) variables: the design
    /// then sees the estimator's model unchanged.
    #[inline]
    pub(crate) fn is_deviation(&self) -> bool {
        matches!(self, Self::Deviation(_))
    }

    #[inline]
    pub(crate) fn output(&self, y: T) -> T {
        y - self.operating_point().y0
    }

    /// The reference in model variables, `w − y₀`.
    #[inline]
    pub(crate) fn reference(&self, w: T) -> T {
        w - self.operating_point().y0
    }

    /// The model input `v` of the applied input `u`, the input applied before
    /// it being `last_applied`.
    #[inline]
    pub(crate) fn input(&self, u: T, last_applied: T) -> T {
        match *self {
            Self::Deviation(op) => u - op.u0,
            Self::Incremental(_) => u - last_applied,
        }
    }

    /// The model input of a plant that has rested at `u`: `u − u₀`, or no
    /// increment.
    #[inline]
    pub(crate) fn resting_input(&self, u: T) -> T {
        match *self {
            Self::Deviation(op) => u - op.u0,
            Self::Incremental(_) => T::zero(),
        }
    }

    /// The plant input of a design's `v`, the input applied before it being
    /// `last_applied` (the integrator of an incremental model).
    #[inline]
    pub(crate) fn plant_input(&self, v: T, last_applied: T) -> T {
        match *self {
            Self::Deviation(op) => v + op.u0,
            Self::Incremental(_) => last_applied + v,
        }
    }

    /// A design's `u*` in absolute units; none in an incremental model (its
    /// `u*` is a zero increment, not a level).
    #[inline]
    pub(crate) fn plant_u_star(&self, u_star: T) -> Option<T> {
        match *self {
            Self::Deviation(op) => Some(u_star + op.u0),
            Self::Incremental(_) => None,
        }
    }

    /// The estimator's target for the model output `ym` that follows `prev`:
    /// `ym`, or the increment `ym − prev`.
    #[inline]
    pub(crate) fn estimator_target(&self, ym: T, prev: T) -> T {
        match self {
            Self::Deviation(_) => ym,
            Self::Incremental(_) => ym - prev,
        }
    }

    /// The measurement predicted by the estimator's prediction `target` of
    /// its target (the inverse of [`estimator_target`](Self::estimator_target)
    /// then of [`output`](Self::output)), the model output before it being `prev`.
    #[inline]
    pub(crate) fn predicted_measurement(&self, target: T, prev: T) -> T {
        let ym = match self {
            Self::Deviation(_) => target,
            Self::Incremental(_) => prev + target,
        };
        ym + self.operating_point().y0
    }

    /// Writes the estimator's regressor `φ_t` from the history of model
    /// outputs and inputs: `[−y_{t−1} …, v …]`, or in an incremental model
    /// `[−Δy_{t−1} …, Δu …]` with `−Δy_{t−1} = y_{t−2} − y_{t−1}` formed
    /// from the stored levels (the history holds `na + 1` outputs or more).
    #[inline]
    pub(crate) fn regressor(&self, history: &ArxRegressor<T, Vec<T>>, phi: &mut [T]) {
        match self {
            Self::Deviation(_) => history.regressor(phi),
            Self::Incremental(_) => history.differenced_regressor(phi),
        }
    }

    /// Writes the design's parameters for the estimate `theta` of `orders`
    /// into `out`: `θ̂` itself, or `Ā = (1 − q⁻¹) Â`, `B̂` and `Ĉ`
    /// (`ā₁ = â₁ − 1`, `āᵢ = âᵢ − âᵢ₋₁`, `ā_{na+1} = −â_na`; the noise
    /// polynomial is the same in `Δy` and in `y`).
    pub(crate) fn design_parameters(&self, orders: ArxOrders, theta: &[T], out: &mut [T]) {
        match self {
            Self::Deviation(_) => dispatch!(out.len(), copy_fixed, copy, (out, theta)),
            Self::Incremental(_) => {
                let na = orders.na();
                let mut prev = T::one();
                for (d, &a) in out[..na].iter_mut().zip(&theta[..na]) {
                    *d = a - prev;
                    prev = a;
                }
                out[na] = -prev;
                // every input's `B̂` and `Ĉ` unchanged
                let nbc = orders.nb_total() + orders.nc();
                out[na + 1..na + 1 + nbc].copy_from_slice(&theta[na..na + nbc]);
            }
        }
    }
}

/// `dst = src`.
fn copy<T: Copy>(dst: &mut [T], src: &[T]) {
    dst.copy_from_slice(src);
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::vec;

    #[test]
    fn conversions_round_trip() {
        let op = OperatingPoint::new(10.0, 400.0).unwrap();
        let o = ArxOrders::new(2, 2, 1).unwrap();
        let dev = ModelVariables::new(op, false, o).unwrap();
        let inc = ModelVariables::new(op, true, o).unwrap();
        assert_eq!(dev.plant_input(dev.input(462.0, 450.0), 450.0), 462.0);
        assert_eq!(inc.plant_input(inc.input(462.0, 450.0), 450.0), 462.0);
        assert_eq!(
            (dev.resting_input(462.0), inc.resting_input(462.0)),
            (62.0, 0.0)
        );
        assert_eq!(
            (dev.plant_u_star(62.0), inc.plant_u_star(0.0)),
            (Some(462.0), None)
        );
        assert_eq!(
            inc.design_orders(o).unwrap(),
            ArxOrders::new(3, 2, 1).unwrap()
        );
        let mut d = [0.0; 5];
        inc.design_parameters(o, &[-0.5, 0.25, 0.5, 0.1], &mut d);
        assert_eq!(d, [-1.5, 0.75, -0.25, 0.5, 0.1]);
        // the incremental regressor's output entries are `prev − ym` from
        // the stored levels, also the sign of a zero increment
        let mut h = ArxRegressor::from_buffers(o, vec![0.0f64; 4], vec![0.0; 2]).unwrap();
        h.fill(3.0, 0.0);
        h.push_output(2.5);
        let mut phi = [1.0; 4];
        inc.regressor(&h, &mut phi);
        assert_eq!(phi[0], 0.5);
        assert_eq!(phi[1].to_bits(), (3.0f64 - 3.0).to_bits());
        dev.regressor(&h, &mut phi);
        assert_eq!(phi[..2], [-2.5, -3.0]);
        assert!(ModelVariables::new(op, true, o.with_constant(true)).is_err());
    }
}
