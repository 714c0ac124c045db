//! Fuzz target: any bytes given as a campaign file go through the path of `wheeldiag campaign`
//! up to the first run: parse and validate (`Campaign::new`: the spec, its presets, the base
//! scenario it makes), then plan and validate the scenario of its first and last run, as a
//! worker does. Bad input is a `wheeldiag_campaign::Error` naming the file; never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use wheeldiag_campaign::exec::Campaign;
use wheeldiag_session::simulate::SimulateConfig;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let c = match Campaign::new(text, "fuzz.toml") {
        Ok(c) => c,
        Err(e) => {
            assert!(e.to_string().contains("fuzz.toml"), "{e}");
            return;
        }
    };
    assert_eq!(c.fault_free.len() as u64, c.spec.runs);
    for index in [0, c.spec.runs - 1] {
        // A sampled run that does not validate is recorded as an error of that run, not a
        // panic (`exec::run_one`).
        let _ = SimulateConfig::from_text(&c.scenario(index), "run.toml");
    }
});
