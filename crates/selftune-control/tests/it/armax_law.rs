//! GMV with the noise polynomial C (issue 14 §3, §5 identities): the CARMA
//! predictor identity, the law in innovations form, the law with C = 1
//! against law (14) bit for bit, the closed-loop polynomial `C (B + ρA)`.

use proptest::prelude::*;
use selftune_control::poly::{carma_predictor_polynomials, mul, predictor_g_len};

const CASES: u32 = 256;

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: CASES,
        rng_seed: proptest::test_runner::RngSeed::Fixed(14),
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    /// `A F + q^{−d} G = C` exactly (integer coefficients: every product and
    /// sum is an exact integer in f64), with `f0 = 1`, `deg F = d − 1`,
    /// `deg G = max(na − 1, nc − d)`.
    #[test]
    fn carma_identity_is_exact_for_integer_coefficients(
        a in prop::collection::vec(-3i32..=3, 1..=4),
        c in prop::collection::vec(-3i32..=3, 0..=4),
        d in 1usize..=4,
    ) {
        let a: Vec<f64> = a.into_iter().map(f64::from).collect();
        let c: Vec<f64> = c.into_iter().map(f64::from).collect();
        let (na, nc) = (a.len(), c.len());
        let mut f = vec![0.0; d];
        let mut g = vec![0.0; predictor_g_len(na, nc, d)];
        carma_predictor_polynomials(&a, &c, &mut f, &mut g);
        prop_assert_eq!(f[0], 1.0);
        let mut a_full = vec![1.0];
        a_full.extend(&a);
        let mut lhs = vec![0.0; na + d];
        mul(&a_full, &f, &mut lhs);
        let len = lhs.len().max(d + g.len()).max(nc + 1);
        lhs.resize(len, 0.0);
        for (m, gm) in g.iter().enumerate() {
            lhs[d + m] += gm;
        }
        let mut rhs = vec![0.0; len];
        rhs[0] = 1.0;
        rhs[1..=nc].copy_from_slice(&c);
        prop_assert_eq!(lhs, rhs);
    }
}

use selftune_control::{Design, DesignInput, DesignSetup, Gmv, UStar};
use selftune_core::{ArxOrders, ArxParameters};

/// A stable monic polynomial's `p1 … pn` from roots of modulus < `r`
/// (real roots and conjugate pairs, as factors of degree 1 and 2).
fn stable_poly(max_deg: usize, r: f64) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(
        (-r..r, 0.0..std::f64::consts::PI, any::<bool>()),
        0..=max_deg,
    )
    .prop_map(|factors| {
        let mut p = vec![1.0];
        for (m, ang, pair) in factors {
            let f: Vec<f64> = if pair {
                vec![1.0, -2.0 * m * ang.cos(), m * m]
            } else {
                vec![1.0, -m]
            };
            let mut out = vec![0.0; p.len() + f.len() - 1];
            mul(&p, &f, &mut out);
            p = out;
        }
        p[1..].to_vec()
    })
}

fn law(rho: f64) -> Gmv<f64> {
    Gmv::builder()
        .control_penalty(rho)
        .u_star(UStar::Fixed(0.0))
        .build()
        .unwrap()
}

/// The law in a closed loop on the known model
/// `A y = q^{−d} B u + C e + q^{−d} B v` (noise `e`, input disturbance `v`,
/// reference `w`), for `n` samples: `(y, u, e)`.
#[allow(clippy::too_many_arguments)]
fn closed_loop(
    a: &[f64],
    b: &[f64],
    c: &[f64],
    d: usize,
    mut law: Gmv<f64>,
    e: &[f64],
    v: &[f64],
    w: &[f64],
) -> (Vec<f64>, Vec<f64>) {
    let o = ArxOrders::armax(a.len(), b.len(), c.len(), d).unwrap();
    law.start(&DesignSetup::absolute(o)).unwrap();
    let theta: Vec<f64> = a.iter().chain(b).chain(c).copied().collect();
    let n = e.len();
    let (mut y, mut u) = (vec![0.0; n], vec![0.0; n]);
    let at = |x: &[f64], t: isize| if t < 0 { 0.0 } else { x[t as usize] };
    let hist = a.len().max(c.len()) + 1;
    let ihist = (d + b.len()).max(c.len()) + 1;
    for t in 0..n {
        let ti = t as isize;
        let mut yt = e[t];
        for (i, ai) in a.iter().enumerate() {
            yt -= ai * at(&y, ti - 1 - i as isize);
        }
        for (j, bj) in b.iter().enumerate() {
            let k = ti - (d + j) as isize;
            yt += bj * (at(&u, k) + at(v, k));
        }
        for (i, ci) in c.iter().enumerate() {
            yt += ci * at(e, ti - 1 - i as isize);
        }
        y[t] = yt;
        let outputs: Vec<f64> = (0..hist).map(|i| at(&y, ti - i as isize)).collect();
        let inputs: Vec<f64> = (1..=ihist).map(|j| at(&u, ti - j as isize)).collect();
        let x = DesignInput {
            model: ArxParameters::new(o, &theta).unwrap(),
            outputs: &outputs,
            inputs: &inputs,
            reference: w[t],
            measured: &[],
        };
        u[t] = law.compute(&x).input.expect("the law acts");
    }
    (y, u)
}

