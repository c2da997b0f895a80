//! The scenario tests that run loops: frozen adaptation, ARMAX estimation
//! and its MV floor, and the later sections.

use super::*;

/// An ARX loop with a pre-run, forgetting (λ = 0.98, so P winds up) and a
/// load step: the frozen option against the tiny-P₀ trick.
const FROZEN_CASE: &str = r#"
[simulation]
duration = 20.0
sample_time = 0.01
seed = 3

[plant]
model = "arx"
a = [-1.5, 0.56]
b = [0.1, 0.06]
noise_variance = 1e-4
initial_input = 1.0

[controller]
kind = "gmv"
control_penalty = 0.05
reference = 1.5
ADAPTATION

[estimator]
kind = "rls"
na = 2
nb = 2
forgetting_factor = 0.98

[identification]
duration = 2.0
amplitude = 0.2
hold = 0.02
P0_SCALE

[[event]]
time = 1.0
signal = "offset"
value = 0.05
"#;

fn frozen_case(adaptation: &str, p0_scale: &str) -> ScenarioRun {
    let src = FROZEN_CASE
        .replace("ADAPTATION", adaptation)
        .replace("P0_SCALE", p0_scale);
    Scenario::from_toml(&src).unwrap().run().unwrap()
}

#[test]
fn adaptation_frozen_is_read_and_checked() {
    let s = Scenario::from_toml(
        &FROZEN_CASE
            .replace("ADAPTATION", "adaptation = \"frozen\"")
            .replace("P0_SCALE", ""),
    )
    .unwrap();
    assert_eq!(
        s.controller.regulator().and_then(|r| r.adaptation),
        Some(AdaptationKind::Frozen)
    );
    let e = err(&FROZEN_CASE
        .replace("ADAPTATION", "adaptation = \"off\"")
        .replace("P0_SCALE", ""));
    let msg = e.to_string();
    assert!(
        msg.contains("line 18") && msg.contains("controller.adaptation") && msg.contains("frozen"),
        "{msg}"
    );
}

#[test]
fn a_frozen_regulator_keeps_the_starting_model_exactly_unlike_a_tiny_p0() {
    let frozen = frozen_case("adaptation = \"frozen\"", "");
    let tiny = frozen_case("", "p0_scale = 1e-12");
    let adaptive = frozen_case("", "");
    let theta0 = &frozen.identification.as_ref().unwrap().theta;
    // The same pre-run (same seed) gives the same starting model to all three.
    assert_eq!(theta0, &tiny.identification.as_ref().unwrap().theta);
    assert_eq!(theta0, &adaptive.identification.as_ref().unwrap().theta);

    // Frozen: θ̂ and P never move, every sample says FROZEN.
    let ft = &frozen.result.trace;
    assert!(frozen.result.termination.is_finished());
    // `estimates[i]` is the series of parameter i.
    assert_eq!(ft.estimates.len(), theta0.len());
    for (series, th0) in ft.estimates.iter().zip(theta0) {
        assert_eq!(series.len(), ft.time.len());
        assert!(series.iter().all(|th| th == th0));
    }
    assert!(ft.trace_p.iter().all(|p| *p == ft.trace_p[0]));
    assert!(ft.health.iter().all(|h| h.contains(Health::FROZEN)));

    // The tiny-P₀ trick: θ̂ does move and P winds up under forgetting (by
    // λ⁻ᵗ ≈ e^40 over 2000 samples), so late in the run it is no longer frozen.
    let tt = &tiny.result.trace;
    assert!(tt.health.iter().all(|h| !h.contains(Health::FROZEN)));
    let moved = |t: &Trace| {
        t.estimates
            .iter()
            .zip(theta0)
            .flat_map(|(series, th0)| series.iter().map(move |a| (a - th0).abs()))
            .fold(0.0_f64, f64::max)
    };
    assert!(moved(tt) > 0.0);
    let (p_first, p_last) = (tt.trace_p[0].unwrap(), tt.trace_p.last().unwrap().unwrap());
    assert!(p_last > 1e6 * p_first, "trace(P) {p_first} -> {p_last}");
    // Early on (before P has grown) the two inputs coincide to the fifth digit…
    let early = 100; // 1 s
    let close = ft.input[..early]
        .iter()
        .zip(&tt.input[..early])
        .all(|(a, b)| (a - b).abs() <= 1e-5 * a.abs().max(1.0));
    assert!(close);
    // …and the full adaptive loop moves θ̂ far more than the trick.
    // …but by the end the wound-up P (trace 1e-15 → ~170 here) has made the
    // trick adaptive: θ̂ moves by a large fraction of the adaptive loop's
    // excursion (0.40 against 0.82 on this seed), where frozen moves by 0.
    assert!(moved(tt) > 0.2 * moved(&adaptive.result.trace));
    assert!(moved(&frozen.result.trace) == 0.0);
}

