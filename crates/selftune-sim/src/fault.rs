//! Faults injected between the plant, the sensor and the controller.
//!
//! A [`Fault`] is active over `[from, until)` (to the end of the run when
//! `until` is `None`), decided at each sample time. A sensor fault changes the
//! measurement the controller reads (`Record::measurement`; the plant's true
//! output `Record::output` is unchanged); an actuator fault changes the input
//! the plant receives (`Record::input`) after the runner's input limits, while
//! the controller is told the input it commanded (it cannot see the fault).
//! Plant faults (a parameter step or ramp, a load disconnection) are changes
//! of the plant's signals: they are scheduled [`Event`](crate::Event)s (the
//! scenario layer turns a plant `[[fault]]` into events).
//!
//! Faults apply in the order given. The injector is allocated once, before
//! the first sample; a step does not allocate.
//!
//! # Examples
//!
//! A sensor that reads NaN from 1 s to 2 s:
//!
//! ```
//! use selftune_sim::{Fault, FaultKind};
//!
//! let fault = Fault::new(FaultKind::SensorNan, 1.0, Some(2.0))?;
//! assert!(fault.is_active(1.5));
//! assert!(!fault.is_active(2.0));
//! assert!(Fault::new(FaultKind::SensorNan, 2.0, Some(1.0)).is_err());
//! # Ok::<(), selftune_sim::SimError>(())
//! ```

use crate::noise::{NoiseEntry, NoiseSource, NoiseSpec};
use crate::SimError;

/// What a fault does.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum FaultKind {
    /// The sensor reads NaN.
    SensorNan,
    /// The sensor drops out: the last measurement before the fault is held.
    SensorDropout,
    /// The sensor is stuck at a value.
    SensorStuck {
        /// The value read.
        value: f64,
    },
    /// The sensor reads the measurement plus a constant bias.
    SensorBias {
        /// The bias, output unit.
        bias: f64,
    },
    /// Spikes: the sensor reads the measurement plus `amplitude` for one
    /// sample at `from` and then every `period` seconds (one spike when
    /// `period` is `None`).
    SensorSpike {
        /// The spike's height, output unit.
        amplitude: f64,
        /// The time between spikes, s.
        period: Option<f64>,
    },
    /// A noise burst: white Gaussian noise of standard deviation `std_dev`
    /// (its own stream, seeded by `seed`) added to the measurement.
    SensorNoise {
        /// σ of the added noise, output unit.
        std_dev: f64,
        /// The seed of its stream.
        seed: u64,
    },
    /// The actuator is stuck: the plant receives `value` whatever the command.
    ActuatorStuck {
        /// The input the plant receives.
        value: f64,
    },
    /// The actuator loses gain: the plant receives `gain · u`.
    ActuatorGain {
        /// The factor on the input (a loss for `gain < 1`).
        gain: f64,
    },
    /// The actuator's range changes: the plant receives `u` clamped to `[low, high]`.
    ActuatorLimits {
        /// The new lower limit.
        low: f64,
        /// The new upper limit.
        high: f64,
    },
}

impl FaultKind {
    /// Whether the fault acts on the measurement (`true`) or on the input.
    pub fn is_sensor(&self) -> bool {
        matches!(
            self,
            Self::SensorNan
                | Self::SensorDropout
                | Self::SensorStuck { .. }
                | Self::SensorBias { .. }
                | Self::SensorSpike { .. }
                | Self::SensorNoise { .. }
        )
    }

    fn validate(&self) -> Result<(), &'static str> {
        let finite = |v: f64| v.is_finite();
        let ok = match *self {
            Self::SensorNan | Self::SensorDropout => true,
            Self::SensorStuck { value } | Self::ActuatorStuck { value } => finite(value),
            Self::SensorBias { bias } => finite(bias),
            Self::SensorSpike { amplitude, period } => {
                finite(amplitude) && period.is_none_or(|p| p > 0.0 && p.is_finite())
            }
            Self::SensorNoise { std_dev, .. } => std_dev >= 0.0 && finite(std_dev),
            Self::ActuatorGain { gain } => finite(gain),
            Self::ActuatorLimits { low, high } => finite(low) && finite(high) && low < high,
        };
        if ok {
            Ok(())
        } else {
            Err(
                "its values must be finite (a positive spike period, a non-negative \
                 noise σ, limits with low < high)",
            )
        }
    }
}

