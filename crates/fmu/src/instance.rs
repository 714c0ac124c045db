//! One FMU instance, independent of the FMI version: the state machine, the variable values,
//! the diagnoser, the sampling on the unit's own clock. The C functions of [`crate::ffi`] are
//! thin wrappers around it; everything here is safe Rust and owns its state (no globals, so
//! instances are isolated).
//!
//! States (FMI 2.0 names / FMI 3.0 names): `Instantiated`; `Initialization` (initialization
//! mode); `Step` (slaveInitialized / step mode); `Terminated`; `Error`. A call in a state that
//! does not allow it, or a refused value, returns [`Status::Error`], logs why, and puts the
//! instance into `Error`: from there only getters, `Reset`, `SetFMUstate` and `FreeInstance`
//! are allowed, as the standard says.
//!
//! Sampling: the unit diagnoses one sample per sample period (`motor_dt` / `vehicle_dt`),
//! on the grid `startTime + k · period`. `doStep(t, h)` takes the inputs as set at `t`; if a
//! grid point falls at `t` (within 1e-6 of a period) the sample `t` is diagnosed, and the
//! outputs after the step are its result (a one-step delay, as for any sampled controller).
//! Communication steps may be shorter than the period (then the steps between grid points only
//! pass time; the vehicle unit still takes in low-level changes at every step), never longer:
//! one input value cannot make several samples.

use crate::defaults::UnitKind;
use crate::layout::{
    Causality, Layout, MOTOR_DEGRADED, MOTOR_FAULT, MOTOR_IN, MOTOR_OUT, VEHICLE_FAULT,
    VEHICLE_FLAG, VEHICLE_IN, VEHICLE_LOW, VEHICLE_R, VEHICLE_TH, VEHICLE_UNKNOWN, VarType,
};
use crate::params::{MotorSetup, VehicleSetup};
use std::sync::Arc;
use wheeldiag_core::highlevel::ConfigError;
use wheeldiag_core::integrated::{DiagnosedFault, Diagnoser, DiagnoserConfig};
use wheeldiag_core::isolation::debounce::{Event, EventChange, EventChanges};
use wheeldiag_core::lowlevel::{L1, L2, LowLevelDiagnoser, SLOTS, r13_bit, r14_bit};
use wheeldiag_core::motor::MotorModel;
use wheeldiag_core::{FaultTarget, MotorId, MotorSample, VehicleSample, Wheel};

/// The status of a call (the values of `fmi2Status` and `fmi3Status`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    /// All well.
    Ok = 0,
    /// Done, with a warning logged.
    Warning = 1,
    /// Not done; the instance can go on.
    Discard = 2,
    /// Not done; the instance is in the error state.
    Error = 3,
    /// The instance is unusable.
    Fatal = 4,
}

/// The state of an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    /// After instantiation or reset: parameters and inputs may be set.
    Instantiated,
    /// Initialization mode: parameters and inputs may be set, outputs read.
    Initialization,
    /// Initialised: steps, inputs, outputs.
    Step,
    /// After terminate.
    Terminated,
    /// After an error.
    Error,
}

impl State {
    fn name(self) -> &'static str {
        match self {
            State::Instantiated => "Instantiated",
            State::Initialization => "InitializationMode",
            State::Step => "StepMode",
            State::Terminated => "Terminated",
            State::Error => "Error",
        }
    }
}

/// Where an instance's messages go (the FMI logger callback).
pub trait Logger {
    /// Logs `message` of `category` with `status`.
    fn log(&self, status: Status, category: &str, message: &str);
}

/// A logger that drops everything (no callback given).
pub struct NoLogger;

impl Logger for NoLogger {
    fn log(&self, _: Status, _: &str, _: &str) {}
}

/// Log category of errors.
pub const LOG_ERROR: &str = "logStatusError";
/// Log category of warnings.
pub const LOG_WARNING: &str = "logStatusWarning";
/// Log category of the diagnosis events (only with debug logging on).
pub const LOG_EVENTS: &str = "logEvents";
/// Every log category, for modelDescription.xml.
pub const LOG_CATEGORIES: [(&str, &str); 3] = [
    (LOG_ERROR, "errors: wrong call order, refused values"),
    (LOG_WARNING, "warnings"),
    (
        LOG_EVENTS,
        "diagnosis events as they begin and end (debug logging)",
    ),
];

