//! MRAC against the self-tuners (GMV, pole placement) and the relay-tuned PI
//! on the same plants (issue 28 §7; `docs/mrac.md`, "The comparison").
//!
//! ```text
//! cargo run --release -p selftune --features plot --example mrac_comparison -- out/mrac
//! ```
//!
//! writes `comparison.md` (the table and its computed conclusions) and one
//! plot per plant (`<plant>.png`/`.svg`: the reference model's output and
//! each controller's output over the last two periods) into the folder.
//!
//! Every loop follows the same reference model `Gm(s)` driven by the same
//! ±1 square wave `r` (the plants start at rest, every controller from no
//! knowledge of the plant but the sign of its gain):
//!
//! - **MRAC**: the Lyapunov rule in the first-order form `u = kr·r + ky·y`,
//!   gains from 0 (it is given `r`; `Gm` is its reference model);
//! - **GMV**: the self-tuner (RLS, λ = 0.995, P₀ = 100·I, θ₀ = 0 but
//!   `b̂₀ = 10⁻³`, after its own PRBS warm-up) with the set point `w = r`;
//!   `ρ` puts the dominant root of `B + ρA` of the true sampled plant on
//!   `Gm`'s sampled pole, so that its closed loop is the model's;
//! - **PP**: the pole-placement self-tuner with the same estimator and
//!   warm-up, the closed-loop pole `Gm`'s sampled pole (the rest at the
//!   origin), `w = r`;
//! - **PI**: AMIGO gains from a relay experiment on the plant at rest
//!   (`Autotuner`, certificate on), then the PI with `w = r` (its closed
//!   loop is its own, not the model's: the comparison shows what a
//!   relay-tuned PI gives where an engineer asks for `Gm`).
//!
//! The measures, all against `ym` computed here by the exact ZOH of `Gm`
//! (selftune-plants' transfer-function plant, not the controllers' models):
//! the RMS tracking error `|y − ym|` over the run and over the last period;
//! the control effort (RMS of `u`, and the mean `|Δu|` per sample); the time
//! to adapt, the first time after which `|y − ym|` stays below 5 % of the
//! reference's amplitude to the end of the run (`never` if it does not).

use std::error::Error;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use selftune::control::autotune::{Autotuner, TuningForm, TuningRule};
use selftune::control::mrac::{Law, Mrac};
use selftune::control::pid::PidGains;
use selftune::control::{
    Actuator, B0Projection, Design, Gmv, Pid, PolePlacement, SelfTuningRegulator, UStar, WarmUp,
};
use selftune::core::poly::is_schur_stable;
use selftune::core::{ArxOrders, Controller, Health, OperatingPoint, Plant};
use selftune::plants::TransferFunctionPlant;
use selftune::rls::{batch, Rls};
use selftune::sim::model_following;

/// One plant of the comparison.
struct Case {
    name: &'static str,
    title: &'static str,
    numerator: &'static [f64],
    denominator: &'static [f64],
    /// The reference model `Gm = km/(s + am)`: `am`.
    model_pole: f64,
    sample_time: f64,
    period: f64,
    periods: usize,
    /// The ARX orders of the self-tuners (nk = 1).
    na: usize,
    nb: usize,
    /// The MRAC adaptation gain γ.
    gamma: f64,
    /// The relay amplitude d (and the self-tuners' PRBS amplitude).
    relay: f64,
    /// The relay's hysteresis ε.
    hysteresis: f64,
    /// The self-tuners' PRBS warm-up, samples.
    warm_up: u64,
    /// The input range of every controller.
    limit: f64,
}

const CASES: [Case; 3] = [
    Case {
        name: "example_5_2",
        title: "Example 5.2: 0.5/(s + 1), model 2/(s + 2)",
        numerator: &[0.5],
        denominator: &[1.0, 1.0],
        model_pole: 2.0,
        sample_time: 0.05,
        period: 20.0,
        periods: 10,
        na: 1,
        nb: 1,
        gamma: 2.0,
        relay: 1.0,
        hysteresis: 0.2,
        warm_up: 200,
        limit: 20.0,
    },
    Case {
        name: "rohrs",
        title: "Rohrs: 2/(s + 1) · 229/(s² + 30s + 229), model 3/(s + 3)",
        numerator: &[458.0],
        denominator: &[1.0, 31.0, 259.0, 229.0],
        model_pole: 3.0,
        sample_time: 0.01,
        period: 10.0,
        periods: 10,
        na: 3,
        nb: 3,
        gamma: 1.0,
        relay: 1.0,
        hysteresis: 0.0,
        warm_up: 200,
        limit: 20.0,
    },
    Case {
        name: "dc_motor",
        title: "DC motor (24 V servo, speed): model 50/(s + 50)",
        // K/((Ls + R)(Js + b) + K²) with the default DcMotorParameters
        numerator: &[0.1],
        denominator: &[4e-7, 4e-4 + 1e-8, 1e-5 + 0.01],
        model_pole: 50.0,
        sample_time: 0.0005,
        period: 0.5,
        periods: 10,
        na: 2,
        nb: 2,
        gamma: 1e-3,
        relay: 4.0,
        hysteresis: 4.0,
        warm_up: 200,
        limit: 24.0,
    },
];

