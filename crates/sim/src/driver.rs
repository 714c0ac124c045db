//! The driver and vehicle control unit: turns the scenario's `[driver]` table into the torque
//! command of the four drives (equal at all wheels) and the steering angle, at the vehicle rate.
//!
//! - `throttle = u`: `T_cmd = u · T_avail(ω)`, the fraction `u` of what the drives can deliver at
//!   the current speed. Regenerative braking (`u < 0`) fades out linearly between
//!   [`REGEN_FADE_SPEED`] and [`REGEN_OFF_SPEED`], as production EVs blend regeneration out near
//!   standstill: the car stops on rolling resistance and never reverses, even though the
//!   measured speed it acts on is noisy around zero.
//! - `speed = v_ref(t)`: a PI speed controller on the measured speed signal with road-load
//!   feed-forward, within the drives' limits (anti-windup by conditional integration).
//!
//! The controller acts on *measured* signals (the `vx` speed signal), as a real one does: a
//! faulty speed sensor changes how the car is driven.

use crate::scenario::{DriverSpec, Longitudinal, Signal};

/// Below this measured speed (m/s) regenerative torque fades linearly (≈ 7 km/h).
pub const REGEN_FADE_SPEED: f64 = 2.0;
/// At and below this measured speed (m/s) there is no regenerative torque (≈ 1 km/h, well
/// above the speed signal's noise).
pub const REGEN_OFF_SPEED: f64 = 0.3;

/// Share of the regenerative torque left at measured speed `v` (m/s).
fn regen_fade(v: f64) -> f64 {
    ((v - REGEN_OFF_SPEED) / (REGEN_FADE_SPEED - REGEN_OFF_SPEED)).clamp(0.0, 1.0)
}
/// Speed controller: proportional gain on the speed error, (m/s²)/(m/s). With the integral
/// gain it gives a closed loop of about 1.3 s time constant, a comfortable cruise control.
pub const SPEED_KP: f64 = 0.8;
/// Speed controller: integral gain, (m/s²)/m.
pub const SPEED_KI: f64 = 0.15;

/// What the controller needs to know of the vehicle (nominal values).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriverVehicle {
    /// Vehicle mass, kg.
    pub mass: f64,
    /// Effective wheel radius, m.
    pub wheel_radius: f64,
    /// Aerodynamic drag factor `0.5 ρ c_d A`, kg/m.
    pub drag_factor: f64,
    /// Rolling-resistance force, N.
    pub rolling_force: f64,
}

/// One command of the driver and VCU.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriverCommand {
    /// Torque command of each drive, N·m at the wheel.
    pub torque: f64,
    /// Front-wheel steering angle, rad.
    pub steer: f64,
}

/// The driver model.
#[derive(Clone, Debug)]
pub struct Driver {
    longitudinal: Longitudinal,
    steer: Signal,
    vehicle: DriverVehicle,
    dt: f64,
    integral: f64,
    last_vx: f64,
}

impl Driver {
    /// A driver for `spec`, commanding every `dt` seconds.
    pub fn new(spec: &DriverSpec, vehicle: DriverVehicle, dt: f64) -> Self {
        Driver {
            longitudinal: spec.longitudinal.clone(),
            steer: spec.steer.clone(),
            vehicle,
            dt,
            integral: 0.0,
            last_vx: 0.0,
        }
    }

    /// The command at time `t` given the measured speed signal `vx_measured` (m/s, may be NaN:
    /// the last valid value is used) and the torque each drive can deliver now, `t_avail` (N·m).
    pub fn command(&mut self, t: f64, vx_measured: f64, t_avail: f64) -> DriverCommand {
        if vx_measured.is_finite() {
            self.last_vx = vx_measured;
        }
        let v = self.last_vx;
        let t_avail = t_avail.max(0.0);
        let torque = match &self.longitudinal {
            Longitudinal::Throttle(u) => {
                let u = u.at(t).clamp(-1.0, 1.0);
                let fade = if u < 0.0 { regen_fade(v) } else { 1.0 };
                u * t_avail * fade
            }
            Longitudinal::Speed(target) => self.speed_control(target.at(t), v, t_avail),
        };
        DriverCommand {
            torque,
            steer: self.steer.at(t),
        }
    }

