//! One motor on a dynamometer test bench (the seed paper's Tables 4-5 experiments).
//!
//! - [`BenchControl::Torque`]: the drive follows a torque reference while the dynamometer
//!   holds the shaft at a speed the caller gives each step (a constant or any time function).
//! - [`BenchControl::Speed`]: the drive runs an outer speed loop; the shaft obeys
//!   `J dω/dt = T_e − F ω − T_load` with the load torque the caller gives each step.
//!
//! The speed loop is an I-P controller (PI with set-point weight 0 on the proportional part,
//! Åström & Hägglund, *Advanced PID Control*, ISA 2006, §3.4): `T* = K_i ∫(ω* − ω) dt − K_p ω`
//! with `K_p = 2 J ω_s`, `K_i = J ω_s²`, so that the reference response of `1/(J s)` is
//! critically damped with natural frequency `ω_s = speed_loop_bandwidth` and no overshoot
//! from the PI zero. It runs at the control rate on the measured speed; when the torque
//! saturates at the drive's limit the integrator is set back to the applied torque
//! (back-calculation).

use super::drive::{Drive, DriveError, DriveMeasurement, DriveOutput};
use super::params::MotorParams;

/// What the bench controls.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchControl {
    /// Torque control; the dynamometer imposes the shaft speed.
    Torque,
    /// Speed control by the drive; the dynamometer applies a load torque.
    Speed,
}

/// The result of one bench step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BenchOutput {
    /// The drive's step output.
    pub drive: DriveOutput,
    /// True shaft speed at the end of the step, rad/s (mechanical).
    pub omega_mech: f64,
    /// Torque reference the drive worked to (after clamping), N·m.
    pub torque_reference: f64,
    /// Electromagnetic torque that reached the shaft (after a torque fault), N·m.
    pub delivered_torque: f64,
}

/// A drive and its shaft on a dynamometer.
#[derive(Clone, Debug)]
pub struct Bench {
    drive: Drive,
    control: BenchControl,
    dt: f64,
    j: f64,
    f: f64,
    kp: f64,
    ki: f64,
    integrator: f64,
    omega: f64,
    shaft_input: f64,
}

impl Bench {
    /// A bench at standstill with a drive of `params` stepping every `dt` seconds.
    pub fn new(params: &MotorParams, dt: f64, control: BenchControl) -> Result<Bench, DriveError> {
        let drive = Drive::new(params, dt)?;
        let w = params.speed_loop_bandwidth;
        Ok(Bench {
            drive,
            control,
            dt,
            j: params.j,
            f: params.f,
            kp: 2.0 * params.j * w,
            ki: params.j * w * w,
            integrator: 0.0,
            omega: 0.0,
            shaft_input: 0.0,
        })
    }

    /// The drive (true currents, angle, limits).
    pub fn drive(&self) -> &Drive {
        &self.drive
    }

    /// The drive, mutably (e.g. to set the initial angle).
    pub fn drive_mut(&mut self) -> &mut Drive {
        &mut self.drive
    }

    /// True shaft speed now, rad/s.
    pub fn omega_mech(&self) -> f64 {
        self.omega
    }

    /// Sets the shaft speed (rad/s), e.g. the initial condition of a speed-control run.
    pub fn set_omega_mech(&mut self, omega: f64) {
        if omega.is_finite() {
            self.omega = omega;
        }
    }

    /// Proportional and integral gains of the speed loop, (N·m·s/rad, N·m/rad).
    pub fn speed_gains(&self) -> (f64, f64) {
        (self.kp, self.ki)
    }

    /// One control step.
    ///
    /// - `meas`: what the drive measures (sensor models and faults applied by the caller);
    /// - `reference`: torque reference in N·m ([`BenchControl::Torque`]) or speed reference in
    ///   rad/s ([`BenchControl::Speed`]);
    /// - `shaft`: the dynamometer's input over this step: the shaft speed it holds in rad/s
    ///   (`Torque`) or the load torque on the shaft in N·m, positive against positive speed
    ///   (`Speed`).
    ///
    /// Non-finite `reference` or `shaft` values keep the previous ones.
    pub fn step(&mut self, meas: &DriveMeasurement, reference: f64, shaft: f64) -> BenchOutput {
        self.step_delivering(meas, reference, shaft, |te| te)
    }

    /// [`Bench::step`] where the torque that reaches the shaft is `deliver(T_e)` instead of
    /// `T_e` (a `motor.bench.torque` fault between motor and shaft; NaN means none delivered).
    pub fn step_delivering(
        &mut self,
        meas: &DriveMeasurement,
        reference: f64,
        shaft: f64,
        deliver: impl FnOnce(f64) -> f64,
    ) -> BenchOutput {
        if shaft.is_finite() {
            self.shaft_input = shaft;
        }
        let w_meas = if meas.omega_r.is_finite() {
            meas.omega_r
        } else {
            self.omega
        };
        match self.control {
            BenchControl::Torque => {
                self.omega = self.shaft_input;
                self.drive.set_torque_reference(reference, w_meas);
            }
            BenchControl::Speed => {
                if reference.is_finite() {
                    self.integrator += self.ki * (reference - w_meas) * self.dt;
                }
                let u = self.integrator - self.kp * w_meas;
                let lim = self.drive.max_torque(w_meas);
                let u_sat = u.clamp(-lim, lim);
                if u_sat != u {
                    self.integrator = u_sat + self.kp * w_meas;
                }
                self.drive.set_torque_reference(u_sat, w_meas);
            }
        }
        let out = self.drive.step(meas, self.omega);
        let delivered = deliver(out.te);
        let delivered = if delivered.is_finite() {
            delivered
        } else {
            0.0
        };
        if self.control == BenchControl::Speed {
            // Semi-implicit Euler: friction implicit (unconditionally stable), torques explicit.
            let a = self.dt / self.j;
            self.omega = (self.omega + a * (delivered - self.shaft_input)) / (1.0 + a * self.f);
        }
        BenchOutput {
            drive: out,
            omega_mech: self.omega,
            torque_reference: self.drive.torque_reference(),
            delivered_torque: delivered,
        }
    }
}
