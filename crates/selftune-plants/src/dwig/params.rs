//! The DWIG's parameters: the equivalent-circuit table of the reference
//! machine ([`DwigParameters`], the scenario keys) and the inductance-matrix
//! form the model integrates ([`DwigCircuit`], the seed's notation).
//!
//! Per axis ψ = L·i with one symmetric positive-definite matrix
//!
//! ```text
//!       | L11  M12  M1r |   L11 = Ll1 + L12s + Lm        Lrr = Llr' + Lm
//!   L = | M12  L22  M2r |   L22 = n2² (Ll2' + L12s + Lm) M12 = n2 (L12s + Lm)
//!       | M1r  M2r  Lrr |   M1r = Lm                     M2r = n2 Lm
//! ```
//!
//! and the excitation winding's real resistance is `R2 = n2² R2'`.

use serde::{Deserialize, Serialize};

use crate::error::{finite, non_negative, positive, ParameterError};

/// The equivalent-circuit parameters of a double-winded induction generator,
/// with the reference machine's key names (each field's documentation names its unit).
///
/// Quantities of winding 2 and of the rotor marked "referred" are referred to
/// winding 1. `Default` is the reference machine: 7.5 kW frame, 400 V, 50 Hz,
/// 4 poles. The last three fields are the nominal inputs (the operating
/// conditions a [`Dwig`](crate::Dwig) starts from).
///
/// In a file, every key is optional (missing keys take the reference value)
/// and an unknown key is an error.
///
/// # Examples
///
/// ```
/// use selftune_plants::DwigParameters;
///
/// let p: DwigParameters = serde_json::from_str(r#"{ "consumer_resistance": 40.0 }"#).unwrap();
/// assert_eq!(p.consumer_resistance, 40.0);
/// assert_eq!(p.r1, 1.2);
/// let c = p.circuit().unwrap();
/// assert!((c.inductance.l22 - 0.149428571).abs() < 1e-8);
/// assert!((c.r2 - 1.363606733).abs() < 1e-8);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DwigParameters {
    /// f₁, the supply frequency of the excitation source, Hz.
    pub frequency: f64,
    /// p, the number of pole pairs.
    pub pole_pairs: u32,
    /// R1, the load winding's resistance, Ω.
    pub r1: f64,
    /// R2′, the excitation winding's resistance referred to winding 1, Ω.
    pub r2: f64,
    /// Rr′, the rotor resistance referred to winding 1, Ω.
    pub r3: f64,
    /// Ll1, the load winding's leakage inductance, H.
    pub leakage1: f64,
    /// Ll2′, the excitation winding's leakage inductance (referred), H.
    pub leakage2: f64,
    /// Llr′, the rotor leakage inductance (referred), H.
    pub leakage3: f64,
    /// L12s, the mutual slot leakage of the two stator windings (referred), H.
    pub mutual_leakage: f64,
    /// Lm, the magnetizing inductance, H.
    pub magnetizing: f64,
    /// n₂ = N₂/N₁, the turns ratio of the excitation winding to the load winding.
    pub turns_ratio: f64,
    /// J_m, the moment of inertia of the shaft, kg·m².
    pub inertia: f64,
    /// F, the viscous friction coefficient, N·m·s/rad.
    pub friction: f64,
    /// Rc, the consumer resistance per phase (star equivalent), Ω.
    pub consumer_resistance: f64,
    /// T_m, the prime mover's torque, N·m.
    pub mechanical_torque: f64,
    /// U_exc, the excitation voltage (RMS line-to-line), V.
    pub excitation_voltage: f64,
}

impl Default for DwigParameters {
    fn default() -> Self {
        Self {
            frequency: 50.0,
            pole_pairs: 2,
            r1: 1.20,
            r2: 1.20,
            r3: 0.55,
            leakage1: 5.0e-3,
            leakage2: 5.0e-3,
            leakage3: 5.0e-3,
            mutual_leakage: 1.5e-3,
            magnetizing: 0.125,
            turns_ratio: 1.065992,
            inertia: 0.25,
            friction: 0.003,
            consumer_resistance: 32.0,
            mechanical_torque: 36.0,
            excitation_voltage: 462.0,
        }
    }
}

impl DwigParameters {
    /// Checks every field.
    ///
    /// # Errors
    ///
    /// A [`ParameterError`] naming the first field that is wrong: a
    /// non-positive or non-finite resistance, inductance, inertia, frequency or
    /// turns ratio; zero pole pairs; a negative friction or excitation voltage; a
    /// non-finite torque; an infinite consumer resistance (an open circuit is
    /// not modelled).
    pub fn validate(&self) -> Result<(), ParameterError> {
        positive("frequency", self.frequency)?;
        if self.pole_pairs == 0 {
            return Err(ParameterError::new("pole_pairs", 0.0, "must be at least 1"));
        }
        positive("r1", self.r1)?;
        positive("r2", self.r2)?;
        positive("r3", self.r3)?;
        positive("leakage1", self.leakage1)?;
        positive("leakage2", self.leakage2)?;
        positive("leakage3", self.leakage3)?;
        non_negative("mutual_leakage", self.mutual_leakage)?;
        positive("magnetizing", self.magnetizing)?;
        positive("turns_ratio", self.turns_ratio)?;
        positive("inertia", self.inertia)?;
        non_negative("friction", self.friction)?;
        validate_inputs(
            self.consumer_resistance,
            self.mechanical_torque,
            self.excitation_voltage,
        )
    }

