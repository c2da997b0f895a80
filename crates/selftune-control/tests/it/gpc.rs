//! Generalized predictive control ([`Gpc`]) against independent references:
//! the incremental GMV law (14) of this crate, the textbook GPC gain built
//! here from the Diophantine recursion, a closed loop with a load step, and
//! properties over random models.

use faer::linalg::solvers::{DenseSolveCore, Solve};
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
                    measured: &[],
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

/// The textbook GPC's predictor polynomials (Clarke et al. 1987; Camacho &
/// Bordons §4.2) from the Diophantine recursion `E_j Ā + q^{−j} F_j = 1`,
/// `G_j = E_j B′` with `B′ = q^{−(d−1)} B̂`, for `j = 1 … N₂`: `(F_j, G_j)`.
#[allow(clippy::needless_range_loop)]
fn textbook_predictors(
    abar: &[f64],
    b: &[f64],
    d: usize,
    n2: usize,
) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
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
    (fs, gs)
}

/// The dynamic matrix `G` of the textbook GPC: row `j − N₁` (`j = N₁ … N₂`),
/// column `i`: the coefficient of `Δu_{t+i}` in `G_j`.
fn textbook_g_matrix(gs: &[Vec<f64>], (n1, n2, nu): (usize, usize, usize)) -> faer::Mat<f64> {
    faer::Mat::<f64>::from_fn(n2 - n1 + 1, nu, |r, i| {
        let j = n1 + r;
        let c = j as isize - 1 - i as isize;
        if c >= 0 && (c as usize) < gs[j - 1].len() {
            gs[j - 1][c as usize]
        } else {
            0.0
        }
    })
}

/// The textbook GPC (Clarke et al. 1987; Camacho & Bordons §4.2) written
/// here from [`textbook_predictors`]: the predictions
/// `ŷ_{t+j} = F_j y_t + G_j Δu_{t+j−1}`, the gain row `k` (first row of
/// `(GᵀG + λI)⁻¹Gᵀ`, solved with faer), and the controller polynomials
/// `R Δu_t = k·1 w − S y_t`, `S = Σ k_j F_j`, `R = 1 + q⁻¹ Σ k_j G_j^past`.
/// Returns `(S, R coefficients after the leading 1, Σ k_j)`.
fn textbook_gpc(
    abar: &[f64],
    b: &[f64],
    d: usize,
    (n1, n2, nu): (usize, usize, usize),
    lambda: f64,
) -> (Vec<f64>, Vec<f64>, f64) {
    let na = abar.len();
    let bp_len = d - 1 + b.len();
    let (fs, gs) = textbook_predictors(abar, b, d, n2);
    let rows = n2 - n1 + 1;
    let gm = textbook_g_matrix(&gs, (n1, n2, nu));
    let h = gm.transpose() * &gm + faer::Mat::<f64>::identity(nu, nu) * faer::Scale(lambda);
    let inv = h.partial_piv_lu().inverse();
    let kmat = &inv * gm.transpose();
    let k: Vec<f64> = (0..rows).map(|r| kmat[(0, r)]).collect();
    let mut s = vec![0.0; na];
    let mut rpoly = vec![0.0; bp_len + n2];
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
                measured: &[],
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
                measured: &[],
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
            let x = DesignInput { model: ArxParameters::new(o, &theta).unwrap(), outputs: &y, inputs: &v, reference: w, measured: &[] };
            gpc.compute(&x).input.unwrap()
        };
        let (u1, u2, um) = (at(w1), at(w2), at(alpha * w1 + (1.0 - alpha) * w2));
        let want = alpha * u1 + (1.0 - alpha) * u2;
        prop_assert!((um - want).abs() <= 1e-9 * (1.0 + u1.abs() + u2.abs()), "{} vs {}", um, want);
    }

}

