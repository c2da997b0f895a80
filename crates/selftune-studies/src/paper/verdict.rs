//! The verdict on Table I: every conclusion is computed from the runs and
//! printed beside the figures it rests on, and the seed's values (its
//! overshoots, spikes, ranks, penalties and forgetting factors) come from
//! [`TABLE_I`], not from the text. When the numbers say the other thing, the
//! other conclusion is printed.

use std::fmt::Write as _;

use selftune_sim::sweep::Summary;

use super::exec::{burst_threshold, score, CaseRuns, Scale};
use super::setup::{Config, Pair, TABLE_I};
use super::study::{best_pair, pair, Runs, StudyId, ORDER4_PAIRS};
use super::table::{summary_of, Metric};

/// A ranking from one realization per case counts as reproducible when one
/// penalty has the lowest ISE since closing on at least this share of seeds.
pub const REPRODUCIBLE_SHARE: f64 = 0.8;

/// The cases of the seed's fine ρ ranking (the first is compared with the
/// seed's best case).
pub const FINE: [&str; 3] = ["II", "III", "IV"];

fn f(v: Option<f64>, d: usize) -> String {
    v.map_or_else(|| "–".into(), |v| format!("{v:.d$}"))
}

fn median(v: impl IntoIterator<Item = f64>) -> Option<f64> {
    Summary::of(v.into_iter().map(Some)).median
}

/// `(min, max)` of the values (`(+∞, −∞)` when there are none).
fn range(v: impl IntoIterator<Item = f64>) -> (f64, f64) {
    v.into_iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        })
}

/// The seed's overshoots over Table I (V).
pub fn seed_overshoots() -> (f64, f64) {
    range(TABLE_I.iter().map(|p| p.seed.overshoot))
}

/// The seed's excitation spikes over Table I (V).
fn seed_spikes() -> (f64, f64) {
    range(TABLE_I.iter().filter_map(|p| p.seed.spike))
}

/// The forgetting factor of the seed's best case and of case V.
fn lambdas() -> (f64, f64) {
    (best_pair().lambda, pair("V").lambda)
}

/// The pairs at the best case's forgetting factor.
fn pairs_at(lambda: f64) -> Vec<&'static Pair> {
    TABLE_I.iter().filter(|p| p.lambda == lambda).collect()
}

/// `"I–IV"`: the first and last case name of `pairs`.
fn span(pairs: &[&Pair]) -> String {
    match pairs {
        [] => String::new(),
        [one] => one.case.to_string(),
        [first, .., last] => format!("{}–{}", first.case, last.case),
    }
}

/// Ranks by median ISE since the loop closed (1 = best; ties share a rank).
fn ranks(rows: &[&CaseRuns]) -> Vec<usize> {
    let med: Vec<f64> = rows
        .iter()
        .map(|r| median(r.outcomes.iter().map(score)).unwrap_or(f64::INFINITY))
        .collect();
    rank_of(&med)
}

fn rank_of<T: PartialOrd>(v: &[T]) -> Vec<usize> {
    v.iter()
        .map(|m| 1 + v.iter().filter(|o| *o < m).count())
        .collect()
}

/// For each seed, which of `rows` has the lowest ISE since closing: counts per row.
fn wins(rows: &[&CaseRuns]) -> Vec<usize> {
    let mut w = vec![0; rows.len()];
    let n = seeds(rows);
    for k in 0..n {
        let best = (0..rows.len())
            .min_by(|&a, &b| score(&rows[a].outcomes[k]).total_cmp(&score(&rows[b].outcomes[k])));
        if let Some(b) = best {
            w[b] += 1;
        }
    }
    w
}

fn seeds(rows: &[&CaseRuns]) -> usize {
    rows.iter().map(|r| r.outcomes.len()).min().unwrap_or(0)
}

fn peak(o: &super::exec::Outcome) -> f64 {
    Metric::PeakDeviation.get(o).unwrap_or(f64::NAN)
}

/// The median over seeds of `|peak a| − |peak b|`.
fn paired_peak_difference(a: &CaseRuns, b: &CaseRuns) -> Option<f64> {
    median(
        a.outcomes
            .iter()
            .zip(&b.outcomes)
            .map(|(x, y)| peak(x) - peak(y)),
    )
}

