//! FMI 3.0 Co-Simulation: all 75 functions of `fmi3Functions.h` (a binary must export every
//! one). Supported: `fmi3InstantiateCoSimulation` (the unit from the instantiation token,
//! without event mode), debug logging, initialization, steps, terminate, reset, getters and
//! setters of `Float64`, `Int32`, `Boolean`, and `fmi3GetFMUState` / `fmi3SetFMUState` /
//! `fmi3FreeFMUState`. The other types (the units have no variables of them) accept only empty
//! requests; Model Exchange and Scheduled Execution instantiation return null; event mode,
//! clocks, configuration mode, serialization, derivatives and dependencies return `fmi3Error`
//! with a log message.
#![allow(missing_docs)]
#![allow(clippy::missing_safety_doc)]
#![allow(clippy::too_many_arguments)]

use super::{
    SAVED_TAG, Saved, call, free_handle, free_state, get_values, into_handle, into_state,
    new_instance, set_values, slice, slice_mut, state_ref, string,
};
use crate::instance::{CallResult, Instance, Logger, NoLogger, State, Status};
use crate::layout::VarType;
use std::ffi::{CString, c_char, c_double, c_int, c_void};
use std::path::PathBuf;

/// `fmi3Boolean`, C's `bool`: one byte, read as a byte (a Rust `bool` must be 0 or 1, which
/// the caller's memory need not be), nonzero true.
type Fmi3Boolean = u8;

type LogMessage = unsafe extern "C" fn(
    instance_environment: *mut c_void,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
);

/// The importer's `logMessage` callback.
struct CallbackLogger {
    f: LogMessage,
    env: *mut c_void,
}

fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

