//! Whole-diagnoser tests on synthetic data generated with the diagnoser's own models (so that a
//! fault-free run is consistent and every residual must stay near zero), with faults injected on
//! the sensor channels and on the delivered torque.

extern crate std;
use super::*;
use crate::id::{MotorId, Wheel};
use crate::residual::{R1_R4, R9_R12, bit};
use crate::vehicle::load::wheel_loads;
use crate::vehicle::wheel::rolling_resistance;
use crate::vehicle::{Bicycle, TanhTire};
use std::vec::Vec;

const DT: f64 = 1e-3;

#[derive(Clone, Copy)]
enum Fault {
    None,
    Offset(FaultTarget, f64),
    TorqueGain(Wheel, f64),
}

/// Straight-line drive with the diagnoser's own models: body `v̇ = ΣF_x / m`, wheels eq. (9),
/// tanh tires with `F_z` from eq. (8) at the current `a_x` (fixed point), 10 sub-steps per
/// sample. GPS fixes at 10 Hz, held.
struct StraightPlant {
    p: VehicleModelParams,
    tire: TanhTire,
    v: f64,
    omega: [f64; 4],
    ax: f64,
    gps: f64,
}

impl StraightPlant {
    fn new(p: VehicleModelParams, k_x: f64, v0: f64) -> Self {
        let tire = TanhTire {
            k_x,
            eps_x: p.eps_x,
            k_y: p.k_y,
            eps_y: p.eps_y,
        };
        StraightPlant {
            p,
            tire,
            v: v0,
            omega: [v0 / p.r_eff; 4],
            ax: 0.0,
            gps: f64::NAN,
        }
    }

    fn rates(&self, v: f64, omega: &[f64; 4], torque: &[f64; 4]) -> (f64, [f64; 4]) {
        let p = &self.p;
        let mut ax = self.ax;
        let mut fx = [0.0; 4];
        for _ in 0..6 {
            let fz = wheel_loads(p, ax, 0.0);
            for i in 0..4 {
                let kappa = (p.r_eff * omega[i] - v) / v;
                fx[i] = self.tire.fx(fz[i], kappa);
            }
            ax = fx.iter().sum::<f64>() / p.mass;
        }
        let fz = wheel_loads(p, ax, 0.0);
        let mut dw = [0.0; 4];
        for i in 0..4 {
            let m_rr = rolling_resistance(p.f_roll, fz[i], p.r_eff, omega[i]);
            dw[i] = (torque[i] - p.r_eff * fx[i] - m_rr) / p.i_w;
        }
        (ax, dw)
    }

    /// Advances one sample period with the delivered torques, returns the true sample.
    fn advance(&mut self, t: f64, cmd: [f64; 4], delivered: [f64; 4]) -> VehicleSample {
        let n = 10;
        let h = DT / n as f64;
        for _ in 0..n {
            // Heun (explicit trapezoidal) sub-steps.
            let (a1, w1) = self.rates(self.v, &self.omega, &delivered);
            let v2 = self.v + h * a1;
            let mut om2 = self.omega;
            for i in 0..4 {
                om2[i] += h * w1[i];
            }
            let (a2, w2) = self.rates(v2, &om2, &delivered);
            self.v += 0.5 * h * (a1 + a2);
            for i in 0..4 {
                self.omega[i] += 0.5 * h * (w1[i] + w2[i]);
            }
        }
        let (ax, _) = self.rates(self.v, &self.omega, &delivered);
        self.ax = ax;
        let k = libm::round(t / DT) as i64;
        if k % 100 == 0 {
            self.gps = self.v;
        }
        VehicleSample {
            t,
            ax,
            ay: 0.0,
            yaw_rate: 0.0,
            vx: self.v,
            vx_gps: self.gps,
            steer: 0.0,
            omega: self.omega,
            torque_cmd: cmd,
        }
    }
}

fn apply(s: &mut VehicleSample, f: Fault) {
    if let Fault::Offset(target, d) = f {
        match target {
            FaultTarget::Ax => s.ax += d,
            FaultTarget::Ay => s.ay += d,
            FaultTarget::YawRate => s.yaw_rate += d,
            FaultTarget::Vx => s.vx += d,
            FaultTarget::VxGps => s.vx_gps += d,
            FaultTarget::Steer => s.steer += d,
            FaultTarget::WheelSpeed(w) => s.omega[w.index()] += d,
            _ => unreachable!(),
        }
    }
}

