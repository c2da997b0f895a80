use super::*;
use crate::PrbsSpec;
use crate::Trace;
use selftune_core::Health;

const SEED_CASE: &str = r#"
[simulation]
duration = 15.0
sample_time = 0.005
plant_step = 1e-4
seed = 7

[plant]
model = "dwig"
consumer_resistance = 32.0
sensor = "moving-rms"

[controller]
kind = "gmv"
control_penalty = 0.0725
u_star = "model"
limits = [0.0, 700.0]
close_at = 1.0

[estimator]
kind = "rls"
na = 4
nb = 5
nk = 1
forgetting_factor = 0.995

[noise]
variance = 0.01
entry = "input"

[identification]
duration = 10.0
amplitude = 5.0
hold = 0.05

[[event]]
time = 5.0
signal = "mechanical_torque"
scale = 1.1

[[event]]
time = 8.0
end = 10.0
signal = "consumer_resistance"
value = 30
"#;

#[test]
fn the_seed_case_parses() {
    let s = Scenario::from_toml(SEED_CASE).unwrap();
    assert_eq!(s.simulation.sample_time, 0.005);
    assert_eq!(s.simulation.plant_step, Some(1e-4));
    assert_eq!(s.simulation.seed, 7);
    assert_eq!(s.plant.parameter("consumer_resistance"), Some(32.0));
    let PlantSection::Dwig(dwig) = &s.plant else {
        panic!("a DWIG")
    };
    assert_eq!(dwig.sensor, Some(DwigSensor::MovingRms));
    assert_eq!(s.controller.control_penalty(), Some(0.0725));
    assert_eq!(s.controller.limits, Some((0.0, 700.0)));
    let e = s.estimator.as_ref().unwrap();
    assert_eq!((e.na, e.nb, e.nk), (4, 5, 1));
    assert_eq!(e.forgetting_factor(), Some(0.995));
    assert_eq!(s.noise.as_ref().unwrap().variance, 0.01);
    assert_eq!(s.events.len(), 2);
    assert_eq!(s.events[0].scale, Some(1.1));
    assert_eq!(s.events[1].value, Some(30.0));
    assert_eq!(s.events[1].end, Some(10.0));
    assert_eq!(s.line_of("controller.control_penalty"), 15);
    assert_eq!(s.line_of("event[1].end"), 43);
}

fn err(src: &str) -> ScenarioError {
    Scenario::from_toml(src).unwrap_err()
}

const MIN: &str = "[plant]\nmodel = \"dwig\"\n[controller]\nkind = \"open-loop\"\n";

#[test]
fn unknown_keys_are_named_with_their_line() {
    let e = err(&format!(
        "{MIN}[simulation]\nduration = 1.0\nsampletime = 0.01\n"
    ));
    assert_eq!((e.line, e.key.as_str()), (7, "simulation.sampletime"));
    assert!(e.message.contains("unknown key"), "{e}");
    let e = err("[plant]\nmodel = \"dwig\"\nconsumer_resistence = 3.0\n[controller]\nkind = \"open-loop\"\n");
    assert_eq!((e.line, e.key.as_str()), (3, "plant.consumer_resistence"));
    let e = err(&format!("{MIN}[extra]\nx = 1\n"));
    assert_eq!((e.line, e.key.as_str()), (5, "extra"));
    let e = err(&format!(
        "{MIN}[[event]]\ntime = 1.0\nsignal = \"reference\"\nvalue = 1.0\nramp = 2.0\n"
    ));
    assert_eq!((e.line, e.key.as_str()), (9, "event[0].ramp"));
}

#[test]
fn wrong_types_are_named_with_their_line() {
    let e = err(&format!("{MIN}[simulation]\nduration = \"long\"\n"));
    assert_eq!((e.line, e.key.as_str()), (6, "simulation.duration"));
    assert!(
        e.message.contains("expected a number, found a string"),
        "{e}"
    );
    let e = err(&format!("{MIN}[simulation]\nseed = 1.5\n"));
    assert!(e.message.contains("expected an integer"), "{e}");
    let e = err(&format!("{MIN}[estimator]\nconstant = 1\n"));
    assert_eq!(e.key, "estimator.constant");
    let e = err(&format!("{MIN}[estimator]\ntheta0 = [1.0, \"x\"]\n"));
    assert!(e.message.contains("element 1"), "{e}");
    let e = err("plant = 3\n");
    assert_eq!((e.line, e.key.as_str()), (1, "plant"));
}

