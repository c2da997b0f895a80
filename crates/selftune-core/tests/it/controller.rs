//! Tests of the core's controller.rs, moved out of its inline module with their assertions.

use selftune_core::{ArxOrders, Controller, ControllerErrorKind, Diagnostics, Health};

/// A controller that overrides every provided method with a value the
/// default cannot give.
struct Marked {
    reset: bool,
    theta: [f64; 2],
    measured: f64,
}

impl Controller for Marked {
    type Error = ControllerErrorKind;
    fn control(&mut self, _: f64, _: f64) -> Result<f64, Self::Error> {
        Ok(1.0)
    }
    fn applied(&mut self, _: f64) {}
    fn reset(&mut self) {
        self.reset = true;
    }
    fn health(&self) -> Health {
        Health::EXPERIMENT
    }
    fn estimates(&self) -> &[f64] {
        &self.theta
    }
    fn estimator_diagnostics(&self) -> Option<Diagnostics<f64>> {
        Some(Diagnostics::new())
    }
    fn model_orders(&self) -> Option<ArxOrders> {
        ArxOrders::new(1, 1, 1).ok()
    }
    fn control_with_outputs(
        &mut self,
        _: f64,
        _: f64,
        outputs: &[f64],
    ) -> Result<f64, Self::Error> {
        Ok(outputs.len() as f64 + 10.0)
    }
    fn estimate_names(&self) -> &[&'static str] {
        &["kr", "ky"]
    }
    fn signal_names(&self) -> &[&'static str] {
        &["kp"]
    }
    fn signals(&self, out: &mut [f64]) {
        out[0] = 7.0;
    }
    fn predicted_measurement(&mut self) -> Option<f64> {
        Some(42.0)
    }
    fn weight_next_update(&mut self, weight: f64) -> bool {
        weight == 0.5
    }
    fn measured_disturbances(&mut self, v: &[f64]) {
        self.measured = v.iter().sum();
    }
    fn revise_measurement(&mut self, lag: usize, measurement: f64) -> bool {
        lag == 2 && measurement == 9.0
    }
    fn measured_input(&mut self, u: f64) -> bool {
        u == 4.0
    }
}

/// Every provided method of `Controller` reaches the inner controller
/// through a forwarder: one that falls back to the default fails here.
fn check_forwards(c: &mut impl Controller<f64, Error = ControllerErrorKind>) {
    assert_eq!(c.health(), Health::EXPERIMENT);
    assert_eq!(c.estimates(), &[3.0, 4.0]);
    assert!(c.estimator_diagnostics().is_some());
    assert_eq!(c.model_orders(), ArxOrders::new(1, 1, 1).ok());
    assert_eq!(c.control_with_outputs(0.0, 0.0, &[1.0, 2.0]), Ok(12.0));
    assert_eq!(c.estimate_names(), ["kr", "ky"]);
    assert_eq!(c.signal_names(), ["kp"]);
    let mut out = [0.0];
    c.signals(&mut out);
    assert_eq!(out, [7.0]);
    assert_eq!(c.predicted_measurement(), Some(42.0));
    assert!(c.weight_next_update(0.5) && !c.weight_next_update(1.0));
    c.measured_disturbances(&[2.0, 3.0]);
    assert!(c.revise_measurement(2, 9.0) && !c.revise_measurement(0, 9.0));
    assert!(c.measured_input(4.0) && !c.measured_input(3.0));
    c.reset();
}

#[test]
fn the_forwarding_impls_pass_on_every_provided_method() {
    let mut m = Marked {
        reset: false,
        theta: [3.0, 4.0],
        measured: 0.0,
    };
    check_forwards(&mut &mut m);
    assert!(m.reset, "reset was not forwarded by &mut");
    assert_eq!(
        m.measured, 5.0,
        "measured_disturbances was not forwarded by &mut"
    );
    #[cfg(feature = "alloc")]
    {
        let mut b = Box::new(Marked {
            reset: false,
            theta: [3.0, 4.0],
            measured: 0.0,
        });
        check_forwards(&mut b);
        assert!(b.reset, "reset was not forwarded by Box");
        assert_eq!(
            b.measured, 5.0,
            "measured_disturbances was not forwarded by Box"
        );
    }
}

#[test]
fn the_defaults_call_control_and_report_nothing() {
    struct Bare;
    impl Controller for Bare {
        type Error = ControllerErrorKind;
        fn control(&mut self, w: f64, y: f64) -> Result<f64, Self::Error> {
            Ok(w - y)
        }
        fn applied(&mut self, _: f64) {}
    }
    let mut c = Bare;
    assert_eq!(c.control_with_outputs(3.0, 1.0, &[1.0, 9.0]), Ok(2.0));
    assert!(c.estimate_names().is_empty() && c.signal_names().is_empty());
    assert_eq!(c.predicted_measurement(), None);
    assert!(!c.weight_next_update(0.0));
    c.measured_disturbances(&[1.0]); // ignored
    assert_eq!(c.control(3.0, 1.0), Ok(2.0));
    assert!(!c.revise_measurement(0, 1.0));
    assert!(!c.measured_input(1.0));
    let mut out = [5.0];
    c.signals(&mut out);
    assert_eq!(out, [5.0]);
}

#[test]
fn health_has_room_beyond_sixteen_flags() {
    let h = Health::OUTLIER_GATED | Health::SATURATED;
    assert_eq!(h.bits(), (1 << 16) | 1);
    let mut names = h.names();
    assert_eq!(names.next(), Some("SATURATED"));
    assert_eq!(names.next(), Some("OUTLIER_GATED"));
    assert_eq!(names.next(), None);
}
