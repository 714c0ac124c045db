use super::*;
use crate::preset::{PresetKind, load};
use wheeldiag_core::FaultKind;

fn params() -> SensorParams {
    load(PresetKind::Sensors, "production").unwrap()
}

fn fault(target: FaultTarget, kind: FaultKind, value: f64) -> FaultSpec {
    FaultSpec {
        target,
        kind,
        value,
        start: 0.3,
        end: Some(0.6),
        line: 1,
    }
}

fn truth(t: f64) -> VehicleTruth {
    VehicleTruth {
        ax: 0.5 + t,
        ay: -0.2 + 0.5 * t,
        yaw_rate: 0.01 + 0.1 * t,
        vx: 10.0 + t,
        steer: 0.01 * t,
        omega: [30.0 + t, 31.0 + t, 32.0 + t, 33.0 + t],
    }
}

/// The value of `target` in a vehicle sample.
fn pick(s: &VehicleSample, target: FaultTarget) -> f64 {
    match target {
        FaultTarget::Ax => s.ax,
        FaultTarget::Ay => s.ay,
        FaultTarget::YawRate => s.yaw_rate,
        FaultTarget::Vx => s.vx,
        FaultTarget::VxGps => s.vx_gps,
        FaultTarget::Steer => s.steer,
        FaultTarget::WheelSpeed(w) => s.omega[w.index()],
        _ => unreachable!(),
    }
}

const VEHICLE_SENSOR_TARGETS: [FaultTarget; 10] = [
    FaultTarget::Ax,
    FaultTarget::Ay,
    FaultTarget::YawRate,
    FaultTarget::Vx,
    FaultTarget::VxGps,
    FaultTarget::Steer,
    FaultTarget::WheelSpeed(Wheel::Fl),
    FaultTarget::WheelSpeed(Wheel::Fr),
    FaultTarget::WheelSpeed(Wheel::Rl),
    FaultTarget::WheelSpeed(Wheel::Rr),
];

/// Runs healthy and faulty ideal sensors side by side for 1 s at 1 kHz (GPS 10 Hz).
fn pairs(f: &FaultSpec) -> Vec<(f64, f64, f64)> {
    let p = params();
    let mut healthy = VehicleSensors::new(&p, &[], 0, false, 1000.0, 10.0);
    let mut faulty = VehicleSensors::new(&p, std::slice::from_ref(f), 0, false, 1000.0, 10.0);
    (0..1000)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let h = healthy.sample(t, &truth(t), [0.0; 4]);
            let y = faulty.sample(t, &truth(t), [0.0; 4]);
            // Every other channel is untouched.
            for other in VEHICLE_SENSOR_TARGETS.iter().filter(|o| **o != f.target) {
                let (a, b) = (pick(&h, *other), pick(&y, *other));
                assert!(
                    a == b || (a.is_nan() && b.is_nan()),
                    "{other} changed by a fault on {}",
                    f.target
                );
            }
            (t, pick(&h, f.target), pick(&y, f.target))
        })
        .collect()
}

#[test]
fn every_fault_kind_on_every_vehicle_sensor_changes_the_measured_signal_as_specified() {
    for target in VEHICLE_SENSOR_TARGETS {
        for kind in FaultKind::ALL {
            let f = fault(target, kind, 0.7);
            let rows = pairs(&f);
            let mut stuck_at = None;
            for (t, h, y) in rows {
                let on = f.active(t);
                if !on {
                    assert!(
                        y == h || (y.is_nan() && h.is_nan()),
                        "{target} {kind} t={t}: {y} vs {h}"
                    );
                    continue;
                }
                match kind {
                    FaultKind::Offset => {
                        assert!((y - (h + 0.7)).abs() < 1e-12, "{target} offset t={t}")
                    }
                    FaultKind::Gain => assert!((y - h * 0.7).abs() < 1e-12, "{target} gain t={t}"),
                    FaultKind::Drift => {
                        assert!(
                            (y - (h + 0.7 * (t - 0.3))).abs() < 1e-9,
                            "{target} drift t={t}"
                        )
                    }
                    FaultKind::Stuck => {
                        let s = *stuck_at.get_or_insert(h);
                        assert_eq!(y, s, "{target} stuck t={t}");
                    }
                    FaultKind::Noise => assert!(y.is_finite() && y != h, "{target} noise t={t}"),
                    FaultKind::Dropout => assert!(y.is_nan(), "{target} dropout t={t}"),
                }
            }
        }
    }
}

