//! The adaptation study's unit tests.

use super::*;
use super::{measure::*, scenarios::*, verdict::*};
use selftune_sim::scenario::AdaptationKind;
use selftune_sim::{LoopMetrics, MetricsConfig};

#[test]
fn every_study_makes_the_scenario_it_states() {
    let plan = Plan::new(false, 2);
    for study in Study::ALL {
        for arm in [Arm::Adaptive, Arm::Frozen] {
            let s = scenarios::regulator(&plan, study, arm, 4).expect("edited");
            let src = s.to_toml();
            assert_eq!(Scenario::from_toml(&src).as_ref(), Ok(&s), "{src}");
            let r = s.controller.regulator().expect("a regulator");
            assert_eq!(
                r.adaptation == Some(AdaptationKind::Frozen),
                arm == Arm::Frozen
            );
            assert_eq!(
                s.identification.is_none(),
                study == Study::ColdStart,
                "{src}"
            );
            assert_eq!(
                s.estimator.as_ref().and_then(|e| match &e.method {
                    selftune_sim::scenario::EstimatorMethod::Rls(r) => r.p0,
                    _ => None,
                }),
                (study == Study::ColdStart).then(cold_p0)
            );
            let d = DriftPlan::of(&plan);
            if study == Study::Drift {
                assert_eq!(s.simulation.duration, 120.0);
                // The resistance ramp and the torque steps at 5, 25, …, 105 s.
                assert_eq!(s.events.len(), 1 + 6);
                assert_eq!(d.steps()[1], (25.0, 1.0 / 1.1));
            } else {
                assert_eq!(s.simulation.duration, plan.duration);
                assert_eq!(s.events.len(), 1);
            }
        }
        let pi = PiGains { kp: 0.7, ti: 0.1 };
        let s = scenarios::pi(&plan, study, pi, 4).checked().expect("valid");
        assert!(s.controller.regulator().is_none());
        assert_eq!(s.simulation.seed, 4);
    }
    let s = wrong_machine_scenario(&plan, 3)
        .expect("edited")
        .checked()
        .expect("valid");
    let p = DwigParameters::default();
    assert_eq!(s.plant.parameter("inertia"), Some(2.0 * p.inertia));
    assert_eq!(s.plant.parameter("r1"), Some(1.5 * p.r1));
    assert_eq!(
        s.plant.parameter("consumer_resistance"),
        Some(0.7 * p.consumer_resistance)
    );
}

/// An ARX plant's own model, frozen, predicts its incremental output
/// exactly (the input noise is known to the regulator): ε ≡ 0. A wrong b₀
/// does not.
#[test]
fn the_prediction_error_of_the_true_model_is_zero() {
    let run = |theta0: &str| {
        let src = format!(
            "[simulation]\nduration = 3.0\nsample_time = 0.01\nseed = 3\n\n\
             [plant]\nmodel = \"arx\"\na = [-1.2, 0.5]\nb = [0.4, 0.2]\n\n\
             [controller]\nkind = \"gmv\"\ncontrol_penalty = 0.5\nvariables = \"deviation\"\nincremental = true\nadaptation = \"frozen\"\n\n\
             [estimator]\nkind = \"rls\"\nna = 2\nnb = 2\ntheta0 = {theta0}\n\n\
             [noise]\nvariance = 0.01\nentry = \"input\"\n"
        );
        let s = Scenario::from_toml(&src).unwrap_or_else(|e| panic!("{e}\n{src}"));
        let r = s.simulation(None).expect("built").run().expect("ran");
        let e = prediction_errors(&r.trace, 2, 2);
        let finite: Vec<f64> = e.iter().copied().filter(|v| v.is_finite()).collect();
        assert!(finite.len() > 290, "{}", finite.len());
        assert!(
            r.trace.input.iter().any(|u| u.abs() > 0.05),
            "the loop is excited"
        );
        finite.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    };
    assert!(run("[-1.2, 0.5, 0.4, 0.2]") < 1e-12);
    assert!(run("[-1.2, 0.5, 0.6, 0.2]") > 1e-3);
}

#[test]
fn windows_and_first_times_match_a_direct_computation() {
    let e = [f64::NAN, 1.0, 2.0, 3.0, 1.0];
    let ms = windowed_mean_square(&e, 2);
    assert!(ms[0].is_nan() && ms[1].is_nan());
    assert_eq!(&ms[2..], &[2.5, 6.5, 5.0]);
    let time = [0.0, 1.0, 2.0, 3.0, 4.0];
    // Within 10 % of 4.8: ≤ 5.28 → t = 2 (2.5); from 3 on: t = 4 (5.0).
    assert_eq!(time_within(&time, &ms, 4.8, 0.1, 0.0, 5.0), Some(2.0));
    assert_eq!(time_within(&time, &ms, 4.8, 0.1, 3.0, 5.0), Some(4.0));
    assert_eq!(time_within(&time, &ms, 4.8, 0.1, 3.0, 4.0), None);
    assert_eq!(mean_square(&time, &e, 0.0, 3.0), 2.5);
}

