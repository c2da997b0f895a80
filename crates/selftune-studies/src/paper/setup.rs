//! What the paper job runs: the two configurations, Table I's pairs, the
//! disturbances, the operating points and the scenario files they make.
//!
//! Every closed-loop case is a typed [`Scenario`] ([`Case::scenario`]); its
//! TOML ([`Scenario::to_toml`], the `selftune run` schema) is written next to
//! the report so one case can be rerun on its own.

use selftune_control::B0Sign;
use selftune_core::Plant as _;
use selftune_plants::dwig::{
    Dwig, CONSUMER_RESISTANCE, EXCITATION_VOLTAGE, EXCITATION_VOLTAGE_RANGE, MECHANICAL_TORQUE,
};
use selftune_sim::scenario::{
    ControllerLaw, ControllerSection, DwigSection, DwigSensor, EstimatorMethod, EstimatorSection,
    EventSection, GmvSection, IdentificationSection, NoiseEntryKind, NoiseSection, PlantSection,
    Regulated, RegulatorSection, RlsSection, Scenario, SimulationSection, UStarKind, VariablesKind,
};
use selftune_sim::Target;

/// The seeds and the time line of the runs.
#[derive(Debug, Clone)]
pub struct Plan {
    /// A reduced job (the integration test): fewer seeds, shorter runs.
    pub quick: bool,
    /// The noise seeds every case runs with.
    pub seeds: Vec<u64>,
    /// The identification pre-run's length (s).
    pub ident: f64,
    /// The closed-loop run's length (s).
    pub duration: f64,
    /// When the loop closes (s).
    pub close: f64,
    /// When the disturbance starts (s).
    pub step: f64,
    /// The end of the torque ramp (s).
    pub ramp_end: f64,
    /// The open-loop validation's length (s).
    pub open_loop_duration: f64,
}

impl Plan {
    /// The full job (`quick = false`) or the reduced one, with `seeds` seeds.
    pub fn new(quick: bool, seeds: usize) -> Self {
        let seeds = (1..=seeds as u64).collect();
        if quick {
            Self {
                quick,
                seeds,
                ident: 2.0,
                duration: 4.0,
                close: 0.5,
                step: 2.0,
                ramp_end: 3.0,
                open_loop_duration: 4.0,
            }
        } else {
            Self {
                quick,
                seeds,
                ident: 10.0,
                duration: 15.0,
                close: 1.0,
                step: 5.0,
                ramp_end: 8.0,
                open_loop_duration: 10.0,
            }
        }
    }
}

/// The two ways of running Table I.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Config {
    /// What the seed states, plus the stated assumptions.
    Closest,
    /// selftune's design for this plant.
    Recommended,
}

impl Config {
    /// Both, in report order.
    pub const ALL: [Config; 2] = [Config::Closest, Config::Recommended];

    /// A file-name friendly name.
    pub fn key(self) -> &'static str {
        match self {
            Config::Closest => "closest",
            Config::Recommended => "recommended",
        }
    }

    /// The name in the report.
    pub fn label(self) -> &'static str {
        match self {
            Config::Closest => "closest to the seed",
            Config::Recommended => "recommended",
        }
    }

    /// The sample time (s).
    pub fn sample_time(self) -> f64 {
        match self {
            Config::Closest => 0.005,
            Config::Recommended => 0.01,
        }
    }

    /// Whether the model is incremental (integral action).
    pub fn incremental(self) -> bool {
        matches!(self, Config::Recommended)
    }
}

/// What the seed reports for one case of Table I.
#[derive(Debug, Clone, Copy)]
pub struct SeedFigures {
    /// The overshoot of the terminal voltage (V).
    pub overshoot: f64,
    /// The settling time as the seed states it (s).
    pub settling: &'static str,
    /// The largest excitation voltage (V), if stated.
    pub spike: Option<f64>,
    /// The steady excitation voltage (V), if stated.
    pub steady: Option<f64>,
}

