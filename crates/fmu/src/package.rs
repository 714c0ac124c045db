//! Writing an FMU: `modelDescription.xml`, `binaries/<platform>/<modelIdentifier>.so` (the
//! compiled `wheeldiag-fmu` cdylib, the same library for both units and both FMI versions: the
//! GUID / instantiation token tells it which unit to be) and `resources/wheeldiag-defaults.txt`
//! (the parameter defaults, read at instantiation through the resource location). The file
//! appears whole or not at all (written to a temporary file beside it, then renamed).
//!
//! Where the library comes from ([`find_library`]): `--library PATH`, else the environment
//! variable `WHEELDIAG_FMU_LIBRARY`, else `libwheeldiag_fmu.so` next to the running executable
//! or in its `deps/` (where `cargo build` puts it: the newer of the two), else in `../lib/`
//! from it (an installed layout). Only the
//! linux x86-64 binary is packed; other platforms' binaries would be built from the same crate
//! on (or cross-compiled for) that platform (`cargo build --release -p wheeldiag-fmu --target
//! x86_64-pc-windows-msvc` gives `wheeldiag_fmu.dll`, to go under `binaries/win64/` (FMI 2.0)
//! or `binaries/x86_64-windows/` (FMI 3.0) renamed to the model identifier).

use crate::defaults::{Defaults, UnitKind};
use crate::error::{Error, Result};
use crate::layout::{Causality, Layout};
use crate::params::{motor_base, vehicle_base};
use crate::xml::{FmiVersion, model_description, num};
use crate::zip::{Entry, archive};
use std::path::{Path, PathBuf};

/// File name of the parameter defaults in `resources/`.
pub const DEFAULTS_FILE: &str = "wheeldiag-defaults.txt";
/// File name of the compiled library.
pub const LIBRARY_NAME: &str = "libwheeldiag_fmu.so";
/// Environment variable naming the library.
pub const LIBRARY_ENV: &str = "WHEELDIAG_FMU_LIBRARY";

/// The model identifier (binary name) of a unit.
pub fn model_identifier(kind: UnitKind) -> &'static str {
    match kind {
        UnitKind::Motor => "wheeldiag_motor",
        UnitKind::Vehicle => "wheeldiag_vehicle",
    }
}

/// The layout of a unit with the placeholder start values the library uses before it reads
/// the defaults (the same variables, so the same GUID).
pub fn runtime_layout(kind: UnitKind) -> Layout {
    match kind {
        UnitKind::Motor => Layout::motor(&motor_base()),
        UnitKind::Vehicle => Layout::vehicle(&vehicle_base()),
    }
}

/// The layout of a unit with the defaults `d`.
pub fn layout(kind: UnitKind, d: &Defaults) -> Layout {
    match kind {
        UnitKind::Motor => Layout::motor(&d.motor),
        UnitKind::Vehicle => Layout::vehicle(&d.vehicle),
    }
}

/// The defaults file of `layout`: one `name = value` line per parameter (switches 0 or 1).
pub fn defaults_text(layout: &Layout) -> String {
    let mut s = format!(
        "# wheeldiag {} {} unit: parameter defaults (read at instantiation; the FMU's start values)\n",
        env!("CARGO_PKG_VERSION"),
        layout.kind.as_str()
    );
    for v in layout
        .vars
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
    {
        s.push_str(&v.name);
        s.push_str(" = ");
        s.push_str(&num(v.start));
        s.push('\n');
    }
    s
}

/// The start values of `layout` (by value reference) with the parameters of a defaults file;
/// every parameter must be given exactly once, and nothing else.
pub fn read_defaults(layout: &Layout, text: &str) -> Result<Vec<f64>, String> {
    let mut vals: Vec<f64> = layout.vars.iter().map(|v| v.start).collect();
    let mut seen = vec![false; vals.len()];
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let bad = |why: &str| format!("{DEFAULTS_FILE} line {}: {why}", n + 1);
        let (name, value) = line
            .split_once('=')
            .ok_or_else(|| bad("expected name = value"))?;
        let name = name.trim();
        let value: f64 = value
            .trim()
            .parse()
            .map_err(|_| bad(&format!("{name}: not a number")))?;
        let vr = layout
            .vr(name)
            .filter(|&i| {
                layout
                    .vars
                    .get(i)
                    .is_some_and(|v| v.causality == Causality::Parameter)
            })
            .ok_or_else(|| bad(&format!("{name}: no such parameter")))?;
        match seen.get_mut(vr) {
            Some(s) if !*s => *s = true,
            _ => return Err(bad(&format!("{name}: given twice"))),
        }
        if let Some(x) = vals.get_mut(vr) {
            *x = value;
        }
    }
    if let Some(v) = layout
        .vars
        .iter()
        .zip(&seen)
        .find(|(v, s)| v.causality == Causality::Parameter && !**s)
    {
        return Err(format!(
            "{DEFAULTS_FILE}: parameter {} is missing",
            v.0.name
        ));
    }
    Ok(vals)
}