struct Run {
    outputs: Vec<HighLevelOutput>,
    began: Vec<HighLevelEvent>,
    ended: Vec<HighLevelEvent>,
    plant_kx: f64,
}

/// Drives 5 s at constant torque `torque` from 6 m/s, fault active in [2.0, 3.0) s (the
/// residuals are evaluable from the recovery time, 1 s, on).
fn run_straight(torque: f64, plant_kx: f64, fault: Fault, config: HighLevelConfig) -> Run {
    let p = VehicleModelParams::default();
    let mut d = HighLevelDiagnoser::new(p, config, DT).unwrap();
    let mut plant = StraightPlant::new(p, plant_kx, 6.0);
    let mut run = Run {
        outputs: Vec::new(),
        began: Vec::new(),
        ended: Vec::new(),
        plant_kx,
    };
    for k in 0..5000 {
        let t = k as f64 * DT;
        let active = (2.0..3.0).contains(&t);
        let cmd = [torque; 4];
        let mut delivered = cmd;
        if let (true, Fault::TorqueGain(w, g)) = (active, fault) {
            delivered[w.index()] *= g;
        }
        let mut s = plant.advance(t, cmd, delivered);
        if active {
            apply(&mut s, fault);
        }
        let out = d.step(&s);
        for c in out.changes.iter() {
            match c {
                crate::isolation::EventChange::Began(e) => run.began.push(*e),
                crate::isolation::EventChange::Ended(e) => run.ended.push(*e),
            }
        }
        run.outputs.push(*out);
    }
    run
}

fn max_abs(run: &Run, j: usize, from: f64, to: f64) -> f64 {
    run.outputs
        .iter()
        .filter(|o| (from..to).contains(&o.t))
        .map(|o| o.values.r[j].abs())
        .fold(0.0, f64::max)
}

#[test]
fn fault_free_consistent_data_keeps_every_residual_near_zero() {
    // The residual forms alone: the rolling-radius calibration would turn the second-order
    // lag of the filtered slip ratio while accelerating (0.2 N of force) into an offset.
    let mut cfg = HighLevelConfig::default();
    cfg.set("radius.offset_tc", 0.0).unwrap();
    let run = run_straight(60.0, 1.0, Fault::None, cfg);
    assert!(run.began.is_empty(), "{:?}", run.began);
    for j in 0..COUNT {
        let m = max_abs(&run, j, 1.5, 5.0);
        // Far below the constant part of the threshold: the residual forms are consistent with
        // the model that generated the data (what is left is the sub-step discretisation).
        let c0 = cfg.thresholds[j].c0;
        assert!(m < 0.02 * c0, "r{} = {m} vs c0 {c0}", j + 1);
    }
    let last = run.outputs.last().unwrap();
    assert_eq!(last.values.evaluable, crate::residual::ALL);
    assert!((last.values.kx - 1.0).abs() < 1e-3, "{}", last.values.kx);
    assert!(last.values.kx_observable);
    assert_eq!(last.decision, Isolation::NoFault);
}

#[test]
fn kx_estimate_converges_to_the_true_tire_and_keeps_r1_r4_at_zero() {
    // r9-r12 in the paper's form: the nominal k_x (no calibration).
    let mut cfg = HighLevelConfig::default();
    cfg.set("kx.calibration_tc", 0.0).unwrap();
    let run = run_straight(80.0, 0.8, Fault::None, cfg);
    let last = run.outputs.last().unwrap();
    assert!(
        (last.values.kx - run.plant_kx).abs() < 2e-3,
        "{}",
        last.values.kx
    );
    for j in 0..4 {
        assert!(max_abs(&run, j, 1.5, 5.0) < 0.1, "r{}", j + 1);
    }
    // r9-r12 use the nominal k_x = 1 and see the model error: the force is underestimated...
    // no: the true tire is softer, so the plant runs a larger slip and the nominal model
    // overestimates F_x, hence r9-12 = −r ΔF / I_ω < 0.
    let r9 = last.values.r[8];
    let expected = -last.values.fx_nominal[0] * (1.0 - 0.8) * 0.32 / 1.3;
    assert!(
        (r9 - expected).abs() < 0.05 * expected.abs(),
        "{r9} vs {expected}"
    );
}