    /// The inductance-matrix form of these parameters (the spec's derived values).
    ///
    /// # Errors
    ///
    /// As [`validate`](Self::validate).
    pub fn circuit(&self) -> Result<DwigCircuit, ParameterError> {
        self.validate()?;
        let n2 = self.turns_ratio;
        let lm = self.magnetizing;
        let c = DwigCircuit {
            frequency: self.frequency,
            pole_pairs: self.pole_pairs,
            r1: self.r1,
            r2: n2 * n2 * self.r2,
            r3: self.r3,
            inductance: InductanceMatrix {
                l11: self.leakage1 + self.mutual_leakage + lm,
                l22: n2 * n2 * (self.leakage2 + self.mutual_leakage + lm),
                lrr: self.leakage3 + lm,
                m12: n2 * (self.mutual_leakage + lm),
                m1r: lm,
                m2r: n2 * lm,
            },
            inertia: self.inertia,
            friction: self.friction,
            consumer_resistance: self.consumer_resistance,
            mechanical_torque: self.mechanical_torque,
            excitation_voltage: self.excitation_voltage,
        };
        c.validate()?;
        Ok(c)
    }
}

/// Checks the three operating inputs.
pub(crate) fn validate_inputs(rc: f64, tm: f64, u: f64) -> Result<(), ParameterError> {
    if rc == f64::INFINITY {
        return Err(ParameterError::new(
            "consumer_resistance",
            rc,
            "must be finite: an open circuit (Rc → ∞) is not modelled",
        ));
    }
    positive("consumer_resistance", rc)?;
    finite("mechanical_torque", tm)?;
    non_negative("excitation_voltage", u)
}

/// The per-axis inductance matrix `L` (symmetric; winding 1, winding 2 with its
/// real turns, rotor referred to winding 1), H.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InductanceMatrix {
    /// L11, the load winding's self inductance.
    pub l11: f64,
    /// L22, the excitation winding's self inductance.
    pub l22: f64,
    /// Lrr, the rotor's self inductance.
    pub lrr: f64,
    /// M12, the mutual inductance of the two stator windings.
    pub m12: f64,
    /// M1r, the mutual inductance of the load winding and the rotor.
    pub m1r: f64,
    /// M2r, the mutual inductance of the excitation winding and the rotor.
    pub m2r: f64,
}

impl InductanceMatrix {
    /// The matrix as rows `[1, 2, r]`.
    pub fn matrix(&self) -> [[f64; 3]; 3] {
        [
            [self.l11, self.m12, self.m1r],
            [self.m12, self.l22, self.m2r],
            [self.m1r, self.m2r, self.lrr],
        ]
    }

    /// The inverse `Γ = L⁻¹` (symmetric), when `L` is positive definite.
    ///
    /// # Errors
    ///
    /// [`ParameterError`] naming `inductance` when an entry is not finite or
    /// `L` is not positive definite (the value is the failing leading minor).
    pub fn inverse(&self) -> Result<[[f64; 3]; 3], ParameterError> {
        for (name, v) in [
            ("inductance.l11", self.l11),
            ("inductance.l22", self.l22),
            ("inductance.lrr", self.lrr),
            ("inductance.m12", self.m12),
            ("inductance.m1r", self.m1r),
            ("inductance.m2r", self.m2r),
        ] {
            finite(name, v)?;
        }
        let l = self.matrix();
        let minor2 = l[0][0] * l[1][1] - l[0][1] * l[1][0];
        // Cofactors of the symmetric matrix.
        let c00 = l[1][1] * l[2][2] - l[1][2] * l[2][1];
        let c01 = -(l[1][0] * l[2][2] - l[1][2] * l[2][0]);
        let c02 = l[1][0] * l[2][1] - l[1][1] * l[2][0];
        let det = l[0][0] * c00 + l[0][1] * c01 + l[0][2] * c02;
        let pd_err = |v| {
            ParameterError::new(
                "inductance",
                v,
                "the inductance matrix must be symmetric positive definite",
            )
        };
        if l[0][0] <= 0.0 {
            return Err(pd_err(l[0][0]));
        }
        if minor2 <= 0.0 {
            return Err(pd_err(minor2));
        }
        // Relative test: det must be clearly positive against the scale of L³.
        let scale = l[0][0] * l[1][1] * l[2][2];
        if det <= 1e-12 * scale || !det.is_finite() {
            return Err(pd_err(det));
        }
        let c11 = l[0][0] * l[2][2] - l[0][2] * l[2][0];
        let c12 = -(l[0][0] * l[2][1] - l[0][1] * l[2][0]);
        let c22 = l[0][0] * l[1][1] - l[0][1] * l[1][0];
        let inv = [
            [c00 / det, c01 / det, c02 / det],
            [c01 / det, c11 / det, c12 / det],
            [c02 / det, c12 / det, c22 / det],
        ];
        Ok(inv)
    }
}

