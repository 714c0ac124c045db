//! Section 2: high-level residuals against the simulator (issue 3).
//!
//! - fault-free: the paper's drives without their faults and drives beyond the paper (cruise,
//!   acceleration, regenerative braking to standstill, steering, low friction, standstill start),
//!   several seeds, raise no event; residuals stay finite at standstill;
//! - the paper's faults (figures 5 and 6, both throttles) are detected and isolated to their
//!   exact target by the scoring rule of `spec/diagnosis-output.md`, with the delay bounded;
//! - every diagnosed target injected alone, in a manoeuvre that excites it, raises the residuals
//!   of its Table 2 column (as the diagnoser holds it) and no other;
//! - the online `k_x` (eq. 13) converges to the value the plant's Magic Formula implies.
//!
//! The scenarios use the paper's thresholds (`drive`) unless they name a scheme. The residual
//! trace (`residuals.csv` columns, kept in memory) is read from
//! `MemoryRun.collector.diagnosis`. The scenarios start at 2 s at the earliest: the diagnoser
//! evaluates its residuals from `gate.recovery_time` (1 s) on.

use crate::common::{answer, assert_no_events, diagnose, repo_scenario, run};
use wheeldiag_core::highlevel::{HighLevelConfig, HighLevelDiagnoser};
use wheeldiag_core::id::{FaultTarget, MotorId, Wheel};
use wheeldiag_core::isolation::matrix::TABLE2;
use wheeldiag_core::residual::{NAMES, R1_R4, R9_R12};
use wheeldiag_core::vehicle::VehicleModelParams;
use wheeldiag_session::simulate::MemoryRun;

/// A scenario text: `name`, `duration` (s), `seed`, then TOML tables; with the seed paper's
/// thresholds (`thresholds = "paper"`) unless `body` names a scheme: these tests measure the
/// section-2 residuals against the thresholds of section 2.7 they were written for.
fn drive(name: &str, duration: f64, seed: u64, body: &str) -> String {
    let body = if body.contains("thresholds = ") {
        body.to_string()
    } else if body.contains("[diagnosis]\n") {
        body.replacen("[diagnosis]\n", "[diagnosis]\nthresholds = \"paper\"\n", 1)
    } else {
        format!("{body}\n[diagnosis]\nthresholds = \"paper\"")
    };
    format!("name = \"{name}\"\nduration = {duration}\nseed = {seed}\n{body}\n")
}

/// A repository scenario without its `[[fault]]` tables, renamed.
fn without_faults(path: &str) -> String {
    let text = repo_scenario(path);
    let head = text.split("[[fault]]").next().unwrap_or_default();
    head.replacen("name = \"", "name = \"nofault-", 1)
}

/// Column `name` of the high-level trace of a run.
fn column<'a>(r: &'a MemoryRun, name: &str) -> &'a [f64] {
    let trace = r
        .collector
        .diagnosis
        .as_ref()
        .and_then(|d| d.high_trace())
        .expect("vehicle run has a high-level trace");
    trace.column(name)
}

/// Residual mask as names.
fn names(mask: u16) -> Vec<&'static str> {
    NAMES
        .iter()
        .enumerate()
        .filter(|(j, _)| mask & (1 << j) != 0)
        .map(|(_, n)| *n)
        .collect()
}

/// Largest `|r_j| / th_j` over the evaluable samples of a run, per residual.
fn margins(r: &MemoryRun) -> [f64; 12] {
    let eval = column(r, "evaluable");
    let mut m = [0.0f64; 12];
    for (j, mj) in m.iter_mut().enumerate() {
        let rs = column(r, NAMES[j]);
        let th = column(r, &format!("th{}", j + 1));
        for ((x, t), e) in rs.iter().zip(th).zip(eval) {
            assert!(x.is_finite() && t.is_finite(), "r{} not finite", j + 1);
            if (*e as u16) & (1 << j) != 0 {
                *mj = mj.max(x.abs() / t);
            }
        }
    }
    m
}

/// Union of the residuals over threshold for `t` in `[from, to]`.
fn over_between(r: &MemoryRun, from: f64, to: f64) -> u16 {
    column(r, "t")
        .iter()
        .zip(column(r, "over"))
        .filter(|(t, _)| (from..=to).contains(*t))
        .fold(0u16, |m, (_, o)| m | *o as u16)
}

