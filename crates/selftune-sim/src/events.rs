//! Scheduled changes of a signal: steps, scalings and ramps.
//!
//! An [`Event`] changes one [`Signal`] — an exogenous signal of the plant (for
//! the DWIG `mechanical_torque` or `consumer_resistance`), the open-loop input,
//! or the reference. Its semantics:
//!
//! - it takes effect at the **first plant step at or after its time** (the
//!   runner splits a sample interval at the internal step where an event
//!   falls, so an event at 5.003 s with a plant step of 1e-4 s acts from
//!   5.0030 s, not from the next sample);
//! - [`EventAction::Scale`] multiplies the value **in force at that moment**;
//! - a ramp ([`EventAction::Ramp`]) starts at the event's time from the value in
//!   force then and moves linearly to its [`Target`], reached at `end`:
//!   `v(t) = v₀ + (v₁ − v₀)·(t − t₀)/(t₁ − t₀)`. During a ramp of a plant
//!   signal the plant is stepped one internal step at a time, the value
//!   evaluated at the start of each step; a reference ramp is evaluated at
//!   the samples (the controller reads the reference only there).

/// The signal an event changes.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Signal {
    /// An exogenous signal of the plant, by name (see `Plant::exogenous_names`).
    Exogenous(String),
    /// The open-loop input (only in an open-loop run).
    Input,
    /// The reference `w`.
    Reference,
}

impl core::fmt::Display for Signal {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Signal::Exogenous(name) => f.write_str(name),
            Signal::Input => f.write_str("input"),
            Signal::Reference => f.write_str("reference"),
        }
    }
}

/// The value a step or a ramp goes to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// An absolute value.
    Value(f64),
    /// A multiple of the value in force when the event takes effect.
    Scale(f64),
}

impl Target {
    /// The target for a signal whose value in force is `current`.
    pub fn resolve(self, current: f64) -> f64 {
        match self {
            Target::Value(v) => v,
            Target::Scale(s) => s * current,
        }
    }
}

/// What an event does to its signal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EventAction {
    /// Sets the signal to a value.
    Set(f64),
    /// Multiplies the value in force.
    Scale(f64),
    /// Moves linearly to `target`, reached at `end` (s).
    Ramp {
        /// The time the ramp ends (s), after the event's time.
        end: f64,
        /// The value at `end`.
        target: Target,
    },
}

/// A scheduled change of a signal.
///
/// # Examples
///
/// The seed's torque disturbance, +10 % at t = 5 s:
///
/// ```
/// use selftune_sim::{Event, EventAction, Signal};
///
/// let e = Event::scale(5.0, Signal::Exogenous("mechanical_torque".into()), 1.1);
/// assert_eq!(e.action, EventAction::Scale(1.1));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// When the event takes effect (s): the first plant step at or after it.
    pub time: f64,
    /// The signal changed.
    pub signal: Signal,
    /// What happens to it.
    pub action: EventAction,
}

impl Event {
    /// A step to `value` at `time`.
    pub fn set(time: f64, signal: Signal, value: f64) -> Self {
        Self {
            time,
            signal,
            action: EventAction::Set(value),
        }
    }

    /// A step to `factor` × the value in force at `time`.
    pub fn scale(time: f64, signal: Signal, factor: f64) -> Self {
        Self {
            time,
            signal,
            action: EventAction::Scale(factor),
        }
    }

    /// A ramp from the value in force at `start` to `target`, reached at `end`.
    pub fn ramp(start: f64, end: f64, signal: Signal, target: Target) -> Self {
        Self {
            time: start,
            signal,
            action: EventAction::Ramp { end, target },
        }
    }

    /// Checks the event's numbers (finite, a ramp's end after its start).
    pub(crate) fn validate(&self) -> Result<(), String> {
        if !self.time.is_finite() || self.time < 0.0 {
            return Err("the time must be finite and non-negative".into());
        }
        let finite = |v: f64, what: &str| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(format!("the {what} must be finite"))
            }
        };
        match self.action {
            EventAction::Set(v) => finite(v, "value"),
            EventAction::Scale(s) => finite(s, "scale"),
            EventAction::Ramp { end, target } => {
                if !(end.is_finite() && end > self.time) {
                    return Err("a ramp's end must be finite and after its start".into());
                }
                match target {
                    Target::Value(v) => finite(v, "value"),
                    Target::Scale(s) => finite(s, "scale"),
                }
            }
        }
    }
}

/// A ramp in progress.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ActiveRamp {
    pub slot: usize,
    pub start: f64,
    pub end: f64,
    pub from: f64,
    pub to: f64,
}

impl ActiveRamp {
    /// The ramp's value at `t` (held at the target after `end`).
    pub fn value_at(&self, t: f64) -> f64 {
        if t >= self.end {
            self.to
        } else if t <= self.start {
            self.from
        } else {
            self.from + (self.to - self.from) * (t - self.start) / (self.end - self.start)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn ramp_interpolates_and_holds() {
        let r = ActiveRamp {
            slot: 0,
            start: 1.0,
            end: 3.0,
            from: 10.0,
            to: 20.0,
        };
        assert_relative_eq!(r.value_at(0.5), 10.0);
        assert_relative_eq!(r.value_at(2.0), 15.0);
        assert_relative_eq!(r.value_at(3.5), 20.0);
    }

    #[test]
    fn validation_names_the_problem() {
        let bad = Event::ramp(2.0, 1.0, Signal::Reference, Target::Value(1.0));
        assert!(bad.validate().unwrap_err().contains("end"));
        assert!(Event::set(f64::NAN, Signal::Input, 1.0).validate().is_err());
        assert!(Event::scale(1.0, Signal::Input, f64::INFINITY)
            .validate()
            .is_err());
        assert_eq!(Target::Scale(1.1).resolve(10.0), 1.1 * 10.0);
    }
}