/// The constraint rows `A x ≤ b` of the constrained GPC over `N_u` moves `x`
/// from the input level `u₋₁`: `±x_i ≤ Δ` and `lo ≤ u₋₁ + Σ_{j≤i} x_j ≤ hi`.
fn gpc_constraints(nu: usize, level: f64, (lo, hi): (f64, f64), rate: f64) -> Vec<(Vec<f64>, f64)> {
    let mut rows = Vec::new();
    for i in 0..nu {
        let unit: Vec<f64> = (0..nu).map(|j| f64::from(j == i)).collect();
        let sum: Vec<f64> = (0..nu).map(|j| f64::from(j <= i)).collect();
        rows.push((unit.clone(), rate));
        rows.push((unit.iter().map(|v| -v).collect(), rate));
        rows.push((sum.clone(), hi - level));
        rows.push((sum.iter().map(|v| -v).collect(), level - lo));
    }
    rows
}

/// The QP `min ½(x − x*)ᵀH(x − x*)` s.t. `A x ≤ b` (the constrained GPC's
/// cost, whose unconstrained minimizer is `x*`) by brute force: every
/// working set of at most `n` rows, its equality-constrained minimizer from
/// the KKT system `[H Aᵀ; A 0][x; μ] = [H x*; b]` (faer LU), the feasible
/// candidate of least cost. Strict convexity makes the minimizer unique.
fn brute_force_qp(h: &faer::Mat<f64>, x_star: &[f64], rows: &[(Vec<f64>, f64)]) -> Vec<f64> {
    let n = x_star.len();
    let m = rows.len();
    let cost = |x: &[f64]| {
        let d: Vec<f64> = (0..n).map(|i| x[i] - x_star[i]).collect();
        (0..n)
            .map(|i| (0..n).map(|j| d[i] * h[(i, j)] * d[j]).sum::<f64>())
            .sum::<f64>()
    };
    let feasible = |x: &[f64]| {
        rows.iter()
            .all(|(a, b)| a.iter().zip(x).map(|(a, x)| a * x).sum::<f64>() <= b + 1e-9)
    };
    let mut best: Option<(f64, Vec<f64>)> = None;
    // subsets as bit masks of at most n rows
    for mask in 0u32..(1 << m) {
        let set: Vec<usize> = (0..m).filter(|i| mask & (1 << i) != 0).collect();
        if set.len() > n {
            continue;
        }
        let k = n + set.len();
        let kkt = faer::Mat::<f64>::from_fn(k, k, |i, j| match (i < n, j < n) {
            (true, true) => h[(i, j)],
            (true, false) => rows[set[j - n]].0[i],
            (false, true) => rows[set[i - n]].0[j],
            (false, false) => 0.0,
        });
        let rhs = faer::Mat::<f64>::from_fn(k, 1, |i, _| {
            if i < n {
                (0..n).map(|j| h[(i, j)] * x_star[j]).sum()
            } else {
                rows[set[i - n]].1
            }
        });
        let lu = kkt.full_piv_lu();
        let sol = lu.solve(&rhs);
        let x: Vec<f64> = (0..n).map(|i| sol[(i, 0)]).collect();
        // a singular working set (dependent rows) gives no finite solution
        // or one that does not solve the system
        let residual = (&kkt * &sol - &rhs).norm_max();
        if !x.iter().all(|v| v.is_finite()) || residual > 1e-9 * (1.0 + rhs.norm_max()) {
            continue;
        }
        if feasible(&x) {
            let c = cost(&x);
            if best.as_ref().is_none_or(|(b, _)| c < *b) {
                best = Some((c, x));
            }
        }
    }
    best.expect("x = 0 is feasible").1
}