fn peak_iqr(x: &CaseRuns) -> Option<f64> {
    summary_of(&x.outcomes, Metric::PeakDeviation).iqr()
}

fn median_peak(x: &CaseRuns) -> Option<f64> {
    summary_of(&x.outcomes, Metric::PeakDeviation).median
}

/// Whether a difference exceeds a spread (both must exist).
fn beyond(diff: Option<f64>, spread: Option<f64>) -> bool {
    matches!((diff, spread), (Some(d), Some(q)) if d.abs() > q)
}

fn burst_share(rows: &[&CaseRuns]) -> (usize, usize) {
    (
        rows.iter().map(|x| x.bursts()).sum(),
        rows.iter().map(|x| x.outcomes.len()).sum(),
    )
}

fn share(part: usize, whole: usize) -> f64 {
    if whole == 0 {
        0.0
    } else {
        part as f64 / whole as f64
    }
}

/// One configuration's Table I in a line: magnitudes, bursts and the ranking check.
fn configuration(runs: &Runs, c: Config, ol: Scale, s: &mut String) {
    let rows: Vec<&CaseRuns> = TABLE_I
        .iter()
        .filter_map(|p| runs.table(c, p.case))
        .collect();
    let (lo, hi) = range(rows.iter().filter_map(|x| median_peak(x)));
    let (ulo, uhi) = range(
        rows.iter()
            .filter_map(|x| summary_of(&x.outcomes, Metric::MaxExcitation).median),
    );
    let name = |x: &CaseRuns| x.pair().map_or("", |p| p.case);
    let bursts: Vec<String> = rows
        .iter()
        .map(|x| format!("{} {}/{}", name(x), x.bursts(), x.outcomes.len()))
        .collect();
    let rk = ranks(&rows);
    let ours: Vec<String> = rows
        .iter()
        .zip(&rk)
        .map(|(x, k)| format!("{} → {k}", name(x)))
        .collect();
    let seed_rank: Vec<u8> = rows
        .iter()
        .filter_map(|x| x.pair().map(|p| p.seed_rank))
        .collect();
    let same = rk.iter().zip(&seed_rank).all(|(a, b)| *a == *b as usize);
    let seed_ranking: Vec<String> = TABLE_I
        .iter()
        .map(|p| format!("{} {}", p.case, p.seed_rank))
        .collect();
    let (olo, ohi) = seed_overshoots();
    let (slo, shi) = seed_spikes();
    let _ = writeln!(
        s,
        "- **{}** (Ts = {} ms): the median peak deviation after the torque step is {lo:.2}–{hi:.2} V over the {} pairs \
         (the seed: {olo:.0}–{ohi:.0} V; open loop: {:.2} V peak, {:.2} V steady), the median largest excitation voltage after the step \
         {ulo:.1}–{uhi:.1} V (the seed: spikes of {slo:.0}–{shi:.0} V). Bursts (|y − w| > {:.1} V after closing, a limit hit, or an early end): {}. \
         Our ranking by median ISE since closing: {} (the seed: {}) — {}.",
        c.label(),
        c.sample_time() * 1e3,
        number_word(rows.len()),
        ol.peak,
        ol.steady,
        burst_threshold(ol),
        bursts.join(", "),
        ours.join(", "),
        seed_ranking.join(", "),
        if same { "the same order" } else { "not the seed's order" }
    );
}

/// Small counts as words, as the report's prose writes them.
fn number_word(n: usize) -> String {
    const WORDS: [&str; 11] = [
        "zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten",
    ];
    WORDS
        .get(n)
        .map_or_else(|| n.to_string(), |w| (*w).to_string())
}