#[test]
fn calibrated_kx_takes_the_tire_model_error_out_of_r9_r12() {
    // The same softer tire with the default calibration of r9-r12's k_x: once the running
    // mean has seen the online k_x, r9-r12 lose the model error that the nominal k_x leaves.
    let run = run_straight(80.0, 0.8, Fault::None, HighLevelConfig::default());
    let last = run.outputs.last().unwrap();
    let nominal_error = last.values.fx_nominal[0] * (1.0 - 0.8) * 0.32 / 1.3;
    for j in 8..12 {
        let r = last.values.r[j];
        assert!(
            r.abs() < 0.05 * nominal_error.abs(),
            "r{} = {r} vs {nominal_error} uncalibrated",
            j + 1
        );
    }
    assert!(run.began.is_empty(), "{:?}", run.began);
}

#[test]
fn online_mass_takes_a_payload_out_of_the_wheel_residuals() {
    // The plant carries 12 % more than the model (payload: mass and sprung mass alike) and
    // accelerates at about 1 m/s². With the model's mass the loads, hence the rolling
    // resistance and eq. (11)'s force balance, are 12 % off in every wheel; the online mass
    // fit (eq. 9 summed against eq. 1) finds the plant's mass and takes that bias out.
    let model = VehicleModelParams::default();
    let plant_p = VehicleModelParams {
        mass: 1.12 * model.mass,
        sprung_mass: 1.12 * model.sprung_mass,
        ..model
    };
    let run = |mass_tc: f64| {
        let mut cfg = HighLevelConfig::default();
        cfg.set("radius.offset_tc", 0.0).unwrap();
        cfg.set("kx.calibration_tc", 0.0).unwrap();
        cfg.set("mass.tc", mass_tc).unwrap();
        let mut d = HighLevelDiagnoser::new(model, cfg, DT).unwrap();
        let mut plant = StraightPlant::new(plant_p, model.k_x, 12.0);
        let mut last = None;
        for k in 0..5000 {
            let s = plant.advance(k as f64 * DT, [180.0; 4], [180.0; 4]);
            last = Some(*d.step(&s));
        }
        (last.unwrap(), plant.ax)
    };
    let (fixed, ax) = run(0.0);
    let (learnt, _) = run(20.0);
    assert!(ax > 0.8, "excitation {ax} m/s²");
    assert_eq!(fixed.values.mass, model.mass);
    let m = learnt.values.mass;
    assert!(
        (m / plant_p.mass - 1.0).abs() < 0.02,
        "{m} kg vs {}",
        plant_p.mass
    );
    let worst = |o: &HighLevelOutput| {
        [0, 1, 2, 3, 8, 9, 10, 11]
            .iter()
            .map(|&j| o.values.r[j].abs())
            .fold(0.0, f64::max)
    };
    assert!(
        worst(&fixed) > 1.0,
        "the payload must bias r1-r4: {}",
        worst(&fixed)
    );
    assert!(
        worst(&learnt) < 0.25 * worst(&fixed),
        "{} with the online mass against {} without",
        worst(&learnt),
        worst(&fixed)
    );
    assert!(learnt.thresholds[0] > 0.0 && worst(&learnt) < learnt.thresholds[0]);
}