#[test]
fn out_of_range_values_are_named_with_their_line() {
    let e = err(&format!("{MIN}[estimator]\n\nforgetting_factor = 1.5\n"));
    assert_eq!((e.line, e.key.as_str()), (7, "estimator.forgetting_factor"));
    assert!(e.message.contains("(0, 1]"), "{e}");
    let e = err(&format!("{MIN}[estimator]\nna = 0\n"));
    assert!(e.message.contains("between 1 and 32"), "{e}");
    let e = err(&format!("{MIN}[noise]\nvariance = -0.01\n"));
    assert_eq!(e.key, "noise.variance");
    let e = err("[plant]\nmodel = \"dwig\"\n[controller]\nkind = \"gmv\"\ncontrol_penalty = -1\n");
    assert_eq!((e.line, e.key.as_str()), (5, "controller.control_penalty"));
    let e = err("[plant]\nmodel = \"dwg\"\n");
    assert!(e.message.contains("expected one of: dwig"), "{e}");
    let e = err(&format!("{MIN}[controller.x]\n"));
    assert!(e.key.starts_with("controller"), "{e}");
}

#[test]
fn relations_between_sections_are_checked() {
    let e = err("[plant]\nmodel = \"dwig\"\n[controller]\nkind = \"gmv\"\n");
    assert_eq!((e.line, e.key.as_str()), (4, "controller.kind"));
    assert!(e.message.contains("[estimator]"));
    let e = err(&format!(
        "{MIN}[estimator]\nna = 1\nnb = 1\ntheta0 = [1.0]\n"
    ));
    assert_eq!(e.key, "estimator.theta0");
    let e = err(&format!(
        "{MIN}[[event]]\ntime = 2.0\nend = 1.0\nsignal = \"reference\"\nvalue = 1\n"
    ));
    assert_eq!((e.line, e.key.as_str()), (7, "event[0].end"));
    let e = err(&format!(
        "{MIN}[[event]]\ntime = 2.0\nsignal = \"reference\"\n"
    ));
    assert!(e.message.contains("`value` or `scale`"));
    let e = err("[controller]\nkind = \"pi\"\n");
    assert!(e.message.contains("[plant]"));
}

#[test]
fn syntax_errors_have_a_line() {
    let e = err("[plant]\nmodel = \"dwig\n");
    assert_eq!(e.line, 2, "{e}");
    assert!(!e.to_string().contains('\n'));
}

#[test]
fn kinds_are_enums_and_unknown_kinds_name_the_allowed_values_and_the_line() {
    let e = err(&format!(
        "{MIN}[estimator]\nkind = \"rls\"\ncovariance_update = \"josef\"\n"
    ));
    assert_eq!((e.line, e.key.as_str()), (7, "estimator.covariance_update"));
    assert!(
        e.message
            .contains("expected one of: standard, symmetric, joseph"),
        "{e}"
    );
    let e = err(&format!("{MIN}[estimator]\nkind = \"lms\"\n"));
    assert_eq!((e.line, e.key.as_str()), (6, "estimator.kind"));
    assert!(e.message.contains("rls, ud, kalman, ngrad"), "{e}");
    let s = Scenario::from_toml(&format!("{MIN}[estimator]\nkind = \"kalman\"\n")).unwrap();
    assert_eq!(s.estimator.unwrap().kind(), EstimatorKind::Kalman);
}

#[test]
fn a_key_of_another_kind_is_an_unknown_key() {
    // `trace_bound` belongs to `rls`, `control_penalty` to `gmv`.
    let e = err(&format!(
        "{MIN}[estimator]\nkind = \"ud\"\ntrace_bound = 1.0\n"
    ));
    assert_eq!((e.line, e.key.as_str()), (7, "estimator.trace_bound"));
    assert!(
        e.message.contains("unknown key (expected one of: kind, na"),
        "{e}"
    );
    let e = err("[plant]\nmodel = \"dwig\"\n[controller]\nkind = \"pi\"\nkp = 1\nti = 1\ncontrol_penalty = 1\n");
    assert_eq!((e.line, e.key.as_str()), (7, "controller.control_penalty"));
    let e = err(
        "[plant]\nmodel = \"fopdt\"\ninitial_state = [1.0]\n[controller]\nkind = \"open-loop\"\n",
    );
    assert_eq!((e.line, e.key.as_str()), (3, "plant.initial_state"));
}

