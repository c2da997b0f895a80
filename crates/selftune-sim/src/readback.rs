//! The input readback: what the runner tells the controller the plant
//! received when `[simulation] input_readback = true`.
//!
//! With a readback the runner knows both the limited input `u_t` (the
//! command plus the PRBS and input noise, clamped to the input limits) and
//! the input `r_t` the plant received after the actuator [`Fault`](crate::Fault)s.
//! It passes `r_t` to [`Controller::applied`](selftune_core::Controller::applied)
//! only when their difference is of the **limit type**: the plant's input
//! does not follow the command, as against a saturation, a stuck actuator, a
//! cut range or a rate limit. Otherwise it passes `u_t`, as without a
//! readback. Then it passes `r_t` itself, every difference, to
//! [`Controller::measured_input`](selftune_core::Controller::measured_input):
//! a self-tuning regulator's model history holds the input the plant
//! received, while its integrator (the incremental law's base) and a PI's
//! back-calculation keep the limit-type value. On the campaign's actuator
//! gain ×0.8 the adaptive loops' median peak falls from 29.3 V (the model
//! told the commands, the estimator learning the gain loss) to 21.2 V
//! (`selftune faults`, 10 seeds).
//!
//! The rule, per sample, with `Δr = r_t − r_{t−1}` and `Δu = u_t − u_{t−1}`:
//!
//! ```text
//! r_t = u_t                   → u_t                        (no difference)
//! |Δu| = 0 (or no t − 1)      → the last sample's class    (no evidence: keep it)
//! |Δr| ≤ FOLLOW · |Δu|        → limit type: r_t            (the input did not follow)
//! otherwise                   → effective: u_t             (the input follows: a gain)
//! ```
//!
//! with [`FOLLOW`] = ½ and the class *effective* before any evidence. A
//! stuck actuator (`Δr = 0`) and a command beyond a cut range (`r` at the
//! range end) are limit type from the second sample of the difference (at
//! the first the readback jumps, more than the command: effective); a
//! rate limit is when the command moves faster than the rate (`|Δr| =
//! rate·Ts < |Δu|/2`); a gain loss `r = g·u` with `g > ½` is effective.
//!
//! Why not pass every difference: a controller that tracks a gain loss
//! turns it into a permanent offset. The back-calculation PI
//! (`I⁺ = I + K (Ts/Ti) e + (Ts/Tt)(r − v)`) with `r = g·v` settles where
//! `K e / Ti = (1 − g) v / Tt`, an offset `e = (1 − g) v Ti / (K Tt)` (on the
//! DWIG's campaign gain loss ×0.8 at `v ≈ 580 V`, `Tt = Ti`, `K = 0.73`:
//! 160 V); the incremental law, which adds its `Δu` to the last applied
//! input, would need a standing error to keep `Δu = (1 − g) u` every sample.
//! A gain loss is for the integral to absorb, not a limit; the model, told
//! the measured input, need not learn it as a change of the plant.
//!
//! The simulator's readback is exact; a real one is noisy, and the
//! comparisons above would need a tolerance of its noise (not modelled).

/// The share of a command change the plant's input must follow for the
/// difference to count as *effective* (not limit type).
pub const FOLLOW: f64 = 0.5;

/// The classifier's state between samples.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Readback {
    last_u: f64,
    last_r: f64,
    limited: bool,
}

impl Default for Readback {
    fn default() -> Self {
        Self {
            last_u: f64::NAN,
            last_r: f64::NAN,
            limited: false,
        }
    }
}

