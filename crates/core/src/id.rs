//! Identifiers shared by scenario files, fault injection and diagnosis results.
//!
//! The strings are a contract (`spec/scenario.md`, "Fault targets" and "Fault kinds"): a fault
//! injected as `motor.rr.torque` is reported as `motor.rr.torque`. Parsing and printing need no
//! allocation.

use core::fmt;
use core::str::FromStr;

/// One of the four wheels, in the order of the paper (i = 1..4 = FL, FR, RL, RR).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Wheel {
    /// Front left (paper index 1).
    Fl = 0,
    /// Front right (paper index 2).
    Fr = 1,
    /// Rear left (paper index 3).
    Rl = 2,
    /// Rear right (paper index 4).
    Rr = 3,
}

impl Wheel {
    /// All wheels in paper order; `ALL[w.index()] == w`.
    pub const ALL: [Wheel; 4] = [Wheel::Fl, Wheel::Fr, Wheel::Rl, Wheel::Rr];

    /// Array index 0..4 in paper order.
    #[inline]
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The lower-case name used in files: `fl`, `fr`, `rl`, `rr`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Wheel::Fl => "fl",
            Wheel::Fr => "fr",
            Wheel::Rl => "rl",
            Wheel::Rr => "rr",
        }
    }

    /// `true` for the steered front axle.
    #[inline]
    pub const fn is_front(self) -> bool {
        matches!(self, Wheel::Fl | Wheel::Fr)
    }

    /// `true` for the left side (positive lateral coordinate in the ISO 8855 vehicle frame).
    #[inline]
    pub const fn is_left(self) -> bool {
        matches!(self, Wheel::Fl | Wheel::Rl)
    }

    /// Parses `fl`, `fr`, `rl` or `rr`.
    pub fn parse(s: &str) -> Option<Wheel> {
        match s {
            "fl" => Some(Wheel::Fl),
            "fr" => Some(Wheel::Fr),
            "rl" => Some(Wheel::Rl),
            "rr" => Some(Wheel::Rr),
            _ => None,
        }
    }
}

impl fmt::Display for Wheel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Which motor a motor fault target names: one at a wheel, or the single motor of a
/// `motor-bench` scenario (`bench`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MotorId {
    /// The in-wheel motor of this wheel.
    Wheel(Wheel),
    /// The motor on the dynamometer of a `motor-bench` scenario.
    Bench,
}

impl MotorId {
    /// The name used in files: a wheel name or `bench`.
    pub const fn as_str(self) -> &'static str {
        match self {
            MotorId::Wheel(w) => w.as_str(),
            MotorId::Bench => "bench",
        }
    }

    /// Parses a wheel name or `bench`.
    pub fn parse(s: &str) -> Option<MotorId> {
        if s == "bench" {
            Some(MotorId::Bench)
        } else {
            Wheel::parse(s).map(MotorId::Wheel)
        }
    }

    /// Index into per-motor arrays: the wheel index, 0 for the bench motor.
    pub const fn index(self) -> usize {
        match self {
            MotorId::Wheel(w) => w.index(),
            MotorId::Bench => 0,
        }
    }
}

impl fmt::Display for MotorId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// What fails: the targets of `spec/scenario.md`. The same strings name diagnosed faults in
/// `diagnosis.json`.
///
/// Exhaustive on purpose: a new target must be handled by every match (injection, isolation,
/// scoring), not fall through a wildcard.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FaultTarget {
    /// `sensor.ax`: longitudinal acceleration sensor, m/s².
    Ax,
    /// `sensor.ay`: lateral acceleration sensor, m/s².
    Ay,
    /// `sensor.yaw_rate`: yaw-rate sensor, rad/s.
    YawRate,
    /// `sensor.vx`: the vehicle's own longitudinal speed signal, m/s.
    Vx,
    /// `sensor.vx_gps`: GPS speed, m/s.
    VxGps,
    /// `sensor.steer`: front-wheel steering-angle sensor, rad.
    Steer,
    /// `sensor.wheel_speed.W`: wheel-speed sensor of wheel W, rad/s.
    WheelSpeed(Wheel),
    /// `motor.W.torque`: the torque delivered to the wheel, against the command, N·m.
    MotorTorque(MotorId),
    /// `motor.W.current_a`: phase-a current sensor, A.
    CurrentA(MotorId),
    /// `motor.W.current_b`: phase-b current sensor, A.
    CurrentB(MotorId),
    /// `motor.W.position`: rotor-position sensor (electrical angle), rad.
    Position(MotorId),
}

