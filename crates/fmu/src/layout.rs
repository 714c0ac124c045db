//! The variables of the two units, in value-reference order: what modelDescription.xml
//! declares and what the C functions address. Value references are unique across types (FMI
//! 3.0 requires it; FMI 2.0 allows it) and equal the index into [`Layout::vars`].
//!
//! Motor unit: `time`; inputs `ia`, `ib`, `theta`, `omega_r`, `vd`, `vq` (spec/channels.md) and
//! `degraded` (the vehicle unit's `flag.W` of this drive, Table 6); outputs `r13`, `r14`,
//! `th13`, `th14`, `L1`, `L2`, `fault.current_a`, `fault.current_b`, `fault.position`; then the
//! parameters of [`crate::params::motor_params`].
//!
//! Vehicle unit: `time`; inputs: the vehicle channels of spec/channels.md and, per wheel W,
//! `lowlevel.W.current_a`, `lowlevel.W.current_b`, `lowlevel.W.position` (the motor unit's
//! `fault.*` outputs of that drive); outputs `r1`-`r12`, `th1`-`th12`, `fault.<target>` for the
//! 26 targets of spec/scenario.md and `fault.unknown`, `flag.W` (the high level's `H_W`); then
//! the parameters of [`crate::params::vehicle_params`].

use crate::defaults::UnitKind;
use crate::params::{MotorSetup, Param, ParamType, VehicleSetup, motor_params, vehicle_params};
use crate::units::Unit;
use wheeldiag_core::{FaultTarget, Wheel};

/// The type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VarType {
    /// `Real` (FMI 2.0) / `Float64` (FMI 3.0).
    Float64,
    /// `Integer` / `Int32`.
    Int32,
    /// `Boolean`.
    Bool,
}

/// The causality of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Causality {
    /// Time (vr 0).
    Independent,
    /// Fixed parameter: settable before the end of initialisation.
    Parameter,
    /// Input: settable before and between steps.
    Input,
    /// Output: computed by the steps.
    Output,
}

/// One variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Var {
    /// Structured name.
    pub name: String,
    /// Type.
    pub ty: VarType,
    /// Causality.
    pub causality: Causality,
    /// Unit (Float64 only).
    pub unit: Option<Unit>,
    /// Description.
    pub description: String,
    /// Start value (parameters, inputs; outputs start at it after initialisation too).
    pub start: f64,
}

/// Motor unit: the first input (`ia`); inputs are `MOTOR_IN..MOTOR_IN + 6`.
pub const MOTOR_IN: usize = 1;
/// Motor unit: `degraded`.
pub const MOTOR_DEGRADED: usize = 7;
/// Motor unit: the first output (`r13`).
pub const MOTOR_OUT: usize = 8;
/// Motor unit: `fault.current_a` (then `current_b`, `position`).
pub const MOTOR_FAULT: usize = MOTOR_OUT + 6;
/// Motor unit: the first parameter.
pub const MOTOR_PARAM: usize = MOTOR_OUT + 9;

/// Vehicle unit: the first vehicle channel (`ax`); 14 channels.
pub const VEHICLE_IN: usize = 1;
/// Vehicle unit: `lowlevel.fl.current_a`; 12 inputs, wheel-major.
pub const VEHICLE_LOW: usize = VEHICLE_IN + 14;
/// Vehicle unit: `r1`.
pub const VEHICLE_R: usize = VEHICLE_LOW + 12;
/// Vehicle unit: `th1`.
pub const VEHICLE_TH: usize = VEHICLE_R + 12;
/// Vehicle unit: `fault.sensor.ax`: the 26 targets of [`FaultTarget::VEHICLE_TARGETS`] in
/// that order, then `fault.unknown`.
pub const VEHICLE_FAULT: usize = VEHICLE_TH + 12;
/// Vehicle unit: `fault.unknown`.
pub const VEHICLE_UNKNOWN: usize = VEHICLE_FAULT + 26;
/// Vehicle unit: `flag.fl` .. `flag.rr`.
pub const VEHICLE_FLAG: usize = VEHICLE_UNKNOWN + 1;
/// Vehicle unit: the first parameter.
pub const VEHICLE_PARAM: usize = VEHICLE_FLAG + 4;