#[test]
fn the_old_arx_bias_key_c_is_refused_naming_bias() {
    let arx = "[plant]\nmodel = \"arx\"\na = [-0.5]\nb = [1.0]\n";
    let e = err(&format!(
        "{arx}c = 0.2\n[controller]\nkind = \"open-loop\"\n"
    ));
    assert_eq!((e.line, e.key.as_str()), (5, "plant.c"));
    assert!(e.message.contains("`bias`"), "{e}");
    let s = Scenario::from_toml(&format!(
        "{arx}bias = 0.2\n[controller]\nkind = \"open-loop\"\n"
    ))
    .unwrap();
    let PlantSection::Arx(a) = &s.plant else {
        panic!("an ARX plant")
    };
    assert_eq!(a.bias, Some(0.2));
}

#[test]
fn a_pi_needs_its_gains() {
    let e = err("[plant]\nmodel = \"dwig\"\n[controller]\nkind = \"pi\"\nkp = 1.0\n");
    assert_eq!((e.line, e.key.as_str()), (4, "controller.kind"));
    assert_eq!(e.message, "a PI needs `controller.ti`");
}

/// An open-loop DWIG scenario with a `[prbs]` section.
fn with_prbs(ts: f64, prbs: &str) -> String {
    format!(
        "[simulation]\nduration = 20.0\nsample_time = {ts:?}\n[plant]\nmodel = \"dwig\"\n\
         [controller]\nkind = \"open-loop\"\n[prbs]\n{prbs}"
    )
}

#[test]
fn a_prbs_hold_must_be_a_whole_number_of_samples() {
    let e = err(&with_prbs(0.02, "amplitude = 1.0\nhold = 0.05\n"));
    assert_eq!((e.key.as_str(), e.line), ("prbs.hold", 10));
    assert!(
        e.message
            .contains("0.05 s is not a whole number of samples"),
        "{e}"
    );
    assert!(e.message.contains("(0.02 s): it is 2.500 samples"), "{e}");
    assert!(err(&with_prbs(0.02, "hold = 0.01\n"))
        .message
        .contains("0.500 samples"));
    // the identification pre-run's default hold (0.05 s) too
    let src = "[simulation]\nsample_time = 0.02\n[plant]\nmodel = \"dwig\"\n\
               [controller]\nkind = \"open-loop\"\n[identification]\nduration = 1.0\n";
    assert_eq!(err(src).key, "identification.hold");
    let s = Scenario::from_toml(&with_prbs(0.02, "hold = 0.06\n")).unwrap();
    assert_eq!(s.prbs_spec().unwrap().unwrap().hold(), 3);
    // a window between two samples holds none
    let e = err(&with_prbs(0.1, "hold = 0.1\nstart = 1.01\nend = 1.09\n"));
    assert_eq!(e.key, "prbs.end");
}

/// The PRBS counts in samples; it switches where the former time-based
/// clock did: active while `start ≤ k·Ts < end`, level
/// `⌊(k·Ts − start)/hold + 10⁻⁹⌋` of the sequence.
#[test]
fn the_prbs_in_samples_switches_where_the_time_based_clock_did() {
    let cases: [(f64, f64, f64, Option<f64>); 8] = [
        (0.01, 0.05, 0.0, None),
        (0.005, 0.05, 0.0, None),
        (0.1, 0.1, 0.0, Some(12.0)),
        (0.02, 0.02, 0.0, Some(0.5)),
        (0.01, 0.03, 0.25, Some(7.3)),
        (0.01, 0.05, 0.005, Some(3.0)),
        (0.001, 0.007, 0.0123, None),
        (0.1, 0.3, 0.7, Some(19.95)),
    ];
    for (ts, hold, start, end) in cases {
        let end_key = end.map_or(String::new(), |e| format!("end = {e:?}\n"));
        let src = with_prbs(
            ts,
            &format!("amplitude = 1.0\nhold = {hold:?}\nstart = {start:?}\n{end_key}seed = 5\n"),
        );
        let s = Scenario::from_toml(&src).unwrap();
        let spec = s.prbs_spec().unwrap().unwrap();
        let n = (20.0 / ts) as u64;
        // the sequence's levels, one per sample
        let mut levels = PrbsSpec::new(1.0, 1, 5).unwrap().generator();
        let levels: Vec<f64> = (0..n).map(|j| levels.value(j)).collect();
        let mut g = spec.generator();
        let (mut active, mut switches, mut last) = (0, 0, 0.0);
        for k in 0..n {
            let t = k as f64 * ts;
            let end = end.unwrap_or(f64::INFINITY);
            let expected = if t >= start && t < end {
                levels[((t - start) / hold + 1e-9).floor() as usize]
            } else {
                0.0
            };
            let v = g.value(k);
            assert_eq!(v, expected, "ts {ts}, hold {hold}, sample {k}");
            active += usize::from(v != 0.0);
            switches += usize::from(v != 0.0 && last != 0.0 && v != last);
            last = v;
        }
        // not vacuous: each case runs the sequence through many switches
        assert!(
            active >= 25 && switches >= 5,
            "ts {ts}: {active} active, {switches} switches"
        );
    }
}

