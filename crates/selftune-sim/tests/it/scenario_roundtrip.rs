//! `Scenario::to_toml` against the reader: every scenario file of the
//! repository (`examples/scenarios`, `examples/benchmarks`, the golden
//! traces' files) reads back from its written text to an equal value, and
//! the written text is a fixed point (writing the re-read value gives the
//! same text).

use selftune_sim::scenario::Scenario;
use std::path::{Path, PathBuf};

fn scenario_files() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut files = Vec::new();
    for dir in [
        "examples/scenarios",
        "examples/benchmarks",
        "tests/data/golden",
    ] {
        let entries = std::fs::read_dir(root.join(dir)).unwrap_or_else(|e| panic!("{dir}: {e}"));
        for entry in entries {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|x| x == "toml") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

/// Reads `s`'s written text back and compares; the message shows the text.
pub fn assert_round_trip(what: &str, s: &Scenario) {
    let text = s.to_toml();
    let back = Scenario::from_toml(&text).unwrap_or_else(|e| panic!("{what}: {e}\n{text}"));
    assert!(
        back == *s,
        "{what}: the written text reads to another scenario\n{text}\n{back:#?}\n{s:#?}"
    );
    assert_eq!(
        back.to_toml(),
        text,
        "{what}: the text is not a fixed point"
    );
}

#[test]
fn every_scenario_file_reads_back_from_its_written_text() {
    let files = scenario_files();
    assert!(
        files.len() >= 60,
        "found only {} scenario files",
        files.len()
    );
    for path in &files {
        let src = std::fs::read_to_string(path).unwrap();
        let s = Scenario::from_toml(&src).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_round_trip(&path.display().to_string(), &s);
    }
}

/// Keys the files set to a value other than the default must be written:
/// a file's keys (dotted paths with their lines) are all found again in
/// the written text, except keys the writer spells in another form
/// (`reference_model`'s inline table) — a writer that drops a key the
/// file sets at its default still fails here.
#[test]
fn every_key_a_file_sets_is_written() {
    for path in &scenario_files() {
        let src = std::fs::read_to_string(path).unwrap();
        let s = Scenario::from_toml(&src).unwrap();
        let back = Scenario::from_toml(&s.to_toml()).unwrap();
        for (key, _) in keys_of(&src) {
            assert!(
                back.line_of(&key) > 0,
                "{}: `{key}` is not written\n{}",
                path.display(),
                s.to_toml()
            );
        }
    }
}

/// The dotted keys of a file's plain `key = value` lines (`event[i].key` for
/// the array tables), as the reader's line map names them.
fn keys_of(src: &str) -> Vec<(String, usize)> {
    let mut out = Vec::new();
    let mut table = String::new();
    let mut counts = std::collections::HashMap::<String, usize>::new();
    for (i, line) in src.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if let Some(name) = line.strip_prefix("[[").and_then(|l| l.strip_suffix("]]")) {
            let n = counts.entry(name.to_string()).or_insert(0);
            table = format!("{name}[{n}]");
            *n += 1;
        } else if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            table = name.to_string();
        } else if let Some((key, _)) = line.split_once('=') {
            let key = key.trim();
            if !key.is_empty() && !key.contains(' ') {
                out.push((format!("{table}.{key}"), i + 1));
            }
        }
    }
    out
}

