//! Settings of the low-level diagnoser. [`LowLevelConfig::set`] overrides them by the names
//! below, which a scenario's `[diagnosis]` table uses.
//!
//! | name | meaning | unit | default |
//! | --- | --- | --- | --- |
//! | `lowlevel.sequential.phase_drift`, `lowlevel.sequential.position_drift` (`lowlevel.sequential.drift`: all) | drift ν of the CUSUM on envelope / threshold ([`crate::sequential`]) of r13 and r14, and of `|r_θ|` | share of the threshold | 0.5 |
//! | `lowlevel.sequential.phase_h`, `lowlevel.sequential.position_h` | its decision thresholds for r13 and r14, and for `|r_θ|` | s | 0: off |
//! | `lowlevel.plausibility` | range, rate and flatline checks of the phase currents, angle and speed in front of the residuals ([`crate::plausibility::motor`]) | switch | 1 |
//! | `lowlevel.filter.tc` | low-pass of the phase residuals against sensor noise | s | 2e-4 |
//! | `lowlevel.envelope.tc` | decay of the residual envelope and of the threshold's hold | s | 0.03 |
//! | `lowlevel.observer.correction_tc` | output injection of the model current (0: off) | s | 0 |
//! | `lowlevel.observer.resistance_tc` | time constant of the resistance learning (0: off) | s | 0 |
//! | `lowlevel.inverter.memory` | memory of the fit of the dead-time voltage and the flux error ([`super::voltage_error`]; 0: the declared values as they are) | s | 10 |
//! | `lowlevel.inverter.c_dt_learned` | relative uncertainty left of a learnt dead-time voltage | - | 0.1 |
//! | `lowlevel.inverter.learn_max` | upper bound of the learnt dead-time voltage | fraction of `v_dc` | 0.03 |
//! | `lowlevel.inverter.min_current` | the fit takes samples above this current | fraction of `i_max` | 0.1 |
//! | `lowlevel.inverter.hold_time` | the learning is held this long after a flag | s | 0.05 |
//! | `lowlevel.inverter.start_tc` | output injection of the model current while an undeclared dead time is learnt, fading as it is (0: off) | s | 0.002 |
//! | `lowlevel.threshold.c_phi_learned` | relative uncertainty of the learnt `φ_m` (plus angle offset, rad) | - | 0.015 |
//! | `lowlevel.threshold.fixed_mode` | 1: fixed threshold, 0: adaptive | switch | 0 |
//! | `lowlevel.threshold.fixed` | fixed threshold | fraction of `i_max` | 0.1 |
//! | `lowlevel.threshold.c0` | noise floor of the adaptive threshold | fraction of `i_max` | 0.01 |
//! | `lowlevel.threshold.c_r` | relative uncertainty of `R` before learning | - | 0.2 |
//! | `lowlevel.threshold.c_r_learned` | relative uncertainty of the learned `R` | - | 0.05 |
//! | `lowlevel.threshold.c_phi` | relative uncertainty of `φ_m` (plus angle offset, rad) | - | 0.04 |
//! | `lowlevel.threshold.c_dt` | relative uncertainty of the dead-time voltage | - | 0.25 |
//! | `lowlevel.threshold.v0` | voltage uncertainty not covered above | V | 0 |
//! | `lowlevel.position.tc` | low-pass of the position residual `r_θ` | s | 0.004 |
//! | `lowlevel.position.c_theta` | angle offset left after calibration | rad | 0.01 |
//! | `lowlevel.position.c_l` | relative uncertainty of `L_q` (saturation) | - | 0.0 |
//! | `lowlevel.position.current_offset` | current-sensor offset left after calibration | fraction of `i_max` | 0.003 |
//! | `lowlevel.position.v0` | voltage uncertainty of `r_θ` not covered above | V | 0 |
//! | `lowlevel.position.balance` | smaller / larger phase envelope of a rotating residual | - | 0.5 |
//! | `lowlevel.gate.recovery_time` | residuals are judged again this long after a dropout | s | 0.002 |
//! | `lowlevel.debounce.fail_time` | evidence needed to raise an event | s | 0.01 |
//! | `lowlevel.debounce.heal_time` | absence of evidence needed to clear it | s | 0.05 |
//! | `lowlevel.debounce.jump_up`, `lowlevel.debounce.jump_down` | AUTOSAR jumps to 0 | switch | 1, 1 |
//!
//! The adaptive threshold (same for r13 and r14, eqs. 45-46) bounds the residual that the
//! model's voltage uncertainty can cause through the residual generator's admittance
//! (see [`super::threshold`]); the position threshold bounds the d-axis share of the same
//! uncertainty (see [`super::position`]).
//!
//! Why these values (the diagnoser gets the cold nominal motor; the plant runs hotter):
//!
//! - `c_r = 0.2`: twice the resistance rise of a winding 25 K above its nominal temperature
//!   (copper +0.393 %/K, the presets' `r_plant_factor = 1.10`); a winding 50 K hot still passes.
//! - `c_phi = 0.04`: the magnet 25 K hot loses 3 % of its flux (NdFeB −0.12 %/K,
//!   `phi_m_plant_factor = 0.97`), plus 0.01 rad for the angle calibration (its back-EMF moves
//!   by `φ_m ω_e δ`). This term dominates the phase threshold at speed.
//! - `c_dt = 0.25`: dead time, switching delays and device drops vary by this much around
//!   `t_d f_sw v_dc` over temperature and current in real inverters; the simulator's inverter
//!   has exactly `t_d f_sw v_dc`, so in simulation this is margin.
//! - `c0 = 0.01`: 1 % of `i_max` is about six standard deviations of the low-passed current
//!   noise of the production sensor preset (0.1 % of a 1.5 `i_max` full scale per sample).
//! - `position.c_theta = 0.01` rad: five times the resolver's 2 mrad calibration spread.
//! - `position.current_offset = 0.003`: four times the phase sensors' 0.05 % (of a 1.5 `i_max`
//!   full scale) offset after calibration; it matters inside the dead-time band.
//! - `position.c_l = 0`: the simulator's inductances are exact (no saturation); a real
//!   machine needs its `L_q(i_q)` table or `c_l` ≈ 0.05, which at speed costs sensitivity to
//!   small angle offsets (`ω_e L_q i_q c_l` against `ω_e φ_m Δθ`: 0.1 rad stays detectable
//!   while `c_l |i_q| L_q < 0.05 φ_m`, i.e. below 240 A on the AC6).
//! - `position.tc = 4 ms`: the differentiated current noise `σ L_d / tc` stays near 30 mV on
//!   the AC6, and a position fault is confirmed within 25 ms (the low-pass plus the 10 ms
//!   debounce).
//! - `position.balance = 0.5`: a position fault moves both phase envelopes by the same amount
//!   (the simulator shows a ratio above 0.95); a phase sensor's fault leaves the other phase at
//!   its fault-free level (ratio below 0.2 in every simulated case).
//!
//! Margins measured on the simulator (`tests/diagnosis/low.rs`, sensor noise, 12-bit
//! quantisation, dead time, hot plant): fault-free level/threshold at most 0.26 (r13, r14) and
//! 0.21 (`r_θ`) on the AC6 bench, 0.45 and 0.18 on the lab bench, 0.44 and 0.48 over the
//! vehicle runs (standstill, throttle steps 0 → 0.8 → −0.5, cruise 30-130 km/h).