const ARMAX_PLANT: &str = "[simulation]\nduration = 20.0\nsample_time = 0.01\n\
[plant]\nmodel = \"armax\"\na = [-1.5, 0.7]\nb = [1.0, 0.5]\nc = [-0.5, 0.2]\n\
noise_variance = 0.01\nnoise_seed = 3\n";

/// The true θ of [`ARMAX_PLANT`]: `[a1, a2, b0, b1, c1, c2]`.
const ARMAX_THETA: [f64; 6] = [-1.5, 0.7, 1.0, 0.5, -0.5, 0.2];

/// The noise `e` of an [`ARMAX_PLANT`] run, recovered from its trace by the
/// plant's own equation written out here: `A y_k = B u_{k−1} + C e_k` gives
/// `e_k = y_k + a1 y_{k−1} + a2 y_{k−2} − b0 u_{k−1} − b1 u_{k−2} − c1 e_{k−1}
/// − c2 e_{k−2}` (zero history before the first sample).
fn armax_noise(trace: &Trace) -> Vec<f64> {
    let [a1, a2, b0, b1, c1, c2] = ARMAX_THETA;
    let (y, u) = (&trace.output, &trace.input);
    let at = |v: &[f64], k: usize, lag: usize| if k >= lag { v[k - lag] } else { 0.0 };
    let mut e = Vec::with_capacity(y.len());
    for k in 0..y.len() {
        let ek = y[k] + a1 * at(y, k, 1) + a2 * at(y, k, 2)
            - b0 * at(u, k, 1)
            - b1 * at(u, k, 2)
            - c1 * at(&e, k, 1)
            - c2 * at(&e, k, 2);
        e.push(ek);
    }
    e
}

