//! The ARMAX estimators ELS and RML (issue 14 §2, §5): unbiased where RLS on
//! an ARX model is biased, RML where ELS's positive-real condition fails,
//! both against independent hand-written recursions, the projection against
//! the roots of the companion matrix (faer's eigenvalues), and the contract
//! (typed errors, untouched state on a bad sample, freeze, reset, `f32`).

use faer::Mat;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use selftune_core::{
    ArxOrders, Covariance, Estimator, EstimatorError, EstimatorErrorKind, EstimatorFlags, Freeze,
};
use selftune_kernels::schur_cohn::is_schur_stable;
use selftune_rls::rml::project_noise_polynomial;
use selftune_rls::{BuildError, Els, Rls, RlsError, Rml};

/// The plant of the bias tests: stable A (poles 0.75 ± 0.37i, |z| ≈ 0.84),
/// minimum-phase B (zero at −0.5), nk = 1.
const A: [f64; 2] = [-1.5, 0.7];
const B: [f64; 2] = [1.0, 0.5];
/// A C that satisfies ELS's condition: min Re{1/C} − 1/2 ≈ +0.088.
const C_SPR: [f64; 2] = [-0.5, 0.2];
/// A stable C (roots |z| ≈ 0.89) that violates it: min Re{1/C} − 1/2 ≈ −1.9.
const C_NOT_SPR: [f64; 2] = [1.6, 0.8];
const NOISE_STD: f64 = 0.5;
const SEEDS: u64 = 20;
const SAMPLES: usize = 20_000;
/// The stated start-up allowance on the mean over seeds: the transient of the
/// first few hundred samples (θ̂ far from θ, residuals in φ wrong while it is)
/// weighs about k/N in the λ = 1 fit; 0.005 is k ≈ 100 samples out of
/// 20,000 at |θ| ≈ 1.
const STARTUP_ALLOWANCE: f64 = 0.005;

/// `Re{1/C(e^{iω})} − 1/2` minimised over a grid of 20,001 frequencies in [0, π].
fn spr_margin(c: &[f64]) -> f64 {
    (0..=20_000)
        .map(|k| {
            let w = std::f64::consts::PI * k as f64 / 20_000.0;
            // C(e^{−iω}) = 1 + Σ c_k cos kω − i Σ c_k sin kω
            let (mut re, mut im) = (1.0, 0.0);
            for (k, &ck) in c.iter().enumerate() {
                let kw = (k + 1) as f64 * w;
                re += ck * kw.cos();
                im -= ck * kw.sin();
            }
            re / (re * re + im * im) - 0.5
        })
        .fold(f64::INFINITY, f64::min)
}

/// ARMAX(2, 2, nc, 1) data driven by white N(0, 1) input and N(0, σ²) noise:
/// the ARX part of the regressor of each sample and its output.
fn armax_data(c: &[f64], seed: u64, n: usize) -> (Vec<[f64; 4]>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut y1, mut y2, mut u1, mut u2) = (0.0, 0.0, 0.0, 0.0);
    let mut e_hist = vec![0.0; c.len()];
    let mut phis = Vec::with_capacity(n);
    let mut ys = Vec::with_capacity(n);
    for _ in 0..n {
        let u: f64 = StandardNormal.sample(&mut rng);
        let e: f64 = StandardNormal.sample(&mut rng);
        let e = NOISE_STD * e;
        let phi = [-y1, -y2, u1, u2];
        let mut y = -A[0] * y1 - A[1] * y2 + B[0] * u1 + B[1] * u2 + e;
        for (ck, ek) in c.iter().zip(&e_hist) {
            y += ck * ek;
        }
        e_hist.rotate_right(1);
        if let Some(first) = e_hist.first_mut() {
            *first = e;
        }
        phis.push(phi);
        ys.push(y);
        (y2, y1, u2, u1) = (y1, y, u1, u);
    }
    (phis, ys)
}

fn run<E: Estimator<f64>>(est: &mut E, phis: &[[f64; 4]], ys: &[f64]) -> Vec<f64>
where
    E::Error: std::fmt::Debug,
{
    for (phi, &y) in phis.iter().zip(ys) {
        est.update(phi, y).unwrap();
    }
    est.parameters().to_vec()
}

