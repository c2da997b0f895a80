//! Every scenario the paper job builds is the value its file reads to:
//! `Scenario::from_toml(&s.to_toml()) == s` for the Table I cases (both
//! configurations × the pairs × the disturbances × the operating points),
//! GPC's runs, the adaptation study's arms and its wrong machine, the
//! open-loop runs and the relay experiments; and the file the job writes
//! (its comment line and the TOML) reads to the scenario it runs.

use selftune_sim::scenario::Scenario;

use super::adaptation::scenarios;
use super::adaptation::{Arm, Study};
use super::gpc_study::{self, GpcTuning, DISTURBANCES};
use super::open_loop;
use super::setup::{Case, Config, Disturbance, Operating, Plan, TABLE_I};
use crate::relay_pi::PiGains;

fn assert_round_trip(what: &str, s: &Scenario) {
    let text = s.to_toml();
    let back = Scenario::from_toml(&text).unwrap_or_else(|e| panic!("{what}: {e}\n{text}"));
    assert!(back == *s, "{what}: reads to another scenario\n{text}");
    assert_eq!(back.to_toml(), text, "{what}: not a fixed point");
}

#[test]
fn every_paper_case_reads_back_from_its_written_text() {
    let plan = Plan::new(false, 3);
    let far = Operating::Far {
        consumer_resistance: 64.0,
        excitation_voltage: 444.9,
    };
    let disturbances = [
        Disturbance::TorqueStep,
        Disturbance::ResistanceUp,
        Disturbance::ResistanceDown,
        Disturbance::TorqueRamp,
    ];
    for config in Config::ALL {
        for pair in &TABLE_I {
            for d in disturbances {
                for op in [Operating::Nominal, far] {
                    let case = Case {
                        disturbance: d,
                        operating: op,
                        ..Case::table1(config, pair)
                    };
                    let s = case.scenario(&plan, 2);
                    assert_round_trip(&case.key(), &s);
                    let file = Scenario::from_toml(&case.scenario_file(&plan, 2));
                    assert_eq!(file.as_ref(), Ok(&s), "{}", case.key());
                }
            }
        }
    }
}

#[test]
fn gpc_adaptation_open_loop_and_relay_scenarios_read_back() {
    let plan = Plan::new(false, 2);
    let tuning = GpcTuning {
        n1: 1,
        n2: 30,
        nu: 2,
    };
    for d in DISTURBANCES {
        let s = gpc_study::scenario(&plan, tuning, d, 2, 0.05).expect("built");
        assert_round_trip(&format!("gpc {}", d.key()), &s);
        let file = gpc_study::scenario_file(&plan, tuning, d, 2, 0.05).expect("built");
        assert_eq!(Scenario::from_toml(&file).as_ref(), Ok(&s));
    }
    let pi = PiGains { kp: 0.7, ti: 0.1 };
    for study in Study::ALL {
        for arm in Arm::ALL {
            let s = match arm {
                Arm::Pi => scenarios::pi(&plan, study, pi, 3),
                _ => scenarios::regulator(&plan, study, arm, 3).expect("built"),
            };
            assert_round_trip(&format!("{} {}", study.key(), arm.key()), &s);
        }
    }
    let wrong = scenarios::wrong_machine_scenario(&plan, 3).expect("built");
    assert_round_trip("wrong machine", &wrong);
    for (d, sensor) in [
        (Disturbance::TorqueStep, "instantaneous"),
        (Disturbance::ExcitationStep, "moving-rms"),
    ] {
        let s = open_loop::scenario(&plan, d, Operating::Nominal, sensor, 10.0).expect("built");
        assert_round_trip(&format!("open loop {}", d.key()), &s);
    }
    assert!(open_loop::scenario(
        &plan,
        Disturbance::TorqueStep,
        Operating::Nominal,
        "x",
        10.0
    )
    .is_err());
    for s in [
        crate::relay_pi::loop_rate_scenario(),
        crate::relay_pi::fine_scenario(),
    ] {
        assert_round_trip("relay", &s);
    }
}
