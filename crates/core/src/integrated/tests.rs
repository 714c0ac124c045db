//! Table 6 row by row: the low level runs on the closed-loop IPMSM simulation of the low-level
//! tests (FL motor, AC6 at 150 rad/s, ~140 N m); the high level's decision `H_FL` is injected
//! as events through [`Diagnoser::apply_high_level`] at 1 kHz.

extern crate std;

use super::*;
use crate::lowlevel::tests::sim::{AC6, Bench, Fault, H};
use std::vec::Vec;

const FL: MotorId = MotorId::Wheel(Wheel::Fl);

fn h_event(t: f64) -> Event<HighLevelFault> {
    Event {
        fault: HighLevelFault::Target(FaultTarget::MotorTorque(FL)),
        tolerable: false,
        detected_at: t,
        cleared_at: None,
        residuals: 0b1_0000_0001,
        candidates: 0,
        plausibility: 0,
    }
}

/// Runs 0.5 s with `fault` on FL in 0.15..0.35 s and `H_FL` confirmed in `h` (s).
fn run(
    fault: Fault,
    h: Option<(f64, f64)>,
    config: DiagnoserConfig,
) -> Vec<EventChange<DiagnosedFault>> {
    run_with(fault, h, config, h_event)
}

/// `fault` while `t` (s) is in the runs' fault window [0.15, 0.35), no fault outside it.
fn fault_window(fault: Fault, t: f64) -> Fault {
    if (0.15..0.35).contains(&t) {
        fault
    } else {
        Fault::None
    }
}

/// [`run`] with the high-level event `high(t)` in `h` instead of `H_FL`.
fn run_with(
    fault: Fault,
    h: Option<(f64, f64)>,
    config: DiagnoserConfig,
    high: impl Fn(f64) -> Event<HighLevelFault>,
) -> Vec<EventChange<DiagnosedFault>> {
    let mut d = Diagnoser::new_vehicle(
        crate::vehicle::VehicleModelParams::default(),
        AC6.model(),
        config,
        1e-3,
        H,
    )
    .unwrap();
    let mut bench = Bench::new(AC6, 3);
    let mut all = Vec::new();
    let mut h_on = false;
    for k in 0..10_000usize {
        let t = k as f64 * H;
        let f = fault_window(fault, t);
        let i = if t < 0.02 { 0.0 } else { 300.0 };
        let s = bench.step(t, i, 150.0, f);
        d.step_motor(FL, &s);
        if k % 20 == 19 {
            let ch = high_level_changes(t, h, &mut h_on, &high);
            all.extend(d.apply_high_level(t, ch.iter()).changes.iter().copied());
        }
    }
    all
}

/// The high-level changes at time `t` for the event `high` confirmed in `h` (s), given
/// whether it was on (`h_on`, updated).
fn high_level_changes(
    t: f64,
    h: Option<(f64, f64)>,
    h_on: &mut bool,
    high: &impl Fn(f64) -> Event<HighLevelFault>,
) -> Vec<EventChange<HighLevelFault>> {
    let want = h.is_some_and(|(a, b)| (a..b).contains(&t));
    let mut ch = Vec::new();
    if want && !*h_on {
        ch.push(EventChange::Began(high(t)));
    } else if !want && *h_on {
        let mut e = high(t);
        e.cleared_at = Some(t);
        ch.push(EventChange::Ended(e));
    }
    *h_on = want;
    ch
}

fn began(c: &[EventChange<DiagnosedFault>]) -> Vec<(FaultTarget, bool, f64)> {
    c.iter()
        .filter_map(|c| match c {
            EventChange::Began(e) => match e.fault {
                HighLevelFault::Target(t) => Some((t, e.tolerable, e.detected_at)),
                HighLevelFault::Unknown => None,
            },
            EventChange::Ended(_) => None,
        })
        .collect()
}

#[test]
fn low_level_flag_without_high_level_is_tolerable() {
    let c = run(Fault::OffsetA(100.0), None, DiagnoserConfig::default());
    let b = began(&c);
    assert_eq!(b.len(), 1, "{c:?}");
    assert_eq!((b[0].0, b[0].1), (FaultTarget::CurrentA(FL), true));
    assert!(c.iter().any(|c| matches!(c, EventChange::Ended(_))));
}

#[test]
fn high_level_flag_with_l1_or_l2_isolates_the_current_sensor_as_intolerable() {
    for (fault, target) in [
        (Fault::OffsetA(100.0), FaultTarget::CurrentA(FL)),
        (Fault::GainB(2.0), FaultTarget::CurrentB(FL)),
    ] {
        // H_FL confirmed before the low level: no torque event, the sensor is intolerable.
        let c = run(fault, Some((0.149, 0.4)), DiagnoserConfig::default());
        let b = began(&c);
        std::println!("{b:?}");
        let last = b.last().unwrap();
        assert_eq!((last.0, last.1), (target, false), "{b:?}");
        // The torque event that H_FL raised before the sensor was isolated has ended.
        let torque_began = b
            .iter()
            .filter(|e| e.0 == FaultTarget::MotorTorque(FL))
            .count();
        let torque_ended = c
            .iter()
            .filter(|c| {
                matches!(c, EventChange::Ended(e)
                    if e.fault == HighLevelFault::Target(FaultTarget::MotorTorque(FL)))
            })
            .count();
        assert_eq!(torque_began, torque_ended, "{c:?}");
    }
}

