//! Sensors: every channel of `spec/channels.md`, sampled at its rate, with the noise, bias and
//! quantisation of [`SensorParams`] (or ideal with `[sensors] noise = false`), then the faults of
//! the scenario.

pub mod channel;
pub mod noise;
pub mod params;

pub use channel::Channel;
pub use params::SensorParams;

use crate::fault::SignalFaults;
use crate::scenario::FaultSpec;
use noise::{GaussStream, stream};
use std::collections::VecDeque;
use wheeldiag_core::math::angle::wrap_2pi;
use wheeldiag_core::{FaultTarget, MotorId, VehicleSample, Wheel};

/// What the vehicle sensors see of the plant at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VehicleTruth {
    /// Longitudinal acceleration at the sensor (body frame), m/s².
    pub ax: f64,
    /// Lateral acceleration at the sensor (body frame), m/s².
    pub ay: f64,
    /// Yaw rate, rad/s.
    pub yaw_rate: f64,
    /// Longitudinal speed, m/s.
    pub vx: f64,
    /// Front-wheel steering angle, rad.
    pub steer: f64,
    /// Wheel spin speeds, rad/s.
    pub omega: [f64; 4],
}

/// The vehicle-rate sensors plus the 10 Hz GPS.
#[derive(Clone, Debug)]
pub struct VehicleSensors {
    ax: Channel,
    ay: Channel,
    yaw_rate: Channel,
    vx: Channel,
    steer: Channel,
    omega: [Channel; 4],
    gps: Channel,
    gps_every: u64,
    gps_delay: usize,
    gps_history: VecDeque<f64>,
    gps_hold: f64,
    samples: u64,
}

struct Maker<'a> {
    faults: &'a [FaultSpec],
    seed: u64,
    noisy: bool,
}

impl Maker<'_> {
    fn channel(
        &self,
        stream_id: u64,
        bias_stream: u64,
        noise: f64,
        res: f64,
        bias_std: f64,
        target: Option<FaultTarget>,
    ) -> Channel {
        let (noise, res, bias) = if self.noisy {
            let bias = bias_std * GaussStream::new(self.seed, bias_stream).draw();
            (noise, res, bias)
        } else {
            (0.0, 0.0, 0.0)
        };
        let faults = target
            .map(|t| SignalFaults::for_target(self.faults, t, self.seed))
            .unwrap_or_default();
        Channel::new(
            noise,
            res,
            bias,
            GaussStream::new(self.seed, stream_id),
            faults,
        )
    }
}

impl VehicleSensors {
    /// Sensors for one run. `vehicle_rate` and `gps_rate` in Hz (the GPS rate divides the
    /// vehicle rate); `noisy = false` makes every channel ideal.
    pub fn new(
        params: &SensorParams,
        faults: &[FaultSpec],
        seed: u64,
        noisy: bool,
        vehicle_rate: f64,
        gps_rate: f64,
    ) -> Self {
        let m = Maker {
            faults,
            seed,
            noisy,
        };
        let v = stream::VEHICLE;
        let b = stream::VEHICLE_BIAS;
        let p = params;
        let omega = Wheel::ALL.map(|w| {
            let i = 6 + w.index() as u64;
            m.channel(
                v + i,
                b + i,
                p.wheel_speed_noise_std,
                p.wheel_speed_resolution,
                0.0,
                Some(FaultTarget::WheelSpeed(w)),
            )
        });
        let gps_delay = if noisy {
            (p.gps_latency * vehicle_rate).round() as usize
        } else {
            0
        };
        VehicleSensors {
            ax: m.channel(
                v,
                b,
                p.ax_noise_std,
                p.accel_resolution,
                p.ax_bias_std,
                Some(FaultTarget::Ax),
            ),
            ay: m.channel(
                v + 1,
                b + 1,
                p.ay_noise_std,
                p.accel_resolution,
                p.ay_bias_std,
                Some(FaultTarget::Ay),
            ),
            yaw_rate: m.channel(
                v + 2,
                b + 2,
                p.yaw_rate_noise_std,
                p.yaw_rate_resolution,
                p.yaw_rate_bias_std,
                Some(FaultTarget::YawRate),
            ),
            vx: m.channel(
                v + 3,
                b + 3,
                p.vx_noise_std,
                p.vx_resolution,
                0.0,
                Some(FaultTarget::Vx),
            ),
            gps: m.channel(
                v + 4,
                b + 4,
                p.gps_speed_noise_std,
                p.gps_speed_resolution,
                0.0,
                Some(FaultTarget::VxGps),
            ),
            steer: m.channel(
                v + 5,
                b + 5,
                p.steer_noise_std,
                p.steer_resolution,
                0.0,
                Some(FaultTarget::Steer),
            ),
            omega,
            gps_every: (vehicle_rate / gps_rate).round().max(1.0) as u64,
            gps_delay,
            gps_history: VecDeque::with_capacity(gps_delay + 1),
            gps_hold: f64::NAN,
            samples: 0,
        }
    }

