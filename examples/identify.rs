//! Identification walk-through: log an experiment to CSV, then fit ARX models.
//!
//! ```text
//! cargo run --release --example identify
//! ```
//!
//! 1. The DWIG runs in open loop with a ±5 V PRBS (50 ms hold) around its
//!    nominal 462 V, the one-cycle RMS sensor, logged every 5 ms — the
//!    runner's API used directly, without a scenario file.
//! 2. The log is written as `u,y` CSV into the system's temp folder.
//! 3. ARX(4,5,1) is fitted by batch least squares and by RLS, in deviation
//!    variables around the operating point, and compared.
//! 4. The same fit from a shell: the example prints the `selftune identify`
//!    command to run on the file it wrote.

use std::error::Error;
use std::fmt::Write as _;

use selftune::core::{ArxOrders, Estimator, OperatingPoint, Plant};
use selftune::kernels::ArxRegressor;
use selftune::plants::{Dwig, Sensor};
use selftune::rls::{batch, Rls};
use selftune::sim::{PrbsSpec, Simulation};

fn main() -> Result<(), Box<dyn Error>> {
    // 1. the experiment
    let plant = Dwig::reference()
        .with_sensor(Sensor::MovingRms)
        .with_integration_step(1e-4)?;
    let y0 = plant.output();
    let u0 = 462.0;
    let prbs = PrbsSpec::new(5.0, 10, 1)?; // ±5 V held 10 samples (50 ms)
    let result = Simulation::open_loop(plant, u0, 0.005)?
        .steady_state(u0)?
        .duration(10.0)
        .prbs(prbs)
        .run()?;
    let t = &result.trace;
    println!("experiment: {} samples, {}", t.len(), result.termination);

    // 2. the log
    let dir = std::env::temp_dir().join("selftune-identify-example");
    std::fs::create_dir_all(&dir)?;
    let path = dir.join("data.csv");
    let mut csv = String::from("time,u,y\n");
    for k in 0..t.len() {
        writeln!(csv, "{},{},{}", t.time[k], t.input[k], t.output[k])?;
    }
    std::fs::write(&path, csv)?;
    println!("wrote {}", path.display());

    // 3. the fits, in deviation variables
    let orders = ArxOrders::new(4, 5, 1)?;
    let op = OperatingPoint::new(y0, u0)?;
    let fit = batch::fit_arx(orders, &t.input, &t.output, op)?;
    let mut rls: Rls = Rls::builder(orders.n_parameters())
        .initial_covariance_scalar(1e3)
        .build()?;
    let mut reg = ArxRegressor::<f64, Vec<f64>>::new(orders)?.with_operating_point(op);
    reg.fill(y0, u0);
    let mut phi = vec![0.0; orders.n_parameters()];
    for (&u, &y) in t.input.iter().zip(&t.output) {
        reg.regressor(&mut phi);
        rls.update(&phi, y - y0)?;
        reg.push_output(y);
        reg.push_input(u);
    }
    println!("{:>6} {:>12} {:>12}", "", "batch", "rls");
    let names = ["a1", "a2", "a3", "a4", "b0", "b1", "b2", "b3", "b4"];
    for (j, name) in names.iter().enumerate() {
        println!(
            "{name:>6} {:>12.6} {:>12.6}",
            fit.theta[j],
            rls.parameters()[j]
        );
    }
    println!(
        "batch: {} rows, σ̂² = {:.3e}, cond(Φ) = {:.3e}",
        fit.rows, fit.residual_variance, fit.condition_number
    );

    // 4. the same from a shell (absolute variables; add --constant for a bias term)
    println!(
        "\nfrom a shell:\n  cargo run --release -p selftune-cli -- identify --data {} --na 4 --nb 5 --nk 1 --method batch --out {}",
        path.display(),
        dir.join("theta.csv").display()
    );
    Ok(())
}
