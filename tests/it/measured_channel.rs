//! The runner's measured-signal channel (issue 30 §3): every sample the
//! named exogenous signals are read (after the events due at that instant)
//! and given to `Controller::measured_disturbances` before `control`; an unknown
//! name is refused before the run, naming the setting.

use selftune_core::{Controller, ControllerErrorKind, Exogenous, Plant, PlantErrorKind};
use selftune_sim::{Event, Signal, Simulation};

/// `y_{t+1} = 0.9 y_t + 0.1 u_t + 0.05 θ`, `θ` the exogenous `outside`.
struct Room {
    y: f64,
    outside: f64,
}

impl Plant for Room {
    type Error = core::convert::Infallible;
    fn step(&mut self, u: f64, _dt: f64) -> Result<(), Self::Error> {
        self.y = 0.9 * self.y + 0.1 * u + 0.05 * self.outside;
        Ok(())
    }
    fn output(&self) -> f64 {
        self.y
    }
    fn outputs(&self, out: &mut [f64]) {
        out[0] = self.y;
    }
    fn output_names(&self) -> &[&'static str] {
        &["y"]
    }
}

impl Exogenous for Room {
    fn exogenous_names(&self) -> &[&'static str] {
        &["outside"]
    }
    fn exogenous(&self, name: &str) -> Result<f64, PlantErrorKind> {
        match name {
            "outside" => Ok(self.outside),
            _ => Err(PlantErrorKind::UnknownSignal),
        }
    }
    fn set_exogenous(&mut self, name: &str, v: f64) -> Result<(), PlantErrorKind> {
        match name {
            "outside" => {
                self.outside = v;
                Ok(())
            }
            _ => Err(PlantErrorKind::UnknownSignal),
        }
    }
}

/// Records the measured values it is given, and whether `control` saw them first.
#[derive(Default)]
struct Recorder {
    given: Vec<f64>,
    pending: bool,
    controls_without: usize,
}

impl Controller for Recorder {
    type Error = ControllerErrorKind;
    fn control(&mut self, _: f64, _: f64) -> Result<f64, Self::Error> {
        if !self.pending {
            self.controls_without += 1;
        }
        self.pending = false;
        Ok(0.0)
    }
    fn applied(&mut self, _: f64) {}
    fn measured_disturbances(&mut self, v: &[f64]) {
        self.given.extend_from_slice(v);
        self.pending = true;
    }
}

/// Mutation caught: the channel's call removed from the loop (no values,
/// every `control` without them). The assertion on the value at 5 s
/// would catch values read before the events due then (not run as a mutation).
#[test]
fn the_channel_gives_every_sample_the_signal_after_its_events() {
    let room = Room {
        y: 0.0,
        outside: 2.0,
    };
    let (result, c) = Simulation::closed_loop(room, Recorder::default(), 1.0)
        .unwrap()
        .duration(10.0)
        .event(Event::set(5.0, Signal::Exogenous("outside".into()), 10.0))
        .measured_signals(["outside"])
        .run_keeping_controller();
    result.unwrap();
    let c = c.unwrap();
    assert_eq!(c.controls_without, 0);
    assert_eq!(c.given.len(), 11);
    assert_eq!(&c.given[..5], &[2.0; 5]);
    assert_eq!(&c.given[5..], &[10.0; 6]);
}

/// Mutation caught: the check of the names in `checked_events` removed
/// (the run then gives NaN to the controller instead of refusing).
#[test]
fn an_unknown_measured_signal_is_refused_before_the_run() {
    let room = Room {
        y: 0.0,
        outside: 2.0,
    };
    let err = Simulation::closed_loop(room, Recorder::default(), 1.0)
        .unwrap()
        .measured_signals(["wind"])
        .run()
        .unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("measured_signals") && msg.contains("no signal `wind`"),
        "{msg}"
    );
    assert!(msg.contains("outside"), "{msg}");
}