/// The reference's amplitude (a ±1 square wave about 0).
const AMPLITUDE: f64 = 1.0;
/// The DC motor's speed reference is ±50 rad/s.
const MOTOR_AMPLITUDE: f64 = 50.0;
/// "Adapted": `|y − ym|` below this share of the amplitude to the end.
const ADAPTED_SHARE: f64 = 0.05;

/// A run's output, input and the reference model's output.
struct Run {
    y: Vec<f64>,
    u: Vec<f64>,
    note: String,
}

/// The measures of one run.
struct Measures {
    rms: f64,
    rms_last: f64,
    max_last: f64,
    effort: f64,
    moves: f64,
    adapted: Option<f64>,
}

fn main() -> Result<(), Box<dyn Error>> {
    let out = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "selftune-out/mrac".into()),
    );
    std::fs::create_dir_all(&out)?;
    let mut md = String::new();
    writeln!(
        md,
        "| plant | controller | RMS \\|y − ym\\| | RMS, last period | max, last period | RMS u | mean \\|Δu\\| | time to adapt | note |\n|---|---|---|---|---|---|---|---|---|"
    )?;
    let mut conclusions = String::new();
    for case in &CASES {
        compare_case(&out, case, &mut md, &mut conclusions)?;
    }
    let dwig = dwig_zeros()?;
    let text = format!("{md}\n{conclusions}\n{dwig}");
    std::fs::write(out.join("comparison.md"), &text)?;
    print!("{text}");
    Ok(())
}

/// One plant: the four controllers' runs against its reference model, a row
/// each in `md`, the computed conclusion in `conclusions`, and the figure.
fn compare_case(
    out: &Path,
    case: &Case,
    md: &mut String,
    conclusions: &mut String,
) -> Result<(), Box<dyn Error>> {
    let amplitude = if case.name == "dc_motor" {
        MOTOR_AMPLITUDE
    } else {
        AMPLITUDE
    };
    let n = (case.period * case.periods as f64 / case.sample_time).round() as usize;
    let r: Vec<f64> = (0..n)
        .map(|k| square(k as f64 * case.sample_time, case.period, amplitude))
        .collect();
    let ym = reference_model(case, &r)?;
    let runs = [
        ("MRAC", mrac(case, &r)?),
        ("GMV", gmv(case, &r)?),
        ("PP", pole_placement(case, &r)?),
        ("PI", relay_pi(case, &r)?),
    ];
    let last = (case.period / case.sample_time).round() as usize;
    let mut best: Option<(&str, f64)> = None;
    let mut calm: Option<(&str, f64)> = None;
    let mut fastest: Option<(&str, f64)> = None;
    for (name, run) in &runs {
        let m = measures(&run.y, &run.u, &ym, last, case.sample_time, amplitude);
        writeln!(
            md,
            "| {} | {name} | {:.4} | {:.4} | {:.4} | {:.3} | {:.4} | {} | {} |",
            case.name,
            m.rms,
            m.rms_last,
            m.max_last,
            m.effort,
            m.moves,
            m.adapted
                .map_or("never".to_string(), |t| format!("{t:.1} s")),
            run.note
        )?;
        if m.rms_last.is_finite() && best.is_none_or(|(_, b)| m.rms_last < b) {
            best = Some((name, m.rms_last));
        }
        if m.moves.is_finite() && calm.is_none_or(|(_, b)| m.moves < b) {
            calm = Some((name, m.moves));
        }
        if let Some(t) = m.adapted {
            if fastest.is_none_or(|(_, b)| t < b) {
                fastest = Some((name, t));
            }
        }
    }
    if let (Some((name, v)), Some((quiet, dv))) = (best, calm) {
        let adapted = fastest.map_or_else(
            || "none stays within 5 % of the amplitude for the last period".to_string(),
            |(f, t)| format!("{f} is the first to stay within 5 % of the amplitude ({t:.1} s)"),
        );
        writeln!(
            conclusions,
            "- {}: the smallest tracking error over the last period is {name}'s ({v:.4}); \
             the least control activity is {quiet}'s (mean |Δu| {dv:.4}); {adapted}.",
            case.name
        )?;
    }
    plot(out, case, &ym, &runs)?;
    Ok(())
}

