//! Recordings of plants no one here wrote (issue 12), checked in as fixtures by
//! `scripts/foreign.sh --write-fixtures` and replayed without Python: each fixture folder
//! `NAME/` has a `NAME.faults.json` beside it listing what was injected into its logs. A clean
//! recording raises nothing; a faulty one is answered, first, by an event naming the injected
//! target within the scoring window of spec/diagnosis-output.md (`start ..= end + 0.5`).
//!
//! - `gem-table4-*`: gym-electric-motor 3.0.3, the seed paper's Table 4 motor under its own
//!   FOC, an ideal inverter (`[inverter]`/`dead_time = 0`), d-on-a Park angle.
//! - `gem-lab-torque-step-clean`: the lab motor, the first 0.15 s of a torque step (regression:
//!   the voltage-error fit's first block once raised `motor.bench.position` at 0.043 s).

use serde::Deserialize;
use std::path::{Path, PathBuf};
use wheeldiag_session::diagnose::{DiagnoseConfig, execute};

#[derive(Deserialize)]
struct Injected {
    faults: Vec<Fault>,
}

#[derive(Deserialize)]
struct Fault {
    target: String,
    start: f64,
    end: f64,
}

fn fixtures() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/foreign");
    let mut out: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    out.sort();
    out
}

#[test]
fn foreign_drive_recordings_raise_nothing_clean_and_name_their_faults() {
    let all = fixtures();
    assert!(all.len() >= 3, "{all:?}");
    let tmp = std::env::temp_dir().join(format!("wheeldiag-foreign-{}", std::process::id()));
    for dir in all {
        let name = dir.file_name().unwrap().to_string_lossy().to_string();
        let spec = dir.with_file_name(format!("{name}.faults.json"));
        let injected: Injected =
            serde_json::from_str(&std::fs::read_to_string(&spec).unwrap()).unwrap();
        let out = tmp.join(&name);
        let cfg = DiagnoseConfig::new(&dir, Some(&out), &[], false).unwrap();
        let no_figures = |_: &_, _: &_, _: &Path| Ok(Vec::new());
        let report = execute(&cfg, &no_figures).unwrap();
        let events = &report.diagnosis.events;
        println!(
            "{name}: {:?}",
            events
                .iter()
                .map(|e| (&e.fault, e.detected_at))
                .collect::<Vec<_>>()
        );
        if injected.faults.is_empty() {
            assert!(events.is_empty(), "{name}: {events:?}");
        }
        for f in &injected.faults {
            let first = events
                .iter()
                .find(|e| (f.start..=f.end + 0.5).contains(&e.detected_at))
                .unwrap_or_else(|| panic!("{name}: {} missed: {events:?}", f.target));
            assert_eq!(first.fault, f.target, "{name}");
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
}
