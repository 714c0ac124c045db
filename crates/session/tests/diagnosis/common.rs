//! Running scenarios in memory and reading their diagnosis.

#![allow(dead_code)]

use wheeldiag_session::diagnosis::{DiagnosisFile, Event};
use wheeldiag_session::simulate::{MemoryRun, SimulateConfig, run_in_memory};

/// Simulates and diagnoses a scenario given as TOML text.
pub fn run(text: &str) -> MemoryRun {
    let cfg = SimulateConfig::from_text(text, "test").unwrap_or_else(|e| panic!("{e:#}"));
    run_in_memory(&cfg).unwrap_or_else(|e| panic!("{e:#}"))
}

/// The diagnosis of a scenario given as TOML text.
pub fn diagnose(text: &str) -> DiagnosisFile {
    run(text).diagnosis
}

/// A scenario file of the repository (`scenarios/...`). The crate folder is taken from the
/// environment cargo gives the running test, not the one it was compiled in: a test binary
/// reused from a shared target folder by another checkout must read that checkout's files
/// (regression: a worktree's path baked in by `env!` failed every test after it was removed).
pub fn repo_scenario(path: &str) -> String {
    let crate_dir = std::env::var_os("CARGO_MANIFEST_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")));
    let p = crate_dir.join("../..").join(path);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The first event naming `fault` that starts in `[start, end + 0.5]` (spec scoring rule).
pub fn answer(d: &DiagnosisFile, start: f64, end: f64) -> Option<&Event> {
    d.events
        .iter()
        .find(|e| e.detected_at >= start && e.detected_at <= end + 0.5)
}

/// Panics with the whole event list unless the run has no event.
pub fn assert_no_events(d: &DiagnosisFile) {
    assert!(
        d.events.is_empty(),
        "{}: false alarms {:#?}",
        d.scenario,
        d.events
    );
}