/// Mean and standard error (from the seeds) of each column.
fn mean_se(rows: &[Vec<f64>]) -> Vec<(f64, f64)> {
    let m = rows.len() as f64;
    (0..rows[0].len())
        .map(|j| {
            let mean = rows.iter().map(|r| r[j]).sum::<f64>() / m;
            let var = rows.iter().map(|r| (r[j] - mean).powi(2)).sum::<f64>() / (m - 1.0);
            (mean, (var / m).sqrt())
        })
        .collect()
}

struct Study {
    rls: Vec<(f64, f64)>,
    els: Vec<(f64, f64)>,
    rml: Vec<(f64, f64)>,
    /// Seeds whose every estimate lies within [`CLOSE`] of the truth.
    els_close: usize,
    rml_close: usize,
}

/// "Converged" for one seed: every parameter within 0.05 of the truth
/// (about 10 per-seed standard deviations of ELS on positive-real data).
const CLOSE: f64 = 0.05;

fn close(est: &[f64], truth: &[f64]) -> bool {
    est.iter().zip(truth).all(|(e, t)| (e - t).abs() < CLOSE)
}

fn study(c: &[f64]) -> Study {
    let arx = ArxOrders::new(2, 2, 1).unwrap();
    let armax = ArxOrders::armax(2, 2, c.len(), 1).unwrap();
    let (mut rls, mut els, mut rml) = (Vec::new(), Vec::new(), Vec::new());
    for seed in 0..SEEDS {
        let (phis, ys) = armax_data(c, 1000 + seed, SAMPLES);
        rls.push(run(
            &mut Rls::builder(arx.n_parameters()).build().unwrap(),
            &phis,
            &ys,
        ));
        els.push(run(&mut Els::builder(armax).build().unwrap(), &phis, &ys));
        rml.push(run(&mut Rml::builder(armax).build().unwrap(), &phis, &ys));
    }
    let t = truth(c);
    Study {
        rls: mean_se(&rls),
        els_close: els.iter().filter(|e| close(e, &t)).count(),
        rml_close: rml.iter().filter(|e| close(e, &t)).count(),
        els: mean_se(&els),
        rml: mean_se(&rml),
    }
}

fn truth(c: &[f64]) -> Vec<f64> {
    [&A[..], &B[..], c].concat()
}

fn table(name: &str, c: &[f64], s: &Study) {
    let names = ["a1", "a2", "b0", "b1", "c1", "c2"];
    eprintln!("{name}: mean ± standard error over {SEEDS} seeds × {SAMPLES} samples");
    eprintln!("| parameter | truth | RLS ARX(2,2) | ELS | RML |");
    eprintln!("|---|---|---|---|---|");
    let t = truth(c);
    for (j, n) in names.iter().enumerate() {
        let r = s
            .rls
            .get(j)
            .map_or("—".to_string(), |(m, e)| format!("{m:.4} ± {e:.4}"));
        eprintln!(
            "| {n} | {:.4} | {r} | {:.4} ± {:.4} | {:.4} ± {:.4} |",
            t[j], s.els[j].0, s.els[j].1, s.rml[j].0, s.rml[j].1
        );
    }
    eprintln!(
        "seeds with every estimate within {CLOSE} of the truth: ELS {}/{SEEDS}, RML {}/{SEEDS}",
        s.els_close, s.rml_close
    );
}

fn assert_unbiased(name: &str, est: &[(f64, f64)], truth: &[f64]) {
    for (j, (&(m, se), &t)) in est.iter().zip(truth).enumerate() {
        let bound = 4.0 * se + STARTUP_ALLOWANCE;
        assert!(
            (m - t).abs() <= bound,
            "{name} parameter {j}: mean {m} vs truth {t}, |bias| {} > 4 se + allowance = {bound}",
            (m - t).abs()
        );
    }
}

