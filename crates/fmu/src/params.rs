//! The FMU parameters: every value of the `[vehicle]`, `[motor]` and `[diagnosis]` tables that
//! the diagnoser uses, by the names of a scenario's `[diagnosis]` table (`model.*` for the
//! vehicle model, `lowlevel.*` for the low level, the high level's names as they are), plus the
//! motor model (`motor.*`) and the sample periods (`motor_dt`, `vehicle_dt`).
//!
//! [`motor_params`] and [`vehicle_params`] list them with unit, description and the value of a
//! given configuration (the defaults written into modelDescription.xml and resources/);
//! [`MotorSetup::from_values`] and [`VehicleSetup::from_values`] build the configuration back
//! from name/value pairs through the core's own setters (`DiagnoserConfig::set`,
//! `VehicleModelParams::set`), so an FMU refuses exactly what a scenario file would.

use crate::units::Unit;
use wheeldiag_core::highlevel::{ConfigError, HighLevelConfig};
use wheeldiag_core::lowlevel::LowLevelConfig;
use wheeldiag_core::motor::MotorModel;
use wheeldiag_core::vehicle::VehicleModelParams;

/// How a parameter is typed in modelDescription.xml.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamType {
    /// A real number (`Real` / `Float64`).
    Real,
    /// A switch (`Boolean`): 0 off, 1 on.
    Switch,
}

/// One FMU parameter with its value in some configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// Variable name (structured naming convention).
    pub name: String,
    /// Unit of the value.
    pub unit: Unit,
    /// What it is, for modelDescription.xml.
    pub description: String,
    /// Real or switch.
    pub ty: ParamType,
    /// The value (switches: 0 or 1).
    pub value: f64,
}

fn real(name: impl Into<String>, unit: Unit, description: impl Into<String>, value: f64) -> Param {
    Param {
        name: name.into(),
        unit,
        description: description.into(),
        ty: ParamType::Real,
        value,
    }
}

fn switch(name: impl Into<String>, description: impl Into<String>, on: bool) -> Param {
    Param {
        name: name.into(),
        unit: Unit::ONE,
        description: description.into(),
        ty: ParamType::Switch,
        value: f64::from(u8::from(on)),
    }
}

/// The configuration of a motor unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorSetup {
    /// The diagnoser's nominal motor and inverter model.
    pub model: MotorModel,
    /// Low-level settings (`lowlevel.*`).
    pub config: LowLevelConfig,
    /// Sample period of the motor-control samples, s.
    pub dt: f64,
}

/// The configuration of a vehicle unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleSetup {
    /// The diagnoser's nominal vehicle model (`model.*`).
    pub model: VehicleModelParams,
    /// High-level settings.
    pub config: HighLevelConfig,
    /// Sample period of the vehicle samples, s.
    pub dt: f64,
}

