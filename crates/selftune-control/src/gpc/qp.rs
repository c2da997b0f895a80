//! A small dense primal active-set solver for the strictly convex QP
//!
//! ```text
//! minimize ½ xᵀ H x + cᵀ x   subject to   A x ≤ b
//! ```
//!
//! with `H` symmetric positive definite (`n × n`, a handful of variables) and
//! `m` linear inequality constraints, from a feasible starting point
//! (Nocedal & Wright, *Numerical Optimization*, 2nd ed., Algorithm 16.3). Each
//! iteration solves the equality-constrained subproblem on the working set by
//! its KKT system (Gaussian elimination with partial pivoting over
//! preallocated storage); a constraint enters the working set when it blocks a
//! step, and the one with the most negative multiplier leaves at a stationary
//! point. A step that moves only adds constraints whose normal is independent
//! of the working set's, so the KKT matrix stays nonsingular.
//!
//! Used by [`Gpc`](super::Gpc) over its `N_u` moves; tested against brute-force
//! enumeration of the active sets (`crates/selftune-control/tests/gpc.rs`).

use alloc::vec;
use alloc::vec::Vec;
use selftune_core::Scalar;

/// Why the active-set iteration stopped without a KKT point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum QpStop {
    /// The KKT matrix of a working set was singular.
    Singular,
    /// The iteration limit was reached (degenerate cycling); `x` is feasible.
    IterationLimit,
}

/// Preallocated workspace for `n` variables and at most `m` constraints.
#[derive(Debug, Clone)]
pub(crate) struct ActiveSetQp<T> {
    n: usize,
    m: usize,
    /// Working set: constraint indices, at most `n` of them.
    working: Vec<usize>,
    in_working: Vec<bool>,
    /// The KKT matrix `(n + w) × (n + w + 1)`, row-major, augmented.
    kkt: Vec<T>,
    /// The step and the multipliers.
    sol: Vec<T>,
    /// `H x + c`.
    grad: Vec<T>,
}

impl<T: Scalar> ActiveSetQp<T> {
    /// A workspace for `n` variables and `m` constraints.
    pub(crate) fn new(n: usize, m: usize) -> Self {
        let k = 2 * n;
        Self {
            n,
            m,
            working: Vec::with_capacity(n),
            in_working: vec![false; m],
            kkt: vec![T::zero(); k * (k + 1)],
            sol: vec![T::zero(); k],
            grad: vec![T::zero(); n],
        }
    }

    /// Solves from the feasible `x` (overwritten with the solution). `h` is
    /// `n × n` row-major, `a` is `m × n` row-major. Returns the number of
    /// iterations.
    ///
    /// # Panics
    ///
    /// On a size mismatch (`debug_assert`).
    pub(crate) fn solve(
        &mut self,
        h: &[T],
        c: &[T],
        a: &[T],
        b: &[T],
        x: &mut [T],
    ) -> Result<usize, QpStop> {
        let (n, m) = (self.n, self.m);
        debug_assert!(h.len() == n * n && c.len() == n && x.len() == n);
        debug_assert!(a.len() == m * n && b.len() == m);
        self.working.clear();
        self.in_working.fill(false);
        let scale = h
            .iter()
            .chain(a)
            .fold(T::zero(), |s, &v| s.max(v.abs()))
            .max(T::min_positive_value());
        let tol = T::epsilon() * from(1e3) * scale;
        let max_iter = 10 * (n + m) + 10;
        for iter in 0..max_iter {
            // gradient H x + c
            for i in 0..n {
                self.grad[i] = (0..n).fold(c[i], |s, j| s + h[i * n + j] * x[j]);
            }
            self.kkt_solve(h, a)?;
            let p = &self.sol[..n];
            let pnorm = p.iter().fold(T::zero(), |s, &v| s.max(v.abs()));
            let xnorm = x.iter().fold(T::one(), |s, &v| s.max(v.abs()));
            // With `n` (independent) constraints in the working set `x` is a
            // vertex and the step is zero by construction: what the solve
            // returns there is rounding, which the relative test below can
            // miss on an ill-conditioned KKT matrix (then the iteration took
            // rounding-sized steps until its limit and stopped short of the
            // optimum).
            if pnorm <= T::epsilon() * from(64.0) * xnorm || self.working.len() == n {
                // stationary on the working set: check the multipliers
                if self.drop_most_negative_multiplier(tol) {
                    continue;
                }
                return Ok(iter);
            }
            // the longest feasible step along p, up to 1
            let (alpha, blocking) = self.longest_step(a, b, x);
            let p = &self.sol[..n];
            for (xi, &pi) in x.iter_mut().zip(p) {
                *xi = *xi + alpha * pi;
            }
            if blocking != usize::MAX && self.working.len() < n {
                self.working.push(blocking);
                self.in_working[blocking] = true;
            }
        }
        Err(QpStop::IterationLimit)
    }

