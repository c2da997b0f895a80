//! `report.md`: every number comes from the job's runs (the seed's and the
//! plant specification's figures are quoted as such, for comparison).

use std::fmt::Write as _;

use selftune_sim::sweep::Summary;

use super::exec::{burst_threshold, score, CaseRuns, Outcome, BAND_FRACTION};
use super::model::ModelCheck;
use super::setup::{Config, Disturbance, Operating, TABLE_I, TRACE_BOUND};
use super::table::{fmt_summary, markdown, pair_of, summary_of};
use super::{scale_of, Results};

fn f(v: Option<f64>, d: usize) -> String {
    v.map_or_else(|| "–".into(), |v| format!("{v:.d$}"))
}

/// The compact row of figures used by the studies beyond Table I.
fn row(label: &str, outcomes: &[Outcome]) -> String {
    let bursts = outcomes.iter().filter(|o| o.burst).count();
    format!(
        "| {label} | {bursts}/{} | {} | {} | {} | {} | {} | {} |\n",
        outcomes.len(),
        fmt_summary(&summary_of(outcomes, "peak_deviation_v"), 2),
        fmt_summary(&summary_of(outcomes, "settling_1v_s"), 2),
        fmt_summary(&summary_of(outcomes, "settling_relative_s"), 2),
        fmt_summary(&summary_of(outcomes, "max_excitation_v"), 1),
        fmt_summary(&summary_of(outcomes, "steady_excitation_v"), 1),
        fmt_summary(&summary_of(outcomes, "ise_v2s"), 3),
    )
}

const ROW_HEAD: &str = "| bursts | peak \\|Δy\\| (V) | settling ±1 V (s) | settling ±½·open loop (s) | max U_exc after step (V) | steady U_exc (V) | ISE (V²s) |\n";
const ROW_RULE: &str = "|---|---|---|---|---|---|---|";

fn median(v: impl IntoIterator<Item = f64>) -> Option<f64> {
    Summary::of(v.into_iter().map(Some)).median
}

fn table_case<'a>(r: &'a Results, c: Config, case: &str) -> Option<&'a CaseRuns> {
    r.table
        .iter()
        .find(|x| x.case.config == c && pair_of(x).is_some_and(|p| p.case == case))
}

/// Ranks by median ISE since the loop closed (1 = best).
fn ranks(rows: &[&CaseRuns]) -> Vec<usize> {
    let med: Vec<f64> = rows
        .iter()
        .map(|r| median(r.outcomes.iter().map(score)).unwrap_or(f64::INFINITY))
        .collect();
    med.iter()
        .map(|m| 1 + med.iter().filter(|o| *o < m).count())
        .collect()
}

/// For each seed, which of `rows` has the lowest ISE since closing: counts per row.
fn wins(rows: &[&CaseRuns]) -> Vec<usize> {
    let mut w = vec![0; rows.len()];
    let n = rows.iter().map(|r| r.outcomes.len()).min().unwrap_or(0);
    for k in 0..n {
        let best = (0..rows.len())
            .min_by(|&a, &b| score(&rows[a].outcomes[k]).total_cmp(&score(&rows[b].outcomes[k])));
        if let Some(b) = best {
            w[b] += 1;
        }
    }
    w
}

