//! The unit tests of [`Supervised`](super::Supervised).

use super::*;
use crate::Pi;

/// A proportional law `u = u0 + g(w − y)` whose gain turns to `bad` at
/// sample `from` (until `until`); its "estimates" are `[a1, b0]`.
struct Scripted {
    k: usize,
    good: f64,
    bad: f64,
    from: usize,
    until: usize,
    theta: [f64; 2],
    bad_theta: Option<[f64; 2]>,
    nan: bool,
}
impl Scripted {
    fn new(bad: f64, from: usize, until: usize) -> Self {
        Self {
            k: 0,
            good: 2.0,
            bad,
            from,
            until,
            theta: [-0.9, 0.1],
            bad_theta: None,
            nan: false,
        }
    }
    fn faulty(&self) -> bool {
        (self.from..self.until).contains(&self.k)
    }
}
impl Controller for Scripted {
    type Error = RegulatorError;
    fn control(&mut self, w: f64, y: f64) -> Result<f64, RegulatorError> {
        self.k += 1;
        let g = if self.faulty() { self.bad } else { self.good };
        if self.faulty() && self.nan {
            return Ok(f64::NAN);
        }
        Ok(w + g * (w - y))
    }
    fn applied(&mut self, _: f64) {}
    fn estimates(&self) -> &[f64] {
        match (&self.bad_theta, self.faulty()) {
            (Some(t), true) => t,
            _ => &self.theta,
        }
    }
}

/// The plant y⁺ = 0.9 y + 0.1 u; returns (y, u) per sample.
fn run(mut c: impl Controller, n: usize) -> (Vec<f64>, Vec<f64>) {
    let (mut y, w) = (10.0, 10.0);
    let (mut ys, mut us) = (Vec::new(), Vec::new());
    for k in 0..n {
        let u = c.control(w, y).unwrap().clamp(-1e6, 1e6);
        c.applied(u);
        ys.push(y);
        us.push(u);
        y = plant(k, y, u);
    }
    (ys, us)
}

/// With a small deterministic disturbance (so an unstable loop moves).
fn plant(k: usize, y: f64, u: f64) -> f64 {
    0.9 * y + 0.1 * u + 0.01 * (k as f64).sin()
}

fn pi() -> Pi {
    Pi::builder(1.0, 1.0, 0.1).bias(10.0).build().unwrap()
}

/// The held-measurement alarm is off: the noise-free plant at its
/// equilibrium (y = u = 10, sin 0 = 0) repeats its first output exactly,
/// which the alarm would take for a stuck sensor; these tests are about
/// the band alarm and the model check.
fn config() -> SupervisorConfig {
    SupervisorConfig {
        band_time: 1.0,
        return_time: 3.0,
        held_alarm: 0,
        ..SupervisorConfig::new(0.1, 1.0)
    }
}

#[test]
fn an_unstable_law_is_handed_over_and_taken_back_without_a_bump() {
    // The gain −25 makes the loop unstable (pole 0.9 + 2.5 = 3.4) from
    // sample 100 to 160.
    let (y_bare, _) = run(Scripted::new(-25.0, 100, 160), 300);
    assert!(
        y_bare.iter().any(|y| (y - 10.0).abs() > 1e3),
        "the bare loop diverges"
    );
    let sup = Supervised::new(Scripted::new(-25.0, 100, 160), pi(), config(), 10.0).unwrap();
    let mut sup = sup;
    let (mut y, w) = (10.0, 10.0);
    let mut us = Vec::new();
    let mut states = Vec::new();
    for k in 0..300 {
        let u = sup.control(w, y).unwrap();
        sup.applied(u);
        us.push(u);
        states.push(sup.state());
        y = plant(k, y, u);
    }
    assert!((y - w).abs() < 0.1, "recovered: {y}");
    let counts = sup.counts();
    assert_eq!(counts.switches, 2, "{counts:?}");
    assert!(counts.band_alarms >= 1, "{counts:?}");
    assert_eq!(sup.state(), SupervisorState::Adaptive);
    // Bumpless: at each switch |Δu| is within the largest step-to-step
    // change of the adaptive law in its normal stretch (before sample
    // 100) plus a margin of 0.5 (the new law's own first move).
    let normal = us[1..100]
        .windows(2)
        .map(|p| (p[1] - p[0]).abs())
        .fold(0.0, f64::max);
    for k in 1..300 {
        if states[k] != states[k - 1] {
            let jump = (us[k] - us[k - 1]).abs();
            assert!(jump <= normal + 0.5, "switch at {k}: |Δu| = {jump}");
        }
    }
}