/// The parameters of a motor unit with the values of `s`, in value-reference order.
pub fn motor_params(s: &MotorSetup) -> Vec<Param> {
    let m = &s.model;
    let c = &s.config;
    let d = &c.debounce;
    vec![
        real(
            "motor_dt",
            Unit::S,
            "sample period of the motor-control samples (one diagnosis step per period)",
            s.dt,
        ),
        real(
            "motor.r",
            Unit::OHM,
            "stator resistance per phase (nominal, cold)",
            m.r,
        ),
        real("motor.ld", Unit::HENRY, "d-axis inductance", m.ld),
        real("motor.lq", Unit::HENRY, "q-axis inductance", m.lq),
        real(
            "motor.phi_m",
            Unit::VOLT_SECOND,
            "magnet flux linkage (peak per phase)",
            m.phi_m,
        ),
        real("motor.np", Unit::ONE, "pole pairs", m.np),
        real(
            "motor.i_max",
            Unit::AMPERE,
            "peak phase-current rating (scales the noise part of the threshold)",
            m.i_max,
        ),
        real(
            "motor.dead_time_voltage",
            Unit::VOLT,
            "per-phase dead-time voltage error t_d f_sw v_dc at large current (0: not modelled)",
            m.dead_time_voltage,
        ),
        real(
            "motor.dead_time_band",
            Unit::AMPERE,
            "phase current below which the dead-time error falls linearly to zero",
            m.dead_time_band,
        ),
        real("motor.v_dc", Unit::VOLT, "DC-link voltage", m.v_dc),
        switch(
            "motor.dead_time_declared",
            "the dead-time voltage is declared (true) or unknown and learnt from 0 (false)",
            m.dead_time_declared,
        ),
        real(
            "lowlevel.filter.tc",
            Unit::S,
            "low-pass of the phase residuals against sensor noise",
            c.filter_tc,
        ),
        real(
            "lowlevel.envelope.tc",
            Unit::S,
            "decay of the residual envelope and of the threshold's hold",
            c.envelope_tc,
        ),
        real(
            "lowlevel.observer.correction_tc",
            Unit::S,
            "output injection of the model current (0: off)",
            c.correction_tc,
        ),
        real(
            "lowlevel.observer.resistance_tc",
            Unit::S,
            "time constant of the resistance learning (0: off)",
            c.resistance_tc,
        ),
        real(
            "lowlevel.inverter.memory",
            Unit::S,
            "memory of the fit of the dead-time voltage and the flux error (0: declared values as they are)",
            c.dead_time_memory,
        ),
        real(
            "lowlevel.inverter.c_dt_learned",
            Unit::ONE,
            "relative uncertainty left of a learnt dead-time voltage",
            c.c_dt_learned,
        ),
        real(
            "lowlevel.inverter.learn_max",
            Unit::ONE,
            "upper bound of the learnt dead-time voltage, fraction of v_dc",
            c.dead_time_max,
        ),
        real(
            "lowlevel.inverter.hold_time",
            Unit::S,
            "the voltage-error learning is held this long after a flag",
            c.dead_time_hold,
        ),
        real(
            "lowlevel.inverter.start_tc",
            Unit::S,
            "output injection while an undeclared dead time is learnt (0: off)",
            c.dead_time_start_tc,
        ),
        real(
            "lowlevel.inverter.min_current",
            Unit::ONE,
            "the voltage-error fit takes samples above this current, fraction of i_max",
            c.learn_min_current,
        ),
        real(
            "lowlevel.threshold.c_phi_learned",
            Unit::ONE,
            "relative uncertainty of the learnt flux linkage (plus angle offset, rad)",
            c.c_phi_learned,
        ),
        switch(
            "lowlevel.threshold.fixed_mode",
            "fixed threshold (true) or adaptive (false)",
            c.fixed_threshold,
        ),
        real(
            "lowlevel.threshold.fixed",
            Unit::ONE,
            "fixed threshold, fraction of motor.i_max",
            c.fixed,
        ),
        real(
            "lowlevel.threshold.c0",
            Unit::ONE,
            "noise floor of the adaptive threshold, fraction of motor.i_max",
            c.c0,
        ),
        real(
            "lowlevel.threshold.c_r",
            Unit::ONE,
            "relative uncertainty of R before learning",
            c.c_r,
        ),
        real(
            "lowlevel.threshold.c_r_learned",
            Unit::ONE,
            "relative uncertainty of the learnt R",
            c.c_r_learned,
        ),
        real(
            "lowlevel.threshold.c_phi",
            Unit::ONE,
            "relative uncertainty of the flux linkage (plus angle offset, rad)",
            c.c_phi,
        ),
        real(
            "lowlevel.threshold.c_dt",
            Unit::ONE,
            "relative uncertainty of the dead-time voltage",
            c.c_dt,
        ),
        real(
            "lowlevel.threshold.v0",
            Unit::VOLT,
            "voltage uncertainty not covered by the other terms",
            c.v0,
        ),
        real(
            "lowlevel.position.tc",
            Unit::S,
            "low-pass of the position residual r_theta",
            c.position_tc,
        ),
        real(
            "lowlevel.position.c_theta",
            Unit::RAD,
            "angle offset left after calibration",
            c.position_c_theta,
        ),
        real(
            "lowlevel.position.c_l",
            Unit::ONE,
            "relative uncertainty of L_q (saturation)",
            c.position_c_l,
        ),
        real(
            "lowlevel.position.current_offset",
            Unit::ONE,
            "current-sensor offset left after calibration, fraction of motor.i_max",
            c.position_current_offset,
        ),
        real(
            "lowlevel.position.v0",
            Unit::VOLT,
            "voltage uncertainty of r_theta not covered by the other terms",
            c.position_v0,
        ),
        real(
            "lowlevel.position.balance",
            Unit::ONE,
            "smaller / larger phase envelope of a rotating residual (position fault)",
            c.balance,
        ),
        real(
            "lowlevel.gate.recovery_time",
            Unit::S,
            "residuals are judged again this long after a dropout",
            c.recovery_time,
        ),
        real(
            "lowlevel.debounce.fail_time",
            Unit::S,
            "evidence needed to raise an event",
            d.fail_time,
        ),
        real(
            "lowlevel.debounce.heal_time",
            Unit::S,
            "absence of evidence needed to clear an event",
            d.heal_time,
        ),
        switch(
            "lowlevel.debounce.jump_up",
            "AUTOSAR jump to 0 of the debounce counter on the first evidence",
            d.jump_up,
        ),
        switch(
            "lowlevel.debounce.jump_down",
            "AUTOSAR jump to 0 of the debounce counter on the first absence of evidence",
            d.jump_down,
        ),
        real(
            "lowlevel.sequential.phase_drift",
            Unit::ONE,
            "drift of the CUSUM on the r13, r14 envelopes over their threshold (share of it)",
            c.sequential.drift[0],
        ),
        real(
            "lowlevel.sequential.phase_h",
            Unit::S,
            "decision threshold of the r13, r14 CUSUM (0: no sequential test)",
            c.sequential.h[0],
        ),
        real(
            "lowlevel.sequential.position_drift",
            Unit::ONE,
            "drift of the CUSUM on |r_theta| over its threshold (share of it)",
            c.sequential.drift[2],
        ),
        real(
            "lowlevel.sequential.position_h",
            Unit::S,
            "decision threshold of the |r_theta| CUSUM (0: no sequential test)",
            c.sequential.h[2],
        ),
    ]
}