#[test]
fn drive_friction_is_taken_off_the_commanded_torque() {
    // The plant's drives deliver T_m − F ω (F = 0.05 N m s/rad, 2.5 N m at 50 rad/s): the
    // model that knows F keeps r1-r4 and r9-r12 at zero; without it they read F ω / I_ω.
    let f = 0.05;
    for model_f in [f, 0.0] {
        let p = VehicleModelParams {
            drive_friction: model_f,
            ..VehicleModelParams::default()
        };
        let mut cfg = HighLevelConfig::default();
        cfg.set("radius.offset_tc", 0.0).unwrap();
        cfg.set("kx.calibration_tc", 0.0).unwrap();
        // The online mass would take a common torque loss for a heavier car (an effective
        // mass); off, so that the residuals show the friction itself.
        cfg.set("mass.tc", 0.0).unwrap();
        let mut d = HighLevelDiagnoser::new(p, cfg, DT).unwrap();
        let mut plant = StraightPlant::new(VehicleModelParams::default(), 1.0, 15.0);
        let mut omega = [15.0 / p.r_eff; 4];
        let mut last = None;
        for k in 0..4000 {
            let cmd = [40.0; 4];
            let delivered = [0, 1, 2, 3].map(|i| cmd[i] - f * omega[i]);
            let s = plant.advance(k as f64 * DT, cmd, delivered);
            omega = s.omega;
            last = Some(*d.step(&s));
        }
        let last = last.unwrap();
        let expected = if model_f > 0.0 {
            0.0
        } else {
            f * omega[0] / p.i_w
        };
        assert!(expected == 0.0 || expected > 1.0, "{expected}");
        for j in [0, 1, 2, 3, 8, 9, 10, 11] {
            let r = last.values.r[j];
            assert!(
                (r - expected).abs() < 0.05 * expected.max(1.0),
                "model F = {model_f}: r{} = {r}, expected {expected}",
                j + 1
            );
        }
    }
}

#[test]
fn kx_holds_while_coasting() {
    let run = run_straight(0.0, 0.8, Fault::None, HighLevelConfig::default());
    // No drive slip beyond the rolling-resistance slip: never observable, stays nominal.
    assert!(run.outputs.iter().all(|o| !o.values.kx_observable));
    assert_eq!(run.outputs.last().unwrap().values.kx, 1.0);
}

fn expect_isolated(fault: Fault, target: FaultTarget, moved: u16) {
    let run = run_straight(60.0, 1.0, fault, HighLevelConfig::default());
    // The residuals of the signature move under the fault.
    for j in 0..COUNT {
        if moved & (1 << j) != 0 {
            let before = max_abs(&run, j, 1.5, 2.0);
            let during = max_abs(&run, j, 2.0, 3.0);
            assert!(
                during > 10.0 * before.max(1e-6),
                "{target}: r{} {before} -> {during}",
                j + 1
            );
        }
    }
    let first = run
        .began
        .first()
        .unwrap_or_else(|| panic!("{target}: no event"));
    assert_eq!(
        first.fault,
        HighLevelFault::Target(target),
        "{target}: {:?}",
        run.began
    );
    assert!(
        (2.0..2.5).contains(&first.detected_at),
        "{target}: {}",
        first.detected_at
    );
    // Every event the fault causes names it, and all are cleared after the fault ends.
    assert!(
        run.began.iter().all(|e| e.fault == first.fault),
        "{target}: {:?}",
        run.began
    );
    let cleared = run
        .ended
        .iter()
        .find(|e| e.detected_at == first.detected_at);
    let c = cleared.and_then(|e| e.cleared_at).unwrap_or_else(|| {
        let tail: Vec<(f64, u16, f64)> = run
            .outputs
            .iter()
            .filter(|o| o.t > 2.9 && (o.t * 1000.0) as i64 % 50 == 0)
            .map(|o| (o.t, o.over, o.values.kx))
            .collect();
        panic!("{target} not cleared: {tail:?}")
    });
    // The 0.2 s input filter and the k_x memory (0.3 s) let an accelerometer offset that drove
    // k_x into its clamp fade over about a second, plus the heal time.
    assert!((3.0..4.5).contains(&c), "{target}: cleared at {c}");
}

#[test]
fn injected_sensor_offsets_are_isolated_and_healed() {
    use FaultTarget::*;
    let cases = [
        (Ax, 2.0, R1_R4 | bit(6) | R9_R12),
        (Ay, 9.80665, R1_R4 | bit(7) | R9_R12),
        (YawRate, 0.05, R1_R4 | bit(5) | bit(7) | R9_R12),
        (VxGps, 0.5, bit(8)),
        (Steer, 0.02, bit(5) | bit(7)),
        (WheelSpeed(Wheel::Fl), 1.0 / 3.6 / 0.32, R1_R4 | bit(9)),
        (WheelSpeed(Wheel::Rr), -1.0 / 3.6 / 0.32, R1_R4 | bit(12)),
    ];
    for (target, d, moved) in cases {
        expect_isolated(Fault::Offset(target, d), target, moved);
    }
}

