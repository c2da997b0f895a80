//! `[estimator]`: the reader of its keys, per kind (the ARMAX section, the
//! guards' bounds, the projection box), and the refusal of other kinds' keys.

use super::*;

pub(super) fn read_estimator(
    mut t: TableReader<'_, '_>,
) -> Result<(EstimatorSection, Option<EstimatorInputs>), ScenarioError> {
    let kind = t.choice("kind")?.unwrap_or(EstimatorKind::Rls);
    let na = t.usize_in("na", 1, MAX_ORDER)?.unwrap_or(4);
    let (nb, nk, inputs) = measured::read_inputs(&mut t)?;
    let mut e = EstimatorSection {
        na,
        nb,
        nk,
        constant: t.bool("constant")?.unwrap_or(false),
        theta0: t.f64_array("theta0")?,
        ..EstimatorSection::default()
    };
    refuse_keys_of_other_kinds(&t, kind)?;
    e.method = read_estimator_method(&mut t, kind)?;
    t.finish()?;
    Ok((e, inputs))
}

/// `forgetting_factor` in (0, 1].
fn read_lambda(t: &mut TableReader<'_, '_>) -> Result<Option<f64>, ScenarioError> {
    t.f64_where(
        "forgetting_factor",
        |l| l > 0.0 && l <= 1.0,
        "must be in (0, 1]",
    )
}