/// A fault and when it acts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    kind: FaultKind,
    from: f64,
    until: Option<f64>,
}

impl Fault {
    /// A fault active over `[from, until)` (to the end when `until` is `None`).
    ///
    /// # Errors
    ///
    /// [`SimError::InvalidSetting`] naming `fault` for a negative or
    /// non-finite `from`, an `until` not after `from`, or values of `kind`
    /// that are not finite (see [`FaultKind`]).
    pub fn new(kind: FaultKind, from: f64, until: Option<f64>) -> Result<Self, SimError> {
        if !(from >= 0.0 && from.is_finite()) {
            return Err(SimError::setting(
                "fault",
                "`from` must be finite and non-negative",
            ));
        }
        if until.is_some_and(|u| u.is_nan() || u <= from) {
            return Err(SimError::setting("fault", "`until` must be after `from`"));
        }
        kind.validate().map_err(|m| SimError::setting("fault", m))?;
        Ok(Self { kind, from, until })
    }

    /// What it does.
    pub fn kind(&self) -> FaultKind {
        self.kind
    }

    /// When it starts, s.
    pub fn from(&self) -> f64 {
        self.from
    }

    /// When it ends, s (`None`: at the end of the run).
    pub fn until(&self) -> Option<f64> {
        self.until
    }

    /// Whether it acts at time `t`.
    pub fn is_active(&self, t: f64) -> bool {
        t >= self.from && self.until.is_none_or(|u| t < u)
    }
}

/// The faults of a run in progress, with their state (the held measurement,
/// the noise streams).
#[derive(Debug, Clone)]
pub(crate) struct FaultInjector {
    faults: Vec<(Fault, Option<NoiseSource>)>,
    /// The last measurement the controller read (for a dropout).
    last: f64,
    tol: f64,
}

impl FaultInjector {
    pub(crate) fn new(faults: &[Fault], sample_time: f64) -> Self {
        let faults = faults
            .iter()
            .map(|f| {
                let noise = match f.kind {
                    // σ was checked by `Fault::new`.
                    FaultKind::SensorNoise { std_dev, seed } => {
                        NoiseSpec::with_std_dev(std_dev, seed, NoiseEntry::Measurement)
                            .ok()
                            .map(|s| s.source())
                    }
                    _ => None,
                };
                (*f, noise)
            })
            .collect();
        Self {
            faults,
            last: f64::NAN,
            tol: 0.5 * sample_time,
        }
    }

    /// The measurement the controller reads at `t` for the sensor's `m`.
    pub(crate) fn sense(&mut self, t: f64, m: f64) -> f64 {
        let mut out = m;
        let last = self.last;
        for (f, noise) in self.faults.iter_mut() {
            if !f.kind.is_sensor() || !f.is_active(t) {
                continue;
            }
            out = match f.kind {
                FaultKind::SensorNan => f64::NAN,
                // Before any sample was read there is nothing to hold: the sensor's value.
                FaultKind::SensorDropout if last.is_nan() => out,
                FaultKind::SensorDropout => last,
                FaultKind::SensorStuck { value } => value,
                FaultKind::SensorBias { bias } => out + bias,
                FaultKind::SensorSpike { amplitude, period } => {
                    let since = t - f.from;
                    let phase = period.map_or(since, |p| since - (since / p).round() * p);
                    if phase.abs() < self.tol {
                        out + amplitude
                    } else {
                        out
                    }
                }
                FaultKind::SensorNoise { .. } => out + noise.as_mut().map_or(0.0, |n| n.sample()),
                _ => out,
            };
        }
        if !out.is_nan() {
            self.last = out;
        }
        out
    }