/// A failed call: the status to return (the message is logged already).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Failed(pub Status);

/// The result of a call.
pub type CallResult<T = ()> = Result<T, Failed>;

/// The motor unit's diagnosis.
#[derive(Clone, Debug)]
struct MotorRun {
    low: LowLevelDiagnoser,
}

/// The vehicle unit's diagnosis.
#[derive(Clone, Debug)]
struct VehicleRun {
    diag: Diagnoser,
    /// The low-level inputs of the previous step (wheel-major).
    low_in: [[bool; SLOTS]; 4],
    /// When each low-level event in progress began, s.
    low_began: [[f64; SLOTS]; 4],
}

#[derive(Clone, Debug)]
enum Run {
    Motor(Box<MotorRun>),
    Vehicle(Box<VehicleRun>),
}

/// What `GetFMUstate` saves: everything but the logger.
#[derive(Clone, Debug)]
pub struct Snapshot {
    kind: UnitKind,
    state: State,
    vals: Vec<f64>,
    run: Option<Run>,
    time: f64,
    start: f64,
    next: u64,
    dt: f64,
}

/// One instance.
pub struct Instance {
    layout: Arc<Layout>,
    /// Type and causality by value reference (the hot path of the setters reads only this).
    slots: Vec<(VarType, Causality)>,
    name: String,
    logger: Box<dyn Logger>,
    debug_events: bool,
    defaults: Vec<f64>,
    s: Snapshot,
}

/// Relative tolerance of communication points against the unit's time and grid, of a period.
const GRID_TOLERANCE: f64 = 1e-6;

impl Instance {
    /// A new instance of `layout` with parameter values `defaults` (by value reference, the
    /// whole layout's length: the start values).
    pub fn new(
        layout: Arc<Layout>,
        name: &str,
        defaults: Vec<f64>,
        logger: Box<dyn Logger>,
        debug_events: bool,
    ) -> Self {
        let kind = layout.kind;
        let vals = defaults.clone();
        let slots = layout.vars.iter().map(|v| (v.ty, v.causality)).collect();
        Instance {
            layout,
            slots,
            name: name.to_string(),
            logger,
            debug_events,
            defaults,
            s: Snapshot {
                kind,
                state: State::Instantiated,
                vals,
                run: None,
                time: 0.0,
                start: 0.0,
                next: 0,
                dt: 1.0,
            },
        }
    }

    /// The start values of `layout`, by value reference.
    pub fn start_values(layout: &Layout) -> Vec<f64> {
        layout.vars.iter().map(|v| v.start).collect()
    }

    /// The instance name given at instantiation.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The layout.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The current state.
    pub fn state(&self) -> State {
        self.s.state
    }

    /// The unit's time (the last communication point reached), s.
    pub fn time(&self) -> f64 {
        self.s.time
    }

    /// Switches the debug messages (diagnosis events) on or off.
    pub fn set_debug_logging(&mut self, on: bool) {
        self.debug_events = on;
    }

    /// Logs an error and fails with `status` (the error state for [`Status::Error`]).
    pub fn fail(&mut self, status: Status, message: &str) -> Failed {
        self.logger.log(status, LOG_ERROR, message);
        if status >= Status::Error {
            self.s.state = State::Error;
        }
        Failed(status)
    }

    /// Puts the instance into the error state without logging (after a caught panic).
    pub fn poison(&mut self) {
        self.s.state = State::Error;
    }

    /// Logs a warning.
    pub fn warn(&self, message: &str) {
        self.logger.log(Status::Warning, LOG_WARNING, message);
    }

    /// Fails unless the state is one of `allowed` (`f` names the function in the message).
    pub fn require(&mut self, f: &str, allowed: &[State]) -> CallResult {
        if allowed.contains(&self.s.state) {
            Ok(())
        } else {
            let st = self.s.state.name();
            Err(self.fail(
                Status::Error,
                &format!("{f}: not allowed in state {st} (wrong call order)"),
            ))
        }
    }