use crate::highlevel::ConfigError;
use crate::highlevel::DebounceTimes;
use crate::motor::MotorModel;
use crate::sequential::SequentialSettings;

use super::voltage_error::VoltageErrorSettings;

/// The settings of [`super::LowLevelDiagnoser`] (module table for names and defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LowLevelConfig {
    /// `lowlevel.filter.tc`, s.
    pub filter_tc: f64,
    /// `lowlevel.envelope.tc`, s.
    pub envelope_tc: f64,
    /// `lowlevel.observer.correction_tc`, s (0: free-running model).
    pub correction_tc: f64,
    /// `lowlevel.observer.resistance_tc`, s (0: no learning).
    pub resistance_tc: f64,
    /// `lowlevel.inverter.memory`, s (0: no learning).
    pub dead_time_memory: f64,
    /// `lowlevel.inverter.c_dt_learned`, -.
    pub c_dt_learned: f64,
    /// `lowlevel.inverter.learn_max`, fraction of `v_dc`.
    pub dead_time_max: f64,
    /// `lowlevel.inverter.hold_time`, s.
    pub dead_time_hold: f64,
    /// `lowlevel.inverter.min_current`, fraction of `i_max`.
    pub learn_min_current: f64,
    /// `lowlevel.inverter.start_tc`, s.
    pub dead_time_start_tc: f64,
    /// `lowlevel.threshold.c_phi_learned`, -.
    pub c_phi_learned: f64,
    /// `lowlevel.threshold.fixed_mode`.
    pub fixed_threshold: bool,
    /// The plausibility checks of the phase currents and the position channels
    /// ([`crate::plausibility::motor`]) in front of the residuals; `lowlevel.plausibility`, a
    /// switch (on by default).
    pub plausibility: bool,
    /// `lowlevel.threshold.fixed`, fraction of `i_max`.
    pub fixed: f64,
    /// `lowlevel.threshold.c0`, fraction of `i_max`.
    pub c0: f64,
    /// `lowlevel.threshold.c_r`, -.
    pub c_r: f64,
    /// `lowlevel.threshold.c_r_learned`, -.
    pub c_r_learned: f64,
    /// `lowlevel.threshold.c_phi`, -.
    pub c_phi: f64,
    /// `lowlevel.threshold.c_dt`, -.
    pub c_dt: f64,
    /// `lowlevel.threshold.v0`, V.
    pub v0: f64,
    /// `lowlevel.position.tc`, s.
    pub position_tc: f64,
    /// `lowlevel.position.c_theta`, rad.
    pub position_c_theta: f64,
    /// `lowlevel.position.c_l`, -.
    pub position_c_l: f64,
    /// `lowlevel.position.current_offset`, fraction of `i_max`.
    pub position_current_offset: f64,
    /// `lowlevel.position.v0`, V.
    pub position_v0: f64,
    /// `lowlevel.position.balance`, -.
    pub balance: f64,
    /// `lowlevel.gate.recovery_time`, s.
    pub recovery_time: f64,
    /// Debouncing (`lowlevel.debounce.*`).
    pub debounce: DebounceTimes,
    /// The sequential test beside the thresholds ([`crate::sequential`]) of the envelopes of
    /// r13, r14 and `|r_θ|` (`lowlevel.sequential.*`).
    pub sequential: SequentialSettings<3>,
}