#[test]
fn a_speed_offset_is_isolated() {
    // v_x enters every residual; a 0.5 m/s offset moves the slip-based ones, r8, and r5-r7 only
    // through the bicycle model's speed (nothing while driving straight), so the pattern is
    // partial and the v_x column is the only one containing r1-r4, r8 and r9-r12.
    let run = run_straight(
        60.0,
        1.0,
        Fault::Offset(FaultTarget::Vx, 0.5),
        HighLevelConfig::default(),
    );
    let first = run.began.first().unwrap();
    assert_eq!(
        first.fault,
        HighLevelFault::Target(FaultTarget::Vx),
        "{:?}",
        run.began
    );
}

#[test]
fn a_drive_torque_loss_is_isolated_as_the_motor_not_the_wheel_speed() {
    let rr = Wheel::Rr;
    let target = FaultTarget::MotorTorque(MotorId::Wheel(rr));
    // 30 % torque loss of the paper, at 100 N·m: 30 N·m / 1.3 kg m² = 23 rad/s².
    let run = run_straight(
        100.0,
        1.0,
        Fault::TorqueGain(rr, 0.7),
        HighLevelConfig::default(),
    );
    let first = run.began.first().unwrap();
    assert_eq!(
        first.fault,
        HighLevelFault::Target(target),
        "{:?}",
        run.began
    );
    assert_eq!(
        first.residuals & u32::from(bit(4) | bit(12)),
        u32::from(bit(4) | bit(12))
    );
    let during = run
        .outputs
        .iter()
        .find(|o| (2.9..2.901).contains(&o.t))
        .unwrap();
    assert!(
        (during.values.r[3] - 30.0 / 1.3).abs() < 1.5,
        "{}",
        during.values.r[3]
    );
    assert_eq!(during.over & !(bit(4) | bit(12)), 0);
    assert!(
        run.ended
            .iter()
            .any(|e| e.fault == first.fault && e.cleared_at.is_some())
    );
}

#[test]
fn a_single_sample_spike_raises_no_event() {
    let p = VehicleModelParams::default();
    let mut d = HighLevelDiagnoser::new(p, HighLevelConfig::default(), DT).unwrap();
    let mut plant = StraightPlant::new(p, 1.0, 6.0);
    for k in 0..2000 {
        let t = k as f64 * DT;
        let mut s = plant.advance(t, [60.0; 4], [60.0; 4]);
        if k == 1000 {
            s.ax += 30.0;
            s.omega[1] += 5.0;
            s.vx_gps += 3.0;
        }
        let out = d.step(&s);
        assert!(out.changes.is_empty(), "{t}: {:?}", out.changes);
    }
}

#[test]
fn missing_samples_shorter_than_the_fail_time_never_give_nan_and_never_raise_or_heal() {
    let p = VehicleModelParams::default();
    let mut d = HighLevelDiagnoser::new(p, HighLevelConfig::default(), DT).unwrap();
    let mut plant = StraightPlant::new(p, 1.0, 6.0);
    let mut seed = 7u64;
    for k in 0..5000 {
        let t = k as f64 * DT;
        let mut s = plant.advance(t, [60.0; 4], [60.0; 4]);
        // Channel dropouts of random length on a random channel from 0.5 s on.
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        if t > 0.5 && (seed >> 60) < 3 {
            let c = (seed >> 32) % 14;
            let v = match c {
                0 => &mut s.ax,
                1 => &mut s.ay,
                2 => &mut s.yaw_rate,
                3 => &mut s.vx,
                4 => &mut s.vx_gps,
                5 => &mut s.steer,
                6..=9 => &mut s.omega[(c - 6) as usize],
                _ => &mut s.torque_cmd[(c - 10) as usize],
            };
            *v = if seed & 1 == 0 {
                f64::NAN
            } else {
                f64::INFINITY
            };
        }
        // Shorter than `debounce.fail_time` (0.2 s): a longer one is a lost signal (below).
        if (2.0..2.15).contains(&t) {
            s = VehicleSample::missing(t);
        }
        let out = d.step(&s);
        let v = &out.values;
        let all =
            v.r.iter()
                .chain(&out.thresholds)
                .chain(&v.fx)
                .chain(&v.fz)
                .chain(&v.kappa);
        for x in all.chain([&v.kx, &v.vy_est, &v.yaw_rate_est]) {
            assert!(x.is_finite(), "{t}");
        }
        assert!(out.changes.is_empty(), "{t}: {:?}", out.changes);
        if (2.0..2.15).contains(&t) {
            assert_eq!(
                (out.valid, out.usable, out.values.evaluable, out.over),
                (0, 0, 0, 0)
            );
        }
    }
}

