//! `report.md`: every number comes from the job's runs (the seed's and the
//! plant specification's figures are quoted as such, for comparison).

use std::fmt::Write as _;

use selftune_sim::sweep::Summary;

use selftune_plants::dwig::EXCITATION_VOLTAGE_RANGE;

use super::exec::{CaseRuns, BAND_FRACTION};
use super::model::ModelCheck;
use super::setup::{nominal_point, op_label, Config, Disturbance, Operating, TABLE_I, TRACE_BOUND};
use super::study::{best_pair, pair, StudyId, HARDER, ORDER4_PAIRS};
use super::table::{fmt_summary, markdown, row, summary_of, Metric, ROW_HEAD, ROW_RULE};
use super::verdict::FINE;
use super::{scale_of, Results};

fn assumptions(r: &Results, s: &mut String) {
    let p = &r.plan;
    let _ = writeln!(
        s,
        "## Assumptions\n\n\
         Both configurations: the reference DWIG (7.5 kW, {y0:.0} V, R_c = {rc} Ω, T_m = {tm} N·m, U_exc = {u0:.0} V) integrated by RK4 with a \
         1e-4 s step (open-loop validation: 5e-5 s), the one-cycle (20 ms) RMS sensor, ARX(4,5,1) (θ = [a1…a4, b0…b4]) identified \
         by RLS with exponential forgetting, the law (14) with u* from the model, N(0, 0.01 V²) white noise added to the excitation \
         voltage, the actuator {ulo}–{uhi} V, an identification pre-run (a separate {ident} s open-loop run with a ±5 V PRBS, 50 ms hold, \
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
        ulo = EXCITATION_VOLTAGE_RANGE.0,
        uhi = EXCITATION_VOLTAGE_RANGE.1,
        y0 = nominal_point().0,
        rc = nominal_point().1,
        tm = nominal_point().2,
        u0 = nominal_point().3,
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

fn table1_section(r: &Results, s: &mut String) {
    let _ = writeln!(s, "## 2. Table I over {} seeds\n", r.plan.seeds.len());
    let _ = writeln!(
        s,
        "Medians [25 %–75 %] over seeds; the seed's figures are its single realization per case. The same data, with minima, \
         maxima and more metrics, are in `table1.csv`.\n"
    );
    for c in Config::ALL {
        let rows: Vec<CaseRuns> = r
            .runs
            .study(StudyId::TableI)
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

/// The median largest zero modulus of the θ₀ models of each configuration
/// (Table I), as a phrase.
fn largest_zeros(r: &Results) -> String {
    let parts: Vec<String> = Config::ALL
        .iter()
        .map(|&c| {
            let z = Summary::of(
                r.runs
                    .study(StudyId::TableI)
                    .iter()
                    .filter(|x| x.case.config == c)
                    .flat_map(|x| x.models_initial.iter())
                    .map(|m| m.as_ref().map(|m| m.max_zero)),
            );
            format!(
                "median {} in the {} configuration (θ₀)",
                z.median.map_or_else(|| "–".into(), |v| format!("{v:.4}")),
                c.label()
            )
        })
        .collect();
    parts.join(", ")
}

fn rho_crit_section(r: &Results, s: &mut String) {
    let _ = writeln!(
        s,
        "## 3. ρ against ρ_crit of the estimated model\n\n\
         ρ_crit is the smallest penalty above which B̂ + ρÂ (the closed-loop polynomial of (14) with a fixed u*) has every root \
         inside the unit circle; for the incremental model the design polynomial is (1 − q⁻¹)Â, stable on a window ρ_low < ρ < ρ_high \
         (found on a grid of 30 points per decade). θ₀ is the pre-run's batch fit, θ_end the estimate at the end of the run. \
         The sensor's zeros on the unit circle show in the largest zero modulus: {}.\n\n\
         | model | ρ | ρ_crit (ρ_low) | ρ_high | closed-loop radius at ρ | ρ inside the window | largest \\|zero\\| |\n|---|---|---|---|---|---|---|",
        largest_zeros(r)
    );
    for c in Config::ALL {
        for x in r
            .runs
            .study(StudyId::TableI)
            .iter()
            .filter(|x| x.case.config == c)
        {
            let name = x.pair().map_or("", |p| p.case);
            let end: Vec<Option<ModelCheck>> = x.outcomes.iter().map(|o| o.model_final).collect();
            if name == best_pair().case {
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
    let growth = |c: Config| {
        let ratios = r
            .runs
            .study(StudyId::TableI)
            .iter()
            .filter(|x| x.case.config == c)
            .flat_map(|x| x.outcomes.iter())
            .map(|o| match (o.trace_p_max, o.trace_p_close) {
                (Some(m), Some(c)) if c > 0.0 => Some(m / c),
                _ => None,
            });
        Summary::of(ratios).median
    };
    let g = |v: Option<f64>| v.map_or_else(|| "–".into(), |v| format!("{v:.3e}"));
    let _ = writeln!(
        s,
        "\nThe covariance: trace(P) when the loop closes and its largest value in the run (medians [25 %–75 %]). In absolute \
         volts the regressor is nearly constant, and exponential forgetting can inflate P along the directions the data do not \
         excite: the largest trace(P) of a run is a median {} times its value at closing in the closest configuration and {} \
         times in the recommended one{}.\n\n\
         | case | trace(P) at closing | largest trace(P) |\n|---|---|---|",
        g(growth(Config::Closest)),
        g(growth(Config::Recommended)),
        match (growth(Config::Closest), growth(Config::Recommended)) {
            (Some(a), Some(b)) if a > 2.0 * b => ": the closest configuration's P grows the more",
            (Some(a), Some(b)) if b > 2.0 * a => ": the recommended configuration's P grows the more",
            (Some(_), Some(_)) => ": a growth within a factor 2 in both",
            _ => "",
        }
    );
    for x in r.runs.study(StudyId::TableI) {
        let name = x.pair().map_or("", |p| p.case);
        let at = Summary::of(x.outcomes.iter().map(|o| o.trace_p_close));
        let _ = writeln!(
            s,
            "| {}, case {name} | {} | {} |",
            x.case.config.label(),
            fmt_sci(&at),
            fmt_sci(&summary_of(&x.outcomes, Metric::MaxTraceP))
        );
    }
    let _ = writeln!(s);
}

fn fmt_sci(s: &Summary) -> String {
    let g = |v: Option<f64>| v.map_or_else(|| "–".into(), |v| format!("{v:.3e}"));
    format!("{} [{}–{}]", g(s.median), g(s.q25), g(s.q75))
}

fn order4_section(r: &Results, s: &mut String) {
    let _ = writeln!(
        s,
        "## 4. Order 4 (na = 3, nb = 4) against the seed's order 5\n\n| model {ROW_HEAD}|---{ROW_RULE}"
    );
    for c in Config::ALL {
        for case in ORDER4_PAIRS {
            if let Some(x) = r.runs.table(c, case) {
                s.push_str(&row(
                    &format!("{}, case {case}, ARX(4,5,1)", c.label()),
                    &x.outcomes,
                ));
            }
            if let Some(x) = r.runs.case(StudyId::Order4, c, case) {
                s.push_str(&row(
                    &format!("{}, case {case}, ARX(3,4,1)", c.label()),
                    &x.outcomes,
                ));
            }
        }
    }
}

fn sensitivity_section(r: &Results, s: &mut String) {
    let fine: Vec<String> = FINE
        .iter()
        .map(|&n| format!("{:.4}", pair(n).rho))
        .collect();
    let mut sens: Vec<&CaseRuns> = r.runs.study(StudyId::Sensitivity).iter().collect();
    if let Some(v) = r.runs.table(Config::Closest, "V") {
        sens.push(v);
    }
    sens.sort_by(|a, b| a.case.rho.total_cmp(&b.case.rho));
    let others: Vec<String> = sens
        .iter()
        .map(|x| x.case.rho)
        .filter(|rho| !FINE.iter().any(|&n| pair(n).rho == *rho))
        .map(|rho| format!("{rho:.4}"))
        .collect();
    let v = pair("V");
    let _ = writeln!(
        s,
        "\n## 4b. The penalties of Table I at λ = {:.3} (closest configuration)\n\n\
         The seed ranks ρ = {} at λ = {:.3} only; here the same penalties (and {}) with λ = {:.3} (case V's), over the same \
         seeds.\n\n| ρ {ROW_HEAD}|---{ROW_RULE}",
        v.lambda,
        fine.join(" / "),
        best_pair().lambda,
        others.join(", "),
        v.lambda
    );
    for x in &sens {
        s.push_str(&row(&format!("{}", x.case.rho), &x.outcomes));
    }
}

fn pi_section(r: &Results, s: &mut String) {
    let pi = r.pi;
    let _ = writeln!(
        s,
        "\n## 5. The fixed PI baseline against the adaptive loop\n\n\
         The PI (Ts = {} ms, anti-windup by back-calculation) is tuned once at the nominal point by the relay auto-tuner \
         (section 5b): K = {:.3}, Ti = {:.4} s. (Before, it ran the gains K = {}, Ti = {} s, typed from SIMC on a \
         first-order-plus-dead-time fit of the open-loop U_exc step, RMS sensor; this job's fit: k = {:.4} V/V, τ = {:.4} s, \
         θ = {:.4} s, SIMC with τc = {:.4} s: K = {:.3}, Ti = {:.4} s.) The far operating point: {} (half the load power); the \
         adaptive loops identify there in their pre-run, the PI keeps its nominal gains. Disturbance: T_m +10 %.\n\n\
         | controller, operating point {ROW_HEAD}|---{ROW_RULE}",
        super::baseline::SAMPLE_TIME * 1e3,
        r.tuned.gains.kp,
        r.tuned.gains.ti,
        crate::relay_pi::HAND.kp,
        crate::relay_pi::HAND.ti,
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
    let best = best_pair().case;
    for c in Config::ALL {
        if let Some(x) = r.runs.table(c, best) {
            s.push_str(&row(
                &format!("{} (case {best}), nominal", c.label()),
                &x.outcomes,
            ));
        }
        if let Some(x) = r.runs.case(StudyId::FarPoint, c, best) {
            s.push_str(&row(
                &format!("{} (case {best}), far", c.label()),
                &x.outcomes,
            ));
        }
    }
}

fn harder_section(r: &Results, s: &mut String) {
    let steady = |d: Disturbance| scale_of(&r.scales, d, Operating::Nominal).steady;
    let y0 = r
        .scales
        .iter()
        .find(|v| v.disturbance == Disturbance::TorqueStep && v.operating == Operating::Nominal)
        .map_or(f64::NAN, |v| v.y0);
    let torque = steady(Disturbance::TorqueStep);
    let others: String = HARDER
        .iter()
        .map(|&d| format!("{}: {:+.2} V", d.label(&r.plan), steady(d)))
        .collect::<Vec<_>>()
        .join("; ");
    let best = best_pair();
    let _ = writeln!(
        s,
        "\n## 6. Harder disturbances\n\n\
         In open loop the torque step moves this machine's terminal voltage by {torque:+.2} V ({:+.2} % of {y0:.1} V); the \
         steady changes of the disturbances below: {}. λ = {}, ρ = {} (case {}) and the PI.\n",
        100.0 * torque / y0,
        others,
        best.lambda,
        best.rho,
        best.case
    );
    for d in HARDER {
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
        for x in r
            .runs
            .study(StudyId::Harder)
            .iter()
            .filter(|x| x.case.disturbance == d)
        {
            s.push_str(&row(x.case.config.label(), &x.outcomes));
        }
        let _ = writeln!(s);
    }
}

fn files_section(r: &Results, s: &mut String) {
    let early: Vec<String> = r
        .runs
        .iter()
        .flat_map(|(_, g)| g.iter())
        .flat_map(|x| {
            x.outcomes
                .iter()
                .filter(|o| !o.finished)
                .map(move |o| format!("`{}` seed {}: {}", x.case.key(), o.seed, o.termination))
        })
        .chain(
            [("PI", &r.pi_runs), ("PI (hand gains)", &r.hand_runs)]
                .into_iter()
                .flat_map(|(name, runs)| {
                    runs.iter().flat_map(move |(d, op, o)| {
                        o.iter().filter(|o| !o.finished).map(move |o| {
                            format!(
                                "{name} {} {} seed {}: {}",
                                d.key(),
                                op.key(),
                                o.seed,
                                o.termination
                            )
                        })
                    })
                }),
        )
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
         - `adaptation.csv`: the section “Does it tune itself?”, one row per study, controller and metric (median, quartiles, min, max).\n\
         - `plots/`: PNG and SVG of every figure above.\n\
         - `traces/`: CSV traces of the typical and worst seed of each Table I case and of the open-loop runs (columns as `selftune run`).\n\
         - `scenarios/`: the scenario file of every adaptive case (seed 1); `selftune run scenarios/<file>.toml --out DIR` reruns one \
         (change `seed` for another realization).\n\n\
         Job: {} closed-loop runs (mean {:.1} ms of one thread each) and {} identification pre-runs in {:.1} s (wall clock; \
         the plots draw the traces of the main runs).\n",
        r.closed_loop_runs,
        r.mean_run_seconds * 1e3,
        r.identification_runs,
        r.elapsed,
    );
}

/// The whole report.
pub fn render(r: &Results) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# selftune paper: the seed's study cases, rerun over many noise seeds\n\n\
         Written by `selftune paper` ({} closed-loop runs, {} seeds per case, {:.1} s). The seed: Szeidert, Filip, Prostean, Vasar, \
         *Above Modelling and Adaptive Control of a Double Winded Induction Generator* — a minimum-variance self-tuning regulator \
         of the terminal voltage through the excitation voltage, Table I's five (λ, ρ) pairs under a +10 % mechanical torque step.\n",
        r.closed_loop_runs,
        r.plan.seeds.len(),
        r.elapsed
    );
    let torque = scale_of(&r.scales, Disturbance::TorqueStep, Operating::Nominal);
    super::verdict::render(&r.runs, torque, &mut s);
    assumptions(r, &mut s);
    open_loop_section(r, &mut s);
    table1_section(r, &mut s);
    rho_crit_section(r, &mut s);
    order4_section(r, &mut s);
    sensitivity_section(r, &mut s);
    pi_section(r, &mut s);
    super::pi_compare::section(r, &mut s);
    harder_section(r, &mut s);
    super::gpc_study::section(r, &mut s);
    super::adaptation::render::render(&r.adaptation, &r.plan, &mut s);
    super::feedforward::section(&r.feedforward, r.plan.seeds.len(), &mut s);
    files_section(r, &mut s);
    s
}
