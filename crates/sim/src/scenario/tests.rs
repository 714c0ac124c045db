use super::*;

const FIG5: &str = r#"
name = "paper-fig5-rr-torque-loss"
duration = 10.0
seed = 1

[initial]
vx = 5.5556

[driver]
throttle = 0.2

[[fault]]
target = "motor.rr.torque"
kind = "gain"
value = 0.7
start = 5.0
end = 7.0
"#;

fn err(src: &str) -> ScenarioError {
    parse(src).expect_err("scenario should be rejected")
}

#[test]
fn the_spec_example_parses_with_defaults() {
    let s = parse(FIG5).unwrap();
    assert_eq!(s.name, "paper-fig5-rr-torque-loss");
    assert_eq!(s.kind, ScenarioKind::Vehicle);
    assert_eq!(s.seed, 1);
    assert_eq!(s.mu, 1.0);
    assert_eq!(s.vehicle.preset, "e-class-sedan");
    assert_eq!(s.motor.preset, "ac6-100kw-ipmsm");
    assert_eq!(s.rates, Rates::default());
    assert!(s.noise);
    assert_eq!(s.faults.len(), 1);
    let f = &s.faults[0];
    assert_eq!(f.target.to_string(), "motor.rr.torque");
    assert_eq!((f.value, f.start, f.end), (0.7, 5.0, Some(7.0)));
    assert!(f.active(5.0) && f.active(6.99) && !f.active(7.0) && !f.active(4.99));
}

#[test]
fn an_unknown_key_is_named_with_its_line() {
    let e = err("name = \"x\"\nduration = 1.0\nspeeed = 3\n");
    assert_eq!(e.line, Some(3), "{e}");
    assert!(e.to_string().contains("speeed"), "{e}");
}

#[test]
fn a_wrong_type_is_named_with_its_line() {
    let e = err("name = \"x\"\nduration = \"ten\"\n");
    assert_eq!(e.line, Some(2), "{e}");
}

#[test]
fn a_negative_duration_names_key_value_and_line() {
    let e = err("name = \"x\"\n\nduration = -1.0\n");
    assert_eq!((e.line, e.key.as_str()), (Some(3), "duration"));
    assert!(e.message.contains("-1"), "{e}");
}

#[test]
fn end_before_start_is_rejected() {
    let src = FIG5.replace("end = 7.0", "end = 4.0");
    let e = err(&src);
    assert_eq!(e.key, "fault[1].end");
    assert_eq!(e.line, Some(17), "{e}");
    assert!(e.message.contains('4'), "{e}");
}

#[test]
fn throttle_out_of_range_is_rejected() {
    let e = err(&FIG5.replace("throttle = 0.2", "throttle = [[0.0, 0.2], [3.0, 1.5]]"));
    assert_eq!((e.key.as_str(), e.line), ("driver.throttle", Some(10)));
    assert!(e.message.contains("1.5"), "{e}");
}

#[test]
fn unknown_fault_target_and_kind_are_named() {
    let e = err(&FIG5.replace("motor.rr.torque", "motor.rx.torque"));
    assert_eq!((e.key.as_str(), e.line), ("fault[1].target", Some(13)));
    assert!(e.message.contains("motor.rx.torque"), "{e}");
    let e = err(&FIG5.replace("\"gain\"", "\"bias\""));
    assert_eq!((e.key.as_str(), e.line), ("fault[1].kind", Some(14)));
    assert!(e.message.contains("bias"), "{e}");
}

#[test]
fn throttle_and_speed_together_are_rejected() {
    let e = err(&FIG5.replace("throttle = 0.2", "throttle = 0.2\nspeed = 10.0"));
    assert_eq!(e.key, "driver.speed");
}

#[test]
fn a_bad_name_is_rejected() {
    let e = err("name = \"Fig 5\"\nduration = 1.0\n");
    assert_eq!((e.key.as_str(), e.line), ("name", Some(1)));
}

#[test]
fn rates_must_nest() {
    let e = err("name = \"x\"\nduration = 1.0\n[rates]\nvehicle = 3000.0\n");
    assert_eq!((e.key.as_str(), e.line), ("rates.vehicle", Some(4)));
}

#[test]
fn motor_bench_scenarios_need_a_bench_and_bench_targets() {
    let bench = r#"
name = "fig9"
kind = "motor-bench"
duration = 2.0
[bench]
control = "torque"
reference = 100.0
speed = 100.0
[[fault]]
target = "motor.bench.current_a"
kind = "offset"
value = 100.0
start = 0.5
end = 0.7
"#;
    let s = parse(bench).unwrap();
    assert_eq!(s.kind, ScenarioKind::MotorBench);
    assert_eq!(s.bench.as_ref().unwrap().control, BenchControl::Torque);
    let e = err(&bench.replace("motor.bench.current_a", "sensor.ax"));
    assert_eq!(e.key, "fault[1].target");
    let e = err(&bench.replace("motor.bench.current_a", "motor.fl.current_a"));
    assert_eq!(e.key, "fault[1].target");
    let e = err("name = \"b\"\nkind = \"motor-bench\"\nduration = 1.0\n");
    assert_eq!(e.key, "bench");
}