/// Fault-free drives beyond the paper, at seed `seed`. Speeds in m/s, steering in rad at the
/// wheels (a_y up to about 4 m/s²).
fn fault_free_drives(seed: u64) -> Vec<String> {
    let d = |name: &str, duration: f64, body: &str| {
        drive(&format!("{name}-s{seed}"), duration, seed, body)
    };
    vec![
        d(
            "cruise-30",
            5.0,
            "[initial]\nvx = 8.333\n[driver]\nspeed = 8.333",
        ),
        d(
            "cruise-80",
            5.0,
            "[initial]\nvx = 22.22\n[driver]\nspeed = 22.22",
        ),
        d(
            "cruise-108",
            5.0,
            "[initial]\nvx = 30.0\n[driver]\nspeed = 30.0",
        ),
        d(
            "cruise-130",
            5.0,
            "[initial]\nvx = 36.11\n[driver]\nspeed = 36.11",
        ),
        d(
            "lane-change-130",
            6.0,
            "[initial]\nvx = 36.11\n[driver]\nspeed = 36.11\n\
             steer = [[0.0, 0.0], [1.0, 0.0], [1.6, 0.012], [2.8, -0.012], [3.4, 0.0]]",
        ),
        d(
            "accel-03",
            5.0,
            "[initial]\nvx = 5.5556\n[driver]\nthrottle = 0.3",
        ),
        d(
            "accel-08",
            5.0,
            "[initial]\nvx = 8.0\n[driver]\nthrottle = 0.8",
        ),
        d(
            "regen-stop",
            8.0,
            "[initial]\nvx = 16.67\n[driver]\nthrottle = -0.5",
        ),
        d(
            "sine-60",
            6.0,
            "[initial]\nvx = 16.67\n[driver]\nspeed = 16.67\n\
             steer = { sine = { amplitude = 0.04, frequency = 0.5, start = 1.0 } }",
        ),
        d(
            "step-80",
            5.0,
            "[initial]\nvx = 22.22\n[driver]\nspeed = 22.22\n\
             steer = [[0.0, 0.0], [1.0, 0.0], [1.2, 0.03]]",
        ),
        d(
            "lane-change-80",
            6.0,
            "[initial]\nvx = 22.22\n[driver]\nspeed = 22.22\n\
             steer = [[0.0, 0.0], [1.0, 0.0], [1.6, 0.03], [2.8, -0.03], [3.4, 0.0]]",
        ),
        d(
            "mu-03",
            5.0,
            "[road]\nmu = 0.3\n[initial]\nvx = 5.5556\n[driver]\nthrottle = 0.2",
        ),
        d(
            "mu-06",
            5.0,
            "[road]\nmu = 0.6\n[initial]\nvx = 5.5556\n[driver]\nthrottle = 0.5",
        ),
        d(
            "mu-10",
            5.0,
            "[road]\nmu = 1.0\n[initial]\nvx = 16.67\n[driver]\nthrottle = 0.5",
        ),
        d(
            "standstill-start",
            8.0,
            "[driver]\nthrottle = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.5]]",
        ),
    ]
}

fn check_fault_free(texts: &[String]) -> [f64; 12] {
    let mut worst = [0.0f64; 12];
    for text in texts {
        let r = run(text);
        assert_no_events(&r.diagnosis);
        let m = margins(&r);
        println!("{:<28} max |r|/th {:.2?}", r.diagnosis.scenario, m);
        for (w, x) in worst.iter_mut().zip(m) {
            *w = w.max(x);
        }
    }
    println!("worst max |r|/th {worst:.2?}");
    worst
}

#[test]
fn the_paper_drives_without_their_faults_raise_no_event() {
    let texts: Vec<String> = [
        "scenarios/paper/fig5-throttle-0.2.toml",
        "scenarios/paper/fig5-throttle-0.5.toml",
        "scenarios/paper/fig6-throttle-0.2.toml",
        "scenarios/paper/fig6-throttle-0.5.toml",
    ]
    .iter()
    .map(|p| without_faults(p))
    .collect();
    check_fault_free(&texts);
}

#[test]
fn fault_free_drives_beyond_the_paper_raise_no_event_seed_1() {
    check_fault_free(&fault_free_drives(1));
}

#[test]
fn fault_free_drives_beyond_the_paper_raise_no_event_seed_23() {
    // Seed 23 draws a large accelerometer offset: the online k_x relies on its compensation.
    check_fault_free(&fault_free_drives(23));
}

#[test]
fn residuals_are_finite_and_not_evaluated_at_standstill() {
    let r = run(&drive("parked", 2.0, 5, "[driver]\nthrottle = 0.0"));
    assert_no_events(&r.diagnosis);
    margins(&r); // asserts finiteness of every residual and threshold
    let slip = wheeldiag_core::residual::R1_R4 | wheeldiag_core::residual::R9_R12;
    assert!(
        column(&r, "evaluable")
            .iter()
            .all(|e| (*e as u16) & slip == 0)
    );
}