    /// The input the plant receives at `t` for the (limited) input `u`.
    pub(crate) fn actuate(&self, t: f64, u: f64) -> f64 {
        let mut out = u;
        for (f, _) in &self.faults {
            if f.kind.is_sensor() || !f.is_active(t) {
                continue;
            }
            out = match f.kind {
                FaultKind::ActuatorStuck { value } => value,
                FaultKind::ActuatorGain { gain } => gain * out,
                FaultKind::ActuatorLimits { low, high } => out.clamp(low, high),
                _ => out,
            };
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(kind: FaultKind, from: f64, until: Option<f64>) -> FaultInjector {
        FaultInjector::new(&[Fault::new(kind, from, until).unwrap()], 0.01)
    }

    #[test]
    fn each_sensor_fault_reads_what_it_says_inside_its_window_only() {
        let mut f = one(FaultKind::SensorNan, 1.0, Some(2.0));
        assert_eq!(f.sense(0.99, 5.0), 5.0);
        assert!(f.sense(1.0, 5.0).is_nan());
        assert_eq!(f.sense(2.0, 6.0), 6.0);
        let mut f = one(FaultKind::SensorDropout, 1.0, None);
        assert_eq!(f.sense(0.99, 5.0), 5.0);
        assert_eq!(f.sense(1.0, 7.0), 5.0);
        assert_eq!(f.sense(9.0, 8.0), 5.0);
        let mut f = one(FaultKind::SensorStuck { value: 3.0 }, 0.0, None);
        assert_eq!(f.sense(0.0, 5.0), 3.0);
        let mut f = one(FaultKind::SensorBias { bias: -2.0 }, 0.0, None);
        assert_eq!(f.sense(0.5, 5.0), 3.0);
        let spike = FaultKind::SensorSpike {
            amplitude: 10.0,
            period: Some(0.5),
        };
        let mut f = one(spike, 1.0, Some(2.2));
        let spiked: Vec<usize> = (0..300)
            .filter(|&k| f.sense(k as f64 * 0.01, 0.0) != 0.0)
            .collect();
        assert_eq!(spiked, vec![100, 150, 200]);
        let noise = FaultKind::SensorNoise {
            std_dev: 2.0,
            seed: 3,
        };
        let mut f = one(noise, 0.0, None);
        let x: Vec<f64> = (0..4000)
            .map(|k| f.sense(k as f64 * 0.01, 1.0) - 1.0)
            .collect();
        let var = x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64;
        assert!((var - 4.0).abs() < 0.3, "{var}");
    }

    #[test]
    fn actuator_faults_compose_in_order() {
        let faults = [
            Fault::new(FaultKind::ActuatorGain { gain: 0.5 }, 1.0, None).unwrap(),
            Fault::new(
                FaultKind::ActuatorLimits {
                    low: 0.0,
                    high: 100.0,
                },
                2.0,
                None,
            )
            .unwrap(),
        ];
        let f = FaultInjector::new(&faults, 0.01);
        assert_eq!(f.actuate(0.5, 400.0), 400.0);
        assert_eq!(f.actuate(1.5, 400.0), 200.0);
        assert_eq!(f.actuate(2.5, 400.0), 100.0);
        let f = one(FaultKind::ActuatorStuck { value: 7.0 }, 0.0, Some(1.0));
        assert_eq!(f.actuate(0.5, 400.0), 7.0);
        assert_eq!(f.actuate(1.0, 400.0), 400.0);
        // Sensor faults do not touch the input, nor actuator faults the measurement.
        let mut f = one(FaultKind::SensorNan, 0.0, None);
        assert_eq!(f.actuate(0.5, 1.0), 1.0);
        let mut g = one(FaultKind::ActuatorStuck { value: 7.0 }, 0.0, None);
        assert_eq!(g.sense(0.5, 1.0), 1.0);
        assert!(f.sense(0.5, 1.0).is_nan());
    }

    #[test]
    fn bad_fault_numbers_are_refused() {
        let bad = [
            FaultKind::SensorStuck { value: f64::NAN },
            FaultKind::SensorSpike {
                amplitude: 1.0,
                period: Some(0.0),
            },
            FaultKind::SensorNoise {
                std_dev: -1.0,
                seed: 0,
            },
            FaultKind::ActuatorLimits {
                low: 1.0,
                high: 1.0,
            },
            FaultKind::ActuatorGain {
                gain: f64::INFINITY,
            },
        ];
        for kind in bad {
            assert!(Fault::new(kind, 0.0, None).is_err(), "{kind:?}");
        }
        assert!(Fault::new(FaultKind::SensorNan, -1.0, None).is_err());
        assert!(Fault::new(FaultKind::SensorNan, 1.0, Some(1.0)).is_err());
        assert!(Fault::new(FaultKind::SensorNan, f64::NAN, None).is_err());
    }
}