/// The seed's fine ranking at the best case's λ: wins per seed and the
/// paired difference against the seed-to-seed spread.
fn fine_ranking(runs: &Runs, s: &mut String) {
    let rows: Vec<&CaseRuns> = FINE
        .iter()
        .filter_map(|&n| runs.table(Config::Closest, n))
        .collect();
    let (Some(first), Some(best)) = (
        runs.table(Config::Closest, FINE[0]),
        runs.table(Config::Closest, best_pair().case),
    ) else {
        return;
    };
    if rows.len() != FINE.len() {
        return;
    }
    let w = wins(&rows);
    let pairs: Vec<&Pair> = FINE.iter().map(|&n| pair(n)).collect();
    let said: Vec<String> = pairs
        .iter()
        .map(|p| format!("{:.4} {}", p.rho, p.comment.to_lowercase()))
        .collect();
    let counts: Vec<String> = pairs
        .iter()
        .zip(&w)
        .enumerate()
        .map(|(i, (p, w))| {
            let rho = if i == 0 { "ρ = " } else { "" };
            format!("{} ({rho}{:.4}) {w} times", p.case, p.rho)
        })
        .collect();
    let diff = paired_peak_difference(first, best);
    let iqr = peak_iqr(best);
    let _ = writeln!(
        s,
        "- **The fine ρ ranking ({} at λ = {:.3})**, closest configuration: per seed, the lowest ISE \
         since closing goes to {} out of {}. The median paired difference of the peak deviation {} − {} is {} V against a \
         seed-to-seed interquartile range of {} V for {}: {} the spread between seeds.",
        said.join(", "),
        best_pair().lambda,
        counts.join(", "),
        seeds(&rows),
        FINE[0],
        best_pair().case,
        f(diff, 4),
        f(iqr, 4),
        best_pair().case,
        if beyond(diff, iqr) { "beyond" } else { "within" }
    );
}

/// The most frequent winner among penalties: its index, its wins, the seeds,
/// and whether it meets [`REPRODUCIBLE_SHARE`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Winner {
    /// The index of the most frequent winner.
    pub index: usize,
    /// Its wins.
    pub wins: usize,
    /// The seeds compared.
    pub seeds: usize,
    /// `wins / seeds ≥ REPRODUCIBLE_SHARE`.
    pub reproducible: bool,
}

/// The most frequent winner of `rows` (`None` without rows or seeds).
pub fn winner(rows: &[&CaseRuns]) -> Option<Winner> {
    let w = wins(rows);
    let n = seeds(rows);
    let (index, &wins) = w
        .iter()
        .enumerate()
        .max_by_key(|(i, w)| (**w, usize::MAX - i))?;
    (n > 0).then(|| Winner {
        index,
        wins,
        seeds: n,
        reproducible: share(wins, n) >= REPRODUCIBLE_SHARE,
    })
}

/// The penalties at case V's λ: wins, bursts and the reproducibility criterion.
fn low_lambda(runs: &Runs, s: &mut String) {
    let mut sens: Vec<&CaseRuns> = runs.study(StudyId::Sensitivity).iter().collect();
    if let Some(v) = runs.table(Config::Closest, "V") {
        sens.push(v);
    }
    sens.sort_by(|a, b| a.case.rho.total_cmp(&b.case.rho));
    let Some(top) = winner(&sens) else { return };
    let w = wins(&sens);
    let parts: Vec<String> = sens
        .iter()
        .zip(&w)
        .map(|(x, w)| {
            format!(
                "ρ = {}: best on {w} seeds, {} bursts",
                x.case.rho,
                x.bursts()
            )
        })
        .collect();
    let _ = writeln!(
        s,
        "- **At λ = {:.3}** (closest configuration) the same {} penalties give: {}. The most frequent winner, ρ = {}, has the \
         lowest ISE since closing on {} of {} seeds ({:.0} %); a ranking from one realization per case is reproducible when one \
         penalty wins on at least {:.0} % of the seeds. {}",
        lambdas().1,
        number_word(sens.len()),
        parts.join("; "),
        sens[top.index].case.rho,
        top.wins,
        top.seeds,
        100.0 * share(top.wins, top.seeds),
        100.0 * REPRODUCIBLE_SHARE,
        if top.reproducible {
            "The criterion is met: one realization per case would usually pick the same penalty."
        } else {
            "The criterion is not met: which penalty looks best changes with the noise realization, so a ranking from one \
             realization per case is not reproducible."
        }
    );
}

/// Order 4 against order 5 on one configuration and pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Comparison {
    /// Fewer bursts, or a median peak lower by more than order 5's interquartile range.
    Better,
    /// The same bursts and a median peak within order 5's interquartile range.
    AsGood,
    /// More bursts, or a median peak higher by more than order 5's interquartile range.
    Worse,
}