/// Regression: the wheel-frame speeds were formed from filtered inputs, and in a turn the
/// product of lagged signals (`v_x cos δ_w`, `ψ̇ b`) left the front slips 5e-4 above the plant's
/// (several times the driving slip), which raised `unknown` on r1, r2, r9, r10 in tight
/// low-speed turns. A 0.3 Hz sine of 0.115 rad at 5.4 m/s (a_y up to 1.3 m/s²).
#[test]
fn front_slips_follow_the_plant_in_a_tight_low_speed_sine() {
    let r = run(&drive(
        "tight-sine",
        6.0,
        1,
        "[initial]\nvx = 5.4\n[driver]\nthrottle = 0.23\n\
         steer = { sine = { amplitude = 0.115, frequency = 0.32, start = 2.8 } }",
    ));
    let t = column(&r, "t");
    let plant = r.collector.vehicle.as_ref().unwrap();
    let mut worst = 0.0f64;
    for w in ["fl", "fr", "rl", "rr"] {
        let est = column(&r, &format!("kappa_est_{w}"));
        let truth = plant.column(&format!("kappa_{w}"));
        for ((t, e), k) in t.iter().zip(est).zip(truth) {
            if *t > 3.0 {
                worst = worst.max((e - k).abs());
            }
        }
    }
    // Straight ahead the estimate sits ~1e-4 above the plant's transient slip (sensor biases,
    // relaxation); in the turn 2.8e-4 is left (the plant's relaxation and load transfer),
    // against 5.5e-4 with the slips formed from filtered inputs.
    assert!(worst < 3.5e-4, "worst |κ_est - κ| = {worst:e}");
    assert_no_events(&r.diagnosis);
}

/// Mean of `r_j / th_j` over `[from, to]` for j = 1..=12 (index j-1).
fn mean_ratio(r: &MemoryRun, j: usize, from: f64, to: f64) -> f64 {
    let t = column(r, "t");
    let x = column(r, NAMES[j - 1]);
    let th = column(r, &format!("th{j}"));
    let picked: Vec<f64> = t
        .iter()
        .zip(x.iter().zip(th))
        .filter(|(t, _)| (from..to).contains(*t))
        .map(|(_, (x, th))| x / th)
        .collect();
    picked.iter().sum::<f64>() / picked.len().max(1) as f64
}

#[test]
fn a_steady_turn_loads_the_outer_wheels_without_a_side_pattern() {
    // 27 m/s, a left step steer to ~2.8 m/s²: the inner (left) wheels carry 3.6 kN, the
    // outer 5.7 kN. The Magic Formula's slip stiffness per unit load falls with the load,
    // which eq. (4) ignores: with `model.eps_x_load = 0` the inner wheels' residuals sit far
    // below the outer ones' (the side pattern r1, r3, r9, r11 of the broad campaign's false
    // alarms); the load-sensitive slip factor (sim::nominal's fit) takes most of it out.
    let body = "[initial]\nvx = 27.0\n[driver]\nspeed = 27.0\n\
                steer = [[0.0, 0.0], [3.0, 0.0], [3.5, 0.02]]";
    let with = run(&drive("turn-load", 9.0, 3, body));
    let without = run(&drive(
        "turn-load-off",
        9.0,
        3,
        &format!("{body}\n[diagnosis]\n\"model.eps_x_load\" = 0.0"),
    ));
    let side = |r: &MemoryRun| {
        let inner = (mean_ratio(r, 1, 5.5, 9.0) + mean_ratio(r, 3, 5.5, 9.0)) / 2.0;
        let outer = (mean_ratio(r, 2, 5.5, 9.0) + mean_ratio(r, 4, 5.5, 9.0)) / 2.0;
        outer - inner
    };
    let (a, b) = (side(&with), side(&without));
    assert!(b > 0.5, "without load sensitivity: outer - inner = {b}");
    assert!(a < 0.5 * b, "outer - inner = {a} with, {b} without");
    assert_no_events(&with.diagnosis);
}

