//! The verdict on synthetic results of two kinds: one where the seed's
//! distinctions hold, one like this machine's runs. Every conclusion must flip.

use selftune_sim::{LoopMetrics, MetricsConfig, Trace};

use super::*;
use crate::paper::exec::{CaseRuns, Outcome};
use crate::paper::setup::Case;
use crate::paper::study::{order4 as order4_study, sensitivity, table_i};

const SEEDS: u64 = 20;

/// A synthetic run: the peak deviation (also the largest |y − w| after
/// closing), the ISE since closing and whether it burst.
fn outcome(seed: u64, peak: f64, ise: f64, burst: bool) -> Outcome {
    let mut metrics = LoopMetrics::compute(&Trace::default(), MetricsConfig::default());
    metrics.peak_deviation = Some(peak);
    metrics.peak_input = Some(462.0 + peak);
    metrics.ise = ise;
    Outcome {
        seed,
        termination: "finished".into(),
        finished: true,
        metrics,
        peak_since_close: peak,
        max_input_since_close: 462.0 + peak,
        ise_since_close: ise,
        trace_p_close: None,
        trace_p_max: None,
        burst,
        model_final: None,
    }
}

/// Runs every case of Table I, the sensitivity and order-4 studies through `f`.
fn world(f: impl Fn(&Case, u64) -> (f64, f64, bool)) -> Runs {
    let studies = [table_i(), sensitivity(), order4_study()];
    let runs = crate::paper::study::distinct_cases(&studies)
        .into_iter()
        .map(|case| CaseRuns {
            case,
            outcomes: (1..=SEEDS)
                .map(|k| {
                    let (p, i, b) = f(&case, k);
                    outcome(k, p, i, b)
                })
                .collect(),
            models_initial: Vec::new(),
        })
        .collect();
    Runs::collect(&studies, runs).expect("every case has runs")
}

fn name(c: &Case) -> &'static str {
    TABLE_I
        .iter()
        .find(|p| p.lambda == c.lambda && p.rho == c.rho)
        .map_or("", |p| p.case)
}

/// The seed's world: distinct cases at λ = 0.995 in the seed's order, no
/// burst anywhere, order 4 the same as order 5, one penalty always best at λ = 0.990.
fn seed_like() -> Runs {
    world(|c, k| {
        let jitter = 0.001 * (k % 5) as f64;
        if c.lambda == 0.990 {
            let ise = if c.rho == 0.0720 { 0.5 } else { 5.0 };
            return (12.0 + jitter, ise, false);
        }
        let (peak, ise) = match name(c) {
            "III" => (8.0, 1.0),
            "IV" => (9.0, 2.0),
            "I" => (10.0, 3.0),
            _ => (13.0, 4.0),
        };
        (peak + jitter, ise, false)
    })
}

/// This machine's world: λ = 0.995 the same response whatever ρ (ranked by
/// the penalty, not as the seed), case V bursting with seed-sized volts,
/// order 4 worse at λ = 0.995 and better where order 5 bursts, the winner at
/// λ = 0.990 changing with the seed.
fn ours_like() -> Runs {
    world(|c, k| {
        let jitter = 0.001 * (k % 5) as f64;
        let rec = c.config == Config::Recommended;
        if c.lambda == 0.990 && !rec {
            let order4 = c.na == 3;
            let index = [0.0720, 0.0725, 0.0730, 0.0750]
                .iter()
                .position(|&r| r == c.rho)
                .unwrap_or(0) as u64;
            let ise = 1.0 + ((k + index) % 4) as f64;
            return if order4 {
                (0.28 + jitter, 0.05, false)
            } else {
                (3.0 + k as f64, ise, true)
            };
        }
        if c.na == 3 && !rec {
            return (0.54 + jitter, 0.05, false);
        }
        (0.16 + jitter, 0.03 + c.rho, false)
    })
}

fn text(runs: &Runs) -> String {
    let mut s = String::new();
    render(
        runs,
        Scale {
            steady: 1.08,
            peak: 1.2,
        },
        &mut s,
    );
    s
}