/// ELS and RML with the MV law (its `Ĉ` from the estimator) on the ARMAX
/// plant `A = 1 − 1.5q⁻¹ + 0.7q⁻²`, `B = 1 + 0.5q⁻¹` (zero at −0.5),
/// `C = 1 − 0.5q⁻¹ + 0.2q⁻²`, `d = 1`, `σ² = 0.01`, regulated to 0, with a
/// ±0.5 PRBS on the input for the first 500 samples (without it `b̂ = 0`
/// holds the law and the loop stays open: `V ≈ 4.4` below) and `λ = 1`.
///
/// **The floor.** At `d = 1`, `C = A·1 + q⁻¹G` so the MV law gives `y_k = e_k`
/// exactly: the normalized variance `V = Σy²/Σe²` over samples
/// `1,000 … 6,000` (the noise recovered from the trace by [`armax_noise`],
/// so `V` has no sampling error of the noise's own) is 1 plus the excess of
/// the converging estimates, `≈ n/t` (Ljung's `p/N`: `6·ln 6/5,000 ≈ 0.002`
/// averaged over the window), plus the in-sample cross term `2Σeδ/Σe²`
/// (`δ` the excess, independent of `e_k`: standard deviation
/// `2√0.002/√5,000 ≈ 0.001`): `|V − 1| ≤ 0.005` (measured 1.0001 ELS,
/// 1.0003 RML). The recovered noise itself has the variance 0.01 within the
/// 4-sigma band `4·√(2/N)` of a sample variance.
///
/// **The estimates.** The last estimate vector (`estimates[j]` is parameter
/// `j`'s series) is within 0.05 of θ in every entry: about 4 standard
/// deviations of an ARMAX estimate from `N = 6,000` samples (`ĉ`'s is
/// `≈ √(1 − c²)/√N ≈ 0.013`); measured worst 0.034 (`ĉ1`, ELS).
#[test]
fn an_armax_scenario_runs_with_els_and_rml() {
    for kind in ["els", "rml"] {
        let src = format!(
            "{}[controller]\nkind = \"mv\"\n\
             [estimator]\nkind = \"{kind}\"\nna = 2\nnb = 2\nnc = 2\nforgetting_factor = 1.0\n\
             [prbs]\namplitude = 0.5\nhold = 0.01\nend = 5.0\n",
            ARMAX_PLANT.replace("duration = 20.0", "duration = 60.0")
        );
        let s = Scenario::from_toml(&src).unwrap();
        let e = s.estimator.as_ref().unwrap();
        assert_eq!((e.kind().to_string().as_str(), e.nc()), (kind, 2));
        let PlantSection::Armax(p) = &s.plant else {
            panic!("an ARMAX plant")
        };
        assert_eq!(p.c, [-0.5, 0.2]);
        let run = s.run().unwrap();
        let trace = &run.result.trace;
        let names = &trace.parameter_names;
        assert_eq!(names, &["a1", "a2", "b0", "b1", "c1", "c2"]);
        let noise = armax_noise(trace);
        let window = 1_000..trace.len();
        let n = window.len() as f64;
        let ee: f64 = noise[window.clone()].iter().map(|e| e * e).sum();
        let yy: f64 = trace.output[window].iter().map(|y| y * y).sum();
        assert!(
            (ee / n - 0.01).abs() <= 4.0 * (2.0 / n).sqrt() * 0.01,
            "{kind}: the recovered noise has variance {}",
            ee / n
        );
        let v = yy / ee;
        assert!((v - 1.0).abs() <= 0.005, "{kind}: V = Σy²/Σe² = {v}");
        let last: Vec<f64> = trace.estimates.iter().map(|s| *s.last().unwrap()).collect();
        for ((name, est), truth) in names.iter().zip(&last).zip(ARMAX_THETA) {
            assert!(
                (est - truth).abs() < 0.05,
                "{kind}: {name} = {est}, true {truth} (all: {last:?})"
            );
        }
    }
}

#[test]
fn armax_keys_are_checked_with_key_and_line() {
    let est = |body: &str| {
        format!("{ARMAX_PLANT}[controller]\nkind = \"mv\"\n[estimator]\nna = 2\nnb = 2\n{body}")
    };
    let e = err(&est("kind = \"els\"\nnc = 33\n"));
    assert_eq!((e.line, e.key.as_str()), (17, "estimator.nc"));
    assert!(e.message.contains("between 1 and 32"), "{e}");
    let e = err(&est("kind = \"rml\"\n"));
    assert_eq!(e.key, "estimator.nc");
    assert!(e.message.contains("required"), "{e}");
    let e = err(&est("kind = \"rls\"\nnc = 2\n"));
    assert_eq!((e.line, e.key.as_str()), (17, "estimator.nc"));
    assert!(e.message.contains("needs kind = \"els\" or \"rml\""), "{e}");
    let e = err(&est("nc = 2\n"));
    assert!(e.message.contains("kind `rls`"), "{e}");
    let e = err(&est("kind = \"els\"\nnc = 1\nstability_radius = 0.9\n"));
    assert_eq!(e.key, "estimator.stability_radius");
    let e = err(&est("kind = \"rml\"\nnc = 1\nstability_radius = 1.5\n"));
    assert!(e.message.contains("(0, 1]"), "{e}");
    let plant = |c: &str| {
        format!("[plant]\nmodel = \"armax\"\na = [-0.5]\nb = [1.0]\n{c}[controller]\nkind = \"open-loop\"\n")
    };
    let e = err(&plant(""));
    assert_eq!(e.key, "plant.c");
    let e = err(&plant("c = []\n"));
    assert_eq!((e.line, e.key.as_str()), (5, "plant.c"));
    assert!(e.message.contains("1 to 32"), "{e}");
}