impl Logger for CallbackLogger {
    fn log(&self, status: Status, category: &str, message: &str) {
        let msg = c_string(message);
        let cat = c_string(category);
        // SAFETY: `f` and `env` were given at instantiation for the instance's lifetime;
        // both strings are NUL-terminated and outlive the call.
        unsafe { (self.f)(self.env, status as c_int, cat.as_ptr(), msg.as_ptr()) }
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    c: *mut c_void,
    logging_on: Fmi3Boolean,
    _n_categories: usize,
    _categories: *const *const c_char,
) -> c_int {
    // SAFETY: module contract (an instance pointer of this library).
    unsafe {
        call(c, |i| {
            i.set_debug_logging(logging_on != 0);
            Ok(())
        })
    }
}

fn log_refusal(logger: Option<LogMessage>, env: *mut c_void, msg: &str) {
    if let Some(f) = logger {
        CallbackLogger { f, env }.log(Status::Error, crate::instance::LOG_ERROR, msg);
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    _instance_name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: Fmi3Boolean,
    _logging_on: Fmi3Boolean,
    env: *mut c_void,
    log_message: Option<LogMessage>,
) -> *mut c_void {
    let _ = std::panic::catch_unwind(|| {
        log_refusal(
            log_message,
            env,
            "fmi3InstantiateModelExchange: only Co-Simulation is provided",
        );
    });
    std::ptr::null_mut()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: *const c_char,
    token: *const c_char,
    resource_path: *const c_char,
    _visible: Fmi3Boolean,
    logging_on: Fmi3Boolean,
    event_mode_used: Fmi3Boolean,
    _early_return_allowed: Fmi3Boolean,
    _required_intermediate_variables: *const u32,
    _n_required_intermediate_variables: usize,
    env: *mut c_void,
    log_message: Option<LogMessage>,
    _intermediate_update: *mut c_void,
) -> *mut c_void {
    let r = std::panic::catch_unwind(|| {
        // SAFETY: strings from the importer are null or NUL-terminated (FMI 3.0, 2.2.3).
        let name = unsafe { string(instance_name) }.unwrap_or_default();
        // SAFETY: as above.
        let token = unsafe { string(token) }.unwrap_or_default();
        // SAFETY: as above.
        let resources = unsafe { string(resource_path) }.map(PathBuf::from);
        if event_mode_used != 0 {
            log_refusal(
                log_message,
                env,
                &format!(
                    "{name}: fmi3InstantiateCoSimulation: eventModeUsed: the units have no event mode (hasEventMode = false)"
                ),
            );
            return std::ptr::null_mut();
        }
        let logger: Box<dyn Logger> = match log_message {
            Some(f) => Box::new(CallbackLogger { f, env }),
            None => Box::new(NoLogger),
        };
        match new_instance(&name, &token, resources, logger, logging_on != 0) {
            Ok(i) => into_handle(i),
            Err((logger, msg)) => {
                logger.log(
                    Status::Error,
                    crate::instance::LOG_ERROR,
                    &format!("fmi3InstantiateCoSimulation: {msg}"),
                );
                std::ptr::null_mut()
            }
        }
    });
    r.unwrap_or(std::ptr::null_mut())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _instance_name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: Fmi3Boolean,
    _logging_on: Fmi3Boolean,
    env: *mut c_void,
    log_message: Option<LogMessage>,
    _clock_update: *mut c_void,
    _lock_preemption: *mut c_void,
    _unlock_preemption: *mut c_void,
) -> *mut c_void {
    let _ = std::panic::catch_unwind(|| {
        log_refusal(
            log_message,
            env,
            "fmi3InstantiateScheduledExecution: only Co-Simulation is provided",
        );
    });
    std::ptr::null_mut()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeInstance(c: *mut c_void) {
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: `c` is null or an instance of this library, freed once (FMI 3.0 rules).
        unsafe { free_handle(c) }
    });
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    c: *mut c_void,
    _tolerance_defined: Fmi3Boolean,
    _tolerance: c_double,
    start_time: c_double,
    _stop_time_defined: Fmi3Boolean,
    _stop_time: c_double,
) -> c_int {
    // SAFETY: module contract.
    unsafe {
        call(c, |i| {
            i.require("fmi3EnterInitializationMode", &[State::Instantiated])?;
            i.set_start_time(start_time)?;
            i.enter_initialization("fmi3EnterInitializationMode")
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3ExitInitializationMode(c: *mut c_void) -> c_int {
    // SAFETY: module contract.
    unsafe { call(c, |i| i.exit_initialization("fmi3ExitInitializationMode")) }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Terminate(c: *mut c_void) -> c_int {
    // SAFETY: module contract.
    unsafe { call(c, |i| i.terminate("fmi3Terminate")) }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Reset(c: *mut c_void) -> c_int {
    // SAFETY: module contract.
    unsafe {
        call(c, |i| {
            i.reset();
            Ok(())
        })
    }
}

macro_rules! getter {
    ($name:ident, $t:ty, $ty:expr) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: *mut c_void,
            vr: *const u32,
            nvr: usize,
            values: *mut $t,
            n_values: usize,
        ) -> c_int {
            // SAFETY: module contract: `vr` holds `nvr` elements, `values` `n_values`.
            unsafe {
                call(c, |i| {
                    let vrs = slice(vr, nvr);
                    let out = slice_mut(values, n_values);
                    get_values(i, stringify!($name), $ty, vrs, out)
                })
            }
        }
    };
}

macro_rules! setter {
    ($name:ident, $t:ty, $ty:expr) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: *mut c_void,
            vr: *const u32,
            nvr: usize,
            values: *const $t,
            n_values: usize,
        ) -> c_int {
            // SAFETY: module contract: `vr` holds `nvr` elements, `values` `n_values`.
            unsafe {
                call(c, |i| {
                    let vrs = slice(vr, nvr);
                    let vals = slice(values, n_values);
                    set_values(i, stringify!($name), $ty, vrs, vals)
                })
            }
        }
    };
}

getter!(fmi3GetFloat64, c_double, VarType::Float64);
getter!(fmi3GetInt32, i32, VarType::Int32);
getter!(fmi3GetBoolean, Fmi3Boolean, VarType::Bool);
setter!(fmi3SetFloat64, c_double, VarType::Float64);
setter!(fmi3SetInt32, i32, VarType::Int32);
setter!(fmi3SetBoolean, Fmi3Boolean, VarType::Bool);

/// A type the units have no variables of: only an empty request succeeds.
fn none_of_type(i: &mut Instance, f: &str, nvr: usize) -> CallResult {
    i.require(
        f,
        &[
            State::Instantiated,
            State::Initialization,
            State::Step,
            State::Terminated,
            State::Error,
        ],
    )?;
    if nvr == 0 {
        Ok(())
    } else {
        Err(i.fail(
            Status::Error,
            &format!("{f}: the unit has no variables of this type"),
        ))
    }
}

macro_rules! no_type {
    ($($name:ident($($a:ident: $t:ty),*);)*) => {$(
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: *mut c_void, _vr: *const u32, nvr: usize, $($a: $t),*) -> c_int {
            $(let _ = $a;)*
            // SAFETY: module contract.
            unsafe { call(c, |i| none_of_type(i, stringify!($name), nvr)) }
        }
    )*};
}

no_type! {
    fmi3GetFloat32(_v: *mut f32, _n: usize);
    fmi3GetInt8(_v: *mut i8, _n: usize);
    fmi3GetUInt8(_v: *mut u8, _n: usize);
    fmi3GetInt16(_v: *mut i16, _n: usize);
    fmi3GetUInt16(_v: *mut u16, _n: usize);
    fmi3GetUInt32(_v: *mut u32, _n: usize);
    fmi3GetInt64(_v: *mut i64, _n: usize);
    fmi3GetUInt64(_v: *mut u64, _n: usize);
    fmi3GetString(_v: *mut *const c_char, _n: usize);
    fmi3GetBinary(_sizes: *mut usize, _v: *mut *const u8, _n: usize);
    fmi3GetClock(_v: *mut Fmi3Boolean);
    fmi3SetFloat32(_v: *const f32, _n: usize);
    fmi3SetInt8(_v: *const i8, _n: usize);
    fmi3SetUInt8(_v: *const u8, _n: usize);
    fmi3SetInt16(_v: *const i16, _n: usize);
    fmi3SetUInt16(_v: *const u16, _n: usize);
    fmi3SetUInt32(_v: *const u32, _n: usize);
    fmi3SetInt64(_v: *const i64, _n: usize);
    fmi3SetUInt64(_v: *const u64, _n: usize);
    fmi3SetString(_v: *const *const c_char, _n: usize);
    fmi3SetBinary(_sizes: *const usize, _v: *const *const u8, _n: usize);
    fmi3SetClock(_v: *const Fmi3Boolean);
    fmi3GetIntervalDecimal(_intervals: *mut c_double, _qualifiers: *mut c_int);
    fmi3GetIntervalFraction(_counters: *mut u64, _resolutions: *mut u64, _qualifiers: *mut c_int);
    fmi3GetShiftDecimal(_shifts: *mut c_double);
    fmi3GetShiftFraction(_counters: *mut u64, _resolutions: *mut u64);
    fmi3SetIntervalDecimal(_intervals: *const c_double);
    fmi3SetIntervalFraction(_counters: *const u64, _resolutions: *const u64);
    fmi3SetShiftDecimal(_shifts: *const c_double);
    fmi3SetShiftFraction(_counters: *const u64, _resolutions: *const u64);
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetFMUState(c: *mut c_void, state: *mut *mut c_void) -> c_int {
    // SAFETY: module contract; `state` is null or points to the importer's state pointer,
    // which is null or a state of this library.
    unsafe {
        call(c, |i| {
            let f = "fmi3GetFMUState";
            let Some(slot) = state.as_mut() else {
                return Err(i.fail(Status::Error, &format!("{f}: FMUState is null")));
            };
            match state_ref::<Saved>(*slot) {
                Some(s) if s.tag == SAVED_TAG => i.snapshot_into(&mut s.snapshot),
                Some(_) => {
                    return Err(i.fail(Status::Error, &format!("{f}: not a state of this FMU")));
                }
                None => {
                    *slot = into_state(Saved {
                        tag: SAVED_TAG,
                        snapshot: i.snapshot(),
                    });
                }
            }
            Ok(())
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetFMUState(c: *mut c_void, state: *mut c_void) -> c_int {
    // SAFETY: module contract; `state` is null or a state of this library.
    unsafe {
        call(c, |i| {
            let f = "fmi3SetFMUState";
            match state_ref::<Saved>(state) {
                Some(s) if s.tag == SAVED_TAG => i.restore(f, &s.snapshot),
                _ => Err(i.fail(Status::Error, &format!("{f}: not a state of this FMU"))),
            }
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeFMUState(c: *mut c_void, state: *mut *mut c_void) -> c_int {
    // SAFETY: module contract; `state` is null or points to null or a state of this
    // library, freed once.
    unsafe {
        call(c, |i| {
            let Some(slot) = state.as_mut() else {
                return Ok(());
            };
            match state_ref::<Saved>(*slot) {
                Some(s) if s.tag != SAVED_TAG => {
                    Err(i.fail(Status::Error, "fmi3FreeFMUState: not a state of this FMU"))
                }
                _ => {
                    free_state::<Saved>(*slot);
                    *slot = std::ptr::null_mut();
                    Ok(())
                }
            }
        })
    }
}

/// A function the units do not provide.
unsafe fn unsupported(c: *mut c_void, f: &str) -> c_int {
    // SAFETY: module contract.
    unsafe {
        call(c, |i| {
            Err(i.fail(Status::Error, &format!("{f}: not supported by this FMU")))
        })
    }
}

macro_rules! unsupported {
    ($($name:ident($($a:ident: $t:ty),*) $why:literal;)*) => {$(
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: *mut c_void, $($a: $t),*) -> c_int {
            $(let _ = $a;)*
            // SAFETY: module contract.
            unsafe { unsupported(c, concat!(stringify!($name), " (", $why, ")")) }
        }
    )*};
}

unsupported! {
    fmi3EnterEventMode() "hasEventMode = false";
    fmi3EnterStepMode() "no event mode: initialization ends in step mode";
    fmi3EnterConfigurationMode() "no structural parameters";
    fmi3ExitConfigurationMode() "no structural parameters";
    fmi3EvaluateDiscreteStates() "providesEvaluateDiscreteStates = false";
    fmi3UpdateDiscreteStates(_a: *mut Fmi3Boolean, _b: *mut Fmi3Boolean, _x: *mut Fmi3Boolean, _d: *mut Fmi3Boolean, _e: *mut Fmi3Boolean, _f: *mut c_double) "hasEventMode = false";
    fmi3EnterContinuousTimeMode() "Co-Simulation only";
    fmi3CompletedIntegratorStep(_a: Fmi3Boolean, _b: *mut Fmi3Boolean, _x: *mut Fmi3Boolean) "Co-Simulation only";
    fmi3SetTime(_t: c_double) "Co-Simulation only";
    fmi3SetContinuousStates(_x: *const c_double, _n: usize) "Co-Simulation only";
    fmi3GetContinuousStateDerivatives(_x: *mut c_double, _n: usize) "Co-Simulation only";
    fmi3GetEventIndicators(_x: *mut c_double, _n: usize) "Co-Simulation only";
    fmi3GetContinuousStates(_x: *mut c_double, _n: usize) "Co-Simulation only";
    fmi3GetNominalsOfContinuousStates(_x: *mut c_double, _n: usize) "Co-Simulation only";
    fmi3GetNumberOfEventIndicators(_n: *mut usize) "Co-Simulation only";
    fmi3GetNumberOfContinuousStates(_n: *mut usize) "Co-Simulation only";
    fmi3GetNumberOfVariableDependencies(_vr: u32, _n: *mut usize) "providesPerElementDependencies = false";
    fmi3GetVariableDependencies(_vr: u32, _a: *mut usize, _b: *mut u32, _x: *mut usize, _d: *mut c_int, _n: usize) "providesPerElementDependencies = false";
    fmi3GetDirectionalDerivative(_a: *const u32, _b: usize, _x: *const u32, _d: usize, _e: *const c_double, _f: usize, _g: *mut c_double, _h: usize) "providesDirectionalDerivatives = false";
    fmi3GetAdjointDerivative(_a: *const u32, _b: usize, _x: *const u32, _d: usize, _e: *const c_double, _f: usize, _g: *mut c_double, _h: usize) "providesAdjointDerivatives = false";
    fmi3GetOutputDerivatives(_a: *const u32, _b: usize, _x: *const c_int, _d: *mut c_double, _e: usize) "maxOutputDerivativeOrder = 0";
    fmi3SerializedFMUStateSize(_s: *mut c_void, _n: *mut usize) "canSerializeFMUState = false";
    fmi3SerializeFMUState(_s: *mut c_void, _b: *mut u8, _n: usize) "canSerializeFMUState = false";
    fmi3DeserializeFMUState(_b: *const u8, _n: usize, _s: *mut *mut c_void) "canSerializeFMUState = false";
    fmi3ActivateModelPartition(_clock: u32, _t: c_double) "Co-Simulation only";
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3DoStep(
    c: *mut c_void,
    current_communication_point: c_double,
    communication_step_size: c_double,
    _no_set_fmu_state_prior_to_current_point: Fmi3Boolean,
    event_handling_needed: *mut Fmi3Boolean,
    terminate_simulation: *mut Fmi3Boolean,
    early_return: *mut Fmi3Boolean,
    last_successful_time: *mut c_double,
) -> c_int {
    // SAFETY: module contract; the out pointers are null or writable.
    unsafe {
        call(c, |i| {
            let r = i.do_step(
                "fmi3DoStep",
                current_communication_point,
                communication_step_size,
            );
            for p in [event_handling_needed, terminate_simulation, early_return] {
                if let Some(x) = p.as_mut() {
                    *x = 0;
                }
            }
            if let Some(x) = last_successful_time.as_mut() {
                *x = i.time();
            }
            r
        })
    }
}