fn verdict(r: &Results, s: &mut String) {
    let _ = writeln!(s, "## Verdict on Table I\n");
    let ol = scale_of(&r.scales, Disturbance::TorqueStep, Operating::Nominal);
    for c in Config::ALL {
        let rows: Vec<&CaseRuns> = TABLE_I
            .iter()
            .filter_map(|p| table_case(r, c, p.case))
            .collect();
        let peaks: Vec<f64> = rows
            .iter()
            .filter_map(|x| summary_of(&x.outcomes, "peak_deviation_v").median)
            .collect();
        let spikes: Vec<f64> = rows
            .iter()
            .filter_map(|x| summary_of(&x.outcomes, "max_excitation_v").median)
            .collect();
        let lo = peaks.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = peaks.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let ulo = spikes.iter().copied().fold(f64::INFINITY, f64::min);
        let uhi = spikes.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let bursts: Vec<String> = rows
            .iter()
            .map(|x| {
                format!(
                    "{} {}/{}",
                    pair_of(x).map_or("", |p| p.case),
                    x.bursts(),
                    x.outcomes.len()
                )
            })
            .collect();
        let rk = ranks(&rows);
        let ours: Vec<String> = rows
            .iter()
            .zip(&rk)
            .map(|(x, k)| format!("{} → {k}", pair_of(x).map_or("", |p| p.case)))
            .collect();
        let seed_rank: Vec<u8> = rows
            .iter()
            .filter_map(|x| pair_of(x).map(|p| p.seed_rank))
            .collect();
        let same = rk.iter().zip(&seed_rank).all(|(a, b)| *a == *b as usize);
        let _ = writeln!(
            s,
            "- **{}** (Ts = {} ms): the median peak deviation after the torque step is {lo:.2}–{hi:.2} V over the five pairs \
             (the seed: 5–13 V; open loop: {:.2} V peak, {:.2} V steady), the median largest excitation voltage after the step \
             {ulo:.1}–{uhi:.1} V (the seed: spikes of 485–550 V). Bursts (|y − w| > {:.1} V after closing, a limit hit, or an early end): {}. \
             Our ranking by median ISE since closing: {} (the seed: I 3, II 4, III 1, IV 2, V 4) — {}.",
            c.label(),
            c.sample_time() * 1e3,
            ol.peak,
            ol.steady,
            burst_threshold(ol),
            bursts.join(", "),
            ours.join(", "),
            if same { "the same order" } else { "not the seed's order" }
        );
    }
    // The fine ranking at λ = 0.995.
    if let (Some(ii), Some(iii), Some(iv)) = (
        table_case(r, Config::Closest, "II"),
        table_case(r, Config::Closest, "III"),
        table_case(r, Config::Closest, "IV"),
    ) {
        let w = wins(&[ii, iii, iv]);
        let diff = median(ii.outcomes.iter().zip(&iii.outcomes).map(|(a, b)| {
            a.metrics.peak_deviation.unwrap_or(f64::NAN).abs()
                - b.metrics.peak_deviation.unwrap_or(f64::NAN).abs()
        }));
        let iqr = summary_of(&iii.outcomes, "peak_deviation_v").iqr();
        let _ = writeln!(
            s,
            "- **The fine ρ ranking (0.0720 poor, 0.0725 best, 0.0730 good at λ = 0.995)**, closest configuration: per seed, the lowest ISE \
             since closing goes to II (ρ = 0.0720) {} times, III (0.0725) {} times, IV (0.0730) {} times out of {}. The median paired \
             difference of the peak deviation II − III is {} V against a seed-to-seed interquartile range of {} V for III.",
            w[0],
            w[1],
            w[2],
            iii.outcomes.len(),
            f(diff, 4),
            f(iqr, 4)
        );
    }
    let mut sens: Vec<&CaseRuns> = r.sensitivity.iter().collect();
    if let Some(v) = table_case(r, Config::Closest, "V") {
        sens.push(v);
    }
    sens.sort_by(|a, b| a.case.rho.total_cmp(&b.case.rho));
    if !sens.is_empty() {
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
            "- **At λ = 0.990** (closest configuration) the same four penalties give: {}. {}",
            parts.join("; "),
            if w.iter().filter(|&&k| k > 0).count() > 1 {
                "Which penalty looks best changes with the noise realization, so a ranking from one realization per case is not reproducible."
            } else {
                "One penalty wins on every seed here."
            }
        );
    }
    // Overall.
    let closest: Vec<&CaseRuns> = r
        .table
        .iter()
        .filter(|x| x.case.config == Config::Closest)
        .collect();
    let b995: usize = closest
        .iter()
        .filter(|x| x.case.lambda == 0.995)
        .map(|x| x.bursts())
        .sum();
    let n995: usize = closest
        .iter()
        .filter(|x| x.case.lambda == 0.995)
        .map(|x| x.outcomes.len())
        .sum();
    let rec_bursts: usize = r
        .table
        .iter()
        .filter(|x| x.case.config == Config::Recommended)
        .map(|x| x.bursts())
        .sum();
    let rec_n: usize = r
        .table
        .iter()
        .filter(|x| x.case.config == Config::Recommended)
        .map(|x| x.outcomes.len())
        .sum();
    if let Some(v) = table_case(r, Config::Closest, "V") {
        let pk = summary_of(&v.outcomes, "peak_since_close_v");
        let um = summary_of(&v.outcomes, "max_excitation_since_close_v");
        let _ = writeln!(
            s,
            "- **Overall.** Closest configuration, λ = 0.995 (cases I–IV): {b995} bursts in {n995} runs. λ = 0.990 (case V): {} bursts in {}; \
             its largest |y − w| after closing has median {} V and maximum {} V, its largest excitation voltage median {} V and maximum {} V. \
             {} Recommended configuration: {rec_bursts} bursts in {rec_n} runs, all five pairs within {} V of each other in median peak deviation.",
            v.bursts(),
            v.outcomes.len(),
            f(pk.median, 2),
            f(pk.max, 2),
            f(um.median, 1),
            f(um.max, 1),
            if b995 == 0 && v.bursts() > 0 {
                "So the seed's magnitudes (5–13 V, 485–550 V) look like our bursting λ = 0.990 runs; at λ = 0.995 our loop does not burst \
                 within the run and the seed's distinctions between cases I–IV (acceptable / poor / best / good) do not reproduce: the \
                 penalties 0.0720–0.0750 give nearly the same response."
            } else {
                "Bursts are not confined to λ = 0.990 here; see the table below."
            },
            {
                let rec: Vec<f64> = r
                    .table
                    .iter()
                    .filter(|x| x.case.config == Config::Recommended)
                    .filter_map(|x| summary_of(&x.outcomes, "peak_deviation_v").median)
                    .collect();
                let lo = rec.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = rec.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                format!("{:.3}", hi - lo)
            }
        );
    }
    let _ = writeln!(s);
}