/// The compiled library (module documentation for the order).
pub fn find_library(explicit: Option<&Path>) -> Result<PathBuf> {
    let mut tried = Vec::new();
    let mut candidates: Vec<PathBuf> = Vec::new();
    if let Some(p) = explicit {
        candidates.push(p.to_path_buf());
    } else if let Some(p) = std::env::var_os(LIBRARY_ENV) {
        candidates.push(PathBuf::from(p));
    } else if let Ok(exe) = std::env::current_exe() {
        if let Some(dir) = exe.parent() {
            // Cargo puts the library next to the binary when it builds the library itself
            // (`cargo build -p wheeldiag-fmu`, `--workspace`), and into deps/ when it builds
            // it only as the binary's dependency: the newer of the two is the current one.
            let mut here = vec![dir.join(LIBRARY_NAME), dir.join("deps").join(LIBRARY_NAME)];
            // Test binaries run from target/<profile>/deps/.
            if dir.ends_with("deps") {
                if let Some(up) = dir.parent() {
                    here.push(up.join(LIBRARY_NAME));
                }
            }
            here.sort_by_key(|p| {
                std::cmp::Reverse(std::fs::metadata(p).and_then(|m| m.modified()).ok())
            });
            candidates.extend(here);
            if let Some(up) = dir.parent() {
                candidates.push(up.join("lib").join(LIBRARY_NAME));
            }
        }
    }
    for c in candidates {
        if c.is_file() {
            return Ok(c);
        }
        tried.push(c.display().to_string());
    }
    Err(Error::LibraryNotFound {
        name: LIBRARY_NAME,
        tried: if tried.is_empty() {
            "nowhere: the executable's folder is unknown".into()
        } else {
            tried.join(", ")
        },
    })
}

/// What to make.
pub struct FmuSpec<'a> {
    /// Which unit.
    pub kind: UnitKind,
    /// FMI 2.0 or 3.0.
    pub version: FmiVersion,
    /// The parameter defaults.
    pub defaults: &'a Defaults,
    /// The compiled library.
    pub library: &'a Path,
    /// The FMU file to write.
    pub out: &'a Path,
}

/// What was written.
#[derive(Debug)]
pub struct FmuReport {
    /// The FMU file.
    pub path: PathBuf,
    /// Its size, bytes.
    pub bytes: usize,
    /// Number of variables (parameters among them).
    pub variables: usize,
    /// Number of parameters.
    pub parameters: usize,
}

/// The description written into modelDescription.xml.
fn description(kind: UnitKind) -> &'static str {
    match kind {
        UnitKind::Motor => {
            "wheeldiag motor unit: the low-level diagnosis of one in-wheel drive (seed paper section 3: parity residuals r13, r14, flags L1, L2, isolation of the phase-current and rotor-position sensors), one step per motor-control sample"
        }
        UnitKind::Vehicle => {
            "wheeldiag vehicle unit: the high-level diagnosis (residuals r1-r12, Tables 1-2) and the integration with the four motor units' low levels (Table 6), one step per vehicle sample"
        }
    }
}

/// The bytes of the FMU `spec` describes.
pub fn fmu_bytes(spec: &FmuSpec<'_>, library: &[u8]) -> Result<(Vec<u8>, Layout)> {
    let layout = layout(spec.kind, spec.defaults);
    let id = model_identifier(spec.kind);
    let md = model_description(&layout, spec.version, id, description(spec.kind));
    let defaults = defaults_text(&layout);
    let binary = format!("binaries/{}/{id}.so", spec.version.linux_platform());
    let entries = [
        Entry {
            name: "modelDescription.xml",
            data: md.as_bytes(),
            mode: 0o644,
        },
        Entry {
            name: &binary,
            data: library,
            mode: 0o755,
        },
        Entry {
            name: &format!("resources/{DEFAULTS_FILE}"),
            data: defaults.as_bytes(),
            mode: 0o644,
        },
    ];
    let bytes = archive(&entries).map_err(|source| Error::File {
        action: "pack",
        path: spec.out.to_path_buf(),
        source,
    })?;
    Ok((bytes, layout))
}