/// With amplitude and rate limits every planned move is finite and within
/// the limits, and it is the solution of the same QP found by brute force
/// ([`brute_force_qp`], with `H = GᵀG + λI` from the textbook `G` and the
/// unconstrained law's moves as `x*`), for random stable models; when the
/// unconstrained moves already satisfy the limits the constrained law
/// returns them unchanged (bit for bit). Both branches are counted: each
/// must occur in at least a tenth of the 200 cases. (This test found the
/// active-set solver stopping at its iteration limit on a vertex, 35 % above
/// the optimal cost, when the KKT solve's rounding exceeded its stationarity
/// test: `gpc/qp.rs` now treats a full working set as stationary.)
#[test]
fn the_constrained_move_is_the_qp_solution_and_within_limits() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let mut rng = ChaCha8Rng::seed_from_u64(26);
    let (mut unchanged, mut constrained, mut worst) = (0, 0, 0.0f64);
    let cases = 200;
    for case in 0..cases {
        let (o, theta, y, v, hz, lambda) = random_case().new_tree(&mut runner).unwrap().current();
        // every other case with wide limits, where the unconstrained moves
        // often satisfy them
        let wide = if case % 2 == 0 { 20.0 } else { 1.0 };
        let w: f64 = rng.random_range(-20.0..20.0);
        let width: f64 = wide * rng.random_range(0.5..3.0);
        let rate: f64 = wide * rng.random_range(0.05..1.0);
        let (lo, hi) = (-width, width);
        let level = rng.random_range(-1.0..1.0) * width; // a plant input inside the limits
        let mut gpc = Gpc::builder()
            .horizons(hz.0, hz.1)
            .control_horizon(hz.2)
            .move_penalty(lambda)
            .input_limits(lo, hi)
            .rate_limit(rate)
            .initial_input_level(level)
            .build()
            .unwrap();
        let mut free = Gpc::builder()
            .horizons(hz.0, hz.1)
            .control_horizon(hz.2)
            .move_penalty(lambda)
            .build()
            .unwrap();
        gpc.start(&incremental(o)).unwrap();
        free.start(&incremental(o)).unwrap();
        let x = DesignInput {
            model: ArxParameters::new(o, &theta).unwrap(),
            outputs: &y,
            inputs: &v,
            reference: w,
            measured: &[],
        };
        let du = gpc.compute(&x).input.unwrap();
        let du_free = free.compute(&x).input.unwrap();
        assert!(du.is_finite());
        let tol = 1e-9;
        let mut u = level;
        for (i, &m) in gpc.moves().iter().enumerate() {
            assert!(
                m.abs() <= rate + tol,
                "case {case}: move {i} = {m} beyond the rate {rate}"
            );
            u += m;
            assert!(
                u >= lo - tol && u <= hi + tol,
                "case {case}: level {i} = {u} outside [{lo}, {hi}]"
            );
        }
        let mut uf = level;
        let mut inside = true;
        for &m in free.moves() {
            uf += m;
            inside &= m.abs() <= rate && uf >= lo && uf <= hi;
        }
        if inside {
            assert_eq!(du.to_bits(), du_free.to_bits(), "case {case}");
            unchanged += 1;
            continue;
        }
        constrained += 1;
        // the same QP by brute force over the active sets
        let (na, nb, d, nu) = (o.na(), o.nb(), o.nk(), hz.2);
        let (abar, b) = (&theta[..na], &theta[na..na + nb]);
        let (_, gs) = textbook_predictors(abar, b, d, hz.1);
        let gm = textbook_g_matrix(&gs, hz);
        let h = gm.transpose() * &gm + faer::Mat::<f64>::identity(nu, nu) * faer::Scale(lambda);
        let rows = gpc_constraints(nu, level, (lo, hi), rate);
        let bf = brute_force_qp(&h, free.moves(), &rows);
        for (i, (&got, &want)) in gpc.moves().iter().zip(&bf).enumerate() {
            let diff = (got - want).abs();
            worst = worst.max(diff);
            assert!(
                diff <= 1e-7 * (1.0 + want.abs()),
                "case {case}: move {i} = {got}, brute force {want} (all {:?} vs {bf:?}, free {:?}, \
                 level {level}, limits ±{width}, rate {rate}, λ {lambda})",
                gpc.moves(),
                free.moves()
            );
        }
        assert_eq!(du, gpc.moves()[0], "case {case}: the first move is applied");
    }
    println!("{unchanged} cases unconstrained (bit for bit), {constrained} constrained (worst {worst:e})");
    assert!(
        unchanged >= cases / 10 && constrained >= cases / 10,
        "{unchanged} unchanged, {constrained} constrained"
    );
}

