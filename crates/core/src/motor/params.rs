//! Nominal motor and inverter data the low-level diagnoser uses (seed paper Tables 4 and 5).

use crate::highlevel::ConfigError;

/// Nominal parameters of one drive, SI units.
///
/// `dead_time_voltage` and `dead_time_band` describe the inverter's average dead-time error
/// (see [`super::inverter`]); a drive whose logged voltage already includes dead-time
/// compensation sets `dead_time_voltage = 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorModel {
    /// Stator resistance per phase, Ω.
    pub r: f64,
    /// d-axis inductance, H.
    pub ld: f64,
    /// q-axis inductance, H.
    pub lq: f64,
    /// Magnet flux linkage (peak per phase), V·s.
    pub phi_m: f64,
    /// Pole pairs, -.
    pub np: f64,
    /// Peak phase-current rating, A (scales the noise part of the threshold).
    pub i_max: f64,
    /// Per-phase dead-time voltage error `t_d f_sw v_dc` at large current, V (0: not modelled).
    pub dead_time_voltage: f64,
    /// Phase current below which the dead-time error falls linearly to zero, A (> 0).
    pub dead_time_band: f64,
    /// DC-link voltage, V (bounds the learnt dead-time voltage, `lowlevel.inverter.learn_max`).
    pub v_dc: f64,
    /// `dead_time_voltage` was declared (known to `lowlevel.threshold.c_dt`); `false`: the
    /// drive's inverter is unknown and its dead time is learnt from 0
    /// ([`crate::lowlevel::voltage_error`]).
    pub dead_time_declared: bool,
}

impl MotorModel {
    /// Checks every field; the error names the first one out of range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let pos = |k: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ConfigError::invalid(k, "must be finite and > 0"))
            }
        };
        pos("motor.r", self.r)?;
        pos("motor.ld", self.ld)?;
        pos("motor.lq", self.lq)?;
        pos("motor.phi_m", self.phi_m)?;
        pos("motor.np", self.np)?;
        pos("motor.i_max", self.i_max)?;
        pos("motor.dead_time_band", self.dead_time_band)?;
        pos("motor.v_dc", self.v_dc)?;
        if !(self.dead_time_voltage.is_finite() && self.dead_time_voltage >= 0.0) {
            return Err(ConfigError::invalid(
                "motor.dead_time_voltage",
                "must be finite and >= 0",
            ));
        }
        Ok(())
    }
}

/// The seed paper's Table 4 motor (AC6 100 kW IPMSM, 288 V) with the dead-time voltage
/// `dead_time_voltage` (V), for the crate's tests.
#[cfg(test)]
pub(crate) fn table4(dead_time_voltage: f64) -> MotorModel {
    MotorModel {
        r: 8.296e-3,
        ld: 0.174e-3,
        lq: 0.293e-3,
        phi_m: 71.115e-3,
        np: 4.0,
        i_max: 500.0,
        dead_time_voltage,
        dead_time_band: 5.0,
        v_dc: 288.0,
        dead_time_declared: true,
    }
}