/// The low-level slots in the order of the core (`lowlevel::PATTERNS`).
pub const SLOT_NAMES: [&str; 3] = ["current_a", "current_b", "position"];

/// The variables of one unit.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Which unit.
    pub kind: UnitKind,
    /// The variables; index = value reference.
    pub vars: Vec<Var>,
    /// Index of the first parameter.
    pub first_param: usize,
}

fn var(
    name: impl Into<String>,
    ty: VarType,
    causality: Causality,
    unit: Option<Unit>,
    description: impl Into<String>,
) -> Var {
    Var {
        name: name.into(),
        ty,
        causality,
        unit,
        description: description.into(),
        start: 0.0,
    }
}

fn input(name: &str, unit: Unit, description: &str) -> Var {
    var(
        name,
        VarType::Float64,
        Causality::Input,
        Some(unit),
        description,
    )
}

fn output(name: impl Into<String>, unit: Unit, description: impl Into<String>) -> Var {
    var(
        name,
        VarType::Float64,
        Causality::Output,
        Some(unit),
        description,
    )
}

fn param_var(p: &Param) -> Var {
    let (ty, unit) = match p.ty {
        ParamType::Real => (VarType::Float64, Some(p.unit)),
        ParamType::Switch => (VarType::Bool, None),
    };
    Var {
        name: p.name.clone(),
        ty,
        causality: Causality::Parameter,
        unit,
        description: p.description.clone(),
        start: p.value,
    }
}

const STATUS: &str = "0 none, 1 tolerable, 2 intolerable (seed paper Table 6)";

impl Layout {
    /// The motor unit with the parameter values of `s` as start values.
    pub fn motor(s: &MotorSetup) -> Layout {
        let mut v = vec![var(
            "time",
            VarType::Float64,
            Causality::Independent,
            Some(Unit::S),
            "simulation time",
        )];
        v.push(input("ia", Unit::AMPERE, "phase-a current sensor"));
        v.push(input("ib", Unit::AMPERE, "phase-b current sensor"));
        v.push(input(
            "theta",
            Unit::RAD,
            "rotor-position sensor, electrical angle in [0, 2 pi), q-on-a convention (seed paper eq. 31)",
        ));
        v.push(input(
            "omega_r",
            Unit::RAD_PER_S,
            "mechanical rotor speed used by the drive controller",
        ));
        v.push(input(
            "vd",
            Unit::VOLT,
            "d-axis voltage command, applied from this sample until the next",
        ));
        v.push(input(
            "vq",
            Unit::VOLT,
            "q-axis voltage command, applied from this sample until the next",
        ));
        v.push(var(
            "degraded",
            VarType::Bool,
            Causality::Input,
            None,
            "the vehicle unit's flag.W of this drive (the high level confirms a torque deviation): while true, events are intolerable (2), and an event in progress stays so until it clears (Table 6)",
        ));
        v.push(output(
            "r13",
            Unit::AMPERE,
            "residual r13: measured minus predicted phase-a current, filtered (eqs. 33-41)",
        ));
        v.push(output(
            "r14",
            Unit::AMPERE,
            "residual r14: measured minus predicted phase-b current, filtered",
        ));
        v.push(output(
            "th13",
            Unit::AMPERE,
            "threshold of r13's envelope (eq. 45)",
        ));
        v.push(output(
            "th14",
            Unit::AMPERE,
            "threshold of r14's envelope (eq. 46)",
        ));
        v.push(var(
            "L1",
            VarType::Bool,
            Causality::Output,
            None,
            "flag f(L1): r13's envelope over its threshold (eq. 45)",
        ));
        v.push(var(
            "L2",
            VarType::Bool,
            Causality::Output,
            None,
            "flag f(L2): r14's envelope over its threshold (eq. 46)",
        ));
        for s in SLOT_NAMES {
            v.push(var(
                format!("fault.{s}"),
                VarType::Int32,
                Causality::Output,
                None,
                format!("debounced low-level event of the {s} sensor: {STATUS}; connect to the vehicle unit's lowlevel.W.{s}"),
            ));
        }
        debug_assert_eq!(v.len(), MOTOR_PARAM);
        v.extend(motor_params(s).iter().map(param_var));
        Layout {
            kind: UnitKind::Motor,
            vars: v,
            first_param: MOTOR_PARAM,
        }
    }