/// Residual units of r1-r12 and of their exciting inputs (`wheeldiag_core::threshold`).
fn residual_units(j: usize) -> (Unit, Unit) {
    match j {
        4 => (Unit::RAD_PER_S, Unit::RAD_PER_S),
        5 | 6 => (Unit::M_PER_S2, Unit::M_PER_S2),
        7 => (Unit::M_PER_S, Unit::M_PER_S2),
        _ => (Unit::RAD_PER_S2, Unit::RAD_PER_S2),
    }
}

/// The parameters of a vehicle unit with the values of `s`, in value-reference order.
pub fn vehicle_params(s: &VehicleSetup) -> Vec<Param> {
    let m = &s.model;
    let c = &s.config;
    let r = &c.residual;
    let mut p = vec![real(
        "vehicle_dt",
        Unit::S,
        "sample period of the vehicle samples (one high-level step per period)",
        s.dt,
    )];
    let model: [(&str, Unit, &str, f64); 25] = [
        ("mass", Unit::KG, "total vehicle mass", m.mass),
        ("sprung_mass", Unit::KG, "sprung mass", m.sprung_mass),
        ("lf", Unit::M, "centre of gravity to front axle", m.lf),
        ("lr", Unit::M, "centre of gravity to rear axle", m.lr),
        ("track_f", Unit::M, "full front tread", m.track_f),
        ("track_r", Unit::M, "full rear tread", m.track_r),
        (
            "h_s",
            Unit::M,
            "sprung-mass centre-of-gravity height",
            m.h_s,
        ),
        ("i_z", Unit::KG_M2, "yaw inertia", m.i_z),
        ("r_eff", Unit::M, "effective rolling radius", m.r_eff),
        (
            "i_w",
            Unit::KG_M2,
            "spin inertia of one wheel with the motor rotor",
            m.i_w,
        ),
        (
            "k_x",
            Unit::ONE,
            "nominal longitudinal tanh-tire factor (eq. 4)",
            m.k_x,
        ),
        (
            "eps_x",
            Unit::ONE,
            "longitudinal tanh-tire slip factor (eq. 4)",
            m.eps_x,
        ),
        (
            "eps_x_load",
            Unit::ONE,
            "load sensitivity of the slip factor",
            m.eps_x_load,
        ),
        ("k_y", Unit::ONE, "lateral tanh-tire factor (eq. 5)", m.k_y),
        (
            "eps_y",
            Unit::PER_RAD,
            "lateral tanh-tire slip factor (eq. 5)",
            m.eps_y,
        ),
        (
            "c_alpha_f",
            Unit::N_PER_RAD,
            "cornering stiffness of the front axle (eq. 20)",
            m.c_alpha_f,
        ),
        (
            "c_alpha_r",
            Unit::N_PER_RAD,
            "cornering stiffness of the rear axle (eq. 20)",
            m.c_alpha_r,
        ),
        (
            "k_f",
            Unit::ONE,
            "share of the lateral weight shift on the front axle (eq. 8)",
            m.k_f,
        ),
        (
            "k_r",
            Unit::ONE,
            "share of the lateral weight shift on the rear axle (eq. 8)",
            m.k_r,
        ),
        ("g", Unit::M_PER_S2, "gravitational acceleration", m.g),
        (
            "f_roll",
            Unit::ONE,
            "rolling-resistance coefficient (0: the paper's form)",
            m.f_roll,
        ),
        (
            "f_roll_speed",
            Unit::S_PER_M,
            "speed term of the rolling-resistance coefficient",
            m.f_roll_speed,
        ),
        (
            "aero_drag",
            Unit::KG_PER_M,
            "aerodynamic drag factor rho c_d A / 2",
            m.aero_drag,
        ),
        (
            "drive_friction",
            Unit::NMS_PER_RAD,
            "viscous friction of each in-wheel drive",
            m.drive_friction,
        ),
        (
            "compliance_steer_f",
            Unit::RAD_PER_N,
            "lateral-force compliance steer of each front wheel",
            m.compliance_steer_f,
        ),
    ];
    for (name, unit, description, value) in model {
        p.push(real(
            format!("model.{name}"),
            unit,
            format!("vehicle model: {description}"),
            value,
        ));
    }
    let settings: [(&str, Unit, &str, f64); 34] = [
        (
            "filter.tc",
            Unit::S,
            "input low-pass of r1-r4, r9-r12 and k_x",
            r.filter_tc,
        ),
        (
            "filter.accel_tc",
            Unit::S,
            "filtered derivative of v_x and equal low-pass in r6",
            r.accel_tc,
        ),
        (
            "filter.lateral_tc",
            Unit::S,
            "low-pass of r5, r7",
            r.lateral_tc,
        ),
        ("filter.gps_tc", Unit::S, "low-pass of r8", r.gps_tc),
        (
            "gps.stale_time",
            Unit::S,
            "an unchanged GPS value releases the held v_x of r8 after this",
            r.gps_stale_time,
        ),
        (
            "gate.speed",
            Unit::M_PER_S,
            "speed gate of the bicycle residuals r5-r7",
            r.speed_gate,
        ),
        (
            "gate.slip_speed",
            Unit::M_PER_S,
            "speed gate of r1-r4, r9-r12, k_x; slip divisor floor",
            r.slip_gate,
        ),
        (
            "gate.recovery_time",
            Unit::S,
            "a channel is usable after this long without dropout (also the start-up)",
            c.recovery_time,
        ),
        (
            "yaw.offset_tc",
            Unit::S,
            "gyro offset compensation of the slips: time constant",
            r.yaw_offset.tc,
        ),
        (
            "yaw.offset_max",
            Unit::RAD_PER_S,
            "gyro offset compensation: largest learnt offset",
            r.yaw_offset.max,
        ),
        (
            "yaw.straight",
            Unit::RAD_PER_S,
            "offset learning only below this estimated yaw rate",
            r.yaw_offset.straight,
        ),
        (
            "yaw.straight_steer",
            Unit::RAD,
            "offset learning only below this steering angle",
            r.straight_steer,
        ),
        (
            "yaw.straight_holdoff",
            Unit::S,
            "offset learning only this long after the last steering",
            r.straight_holdoff,
        ),
        (
            "ax.offset_tc",
            Unit::S,
            "accelerometer offset compensation: time constant",
            r.ax_offset.tc,
        ),
        (
            "ax.offset_max",
            Unit::M_PER_S2,
            "accelerometer offset compensation: largest learnt offset",
            r.ax_offset.max,
        ),
        (
            "radius.offset_tc",
            Unit::S,
            "rolling-radius calibration: time constant",
            r.radius.tc,
        ),
        (
            "radius.offset_max",
            Unit::ONE,
            "rolling-radius calibration: largest relative correction",
            r.radius.max,
        ),
        (
            "radius.hold_time",
            Unit::S,
            "rolling-radius calibration held this long after a residual over threshold",
            r.radius.hold_time,
        ),
        (
            "radius.prior",
            Unit::ONE,
            "calibration phase: prior slip-offset uncertainty of an uncalibrated car (0: calibrated)",
            r.radius.prior,
        ),
        (
            "radius.calibration_time",
            Unit::S,
            "calibration phase: informative time of the running mean",
            r.radius.calibration_time,
        ),
        (
            "mass.tc",
            Unit::S,
            "online vehicle mass: forgetting time constant (0: fixed mass)",
            r.mass.tc,
        ),
        (
            "mass.min_excitation",
            Unit::M_PER_S2,
            "online vehicle mass: smallest |a_x + g f_r| that updates",
            r.mass.min_excitation,
        ),
        (
            "mass.prior",
            Unit::S,
            "online vehicle mass: weight of the nominal, seconds at 1 m/s2",
            r.mass.prior,
        ),
        (
            "mass.max",
            Unit::ONE,
            "online vehicle mass: relative clamp around the nominal",
            r.mass.max,
        ),
        (
            "kx.tc",
            Unit::S,
            "memory of the online k_x (eq. 13)",
            r.kx.tc,
        ),
        (
            "kx.calibration_tc",
            Unit::S,
            "memory of the calibrated k_x of r9-r12 (0: eq. 25's nominal)",
            r.kx.calibration_tc,
        ),
        (
            "kx.hold_time",
            Unit::S,
            "k_x held this long after r6 fired",
            r.kx.hold_time,
        ),
        (
            "kx.min_excitation",
            Unit::ONE,
            "k_x is updated while the eq. 13 divisor exceeds this times m g",
            r.kx.min_excitation,
        ),
        ("kx.min", Unit::ONE, "lower clamp of k_x", r.kx.min),
        ("kx.max", Unit::ONE, "upper clamp of k_x", r.kx.max),
        (
            "threshold.t_hp",
            Unit::S,
            "T2 of the adaptive threshold (high-pass)",
            c.threshold_t_hp,
        ),
        (
            "threshold.t_lp",
            Unit::S,
            "T3 of the adaptive threshold (smoothing)",
            c.threshold_t_lp,
        ),
        (
            "debounce.fail_time",
            Unit::S,
            "evidence needed to raise an event",
            c.debounce.fail_time,
        ),
        (
            "debounce.heal_time",
            Unit::S,
            "absence of evidence needed to clear an event",
            c.debounce.heal_time,
        ),
    ];
    for (name, unit, description, value) in settings {
        p.push(real(name, unit, description, value));
    }
    p.push(switch(
        "filter.spike_median",
        "median-of-three spike filter on every channel",
        c.spike_median,
    ));
    p.push(switch(
        "threshold.fixed_mode",
        "fixed thresholds (true) or adaptive (false, section 2.7)",
        c.fixed_thresholds,
    ));
    p.push(switch(
        "debounce.jump_up",
        "AUTOSAR jump to 0 of the debounce counter on the first evidence",
        c.debounce.jump_up,
    ));
    p.push(switch(
        "debounce.jump_down",
        "AUTOSAR jump to 0 of the debounce counter on the first absence of evidence",
        c.debounce.jump_down,
    ));
    for (j, t) in c.thresholds.iter().enumerate() {
        let n = j + 1;
        let (ru, iu) = residual_units(j);
        let per_input = ru.over(iu);
        let fields: [(&str, Unit, &str, f64); 11] = [
            ("c0", ru, "constant part", t.c0),
            ("c1", per_input, "static gain on the exciting input", t.c1),
            ("c2", per_input, "dynamic gain T1/T2", t.c2),
            (
                "cv",
                ru.times(Unit::M_PER_S),
                "speed term cv / max(v_x, gate.slip_speed)",
                t.cv,
            ),
            (
                "cl",
                ru.over(Unit::M_PER_S2),
                "gain on the high-passed kinematic lateral acceleration",
                t.cl,
            ),
            (
                "cy",
                ru.over(Unit::RAD_PER_S),
                "gain on the smoothed kinematic yaw rate v_x delta / l",
                t.cy,
            ),
            (
                "ca",
                ru.over(Unit::M_PER_S2),
                "gain on the smoothed kinematic lateral acceleration",
                t.ca,
            ),
            (
                "cyd",
                ru.over(Unit::RAD_PER_S),
                "gain on the dynamic part of the kinematic yaw rate",
                t.cyd,
            ),
            (
                "cx",
                ru.over(Unit::M_PER_S2),
                "gain on the smoothed commanded acceleration",
                t.cx,
            ),
            (
                "cxd",
                ru.over(Unit::M_PER_S2),
                "gain on the dynamic part of the commanded acceleration",
                t.cxd,
            ),
            ("fixed", ru, "threshold in fixed mode", t.fixed),
        ];
        for (f, unit, description, value) in fields {
            p.push(real(
                format!("threshold.r{n}.{f}"),
                unit,
                format!("threshold of r{n}: {description}"),
                value,
            ));
        }
    }
    let seq = &c.sequential;
    for (j, (drift, h)) in seq.drift.iter().zip(&seq.h).enumerate() {
        let n = j + 1;
        p.push(real(
            format!("sequential.r{n}.drift"),
            Unit::ONE,
            format!("drift of the CUSUM on |r{n}| over its threshold (share of it)"),
            *drift,
        ));
        p.push(real(
            format!("sequential.r{n}.h"),
            Unit::S,
            format!("decision threshold of r{n}'s CUSUM (0: no sequential test)"),
            *h,
        ));
    }
    p
}