/// `[estimator] kind = "window"`: its keys are read and checked, the estimator
/// is a `WindowRls` of that length (with the optional prior), and a closed
/// loop on a known ARX plant identifies it exactly (noise-free, PRBS-excited).
#[test]
fn a_window_estimator_is_read_built_and_runs() {
    let head = "[simulation]\nduration = 20.0\nsample_time = 0.1\n\
                [plant]\nmodel = \"arx\"\na = [-0.5]\nb = [1.0]\n\
                [controller]\nkind = \"gmv\"\ncontrol_penalty = 0.5\nreference = 1.0\n\
                [prbs]\namplitude = 0.5\nhold = 0.1\n";
    let src = format!("{head}[estimator]\nkind = \"window\"\nna = 1\nnb = 1\nwindow_length = 30\n");
    let s = Scenario::from_toml(&src).unwrap();
    let e = s.estimator.clone().unwrap();
    assert_eq!(e.kind(), EstimatorKind::Window);
    let EstimatorMethod::Window(w) = &e.method else {
        panic!("a window section")
    };
    assert_eq!((w.window_length, w.p0), (Some(30), None));
    let ScenarioEstimator::Window(est) = build_estimator(&e, 2, &Prior::default()).unwrap() else {
        panic!("a WindowRls")
    };
    assert_eq!(est.window_length(), 30);
    let run = s.run().unwrap();
    let est = &run.result.trace.estimates;
    let last = [*est[0].last().unwrap(), *est[1].last().unwrap()];
    assert!(
        (last[0] + 0.5).abs() < 1e-9 && (last[1] - 1.0).abs() < 1e-9,
        "{last:?}"
    );
    // a prior and a threshold are accepted; a window shorter than n + 1 is
    // refused when the estimator is built, naming the section
    let with_prior = format!("{src}p0 = 100.0\ncondition_threshold = 1e8\n");
    let s = Scenario::from_toml(&with_prior).unwrap();
    let EstimatorMethod::Window(w) = &s.estimator.as_ref().unwrap().method else {
        panic!("a window section")
    };
    assert_eq!((w.p0, w.condition_threshold), (Some(100.0), Some(1e8)));
    let short = src.replace("window_length = 30", "window_length = 2");
    let e = Scenario::from_toml(&short).unwrap().run().unwrap_err();
    assert_eq!(e.key, "estimator", "{e}");
    assert!(e.message.contains("window"), "{e}");
    let e = err(&src.replace("window_length = 30", "window_length = 1"));
    assert_eq!(e.key, "estimator.window_length", "{e}");
    let e = err(&format!("{src}forgetting_factor = 0.99\n"));
    assert_eq!(e.key, "estimator.forgetting_factor", "{e}");
}

