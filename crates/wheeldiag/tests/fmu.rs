//! `wheeldiag fmu`: the FMU file, its parts, the library look-up and refused inputs. (The FMUs
//! themselves are checked through fmpy by scripts/fmu-check.sh and through their C functions
//! by crates/fmu/tests.)

use std::path::PathBuf;
use std::process::{Command, Output};

fn wheeldiag(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wheeldiag"))
        .args(args)
        .output()
        .unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wheeldiag-fmu-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The names in a zip's central directory.
fn zip_names(bytes: &[u8]) -> Vec<String> {
    let mut names = Vec::new();
    let mut i = 0;
    while i + 46 <= bytes.len() {
        if bytes[i..i + 4] == [0x50, 0x4b, 0x01, 0x02] {
            let n = u16::from_le_bytes([bytes[i + 28], bytes[i + 29]]) as usize;
            names.push(String::from_utf8_lossy(&bytes[i + 46..i + 46 + n]).into_owned());
            i += 46 + n;
        } else {
            i += 1;
        }
    }
    names
}

#[test]
fn writes_both_units_in_both_versions_with_the_library_inside() {
    let d = tmp("units");
    for (unit, fmi, platform, id) in [
        ("motor", "2", "linux64", "wheeldiag_motor"),
        ("vehicle", "3", "x86_64-linux", "wheeldiag_vehicle"),
    ] {
        let out = d.join(format!("{unit}.fmu"));
        let o = wheeldiag(&["fmu", unit, "--fmi", fmi, "--out", out.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let bytes = std::fs::read(&out).unwrap();
        let names = zip_names(&bytes);
        assert_eq!(
            names,
            [
                "modelDescription.xml".to_string(),
                format!("binaries/{platform}/{id}.so"),
                "resources/wheeldiag-defaults.txt".to_string(),
            ]
        );
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(
            stdout.contains(&format!("FMI {fmi}.0 Co-Simulation, {unit} unit")),
            "{stdout}"
        );
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn refuses_what_it_cannot_honour_and_leaves_no_file() {
    let d = tmp("refused");
    let out = d.join("x.fmu");
    let o = wheeldiag(&[
        "fmu",
        "motor",
        "--fmi",
        "2",
        "--out",
        out.to_str().unwrap(),
        "--library",
        "/nonexistent/libwheeldiag_fmu.so",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("/nonexistent/libwheeldiag_fmu.so"), "{err}");
    let meta = d.join("meta.toml");
    std::fs::write(&meta, "kind = \"vehicle\"\npark = \"d-on-a\"\n").unwrap();
    let o = wheeldiag(&[
        "fmu",
        "motor",
        "--fmi",
        "3",
        "--out",
        out.to_str().unwrap(),
        "--meta",
        meta.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("d-on-a") && err.contains("meta.toml"), "{err}");
    let o = wheeldiag(&["fmu", "motor", "--fmi", "4", "--out", out.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(!out.exists());
    assert_eq!(
        std::fs::read_dir(&d).unwrap().count(),
        1,
        "only meta.toml is left"
    );
    std::fs::remove_dir_all(&d).unwrap();
}
