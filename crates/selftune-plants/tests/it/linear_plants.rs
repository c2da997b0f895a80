//! The continuous linear plants against closed forms, the FOPDT plant and a
//! fine RK4 simulation (none of which shares their code).

use approx::assert_relative_eq;
use proptest::prelude::*;
use selftune_core::{Exogenous, Plant, PlantErrorKind, SteadyState};
use selftune_plants::{
    ContinuousPlant, Error, Fopdt, ModelError, Rk4, StateSpacePlant, TransferFunctionPlant,
};

/// Steps `p` with `u(k)` for `n` holds of `dt`, returning y after each.
fn run<P: Plant>(p: &mut P, n: usize, dt: f64, u: impl Fn(usize) -> f64) -> Vec<f64> {
    (0..n)
        .map(|k| {
            p.step(u(k), dt).unwrap_or_else(|_| panic!("step {k}"));
            p.output()
        })
        .collect()
}

#[test]
fn first_order_step_response_is_exact() {
    let (k, tau, dt) = (2.5, 0.8, 0.05);
    let mut p = TransferFunctionPlant::new(vec![k], vec![tau, 1.0]).unwrap();
    for (i, y) in run(&mut p, 200, dt, |_| 1.0).into_iter().enumerate() {
        let t = (i + 1) as f64 * dt;
        assert_relative_eq!(y, k * (1.0 - (-t / tau).exp()), epsilon = 1e-13);
    }
}

/// The ramp response of `1/(τs + 1)` is the step response of `1/(s(τs + 1))`:
/// `y = t − τ(1 − e^{−t/τ})`.
#[test]
fn first_order_ramp_response_is_exact() {
    let (tau, dt) = (0.4, 0.01);
    let mut p = TransferFunctionPlant::new(vec![1.0], vec![tau, 1.0, 0.0]).unwrap();
    assert!(!p.has_steady_state());
    for (i, y) in run(&mut p, 500, dt, |_| 1.0).into_iter().enumerate() {
        let t = (i + 1) as f64 * dt;
        assert_relative_eq!(y, t - tau * (1.0 - (-t / tau).exp()), epsilon = 1e-12);
    }
}

#[test]
fn second_order_underdamped_step_response_is_exact() {
    let (wn, zeta, dt) = (3.0_f64, 0.15_f64, 0.02);
    let mut p =
        TransferFunctionPlant::new(vec![wn * wn], vec![1.0, 2.0 * zeta * wn, wn * wn]).unwrap();
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let phi = zeta.acos();
    for (i, y) in run(&mut p, 400, dt, |_| 1.0).into_iter().enumerate() {
        let t = (i + 1) as f64 * dt;
        let exact =
            1.0 - (-zeta * wn * t).exp() / (1.0 - zeta * zeta).sqrt() * (wd * t + phi).sin();
        assert_relative_eq!(y, exact, epsilon = 1e-12);
    }
    assert_relative_eq!(p.static_gain().unwrap(), 1.0, epsilon = 1e-15);
}

/// A pure integrator under a step is a ramp; a double integrator a parabola.
#[test]
fn integrators_ramp_and_have_no_steady_state() {
    let mut p = TransferFunctionPlant::new(vec![3.0], vec![1.0, 0.0]).unwrap();
    let y = run(&mut p, 100, 0.1, |_| 2.0);
    assert_relative_eq!(y[99], 60.0, epsilon = 1e-12);
    let err = p.initialize_steady_state(1.0).unwrap_err();
    assert!(matches!(err, Error::NoSteadyState { .. }), "{err}");
    assert!(err.to_string().contains("s = 0"));
    assert!(p.steady_input(1.0).is_err());
    let a = vec![vec![0.0, 1.0], vec![0.0, 0.0]];
    let mut p = StateSpacePlant::new(a, vec![0.0, 1.0], vec![1.0, 0.0]).unwrap();
    let y = run(&mut p, 37, 0.1, |_| 1.0);
    assert_relative_eq!(y[36], 3.7 * 3.7 / 2.0, epsilon = 1e-12);
    assert!(!p.has_steady_state() && p.static_gain().is_none());
}