impl Default for LowLevelConfig {
    fn default() -> Self {
        LowLevelConfig {
            filter_tc: 2e-4,
            envelope_tc: 0.03,
            correction_tc: 0.0,
            resistance_tc: 0.0,
            dead_time_memory: 10.0,
            c_dt_learned: 0.1,
            dead_time_max: 0.03,
            dead_time_hold: 0.05,
            learn_min_current: 0.1,
            dead_time_start_tc: 0.002,
            c_phi_learned: 0.015,
            fixed_threshold: false,
            plausibility: true,
            fixed: 0.1,
            c0: 0.01,
            c_r: 0.2,
            c_r_learned: 0.05,
            c_phi: 0.04,
            c_dt: 0.25,
            v0: 0.0,
            position_tc: 0.004,
            position_c_theta: 0.01,
            position_c_l: 0.0,
            position_current_offset: 0.003,
            position_v0: 0.0,
            balance: 0.5,
            recovery_time: 0.002,
            debounce: DebounceTimes {
                fail_time: 0.01,
                heal_time: 0.05,
                jump_up: true,
                jump_down: true,
            },
            sequential: SequentialSettings::OFF,
        }
    }
}

fn finite_min(key: &str, value: f64, strict: bool) -> Result<f64, ConfigError> {
    if value.is_finite() && (value > 0.0 || (!strict && value == 0.0)) {
        Ok(value)
    } else if strict {
        Err(ConfigError::invalid(key, "must be finite and > 0"))
    } else {
        Err(ConfigError::invalid(key, "must be finite and >= 0"))
    }
}