#[test]
fn els_and_rml_are_unbiased_where_rls_is_biased() {
    let margin = spr_margin(&C_SPR);
    assert!(
        margin > 0.05,
        "C must satisfy the positive-real condition ({margin})"
    );
    assert!(is_schur_stable(&[1.0, C_SPR[0], C_SPR[1]], 1.0));
    let s = study(&C_SPR);
    table("C = 1 − 0.5 q⁻¹ + 0.2 q⁻² (positive real)", &C_SPR, &s);
    let t = truth(&C_SPR);
    assert_unbiased("ELS", &s.els, &t);
    assert_unbiased("RML", &s.rml, &t);
    assert_eq!((s.els_close, s.rml_close), (20, 20));
    let (a1, se) = s.rls[0];
    assert!(
        (a1 - A[0]).abs() > 10.0 * se,
        "RLS a1 bias {} must exceed 10 standard errors ({se})",
        (a1 - A[0]).abs()
    );
}

#[test]
fn rml_converges_where_els_condition_fails() {
    let margin = spr_margin(&C_NOT_SPR);
    assert!(
        margin < -0.5,
        "C must violate the positive-real condition ({margin})"
    );
    assert!(is_schur_stable(&[1.0, C_NOT_SPR[0], C_NOT_SPR[1]], 1.0));
    let s = study(&C_NOT_SPR);
    table(
        "C = 1 + 1.6 q⁻¹ + 0.8 q⁻² (not positive real)",
        &C_NOT_SPR,
        &s,
    );
    assert_unbiased("RML", &s.rml, &truth(&C_NOT_SPR));
    // The mean alone could hide seeds that went astray behind a large
    // spread: at most two seeds of twenty may miss (measured: 18/20; seed
    // 1008 stalls near ĉ ≈ (0.84, −0.01) and seed 1003 has ĉ2 ≈ 0.72 after
    // 20,000 samples), while ELS misses on most seeds (measured: 1/20, its
    // ĉ2 is biased low by ≈ 0.15 on average).
    assert!(
        s.rml_close >= 18,
        "RML converged on {} of {SEEDS} seeds",
        s.rml_close
    );
    assert!(
        s.els_close <= 5,
        "ELS converged on {} of {SEEDS} seeds",
        s.els_close
    );
}

/// A hand-written ELS (`filter = false`) or RML (`filter = true`) on dense
/// `Vec`s, straight from the textbook recursion (Ljung 1999, §11.7): the
/// independent reference of the estimators' arithmetic. The projection is
/// the library's (tested on its own against the companion matrix below).
fn reference(c_order: usize, phis: &[[f64; 4]], ys: &[f64], lambda: f64, filter: bool) -> Vec<f64> {
    let n = 4 + c_order;
    let mut theta = vec![0.0; n];
    let mut p = vec![vec![0.0; n]; n];
    for (i, row) in p.iter_mut().enumerate() {
        row[i] = 1.0e4;
    }
    let mut resid = vec![0.0; c_order];
    let mut psi_hist = vec![vec![0.0; n]; c_order];
    for (phi_arx, &y) in phis.iter().zip(ys) {
        let phi: Vec<f64> = phi_arx.iter().chain(&resid).copied().collect();
        let mut psi = phi.clone();
        if filter {
            for k in 0..c_order {
                for i in 0..n {
                    psi[i] -= theta[4 + k] * psi_hist[k][i];
                }
            }
        }
        let eps = y - phi.iter().zip(&theta).map(|(a, b)| a * b).sum::<f64>();
        let g: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| p[i][j] * psi[j]).sum())
            .collect();
        let s = lambda + psi.iter().zip(&g).map(|(a, b)| a * b).sum::<f64>();
        for i in 0..n {
            theta[i] += g[i] / s * eps;
            for j in 0..n {
                p[i][j] = (p[i][j] - g[i] * g[j] / s) / lambda;
            }
        }
        if filter {
            project_noise_polynomial(&mut theta[4..], 0.99);
        }
        let post = y - phi.iter().zip(&theta).map(|(a, b)| a * b).sum::<f64>();
        resid.insert(0, post);
        resid.truncate(c_order);
        psi_hist.insert(0, psi);
        psi_hist.truncate(c_order);
    }
    theta
}