#[test]
fn a_bad_estimate_is_refused_and_counted() {
    let mut law = Scripted::new(2.0, 50, 80);
    law.bad_theta = Some([-0.9, -0.1]); // wrong sign of b0
    let check = ModelCheck::new().b0_sign(1.0);
    let sup = Supervised::new(law, pi(), config(), 10.0)
        .unwrap()
        .with_model_check(check, 1, 1, 0.1);
    let mut sup = sup;
    let mut backup_at_60 = false;
    let mut y = 10.0;
    for k in 0..200 {
        let u = sup.control(10.0, y).unwrap();
        sup.applied(u);
        if k == 60 {
            backup_at_60 =
                sup.state() == SupervisorState::Backup && sup.health().contains(Health::FALLBACK);
        }
        y = plant(k, y, u);
    }
    assert!(backup_at_60);
    assert_eq!(
        sup.counts().models_rejected,
        1,
        "checked once: θ̂ did not move again"
    );
    assert_eq!(sup.state(), SupervisorState::Adaptive);
}

/// `Supervised` forwards the prediction and the update weight to the
/// adaptive law (a forwarder that fell back to the defaults would give
/// `None` and `false`).
#[test]
fn the_prediction_and_the_weight_are_forwarded() {
    struct Predicts(f64, Option<f64>, f64);
    impl Controller for Predicts {
        type Error = RegulatorError;
        fn control(&mut self, _: f64, _: f64) -> Result<f64, RegulatorError> {
            Ok(0.0)
        }
        fn applied(&mut self, _: f64) {}
        fn predicted_measurement(&mut self) -> Option<f64> {
            Some(self.0)
        }
        fn weight_next_update(&mut self, w: f64) -> bool {
            self.1 = Some(w);
            true
        }
        fn measured_disturbances(&mut self, v: &[f64]) {
            self.2 = v[0];
        }
        fn revise_measurement(&mut self, lag: usize, y: f64) -> bool {
            self.0 = y + lag as f64;
            true
        }
        fn measured_input(&mut self, u: f64) -> bool {
            self.1 = Some(u);
            true
        }
    }
    let mut sup = Supervised::new(Predicts(3.5, None, 0.0), pi(), config(), 10.0).unwrap();
    assert_eq!(sup.predicted_measurement(), Some(3.5));
    assert!(sup.weight_next_update(0.25));
    assert_eq!(sup.adaptive().1, Some(0.25));
    sup.measured_disturbances(&[7.5]);
    assert_eq!(
        sup.adaptive().2,
        7.5,
        "measured_disturbances was not forwarded"
    );
    assert!(sup.revise_measurement(2, 7.0));
    assert_eq!(sup.adaptive().0, 9.0);
    assert!(sup.measured_input(11.0));
    assert_eq!(sup.adaptive().1, Some(11.0));
    // the backup is told too (the PI ignores it)
    let mut twice = Supervised::new(pi(), Predicts(0.0, None, 0.0), config(), 10.0).unwrap();
    assert!(twice.measured_input(12.0));
    assert_eq!(twice.backup().1, Some(12.0));
}

#[test]
fn a_non_finite_command_switches_at_once() {
    let mut law = Scripted::new(2.0, 50, 1000);
    law.nan = true;
    let mut sup = Supervised::new(law, pi(), config(), 10.0).unwrap();
    let mut y = 10.0;
    for k in 0..100 {
        let u = sup.control(10.0, y).unwrap();
        assert!(u.is_finite(), "k = {k}");
        sup.applied(u);
        if k == 49 {
            assert_eq!(sup.state(), SupervisorState::Backup);
        }
        y = plant(k, y, u);
    }
    assert!(sup.counts().non_finite_alarms >= 50);
    assert!((y - 10.0).abs() < 0.5);
    assert!(Supervised::new(pi(), pi(), SupervisorConfig::new(0.0, 1.0), 0.0).is_err());
}