/// A dead time of 0.237 s at a 0.1 s step: the response to a step at t = 0
/// starts 0.237 s later, exactly.
#[test]
fn a_dead_time_that_is_not_a_multiple_of_the_step_is_exact() {
    let (k, tau, l, dt) = (1.5, 0.6, 0.237, 0.1);
    let mut p = TransferFunctionPlant::builder(vec![k], vec![tau, 1.0])
        .dead_time(l)
        .sample_time(dt)
        .build()
        .unwrap();
    for (i, y) in run(&mut p, 100, dt, |_| 1.0).into_iter().enumerate() {
        let t = (i + 1) as f64 * dt;
        let exact = if t <= l {
            0.0
        } else {
            k * (1.0 - (-(t - l) / tau).exp())
        };
        assert!((y - exact).abs() < 1e-12, "t = {t}: {y} vs {exact}");
    }
}

/// Against the FOPDT plant (its own exact solution and delay line) with an
/// input that changes every sample, for dead times on and off the grid.
#[test]
fn agrees_with_the_fopdt_plant() {
    let u = |k: usize| ((k * 7919) % 13) as f64 - 6.0;
    for l in [0.0, 0.3, 0.237, 1.0 / 3.0, 0.05] {
        let dt = 0.05;
        let mut f = Fopdt::new(2.0, 0.7, l, dt).unwrap();
        let mut p = TransferFunctionPlant::builder(vec![2.0], vec![0.7, 1.0])
            .dead_time(l)
            .sample_time(dt)
            .build()
            .unwrap();
        let yf = run(&mut f, 600, dt, u);
        let yp = run(&mut p, 600, dt, u);
        for (k, (a, b)) in yf.iter().zip(&yp).enumerate() {
            assert!((a - b).abs() < 1e-11, "L = {l}, k = {k}: {a} vs {b}");
        }
    }
}

/// `dx/dt = A x + B u` on fixed arrays, for the RK4 reference.
struct Linear<const N: usize> {
    a: [[f64; N]; N],
    b: [f64; N],
    c: [f64; N],
}

impl<const N: usize> ContinuousPlant<f64, N> for Linear<N> {
    type Error = PlantErrorKind;
    fn derivative(&self, x: &[f64; N], u: f64, dx: &mut [f64; N]) {
        for ((d, row), b) in dx.iter_mut().zip(&self.a).zip(&self.b) {
            *d = b * u + row.iter().zip(x).map(|(a, x)| a * x).sum::<f64>();
        }
    }
    fn output(&self, x: &[f64; N], _u: f64) -> f64 {
        (0..N).map(|i| self.c[i] * x[i]).sum()
    }
    fn outputs(&self, x: &[f64; N], u: f64, out: &mut [f64]) {
        out[0] = self.output(x, u);
    }
    fn output_names(&self) -> &[&'static str] {
        &["y"]
    }
}

/// Compares the ZOH plant with RK4 at `h` over `n` holds of `dt` of a
/// staircase input; returns the largest difference relative to max |y|.
fn against_rk4<const N: usize>(
    m: Linear<N>,
    dt: f64,
    h: f64,
    inputs: &[f64],
) -> (f64, Vec<f64>, Vec<f64>) {
    let rows: Vec<Vec<f64>> = m.a.iter().map(|r| r.to_vec()).collect();
    let mut p = StateSpacePlant::new(rows, m.b.to_vec(), m.c.to_vec()).unwrap();
    let mut r = Rk4::new(m, [0.0; N], h).unwrap();
    let yp = run(&mut p, inputs.len(), dt, |k| inputs[k]);
    let yr = run(&mut r, inputs.len(), dt, |k| inputs[k]);
    let scale = yr.iter().fold(1e-3f64, |m, v| m.max(v.abs()));
    let worst = yp
        .iter()
        .zip(&yr)
        .map(|(a, b)| (a - b).abs() / scale)
        .fold(0.0, f64::max);
    (worst, yp, yr)
}

#[test]
fn agrees_with_rk4_at_a_small_step_on_a_third_order_model() {
    let m = Linear {
        a: [[-1.0, 2.0, 0.0], [-2.0, -1.0, 0.5], [0.0, 0.3, -4.0]],
        b: [1.0, 0.0, 2.0],
        c: [0.5, -1.0, 1.0],
    };
    let inputs: Vec<f64> = (0..200).map(|k| ((k / 17) % 3) as f64 - 1.0).collect();
    let (worst, ..) = against_rk4(m, 0.05, 1e-4, &inputs);
    assert!(worst < 1e-10, "{worst}");
}