    /// The vehicle sample at time `t` (s) for the plant state `truth` and the torque commands
    /// the driver sent (logged as they are). The GPS value is updated when a fix arrives (fixes
    /// at multiples of the GPS period, `gps_latency` late) and held in between.
    pub fn sample(&mut self, t: f64, truth: &VehicleTruth, torque_cmd: [f64; 4]) -> VehicleSample {
        if self.gps_history.len() > self.gps_delay {
            self.gps_history.pop_front();
        }
        self.gps_history.push_back(truth.vx);
        let n = self.samples;
        self.samples += 1;
        if let Some(fix_sample) = n.checked_sub(self.gps_delay as u64)
            && fix_sample % self.gps_every == 0
            && let Some(&vx_then) = self.gps_history.front()
        {
            self.gps_hold = self.gps.healthy(vx_then);
        }
        // Faults act on what arrives, so a GPS dropout blanks the held value too.
        let vx_gps = self.gps.fault(t, self.gps_hold);
        let omega = [0, 1, 2, 3].map(|i| self.omega[i].measure(t, truth.omega[i]));
        VehicleSample {
            t,
            ax: self.ax.measure(t, truth.ax),
            ay: self.ay.measure(t, truth.ay),
            yaw_rate: self.yaw_rate.measure(t, truth.yaw_rate),
            vx: self.vx.measure(t, truth.vx),
            vx_gps,
            steer: self.steer.measure(t, truth.steer),
            omega,
            torque_cmd,
        }
    }
}

/// What one drive's sensors report at one control instant (the drive controller's input).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MotorReading {
    /// Phase-a current, A.
    pub ia: f64,
    /// Phase-b current, A.
    pub ib: f64,
    /// Rotor electrical angle, q-on-a, wrapped to [0, 2π), rad.
    pub theta: f64,
    /// Mechanical rotor speed, rad/s.
    pub omega_r: f64,
}

/// Phase-current, resolver and speed sensing of one drive.
#[derive(Clone, Debug)]
pub struct MotorSensors {
    ia: Channel,
    ib: Channel,
    theta: Channel,
    omega: Channel,
}

impl MotorSensors {
    /// Sensors of motor `motor` (index `slot` 0..4 for the streams), whose drive has peak phase
    /// current `i_max` (A), which sets the current sensors' full scale.
    pub fn new(
        params: &SensorParams,
        faults: &[FaultSpec],
        seed: u64,
        noisy: bool,
        motor: MotorId,
        i_max: f64,
    ) -> Self {
        let m = Maker {
            faults,
            seed,
            noisy,
        };
        let slot = 16 * motor.index() as u64;
        let s = stream::MOTOR + slot;
        let b = stream::MOTOR_BIAS + slot;
        let p = params;
        let full_scale = p.current_range_factor * i_max;
        let lsb = if p.current_adc_bits > 0.0 {
            2.0 * full_scale / 2f64.powf(p.current_adc_bits)
        } else {
            0.0
        };
        let noise = p.current_noise_fraction * full_scale;
        let offset = p.current_offset_fraction * full_scale;
        let angle_lsb = if p.position_bits > 0.0 {
            core::f64::consts::TAU / 2f64.powf(p.position_bits)
        } else {
            0.0
        };
        MotorSensors {
            ia: m.channel(s, b, noise, lsb, offset, Some(FaultTarget::CurrentA(motor))),
            ib: m.channel(
                s + 1,
                b + 1,
                noise,
                lsb,
                offset,
                Some(FaultTarget::CurrentB(motor)),
            ),
            theta: m.channel(
                s + 2,
                b + 2,
                p.position_noise_std,
                angle_lsb,
                p.position_offset_std,
                Some(FaultTarget::Position(motor)),
            ),
            omega: m.channel(s + 3, b + 3, p.rotor_speed_noise_std, 0.0, 0.0, None),
        }
    }

    /// Samples the drive at time `t`: true phase currents (A), electrical angle (rad) and
    /// mechanical speed (rad/s).
    #[inline(always)]
    pub fn sample(
        &mut self,
        t: f64,
        ia: f64,
        ib: f64,
        theta_e: f64,
        omega_mech: f64,
    ) -> MotorReading {
        let theta = wrap_2pi(self.theta.healthy(theta_e));
        MotorReading {
            ia: self.ia.measure(t, ia),
            ib: self.ib.measure(t, ib),
            // A fault (offset, drift...) may leave [0, 2π) again; without one it is wrapped.
            theta: if self.theta.has_faults() {
                wrap_2pi(self.theta.fault(t, theta))
            } else {
                theta
            },
            omega_r: self.omega.measure(t, omega_mech),
        }
    }
}

#[cfg(test)]
mod tests;