    /// Sets the start time of the sampling grid (FMI 2.0 `SetupExperiment`, FMI 3.0
    /// `EnterInitializationMode`).
    pub fn set_start_time(&mut self, start: f64) -> CallResult {
        if !start.is_finite() {
            return Err(self.fail(Status::Error, &format!("startTime {start} is not finite")));
        }
        self.s.start = start;
        self.s.time = start;
        Ok(())
    }

    /// Instantiated → initialization mode.
    pub fn enter_initialization(&mut self, f: &str) -> CallResult {
        self.require(f, &[State::Instantiated])?;
        self.s.state = State::Initialization;
        Ok(())
    }

    /// Initialization mode → step mode: the parameters are checked as a whole and the
    /// diagnoser is built.
    pub fn exit_initialization(&mut self, f: &str) -> CallResult {
        self.require(f, &[State::Initialization])?;
        let built = self.build();
        match built {
            Ok((run, dt)) => {
                self.s.run = Some(run);
                self.s.dt = dt;
                self.s.next = 0;
                self.s.time = self.s.start;
                self.s.state = State::Step;
                Ok(())
            }
            Err(e) => Err(self.fail(
                Status::Error,
                &format!("{f}: parameter {e} (the parameters are checked together here)"),
            )),
        }
    }

    fn param_values(&self) -> impl Iterator<Item = (&str, f64)> {
        let first = self.layout.first_param;
        self.layout
            .vars
            .iter()
            .zip(&self.s.vals)
            .skip(first)
            .map(|(v, x)| (v.name.as_str(), *x))
    }

    fn build(&self) -> Result<(Run, f64), ConfigError> {
        match self.layout.kind {
            UnitKind::Motor => {
                let s = MotorSetup::from_values(self.param_values())?;
                let low = LowLevelDiagnoser::new(MotorId::Bench, s.model, s.config, s.dt)?;
                Ok((Run::Motor(Box::new(MotorRun { low })), s.dt))
            }
            UnitKind::Vehicle => {
                let s = VehicleSetup::from_values(self.param_values())?;
                // The diagnoser's own low levels are not stepped (the motor units run them;
                // their changes come in through `integrate_low_level`), so any valid motor.
                let motor = MotorModel {
                    r: 1.0,
                    ld: 1e-3,
                    lq: 1e-3,
                    phi_m: 0.1,
                    np: 1.0,
                    i_max: 100.0,
                    dead_time_voltage: 0.0,
                    dead_time_band: 1.0,
                    v_dc: 300.0,
                    dead_time_declared: true,
                };
                let config = DiagnoserConfig {
                    high: s.config,
                    low: Default::default(),
                    dem: Default::default(),
                };
                let diag = Diagnoser::new_vehicle(s.model, motor, config, s.dt, 1e-4)?;
                Ok((
                    Run::Vehicle(Box::new(VehicleRun {
                        diag,
                        low_in: [[false; SLOTS]; 4],
                        low_began: [[0.0; SLOTS]; 4],
                    })),
                    s.dt,
                ))
            }
        }
    }

    /// → terminated.
    pub fn terminate(&mut self, f: &str) -> CallResult {
        self.require(f, &[State::Step])?;
        self.s.state = State::Terminated;
        Ok(())
    }

    /// Back to the state after instantiation, with the default parameter values.
    pub fn reset(&mut self) {
        self.s = Snapshot {
            kind: self.layout.kind,
            state: State::Instantiated,
            vals: self.defaults.clone(),
            run: None,
            time: 0.0,
            start: 0.0,
            next: 0,
            dt: 1.0,
        };
    }

    /// A copy of the state (`GetFMUstate`).
    pub fn snapshot(&self) -> Snapshot {
        self.s.clone()
    }

    /// Restores a copy (`SetFMUstate`); one of another unit kind is refused.
    pub fn restore(&mut self, f: &str, s: &Snapshot) -> CallResult {
        if s.kind != self.layout.kind || s.vals.len() != self.s.vals.len() {
            return Err(self.fail(Status::Error, &format!("{f}: the state is of another unit")));
        }
        self.s = s.clone();
        Ok(())
    }

    /// Overwrites the copy `dst` with the current state (`GetFMUstate` into an existing one).
    pub fn snapshot_into(&self, dst: &mut Snapshot) {
        dst.clone_from(&self.s);
    }