    fn speed_control(&mut self, v_ref: f64, v: f64, t_avail: f64) -> f64 {
        let veh = self.vehicle;
        let e = v_ref - v;
        let road_load = if v > 0.1 {
            veh.drag_factor * v * v + veh.rolling_force
        } else {
            0.0
        };
        let force = |integral: f64| veh.mass * (SPEED_KP * e + SPEED_KI * integral) + road_load;
        let per_wheel = |f: f64| f * veh.wheel_radius / 4.0;
        let candidate = self.integral + e * self.dt;
        let unclamped = per_wheel(force(candidate));
        // Integrate only while the command is inside the limits, or when integrating pulls it back.
        if unclamped.abs() <= t_avail || unclamped.signum() != e.signum() {
            self.integral = candidate;
        }
        let mut torque = per_wheel(force(self.integral)).clamp(-t_avail, t_avail);
        if torque < 0.0 {
            torque *= regen_fade(v);
        }
        torque
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn veh() -> DriverVehicle {
        DriverVehicle {
            mass: 1800.0,
            wheel_radius: 0.32,
            drag_factor: 0.5 * 1.2 * 0.27 * 2.3,
            rolling_force: 1800.0 * 9.81 * 0.01,
        }
    }

    fn spec(longitudinal: Longitudinal) -> DriverSpec {
        DriverSpec {
            longitudinal,
            steer: Signal::Constant(0.01),
        }
    }

    #[test]
    fn throttle_is_a_fraction_of_the_available_torque() {
        let mut d = Driver::new(
            &spec(Longitudinal::Throttle(Signal::Constant(0.2))),
            veh(),
            1e-3,
        );
        let c = d.command(0.0, 10.0, 250.0);
        assert!((c.torque - 50.0).abs() < 1e-12);
        assert_eq!(c.steer, 0.01);
    }

    #[test]
    fn regeneration_fades_out_at_standstill_and_never_drives_backwards() {
        let mut d = Driver::new(
            &spec(Longitudinal::Throttle(Signal::Constant(-0.5))),
            veh(),
            1e-3,
        );
        assert!((d.command(0.0, 20.0, 200.0).torque + 100.0).abs() < 1e-12);
        let mid = 0.5 * (REGEN_FADE_SPEED + REGEN_OFF_SPEED);
        assert!((d.command(0.0, mid, 200.0).torque + 50.0).abs() < 1e-9);
        assert_eq!(d.command(0.0, REGEN_OFF_SPEED, 200.0).torque, 0.0);
        assert_eq!(d.command(0.0, 0.0, 200.0).torque, 0.0);
        assert_eq!(d.command(0.0, -0.5, 200.0).torque, 0.0);
    }

    #[test]
    fn speed_control_converges_on_a_point_mass() {
        // Closed loop with a point-mass vehicle and the road load the feed-forward assumes.
        let v_ref = 25.0;
        let mut d = Driver::new(
            &spec(Longitudinal::Speed(Signal::Constant(v_ref))),
            veh(),
            1e-3,
        );
        let p = veh();
        let mut v: f64 = 20.0;
        for k in 0..30_000 {
            let tq = d.command(k as f64 * 1e-3, v, 1000.0).torque;
            let f = 4.0 * tq / p.wheel_radius - p.drag_factor * v * v - p.rolling_force;
            v += f / p.mass * 1e-3;
        }
        assert!((v - v_ref).abs() < 0.02, "{v}");
    }

    #[test]
    fn speed_control_respects_the_torque_limit() {
        let mut d = Driver::new(
            &spec(Longitudinal::Speed(Signal::Constant(40.0))),
            veh(),
            1e-3,
        );
        for k in 0..100 {
            let tq = d.command(k as f64 * 1e-3, 5.0, 120.0).torque;
            assert!(tq <= 120.0 + 1e-12);
        }
    }

    #[test]
    fn a_missing_speed_sample_uses_the_last_valid_one() {
        let mut d = Driver::new(
            &spec(Longitudinal::Throttle(Signal::Constant(-1.0))),
            veh(),
            1e-3,
        );
        d.command(0.0, 10.0, 100.0);
        let c = d.command(0.001, f64::NAN, 100.0);
        assert!((c.torque + 100.0).abs() < 1e-12);
    }
}