#[test]
fn vehicle_targets_cannot_name_the_bench() {
    let e = err(&FIG5.replace("motor.rr.torque", "motor.bench.torque"));
    assert_eq!(e.key, "fault[1].target");
}

#[test]
fn unknown_preset_is_named() {
    let e = err(&format!("{FIG5}\n[motor]\npreset = \"nope\"\n"));
    assert_eq!(e.key, "motor.preset");
    assert!(e.message.contains("nope"), "{e}");
}

#[test]
fn steer_sine_parses() {
    let s = parse(&FIG5.replace(
        "throttle = 0.2",
        "throttle = 0.2\nsteer = { sine = { amplitude = 0.03, frequency = 0.5, start = 2.0 } }",
    ))
    .unwrap();
    assert!(matches!(s.driver.steer, Signal::Sine { .. }));
}

/// Issue 17: a type error names its key as well as its line, nested ones included.
#[test]
fn a_wrong_type_names_its_key_and_line() {
    let e = err("name = \"x\"\nduration = \"ten\"\n");
    assert_eq!((e.key.as_str(), e.line), ("duration", Some(2)), "{e}");
    assert_eq!(
        e.to_string(),
        "line 2: `duration`: invalid type: string \"ten\", expected f64"
    );
    let e = err(&FIG5.replace("throttle = 0.2", "throttle = true"));
    assert_eq!(
        (e.key.as_str(), e.line),
        ("driver.throttle", Some(10)),
        "{e}"
    );
    let e = err(&FIG5.replace("[initial]\nvx = 5.5556", "[initial]\nvx = \"fast\""));
    assert_eq!((e.key.as_str(), e.line), ("initial.vx", Some(7)), "{e}");
}

/// Issue 17: in an array of tables the key carries the element, counted from 1 as the
/// validator counts faults.
#[test]
fn a_wrong_type_in_the_second_fault_names_fault_2() {
    let second =
        "\n[[fault]]\ntarget = \"sensor.ax\"\nkind = \"offset\"\nvalue = \"big\"\nstart = 1.0\n";
    let e = err(&format!("{FIG5}{second}"));
    assert_eq!(
        (e.key.as_str(), e.line),
        ("fault[2].value", Some(22)),
        "{e}"
    );
    assert_eq!(
        e.to_string(),
        "line 22: `fault[2].value`: invalid type: string \"big\", expected f64"
    );
    let e = err(&FIG5.replace("start = 5.0", "start = [5.0]"));
    assert_eq!(
        (e.key.as_str(), e.line),
        ("fault[1].start", Some(16)),
        "{e}"
    );
}

/// Unknown and missing keys name theirs too (unknown keys did before, in the message).
#[test]
fn unknown_and_missing_keys_are_named() {
    let e = err(&FIG5.replace("end = 7.0", "ende = 7.0"));
    assert_eq!((e.key.as_str(), e.line), ("fault[1].ende", Some(17)), "{e}");
    assert!(e.message.contains("unknown field `ende`"), "{e}");
    let e = err(&FIG5.replace("kind = \"gain\"\n", ""));
    assert_eq!(e.key, "fault[1]", "{e}");
    assert!(e.message.contains("missing field `kind`"), "{e}");
}

#[test]
fn operation_cycles_default_their_ends_and_bad_ones_name_the_key() {
    assert!(parse(FIG5).unwrap().cycles.is_empty());
    let s = parse(&format!(
        "{FIG5}\n[[cycle]]\nstart = 0.0\nend = 2.5\n[[cycle]]\nstart = 3.0\n[[cycle]]\nstart = 6.0\n"
    ))
    .unwrap();
    assert_eq!(
        s.cycles,
        vec![
            Cycle {
                start: 0.0,
                end: 2.5
            },
            Cycle {
                start: 3.0,
                end: 6.0
            },
            Cycle {
                start: 6.0,
                end: 10.0
            },
        ]
    );
    for (extra, key) in [
        ("[[cycle]]\nstart = 11.0\n", "cycle[1].start"),
        ("[[cycle]]\nstart = 1.0\nend = 1.0\n", "cycle[1].end"),
        ("[[cycle]]\nstart = 1.0\nend = 12.0\n", "cycle[1].end"),
        (
            "[[cycle]]\nstart = 5.0\n[[cycle]]\nstart = 2.0\n",
            "cycle[1].start",
        ),
        (
            "[[cycle]]\nstart = 0.0\nend = 4.0\n[[cycle]]\nstart = 3.0\n",
            "cycle[1].end",
        ),
        ("[[cycle]]\nstart = 0.0\nstop = 4.0\n", "stop"),
    ] {
        let e = err(&format!("{FIG5}\n{extra}")).to_string();
        assert!(e.contains(key), "{extra}: {e}");
    }
}