/// One row of the seed's Table I.
#[derive(Debug, Clone, Copy)]
pub struct Pair {
    /// The case number (I … V).
    pub case: &'static str,
    /// λ.
    pub lambda: f64,
    /// ρ.
    pub rho: f64,
    /// The seed's comment.
    pub comment: &'static str,
    /// The seed's figures in its study cases.
    pub seed: SeedFigures,
    /// The seed's rank (1 = best; ties share a rank).
    pub seed_rank: u8,
}

/// The seed's Table I and the figures quoted in its study cases.
pub const TABLE_I: [Pair; 5] = [
    Pair {
        case: "I",
        lambda: 0.995,
        rho: 0.0750,
        comment: "Acceptable",
        seed: SeedFigures {
            overshoot: 5.0,
            settling: "up to 7",
            spike: Some(485.0),
            steady: None,
        },
        seed_rank: 3,
    },
    Pair {
        case: "II",
        lambda: 0.995,
        rho: 0.0720,
        comment: "Poor",
        seed: SeedFigures {
            overshoot: 13.0,
            settling: "5",
            spike: Some(540.0),
            steady: None,
        },
        seed_rank: 4,
    },
    Pair {
        case: "III",
        lambda: 0.995,
        rho: 0.0725,
        comment: "Best",
        seed: SeedFigures {
            overshoot: 8.0,
            settling: "2",
            spike: None,
            steady: Some(462.0),
        },
        seed_rank: 1,
    },
    Pair {
        case: "IV",
        lambda: 0.995,
        rho: 0.0730,
        comment: "Good",
        seed: SeedFigures {
            overshoot: 8.0,
            settling: "3",
            spike: Some(495.0),
            steady: None,
        },
        seed_rank: 2,
    },
    Pair {
        case: "V",
        lambda: 0.990,
        rho: 0.0725,
        comment: "Poor",
        seed: SeedFigures {
            overshoot: 12.0,
            settling: "5–6",
            spike: Some(550.0),
            steady: None,
        },
        seed_rank: 4,
    },
];

/// The disturbances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Disturbance {
    /// Mechanical torque +10 % (the seed's case).
    TorqueStep,
    /// Consumer resistance +10 % (an unload).
    ResistanceUp,
    /// Consumer resistance −30 % (a heavy load).
    ResistanceDown,
    /// Mechanical torque ramp to +20 %.
    TorqueRamp,
    /// Excitation voltage +10 % (open loop only).
    ExcitationStep,
}

impl Disturbance {
    /// A file-name friendly name.
    pub fn key(self) -> &'static str {
        match self {
            Disturbance::TorqueStep => "torque_step",
            Disturbance::ResistanceUp => "rc_up10",
            Disturbance::ResistanceDown => "rc_down30",
            Disturbance::TorqueRamp => "torque_ramp",
            Disturbance::ExcitationStep => "excitation_step",
        }
    }

    /// The name in the report.
    pub fn label(self, plan: &Plan) -> String {
        match self {
            Disturbance::TorqueStep => format!("T_m +10 % at {} s", plan.step),
            Disturbance::ResistanceUp => format!("R_c +10 % at {} s", plan.step),
            Disturbance::ResistanceDown => format!("R_c −30 % at {} s", plan.step),
            Disturbance::TorqueRamp => {
                format!("T_m ramp to +20 % over {}–{} s", plan.step, plan.ramp_end)
            }
            Disturbance::ExcitationStep => format!("U_exc +10 % at {} s", plan.step),
        }
    }

    /// The `[[event]]` of the disturbance.
    pub fn event(self, plan: &Plan) -> EventSection {
        let (signal, scale, end) = match self {
            Disturbance::TorqueStep => (MECHANICAL_TORQUE, 1.1, None),
            Disturbance::ResistanceUp => (CONSUMER_RESISTANCE, 1.1, None),
            Disturbance::ResistanceDown => (CONSUMER_RESISTANCE, 0.7, None),
            Disturbance::TorqueRamp => (MECHANICAL_TORQUE, 1.2, Some(plan.ramp_end)),
            Disturbance::ExcitationStep => (EXCITATION_VOLTAGE, 1.1, None),
        };
        let e = EventSection::new(plan.step, signal, Target::Scale(scale));
        match end {
            Some(end) => e.ending(end),
            None => e,
        }
    }
}

