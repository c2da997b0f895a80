//! Property tests of the laws (issue 4 §3) that need no other crate.

use approx::assert_relative_eq;
use proptest::prelude::*;
use selftune_control::poly::{mul, predictor_polynomials};
use selftune_control::{
    Actuator, Design, DesignInput, DesignSetup, FallbackReason, Gmv, Pi, PolePlacement,
    SelfTuningRegulator, UStar,
};
use selftune_core::{
    ArxOrders, ArxParameters, Controller, Estimator, EstimatorErrorKind, OperatingPoint,
};

const CASES: u32 = 64;

fn setup(orders: ArxOrders) -> DesignSetup<f64> {
    DesignSetup {
        orders,
        incremental: false,
        operating_point: OperatingPoint::absolute(),
        initial_input: 0.0,
    }
}

/// Random orders and a random model/history with |b0| ≥ 0.2.
fn model_and_history() -> impl Strategy<Value = (ArxOrders, Vec<f64>, Vec<f64>, Vec<f64>)> {
    (1usize..=4, 1usize..=5, 1usize..=3, any::<bool>()).prop_flat_map(|(na, nb, nk, c)| {
        let o = ArxOrders::new(na, nb, nk).unwrap().with_constant(c);
        let n = o.n_parameters();
        (
            Just(o),
            prop::collection::vec(-2.0..2.0f64, n),
            prop::collection::vec(-10.0..10.0f64, na + 1),
            prop::collection::vec(-10.0..10.0f64, nk + nb - 1),
            0.2..3.0f64,
            any::<bool>(),
        )
            .prop_map(|(o, mut theta, y, v, b0, neg)| {
                theta[o.na()] = if neg { -b0 } else { b0 };
                (o, theta, y, v)
            })
    })
}

fn law(rho: f64, u_star: UStar<f64>, o: ArxOrders) -> Gmv<f64> {
    let mut g = Gmv::builder()
        .control_penalty(rho)
        .u_star(u_star)
        .build()
        .unwrap();
    g.start(&setup(o)).unwrap();
    g
}

fn compute(
    g: &mut Gmv<f64>,
    o: ArxOrders,
    theta: &[f64],
    y: &[f64],
    v: &[f64],
    w: f64,
) -> Option<f64> {
    g.compute(&DesignInput {
        model: ArxParameters::new(o, theta).unwrap(),
        outputs: y,
        inputs: v,
        reference: w,
        measured: &[],
    })
    .input
}

/// A fixed proptest seed, so CI runs the same cases every time (failures still
/// shrink and are saved to `proptest-regressions`).
fn config() -> ProptestConfig {
    ProptestConfig {
        cases: CASES,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x0005_e1f7),
        ..ProptestConfig::default()
    }
}

/// The law (14) for `nk = 1` as documented, summed left to right in plain
/// loops: `u = (w − (c + (Σ_{j≥1} b_j v_{t−j} − Σ aᵢ y_{t+1−i})) + ρ u*) / (b₀ + ρ)`,
/// with `u* = (A(1) w − c) / B(1)` from the model or a fixed value.
fn law_by_formula(
    o: ArxOrders,
    theta: &[f64],
    y: &[f64],
    v: &[f64],
    w: f64,
    rho: f64,
    fixed: Option<f64>,
) -> f64 {
    let (a, rest) = theta.split_at(o.na());
    let (b, rest) = rest.split_at(o.nb());
    let c = rest.first().copied().unwrap_or(0.0);
    // every sum left to right from its first term (`x₀ + x₁ + …`, no leading `0 +`)
    fn sum(mut terms: impl Iterator<Item = f64>) -> f64 {
        let first = terms.next();
        first.map_or(0.0, |first| terms.fold(first, |s, x| s + x))
    }
    let bv = sum(b[1..].iter().zip(v).map(|(p, q)| p * q));
    let ay = sum(a.iter().zip(y).map(|(p, q)| p * q));
    let u_star = fixed.unwrap_or_else(|| {
        let a1 = a.iter().fold(1.0, |s, p| s + p);
        let b1 = sum(b.iter().copied());
        (a1 * w - c) / b1
    });
    (w - (c + (bv - ay)) + rho * u_star) / (b[0] + rho)
}

