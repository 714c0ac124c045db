//! The whole test bench in closed loop: scenario file -> plant, drives, sensors, faults, driver.
//! Physics checked against hand calculations; every run finite.

use std::ops::ControlFlow;
use wheeldiag_core::{MotorId, MotorSample, VehicleSample, Wheel};
use wheeldiag_sim::run::{MotorTrace, Observer, VehicleTrace, run};
use wheeldiag_sim::scenario::parse;
use wheeldiag_sim::setup::Setup;
use wheeldiag_sim::vehicle::GRAVITY;

#[derive(Default)]
struct Keep {
    vehicle: Vec<(VehicleSample, VehicleTrace)>,
    motors: [Vec<(MotorSample, MotorTrace)>; 4],
    keep_motor_every: usize,
    motor_count: usize,
}

impl Observer for Keep {
    fn vehicle(&mut self, s: &VehicleSample, t: &VehicleTrace) -> ControlFlow<()> {
        self.vehicle.push((*s, *t));
        ControlFlow::Continue(())
    }
    fn motor(&mut self, m: MotorId, s: &MotorSample, t: &MotorTrace) -> ControlFlow<()> {
        self.motor_count += 1;
        if self.keep_motor_every > 0 && self.motor_count % self.keep_motor_every == 0 {
            self.motors[m.index()].push((*s, *t));
        }
        ControlFlow::Continue(())
    }
}

fn simulate(text: &str, keep_motor_every: usize) -> (Setup, Keep) {
    let scenario = parse(text).unwrap();
    let setup = Setup::of(&scenario).unwrap();
    let mut keep = Keep {
        keep_motor_every,
        ..Default::default()
    };
    let summary = run(&scenario, &setup, &mut keep).unwrap();
    assert!(!summary.stopped);
    (setup, keep)
}

fn all_finite(k: &Keep) {
    for (s, t) in &k.vehicle {
        let st = &t.state;
        let xs = [
            st.vx,
            st.vy,
            st.yaw_rate,
            st.ax,
            st.ay,
            s.ax,
            s.ay,
            s.vx,
            s.torque_cmd[0],
        ];
        assert!(xs.iter().all(|x| x.is_finite()), "t={}: {xs:?}", s.t);
        assert!(
            st.omega
                .iter()
                .chain(&st.fz)
                .chain(&st.fx)
                .all(|x| x.is_finite())
        );
    }
}

#[test]
fn standstill_start_accelerates_as_the_hand_calculation_says() {
    let (setup, k) = simulate(
        "name = \"s\"\nduration = 3.0\n[sensors]\nnoise = false\n[driver]\nthrottle = 0.5\n",
        0,
    );
    all_finite(&k);
    let v = &setup.vehicle;
    // Speed never decreases on the way.
    let speeds: Vec<f64> = k.vehicle.iter().map(|(_, t)| t.state.vx).collect();
    assert!(speeds.windows(2).all(|w| w[1] >= w[0] - 1e-9));
    // Mean acceleration over 1..3 s against F = 4 T / r - road load, m_eff = m + 4 I / r^2.
    let at = |t: f64| k.vehicle[(t * 1000.0) as usize].1;
    let torque: f64 = k.vehicle[1500..2999]
        .iter()
        .map(|(_, t)| t.torque_delivered.iter().sum::<f64>())
        .sum::<f64>()
        / 1499.0;
    let vm = 0.5 * (at(1.0).state.vx + at(2.999).state.vx);
    let drag = 0.5 * v.air_density * v.drag_coefficient * v.frontal_area * vm * vm;
    let roll = v.rolling_resistance * v.mass * GRAVITY;
    let spin = v.wheel_inertia + setup.motor.j;
    let m_eff = v.mass + 4.0 * spin / (v.wheel_radius * v.wheel_radius);
    let want = (torque / v.wheel_radius - drag - roll) / m_eff;
    let got = (at(2.999).state.vx - at(1.0).state.vx) / 1.999;
    assert!((got - want).abs() < 0.03 * want, "{got} vs {want}");
}