    /// The index of `vr` if it is a variable of type `ty`, else why not.
    fn lookup(&self, f: &str, vr: u32, ty: VarType) -> Result<usize, String> {
        let i = vr as usize;
        match self.layout.vars.get(i) {
            Some(v) if v.ty == ty => Ok(i),
            Some(v) => Err(format!(
                "{f}: value reference {vr} is {} of type {:?}, not {ty:?}",
                v.name, v.ty
            )),
            None => Err(format!("{f}: unknown value reference {vr}")),
        }
    }

    /// Reads values (any state but `Instantiated`).
    pub fn get(&mut self, f: &str, ty: VarType, vrs: &[u32], out: &mut [f64]) -> CallResult {
        if !matches!(
            self.s.state,
            State::Initialization | State::Step | State::Terminated | State::Error
        ) {
            self.require(f, &[])?;
        }
        if vrs.len() != out.len() {
            return Err(self.fail(Status::Error, &format!("{f}: nValues != nvr")));
        }
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            let i = *vr as usize;
            if i != 0 && self.slots.get(i).is_some_and(|s| s.0 == ty) {
                *o = self.s.vals.get(i).copied().unwrap_or(f64::NAN);
                continue;
            }
            match self.lookup(f, *vr, ty) {
                Ok(0) => *o = self.s.time,
                Ok(i) => *o = self.s.vals.get(i).copied().unwrap_or(f64::NAN),
                Err(msg) => return Err(self.fail(Status::Error, &msg)),
            }
        }
        Ok(())
    }

    /// Why `x` cannot be written to `vr` now, if it cannot.
    fn refusal(&self, f: &str, ty: VarType, vr: u32, x: f64) -> Result<usize, String> {
        let i = self.lookup(f, vr, ty)?;
        let Some(v) = self.layout.vars.get(i) else {
            return Err(format!("{f}: unknown value reference {vr}"));
        };
        match v.causality {
            Causality::Input => {
                if ty == VarType::Int32 && !(0.0..=2.0).contains(&x) {
                    return Err(format!("{f}: {} = {x}: must be 0, 1 or 2", v.name));
                }
            }
            Causality::Parameter => {
                if self.s.state == State::Step {
                    return Err(format!(
                        "{f}: {} is a fixed parameter: settable only before the end of initialisation",
                        v.name
                    ));
                }
                if let Err(e) = self.check_param(&v.name, x) {
                    return Err(format!("{f}: {} = {x} refused: {}", v.name, e.reason()));
                }
            }
            Causality::Output | Causality::Independent => {
                return Err(format!("{f}: {} is not an input or parameter", v.name));
            }
        }
        Ok(i)
    }

    /// Writes values: parameters before the end of initialisation, inputs before and between
    /// steps; parameter values are checked one by one here (and together at the end of
    /// initialisation), integer inputs must be 0, 1 or 2, Booleans are stored as 0 or 1.
    pub fn set(&mut self, f: &str, ty: VarType, vrs: &[u32], values: &[f64]) -> CallResult {
        if !matches!(
            self.s.state,
            State::Instantiated | State::Initialization | State::Step
        ) {
            self.require(f, &[])?;
        }
        if vrs.len() != values.len() {
            return Err(self.fail(Status::Error, &format!("{f}: nValues != nvr")));
        }
        for (vr, x) in vrs.iter().zip(values) {
            let i = *vr as usize;
            // The usual call: a Real input.
            if ty == VarType::Float64
                && self.slots.get(i) == Some(&(VarType::Float64, Causality::Input))
            {
                if let Some(slot) = self.s.vals.get_mut(i) {
                    *slot = *x;
                }
                continue;
            }
            let i = match self.refusal(f, ty, *vr, *x) {
                Ok(i) => i,
                Err(msg) => return Err(self.fail(Status::Error, &msg)),
            };
            let x = if ty == VarType::Bool {
                f64::from(u8::from(*x != 0.0))
            } else {
                *x
            };
            if let Some(slot) = self.s.vals.get_mut(i) {
                *slot = x;
            }
        }
        Ok(())
    }

    fn check_param(&self, name: &str, value: f64) -> Result<(), ConfigError> {
        match self.layout.kind {
            UnitKind::Motor => MotorSetup::check(name, value),
            UnitKind::Vehicle => VehicleSetup::check(name, value),
        }
    }

    /// One communication step from `t` (must be the unit's time) of length `h` (s, > 0, at
    /// most one sample period).
    pub fn do_step(&mut self, f: &str, t: f64, h: f64) -> CallResult {
        if self.s.state != State::Step {
            self.require(f, &[State::Step])?;
        }
        let dt = self.s.dt;
        let tol = GRID_TOLERANCE * dt;
        if !(h.is_finite() && h > 0.0) {
            return Err(self.fail(
                Status::Error,
                &format!("{f}: communicationStepSize {h} must be finite and > 0"),
            ));
        }
        let on_time = (t - self.s.time).abs() <= tol;
        if !on_time {
            let msg = format!(
                "{f}: currentCommunicationPoint {t} is not the unit's time {}",
                self.s.time
            );
            return Err(self.fail(Status::Error, &msg));
        }
        if h > dt + tol {
            let msg = format!(
                "{f}: communicationStepSize {h} s exceeds the sample period {dt} s (one diagnosis per period; step at the period, or set the period parameter)"
            );
            return Err(self.fail(Status::Error, &msg));
        }
        let due = self.s.start + self.s.next as f64 * dt;
        let sample = t + tol >= due;
        if sample {
            self.s.next += 1;
            if t + tol >= due + dt {
                // Off the grid (a master's steps not dividing the period): the next grid
                // point after t.
                let k = ((t + tol - self.s.start) / dt).floor() + 1.0;
                if k.is_finite() && k > 0.0 {
                    self.s.next = k as u64;
                }
            }
        }
        let debug = self.debug_events;
        let mut events: Vec<String> = Vec::new();
        let vals = &mut self.s.vals;
        match self.s.run.as_mut() {
            Some(Run::Motor(m)) if sample => {
                motor_step(m, vals, t, debug.then_some(&mut events));
            }
            Some(Run::Motor(_)) => {}
            Some(Run::Vehicle(v)) => {
                let changed = vehicle_low_inputs(v, vals, t);
                if sample {
                    vehicle_step(v, vals, t, debug.then_some(&mut events));
                } else if changed {
                    // Between vehicle samples (a master stepping finer than the vehicle
                    // rate): the low-level changes are decided and reported now.
                    let out = *v.diag.apply_high_level(t, std::iter::empty());
                    vehicle_outputs(&out, vals, t, debug.then_some(&mut events));
                }
            }
            None => {}
        }
        for e in &events {
            self.logger.log(Status::Ok, crate::instance::LOG_EVENTS, e);
        }
        self.s.time = t + h;
        Ok(())
    }
}