fn assumptions(r: &Results, s: &mut String) {
    let p = &r.plan;
    let _ = writeln!(
        s,
        "## Assumptions\n\n\
         Both configurations: the reference DWIG (7.5 kW, 400 V, R_c = 32 Ω, T_m = 36 N·m, U_exc = 462 V) integrated by RK4 with a \
         1e-4 s step (open-loop validation: 5e-5 s), the one-cycle (20 ms) RMS sensor, ARX(4,5,1) (θ = [a1…a4, b0…b4]) identified \
         by RLS with exponential forgetting, the law (14) with u* from the model, N(0, 0.01 V²) white noise added to the excitation \
         voltage, the actuator 0–700 V, an identification pre-run (a separate {ident} s open-loop run with a ±5 V PRBS, 50 ms hold, \
         around the operating point, plus the same noise) whose batch least-squares fit gives θ₀ and P₀ = σ̂²(ΦᵀΦ)⁻¹, then a {dur} s \
         closed-loop run that starts from θ₀, P₀, identifies without acting until the loop closes at t = {close} s and steps the \
         mechanical torque +10 % at t = {step} s. Each case runs with {n} noise seeds (1…{n}); the seed of a run drives its \
         noise and its pre-run's PRBS.\n\n\
         - *Closest to the seed* — what the seed states, and for what it does not state the assumptions of issue 7: \
         Ts = 5 ms, absolute volts (the regressor holds y ≈ 400 V and u ≈ 462 V), exponential forgetting with no bound.\n\
         - *Recommended* — selftune's design for this plant: Ts = 10 ms (the 20 ms window spans two samples: one sensor zero on the \
         unit circle, at −1, instead of three), deviation variables around the initial operating point (the regressor is no longer \
         nearly constant, so forgetting cannot wind the covariance up along a constant direction), an incremental model \
         (Δu, Δy) that gives integral action (no offset after a load change, without dividing by B̂(1) for u*), the penalty ρ on Δu, \
         a trace bound trace(P) ≤ {TRACE_BOUND} (bounded forgetting) and b̂₀ kept ≥ 1e-3 (its sign is known: more excitation, more voltage).\n\n\
         Metrics are taken from the disturbance at t = {step} s (the seed's figures): peak |y − w|, also relative to the open-loop \
         change; the overshoot max(y − w, 0); the settling time into ±1 V and into ±{BAND_FRACTION}·(open-loop steady change) (n/a: \
         still outside at the end); the largest excitation voltage after the step; the mean excitation voltage over the last second; \
         the ISE ∫(y − w)² dt. A burst is an excursion |y − w| beyond twice the open-loop peak (at least 2 V) after the loop closes, an \
         actuator limit reached, or a run that ended early. Spreads are [25 %–75 %] quantiles over seeds; the typical seed of a case \
         is the one whose ISE since closing is nearest the median, the worst the largest.\n",
        ident = p.ident,
        dur = p.duration,
        close = p.close,
        step = p.step,
        n = p.seeds.len(),
    );
    if p.quick {
        let _ = writeln!(
            s,
            "**This is a `--quick` run** (reduced seeds and a shortened time line for tests): its figures are not the reproduction.\n"
        );
    }
}