    /// The vehicle unit with the parameter values of `s` as start values.
    pub fn vehicle(s: &VehicleSetup) -> Layout {
        let mut v = vec![var(
            "time",
            VarType::Float64,
            Causality::Independent,
            Some(Unit::S),
            "simulation time",
        )];
        v.push(input(
            "ax",
            Unit::M_PER_S2,
            "longitudinal acceleration sensor (body frame)",
        ));
        v.push(input("ay", Unit::M_PER_S2, "lateral acceleration sensor"));
        v.push(input(
            "yaw_rate",
            Unit::RAD_PER_S,
            "yaw-rate sensor (positive counter-clockwise from above)",
        ));
        v.push(input(
            "vx",
            Unit::M_PER_S,
            "the vehicle's longitudinal speed signal",
        ));
        v.push(input(
            "vx_gps",
            Unit::M_PER_S,
            "GPS speed held between fixes; NaN until the first fix",
        ));
        v.push(input(
            "steer",
            Unit::RAD,
            "front-wheel steering angle (positive to the left)",
        ));
        for w in Wheel::ALL {
            v.push(input(
                &format!("omega_{w}"),
                Unit::RAD_PER_S,
                "wheel-speed sensor",
            ));
        }
        for w in Wheel::ALL {
            v.push(input(
                &format!("torque_cmd_{w}"),
                Unit::NM,
                "torque command sent to the drive, at the wheel",
            ));
        }
        for w in Wheel::ALL {
            for s in SLOT_NAMES {
                let mut x = var(
                    format!("lowlevel.{w}.{s}"),
                    VarType::Int32,
                    Causality::Input,
                    None,
                    format!(
                        "the {w} motor unit's fault.{s}: 0 none, nonzero an event in progress (its tolerability is decided here, Table 6)"
                    ),
                );
                x.start = 0.0;
                v.push(x);
            }
        }
        let units = [
            Unit::RAD_PER_S2,
            Unit::RAD_PER_S2,
            Unit::RAD_PER_S2,
            Unit::RAD_PER_S2,
            Unit::RAD_PER_S,
            Unit::M_PER_S2,
            Unit::M_PER_S2,
            Unit::M_PER_S,
            Unit::RAD_PER_S2,
            Unit::RAD_PER_S2,
            Unit::RAD_PER_S2,
            Unit::RAD_PER_S2,
        ];
        for (j, u) in units.iter().enumerate() {
            v.push(output(
                format!("r{}", j + 1),
                *u,
                format!("residual r{} (seed paper section 2)", j + 1),
            ));
        }
        for (j, u) in units.iter().enumerate() {
            v.push(output(
                format!("th{}", j + 1),
                *u,
                format!("adaptive threshold of r{} (section 2.7)", j + 1),
            ));
        }
        for t in FaultTarget::VEHICLE_TARGETS {
            v.push(var(
                format!("fault.{t}"),
                VarType::Int32,
                Causality::Output,
                None,
                format!("diagnosed {t}: {STATUS}"),
            ));
        }
        v.push(var(
            "fault.unknown",
            VarType::Int32,
            Causality::Output,
            None,
            format!("residuals fire that no single target explains: {STATUS}"),
        ));
        for w in Wheel::ALL {
            v.push(var(
                format!("flag.{w}"),
                VarType::Bool,
                Causality::Output,
                None,
                format!("H_{w}: the high level confirms a torque deviation of the {w} drive (connect to that motor unit's degraded)"),
            ));
        }
        debug_assert_eq!(v.len(), VEHICLE_PARAM);
        v.extend(vehicle_params(s).iter().map(param_var));
        Layout {
            kind: UnitKind::Vehicle,
            vars: v,
            first_param: VEHICLE_PARAM,
        }
    }