/// Orders across the boundary of the law's unrolled inline path (sums of up
/// to 8 terms) and its out-of-line general path, `nk = 1`.
fn long_model() -> impl Strategy<Value = (ArxOrders, Vec<f64>, Vec<f64>, Vec<f64>)> {
    (1usize..=12, 1usize..=12, any::<bool>()).prop_flat_map(|(na, nb, c)| {
        let o = ArxOrders::new(na, nb, 1).unwrap().with_constant(c);
        (
            Just(o),
            prop::collection::vec(-1.0..1.0f64, o.n_parameters()),
            prop::collection::vec(-10.0..10.0f64, na + 1),
            prop::collection::vec(-10.0..10.0f64, nb - 1),
            0.5..3.0f64,
        )
            .prop_map(|(o, mut theta, y, v, b0)| {
                theta[o.na()] = b0;
                // B(1) away from zero for u* from the model
                theta[o.na() + o.nb() - 1] += 3.0 * b0;
                (o, theta, y, v)
            })
    })
}

proptest! {
    #![proptest_config(config())]

    /// For `nk = 1` both code paths of the law (the inline, unrolled one for
    /// sums of up to 8 terms and the general one beyond) compute the
    /// documented formula bit for bit, with a fixed u* and with u* from the model.
    #[test]
    fn law_equals_its_formula_bit_for_bit_on_both_paths((o, theta, y, v) in long_model(),
                                                        rho in 0.0..2.0f64, w in -5.0..5.0f64,
                                                        us in -3.0..3.0f64) {
        for fixed in [Some(us), None] {
            let strategy = fixed.map_or(UStar::Model, UStar::Fixed);
            let mut g = law(rho, strategy, o);
            let u = compute(&mut g, o, &theta, &y, &v, w).unwrap();
            let expected = law_by_formula(o, &theta, &y, &v, w, rho, fixed);
            prop_assert_eq!(u.to_bits(), expected.to_bits(), "{:?} u* {:?}: {} vs {}", o, fixed, u, expected);
        }
    }

    /// History slices shorter than the orders need, or a model with other
    /// orders than the law was started for, give no input (`NotStarted`), on
    /// both code paths and for `nk > 1`; never a panic.
    #[test]
    fn short_histories_and_other_orders_fall_back((o, theta, y, v) in long_model(), nk in 1usize..=3,
                                                   short_y in any::<bool>()) {
        let o = ArxOrders::new(o.na(), o.nb(), nk).unwrap().with_constant(o.has_constant());
        let v: Vec<f64> = v.iter().copied().chain(core::iter::repeat_n(0.5, nk - 1)).collect();
        let mut g = law(0.1, UStar::Model, o);
        let (y_short, v_short) = if short_y || v.is_empty() {
            (&y[..o.na() - 1], &v[..])
        } else {
            (&y[..], &v[..v.len() - 1])
        };
        let x = DesignInput {
            model: ArxParameters::new(o, &theta).unwrap(),
            outputs: y_short,
            inputs: v_short,
            reference: 1.0,
            measured: &[],
        };
        prop_assert_eq!(g.compute(&x).fallback, Some(FallbackReason::NotStarted));
        prop_assert_eq!(g.compute(&x).input, None);
        // the full histories work
        prop_assert!(compute(&mut g, o, &theta, &y, &v, 1.0).is_some());
        // a model with one more pole than the law was started for does not
        let other = ArxOrders::new(o.na() + 1, o.nb(), nk).unwrap().with_constant(o.has_constant());
        let theta_other: Vec<f64> = core::iter::once(0.1).chain(theta.iter().copied()).collect();
        let y_other: Vec<f64> = y.iter().copied().chain([0.0]).collect();
        let x = DesignInput {
            model: ArxParameters::new(other, &theta_other).unwrap(),
            outputs: &y_other,
            inputs: &v,
            reference: 1.0,
            measured: &[],
        };
        prop_assert_eq!(g.compute(&x).fallback, Some(FallbackReason::NotStarted));
    }

    /// With a fixed u*, u is affine in w with slope 1/(b0 + ρ).
    #[test]
    fn law_is_affine_in_the_reference((o, theta, y, v) in model_and_history(), rho in 0.0..5.0f64,
                                      w1 in -5.0..5.0f64, w2 in -5.0..5.0f64, us in -3.0..3.0f64) {
        let b0 = theta[o.na()];
        prop_assume!((b0 + rho).abs() > 0.1);
        let mut g = law(rho, UStar::Fixed(us), o);
        let u1 = compute(&mut g, o, &theta, &y, &v, w1).unwrap();
        let u2 = compute(&mut g, o, &theta, &y, &v, w2).unwrap();
        let slope = 1.0 / (b0 + rho);
        prop_assert!(((u2 - u1) - slope * (w2 - w1)).abs() <= 1e-9 * (1.0 + u1.abs() + u2.abs()));
    }

    /// As ρ → ∞, u → u*: the law (14) is `(b̂₀ + ρ)(u − u*) = w − r − b̂₀ u*`,
    /// with `r` the prediction without the `b̂₀ u` term, so `|u − u*|` falls as
    /// `1/(b̂₀ + ρ)`. The identity is checked at every ρ, to a tolerance scaled
    /// to its terms; `r` is read off the law at ρ = 0 and u* = 0 (`u₀ = (w − r)/b̂₀`).
    #[test]
    fn large_penalty_drives_the_input_to_u_star((o, theta, y, v) in model_and_history(), us in -3.0..3.0f64,
                                               w in -5.0..5.0f64) {
        let b0 = theta[o.na()];
        let mut g = law(0.0, UStar::Fixed(0.0), o);
        let w_minus_r = b0 * compute(&mut g, o, &theta, &y, &v, w).unwrap();
        let r = w - w_minus_r;
        let mut errs = Vec::new();
        for rho in [1e2, 1e4, 1e6] {
            let mut g = law(rho, UStar::Fixed(us), o);
            let u = compute(&mut g, o, &theta, &y, &v, w).unwrap();
            let lhs = (u - us) * (b0 + rho);
            let rhs = w - r - b0 * us;
            let tol = 1e-9 * (w.abs() + r.abs() + (b0.abs() + rho) * us.abs());
            prop_assert!((lhs - rhs).abs() <= tol, "ρ = {rho}: (u − u*)(b̂₀ + ρ) = {lhs}, w − r − b̂₀u* = {rhs}");
            errs.push((u - us).abs());
        }
        prop_assert!(errs[2] <= errs[0] + 1e-12, "{errs:?}");
    }

    /// With the exact model and u* from the model, (y ≡ w, u ≡ u*) is a fixed
    /// point of the closed loop: the law returns u* there (any nk, with or without bias).
    #[test]
    fn model_u_star_makes_y_equal_w_a_steady_state((o, theta, _y, _v) in model_and_history(),
                                                   rho in 0.0..5.0f64, w in -5.0..5.0f64) {
        let p = ArxParameters::new(o, &theta).unwrap();
        prop_assume!(p.b_at_one().abs() > 0.1 && (theta[o.na()] + rho).abs() > 0.1);
        let u_star = (p.a_at_one() * w - p.bias().unwrap_or(0.0)) / p.b_at_one();
        let y = vec![w; o.na() + 1];
        let v = vec![u_star; o.input_history()];
        let mut g = law(rho, UStar::Model, o);
        let u = compute(&mut g, o, &theta, &y, &v, w).unwrap();
        assert_relative_eq!(u, u_star, epsilon = 1e-9, max_relative = 1e-9);
        // and the model's output at that input is w
        let steady_y = (p.b_at_one() * u + p.bias().unwrap_or(0.0)) / p.a_at_one();
        prop_assume!(p.a_at_one().abs() > 0.1);
        assert_relative_eq!(steady_y, w, epsilon = 1e-8, max_relative = 1e-8);
    }

    /// A F + q^{−d} G = 1 holds exactly for integer coefficients and to
    /// rounding for real ones.
    #[test]
    fn predictor_identity_holds(a_int in prop::collection::vec(-3i32..=3, 1..=5), d in 1usize..=4,
                                a_real in prop::collection::vec(-1.5..1.5f64, 1..=5)) {
        for (a, exact) in [(a_int.iter().map(|&v| v as f64).collect::<Vec<_>>(), true), (a_real.clone(), false)] {
            let na = a.len();
            let (mut f, mut g) = (vec![0.0; d], vec![0.0; na]);
            predictor_polynomials(&a, &mut f, &mut g);
            let mut a_full = vec![1.0];
            a_full.extend_from_slice(&a);
            let mut lhs = vec![0.0; na + d];
            mul(&a_full, &f, &mut lhs);
            for (m, gm) in g.iter().enumerate() {
                lhs[d + m] += gm;
            }
            let scale = lhs.iter().chain(&g).fold(1.0f64, |s, v| s.max(v.abs()));
            for (k, l) in lhs.iter().enumerate() {
                let expected = if k == 0 { 1.0 } else { 0.0 };
                if exact {
                    prop_assert_eq!(*l, expected);
                } else {
                    prop_assert!((l - expected).abs() <= 1e-12 * scale, "k={} lhs={} scale={}", k, l, scale);
                }
            }
        }
    }

    /// The pole-placement Diophantine A Δ R' + q^{−d} B S = P holds for random coprime A, B.
    #[test]
    fn pole_placement_identity_holds(na in 1usize..=3, nb in 1usize..=3, d in 1usize..=2,
                                     coeffs in prop::collection::vec(-1.0..1.0f64, 6),
                                     poles in prop::collection::vec(-0.9..0.9f64, 0..=3)) {
        let o = ArxOrders::new(na, nb, d).unwrap();
        let mut theta: Vec<f64> = coeffs[..na + nb].to_vec();
        theta[na] += if theta[na] >= 0.0 { 0.5 } else { -0.5 };
        // at most na + d + nb − 1 closed-loop poles (more is a start error, tested in the crate)
        prop_assume!(poles.len() < na + d + nb);
        let mut pp = PolePlacement::builder().closed_loop_poles(&poles).unwrap().build().unwrap();
        pp.start(&setup(o)).unwrap();
        let act = pp.compute(&DesignInput {
            model: ArxParameters::new(o, &theta).unwrap(),
            outputs: &vec![0.0; na + 1],
            inputs: &vec![0.0; d + nb - 1],
            reference: 1.0,
            measured: &[],
        });
        prop_assume!(act.input.is_some()); // (nearly) common factors are reported, not solved
        let (a, b) = (&theta[..na], &theta[na..]);
        let mut a_delta = vec![0.0; na + 2];
        a_delta[0] = 1.0;
        let mut prev = 1.0;
        for i in 0..na { a_delta[i + 1] = a[i] - prev; prev = a[i]; }
        a_delta[na + 1] = -prev;
        let n = na + d + nb;
        let mut lhs = vec![0.0; n];
        for (j, r) in pp.r_prime().iter().enumerate() {
            for (i, c) in a_delta.iter().enumerate() { lhs[i + j] += c * r; }
        }
        for (k, s) in pp.s().iter().enumerate() {
            for (i, c) in b.iter().enumerate() { lhs[d + i + k] += c * s; }
        }
        let scale = pp.r_prime().iter().chain(pp.s()).fold(1.0f64, |m, v| m.max(v.abs()));
        for (k, l) in lhs.iter().enumerate() {
            let p = pp.characteristic().get(k).copied().unwrap_or(0.0);
            prop_assert!((l - p).abs() <= 1e-9 * scale, "k={} lhs={} p={}", k, l, p);
        }
        // and the sum is Π(1 − pᵢ q⁻¹) of the poles asked for, built here from
        // the poles (not from the design's own `characteristic()`)
        let mut wanted = vec![1.0];
        for &p in &poles {
            let mut next = wanted.clone();
            next.push(0.0);
            for (k, c) in wanted.iter().enumerate() { next[k + 1] -= p * c; }
            wanted = next;
        }
        for (k, l) in lhs.iter().enumerate() {
            let p = wanted.get(k).copied().unwrap_or(0.0);
            prop_assert!((l - p).abs() <= 1e-9 * scale, "k={} A Δ R' + q^-d B S = {} but Π(1 − pᵢ q⁻¹) = {}", k, l, p);
        }
    }
}