/// `p·q` for polynomials in `q⁻¹` (coefficients from degree 0).
fn poly_mul(p: &[f64], q: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; p.len() + q.len() - 1];
    for (i, &pi) in p.iter().enumerate() {
        for (k, &qk) in q.iter().enumerate() {
            out[i + k] += pi * qk;
        }
    }
    out
}

/// `num = Q den + q^{−j} R`: the first `j` coefficients `Q` of the series
/// `num/den` (`den[0] = 1`) and the remainder `R` (shifted by `q^j`).
fn divide(num: &[f64], den: &[f64], j: usize) -> (Vec<f64>, Vec<f64>) {
    let mut rem: Vec<f64> = num.to_vec();
    rem.resize(num.len().max(den.len() + j), 0.0);
    let mut quo = vec![0.0; j];
    for k in 0..j {
        let qk = rem[k];
        quo[k] = qk;
        for (i, &di) in den.iter().enumerate() {
            rem[k + i] -= qk * di;
        }
    }
    assert!(rem[..j].iter().all(|v| v.abs() < 1e-12));
    (quo, rem[j..].to_vec())
}

/// The textbook `T`-filtered GPC move (Clarke, Mohtadi & Tuffs 1987 part II;
/// Camacho & Bordons §4.3), by polynomial division: `C = E_j Ā + q^{−j}F_j`,
/// `E_j B′ = G′_j C + q^{−j}Γ_j`, free response `F_j y_f(t) + Γ_j Δu_f(t−1)`
/// from the filtered histories `yf = [y_f(t), …]`, `uf = [Δu_f(t−1), …]`, and
/// the move from the first row of `(GᵀG + λI)⁻¹Gᵀ` (faer).
#[allow(clippy::too_many_arguments)]
fn textbook_t_move(
    abar: &[f64],
    b: &[f64],
    c: &[f64],
    d: usize,
    (n1, n2, nu): (usize, usize, usize),
    lambda: f64,
    (yf, uf): (&[f64], &[f64]),
    w: f64,
) -> f64 {
    let at: Vec<f64> = std::iter::once(1.0).chain(abar.iter().copied()).collect();
    let ct: Vec<f64> = std::iter::once(1.0).chain(c.iter().copied()).collect();
    let bp: Vec<f64> = std::iter::repeat_n(0.0, d - 1)
        .chain(b.iter().copied())
        .collect();
    let mut free = vec![0.0; n2 + 1];
    let mut gp = vec![Vec::new(); n2 + 1];
    for j in 1..=n2 {
        let (e, f) = divide(&ct, &at, j);
        let (g, gamma) = divide(&poly_mul(&e, &bp), &ct, j);
        free[j] = f.iter().zip(yf).map(|(a, b)| a * b).sum::<f64>()
            + gamma.iter().zip(uf).map(|(a, b)| a * b).sum::<f64>();
        gp[j] = g;
    }
    let rows = n2 - n1 + 1;
    let gm = faer::Mat::<f64>::from_fn(rows, nu, |r, i| {
        let j = n1 + r;
        if i < j {
            gp[j][j - 1 - i]
        } else {
            0.0
        }
    });
    let h = gm.transpose() * &gm + faer::Mat::<f64>::identity(nu, nu) * faer::Scale(lambda);
    let kmat = h.partial_piv_lu().inverse() * gm.transpose();
    (0..rows).map(|r| kmat[(0, r)] * (w - free[n1 + r])).sum()
}