/// Seeded standard normals by Box–Muller (the crate has no `rand_distr`).
fn normals(n: usize, seed: u64) -> Vec<f64> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random());
            (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
        })
        .collect()
}

/// A model: stable A (na ≥ 1), minimum-phase B = b0 (1 + …), stable C, the
/// delay d, and ρ.
fn armax_model() -> impl Strategy<Value = (Vec<f64>, Vec<f64>, Vec<f64>, usize, f64)> {
    (
        stable_poly(3, 0.95).prop_filter("na ≥ 1", |a| !a.is_empty()),
        stable_poly(2, 0.9),
        0.3..2.0f64,
        stable_poly(3, 0.9).prop_filter("nc ≥ 1", |c| !c.is_empty()),
        1usize..=3,
        prop_oneof![Just(0.0), 0.05..2.0f64],
    )
        .prop_map(|(a, bz, b0, c, d, rho)| {
            let mut b = vec![b0];
            b.extend(bz.iter().map(|z| z * b0));
            (a, b, c, d, rho)
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..config() })]

    /// With the prediction in innovations form — `ŷ_{t+d|t}` from
    /// `A ŷ_{t+d|t} = B u_t + G e_t`, the past residuals `e` of the known
    /// model — the law sets the predicted generalized output
    /// `ŷ_{t+d|t} − w_t + ρ (u_t − u*_t)` to zero at every sample (the
    /// polynomial form alone says only `C φ̂ = 0`; zero initial conditions
    /// make `φ̂ ≡ 0`).
    #[test]
    fn the_law_zeroes_the_innovations_form_prediction((a, b, c, d, rho) in armax_model(), seed in 0u64..1000) {
        let n = 60;
        let e = normals(n, seed);
        let w: Vec<f64> = (0..n).map(|t| if t < 10 { 0.0 } else { 1.0 + (t as f64 * 0.3).sin() }).collect();
        let (_y, u) = closed_loop(&a, &b, &c, d, law(rho), &e, &vec![0.0; n], &w);
        let mut f = vec![0.0; d];
        let mut g = vec![0.0; predictor_g_len(a.len(), c.len(), d)];
        carma_predictor_polynomials(&a, &c, &mut f, &mut g);
        let at = |x: &[f64], t: isize| if t < 0 { 0.0 } else { x[t as usize] };
        let mut p = vec![0.0; n];
        for t in 0..n {
            let ti = t as isize;
            let mut s = 0.0;
            for (i, ai) in a.iter().enumerate() { s -= ai * at(&p, ti - 1 - i as isize); }
            for (j, bj) in b.iter().enumerate() { s += bj * at(&u, ti - j as isize); }
            for (k, gk) in g.iter().enumerate() { s += gk * at(&e, ti - k as isize); }
            p[t] = s;
            let phi_hat = p[t] - w[t] + rho * u[t];
            let scale = 1.0 + p[t].abs() + w[t].abs() + rho * u[t].abs();
            prop_assert!(phi_hat.abs() <= 1e-9 * scale, "t = {}: φ̂ = {:e}", t, phi_hat);
        }
    }

    /// The closed-loop polynomial is `C (B + ρA)`: it annihilates the
    /// response of the loop (simulated from its difference equations) to an
    /// input-disturbance impulse, beyond the numerator's degree
    /// (`y = q^{−d} B (F B + ρ C) / (C (B + ρA)) · v`).
    #[test]
    fn the_closed_loop_polynomial_is_c_times_b_plus_rho_a((a, b, c, d, rho) in armax_model()) {
        let n = 40;
        let mut v = vec![0.0; n];
        v[0] = 1.0;
        let (y, _u) = closed_loop(&a, &b, &c, d, law(rho), &vec![0.0; n], &v, &vec![0.0; n]);
        // B + ρA, independently of the law's code
        let len = b.len().max(a.len() + 1);
        let mut bra = vec![0.0; len];
        for (j, bj) in b.iter().enumerate() { bra[j] += bj; }
        bra[0] += rho;
        for (i, ai) in a.iter().enumerate() { bra[i + 1] += rho * ai; }
        let mut c_full = vec![1.0];
        c_full.extend(&c);
        let mut den = vec![0.0; c_full.len() + bra.len() - 1];
        mul(&c_full, &bra, &mut den);
        // numerator q^{−d} B (F B + ρ C): degree d + nb − 1 + max(d + nb − 2, nc)
        let num_deg = d + b.len() - 1 + (d + b.len() - 2).max(c.len());
        let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1.0);
        for t in num_deg + 1..n {
            // (y is zero before the impulse)
            let r: f64 = den.iter().enumerate().filter(|(k, _)| *k <= t).map(|(k, dk)| dk * y[t - k]).sum();
            prop_assert!(r.abs() <= 1e-9 * scale * den.iter().map(|v| v.abs()).sum::<f64>(), "t = {}: residual {:e}", t, r);
        }
    }

    /// With `Ĉ = 0` (C = 1 but `nc > 0`) the law is law (14) — the `nc = 0`
    /// law — bit for bit, for every horizon, penalty and step.
    #[test]
    fn with_c_one_the_law_is_law_14_bit_for_bit(
        (a, b, _c, d, rho) in armax_model(),
        nc in 1usize..=3,
        constant in any::<bool>(),
        seed in 0u64..1000,
    ) {
        let arx = ArxOrders::new(a.len(), b.len(), d).unwrap().with_constant(constant);
        let armax = ArxOrders::armax(a.len(), b.len(), nc, d).unwrap().with_constant(constant);
        let mut l0 = Gmv::builder().control_penalty(rho).u_star(UStar::Model).build().unwrap();
        let mut l1 = l0.clone();
        l0.start(&DesignSetup::absolute(arx)).unwrap();
        l1.start(&DesignSetup::absolute(armax)).unwrap();
        let mut th0: Vec<f64> = a.iter().chain(&b).copied().collect();
        let mut th1 = th0.clone();
        th1.extend(vec![0.0; nc]);
        if constant { th0.push(0.3); th1.push(0.3); }
        let r = normals(200, seed);
        for k in 0..20 {
            let y = &r[k * 9..k * 9 + 5];
            let v = &r[k * 9 + 5..k * 9 + 5 + 4 + d];
            let x0 = DesignInput { model: ArxParameters::new(arx, &th0).unwrap(), outputs: y, inputs: v, reference: r[190 - k], measured: &[] };
            let x1 = DesignInput { model: ArxParameters::new(armax, &th1).unwrap(), ..x0 };
            let (u0, u1) = (l0.compute(&x0), l1.compute(&x1));
            prop_assert_eq!(u0.input.map(f64::to_bits), u1.input.map(f64::to_bits));
            prop_assert_eq!(u0.u_star.map(f64::to_bits), u1.u_star.map(f64::to_bits));
            if let Some(u) = u0.input { l0.applied(u); l1.applied(u); }
        }
    }
}

