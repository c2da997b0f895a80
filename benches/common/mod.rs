//! What the benches' paired modes share: workloads interleaved round by round
//! in a rotating order, and medians of the per-round ratios.
//!
//! Criterion times one bench after the other; on a shared machine the load
//! changes between them by more than the difference measured. A paired mode
//! times every workload once per round (a wall clock around a batch), the
//! first workload of a round rotating, so that a change of load or clock
//! hits all workloads of the round alike; the ratio of two workloads is then
//! the median over the rounds of the ratio within a round.

/// Times `workloads` workloads over `rounds + 1` rounds, workload `k` by
/// `time(k)` (its time per call, any unit), round `r` starting with workload
/// `r mod workloads`; round 0 is discarded (warm-up). `out[k][r]` is workload
/// `k`'s time in round `r + 1`.
pub fn interleave(
    rounds: usize,
    workloads: usize,
    mut time: impl FnMut(usize) -> f64,
) -> Vec<Vec<f64>> {
    let mut t = vec![Vec::with_capacity(rounds); workloads];
    for r in 0..=rounds {
        for i in 0..workloads {
            let k = (r + i) % workloads;
            let ns = time(k);
            if r > 0 {
                t[k].push(ns);
            }
        }
    }
    t
}

/// The median of `v` (the upper one of an even count).
///
/// # Panics
///
/// If `v` is empty.
pub fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The median over the rounds of `a[r] / b[r]`.
pub fn median_ratio(a: &[f64], b: &[f64]) -> f64 {
    median(&a.iter().zip(b).map(|(x, y)| x / y).collect::<Vec<_>>())
}