/// The DWIG in the inductance-matrix form it is integrated in (the seed's
/// notation): resistances of the real windings, the matrix `L`, the shaft and
/// the nominal inputs.
///
/// # Examples
///
/// ```
/// use selftune_plants::{DwigCircuit, DwigParameters};
///
/// let c = DwigParameters::default().circuit().unwrap();
/// let mut bad = c;
/// bad.inductance.m12 = 0.5; // |M12| > √(L11·L22): not positive definite
/// assert_eq!(bad.validate().unwrap_err().field, "inductance");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DwigCircuit {
    /// f₁, Hz.
    pub frequency: f64,
    /// p, pole pairs.
    pub pole_pairs: u32,
    /// R1, the load winding's resistance, Ω.
    pub r1: f64,
    /// R2, the excitation winding's real resistance (`n2² R2′`), Ω.
    pub r2: f64,
    /// Rr, the rotor resistance referred to winding 1, Ω.
    pub r3: f64,
    /// The per-axis inductance matrix.
    pub inductance: InductanceMatrix,
    /// J_m, kg·m².
    pub inertia: f64,
    /// F, N·m·s/rad.
    pub friction: f64,
    /// Rc, nominal, Ω.
    pub consumer_resistance: f64,
    /// T_m, nominal, N·m.
    pub mechanical_torque: f64,
    /// U_exc, nominal, V (RMS line-to-line).
    pub excitation_voltage: f64,
}

impl DwigCircuit {
    /// Checks every field, including that `L` is positive definite.
    ///
    /// # Errors
    ///
    /// A [`ParameterError`] naming the first field that is wrong.
    pub fn validate(&self) -> Result<(), ParameterError> {
        positive("frequency", self.frequency)?;
        if self.pole_pairs == 0 {
            return Err(ParameterError::new("pole_pairs", 0.0, "must be at least 1"));
        }
        positive("r1", self.r1)?;
        positive("r2", self.r2)?;
        positive("r3", self.r3)?;
        positive("inertia", self.inertia)?;
        non_negative("friction", self.friction)?;
        self.inductance.inverse()?;
        validate_inputs(
            self.consumer_resistance,
            self.mechanical_torque,
            self.excitation_voltage,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn derived_values_match_the_spec() {
        let c = DwigParameters::default().circuit().unwrap();
        let l = c.inductance;
        assert_relative_eq!(l.l11, 0.1315, epsilon = 1e-12);
        assert_relative_eq!(l.l22, 0.149428571, epsilon = 1e-9);
        assert_relative_eq!(l.lrr, 0.13, epsilon = 1e-12);
        assert_relative_eq!(l.m12, 0.134847988, epsilon = 1e-9);
        assert_relative_eq!(l.m1r, 0.125, epsilon = 1e-12);
        assert_relative_eq!(l.m2r, 0.133249, epsilon = 1e-9);
        assert_relative_eq!(c.r2, 1.363606733, epsilon = 1e-9);
        let inv = l.inverse().unwrap();
        let m = l.matrix();
        for i in 0..3 {
            for j in 0..3 {
                let s: f64 = (0..3).map(|k| m[i][k] * inv[k][j]).sum();
                assert_relative_eq!(s, if i == j { 1.0 } else { 0.0 }, epsilon = 1e-9);
            }
        }
    }

    #[test]
    fn bad_fields_are_named() {
        let d = DwigParameters::default();
        let cases: [(DwigParameters, &str); 7] = [
            (DwigParameters { r3: 0.0, ..d }, "r3"),
            (DwigParameters { inertia: -1.0, ..d }, "inertia"),
            (
                DwigParameters {
                    magnetizing: f64::NAN,
                    ..d
                },
                "magnetizing",
            ),
            (DwigParameters { pole_pairs: 0, ..d }, "pole_pairs"),
            (
                DwigParameters {
                    consumer_resistance: f64::INFINITY,
                    ..d
                },
                "consumer_resistance",
            ),
            (
                DwigParameters {
                    excitation_voltage: -1.0,
                    ..d
                },
                "excitation_voltage",
            ),
            (
                DwigParameters {
                    mechanical_torque: f64::NAN,
                    ..d
                },
                "mechanical_torque",
            ),
        ];
        for (p, field) in cases {
            assert_eq!(p.validate().unwrap_err().field, field);
            assert_eq!(p.circuit().unwrap_err().field, field);
        }
        let mut c = d.circuit().unwrap();
        c.inductance.m1r = 0.2;
        assert_eq!(c.validate().unwrap_err().field, "inductance");
        c.inductance.m1r = f64::INFINITY;
        assert_eq!(c.validate().unwrap_err().field, "inductance.m1r");
    }

    #[test]
    fn unknown_keys_are_refused() {
        assert!(serde_json::from_str::<DwigParameters>(r#"{ "r4": 1.0 }"#).is_err());
        let p: DwigParameters = serde_json::from_str("{}").unwrap();
        assert_eq!(p, DwigParameters::default());
    }
}