/// Compares order 4 (`o4`) with order 5 (`o5`) on the same configuration and pair.
pub fn compare_orders(o4: &CaseRuns, o5: &CaseRuns) -> Comparison {
    let (b4, b5) = (o4.bursts(), o5.bursts());
    if b4 != b5 {
        return if b4 < b5 {
            Comparison::Better
        } else {
            Comparison::Worse
        };
    }
    let (p4, p5) = (median_peak(o4), median_peak(o5));
    let d = match (p4, p5) {
        (Some(a), Some(b)) => Some(a - b),
        _ => None,
    };
    if !beyond(d, peak_iqr(o5)) {
        Comparison::AsGood
    } else if d.is_some_and(|d| d < 0.0) {
        Comparison::Better
    } else {
        Comparison::Worse
    }
}

/// What the order-4 comparisons say about the seed's "order 4 as good".
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OrderVerdict {
    /// As good or better in every comparison.
    Reproduces,
    /// As good or better exactly where order 5 bursts.
    WhereOrder5Bursts,
    /// Neither.
    DoesNotReproduce,
}

/// The verdict over the comparisons `(order 5 bursts, comparison)`.
pub fn order_verdict(cmp: &[(bool, Comparison)]) -> OrderVerdict {
    let ok = |c: Comparison| c != Comparison::Worse;
    if !cmp.is_empty() && cmp.iter().all(|&(_, c)| ok(c)) {
        OrderVerdict::Reproduces
    } else if cmp.iter().any(|&(b, _)| b) && cmp.iter().filter(|x| x.0).all(|&(_, c)| ok(c)) {
        OrderVerdict::WhereOrder5Bursts
    } else {
        OrderVerdict::DoesNotReproduce
    }
}

fn order4(runs: &Runs, s: &mut String) -> Option<OrderVerdict> {
    let mut parts = Vec::new();
    let mut cmp = Vec::new();
    for c in Config::ALL {
        for case in ORDER4_PAIRS {
            let (Some(o5), Some(o4)) = (runs.table(c, case), runs.case(StudyId::Order4, c, case))
            else {
                continue;
            };
            let k = compare_orders(o4, o5);
            cmp.push((o5.bursts() > 0, k));
            parts.push(format!(
                "{}, case {case} (λ = {:.3}): {}/{} against {}/{} bursts, median peak {} V against {} V — {}",
                c.label(),
                o5.case.lambda,
                o4.bursts(),
                o4.outcomes.len(),
                o5.bursts(),
                o5.outcomes.len(),
                f(median_peak(o4), 2),
                f(median_peak(o5), 2),
                match k {
                    Comparison::Better => "better".to_string(),
                    Comparison::AsGood => format!(
                        "as good (within order 5's interquartile range of {} V)",
                        f(peak_iqr(o5), 2)
                    ),
                    Comparison::Worse => "worse".to_string(),
                }
            ));
        }
    }
    if cmp.is_empty() {
        return None;
    }
    let v = order_verdict(&cmp);
    let good = cmp.iter().filter(|x| x.1 != Comparison::Worse).count();
    let _ = writeln!(
        s,
        "- **Order 4 (ARX(3,4,1)) against order 5 (ARX(4,5,1))** (the seed: order 4 as good; better: fewer bursts, or the same \
         bursts and a median peak lower by more than order 5's interquartile range): {}. Order 4 is as good or better in {good} of \
         {} comparisons: the seed's conclusion {}.",
        parts.join("; "),
        cmp.len(),
        match v {
            OrderVerdict::Reproduces => "reproduces",
            OrderVerdict::WhereOrder5Bursts => "reproduces only where order 5 bursts",
            OrderVerdict::DoesNotReproduce => "does not reproduce",
        }
    );
    Some(v)
}

/// The overall findings of the closest configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Overall {
    /// Bursts and runs at the best case's λ (cases I–IV).
    pub high: (usize, usize),
    /// Bursts and runs of case V.
    pub low: (usize, usize),
    /// The range of the largest |y − w| after closing over case V's bursting runs (V).
    pub burst_peaks: Option<(f64, f64)>,
    /// The range of the median peak deviations at the best case's λ (V).
    pub high_peaks: (f64, f64),
    /// Our ranks of the cases at the best case's λ, and the seed's among them.
    pub ranks: (Vec<usize>, Vec<usize>),
    /// The largest median paired peak difference from the best case (V).
    pub largest_difference: Option<f64>,
    /// The best case's seed-to-seed interquartile range of the peak (V).
    pub iqr: Option<f64>,
}