/// The DWIG's sampled model (Ts = 5 ms, moving-RMS sensor) and its
/// ARX(4, 5, 1) projection (batch least squares on the linear model driven
/// by a seeded white input, what an estimator converges to without noise):
/// the zeros an output MRAC would cancel.
fn dwig_zeros() -> Result<String, Box<dyn Error>> {
    use selftune::plants::{Dwig, Sensor};
    let m = Dwig::reference()
        .linearize()?
        .sample(0.005, Sensor::MovingRms)?;
    let exact = m.zeros().iter().map(|z| z.norm()).fold(0.0, f64::max);
    let on_circle = m
        .zeros()
        .iter()
        .filter(|z| (z.norm() - 1.0).abs() < 1e-6)
        .count();
    let n = 6000;
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let du: Vec<f64> = (0..n)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        })
        .collect();
    let mut dy = vec![0.0; n];
    m.simulate(&du, &mut dy);
    let fit = batch::fit_arx(
        ArxOrders::new(4, 5, 1)?,
        &du,
        &dy,
        OperatingPoint::absolute(),
    )?;
    let b = &fit.theta[4..];
    let projected = spectral_radius(b);
    let verdict = if projected > 1.0 || exact >= 1.0 - 1e-6 {
        "a zero on or outside the unit circle: zero-cancelling (output) MRAC does not apply to the DWIG"
    } else {
        "every zero inside the unit circle: zero-cancelling MRAC could apply"
    };
    Ok(format!(
        "- DWIG (Ts = 5 ms, moving RMS): the sampled model's largest zero modulus {exact:.4} ({on_circle} on the unit circle); \
         the ARX(4, 5, 1) projection's largest zero modulus {projected:.4}: {verdict}.\n"
    ))
}

/// `±amplitude`, high over the first half of each period.
fn square(t: f64, period: f64, amplitude: f64) -> f64 {
    if (2.0 * t / period + 1e-9).floor().rem_euclid(2.0) == 0.0 {
        amplitude
    } else {
        -amplitude
    }
}

/// `ym` by the exact ZOH of `am/(s + am)` with `r` held over each period.
fn reference_model(case: &Case, r: &[f64]) -> Result<Vec<f64>, Box<dyn Error>> {
    let am = case.model_pole;
    let mut gm = TransferFunctionPlant::builder(vec![am], vec![1.0, am])
        .sample_time(case.sample_time)
        .build()?;
    simulate_open(&mut gm, r, case.sample_time)
}

fn simulate_open(
    p: &mut TransferFunctionPlant,
    u: &[f64],
    ts: f64,
) -> Result<Vec<f64>, Box<dyn Error>> {
    let mut y = Vec::with_capacity(u.len());
    for &u in u {
        y.push(p.output());
        p.step(u, ts)?;
    }
    Ok(y)
}

fn plant(case: &Case) -> Result<TransferFunctionPlant, Box<dyn Error>> {
    Ok(
        TransferFunctionPlant::builder(case.numerator.to_vec(), case.denominator.to_vec())
            .sample_time(case.sample_time)
            .build()?,
    )
}

/// The closed loop of `c` on the case's plant with the set point `w_k`.
fn closed_loop<C: Controller>(case: &Case, c: &mut C, w: &[f64]) -> Result<Run, Box<dyn Error>> {
    let mut p = plant(case)?;
    let (mut y, mut u) = (Vec::with_capacity(w.len()), Vec::with_capacity(w.len()));
    let mut note = String::new();
    let mut held = 0usize;
    for &wk in w {
        let yk = p.output();
        let uk = match c.control(wk, yk) {
            Ok(v) if v.is_finite() => v.clamp(-case.limit, case.limit),
            Ok(_) | Err(_) => {
                note = "stopped: the controller failed".into();
                break;
            }
        };
        c.applied(uk);
        if c.health().contains(Health::FALLBACK) {
            held += 1;
        }
        y.push(yk);
        u.push(uk);
        p.step(uk, case.sample_time)?;
        if !p.output().is_finite() || p.output().abs() > 1e6 {
            note = "stopped: diverged".into();
            break;
        }
    }
    if held > 0 && note.is_empty() {
        note = format!("held its input on {held} of {} samples; ", w.len());
    }
    Ok(Run { y, u, note })
}

