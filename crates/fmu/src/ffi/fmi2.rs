//! FMI 2.0 Co-Simulation: the 34 functions of the standard's `fmi2Functions.h` that a
//! Co-Simulation FMU exports (common and Co-Simulation parts).
//!
//! Supported: instantiation (the unit from the GUID), debug logging, setup, initialization,
//! steps, terminate, reset, getters and setters of `Real`, `Integer`, `Boolean`, and
//! `fmi2GetFMUstate` / `fmi2SetFMUstate` / `fmi2FreeFMUstate` (a copy of the instance's state:
//! `canGetAndSetFMUstate = true`). Not supported, returning `fmi2Error` with a log message:
//! serialization of states, directional derivatives, input and output derivatives,
//! asynchronous steps (`fmi2CancelStep`), and `String` variables (the units have none).
#![allow(missing_docs)]
#![allow(clippy::missing_safety_doc)]

use super::{
    SAVED_TAG, Saved, call, free_handle, free_state, get_values, guard, instance, into_handle,
    into_state, new_instance, path_of_uri, set_values, slice, slice_mut, state_ref, string,
};
use crate::instance::{Logger, NoLogger, State, Status};
use crate::layout::VarType;
use std::ffi::{CString, c_char, c_double, c_int, c_uint, c_void};

type Fmi2Logger = unsafe extern "C" fn(
    component_environment: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
    ...
);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    logger: Option<Fmi2Logger>,
    allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    component_environment: *mut c_void,
}

/// The importer's logger callback.
struct CallbackLogger {
    f: Fmi2Logger,
    env: *mut c_void,
    name: CString,
}

fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