/// A motor setup whose every field is overwritten by [`motor_params`]' names.
pub fn motor_base() -> MotorSetup {
    MotorSetup {
        model: MotorModel {
            r: 1.0,
            ld: 1.0,
            lq: 1.0,
            phi_m: 1.0,
            np: 1.0,
            i_max: 1.0,
            dead_time_voltage: 0.0,
            dead_time_band: 1.0,
            v_dc: 1.0,
            dead_time_declared: false,
        },
        config: LowLevelConfig::default(),
        dt: 1.0,
    }
}

/// A vehicle setup whose every field is overwritten by [`vehicle_params`]' names.
pub fn vehicle_base() -> VehicleSetup {
    VehicleSetup {
        model: VehicleModelParams::default(),
        config: HighLevelConfig::default(),
        dt: 1e-3,
    }
}

fn period(name: &str, value: f64) -> Result<f64, ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::invalid(name, "must be finite and > 0"))
    }
}

impl MotorSetup {
    /// Sets one parameter by name ([`motor_params`]); the error names the key.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ConfigError> {
        let m = &mut self.model;
        let positive = |v: f64| period(name, v);
        match name {
            "motor_dt" => self.dt = period(name, value)?,
            "motor.r" => m.r = positive(value)?,
            "motor.ld" => m.ld = positive(value)?,
            "motor.lq" => m.lq = positive(value)?,
            "motor.phi_m" => m.phi_m = positive(value)?,
            "motor.np" => {
                if !(value.is_finite() && value >= 1.0 && value.fract() == 0.0) {
                    return Err(ConfigError::invalid(name, "must be a whole number >= 1"));
                }
                m.np = value;
            }
            "motor.i_max" => m.i_max = positive(value)?,
            "motor.dead_time_voltage" => {
                if !(value.is_finite() && value >= 0.0) {
                    return Err(ConfigError::invalid(name, "must be finite and >= 0"));
                }
                m.dead_time_voltage = value;
            }
            "motor.dead_time_band" => m.dead_time_band = positive(value)?,
            "motor.v_dc" => m.v_dc = positive(value)?,
            "motor.dead_time_declared" => {
                m.dead_time_declared = match value {
                    0.0 => false,
                    1.0 => true,
                    _ => return Err(ConfigError::invalid(name, "a switch: 0 or 1")),
                }
            }
            _ => self.config.set(name, value)?,
        }
        Ok(())
    }

    /// Whether `value` is acceptable for `name` alone (the whole set is checked by
    /// [`Self::from_values`]).
    pub fn check(name: &str, value: f64) -> Result<(), ConfigError> {
        motor_base().set(name, value)
    }

    /// The setup of these name/value pairs (all of [`motor_params`]' names), checked as a
    /// whole (`MotorModel::validate`).
    pub fn from_values<'a>(
        values: impl IntoIterator<Item = (&'a str, f64)>,
    ) -> Result<Self, ConfigError> {
        let mut s = motor_base();
        for (name, value) in values {
            s.set(name, value)?;
        }
        s.model.validate()?;
        Ok(s)
    }
}