    /// At a stationary point of the working set: removes the constraint of
    /// the most negative multiplier `μ_k < −tol` (true), or none when every
    /// multiplier is non-negative to `tol` (false: `x` is optimal).
    fn drop_most_negative_multiplier(&mut self, tol: T) -> bool {
        let n = self.n;
        let mut worst = (T::zero(), usize::MAX);
        for k in 0..self.working.len() {
            let mu = self.sol[n + k];
            if mu < worst.0 {
                worst = (mu, k);
            }
        }
        if worst.1 == usize::MAX || -worst.0 <= tol {
            return false;
        }
        let leaving = self.working.remove(worst.1);
        self.in_working[leaving] = false;
        true
    }

    /// The longest feasible step `α ≤ 1` along `p = sol[..n]` from `x`, and
    /// the constraint that blocks it (`usize::MAX` for none).
    fn longest_step(&self, a: &[T], b: &[T], x: &[T]) -> (T, usize) {
        let (n, m) = (self.n, self.m);
        let p = &self.sol[..n];
        let mut alpha = T::one();
        let mut blocking = usize::MAX;
        for i in 0..m {
            if self.in_working[i] {
                continue;
            }
            let row = &a[i * n..(i + 1) * n];
            let ap = row.iter().zip(p).fold(T::zero(), |s, (&r, &v)| s + r * v);
            if ap > T::zero() {
                let ax = row
                    .iter()
                    .zip(x.iter())
                    .fold(T::zero(), |s, (&r, &v)| s + r * v);
                let room = (b[i] - ax).max(T::zero());
                let t = room / ap;
                if t < alpha {
                    alpha = t;
                    blocking = i;
                }
            }
        }
        (alpha, blocking)
    }

    /// Solves `[H Aᵀ_W; A_W 0] [p; μ] = [−(Hx + c); 0]` into `sol`.
    fn kkt_solve(&mut self, h: &[T], a: &[T]) -> Result<(), QpStop> {
        let n = self.n;
        let w = self.working.len();
        let k = n + w;
        let cols = k + 1;
        let kkt = &mut self.kkt[..k * cols];
        kkt.fill(T::zero());
        for i in 0..n {
            kkt[i * cols..i * cols + n].copy_from_slice(&h[i * n..(i + 1) * n]);
            kkt[i * cols + k] = -self.grad[i];
        }
        for (r, &ci) in self.working.iter().enumerate() {
            let row = &a[ci * n..(ci + 1) * n];
            for j in 0..n {
                kkt[(n + r) * cols + j] = row[j];
                kkt[j * cols + n + r] = row[j];
            }
        }
        gauss_solve(kkt, k, &mut self.sol[..k])
    }
}

/// Gaussian elimination with partial pivoting on the augmented `k × (k + 1)`
/// row-major matrix; the solution goes to `out`.
fn gauss_solve<T: Scalar>(m: &mut [T], k: usize, out: &mut [T]) -> Result<(), QpStop> {
    let cols = k + 1;
    let scale = m.iter().fold(T::zero(), |s, &v| s.max(v.abs()));
    let tiny = scale * T::epsilon() * from(16.0);
    for col in 0..k {
        let mut piv = col;
        for r in col + 1..k {
            if m[r * cols + col].abs() > m[piv * cols + col].abs() {
                piv = r;
            }
        }
        let pivot = m[piv * cols + col].abs();
        if pivot.is_nan() || pivot <= tiny {
            return Err(QpStop::Singular);
        }
        if piv != col {
            for j in 0..cols {
                m.swap(col * cols + j, piv * cols + j);
            }
        }
        let d = m[col * cols + col];
        for r in col + 1..k {
            let f = m[r * cols + col] / d;
            if f != T::zero() {
                for j in col..cols {
                    let v = m[col * cols + j];
                    m[r * cols + j] = m[r * cols + j] - f * v;
                }
            }
        }
    }
    for r in (0..k).rev() {
        let s = (r + 1..k).fold(m[r * cols + k], |s, j| s - m[r * cols + j] * out[j]);
        out[r] = s / m[r * cols + r];
    }
    Ok(())
}

