//! Cross-checks of the Schur–Cohn test the supervisor uses,
//! [`selftune_kernels::schur_cohn::is_schur_stable`] (one test for the closed loop and
//! Ĉ), against the roots of polynomials built from known roots.

#[cfg(test)]
mod tests {
    use selftune_kernels::schur_cohn::{is_schur_stable as schur_stable, MAX_DEGREE};

    /// The coefficients (in q⁻¹) of Π (1 − r_i q⁻¹) times a gain.
    fn from_roots(gain: f64, roots: &[f64], pairs: &[(f64, f64)]) -> Vec<f64> {
        let mut p = vec![gain];
        let mul = |p: &mut Vec<f64>, f: &[f64]| {
            let mut out = vec![0.0; p.len() + f.len() - 1];
            for (i, a) in p.iter().enumerate() {
                for (j, b) in f.iter().enumerate() {
                    out[i + j] += a * b;
                }
            }
            *p = out;
        };
        for &r in roots {
            mul(&mut p, &[1.0, -r]);
        }
        // A complex pair ρe^{±iφ}: 1 − 2ρcosφ q⁻¹ + ρ² q⁻².
        for &(rho, phi) in pairs {
            mul(&mut p, &[1.0, -2.0 * rho * phi.cos(), rho * rho]);
        }
        p
    }

    /// Against the roots the polynomial was built from (an independent
    /// reference): stable iff the largest modulus is below the radius.
    #[test]
    fn agrees_with_the_roots_it_was_built_from() {
        let mut seed = 0x2545_F491_4F6C_DD1D_u64;
        let mut uniform = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut disagreements = 0;
        for case in 0..4000 {
            let n_real = case % 5;
            let n_pairs = (case / 5) % 3;
            let roots: Vec<f64> = (0..n_real).map(|_| 2.4 * uniform() - 1.2).collect();
            let pairs: Vec<(f64, f64)> = (0..n_pairs)
                .map(|_| (1.2 * uniform(), std::f64::consts::PI * uniform()))
                .collect();
            let radius = 0.5 + 0.6 * uniform();
            let largest = roots
                .iter()
                .map(|r| r.abs())
                .chain(pairs.iter().map(|p| p.0))
                .fold(0.0, f64::max);
            // Skip a root within 1e-6 of the circle (decided by rounding).
            if (largest - radius).abs() < 1e-6 {
                continue;
            }
            let p = from_roots(0.5 + uniform(), &roots, &pairs);
            if schur_stable(&p, radius) != (largest < radius) {
                disagreements += 1;
            }
        }
        assert_eq!(disagreements, 0);
    }

    #[test]
    fn degenerate_polynomials_are_not_vouched_for() {
        assert!(schur_stable(&[2.0], 1.0));
        assert!(!schur_stable(&[0.0, 1.0], 1.0));
        assert!(!schur_stable(&[1.0, f64::NAN], 1.0));
        assert!(!schur_stable(&[1.0, 0.5], 0.0));
        // A root on the circle is not inside it.
        assert!(!schur_stable(&[1.0, -1.0], 1.0));
        assert!(!schur_stable(&vec![1.0; MAX_DEGREE + 1], 1.0));
    }
}