impl VehicleSetup {
    /// Sets one parameter by name ([`vehicle_params`]); the error names the key.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ConfigError> {
        if name == "vehicle_dt" {
            self.dt = period(name, value)?;
        } else if let Some(n) = name.strip_prefix("model.") {
            self.model.set(n, value).map_err(|e| prefixed(e, name))?;
        } else if name.starts_with("lowlevel.") {
            return Err(ConfigError::unknown(name));
        } else {
            self.config.set(name, value)?;
        }
        Ok(())
    }

    /// Whether `value` is acceptable for `name` alone (the whole set is checked by
    /// [`Self::from_values`]).
    pub fn check(name: &str, value: f64) -> Result<(), ConfigError> {
        vehicle_base().set(name, value)
    }

    /// The setup of these name/value pairs (all of [`vehicle_params`]' names), checked as a
    /// whole (`VehicleModelParams::validate`, `HighLevelConfig::validate`).
    pub fn from_values<'a>(
        values: impl IntoIterator<Item = (&'a str, f64)>,
    ) -> Result<Self, ConfigError> {
        let mut s = vehicle_base();
        for (name, value) in values {
            s.set(name, value)?;
        }
        s.model
            .validate()
            .map_err(|e| prefixed(e, &format!("model.{}", e.key())))?;
        s.config.validate()?;
        Ok(s)
    }
}

