//! The GMV law's unit tests.

use super::*;
use selftune_core::ArxParameters;

fn setup(orders: ArxOrders) -> DesignSetup<f64> {
    DesignSetup::absolute(orders)
}

/// The short ARMAX path (`Ĉ`'s three sums and the shift of `z` behind
/// one jump, `z` in the fixed array) against the loop bodies of the
/// `Long` path (`kernel::dot`, `copy_within`, `z` in the `Vec`), bit for
/// bit, step after step — also across steps whose histories are too
/// short for `Ĉ` (the fallback, and whether `z` recorded the step, must
/// agree, or every later step differs).
#[test]
fn short_armax_path_equals_the_loop_path_bit_for_bit() {
    let wave = |k: usize, f: f64| (k as f64 * f).sin() * 3.0 + 0.1 * k as f64;
    for (na, nb, nc) in [(1, 1, 1), (2, 3, 2), (4, 5, 2), (3, 2, 5), (1, 2, 8)] {
        for constant in [false, true] {
            for strategy in [
                UStar::Model,
                UStar::Fixed(0.5),
                UStar::LowPass { smoothing: 0.3 },
            ] {
                let o = ArxOrders::armax(na, nb, nc, 1)
                    .unwrap()
                    .with_constant(constant);
                let mut short = Gmv::builder()
                    .control_penalty(0.2)
                    .u_star(strategy)
                    .build()
                    .unwrap();
                short.start(&setup(o)).unwrap();
                assert_eq!(short.path, Path::ShortWithC);
                let mut long = short.clone();
                let n = o.n_parameters();
                for k in 0..40 {
                    let theta: Vec<f64> = (0..n)
                        .map(|i| 0.3 * wave(k + 3 * i, 0.7) / (1.0 + i as f64))
                        .collect();
                    let y: Vec<f64> = (0..9).map(|i| wave(k + i, 1.3)).collect();
                    let v: Vec<f64> = (0..9).map(|i| wave(k + i, 0.9)).collect();
                    // every 7th step a `y` too short for `Ĉ` (not for `Â`),
                    // every 11th a `v` too short for `Ĉ`
                    let ny = if k % 7 == 3 && nc > na { na } else { 9 };
                    let nv = if k % 11 == 5 && nc > nb { nb - 1 } else { 9 };
                    let x = DesignInput {
                        model: ArxParameters::new(o, &theta).unwrap(),
                        outputs: &y[..ny],
                        inputs: &v[..nv],
                        reference: wave(k, 0.2),
                        measured: &[],
                    };
                    let a = short.compute(&x);
                    let b = long.compute_nk1(Long(na), Long(nb), Long(nc), &x);
                    let bits = |a: Action<f64>| {
                        (
                            a.input.map(f64::to_bits),
                            a.u_star.map(f64::to_bits),
                            a.fallback,
                        )
                    };
                    assert_eq!(bits(a), bits(b), "({na}, {nb}, {nc}) step {k}");
                    let applied = a.input.unwrap_or(0.0);
                    short.applied(applied);
                    long.applied(applied);
                }
            }
        }
    }
}

#[test]
fn rejects_bad_configuration() {
    assert!(Gmv::<f64>::builder()
        .control_penalty(f64::NAN)
        .build()
        .is_err());
    assert!(Gmv::builder()
        .u_star(UStar::LowPass { smoothing: 0.0 })
        .build()
        .is_err());
    assert!(Gmv::<f64>::builder().min_gain(0.0).build().is_err());
}

#[test]
fn small_gain_falls_back_instead_of_dividing() {
    let o = ArxOrders::new(1, 1, 1).unwrap();
    let mut law = Gmv::minimum_variance();
    law.start(&setup(o)).unwrap();
    let theta = [-0.5, 1e-12];
    let x = DesignInput {
        model: ArxParameters::new(o, &theta).unwrap(),
        outputs: &[1.0],
        inputs: &[0.0],
        reference: 1.0,
        measured: &[],
    };
    let act = law.compute(&x);
    assert_eq!(act.input, None);
    assert_eq!(act.fallback, Some(FallbackReason::SmallGain));
}

#[test]
fn unstarted_law_falls_back() {
    let o = ArxOrders::new(1, 1, 1).unwrap();
    let mut law = Gmv::minimum_variance();
    let theta = [-0.5, 1.0];
    let x = DesignInput {
        model: ArxParameters::new(o, &theta).unwrap(),
        outputs: &[1.0],
        inputs: &[0.0],
        reference: 1.0,
        measured: &[],
    };
    assert_eq!(law.compute(&x).fallback, Some(FallbackReason::NotStarted));
}

#[test]
fn delayed_law_sets_the_d_step_prediction_to_the_reference() {
    // A y = q^{-2} B u; simulate with the law, ρ = 0: y_{t+2} = w exactly.
    let o = ArxOrders::new(2, 2, 2).unwrap();
    let theta = [-1.2, 0.35, 1.0, 0.4];
    let mut law = Gmv::minimum_variance();
    law.start(&setup(o)).unwrap();
    let (mut y, mut u) = (vec![0.0; 3], vec![0.0; 4]);
    let w = 2.0;
    let mut ys = Vec::new();
    for _t in 0..30 {
        // y_t from the model
        let yt = -theta[0] * y[0] - theta[1] * y[1] + theta[2] * u[1] + theta[3] * u[2];
        y.rotate_right(1);
        y[0] = yt;
        ys.push(yt);
        let x = DesignInput {
            model: ArxParameters::new(o, &theta).unwrap(),
            outputs: &y[..2],
            inputs: &u[..3],
            reference: w,
            measured: &[],
        };
        let ut = law.compute(&x).input.unwrap();
        u.rotate_right(1);
        u[0] = ut;
    }
    for yt in &ys[3..] {
        approx::assert_abs_diff_eq!(*yt, w, epsilon = 1e-9);
    }
}
