//! The fault campaign on a plant and controllers of the caller's own: a
//! discrete ARX plant `y_{t+1} = 0.9 y_t + 0.1 u_t` (static gain 1) under a
//! PI and a pole-placement self-tuner, with no fault and with a sensor bias.

use std::sync::Arc;

use selftune_studies::faults::{Campaign, Controller, Criteria, FaultCase, Plant, RunOutcome};
use selftune_studies::Silent;

const BIAS: f64 = 0.5;
const FROM: f64 = 10.0;

/// The fault-free scenario: the ARX plant, a little output noise, a PI
/// (integral action) holding w = 1.
fn arx_pi(seed: u64, _plant_step: f64) -> String {
    format!(
        "[simulation]\nduration = 30.0\nsample_time = 0.1\nseed = {seed}\n\n\
         [plant]\nmodel = \"arx\"\na = [-0.9]\nb = [0.1]\nnoise_variance = 1e-4\ninitial_input = 1.0\n\n\
         [controller]\nkind = \"pi\"\nkp = 5.0\nti = 0.5555555555555556\nreference = 1.0\nlimits = [-10.0, 10.0]\n\n"
    )
}

/// The self-tuner: pole placement on an RLS estimate, from an identification pre-run.
fn self_tuner(base: &str) -> String {
    let at = base
        .find("[controller]")
        .expect("the base has a controller");
    format!(
        "{}[controller]\nkind = \"pole-placement\"\npoles = [0.7, 0.7]\nreference = 1.0\nlimits = [-10.0, 10.0]\n\n\
         [estimator]\nkind = \"rls\"\nna = 1\nnb = 1\nforgetting_factor = 0.95\n\n\
         [identification]\nduration = 5.0\namplitude = 0.5\nhold = 0.1\n\n",
        &base[..at]
    )
}

fn campaign() -> Campaign {
    let mut bias = FaultCase::new(
        "sensor-bias",
        "sensor bias +0.5 from 10 s",
        format!("[[fault]]\nkind = \"sensor-bias\"\nfrom = {FROM:?}\nbias = {BIAS:?}\n"),
        FROM,
        1e-4,
    );
    bias.detectable = false;
    Campaign {
        plant: Plant {
            scenario: Arc::new(arx_pi),
            input_range: (-10.0, 10.0),
        },
        controllers: vec![
            Controller::unchanged("pi", false),
            Controller {
                key: "self-tuner".into(),
                adaptive: true,
                scenario: Arc::new(self_tuner),
            },
        ],
        classes: vec![FaultCase::new("none", "no fault", "", FROM, 1e-4), bias],
        criteria: Criteria {
            input_range: (-10.0, 10.0),
            close: 0.0,
            fault_from: FROM,
            recovery_band: 0.2,
            recovery_time: 5.0,
            burst_threshold: 2.0,
            held_limit: 1.0,
        },
    }
}

fn of(runs: &[RunOutcome], fault: usize, controller: usize) -> Vec<&RunOutcome> {
    runs.iter()
        .filter(|r| r.fault == fault && r.controller == controller)
        .collect()
}

/// One outcome per (class, controller, seed) in that order; without a fault
/// both loops hold w = 1 and survive; with a sensor bias b the PI's integral
/// action drives the *measured* output to w, so the true output settles at
/// w − b: |y − w| → 0.5, outside the 0.2 band to the end (no recovery), and
/// an undetectable class is never survived.
#[test]
fn a_campaign_runs_on_an_arx_plant_with_a_pi_and_a_self_tuner() {
    let c = campaign();
    let seeds = [1, 2];
    let runs = c.run(&seeds, &Silent).expect("the campaign runs");
    assert_eq!(runs.len(), 2 * 2 * 2);
    let order: Vec<(usize, usize, u64)> = runs
        .iter()
        .map(|r| (r.fault, r.controller, r.seed))
        .collect();
    let want: Vec<(usize, usize, u64)> = (0..2)
        .flat_map(|f| (0..2).flat_map(move |l| seeds.map(move |s| (f, l, s))))
        .collect();
    assert_eq!(order, want);
    for l in 0..2 {
        for r in of(&runs, 0, l) {
            let f = &r.figures;
            assert!(f.finished && f.survived && f.criteria_met, "{l}: {f:?}");
            assert!(f.peak_deviation < 0.1, "{l}: {f:?}");
        }
    }
    for r in of(&runs, 1, 0) {
        let f = &r.figures;
        let tail = &r.deviation[r.deviation.len() - 50..];
        let mean = tail.iter().sum::<f64>() / tail.len() as f64;
        assert!(
            (mean + BIAS).abs() < 0.02,
            "the PI's true output settles at w − b: {mean}"
        );
        assert!(f.peak_deviation > 0.45 && f.peak_deviation < 0.6, "{f:?}");
        assert_eq!(f.recovery_time, None, "{f:?}");
        assert!(f.finished && !f.criteria_met && !f.survived, "{f:?}");
    }
    for r in of(&runs, 1, 1) {
        assert!(r.figures.finished && !r.figures.survived, "{:?}", r.figures);
    }
    // The scenario of a run is the controller's loop with the class's tables.
    let text = c.scenario(1, 1, 7);
    assert!(text.contains("kind = \"pole-placement\"") && text.contains("seed = 7"));
    assert!(text.ends_with(&c.classes[1].toml));
}

/// A controller that does not make a valid scenario is a typed error naming
/// the class, the controller and the seed.
#[test]
fn an_invalid_loop_is_an_error_naming_the_run() {
    let mut c = campaign();
    c.controllers = vec![Controller {
        key: "broken".into(),
        adaptive: false,
        scenario: Arc::new(|base| base.replace("kind = \"pi\"", "kind = \"no-such-law\"")),
    }];
    let e = c.run(&[3], &Silent).unwrap_err();
    let text = e.to_string();
    assert!(
        matches!(e, selftune_studies::StudyError::Scenario { .. })
            && text.starts_with("none / broken / seed 3: "),
        "{text}"
    );
}

/// The report's text describes the DWIG loop and compares its three
/// controllers: it refuses another campaign's outcomes (and writes nothing)
/// rather than mislabel them.
#[test]
fn the_dwig_report_refuses_another_campaign() {
    let c = campaign();
    let runs = c.run(&[1], &Silent).expect("the campaign runs");
    let dir = std::env::temp_dir().join(format!("selftune-studies-report-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let e = selftune_studies::faults::write_report(&dir, &c, &[1], &runs).unwrap_err();
    assert!(matches!(e, selftune_studies::StudyError::Options(_)), "{e}");
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
    let _ = std::fs::remove_dir_all(&dir);
}
