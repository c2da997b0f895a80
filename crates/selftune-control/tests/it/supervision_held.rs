//! Issue 29: the supervisor's held-measurement alarm, its learnt CUSUM
//! floor and its hand-back rule, each against a count or a CUSUM worked out
//! by hand.
//!
//! The loops here are open: the supervisor is given a scripted reference
//! `w = 10` and a scripted measurement, and its adaptive law is a scripted
//! law that reports a scripted a-priori prediction error. Nothing in them
//! depends on a plant, so every sample of an alarm can be computed.

use selftune_control::supervisor::{Supervised, SupervisorConfig, SupervisorState};
use selftune_control::{Pi, RegulatorError};
use selftune_core::{Controller, Diagnostics};

/// A law that returns `w` and reports `error(k)` as its a-priori error.
struct Scripted<F: Fn(usize) -> f64> {
    k: usize,
    error: F,
}

impl<F: Fn(usize) -> f64> Controller for Scripted<F> {
    type Error = RegulatorError;
    fn control(&mut self, w: f64, _: f64) -> Result<f64, RegulatorError> {
        self.k += 1;
        Ok(w)
    }
    fn applied(&mut self, _: f64) {}
    fn estimator_diagnostics(&self) -> Option<Diagnostics<f64>> {
        let mut d = Diagnostics::new();
        d.a_priori_error = (self.error)(self.k - 1);
        Some(d)
    }
}

fn pi() -> Pi {
    Pi::builder(0.5, 1.0, 0.1).bias(10.0).build().unwrap()
}

/// Ts = 0.1 s, band 1, return time 3 s (30 samples), the defaults otherwise
/// (residual window 1000: 100 learning samples; CUSUM k = 4, h = 400, clip 25).
fn config() -> SupervisorConfig {
    SupervisorConfig {
        return_time: 3.0,
        ..SupervisorConfig::new(0.1, 1.0)
    }
}

/// A measurement that never repeats: `10 + 0.03·sin(k + 0.5)`, mean square
/// deviation close to 4.5e-4.
fn moving(k: usize) -> f64 {
    10.0 + 0.03 * (k as f64 + 0.5).sin()
}

/// Runs `n` samples; returns the state after each.
fn run<A: Controller>(
    sup: &mut Supervised<A, Pi>,
    n: usize,
    y: impl Fn(usize) -> f64,
) -> Vec<SupervisorState> {
    (0..n)
        .map(|k| {
            let u = sup.control(10.0, y(k)).unwrap();
            sup.applied(u);
            sup.state()
        })
        .collect()
}

/// The measurement is held (the value of sample 199 repeated) over samples
/// 200–249: each of those 50 samples equals the one before it bit for bit,
/// so the counts are 50 held samples and one alarm, and the backup acts
/// from sample 200 exactly (the default `held_alarm = 1`). With
/// `held_alarm = 2` it acts from sample 201; with `0` never, and the held
/// samples are still counted. The samples before 200 never repeat: no
/// alarm there.
#[test]
fn a_held_measurement_hands_over_on_its_first_repeat() {
    let y = |k: usize| {
        if (200..250).contains(&k) {
            moving(199)
        } else {
            moving(k)
        }
    };
    let quiet = |_: usize| 1e-4;
    for (limit, first) in [(1u32, Some(200usize)), (2, Some(201)), (0, None)] {
        let cfg = SupervisorConfig {
            held_alarm: limit,
            ..config()
        };
        let law = Scripted { k: 0, error: quiet };
        let mut sup = Supervised::new(law, pi(), cfg, 10.0).unwrap();
        let states = run(&mut sup, 400, y);
        let backup = states.iter().position(|s| *s == SupervisorState::Backup);
        assert_eq!(backup, first, "held_alarm = {limit}");
        let c = sup.counts();
        assert_eq!(c.held_samples, 50, "held_alarm = {limit}: {c:?}");
        assert_eq!(c.held_alarms, u64::from(limit > 0), "{c:?}");
        if limit > 0 {
            // held to 249; 30 calm samples from 250 on, the model's errors
            // (1e-4) far below the floor: back at sample 279
            let back = (first.unwrap()..400)
                .find(|&k| states[k] == SupervisorState::Adaptive)
                .unwrap();
            assert_eq!(back, 279, "held_alarm = {limit}");
        }
    }
}

/// The learnt floor. Over the 100 learning samples the deviation is
/// `y − w = ±0.03` (alternating), mean square 9e-4; the model's error is
/// 1e-4 (so the scale sits at the floor). From sample 1100 on (the scale's
/// weight is then `1/residual_window = 1e-3`) the error has a bias of 7e-3
/// (the DWIG's R_c ramp, 7 mV): `r = 4.9e-5/9e-4 = 0.054`, below the
/// CUSUM's allowance `1 + k = 5`, so no alarm in 1100 samples.
///
/// Without the learnt floor the scale starts at the fixed floor 1e-6 and
/// follows `s_n = 4.9e-5 − 4.8e-5·0.999ⁿ` (`s_20 = 1.951e-6`), so
/// `r_n = 4.9e-5/s_n ≥ 25.1` is clipped to 25 for n = 0 … 20: the CUSUM is
/// `20(n + 1)` and passes h = 400 at n = 20, sample 1120.
#[test]
fn a_bias_below_the_outputs_spread_raises_no_alarm() {
    let y = |k: usize| 10.0 + if k % 2 == 0 { 0.03 } else { -0.03 };
    let error = |k: usize| if k >= 1100 { 7e-3 } else { 1e-4 };
    for (learn, first) in [(true, None), (false, Some(1120usize))] {
        let cfg = SupervisorConfig {
            learn_floor: learn,
            ..config()
        };
        let mut sup = Supervised::new(Scripted { k: 0, error }, pi(), cfg, 10.0).unwrap();
        let states = run(&mut sup, 2200, y);
        let backup = states.iter().position(|s| *s == SupervisorState::Backup);
        assert_eq!(backup, first, "learn_floor = {learn}");
        // the scale is frozen in the backup: the CUSUM alarms again there
        assert_eq!(sup.counts().residual_alarms > 0, first.is_some());
    }
}

/// The hand-back waits for the model. A held run over 200–209 hands over
/// at 200. The model's errors are 0.05 (`ε² = 2.5e-3`, above the learnt
/// floor ≈ 4.5e-4; `r ≈ 5.6` against the frozen scale, so the CUSUM grows
/// by 0.6 a sample and raises no alarm) until sample 400, then 1e-4. Calm
/// begins at 210; the blocks of 30 calm samples end at 239, 269, …: the
/// block 390–419 still holds ten large errors (mean ≥ 8.3e-4), the block
/// 420–449 none, so the loop goes back at sample 449. Without the model
/// condition it would go back at 239, after the bare 30 calm samples.
#[test]
fn the_backup_keeps_the_loop_while_the_model_mispredicts() {
    let y = |k: usize| {
        if (200..210).contains(&k) {
            moving(199)
        } else {
            moving(k)
        }
    };
    let error = |k: usize| if (200..400).contains(&k) { 0.05 } else { 1e-4 };
    let law = Scripted { k: 0, error };
    let mut sup = Supervised::new(law, pi(), config(), 10.0).unwrap();
    let states = run(&mut sup, 800, y);
    assert_eq!(states[200], SupervisorState::Backup);
    let back = (200..800)
        .find(|&k| states[k] == SupervisorState::Adaptive)
        .expect("hands back once the model predicts");
    assert_eq!(back, 449);
    assert_eq!(sup.counts().residual_alarms, 0);
}