/// The operating point of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Operating {
    /// The reference machine's nominal point (R_c = 32 Ω, U_exc = 462 V).
    Nominal,
    /// R_c doubled (half the load power) with the excitation voltage that
    /// keeps the terminal voltage at its nominal value.
    Far {
        /// The consumer resistance (Ω).
        consumer_resistance: f64,
        /// The excitation voltage of the steady state (V).
        excitation_voltage: f64,
    },
}

impl Operating {
    /// A file-name friendly name.
    pub fn key(self) -> &'static str {
        match self {
            Operating::Nominal => "nominal",
            Operating::Far { .. } => "far",
        }
    }

    /// The DWIG's `[plant]` section at the operating point, read by `sensor`.
    pub fn plant(self, sensor: DwigSensor) -> PlantSection {
        let parameters = match self {
            Operating::Nominal => Vec::new(),
            // in the order of `DWIG_KEYS` (the order a file reads to)
            Operating::Far {
                consumer_resistance,
                excitation_voltage,
            } => vec![
                (CONSUMER_RESISTANCE, consumer_resistance),
                (EXCITATION_VOLTAGE, excitation_voltage),
            ],
        };
        PlantSection::Dwig(DwigSection {
            sensor: Some(sensor),
            parameters,
            initial_state: None,
        })
    }
}

/// One closed-loop case with the self-tuning regulator.
#[derive(Debug, Clone, Copy)]
pub struct Case {
    /// The configuration.
    pub config: Config,
    /// `na`.
    pub na: usize,
    /// `nb`.
    pub nb: usize,
    /// λ.
    pub lambda: f64,
    /// ρ.
    pub rho: f64,
    /// The disturbance.
    pub disturbance: Disturbance,
    /// The operating point.
    pub operating: Operating,
}

impl Case {
    /// A Table I case (order 5, torque step, nominal point).
    pub fn table1(config: Config, pair: &Pair) -> Self {
        Self {
            config,
            na: 4,
            nb: 5,
            lambda: pair.lambda,
            rho: pair.rho,
            disturbance: Disturbance::TorqueStep,
            operating: Operating::Nominal,
        }
    }

    /// What the identification pre-run depends on (not λ, ρ or the disturbance).
    pub fn ident_key(&self) -> String {
        format!(
            "{}-arx{}{}-{}",
            self.config.key(),
            self.na,
            self.nb,
            self.operating.key()
        )
    }

    /// A file-name friendly name.
    pub fn key(&self) -> String {
        format!(
            "{}_arx{}{}_l{}_r{}_{}_{}",
            self.config.key(),
            self.na,
            self.nb,
            self.lambda,
            self.rho,
            self.disturbance.key(),
            self.operating.key()
        )
    }

    /// The comment line of this case's scenario file.
    pub fn describe(&self, plan: &Plan) -> String {
        format!(
            "# selftune paper: {} configuration, ARX({},{},1), λ = {}, ρ = {}, {}.\n",
            self.config.label(),
            self.na,
            self.nb,
            self.lambda,
            self.rho,
            self.disturbance.label(plan)
        )
    }

    /// The scenario file of this case with one seed: its
    /// [`describe`](Self::describe) line and the scenario's TOML.
    pub fn scenario_file(&self, plan: &Plan, seed: u64) -> String {
        format!(
            "{}{}",
            self.describe(plan),
            self.scenario(plan, seed).to_toml()
        )
    }

