//! The `[controller]` section as TOML: every kind's keys, in one place (the
//! reverse of the kinds' readers in `controller/<kind>.rs`; the integrator
//! may move each kind's part into its file). A field that is `None` is left out, so the reader gives
//! it its default; the shared keys (`reference`, `limits`, `rate_limit`)
//! come first, then `kind` and its keys.

use super::writer::{TableWriter, TomlValue};
use super::{
    AutotuneSection, ControllerLaw, ControllerSection, DirectMvSection, GmvSection, GpcSection,
    MracSection, MvSection, PiSection, PidOptions, PidSection, RegulatorSection,
};

impl ControllerSection {
    /// Writes `[controller]`.
    pub(crate) fn write(&self, w: &mut TableWriter) {
        w.table("controller");
        w.choice("kind", Some(self.kind()));
        w.put("reference", &self.reference);
        w.pair("limits", self.limits);
        w.put("rate_limit", &self.rate_limit);
        match &self.law {
            ControllerLaw::OpenLoop(o) => w.put("value", &o.value),
            ControllerLaw::Gmv(g) => {
                write_gmv(w, &g.law);
                write_regulator(w, &g.regulator);
            }
            ControllerLaw::Mv(m) => {
                write_mv(w, &m.law);
                write_regulator(w, &m.regulator);
            }
            ControllerLaw::PolePlacement(p) => {
                w.put("poles", &p.law.poles);
                write_regulator(w, &p.regulator);
            }
            ControllerLaw::Gpc(g) => {
                write_gpc(w, &g.law);
                write_regulator(w, &g.regulator);
            }
            ControllerLaw::Pi(p) => write_pi(w, p),
            ControllerLaw::DirectMv(d) => write_direct_mv(w, d),
            ControllerLaw::Mrac(m) => write_mrac(w, m),
            ControllerLaw::Pid(p) => write_pid(w, p),
            ControllerLaw::Autotune(a) => write_autotune(w, a),
        }
    }
}

/// The GMV law's keys.
fn write_gmv(w: &mut TableWriter, g: &GmvSection) {
    w.put("control_penalty", &g.control_penalty);
    w.choice("u_star", g.u_star);
    w.put("u_star_value", &g.u_star_value);
    w.put("u_star_time_constant", &g.u_star_time_constant);
}

/// The MV law's keys (GMV's without `control_penalty`).
fn write_mv(w: &mut TableWriter, m: &MvSection) {
    w.choice("u_star", m.u_star);
    w.put("u_star_value", &m.u_star_value);
    w.put("u_star_time_constant", &m.u_star_time_constant);
}

fn write_regulator(w: &mut TableWriter, r: &RegulatorSection) {
    w.put("close_at", &r.close_at);
    w.choice("variables", r.variables);
    w.put("incremental", &r.incremental);
    w.choice("b0_sign", r.b0_sign);
    w.put("b0_min", &r.b0_min);
    w.choice("fallback", r.fallback);
    w.choice("adaptation", r.adaptation);
}

fn write_gpc(w: &mut TableWriter, g: &GpcSection) {
    w.put("n1", &g.n1);
    w.put("n2", &g.n2);
    w.put("nu", &g.nu);
    w.put("move_penalty", &g.move_penalty);
    w.put("reference_time_constant", &g.reference_time_constant);
    w.put("t_filter", &g.t_filter);
}

fn write_pi(w: &mut TableWriter, p: &PiSection) {
    w.put("kp", &p.kp);
    w.put("ti", &p.ti);
    w.put("tracking_time", &p.tracking_time);
}

fn write_direct_mv(w: &mut TableWriter, d: &DirectMvSection) {
    w.put("nr", &d.nr);
    w.put("ns", &d.ns);
    w.put("d", &d.d);
    w.put("beta0", &d.beta0);
    w.put("estimate_r0", &d.estimate_r0);
}