#[test]
fn steady_state_is_an_equilibrium_and_inverts_the_gain() {
    // 4/((s + 1)(s + 2)), static gain 2, dead time 0.15 s.
    let mut p = TransferFunctionPlant::builder(vec![4.0], vec![1.0, 3.0, 2.0])
        .dead_time(0.15)
        .sample_time(0.1)
        .build()
        .unwrap();
    assert_relative_eq!(p.static_gain().unwrap(), 2.0, epsilon = 1e-14);
    assert_relative_eq!(p.steady_input(3.0).unwrap(), 1.5, epsilon = 1e-14);
    p.initialize_steady_state(1.5).unwrap();
    assert_relative_eq!(p.output(), 3.0, epsilon = 1e-14);
    for y in run(&mut p, 50, 0.1, |_| 1.5) {
        assert_relative_eq!(y, 3.0, epsilon = 1e-13);
    }
    // A load disturbance at the input moves the steady state by K·d.
    p.set_exogenous("disturbance", 0.5).unwrap();
    assert_eq!(p.exogenous("disturbance"), Ok(0.5));
    let y = run(&mut p, 300, 0.1, |_| 1.5);
    assert_relative_eq!(y[299], 4.0, epsilon = 1e-9);
    assert_eq!(
        p.set_exogenous("torque", 1.0),
        Err(PlantErrorKind::UnknownSignal)
    );
    p.initialize_steady_state(1.5).unwrap();
    assert_relative_eq!(p.output(), 4.0, epsilon = 1e-14);
    assert_relative_eq!(p.steady_input(4.0).unwrap(), 1.5, epsilon = 1e-14);
}

#[test]
fn initial_state_and_refused_steps_leave_the_state() {
    let mut p = TransferFunctionPlant::new(vec![1.0, 0.0], vec![1.0, 0.0, 1.0]).unwrap();
    // s/(s² + 1) from x = [1, 0] (ẋ₁ = −x₂, ẋ₂ = x₁) free: y = x₁ = cos t.
    p.set_state(&[1.0, 0.0]).unwrap();
    assert_eq!(p.output(), 1.0);
    let y = run(&mut p, 10, 0.1, |_| 0.0);
    assert_relative_eq!(y[9], 1.0f64.cos(), epsilon = 1e-13);
    let before = p.state_space().state().to_vec();
    assert!(matches!(
        p.step(f64::NAN, 0.1),
        Err(Error::InvalidInput { .. })
    ));
    assert!(matches!(p.step(1.0, 0.0), Err(Error::InvalidStep { .. })));
    assert!(matches!(
        p.step(1.0, f64::INFINITY),
        Err(Error::InvalidStep { .. })
    ));
    assert_eq!(p.state_space().state(), &before[..]);
    let err = p.set_state(&[1.0]).unwrap_err();
    assert_eq!(
        err,
        Error::Model(ModelError::Length {
            key: "initial_state",
            expected: 2,
            found: 1
        })
    );
    assert!(p.set_state(&[1.0, f64::NAN]).is_err());
    // A diverging plant reports a non-finite state and keeps the last one.
    let mut q = TransferFunctionPlant::new(vec![1.0], vec![1.0, -800.0]).unwrap();
    q.step(1.0, 0.5).unwrap();
    let x = q.state_space().state().to_vec();
    assert_eq!(q.step(1.0, 1.0), Err(Error::NonFiniteState));
    assert_eq!(q.state_space().state(), &x[..]);
    // So does a diverging mode the output does not see (C = [0, 1]): the
    // small path tests only y, which `0·∞ = NaN` makes non-finite too.
    let a = vec![vec![800.0, 0.0], vec![0.0, -1.0]];
    let mut r = StateSpacePlant::new(a, vec![1.0, 1.0], vec![0.0, 1.0]).unwrap();
    r.step(1.0, 0.5).unwrap();
    let x = r.state().to_vec();
    assert!(x[0] > 1e170 && r.output().is_finite());
    assert_eq!(r.step(1.0, 0.5), Err(Error::NonFiniteState));
    assert_eq!(r.state(), &x[..]);
    assert_eq!(q.output_names(), &["y"]);
    assert_eq!(q.input_name(), "u");
}

