//! Generalized predictive control ([`Gpc`]) against independent references:
//! the incremental GMV law (14) of this crate, the textbook GPC gain built
//! here from the Diophantine recursion, a closed loop with a load step, and
//! properties over random models.

use faer::linalg::solvers::DenseSolveCore;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use selftune_control::{Design, DesignInput, DesignSetup, Gmv, Gpc};
use selftune_core::{ArxOrders, ArxParameters, OperatingPoint};

fn incremental(orders: ArxOrders) -> DesignSetup<f64> {
    DesignSetup {
        orders,
        incremental: true,
        operating_point: OperatingPoint::absolute(),
        initial_input: 0.0,
    }
}

/// `Ā = (1 − q⁻¹) Â` from `â₁ … â_na` (the regulator's conversion).
fn delta_a(a: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(a.len() + 1);
    let mut prev = 1.0;
    for &ai in a {
        out.push(ai - prev);
        prev = ai;
    }
    out.push(-prev);
    out
}

/// A stable `Â` of degree `na` from roots in (−0.9, 0.9), as coefficients.
fn stable_a(rng: &mut ChaCha8Rng, na: usize) -> Vec<f64> {
    let mut poly = vec![1.0];
    for _ in 0..na {
        let r: f64 = rng.random_range(-0.9..0.9);
        let mut next = vec![0.0; poly.len() + 1];
        for (i, &c) in poly.iter().enumerate() {
            next[i] += c;
            next[i + 1] -= r * c;
        }
        poly = next;
    }
    poly[1..].to_vec()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// `N₁ = N₂ = d`, `N_u = 1`, no reference trajectory, `T = 1`: GPC's move
/// equals the incremental GMV law (14) (`u* = 0`, `ρ` on `Δu`) with
/// `move_penalty = ρ·b̂₀` recomputed every sample, to 1e-12 relative; with a
/// zero move penalty it equals incremental minimum variance.
#[test]
fn gpc_with_unit_horizons_is_incremental_gmv() {
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let mut worst: f64 = 0.0;
    let mut cases = 0;
    for d in 1..=3 {
        for (na, nb) in [(1, 1), (2, 2), (4, 5)] {
            let est = ArxOrders::new(na, nb, d).unwrap();
            let orders = ArxOrders::new(na + 1, nb, d).unwrap();
            let rho = rng.random_range(0.05..2.0);
            let mut gmv = Gmv::builder().control_penalty(rho).build().unwrap();
            let mut mv = Gmv::minimum_variance();
            let mut gpc = Gpc::builder().horizons(d, d).build().unwrap();
            let mut gpc0 = Gpc::builder().horizons(d, d).build().unwrap();
            for law in [&mut gmv, &mut mv] {
                law.start(&incremental(orders)).unwrap();
            }
            for law in [&mut gpc, &mut gpc0] {
                law.start(&incremental(orders)).unwrap();
            }
            // a new model every sample, as an estimator would give
            for _ in 0..50 {
                let mut theta = delta_a(&stable_a(&mut rng, na));
                let b: Vec<f64> = (0..nb).map(|_| rng.random_range(-1.0..1.0)).collect();
                theta.extend(&b);
                theta[na + 1] = rng.random_range(0.2..2.0); // b̂₀ > 0
                let b0 = theta[na + 1];
                let y: Vec<f64> = (0..na + 2).map(|_| rng.random_range(-5.0..5.0)).collect();
                let v: Vec<f64> = (0..d + nb - 1)
                    .map(|_| rng.random_range(-1.0..1.0))
                    .collect();
                let _ = est;
                let x = DesignInput {
                    model: ArxParameters::new(orders, &theta).unwrap(),
                    outputs: &y,
                    inputs: &v,
                    reference: rng.random_range(-3.0..3.0),
                };
                gpc.set_move_penalty(rho * b0);
                let (g, r) = (
                    gpc.compute(&x).input.unwrap(),
                    gmv.compute(&x).input.unwrap(),
                );
                let (g0, r0) = (
                    gpc0.compute(&x).input.unwrap(),
                    mv.compute(&x).input.unwrap(),
                );
                worst = worst.max(rel(g, r)).max(rel(g0, r0));
                assert!(rel(g, r) < 1e-12, "d = {d}: GPC {g} vs GMV {r}");
                assert!(rel(g0, r0) < 1e-12, "d = {d}: GPC {g0} vs MV {r0}");
                cases += 1;
            }
        }
    }
    println!("GPC vs incremental GMV/MV over {cases} models: worst relative difference {worst:e}");
}

/// The textbook GPC (Clarke et al. 1987; Camacho & Bordons §4.2) written
/// here from the Diophantine recursion `E_j Ā + q^{−j} F_j = 1`,
/// `G_j = E_j B′` with `B′ = q^{−(d−1)} B̂`: the predictions
/// `ŷ_{t+j} = F_j y_t + G_j Δu_{t+j−1}`, the gain row `k` (first row of
/// `(GᵀG + λI)⁻¹Gᵀ`, solved with faer), and the controller polynomials
/// `R Δu_t = k·1 w − S y_t`, `S = Σ k_j F_j`, `R = 1 + q⁻¹ Σ k_j G_j^past`.
/// Returns `(S, R coefficients after the leading 1, Σ k_j)`.
#[allow(clippy::needless_range_loop)]
fn textbook_gpc(
    abar: &[f64],
    b: &[f64],
    d: usize,
    (n1, n2, nu): (usize, usize, usize),
    lambda: f64,
) -> (Vec<f64>, Vec<f64>, f64) {
    let na = abar.len();
    let at: Vec<f64> = std::iter::once(1.0).chain(abar.iter().copied()).collect();
    let bp: Vec<f64> = std::iter::repeat_n(0.0, d - 1)
        .chain(b.iter().copied())
        .collect();
    // E_1 = 1, F_1 = q(1 − Ā)
    let mut e = vec![1.0];
    let mut f: Vec<f64> = (1..=na).map(|i| -at[i]).collect();
    let mut fs = Vec::new();
    let mut gs = Vec::new();
    for _ in 1..=n2 {
        // G_j = E_j B′
        let mut g = vec![0.0; e.len() + bp.len() - 1];
        for (i, &ei) in e.iter().enumerate() {
            for (k, &bk) in bp.iter().enumerate() {
                g[i + k] += ei * bk;
            }
        }
        fs.push(f.clone());
        gs.push(g);
        // E_{j+1} = E_j + f_{j,0} q^{−j}; F_{j+1} = q(F_j − f_{j,0} Ā)
        let f0 = f[0];
        e.push(f0);
        let mut next = vec![0.0; na];
        for i in 0..na {
            let fi1 = if i + 1 < f.len() { f[i + 1] } else { 0.0 };
            next[i] = fi1 - f0 * at[i + 1];
        }
        f = next;
    }
    // G matrix: row j (N1..N2), column i: coefficient of Δu_{t+i} in G_j
    let rows = n2 - n1 + 1;
    let gm = faer::Mat::<f64>::from_fn(rows, nu, |r, i| {
        let j = n1 + r;
        let c = j as isize - 1 - i as isize;
        if c >= 0 && (c as usize) < gs[j - 1].len() {
            gs[j - 1][c as usize]
        } else {
            0.0
        }
    });
    let h = gm.transpose() * &gm + faer::Mat::<f64>::identity(nu, nu) * faer::Scale(lambda);
    let inv = h.partial_piv_lu().inverse();
    let kmat = &inv * gm.transpose();
    let k: Vec<f64> = (0..rows).map(|r| kmat[(0, r)]).collect();
    let mut s = vec![0.0; na];
    let mut rpoly = vec![0.0; bp.len() + n2];
    for (r, &kj) in k.iter().enumerate() {
        let j = n1 + r;
        for (i, &fi) in fs[j - 1].iter().enumerate() {
            s[i] += kj * fi;
        }
        // past part: Σ_{m≥0} g_{j, j+m} Δu_{t−1−m}
        for (c, &gc) in gs[j - 1].iter().enumerate().skip(j) {
            rpoly[c - j] += kj * gc;
        }
    }
    (s, rpoly, k.iter().sum())
}

/// For known models, the unconstrained law's controller polynomials (read off
/// the implementation by probing it with unit histories: it is linear in
/// them) equal the textbook ones, so the closed-loop characteristic
/// polynomial `Ā R + q^{−d} B̂ S` — the closed-loop poles — agrees
/// coefficient by coefficient.
#[test]
fn closed_loop_poles_equal_the_textbook_gpc() {
    let mut rng = ChaCha8Rng::seed_from_u64(1987);
    let mut worst: f64 = 0.0;
    for (na, nb, d, hz, lambda) in [
        (1, 1, 1, (1, 5, 1), 0.1),
        (2, 2, 1, (1, 10, 3), 0.5),
        (2, 3, 2, (2, 8, 2), 0.0),
        (4, 5, 1, (1, 10, 3), 0.2),
        (3, 2, 3, (3, 12, 4), 1.0),
    ] {
        let abar = delta_a(&stable_a(&mut rng, na));
        let b: Vec<f64> = (0..nb).map(|_| rng.random_range(0.1..1.0)).collect();
        let orders = ArxOrders::new(na + 1, nb, d).unwrap();
        let theta: Vec<f64> = abar.iter().chain(&b).copied().collect();
        let mut gpc = Gpc::builder()
            .horizons(hz.0, hz.1)
            .control_horizon(hz.2)
            .move_penalty(lambda)
            .build()
            .unwrap();
        gpc.start(&incremental(orders)).unwrap();
        let (ny, nv) = (na + 2, d + nb - 1);
        let mut probe = |y: &[f64], v: &[f64], w: f64| {
            let x = DesignInput {
                model: ArxParameters::new(orders, &theta).unwrap(),
                outputs: y,
                inputs: v,
                reference: w,
            };
            gpc.compute(&x).input.unwrap()
        };
        let unit = |n: usize, i: usize| (0..n).map(|k| f64::from(k == i)).collect::<Vec<_>>();
        let (zy, zv) = (vec![0.0; ny], vec![0.0; nv]);
        let s_impl: Vec<f64> = (0..na + 1)
            .map(|i| -probe(&unit(ny, i), &zv, 0.0))
            .collect();
        let r_impl: Vec<f64> = (0..nv).map(|i| -probe(&zy, &unit(nv, i), 0.0)).collect();
        let t_impl = probe(&zy, &zv, 1.0);
        let (s, r, t) = textbook_gpc(&abar, &b, d, hz, lambda);
        for (i, (&got, &want)) in s_impl.iter().zip(&s).enumerate() {
            assert!(
                (got - want).abs() < 1e-10 * (1.0 + want.abs()),
                "S[{i}]: {got} vs {want}"
            );
        }
        for (i, &got) in r_impl.iter().enumerate() {
            let want = r.get(i).copied().unwrap_or(0.0);
            assert!(
                (got - want).abs() < 1e-10 * (1.0 + want.abs()),
                "R[{}]: {got} vs {want}",
                i + 1
            );
        }
        assert!(
            (t_impl - t).abs() < 1e-10 * (1.0 + t.abs()),
            "T: {t_impl} vs {t}"
        );
        // the characteristic polynomials Ā R + q^{−d} B̂ S
        let charpoly = |s: &[f64], r: &[f64]| {
            let at: Vec<f64> = std::iter::once(1.0).chain(abar.iter().copied()).collect();
            let rr: Vec<f64> = std::iter::once(1.0).chain(r.iter().copied()).collect();
            let mut p = vec![0.0; at.len() + rr.len() + d + b.len() + s.len()];
            for (i, &ai) in at.iter().enumerate() {
                for (j, &rj) in rr.iter().enumerate() {
                    p[i + j] += ai * rj;
                }
            }
            for (i, &bi) in b.iter().enumerate() {
                for (j, &sj) in s.iter().enumerate() {
                    p[d + i + j] += bi * sj;
                }
            }
            p
        };
        let (p_impl, p_book) = (
            charpoly(&s_impl, &r_impl),
            charpoly(&s, &r[..nv.min(r.len())]),
        );
        for (i, (&x, &y)) in p_impl.iter().zip(&p_book).enumerate() {
            worst = worst.max((x - y).abs());
            assert!(
                (x - y).abs() < 1e-10 * (1.0 + y.abs()),
                "char poly [{i}]: {x} vs {y}"
            );
        }
    }
    println!("closed-loop characteristic polynomial vs textbook GPC: worst difference {worst:e}");
}

/// A load step on an incremental model leaves no steady offset: GPC on the
/// true model of `A y = q⁻¹ B u + load` (integral action is in the model).
#[test]
fn a_load_step_leaves_no_steady_offset() {
    let a = [-1.2, 0.35]; // poles 0.5, 0.7
    let b = [0.5, 0.25];
    let theta: Vec<f64> = delta_a(&a).into_iter().chain(b).collect();
    let orders = ArxOrders::new(3, 2, 1).unwrap();
    for (lambda, tau) in [(0.1, None), (1.0, Some(3.0))] {
        let mut builder = Gpc::builder()
            .horizons(1, 10)
            .control_horizon(3)
            .move_penalty(lambda);
        if let Some(tau) = tau {
            builder = builder.reference_time_constant(tau);
        }
        let mut gpc = builder.build().unwrap();
        gpc.start(&incremental(orders)).unwrap();
        let w = 2.0;
        let (mut y, mut u, mut dv) = (vec![0.0; 4], vec![0.0; 3], vec![0.0; 2]);
        for t in 0..400 {
            let load = if t >= 150 { 0.7 } else { 0.0 };
            // y_t from the plant, u and load (absolute variables)
            let yt = -a[0] * y[0] - a[1] * y[1] + b[0] * u[0] + b[1] * u[1] + load;
            y.rotate_right(1);
            y[0] = yt;
            let x = DesignInput {
                model: ArxParameters::new(orders, &theta).unwrap(),
                outputs: &y,
                inputs: &dv,
                reference: w,
            };
            let du = gpc.compute(&x).input.unwrap();
            gpc.applied(du);
            dv.rotate_right(1);
            dv[0] = du;
            let ut = u[0] + du;
            u.rotate_right(1);
            u[0] = ut;
            if (120..150).contains(&t) || t >= 370 {
                assert!((yt - w).abs() < 1e-9, "λ = {lambda}: t = {t}: y = {yt}");
            }
        }
        // the input moved to cancel the load: B(1)·Δu_ss = −load
        assert!((u[0] - (w * (1.0 + a[0] + a[1]) - 0.7) / (b[0] + b[1])).abs() < 1e-9);
    }
}

/// A random case: orders, θ, outputs, past moves, `(N₁, N₂, N_u)`, `λ`.
type Case = (
    ArxOrders,
    Vec<f64>,
    Vec<f64>,
    Vec<f64>,
    (usize, usize, usize),
    f64,
);

/// Random stable models of random orders, random histories and settings.
fn random_case() -> impl Strategy<Value = Case> {
    (
        1usize..=4,
        1usize..=4,
        1usize..=3,
        0u64..u64::MAX,
        0.0..2.0f64,
    )
        .prop_map(|(na, nb, d, seed, lambda)| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let o = ArxOrders::new(na + 1, nb, d).unwrap();
            let mut theta = delta_a(&stable_a(&mut rng, na));
            theta.extend((0..nb).map(|_| rng.random_range(-1.0..1.0)));
            theta[na + 1] = rng.random_range(0.1..1.5);
            let y = (0..na + 2).map(|_| rng.random_range(-3.0..3.0)).collect();
            let v = (0..d + nb - 1)
                .map(|_| rng.random_range(-0.5..0.5))
                .collect();
            let n1 = rng.random_range(1..=d);
            let n2 = rng.random_range(d + 2..d + 12);
            let nu = rng.random_range(1..=4usize.min(n2 + 1 - d));
            (o, theta, y, v, (n1, n2, nu), lambda.max(1e-3))
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// The unconstrained law is affine in the reference:
    /// `Δu(αw₁ + (1 − α)w₂) = αΔu(w₁) + (1 − α)Δu(w₂)`, with and without a
    /// reference trajectory.
    #[test]
    fn the_law_is_affine_in_the_reference(
        (o, theta, y, v, hz, lambda) in random_case(),
        w1 in -10.0..10.0f64, w2 in -10.0..10.0f64, alpha in 0.0..1.0f64, traj in any::<bool>(),
    ) {
        let mut b = Gpc::builder().horizons(hz.0, hz.1).control_horizon(hz.2).move_penalty(lambda);
        if traj {
            b = b.reference_time_constant(4.0);
        }
        let mut gpc = b.build().unwrap();
        gpc.start(&incremental(o)).unwrap();
        let mut at = |w: f64| {
            let x = DesignInput { model: ArxParameters::new(o, &theta).unwrap(), outputs: &y, inputs: &v, reference: w };
            gpc.compute(&x).input.unwrap()
        };
        let (u1, u2, um) = (at(w1), at(w2), at(alpha * w1 + (1.0 - alpha) * w2));
        let want = alpha * u1 + (1.0 - alpha) * u2;
        prop_assert!((um - want).abs() <= 1e-9 * (1.0 + u1.abs() + u2.abs()), "{} vs {}", um, want);
    }

    /// With amplitude and rate limits every planned move is finite and within
    /// the limits (the QP keeps the feasible set) for random stable models,
    /// and when the unconstrained moves already satisfy them the constrained
    /// law returns them unchanged (bit for bit).
    #[test]
    fn the_move_is_finite_and_within_limits(
        (o, theta, y, v, hz, lambda) in random_case(),
        w in -20.0..20.0f64, level in -1.0..1.0f64, rate in 0.05..1.0f64, width in 0.5..3.0f64,
    ) {
        let (lo, hi) = (-width, width);
        let level = level * width; // a plant input inside the limits
        let mut gpc = Gpc::builder().horizons(hz.0, hz.1).control_horizon(hz.2).move_penalty(lambda)
            .input_limits(lo, hi).rate_limit(rate).initial_input_level(level).build().unwrap();
        let mut free = Gpc::builder().horizons(hz.0, hz.1).control_horizon(hz.2).move_penalty(lambda)
            .build().unwrap();
        gpc.start(&incremental(o)).unwrap();
        free.start(&incremental(o)).unwrap();
        let x = DesignInput { model: ArxParameters::new(o, &theta).unwrap(), outputs: &y, inputs: &v, reference: w };
        let du = gpc.compute(&x).input.unwrap();
        let du_free = free.compute(&x).input.unwrap();
        prop_assert!(du.is_finite());
        let tol = 1e-9;
        let mut u = level;
        let mut inside = true;
        for (i, &m) in gpc.moves().iter().enumerate() {
            prop_assert!(m.abs() <= rate + tol, "move {} = {} beyond the rate {}", i, m, rate);
            u += m;
            prop_assert!(u >= lo - tol && u <= hi + tol, "level {} = {} outside [{}, {}]", i, u, lo, hi);
        }
        let mut uf = level;
        for &m in free.moves() {
            uf += m;
            inside &= m.abs() <= rate && uf >= lo && uf <= hi;
        }
        if inside {
            prop_assert_eq!(du.to_bits(), du_free.to_bits());
        }
    }
}
