use super::*;
use crate::isolability;
use crate::mso::mso_sets;
use crate::selection::residual_equation;
use crate::tables;

fn wheeldiag() -> Model {
    match Model::wheeldiag() {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn the_diagnosers_model_gives_each_target_one_equation_and_lists_every_residual() {
    let m = wheeldiag();
    assert_eq!(m.faults.len(), 26);
    assert_eq!(m.fault_equation.len(), 26);
    let mut eqs = m.fault_equation.clone();
    eqs.sort();
    eqs.dedup();
    assert_eq!(eqs.len(), 26, "one equation per fault");
    let names: Vec<&str> = m.residuals.iter().map(|r| r.name.as_str()).collect();
    for n in 1..=12 {
        assert!(names.contains(&format!("r{n}").as_str()), "r{n}");
    }
    for w in ["fl", "fr", "rl", "rr"] {
        for r in ["r13", "r14", "rtheta"] {
            assert!(names.contains(&format!("{r}.{w}").as_str()));
        }
    }
    assert_eq!(m.residuals.len(), 24);
    // Every known variable is a log channel of spec/channels.md.
    assert!(m.known.iter().all(|k| k.channel.is_some()));
}

#[test]
fn the_implemented_signatures_equal_the_cores_tables_2_3_and_6() {
    let m = wheeldiag();
    assert_eq!(tables::table2_differences(&m), []);
    assert_eq!(tables::table3_differences(&m), []);
    assert_eq!(tables::table6_differences(&m), []);
}

#[test]
fn a_changed_residual_shows_as_a_table_difference() {
    let mut m = wheeldiag();
    // r5 without the steering sensor's equation: no longer Table 2's steering column.
    let Some(s) = m.equation("s_steer") else {
        panic!("s_steer")
    };
    let Some(r5) = m.residuals.iter_mut().find(|r| r.name == "r5") else {
        panic!("r5")
    };
    r5.equations.remove(s);
    let d = tables::table2_differences(&m);
    assert_eq!(d.len(), 1);
    assert_eq!(
        (d[0].residual.as_str(), d[0].fault.as_str()),
        ("r5", "sensor.steer")
    );
    assert!(d[0].core && !d[0].model);
}

#[test]
fn every_implemented_residual_has_a_residual_generator_with_invertible_steps() {
    // The non-invertible marks of the model file must not forbid what the core computes.
    let m = wheeldiag();
    let rows = m.rows();
    let inv = m.invertible_rows();
    for r in &m.residuals {
        let msos = match mso_sets(&rows, &r.equations, 100) {
            Ok(v) => v,
            Err(e) => panic!("{}: {e}", r.name),
        };
        assert!(!msos.is_empty(), "{}", r.name);
        // Each residual's sets: at least one has a realizable generator.
        assert!(
            msos.iter()
                .any(|s| residual_equation(&rows, &inv, s, &Set::EMPTY).is_some()),
            "{}",
            r.name
        );
    }
    // r1 is one MSO set (redundancy one), realizable as it is.
    let Some(r1) = m.residual("r1") else {
        panic!("r1")
    };
    assert_eq!(crate::structure::redundancy(&rows, &r1.equations), 1);
    assert!(residual_equation(&rows, &inv, &r1.equations, &Set::EMPTY).is_some());
}

#[test]
fn the_whole_model_isolates_every_pair_and_the_vehicle_log_alone_does_not() {
    let m = wheeldiag();
    let rows = m.rows();
    let im = isolability::of_model(&rows, &m.all(), &m.fault_equation);
    assert!(im.complete());
    let vehicle =
        m.equations_with_known(|k| !k.channel.as_deref().unwrap_or("").starts_with("motor_"));
    let iv = isolability::of_model(&rows, &vehicle, &m.fault_equation);
    // Per wheel, torque and the three motor sensors are one class: 4 x 6 unordered pairs.
    assert_eq!(iv.counts().neither, 24);
    let t = |s: &str| m.fault(s.parse().unwrap_or(FaultTarget::Ax)).unwrap_or(0);
    assert!(!iv.isolable(t("motor.rl.torque"), t("motor.rl.current_a")));
    assert!(iv.isolable(t("motor.rl.torque"), t("sensor.wheel_speed.rl")));
    assert!(iv.isolable(t("sensor.wheel_speed.rl"), t("motor.rl.torque")));
}

#[test]
fn one_drive_alone_has_37_mso_sets() {
    // Drive fl with its motor log and torque command: r13, r14, r_θ's sets and the rest.
    let m = wheeldiag();
    let d = m.equations_with_known(|k| {
        let c = k.channel.as_deref().unwrap_or("");
        c.starts_with("motor_fl.") || c == "torque_cmd_fl"
    });
    let v = mso_sets(&m.rows(), &d, 1000).unwrap_or_default();
    assert_eq!(v.len(), 37);
    // The r13 set is one of them.
    let Some(r13) = m.residual("r13.fl") else {
        panic!("r13.fl")
    };
    assert!(v.contains(&r13.equations));
}

const SMALL: &str = r#"
name = "small"
description = "two sensors of one speed"
[[known]]
name = "y1"
channel = "vx"
[[known]]
name = "y2"
channel = "vx_gps"
[[unknown]]
name = "v"
[[equation]]
id = "s1"
unknowns = ["v"]
known = ["y1"]
fault = "sensor.vx"
[[equation]]
id = "s2"
unknowns = ["v"]
known = ["y2"]
fault = "sensor.vx_gps"
"#;

#[test]
fn a_model_without_all_26_targets_is_refused_with_the_missing_one() {
    let e = Model::parse(SMALL, "small.toml").unwrap_err();
    assert!(matches!(e, ModelError::FaultMissing { .. }), "{e}");
    assert!(e.to_string().contains("sensor.ax"), "{e}");
}

#[test]
fn model_file_errors_name_the_entry() {
    let text = WHEELDIAG_TOML;
    let cases: [(&str, &str, &str); 5] = [
        (
            "name = \"wheeldiag\"",
            "name = \"wheeldiag\"\ncolour = 1",
            "colour",
        ),
        (
            "fault = \"sensor.ay\"",
            "fault = \"sensor.ax\"",
            "fault sensor.ax enters both s_ax and s_ay",
        ),
        (
            "unknowns = [\"ax\", \"dvx\", \"yaw\", \"vy\"]",
            "unknowns = [\"ax\", \"dvx\", \"yaw\", \"vz\"]",
            "equation e_ax: \"vz\" is not a declared unknown variable",
        ),
        (
            "equations = [\"s_vx\", \"s_gps\"]",
            "equations = [\"s_vx\", \"s_gps\", \"e_kx\"]",
            "residual r8: equations [\"e_kx\"]",
        ),
        (
            "fault = \"sensor.steer\"",
            "fault = \"sensor.wheel\"",
            "not a vehicle fault target",
        ),
    ];
    for (from, to, want) in cases {
        assert!(text.contains(from), "{from}");
        let bad = text.replacen(from, to, 1);
        let e = Model::parse(&bad, "m.toml").unwrap_err().to_string();
        assert!(e.contains(want), "{e} (wanted {want})");
    }
    // A TOML error carries the line.
    let e = Model::parse("name = 1", "m.toml").unwrap_err().to_string();
    assert!(e.starts_with("m.toml: ") && e.contains("line 1"), "{e}");
    // Issue 17: a type error names its key, nested ones with the element (counted from 1).
    assert!(e.starts_with("m.toml: `name`: "), "{e}");
    let second = text.match_indices("[[equation]]").nth(1).map(|(i, _)| i);
    let at = second.unwrap_or_else(|| panic!("no second [[equation]]"));
    let id = text[at..]
        .find("id = ")
        .map(|i| at + i)
        .unwrap_or_else(|| panic!("no id"));
    let bad = format!("{}id = 5\n#{}", &text[..id], &text[id..]);
    let e = Model::parse(&bad, "m.toml").unwrap_err().to_string();
    assert!(e.starts_with("m.toml: `equation[2].id`: "), "{e}");
}