impl Overall {
    /// The findings of `runs` (`None` without case V or the best case).
    pub fn of(runs: &Runs) -> Option<Self> {
        let (hl, _) = lambdas();
        let high: Vec<&CaseRuns> = pairs_at(hl)
            .iter()
            .filter_map(|p| runs.table(Config::Closest, p.case))
            .collect();
        let v = runs.table(Config::Closest, "V")?;
        let best = runs.table(Config::Closest, best_pair().case)?;
        let bursting: Vec<f64> = v
            .outcomes
            .iter()
            .filter(|o| o.burst)
            .filter_map(|o| Metric::PeakSinceClose.get(o))
            .collect();
        let seed: Vec<u8> = high
            .iter()
            .filter_map(|x| x.pair().map(|p| p.seed_rank))
            .collect();
        let largest_difference = high
            .iter()
            .filter(|x| x.case.rho != best.case.rho)
            .filter_map(|x| paired_peak_difference(x, best))
            .map(f64::abs)
            .reduce(f64::max);
        Some(Self {
            high: burst_share(&high),
            low: burst_share(&[v]),
            burst_peaks: (!bursting.is_empty()).then(|| range(bursting)),
            high_peaks: range(high.iter().filter_map(|x| median_peak(x))),
            ranks: (ranks(&high), rank_of(&seed)),
            largest_difference,
            iqr: peak_iqr(best),
        })
    }

    /// Bursts at case V's λ and none at the best case's.
    pub fn confined(&self) -> bool {
        self.high.0 == 0 && self.low.0 > 0
    }

    /// The seed's overshoots overlap our bursting runs' excursions.
    pub fn seed_overlaps_bursts(&self) -> bool {
        let (lo, hi) = seed_overshoots();
        self.burst_peaks.is_some_and(|(a, b)| lo <= b && a <= hi)
    }

    /// The seed's overshoots are all above our medians at the best case's λ.
    pub fn seed_above_high(&self) -> bool {
        seed_overshoots().0 > self.high_peaks.1
    }

    /// The seed's magnitudes look like our bursts and not like our quiet runs.
    pub fn seed_looks_like_bursts(&self) -> bool {
        self.seed_overlaps_bursts() && self.seed_above_high()
    }

    /// Our ranking of the cases at the best case's λ is the seed's.
    pub fn ranking_same(&self) -> bool {
        self.ranks.0 == self.ranks.1
    }

    /// The cases differ by more than the spread between seeds.
    pub fn differences_beyond_spread(&self) -> bool {
        beyond(self.largest_difference, self.iqr)
    }

    /// The seed's distinctions between the cases at the best case's λ reproduce.
    pub fn distinctions_reproduce(&self) -> bool {
        self.ranking_same() && self.differences_beyond_spread()
    }

    /// Case V's burst share exceeds the others'.
    pub fn low_lambda_poorer(&self) -> bool {
        share(self.low.0, self.low.1) > share(self.high.0, self.high.1)
    }
}