/// Normalized-gradient estimator (a stand-in; the RLS of `selftune-rls` is
/// tested with the regulator in the top-level tests).
struct Ng(Vec<f64>);
impl Estimator for Ng {
    type Error = EstimatorErrorKind;
    fn update(&mut self, phi: &[f64], y: f64) -> Result<f64, Self::Error> {
        if !y.is_finite() || phi.iter().any(|p| !p.is_finite()) {
            return Err(EstimatorErrorKind::NonFiniteSample);
        }
        let e = y - self.predict(phi);
        let n = 1.0 + phi.iter().map(|p| p * p).sum::<f64>();
        let next: Vec<f64> = self.0.iter().zip(phi).map(|(t, p)| t + e * p / n).collect();
        if next.iter().all(|v| v.is_finite()) {
            self.0 = next;
            Ok(e)
        } else {
            Err(EstimatorErrorKind::NumericalFailure)
        }
    }
    fn parameters(&self) -> &[f64] {
        &self.0
    }
    fn reset(&mut self) {}
}

fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -1e3..1e3f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => prop::num::f64::NORMAL,
    ]
}

proptest! {
    #![proptest_config(config())]

    /// Whatever the measurements (NaN, ±∞, huge), the commands are finite and
    /// inside the actuator range, for the GMV regulator and the PI.
    #[test]
    fn commands_stay_finite_and_inside_the_limits(ys in prop::collection::vec(wild(), 1..120),
                                                  ws in prop::collection::vec(-1e3..1e3f64, 120),
                                                  rho in 0.0..1.0f64, lo in -10.0..0.0f64, span in 0.1..100.0f64,
                                                  rate in prop::option::of(0.01..10.0f64),
                                                  incremental in any::<bool>(), noise in -1e3..1e3f64) {
        let o = ArxOrders::new(2, 3, 1).unwrap();
        let mut act = Actuator::new(lo, lo + span).unwrap();
        if let Some(r) = rate { act = act.with_rate_limit(r).unwrap(); }
        let law = Gmv::builder().control_penalty(rho).u_star(UStar::Model).build().unwrap();
        let mut reg = SelfTuningRegulator::builder(o, Ng(vec![0.0, 0.0, 0.1, 0.0, 0.0]), law)
            .actuator(act)
            .incremental(incremental)
            .initial_input(lo)
            .build()
            .unwrap();
        let mut pi = Pi::builder(2.0, 0.1, 0.01).actuator(act).build().unwrap();
        for (k, &y) in ys.iter().enumerate() {
            let u = reg.control(ws[k], y).unwrap();
            prop_assert!(u.is_finite() && u >= lo && u <= lo + span, "u = {}", u);
            // the plant received something else (noise), sometimes
            reg.applied(if k % 3 == 0 { act.clamp(u + noise) } else { u });
            let up = pi.control(ws[k], y).unwrap();
            prop_assert!(up.is_finite() && up >= lo && up <= lo + span);
            pi.applied(up);
        }
    }
}

