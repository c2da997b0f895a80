//! The supervisor's outlier gate (issue 29 §1) on a known ARX plant loop:
//! the regulator's one-step prediction against a hand computation, and a
//! 20-unit measurement spike that moves the input by no more than a normal
//! sample-to-sample change (it moves the bare loop's input by far more).

use selftune::control::supervisor::{GateConfig, Supervised, SupervisorConfig};
use selftune::control::{Gmv, Pi, SelfTuningRegulator, UStar};
use selftune::core::{ArxOrders, Controller, Health, OperatingPoint, Plant};
use selftune::plants::ArxPlant;
use selftune::rls::Rls;

/// `y_t = 0.8 y_{t−1} + 0.5 u_{t−1} + e_t`, σ = 0.01, Ts = 1.
fn plant(seed: u64) -> ArxPlant {
    let orders = ArxOrders::new(1, 1, 1).unwrap();
    ArxPlant::new(orders, &[-0.8, 0.5], 1.0)
        .unwrap()
        .with_noise(0.01, seed)
        .unwrap()
}

fn regulator() -> SelfTuningRegulator<Rls<f64>, Gmv<f64>> {
    regulator_from(&[-0.7, 0.4])
}

/// The regulator starting from `theta0`.
fn regulator_from(theta0: &[f64]) -> SelfTuningRegulator<Rls<f64>, Gmv<f64>> {
    let orders = ArxOrders::new(1, 1, 1).unwrap();
    let est = Rls::builder(2)
        .initial_parameters(theta0)
        .initial_covariance_scalar(10.0)
        .forgetting_factor(0.99)
        .build()
        .unwrap();
    let law = Gmv::builder()
        .control_penalty(0.1)
        .u_star(UStar::Model)
        .build()
        .unwrap();
    SelfTuningRegulator::builder(orders, est, law)
        .operating_point(OperatingPoint::new(0.0, 0.0).unwrap())
        .initial_output(0.0)
        .build()
        .unwrap()
}

/// Runs `c` for `n` samples with `w = 1` (a square wave of period 400 from
/// sample 0) and a spike of `spike` added to the measurement at sample `at`;
/// returns the inputs.
fn run(c: &mut impl Controller, n: usize, at: usize, spike: f64) -> Vec<f64> {
    let mut p = plant(3);
    let mut us = Vec::with_capacity(n);
    for k in 0..n {
        let w = if (k / 200) % 2 == 0 { 1.0 } else { 0.5 };
        let y = p.output() + if k == at { spike } else { 0.0 };
        let u = c.control(w, y).unwrap();
        c.applied(u);
        us.push(u);
        p.step(u, 1.0).unwrap();
    }
    us
}

fn supervised() -> Supervised<SelfTuningRegulator<Rls<f64>, Gmv<f64>>, Pi> {
    let pi = Pi::builder(0.5, 2.0, 1.0).build().unwrap();
    let config = SupervisorConfig {
        gate: Some(Default::default()),
        ..SupervisorConfig::new(1.0, 10.0)
    };
    Supervised::new(regulator(), pi, config, 0.0).unwrap()
}

