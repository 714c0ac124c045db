//! Fuzz target: any bytes given as a recording's `meta.toml` go through the path of
//! `wheeldiag diagnose` up to the first sample: parse and validate (`parse_meta`), resolve
//! its presets and `[diagnosis]` overrides (`DiagnosisSetup::of`), then build the diagnoser.
//! Bad input is an error naming the key or line; never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use wheeldiag_session::diagnose::DiagnosisSetup;
use wheeldiag_session::diagnose_run::TraceSpec;
use wheeldiag_sim::scenario::parse_meta;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(meta) = parse_meta(text) else {
        return;
    };
    let setup = match DiagnosisSetup::of(&meta, "meta.toml") {
        Ok(s) => s,
        Err(e) => {
            assert!(e.to_string().contains("meta.toml"), "{e}");
            return;
        }
    };
    let trace = TraceSpec {
        dir: None,
        vehicle_samples: 0,
        motor_samples: 0,
        motor_stride: 1,
        traces: false,
    };
    let _ = setup.diagnosis_run(&trace);
});