#[test]
fn an_unstable_noise_polynomial_is_a_clear_error() {
    // C = 1 − 2.5 q⁻¹ + q⁻²: a root at z = 2
    let s = Scenario::from_toml(
        "[plant]\nmodel = \"armax\"\na = [-0.5]\nb = [1.0]\nc = [-2.5, 1.0]\n\
         [controller]\nkind = \"open-loop\"\n",
    )
    .unwrap();
    let e = s.run().unwrap_err();
    assert_eq!((e.line, e.key.as_str()), (5, "plant.c"));
    assert!(
        e.message.contains("every root inside the unit circle"),
        "{e}"
    );
}

/// θ₀ of an ARMAX estimator has `na + nb + nc` entries: the C part is read
/// and starts the estimate (a θ₀ of the ARX length is refused).
#[test]
fn an_armax_estimators_theta0_includes_c() {
    for kind in ["els", "rml"] {
        let src = |theta0: &str| {
            format!(
                "{ARMAX_PLANT}[controller]\nkind = \"mv\"\n[estimator]\nkind = \"{kind}\"\n\
                 na = 2\nnb = 2\nnc = 2\ntheta0 = {theta0}\n"
            )
        };
        let s = Scenario::from_toml(&src("[0.0, 0.0, 1.0, 0.0, 0.3, 0.0]")).unwrap();
        let run = s.run().unwrap();
        assert_eq!(
            run.result.trace.estimates[4][0], 0.3,
            "{kind}: ĉ1 starts at θ₀"
        );
        let e = err(&src("[0.0, 0.0, 1.0, 0.0]"));
        assert_eq!(e.key, "estimator.theta0", "{e}");
        assert!(e.message.contains("6 parameters"), "{e}");
    }
}

#[test]
fn covariance_guards_and_resets_are_read_and_refused_when_they_clash() {
    let rls = |keys: &str| format!("{MIN}[estimator]\nkind = \"rls\"\n{keys}");
    let s = Scenario::from_toml(&rls(
        "diagonal_min = 1e-9\ndiagonal_max = 10.0\nreset_every = 100\n",
    ))
    .unwrap();
    match s.estimator.unwrap().method {
        EstimatorMethod::Rls(r) => {
            assert_eq!(r.diagonal_bounds, Some((1e-9, 10.0)));
            assert_eq!((r.reset_every, r.reset_below_trace), (Some(100), None));
        }
        other => panic!("{other:?}"),
    }
    // line 7 is the first key after `kind`
    let e = err(&rls(
        "trace_bound = 100.0\ndiagonal_min = 1e-9\ndiagonal_max = 10.0\n",
    ));
    assert_eq!(
        (e.line, e.key.as_str()),
        (8, "estimator.diagonal_min"),
        "{e}"
    );
    assert!(e.message.contains("both guards on P"), "{e}");
    let e = err(&rls("trace_bound = 100.0\nconstant_trace = 50.0\n"));
    assert_eq!(
        (e.line, e.key.as_str()),
        (8, "estimator.constant_trace"),
        "{e}"
    );
    let e = err(&rls("diagonal_max = 10.0\n"));
    assert_eq!(
        (e.line, e.key.as_str()),
        (7, "estimator.diagonal_max"),
        "{e}"
    );
    assert!(e.message.contains("needs `diagonal_min`"), "{e}");
    let e = err(&rls("diagonal_min = 10.0\ndiagonal_max = 1.0\n"));
    assert_eq!(
        (e.line, e.key.as_str()),
        (8, "estimator.diagonal_max"),
        "{e}"
    );
    let e = err(&rls("reset_every = 0\n"));
    assert_eq!(
        (e.line, e.key.as_str()),
        (7, "estimator.reset_every"),
        "{e}"
    );
    let e = err(&rls("reset_every = 10\nreset_below_trace = 1.0\n"));
    assert_eq!(
        (e.line, e.key.as_str()),
        (8, "estimator.reset_below_trace"),
        "{e}"
    );
}