    /// The scenario of this case with one seed: the DWIG (moving-RMS sensor)
    /// at the operating point, GMV with its regulator, RLS, an
    /// identification pre-run, input noise and the disturbance.
    pub fn scenario(&self, plan: &Plan, seed: u64) -> Scenario {
        let c = self.config;
        let mut s = Scenario::new(
            self.operating.plant(DwigSensor::MovingRms),
            self.controller(plan),
        );
        s.simulation = SimulationSection {
            duration: plan.duration,
            sample_time: c.sample_time(),
            plant_step: Some(1e-4),
            seed,
            ..SimulationSection::default()
        };
        s.estimator = Some(EstimatorSection {
            na: self.na,
            nb: self.nb,
            nk: 1,
            method: EstimatorMethod::Rls(RlsSection {
                forgetting_factor: Some(self.lambda),
                trace_bound: (c == Config::Recommended).then_some(TRACE_BOUND),
                ..RlsSection::default()
            }),
            ..EstimatorSection::default()
        });
        s.identification = Some(IdentificationSection {
            duration: plan.ident,
            amplitude: 5.0,
            hold: 0.05,
            ..IdentificationSection::default()
        });
        s.noise = Some(input_noise());
        s.events.push(self.disturbance.event(plan));
        s
    }

    /// GMV (u* from the model) within the excitation voltage's range, the
    /// loop closing at `plan.close`; the recommended configuration adds the
    /// incremental model in deviation variables and the b̂₀ projection.
    fn controller(&self, plan: &Plan) -> ControllerSection {
        let mut regulator = RegulatorSection {
            close_at: Some(plan.close),
            ..RegulatorSection::default()
        };
        if self.config == Config::Recommended {
            regulator.variables = Some(VariablesKind::Deviation);
            regulator.incremental = true;
            regulator.b0_sign = Some(B0Sign::Positive);
            regulator.b0_min = Some(1e-3);
        }
        ControllerSection {
            limits: Some(EXCITATION_VOLTAGE_RANGE),
            law: ControllerLaw::Gmv(Regulated {
                law: GmvSection {
                    control_penalty: Some(self.rho),
                    u_star: Some(UStarKind::Model),
                    ..GmvSection::default()
                },
                regulator,
            }),
            ..ControllerSection::default()
        }
    }
}

impl Case {
    /// The scenario file of this case with one seed, in the text the fault
    /// campaign edits (`faults/campaign.rs`: its `plant_step` line, the text
    /// before `[[event]]`, the `[simulation]` header). Kept, byte for byte as
    /// before the typed scenarios, until the campaign builds typed values;
    /// the paper itself runs [`Case::scenario`] (a test checks the two read
    /// to the same scenario).
    pub fn scenario_toml(&self, plan: &Plan, seed: u64) -> String {
        use std::fmt::Write as _;
        let c = self.config;
        let mut s = self.describe(plan);
        let _ = write!(
            s,
            "[simulation]\nduration = {:?}\nsample_time = {:?}\nplant_step = 1e-4\nseed = {seed}\n\n",
            plan.duration,
            c.sample_time()
        );
        let far = match self.operating {
            Operating::Nominal => String::new(),
            Operating::Far {
                consumer_resistance,
                excitation_voltage,
            } => format!(
                "{CONSUMER_RESISTANCE} = {consumer_resistance:?}\n{EXCITATION_VOLTAGE} = {excitation_voltage:?}\n"
            ),
        };
        let _ = write!(
            s,
            "[plant]\nmodel = \"dwig\"\nsensor = \"moving-rms\"\n{far}\n"
        );
        let _ = write!(
            s,
            "[controller]\nkind = \"gmv\"\ncontrol_penalty = {:?}\nu_star = \"model\"\nlimits = [{:?}, {:?}]\nclose_at = {:?}\n",
            self.rho, EXCITATION_VOLTAGE_RANGE.0, EXCITATION_VOLTAGE_RANGE.1, plan.close
        );
        if c == Config::Recommended {
            s.push_str("variables = \"deviation\"\nincremental = true\nb0_sign = \"positive\"\nb0_min = 1e-3\n");
        }
        let _ = write!(
            s,
            "\n[estimator]\nkind = \"rls\"\nna = {}\nnb = {}\nnk = 1\nforgetting_factor = {:?}\n",
            self.na, self.nb, self.lambda
        );
        if c == Config::Recommended {
            let _ = writeln!(s, "trace_bound = {TRACE_BOUND:?}");
        }
        let e = self.disturbance.event(plan);
        let _ = write!(
            s,
            "\n[identification]\nduration = {:?}\namplitude = 5.0\nhold = 0.05\n\n[noise]\nvariance = 0.01\nentry = \"input\"\n\n\
             [[event]]\ntime = {:?}\nsignal = \"{}\"\nscale = {:?}\n",
            plan.ident,
            e.time,
            e.signal,
            e.scale.unwrap_or(1.0)
        );
        if let Some(end) = e.end {
            let _ = writeln!(s, "end = {end:?}");
        }
        s
    }
}