fn switch(key: &str, value: f64) -> Result<bool, ConfigError> {
    if value == 0.0 {
        Ok(false)
    } else if value == 1.0 {
        Ok(true)
    } else {
        Err(ConfigError::invalid(key, "a switch: 0 (off) or 1 (on)"))
    }
}

impl LowLevelConfig {
    /// The voltage-error learning of motor `m` ([`super::voltage_error`]): a declared dead-time
    /// voltage `m.dead_time_voltage` is kept (its uncertainty `c_dt` of it), an undeclared one
    /// is learnt from 0 with the prior standard deviation `learn_max v_dc` (also its upper
    /// bound); the flux error has the prior mean 0 and standard deviation `c_phi φ_m`, the
    /// resistance error the prior mean 0 and standard deviation `c_r R`.
    pub fn voltage_error(&self, m: &MotorModel) -> VoltageErrorSettings {
        let declared = m.dead_time_voltage;
        let max = (self.dead_time_max * m.v_dc).max(declared);
        VoltageErrorSettings {
            declared,
            max,
            // A declared dead time is taken as known to `c_dt` and not refined: at a steady
            // operating point it and the flux are one unknown, and the prior split a 3 % weak
            // magnet into a dead time 5 % low, which the low currents of the next cruise
            // showed as 10-20 A of r13, r14 (broad campaign: 19 low-level false alarms in
            // 2.1 fault-free hours against 0 with the declared value kept).
            dead_time_sigma: if m.dead_time_declared { 0.0 } else { max },
            dead_time_floor: if m.dead_time_declared {
                self.c_dt
            } else {
                self.c_dt_learned.min(self.c_dt)
            },
            flux_sigma: self.c_phi * m.phi_m,
            flux_floor: self.c_phi_learned.min(self.c_phi) * m.phi_m,
            resistance_sigma: self.c_r * m.r,
            resistance_floor: self.c_r_learned.min(self.c_r) * m.r,
            memory: self.dead_time_memory,
            hold_time: self.dead_time_hold,
            min_current: self.learn_min_current * m.i_max,
            noise0: (0.01 * m.v_dc) * (0.01 * m.v_dc),
        }
    }