/// Error of parsing a fault target or kind; says which word was not understood.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ParseIdError {
    /// Not one of the targets of `spec/scenario.md`.
    UnknownTarget,
    /// Not one of the kinds of `spec/scenario.md`.
    UnknownKind,
}

impl fmt::Display for ParseIdError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParseIdError::UnknownTarget => f.write_str(
                "unknown fault target (expected sensor.ax, sensor.ay, sensor.yaw_rate, sensor.vx, \
                 sensor.vx_gps, sensor.steer, sensor.wheel_speed.W, motor.W.torque, \
                 motor.W.current_a, motor.W.current_b or motor.W.position with W one of \
                 fl, fr, rl, rr, bench)",
            ),
            ParseIdError::UnknownKind => f.write_str(
                "unknown fault kind (expected offset, gain, stuck, drift, noise or dropout)",
            ),
        }
    }
}

impl core::error::Error for ParseIdError {}

impl FaultTarget {
    /// Every vehicle-level target the high-level diagnosis knows, for iteration in tests and
    /// reports (the motor targets for wheels are included, the bench ones are not).
    pub const VEHICLE_TARGETS: [FaultTarget; 26] = {
        use FaultTarget::*;
        use MotorId::Wheel as m;
        use Wheel::*;
        [
            Ax,
            Ay,
            YawRate,
            Vx,
            VxGps,
            Steer,
            WheelSpeed(Fl),
            WheelSpeed(Fr),
            WheelSpeed(Rl),
            WheelSpeed(Rr),
            MotorTorque(m(Fl)),
            MotorTorque(m(Fr)),
            MotorTorque(m(Rl)),
            MotorTorque(m(Rr)),
            CurrentA(m(Fl)),
            CurrentA(m(Fr)),
            CurrentA(m(Rl)),
            CurrentA(m(Rr)),
            CurrentB(m(Fl)),
            CurrentB(m(Fr)),
            CurrentB(m(Rl)),
            CurrentB(m(Rr)),
            Position(m(Fl)),
            Position(m(Fr)),
            Position(m(Rl)),
            Position(m(Rr)),
        ]
    };

    /// The motor this target belongs to, if it is a motor target.
    pub const fn motor(self) -> Option<MotorId> {
        match self {
            FaultTarget::MotorTorque(m)
            | FaultTarget::CurrentA(m)
            | FaultTarget::CurrentB(m)
            | FaultTarget::Position(m) => Some(m),
            _ => None,
        }
    }

    /// `true` for the motor-level sensors that the low-level parity residuals watch.
    pub const fn is_motor_sensor(self) -> bool {
        matches!(
            self,
            FaultTarget::CurrentA(_) | FaultTarget::CurrentB(_) | FaultTarget::Position(_)
        )
    }
}

impl FromStr for FaultTarget {
    type Err = ParseIdError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = ParseIdError::UnknownTarget;
        if let Some(rest) = s.strip_prefix("sensor.") {
            return Ok(match rest {
                "ax" => FaultTarget::Ax,
                "ay" => FaultTarget::Ay,
                "yaw_rate" => FaultTarget::YawRate,
                "vx" => FaultTarget::Vx,
                "vx_gps" => FaultTarget::VxGps,
                "steer" => FaultTarget::Steer,
                _ => {
                    let w = rest.strip_prefix("wheel_speed.").ok_or(bad)?;
                    FaultTarget::WheelSpeed(Wheel::parse(w).ok_or(bad)?)
                }
            });
        }
        let rest = s.strip_prefix("motor.").ok_or(bad)?;
        let (motor, what) = rest.split_once('.').ok_or(bad)?;
        let motor = MotorId::parse(motor).ok_or(bad)?;
        Ok(match what {
            "torque" => FaultTarget::MotorTorque(motor),
            "current_a" => FaultTarget::CurrentA(motor),
            "current_b" => FaultTarget::CurrentB(motor),
            "position" => FaultTarget::Position(motor),
            _ => return Err(bad),
        })
    }
}