/// A noise polynomial `c₁ … c_nc` with real roots in (−0.8, 0.8), inside
/// the `T`-filter's radius 0.9.
fn stable_c(rng: &mut ChaCha8Rng, nc: usize) -> Vec<f64> {
    let mut poly = vec![1.0];
    for _ in 0..nc {
        let r: f64 = rng.random_range(-0.8..0.8);
        let mut next = vec![0.0; poly.len() + 1];
        for (i, &c) in poly.iter().enumerate() {
            next[i] += c;
            next[i + 1] -= r * c;
        }
        poly = next;
    }
    poly[1..].to_vec()
}

/// A standard normal draw (Box–Muller).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let (u1, u2): (f64, f64) = (rng.random_range(f64::EPSILON..1.0), rng.random());
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// With the `T`-filter, the move equals the textbook `T`-filtered GPC built
/// in the test by polynomial division (the two Diophantine equations with
/// `T = Ĉ`) from filtered histories the test keeps itself — with a new
/// random model, `Ĉ` included, every sample, as an adaptive loop gives it.
#[test]
fn the_t_filtered_move_equals_the_textbook_predictor() {
    let mut rng = ChaCha8Rng::seed_from_u64(1988);
    let mut worst: f64 = 0.0;
    for (na, nb, nc, d, hz, lambda) in [
        (1, 1, 1, 1, (1, 5, 1), 0.1),
        (2, 2, 2, 1, (1, 10, 3), 0.5),
        (2, 3, 1, 2, (2, 8, 2), 0.0),
        (1, 2, 3, 3, (3, 12, 4), 1.0),
        (3, 1, 2, 2, (1, 6, 2), 0.2),
    ] {
        let orders = ArxOrders::armax(na + 1, nb, nc, d).unwrap();
        let mut gpc = Gpc::builder()
            .horizons(hz.0, hz.1)
            .control_horizon(hz.2)
            .move_penalty(lambda)
            .t_filter(true)
            .build()
            .unwrap();
        gpc.start(&incremental(orders)).unwrap();
        let (ny, nv) = ((na + 2).max(nc), (d + nb - 1).max(nc));
        let (mut y, mut v) = (vec![0.0; ny], vec![0.0; nv]);
        let (mut yf, mut uf) = (vec![0.0; 32], vec![0.0; 32]);
        for t in 0..150 {
            let mut theta = delta_a(&stable_a(&mut rng, na));
            let b: Vec<f64> = (0..nb).map(|_| rng.random_range(0.2..1.0)).collect();
            let c = stable_c(&mut rng, nc);
            theta.extend(&b);
            theta.extend(&c);
            if t > 0 {
                y.rotate_right(1);
                y[0] = rng.random_range(-3.0..3.0);
                v.rotate_right(1);
                v[0] = rng.random_range(-1.0..1.0);
            }
            // the test's own filters y_f = y/C, Δu_f = Δu/C (current C)
            let yf_t = y[0] - c.iter().zip(&yf).map(|(a, b)| a * b).sum::<f64>();
            let uf_t = v[0] - c.iter().zip(&uf).map(|(a, b)| a * b).sum::<f64>();
            yf.rotate_right(1);
            yf[0] = yf_t;
            uf.rotate_right(1);
            uf[0] = uf_t;
            let w = rng.random_range(-3.0..3.0);
            let x = DesignInput {
                model: ArxParameters::new(orders, &theta).unwrap(),
                outputs: &y,
                inputs: &v,
                reference: w,
                measured: &[],
            };
            let got = gpc.compute(&x).input.unwrap();
            let want = textbook_t_move(&theta[..na + 1], &b, &c, d, hz, lambda, (&yf, &uf), w);
            let err = (got - want).abs() / (1.0 + want.abs());
            worst = worst.max(err);
            assert!(err < 1e-10, "t = {t}: {got} vs {want}");
        }
    }
    println!("T-filtered GPC vs the textbook predictor: worst relative difference {worst:e}");
}

