//! Settings of the high-level diagnoser that are not vehicle parameters: filters, gates,
//! adaptive thresholds, debouncing. [`HighLevelConfig::set`] overrides them by the names below,
//! which a scenario's `[diagnosis]` table uses.
//!
//! | name | meaning | unit | default | why (measured on the simulator, production sensors) |
//! | --- | --- | --- | --- | --- |
//! | `filter.tc` | input low-pass of r1-r4, r9-r12 and `k_x` (ω, T, v_x, ψ̇, a_x, a_y, δ, v_y,est; slips from filtered speeds, `ω̇` as its difference) | s | 0.2 | slip noise at 20 km/h (0.02 rad/s wheel, 0.01 m/s `v_x` LSB) is ~1e-3 per sample against a 1-3e-3 driving slip; 0.2 s brings the residual noise to ~2 rad/s² rms, a third of the paper fault at throttle 0.2 (11.6 rad/s²); detection 0.2-0.5 s |
//! | `filter.accel_tc` | filtered derivative of `v_x` and equal low-pass in r6 | s | 0.1 | `v_x` quantisation (0.01 m/s) through `s/(Ts+1)`: ~0.06 m/s² rms, max 0.25 of r6's threshold |
//! | `filter.lateral_tc` | low-pass of r5, r7 | s | 0.05 | max 0.15 (r5), 0.4 (r7) of threshold over the suite |
//! | `filter.gps_tc` | low-pass of r8 | s | 0.2 | max 0.45 of threshold |
//! | `filter.spike_median` | median-of-three spike filter on every channel | switch | 1 | |
//! | `plausibility` | range, rate and flatline checks of the vehicle channels in front of the residuals (`crate::plausibility::vehicle`) | switch | 1 | an implausible channel is read as missing and reported as its sensor's fault, with the checks in the event |
//! | `gps.stale_time` | unchanged GPS value releases the held `v_x` of r8 after | s | 0.25 | 2.5 fix periods |
//! | `gate.speed` | speed gate of the bicycle residuals r5-r7 | m/s | 1.5 | eq. 20 is singular at rest |
//! | `gate.slip_speed` | speed gate of r1-r4, r9-r12, `k_x`; slip divisor floor | m/s | 3.0 | below ~10 km/h a 0.1 % slip is below one LSB of `v_x` per m/s; the standstill start showed errors of 5× threshold at 1.5 m/s |
//! | `gate.recovery_time` | a channel is usable after this long without dropout (also the start-up) | s | 1.0 | 5 × `filter.tc`: the start transient of the filters (a run starting out of equilibrium) decays to e^-5 |
//! | `yaw.offset_tc`, `yaw.offset_max` | gyro offset compensation of the slips (`residual::yaw_offset`) | s, rad/s | 1.0, 0.01 | the 0.002 rad/s offset (1σ) gives ±7 rad/s² on r9-r12 at 20 km/h; 0.01 = 5σ, the paper's 0.05 rad/s fault is never learnt |
//! | `yaw.straight`, `yaw.straight_steer`, `yaw.straight_holdoff` | learning only straight ahead: `|ψ̇_est|`, `|δ|`, time since the last steering | rad/s, rad, s | 0.02, 0.001, 1.0 | steering transients (1.5 Hz roll, yaw) must not be learnt as offsets; lane changes showed it |
//! | `radius.offset_tc`, `radius.offset_max`, `radius.hold_time` | rolling-radius calibration of the slips, per wheel (`residual::radius`), and its hold after any residual over threshold or while a high-level event is open | s, -, s | 5.0, 0.02, 1.0 | a ±0.2 % radius error alone alarmed 39 of 40 fault-free campaign runs (before this calibration); learnt slowly from the nominal (a fault at the start must not be learnt), so it serves long drives, not the first seconds; 2 % covers pressure, wear and load |
//! | `radius.prior`, `radius.calibration_time` | calibration phase of an uncalibrated car (`residual::radius`): prior slip-offset uncertainty, which the wheel residuals' thresholds carry (as `S_i σ₀ exp(−n_i/n_cal)`) until the running mean of the phase has learnt it, and the phase's informative time | -, s | 0, 1.0 | 0 trusts `model.r_eff` as calibrated (the seed paper; a simulation's diagnoser has the plant's own radius); a replayed recording gets 1e-3 unless its `meta.toml` sets it (`wheeldiag_session::diagnose`): a data-sheet rolling radius is good to 0.1-0.5 % and a foreign tire may push at zero slip (CommonRoad: 4.8e-4 of slip, 8 rad/s² on r1, r2), which alarmed every clean foreign recording at its first evaluable instant |
//! | `ax.offset_tc`, `ax.offset_max` | accelerometer offset compensation of `k_x` and the loads (r6's straight-ahead mean) | s, m/s² | 1.0, 0.2 | the 0.05 m/s² offset (1σ) is 20 % of `a_x` at throttle 0.2 and moved r1-r4 by ~6 rad/s² through `k_x`; 0.2 = 4σ, the paper's +g fault is never learnt |
//! | `kx.tc` | memory of the online `k_x` (eq. 13, instrumental variable `sign φ`) | s | 0.3 | long enough to average the slip noise (k_x within 2 % of the plant's), short enough to forget a wheel-speed fault within ~0.5 s |
//! | `kx.calibration_tc` | memory of the calibrated `k_x` of r9-r12 (`residual::kx_calibration`): running mean of the online `k_x`, then exponential; held while a residual is over threshold | s | 3.0 | 0 gives eq. (25)'s nominal `k_x`; with it, a 7 % payload and 17 % more rolling resistance put r9-r12 at their thresholds on a 110 km/h cruise; a fault is seen within the debounce, far faster |
//! | `mass.tc`, `mass.min_excitation`, `mass.prior`, `mass.max` | online vehicle mass of the loads and the `k_x` regression (`residual::mass`): forgetting time constant in updated time, smallest `|a_x + g f_r|` that updates, weight of the nominal as seconds at 1 m/s², clamp around the nominal | s, m/s², s, - | 20, 0.15, 0.2, 0.25 | `mass.tc = 0` gives the paper's fixed mass; a ±10 % mass gave more than half the broad campaign's false alarms (207 against 86 with the mass exact, 129 with the fit; 79 with the fit and the front wheels' yaw term); held while residuals are over threshold in any pattern but the four wheels alike |
//! | `kx.hold_time` | `k_x` held this long after r6 fired | s | 0 | off: Table 2's `a_x` column reaches r1-r4 through `k_x` |
//! | `kx.min_excitation` | `k_x` is updated while the eq. 13 divisor exceeds this × m g | 1 | 0.02 | |
//! | `kx.min`, `kx.max` | clamp of `k_x` | 1 | 0.2, 1.5 | |
//! | `threshold.fixed_mode` | 1: fixed thresholds, 0: adaptive (section 2.7) | switch | 0 | |
//! | `threshold.t_hp` | T2 of the adaptive threshold (high-pass) | s | 0.1 | |
//! | `threshold.t_lp` | T3 of the adaptive threshold (smoothing) | s | 0.3 | |
//! | `sequential.rN.drift`, `sequential.drift` (all) | drift ν of r_N's CUSUM on `|r| / th` (`sequential`) | share of the threshold, within (0, 1) | 0.5 | Page's reference value between the fault-free level and the smallest fault to catch; `calibrate --sequential` takes the smallest of a grid that the fault-free runs barely exceed |
//! | `sequential.rN.h` | its decision threshold (also `sequential.rA-rB.h`) | s | 0: off | from the fault-free runs' peaks (`wheeldiag calibrate --sequential`) |
//! | `threshold.rN.c0` | constant part of r_N's threshold | r_N unit | see below | |
//! | `threshold.rN.c1` | static gain on the exciting input | r_N unit / input unit | | |
//! | `threshold.rN.c2` | dynamic gain T1/T2 | r_N unit / input unit | | |
//! | `threshold.rN.cv` | speed term: `cv / max(v_x, gate.slip_speed)` | r_N unit · m/s | | |
//! | `threshold.rN.cl` | gain on the high-passed kinematic lateral acceleration | r_N unit / (m/s²) | | |
//! | `threshold.rN.cy` | gain on the smoothed kinematic yaw rate `v_x δ / l` | r_N unit / (rad/s) | | |
//! | `threshold.rN.ca`, `threshold.rN.cyd`, `threshold.rN.cx`, `threshold.rN.cxd` | gains on the smoothed kinematic lateral acceleration, the dynamic part of the kinematic yaw rate, the smoothed commanded acceleration and its dynamic part (`crate::threshold`) | r_N unit per m/s², per rad/s, per m/s², per m/s² | 0 | fitted by `wheeldiag calibrate --fit` |
//! | `threshold.rN.fixed` | r_N's threshold in fixed mode | r_N unit | | |
//! | `debounce.fail_time` | evidence needed to raise an event | s | 0.2 | the fast residuals (r5-r8, direct sensor comparisons) fire 0.1-0.2 s before the filtered wheel residuals: an a_x fault first raises r6 alone, which matched the steering column |
//! | `debounce.heal_time` | absence of evidence needed to clear it | s | 0.3 | |
//! | `debounce.jump_up`, `debounce.jump_down` | AUTOSAR jump to 0 (switches) | switch | 1, 1 | |
//!
//! `threshold.rA-rB.X` sets X for r_A..r_B at once (e.g. `threshold.r1-r4.c0`). The exciting
//! inputs are those of [`crate::residual::excitation`]. Threshold defaults: r1-r4 and r9-r12
//! (rad/s², input `T_m/I_ω`): c0 2, c1 0.05, c2 0.5, cv 30, cl 1.0, fixed 10, and for the front
//! wheels' r1, r2, r9, r10 cy 15 (the wheel angle's error in the slips; broad campaign: false
//! alarms 129 -> 98 for 0.8 points of detection, on seed 11 69 -> 59 for 0.5): the residual noise
//! scales as `1/v_x` (slip = speed error / speed), ~2 rad/s² rms at 5.6 m/s, so `cv / v` =
//! 5.4 rad/s² there plus c0 covers 3.5 σ; c1 covers a 5 % slope error of the tire fit (the
//! Magic Formula's `K_x/F_z` changes by ~3 % over the wheel loads); cl covers steering
//! transients (roll and load-transfer dynamics, not in eq. 8). Over the fault-free suite
//! (crates/session/tests/diagnosis/high.rs, seeds 1, 3, 11, 23, 42) the largest single-sample
//! `|r|/th` was 1.11 (r9) and no event was raised; the paper's RR torque loss at throttle 0.2
//! reaches 2.2× the threshold. r5 (rad/s, input `v δ/l`): 0.02, 0.2, 1.0, 0.04; r6 (m/s², input
//! `ΣT/(r m)`): 0.5, 0.15, 0.5, 1.0; r7 (m/s², input `v² δ/l`): 0.3, 0.2, 1.0, 0.8; r8 (m/s,
//! input `ΣT/(r m)`, gains in s): 0.2, 0.1, 0.1, 0.3 (unchanged: max 0.15-0.5 of threshold).

