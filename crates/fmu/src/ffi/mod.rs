//! The C boundary: every `unsafe` of the crate is in this module (the crate denies it
//! elsewhere). [`fmi2`] exports the 34 functions of FMI 2.0 Co-Simulation, [`fmi3`] the 75 of
//! FMI 3.0 (those of Model Exchange, Scheduled Execution, event mode, clocks and derivatives
//! report "not supported" as fmi3Error with a log message). Each exported function:
//!
//! - runs its body inside [`std::panic::catch_unwind`]: a panic never crosses the boundary; it
//!   returns `Fatal` (and the instance is put into its error state);
//! - checks every pointer it reads for null before use; arrays are read as slices of the
//!   length the caller gave;
//! - hands the work to the safe [`Instance`], which checks the call order.
//!
//! What the caller must uphold (the FMI standard's rules, which no function can check): an
//! instance pointer is one returned by this library's instantiate function and not yet freed;
//! array pointers point to at least the given number of elements; strings are NUL-terminated;
//! one instance is not called from two threads at once.

pub mod fmi2;
pub mod fmi3;

use crate::defaults::UnitKind;
use crate::instance::{CallResult, Failed, Instance, Logger, Status};
use crate::package::{DEFAULTS_FILE, read_defaults, runtime_layout};
use std::ffi::{CStr, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::sync::Arc;

/// Runs `f`, turning a panic into `Fatal`.
fn guard(f: impl FnOnce() -> Status) -> c_int {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(s) => s as c_int,
        Err(_) => Status::Fatal as c_int,
    }
}

/// The instance behind `p`, if not null.
///
/// # Safety
/// `p` is null or a pointer from [`into_handle`] not yet passed to [`free_handle`], used by one
/// thread at a time.
unsafe fn instance<'a>(p: *mut c_void) -> Option<&'a mut Instance> {
    // SAFETY: by the function's contract `p` is null or points to a live, unaliased Instance.
    unsafe { p.cast::<Instance>().as_mut() }
}

/// Runs `f` on the instance `p` inside [`guard`]; a null instance is `Error`, a panic `Fatal`
/// and the instance's error state.
///
/// # Safety
/// As [`instance`].
unsafe fn call(p: *mut c_void, f: impl FnOnce(&mut Instance) -> CallResult) -> c_int {
    let r = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller's contract (a live instance pointer or null).
        let Some(i) = (unsafe { instance(p) }) else {
            return Status::Error;
        };
        match f(i) {
            Ok(()) => Status::Ok,
            Err(Failed(s)) => s,
        }
    }));
    match r {
        Ok(s) => s as c_int,
        Err(_) => {
            // SAFETY: as above; the borrow of the closure ended with its unwinding.
            if let Some(i) = unsafe { instance(p) } {
                i.poison();
            }
            Status::Fatal as c_int
        }
    }
}

/// The slice of `n` elements at `p` (empty for `n = 0`, `None` for a null `p` with `n > 0`).
///
/// # Safety
/// A non-null `p` points to `n` initialised elements that stay valid and unmodified for `'a`.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    if p.is_null() {
        return None;
    }
    // SAFETY: non-null, and by the contract valid for `n` elements.
    Some(unsafe { std::slice::from_raw_parts(p, n) })
}

/// The mutable slice of `n` elements at `p`.
///
/// # Safety
/// A non-null `p` points to `n` elements writable and not otherwise accessed for `'a`.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        return Some(&mut []);
    }
    if p.is_null() {
        return None;
    }
    // SAFETY: non-null, and by the contract valid and exclusive for `n` elements.
    Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// The string at `p` (lossy UTF-8), `None` for null.
///
/// # Safety
/// A non-null `p` points to a NUL-terminated string valid for the call.
unsafe fn string(p: *const c_char) -> Option<String> {
    if p.is_null() {
        return None;
    }
    // SAFETY: non-null and NUL-terminated by the contract.
    Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
}

/// Boxes an instance for the C side.
fn into_handle(i: Instance) -> *mut c_void {
    Box::into_raw(Box::new(i)).cast()
}

/// Frees an instance made by [`into_handle`] (null: nothing).
///
/// # Safety
/// `p` is null or from [`into_handle`], not freed before and not used after.
unsafe fn free_handle(p: *mut c_void) {
    if !p.is_null() {
        // SAFETY: by the contract `p` came from `Box::into_raw` in `into_handle`.
        drop(unsafe { Box::from_raw(p.cast::<Instance>()) });
    }
}

/// Boxes a saved state for the C side.
fn into_state<T>(s: T) -> *mut c_void {
    Box::into_raw(Box::new(s)).cast()
}

/// The saved state behind `p`.
///
/// # Safety
/// `p` is null or from [`into_state::<T>`] and not yet freed.
unsafe fn state_ref<'a, T>(p: *mut c_void) -> Option<&'a mut T> {
    // SAFETY: by the contract.
    unsafe { p.cast::<T>().as_mut() }
}

/// Frees a saved state.
///
/// # Safety
/// As [`state_ref`], and not used after.
unsafe fn free_state<T>(p: *mut c_void) {
    if !p.is_null() {
        // SAFETY: by the contract `p` came from `Box::into_raw` in `into_state::<T>`.
        drop(unsafe { Box::from_raw(p.cast::<T>()) });
    }
}

/// A saved state with a tag, so that a pointer of the other FMI version or a freed-and-reused
/// one is likely refused rather than misread.
struct Saved {
    tag: u64,
    snapshot: crate::instance::Snapshot,
}

const SAVED_TAG: u64 = 0x7768_6565_6c64_6961; // "wheeldia"