/// Several inputs in `[estimator]`: named errors from `from_toml`, before
/// any plant, estimator or controller is built. Mutations caught: the
/// length check of `per_input` removed (a list of 3 for 2 inputs is then
/// cut or panics); the DWIG signal check in `check_estimator_inputs` removed.
#[test]
fn several_inputs_are_checked_when_read() {
    let base = |est: &str| {
        format!(
            "[plant]\nmodel = \"dwig\"\n[controller]\nkind = \"gmv\"\ncontrol_penalty = 0.1\n[estimator]\n{est}"
        )
    };
    // nb with 3 values for 2 inputs
    let e = err(&base(
        "inputs = [\"u\", \"torque\"]\nnb = [5, 2, 1]\nnk = [1, 0]\n",
    ));
    assert_eq!(e.key, "estimator.nb", "{e}");
    assert!(e.message.contains("3 values for the 2 inputs"), "{e}");
    // nk with 1 value too few
    let e = err(&base(
        "inputs = [\"u\", \"torque\", \"load\"]\nnb = [5, 2, 2]\nnk = [1, 0]\n",
    ));
    assert_eq!(e.key, "estimator.nk", "{e}");
    // an input missing: two nb values, one input
    let e = err(&base("nb = [5, 2]\n"));
    assert_eq!(e.key, "estimator.nb", "{e}");
    assert!(e.message.contains("for one input"), "{e}");
    // a disturbance signal the plant does not have
    let e = err(&base(
        "inputs = [\"u\", \"wind\"]\nnb = [5, 2]\nnk = [1, 0]\n",
    ));
    assert_eq!(e.key, "estimator.inputs", "{e}");
    assert!(e.message.contains("no signal `wind`"), "{e}");
    // the manipulated input needs nk ≥ 1
    let e = err(&base(
        "inputs = [\"u\", \"torque\"]\nnb = [5, 2]\nnk = [0, 0]\n",
    ));
    assert_eq!(e.key, "estimator.nk", "{e}");
    // the accepted form: names, orders, θ's names
    let s = Scenario::from_toml(&base(
        "inputs = [\"u\", \"torque\"]\nnb = [5, 2]\nnk = [1, 0]\n",
    ))
    .unwrap();
    let inputs = s.estimator_inputs.as_ref().unwrap();
    assert_eq!(inputs.signals(), ["mechanical_torque"]);
    let e = s.estimator.as_ref().unwrap();
    assert_eq!((e.nb, e.nk), (5, 1));
    let o = inputs.arx_orders(e.na, 0, false).unwrap();
    assert_eq!((o.nb_of(1), o.nk_of(1), o.n_parameters()), (2, 0, 11));
    // a PI has no model for the measured inputs
    let e = err("[plant]\nmodel = \"dwig\"\n[controller]\nkind = \"pi\"\nkp = 1\nti = 1\n[estimator]\ninputs = [\"u\", \"torque\"]\nnb = [5, 2]\nnk = [1, 0]\n");
    assert_eq!(e.key, "estimator.inputs", "{e}");
}

/// The scenario's controller enum forwards `measured_disturbances`: the
/// MISO regulator's prediction moves with the torque it is given, by
/// `d̂₀ Δv` (θ₀ with `d0 = 2`, adaptation frozen). Mutation caught: the forward in
/// `ScenarioController` removed (the default ignores `v`: both predictions agree).
#[test]
fn the_scenario_controller_forwards_the_measured_disturbances() {
    use super::controller::build_controller;
    use super::start::Start;
    use super::Prior;
    use selftune_core::Controller;
    let text = "[plant]\nmodel = \"dwig\"\n[controller]\nkind = \"gmv\"\ncontrol_penalty = 0.1\nadaptation = \"frozen\"\n\
                [estimator]\nna = 1\ninputs = [\"u\", \"torque\"]\nnb = [1, 1]\nnk = [1, 0]\n";
    let s = Scenario::from_toml(text).unwrap();
    let start = Start {
        y0: 400.0,
        u0: 460.0,
        sample_time: 0.01,
        limits: None,
    };
    let prior = Prior {
        theta0: Some(vec![-0.5, 0.1, 2.0]),
        p0: None,
    };
    let predict = |v: f64| {
        let mut c = build_controller(&s, start, &prior).unwrap();
        c.measured_disturbances(&[36.0]);
        let u = c.control(400.0, 400.0).unwrap();
        c.applied(u);
        c.measured_disturbances(&[v]);
        c.predicted_measurement().unwrap()
    };
    let (p36, p40) = (predict(36.0), predict(40.0));
    assert!((p40 - p36 - 2.0 * 4.0).abs() < 1e-9, "{p36} {p40}");
}