/// Writes the FMU atomically.
pub fn write_fmu(spec: &FmuSpec<'_>) -> Result<FmuReport> {
    let library = std::fs::read(spec.library).map_err(|source| Error::File {
        action: "read",
        path: spec.library.to_path_buf(),
        source,
    })?;
    let (bytes, layout) = fmu_bytes(spec, &library)?;
    write_atomically(spec.out, &bytes)?;
    Ok(FmuReport {
        path: spec.out.to_path_buf(),
        bytes: bytes.len(),
        variables: layout.vars.len(),
        parameters: layout.vars.len() - layout.first_param,
    })
}

/// `wheeldiag fmu UNIT --fmi N --out FILE [--meta meta.toml] [--library PATH]`: the defaults
/// of `meta` (or the presets), the library found by [`find_library`], the FMU written
/// atomically.
pub fn make(
    kind: UnitKind,
    version: FmiVersion,
    meta: Option<&Path>,
    library: Option<&Path>,
    out: &Path,
) -> Result<FmuReport> {
    let defaults = match meta {
        Some(p) => Defaults::from_meta_file(p)?,
        None => Defaults::from_meta(None)?,
    };
    let library = find_library(library)?;
    write_fmu(&FmuSpec {
        kind,
        version,
        defaults: &defaults,
        library: &library,
        out,
    })
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    use wheeldiag_session::ErrorKind;
    match wheeldiag_session::output::write_file(path, bytes) {
        Ok(_) => Ok(()),
        Err(e) => Err(match e.into_kind() {
            ErrorKind::File {
                action,
                path,
                source,
            } => Error::File {
                action,
                path,
                source,
            },
            other => Error::File {
                action: "write",
                path: path.to_path_buf(),
                source: std::io::Error::other(other.to_string()),
            },
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_round_trip_and_bad_files_are_refused() {
        let d = Defaults::from_meta(None).unwrap();
        for kind in [UnitKind::Motor, UnitKind::Vehicle] {
            let l = layout(kind, &d);
            let text = defaults_text(&l);
            let rt = runtime_layout(kind);
            assert_eq!(rt.guid(), l.guid());
            let vals = read_defaults(&rt, &text).unwrap();
            let want: Vec<f64> = l.vars.iter().map(|v| v.start).collect();
            assert_eq!(vals, want);
        }
        let l = layout(UnitKind::Motor, &d);
        let text = defaults_text(&l);
        let missing: String = text
            .lines()
            .filter(|l| !l.starts_with("motor.r "))
            .map(|l| format!("{l}\n"))
            .collect();
        assert!(
            read_defaults(&l, &missing)
                .unwrap_err()
                .contains("motor.r is missing")
        );
        let twice = format!("{text}motor.r = 1.0\n");
        assert!(
            read_defaults(&l, &twice)
                .unwrap_err()
                .contains("given twice")
        );
        let bad = format!("{text}ia = 1.0\n");
        assert!(
            read_defaults(&l, &bad)
                .unwrap_err()
                .contains("no such parameter")
        );
        let nan = text.replace("motor.r = ", "motor.r = x");
        assert!(
            read_defaults(&l, &nan)
                .unwrap_err()
                .contains("not a number")
        );
    }

    #[test]
    fn an_fmu_is_written_whole_and_replaces_the_old_one() {
        let dir = std::env::temp_dir().join(format!("wheeldiag-fmu-pack-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("m.fmu");
        std::fs::write(&out, b"old").unwrap();
        let lib = dir.join("lib.so");
        std::fs::write(&lib, b"\x7fELF not really").unwrap();
        let d = Defaults::from_meta(None).unwrap();
        let r = write_fmu(&FmuSpec {
            kind: UnitKind::Motor,
            version: FmiVersion::V2,
            defaults: &d,
            library: &lib,
            out: &out,
        })
        .unwrap();
        let bytes = std::fs::read(&out).unwrap();
        assert_eq!(bytes.len(), r.bytes);
        assert_eq!(&bytes[..4], b"PK\x03\x04");
        // Nothing but the FMU is left in the folder.
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert_eq!(names.len(), 2, "{names:?}");
        // A missing library writes nothing.
        let out2 = dir.join("n.fmu");
        let e = write_fmu(&FmuSpec {
            kind: UnitKind::Vehicle,
            version: FmiVersion::V3,
            defaults: &d,
            library: &dir.join("nope.so"),
            out: &out2,
        });
        assert!(e.is_err());
        assert!(!out2.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