fn model_error(r: Result<impl Sized, Error>) -> ModelError {
    match r {
        Err(Error::Model(m)) => m,
        Err(e) => panic!("not a model error: {e}"),
        Ok(_) => panic!("accepted"),
    }
}

#[test]
fn bad_models_are_refused_naming_the_key() {
    let tf = |n: Vec<f64>, d: Vec<f64>| model_error(TransferFunctionPlant::new(n, d));
    let biproper = tf(vec![1.0, 1.0], vec![1.0, 2.0]);
    assert_eq!(biproper.key(), "numerator");
    assert!(biproper.to_string().contains("algebraic loop"));
    let improper = tf(vec![1.0, 0.0, 0.0], vec![1.0, 2.0]);
    assert_eq!(
        improper,
        ModelError::NotStrictlyProper {
            numerator_degree: 2,
            denominator_degree: 1
        }
    );
    // A static gain is biproper too.
    assert_eq!(tf(vec![1.0], vec![2.0]).key(), "numerator");
    // Leading zeros do not count: 0·s + 1 over s + 1 is strictly proper.
    assert!(TransferFunctionPlant::new(vec![0.0, 1.0], vec![1.0, 1.0]).is_ok());
    assert_eq!(
        tf(vec![1.0], vec![0.0, 1.0, 1.0]),
        ModelError::ZeroLeadingCoefficient
    );
    assert_eq!(tf(vec![1.0], vec![0.0, 1.0, 1.0]).key(), "denominator");
    assert_eq!(tf(vec![], vec![1.0, 1.0]).key(), "numerator");
    assert_eq!(tf(vec![1.0], vec![]).key(), "denominator");
    let nan = tf(vec![1.0], vec![1.0, f64::NAN]);
    assert!(matches!(
        nan,
        ModelError::NonFinite {
            key: "denominator",
            index: 1,
            ..
        }
    ));
    assert_eq!(tf(vec![f64::INFINITY], vec![1.0, 1.0]).key(), "numerator");
    let long = vec![1.0; 66];
    assert_eq!(tf(vec![1.0], long).key(), "denominator");

    let ss =
        |a: Vec<Vec<f64>>, b: Vec<f64>, c: Vec<f64>| model_error(StateSpacePlant::new(a, b, c));
    assert_eq!(ss(vec![], vec![], vec![]).key(), "a");
    assert_eq!(
        ss(
            vec![vec![1.0, 0.0], vec![1.0]],
            vec![1.0, 1.0],
            vec![1.0, 1.0]
        ),
        ModelError::NotSquare {
            row: 1,
            expected: 2,
            found: 1
        }
    );
    assert_eq!(ss(vec![vec![-1.0]], vec![1.0, 2.0], vec![1.0]).key(), "b");
    assert_eq!(ss(vec![vec![-1.0]], vec![1.0], vec![]).key(), "c");
    assert_eq!(ss(vec![vec![f64::NAN]], vec![1.0], vec![1.0]).key(), "a");
    assert_eq!(ss(vec![vec![-1.0]], vec![1.0], vec![f64::NAN]).key(), "c");
    let d = model_error(
        StateSpacePlant::builder(vec![vec![-1.0]], vec![1.0], vec![1.0])
            .d(0.5)
            .build(),
    );
    assert_eq!(d, ModelError::DirectFeedthrough { value: 0.5 });
    assert!(d.to_string().contains("algebraic loop"));
    assert!(
        StateSpacePlant::builder(vec![vec![-1.0]], vec![1.0], vec![1.0])
            .d(0.0)
            .build()
            .is_ok()
    );

    let param = |r: Result<TransferFunctionPlant, Error>| match r {
        Err(Error::Parameter(p)) => p.field,
        other => panic!("{other:?}"),
    };
    let b = || TransferFunctionPlant::builder(vec![1.0], vec![1.0, 1.0]);
    assert_eq!(param(b().dead_time(-0.1).build()), "dead_time");
    assert_eq!(param(b().dead_time(f64::NAN).build()), "dead_time");
    assert_eq!(param(b().sample_time(0.0).build()), "sample_time");
    assert_eq!(
        param(b().dead_time(1e6).sample_time(1e-3).build()),
        "dead_time"
    );
}