/// Events (target, detected, cleared) of a straight drive where `lose` blanks channels.
fn lost_signal_events(
    lose: impl Fn(f64, &mut VehicleSample),
) -> Vec<(HighLevelFault, f64, Option<f64>)> {
    let p = VehicleModelParams::default();
    let mut d = HighLevelDiagnoser::new(p, HighLevelConfig::default(), DT).unwrap();
    let mut plant = StraightPlant::new(p, 1.0, 6.0);
    let mut events = Vec::new();
    for k in 0..4000 {
        let t = k as f64 * DT;
        let mut s = plant.advance(t, [60.0; 4], [60.0; 4]);
        lose(t, &mut s);
        for c in d.step(&s).changes.iter() {
            match c {
                crate::isolation::EventChange::Began(e) => {
                    events.push((e.fault, e.detected_at, None))
                }
                crate::isolation::EventChange::Ended(e) => {
                    if let Some(x) = events.iter_mut().rev().find(|x| x.0 == e.fault) {
                        x.2 = e.cleared_at;
                    }
                }
            }
        }
    }
    events
}

#[test]
fn a_lost_signal_raises_an_event_on_its_own_sensor_and_heals_when_it_returns() {
    let events = lost_signal_events(|t, s| {
        if (1.5..2.5).contains(&t) {
            s.yaw_rate = f64::NAN;
        }
    });
    assert_eq!(events.len(), 1, "{events:?}");
    let (f, at, cleared) = events[0];
    assert_eq!(f, HighLevelFault::Target(FaultTarget::YawRate));
    // Raised after the lost-signal and fail times, cleared after the recovery and heal times.
    let expected = 1.5 + LOST_SIGNAL_TIME + HighLevelConfig::default().debounce.fail_time;
    assert!((at - expected).abs() < 0.01, "{at} vs {expected}");
    let c = HighLevelConfig::default();
    let cleared = cleared.expect("healed");
    let heal = 2.5 + c.recovery_time + c.debounce.heal_time;
    assert!((cleared - heal).abs() < 0.05, "{cleared} vs {heal}");

    let wheel = lost_signal_events(|t, s| {
        if t >= 2.0 {
            s.omega[3] = f64::NAN;
        }
    });
    assert_eq!(wheel.len(), 1, "{wheel:?}");
    assert_eq!(
        wheel[0].0,
        HighLevelFault::Target(FaultTarget::WheelSpeed(Wheel::Rr))
    );
}

#[test]
fn a_channel_that_never_delivered_is_unavailable_not_failed() {
    // A GPS without a fix, and torque commands that are not logged: no event.
    let events = lost_signal_events(|_, s| {
        s.vx_gps = f64::NAN;
        s.torque_cmd[0] = f64::NAN;
    });
    assert!(events.is_empty(), "{events:?}");
    // A lost torque command is not a sensor fault either.
    let cmd = lost_signal_events(|t, s| {
        if t >= 2.0 {
            s.torque_cmd[1] = f64::NAN;
        }
    });
    assert!(cmd.is_empty(), "{cmd:?}");
}

#[test]
fn a_confirmed_fault_is_held_not_healed_during_a_dropout() {
    let p = VehicleModelParams::default();
    let mut d = HighLevelDiagnoser::new(p, HighLevelConfig::default(), DT).unwrap();
    let mut plant = StraightPlant::new(p, 1.0, 6.0);
    let mut ended = 0;
    for k in 0..5000 {
        let t = k as f64 * DT;
        let mut s = plant.advance(t, [60.0; 4], [60.0; 4]);
        if t >= 1.0 {
            s.vx_gps += 1.0;
        }
        if t >= 1.5 {
            s.vx_gps = f64::NAN;
        }
        let out = d.step(&s);
        ended += out
            .changes
            .iter()
            .filter(|c| matches!(c, crate::isolation::EventChange::Ended(_)))
            .count();
    }
    assert_eq!(ended, 0);
    let active: Vec<_> = d.active_events().collect();
    assert_eq!(active.len(), 1);
    assert_eq!(active[0].fault, HighLevelFault::Target(FaultTarget::VxGps));
}

