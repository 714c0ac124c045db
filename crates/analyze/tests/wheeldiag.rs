//! The analysis of the diagnoser's own model, end to end: what `wheeldiag analyze` reports.

use wheeldiag_analyze::{Model, Options, analyze};

#[test]
fn the_analysis_of_the_diagnoser() {
    let m = Model::wheeldiag().unwrap();
    let a = analyze(&m, &Options::default()).unwrap();
    // Tables 2, 3 and 6 as implemented equal the core's.
    assert!(a.table_differences.is_empty(), "{:?}", a.table_differences);
    // The paper's Table 2 alone: the 42 one-way pairs of the issue; the core's with the
    // steering column: 44.
    assert_eq!(a.table2.paper.one_way, 42);
    assert_eq!(a.table2.core.one_way, 44);
    // The model allows every pair both ways; the implemented residuals 64 pairs one way only
    // (a torque fault inside its wheel-speed sensor's and its drive's sensors' signatures).
    assert_eq!(a.model_isolability.counts.both, 325);
    assert_eq!(a.implemented.matrix.counts.one_way, 64);
    assert!(a.implemented.matrix.undetectable.is_empty());
    assert!(
        a.implemented
            .one_way
            .iter()
            .any(|p| p.fault == "sensor.wheel_speed.rr" && p.from == "motor.rr.torque")
    );
    // Each ordered pair the residuals do not isolate, with its reason: 64, all allowed by the
    // model; a torque fault is not isolable from its wheel-speed sensor's fault (r1-r4 and its
    // own r9-r12 see both), and the pairs no proposed test isolates say why.
    let ni = &a.implemented.not_isolable;
    assert_eq!(ni.len(), 64);
    assert!(ni.iter().all(|p| p.model_allows && !p.residuals.is_empty()));
    let Some(t) = ni
        .iter()
        .find(|p| p.fault == "motor.fl.torque" && p.from == "sensor.wheel_speed.fl")
    else {
        panic!("motor.fl.torque from sensor.wheel_speed.fl")
    };
    assert_eq!(t.residuals, ["r1", "r9"]);
    assert!(
        t.reason
            .contains("is sensitive to sensor.wheel_speed.fl too"),
        "{}",
        t.reason
    );
    assert!(!t.tests.is_empty());
    let Some(u) = ni
        .iter()
        .find(|p| p.fault == "motor.fl.torque" && p.from == "motor.fl.position")
    else {
        panic!("motor.fl.torque from motor.fl.position")
    };
    assert!(
        u.tests.is_empty() && u.reason.contains("back-EMF"),
        "{}",
        u.reason
    );
    // The structure in the JSON: every equation, with its fault.
    assert_eq!(a.model.structure.len(), 115);
    assert_eq!(
        a.model
            .structure
            .iter()
            .filter(|e| e.fault.is_some())
            .count(),
        26
    );
    // MSO sets: the vehicle log alone and each drive alone.
    let count = |name: &str| {
        a.scopes
            .iter()
            .find(|s| s.name == name)
            .and_then(|s| s.mso.count)
    };
    assert_eq!(count("vehicle"), Some(298_469));
    assert_eq!(count("drive.rr"), Some(37));
    // The proposal leaves only the pairs that need a sensorless angle, each with its reason.
    let p = &a.proposals[0];
    assert_eq!(p.scope, "full");
    assert!(!p.tests.is_empty());
    assert_eq!(p.uncovered.len(), 12, "{:?}", p.uncovered);
    for u in &p.uncovered {
        assert!(u.from.ends_with(".position"), "{u:?}");
        assert!(u.reason.contains("back-EMF"), "{u:?}");
    }
    assert_eq!(p.with_tests.counts.one_way, 12);
    // Every chosen test is an MSO set with a residual equation among its equations.
    for t in &p.tests {
        assert!(t.equations.contains(&t.residual_equation), "{t:?}");
        assert!(!t.faults.is_empty());
    }
    // Without the motor logs: a drive's torque and sensor faults are one class per wheel.
    let v = &a.proposals[1];
    assert_eq!(v.scope, "vehicle");
    assert_eq!(v.with_tests.counts.neither, 24);
    let vehicle_pairs = a
        .non_isolable
        .iter()
        .filter(|n| n.scope == "vehicle")
        .count();
    assert_eq!(vehicle_pairs, 48);
    assert!(
        a.non_isolable
            .iter()
            .all(|n| n.reason.contains("without the motor log"))
    );
}