/// The keys one kind has and another lacks, refused with the reason (the
/// reader's `finish` refuses keys no kind has).
fn refuse_keys_of_other_kinds(
    t: &TableReader<'_, '_>,
    kind: EstimatorKind,
) -> Result<(), ScenarioError> {
    let armax = matches!(kind, EstimatorKind::Els | EstimatorKind::Rml);
    if !armax && t.line_if_present("nc").is_some() {
        return Err(t.error_at_key(
            "nc",
            format!(
                "`nc` needs kind = \"els\" or \"rml\" (kind `{kind}` estimates an ARX model, C = 1)"
            ),
        ));
    }
    if kind != EstimatorKind::Rml && t.line_if_present("stability_radius").is_some() {
        return Err(t.error_at_key(
            "stability_radius",
            "`stability_radius` needs kind = \"rml\"",
        ));
    }
    if matches!(kind, EstimatorKind::Window | EstimatorKind::Rml) {
        for key in ["projection_radius", "projection_lower", "projection_upper"] {
            if t.line_if_present(key).is_some() {
                return Err(t.error_at_key(
                    key,
                    format!(
                        "`{key}` needs an estimator whose θ̂ is its own state (rls, ud, kalman, \
                         ngrad, els): kind `{kind}` {}",
                        if kind == EstimatorKind::Rml {
                            "projects Ĉ onto its stability region itself"
                        } else {
                            "computes θ̂ from its window"
                        }
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// `kind = "els"` or `"rml"`: the ARMAX estimators' keys.
fn read_armax_section(t: &mut TableReader<'_, '_>) -> Result<ArmaxEstimatorSection, ScenarioError> {
    let nc = t.usize_in("nc", 1, selftune_core::ArxOrders::MAX_NC)?;
    Ok(ArmaxEstimatorSection {
        nc: required(nc, t, "nc")?,
        forgetting_factor: read_lambda(t)?,
        p0: t.positive("p0")?,
        trace_bound: t.positive("trace_bound")?,
        dead_zone: t.non_negative("dead_zone")?,
        stability_radius: t.f64_where(
            "stability_radius",
            |r| r > 0.0 && r <= 1.0,
            "must be in (0, 1]",
        )?,
        projection_radius: t.positive("projection_radius")?,
        projection_box: read_projection_box(t)?,
    })
}

/// The keys of the estimator `kind`.
fn read_estimator_method(
    t: &mut TableReader<'_, '_>,
    kind: EstimatorKind,
) -> Result<EstimatorMethod, ScenarioError> {
    Ok(match kind {
        EstimatorKind::Rls => EstimatorMethod::Rls(RlsSection {
            forgetting_factor: read_lambda(t)?,
            forgetting: t.choice("forgetting")?,
            p0: t.positive("p0")?,
            covariance_update: t.choice("covariance_update")?,
            trace_bound: t.positive("trace_bound")?,
            constant_trace: t.positive("constant_trace")?,
            diagonal_bounds: read_diagonal_bounds(t)?,
            reset_every: read_reset_every(t)?,
            reset_below_trace: t.positive("reset_below_trace")?,
            dead_zone: t.non_negative("dead_zone")?,
            projection_radius: t.positive("projection_radius")?,
            projection_box: read_projection_box(t)?,
        }),
        EstimatorKind::Ud => EstimatorMethod::Ud(UdSection {
            forgetting_factor: read_lambda(t)?,
            p0: t.positive("p0")?,
            projection_radius: t.positive("projection_radius")?,
            projection_box: read_projection_box(t)?,
        }),
        EstimatorKind::Kalman => EstimatorMethod::Kalman(KalmanSection {
            p0: t.positive("p0")?,
            r1: t.non_negative("r1")?,
            r2: t.positive("r2")?,
            projection_radius: t.positive("projection_radius")?,
            projection_box: read_projection_box(t)?,
        }),
        EstimatorKind::Ngrad => EstimatorMethod::Ngrad(NgradSection {
            gain: t.positive("gain")?,
            normalization_bias: t.non_negative("normalization_bias")?,
            projection_radius: t.positive("projection_radius")?,
            projection_box: read_projection_box(t)?,
        }),
        EstimatorKind::Window => EstimatorMethod::Window(WindowSection {
            window_length: t.usize_in("window_length", 2, 1_000_000)?,
            p0: t.positive("p0")?,
            condition_threshold: t.f64_where(
                "condition_threshold",
                |c| c > 1.0,
                "must be greater than 1",
            )?,
            form: t.choice("form")?,
        }),
        EstimatorKind::Els => EstimatorMethod::Els(read_armax_section(t)?),
        EstimatorKind::Rml => EstimatorMethod::Rml(read_armax_section(t)?),
    })
}

/// `diagonal_min` and `diagonal_max` (both or neither, `0 < min < max`), and
/// at most one guard on P: `trace_bound`, `constant_trace` or these bounds.
fn read_diagonal_bounds(t: &mut TableReader<'_, '_>) -> Result<Option<(f64, f64)>, ScenarioError> {
    let guards = ["trace_bound", "constant_trace", "diagonal_min"];
    let given: Vec<&str> = guards
        .iter()
        .copied()
        .filter(|k| t.line_if_present(k).is_some())
        .collect();
    if given.len() > 1 {
        return Err(t.error_at_key(
            given[1],
            format!(
                "`{}` and `{}` are both guards on P: give one of `trace_bound`, \
                 `constant_trace` or `diagonal_min`/`diagonal_max`",
                given[0], given[1]
            ),
        ));
    }
    match (t.positive("diagonal_min")?, t.positive("diagonal_max")?) {
        (Some(lo), Some(hi)) if lo < hi => Ok(Some((lo, hi))),
        (Some(_), Some(_)) => Err(t.error_at_key(
            "diagonal_max",
            "`diagonal_max` must be greater than `diagonal_min`",
        )),
        (None, None) => Ok(None),
        (Some(_), None) => Err(t.error_at_key(
            "diagonal_min",
            "`diagonal_min` needs `diagonal_max` (the bounds on P's diagonal)",
        )),
        (None, Some(_)) => Err(t.error_at_key(
            "diagonal_max",
            "`diagonal_max` needs `diagonal_min` (the bounds on P's diagonal)",
        )),
    }
}

/// `reset_every` (at least 1, not with `reset_below_trace`).
fn read_reset_every(t: &mut TableReader<'_, '_>) -> Result<Option<u64>, ScenarioError> {
    if t.line_if_present("reset_every").is_some()
        && t.line_if_present("reset_below_trace").is_some()
    {
        return Err(t.error_at_key(
            "reset_below_trace",
            "give either `reset_every` (a schedule) or `reset_below_trace`, not both",
        ));
    }
    match t.u64("reset_every")? {
        Some(0) => Err(t.error_at_key("reset_every", "`reset_every` must be at least 1")),
        n => Ok(n),
    }
}

/// A box's lower and upper corners.
type BoxBounds = (Vec<f64>, Vec<f64>);

/// `projection_lower` and `projection_upper` (both or neither, and not with
/// `projection_radius`).
fn read_projection_box(t: &mut TableReader<'_, '_>) -> Result<Option<BoxBounds>, ScenarioError> {
    match (
        t.f64_array("projection_lower")?,
        t.f64_array("projection_upper")?,
    ) {
        (Some(_), Some(_)) if t.line_if_present("projection_radius").is_some() => Err(t
            .error_at_key(
                "projection_radius",
                "give either `projection_radius` (a ball) or `projection_lower` and \
                 `projection_upper` (a box), not both",
            )),
        (Some(l), Some(u)) => Ok(Some((l, u))),
        (None, None) => Ok(None),
        (Some(_), None) => Err(t.error_at_key(
            "projection_lower",
            "`projection_lower` needs `projection_upper` (the box's other corner)",
        )),
        (None, Some(_)) => Err(t.error_at_key(
            "projection_upper",
            "`projection_upper` needs `projection_lower` (the box's other corner)",
        )),
    }
}
