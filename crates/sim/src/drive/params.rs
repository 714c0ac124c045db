//! Parameters of one IPMSM drive: the motor (seed paper Tables 4 and 5), the deviations of the
//! simulated plant from it, the drive's ratings, its controller tuning and its inverter.
//!
//! The diagnoser is given the nominal motor (`r`, `ld`, `lq`, `phi_m`, `np`); the plant uses
//! nominal × `*_plant_factor`, so that the diagnoser's model error is real (DESIGN.md). The
//! drive's own controller is tuned on the nominal values too, as drive firmware would be.

use serde::{Deserialize, Serialize};

/// How the base-speed current reference is chosen from the torque reference.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CurrentStrategy {
    /// Maximum torque per ampere (Morimoto et al., IEEE Trans. Ind. Appl. 26(5), 1990): for
    /// `L_d < L_q` a negative `i_d` adds reluctance torque.
    Mtpa,
    /// `i_d = 0` below base speed (the usual choice for a surface-magnet motor, where it equals
    /// MTPA).
    Id0,
}

/// One motor drive, SI units throughout. Deserialised from a `[motor]` preset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorParams {
    /// Stator resistance per phase (nominal), Ω.
    pub r: f64,
    /// d-axis inductance (nominal), H.
    pub ld: f64,
    /// q-axis inductance (nominal), H. Must not be below `ld` (no reverse saliency).
    pub lq: f64,
    /// Magnet flux linkage (nominal, peak per phase), V·s.
    pub phi_m: f64,
    /// Rotor inertia, kg·m² (on the bench: everything that turns with the rotor).
    pub j: f64,
    /// Viscous friction coefficient, N·m·s/rad.
    pub f: f64,
    /// Pole pairs, -.
    pub np: u32,
    /// Plant resistance / nominal resistance, - (winding temperature).
    pub r_plant_factor: f64,
    /// Plant d-axis inductance / nominal, - (saturation).
    pub ld_plant_factor: f64,
    /// Plant q-axis inductance / nominal, - (saturation).
    pub lq_plant_factor: f64,
    /// Plant magnet flux / nominal, - (magnet temperature).
    pub phi_m_plant_factor: f64,
    /// DC-link voltage, V.
    pub v_dc: f64,
    /// Peak phase-current limit, A.
    pub i_max: f64,
    /// Torque limit, N·m.
    pub t_max: f64,
    /// Mechanical power limit, W.
    pub p_max: f64,
    /// Highest rotor speed the drive is rated for, rad/s (mechanical). Torque limits are
    /// tabulated up to it and held beyond.
    pub max_speed: f64,
    /// Base-speed current strategy: `"mtpa"` or `"id0"`.
    pub control: CurrentStrategy,
    /// Fraction of the linear modulation limit `v_dc/√3` that the current references may use in
    /// steady state (before the dead-time error is subtracted), -; the rest is left to the
    /// current controllers for transients and parameter errors.
    pub voltage_headroom: f64,
    /// Closed-loop bandwidth of the d and q current loops, rad/s.
    pub current_loop_bandwidth: f64,
    /// Bandwidth (natural frequency) of the bench's speed loop, rad/s.
    pub speed_loop_bandwidth: f64,
    /// Inverter dead time, s; 0 switches the dead-time model off.
    pub dead_time: f64,
    /// PWM switching frequency, Hz.
    pub switching_frequency: f64,
    /// Phase current below which the dead-time voltage error falls linearly to zero, A
    /// (output-capacitance charging during the dead time).
    pub dead_time_current_band: f64,
}

/// A parameter that is out of range, naming the field.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("motor parameter `{field}` = {value}: {reason}")]
pub struct ParamError {
    /// The offending field of [`MotorParams`].
    pub field: &'static str,
    /// Its value.
    pub value: f64,
    /// What is required of it.
    pub reason: &'static str,
}

fn positive(field: &'static str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ParamError {
            field,
            value,
            reason: "must be finite and > 0",
        })
    }
}

fn non_negative(field: &'static str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ParamError {
            field,
            value,
            reason: "must be finite and >= 0",
        })
    }
}

