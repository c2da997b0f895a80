//! End-to-end runs of the shipped scenarios.
use selftune_sim::scenario::Scenario;

fn load(name: &str) -> Scenario {
    let path = format!("{}/../../examples/scenarios/{name}", env!("CARGO_MANIFEST_DIR"));
    let src = std::fs::read_to_string(&path).unwrap();
    Scenario::from_toml(&src).unwrap()
}

#[test]
fn probe() {
    for name in ["open_loop_torque.toml", "table1_case3.toml", "gmv_deviation.toml"] {
        let t0 = std::time::Instant::now();
        let s = load(name);
        let r = s.run().unwrap();
        let tr = &r.result.trace;
        println!("{name}: {} in {:?}; y end {:.3}, metrics {:?}", r.result.termination, t0.elapsed(), tr.output.last().unwrap(), r.metrics);
        if let Some(id) = &r.identification { println!("  theta {:?} rows {} cond {:e}", id.theta, id.rows, id.condition_number); }
    }
}
