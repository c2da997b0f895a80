//! Tests of the core's estimator.rs, moved out of its inline module with their assertions.

use selftune_core::{Estimator, EstimatorErrorKind, Weighting};

/// A mean estimator that counts its updates.
struct Mean {
    theta: [f64; 1],
    n: u32,
}
impl Estimator for Mean {
    type Error = EstimatorErrorKind;
    fn update(&mut self, phi: &[f64], y: f64) -> Result<f64, Self::Error> {
        if !y.is_finite() || phi.iter().any(|p| !p.is_finite()) {
            return Err(EstimatorErrorKind::NonFiniteSample);
        }
        let e = y - self.predict(phi);
        self.n += 1;
        self.theta[0] += e / f64::from(self.n);
        Ok(e)
    }
    fn parameters(&self) -> &[f64] {
        &self.theta
    }
    fn reset(&mut self) {}
}

/// The default weighted update pauses below 1, updates at 1, and still
/// refuses a non-finite sample; the forwarders pass the method on.
#[test]
fn the_default_weighted_update_pauses_below_one() {
    let mut m = Mean { theta: [0.0], n: 0 };
    assert_eq!(m.weighting(), Weighting::Pause);
    assert_eq!(m.update_weighted(&[1.0], 4.0, 0.5), Ok(4.0));
    assert_eq!((m.n, m.theta[0]), (0, 0.0), "paused: nothing changed");
    assert_eq!(m.update_weighted(&[1.0], 4.0, 1.0), Ok(4.0));
    assert_eq!((m.n, m.theta[0]), (1, 4.0));
    assert_eq!(
        m.update_weighted(&[f64::NAN], 4.0, 0.0),
        Err(EstimatorErrorKind::NonFiniteSample)
    );
    assert_eq!(m.n, 1);
    let mut r = &mut m;
    assert_eq!((&mut r).update_weighted(&[1.0], 6.0, 1.0), Ok(2.0));
    assert_eq!(r.n, 2);
}

/// An estimator that overrides the weighted path: the `&mut` and `Box`
/// forwarders must reach it, not the default.
#[test]
fn the_forwarders_pass_on_the_weighted_update() {
    struct Exact([f64; 1]);
    impl Estimator for Exact {
        type Error = EstimatorErrorKind;
        fn update(&mut self, _: &[f64], _: f64) -> Result<f64, Self::Error> {
            Ok(0.0)
        }
        fn parameters(&self) -> &[f64] {
            &self.0
        }
        fn reset(&mut self) {}
        fn update_weighted(&mut self, _: &[f64], _: f64, w: f64) -> Result<f64, Self::Error> {
            Ok(w + 10.0)
        }
        fn weighting(&self) -> Weighting {
            Weighting::Exact
        }
    }
    let mut e = Exact([0.0]);
    let mut r = &mut e;
    assert_eq!((&mut r).update_weighted(&[0.0], 0.0, 0.5), Ok(10.5));
    assert_eq!(<&mut Exact as Estimator>::weighting(&r), Weighting::Exact);
    #[cfg(feature = "alloc")]
    {
        let mut b = Box::new(Exact([0.0]));
        assert_eq!(b.update_weighted(&[0.0], 0.0, 0.25), Ok(10.25));
        assert_eq!(b.weighting(), Weighting::Exact);
    }
}