/// A random stable model: poles with negative real parts (real or a
/// complex pair), a numerator of lower degree, unit leading coefficient.
fn stable_denominator(poles: &[(f64, f64)]) -> Vec<f64> {
    // Multiply out (s − p) for real p, (s² − 2σ s + σ² + ω²) for pairs.
    let mut d = vec![1.0];
    for &(sigma, w) in poles {
        let f: Vec<f64> = if w == 0.0 {
            vec![1.0, -sigma]
        } else {
            vec![1.0, -2.0 * sigma, sigma * sigma + w * w]
        };
        let mut out = vec![0.0; d.len() + f.len() - 1];
        for (i, a) in d.iter().enumerate() {
            for (j, b) in f.iter().enumerate() {
                out[i + j] += a * b;
            }
        }
        d = out;
    }
    d
}

fn canonical<const N: usize>(num: &[f64], den: &[f64]) -> Linear<N> {
    let mut a = [[0.0; N]; N];
    for j in 0..N {
        a[0][j] = -den[j + 1];
    }
    for i in 1..N {
        a[i][i - 1] = 1.0;
    }
    let mut b = [0.0; N];
    b[0] = 1.0;
    let mut c = [0.0; N];
    c[N - num.len()..].copy_from_slice(num);
    Linear { a, b, c }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// The transfer-function plant's ZOH against RK4 at 1/200 of the step
    /// on a random stable 2nd- or 3rd-order model and a random staircase.
    #[test]
    fn zoh_of_a_random_stable_model_matches_fine_rk4(
        sigma in -3.0f64..-0.2,
        w in 0.0f64..4.0,
        third in proptest::option::of(-5.0f64..-0.1),
        num in proptest::collection::vec(-2.0f64..2.0, 1..3),
        dt in 0.01f64..0.2,
        steps in proptest::collection::vec(-1.0f64..1.0, 40),
    ) {
        let mut poles = vec![if w < 0.5 { (sigma, 0.0) } else { (sigma, w) }];
        if w < 0.5 { poles.push((sigma * 1.7, 0.0)); }
        if let Some(p) = third { poles.push((p, 0.0)); }
        let den = stable_denominator(&poles);
        let n = den.len() - 1;
        let mut tf = TransferFunctionPlant::new(num.clone(), den.clone()).unwrap();
        let yt = run(&mut tf, steps.len(), dt, |k| steps[k]);
        let (worst, yp, yr) = if n == 2 {
            against_rk4(canonical::<2>(&num, &den), dt, dt / 200.0, &steps)
        } else {
            against_rk4(canonical::<3>(&num, &den), dt, dt / 200.0, &steps)
        };
        prop_assert!(worst < 1e-9, "ZOH against RK4: {worst:e}");
        // The transfer-function plant is that same realisation.
        for (a, b) in yt.iter().zip(&yp) {
            prop_assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()));
        }
        prop_assert_eq!(yr.len(), steps.len());
    }

    /// A random stable state-space model (A = −(MᵀM + 0.1 I) + S, S skew).
    #[test]
    fn zoh_of_a_random_state_space_model_matches_fine_rk4(
        m in proptest::collection::vec(-1.0f64..1.0, 9),
        s in proptest::collection::vec(-2.0f64..2.0, 3),
        b in proptest::collection::vec(-1.0f64..1.0, 3),
        c in proptest::collection::vec(-1.0f64..1.0, 3),
        dt in 0.01f64..0.3,
    ) {
        let mut a = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] = -(0..3).map(|k| m[k * 3 + i] * m[k * 3 + j]).sum::<f64>();
            }
            a[i][i] -= 0.1;
        }
        let skew = [[0.0, s[0], s[1]], [-s[0], 0.0, s[2]], [-s[1], -s[2], 0.0]];
        for i in 0..3 { for j in 0..3 { a[i][j] += skew[i][j]; } }
        let lin = Linear { a, b: [b[0], b[1], b[2]], c: [c[0], c[1], c[2]] };
        let inputs: Vec<f64> = (0..30).map(|k| if (k / 5) % 2 == 0 { 1.0 } else { -0.5 }).collect();
        let (worst, ..) = against_rk4(lin, dt, dt / 200.0, &inputs);
        prop_assert!(worst < 1e-9, "ZOH against RK4: {worst:e}");
    }
}
