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
    let ControllerLaw::Gpc(Regulated { law, regulator }) = &s.controller.law else {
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
    let ControllerLaw::Gpc(Regulated { law, .. }) = &s.controller.law else {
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

mod loops;