#[test]
fn regenerative_braking_stops_the_car_and_never_reverses_it() {
    let (_, k) = simulate(
        "name = \"r\"\nduration = 16.0\n[initial]\nvx = 13.9\n[driver]\nthrottle = -1.0\n",
        0,
    );
    all_finite(&k);
    let min_v = k
        .vehicle
        .iter()
        .map(|(_, t)| t.state.vx)
        .fold(f64::INFINITY, f64::min);
    assert!(min_v > -1e-3, "rolled backwards: {min_v}");
    let last = &k.vehicle.last().unwrap().1;
    assert!(last.state.vx < 0.05, "still moving: {}", last.state.vx);
    assert!(
        last.state.omega.iter().all(|w| *w > -0.01),
        "{:?}",
        last.state.omega
    );
    // Early on it brakes at the drives' limit: about 4 T_max / (r m_eff) ~ 1.6 m/s^2.
    let a0 = (k.vehicle[2000].1.state.vx - k.vehicle[1000].1.state.vx) / 1.0;
    assert!((-2.0..-1.2).contains(&a0), "{a0}");
}

#[test]
fn cruise_control_holds_150_kmh() {
    let (_, k) = simulate(
        "name = \"c\"\nduration = 8.0\n[initial]\nvx = 41.667\n[driver]\nspeed = 41.667\n",
        0,
    );
    all_finite(&k);
    for (s, t) in &k.vehicle[3000..] {
        assert!(
            (t.state.vx - 41.667).abs() < 0.3,
            "t={}: {}",
            s.t,
            t.state.vx
        );
    }
    // Torque balances drag and rolling resistance: positive and far below the limit.
    let tq = k.vehicle.last().unwrap().0.torque_cmd[0];
    assert!((40.0..120.0).contains(&tq), "{tq}");
}

#[test]
fn speed_control_follows_a_ramp_and_sine_steering_turns_the_car() {
    let (_, k) = simulate(
        "name = \"l\"\nduration = 8.0\n[initial]\nvx = 15.0\n[driver]\nspeed = [[0.0, 15.0], [6.0, 20.0]]\n\
         steer = { sine = { amplitude = 0.02, frequency = 0.5, start = 1.0 } }\n",
        0,
    );
    all_finite(&k);
    let v = k.vehicle.last().unwrap().1.state.vx;
    assert!((v - 20.0).abs() < 0.5, "{v}");
    let max_ay = k
        .vehicle
        .iter()
        .map(|(_, t)| t.state.ay.abs())
        .fold(0.0, f64::max);
    assert!(max_ay > 0.5, "{max_ay}");
    // The car turns left when steered left: yaw rate follows the steering sign with a lag.
    let steer_left = k.vehicle.iter().filter(|(_, t)| t.steer > 0.015).count();
    let yaw_left = k
        .vehicle
        .iter()
        .filter(|(_, t)| t.steer > 0.015 && t.state.yaw_rate > 0.0)
        .count();
    assert!(
        yaw_left as f64 > 0.8 * steer_left as f64,
        "{yaw_left}/{steer_left}"
    );
}

#[test]
fn a_torque_fault_acts_between_motor_and_wheel() {
    let (_, k) = simulate(
        "name = \"t\"\nduration = 3.0\n[initial]\nvx = 10.0\n[driver]\nthrottle = 0.4\n\
         [[fault]]\ntarget = \"motor.rr.torque\"\nkind = \"gain\"\nvalue = 0.7\nstart = 1.0\nend = 2.0\n",
        0,
    );
    let (rr, fl) = (Wheel::Rr.index(), Wheel::Fl.index());
    for (s, t) in &k.vehicle[200..] {
        let ratio = t.torque_delivered[rr] / t.torque_delivered[fl];
        // The trace's delivered torque is the last mechanical tick's, so allow one tick at edges.
        let edge = (s.t - 1.0).abs() < 2e-3 || (s.t - 2.0).abs() < 2e-3;
        if edge {
            continue;
        }
        let want = if (1.0..2.0).contains(&s.t) { 0.7 } else { 1.0 };
        assert!((ratio - want).abs() < 0.03, "t={}: {ratio}", s.t);
        // The command is what the driver asked for either way.
        assert_eq!(s.torque_cmd[rr], s.torque_cmd[fl]);
    }
}

