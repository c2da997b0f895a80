//! The plants' `step` allocates nothing after construction.
#[path = "common/counting_alloc.rs"]
mod counting_alloc;

#[global_allocator]
static GLOBAL: counting_alloc::Counting = counting_alloc::Counting;

use counting_alloc::allocations_in;
use selftune::core::Plant;
use selftune::plants::{Dwig, Sensor};

fn assert_steps_do_not_allocate<P: Plant>(plant: &mut P, u: f64, dt: f64, n: usize) {
    let mut out = vec![0.0; plant.n_outputs()];
    // One warm-up step outside the count.
    plant.step(u, dt).unwrap_or_else(|_| panic!("warm-up step failed"));
    let (count, ok) = allocations_in(|| {
        let mut ok = true;
        for _ in 0..n {
            ok &= plant.step(u, dt).is_ok();
            plant.outputs(&mut out);
            let _ = plant.output();
        }
        ok
    });
    assert!(ok, "every step must succeed");
    assert_eq!(count, 0, "step/outputs allocated {count} times");
}

#[test]
fn dwig_step_does_not_allocate_with_either_sensor() {
    for sensor in [Sensor::Instantaneous, Sensor::MovingRms] {
        let mut d = Dwig::reference().with_sensor(sensor);
        assert_steps_do_not_allocate(&mut d, 480.0, 0.005, 200);
        // Hold intervals that are not a multiple of the internal step (but
        // at least half of it) and changes of the exogenous signals.
        assert_steps_do_not_allocate(&mut d, 470.0, 0.00733, 50);
        assert_steps_do_not_allocate(&mut d, 470.0, 3e-5, 50);
        let (count, _) = allocations_in(|| {
            d.set_exogenous("mechanical_torque", 39.6).unwrap();
            d.set_exogenous("consumer_resistance", 35.2).unwrap();
            d.step(462.0, 0.01).unwrap();
        });
        assert_eq!(count, 0);
    }
}