/// The projection keys are the same for every estimator kind whose θ̂ is its
/// own state (rls, ud, kalman, ngrad, els): a box that excludes the plant's
/// b = 1 keeps every estimate of a closed-loop run in it (b̂ reaches the
/// bound); window and rml refuse the keys, naming them.
#[test]
fn every_recursive_estimator_kind_takes_the_projection_keys() {
    let head = "[simulation]\nduration = 20.0\nsample_time = 0.1\n\
                [plant]\nmodel = \"arx\"\na = [-0.5]\nb = [1.0]\n\
                [controller]\nkind = \"gmv\"\ncontrol_penalty = 0.5\nreference = 1.0\n\
                [prbs]\namplitude = 0.5\nhold = 0.1\n";
    for kind in ["rls", "ud", "kalman", "ngrad", "els"] {
        let nc = if kind == "els" { "nc = 1\n" } else { "" };
        let (lo, hi) = if kind == "els" {
            ("[-1.0, 0.2, -0.5]", "[0.0, 0.6, 0.5]")
        } else {
            ("[-1.0, 0.2]", "[0.0, 0.6]")
        };
        let src = format!(
            "{head}[estimator]\nkind = \"{kind}\"\nna = 1\nnb = 1\n{nc}theta0 = [0.0, 0.5{}]\n\
             projection_lower = {lo}\nprojection_upper = {hi}\n",
            if kind == "els" { ", 0.0" } else { "" }
        );
        let s = Scenario::from_toml(&src).unwrap_or_else(|e| panic!("{kind}: {e}"));
        let run = s.run().unwrap_or_else(|e| panic!("{kind}: {e}"));
        let est = &run.result.trace.estimates;
        for (k, b) in est[1].iter().enumerate() {
            assert!((0.2..=0.6).contains(b), "{kind}, sample {k}: b̂ = {b}");
        }
        let b_max = est[1].iter().copied().fold(f64::MIN, f64::max);
        assert!(
            (b_max - 0.6).abs() < 1e-12,
            "{kind}: b̂ reaches {b_max}, not the bound"
        );
        // the same set as a ball around θ₀ is accepted too
        let ball = src
            .replace(&format!("projection_lower = {lo}\n"), "")
            .replace(
                &format!("projection_upper = {hi}\n"),
                "projection_radius = 0.1\n",
            );
        let run = Scenario::from_toml(&ball).unwrap().run().unwrap();
        let b_end = *run.result.trace.estimates[1].last().unwrap();
        assert!(b_end <= 0.6 + 1e-12, "{kind}: {b_end}");
    }
    for kind in ["window", "rml"] {
        let extra = if kind == "rml" { "nc = 1\n" } else { "" };
        let src = format!(
            "{head}[estimator]\nkind = \"{kind}\"\nna = 1\nnb = 1\n{extra}projection_radius = 1.0\n"
        );
        let e = err(&src);
        assert_eq!(e.key, "estimator.projection_radius", "{kind}: {e}");
    }
}

/// `[estimator] form` picks the finite-history form of the window estimator
/// (default auto); an unknown form is refused naming the key, and a form on
/// another kind is an unknown key.
#[test]
fn the_window_form_is_a_scenario_key() {
    use selftune_rls::WindowForm;
    let head = "[simulation]\nduration = 2.0\nsample_time = 0.1\n\
                [plant]\nmodel = \"arx\"\na = [-0.5]\nb = [1.0]\n\
                [controller]\nkind = \"gmv\"\ncontrol_penalty = 0.5\nreference = 1.0\n";
    let src = format!("{head}[estimator]\nkind = \"window\"\nna = 1\nnb = 1\nwindow_length = 30\n");
    for (key, want) in [
        (None, WindowForm::Auto),
        (Some("auto"), WindowForm::Auto),
        (Some("covariance"), WindowForm::Covariance),
        (Some("factor"), WindowForm::Factor),
    ] {
        let text = match key {
            Some(k) => format!("{src}form = \"{k}\"\n"),
            None => src.clone(),
        };
        let s = Scenario::from_toml(&text).unwrap();
        let e = s.estimator.clone().unwrap();
        let ScenarioEstimator::Window(est) = build_estimator(&e, 2, &Prior::default()).unwrap()
        else {
            panic!("a WindowRls")
        };
        assert_eq!(est.form(), want, "{key:?}");
    }
    let e = err(&format!("{src}form = \"qr\"\n"));
    assert_eq!(e.key, "estimator.form", "{e}");
    let rls = src
        .replace("kind = \"window\"", "kind = \"rls\"")
        .replace("window_length = 30\n", "");
    let e = err(&format!("{rls}form = \"factor\"\n"));
    assert_eq!(e.key, "estimator.form", "{e}");
}