/// `(input, u*, fallback)` of an action, floats as bits, for exact comparison.
fn action_bits(
    a: &selftune_control::Action<f64>,
) -> (Option<u64>, Option<u64>, Option<FallbackReason>) {
    (
        a.input.map(f64::to_bits),
        a.u_star.map(f64::to_bits),
        a.fallback,
    )
}

/// Runs `FixedOrderGmv<f64, NA, NB>` and the `Gmv` it wraps side by side over
/// `steps` samples of a random model and history (θ, y, v, w redrawn from
/// `vals` each sample, some entries NaN or tiny when `vals` says so) and
/// checks that every action is the same bit for bit; then checks the orders
/// and history guards.
fn fixed_order_matches_gmv<const NA: usize, const NB: usize>(
    constant: bool,
    strategy: UStar<f64>,
    rho: f64,
    vals: &[f64],
) -> Result<(), TestCaseError> {
    use selftune_control::FixedOrderGmv;
    let o = ArxOrders::new(NA, NB, 1).unwrap().with_constant(constant);
    let n = o.n_parameters();
    let gmv = Gmv::builder()
        .control_penalty(rho)
        .u_star(strategy)
        .build()
        .unwrap();
    let mut fixed = FixedOrderGmv::<f64, NA, NB>::new(gmv.clone());
    let mut dynamic = gmv;
    let s = DesignSetup {
        initial_input: 0.3,
        ..setup(o)
    };
    fixed.start(&s).unwrap();
    dynamic.start(&s).unwrap();
    let per_step = n + NA + NB;
    for chunk in vals.chunks_exact(per_step + 1) {
        let (theta, rest) = chunk.split_at(n);
        let (y, rest) = rest.split_at(NA);
        let (v, w) = rest.split_at(NB - 1);
        let x = DesignInput {
            model: ArxParameters::new(o, theta).unwrap(),
            outputs: y,
            inputs: v,
            reference: w[0],
            measured: &[],
        };
        let (af, ad) = (fixed.compute(&x), dynamic.compute(&x));
        prop_assert_eq!(action_bits(&af), action_bits(&ad), "{:?} {:?}", o, strategy);
        let applied = af.input.unwrap_or(0.0);
        fixed.applied(applied);
        dynamic.applied(applied);
        // a history one sample short is refused by both
        let short_y = DesignInput {
            outputs: &y[..NA - 1],
            ..x
        };
        prop_assert_eq!(
            fixed.compute(&short_y).fallback,
            Some(FallbackReason::NotStarted)
        );
        if NB > 1 {
            let short_v = DesignInput {
                inputs: &v[..NB - 2],
                ..x
            };
            prop_assert_eq!(
                fixed.compute(&short_v).fallback,
                Some(FallbackReason::NotStarted)
            );
        }
    }
    // other orders: refused by `start`, and a model of other orders by `compute`
    for (na, nb, nk) in [(NA + 1, NB, 1), (NA, NB + 1, 1), (NA, NB, 2)] {
        let other = ArxOrders::new(na, nb, nk).unwrap().with_constant(constant);
        let mut f = FixedOrderGmv::<f64, NA, NB>::new(Gmv::minimum_variance());
        prop_assert!(matches!(
            f.start(&setup(other)),
            Err(selftune_control::ControlConfigError::Unsupported(_))
        ));
    }
    let flipped = ArxOrders::new(NA, NB, 1).unwrap().with_constant(!constant);
    let theta = vec![0.5; flipped.n_parameters()];
    let x = DesignInput {
        model: ArxParameters::new(flipped, &theta).unwrap(),
        outputs: &[0.0; NA],
        inputs: &[0.0; NB],
        reference: 1.0,
        measured: &[],
    };
    prop_assert_eq!(fixed.compute(&x).fallback, Some(FallbackReason::NotStarted));
    Ok(())
}