    /// Overrides one setting by its full name (module table). The error names the key.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ConfigError> {
        let pos = |v| finite_min(name, v, true);
        let nonneg = |v| finite_min(name, v, false);
        let Some(key) = name.strip_prefix("lowlevel.") else {
            return Err(ConfigError::unknown(name));
        };
        match key {
            "filter.tc" => self.filter_tc = nonneg(value)?,
            "envelope.tc" => self.envelope_tc = pos(value)?,
            "observer.correction_tc" => self.correction_tc = nonneg(value)?,
            "observer.resistance_tc" => self.resistance_tc = nonneg(value)?,
            "inverter.memory" => self.dead_time_memory = nonneg(value)?,
            "inverter.c_dt_learned" => self.c_dt_learned = nonneg(value)?,
            "inverter.learn_max" => {
                self.dead_time_max = if (0.0..=0.5).contains(&value) {
                    value
                } else {
                    return Err(ConfigError::invalid(
                        name,
                        "must be within 0..0.5 (of v_dc)",
                    ));
                }
            }
            "inverter.hold_time" => self.dead_time_hold = nonneg(value)?,
            "inverter.min_current" => self.learn_min_current = nonneg(value)?,
            "inverter.start_tc" => self.dead_time_start_tc = nonneg(value)?,
            "threshold.c_phi_learned" => self.c_phi_learned = nonneg(value)?,
            "threshold.c_r_learned" => self.c_r_learned = nonneg(value)?,
            "threshold.fixed_mode" => self.fixed_threshold = switch(name, value)?,
            "plausibility" => self.plausibility = switch(name, value)?,
            "threshold.fixed" => self.fixed = pos(value)?,
            "threshold.c0" => self.c0 = nonneg(value)?,
            "threshold.c_r" => self.c_r = nonneg(value)?,
            "threshold.c_phi" => self.c_phi = nonneg(value)?,
            "threshold.c_dt" => self.c_dt = nonneg(value)?,
            "threshold.v0" => self.v0 = nonneg(value)?,
            "position.tc" => self.position_tc = pos(value)?,
            "position.c_theta" => self.position_c_theta = nonneg(value)?,
            "position.c_l" => self.position_c_l = nonneg(value)?,
            "position.current_offset" => self.position_current_offset = nonneg(value)?,
            "position.v0" => self.position_v0 = nonneg(value)?,
            "position.balance" => {
                self.balance = if (0.0..=1.0).contains(&value) {
                    value
                } else {
                    return Err(ConfigError::invalid(name, "must be within 0..1"));
                }
            }
            "gate.recovery_time" => self.recovery_time = nonneg(value)?,
            "debounce.fail_time" => self.debounce.fail_time = nonneg(value)?,
            "debounce.heal_time" => self.debounce.heal_time = nonneg(value)?,
            "debounce.jump_up" => self.debounce.jump_up = switch(name, value)?,
            "debounce.jump_down" => self.debounce.jump_down = switch(name, value)?,
            "sequential.drift" | "sequential.phase_drift" | "sequential.position_drift" => {
                let v = if value > 0.0 && value < 1.0 {
                    value
                } else {
                    return Err(ConfigError::invalid(name, "must be within (0, 1)"));
                };
                let lanes = match key {
                    "sequential.phase_drift" => 0..2,
                    "sequential.position_drift" => 2..3,
                    _ => 0..3,
                };
                for d in self
                    .sequential
                    .drift
                    .iter_mut()
                    .take(lanes.end)
                    .skip(lanes.start)
                {
                    *d = v;
                }
            }
            "sequential.phase_h" => {
                let h = nonneg(value)?;
                self.sequential.h[0] = h;
                self.sequential.h[1] = h;
            }
            "sequential.position_h" => self.sequential.h[2] = nonneg(value)?,
            _ => return Err(ConfigError::unknown(name)),
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::highlevel::ConfigErrorKind;

    #[test]
    fn names_set_fields_and_bad_keys_are_named() {
        let mut c = LowLevelConfig::default();
        c.set("lowlevel.threshold.c0", 0.02).unwrap();
        c.set("lowlevel.debounce.fail_time", 0.02).unwrap();
        c.set("lowlevel.threshold.fixed_mode", 1.0).unwrap();
        assert_eq!(
            (c.c0, c.debounce.fail_time, c.fixed_threshold),
            (0.02, 0.02, true)
        );
        for k in ["lowlevel.threshold.c9", "threshold.c0", "lowlevel.", ""] {
            let e = c.set(k, 1.0).unwrap_err();
            assert_eq!((e.kind(), e.key()), (ConfigErrorKind::UnknownKey, k));
        }
        let e = c.set("lowlevel.envelope.tc", 0.0).unwrap_err();
        assert_eq!(
            (e.kind(), e.key()),
            (ConfigErrorKind::InvalidValue, "lowlevel.envelope.tc")
        );
        assert!(c.set("lowlevel.threshold.c_r", f64::NAN).is_err());
        assert!(c.set("lowlevel.debounce.jump_up", 0.5).is_err());
    }

    /// The lanes were chosen by the full name, `lowlevel.` included, so every drift key set
    /// all three: `campaigns/calibrated.toml`'s position drift of 0.4 replaced the phase drift
    /// of 0.7, and the phase CUSUM summed a braking drive's fault-free envelope (0.67 of its
    /// threshold) into alarms on all four motors at once.
    #[test]
    fn the_position_drift_leaves_the_phase_drift_alone() {
        let mut c = LowLevelConfig::default();
        c.set("lowlevel.sequential.phase_drift", 0.7).unwrap();
        c.set("lowlevel.sequential.position_drift", 0.4).unwrap();
        assert_eq!(c.sequential.drift, [0.7, 0.7, 0.4]);
        c.set("lowlevel.sequential.drift", 0.6).unwrap();
        assert_eq!(c.sequential.drift, [0.6; 3]);
        c.set("lowlevel.sequential.phase_h", 1.5).unwrap();
        c.set("lowlevel.sequential.position_h", 0.1).unwrap();
        assert_eq!(c.sequential.h, [1.5, 1.5, 0.1]);
    }
}
