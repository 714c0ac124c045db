//! The run loop of a `motor-bench` scenario: one drive on a dynamometer (seed paper Tables 4
//! and 5 experiments), sensors and faults at the motor-control rate. There are no vehicle
//! samples; the observer receives motor samples of `MotorId::Bench`.

use crate::drive::{Bench, BenchControl as DriveBenchControl, DriveMeasurement};
use crate::fault::SignalFaults;
use crate::run::{MotorTrace, Observer, RunError, RunSummary};
use crate::scenario::{BenchControl, Scenario};
use crate::sensor::MotorSensors;
use crate::setup::Setup;
use wheeldiag_core::{FaultTarget, MotorId, MotorSample};

pub(crate) fn run_bench(
    scenario: &Scenario,
    setup: &Setup,
    observer: &mut impl Observer,
) -> Result<RunSummary, RunError> {
    let Some(spec) = &scenario.bench else {
        return Err(RunError::Drive(
            "motor-bench scenario without [bench]".into(),
        ));
    };
    let dt = 1.0 / scenario.rates.motor_control;
    let ticks = (scenario.duration * scenario.rates.motor_control).round() as u64;
    let control = match spec.control {
        BenchControl::Speed => DriveBenchControl::Speed,
        BenchControl::Torque => DriveBenchControl::Torque,
    };
    let mut bench =
        Bench::new(&setup.motor, dt, control).map_err(|e| RunError::Drive(e.to_string()))?;
    if spec.control == BenchControl::Torque {
        bench.set_omega_mech(spec.speed.at(0.0));
    }
    let motor = MotorId::Bench;
    let faults = &scenario.faults;
    let mut sensors = MotorSensors::new(
        &setup.sensors,
        faults,
        scenario.seed,
        scenario.noise,
        motor,
        setup.motor.i_max,
    );
    let mut torque_fault =
        SignalFaults::for_target(faults, FaultTarget::MotorTorque(motor), scenario.seed);
    let mut stopped = false;
    for k in 0..ticks {
        let t = k as f64 * dt;
        let (ia, ib) = bench.drive().phase_currents();
        let theta_e = bench.drive().theta_e();
        let omega = bench.omega_mech();
        let r = sensors.sample(t, ia, ib, theta_e, omega);
        let meas = DriveMeasurement {
            ia: r.ia,
            ib: r.ib,
            theta: r.theta,
            omega_r: r.omega_r,
        };
        let shaft = match spec.control {
            BenchControl::Speed => spec.load_torque.at(t),
            BenchControl::Torque => spec.speed.at(t),
        };
        let out = bench.step_delivering(&meas, spec.reference.at(t), shaft, |te| {
            torque_fault.apply(t, te)
        });
        let mut drive = out.drive;
        // On the bench the dyno measures the torque that reaches the shaft.
        drive.shaft_torque = out.delivered_torque - setup.motor.f * omega;
        let sample = MotorSample {
            t,
            ia: r.ia,
            ib: r.ib,
            theta: r.theta,
            omega_r: r.omega_r,
            vd: drive.vd,
            vq: drive.vq,
        };
        let trace = MotorTrace {
            ia,
            ib,
            theta_e,
            omega_mech: omega,
            drive,
        };
        if observer.motor(motor, &sample, &trace).is_break() {
            stopped = true;
            break;
        }
    }
    Ok(RunSummary {
        motor_ticks: ticks,
        vehicle_samples: 0,
        duration: scenario.duration,
        stopped,
    })
}
