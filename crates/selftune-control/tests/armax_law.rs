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