/// The measurement noise of every paper run: variance 0.01 on the input.
pub fn input_noise() -> NoiseSection {
    NoiseSection {
        variance: 0.01,
        entry: NoiseEntryKind::Input,
        seed: None,
    }
}

/// The recommended configuration's bound on trace(P).
pub const TRACE_BOUND: f64 = 10.0;

/// The reference machine's nominal operating point, from the plant model:
/// `(y, R_c, T_m, U_exc)`.
pub(super) fn nominal_point() -> (f64, f64, f64, f64) {
    let d = Dwig::reference();
    (
        d.output(),
        d.consumer_resistance(),
        d.mechanical_torque(),
        d.excitation_voltage(),
    )
}

/// The label of an operating point in the report.
pub(super) fn op_label(op: Operating) -> String {
    match op {
        Operating::Nominal => {
            let (_, rc, _, u) = nominal_point();
            format!("nominal (R_c = {rc} Ω, U_exc = {u:.0} V)")
        }
        Operating::Far {
            consumer_resistance,
            excitation_voltage,
        } => format!("far (R_c = {consumer_resistance} Ω, U_exc = {excitation_voltage:.2} V)"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_case_makes_a_valid_scenario() {
        let plan = Plan::new(false, 3);
        assert_eq!(plan.seeds, vec![1, 2, 3]);
        let far = Operating::Far {
            consumer_resistance: 64.0,
            excitation_voltage: 444.9,
        };
        for config in Config::ALL {
            for pair in &TABLE_I {
                for d in [
                    Disturbance::TorqueStep,
                    Disturbance::ResistanceDown,
                    Disturbance::TorqueRamp,
                ] {
                    for op in [Operating::Nominal, far] {
                        let case = Case {
                            disturbance: d,
                            operating: op,
                            ..Case::table1(config, pair)
                        };
                        let s = case
                            .scenario(&plan, 7)
                            .checked()
                            .unwrap_or_else(|e| panic!("{e}\n{}", case.scenario_file(&plan, 7)));
                        // the campaign's text is the same scenario
                        let legacy = Scenario::from_toml(&case.scenario_toml(&plan, 7));
                        assert_eq!(legacy.as_ref(), Ok(&s));
                        assert_eq!(s.simulation.sample_time, config.sample_time());
                        assert_eq!(s.simulation.seed, 7);
                        assert_eq!(s.controller.control_penalty(), Some(pair.rho));
                        assert_eq!(
                            s.controller.regulator().is_some_and(|r| r.incremental),
                            config.incremental()
                        );
                        assert_eq!(s.events.len(), 1);
                        assert_eq!(s.events[0].end.is_some(), d == Disturbance::TorqueRamp);
                        assert_eq!(
                            s.plant.parameter(CONSUMER_RESISTANCE).is_some(),
                            op != Operating::Nominal
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn identification_is_shared_across_penalties_not_configurations() {
        let a = Case::table1(Config::Closest, &TABLE_I[0]);
        let b = Case::table1(Config::Closest, &TABLE_I[4]);
        let c = Case::table1(Config::Recommended, &TABLE_I[0]);
        assert_eq!(a.ident_key(), b.ident_key());
        assert_ne!(a.ident_key(), c.ident_key());
        assert_ne!(a.key(), b.key());
    }
}
