//! The fault campaign's and the soak's scenarios read back from
//! `Scenario::to_toml` to an equal value (every fault class × loop, every
//! soak loop). The paper's own scenarios are checked by the unit test
//! `paper::scenario_tests`.

use selftune_sim::scenario::Scenario;
use selftune_studies::faults::campaign::{faults, scenario_toml};
use selftune_studies::faults::soak;
use selftune_studies::faults::soak_change::MisoLoop;
use selftune_studies::faults::Loop;

fn assert_round_trip(what: &str, s: &Scenario) {
    let text = s.to_toml();
    let back = Scenario::from_toml(&text).unwrap_or_else(|e| panic!("{what}: {e}\n{text}"));
    assert!(back == *s, "{what}: reads to another scenario\n{text}");
    assert_eq!(back.to_toml(), text, "{what}: not a fixed point");
}

#[test]
fn every_campaign_run_reads_back_from_its_written_text() {
    let cases = faults();
    assert!(!cases.is_empty());
    for f in &cases {
        for l in Loop::ALL {
            let src = scenario_toml(f, l, 3);
            let s = Scenario::from_toml(&src).unwrap_or_else(|e| panic!("{e}\n{src}"));
            assert_round_trip(&format!("{} {}", f.key, l.key()), &s);
        }
    }
}

#[test]
fn every_soak_loop_reads_back_from_its_written_text() {
    let loops = soak::LOOPS
        .into_iter()
        .map(soak::SoakLoop::Campaign)
        .chain(MisoLoop::ALL.into_iter().map(soak::SoakLoop::Miso));
    for l in loops {
        let src = soak::scenario_toml(2, l, 60.0, 20.0).expect("built");
        let s = Scenario::from_toml(&src).unwrap_or_else(|e| panic!("{e}\n{src}"));
        assert_round_trip(l.key(), &s);
    }
}