    /// The value reference of the variable called `name`.
    pub fn vr(&self, name: &str) -> Option<usize> {
        self.vars.iter().position(|v| v.name == name)
    }

    /// The GUID / instantiation token: a hash of everything but the start values (those come
    /// from resources/ at instantiation), so that a library of another layout refuses the FMU.
    pub fn guid(&self) -> String {
        // FNV-1a, 128 bits as two independent 64-bit streams.
        let mut a: u64 = 0xcbf2_9ce4_8422_2325;
        let mut b: u64 = 0x6c62_272e_07bb_0142;
        let mut feed = |bytes: &[u8]| {
            for &x in bytes {
                a = (a ^ u64::from(x)).wrapping_mul(0x0000_0100_0000_01b3);
                b = (b ^ u64::from(x))
                    .wrapping_mul(0x0000_0100_0000_01b3)
                    .rotate_left(5);
            }
        };
        feed(self.kind.as_str().as_bytes());
        feed(env!("CARGO_PKG_VERSION").as_bytes());
        for v in &self.vars {
            feed(v.name.as_bytes());
            feed(&[v.ty as u8, v.causality as u8, 0xff]);
        }
        let h = format!("{a:016x}{b:016x}");
        format!(
            "{{{}-{}-{}-{}-{}}}",
            &h[0..8],
            &h[8..12],
            &h[12..16],
            &h[16..20],
            &h[20..32]
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::defaults::Defaults;

    #[test]
    fn the_fixed_indices_name_the_documented_variables() {
        let d = Defaults::from_meta(None).unwrap();
        let m = Layout::motor(&d.motor);
        assert_eq!(m.vr("ia"), Some(MOTOR_IN));
        assert_eq!(m.vr("degraded"), Some(MOTOR_DEGRADED));
        assert_eq!(m.vr("r13"), Some(MOTOR_OUT));
        assert_eq!(m.vr("fault.current_a"), Some(MOTOR_FAULT));
        assert_eq!(m.vr("motor_dt"), Some(MOTOR_PARAM));
        let v = Layout::vehicle(&d.vehicle);
        assert_eq!(v.vr("ax"), Some(VEHICLE_IN));
        assert_eq!(v.vr("torque_cmd_rr"), Some(VEHICLE_LOW - 1));
        assert_eq!(v.vr("lowlevel.fl.current_a"), Some(VEHICLE_LOW));
        assert_eq!(v.vr("lowlevel.rr.position"), Some(VEHICLE_R - 1));
        assert_eq!(v.vr("r1"), Some(VEHICLE_R));
        assert_eq!(v.vr("th12"), Some(VEHICLE_FAULT - 1));
        assert_eq!(v.vr("fault.sensor.ax"), Some(VEHICLE_FAULT));
        assert_eq!(v.vr("fault.motor.fl.torque"), Some(VEHICLE_FAULT + 10));
        assert_eq!(v.vr("fault.unknown"), Some(VEHICLE_UNKNOWN));
        assert_eq!(v.vr("flag.rr"), Some(VEHICLE_PARAM - 1));
        assert_eq!(v.vr("vehicle_dt"), Some(VEHICLE_PARAM));
        assert_ne!(m.guid(), v.guid());
        // Start values do not change the GUID; names do.
        let mut d2 = d;
        d2.motor.model.r *= 2.0;
        assert_eq!(Layout::motor(&d2.motor).guid(), m.guid());
    }
}