/// One closed-loop run on the CARIMA plant `Ā y = q^{−d} B Δu + C e` with a
/// reference step at `t = 100`; returns the moves and the output variance
/// after `t = 200`.
fn carima_loop(
    design: &mut dyn Design<f64>,
    (abar, b, c, d): (&[f64], &[f64], &[f64], usize),
    n: usize,
    seed: u64,
) -> (Vec<f64>, f64) {
    let (na, nb, nc) = (abar.len(), b.len(), c.len());
    let orders = ArxOrders::armax(na, nb, nc, d).unwrap();
    let theta: Vec<f64> = abar.iter().chain(b).chain(c).copied().collect();
    design.start(&incremental(orders)).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut y, mut v, mut e) = (
        vec![0.0; na + nc + 2],
        vec![0.0; d + nb + nc],
        vec![0.0; nc + 1],
    );
    let (mut moves, mut ss, mut count) = (Vec::with_capacity(n), 0.0, 0);
    for t in 0..n {
        let w = if t >= 100 { 1.0 } else { 0.0 };
        e.rotate_right(1);
        e[0] = normal(&mut rng);
        let yt = -abar.iter().zip(&y).map(|(a, y)| a * y).sum::<f64>()
            + b.iter()
                .enumerate()
                .map(|(m, bm)| bm * v[d - 1 + m])
                .sum::<f64>()
            + e[0]
            + c.iter().zip(&e[1..]).map(|(c, e)| c * e).sum::<f64>();
        y.rotate_right(1);
        y[0] = yt;
        if t >= 200 {
            ss += (yt - w) * (yt - w);
            count += 1;
        }
        let x = DesignInput {
            model: ArxParameters::new(orders, &theta).unwrap(),
            outputs: &y,
            inputs: &v,
            reference: w,
            measured: &[],
        };
        let du = design.compute(&x).input.unwrap();
        design.applied(du);
        moves.push(du);
        v.rotate_right(1);
        v[0] = du;
    }
    (moves, ss / count.max(1) as f64)
}

/// For a fixed model, `N₁ = N₂ = d`, `N_u = 1`, the `T`-filtered GPC with
/// `λ = ρ·b₀` is the incremental GMV law with `Ĉ` (`docs/control.md` §1a,
/// implemented and tested independently): both make
/// `ŷ(t+d|t) + ρ Δu_t = w`, GMV through `(F B + ρC) Δu = C w − G y`. In
/// closed loop on a CARIMA plant their moves agree to rounding.
#[test]
fn t_filtered_gpc_with_unit_horizons_is_gmv_with_c() {
    let mut worst: f64 = 0.0;
    for (a, b, c, d, rho) in [
        (vec![-0.7], vec![1.0, 0.5], vec![-0.6], 1, 0.3),
        (vec![-1.2, 0.35], vec![0.5, 0.25], vec![0.5, 0.2], 2, 0.1),
        (vec![-0.4], vec![0.8], vec![-0.9, 0.2], 3, 1.0),
    ] {
        let abar = delta_a(&a);
        let mut gpc = Gpc::builder()
            .horizons(d, d)
            .move_penalty(rho * b[0])
            .t_filter(true)
            .build()
            .unwrap();
        let mut gmv = Gmv::builder().control_penalty(rho).build().unwrap();
        let plant = (&abar[..], &b[..], &c[..], d);
        let (mg, _) = carima_loop(&mut gpc, plant, 600, 5);
        let (mr, _) = carima_loop(&mut gmv, plant, 600, 5);
        let scale = mr.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
        for (t, (g, r)) in mg.iter().zip(&mr).enumerate() {
            worst = worst.max((g - r).abs() / scale);
            assert!(
                (g - r).abs() < 1e-9 * scale,
                "d = {d}, t = {t}: GPC {g} vs GMV {r}"
            );
        }
    }
    println!("T-filtered GPC vs GMV with C in closed loop: worst difference {worst:e} of max |Δu|");
}

