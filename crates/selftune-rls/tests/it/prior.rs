//! One prior (`λ`, `θ₀`, `P₀`) for every estimator builder (issue 25 §4):
//! each builder's prior setters reach the estimator it builds, and a bad
//! prior is refused by every builder with the same error and message — the
//! documented ones, written out here, not taken from one builder to compare
//! the others with.

use selftune_core::{ArxOrders, Covariance, Estimator, Forgetting};
use selftune_rls::{
    Bj, BjOrders, BuildError, Els, KalmanEstimator, Oe, OeOrders, Rls, Rml, UdRls, WindowRls,
};

/// ARMAX(1, 1, 1, 1): `θ = [a1, b0, c1]`, three parameters.
fn armax() -> ArxOrders {
    ArxOrders::armax(1, 1, 1, 1).unwrap()
}
/// Output error `nb = nf = nk = 1`: two parameters.
fn oe() -> OeOrders {
    OeOrders::siso(1, 1, 1).unwrap()
}
/// Box–Jenkins with every order 1: four parameters.
fn bj() -> BjOrders {
    BjOrders::siso(1, 1, 1, 1, 1).unwrap()
}

/// `(name, (n, $body))` for every builder with a forgetting factor, `$b`
/// its fresh builder and `$n` its number of parameters.
macro_rules! with_forgetting {
    (|$b:ident, $n:ident| $body:expr) => {
        vec![
            ("rls", {
                let $n = 2;
                let $b = Rls::<f64>::builder($n);
                ($n, $body)
            }),
            ("ud", {
                let $n = 2;
                let $b = UdRls::<f64>::builder($n);
                ($n, $body)
            }),
            ("els", {
                let $n = 3;
                let $b = Els::<f64>::builder(armax());
                ($n, $body)
            }),
            ("rml", {
                let $n = 3;
                let $b = Rml::<f64>::builder(armax());
                ($n, $body)
            }),
            ("oe", {
                let $n = 2;
                let $b = Oe::<f64>::builder(oe());
                ($n, $body)
            }),
            ("bj", {
                let $n = 4;
                let $b = Bj::<f64>::builder(bj());
                ($n, $body)
            }),
        ]
    };
}

/// The same with `P₀`: the builders above and the Kalman filter's.
macro_rules! with_covariance {
    (|$b:ident, $n:ident| $body:expr) => {{
        let mut all = with_forgetting!(|$b, $n| $body);
        all.push(("kalman", {
            let $n = 2;
            let $b = KalmanEstimator::<f64>::builder($n);
            ($n, $body)
        }));
        all
    }};
}

/// The same with `θ₀`: the builders above and the sliding window's.
macro_rules! with_theta0 {
    (|$b:ident, $n:ident| $body:expr) => {{
        let mut all = with_covariance!(|$b, $n| $body);
        all.push(("window", {
            let $n = 2;
            let $b = WindowRls::<f64>::builder($n);
            ($n, $body)
        }));
        all
    }};
}

/// Asserts the error and its message, naming the builder.
fn refused(name: &str, got: Result<(), BuildError>, want: BuildError, message: &str) {
    let err = got.expect_err(name);
    assert_eq!(err, want, "{name}");
    assert_eq!(err.to_string(), message, "{name}");
}

#[test]
fn every_builder_refuses_a_bad_forgetting_factor_alike() {
    for (name, (_, r)) in with_forgetting!(|b, n| b.forgetting_factor(1.5).build().map(drop)) {
        let want = BuildError::InvalidForgettingFactor { value: 1.5 };
        refused(
            name,
            r,
            want,
            "the forgetting factor must lie in (0, 1], got 1.5",
        );
    }
    for (name, (_, r)) in
        with_forgetting!(|b, n| b.forgetting_time_constant(1.0, 0.5).build().map(drop))
    {
        let want = BuildError::InvalidTimeConstant {
            sample_time: 1.0,
            time_constant: 0.5,
        };
        let message = "invalid time constant: Ts = 1, tau = 0.5 (need 0 < Ts < tau)";
        refused(name, r, want, message);
    }
}

#[test]
fn every_builder_refuses_a_bad_initial_estimate_alike() {
    for (name, (n, r)) in with_theta0!(|b, n| b.initial_parameters(&[0.5]).build().map(drop)) {
        let want = BuildError::LengthMismatch {
            field: "initial_parameters",
            expected: n,
            found: 1,
        };
        let message = format!("`initial_parameters` has length 1, expected {n}");
        refused(name, r, want, &message);
    }
    for (name, (_, r)) in with_theta0!(|b, n| {
        let mut t0 = vec![0.0; n];
        t0[n - 1] = f64::NAN;
        b.initial_parameters(&t0).build().map(drop)
    }) {
        let want = BuildError::NonFinite {
            field: "initial_parameters",
        };
        refused(name, r, want, "`initial_parameters` must be finite");
    }
    // `a` of length 2 for na = 1: refused whatever the estimator's n
    for (name, (_, r)) in with_theta0!(|b, n| {
        let orders = ArxOrders::new(1, 1, 1).unwrap();
        b.initial_polynomials(orders, &[0.1, 0.2], &[&[1.0]], &[])
            .build()
            .map(drop)
    }) {
        let want = BuildError::LengthMismatch {
            field: "a",
            expected: 1,
            found: 2,
        };
        refused(name, r, want, "`a` has length 2, expected 1");
    }
}

