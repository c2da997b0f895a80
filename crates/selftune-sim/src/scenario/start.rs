//! What a scenario's controller needs to know about the start of the run:
//! the plant's starting output and input, the sample time and the
//! actuator's range (read by the controller builders and the auto-tuner's).

/// What the controller needs to know about the start of the run.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Start {
    /// The output at the start, `y₀`.
    pub y0: f64,
    /// The input at the start, `u₀`.
    pub u0: f64,
    /// The sample time, s.
    pub sample_time: f64,
    /// The actuator's range `(min, max)`, if any.
    pub limits: Option<(f64, f64)>,
}
