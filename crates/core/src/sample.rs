//! The measurement samples the diagnoser reads: what a vehicle's data logger records
//! (`spec/channels.md`). A missing sample is `NaN` (an empty CSV field, a Parquet null, a
//! dropout fault); the diagnoser flags it, it never propagates it into a result.
//!
//! A channel value of magnitude above [`MAX_MAGNITUDE`] is no measurement of any channel (in
//! their SI units: m/s², rad/s, m/s, rad, N·m, A, V); the diagnoser takes it as missing
//! ([`bounded`]), as it does ±∞. Such values (a corrupt log, a bit flip in a float) would
//! otherwise overflow the squares and products of the models to ∞ and their differences to
//! `NaN` (issue 17: `ib = 1e300` gave an infinite threshold, `ax = 1e300` a `NaN` mass).
//! The sample time is not bounded.

/// The largest channel magnitude the diagnoser reads as a measurement (1e9 in the channel's
/// SI unit: far beyond any sensor's range, far below where `x²·y` overflows).
pub const MAX_MAGNITUDE: f64 = 1e9;

/// `x` if `|x| <= MAX_MAGNITUDE`, `NaN` (missing) otherwise, also for ±∞ and `NaN`.
#[inline(always)]
pub fn bounded(x: f64) -> f64 {
    if x.abs() <= MAX_MAGNITUDE {
        x
    } else {
        f64::NAN
    }
}

/// One vehicle-rate sample (default 1 kHz): IMU, speeds, steering, wheel speeds and the torque
/// commands sent to the four drives. Arrays are in wheel order FL, FR, RL, RR
/// ([`crate::Wheel::index`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleSample {
    /// Time, s.
    pub t: f64,
    /// Longitudinal acceleration sensor, m/s² (body frame, includes the v_y·yaw-rate term).
    pub ax: f64,
    /// Lateral acceleration sensor, m/s².
    pub ay: f64,
    /// Yaw-rate sensor, rad/s (positive counter-clockwise seen from above).
    pub yaw_rate: f64,
    /// The vehicle's own longitudinal speed signal, m/s.
    pub vx: f64,
    /// GPS speed held between fixes, m/s; `NaN` until the first fix.
    pub vx_gps: f64,
    /// Front-wheel steering angle, rad (positive to the left).
    pub steer: f64,
    /// Wheel-speed sensors, rad/s.
    pub omega: [f64; 4],
    /// Torque command sent to each drive, N·m at the wheel.
    pub torque_cmd: [f64; 4],
}

impl VehicleSample {
    /// A sample with every channel missing, at time `t`.
    pub const fn missing(t: f64) -> Self {
        VehicleSample {
            t,
            ax: f64::NAN,
            ay: f64::NAN,
            yaw_rate: f64::NAN,
            vx: f64::NAN,
            vx_gps: f64::NAN,
            steer: f64::NAN,
            omega: [f64::NAN; 4],
            torque_cmd: [f64::NAN; 4],
        }
    }
}

/// One motor-control-rate sample of one drive (default 20 kHz).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorSample {
    /// Time, s.
    pub t: f64,
    /// Phase-a current sensor, A.
    pub ia: f64,
    /// Phase-b current sensor, A.
    pub ib: f64,
    /// Rotor-position sensor, electrical angle in [0, 2π), q-on-a convention (eq. 31), rad.
    pub theta: f64,
    /// Mechanical rotor speed used by the drive controller, rad/s.
    pub omega_r: f64,
    /// d-axis voltage command, applied from `t` until the next sample, V.
    pub vd: f64,
    /// q-axis voltage command, applied from `t` until the next sample, V.
    pub vq: f64,
}

impl MotorSample {
    /// A sample with every channel missing, at time `t`.
    pub const fn missing(t: f64) -> Self {
        MotorSample {
            t,
            ia: f64::NAN,
            ib: f64::NAN,
            theta: f64::NAN,
            omega_r: f64::NAN,
            vd: f64::NAN,
            vq: f64::NAN,
        }
    }
}