use super::error::{ConfigError, fraction, non_negative, positive, switch};
use crate::residual::kx::KxSettings;
use crate::residual::radius::RadiusSettings;
use crate::residual::yaw_offset::YawOffsetSettings;
use crate::residual::{COUNT, ResidualSettings};
use crate::sequential::SequentialSettings;
use crate::threshold::ThresholdConstants;

/// Debounce settings in time units (converted with [`crate::isolation::DebounceParams::from_times`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DebounceTimes {
    /// `debounce.fail_time`, s.
    pub fail_time: f64,
    /// `debounce.heal_time`, s.
    pub heal_time: f64,
    /// `debounce.jump_up`.
    pub jump_up: bool,
    /// `debounce.jump_down`.
    pub jump_down: bool,
}

/// The settings of [`super::HighLevelDiagnoser`] (see the module table for names and defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HighLevelConfig {
    /// Filters, gates and the `k_x` estimator.
    pub residual: ResidualSettings,
    /// `gate.recovery_time`, s.
    pub recovery_time: f64,
    /// `filter.spike_median`.
    pub spike_median: bool,
    /// `plausibility`: the vehicle channels' plausibility checks ([`crate::plausibility`]).
    pub plausibility: bool,
    /// `threshold.fixed_mode`.
    pub fixed_thresholds: bool,
    /// `threshold.t_hp` (T2), s.
    pub threshold_t_hp: f64,
    /// `threshold.t_lp` (T3), s.
    pub threshold_t_lp: f64,
    /// Per-residual threshold constants, index j = r_{j+1}.
    pub thresholds: [ThresholdConstants; COUNT],
    /// Debouncing.
    pub debounce: DebounceTimes,
    /// The sequential test beside the thresholds (`sequential.*`, [`crate::sequential`]).
    pub sequential: SequentialSettings<COUNT>,
}