impl fmt::Display for FaultTarget {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FaultTarget::Ax => f.write_str("sensor.ax"),
            FaultTarget::Ay => f.write_str("sensor.ay"),
            FaultTarget::YawRate => f.write_str("sensor.yaw_rate"),
            FaultTarget::Vx => f.write_str("sensor.vx"),
            FaultTarget::VxGps => f.write_str("sensor.vx_gps"),
            FaultTarget::Steer => f.write_str("sensor.steer"),
            FaultTarget::WheelSpeed(w) => write!(f, "sensor.wheel_speed.{w}"),
            FaultTarget::MotorTorque(m) => write!(f, "motor.{m}.torque"),
            FaultTarget::CurrentA(m) => write!(f, "motor.{m}.current_a"),
            FaultTarget::CurrentB(m) => write!(f, "motor.{m}.current_b"),
            FaultTarget::Position(m) => write!(f, "motor.{m}.position"),
        }
    }
}

/// How a signal fails (`spec/scenario.md`, "Fault kinds").
/// Exhaustive on purpose, like [`FaultTarget`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FaultKind {
    /// true + value (signal unit).
    Offset,
    /// true × value.
    Gain,
    /// Frozen at the value the signal had at `start`.
    Stuck,
    /// true + value × (t − start), value in unit per second.
    Drift,
    /// true + extra zero-mean Gaussian noise of standard deviation value.
    Noise,
    /// Missing: NaN samples.
    Dropout,
}

impl FaultKind {
    /// All kinds, in the order of the spec table.
    pub const ALL: [FaultKind; 6] = [
        FaultKind::Offset,
        FaultKind::Gain,
        FaultKind::Stuck,
        FaultKind::Drift,
        FaultKind::Noise,
        FaultKind::Dropout,
    ];

    /// The name used in scenario files.
    pub const fn as_str(self) -> &'static str {
        match self {
            FaultKind::Offset => "offset",
            FaultKind::Gain => "gain",
            FaultKind::Stuck => "stuck",
            FaultKind::Drift => "drift",
            FaultKind::Noise => "noise",
            FaultKind::Dropout => "dropout",
        }
    }
}

impl FromStr for FaultKind {
    type Err = ParseIdError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        FaultKind::ALL
            .into_iter()
            .find(|k| k.as_str() == s)
            .ok_or(ParseIdError::UnknownKind)
    }
}

impl fmt::Display for FaultKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::string::ToString;

    #[test]
    fn every_target_round_trips_through_its_string() {
        for t in FaultTarget::VEHICLE_TARGETS {
            let s = t.to_string();
            assert_eq!(s.parse::<FaultTarget>(), Ok(t), "{s}");
        }
        for s in [
            "motor.bench.current_a",
            "motor.bench.current_b",
            "motor.bench.position",
            "motor.bench.torque",
        ] {
            assert_eq!(
                s.parse::<FaultTarget>().map(|t| t.to_string()).as_deref(),
                Ok(s)
            );
        }
    }

    #[test]
    fn spec_strings_parse_to_the_expected_targets() {
        assert_eq!(
            "motor.rr.torque".parse(),
            Ok(FaultTarget::MotorTorque(MotorId::Wheel(Wheel::Rr)))
        );
        assert_eq!(
            "sensor.wheel_speed.fl".parse(),
            Ok(FaultTarget::WheelSpeed(Wheel::Fl))
        );
        assert_eq!("sensor.yaw_rate".parse(), Ok(FaultTarget::YawRate));
    }

    #[test]
    fn malformed_targets_are_rejected() {
        for s in [
            "",
            "sensor",
            "sensor.",
            "sensor.az",
            "sensor.wheel_speed",
            "sensor.wheel_speed.bench",
            "sensor.wheel_speed.xx",
            "motor.rr",
            "motor.rr.",
            "motor.xx.torque",
            "motor.rr.voltage",
            "Motor.rr.torque",
            "sensor.ax ",
        ] {
            assert_eq!(
                s.parse::<FaultTarget>(),
                Err(ParseIdError::UnknownTarget),
                "{s:?}"
            );
        }
    }

    #[test]
    fn kinds_round_trip_and_unknown_kinds_fail() {
        for k in FaultKind::ALL {
            assert_eq!(k.as_str().parse(), Ok(k));
        }
        assert_eq!("bias".parse::<FaultKind>(), Err(ParseIdError::UnknownKind));
    }

    #[test]
    fn wheel_order_is_the_papers() {
        let names: std::vec::Vec<_> = Wheel::ALL.iter().map(|w| w.as_str()).collect();
        assert_eq!(names, ["fl", "fr", "rl", "rr"]);
        for (i, w) in Wheel::ALL.iter().enumerate() {
            assert_eq!(w.index(), i);
        }
    }
}