#[test]
fn every_conclusion_flips_with_the_numbers() {
    let (a, b) = (seed_like(), ours_like());
    let (oa, ob) = (Overall::of(&a).unwrap(), Overall::of(&b).unwrap());
    // The seed's distinctions at λ = 0.995: the ranking check and the paired
    // differences against the interquartile range.
    assert!(oa.ranking_same() && oa.differences_beyond_spread() && oa.distinctions_reproduce());
    assert!(!ob.ranking_same() && !ob.differences_beyond_spread() && !ob.distinctions_reproduce());
    // Bursts and the seed's magnitudes.
    assert!(!oa.confined() && ob.confined());
    assert!(!oa.seed_looks_like_bursts() && ob.seed_looks_like_bursts());
    assert!(!oa.low_lambda_poorer() && ob.low_lambda_poorer());

    let (ta, tb) = (text(&a), text(&b));
    for (yes, no) in [
        (
            "(acceptable / poor / best / good) reproduce:",
            "(acceptable / poor / best / good) do not reproduce:",
        ),
        (
            "Bursts are not confined to λ = 0.990",
            "Bursts are confined to λ = 0.990.",
        ),
        (
            "No run of case V bursts",
            "the seed's magnitudes look like our bursts, not like",
        ),
        ("The criterion is met", "The criterion is not met"),
        (
            "the seed's conclusion reproduces.",
            "the seed's conclusion reproduces only where order 5 bursts.",
        ),
        (
            "V against a seed-to-seed interquartile range of 0.0020 V for III: beyond",
            ": within the spread",
        ),
        (
            "λ = 0.990 is not poorer than λ = 0.995",
            "λ = 0.990 is poorer than λ = 0.995",
        ),
        (
            "order 4 is as good as order 5",
            "order 4 is as good or better only where order 5 bursts",
        ),
    ] {
        assert!(
            ta.contains(yes),
            "the seed-like verdict lacks {yes:?}:\n{ta}"
        );
        assert!(!ta.contains(no), "the seed-like verdict says {no:?}:\n{ta}");
        assert!(tb.contains(no), "our-like verdict lacks {no:?}:\n{tb}");
        assert!(!tb.contains(yes), "our-like verdict says {yes:?}:\n{tb}");
    }
    // Counts and values come from the data and from Table I.
    assert!(ta.contains("all five pairs within"), "{ta}");
    assert!(
        tb.contains("the penalties 0.0720–0.0750 give nearly the same response"),
        "{tb}"
    );
    assert!(tb.contains("20 bursts in 20"), "{tb}");
    assert!(tb.contains("(the seed: 5–13 V;"), "{tb}");
    assert!(tb.contains("on 5 of 20 seeds (25 %)"), "{tb}");
    assert!(ta.contains("on 20 of 20 seeds (100 %)"), "{ta}");
}

#[test]
fn the_criterion_of_reproducibility_is_a_share_of_seeds() {
    // 19 wins to 1 is above 80 %; 15 to 5 is below.
    let mk = |wins_first: u64| -> Vec<CaseRuns> {
        [0.0, 1.0]
            .iter()
            .map(|&off| CaseRuns {
                case: Case::table1(Config::Closest, &TABLE_I[0]),
                outcomes: (1..=SEEDS)
                    .map(|k| {
                        let first_wins = k <= wins_first;
                        let ise = if first_wins == (off == 0.0) { 1.0 } else { 2.0 };
                        outcome(k, 1.0, ise, false)
                    })
                    .collect(),
                models_initial: Vec::new(),
            })
            .collect()
    };
    let a = mk(19);
    let w = winner(&a.iter().collect::<Vec<_>>()).unwrap();
    assert_eq!(
        (w.index, w.wins, w.seeds, w.reproducible),
        (0, 19, 20, true)
    );
    let b = mk(15);
    let w = winner(&b.iter().collect::<Vec<_>>()).unwrap();
    assert_eq!((w.index, w.wins, w.reproducible), (0, 15, false));
}

#[test]
fn the_order_verdict_has_three_outcomes() {
    use Comparison::{AsGood, Better, Worse};
    assert_eq!(
        order_verdict(&[(false, AsGood), (true, Better)]),
        OrderVerdict::Reproduces
    );
    assert_eq!(
        order_verdict(&[(false, Worse), (true, Better)]),
        OrderVerdict::WhereOrder5Bursts
    );
    assert_eq!(
        order_verdict(&[(false, AsGood), (true, Worse)]),
        OrderVerdict::DoesNotReproduce
    );
    assert_eq!(
        order_verdict(&[(false, Worse)]),
        OrderVerdict::DoesNotReproduce
    );
    assert_eq!(order_verdict(&[]), OrderVerdict::DoesNotReproduce);
}

#[test]
fn bursts_at_both_forgetting_factors_are_not_confined_and_larger_volts_are_not_the_seeds() {
    // Every closest run bursts, with excursions of 50–70 V: beyond the seed's 5–13 V.
    let runs = world(|c, k| {
        let burst = c.config == Config::Closest;
        let peak = if burst { 50.0 + k as f64 } else { 0.15 };
        (peak, 1.0 + c.rho, burst)
    });
    let o = Overall::of(&runs).unwrap();
    assert!(!o.confined() && !o.seed_overlaps_bursts() && !o.seed_looks_like_bursts());
    assert!(!o.low_lambda_poorer());
    let t = text(&runs);
    assert!(
        t.contains("Bursts are not confined to λ = 0.990 here"),
        "{t}"
    );
    assert!(
        t.contains(
            "do not overlap the largest |y − w| after closing of our bursting runs (51.00–70.00 V)"
        ),
        "{t}"
    );
    assert!(
        t.contains("the seed's magnitudes do not single out our bursts"),
        "{t}"
    );
}