fn get(vals: &[f64], i: usize) -> f64 {
    vals.get(i).copied().unwrap_or(f64::NAN)
}

fn put(vals: &mut [f64], i: usize, x: f64) {
    if let Some(v) = vals.get_mut(i) {
        *v = x;
    }
}

fn status(tolerable: bool) -> f64 {
    if tolerable { 1.0 } else { 2.0 }
}

fn slot_of(t: FaultTarget) -> Option<usize> {
    match t {
        FaultTarget::CurrentA(_) => Some(0),
        FaultTarget::CurrentB(_) => Some(1),
        FaultTarget::Position(_) => Some(2),
        _ => None,
    }
}

fn motor_step(m: &mut MotorRun, vals: &mut [f64], t: f64, log: Option<&mut Vec<String>>) {
    let s = MotorSample {
        t,
        ia: get(vals, MOTOR_IN),
        ib: get(vals, MOTOR_IN + 1),
        theta: get(vals, MOTOR_IN + 2),
        omega_r: get(vals, MOTOR_IN + 3),
        vd: get(vals, MOTOR_IN + 4),
        vq: get(vals, MOTOR_IN + 5),
    };
    let degraded = get(vals, MOTOR_DEGRADED) != 0.0;
    m.low.set_tolerable(!degraded);
    if degraded {
        // Table 6: an event in progress when the high level confirms the degradation goes on
        // as intolerable until it clears.
        if let Some(st) = vals.get_mut(MOTOR_FAULT..MOTOR_FAULT + 3) {
            for x in st.iter_mut().filter(|x| **x == 1.0) {
                *x = 2.0;
            }
        }
    }
    let out = m.low.step(&s);
    let outputs = [
        out.r[0],
        out.r[1],
        out.threshold[0],
        out.threshold[1],
        f64::from(u8::from(out.flags & L1 != 0)),
        f64::from(u8::from(out.flags & L2 != 0)),
    ];
    if let Some(dst) = vals.get_mut(MOTOR_OUT..MOTOR_OUT + 6) {
        dst.copy_from_slice(&outputs);
    }
    if out.changes.is_empty() {
        return;
    }
    let mut log = log;
    for c in out.changes.iter() {
        let (e, began) = match c {
            EventChange::Began(e) => (e, true),
            EventChange::Ended(e) => (e, false),
        };
        if let Some(k) = slot_of(e.fault) {
            put(
                vals,
                MOTOR_FAULT + k,
                if began { status(e.tolerable) } else { 0.0 },
            );
        }
        if let Some(l) = log.as_deref_mut() {
            l.push(event_message(t, &e.fault.to_string(), e.tolerable, began));
        }
    }
}