const fn th(c0: f64, c1: f64, c2: f64, fixed: f64) -> ThresholdConstants {
    ThresholdConstants {
        c0,
        c1,
        c2,
        fixed,
        cv: 0.0,
        cl: 0.0,
        cy: 0.0,
        ca: 0.0,
        cyd: 0.0,
        cx: 0.0,
        cxd: 0.0,
    }
}

impl Default for HighLevelConfig {
    fn default() -> Self {
        let wheel = ThresholdConstants {
            cv: 30.0,
            cl: 1.0,
            ..th(2.0, 0.05, 0.5, 10.0)
        };
        // The front wheels' slips carry the error of their angle to the body (`cy`, see
        // `threshold`): `m l_r σ_ψ̇ / C_f` = 1.1e-4 of slip per rad/s of yaw rate with the
        // filtered gyro noise (0.003 rad/s), 2.8 rad/s² per rad/s on r1, r2; 15 covers 3σ of it
        // (8.5) and a cornering-stiffness error of the same order.
        let front = ThresholdConstants { cy: 15.0, ..wheel };
        HighLevelConfig {
            residual: ResidualSettings {
                filter_tc: 0.2,
                accel_tc: 0.1,
                lateral_tc: 0.05,
                gps_tc: 0.2,
                gps_stale_time: 0.25,
                speed_gate: 1.5,
                slip_gate: 3.0,
                kx: KxSettings {
                    tc: 0.3,
                    min_excitation: 0.02,
                    min: 0.2,
                    max: 1.5,
                    hold_time: 0.0,
                    calibration_tc: 3.0,
                },
                yaw_offset: YawOffsetSettings {
                    tc: 1.0,
                    max: 0.01,
                    straight: 0.02,
                },
                ax_offset: YawOffsetSettings {
                    tc: 1.0,
                    max: 0.2,
                    straight: 1.0,
                },
                radius: RadiusSettings {
                    tc: 5.0,
                    max: 0.02,
                    hold_time: 1.0,
                    prior: 0.0,
                    calibration_time: 1.0,
                },
                mass: crate::residual::mass::MassSettings {
                    tc: 20.0,
                    min_excitation: 0.15,
                    prior: 0.2,
                    max: 0.25,
                },
                straight_steer: 0.001,
                straight_holdoff: 1.0,
            },
            recovery_time: 1.0,
            spike_median: true,
            plausibility: true,
            fixed_thresholds: false,
            threshold_t_hp: 0.1,
            threshold_t_lp: 0.3,
            thresholds: [
                front,
                front,
                wheel,
                wheel,
                th(0.02, 0.2, 1.0, 0.04),
                th(0.5, 0.15, 0.5, 1.0),
                th(0.3, 0.2, 1.0, 0.8),
                th(0.2, 0.1, 0.1, 0.3),
                front,
                front,
                wheel,
                wheel,
            ],
            debounce: DebounceTimes {
                fail_time: 0.2,
                heal_time: 0.3,
                jump_up: true,
                jump_down: true,
            },
            sequential: SequentialSettings::OFF,
        }
    }
}