fn mrac(case: &Case, r: &[f64]) -> Result<Run, Box<dyn Error>> {
    let am = case.model_pole;
    let mut c = Mrac::<f64>::builder(&[am], &[1.0, am], case.sample_time)
        .law(Law::Lyapunov)
        .adaptation_gain(case.gamma)
        .build()?;
    let mut run = closed_loop(case, &mut c, r)?;
    let g = c.estimates();
    if !run.note.starts_with("stopped") {
        run.note += &format!("kr = {:.3}, ky = {:.3} at the end", g[0], g[1]);
    }
    Ok(run)
}

fn orders(case: &Case) -> Result<ArxOrders, Box<dyn Error>> {
    Ok(ArxOrders::new(case.na, case.nb, 1)?)
}

fn estimator(case: &Case) -> Result<Rls, Box<dyn Error>> {
    let mut theta0 = vec![0.0; case.na + case.nb];
    theta0[case.na] = 1e-3;
    Ok(Rls::builder(case.na + case.nb)
        .forgetting_factor(0.995)
        .initial_parameters(&theta0)
        .initial_covariance_scalar(100.0)
        .build()?)
}

/// The true sampled plant's ARX(na, nb, 1) model, by batch least squares on a
/// noise-free PRBS-like response.
fn sampled_model(case: &Case) -> Result<Vec<f64>, Box<dyn Error>> {
    let n = 4000;
    let u: Vec<f64> = (0..n)
        .map(|k| if (k * 7919 / 13) % 2 == 0 { 1.0 } else { -1.0 })
        .collect();
    let y = simulate_open(&mut plant(case)?, &u, case.sample_time)?;
    Ok(batch::fit_arx(orders(case)?, &u, &y, OperatingPoint::absolute())?.theta)
}