#[test]
fn els_and_rml_follow_the_textbook_recursion() {
    let orders = ArxOrders::armax(2, 2, 2, 1).unwrap();
    for (c, seed) in [(C_SPR, 7), (C_NOT_SPR, 8)] {
        let (phis, ys) = armax_data(&c, seed, 3_000);
        let mut els = Els::builder(orders)
            .forgetting_factor(0.995)
            .build()
            .unwrap();
        let mut rml = Rml::builder(orders)
            .forgetting_factor(0.995)
            .build()
            .unwrap();
        let els_theta = run(&mut els, &phis, &ys);
        let rml_theta = run(&mut rml, &phis, &ys);
        let els_ref = reference(2, &phis, &ys, 0.995, false);
        let rml_ref = reference(2, &phis, &ys, 0.995, true);
        for (got, want) in [(&els_theta, &els_ref), (&rml_theta, &rml_ref)] {
            for (g, w) in got.iter().zip(want) {
                assert!(
                    (g - w).abs() <= 1e-8 * (1.0 + w.abs()),
                    "{got:?} vs {want:?}"
                );
            }
        }
        // ELS and RML really differ (the filter acts)
        assert!((els_theta[4] - rml_theta[4]).abs() > 1e-6);
    }
}

#[test]
fn with_nc_zero_both_are_rls_bit_for_bit() {
    let orders = ArxOrders::new(2, 2, 1).unwrap();
    let (phis, ys) = armax_data(&C_SPR, 3, 2_000);
    let mut rls = Rls::builder(4)
        .forgetting_factor(0.99)
        .trace_bound(1e5)
        .build()
        .unwrap();
    let mut els = Els::builder(orders)
        .forgetting_factor(0.99)
        .trace_bound(1e5)
        .build()
        .unwrap();
    let mut rml = Rml::builder(orders)
        .forgetting_factor(0.99)
        .trace_bound(1e5)
        .build()
        .unwrap();
    for (phi, &y) in phis.iter().zip(&ys) {
        let e = rls.update(phi, y).unwrap();
        assert_eq!(els.update(phi, y).unwrap().to_bits(), e.to_bits());
        assert_eq!(rml.update(phi, y).unwrap().to_bits(), e.to_bits());
    }
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(els.parameters()), bits(rls.parameters()));
    assert_eq!(bits(rml.parameters()), bits(rls.parameters()));
    assert_eq!(els.diagnostics(), rls.diagnostics());
    assert_eq!(rml.diagnostics(), rls.diagnostics());
}

/// The moduli of the roots of `zⁿ + c1 zⁿ⁻¹ + … + c_n` (faer's eigenvalues of
/// the companion matrix), sorted.
fn root_moduli(c: &[f64]) -> Vec<f64> {
    let n = c.len();
    let m = Mat::<f64>::from_fn(n, n, |i, j| {
        if i == 0 {
            -c[j]
        } else if i == j + 1 {
            1.0
        } else {
            0.0
        }
    });
    let mut r: Vec<f64> = m
        .eigenvalues()
        .unwrap()
        .iter()
        .map(|z| (z.re * z.re + z.im * z.im).sqrt())
        .collect();
    r.sort_by(f64::total_cmp);
    r
}

#[test]
fn the_projection_contracts_the_roots_onto_the_radius() {
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let mut projected = 0;
    for _ in 0..300 {
        let nc = rng.random_range(1..=6);
        let c: Vec<f64> = (0..nc).map(|_| rng.random_range(-2.5..2.5)).collect();
        let before = root_moduli(&c);
        let radius = 0.99;
        // the Schur–Cohn test agrees with the roots (away from the boundary)
        let max = before[nc - 1];
        if (max - radius).abs() > 1e-6 {
            let mut full = vec![1.0];
            full.extend(&c);
            assert_eq!(is_schur_stable(&full, radius), max < radius, "{c:?}");
        }
        let mut p = c.clone();
        let changed = project_noise_polynomial(&mut p, radius);
        assert_eq!(changed, max >= radius, "{c:?}");
        if !changed {
            assert_eq!(p, c);
            continue;
        }
        projected += 1;
        let after = root_moduli(&p);
        let mu = after[nc - 1] / max;
        // every root is scaled by the same μ, and the largest lands on ρ
        for (a, b) in after.iter().zip(&before) {
            assert!((a - mu * b).abs() < 1e-6, "{c:?}: {before:?} -> {after:?}");
        }
        assert!(
            after[nc - 1] < radius && after[nc - 1] > radius * (1.0 - 1e-6),
            "{after:?}"
        );
    }
    assert!(
        projected > 100,
        "the cases must exercise the projection ({projected})"
    );
}