fn open_loop_section(r: &Results, s: &mut String) {
    let _ = writeln!(
        s,
        "## 1. Open-loop validation (the seed's figures 3–5)\n\n\
         Each disturbance at t = {} s from the nominal steady state with U_exc held. The plant specification quotes about +1.08 V \
         (peak near +1.2 V) for the torque step, +2.6 V for R_c +10 % and +37.9 V for U_exc +10 %.\n\n\
         | disturbance | sensor | y before (V) | steady change (V) | steady (p.u.) | peak deviation (V) | peak (p.u.) | peak at (s) |\n\
         |---|---|---|---|---|---|---|---|",
        r.plan.step
    );
    for v in &r.validation {
        let _ = writeln!(
            s,
            "| {} | {} | {:.4} | {:+.3} | {:.5} | {:+.3} | {:.5} | {:.3} |",
            v.disturbance.label(&r.plan),
            v.sensor,
            v.y0,
            v.steady,
            1.0 + v.steady / v.y0,
            v.peak,
            1.0 + v.peak / v.y0,
            v.peak_time
        );
    }
    let _ = writeln!(s);
    for (_, path) in &r.open_loop_figures {
        let _ = writeln!(s, "![]({path})\n");
    }
    let _ = writeln!(
        s,
        "The closed-loop figures are scaled by these open-loop effects (RMS sensor, {} s runs):\n\n\
         | disturbance | operating point | steady change (V) | peak (V) |\n|---|---|---|---|",
        r.plan.duration
    );
    for v in &r.scales {
        let _ = writeln!(
            s,
            "| {} | {} | {:+.3} | {:+.3} |",
            v.disturbance.label(&r.plan),
            op_label(v.operating),
            v.steady,
            v.peak
        );
    }
    let _ = writeln!(s);
}

fn op_label(op: Operating) -> String {
    match op {
        Operating::Nominal => "nominal (R_c = 32 Ω, U_exc = 462 V)".into(),
        Operating::Far {
            consumer_resistance,
            excitation_voltage,
        } => format!("far (R_c = {consumer_resistance} Ω, U_exc = {excitation_voltage:.2} V)"),
    }
}