#[test]
fn a_car_heavier_than_its_model_is_learnt_and_its_alarm_clears() {
    // The plant weighs 2,150 kg against the model's 1,850 (a full load) and accelerates at
    // 0.3, then 0.6 m/s². With the model's mass, eq. (8)'s loads and eq. (11)'s `m a_x` are
    // 16 % off and every wheel's r1-r4, r9-r12 sits over its threshold to the end. The online
    // mass (`residual::mass`) learns the plant's within a few seconds (a little more: the
    // drives deliver a few per cent less than commanded, which it takes as mass), and the
    // alarm raised at the start clears. Regression: a hold released only while three or four
    // wheels were over kept the fit at 1,910-1,970 kg here, the wheels crossing the threshold
    // one by one.
    let body = "[vehicle]\nmass = 2150.0\n[initial]\nvx = 12.0\n[sensors]\nnoise = true\n\
                [driver]\nthrottle = [[0.0, 0.3], [3.0, 0.3], [3.2, 0.5]]\n\
                [diagnosis]\n\"model.mass\" = 1850.0\n\"model.sprung_mass\" = 1650.0";
    let learnt = run(&drive("heavy", 8.0, 5, body));
    let fixed = run(&drive(
        "heavy-fixed",
        8.0,
        5,
        &format!("{body}\n\"mass.tc\" = 0.0"),
    ));
    let wheels = R1_R4 | R9_R12;
    assert_eq!(
        over_between(&fixed, 6.0, 8.0) & wheels,
        wheels,
        "the model's mass: {:?}",
        names(over_between(&fixed, 6.0, 8.0))
    );
    let m = *column(&learnt, "mass_est").last().unwrap();
    assert!((2100.0..2260.0).contains(&m), "learnt mass {m} kg");
    assert_eq!(*column(&fixed, "mass_est").last().unwrap(), 1850.0);
    assert_eq!(
        over_between(&learnt, 5.0, 8.0),
        0,
        "{:?}",
        names(over_between(&learnt, 5.0, 8.0))
    );
    assert!(
        learnt
            .diagnosis
            .events
            .iter()
            .all(|e| e.cleared_at.is_some_and(|t| t < 3.0)),
        "{:#?}",
        learnt.diagnosis.events
    );
    assert!(
        fixed
            .diagnosis
            .events
            .iter()
            .any(|e| e.cleared_at.is_none())
    );
}

/// The first event answering a fault in `[start, end + 0.5]`; asserts that it names `target`
/// and returns the delay.
fn isolated(text: &str, target: &str, start: f64, end: f64) -> f64 {
    let d = diagnose(text);
    let e = answer(&d, start, end)
        .unwrap_or_else(|| panic!("{}: {target} not detected: {:#?}", d.scenario, d.events));
    assert_eq!(e.fault, target, "{}: {:#?}", d.scenario, d.events);
    let delay = e.detected_at - start;
    println!("{}: {target} after {delay:.3} s", d.scenario);
    delay
}

#[test]
fn fig5_rear_right_torque_loss_is_isolated_at_both_throttles() {
    for path in [
        "scenarios/paper/fig5-throttle-0.2.toml",
        "scenarios/paper/fig5-throttle-0.5.toml",
    ] {
        let text = repo_scenario(path);
        let d = diagnose(&text);
        let delay = isolated(&text, "motor.rr.torque", 5.0, 7.0);
        // 15-36 N·m at the wheel against a ~5-10 rad/s² threshold through a 0.2 s filter and
        // the 0.2 s debounce.
        assert!(delay < 0.6, "{path}: {delay}");
        // Nothing outside the fault window (+1 s).
        assert!(
            d.events
                .iter()
                .all(|e| (5.0..=8.0).contains(&e.detected_at)),
            "{:#?}",
            d.events
        );
    }
}

#[test]
fn fig6_sensor_faults_are_isolated_at_both_throttles() {
    for path in [
        "scenarios/paper/fig6-throttle-0.2.toml",
        "scenarios/paper/fig6-throttle-0.5.toml",
    ] {
        let text = repo_scenario(path);
        for (target, start, end) in [
            ("sensor.yaw_rate", 1.0, 1.5),
            ("sensor.ax", 2.0, 2.5),
            ("sensor.ay", 3.0, 3.5),
            ("sensor.wheel_speed.fl", 4.0, 4.5),
        ] {
            let delay = isolated(&text, target, start, end);
            assert!(delay < 0.45, "{path} {target}: {delay}");
        }
    }
}

/// One target injected alone from 2 s to 3 s in `manoeuvre`; returns the residuals over
/// threshold from 2.1 s to 3.0 s and prints them against the column.
fn signature(name: &str, manoeuvre: &str, target: &str, kind: &str, value: f64) -> u16 {
    let text = drive(
        name,
        3.2,
        1,
        &format!(
            "{manoeuvre}\n[[fault]]\ntarget = \"{target}\"\nkind = \"{kind}\"\nvalue = {value}\n\
             start = 2.0\nend = 3.0"
        ),
    );
    let r = run(&text);
    let before = over_between(&r, 0.0, 1.99);
    assert_eq!(
        before,
        0,
        "{name}: over before the fault: {:?}",
        names(before)
    );
    over_between(&r, 2.1, 3.0)
}

