//! The event memory end to end: a multi-cycle scenario simulated, diagnosed and written as
//! `diagnosis.json`, its DTC status byte per cycle against the AUTOSAR transitions.

use wheeldiag_session::simulate::{SimulateConfig, execute};

/// The rear-right torque loss of figure 5 from 2 s to 5 s, over four operation cycles; the
/// DTC confirms after 2 failed cycles, heals after 1 passed cycle and ages out after 2.
const FOUR_CYCLES: &str = r#"
name = "dem-four-cycles"
duration = 14.0
seed = 1

[initial]
vx = 5.5556

[driver]
throttle = 0.2

# The paper's thresholds, which figure 5's torque loss at 20 km/h was tuned against.
[diagnosis]
thresholds = "paper"

[diagnosis.dem]
confirmation_cycles = 2
healing_cycles = 1
aging_cycles = 2

[[fault]]
target = "motor.rr.torque"
kind = "gain"
value = 0.7
start = 2.0
end = 5.0

[[cycle]]
start = 0.0
[[cycle]]
start = 3.5
[[cycle]]
start = 7.0
[[cycle]]
start = 10.5
"#;

#[test]
fn a_fault_over_four_cycles_is_pending_confirmed_healed_and_aged_out_in_diagnosis_json() {
    let out = std::env::temp_dir().join(format!("wd-dem-e2e-{}", std::process::id()));
    let mut cfg = SimulateConfig::from_text(FOUR_CYCLES, "test").unwrap();
    cfg.out = out.clone();
    cfg.plots = false;
    let no_figures = |_: &_, _: &_, _: &std::path::Path| Ok(Vec::new());
    execute(&cfg, &no_figures).unwrap();
    let text = std::fs::read_to_string(out.join("diagnosis.json")).unwrap();
    std::fs::remove_dir_all(&out).ok();
    let d: serde_json::Value = serde_json::from_str(&text).unwrap();

    // The contract's fields are all there, unchanged.
    assert_eq!(d["schema"], "wheeldiag.diagnosis.v1");
    let cycles: Vec<(f64, f64)> = d["operation_cycles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| (c["start"].as_f64().unwrap(), c["end"].as_f64().unwrap()))
        .collect();
    assert_eq!(cycles, [(0.0, 3.5), (3.5, 7.0), (7.0, 10.5), (10.5, 14.0)]);
    assert_eq!(d["dem"]["confirmation_cycles"], 2);

    let events = d["events"].as_array().unwrap();
    let torque = events
        .iter()
        .find(|e| e["fault"] == "motor.rr.torque")
        .unwrap_or_else(|| panic!("not detected: {text}"));
    let detected = torque["detected_at"].as_f64().unwrap();
    let cleared = torque["cleared_at"].as_f64().unwrap();
    assert!(
        (2.0..3.5).contains(&detected) && (5.0..7.0).contains(&cleared),
        "{text}"
    );
    assert_eq!(torque["dem"]["cycle"], 0);

    let dtc = d["dtcs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|x| x["fault"] == "motor.rr.torque")
        .unwrap();
    let history: Vec<u64> = dtc["history"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    // Cycle 0: failed, pending, failed since clear, not yet confirmed (0x27).
    // Cycle 1: failed again (the fault still present at its start): confirmed with the
    // indicator; testFailed cleared when the event cleared; still pending (0xAE).
    // Cycle 2: a passed cycle: pending and the indicator healed, confirmed stays (0x28).
    // Cycle 3: the second cycle without failure: aged out; failed since clear stays (0x20).
    assert_eq!(history, [0x27, 0xAE, 0x28, 0x20], "{dtc:#}");
    assert_eq!(dtc["status"], 0x20);
    assert_eq!(
        dtc["status_bits"],
        serde_json::json!(["testFailedSinceLastClear"])
    );
    assert_eq!(torque["dem"]["status"], 0x20);
    assert_eq!(torque["dem"]["status_at_cycle_end"], 0x27);

    // A monitor that completed its test without failing in every cycle reads 0x00; every
    // monitored DTC is listed.
    let dtcs = d["dtcs"].as_array().unwrap();
    assert_eq!(dtcs.len(), 27);
    let fl = dtcs
        .iter()
        .find(|x| x["fault"] == "motor.fl.torque")
        .unwrap();
    assert_eq!(fl["history"], serde_json::json!([0, 0, 0, 0]), "{fl:#}");
}