#[test]
fn gps_is_held_between_fixes_and_empty_before_the_first() {
    let p = params();
    let mut s = VehicleSensors::new(&p, &[], 0, true, 1000.0, 10.0);
    let delay = (p.gps_latency * 1000.0).round() as usize;
    let mut values = Vec::new();
    for k in 0..400 {
        let t = k as f64 * 1e-3;
        values.push(s.sample(t, &truth(t), [0.0; 4]).vx_gps);
    }
    assert!(values[..delay].iter().all(|v| v.is_nan()));
    assert!(values[delay..].iter().all(|v| v.is_finite()));
    // Held: the value only changes at fix arrivals, every 100 samples.
    for k in delay + 1..400 {
        if (k - delay) % 100 != 0 {
            assert_eq!(values[k], values[k - 1], "k={k}");
        }
    }
    // The fix that arrives at `delay` was measured at t = 0: about vx(0) = 10 m/s.
    assert!((values[delay] - 10.0).abs() < 0.3, "{}", values[delay]);
}

#[test]
fn noisy_sensors_have_the_documented_spread() {
    let p = params();
    let mut s = VehicleSensors::new(&p, &[], 42, true, 1000.0, 10.0);
    let tr = VehicleTruth {
        ax: 1.0,
        ..Default::default()
    };
    let xs: Vec<f64> = (0..20_000)
        .map(|k| s.sample(k as f64 * 1e-3, &tr, [0.0; 4]).ax)
        .collect();
    let mean = xs.iter().sum::<f64>() / xs.len() as f64;
    let std = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64).sqrt();
    // std = sqrt(noise^2 + LSB^2/12); the mean carries the run's bias.
    let want = (p.ax_noise_std.powi(2) + p.accel_resolution.powi(2) / 12.0).sqrt();
    assert!((std - want).abs() < 0.05 * want, "{std} vs {want}");
    assert!((mean - 1.0).abs() < 4.0 * p.ax_bias_std, "{mean}");
}

#[test]
fn every_fault_kind_on_every_motor_sensor_changes_the_measured_signal_as_specified() {
    let p = params();
    let motor = MotorId::Wheel(Wheel::Rl);
    for make in [
        FaultTarget::CurrentA,
        FaultTarget::CurrentB,
        FaultTarget::Position,
    ] {
        let target = make(motor);
        for kind in FaultKind::ALL {
            let f = fault(target, kind, 0.7);
            let mut healthy = MotorSensors::new(&p, &[], 0, false, motor, 600.0);
            let mut faulty =
                MotorSensors::new(&p, std::slice::from_ref(&f), 0, false, motor, 600.0);
            let mut stuck_at = None;
            for k in 0..20_000 {
                let t = k as f64 * 5e-5;
                let th = 40.0 * t;
                let (ia, ib) = (100.0 * th.cos(), 100.0 * (th - 2.0944).cos());
                let h = healthy.sample(t, ia, ib, th, 10.0);
                let y = faulty.sample(t, ia, ib, th, 10.0);
                assert_eq!(h.omega_r, y.omega_r);
                let (hv, yv, others) = match target {
                    FaultTarget::CurrentA(_) => (h.ia, y.ia, [(h.ib, y.ib), (h.theta, y.theta)]),
                    FaultTarget::CurrentB(_) => (h.ib, y.ib, [(h.ia, y.ia), (h.theta, y.theta)]),
                    _ => (h.theta, y.theta, [(h.ia, y.ia), (h.ib, y.ib)]),
                };
                for (a, b) in others {
                    assert_eq!(a, b, "{target} {kind}: another channel changed");
                }
                let is_angle = matches!(target, FaultTarget::Position(_));
                let want = |x: f64| if is_angle { wrap_2pi(x) } else { x };
                if !f.active(t) {
                    assert_eq!(yv, hv, "{target} {kind} t={t}");
                    continue;
                }
                let close = |a: f64, b: f64| {
                    (a - b).abs() < 1e-9
                        || (is_angle && (a - b).abs() > core::f64::consts::TAU - 1e-9)
                };
                match kind {
                    FaultKind::Offset => assert!(close(yv, want(hv + 0.7)), "{target} offset"),
                    FaultKind::Gain => assert!(close(yv, want(hv * 0.7)), "{target} gain"),
                    FaultKind::Drift => {
                        assert!(close(yv, want(hv + 0.7 * (t - 0.3))), "{target} drift")
                    }
                    FaultKind::Stuck => {
                        assert_eq!(yv, *stuck_at.get_or_insert(hv), "{target} stuck")
                    }
                    FaultKind::Noise => assert!(yv.is_finite()),
                    FaultKind::Dropout => assert!(yv.is_nan(), "{target} dropout"),
                }
            }
        }
    }
}

#[test]
fn current_sensors_quantise_to_the_adc_lsb() {
    let p = params();
    let mut s = MotorSensors::new(&p, &[], 1, true, MotorId::Bench, 600.0);
    let lsb = 2.0 * p.current_range_factor * 600.0 / 4096.0;
    for k in 0..100 {
        let r = s.sample(k as f64 * 5e-5, 123.4, -50.0, 1.0, 0.0);
        let steps = r.ia / lsb;
        assert!((steps - steps.round()).abs() < 1e-6, "{}", r.ia);
    }
}