/// On a plant with coloured noise `Ā y = q^{−2} B Δu + C e`, `N₁ = N₂ = d =
/// 2`, `N_u = 1`, `λ = 0`: the `T`-filtered GPC reaches the `d`-step
/// minimum-variance floor `σ²(1 + e₁²)`, `C = E₂ Ā + q⁻²F₂`, `e₁ = c₁ − ā₁`;
/// GPC with `T = 1` (the filter off, `Ĉ` ignored) does not.
#[test]
fn the_t_filter_reaches_the_minimum_variance_floor() {
    let (a, b, c, d) = (vec![-0.5], vec![1.0, 0.4], vec![-0.8], 2);
    let abar = delta_a(&a);
    let e1 = c[0] - abar[0];
    let floor = 1.0 + e1 * e1;
    let plant = (&abar[..], &b[..], &c[..], d);
    let mut var = [0.0; 2];
    for (k, on) in [true, false].into_iter().enumerate() {
        let mut gpc = Gpc::builder().horizons(d, d).t_filter(on).build().unwrap();
        var[k] = carima_loop(&mut gpc, plant, 40_200, 77).1;
    }
    println!(
        "MV floor {floor:.4}; T-filtered GPC {:.4}; T = 1 GPC {:.4}",
        var[0], var[1]
    );
    assert!(
        (var[0] / floor - 1.0).abs() < 0.04,
        "T = C: {} vs floor {floor}",
        var[0]
    );
    assert!(var[1] > 1.2 * floor, "T = 1: {} vs floor {floor}", var[1]);
}

/// A `Ĉ` that is not Schur stable, or has a root outside the `T`-filter's
/// radius 0.9, is not used: the filter keeps `T = 1` (no good one before), so
/// the move equals the unfiltered law's; and the
/// filter's states start at rest, so a plant resting at `y ≠ 0` has a flat
/// free response (the move towards `w = y` is zero).
#[test]
fn an_unstable_c_is_not_used_and_the_filter_starts_at_rest() {
    let orders = ArxOrders::armax(3, 2, 1, 1).unwrap();
    let theta = [-1.5, 0.7, -0.2, 0.5, 0.25, -1.5]; // C = 1 − 1.5 q⁻¹
    let x = DesignInput {
        model: ArxParameters::new(orders, &theta).unwrap(),
        outputs: &[1.0, 0.8, 0.3],
        inputs: &[0.2, -0.1],
        reference: 2.0,
        measured: &[],
    };
    let build = |on| {
        let mut g = Gpc::builder()
            .horizons(1, 8)
            .control_horizon(2)
            .move_penalty(0.1)
            .t_filter(on)
            .build()
            .unwrap();
        g.start(&incremental(orders)).unwrap();
        g
    };
    let (mut on, mut off) = (build(true), build(false));
    let (a, b) = (
        on.compute(&x).input.unwrap(),
        off.compute(&x).input.unwrap(),
    );
    assert!((a - b).abs() <= 1e-15 * b.abs(), "{a} vs {b}");
    // Schur stable, but a root at 0.95 (outside the radius)
    let near = [-1.5, 0.7, -0.2, 0.5, 0.25, -0.95];
    let x_near = DesignInput {
        model: ArxParameters::new(orders, &near).unwrap(),
        ..x
    };
    let (mut on, mut off) = (build(true), build(false));
    let (a, b) = (
        on.compute(&x_near).input.unwrap(),
        off.compute(&x_near).input.unwrap(),
    );
    assert!((a - b).abs() <= 1e-15 * b.abs(), "{a} vs {b}");
    let mut rest = build(true);
    let stable = [-1.5, 0.7, -0.2, 0.5, 0.25, 0.6];
    let x = DesignInput {
        model: ArxParameters::new(orders, &stable).unwrap(),
        outputs: &[3.0, 3.0, 3.0],
        inputs: &[0.0, 0.0],
        reference: 3.0,
        measured: &[],
    };
    for _ in 0..3 {
        assert!(rest.compute(&x).input.unwrap().abs() < 1e-14);
    }
}