fn overall(runs: &Runs, s: &mut String) -> Option<Overall> {
    let o = Overall::of(runs)?;
    let v = runs.table(Config::Closest, "V")?;
    let (hl, ll) = lambdas();
    let high = pairs_at(hl);
    let pk = summary_of(&v.outcomes, Metric::PeakSinceClose);
    let um = summary_of(&v.outcomes, Metric::MaxExcitationSinceClose);
    let (olo, ohi) = seed_overshoots();
    let confinement = if o.confined() {
        format!("Bursts are confined to λ = {ll:.3}.")
    } else {
        format!("Bursts are not confined to λ = {ll:.3} here; see the table below.")
    };
    let magnitudes = match o.burst_peaks {
        Some((a, b)) => format!(
            "The seed's overshoots ({olo:.0}–{ohi:.0} V) {} the largest |y − w| after closing of our bursting runs ({a:.2}–{b:.2} V) \
             and {} our λ = {hl:.3} median peaks ({:.2}–{:.2} V): the seed's magnitudes {}.",
            if o.seed_overlaps_bursts() { "overlap" } else { "do not overlap" },
            if o.seed_above_high() { "are all above" } else { "are not all above" },
            o.high_peaks.0,
            o.high_peaks.1,
            if o.seed_looks_like_bursts() {
                "look like our bursts, not like our runs that do not burst"
            } else {
                "do not single out our bursts"
            }
        ),
        None => format!(
            "No run of case V bursts, so the seed's overshoots ({olo:.0}–{ohi:.0} V) have no burst to compare with."
        ),
    };
    let comments: Vec<String> = high.iter().map(|p| p.comment.to_lowercase()).collect();
    let (rlo, rhi) = range(high.iter().map(|p| p.rho));
    let distinctions = format!(
        "The seed's distinctions between cases {} ({}) {}: our ranking of them by median ISE since closing {} the seed's, and \
         the largest median paired difference of the peak deviation from case {} is {} V, {} {}'s seed-to-seed interquartile \
         range of {} V{}.",
        span(&high),
        comments.join(" / "),
        if o.distinctions_reproduce() { "reproduce" } else { "do not reproduce" },
        if o.ranking_same() { "is" } else { "is not" },
        best_pair().case,
        f(o.largest_difference, 4),
        if o.differences_beyond_spread() { "beyond" } else { "within" },
        best_pair().case,
        f(o.iqr, 4),
        if o.differences_beyond_spread() {
            String::new()
        } else {
            format!(": the penalties {rlo:.4}–{rhi:.4} give nearly the same response")
        }
    );
    let rec: Vec<&CaseRuns> = runs
        .study(StudyId::TableI)
        .iter()
        .filter(|x| x.case.config == Config::Recommended)
        .collect();
    let (rb, rn) = burst_share(&rec);
    let (plo, phi) = range(rec.iter().filter_map(|x| median_peak(x)));
    let _ = writeln!(
        s,
        "- **Overall.** Closest configuration, λ = {hl:.3} (cases {}): {} bursts in {} runs. λ = {ll:.3} (case V): {} bursts in {}; \
         its largest |y − w| after closing has median {} V and maximum {} V, its largest excitation voltage median {} V and maximum {} V. \
         {confinement} {magnitudes} {distinctions} Recommended configuration: {rb} bursts in {rn} runs, all {} pairs within {:.3} V of \
         each other in median peak deviation.",
        span(&high),
        o.high.0,
        o.high.1,
        o.low.0,
        o.low.1,
        f(pk.median, 2),
        f(pk.max, 2),
        f(um.median, 1),
        f(um.max, 1),
        number_word(rec.len()),
        phi - plo
    );
    Some(o)
}

fn summary(o: &Overall, order: Option<OrderVerdict>, s: &mut String) {
    let (hl, ll) = lambdas();
    let _ = writeln!(
        s,
        "- **In short.** λ = {ll:.3} {} λ = {hl:.3} (bursts in {:.0} % of its runs against {:.0} %); {}; the seed's magnitudes {}; \
         its distinctions between cases {} {}.",
        if o.low_lambda_poorer() { "is poorer than" } else { "is not poorer than" },
        100.0 * share(o.low.0, o.low.1),
        100.0 * share(o.high.0, o.high.1),
        match order {
            Some(OrderVerdict::Reproduces) => "order 4 is as good as order 5",
            Some(OrderVerdict::WhereOrder5Bursts) => "order 4 is as good or better only where order 5 bursts",
            Some(OrderVerdict::DoesNotReproduce) => "order 4 is not as good as order 5",
            None => "order 4 was not run",
        },
        if o.seed_looks_like_bursts() {
            "look like our bursts"
        } else {
            "do not single out our bursts"
        },
        span(&pairs_at(hl)),
        if o.distinctions_reproduce() { "reproduce" } else { "do not reproduce" }
    );
}

/// Writes the verdict section; `torque` is the open-loop scale of the torque step.
pub fn render(runs: &Runs, torque: Scale, s: &mut String) {
    let _ = writeln!(s, "## Verdict on Table I\n");
    for c in Config::ALL {
        configuration(runs, c, torque, s);
    }
    fine_ranking(runs, s);
    low_lambda(runs, s);
    let order = order4(runs, s);
    if let Some(o) = overall(runs, s) {
        summary(&o, order, s);
    }
    let _ = writeln!(s);
}

#[cfg(test)]
mod tests;