#[test]
fn a_current_sensor_offset_changes_the_delivered_torque_through_the_controller() {
    let (_, k) = simulate(
        "name = \"o\"\nduration = 1.0\n[sensors]\nnoise = false\n[initial]\nvx = 10.0\n[driver]\nthrottle = 0.4\n\
         [[fault]]\ntarget = \"motor.fl.current_a\"\nkind = \"offset\"\nvalue = 50.0\nstart = 0.5\n",
        1,
    );
    let te = |m: usize, a: f64, b: f64| -> (f64, f64) {
        let xs: Vec<f64> = k.motors[m]
            .iter()
            .filter(|(s, _)| s.t >= a && s.t < b)
            .map(|(_, t)| t.drive.te)
            .collect();
        let min = xs.iter().cloned().fold(f64::INFINITY, f64::min);
        let max = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        (min, max)
    };
    let (lo, hi) = te(0, 0.2, 0.5);
    assert!(hi - lo < 2.0, "healthy ripple {lo}..{hi}");
    let (lo, hi) = te(0, 0.6, 1.0);
    assert!(hi - lo > 10.0, "faulty ripple {lo}..{hi}");
    let (lo, hi) = te(1, 0.6, 1.0);
    assert!(hi - lo < 2.0, "other motor {lo}..{hi}");
    // The logged sample carries the faulty measurement.
    let (s, t) = k.motors[0].iter().find(|(s, _)| s.t > 0.7).unwrap();
    assert!((s.ia - t.ia - 50.0).abs() < 1e-9);
}

#[test]
fn the_same_scenario_gives_the_same_samples() {
    let text =
        "name = \"d\"\nduration = 0.3\nseed = 9\n[initial]\nvx = 8.0\n[driver]\nthrottle = 0.3\n";
    let (_, a) = simulate(text, 7);
    let (_, b) = simulate(text, 7);
    assert_eq!(a.vehicle.len(), b.vehicle.len());
    for (x, y) in a.vehicle.iter().zip(&b.vehicle) {
        assert_eq!(format!("{:?}", x.0), format!("{:?}", y.0));
    }
    for m in 0..4 {
        for (x, y) in a.motors[m].iter().zip(&b.motors[m]) {
            assert_eq!(format!("{:?}", x.0), format!("{:?}", y.0));
        }
    }
}

#[test]
fn bench_torque_and_speed_control_follow_their_references() {
    let (setup, k) = simulate(
        include_str!("../../../scenarios/paper/fig9-ac6-torque-control.toml"),
        1,
    );
    let m = &k.motors[0];
    // Before the first fault (0.2..0.5 s) the torque is the reference, less the plant's
    // weaker magnet (phi_m_plant_factor): within 4 %.
    let te: Vec<f64> = m
        .iter()
        .filter(|(s, _)| (0.2..0.5).contains(&s.t))
        .map(|(_, t)| t.drive.te)
        .collect();
    let mean = te.iter().sum::<f64>() / te.len() as f64;
    assert!((mean - 150.0).abs() < 0.04 * 150.0, "{mean}");
    assert!(
        m.iter()
            .all(|(s, t)| s.ia.is_finite() && t.drive.te.is_finite())
    );
    assert!(setup.motor.phi_m > 0.0);

    let (_, k) = simulate(
        include_str!("../../../scenarios/paper/fig15-lab-speed-control.toml"),
        1,
    );
    let m = &k.motors[0];
    let w: Vec<f64> = m
        .iter()
        .filter(|(s, _)| (0.3..0.5).contains(&s.t))
        .map(|(_, t)| t.omega_mech)
        .collect();
    let mean = w.iter().sum::<f64>() / w.len() as f64;
    assert!((mean - 200.0).abs() < 2.0, "{mean}");
}