fn column_of(target: FaultTarget) -> u16 {
    let c = TABLE2
        .targets
        .iter()
        .position(|t| *t == target)
        .expect("a target of the matrix");
    TABLE2.columns[c]
}

/// Straight at 30 km/h under throttle 0.3: excites every slip-based residual.
const STRAIGHT: &str = "[initial]\nvx = 8.333\n[driver]\nthrottle = 0.3";
/// Straight at 20 km/h under throttle 0.2: the paper's manoeuvre.
const PAPER: &str = "[initial]\nvx = 5.5556\n[driver]\nthrottle = 0.2";
/// Straight at 60 km/h under cruise control.
const CRUISE_60: &str = "[initial]\nvx = 16.67\n[driver]\nspeed = 16.67";

#[test]
fn each_target_alone_raises_its_table_2_column() {
    let full = [
        // a_x offset of g: k_x (eq. 13 numerator) moves r1-r4, the loads (eq. 8) r9-r12.
        (FaultTarget::Ax, STRAIGHT, "offset", 9.8),
        // a_y offset of g while driving straight: a large lateral load shift (eq. 8).
        (FaultTarget::Ay, STRAIGHT, "offset", 9.8),
        (FaultTarget::VxGps, STRAIGHT, "offset", 1.0),
    ];
    for (target, manoeuvre, kind, value) in full {
        let name = target.to_string().replace(['.', '_'], "-");
        let seen = signature(&name, manoeuvre, &target.to_string(), kind, value);
        let col = column_of(target);
        println!("{target}: over {:?}, column {:?}", names(seen), names(col));
        assert_eq!(seen, col, "{target}: over {:?}", names(seen));
    }
    for w in Wheel::ALL {
        let ws = FaultTarget::WheelSpeed(w);
        // +1 km/h at the paper's 20 km/h: the slip of wheel w jumps by ~5 %.
        let seen = signature(&format!("ws-{w}"), PAPER, &ws.to_string(), "offset", 0.8763);
        assert_eq!(seen, column_of(ws), "{ws}: over {:?}", names(seen));
        // Half the torque of wheel w at throttle 0.3.
        let tq = FaultTarget::MotorTorque(MotorId::Wheel(w));
        let seen = signature(&format!("tq-{w}"), STRAIGHT, &tq.to_string(), "gain", 0.5);
        assert_eq!(seen, column_of(tq), "{tq}: over {:?}", names(seen));
    }
}

#[test]
fn partially_excited_columns_raise_a_subset_with_their_key_residuals() {
    use wheeldiag_core::residual::bit;
    // (target, manoeuvre, kind, value, residuals that must fire, why the rest cannot).
    let cases = [
        // ψ̇ enters r6 only as ψ̇ v_y,est, and v_y,est is ~0 straight ahead (and below 0.5 m/s
        // in any turn of the suite): 0.05 rad/s times it stays far below r6's threshold. At
        // 30 km/h r7 sees ψ̇ v_x = 0.42 m/s² (at the paper's 20 km/h, 0.28, under its 0.3).
        (
            FaultTarget::YawRate,
            STRAIGHT,
            "offset",
            0.05,
            column_of(FaultTarget::YawRate) & !bit(6),
        ),
        // v_x + 0.5 m/s straight ahead: the slips, r6 (the step in v̇_x) and r8 fire; r5, r7
        // see v_x only through the bicycle model's speed, which does nothing while δ = 0.
        (
            FaultTarget::Vx,
            STRAIGHT,
            "offset",
            0.5,
            column_of(FaultTarget::Vx) & !(bit(5) | bit(7)),
        ),
        // δ + 0.02 rad at 60 km/h straight: the bicycle model predicts a turn the yaw-rate
        // sensor does not see (r5). r6 needs ψ̇ v_y,est and r7 compares a_y with
        // v̇_y,est + ψ̇ v_x, both with the measured ψ̇ ~ 0: only the onset transient of
        // v̇_y,est reaches r7, before the window.
        (FaultTarget::Steer, CRUISE_60, "offset", 0.02, bit(5)),
    ];
    for (target, manoeuvre, kind, value, must) in cases {
        let name = target.to_string().replace(['.', '_'], "-");
        let seen = signature(&name, manoeuvre, &target.to_string(), kind, value);
        let col = column_of(target);
        println!("{target}: over {:?}, column {:?}", names(seen), names(col));
        assert_eq!(
            seen & !col,
            0,
            "{target}: outside its column: {:?}",
            names(seen)
        );
        assert_eq!(
            seen & must,
            must,
            "{target}: missing {:?}",
            names(must & !seen)
        );
    }
}