/// Which unit a GUID / instantiation token names.
fn unit_of_token(token: &str) -> Option<UnitKind> {
    [UnitKind::Motor, UnitKind::Vehicle]
        .into_iter()
        .find(|k| runtime_layout(*k).guid() == token)
}

/// A new instance: the unit of `token`, its defaults read from `resources` (the folder).
fn new_instance(
    name: &str,
    token: &str,
    resources: Option<PathBuf>,
    logger: Box<dyn Logger>,
    debug: bool,
) -> Result<Instance, (Box<dyn Logger>, String)> {
    let Some(kind) = unit_of_token(token) else {
        return Err((
            logger,
            format!(
                "{name}: GUID / instantiation token {token} is not one of this library's units (an FMU of another wheeldiag version?)"
            ),
        ));
    };
    let layout = runtime_layout(kind);
    let Some(dir) = resources else {
        return Err((
            logger,
            format!(
                "{name}: no resource location: the parameter defaults are in resources/{DEFAULTS_FILE}"
            ),
        ));
    };
    let path = dir.join(DEFAULTS_FILE);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) => {
            return Err((
                logger,
                format!("{name}: cannot read {}: {e}", path.display()),
            ));
        }
    };
    let vals = match read_defaults(&layout, &text) {
        Ok(v) => v,
        Err(e) => return Err((logger, format!("{name}: {e}"))),
    };
    Ok(Instance::new(Arc::new(layout), name, vals, logger, debug))
}

/// The local path of a `file:` URI (FMI 2.0's resource location), percent-decoded.
fn path_of_uri(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file:")?;
    let rest = match rest.strip_prefix("//") {
        // file://host/path: only an empty host or localhost is local.
        Some(r) => {
            let slash = r.find('/')?;
            let host = r.get(..slash)?;
            if !(host.is_empty() || host == "localhost") {
                return None;
            }
            r.get(slash..)?
        }
        None => rest,
    };
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while let Some(&b) = bytes.get(i) {
        if b == b'%' {
            let hex = rest.get(i + 1..i + 3)?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b);
            i += 1;
        }
    }
    let s = String::from_utf8(out).ok()?;
    Some(PathBuf::from(s))
}

/// Values crossing the boundary as `f64` inside the instance.
trait Value: Copy {
    fn to_f64(self) -> f64;
    fn from_f64(x: f64) -> Self;
}

impl Value for f64 {
    fn to_f64(self) -> f64 {
        self
    }
    fn from_f64(x: f64) -> Self {
        x
    }
}

impl Value for c_int {
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    fn from_f64(x: f64) -> Self {
        x as c_int
    }
}

/// FMI 3.0 `Boolean` (a byte: nonzero true).
impl Value for u8 {
    fn to_f64(self) -> f64 {
        f64::from(u8::from(self != 0))
    }
    fn from_f64(x: f64) -> Self {
        u8::from(x != 0.0)
    }
}

/// Reads values of type `ty` into the caller's array (converted through `f64` in chunks, so
/// no allocation).
fn get_values<T: Value>(
    i: &mut Instance,
    f: &str,
    ty: crate::layout::VarType,
    vrs: Option<&[u32]>,
    out: Option<&mut [T]>,
) -> CallResult {
    let (Some(vrs), Some(out)) = (vrs, out) else {
        return Err(i.fail(Status::Error, &format!("{f}: null array")));
    };
    if vrs.len() != out.len() {
        return Err(i.fail(Status::Error, &format!("{f}: nValues != nvr")));
    }
    let mut buf = [0.0f64; 32];
    for (v, o) in vrs.chunks(32).zip(out.chunks_mut(32)) {
        let b = buf.get_mut(..v.len()).unwrap_or(&mut []);
        i.get(f, ty, v, b)?;
        for (x, y) in o.iter_mut().zip(b.iter()) {
            *x = T::from_f64(*y);
        }
    }
    if vrs.is_empty() {
        i.get(f, ty, &[], &mut [])?;
    }
    Ok(())
}

/// Writes values of type `ty` from the caller's array.
fn set_values<T: Value>(
    i: &mut Instance,
    f: &str,
    ty: crate::layout::VarType,
    vrs: Option<&[u32]>,
    values: Option<&[T]>,
) -> CallResult {
    let (Some(vrs), Some(values)) = (vrs, values) else {
        return Err(i.fail(Status::Error, &format!("{f}: null array")));
    };
    if vrs.len() != values.len() {
        return Err(i.fail(Status::Error, &format!("{f}: nValues != nvr")));
    }
    let mut buf = [0.0f64; 32];
    for (v, x) in vrs.chunks(32).zip(values.chunks(32)) {
        for (b, y) in buf.iter_mut().zip(x) {
            *b = y.to_f64();
        }
        i.set(f, ty, v, buf.get(..v.len()).unwrap_or(&[]))?;
    }
    if vrs.is_empty() {
        i.set(f, ty, &[], &[])?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uris_become_paths() {
        assert_eq!(
            path_of_uri("file:///tmp/a%20b/resources"),
            Some(PathBuf::from("/tmp/a b/resources"))
        );
        assert_eq!(
            path_of_uri("file://localhost/x/r/"),
            Some(PathBuf::from("/x/r/"))
        );
        assert_eq!(path_of_uri("file:/x/r"), Some(PathBuf::from("/x/r")));
        assert_eq!(path_of_uri("file://server/x"), None);
        assert_eq!(path_of_uri("http://x/"), None);
        assert_eq!(path_of_uri("file:///x%2"), None);
    }
}