#[test]
fn high_level_confirmation_escalates_a_tolerable_sensor_event() {
    let c = run(
        Fault::OffsetA(100.0),
        Some((0.25, 0.4)),
        DiagnoserConfig::default(),
    );
    let b = began(&c);
    assert_eq!(b.len(), 2, "{c:?}");
    assert_eq!((b[0].0, b[0].1), (FaultTarget::CurrentA(FL), true));
    assert_eq!((b[1].0, b[1].1), (FaultTarget::CurrentA(FL), false));
    assert!((b[1].2 - 0.25).abs() < 2e-3, "{b:?}");
    assert!(!b.iter().any(|e| e.0 == FaultTarget::MotorTorque(FL)));
}

/// A high-level event naming `fault` with residuals `mask`.
fn other_event(fault: FaultTarget, mask: u32) -> impl Fn(f64) -> Event<HighLevelFault> {
    move |t| Event {
        fault: HighLevelFault::Target(fault),
        residuals: mask,
        ..h_event(t)
    }
}

#[test]
fn a_vehicle_sensor_pattern_during_a_motor_sensor_fault_confirms_that_fault() {
    // The yaw moment of the FL current fault made r1 and r5 fire: the high level said
    // sensor.yaw_rate; Table 6 reads it as H_FL and escalates the current sensor.
    let yaw = other_event(FaultTarget::YawRate, 0b1_0001);
    let c = run_with(
        Fault::OffsetA(100.0),
        Some((0.25, 0.4)),
        DiagnoserConfig::default(),
        yaw,
    );
    let b = began(&c);
    assert_eq!(b.len(), 2, "{c:?}");
    assert_eq!((b[0].0, b[0].1), (FaultTarget::CurrentA(FL), true));
    assert_eq!((b[1].0, b[1].1), (FaultTarget::CurrentA(FL), false));
    assert!((b[1].2 - 0.25).abs() < 2e-3, "{b:?}");
    let yaw_reported = c.iter().any(|c| match c {
        EventChange::Began(e) | EventChange::Ended(e) => {
            e.fault == HighLevelFault::Target(FaultTarget::YawRate)
        }
    });
    assert!(!yaw_reported, "{c:?}");
    // Nor does the absorbed event leave a torque event behind once everything has cleared.
    assert!(
        !b.iter().any(|e| e.0 == FaultTarget::MotorTorque(FL)),
        "{b:?}"
    );
}

#[test]
fn a_vehicle_sensor_event_without_the_wheels_residuals_or_without_a_motor_fault_passes() {
    // r5 alone does not involve FL's wheel residuals: a yaw-rate sensor fault of its own.
    let r5 = other_event(FaultTarget::YawRate, 0b1_0000);
    let c = run_with(
        Fault::OffsetA(100.0),
        Some((0.25, 0.4)),
        DiagnoserConfig::default(),
        r5,
    );
    let b = began(&c);
    assert!(
        b.iter().any(|e| e.0 == FaultTarget::YawRate && !e.1),
        "{b:?}"
    );
    assert_eq!((b[0].0, b[0].1), (FaultTarget::CurrentA(FL), true));
    // No motor fault: the same pattern as above is the vehicle sensor's.
    let yaw = other_event(FaultTarget::YawRate, 0b1_0001);
    let c = run_with(
        Fault::None,
        Some((0.25, 0.4)),
        DiagnoserConfig::default(),
        yaw,
    );
    let b = began(&c);
    assert_eq!(b.len(), 1, "{c:?}");
    assert_eq!(b[0].0, FaultTarget::YawRate);
}

#[test]
fn high_level_flag_with_both_low_level_flags_isolates_the_position_sensor() {
    // Fixed threshold 25 A: above the fault-free 16 A, below the 0.1 rad fault's 32 A.
    let mut cfg = DiagnoserConfig::default();
    cfg.set("lowlevel.threshold.fixed_mode", 1.0).unwrap();
    cfg.set("lowlevel.threshold.fixed", 0.05).unwrap();
    let c = run(Fault::Theta(0.1), Some((0.3, 0.4)), cfg);
    let b = began(&c);
    assert_eq!(
        b.first().map(|e| (e.0, e.1)),
        Some((FaultTarget::Position(FL), true)),
        "{b:?}"
    );
    assert_eq!(
        b.last().map(|e| (e.0, e.1)),
        Some((FaultTarget::Position(FL), false)),
        "{b:?}"
    );
}