fn measured(seed: u64, value: f64) -> Measured {
    let mut t = Trace::default();
    t.time = vec![0.0, 0.5, 1.0];
    t.reference = vec![0.0; 3];
    t.output = vec![0.0; 3];
    t.measurement = vec![0.0; 3];
    t.command = vec![0.0; 3];
    t.input = vec![0.0; 3];
    let mut metrics = LoopMetrics::compute(
        &t,
        MetricsConfig {
            from: 0.0,
            band_absolute: 1.0,
            band_fraction: 0.5,
            open_loop_deviation: None,
            steady_window: 0.5,
        },
    );
    metrics.ise = value;
    Measured {
        seed,
        outcome: Outcome {
            seed,
            termination: String::new(),
            finished: true,
            metrics,
            peak_since_close: 0.0,
            max_input_since_close: 0.0,
            ise_since_close: 0.0,
            trace_p_close: None,
            trace_p_max: None,
            burst: false,
            model_final: None,
        },
        ise_before_step: value,
        iae: vec![1.0, value],
        pe_before_step: None,
        pe_windowed: None,
        time: t.time.clone(),
        output: t.output,
    }
}

fn arms(adaptive: f64, frozen: f64, pi: f64) -> [Vec<Measured>; 3] {
    [adaptive, frozen, pi].map(|v| {
        (1..=5)
            .map(|s| measured(s, v * (1.0 + 0.01 * s as f64)))
            .collect()
    })
}

fn verdict_of(study: Study, a: f64, f: f64, p: f64) -> Verdict {
    let r = arms(a, f, p);
    verdict(study, [&r[0], &r[1], &r[2]])
}

#[test]
fn a_verdict_flips_when_the_numbers_do() {
    for study in [Study::ColdStart, Study::WrongPrior, Study::Drift] {
        let pays = verdict_of(study, 0.5, 1.0, 2.0);
        assert!(
            matches!(pays.vs_frozen, Effect::Lower(x) if (x - 0.5).abs() < 1e-12),
            "{pays:?}"
        );
        assert_eq!(pays.better_seeds, 5);
        assert!(
            pays.text().contains("**adaptation pays**"),
            "{}",
            pays.text()
        );
        assert!(
            pays.text().contains("50.0 % lower than the frozen"),
            "{}",
            pays.text()
        );
        assert!(
            pays.text().contains("75.0 % lower than the PI"),
            "{}",
            pays.text()
        );
        let costs = verdict_of(study, 1.0, 0.5, 0.5);
        assert!(matches!(costs.vs_frozen, Effect::Higher(_)));
        assert_eq!(costs.better_seeds, 0);
        assert!(
            costs.text().contains("**adaptation costs**"),
            "{}",
            costs.text()
        );
        assert!(
            costs.text().contains("higher than the PI"),
            "{}",
            costs.text()
        );
        let same = verdict_of(study, 0.95, 1.0, 1.0);
        assert!(matches!(same.vs_frozen, Effect::Same(_)));
        assert!(same.text().contains("no difference"), "{}", same.text());
        // Just past the margin on either side.
        assert!(matches!(
            verdict_of(study, 0.89, 1.0, 1.0).vs_frozen,
            Effect::Lower(_)
        ));
        assert!(matches!(
            verdict_of(study, 1.11, 1.0, 1.0).vs_frozen,
            Effect::Higher(_)
        ));
    }
    // Nominal: coincide within 1 %, not at 2 %.
    let same = verdict_of(Study::Nominal, 1.005, 1.0, 3.0);
    assert!(
        same.text().contains("**adaptive and frozen coincide**"),
        "{}",
        same.text()
    );
    let apart = verdict_of(Study::Nominal, 1.02, 1.0, 3.0);
    assert!(
        apart.text().contains("**adaptation costs**"),
        "{}",
        apart.text()
    );
    let apart = verdict_of(Study::Nominal, 0.98, 1.0, 3.0);
    assert!(
        apart.text().contains("**adaptation pays**"),
        "{}",
        apart.text()
    );
    assert_eq!(effect(None, Some(1.0), 0.1), Effect::Undefined);
    assert_eq!(
        effect(Some(1.0), Some(f64::INFINITY), 0.1),
        Effect::Undefined
    );
    assert_eq!(effect(Some(0.0), Some(0.0), 0.1), Effect::Same(0.0));
}