fn write_options(w: &mut TableWriter, o: &PidOptions) {
    w.put("n", &o.n);
    w.put("b", &o.b);
    w.put("c", &o.c);
    w.put("tt", &o.tt);
    w.choice("discretization", o.discretization);
    w.choice("anti_windup", o.anti_windup);
}

fn write_pid(w: &mut TableWriter, p: &PidSection) {
    w.put("kp", &p.kp);
    w.put("ti", &p.ti);
    w.put("td", &p.td);
    write_options(w, &p.options);
}

/// Gains `(kp, ti, td)` as the keys `<prefix>_kp`, `_ti`, `_td`: `ti = ∞`
/// (no integral action) is the reader's default and is left out.
fn write_gains(w: &mut TableWriter, prefix: &str, gains: Option<(f64, f64, f64)>) {
    if let Some((kp, ti, td)) = gains {
        w.put(&format!("{prefix}_kp"), &kp);
        if ti.is_finite() {
            w.put(&format!("{prefix}_ti"), &ti);
        }
        w.put(&format!("{prefix}_td"), &td);
    }
}

fn write_autotune(w: &mut TableWriter, a: &AutotuneSection) {
    w.put("relay_amplitude", &a.relay_amplitude);
    w.pair("output_limits", a.output_limits);
    write_gains(w, "previous", a.previous);
    write_gains(w, "around", a.around);
    w.put("relay_bias", &a.relay_bias);
    w.put("hysteresis", &a.hysteresis);
    w.put("cycles", &a.cycles);
    w.put("tolerance", &a.tolerance);
    w.put("max_duration", &a.max_duration);
    w.put("band", &a.band);
    w.choice("rule", a.rule);
    w.put("tau_c", &a.tau_c);
    w.put("phase_margin", &a.phase_margin);
    w.choice("form", a.form);
    w.put("max_sensitivity", &a.max_sensitivity);
    w.choice("then", a.then);
    write_options(w, &a.options);
}

fn write_mrac(w: &mut TableWriter, m: &MracSection) {
    w.choice("law", m.law);
    if let Some((num, den)) = &m.reference_model {
        let pairs: [(&str, &dyn TomlValue); 2] = [("numerator", num), ("denominator", den)];
        w.inline("reference_model", &pairs);
    }
    w.put("am", &m.am);
    w.put("bm", &m.bm);
    w.put("b", &m.b);
    w.put("q", &m.q);
    w.choice("structure", m.structure);
    w.choice("regressor", m.regressor);
    w.put("rbf_centers", &m.rbf_centers);
    w.put("rbf_width", &m.rbf_width);
    w.put("adaptation_gain", &m.adaptation_gain);
    w.put("adaptation_gain_kx", &m.adaptation_gain_kx);
    w.put("adaptation_gain_kr", &m.adaptation_gain_kr);
    w.put("adaptation_gain_theta", &m.adaptation_gain_theta);
    w.put("initial_gains", &m.initial_gains);
    w.put("initial_rho", &m.initial_rho);
    w.put("order", &m.order);
    w.put("relative_degree", &m.relative_degree);
    w.put("filter_pole", &m.filter_pole);
    w.put("initial_kx", &m.initial_kx);
    w.put("initial_kr", &m.initial_kr);
    w.put("initial_theta", &m.initial_theta);
    w.put("initial_reference_state", &m.initial_reference_state);
    w.put("baseline_kx", &m.baseline_kx);
    w.put("baseline_kr", &m.baseline_kr);
    w.choice("modification", m.modification);
    w.put("sigma", &m.sigma);
    w.put("dead_zone", &m.dead_zone);
    w.put("bounds", &m.bounds);
    w.put("projection_tolerance", &m.projection_tolerance);
    w.put("normalization", &m.normalization);
    w.put("high_frequency_gain_sign", &m.high_frequency_gain_sign);
    w.choice("scheme", m.scheme);
    w.put("substeps", &m.substeps);
}
