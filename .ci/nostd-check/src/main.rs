//! A `#![no_std]` binary that uses selftune-core, so std cannot leak into it unnoticed.
#![no_std]
#![no_main]

use selftune_core::{ArxOrders, ArxRegressor, Estimator, EstimatorErrorKind};

struct Lms {
    theta: [f32; 2],
}

impl Estimator<f32> for Lms {
    type Error = EstimatorErrorKind;
    fn update(&mut self, phi: &[f32], y: f32) -> Result<f32, Self::Error> {
        let e = y - self.predict(phi);
        for (t, p) in self.theta.iter_mut().zip(phi) {
            *t += 0.1 * e * p;
        }
        Ok(e)
    }
    fn parameters(&self) -> &[f32] {
        &self.theta
    }
    fn reset(&mut self) {
        self.theta = [0.0; 2];
    }
}

#[no_mangle]
pub extern "C" fn main(_argc: isize, _argv: *const *const u8) -> isize {
    let orders = match ArxOrders::new(1, 1, 1) {
        Ok(o) => o,
        Err(_) => return 1,
    };
    let mut reg = match ArxRegressor::<f32, [f32; 2]>::fixed(orders) {
        Ok(r) => r,
        Err(_) => return 2,
    };
    let mut est = Lms { theta: [0.0; 2] };
    let mut phi = [0.0f32; 2];
    let mut y = 0.0f32;
    for k in 0..100 {
        let u = if k % 3 == 0 { 1.0 } else { -1.0 };
        reg.regressor(&mut phi);
        let _ = est.update(&phi, y);
        reg.push_output(y);
        reg.push_input(u);
        y = 0.5 * y + u;
    }
    // sqrt through libm: Float works without std.
    let norm = num_traits::Float::sqrt(est.parameters()[0] * est.parameters()[0]);
    if norm.is_finite() {
        0
    } else {
        3
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}

/// Never called with `panic = "abort"`; the prebuilt `core` still references it.
#[no_mangle]
pub extern "C" fn rust_eh_personality() {}