fn table1_section(r: &Results, s: &mut String) {
    let _ = writeln!(s, "## 2. Table I over {} seeds\n", r.plan.seeds.len());
    let _ = writeln!(
        s,
        "Medians [25 %–75 %] over seeds; the seed's figures are its single realization per case. The same data, with minima, \
         maxima and more metrics, are in `table1.csv`.\n"
    );
    for c in Config::ALL {
        let rows: Vec<CaseRuns> = r
            .table
            .iter()
            .filter(|x| x.case.config == c)
            .cloned()
            .collect();
        let _ = writeln!(
            s,
            "### {} (Ts = {} ms)\n\n{}",
            c.label(),
            c.sample_time() * 1e3,
            markdown(&rows)
        );
        for (case, t, w, fig) in r.figures.iter().filter(|x| x.0.config == c) {
            let name = TABLE_I
                .iter()
                .find(|p| p.lambda == case.lambda && p.rho == case.rho)
                .map_or("", |p| p.case);
            let _ = writeln!(
                s,
                "**Case {name}** (typical seed {t}, worst seed {w}; traces `{}`, `{}`)\n\n![]({})\n![]({})\n![]({})\n\n\
                 Parameter estimates of the worst seed: [{}]({})\n",
                fig.traces.0, fig.traces.1, fig.voltage, fig.excitation, fig.parameters_typical, fig.parameters_worst, fig.parameters_worst
            );
        }
    }
}

fn model_row(label: &str, rho: f64, models: &[Option<ModelCheck>]) -> String {
    let ok: Vec<&ModelCheck> = models.iter().flatten().collect();
    let m = |g: fn(&ModelCheck) -> f64| Summary::of(ok.iter().map(|c| Some(g(c))));
    let inside = ok
        .iter()
        .filter(|c| rho > c.rho_low && rho < c.rho_high)
        .count();
    let hi = m(|c| c.rho_high);
    format!(
        "| {label} | {rho} | {} | {} | {} | {}/{} | {} |\n",
        fmt_summary(&m(|c| c.rho_low), 4),
        if hi.count == 0 {
            "∞".to_string()
        } else {
            fmt_summary(&hi, 4)
        },
        fmt_summary(&m(|c| c.radius), 4),
        inside,
        models.len(),
        fmt_summary(&m(|c| c.max_zero), 4),
    )
}

fn rho_crit_section(r: &Results, s: &mut String) {
    let _ = writeln!(
        s,
        "## 3. ρ against ρ_crit of the estimated model\n\n\
         ρ_crit is the smallest penalty above which B̂ + ρÂ (the closed-loop polynomial of (14) with a fixed u*) has every root \
         inside the unit circle; for the incremental model the design polynomial is (1 − q⁻¹)Â, stable on a window ρ_low < ρ < ρ_high \
         (found on a grid of 30 points per decade). θ₀ is the pre-run's batch fit, θ_end the estimate at the end of the run. \
         The sensor's zeros on the unit circle show as a largest zero modulus near 1.\n\n\
         | model | ρ | ρ_crit (ρ_low) | ρ_high | closed-loop radius at ρ | ρ inside the window | largest \\|zero\\| |\n|---|---|---|---|---|---|---|"
    );
    for c in Config::ALL {
        for x in r.table.iter().filter(|x| x.case.config == c) {
            let name = pair_of(x).map_or("", |p| p.case);
            let end: Vec<Option<ModelCheck>> = x.outcomes.iter().map(|o| o.model_final).collect();
            if name == "III" {
                s.push_str(&model_row(
                    &format!("{}, θ₀ (all pairs)", c.label()),
                    x.case.rho,
                    &x.models_initial,
                ));
            }
            s.push_str(&model_row(
                &format!("{}, case {name}, θ_end", c.label()),
                x.case.rho,
                &end,
            ));
        }
    }
    let _ = writeln!(
        s,
        "\nThe covariance: trace(P) when the loop closes and its largest value in the run (medians [25 %–75 %]). In absolute \
         volts the regressor is nearly constant, so exponential forgetting inflates P along the unexcited directions.\n\n\
         | case | trace(P) at closing | largest trace(P) |\n|---|---|---|"
    );
    for x in &r.table {
        let name = pair_of(x).map_or("", |p| p.case);
        let at = Summary::of(x.outcomes.iter().map(|o| o.trace_p_close));
        let _ = writeln!(
            s,
            "| {}, case {name} | {} | {} |",
            x.case.config.label(),
            fmt_sci(&at),
            fmt_sci(&summary_of(&x.outcomes, "max_trace_p"))
        );
    }
    let _ = writeln!(s);
}