impl Logger for CallbackLogger {
    fn log(&self, status: Status, category: &str, message: &str) {
        // The message is a printf format for the importer: a literal '%' is written "%%".
        let msg = c_string(&message.replace('%', "%%"));
        let cat = c_string(category);
        // SAFETY: `f` is the importer's logger, given at instantiation for the instance's
        // lifetime with `env`; every string passed is NUL-terminated and outlives the call,
        // and the format has no conversion, so no variadic argument is read.
        unsafe {
            (self.f)(
                self.env,
                self.name.as_ptr(),
                status as c_int,
                cat.as_ptr(),
                msg.as_ptr(),
            );
        }
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    fmu_guid: *const c_char,
    fmu_resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: c_int,
    logging_on: c_int,
) -> *mut c_void {
    let r = std::panic::catch_unwind(|| {
        // SAFETY: strings from the importer are null or NUL-terminated (FMI 2.0, 2.1.2).
        let name = unsafe { string(instance_name) }.unwrap_or_default();
        // SAFETY: as above.
        let guid = unsafe { string(fmu_guid) }.unwrap_or_default();
        // SAFETY: as above.
        let location = unsafe { string(fmu_resource_location) };
        // SAFETY: `functions` is null or points to the importer's callback struct, which
        // FMI 2.0 requires to stay valid until fmi2FreeInstance.
        let cb = unsafe { functions.as_ref() };
        let logger: Box<dyn Logger> =
            match cb.and_then(|c| c.logger.map(|f| (f, c.component_environment))) {
                Some((f, env)) => Box::new(CallbackLogger {
                    f,
                    env,
                    name: c_string(&name),
                }),
                None => Box::new(NoLogger),
            };
        if fmu_type != 1 {
            logger.log(
                Status::Error,
                crate::instance::LOG_ERROR,
                &format!("{name}: fmi2Instantiate: fmuType {fmu_type}: only Co-Simulation (1) is provided"),
            );
            return std::ptr::null_mut();
        }
        let resources = location.as_deref().and_then(path_of_uri);
        match new_instance(&name, &guid, resources, logger, logging_on != 0) {
            Ok(i) => into_handle(i),
            Err((logger, msg)) => {
                logger.log(
                    Status::Error,
                    crate::instance::LOG_ERROR,
                    &format!("fmi2Instantiate: {msg}"),
                );
                std::ptr::null_mut()
            }
        }
    });
    r.unwrap_or(std::ptr::null_mut())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: `c` is null or an instance of this library, freed once (FMI 2.0 rules).
        unsafe { free_handle(c) }
    });
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    logging_on: c_int,
    _n_categories: usize,
    _categories: *const *const c_char,
) -> c_int {
    // SAFETY: `c` is an instance pointer of this library (module contract).
    unsafe {
        call(c, |i| {
            i.set_debug_logging(logging_on != 0);
            Ok(())
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tolerance_defined: c_int,
    _tolerance: c_double,
    start_time: c_double,
    _stop_time_defined: c_int,
    _stop_time: c_double,
) -> c_int {
    // SAFETY: module contract.
    unsafe {
        call(c, |i| {
            i.require("fmi2SetupExperiment", &[State::Instantiated])?;
            i.set_start_time(start_time)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> c_int {
    // SAFETY: module contract.
    unsafe { call(c, |i| i.enter_initialization("fmi2EnterInitializationMode")) }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> c_int {
    // SAFETY: module contract.
    unsafe { call(c, |i| i.exit_initialization("fmi2ExitInitializationMode")) }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> c_int {
    // SAFETY: module contract.
    unsafe { call(c, |i| i.terminate("fmi2Terminate")) }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> c_int {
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
            vr: *const c_uint,
            nvr: usize,
            value: *mut $t,
        ) -> c_int {
            // SAFETY: module contract: `vr` and `value` hold `nvr` elements.
            unsafe {
                call(c, |i| {
                    let vrs = slice(vr, nvr);
                    let out = slice_mut(value, nvr);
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
            vr: *const c_uint,
            nvr: usize,
            value: *const $t,
        ) -> c_int {
            // SAFETY: module contract: `vr` and `value` hold `nvr` elements.
            unsafe {
                call(c, |i| {
                    let vrs = slice(vr, nvr);
                    let vals = slice(value, nvr);
                    set_values(i, stringify!($name), $ty, vrs, vals)
                })
            }
        }
    };
}

getter!(fmi2GetReal, c_double, VarType::Float64);
getter!(fmi2GetInteger, c_int, VarType::Int32);
getter!(fmi2GetBoolean, c_int, VarType::Bool);
setter!(fmi2SetReal, c_double, VarType::Float64);
setter!(fmi2SetInteger, c_int, VarType::Int32);
setter!(fmi2SetBoolean, c_int, VarType::Bool);

/// No `String` variables: only an empty request succeeds.
fn no_strings(
    i: &mut crate::instance::Instance,
    f: &str,
    nvr: usize,
) -> crate::instance::CallResult {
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
            &format!("{f}: the unit has no String variables"),
        ))
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: *mut c_void,
    _vr: *const c_uint,
    nvr: usize,
    _value: *mut *const c_char,
) -> c_int {
    // SAFETY: module contract.
    unsafe { call(c, |i| no_strings(i, "fmi2GetString", nvr)) }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: *mut c_void,
    _vr: *const c_uint,
    nvr: usize,
    _value: *const *const c_char,
) -> c_int {
    // SAFETY: module contract.
    unsafe { call(c, |i| no_strings(i, "fmi2SetString", nvr)) }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, state: *mut *mut c_void) -> c_int {
    // SAFETY: module contract; `state` is null or points to the importer's state pointer,
    // which is null or a state of this library (FMI 2.0, 2.1.8).
    unsafe {
        call(c, |i| {
            let f = "fmi2GetFMUstate";
            let Some(slot) = state.as_mut() else {
                return Err(i.fail(Status::Error, &format!("{f}: FMUstate is null")));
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
pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, state: *mut c_void) -> c_int {
    // SAFETY: module contract; `state` is null or a state of this library.
    unsafe {
        call(c, |i| {
            let f = "fmi2SetFMUstate";
            match state_ref::<Saved>(state) {
                Some(s) if s.tag == SAVED_TAG => i.restore(f, &s.snapshot),
                _ => Err(i.fail(Status::Error, &format!("{f}: not a state of this FMU"))),
            }
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, state: *mut *mut c_void) -> c_int {
    // SAFETY: module contract; `state` is null or points to null or a state of this library,
    // freed once.
    unsafe {
        call(c, |i| {
            let Some(slot) = state.as_mut() else {
                return Ok(());
            };
            match state_ref::<Saved>(*slot) {
                Some(s) if s.tag != SAVED_TAG => {
                    Err(i.fail(Status::Error, "fmi2FreeFMUstate: not a state of this FMU"))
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

/// A function the units do not provide (capability flag false in modelDescription.xml).
unsafe fn unsupported(c: *mut c_void, f: &str) -> c_int {
    // SAFETY: module contract.
    unsafe {
        call(c, |i| {
            Err(i.fail(Status::Error, &format!("{f}: not supported by this FMU")))
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: *mut c_void,
    _state: *mut c_void,
    _size: *mut usize,
) -> c_int {
    // SAFETY: module contract.
    unsafe {
        unsupported(
            c,
            "fmi2SerializedFMUstateSize (canSerializeFMUstate = false)",
        )
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: *mut c_void,
    _state: *mut c_void,
    _serialized: *mut u8,
    _size: usize,
) -> c_int {
    // SAFETY: module contract.
    unsafe { unsupported(c, "fmi2SerializeFMUstate (canSerializeFMUstate = false)") }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: *mut c_void,
    _serialized: *const u8,
    _size: usize,
    _state: *mut *mut c_void,
) -> c_int {
    // SAFETY: module contract.
    unsafe { unsupported(c, "fmi2DeSerializeFMUstate (canSerializeFMUstate = false)") }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: *mut c_void,
    _unknowns: *const c_uint,
    _n_unknown: usize,
    _knowns: *const c_uint,
    _n_known: usize,
    _dv_known: *const c_double,
    _dv_unknown: *mut c_double,
) -> c_int {
    // SAFETY: module contract.
    unsafe {
        unsupported(
            c,
            "fmi2GetDirectionalDerivative (providesDirectionalDerivative = false)",
        )
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: *mut c_void,
    _vr: *const c_uint,
    _nvr: usize,
    _order: *const c_int,
    _value: *const c_double,
) -> c_int {
    // SAFETY: module contract.
    unsafe {
        unsupported(
            c,
            "fmi2SetRealInputDerivatives (canInterpolateInputs = false)",
        )
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: *mut c_void,
    _vr: *const c_uint,
    _nvr: usize,
    _order: *const c_int,
    _value: *mut c_double,
) -> c_int {
    // SAFETY: module contract.
    unsafe {
        unsupported(
            c,
            "fmi2GetRealOutputDerivatives (maxOutputDerivativeOrder = 0)",
        )
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(
    c: *mut c_void,
    current_communication_point: c_double,
    communication_step_size: c_double,
    _no_set_fmu_state_prior_to_current_point: c_int,
) -> c_int {
    // SAFETY: module contract.
    unsafe {
        call(c, |i| {
            i.do_step(
                "fmi2DoStep",
                current_communication_point,
                communication_step_size,
            )
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: *mut c_void) -> c_int {
    // SAFETY: module contract.
    unsafe { unsupported(c, "fmi2CancelStep (steps are never asynchronous)") }
}

/// `fmi2StatusKind` values.
const LAST_SUCCESSFUL_TIME: c_int = 2;
const TERMINATED: c_int = 3;

/// `fmi2DoStepStatus` and `fmi2PendingStatus` concern asynchronous steps, which never happen.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(c: *mut c_void, _kind: c_int, _value: *mut c_int) -> c_int {
    // SAFETY: module contract.
    unsafe {
        guard(|| {
            if instance(c).is_some() {
                Status::Discard
            } else {
                Status::Error
            }
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: *mut c_void,
    kind: c_int,
    value: *mut c_double,
) -> c_int {
    // SAFETY: module contract; `value` is null or writable.
    unsafe {
        guard(|| {
            let Some(i) = instance(c) else {
                return Status::Error;
            };
            match (kind, value.as_mut()) {
                (LAST_SUCCESSFUL_TIME, Some(v)) => {
                    *v = i.time();
                    Status::Ok
                }
                _ => Status::Discard,
            }
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: *mut c_void,
    _kind: c_int,
    _value: *mut c_int,
) -> c_int {
    // SAFETY: module contract.
    unsafe {
        guard(|| {
            if instance(c).is_some() {
                Status::Discard
            } else {
                Status::Error
            }
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: *mut c_void,
    kind: c_int,
    value: *mut c_int,
) -> c_int {
    // SAFETY: module contract; `value` is null or writable.
    unsafe {
        guard(|| {
            if instance(c).is_none() {
                return Status::Error;
            }
            match (kind, value.as_mut()) {
                (TERMINATED, Some(v)) => {
                    // The units never ask to end the simulation.
                    *v = 0;
                    Status::Ok
                }
                _ => Status::Discard,
            }
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: *mut c_void,
    _kind: c_int,
    _value: *mut *const c_char,
) -> c_int {
    // SAFETY: module contract.
    unsafe {
        guard(|| {
            if instance(c).is_some() {
                Status::Discard
            } else {
                Status::Error
            }
        })
    }
}