#[test]
fn online_kx_converges_to_what_the_magic_formula_implies() {
    // Throttle 0.5 from 20 km/h: slips ~0.3 %, well inside the linear range (the Magic
    // Formula's slope falls by less than 1 % there).
    let r = run(&drive(
        "kx-linear",
        4.0,
        3,
        PAPER.replace("0.2", "0.5").as_str(),
    ));
    let kx = column(&r, "kx");
    let vehicle = r.collector.vehicle.as_ref().unwrap();
    let v = wheeldiag_sim::preset::load::<wheeldiag_sim::vehicle::VehicleParams>(
        wheeldiag_sim::preset::PresetKind::Vehicle,
        "e-class-sedan",
    )
    .unwrap();
    let tire = v.tire();
    let eps = wheeldiag_sim::nominal::longitudinal_fit(&v).eps;
    // Eq. (12) in the linear range: m a_x = k_x ε Σ F_z,i κ_i, while the plant gives
    // Σ K_x(F_z,i) κ_i: k_x = Σ K_i κ_i / (ε Σ F_z,i κ_i), averaged over the last second.
    let n = kx.len();
    let (mut num, mut den) = (0.0, 0.0);
    for k in n - 1000..n {
        for w in ["fl", "fr", "rl", "rr"] {
            let fz = vehicle.column(&format!("fz_{w}"))[k];
            let kappa = vehicle.column(&format!("kappa_{w}"))[k];
            num += tire.slip_stiffness(fz) * kappa;
            den += eps * fz * kappa;
        }
    }
    let implied = num / den;
    let estimate = kx[n - 1000..].iter().sum::<f64>() / 1000.0;
    let nominal = wheeldiag_sim::nominal::longitudinal_fit(&v).k;
    println!("k_x: estimate {estimate:.4}, implied {implied:.4}, nominal fit {nominal:.4}");
    // 2 %: the slip noise left after the 0.2 s filter (~3 % of the slip per wheel, averaging
    // over four wheels and the 0.3 s memory) and the accelerometer offset left after its
    // compensation (~0.01 m/s² of ~0.65 m/s²).
    assert!(
        (estimate / implied - 1.0).abs() < 0.02,
        "{estimate} vs {implied}"
    );
}

#[test]
fn the_matrix_of_the_diagnoser_is_table_2() {
    let d = HighLevelDiagnoser::new(
        VehicleModelParams::default(),
        HighLevelConfig::default(),
        1e-3,
    )
    .unwrap();
    assert_eq!(*d.matrix(), TABLE2);
}

#[test]
fn a_wheel_speed_offset_that_ended_is_not_learnt_as_a_rolling_radius() {
    // wide-000255: a 4.4 rad/s offset on the rear-right wheel speed from 3.1 s to 5.9 s. Its
    // residuals dipped under the (calibrated) thresholds while its events were open, the slip
    // offset was learnt as a radius, and motor.rr.torque alarmed at 7.8, 9.5 and 11.3 s.
    let body = r#"
[vehicle]
cg_height = 0.5485
mass = 1957.6
rolling_resistance = 0.00615
yaw_inertia = 3446.9
[road]
mu = 0.76
[initial]
vx = 20.66
[driver]
throttle = [[0.0, 0.00106], [4.163, 0.00106], [4.363, -0.20095]]
steer = { sine = { amplitude = -0.03685, frequency = 0.27566, start = 5.831 } }
[sensors]
noise = true
# The whole of campaigns/calibrated.toml: the fitted thresholds and the sequential test.
[diagnosis]
thresholds = "sequential"
[[fault]]
target = "sensor.wheel_speed.rr"
kind = "offset"
value = 4.4487
start = 3.0845
end = 5.9245
"#;
    let text = drive("wide-000255", 12.0, 3611520567, body);
    let d = diagnose(&text);
    let found = answer(&d, 3.0845, 5.9245).map(|e| e.fault.clone());
    assert!(found.is_some(), "the offset is detected: {:#?}", d.events);
    let late: Vec<_> = d.events.iter().filter(|e| e.detected_at > 6.9245).collect();
    assert!(late.is_empty(), "false alarms after the fault: {late:#?}");
}