#[test]
fn fixed_order_gmv_refuses_an_armax_model() {
    use selftune_control::{ControlConfigError, FixedOrderGmv};
    let mut law = FixedOrderGmv::<f64, 2, 2>::new(Gmv::minimum_variance());
    let o = ArxOrders::armax(2, 2, 1, 1).unwrap();
    assert!(matches!(
        law.start(&DesignSetup::absolute(o)),
        Err(ControlConfigError::Unsupported(_))
    ));
    assert!(law.start(&DesignSetup::absolute(o.arx_part())).is_ok());
}

#[test]
fn the_direct_self_tuner_holds_on_nan_small_gain_and_limits() {
    use selftune_control::{Actuator, DirectMv, KnownModel, LeadingCoefficient};
    use selftune_core::{Controller, Health};
    // θ = [s0, r0] with r0 estimated ≈ 0: the law holds the last input
    let mut c = DirectMv::builder(KnownModel::new(&[0.5, 1e-12]).unwrap())
        .orders(1, 1, 1)
        .leading(LeadingCoefficient::Estimated)
        .initial_input(0.25)
        .build()
        .unwrap();
    assert_eq!(c.control(1.0, 0.0).unwrap(), 0.25);
    assert!(c.health().contains(Health::FALLBACK));
    assert!(c.control(f64::NAN, 0.0).is_err());
    // r0 = β0 = 0.5 fixed, S = 0.5: u = (w − 0.5 y)/0.5, clamped to [−1, 1]
    let mut c = DirectMv::builder(KnownModel::new(&[0.5]).unwrap())
        .orders(1, 1, 1)
        .leading(LeadingCoefficient::Fixed(0.5))
        .actuator(Actuator::new(-1.0, 1.0).unwrap())
        .build()
        .unwrap();
    assert_eq!(c.control(0.25, 0.0).unwrap(), 0.5);
    c.applied(0.5);
    assert_eq!(c.control(10.0, 0.0).unwrap(), 1.0);
    assert!(c.health().contains(Health::SATURATED));
    c.applied(1.0);
    assert_eq!(c.control(0.0, f64::NAN).unwrap(), 1.0);
    assert!(c.health().contains(Health::MEASUREMENT_REJECTED));
    assert_eq!(c.samples(), 3);
}