#[test]
fn high_level_flag_without_low_level_flag_is_the_torque_fault() {
    let c = run(Fault::None, Some((0.2, 0.3)), DiagnoserConfig::default());
    let b = began(&c);
    assert_eq!(b.len(), 1, "{c:?}");
    assert_eq!((b[0].0, b[0].1), (FaultTarget::MotorTorque(FL), false));
    let ended: Vec<_> = c
        .iter()
        .filter_map(|c| match c {
            EventChange::Ended(e) => e.cleared_at,
            EventChange::Began(_) => None,
        })
        .collect();
    assert_eq!(ended.len(), 1);
    assert!((ended[0] - 0.3).abs() < 2e-3);
}

#[test]
fn vehicle_sensor_events_pass_and_names_follow_the_layout() {
    let mut d = Diagnoser::new_bench(AC6.model(), DiagnoserConfig::default(), H).unwrap();
    assert!(d.is_bench());
    let e = Event {
        fault: HighLevelFault::Target(FaultTarget::YawRate),
        ..h_event(1.0)
    };
    let ch = [EventChange::Began(e)];
    let out = d.apply_high_level(1.0, ch.iter());
    assert_eq!(out.changes.iter().next(), Some(&ch[0]));
    let mask = 0b1 | crate::lowlevel::r13_bit(0) | crate::lowlevel::r14_bit(3);
    let names: Vec<_> = residual_names(mask, false).collect();
    assert_eq!(names, ["r1", "r13.fl", "r14.rr"]);
    let names: Vec<_> = residual_names(crate::lowlevel::r14_bit(0), true).collect();
    assert_eq!(names, ["r14.bench"]);
    let mut c = DiagnoserConfig::default();
    c.set("lowlevel.threshold.c0", 0.02).unwrap();
    c.set("filter.tc", 0.03).unwrap();
    assert_eq!(
        c.set("lowlevel.nope", 1.0).unwrap_err().key(),
        "lowlevel.nope"
    );
}

#[test]
fn bench_events_are_tolerable() {
    let mut d = Diagnoser::new_bench(AC6.model(), DiagnoserConfig::default(), H).unwrap();
    let mut bench = Bench::new(AC6, 5);
    let mut got = Vec::new();
    for k in 0..8000usize {
        let t = k as f64 * H;
        let f = if t > 0.15 {
            Fault::GainB(2.0)
        } else {
            Fault::None
        };
        let s = bench.step(t, if t < 0.02 { 0.0 } else { 300.0 }, 150.0, f);
        for c in d.step_motor(MotorId::Bench, &s).changes.iter() {
            if let EventChange::Began(e) = c {
                got.push((e.fault, e.tolerable));
            }
        }
    }
    assert_eq!(got, [(FaultTarget::CurrentB(MotorId::Bench), true)]);
}

#[test]
fn high_level_lag_after_a_sensor_fault_is_not_a_second_fault() {
    // The sensor event clears near 0.40 s; H_FL stays to 0.48 s, within the grace
    // (2 × 0.3 s): no motor.fl.torque event.
    let c = run(
        Fault::OffsetA(100.0),
        Some((0.2, 0.48)),
        DiagnoserConfig::default(),
    );
    let b = began(&c);
    assert!(
        !b.iter().any(|e| e.0 == FaultTarget::MotorTorque(FL)),
        "{b:?}"
    );
    assert_eq!(
        b.last().map(|e| (e.0, e.1)),
        Some((FaultTarget::CurrentA(FL), false))
    );
}

#[test]
fn a_low_level_run_elsewhere_and_integrated_gives_the_decisions_of_step_motor() {
    for (fault, h) in [
        (Fault::OffsetA(100.0), Some((0.2, 0.3))),
        (Fault::GainB(2.0), None),
        (Fault::Theta(0.1), Some((0.18, 0.45))),
        (Fault::None, Some((0.2, 0.3))),
    ] {
        let mk = || {
            Diagnoser::new_vehicle(
                crate::vehicle::VehicleModelParams::default(),
                AC6.model(),
                DiagnoserConfig::default(),
                1e-3,
                H,
            )
            .unwrap()
        };
        let (mut whole, mut split) = (mk(), mk());
        let mut low = split.low_level(FL).clone();
        let mut bench = Bench::new(AC6, 3);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        let mut h_on = false;
        let mut integrated_steps = 0;
        for k in 0..10_000usize {
            let t = k as f64 * H;
            let f = fault_window(fault, t);
            let s = bench.step(t, if t < 0.02 { 0.0 } else { 300.0 }, 150.0, f);
            let one = *whole.step_motor(FL, &s);
            let other = *low.step(&s);
            assert_eq!(one.flags, other.flags, "t = {t}");
            if !other.changes.is_empty() {
                split.integrate_low_level(FL, t, &other.changes);
                integrated_steps += 1;
            }
            if k % 20 == 19 {
                let ch = high_level_changes(t, h, &mut h_on, &h_event);
                a.extend(whole.apply_high_level(t, ch.iter()).changes.iter().copied());
                b.extend(split.apply_high_level(t, ch.iter()).changes.iter().copied());
            }
        }
        if !matches!(fault, Fault::None) {
            assert!(integrated_steps > 0 && !a.is_empty(), "{fault:?}: no event");
        }
        assert_eq!(a, b, "{fault:?}");
    }
}