fn fmt_sci(s: &Summary) -> String {
    let g = |v: Option<f64>| v.map_or_else(|| "–".into(), |v| format!("{v:.3e}"));
    format!("{} [{}–{}]", g(s.median), g(s.q25), g(s.q75))
}

fn beyond_section(r: &Results, s: &mut String) {
    let _ = writeln!(
        s,
        "## 4. Order 4 (na = 3, nb = 4) against the seed's order 5\n\n| model {ROW_HEAD}|---{ROW_RULE}"
    );
    for c in Config::ALL {
        for case in ["III", "V"] {
            if let Some(x) = table_case(r, c, case) {
                s.push_str(&row(
                    &format!("{}, case {case}, ARX(4,5,1)", c.label()),
                    &x.outcomes,
                ));
            }
            if let Some(x) = r
                .order4
                .iter()
                .find(|x| x.case.config == c && pair_of(x).is_some_and(|p| p.case == case))
            {
                s.push_str(&row(
                    &format!("{}, case {case}, ARX(3,4,1)", c.label()),
                    &x.outcomes,
                ));
            }
        }
    }
    let _ = writeln!(
        s,
        "\n## 4b. The penalties of Table I at λ = 0.990 (closest configuration)\n\n\
         The seed ranks ρ = 0.0720 / 0.0725 / 0.0730 at λ = 0.995 only; here the same penalties (and 0.0750) with λ = 0.990, \
         where the estimator bursts, over the same seeds.\n\n| ρ {ROW_HEAD}|---{ROW_RULE}"
    );
    let mut sens: Vec<&CaseRuns> = r.sensitivity.iter().collect();
    if let Some(v) = table_case(r, Config::Closest, "V") {
        sens.push(v);
    }
    sens.sort_by(|a, b| a.case.rho.total_cmp(&b.case.rho));
    for x in &sens {
        s.push_str(&row(&format!("{}", x.case.rho), &x.outcomes));
    }
    let pi = r.pi;
    let _ = writeln!(
        s,
        "\n## 5. The fixed PI baseline against the adaptive loop\n\n\
         The PI (Ts = {} ms, anti-windup by back-calculation) is tuned once at the nominal point: a first-order-plus-dead-time fit \
         of the open-loop U_exc step (RMS sensor) gives k = {:.4} V/V, τ = {:.4} s, θ = {:.4} s; SIMC with τc = {:.4} s gives \
         K = {:.3}, Ti = {:.4} s. The far operating point: {} (half the load power); the adaptive loops identify there \
         in their pre-run, the PI keeps its nominal gains. Disturbance: T_m +10 %.\n\n| controller, operating point {ROW_HEAD}|---{ROW_RULE}",
        super::baseline::SAMPLE_TIME * 1e3,
        pi.k,
        pi.tau,
        pi.theta,
        pi.tau_c,
        pi.gain,
        pi.integral_time,
        op_label(r.far)
    );
    for (d, op, o) in &r.pi_runs {
        if *d == Disturbance::TorqueStep {
            s.push_str(&row(&format!("PI, {}", op.key()), o));
        }
    }
    for c in Config::ALL {
        if let Some(x) = table_case(r, c, "III") {
            s.push_str(&row(
                &format!("{} (case III), nominal", c.label()),
                &x.outcomes,
            ));
        }
        if let Some(x) = r.far_runs.iter().find(|x| x.case.config == c) {
            s.push_str(&row(&format!("{} (case III), far", c.label()), &x.outcomes));
        }
    }
    let _ = writeln!(
        s,
        "\n## 6. Harder disturbances\n\n\
         The torque step barely moves this machine's terminal voltage (the stiff excitation source absorbs the extra power); \
         load changes hit it directly. λ = 0.995, ρ = 0.0725 (case III) and the PI.\n"
    );
    for d in [
        Disturbance::ResistanceUp,
        Disturbance::ResistanceDown,
        Disturbance::TorqueRamp,
    ] {
        let sc = scale_of(&r.scales, d, Operating::Nominal);
        let _ = writeln!(
            s,
            "**{}** (open loop: {:+.2} V steady, {:+.2} V peak)\n\n| controller {ROW_HEAD}|---{ROW_RULE}",
            d.label(&r.plan),
            sc.steady,
            sc.peak
        );
        if let Some((_, _, o)) = r.pi_runs.iter().find(|x| x.0 == d) {
            s.push_str(&row("PI", o));
        }
        for x in r.harder.iter().filter(|x| x.case.disturbance == d) {
            s.push_str(&row(x.case.config.label(), &x.outcomes));
        }
        let _ = writeln!(s);
    }
}