/// Values for `fixed_order_matches_gmv`: ordinary values in ±3, and in about
/// one case in four a single entry replaced by a special value (NaN, ±∞, zero
/// or tiny) so that the gain, `B̂(1)` and finiteness guards are exercised too.
/// One special value at most: every other step of the case is finite, so the
/// law's arithmetic (not only its fallbacks) is compared on every order.
fn law_values() -> impl Strategy<Value = Vec<f64>> {
    const LEN: usize = 12 * 30;
    let special = prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(1e-300),
    ];
    (
        prop::collection::vec(-3.0..3.0f64, LEN),
        prop_oneof![
            3 => Just(None),
            1 => (0..LEN, special).prop_map(Some),
        ],
    )
        .prop_map(|(mut vals, special)| {
            if let Some((at, value)) = special {
                vals[at] = value;
            }
            vals
        })
}

fn strategies() -> impl Strategy<Value = UStar<f64>> {
    prop_oneof![
        (-3.0..3.0f64).prop_map(UStar::Fixed),
        Just(UStar::Model),
        (0.01..1.0f64).prop_map(|smoothing| UStar::LowPass { smoothing }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: CASES, ..ProptestConfig::default() })]

    /// `FixedOrderGmv` gives `Gmv`'s actions bit for bit — input, `u*` and
    /// fallback, also for NaN, infinite and tiny parameters — for orders on
    /// both sides of `Gmv`'s unrolled limit, with and without a constant,
    /// for every `u*` strategy; and it refuses other orders and short histories.
    #[test]
    fn fixed_order_law_equals_the_run_time_law(constant in any::<bool>(), strategy in strategies(),
                                              rho in prop_oneof![Just(0.0), 0.0..2.0f64],
                                              vals in law_values()) {
        fixed_order_matches_gmv::<1, 1>(constant, strategy, rho, &vals)?;
        fixed_order_matches_gmv::<1, 2>(constant, strategy, rho, &vals)?;
        fixed_order_matches_gmv::<2, 1>(constant, strategy, rho, &vals)?;
        fixed_order_matches_gmv::<2, 3>(constant, strategy, rho, &vals)?;
        fixed_order_matches_gmv::<4, 5>(constant, strategy, rho, &vals)?;
        fixed_order_matches_gmv::<5, 5>(constant, strategy, rho, &vals)?;
        fixed_order_matches_gmv::<8, 9>(constant, strategy, rho, &vals)?;
        fixed_order_matches_gmv::<9, 3>(constant, strategy, rho, &vals)?;
        fixed_order_matches_gmv::<3, 12>(constant, strategy, rho, &vals)?;
    }
}
