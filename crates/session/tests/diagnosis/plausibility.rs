//! The plausibility layer end to end: a frozen sensor while its witness moves becomes an event
//! of that sensor with `plausibility: ["flatline"]` in `diagnosis.json`; switched off, the
//! same runs have no such event.

use crate::common::diagnose;

const OFF: &str = "[diagnosis]\nplausibility = 0\n\"lowlevel.plausibility\" = 0";

/// Accelerating from 10 m/s in a gentle sine steer with `target` stuck from 2 s to 4 s.
fn stuck(target: &str, diagnosis: &str) -> String {
    let name = target.replace(['.', '_'], "-");
    format!(
        "name = \"stuck-{name}\"\nduration = 5.0\nseed = 4\n\
         [initial]\nvx = 10.0\n[driver]\nthrottle = 0.6\n\
         steer = {{ sine = {{ amplitude = 0.03, frequency = 0.5, start = 1.0 }} }}\n{diagnosis}\n\
         [[fault]]\ntarget = \"{target}\"\nkind = \"stuck\"\nstart = 2.0\nend = 4.0\n"
    )
}

#[test]
fn a_stuck_sensor_whose_witness_moves_is_named_by_its_flatline() {
    let flat = Some(vec!["flatline".to_string()]);
    for target in [
        "sensor.vx",
        "sensor.yaw_rate",
        "motor.fr.current_a",
        "motor.rl.position",
    ] {
        let d = diagnose(&stuck(target, ""));
        let named = d
            .events
            .iter()
            .find(|e| e.fault == target && (2.0..=4.5).contains(&e.detected_at))
            .unwrap_or_else(|| panic!("{target}: not named in {:#?}", d.events));
        assert_eq!(named.plausibility, flat, "{target}: {named:#?}");
        // The motor sensors' flatline (2 ms, then the low level's 10 ms debounce) is the
        // first word on the fault.
        if target.starts_with("motor.") {
            assert_eq!(d.events.first().map(|e| &e.fault[..]), Some(target));
            assert!(named.detected_at < 2.02, "{named:#?}");
        }
        let off = diagnose(&stuck(target, OFF));
        assert!(
            off.events.iter().all(|e| e.plausibility.is_none()),
            "{target}: {:#?}",
            off.events
        );
    }
}