fn files_section(r: &Results, s: &mut String) {
    let groups = [&r.table, &r.sensitivity, &r.order4, &r.far_runs, &r.harder];
    let early: Vec<String> = groups
        .iter()
        .flat_map(|g| g.iter())
        .flat_map(|x| {
            x.outcomes
                .iter()
                .filter(|o| !o.finished)
                .map(move |o| format!("`{}` seed {}: {}", x.case.key(), o.seed, o.termination))
        })
        .chain(r.pi_runs.iter().flat_map(|(d, op, o)| {
            o.iter().filter(|o| !o.finished).map(move |o| {
                format!(
                    "PI {} {} seed {}: {}",
                    d.key(),
                    op.key(),
                    o.seed,
                    o.termination
                )
            })
        }))
        .collect();
    let _ = writeln!(s, "## Runs that ended early\n");
    if early.is_empty() {
        let _ = writeln!(s, "None: every run reached its end.\n");
    } else {
        for e in &early {
            let _ = writeln!(s, "- {e}");
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(
        s,
        "## Files\n\n\
         - `table1.csv`: one row per configuration and pair (`seeds`, `bursts`, and per metric its median, quartiles, min, max and \
         the number of runs where it does not exist).\n\
         - `plots/`: PNG and SVG of every figure above.\n\
         - `traces/`: CSV traces of the typical and worst seed of each Table I case and of the open-loop runs (columns as `selftune run`).\n\
         - `scenarios/`: the scenario file of every adaptive case (seed 1); `selftune run scenarios/<file>.toml --out DIR` reruns one \
         (change `seed` for another realization).\n\n\
         Job: {} closed-loop runs (mean {:.1} ms of one thread each) and {} identification pre-runs in {:.1} s (wall clock, \
         including the {} reruns for the plots).\n",
        r.closed_loop_runs,
        r.mean_run_seconds * 1e3,
        r.identification_runs,
        r.elapsed,
        2 * r.figures.len()
    );
}

/// The whole report.
pub fn render(r: &Results) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# selftune paper: the seed's study cases, reproduced\n\n\
         Written by `selftune paper` ({} closed-loop runs, {} seeds per case, {:.1} s). The seed: Szeidert, Filip, Prostean, Vasar, \
         *Above Modelling and Adaptive Control of a Double Winded Induction Generator* — a minimum-variance self-tuning regulator \
         of the terminal voltage through the excitation voltage, Table I's five (λ, ρ) pairs under a +10 % mechanical torque step.\n",
        r.closed_loop_runs,
        r.plan.seeds.len(),
        r.elapsed
    );
    verdict(r, &mut s);
    assumptions(r, &mut s);
    open_loop_section(r, &mut s);
    table1_section(r, &mut s);
    rho_crit_section(r, &mut s);
    beyond_section(r, &mut s);
    files_section(r, &mut s);
    s
}
