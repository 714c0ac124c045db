//! Fuzz target: any bytes given as a scenario file go through the path of `wheeldiag simulate`
//! up to the first sample: parse and validate (`SimulateConfig::from_text`: the scenario, its
//! presets, its `[diagnosis]` overrides), then build the diagnoser it describes. Bad input is a
//! `wheeldiag_session::Error` naming the file; never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use wheeldiag_session::diagnose_run::TraceSpec;
use wheeldiag_session::simulate::SimulateConfig;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let cfg = match SimulateConfig::from_text(text, "fuzz.toml") {
        Ok(cfg) => cfg,
        Err(e) => {
            assert!(e.to_string().contains("fuzz.toml"), "{e}");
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
    if let Ok(run) = cfg.diagnosis_run(&trace) {
        assert!(run.events().is_empty());
    }
});
