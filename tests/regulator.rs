//! The self-tuning regulator with the estimator of `selftune-rls` (issue 4 §3).
//!
//! The plant is a known ARX model with seeded white equation noise
//! (`A y_t = B u_{t−1} + c + e_t`, C = 1), simulated here by a few lines so the
//! expected closed-loop behaviour can be stated exactly.

use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use selftune::control::analysis::{rho_crit, RhoCrit, RhoCritOptions};
use selftune::control::{
    Actuator, B0Projection, Gmv, PolePlacement, SelfTuningRegulator, UStar, WarmUp,
};
use selftune::core::{ArxOrders, ArxParameters, Controller, Health};
use selftune::rls::Rls;

/// A known ARX plant `A y_t = q^{−nk} B u_t + c + e_t` with seeded Gaussian noise.
struct ArxSim {
    a: Vec<f64>,
    b: Vec<f64>,
    nk: usize,
    c: f64,
    y: Vec<f64>,
    u: Vec<f64>,
    noise: Normal<f64>,
    rng: ChaCha8Rng,
}

impl ArxSim {
    fn new(a: &[f64], b: &[f64], nk: usize, sigma: f64, seed: u64) -> Self {
        Self {
            a: a.to_vec(),
            b: b.to_vec(),
            nk,
            c: 0.0,
            y: vec![0.0; a.len()],
            u: vec![0.0; nk + b.len()],
            noise: Normal::new(0.0, sigma).unwrap(),
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }
    /// Applies u_t; returns (y_{t+1}, e_{t+1}).
    fn step(&mut self, u: f64) -> (f64, f64) {
        self.u.rotate_right(1);
        self.u[0] = u;
        let e = self.noise.sample(&mut self.rng);
        let mut y = self.c + e;
        for (ai, yi) in self.a.iter().zip(&self.y) {
            y -= ai * yi;
        }
        for (j, bj) in self.b.iter().enumerate() {
            y += bj * self.u[self.nk - 1 + j];
        }
        self.y.rotate_right(1);
        self.y[0] = y;
        (y, e)
    }
}

/// A random plant of order 2 with stable A (poles in |z| < 0.95) and
/// minimum-phase B = b0 (1 + β q⁻¹), |β| < 0.8, b0 ∈ [0.5, 2].
fn stable_minimum_phase() -> impl Strategy<Value = ([f64; 2], [f64; 2])> {
    (0.0..0.95f64, 0.0..std::f64::consts::PI, 0.5..2.0f64, -0.8..0.8f64).prop_map(|(r, ang, b0, beta)| {
        // poles r e^{±j ang}: A = 1 − 2 r cos(ang) q⁻¹ + r² q⁻²
        ([-2.0 * r * ang.cos(), r * r], [b0, b0 * beta])
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// Exact model, ρ = 0: y_{t+1} = w_t + e_{t+1}, i.e. the one-step
    /// prediction equals the reference (deadbeat on a known ARX plant).
    #[test]
    fn exact_model_minimum_variance_is_deadbeat((a, b) in stable_minimum_phase(), seed in 0u64..1000) {
        let orders = ArxOrders::new(2, 2, 1).unwrap();
        let theta = [a[0], a[1], b[0], b[1]];
        let est = Rls::builder(4).initial_parameters(&theta).build().unwrap();
        let mut reg = SelfTuningRegulator::builder(orders, est, Gmv::minimum_variance()).build().unwrap();
        reg.set_adaptation(false);
        let mut plant = ArxSim::new(&a, &b, 1, 0.1, seed);
        let mut y = 0.0;
        let mut rng = ChaCha8Rng::seed_from_u64(seed + 1);
        for _ in 0..200 {
            let w = Normal::new(0.0, 2.0).unwrap().sample(&mut rng);
            let u = reg.control(w, y).unwrap();
            reg.applied(u);
            let (y_next, e) = plant.step(u);
            prop_assert!((y_next - w - e).abs() < 1e-9 * (1.0 + w.abs()), "y={} w={} e={}", y_next, w, e);
            y = y_next;
        }
    }

    /// The self-tuning property (Åström & Wittenmark, ch. 4): on a random stable
    /// minimum-phase ARX plant with nk = 1 and white equation noise of variance
    /// σ² = 0.01, RLS (λ = 1) + minimum variance from a poor prior reaches an
    /// output variance within 25 % of the minimum-variance bound σ², measured
    /// over samples 1000–3000.
    #[test]
    fn self_tuning_regulator_reaches_the_minimum_variance_bound((a, b) in stable_minimum_phase(), seed in 0u64..1000) {
        let sigma2: f64 = 0.01;
        let orders = ArxOrders::new(2, 2, 1).unwrap();
        let est = Rls::builder(4)
            .initial_parameters(&[0.0, 0.0, 1.0, 0.0])
            .initial_covariance_scalar(100.0)
            .build()
            .unwrap();
        let mut reg = SelfTuningRegulator::builder(orders, est, Gmv::minimum_variance())
            .b0_projection(B0Projection::positive(0.05).unwrap())
            .actuator(Actuator::new(-100.0, 100.0).unwrap())
            .build()
            .unwrap();
        let mut plant = ArxSim::new(&a, &b, 1, sigma2.sqrt(), seed);
        let (w, mut y) = (1.0, 0.0);
        let (mut sum, mut sum2, mut n) = (0.0, 0.0, 0.0);
        for t in 0..3000 {
            let u = reg.control(w, y).unwrap();
            reg.applied(u);
            y = plant.step(u).0;
            if t >= 1000 {
                let d = y - w;
                sum += d;
                sum2 += d * d;
                n += 1.0;
            }
        }
        let var = sum2 / n - (sum / n).powi(2);
        prop_assert!(var < 1.25 * sigma2, "variance {} vs bound {}", var, sigma2);
        prop_assert!(var > 0.75 * sigma2, "variance {} below the bound {}?", var, sigma2);
        prop_assert!((sum / n).abs() < 0.02, "mean error {}", sum / n);
    }
}

/// With the exact model and u* from the model, a stable GMV loop settles at y = w
/// (noise-free), here with a bias term in absolute variables.
#[test]
fn exact_model_with_model_u_star_settles_at_the_reference() {
    let (a, b, c) = ([-1.2, 0.35], [0.4, 0.2], 3.0);
    let orders = ArxOrders::new(2, 2, 1).unwrap().with_constant(true);
    let theta = [a[0], a[1], b[0], b[1], c];
    let est = Rls::builder(5).initial_parameters(&theta).build().unwrap();
    let law = Gmv::builder().control_penalty(0.3).u_star(UStar::Model).build().unwrap();
    let mut reg = SelfTuningRegulator::builder(orders, est, law).build().unwrap();
    reg.set_adaptation(false);
    let mut plant = ArxSim::new(&a, &b, 1, 0.0, 0);
    plant.c = c;
    let mut y = 0.0;
    for _ in 0..300 {
        let u = reg.control(50.0, y).unwrap();
        reg.applied(u);
        y = plant.step(u).0;
    }
    approx::assert_abs_diff_eq!(y, 50.0, epsilon = 1e-8);
    let u_star = reg.u_star().unwrap();
    let p = ArxParameters::new(orders, &theta).unwrap();
    approx::assert_abs_diff_eq!(u_star, (p.a_at_one() * 50.0 - c) / p.b_at_one(), epsilon = 1e-9);
}

/// Pole placement adapts on a non-minimum-phase plant (where minimum variance
/// is unstable) and its integral action removes the offset of a load change.
#[test]
fn pole_placement_handles_a_non_minimum_phase_plant() {
    let (a, b) = ([-1.5, 0.7], [1.0, 1.5]); // zero at −1.5
    let orders = ArxOrders::new(2, 2, 1).unwrap();
    let est = Rls::builder(4).initial_covariance_scalar(1e3).build().unwrap();
    let pp = PolePlacement::builder().closed_loop_poles(&[0.6, 0.6]).unwrap().build().unwrap();
    let mut reg = SelfTuningRegulator::builder(orders, est, pp)
        .warm_up(WarmUp::prbs(100, 0.0, 1.0, 2, 9).unwrap())
        .actuator(Actuator::new(-50.0, 50.0).unwrap())
        .build()
        .unwrap();
    let mut plant = ArxSim::new(&a, &b, 1, 0.01, 3);
    let (w, mut y) = (2.0, 0.0);
    let mut tail = Vec::new();
    let mut before_load = Vec::new();
    for t in 0..1200 {
        if t == 600 {
            before_load = reg.estimates().to_vec();
            plant.c = 0.5; // load change
        }
        let u = reg.control(w, y).unwrap();
        assert!(!reg.health().contains(Health::FALLBACK) || t < 100, "fallback at {t}");
        reg.applied(u);
        y = plant.step(u).0;
        if (400..600).contains(&t) || t >= 1000 {
            tail.push(y);
        }
    }
    let mean = tail.iter().sum::<f64>() / tail.len() as f64;
    approx::assert_abs_diff_eq!(mean, w, epsilon = 0.01);
    // identified in closed loop before the (unmodelled) load change
    for (e, t) in before_load.iter().zip([a[0], a[1], b[0], b[1]]) {
        approx::assert_abs_diff_eq!(*e, t, epsilon = 0.1);
    }
}

/// ρ_crit in closed loop: on a non-minimum-phase plant (zeros at −2 and
/// 0.5 ± 0.5j) the exact-model GMV loop with a fixed u* is unstable at half
/// the lower end of the ρ_crit bracket and stable at twice ρ_crit.
#[test]
fn rho_crit_separates_unstable_from_stable_loops() {
    let a = [-0.9];
    // B = (1 + 2 q⁻¹)(1 − q⁻¹ + 0.5 q⁻²) = 1 + q⁻¹ − 1.5 q⁻² + q⁻³
    let b = [1.0, 1.0, -1.5, 1.0];
    let orders = ArxOrders::new(1, 4, 1).unwrap();
    let theta = [a[0], b[0], b[1], b[2], b[3]];
    let rc = rho_crit(&ArxParameters::new(orders, &theta).unwrap(), &RhoCritOptions::default()).unwrap();
    let (lower, value) = match rc {
        RhoCrit::Finite { lower, value, .. } => (lower, value),
        other => panic!("expected a finite ρ_crit, got {other:?}"),
    };
    assert!(value > 0.0);
    let peak_input = |rho: f64| {
        let est = Rls::builder(5).initial_parameters(&theta).build().unwrap();
        let law = Gmv::builder().control_penalty(rho).u_star(UStar::Fixed(0.0)).build().unwrap();
        let mut reg = SelfTuningRegulator::builder(orders, est, law).build().unwrap();
        reg.set_adaptation(false);
        let mut plant = ArxSim::new(&a, &b, 1, 0.1, 11);
        let mut y = 0.0;
        let mut peak: f64 = 0.0;
        for t in 0..3000 {
            let u = reg.control(0.0, y).unwrap();
            reg.applied(u);
            y = plant.step(u).0;
            if t > 2000 {
                peak = peak.max(u.abs());
            }
        }
        peak
    };
    let unstable = peak_input(lower * 0.5);
    let stable = peak_input(value * 2.0);
    assert!(stable < 5.0, "peak input {stable} above ρ_crit");
    assert!(unstable > 100.0 * stable, "peak input {unstable} below ρ_crit vs {stable}");
}