/// `e` about the FMU variable `name` (the core names `model.*` keys without their prefix).
fn prefixed(e: ConfigError, name: &str) -> ConfigError {
    ConfigError::new(e.kind(), name, e.reason())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::defaults::{Defaults, UnitKind};

    fn pairs(p: &[Param]) -> impl Iterator<Item = (&str, f64)> {
        p.iter().map(|p| (p.name.as_str(), p.value))
    }

    #[test]
    fn names_are_unique_and_round_trip_through_the_core_setters() {
        let d = Defaults::from_meta(None).unwrap();
        let m = d.motor;
        let pm = motor_params(&m);
        let back = MotorSetup::from_values(pairs(&pm)).unwrap();
        assert_eq!(back, m);
        let v = d.vehicle;
        let pv = vehicle_params(&v);
        let back = VehicleSetup::from_values(pairs(&pv)).unwrap();
        // The fitted vehicle model has no default value: every field came through a name.
        assert_eq!(back, v);
        assert_ne!(v.model, VehicleModelParams::default());
        for p in [&pm, &pv] {
            let mut names: Vec<&str> = p.iter().map(|p| p.name.as_str()).collect();
            names.sort_unstable();
            let n = names.len();
            names.dedup();
            assert_eq!(names.len(), n, "duplicate parameter names");
        }
        assert_eq!(pv.len(), 1 + 25 + 34 + 4 + 12 * 11 + 12 * 2);
        let _ = UnitKind::Motor;
    }

    #[test]
    fn bad_values_are_refused_with_their_name() {
        let d = Defaults::from_meta(None).unwrap();
        let mut m = d.motor;
        for (k, v) in [
            ("motor.r", -1.0),
            ("motor.np", 2.5),
            ("motor_dt", 0.0),
            ("lowlevel.envelope.tc", 0.0),
            ("motor.dead_time_declared", 0.5),
        ] {
            let e = m.set(k, v).unwrap_err();
            assert_eq!(e.key(), k);
        }
        assert!(m.set("lowlevel.nope", 1.0).is_err());
        let mut v = d.vehicle;
        for (k, x) in [
            ("model.mass", -5.0),
            ("vehicle_dt", f64::NAN),
            ("threshold.r3.c0", -1.0),
        ] {
            let e = v.set(k, x).unwrap_err();
            assert_eq!(e.key(), k);
        }
        // Consistency is checked on the whole set: a sprung mass above the mass.
        let mut p = vehicle_params(&v);
        for q in &mut p {
            if q.name == "model.sprung_mass" {
                q.value = 1e5;
            }
        }
        let e = VehicleSetup::from_values(pairs(&p)).unwrap_err();
        assert_eq!(e.key(), "model.sprung_mass");
    }
}