#[test]
fn rml_keeps_c_stable_when_the_data_push_it_out() {
    // Data whose C has a root outside the unit circle (z = −2): its spectral
    // factor 1 + 0.5 q⁻¹ is what a stable Ĉ can converge to; on the way the
    // projection acts and Ĉ stays inside |z| < 0.99 at every step.
    let orders = ArxOrders::armax(2, 2, 1, 1).unwrap();
    let (phis, ys) = armax_data(&[2.0], 5, 5_000);
    let mut rml = Rml::builder(orders).build().unwrap();
    let mut flagged = 0;
    for (phi, &y) in phis.iter().zip(&ys) {
        rml.update(phi, y).unwrap();
        assert!(is_schur_stable(&[1.0, rml.noise_polynomial()[0]], 0.99));
        if rml.diagnostics().flags.contains(EstimatorFlags::PROJECTED) {
            flagged += 1;
        }
    }
    assert!(flagged > 0 && flagged as u64 == rml.projections());
    // ĉ → 0.5 at the rate of an MA(1) estimate from N = 5,000 samples,
    // standard deviation √((1 − c²)/N) = √(0.75/5000) ≈ 0.012: 4σ ≈ 0.05
    assert!(
        (rml.noise_polynomial()[0] - 0.5).abs() < 0.05,
        "{:?}",
        rml.parameters()
    );
}

#[test]
fn bad_configurations_and_samples_are_typed_errors() {
    let orders = ArxOrders::armax(2, 2, 2, 1).unwrap();
    assert_eq!(
        ArxOrders::armax(2, 2, 33, 1).unwrap_err().to_string(),
        "`nc` must be at most 32"
    );
    for r in [0.0, -1.0, 1.5] {
        assert!(matches!(
            Rml::<f64>::builder(orders).stability_radius(r).build(),
            Err(BuildError::InvalidOption {
                field: "stability_radius",
                ..
            })
        ));
    }
    // an unstable initial Ĉ cannot start the filter
    let theta0 = [0.0, 0.0, 0.0, 0.0, -2.5, 1.0];
    assert!(matches!(
        Rml::<f64>::builder(orders)
            .initial_parameters(&theta0)
            .build(),
        Err(BuildError::InvalidOption {
            field: "initial_parameters",
            ..
        })
    ));
    // θ₀ has n_parameters() entries, not n_regressors()
    assert!(matches!(
        Els::<f64>::builder(orders)
            .initial_parameters(&[0.0; 4])
            .build(),
        Err(BuildError::LengthMismatch {
            expected: 6,
            found: 4,
            ..
        })
    ));
    assert!(Els::<f64>::builder(orders)
        .forgetting_factor(1.5)
        .build()
        .is_err());

    let (phis, ys) = armax_data(&C_SPR, 1, 50);
    let mut els = Els::builder(orders).build().unwrap();
    let mut rml = Rml::builder(orders).build().unwrap();
    run(&mut els, &phis, &ys);
    run(&mut rml, &phis, &ys);
    let (els0, rml0) = (els.clone(), rml.clone());
    // the full-length regressor is the wrong one to pass
    let e = els.update(&[0.0; 6], 1.0).unwrap_err();
    assert_eq!(
        e,
        RlsError::DimensionMismatch {
            expected: 4,
            found: 6
        }
    );
    assert_eq!(e.kind(), EstimatorErrorKind::DimensionMismatch);
    assert!(rml.update(&[0.0; 6], 1.0).is_err());
    assert_eq!(
        els.update(&[0.0, f64::NAN, 0.0, 0.0], 1.0),
        Err(RlsError::NonFiniteSample)
    );
    assert_eq!(
        rml.update(&[0.0; 4], f64::INFINITY),
        Err(RlsError::NonFiniteSample)
    );
    assert_eq!(els.parameters(), els0.parameters());
    assert_eq!(els.residual_history(), els0.residual_history());
    assert_eq!(rml.parameters(), rml0.parameters());
    assert_eq!(rml.residual_history(), rml0.residual_history());
    assert_eq!(els.n_regressors(), 4);
    assert_eq!(els.n_parameters(), 6);
}