/// Parses `rN` (N = 1..=12) into index N−1.
fn residual_index(s: &str) -> Option<usize> {
    let n: usize = s.strip_prefix('r')?.parse().ok()?;
    (1..=COUNT).contains(&n).then(|| n - 1)
}

/// `rN.FIELD` or `rA-rB.FIELD`: the residual indices `a..=b` (from 0) and the field.
fn residual_range(rest: &str) -> Option<((usize, usize), &str)> {
    let (which, field) = rest.split_once('.')?;
    let (a, b) = match which.split_once('-') {
        Some((a, b)) => (residual_index(a)?, residual_index(b)?),
        None => (residual_index(which)?, residual_index(which)?),
    };
    (a <= b).then_some(((a, b), field))
}

/// A sequential test's drift: within (0, 1) of the threshold.
fn drift(key: &str, value: f64) -> Result<f64, ConfigError> {
    if value > 0.0 && value < 1.0 {
        Ok(value)
    } else {
        Err(ConfigError::invalid(
            key,
            "must be within (0, 1) of the threshold",
        ))
    }
}

impl HighLevelConfig {
    /// Overrides one setting by name (module table). The error names the key.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ConfigError> {
        let r = &mut self.residual;
        match name {
            "filter.tc" => r.filter_tc = positive(name, value)?,
            "filter.accel_tc" => r.accel_tc = positive(name, value)?,
            "filter.lateral_tc" => r.lateral_tc = positive(name, value)?,
            "filter.gps_tc" => r.gps_tc = positive(name, value)?,
            "gps.stale_time" => r.gps_stale_time = positive(name, value)?,
            "gate.speed" => r.speed_gate = positive(name, value)?,
            "gate.slip_speed" => r.slip_gate = positive(name, value)?,
            "filter.spike_median" => self.spike_median = switch(name, value)?,
            "plausibility" => self.plausibility = switch(name, value)?,
            "gate.recovery_time" => self.recovery_time = non_negative(name, value)?,
            "yaw.offset_tc" => r.yaw_offset.tc = non_negative(name, value)?,
            "yaw.offset_max" => r.yaw_offset.max = non_negative(name, value)?,
            "yaw.straight" => r.yaw_offset.straight = non_negative(name, value)?,
            "yaw.straight_steer" => r.straight_steer = non_negative(name, value)?,
            "yaw.straight_holdoff" => r.straight_holdoff = non_negative(name, value)?,
            "ax.offset_tc" => r.ax_offset.tc = non_negative(name, value)?,
            "ax.offset_max" => r.ax_offset.max = non_negative(name, value)?,
            "radius.offset_tc" => r.radius.tc = non_negative(name, value)?,
            "radius.offset_max" => r.radius.max = non_negative(name, value)?,
            "radius.hold_time" => r.radius.hold_time = non_negative(name, value)?,
            "radius.prior" => r.radius.prior = non_negative(name, value)?,
            "radius.calibration_time" => r.radius.calibration_time = non_negative(name, value)?,
            "mass.tc" => r.mass.tc = non_negative(name, value)?,
            "mass.min_excitation" => r.mass.min_excitation = non_negative(name, value)?,
            "mass.prior" => r.mass.prior = positive(name, value)?,
            "mass.max" => r.mass.max = fraction(name, value)?,
            "kx.hold_time" => r.kx.hold_time = non_negative(name, value)?,
            "kx.tc" => r.kx.tc = positive(name, value)?,
            "kx.calibration_tc" => r.kx.calibration_tc = non_negative(name, value)?,
            "kx.min_excitation" => r.kx.min_excitation = positive(name, value)?,
            "kx.min" => r.kx.min = positive(name, value)?,
            "kx.max" => r.kx.max = positive(name, value)?,
            "threshold.fixed_mode" => self.fixed_thresholds = switch(name, value)?,
            "threshold.t_hp" => self.threshold_t_hp = positive(name, value)?,
            "threshold.t_lp" => self.threshold_t_lp = positive(name, value)?,
            "debounce.fail_time" => self.debounce.fail_time = non_negative(name, value)?,
            "debounce.heal_time" => self.debounce.heal_time = non_negative(name, value)?,
            "debounce.jump_up" => self.debounce.jump_up = switch(name, value)?,
            "debounce.jump_down" => self.debounce.jump_down = switch(name, value)?,
            "sequential.drift" => self.sequential.drift = [drift(name, value)?; COUNT],
            _ if name.starts_with("sequential.") => return self.set_sequential(name, value),
            _ => return self.set_threshold(name, value),
        }
        Ok(())
    }

    /// `sequential.rN.h`, `sequential.rN.drift` (and `rA-rB`).
    fn set_sequential(&mut self, name: &str, value: f64) -> Result<(), ConfigError> {
        let unknown = || ConfigError::unknown(name);
        let rest = name.strip_prefix("sequential.").ok_or_else(unknown)?;
        let ((a, b), field) = residual_range(rest).ok_or_else(unknown)?;
        let (v, target) = match field {
            "h" => (non_negative(name, value)?, &mut self.sequential.h),
            "drift" => (drift(name, value)?, &mut self.sequential.drift),
            _ => return Err(unknown()),
        };
        for x in target.iter_mut().take(b + 1).skip(a) {
            *x = v;
        }
        Ok(())
    }

    /// `threshold.rN.X` and `threshold.rA-rB.X`.
    fn set_threshold(&mut self, name: &str, value: f64) -> Result<(), ConfigError> {
        let unknown = || ConfigError::unknown(name);
        let rest = name.strip_prefix("threshold.").ok_or_else(unknown)?;
        let ((a, b), field) = residual_range(rest).ok_or_else(unknown)?;
        let v = non_negative(name, value)?;
        for t in self.thresholds.iter_mut().take(b + 1).skip(a) {
            match field {
                "c0" => t.c0 = v,
                "c1" => t.c1 = v,
                "c2" => t.c2 = v,
                "fixed" => t.fixed = v,
                "cv" => t.cv = v,
                "cl" => t.cl = v,
                "cy" => t.cy = v,
                "ca" => t.ca = v,
                "cyd" => t.cyd = v,
                "cx" => t.cx = v,
                "cxd" => t.cxd = v,
                _ => return Err(unknown()),
            }
        }
        Ok(())
    }

    /// Checks what single overrides cannot (`kx.min <= kx.max`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.residual.kx.min > self.residual.kx.max {
            return Err(ConfigError::invalid("kx.min", "must not exceed kx.max"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::highlevel::error::ConfigErrorKind;

    #[test]
    fn sequential_keys_set_ranges_and_refuse_bad_drifts() {
        let mut c = HighLevelConfig::default();
        c.set("sequential.r2-r4.h", 0.3).unwrap();
        c.set("sequential.r9.drift", 0.6).unwrap();
        assert_eq!(&c.sequential.h[..5], &[0.0, 0.3, 0.3, 0.3, 0.0]);
        assert_eq!(c.sequential.drift[8], 0.6);
        assert_eq!(c.sequential.drift[0], 0.5);
        assert!(c.set("sequential.r1.drift", 1.0).is_err());
        assert!(c.set("sequential.r13.h", 0.1).is_err());
        assert!(c.set("sequential.r4-r2.h", 0.1).is_err());
        assert!(c.set("sequential.r1.x", 0.1).is_err());
        c.set("sequential.drift", 0.4).unwrap();
        assert!(c.sequential.drift.iter().all(|d| *d == 0.4));
    }

    #[test]
    fn names_set_the_documented_fields() {
        let mut c = HighLevelConfig::default();
        c.set("filter.tc", 0.03).unwrap();
        c.set("threshold.r5.c0", 0.05).unwrap();
        c.set("threshold.r9-r12.fixed", 12.0).unwrap();
        c.set("threshold.fixed_mode", 1.0).unwrap();
        c.set("debounce.fail_time", 0.1).unwrap();
        assert_eq!(c.residual.filter_tc, 0.03);
        assert_eq!(c.thresholds[4].c0, 0.05);
        assert!(c.thresholds[8..12].iter().all(|t| t.fixed == 12.0));
        assert_eq!(c.thresholds[7].fixed, 0.3);
        assert!(c.fixed_thresholds);
        assert_eq!(c.debounce.fail_time, 0.1);
        assert!(c.validate().is_ok());
    }

    #[test]
    fn bad_keys_and_values_are_named() {
        let mut c = HighLevelConfig::default();
        for k in [
            "filter.tcc",
            "threshold.r13.c0",
            "threshold.r0.c0",
            "threshold.r4-r1.c0",
            "threshold.r1.c3",
            "threshold.r1",
            "threshold",
            "",
        ] {
            let e = c.set(k, 1.0).unwrap_err();
            assert_eq!((e.kind(), e.key()), (ConfigErrorKind::UnknownKey, k));
        }
        let e = c.set("threshold.fixed_mode", 0.5).unwrap_err();
        assert_eq!(e.kind(), ConfigErrorKind::InvalidValue);
        assert!(c.set("filter.tc", -1.0).is_err());
        assert!(c.set("threshold.r1.c0", f64::NAN).is_err());
        // A relative mass bound of 100 % or more would let the loads vanish.
        let e = c.set("mass.max", 1.0).unwrap_err();
        assert_eq!(
            (e.kind(), e.key()),
            (ConfigErrorKind::InvalidValue, "mass.max")
        );
        c.set("mass.max", 0.3).unwrap();
        assert_eq!(c.residual.mass.max, 0.3);
        assert!(c.set("mass.prior", 0.0).is_err());
        c.set("kx.min", 5.0).unwrap();
        assert_eq!(c.validate().unwrap_err().key(), "kx.min");
    }
}
