//! A `#![no_std]`, `#![no_main]` binary that runs selftune-kernels' regressor
//! on selftune-model's orders (re-exported by selftune-core), an
//! RLS update of selftune-rls and a self-tuning GMV regulator of
//! selftune-control, all built without their `std` feature, through a global
//! allocator of its own. If std leaks into the graph, linking fails with a
//! duplicate `panic_impl` lang item; if a step misbehaves, the exit code says
//! which (0: all good).
#![no_std]
#![no_main]

use core::alloc::{GlobalAlloc, Layout};
use core::cell::UnsafeCell;
use core::sync::atomic::{AtomicUsize, Ordering};

use selftune_control::{Gmv, SelfTuningRegulator, UStar};
use selftune_core::{ArxOrders, Controller, Estimator, EstimatorErrorKind, InputOrders};
use selftune_kernels::{ArxRegressor, MisoRegressor};
use selftune_rls::Rls;

/// A bump allocator over a static array: `dealloc` frees nothing, which is
/// enough for a short run; it returns null (an allocation failure) when the
/// arena is used up.
struct Bump {
    arena: UnsafeCell<[u8; ARENA]>,
    next: AtomicUsize,
}

const ARENA: usize = 1 << 20;

// SAFETY: the arena is only handed out in disjoint pieces, claimed through the
// atomic `next`.
unsafe impl Sync for Bump {}

unsafe impl GlobalAlloc for Bump {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let base = self.arena.get() as usize;
        let mut start = 0;
        let claimed = self
            .next
            .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |next| {
                start = (base + next).next_multiple_of(layout.align()) - base;
                let end = start.checked_add(layout.size())?;
                (end <= ARENA).then_some(end)
            });
        match claimed {
            Ok(_) => (base + start) as *mut u8,
            Err(_) => core::ptr::null_mut(),
        }
    }

    unsafe fn dealloc(&self, _ptr: *mut u8, _layout: Layout) {}
}

#[global_allocator]
static ALLOCATOR: Bump = Bump {
    arena: UnsafeCell::new([0; ARENA]),
    next: AtomicUsize::new(0),
};

/// Maps any error to the exit code `c`.
fn code<E>(c: isize) -> impl FnOnce(E) -> isize {
    move |_| c
}

/// A least-mean-squares estimator written against the core trait alone.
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

/// The core alone: a fixed-size regressor and a hand-written estimator in `f32`.
fn core_only() -> Result<(), isize> {
    // the model crate's orders are the core's (re-exported, the same type)
    let orders: selftune_model::ArxOrders = ArxOrders::new(1, 1, 1).map_err(code(1))?;
    let mut reg = ArxRegressor::<f32, [f32; 2]>::fixed(orders).map_err(code(2))?;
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
    if !norm.is_finite() {
        return Err(3);
    }
    // MISO orders and regressor (issue 30): fixed arrays, no allocation
    let miso = ArxOrders::miso(1, &[InputOrders::new(1, 1), InputOrders::new(1, 0)], 0)
        .map_err(code(4))?;
    let mut reg = MisoRegressor::<f32, [f32; 4]>::fixed(miso).map_err(code(5))?;
    let mut phi = [0.0f32; 3];
    reg.push_inputs(&[1.0, 2.0]);
    reg.regressor(&mut phi);
    reg.push_output(3.0);
    if phi == [0.0, 0.0, 2.0] {
        Ok(())
    } else {
        Err(6)
    }
}

/// The plant `y_{t+1} = 0.9 y_t + 0.5 u_t`, ARX(1, 1, 1) with θ = [−0.9, 0.5].
fn plant(y: f64, u: f64) -> f64 {
    0.9 * y + 0.5 * u
}

/// selftune-rls: RLS (heap-allocated `θ` and `P`) identifies the plant.
fn rls_update() -> Result<(), isize> {
    let mut est = Rls::builder(2)
        .forgetting_factor(0.99)
        .initial_covariance_scalar(1.0e6)
        .build()
        .map_err(code(10))?;
    let mut y = 0.0;
    let mut u_prev = 0.0;
    for k in 0..200u32 {
        let u = if (k * 7) % 11 < 5 { 1.0 } else { -1.0 };
        let y_next = plant(y, u_prev);
        est.update(&[-y, u_prev], y_next).map_err(code(11))?;
        y = y_next;
        u_prev = u;
    }
    let theta = est.parameters();
    if (theta[0] + 0.9).abs() < 1e-5 && (theta[1] - 0.5).abs() < 1e-5 {
        Ok(())
    } else {
        Err(12)
    }
}

/// selftune-control: a `SelfTuningRegulator<Rls, Gmv>` closes the loop on the
/// plant and brings the output to the reference.
fn regulator_steps() -> Result<(), isize> {
    let orders = ArxOrders::new(1, 1, 1).map_err(code(20))?;
    let est = Rls::builder(2)
        .forgetting_factor(0.99)
        .initial_parameters(&[0.0, 1.0])
        .build()
        .map_err(code(21))?;
    let law = Gmv::builder()
        .control_penalty(0.1)
        .u_star(UStar::Model)
        .build()
        .map_err(code(22))?;
    let mut reg = SelfTuningRegulator::builder(orders, est, law)
        .initial_input(0.0)
        .build()
        .map_err(code(23))?;
    let (mut y, w) = (0.0, 1.0);
    for _ in 0..300 {
        let u = reg.control(w, y).map_err(code(24))?;
        reg.applied(u);
        y = plant(y, u);
    }
    if (y - w).abs() < 1e-3 {
        Ok(())
    } else {
        Err(25)
    }
}

#[no_mangle]
pub extern "C" fn main(_argc: isize, _argv: *const *const u8) -> isize {
    let checks: [fn() -> Result<(), isize>; 3] = [core_only, rls_update, regulator_steps];
    for check in checks {
        if let Err(code) = check() {
            return code;
        }
    }
    // The estimator and the regulator did allocate, through `ALLOCATOR`.
    if ALLOCATOR.next.load(Ordering::Relaxed) == 0 {
        return 30;
    }
    0
}

extern "C" {
    /// The C library's `abort`: a panic ends the process at once (SIGABRT).
    fn abort() -> !;
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    // SAFETY: `abort` takes no arguments and never returns.
    unsafe { abort() }
}

/// Never called with `panic = "abort"`; the prebuilt `core` still references it.
#[no_mangle]
pub extern "C" fn rust_eh_personality() {}