#[test]
fn predict_freeze_reset_and_covariance() {
    let orders = ArxOrders::armax(2, 2, 2, 1).unwrap().with_constant(true);
    let mut rml = Rml::builder(orders).build().unwrap();
    let mut els = Els::builder(orders).build().unwrap();
    let (phis, ys) = armax_data(&C_SPR, 2, 400);
    for (phi, &y) in phis.iter().zip(&ys) {
        let full = [phi[0], phi[1], phi[2], phi[3], 1.0];
        // predict includes the residual history: it is update's a-priori error
        let want = y - els.predict(&full);
        let h = els.residual_history().to_vec();
        let phi_full = [phi[0], phi[1], phi[2], phi[3], h[0], h[1], 1.0];
        assert!((els.update(&full, y).unwrap() - want).abs() < 1e-12);
        // the a-posteriori residual y − φᵀθ̂_t is the newest entry of the history
        let post = y - phi_full
            .iter()
            .zip(els.parameters())
            .map(|(a, b)| a * b)
            .sum::<f64>();
        assert!((els.residual_history()[0] - post).abs() < 1e-12);
        assert_eq!(els.residual_history()[1], h[0]);
        assert_eq!(
            els.diagnostics().a_posteriori_error,
            els.residual_history()[0]
        );
        let want = y - rml.predict(&full);
        assert!((rml.update(&full, y).unwrap() - want).abs() < 1e-12);
    }
    // freeze: θ̂ stays, the residual history still moves
    rml.set_adaptation(false);
    let theta = rml.parameters().to_vec();
    let hist = rml.residual_history().to_vec();
    rml.update(&[0.1, 0.2, 0.3, 0.4, 1.0], 2.0).unwrap();
    assert_eq!(rml.parameters(), &theta[..]);
    assert_ne!(rml.residual_history(), &hist[..]);
    assert!(rml.diagnostics().flags.contains(EstimatorFlags::FROZEN));
    assert!(!rml.adaptation_enabled());
    // covariance n_parameters()², symmetric
    let mut p = vec![0.0; 49];
    rml.covariance(&mut p);
    for i in 0..7 {
        for j in 0..7 {
            assert_eq!(p[i * 7 + j], p[j * 7 + i]);
        }
    }
    // reset restores the start (histories included); freezing is
    // configuration, so a frozen estimator stays frozen
    rml.reset();
    els.reset();
    let fresh = Rml::builder(orders).build().unwrap();
    assert_eq!(rml.parameters(), fresh.parameters());
    assert!(rml.residual_history().iter().all(|&v| v == 0.0));
    assert!(els.residual_history().iter().all(|&v| v == 0.0));
    assert!(!rml.adaptation_enabled());
    assert_eq!(rml.projections(), 0);
}

#[test]
fn f32_estimators_converge() {
    let orders = ArxOrders::armax(2, 2, 2, 1).unwrap();
    let (phis, ys) = armax_data(&C_SPR, 4, 20_000);
    let mut els = Els::<f32>::builder(orders).build().unwrap();
    let mut rml = Rml::<f32>::builder(orders).build().unwrap();
    for (phi, &y) in phis.iter().zip(&ys) {
        let phi = phi.map(|v| v as f32);
        els.update(&phi, y as f32).unwrap();
        rml.update(&phi, y as f32).unwrap();
    }
    for est in [els.parameters(), rml.parameters()] {
        for (e, t) in est.iter().zip(truth(&C_SPR)) {
            assert!((f64::from(*e) - t).abs() < 0.05, "{est:?}");
        }
    }
}