#[test]
fn a_current_sensor_dropout_is_not_learnt_as_k_x() {
    // broad-000269: phase a of the rear-right current sensor drops out from 2.23 s to 3.06 s
    // at 5 m/s. The wrong drive torque drove the online k_x from 0.95 into its clamp (0.2)
    // within the debounce; coasting after the fault left it unobservable there, and r3, r4
    // alarmed `unknown` from 5.9 s to 7.6 s.
    let body = r#"
[vehicle]
cg_height = 0.5985
mass = 1861.4
rolling_resistance = 0.00569
yaw_inertia = 3890.1
[road]
mu = 0.929
[initial]
vx = 5.3305
[driver]
speed = [[0.0, 5.3305], [10.0, 3.4165]]
[sensors]
noise = true
# The whole of campaigns/calibrated.toml: the fitted thresholds and the sequential test.
[diagnosis]
thresholds = "sequential"
[[fault]]
target = "motor.rr.current_a"
kind = "dropout"
value = 0.0
start = 2.2315
end = 3.0587
"#;
    let text = drive("broad-000269", 10.0, 1140933455, body);
    let d = diagnose(&text);
    let found = answer(&d, 2.2315, 3.0587).map(|e| e.fault.clone());
    assert_eq!(
        found.as_deref(),
        Some("motor.rr.current_a"),
        "{:#?}",
        d.events
    );
    let late: Vec<_> = d.events.iter().filter(|e| e.detected_at > 4.5).collect();
    assert!(late.is_empty(), "false alarms after the fault: {late:#?}");
}

#[test]
fn a_stuck_vehicle_speed_is_not_learnt_as_k_x() {
    // broad-000988: the speed signal freezes from 3.45 s to 5.18 s at 24-27 m/s. Every slip of
    // eq. (13) takes its reference from it, so the online k_x ran from 0.93 into its clamp
    // (0.2) while the fault was still `unknown`; when `vx` came back (its flatline masked it
    // until 5.18 s, then the 1 s recovery), k_x relearnt from 0.2 and r1-r4 alarmed `unknown`
    // from 6.38 s to 7.71 s.
    let body = r#"
[vehicle]
cg_height = 0.5990
mass = 1945.84
rolling_resistance = 0.006454
yaw_inertia = 3439.4
[road]
mu = 0.6917
[initial]
vx = 24.3785
[driver]
speed = [[0.0, 24.3785], [10.0, 26.8726]]
steer = [[0.0, 0.0], [1.4230, 0.0], [1.8921, 0.009518], [2.8302, -0.009518], [3.2992, 0.0]]
[sensors]
noise = true
[[fault]]
target = "sensor.vx"
kind = "stuck"
value = 0.0
start = 3.4472
end = 5.1792
"#;
    let d = diagnose(&drive("broad-000988", 10.0, 1684013828, body));
    assert!(
        d.events.iter().any(|e| e.fault == "sensor.vx"),
        "{:#?}",
        d.events
    );
    let late: Vec<_> = d.events.iter().filter(|e| e.detected_at > 6.2).collect();
    assert!(late.is_empty(), "false alarms after the fault: {late:#?}");
}

#[test]
fn a_wheel_spun_up_by_a_current_dropout_is_not_learnt_as_k_x() {
    // broad-000442: phase a of the front-right drive drops out from 3.93 s to 6.19 s at 28 m/s;
    // the misled current loop spins the wheel, whose r2 stays near 1,000 rad/s² for a second
    // after the low level's event cleared (6.35 s). The k_x freeze ended with the event, k_x
    // learnt the spinning wheel (0.93 to 0.39), and the four wheels' common offset raised
    // `sensor.wheel_speed.fr` at 7.9 s. The freeze now lasts while residuals stay over
    // threshold.
    let body = r#"
[vehicle]
cg_height = 0.5831
mass = 1785.82
rolling_resistance = 0.005482
yaw_inertia = 3661.09
[road]
mu = 0.5263
[initial]
vx = 27.8413
[driver]
throttle = [[0.0, 0.35845], [4.93372, 0.35845], [5.13372, 0.21070]]
[sensors]
noise = true
[diagnosis]
thresholds = "sequential"
[[fault]]
target = "motor.fr.current_a"
kind = "dropout"
value = 0.0
start = 3.9285
end = 6.1883
"#;
    let r = run(&drive("broad-000442", 10.0, 3367295979, body));
    let d = &r.diagnosis;
    assert!(
        d.events.iter().any(|e| e.fault == "motor.fr.current_a"),
        "{:#?}",
        d.events
    );
    let late: Vec<_> = d.events.iter().filter(|e| e.detected_at > 7.19).collect();
    assert!(late.is_empty(), "false alarms after the fault: {late:#?}");
    let before = kx_at(&r, 3.9);
    for s in [6.5, 7.0, 7.5, 8.0, 9.0] {
        let k = kx_at(&r, s);
        assert!(
            (k / before - 1.0).abs() < 0.05,
            "k_x {k} at {s} s against {before} before the fault"
        );
    }
}