#[test]
fn every_builder_refuses_a_bad_initial_covariance_alike() {
    for (name, (_, r)) in
        with_covariance!(|b, n| b.initial_covariance_scalar(-1.0).build().map(drop))
    {
        let want = BuildError::NotPositiveDefinite {
            field: "initial_covariance",
        };
        refused(
            name,
            r,
            want,
            "`initial_covariance` must be symmetric positive definite",
        );
    }
    for (name, (n, r)) in
        with_covariance!(|b, n| b.initial_covariance_diagonal(&[1.0]).build().map(drop))
    {
        let want = BuildError::LengthMismatch {
            field: "initial_covariance",
            expected: n,
            found: 1,
        };
        let message = format!("`initial_covariance` has length 1, expected {n}");
        refused(name, r, want, &message);
    }
    // symmetric, eigenvalues 1 ± 2 (one negative) on the leading 2 × 2, I below
    for (name, (_, r)) in with_covariance!(|b, n| {
        let mut p0 = vec![0.0; n * n];
        for i in 0..n {
            p0[i * n + i] = 1.0;
        }
        (p0[1], p0[n]) = (2.0, 2.0);
        b.initial_covariance(&p0).build().map(drop)
    }) {
        let want = BuildError::NotPositiveDefinite {
            field: "initial_covariance",
        };
        refused(
            name,
            r,
            want,
            "`initial_covariance` must be symmetric positive definite",
        );
    }
}

/// `P` of a fresh estimator, row-major.
fn covariance<E: Covariance<f64>>(est: &E, n: usize) -> Vec<f64> {
    let mut out = vec![0.0; n * n];
    est.covariance(&mut out);
    out
}

/// `diag(1, 2, …, n)` as the diagonal's entries.
fn diagonal(n: usize) -> Vec<f64> {
    (1..=n).map(|i| i as f64).collect()
}

/// A full SPD `P₀`: 3 on the diagonal, 1 at (0, 1) and (1, 0).
fn full(n: usize) -> Vec<f64> {
    let mut p = vec![0.0; n * n];
    for i in 0..n {
        p[i * n + i] = 3.0;
    }
    (p[1], p[n]) = (1.0, 1.0);
    p
}

/// `θ₀ = [0.1, 0.2, …]`, one entry per parameter.
fn theta0(n: usize) -> Vec<f64> {
    (1..=n).map(|i| 0.1 * i as f64).collect()
}

#[test]
fn every_builders_prior_setters_reach_the_estimator() {
    // λ and θ₀: the estimator reports what was set
    for (name, (n, (lambda, theta))) in with_forgetting!(|b, n| {
        let est = b
            .forgetting_factor(0.9)
            .initial_parameters(&theta0(n))
            .build()
            .unwrap();
        (
            Forgetting::forgetting_factor(&est),
            est.parameters().to_vec(),
        )
    }) {
        assert_eq!(lambda, 0.9, "{name}");
        assert_eq!(theta, theta0(n), "{name}");
    }
    // λ from a time constant: 1 − Ts/τ = 1 − 0.01/2 = 0.995
    for (name, (_, lambda)) in with_forgetting!(|b, n| {
        let est = b.forgetting_time_constant(0.01, 2.0).build().unwrap();
        Forgetting::forgetting_factor(&est)
    }) {
        assert!((lambda - 0.995).abs() < 1e-15, "{name}: {lambda}");
    }
    // P₀ = α·I, diag(d) and full: the covariance before any update
    for (name, (n, got)) in with_covariance!(|b, n| {
        let fresh = || b.clone();
        [
            covariance(&fresh().initial_covariance_scalar(2.0).build().unwrap(), n),
            covariance(
                &fresh()
                    .initial_covariance_diagonal(&diagonal(n))
                    .build()
                    .unwrap(),
                n,
            ),
            covariance(&fresh().initial_covariance(&full(n)).build().unwrap(), n),
        ]
    }) {
        let scalar: Vec<f64> = (0..n * n)
            .map(|k| if k % (n + 1) == 0 { 2.0 } else { 0.0 })
            .collect();
        let diag: Vec<f64> = (0..n * n)
            .map(|k| {
                if k % (n + 1) == 0 {
                    (k / (n + 1) + 1) as f64
                } else {
                    0.0
                }
            })
            .collect();
        for (got, want) in got.iter().zip([scalar, diag, full(n)]) {
            for (g, w) in got.iter().zip(&want) {
                assert!((g - w).abs() < 1e-12, "{name}: {got:?} vs {want:?}");
            }
        }
    }
    // θ₀ of the Kalman filter and the window (the estimate before any fit)
    let k = KalmanEstimator::<f64>::builder(2)
        .initial_parameters(&theta0(2))
        .build()
        .unwrap();
    assert_eq!(k.parameters(), theta0(2));
    let w = WindowRls::<f64>::builder(2)
        .initial_parameters(&theta0(2))
        .build()
        .unwrap();
    assert_eq!(w.parameters(), theta0(2));
}
