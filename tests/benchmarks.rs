//! The benchmarks of `examples/benchmarks/` (docs/benchmarks.md): each file
//! runs through the library and the prediction the docs state for it is
//! asserted, over several seeds.

use selftune_control::analysis::{closed_loop_radius, rho_crit, RhoCrit, RhoCritOptions};
use selftune_core::{ArxOrders, ArxParameters};
use selftune_sim::scenario::{ControllerLaw, Scenario, ScenarioRun};

const SEEDS: [u64; 5] = [1, 2, 3, 4, 5];

fn load(name: &str) -> Scenario {
    let path = format!(
        "{}/../../examples/benchmarks/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    let src = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    Scenario::from_toml(&src).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn run(s: &Scenario, seed: u64) -> ScenarioRun {
    let r = s.with_seed(seed).run().unwrap();
    assert!(r.result.termination.is_finished(), "seed {seed}");
    r
}

/// The second half of a series.
fn late(v: &[f64]) -> &[f64] {
    &v[v.len() / 2..]
}

/// The fraction of `u` on a limit of `[lo, hi]`.
fn on_limit(u: &[f64], (lo, hi): (f64, f64)) -> f64 {
    let n = u.iter().filter(|&&v| v <= lo || v >= hi).count();
    n as f64 / u.len() as f64
}

const NMP_LIMITS: (f64, f64) = (-10.0, 10.0);

#[test]
fn non_minimum_phase_rho_crit_of_the_true_plant_is_two_thirds() {
    // The independent reference: (1 + ρ) z + (2 − 0.5 ρ) has its root inside
    // the unit circle iff |2 − 0.5ρ| < 1 + ρ, i.e. ρ > 2/3.
    let o = ArxOrders::new(1, 2, 1).unwrap();
    let truth = ArxParameters::new(o, &[-0.5, 1.0, 2.0]).unwrap();
    let r = rho_crit(&truth, &RhoCritOptions::default()).unwrap();
    assert!((r.value() - 2.0 / 3.0).abs() < 1e-5);
}

#[test]
fn non_minimum_phase_minimum_variance_is_unstable() {
    let s = load("nmp_mv.toml");
    for seed in SEEDS {
        let r = run(&s, seed);
        let t = &r.result.trace;
        // "Unstable" with actuator limits: the input sits on a limit for most
        // of the second half (here: at least 90 % of it) and the output swings
        // far from the reference.
        let frac = on_limit(late(&t.input), NMP_LIMITS);
        assert!(frac >= 0.9, "seed {seed}: on a limit {frac}");
        let peak = late(&t.output).iter().fold(0.0_f64, |m, y| m.max(y.abs()));
        assert!(peak > 3.0, "seed {seed}: peak |y| {peak}");
    }
}

#[test]
fn non_minimum_phase_gmv_above_the_estimated_rho_crit_is_stable() {
    let s = load("nmp_gmv.toml");
    let ControllerLaw::Gmv { law, .. } = &s.controller.law else {
        panic!("a gmv benchmark")
    };
    let rho = law.control_penalty.unwrap();
    for seed in SEEDS {
        let r = run(&s, seed);
        let theta = &r.identification.as_ref().unwrap().theta;
        let o = ArxOrders::new(1, 2, 1).unwrap();
        let model = ArxParameters::new(o, theta).unwrap();
        let estimate = rho_crit(&model, &RhoCritOptions::default()).unwrap();
        assert!(
            !matches!(estimate, RhoCrit::Infinite(_)),
            "seed {seed}: a stable model has a finite ρ_crit"
        );
        let crit = estimate.value();
        // The file's ρ is above the estimated ρ_crit (near 2/3) with margin.
        assert!(rho > 1.5 * crit, "seed {seed}: ρ {rho}, ρ_crit {crit}");
        assert!((crit - 2.0 / 3.0).abs() < 0.1, "seed {seed}: ρ_crit {crit}");
        assert!(closed_loop_radius(&theta[..1], &theta[1..], rho).unwrap() < 0.9);
        let t = &r.result.trace;
        assert_eq!(on_limit(&t.input, NMP_LIMITS), 0.0, "seed {seed}");
        let peak = late(&t.output).iter().fold(0.0_f64, |m, y| m.max(y.abs()));
        assert!(peak < 1.5, "seed {seed}: peak |y| {peak}");
    }
}

#[test]
fn non_minimum_phase_pole_placement_is_stable_and_tracks() {
    let s = load("nmp_pp.toml");
    for seed in SEEDS {
        let r = run(&s, seed);
        let t = &r.result.trace;
        assert_eq!(on_limit(&t.input, NMP_LIMITS), 0.0, "seed {seed}");
        let y = late(&t.output);
        let mean = y.iter().sum::<f64>() / y.len() as f64;
        assert!((mean - 1.0).abs() < 0.02, "seed {seed}: mean y {mean}");
        let peak = y.iter().fold(0.0_f64, |m, v| m.max((v - 1.0).abs()));
        assert!(peak < 0.2, "seed {seed}: peak |y − w| {peak}");
    }
}