/// `k_x` of a run at time `s` (s).
fn kx_at(r: &MemoryRun, s: f64) -> f64 {
    let t = column(r, "t");
    let i = t.iter().position(|x| *x >= s).expect("time inside the run");
    column(r, "kx")[i]
}

#[test]
fn a_wheel_speed_offset_learnt_as_k_x_is_forgotten_when_its_events_close() {
    // wide-000342: the front-right wheel speed reads 1 rad/s low from 4.30 s to 5.90 s at
    // 35.6 m/s. The online k_x learnt it (0.92 to 1.29) in the 0.4 s before any residual
    // crossed, and the last clean step's value, which a k_x freeze restarts from, was already
    // that. Cruising does not observe k_x again, and r3, r4 of the rear wheels stayed at -35
    // rad/s² (1.3 k_x on their slips) and alarmed for five seconds after the fault. The clean
    // value is now a checkpoint at least 1.5 T_kx of clean updates old, and k_x restarts from
    // it when the last event closes.
    let body = r#"
[vehicle]
cg_height = 0.6056
mass = 2031.03
rolling_resistance = 0.005509
yaw_inertia = 3758.05
[road]
mu = 0.7225
[initial]
vx = 35.6326
[driver]
speed = [[0.0, 35.6326], [12.0, 40.6009]]
steer = { sine = { amplitude = 0.009303, frequency = 0.32457, start = 1.39988 } }
[sensors]
noise = true
[diagnosis]
thresholds = "sequential"
[[fault]]
target = "sensor.wheel_speed.fr"
kind = "offset"
value = -1.00534
start = 4.29515
end = 5.89643
"#;
    let r = run(&drive("wide-000342", 12.0, 3101141272, body));
    let d = &r.diagnosis;
    assert!(answer(d, 4.29515, 5.89643).is_some(), "{:#?}", d.events);
    let late: Vec<_> = d.events.iter().filter(|e| e.detected_at > 6.9).collect();
    assert!(late.is_empty(), "false alarms after the fault: {late:#?}");
    let before = kx_at(&r, 4.2);
    for s in [7.0, 8.0, 9.0, 10.0, 11.0] {
        let k = kx_at(&r, s);
        assert!(
            (k / before - 1.0).abs() < 0.05,
            "k_x {k} at {s} s against {before} before the fault"
        );
    }
}

#[test]
fn a_low_speed_lane_change_does_not_teach_k_x() {
    // wide-000272, fault-free: a lane change of 0.38 rad at 5.3 m/s. As the steering crossed
    // zero the bicycle model's yaw rate (the lateral-force gate of eq. 13) was near zero while
    // the car still turned at 0.56 rad/s; the front wheel-frame speeds, 1 % off at 0.3 rad of
    // wheel angle, made the regressor large, and k_x learnt 0.21 for 0.94. Under the light
    // regenerative braking after it, r3, r4, r11, r12 ran to -13 rad/s² and the sequential
    // test alarmed three times from 8.3 s. The gate now takes the gyro's yaw rate as well.
    let body = r#"
[vehicle]
cg_height = 0.6242
mass = 1951.40
rolling_resistance = 0.006570
yaw_inertia = 3547.98
[road]
mu = 0.8946
[initial]
vx = 5.3341
[driver]
speed = [[0.0, 5.3341], [12.0, 3.6528]]
steer = [[0.0, 0.0], [4.49247, 0.0], [4.76415, 0.37712], [5.30750, -0.37712], [5.57917, 0.0]]
[sensors]
noise = true
[diagnosis]
thresholds = "sequential"
"#;
    let r = run(&drive("wide-000272", 12.0, 2230649820, body));
    assert_no_events(&r.diagnosis);
    let before = kx_at(&r, 4.4);
    for s in [5.5, 6.0, 7.0, 8.0, 9.0, 10.0] {
        let k = kx_at(&r, s);
        assert!(
            (k / before - 1.0).abs() < 0.1,
            "k_x {k} at {s} s against {before} before the lane change"
        );
    }
}
