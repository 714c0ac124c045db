//! Scenario files (`spec/scenario.md`): the TOML schema, its validation, and the validated
//! [`Scenario`] that the run loop executes.
//!
//! Raw arguments become a validated value before any work: every error names the key, the value
//! and the line ([`ScenarioError`]).

mod error;
mod meta;
mod raw;
mod signal;
mod validate;

pub use error::ScenarioError;
pub use meta::{CanSpec, ChannelSource, Inverter, Meta, ParkConvention, parse_meta};
pub use signal::Signal;
pub use validate::parse;

/// The largest front-wheel angle a scenario may command, rad: the rack's end stop (about 34°
/// at the wheel, as on passenger cars; the single-track tyre model is not meant beyond it).
pub const MAX_STEER: f64 = 0.6;

use wheeldiag_core::{FaultKind, FaultTarget};

/// What is simulated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScenarioKind {
    /// A vehicle with four in-wheel drives.
    Vehicle,
    /// One motor on a dynamometer.
    MotorBench,
}

impl ScenarioKind {
    /// The string of the `kind` key.
    pub const fn as_str(self) -> &'static str {
        match self {
            ScenarioKind::Vehicle => "vehicle",
            ScenarioKind::MotorBench => "motor-bench",
        }
    }
}

/// One `key = value` of a table that overrides preset or diagnoser parameters by name.
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    /// Parameter name.
    pub key: String,
    /// The value as written.
    pub value: toml::Value,
    /// 1-based line of the key.
    pub line: usize,
}

/// A preset chosen by name plus overrides of its fields.
#[derive(Clone, Debug, PartialEq)]
pub struct PresetChoice {
    /// Preset name.
    pub preset: String,
    /// Line of the `preset` key (or of the table header), if written.
    pub line: Option<usize>,
    /// Field overrides.
    pub overrides: Vec<Override>,
}

impl PresetChoice {
    /// The overrides as a TOML table.
    pub fn override_table(&self) -> toml::Table {
        self.overrides
            .iter()
            .map(|o| (o.key.clone(), o.value.clone()))
            .collect()
    }
}

/// How the driver commands the longitudinal motion.
#[derive(Clone, Debug, PartialEq)]
pub enum Longitudinal {
    /// Fraction of the available drive torque, -1..1, equal at all four wheels.
    Throttle(Signal),
    /// Target speed, m/s, followed by the built-in speed controller.
    Speed(Signal),
}

/// `[driver]`.
#[derive(Clone, Debug, PartialEq)]
pub struct DriverSpec {
    /// Throttle or target speed.
    pub longitudinal: Longitudinal,
    /// Front-wheel steering angle, rad.
    pub steer: Signal,
}

/// Control mode of the dynamometer bench.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchControl {
    /// The drive follows a speed reference (rad/s); the dyno applies `load_torque`.
    Speed,
    /// The drive follows a torque reference (N·m); the dyno holds the shaft at `speed`.
    Torque,
}

/// `[bench]` of a `motor-bench` scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchSpec {
    /// Speed or torque control.
    pub control: BenchControl,
    /// rad/s (speed control) or N·m (torque control).
    pub reference: Signal,
    /// Load torque on the shaft, N·m (speed control).
    pub load_torque: Signal,
    /// Shaft speed held by the dyno, rad/s (torque control).
    pub speed: Signal,
}

/// `[rates]`, Hz. The vehicle rate divides the motor-control rate and the GPS rate divides the
/// vehicle rate, so that every sample falls on the motor-control clock.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rates {
    /// Current loop and phase-current/position sampling.
    pub motor_control: f64,
    /// IMU, wheel speeds, torque commands, high-level diagnosis.
    pub vehicle: f64,
    /// GPS fixes.
    pub gps: f64,
}

impl Rates {
    /// Motor-control steps per vehicle sample.
    pub fn motor_steps_per_vehicle_sample(&self) -> u32 {
        (self.motor_control / self.vehicle).round() as u32
    }

    /// Vehicle samples per GPS fix.
    pub fn vehicle_samples_per_gps_fix(&self) -> u32 {
        (self.vehicle / self.gps).round() as u32
    }
}

impl Default for Rates {
    fn default() -> Self {
        Rates {
            motor_control: 20_000.0,
            vehicle: 1_000.0,
            gps: 10.0,
        }
    }
}

/// One `[[fault]]`.
#[derive(Clone, Debug, PartialEq)]
pub struct FaultSpec {
    /// What fails.
    pub target: FaultTarget,
    /// How it fails.
    pub kind: FaultKind,
    /// Offset, gain factor, drift rate or noise standard deviation (ignored for stuck and
    /// dropout, where it is 0).
    pub value: f64,
    /// Start time, s.
    pub start: f64,
    /// End time, s; `None` = until the end of the run.
    pub end: Option<f64>,
    /// Line of the `[[fault]]` entry.
    pub line: usize,
}

impl FaultSpec {
    /// `true` while the fault acts at time `t`: `start <= t < end`.
    #[inline]
    pub fn active(&self, t: f64) -> bool {
        t >= self.start && self.end.is_none_or(|e| t < e)
    }
}

/// A validated scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// `[a-z0-9-]+`.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Vehicle or motor bench.
    pub kind: ScenarioKind,
    /// Simulated time, s.
    pub duration: f64,
    /// Sensor-noise seed.
    pub seed: u64,
    /// `[vehicle]`.
    pub vehicle: PresetChoice,
    /// `[motor]`.
    pub motor: PresetChoice,
    /// `[sensors]` without its `noise` key.
    pub sensors: PresetChoice,
    /// `[sensors] noise`: `false` = ideal sensors (still sampled and quantised to nothing).
    pub noise: bool,
    /// Peak road friction coefficient.
    pub mu: f64,
    /// Initial longitudinal speed, m/s.
    pub vx0: f64,
    /// `[driver]` (vehicle scenarios).
    pub driver: DriverSpec,
    /// `[bench]` (motor-bench scenarios).
    pub bench: Option<BenchSpec>,
    /// `[rates]`.
    pub rates: Rates,
    /// `[diagnosis]` overrides, checked by the diagnoser's configuration.
    pub diagnosis: Vec<Override>,
    /// `[[fault]]` entries in file order.
    pub faults: Vec<FaultSpec>,
    /// `[[cycle]]`: the operation cycles (ignition on) of the event memory, in time order;
    /// empty = the whole run is one cycle (an extension: docs/extensions/scenario.md).
    pub cycles: Vec<Cycle>,
}

/// One operation cycle (ignition on to off), s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cycle {
    /// Ignition on.
    pub start: f64,
    /// Ignition off (the next cycle's start or the run's end when not given).
    pub end: f64,
}

#[cfg(test)]
mod tests;