fn event_message(t: f64, what: &str, tolerable: bool, began: bool) -> String {
    if began {
        let tol = if tolerable {
            "tolerable"
        } else {
            "intolerable"
        };
        format!("t = {t:.6} s: {what} began ({tol})")
    } else {
        format!("t = {t:.6} s: {what} ended")
    }
}

/// Takes in the low-level inputs: each change since the previous step is an event change of
/// that wheel's low level at `t`, integrated by Table 6 (ends before begins).
fn vehicle_low_inputs(v: &mut VehicleRun, vals: &[f64], t: f64) -> bool {
    let mut any = false;
    for (w, wheel) in Wheel::ALL.iter().enumerate() {
        let motor = MotorId::Wheel(*wheel);
        let mut now = [false; SLOTS];
        for (k, n) in now.iter_mut().enumerate() {
            *n = get(vals, VEHICLE_LOW + 3 * w + k) != 0.0;
        }
        let (Some(prev), Some(began)) = (v.low_in.get_mut(w), v.low_began.get_mut(w)) else {
            continue;
        };
        if now == *prev {
            continue;
        }
        let targets = [
            FaultTarget::CurrentA(motor),
            FaultTarget::CurrentB(motor),
            FaultTarget::Position(motor),
        ];
        let masks = [r13_bit(w), r14_bit(w), r13_bit(w) | r14_bit(w)];
        let mut changes: EventChanges<FaultTarget, SLOTS> = EventChanges::default();
        let event = |k: usize, detected_at: f64, cleared_at: Option<f64>| Event {
            fault: targets
                .get(k)
                .copied()
                .unwrap_or(FaultTarget::CurrentA(motor)),
            tolerable: true,
            detected_at,
            cleared_at,
            residuals: masks.get(k).copied().unwrap_or(0),
            candidates: 0,
            plausibility: 0,
        };
        for k in 0..SLOTS {
            let (p, n) = (prev.get(k).copied(), now.get(k).copied());
            if p == Some(true) && n == Some(false) {
                let b = began.get(k).copied().unwrap_or(t);
                changes.push(EventChange::Ended(event(k, b, Some(t))));
            }
        }
        for k in 0..SLOTS {
            let (p, n) = (prev.get(k).copied(), now.get(k).copied());
            if p == Some(false) && n == Some(true) {
                if let Some(b) = began.get_mut(k) {
                    *b = t;
                }
                changes.push(EventChange::Began(event(k, t, None)));
            }
        }
        *prev = now;
        v.diag.integrate_low_level(motor, t, &changes);
        any = true;
    }
    any
}

fn fault_index(f: DiagnosedFault) -> usize {
    match f {
        DiagnosedFault::Target(t) => FaultTarget::VEHICLE_TARGETS
            .iter()
            .position(|x| *x == t)
            .unwrap_or(26),
        DiagnosedFault::Unknown => 26,
    }
}