impl MotorParams {
    /// Checks every field; the error names the first one out of range.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("r", self.r)?;
        positive("ld", self.ld)?;
        positive("lq", self.lq)?;
        positive("phi_m", self.phi_m)?;
        positive("j", self.j)?;
        non_negative("f", self.f)?;
        if self.np == 0 {
            return Err(ParamError {
                field: "np",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        positive("r_plant_factor", self.r_plant_factor)?;
        positive("ld_plant_factor", self.ld_plant_factor)?;
        positive("lq_plant_factor", self.lq_plant_factor)?;
        positive("phi_m_plant_factor", self.phi_m_plant_factor)?;
        if self.lq < self.ld || self.lq * self.lq_plant_factor < self.ld * self.ld_plant_factor {
            return Err(ParamError {
                field: "lq",
                value: self.lq,
                reason: "must be >= ld (nominal and plant): reverse saliency is not modelled",
            });
        }
        positive("v_dc", self.v_dc)?;
        positive("i_max", self.i_max)?;
        positive("t_max", self.t_max)?;
        positive("p_max", self.p_max)?;
        positive("max_speed", self.max_speed)?;
        positive("voltage_headroom", self.voltage_headroom)?;
        if self.voltage_headroom > 1.0 {
            return Err(ParamError {
                field: "voltage_headroom",
                value: self.voltage_headroom,
                reason: "must be <= 1 (a fraction of v_dc/sqrt(3))",
            });
        }
        positive("current_loop_bandwidth", self.current_loop_bandwidth)?;
        positive("speed_loop_bandwidth", self.speed_loop_bandwidth)?;
        non_negative("dead_time", self.dead_time)?;
        positive("switching_frequency", self.switching_frequency)?;
        positive("dead_time_current_band", self.dead_time_current_band)?;
        if self.dead_time * self.switching_frequency >= 0.5 {
            return Err(ParamError {
                field: "dead_time",
                value: self.dead_time,
                reason: "must be shorter than half a switching period",
            });
        }
        Ok(())
    }

    /// Electromagnetic torque of the nominal motor at `(id, iq)`, N·m:
    /// `T_e = 1.5 n_p (φ_m i_q + (L_d − L_q) i_d i_q)` (ERRATA.md, section 3).
    pub fn nominal_torque(&self, id: f64, iq: f64) -> f64 {
        1.5 * f64::from(self.np) * iq * (self.phi_m + (self.ld - self.lq) * id)
    }

    /// The linear-modulation voltage limit `v_dc/√3`, V (peak phase voltage of space-vector
    /// PWM without overmodulation).
    pub fn voltage_limit(&self) -> f64 {
        self.v_dc / SQRT_3
    }
}

pub(crate) const SQRT_3: f64 = 1.732_050_807_568_877_2;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::preset::{PresetKind, load};

    #[test]
    fn both_presets_load_and_validate() {
        for name in ["ac6-100kw-ipmsm", "lab-pmsm"] {
            let p: MotorParams = load(PresetKind::Motor, name).unwrap();
            p.validate().unwrap();
        }
    }

    #[test]
    fn presets_carry_the_paper_tables() {
        let a: MotorParams = load(PresetKind::Motor, "ac6-100kw-ipmsm").unwrap();
        // Table 4.
        assert_eq!(
            (a.r, a.ld, a.lq, a.phi_m, a.j, a.f, a.np),
            (8.296e-3, 0.174e-3, 0.293e-3, 71.115e-3, 0.089, 0.005, 4)
        );
        assert_eq!(a.control, CurrentStrategy::Mtpa);
        let l: MotorParams = load(PresetKind::Motor, "lab-pmsm").unwrap();
        // Table 5: R = 2/3 Ω, L_d = L_q = 0.51/3 mH.
        assert!((l.r - 2.0 / 3.0).abs() < 1e-12);
        assert!((l.ld - 0.17e-3).abs() < 1e-15 && l.ld == l.lq);
        assert_eq!((l.phi_m, l.np), (1.25e-3, 4));
        assert_eq!(l.control, CurrentStrategy::Id0);
    }

    #[test]
    fn validate_names_the_field() {
        let mut p: MotorParams = load(PresetKind::Motor, "lab-pmsm").unwrap();
        p.lq = -1.0;
        assert_eq!(p.validate().unwrap_err().field, "lq");
        let mut p: MotorParams = load(PresetKind::Motor, "ac6-100kw-ipmsm").unwrap();
        p.lq = 0.1e-3; // below ld
        assert_eq!(p.validate().unwrap_err().field, "lq");
        p.lq = 0.293e-3;
        p.voltage_headroom = 1.2;
        assert_eq!(p.validate().unwrap_err().field, "voltage_headroom");
        p.voltage_headroom = 0.95;
        p.dead_time = 1e-3;
        assert!(p.validate().unwrap_err().to_string().contains("dead_time"));
    }

    #[test]
    fn unknown_fields_are_rejected() {
        let mut over = toml::Table::new();
        over.insert("r_typo".into(), toml::Value::Float(1.0));
        let e = crate::preset::Preset::builtin(PresetKind::Motor, "lab-pmsm")
            .unwrap()
            .build::<MotorParams>(PresetKind::Motor, &over)
            .unwrap_err();
        assert!(e.to_string().contains("r_typo"), "{e}");
    }
}