impl Readback {
    /// What the controller is told for the limited input `u` and the
    /// received input `r` (see the [module](self)).
    #[inline]
    pub(crate) fn applied(&mut self, u: f64, r: f64) -> f64 {
        let du = u - self.last_u;
        let dr = r - self.last_r;
        self.last_u = u;
        self.last_r = r;
        if r == u {
            return u;
        }
        if du.is_finite() && du != 0.0 && dr.is_finite() {
            self.limited = dr.abs() <= FOLLOW * du.abs();
        }
        if self.limited {
            r
        } else {
            u
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The classes of the module's table, sample by sample.
    #[test]
    fn limit_type_differences_pass_the_readback_and_a_gain_does_not() {
        let mut rb = Readback::default();
        // No difference: the input itself.
        assert_eq!(rb.applied(400.0, 400.0), 400.0);
        // Stuck at 370 from here: the first difference is effective, the next limit type.
        assert_eq!(rb.applied(401.0, 370.0), 401.0);
        assert_eq!(rb.applied(403.0, 370.0), 370.0);
        // The command does not move: no evidence, the class stays.
        assert_eq!(rb.applied(403.0, 370.0), 370.0);
        // Released: no difference.
        assert_eq!(rb.applied(380.0, 380.0), 380.0);
        // A gain ×0.8: the input follows 80 % of each change: effective.
        let mut rb = Readback::default();
        for k in 0..50 {
            let u = 400.0 + (k as f64).sin() * 5.0;
            assert_eq!(rb.applied(u, 0.8 * u), u, "k = {k}");
        }
        // A rate limit of 1 per sample against a command moving by 5: limit type.
        let mut rb = Readback::default();
        rb.applied(100.0, 100.0);
        // The readback moved by 1 of the command's 5 at once: limit type.
        assert_eq!(rb.applied(105.0, 101.0), 101.0);
        assert_eq!(rb.applied(110.0, 102.0), 102.0);
        assert_eq!(rb.applied(115.0, 103.0), 103.0);
    }
}

#[cfg(test)]
mod runs {
    use crate::{Fault, FaultKind, Simulation};
    use selftune_control::Pi;
    use selftune_core::{Plant, PlantErrorKind};

    /// A plant whose output is `y0` whatever it receives (so the error is
    /// constant), remembering the last input it received.
    struct Deaf {
        y0: f64,
    }
    impl Plant for Deaf {
        type Error = PlantErrorKind;
        fn step(&mut self, _: f64, _: f64) -> Result<(), PlantErrorKind> {
            Ok(())
        }
        fn output(&self) -> f64 {
            self.y0
        }
        fn outputs(&self, out: &mut [f64]) {
            out[0] = self.y0;
        }
        fn output_names(&self) -> &[&'static str] {
            &["y"]
        }
    }

    /// A first-order lag `y⁺ = a y + (1 − a) u` (unit static gain).
    struct Lag {
        y: f64,
    }
    impl Plant for Lag {
        type Error = PlantErrorKind;
        fn step(&mut self, u: f64, _: f64) -> Result<(), PlantErrorKind> {
            self.y = 0.9 * self.y + 0.1 * u;
            Ok(())
        }
        fn output(&self) -> f64 {
            self.y
        }
        fn outputs(&self, out: &mut [f64]) {
            out[0] = self.y;
        }
        fn output_names(&self) -> &[&'static str] {
            &["y"]
        }
    }

    const K: f64 = 0.5;
    const TI: f64 = 0.2;
    const TS: f64 = 0.01;
    const B: f64 = 10.0;

    fn pi() -> Pi<f64> {
        Pi::builder(K, TI, TS).bias(B).build().unwrap()
    }

    /// A PI (Tt = Ti) against an actuator stuck at s from t = 0, the error
    /// constant at e. With the readback, sample 0 is the first difference
    /// (classed effective: I₁ = K (Ts/Ti) e) and from sample 1 on the PI
    /// tracks s, so `I_{t+1} = (1 − a) I_t + a (s − B − K e) + K (Ts/Ti) e`
    /// with `a = Ts/Tt`: `I_t = I* + (1 − a)^{t−1} (I₁ − I*)`,
    /// `I* = s − B − K e + (Tt/Ti) K e`, bounded. Without it the integral
    /// grows by K (Ts/Ti) e every sample: `I_t = t K (Ts/Ti) e`.
    #[test]
    fn a_pi_against_a_stuck_actuator_with_readback_does_not_wind_up() {
        let (s, e, n) = (4.0, 2.0, 301);
        let run = |readback: bool| {
            let stuck = Fault::new(FaultKind::ActuatorStuck { value: s }, 0.0, None).unwrap();
            let sim = Simulation::closed_loop(Deaf { y0: 0.0 }, pi(), TS)
                .unwrap()
                .duration((n - 1) as f64 * TS)
                .reference(e)
                .faults([stuck])
                .input_readback(readback);
            let (result, c) = sim.run_keeping_controller();
            let result = result.unwrap();
            assert_eq!(result.trace.len(), n);
            c.unwrap().integral()
        };
        let a = TS / TI;
        let bi = K * TS / TI * e;
        let i_star = s - B - K * e + K * e; // Tt = Ti
                                            // n samples: applied n times; I after the last is I_n.
        let i_n = i_star + (1.0 - a).powi(n as i32 - 1) * (bi - i_star);
        let with = run(true);
        assert!((with - i_n).abs() < 1e-9, "{with} vs {i_n}");
        assert!((with - i_star).abs() < 0.01, "{with}");
        let without = run(false);
        assert!((without - n as f64 * bi).abs() < 1e-9, "{without}");
    }

    /// A gain loss ×0.8 on the lag under the PI with the readback: the
    /// output comes back to the reference (no offset); had the readback
    /// passed every difference, the PI would settle where
    /// K e / Ti = (1 − g) v / Tt, an offset e = (1 − g) v Ti/(K Tt) with
    /// v = w/g, far from zero.
    #[test]
    fn a_gain_loss_with_readback_leaves_no_offset() {
        let w = 20.0;
        let gain = Fault::new(FaultKind::ActuatorGain { gain: 0.8 }, 1.0, None).unwrap();
        let sim = Simulation::closed_loop(Lag { y: w }, pi(), TS)
            .unwrap()
            .duration(60.0)
            .reference(w)
            .faults([gain])
            .input_readback(true);
        let result = sim.run().unwrap();
        let t = &result.trace;
        let last = t.len() - 1;
        assert!((t.output[last] - w).abs() < 1e-6, "{}", t.output[last]);
        assert!((t.input[last] - w).abs() < 1e-6, "{}", t.input[last]);
        // The offset tracking every difference would leave, for contrast:
        // e = (1 − g) v Ti/(K Tt) with Tt = Ti and v ≈ w/g is 10 here.
        let offset = (1.0 - 0.8) * (w / 0.8) / K;
        assert!(offset > 1.0);
    }

    /// A self-tuner (RLS + GMV, ARX(1, 1), incremental) on the lag
    /// `y⁺ = 0.9 y + 0.1 u` behind an actuator whose gain falls to 0.8 at
    /// 5 s (an *effective* difference: `applied` gets the command), the
    /// reference a square wave. With the readback the model is told the
    /// input the plant received (`measured_input`), so the estimate stays
    /// the plant's own `b₀ = 0.1`; without it the estimator sees the
    /// commands, and `b̂₀` goes to the actuator-and-plant gain `0.08`.
    #[test]
    fn the_model_sees_the_measured_input_the_integrator_the_limit_type() {
        use crate::Waveform;
        use selftune_control::{Gmv, SelfTuningRegulator};
        use selftune_core::{ArxOrders, Controller};
        use selftune_rls::Rls;
        let run = |readback: bool| {
            let orders = ArxOrders::new(1, 1, 1).unwrap();
            let est = Rls::builder(2)
                .initial_parameters(&[-0.9, 0.1])
                .initial_covariance_scalar(1.0)
                .forgetting_factor(0.98)
                .build()
                .unwrap();
            let law = Gmv::builder().control_penalty(0.005).build().unwrap();
            let reg = SelfTuningRegulator::builder(orders, est, law)
                .incremental(true)
                .initial_output(0.0)
                .build()
                .unwrap();
            let gain = Fault::new(FaultKind::ActuatorGain { gain: 0.8 }, 5.0, None).unwrap();
            let sim = Simulation::closed_loop(Lag { y: 0.0 }, reg, 0.1)
                .unwrap()
                .duration(60.0)
                .reference(1.0)
                .reference_waveform(Waveform::square(0.5, 4.0).unwrap())
                .faults([gain])
                .input_readback(readback);
            let (result, c) = sim.run_keeping_controller();
            let t = result.unwrap().trace;
            // the sample before the square wave's last switch (at 60 s)
            let k = t.len() - 2;
            (c.unwrap().estimates()[1], t.output[k] - t.reference[k])
        };
        let (b0_with, e_with) = run(true);
        let (b0_without, e_without) = run(false);
        assert!(
            (b0_with - 0.1).abs() < 0.005,
            "with the readback b̂₀ = {b0_with}"
        );
        assert!(
            (b0_without - 0.08).abs() < 0.005,
            "without it b̂₀ = {b0_without}"
        );
        // both loops still regulate (the incremental law integrates)
        assert!(
            e_with.abs() < 0.05 && e_without.abs() < 0.05,
            "{e_with}, {e_without}"
        );
    }
}