/// `[controller] kind = "gpc"`: the keys are read, the law runs in a
/// self-tuning regulator with RLS on an ARX plant, the output settles on the
/// reference with no offset and the input stays within `limits`; a
/// non-incremental model is refused naming the controller.
#[test]
fn a_gpc_controller_is_read_and_runs() {
    let src = "[simulation]\nduration = 60.0\nsample_time = 0.1\n\
               [plant]\nmodel = \"arx\"\na = [-0.7]\nb = [0.5]\n\
               [controller]\nkind = \"gpc\"\nn1 = 1\nn2 = 8\nnu = 3\nmove_penalty = 0.2\n\
               reference = 2.0\nincremental = true\nlimits = [-5.0, 5.0]\nrate_limit = 20.0\n\
               reference_time_constant = 0.3\n\
               [estimator]\nkind = \"rls\"\nna = 1\nnb = 1\n\
               [prbs]\namplitude = 0.2\nhold = 0.1\nend = 10.0\n";
    let s = Scenario::from_toml(src).unwrap();
    assert_eq!(s.controller.kind(), ControllerKind::Gpc);
    let ControllerLaw::Gpc { law, regulator } = &s.controller.law else {
        panic!("a GPC law")
    };
    assert_eq!(
        (law.n1, law.n2, law.nu, law.move_penalty),
        (Some(1), Some(8), Some(3), Some(0.2))
    );
    assert!(regulator.incremental);
    let run = s.run().unwrap();
    let tr = &run.result.trace;
    let n = tr.output.len();
    for k in n - 50..n {
        assert!(
            (tr.output[k] - 2.0).abs() < 1e-6,
            "y[{k}] = {}",
            tr.output[k]
        );
    }
    assert!(tr.input.iter().all(|u| (-5.0..=5.0).contains(u)));
    let e = Scenario::from_toml(&src.replace("incremental = true", "incremental = false"))
        .unwrap()
        .run()
        .unwrap_err();
    assert_eq!(e.key, "controller", "{e}");
    assert!(e.message.contains("incremental"), "{e}");
    let e = err(&src.replace("nu = 3", "nu = 0"));
    assert_eq!(e.key, "controller.nu", "{e}");
}

/// `t_filter = true` under `kind = "gpc"`: read, built into the law, and run
/// with an ELS estimator (the `Ĉ` it filters with) on a plant with coloured
/// noise; the loop tracks the reference; a non-boolean value is refused.
#[test]
fn a_gpc_t_filter_is_read_and_runs() {
    let src = "[simulation]\nduration = 300.0\nsample_time = 0.1\nseed = 4\n\
               [plant]\nmodel = \"armax\"\na = [-0.7]\nb = [0.5]\nc = [-0.5]\nnoise_variance = 1e-4\n\
               [controller]\nkind = \"gpc\"\nn1 = 1\nn2 = 8\nnu = 2\nmove_penalty = 0.2\n\
               t_filter = true\nreference = 2.0\nincremental = true\n\
               [estimator]\nkind = \"els\"\nna = 1\nnb = 1\nnc = 1\n\
               [prbs]\namplitude = 0.2\nhold = 0.1\nend = 10.0\n";
    let s = Scenario::from_toml(src).unwrap();
    let ControllerLaw::Gpc { law, .. } = &s.controller.law else {
        panic!("a GPC law")
    };
    assert_eq!(law.t_filter, Some(true));
    // the tail's mean and its variance about the reference
    let tail = |src: &str| {
        let run = Scenario::from_toml(src).unwrap().run().unwrap();
        let y = &run.result.trace.output;
        let tail = &y[y.len() - 2_000..];
        let mean = tail.iter().sum::<f64>() / tail.len() as f64;
        let var = tail.iter().map(|y| (y - 2.0).powi(2)).sum::<f64>() / tail.len() as f64;
        (mean, var)
    };
    let (mean, filtered) = tail(src);
    assert!((mean - 2.0).abs() < 0.01, "mean y = {mean}");
    // The feature does something, and what it should: with `T = Ĉ` the
    // predictions are those of the ARMAX model, so the output variance is
    // lower than with the same loop unfiltered (same noise).
    let (_, unfiltered) = tail(&src.replace("t_filter = true", "t_filter = false"));
    assert!(
        filtered < 0.9 * unfiltered,
        "variance {filtered:e} filtered, {unfiltered:e} unfiltered"
    );
    let e = err(&src.replace("t_filter = true", "t_filter = 1"));
    assert_eq!(e.key, "controller.t_filter", "{e}");
}

/// `kind = "direct-mv"` on a known ARX plant: `y_{t+1} = 0.8 y_t + u_t + e`
/// has the MV predictor `S = 0.8`, `R = 1`, which the estimates reach; the
/// trace names them `s0, r1…` (r0 = β0 fixed).
const DIRECT_MV: &str = r#"
[simulation]
duration = 400.0
sample_time = 1.0
seed = 3

