//! Implementing `Plant` for your own process: a heated tank, `C dT/dt = P − (T − T_amb)/R`,
//! solved exactly over each hold interval: the struct and its `Plant` impl take 30 lines.
//! Run with `cargo run -p selftune --example custom_plant`.
use selftune::core::{Plant, PlantErrorKind};

struct Tank {
    temperature: f64, // °C
    ambient: f64,     // °C
    tau: f64,         // R·C, s
    gain: f64,        // R, K/W
}

impl Plant for Tank {
    type Error = PlantErrorKind;
    fn step(&mut self, power: f64, dt: f64) -> Result<(), PlantErrorKind> {
        if !(power.is_finite() && power >= 0.0) {
            return Err(PlantErrorKind::InvalidInput);
        }
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(PlantErrorKind::InvalidStep);
        }
        let a = (-dt / self.tau).exp();
        self.temperature = a * self.temperature + (1.0 - a) * (self.ambient + self.gain * power);
        Ok(())
    }
    fn output(&self) -> f64 {
        self.temperature
    }
    fn outputs(&self, out: &mut [f64]) {
        out[0] = self.temperature;
    }
    fn output_names(&self) -> &[&'static str] {
        &["temperature"]
    }
}

fn main() {
    let mut tank = Tank {
        temperature: 20.0,
        ambient: 20.0,
        tau: 200.0,
        gain: 0.05,
    };
    for minute in 1..=10 {
        tank.step(1000.0, 60.0).expect("a valid power and interval");
        println!("t = {minute:2} min: {:.2} °C", tank.output());
    }
    assert_eq!(tank.step(-1.0, 60.0), Err(PlantErrorKind::InvalidInput));
}
