//! [`SelfTuningRegulator`]'s [`Controller`] implementation: one sample —
//! the measurement, the estimator's update, the model check, the design and
//! the limits — and the provided methods it overrides.

use super::*;

impl<E, D, T> Controller<T> for SelfTuningRegulator<E, D, T>
where
    T: Scalar,
    E: Estimator<T>,
    D: Design<T>,
{
    type Error = RegulatorError;

    /// One sample of the regulator (see the [module docs](super)).
    ///
    /// # Errors
    ///
    /// [`RegulatorError::NonFiniteReference`] if `reference` is NaN or
    /// infinite; the state is then unchanged. A non-finite measurement is
    /// held, not an error.
    fn control(&mut self, reference: T, measurement: T) -> Result<T, RegulatorError> {
        if !reference.is_finite() {
            return Err(RegulatorError::NonFiniteReference);
        }
        self.confirm_last_command();
        let refused = match self.measured.as_mut() {
            Some(m) => {
                m.ensure();
                m.refused
            }
            None => false,
        };
        let command = self.sample(reference, measurement, refused);
        if let Some(m) = self.measured.as_mut() {
            m.end_sample();
        }
        Ok(command)
    }

    fn applied(&mut self, u: T) {
        if u.is_finite() {
            self.record_applied(u);
        }
    }

    /// Records the measured inputs `v_t` of a MISO model (a SISO regulator
    /// ignores them); a wrong count or a non-finite value is refused: the
    /// last values are held and the sample reports
    /// [`Health::MEASUREMENT_REJECTED`].
    fn measured_disturbances(&mut self, v: &[T]) {
        if let Some(m) = self.measured.as_mut() {
            m.give(v);
            self.status.phi_formed = false;
        }
    }
    fn reset(&mut self) {
        self.arx.estimator_mut().reset();
        self.design.reset();
        self.restore();
    }

    fn health(&self) -> Health {
        self.status.health
    }

    fn estimates(&self) -> &[T] {
        self.arx.parameters()
    }

    fn estimator_diagnostics(&self) -> Option<Diagnostics<T>> {
        Some(self.arx.estimator().diagnostics())
    }

    fn model_orders(&self) -> Option<ArxOrders> {
        Some(self.settings.orders)
    }

    /// `φ_tᵀθ̂_{t−1}` (the estimator's [`predict`](Estimator::predict), an
    /// ARMAX estimator's with its residual history; with measured inputs,
    /// `φ_t` carries them, so the prediction includes `D̂ v` — give
    /// [`measured_disturbances`](Controller::measured_disturbances) first, or the last
    /// values are held) turned into a
    /// measurement: `y₀ + ŷ` in deviation variables, `y_{t−1} + Δŷ_t` in an
    /// incremental model. `None` until the history is complete. A command
    /// not confirmed by [`applied`](Controller::applied) is confirmed first,
    /// as `control` would.
    fn predicted_measurement(&mut self) -> Option<T> {
        self.confirm_last_command();
        if !self.signals.complete(self.arx.regressor()) {
            return None;
        }
        let vars = self.settings.variables;
        let prev = self.arx.regressor().output_lag(0);
        let target = if let Some(m) = self.measured.as_mut() {
            // with D̂ v: this sample's measured inputs (held if not given yet)
            m.ensure();
            if !m.complete() {
                return None;
            }
            m.form(&vars, self.arx.regressor());
            self.arx.estimator().predict(&m.phi)
        } else {
            self.arx.predict_with(|h, phi| vars.regressor(h, phi))
        };
        self.status.phi_formed = true;
        let y = vars.predicted_measurement(target, prev);
        y.is_finite().then_some(y)
    }

    /// Honoured: `0` skips the next update (the sample still enters the
    /// history), a weight in `(0, 1)` goes to the estimator's
    /// [`update_weighted`](Estimator::update_weighted).
    fn weight_next_update(&mut self, weight: T) -> bool {
        self.status.next_weight = selftune_core::estimator::clamp_weight(weight);
        true
    }

    /// Honoured while the sample is in the history (the last
    /// `outputs().len()` calls): the history the estimator's regressor and
    /// the design read holds `measurement` (in the model's variables) in
    /// place of what the call received; with `lag = 0` it is also the output
    /// held for a later non-finite measurement.
    /// Honoured: the history the estimator's regressor and the design read
    /// holds the measured input (a command not confirmed by `applied` is
    /// confirmed first); the incremental law's base and the design's `u*`
    /// filter keep the applied input.
    fn measured_input(&mut self, u: T) -> bool {
        if !u.is_finite() {
            return false;
        }
        self.confirm_last_command();
        self.record_measured(u)
    }

    fn revise_measurement(&mut self, lag: usize, measurement: T) -> bool {
        if !measurement.is_finite() {
            return false;
        }
        let ym = self.settings.variables.output(measurement);
        if !self.arx.regressor_mut().replace_output(lag, ym) {
            return false;
        }
        if lag == 0 && self.signals.last_output.is_some() {
            self.signals.last_output = Some(ym);
        }
        true
    }
}

impl<E, D, T> SelfTuningRegulator<E, D, T>
where
    T: Scalar,
    E: Estimator<T>,
    D: Design<T>,
{
    /// The stages of one sample after the last command is confirmed and
    /// the measured inputs are in their history (`refused`: the loop's
    /// values were refused and held).
    #[inline(always)]
    fn sample(&mut self, reference: T, measurement: T, refused: bool) -> T {
        let weight = core::mem::replace(&mut self.status.next_weight, T::one());

        // φ_t formed by a prediction serves this sample's update only
        let formed = core::mem::take(&mut self.status.phi_formed);
        let warming = self.start_health();
        if refused {
            self.status.health.insert(Health::MEASUREMENT_REJECTED);
        }
        let Some(ym) = self.take_measurement(measurement) else {
            if warming {
                // keep the PRBS clock running so the sequence stays aligned
                let _ = self.warm_up_input();
            }
            return self.limit(self.input.last_applied);
        };
        self.update_estimator(ym, weight, formed);
        let (verdict, projected) = self.check_model();
        if projected {
            self.status.health.insert(Health::PROJECTED);
        }
        self.status.health.insert(verdict.health());
        let command = if warming {
            self.warm_up_input()
        } else if verdict == Verdict::NoModel {
            self.input.last_applied
        } else {
            self.design_input(reference) + self.supervision.dither(&mut self.status.health)
        };
        self.limit(command)
    }
}