[plant]
model = "arx"
a = [-0.8]
b = [1.0]
noise_variance = 0.01

[controller]
kind = "direct-mv"
nr = 1
ns = 1
d = 1
beta0 = 1.0
reference = 1.0

[estimator]
kind = "rls"
p0 = 100.0
"#;

#[test]
fn a_direct_mv_scenario_runs_and_estimates_s_and_r() {
    let s = Scenario::from_toml(DIRECT_MV).unwrap();
    let run = s.run().unwrap();
    let trace = &run.result.trace;
    assert_eq!(trace.parameter_names, ["s0"]);
    let s0 = trace.estimates[0].last().copied().unwrap();
    assert!((s0 - 0.8).abs() < 0.05, "ŝ0 = {s0}");
    let n = trace.output.len();
    let tail = &trace.output[n / 2..];
    let mean = tail.iter().sum::<f64>() / tail.len() as f64;
    assert!((mean - 1.0).abs() < 0.05, "mean output {mean}");
    // With r0 estimated: s0, r0. At d = 1 with ns = na, nr = nb the fixed
    // point is the plant's own predictor, S = 0.8, R = b0 = 1 (the module's
    // "plain RLS plus the MV law"); the reference w = 1 ≠ 0 makes the law
    // `r̂0 u + ŝ0 y = w` affine, not linear, so [y, u] is not collinear and
    // the common factor is fixed. 400 samples of σ = 0.1 noise: each estimate
    // within 0.05 (measured 0.8 and 0.99). The prior r̂0 = 0.5: from the
    // default θ₀ = 0 the law cannot divide by r̂0 = 0, holds its input, and
    // r̂0 is never excited (measured: r̂0 = 0 at the end, the loop open).
    let s = Scenario::from_toml(
        &DIRECT_MV
            .replace("beta0 = 1.0", "estimate_r0 = true")
            .replace("p0 = 100.0", "p0 = 100.0\ntheta0 = [0.0, 0.5]"),
    )
    .unwrap();
    let run = s.run().unwrap();
    let trace = &run.result.trace;
    assert_eq!(trace.parameter_names, ["s0", "r0"]);
    let last = |j: usize| trace.estimates[j].last().copied().unwrap();
    let (s0, r0) = (last(0), last(1));
    assert!(
        (s0 - 0.8).abs() < 0.05 && (r0 - 1.0).abs() < 0.05,
        "ŝ0 = {s0}, r̂0 = {r0}"
    );
}

#[test]
fn a_direct_mv_section_out_of_range_is_refused_by_name() {
    let e = err(&DIRECT_MV.replace("beta0 = 1.0\n", ""));
    assert_eq!(e.key, "controller.kind");
    assert!(e.message.contains("`controller.beta0`"), "{e}");
    let e = err(&DIRECT_MV.replace("beta0 = 1.0", "beta0 = 0.0"));
    assert_eq!(e.key, "controller.beta0");
    let e = err(&DIRECT_MV.replace("beta0 = 1.0", "beta0 = 1.0\nestimate_r0 = true"));
    assert_eq!(e.key, "controller.beta0");
    let e = err(&DIRECT_MV.replace("nr = 1", "nr = 0"));
    assert_eq!(e.key, "controller.nr");
    let e = err(&DIRECT_MV.replace("d = 1", "d = 99"));
    assert_eq!(e.key, "controller.d");
    let e = err(&DIRECT_MV
        .replace("control_penalty", "x")
        .replace("d = 1", "d = 1\ncontrol_penalty = 1"));
    assert_eq!(e.key, "controller.control_penalty");
    let e = err(&format!("{DIRECT_MV}[identification]\nduration = 10.0\n"));
    assert_eq!(e.key, "identification");
    // the estimator's θ₀ must have ns + nr − 1 entries
    let e = err(&DIRECT_MV.replace("p0 = 100.0", "theta0 = [0.0, 0.0]"));
    assert_eq!(e.key, "estimator.theta0");
    assert!(e.message.contains("1 parameters"), "{e}");
    assert!(Scenario::from_toml(&DIRECT_MV.replace("p0 = 100.0", "theta0 = [0.5]")).is_ok());
}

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
    use super::controller::{build_controller, Prior, Start};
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