/// Keys no file of the repository sets: each snippet reads, and reads back
/// from its written text to an equal value with every key it sets written.
#[test]
fn keys_no_repository_file_sets_are_written_too() {
    let arx = "[plant]\nmodel = \"arx\"\na = [-0.9]\nb = [0.1]\n";
    let fopdt = "[plant]\nmodel = \"fopdt\"\n";
    let snippets = [
        format!(
            "{fopdt}[controller]\nkind = \"autotune\"\nrelay_amplitude = 0.5\naround_kp = 0.3\n\
             around_ti = 1.0\naround_td = 0.05\noutput_limits = [-2.0, 2.0]\nrule = \"simc\"\n\
             tau_c = 0.4\nform = \"pid\"\nthen = \"pid\"\nn = 8.0\nb = 0.9\nc = 0.1\ntt = 0.5\n\
             discretization = \"tustin\"\nanti_windup = \"back-calculation\"\n"
        ),
        format!("{fopdt}[controller]\nkind = \"pi\"\nkp = 0.4\nti = 0.5\ntracking_time = 0.7\n"),
        format!(
            "[simulation]\ninput_readback = true\n{arx}[controller]\nkind = \"gpc\"\nincremental = true\n\
             n1 = 1\nn2 = 10\nnu = 2\nt_filter = true\nreference_time_constant = 0.5\n\
             [estimator]\nkind = \"els\"\nna = 1\nnb = 1\nnc = 1\n\
             projection_lower = [-2.0, -2.0, -2.0]\nprojection_upper = [2.0, 2.0, 2.0]\n"
        ),
        format!(
            "{arx}[controller]\nkind = \"direct-mv\"\nestimate_r0 = true\n\
             [estimator]\nkind = \"ngrad\"\ngain = 0.5\nnormalization_bias = 0.1\nprojection_radius = 5.0\n"
        ),
        format!(
            "{arx}[controller]\nkind = \"gmv\"\ncontrol_penalty = 0.1\n\
             [estimator]\nkind = \"rml\"\nna = 1\nnb = 1\nnc = 1\nstability_radius = 0.98\n"
        ),
        format!(
            "{arx}[controller]\nkind = \"mv\"\n\
             [estimator]\nkind = \"window\"\nna = 1\nnb = 1\nwindow_length = 50\n\
             condition_threshold = 1e8\nform = \"factor\"\n"
        ),
        "[plant]\nmodel = \"dwig\"\n[controller]\nkind = \"gmv\"\n\
             [estimator]\nkind = \"rls\"\nna = 2\nnb = 2\n\
             [supervisor]\nbackup_kp = 0.5\nbackup_ti = 0.1\noutlier_gate = true\n\
             gate_confirm = [\"load_current\", \"speed_rpm\"]\ngate_unconfirmed_run = 3\ngate_clip = 0.5\n"
            .to_string(),
    ];
    for src in &snippets {
        let s = Scenario::from_toml(src).unwrap_or_else(|e| panic!("{e}\n{src}"));
        assert_round_trip(src, &s);
        let back = Scenario::from_toml(&s.to_toml()).unwrap();
        for (key, _) in keys_of(src) {
            assert!(
                back.line_of(&key) > 0,
                "`{key}` is not written\n{}",
                s.to_toml()
            );
        }
    }
}

/// Each section's `Default` is what the reader gives the keys a file leaves
/// out (the one source of defaults that typed construction relies on).
#[test]
fn each_sections_default_is_the_readers() {
    use selftune_sim::scenario::{
        ArmaxSection, ArxSection, ControllerSection, EstimatorSection, FopdtSection,
        IdentificationSection, MetricsSection, NoiseSection, PlantSection, PrbsSection,
        SimulationSection,
    };
    let s = Scenario::from_toml(
        "[simulation]\n[plant]\nmodel = \"fopdt\"\n[controller]\nkind = \"open-loop\"\n\
         [estimator]\n[noise]\n[prbs]\n[identification]\n[metrics]\n",
    )
    .unwrap();
    assert_eq!(s.simulation, SimulationSection::default());
    assert_eq!(s.plant, PlantSection::Fopdt(FopdtSection::default()));
    assert_eq!(s.controller, ControllerSection::default());
    assert_eq!(s.estimator, Some(EstimatorSection::default()));
    assert_eq!(s.noise, Some(NoiseSection::default()));
    assert_eq!(s.prbs, Some(PrbsSection::default()));
    assert_eq!(s.identification, Some(IdentificationSection::default()));
    assert_eq!(s.metrics, MetricsSection::default());
    let arx =
        "[plant]\nmodel = \"arx\"\na = [-0.5]\nb = [1.0]\n[controller]\nkind = \"open-loop\"\n";
    let s = Scenario::from_toml(arx).unwrap();
    let a = ArxSection {
        a: vec![-0.5],
        b: vec![1.0],
        ..ArxSection::default()
    };
    assert_eq!(s.plant, PlantSection::Arx(a));
    let armax = arx
        .replace("b = [1.0]\n", "b = [1.0]\nc = [0.3]\n")
        .replace("\"arx\"", "\"armax\"");
    let s = Scenario::from_toml(&armax).unwrap();
    let a = ArmaxSection {
        a: vec![-0.5],
        b: vec![1.0],
        c: vec![0.3],
        ..ArmaxSection::default()
    };
    assert_eq!(s.plant, PlantSection::Armax(a));
}