/// The status and flag outputs of an integrated step's changes.
fn vehicle_outputs(
    out: &wheeldiag_core::integrated::DiagnoserOutput,
    vals: &mut [f64],
    t: f64,
    log: Option<&mut Vec<String>>,
) {
    let mut log = log;
    for c in out.changes.iter() {
        let (e, began) = match c {
            EventChange::Began(e) => (e, true),
            EventChange::Ended(e) => (e, false),
        };
        let i = fault_index(e.fault);
        let vr = if i < 26 {
            VEHICLE_FAULT + i
        } else {
            VEHICLE_UNKNOWN
        };
        put(vals, vr, if began { status(e.tolerable) } else { 0.0 });
        if let Some(l) = log.as_deref_mut() {
            let what = match e.fault {
                DiagnosedFault::Target(t) => t.to_string(),
                DiagnosedFault::Unknown => "unknown".to_string(),
            };
            l.push(event_message(t, &what, e.tolerable, began));
        }
    }
    for (w, f) in out.high_level_flags.iter().enumerate() {
        put(vals, VEHICLE_FLAG + w, f64::from(u8::from(*f)));
    }
}

fn vehicle_step(v: &mut VehicleRun, vals: &mut [f64], t: f64, log: Option<&mut Vec<String>>) {
    let g = |i: usize| get(vals, VEHICLE_IN + i);
    let s = VehicleSample {
        t,
        ax: g(0),
        ay: g(1),
        yaw_rate: g(2),
        vx: g(3),
        vx_gps: g(4),
        steer: g(5),
        omega: [g(6), g(7), g(8), g(9)],
        torque_cmd: [g(10), g(11), g(12), g(13)],
    };
    let out = *v.diag.step_vehicle(&s);
    vehicle_outputs(&out, vals, t, log);
    if let Some(h) = v.diag.high_level() {
        let o = h.output();
        if let Some(dst) = vals.get_mut(VEHICLE_R..VEHICLE_R + 12) {
            dst.copy_from_slice(&o.values.r);
        }
        if let Some(dst) = vals.get_mut(VEHICLE_TH..VEHICLE_TH + 12) {
            dst.copy_from_slice(&o.thresholds);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::defaults::Defaults;

    fn motor() -> Instance {
        let d = Defaults::from_meta(None).unwrap();
        let l = Layout::motor(&d.motor);
        let vals = Instance::start_values(&l);
        Instance::new(Arc::new(l), "t", vals, Box::new(NoLogger), false)
    }

    fn ready() -> Instance {
        let mut i = motor();
        i.set_start_time(1.0).unwrap();
        i.enter_initialization("e").unwrap();
        i.exit_initialization("x").unwrap();
        i
    }

    #[test]
    fn steps_shorter_than_the_period_sample_on_the_grid_only() {
        let mut i = ready();
        let dt = 5e-5;
        let ins: Vec<u32> = (MOTOR_IN as u32..MOTOR_IN as u32 + 6).collect();
        let mut r = [0.0];
        let mut changes = 0;
        let mut last = f64::NAN;
        // Steps of a quarter period: the diagnosis (and so r13) changes once per period.
        for k in 0..400 {
            let t = 1.0 + k as f64 * dt / 4.0;
            let x = k as f64 * 0.01;
            i.set("s", VarType::Float64, &ins, &[x, -x, 0.1, 10.0, 1.0, 2.0])
                .unwrap();
            i.do_step("d", t, dt / 4.0).unwrap();
            i.get("g", VarType::Float64, &[MOTOR_OUT as u32], &mut r)
                .unwrap();
            if r[0] != last {
                changes += 1;
                last = r[0];
            }
        }
        assert!((99..=101).contains(&changes), "{changes}");
        assert!((i.time() - (1.0 + 100.0 * dt)).abs() < 1e-12);
    }

    #[test]
    fn the_grid_starts_at_the_start_time_and_long_steps_are_refused() {
        let mut i = ready();
        assert!(i.do_step("d", 0.0, 5e-5).is_err());
        assert_eq!(i.state(), State::Error);
        let mut i = ready();
        assert!(i.do_step("d", 1.0, 5e-5).is_ok());
        assert_eq!(i.do_step("d", 1.00005, 2e-4), Err(Failed(Status::Error)));
        // A snapshot of another unit is refused.
        let d = Defaults::from_meta(None).unwrap();
        let l = Layout::vehicle(&d.vehicle);
        let vals = Instance::start_values(&l);
        let v = Instance::new(Arc::new(l), "v", vals, Box::new(NoLogger), false);
        let mut i = ready();
        assert!(i.restore("r", &v.snapshot()).is_err());
    }
}