/// The largest root modulus of `p` (by bisection on the Schur–Cohn test).
fn spectral_radius(p: &[f64]) -> f64 {
    let (mut lo, mut hi) = (0.0, 10.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if is_schur_stable(p, mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// `ρ` on a log grid whose `B + ρA` (of the true sampled plant) has its
/// dominant root nearest `Gm`'s sampled pole.
fn gmv_penalty(case: &Case) -> Result<(f64, f64), Box<dyn Error>> {
    let theta = sampled_model(case)?;
    let (a, b) = theta.split_at(case.na);
    let target = (-case.model_pole * case.sample_time).exp();
    let mut best = (f64::NAN, f64::INFINITY, f64::NAN);
    for i in 0..=400 {
        let rho = 10f64.powf(-6.0 + 8.0 * f64::from(i) / 400.0);
        let mut p = vec![0.0; (case.na + 1).max(case.nb)];
        for (j, bj) in b.iter().enumerate() {
            p[j] += bj;
        }
        p[0] += rho;
        for (j, aj) in a.iter().enumerate() {
            p[j + 1] += rho * aj;
        }
        let radius = spectral_radius(&p);
        if (radius - target).abs() < best.1 {
            best = (rho, (radius - target).abs(), radius);
        }
    }
    Ok((best.0, best.2))
}

fn gmv(case: &Case, r: &[f64]) -> Result<Run, Box<dyn Error>> {
    let (rho, radius) = gmv_penalty(case)?;
    let law = Gmv::builder()
        .control_penalty(rho)
        .u_star(UStar::Model)
        .build()?;
    let mut run = self_tuner(case, law, r)?;
    if !run.note.starts_with("stopped") {
        run.note += &format!("ρ = {rho:.3e} (dominant root {radius:.4})");
    }
    Ok(run)
}

/// The self-tuning regulator with `law`, the shared estimator, input range,
/// `b̂₀` projection and warm-up, in closed loop on the set point `r`.
fn self_tuner<D: Design<f64>>(case: &Case, law: D, r: &[f64]) -> Result<Run, Box<dyn Error>> {
    let mut c = SelfTuningRegulator::builder(orders(case)?, estimator(case)?, law)
        .actuator(Actuator::new(-case.limit, case.limit)?)
        .b0_projection(B0Projection::positive(1e-4)?)
        .warm_up(warm_up(case)?)
        .build()?;
    closed_loop(case, &mut c, r)
}

/// The self-tuners' own experiment: a PRBS of `warm_up` samples (amplitude
/// `relay`, the same as the PI's relay, held 5 samples) while the estimator
/// learns; it counts in the run (and in the time to adapt).
fn warm_up(case: &Case) -> Result<WarmUp<f64>, Box<dyn Error>> {
    Ok(WarmUp::prbs(case.warm_up, 0.0, case.relay, 5, 7)?)
}

fn pole_placement(case: &Case, r: &[f64]) -> Result<Run, Box<dyn Error>> {
    let pole = (-case.model_pole * case.sample_time).exp();
    let law = PolePlacement::builder()
        .closed_loop_poles(&[pole])?
        .build()?;
    let mut run = self_tuner(case, law, r)?;
    if !run.note.starts_with("stopped") {
        run.note += &format!("pole {pole:.4}");
    }
    Ok(run)
}

fn relay_pi(case: &Case, r: &[f64]) -> Result<Run, Box<dyn Error>> {
    let mut tuner = Autotuner::builder(case.relay, case.sample_time)
        .hysteresis(case.hysteresis)
        .max_duration(20.0 * case.period)
        // the period is counted in whole samples: 5 % admits one sample in
        // 20 (the motor's ~42-sample period wanders by one, 2.4 %)
        .tolerance(0.05)
        .rule(TuningRule::Amigo)
        .form(TuningForm::Pi)
        .actuator(Actuator::new(-case.limit, case.limit)?)
        .build()?;
    let n = (200.0 * case.period / case.sample_time) as usize;
    let mut p = plant(case)?;
    for _ in 0..n {
        let u = tuner.control(0.0, p.output())?;
        tuner.applied(u);
        p.step(u, case.sample_time)?;
        if tuner.report().finished {
            break;
        }
    }
    let report = *tuner.report();
    let Some(gains) = report.running.filter(|_| report.accepted()) else {
        return Ok(Run {
            y: Vec::new(),
            u: Vec::new(),
            note: format!("no gains: {:?}", report.refusal),
        });
    };
    let mut pi = Pid::builder(PidGains::new(gains.kp, gains.ti, 0.0), case.sample_time)
        .actuator(Actuator::new(-case.limit, case.limit)?)
        .build()?;
    let mut run = closed_loop(case, &mut pi, r)?;
    if !run.note.starts_with("stopped") {
        let relay = report.relay.map_or(String::new(), |r| {
            format!("Ku = {:.3}, Tu = {:.3} s; ", r.ultimate_gain(), r.period)
        });
        run.note += &format!("{relay}kp = {:.4}, Ti = {:.4} s", gains.kp, gains.ti);
    }
    Ok(run)
}

/// The measures of `selftune::sim::model_following` (unit-tested there); NaN
/// and `never` for a run that stopped early.
fn measures(y: &[f64], u: &[f64], ym: &[f64], last: usize, ts: f64, amplitude: f64) -> Measures {
    match model_following::measure(y, u, ym, last, ts, amplitude, ADAPTED_SHARE) {
        Some(f) => Measures {
            rms: f.rms,
            rms_last: f.rms_last,
            max_last: f.max_last,
            effort: f.effort,
            moves: f.moves,
            adapted: f.adapted,
        },
        None => Measures {
            rms: f64::NAN,
            rms_last: f64::NAN,
            max_last: f64::NAN,
            effort: f64::NAN,
            moves: f64::NAN,
            adapted: None,
        },
    }
}

fn plot(out: &Path, case: &Case, ym: &[f64], runs: &[(&str, Run)]) -> Result<(), Box<dyn Error>> {
    use selftune::plot::{line_chart, LineChart, Series};
    let t: Vec<f64> = (0..ym.len()).map(|k| k as f64 * case.sample_time).collect();
    let mut chart = LineChart::new(case.title, "time (s)", "output");
    let from = case.period * (case.periods as f64 - 2.0);
    chart.x_range = Some((from, case.period * case.periods as f64));
    chart
        .series
        .push(Series::new("reference model ym", &t, ym).color((0, 0, 0)));
    for (name, run) in runs {
        if run.y.len() == ym.len() {
            chart.series.push(Series::new(*name, &t, &run.y));
        }
    }
    line_chart(&out.join(case.name), &chart)?;
    Ok(())
}
