//! The exported C functions, called as an importer would (in-process): the state machine,
//! parameter handling, FMU states, instance isolation, null pointers. The fmpy checks
//! (scripts/fmu-check.sh) do the same through a real importer.

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::path::PathBuf;
use std::sync::Mutex;
use wheeldiag_fmu::Defaults;
use wheeldiag_fmu::UnitKind;
use wheeldiag_fmu::ffi::{fmi2, fmi3};
use wheeldiag_fmu::package::{DEFAULTS_FILE, defaults_text, layout};

const OK: c_int = 0;
const ERROR: c_int = 3;

/// A resources folder with the preset defaults of `kind`; returns (folder, GUID, layout).
fn resources(kind: UnitKind, tag: &str) -> (PathBuf, String, wheeldiag_fmu::layout::Layout) {
    let d = Defaults::from_meta(None).unwrap();
    let l = layout(kind, &d);
    let dir = std::env::temp_dir().join(format!(
        "wheeldiag-fmu-capi-{}-{tag}-{}",
        kind.as_str(),
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(DEFAULTS_FILE), defaults_text(&l)).unwrap();
    (dir, l.guid(), l)
}

fn uri(p: &std::path::Path) -> CString {
    CString::new(format!("file://{}", p.display())).unwrap()
}

fn instantiate2(kind: UnitKind, tag: &str) -> (*mut c_void, wheeldiag_fmu::layout::Layout) {
    let (dir, guid, l) = resources(kind, tag);
    let name = CString::new(tag).unwrap();
    let guid = CString::new(guid).unwrap();
    // SAFETY: valid NUL-terminated strings; no callbacks (null), which the FMU tolerates.
    let c = unsafe {
        fmi2::fmi2Instantiate(
            name.as_ptr(),
            1,
            guid.as_ptr(),
            uri(&dir).as_ptr(),
            std::ptr::null(),
            0,
            0,
        )
    };
    assert!(!c.is_null());
    (c, l)
}

fn vr(l: &wheeldiag_fmu::layout::Layout, name: &str) -> u32 {
    l.vr(name).unwrap() as u32
}

fn set_real(c: *mut c_void, vrs: &[u32], v: &[f64]) -> c_int {
    // SAFETY: arrays of the given length.
    unsafe { fmi2::fmi2SetReal(c, vrs.as_ptr(), vrs.len(), v.as_ptr()) }
}

fn get_real(c: *mut c_void, vrs: &[u32]) -> (c_int, Vec<f64>) {
    let mut out = vec![0.0; vrs.len()];
    // SAFETY: arrays of the given length.
    let s = unsafe { fmi2::fmi2GetReal(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
    (s, out)
}

fn init2(c: *mut c_void) {
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(fmi2::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(fmi2::fmi2EnterInitializationMode(c), OK);
        assert_eq!(fmi2::fmi2ExitInitializationMode(c), OK);
    }
}

fn step2(c: *mut c_void, t: f64, h: f64) -> c_int {
    // SAFETY: a live instance.
    unsafe { fmi2::fmi2DoStep(c, t, h, 1) }
}

/// A motor sample with a phase-a offset of `offset` A from t = 0.05 s on.
fn motor_inputs(k: usize, offset: f64) -> [f64; 6] {
    let t = k as f64 * 5e-5;
    let theta = (t * 2.0 * std::f64::consts::PI * 30.0) % (2.0 * std::f64::consts::PI);
    let ia = 50.0 * theta.cos() + if t >= 0.05 { offset } else { 0.0 };
    let ib = 50.0 * (theta - 2.0 * std::f64::consts::PI / 3.0).cos();
    [ia, ib, theta, 47.0, -5.0, 40.0]
}

fn run_motor(c: *mut c_void, l: &wheeldiag_fmu::layout::Layout, n: usize, offset: f64) -> Vec<f64> {
    let ins: Vec<u32> = ["ia", "ib", "theta", "omega_r", "vd", "vq"]
        .iter()
        .map(|n| vr(l, n))
        .collect();
    let outs = [vr(l, "r13"), vr(l, "r14")];
    let mut trace = Vec::new();
    for k in 0..n {
        assert_eq!(set_real(c, &ins, &motor_inputs(k, offset)), OK);
        assert_eq!(step2(c, k as f64 * 5e-5, 5e-5), OK);
        trace.extend(get_real(c, &outs).1);
    }
    trace
}

#[test]
fn fmi2_call_order_is_enforced_and_reset_recovers() {
    let (c, l) = instantiate2(UnitKind::Motor, "order");
    // SAFETY: a live instance throughout; freed at the end.
    unsafe {
        // Steps and getters before initialisation.
        assert_eq!(step2(c, 0.0, 5e-5), ERROR);
        assert_eq!(fmi2::fmi2Reset(c), OK);
        assert_eq!(get_real(c, &[vr(&l, "r13")]).0, ERROR);
        assert_eq!(fmi2::fmi2Reset(c), OK);
        assert_eq!(fmi2::fmi2ExitInitializationMode(c), ERROR);
        // In the error state only getters, reset, SetFMUstate, free.
        assert_eq!(fmi2::fmi2EnterInitializationMode(c), ERROR);
        assert_eq!(get_real(c, &[vr(&l, "motor.r")]).0, OK);
        assert_eq!(fmi2::fmi2Reset(c), OK);
        init2(c);
        assert_eq!(fmi2::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), ERROR);
        assert_eq!(fmi2::fmi2Reset(c), OK);
        init2(c);
        assert_eq!(step2(c, 0.0, 5e-5), OK);
        // The next communication point is 5e-5, not 0.
        assert_eq!(step2(c, 0.0, 5e-5), ERROR);
        assert_eq!(fmi2::fmi2Reset(c), OK);
        init2(c);
        assert_eq!(step2(c, 0.0, -1.0), ERROR);
        assert_eq!(fmi2::fmi2Reset(c), OK);
        init2(c);
        assert_eq!(fmi2::fmi2Terminate(c), OK);
        assert_eq!(step2(c, 0.0, 5e-5), ERROR);
        // Unsupported functions say so.
        let mut size = 0usize;
        assert_eq!(
            fmi2::fmi2SerializedFMUstateSize(c, std::ptr::null_mut(), &mut size),
            ERROR
        );
        assert_eq!(fmi2::fmi2CancelStep(c), ERROR);
        fmi2::fmi2FreeInstance(c);
    }
}

#[test]
fn fmi2_parameters_are_checked_fixed_after_initialisation_and_reset_to_defaults() {
    let (c, l) = instantiate2(UnitKind::Motor, "params");
    let r = vr(&l, "motor.r");
    let default = l.vars[r as usize].start;
    // SAFETY: a live instance throughout; freed at the end.
    unsafe {
        assert_eq!(fmi2::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(fmi2::fmi2EnterInitializationMode(c), OK);
        assert_eq!(get_real(c, &[r]), (OK, vec![default]));
        assert_eq!(set_real(c, &[r], &[2.0 * default]), OK);
        assert_eq!(get_real(c, &[r]), (OK, vec![2.0 * default]));
        // A refused value leaves the error state, and the value as it was.
        assert_eq!(set_real(c, &[r], &[-1.0]), ERROR);
        assert_eq!(get_real(c, &[r]), (OK, vec![2.0 * default]));
        assert_eq!(fmi2::fmi2Reset(c), OK);
        assert_eq!(fmi2::fmi2EnterInitializationMode(c), OK);
        assert_eq!(get_real(c, &[r]), (OK, vec![default]));
        // Switches are Booleans; an Integer setter on them is a type error.
        let sw = vr(&l, "lowlevel.debounce.jump_up");
        let off: c_int = 0;
        assert_eq!(fmi2::fmi2SetBoolean(c, &sw, 1, &off), OK);
        let mut b: c_int = 7;
        assert_eq!(fmi2::fmi2GetBoolean(c, &sw, 1, &mut b), OK);
        assert_eq!(b, 0);
        assert_eq!(fmi2::fmi2SetInteger(c, &sw, 1, &off), ERROR);
        assert_eq!(fmi2::fmi2Reset(c), OK);
        init2(c);
        assert_eq!(set_real(c, &[r], &[1.0]), ERROR);
        // Inputs stay settable; outputs never.
        assert_eq!(fmi2::fmi2Reset(c), OK);
        init2(c);
        assert_eq!(set_real(c, &[vr(&l, "ia")], &[3.0]), OK);
        assert_eq!(set_real(c, &[vr(&l, "r13")], &[3.0]), ERROR);
        fmi2::fmi2FreeInstance(c);
    }
}

#[test]
fn fmi2_null_pointers_and_bad_arguments_are_errors_not_crashes() {
    let (c, l) = instantiate2(UnitKind::Motor, "null");
    // SAFETY: null pointers are what is tested; the instance is live and freed at the end.
    unsafe {
        assert_eq!(fmi2::fmi2DoStep(std::ptr::null_mut(), 0.0, 5e-5, 1), ERROR);
        assert_eq!(
            fmi2::fmi2EnterInitializationMode(std::ptr::null_mut()),
            ERROR
        );
        init2(c);
        assert_eq!(
            fmi2::fmi2GetReal(c, std::ptr::null(), 3, std::ptr::null_mut()),
            ERROR
        );
        assert_eq!(fmi2::fmi2Reset(c), OK);
        init2(c);
        let unknown = 100_000u32;
        let mut x = 0.0;
        assert_eq!(fmi2::fmi2GetReal(c, &unknown, 1, &mut x), ERROR);
        assert_eq!(fmi2::fmi2Reset(c), OK);
        // Zero-length requests are fine even with null arrays.
        assert_eq!(
            fmi2::fmi2SetReal(c, std::ptr::null(), 0, std::ptr::null()),
            OK
        );
        assert_eq!(
            fmi2::fmi2GetString(c, std::ptr::null(), 0, std::ptr::null_mut()),
            OK
        );
        let _ = l;
        fmi2::fmi2FreeInstance(c);
        fmi2::fmi2FreeInstance(std::ptr::null_mut());
        // A wrong GUID or Model Exchange: no instance.
        let (dir, _, _) = resources(UnitKind::Motor, "guid");
        let bad = CString::new("{nope}").unwrap();
        let n = CString::new("x").unwrap();
        let i = fmi2::fmi2Instantiate(
            n.as_ptr(),
            1,
            bad.as_ptr(),
            uri(&dir).as_ptr(),
            std::ptr::null(),
            0,
            0,
        );
        assert!(i.is_null());
        let (_, guid, _) = resources(UnitKind::Motor, "me");
        let g = CString::new(guid).unwrap();
        let i = fmi2::fmi2Instantiate(
            n.as_ptr(),
            0,
            g.as_ptr(),
            uri(&dir).as_ptr(),
            std::ptr::null(),
            0,
            0,
        );
        assert!(i.is_null());
        // No resources: no instance (the defaults are there).
        let nowhere = CString::new("file:///nonexistent/resources").unwrap();
        let i = fmi2::fmi2Instantiate(
            n.as_ptr(),
            1,
            g.as_ptr(),
            nowhere.as_ptr(),
            std::ptr::null(),
            0,
            0,
        );
        assert!(i.is_null());
    }
}

#[test]
fn fmi2_instances_are_isolated_and_states_restore() {
    let (a, l) = instantiate2(UnitKind::Motor, "iso-a");
    let (b, _) = instantiate2(UnitKind::Motor, "iso-b");
    let (solo, _) = instantiate2(UnitKind::Motor, "iso-solo");
    init2(a);
    init2(b);
    init2(solo);
    let ins: Vec<u32> = ["ia", "ib", "theta", "omega_r", "vd", "vq"]
        .iter()
        .map(|n| vr(&l, n))
        .collect();
    let outs = [vr(&l, "r13"), vr(&l, "r14")];
    let (mut ta, mut tb) = (Vec::new(), Vec::new());
    for k in 0..2000 {
        let t = k as f64 * 5e-5;
        set_real(a, &ins, &motor_inputs(k, 40.0));
        set_real(b, &ins, &motor_inputs(k, 0.0));
        assert_eq!(step2(a, t, 5e-5), OK);
        assert_eq!(step2(b, t, 5e-5), OK);
        ta.extend(get_real(a, &outs).1);
        tb.extend(get_real(b, &outs).1);
    }
    let alone = run_motor(solo, &l, 2000, 40.0);
    assert_eq!(ta, alone, "instance a disturbed by b");
    assert_ne!(ta, tb);
    // A saved state, restored, repeats the outputs.
    // SAFETY: live instances; the state is freed by fmi2FreeFMUstate.
    unsafe {
        let mut s: *mut c_void = std::ptr::null_mut();
        assert_eq!(fmi2::fmi2GetFMUstate(a, &mut s), OK);
        assert!(!s.is_null());
        let mut first = Vec::new();
        for k in 2000..2400 {
            set_real(a, &ins, &motor_inputs(k, 40.0));
            assert_eq!(step2(a, k as f64 * 5e-5, 5e-5), OK);
            first.extend(get_real(a, &outs).1);
        }
        assert_eq!(fmi2::fmi2SetFMUstate(a, s), OK);
        let mut again = Vec::new();
        for k in 2000..2400 {
            set_real(a, &ins, &motor_inputs(k, 40.0));
            assert_eq!(step2(a, k as f64 * 5e-5, 5e-5), OK);
            again.extend(get_real(a, &outs).1);
        }
        assert_eq!(first, again);
        // Overwriting an existing state, and restoring it into another instance.
        assert_eq!(fmi2::fmi2GetFMUstate(a, &mut s), OK);
        assert_eq!(fmi2::fmi2SetFMUstate(b, s), OK);
        assert_eq!(get_real(b, &outs), get_real(a, &outs));
        assert_eq!(fmi2::fmi2FreeFMUstate(a, &mut s), OK);
        assert!(s.is_null());
        for c in [a, b, solo] {
            fmi2::fmi2FreeInstance(c);
        }
    }
}

static MESSAGES: Mutex<Vec<(c_int, String)>> = Mutex::new(Vec::new());

extern "C" fn log3(_env: *mut c_void, status: c_int, _cat: *const c_char, msg: *const c_char) {
    // SAFETY: the FMU passes a NUL-terminated message.
    let m = unsafe { CStr::from_ptr(msg) }
        .to_string_lossy()
        .into_owned();
    MESSAGES.lock().unwrap().push((status, m));
}

#[test]
fn fmi3_vehicle_unit_logs_errors_and_steps_with_its_low_level_inputs() {
    let (dir, token, l) = resources(UnitKind::Vehicle, "v3");
    let name = CString::new("veh").unwrap();
    let token = CString::new(token).unwrap();
    let path = CString::new(format!("{}/", dir.display())).unwrap();
    // SAFETY: valid strings and callback; the instance is freed at the end.
    unsafe {
        let c = fmi3::fmi3InstantiateCoSimulation(
            name.as_ptr(),
            token.as_ptr(),
            path.as_ptr(),
            0,
            1,
            0,
            0,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            Some(log3),
            std::ptr::null_mut(),
        );
        assert!(!c.is_null());
        let mass = vr(&l, "model.mass");
        assert_eq!(fmi3::fmi3SetFloat64(c, &mass, 1, &-3.0, 1), ERROR);
        {
            let m = MESSAGES.lock().unwrap();
            assert!(
                m.iter()
                    .any(|(s, t)| *s == ERROR && t.contains("model.mass")),
                "{m:?}"
            );
        }
        assert_eq!(fmi3::fmi3Reset(c), OK);
        assert_eq!(
            fmi3::fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0),
            OK
        );
        assert_eq!(fmi3::fmi3ExitInitializationMode(c), OK);
        let channels: Vec<u32> = (1..15).collect();
        // Cruising at 15 m/s, no GPS fix yet (NaN: a missing channel).
        let mut values = [0.0; 14];
        values[3] = 15.0;
        values[4] = f64::NAN;
        for v in &mut values[6..10] {
            *v = 15.0 / 0.32;
        }
        let fault = vr(&l, "fault.motor.fl.current_a");
        let low = vr(&l, "lowlevel.fl.current_a");
        let mut seen = Vec::new();
        for k in 0..200 {
            let t = k as f64 * 1e-3;
            assert_eq!(
                fmi3::fmi3SetFloat64(c, channels.as_ptr(), 14, values.as_ptr(), 14),
                OK
            );
            let on: i32 = i32::from((50..120).contains(&k));
            assert_eq!(fmi3::fmi3SetInt32(c, &low, 1, &on, 1), OK);
            let (mut e, mut term, mut early, mut last) = (7u8, 7u8, 7u8, 0.0);
            assert_eq!(
                fmi3::fmi3DoStep(c, t, 1e-3, 1, &mut e, &mut term, &mut early, &mut last),
                OK
            );
            assert_eq!((e, term, early), (0, 0, 0));
            assert!((last - (t + 1e-3)).abs() < 1e-12);
            let mut s: i32 = -1;
            assert_eq!(fmi3::fmi3GetInt32(c, &fault, 1, &mut s, 1), OK);
            seen.push(s);
        }
        // The low-level event is reported (tolerable: no torque deviation) from the step that
        // took the input in, and ends when the input does.
        assert_eq!(seen[49], 0);
        assert_eq!(seen[50], 1);
        assert_eq!(seen[119], 1);
        assert_eq!(seen[120], 0);
        // Event mode and Model Exchange are not there.
        assert_eq!(fmi3::fmi3EnterEventMode(c), ERROR);
        fmi3::fmi3FreeInstance(c);
        let me = fmi3::fmi3InstantiateModelExchange(
            name.as_ptr(),
            token.as_ptr(),
            path.as_ptr(),
            0,
            0,
            std::ptr::null_mut(),
            Some(log3),
        );
        assert!(me.is_null());
    }
}