#[inline]
fn from<T: Scalar>(v: f64) -> T {
    T::from(v).unwrap_or_else(T::one)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::linalg::solvers::Solve;

    #[test]
    fn a_box_constrained_quadratic() {
        // min (x0 − 2)² + (x1 + 3)², |x| ≤ 1 ⇒ x = (1, −1)
        let h = [2.0, 0.0, 0.0, 2.0];
        let c = [-4.0, 6.0];
        let a = [1.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, -1.0];
        let b = [1.0; 4];
        let mut qp = ActiveSetQp::new(2, 4);
        let mut x = [0.0f64, 0.0];
        qp.solve(&h, &c, &a, &b, &mut x).unwrap();
        assert!(
            (x[0] - 1.0).abs() < 1e-14 && (x[1] + 1.0).abs() < 1e-14,
            "{x:?}"
        );
    }

    /// The KKT point by brute force: every working set of at most `n`
    /// constraints, its equality-constrained QP solved by faer's LU, kept if
    /// primal and dual feasible; the convex QP's minimizer is the feasible
    /// KKT point of least cost.
    fn brute_force(n: usize, h: &[f64], c: &[f64], a: &[f64], b: &[f64]) -> Vec<f64> {
        let m = b.len();
        let mut best: Option<(f64, Vec<f64>)> = None;
        for mask in 0u32..(1 << m) {
            let set: Vec<usize> = (0..m).filter(|i| mask & (1 << i) != 0).collect();
            if set.len() > n {
                continue;
            }
            let k = n + set.len();
            let kkt = faer::Mat::<f64>::from_fn(k, k, |i, j| match (i < n, j < n) {
                (true, true) => h[i * n + j],
                (true, false) => a[set[j - n] * n + i],
                (false, true) => a[set[i - n] * n + j],
                (false, false) => 0.0,
            });
            let rhs =
                faer::Mat::<f64>::from_fn(k, 1, |i, _| if i < n { -c[i] } else { b[set[i - n]] });
            let svals = kkt.singular_values().unwrap();
            if svals[k - 1] < 1e-10 * svals[0] {
                continue;
            }
            let sol = kkt.full_piv_lu().solve(&rhs);
            let x: Vec<f64> = (0..n).map(|i| sol[(i, 0)]).collect();
            let primal = (0..m).all(|i| {
                let ax: f64 = (0..n).map(|j| a[i * n + j] * x[j]).sum();
                ax <= b[i] + 1e-9
            });
            let dual = (n..k).all(|i| sol[(i, 0)] >= -1e-9);
            if primal && dual {
                let cost: f64 = (0..n)
                    .map(|i| {
                        0.5 * x[i] * (0..n).map(|j| h[i * n + j] * x[j]).sum::<f64>() + c[i] * x[i]
                    })
                    .sum();
                if best.as_ref().is_none_or(|(bc, _)| cost < *bc) {
                    best = Some((cost, x));
                }
            }
        }
        best.expect("a feasible KKT point").1
    }

    #[test]
    fn the_active_set_solution_is_the_brute_force_kkt_point() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(16);
        let mut active_total = 0;
        for case in 0..400 {
            let n = 1 + case % 4;
            let m = 2 * n + rng.random_range(0..=2);
            // H = LLᵀ + 0.1 I, random; constraints with b ≥ 0 (x = 0 feasible)
            let l: Vec<f64> = (0..n * n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut h = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    h[i * n + j] = (0..n).map(|k| l[i * n + k] * l[j * n + k]).sum::<f64>()
                        + if i == j { 0.1 } else { 0.0 };
                }
            }
            let c: Vec<f64> = (0..n).map(|_| rng.random_range(-5.0..5.0)).collect();
            let a: Vec<f64> = (0..m * n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let b: Vec<f64> = (0..m).map(|_| rng.random_range(0.0..1.0)).collect();
            let mut qp = ActiveSetQp::new(n, m);
            let mut x = vec![0.0; n];
            qp.solve(&h, &c, &a, &b, &mut x).unwrap();
            let want = brute_force(n, &h, &c, &a, &b);
            active_total += (0..m)
                .filter(|&i| {
                    ((0..n).map(|j| a[i * n + j] * want[j]).sum::<f64>() - b[i]).abs() < 1e-9
                })
                .count();
            for (g, w) in x.iter().zip(&want) {
                assert!(
                    (g - w).abs() < 1e-8 * (1.0 + w.abs()),
                    "case {case}: {x:?} vs {want:?}"
                );
            }
        }
        // the cases do exercise the constraints
        assert!(
            active_total > 300,
            "{active_total} active constraints in all"
        );
    }
}