#[test]
fn standstill_is_finite_and_silent() {
    let mut d = HighLevelDiagnoser::new(
        VehicleModelParams::default(),
        HighLevelConfig::default(),
        DT,
    )
    .unwrap();
    for k in 0..2000 {
        let s = VehicleSample {
            t: k as f64 * DT,
            ax: 0.0,
            ay: 0.0,
            yaw_rate: 0.0,
            vx: 0.0,
            vx_gps: 0.0,
            steer: 0.3,
            omega: [0.0; 4],
            torque_cmd: [200.0, 0.0, 0.0, 0.0],
        };
        let out = d.step(&s);
        assert!(out.values.r.iter().all(|r| r.is_finite()));
        assert_eq!(out.values.evaluable & crate::residual::SPEED_GATED, 0);
        assert!(out.changes.is_empty());
    }
}

/// Lateral data from eq. (20) itself at constant speed and zero drive torque: the measurements
/// a perfect single-track vehicle would give (`a_y = v̇_y + ψ̇ v_x`, `a_x = −ψ̇ v_y`).
#[test]
fn steering_manoeuvre_keeps_r5_r7_at_zero_and_moves_them_under_faults() {
    let p = VehicleModelParams::default();
    for (fault, moved) in [
        (None, 0u16),
        (Some((FaultTarget::YawRate, 0.05)), bit(5) | bit(7)),
        (Some((FaultTarget::Ay, 1.0)), bit(7)),
        (Some((FaultTarget::Steer, 0.02)), bit(5) | bit(7)),
    ] {
        let mut d = HighLevelDiagnoser::new(p, HighLevelConfig::default(), DT).unwrap();
        let v = 15.0;
        let mut b = Bicycle::default();
        let mut delta_prev = 0.0;
        let mut max_before = [0.0f64; 3];
        let mut max_during = [0.0f64; 3];
        for k in 0..5000 {
            let t = k as f64 * DT;
            let delta = 0.03 * libm::sin(2.0 * core::f64::consts::PI * 0.5 * t);
            let [vy_dot, _] = b.step(&p, v, delta_prev, delta, DT);
            delta_prev = delta;
            let mut s = VehicleSample {
                t,
                ax: -b.yaw_rate * b.vy,
                ay: vy_dot + b.yaw_rate * v,
                yaw_rate: b.yaw_rate,
                vx: v,
                vx_gps: v,
                steer: delta,
                omega: [v / p.r_eff; 4],
                torque_cmd: [0.0; 4],
            };
            if let (Some((target, x)), true) = (fault, (1.0..2.0).contains(&t)) {
                apply(&mut s, Fault::Offset(target, x));
            }
            let out = d.step(&s);
            for (i, j) in [4usize, 5, 6].iter().enumerate() {
                let r = out.values.r[*j].abs();
                if (0.3..1.0).contains(&t) {
                    max_before[i] = max_before[i].max(r);
                } else if (1.1..2.0).contains(&t) {
                    max_during[i] = max_during[i].max(r);
                }
            }
        }
        // Fault-free: r5 < 2e-4 rad/s, r6, r7 < 5e-3 m/s² (the filter lag of eq. 22's
        // derivative pair on a sine and the Tustin step), well under c0 (0.02 / 0.5 / 0.3).
        assert!(
            max_before[0] < 2e-4 && max_before[1] < 5e-3 && max_before[2] < 5e-3,
            "{max_before:?}"
        );
        for (i, j) in [5u32, 6, 7].iter().enumerate() {
            if moved & bit(*j) != 0 {
                assert!(
                    max_during[i] > 20.0 * max_before[i],
                    "{fault:?} r{j}: {max_during:?}"
                );
            }
        }
    }
}