/// The largest `|Δu|` over `range` away from the reference steps.
fn normal_change(us: &[f64], range: core::ops::Range<usize>) -> f64 {
    range
        .filter(|k| k % 200 > 5)
        .map(|k| (us[k] - us[k - 1]).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_spike_moves_the_input_no_more_than_a_normal_sample_to_sample_change() {
    let (n, at) = (1500, 1290);
    let mut sup = supervised();
    let us = run(&mut sup, n, at, 20.0);
    let normal = normal_change(&us, 1000..at);
    let spike_move = (at..at + 3)
        .map(|k| (us[k] - us[k - 1]).abs())
        .fold(0.0, f64::max);
    eprintln!("spike: supervised |Δu| {spike_move}, normal {normal}");
    assert!(
        spike_move <= normal,
        "supervised: |Δu| = {spike_move} at the spike, normal {normal}"
    );
    assert_eq!(sup.counts().outliers_gated, 1, "{:?}", sup.counts());
    assert_eq!(sup.counts().switches, 0, "{:?}", sup.counts());
    // the bare regulator answers the spike with a large move
    let mut bare = regulator();
    let us = run(&mut bare, n, at, 20.0);
    let bare_move = (at..at + 3)
        .map(|k| (us[k] - us[k - 1]).abs())
        .fold(0.0, f64::max);
    eprintln!("spike: bare |Δu| {bare_move}");
    assert!(
        bare_move > 10.0 * normal,
        "bare: {bare_move}, normal {normal}"
    );
}

#[test]
fn the_gated_sample_is_flagged_and_the_estimate_does_not_move() {
    let at = 1290;
    let mut sup = supervised();
    let _ = run(&mut sup, at, usize::MAX, 0.0);
    let before = sup.estimates().to_vec();
    let y = 20.0 + sup.predicted_measurement().unwrap();
    let u = sup.control(1.0, y).unwrap();
    sup.applied(u);
    assert!(sup.health().contains(Health::OUTLIER_GATED));
    assert_eq!(sup.estimates(), &before[..], "the update was skipped");
}

/// The regulator's prediction is `φᵀθ̂` of its history, computed here by
/// hand for ARX(1, 1): `ŷ_t = −a₁ y_{t−1} + b₀ u_{t−1}`.
#[test]
fn the_prediction_is_phi_transpose_theta() {
    let mut reg = regulator();
    let mut p = plant(5);
    let (mut y_prev, mut u_prev) = (0.0, 0.0);
    for k in 0..50 {
        let y = p.output();
        if k > 1 {
            let th = reg.estimates().to_vec();
            let by_hand = -th[0] * y_prev + th[1] * u_prev;
            let predicted = reg.predicted_measurement().unwrap();
            assert!((predicted - by_hand).abs() < 1e-12, "k = {k}");
            // and the a-priori error of the update that follows is y − ŷ
            let u = reg.control(1.0, y).unwrap();
            let e = reg.estimator_diagnostics().unwrap().a_priori_error;
            assert!((e - (y - predicted)).abs() < 1e-12, "k = {k}");
            reg.applied(u);
            p.step(u, 1.0).unwrap();
            (y_prev, u_prev) = (y, u);
            continue;
        }
        let u = reg.control(1.0, y).unwrap();
        reg.applied(u);
        p.step(u, 1.0).unwrap();
        (y_prev, u_prev) = (y, u);
    }
}

/// A lasting change (the measurement steps by +3 and stays): the gate
/// replaces its first sample by the prediction, the second outlier of the
/// run passes and the gated measurement goes back into the regulator's
/// history. Checked through the prediction of an ARX(2, 1) regulator, whose
/// `ŷ_t = −a₁ y_{t−1} − a₂ y_{t−2} + b₀ u_{t−1}` reads the gated sample at
/// lag 2: computed by hand from the measurements, not from the history.
#[test]
fn a_lasting_change_puts_the_gated_measurement_back() {
    let orders = ArxOrders::new(2, 1, 1).unwrap();
    let est = Rls::builder(3)
        .initial_parameters(&[-0.7, 0.0, 0.4])
        .initial_covariance_scalar(10.0)
        .forgetting_factor(0.99)
        .build()
        .unwrap();
    let law = Gmv::builder()
        .control_penalty(0.1)
        .u_star(UStar::Model)
        .build()
        .unwrap();
    let reg = SelfTuningRegulator::builder(orders, est, law)
        .operating_point(OperatingPoint::new(0.0, 0.0).unwrap())
        .initial_output(0.0)
        .build()
        .unwrap();
    let pi = Pi::builder(0.5, 2.0, 1.0).build().unwrap();
    let config = SupervisorConfig {
        gate: Some(GateConfig {
            restore: true,
            ..GateConfig::default()
        }),
        ..SupervisorConfig::new(1.0, 10.0)
    };
    let mut sup = Supervised::new(reg, pi, config, 0.0).unwrap();
    let mut p = plant(7);
    let at = 900;
    let (mut ys, mut us): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
    for k in 0..at + 3 {
        let y = p.output() + if k >= at { 3.0 } else { 0.0 };
        if k == at + 2 {
            // ŷ_{at+2} by hand, from the measurements themselves
            let th = sup.estimates().to_vec();
            let by_hand = -th[0] * ys[at + 1] - th[1] * ys[at] + th[2] * us[at + 1];
            let predicted = sup.predicted_measurement().unwrap();
            assert!(
                (predicted - by_hand).abs() < 1e-9,
                "ŷ = {predicted}, by hand {by_hand}: the gated sample stayed a prediction"
            );
        }
        let u = sup.control(1.0, y).unwrap();
        if k == at {
            assert!(
                sup.health().contains(Health::OUTLIER_GATED),
                "the step's first sample is gated"
            );
        }
        sup.applied(u);
        ys.push(y);
        us.push(u);
        p.step(u, 1.0).unwrap();
    }
    assert_eq!(sup.counts().outliers_gated, 1, "{:?}", sup.counts());
    assert_eq!(sup.counts().outliers_restored, 1, "{:?}", sup.counts());
}

/// An isolated spike is not put back: its run ends with one outlier.
#[test]
fn an_isolated_spike_stays_replaced() {
    let mut sup = supervised();
    let _ = run(&mut sup, 1500, 1290, 20.0);
    assert_eq!(sup.counts().outliers_gated, 1, "{:?}", sup.counts());
    assert_eq!(sup.counts().outliers_restored, 0, "{:?}", sup.counts());
}

/// The supervisor of a regulator that starts from the plant's θ (an
/// identified model, as the DWIG campaign's pre-run gives), with the gate
/// confirmed by `outputs[1]` (`confirm = 1 << 1`) or (`confirm = 0`) on the
/// prediction error alone, or (`None`) without a gate. The gate knows no
/// cause of a prediction error but the channels: with a model still far
/// from the plant, a reference step's errors are unconfirmed outliers too
/// (`docs/control.md`).
fn identified(gate: Option<u32>) -> Supervised<SelfTuningRegulator<Rls<f64>, Gmv<f64>>, Pi> {
    let pi = Pi::builder(0.5, 2.0, 1.0).build().unwrap();
    let config = SupervisorConfig {
        gate: gate.map(|confirm| GateConfig {
            confirm,
            ..GateConfig::default()
        }),
        ..SupervisorConfig::new(1.0, 10.0)
    };
    Supervised::new(regulator_from(&[-0.8, 0.5]), pi, config, 0.0).unwrap()
}

fn confirmed() -> Supervised<SelfTuningRegulator<Rls<f64>, Gmv<f64>>, Pi> {
    identified(Some(1 << 1))
}

/// Runs `c` through `control_with_outputs` with `w = 0` for 200 samples
/// (the loop at its operating point while the supervisor learns its floor,
/// as the DWIG loop is when it closes), then `1`/`0.5` (the square wave of
/// [`run`]), and the outputs `[y_measured, x]`: from sample `step_at`
/// on the plant's output is `step` higher (a load step) and the channel `x`,
/// a load sensor, reads it (plus its own small noise, `0.01·sin k`); at
/// sample `spike_at` the measurement alone gets `spike`. Returns the inputs.
fn run_with_channel(
    c: &mut impl Controller,
    n: usize,
    spike_at: usize,
    spike: f64,
    step_at: usize,
    step: f64,
) -> Vec<f64> {
    let mut p = plant(3);
    let mut us = Vec::with_capacity(n);
    for k in 0..n {
        let w = match k {
            0..200 => 0.0,
            _ if (k / 200) % 2 == 0 => 1.0,
            _ => 0.5,
        };
        let load = if k >= step_at { step } else { 0.0 };
        let y = p.output() + load + if k == spike_at { spike } else { 0.0 };
        let x = load + 0.01 * (k as f64).sin();
        let u = c.control_with_outputs(w, y, &[y, x]).unwrap();
        c.applied(u);
        us.push(u);
        p.step(u, 1.0).unwrap();
    }
    us
}

/// Issue 29 §1 with confirmation: a +20 spike no channel sees moves the
/// input by no more than a normal sample-to-sample change.
#[test]
fn with_confirmation_a_spike_moves_the_input_no_more_than_a_normal_change() {
    let (n, at) = (1500, 1290);
    let mut sup = confirmed();
    let us = run_with_channel(&mut sup, n, at, 20.0, usize::MAX, 0.0);
    let normal = normal_change(&us, 1000..at);
    let spike_move = (at..at + 3)
        .map(|k| (us[k] - us[k - 1]).abs())
        .fold(0.0, f64::max);
    assert!(
        spike_move <= normal,
        "|Δu| = {spike_move} at the spike, normal {normal}"
    );
    let counts = sup.counts();
    assert_eq!(
        (
            counts.outliers_gated,
            counts.outliers_confirmed,
            counts.switches
        ),
        (1, 0, 0),
        "{counts:?}"
    );
}

/// A real step the channel sees is answered in the same sample as without
/// the gate: the inputs agree to the bit up to and including the step's
/// first sample (the gate without confirmation holds that sample back).
#[test]
fn with_confirmation_a_real_step_is_answered_at_once() {
    let at = 1290;
    let mut bare = identified(None);
    let reference = run_with_channel(&mut bare, at + 1, usize::MAX, 0.0, at, 3.0);
    let mut sup = confirmed();
    let us = run_with_channel(&mut sup, at + 1, usize::MAX, 0.0, at, 3.0);
    assert_eq!(sup.counts().outliers_gated, 0, "{:?}", sup.counts());
    assert_eq!(sup.counts().outliers_confirmed, 1, "{:?}", sup.counts());
    for k in 0..=at {
        assert_eq!(
            us[k].to_bits(),
            reference[k].to_bits(),
            "sample {k}: {} against {}",
            us[k],
            reference[k]
        );
    }
    // without a confirmation channel the gate holds the step's first sample
    let mut unconfirmed = identified(Some(0));
    let held = run_with_channel(&mut unconfirmed, at + 1, usize::MAX, 0.0, at, 3.0);
    assert_eq!(unconfirmed.counts().outliers_gated, 1);
    assert_ne!(held[at].to_bits(), reference[at].to_bits());
}
