//! The multi-rate run loop: plant, drives, sensors, faults and driver on one clock.
//!
//! Every instant is an integer tick of the motor-control clock (`rates.motor_control`), so all
//! rates stay exactly in step and a run is bit-for-bit repeatable:
//!
//! - each motor-control tick (default 20 kHz): the four drives' sensors sample phase currents,
//!   rotor angle and speed, faults act on them, each drive's current controller computes its
//!   voltage command and its motor is integrated over one tick;
//! - each vehicle tick (default 1 kHz, before that tick's motor step): the vehicle sensors sample
//!   the plant, the driver/VCU computes the torque commands from the measurements and hands them
//!   to the drives;
//! - each mechanical tick (every [`mechanical_substeps`] motor ticks, ≥ 2 kHz): the shaft torque
//!   of each drive, averaged over the ticks and passed through `motor.W.torque` faults, drives the
//!   vehicle plant, whose wheel speeds the motors then follow.
//!
//! The [`Observer`] receives every sample the diagnoser would read (and the plant truth beside
//! it, for traces and plots). It never changes the run.

use crate::drive::{Drive, DriveMeasurement, DriveOutput};
use crate::driver::{Driver, DriverVehicle};
use crate::fault::SignalFaults;
use crate::scenario::{Scenario, ScenarioKind};
use crate::sensor::{MotorSensors, VehicleSensors, VehicleTruth};
use crate::setup::Setup;
use crate::vehicle::{VehiclePlant, VehicleState};
use std::ops::ControlFlow;
use wheeldiag_core::{FaultTarget, MotorId, MotorSample, VehicleSample, Wheel};

/// The plant's truth at a vehicle sample.
#[derive(Clone, Copy, Debug, Default)]
pub struct VehicleTrace {
    /// Plant state.
    pub state: VehicleState,
    /// True front-wheel steering angle, rad.
    pub steer: f64,
    /// Torque delivered to each wheel over the last mechanical tick, N·m.
    pub torque_delivered: [f64; 4],
}

/// The drive's truth at a motor sample.
#[derive(Clone, Copy, Debug, Default)]
pub struct MotorTrace {
    /// True phase currents, A.
    pub ia: f64,
    /// True phase-b current, A.
    pub ib: f64,
    /// True electrical angle, rad.
    pub theta_e: f64,
    /// True mechanical speed, rad/s.
    pub omega_mech: f64,
    /// Controller and motor output of this tick.
    pub drive: DriveOutput,
}

/// Receives the samples of a run.
pub trait Observer {
    /// A vehicle sample (with the torque commands sent at its time) and the plant truth.
    fn vehicle(&mut self, sample: &VehicleSample, truth: &VehicleTrace) -> ControlFlow<()> {
        let _ = (sample, truth);
        ControlFlow::Continue(())
    }
    /// A motor sample of motor `motor` and its truth.
    fn motor(
        &mut self,
        motor: MotorId,
        sample: &MotorSample,
        truth: &MotorTrace,
    ) -> ControlFlow<()> {
        let _ = (motor, sample, truth);
        ControlFlow::Continue(())
    }
}

/// An observer that ignores everything (benchmarks).
#[derive(Clone, Copy, Debug, Default)]
pub struct Discard;
impl Observer for Discard {}

/// Errors of building a run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// A parameter set is not valid.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// The vehicle plant refused its parameters.
    #[error("vehicle plant: {0}")]
    Vehicle(String),
    /// A drive refused its parameters.
    #[error("drive: {0}")]
    Drive(String),
}

/// What a finished run did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunSummary {
    /// Motor-control ticks simulated.
    pub motor_ticks: u64,
    /// Vehicle samples produced.
    pub vehicle_samples: u64,
    /// Simulated time, s.
    pub duration: f64,
    /// `true` if the observer stopped the run early.
    pub stopped: bool,
}

/// Motor ticks per mechanical tick: the largest divisor of the motor ticks per vehicle sample
/// that keeps the mechanical step at or below 0.5 ms (the plant is stable to 1.8 ms).
pub fn mechanical_substeps(per_vehicle: u32, motor_rate: f64) -> u32 {
    let max = ((motor_rate * 5e-4).floor() as u32).max(1);
    (1..=max.min(per_vehicle))
        .rev()
        .find(|m| per_vehicle % m == 0)
        .unwrap_or(1)
}

/// Runs `scenario` with the resolved `setup`, handing every sample to `observer`.
pub fn run(
    scenario: &Scenario,
    setup: &Setup,
    observer: &mut impl Observer,
) -> Result<RunSummary, RunError> {
    match scenario.kind {
        ScenarioKind::Vehicle => run_vehicle(scenario, setup, observer),
        ScenarioKind::MotorBench => crate::bench_run::run_bench(scenario, setup, observer),
    }
}

fn run_vehicle(
    scenario: &Scenario,
    setup: &Setup,
    observer: &mut impl Observer,
) -> Result<RunSummary, RunError> {
    let rates = scenario.rates;
    let dt = 1.0 / rates.motor_control;
    let per_vehicle = rates.motor_steps_per_vehicle_sample().max(1);
    let mech = mechanical_substeps(per_vehicle, rates.motor_control);
    let mech_dt = f64::from(mech) * dt;
    let ticks = (scenario.duration * rates.motor_control).round() as u64;
    let seed = scenario.seed;
    let faults = &scenario.faults;

    let vp = &setup.vehicle;
    let mut plant = VehiclePlant::new(vp, scenario.mu, scenario.vx0, setup.motor.j)
        .map_err(|e| RunError::Vehicle(e.to_string()))?;
    // One drive is built (its torque-limit table is the costly part) and copied to each wheel.
    let drive = Drive::new(&setup.motor, dt).map_err(|e| RunError::Drive(e.to_string()))?;
    let mut drives: [Drive; 4] = Wheel::ALL.map(|w| {
        let mut d = drive.clone();
        // Rotors start at different angles, as real wheels do.
        d.set_theta(0.5 * w.index() as f64);
        d
    });
    let mut motor_sensors: Vec<MotorSensors> = Wheel::ALL
        .iter()
        .map(|&w| {
            MotorSensors::new(
                &setup.sensors,
                faults,
                seed,
                scenario.noise,
                MotorId::Wheel(w),
                setup.motor.i_max,
            )
        })
        .collect();
    let mut torque_faults: Vec<SignalFaults> = Wheel::ALL
        .iter()
        .map(|&w| {
            SignalFaults::for_target(faults, FaultTarget::MotorTorque(MotorId::Wheel(w)), seed)
        })
        .collect();
    let mut sensors = VehicleSensors::new(
        &setup.sensors,
        faults,
        seed,
        scenario.noise,
        rates.vehicle,
        rates.gps,
    );
    let driver_vehicle = DriverVehicle {
        mass: vp.mass,
        wheel_radius: vp.wheel_radius,
        drag_factor: 0.5 * vp.air_density * vp.drag_coefficient * vp.frontal_area,
        rolling_force: vp.rolling_resistance * vp.mass * crate::vehicle::GRAVITY,
    };
    let mut driver = Driver::new(&scenario.driver, driver_vehicle, 1.0 / rates.vehicle);

    let mut torque_sum = [0.0f64; 4];
    let mut delivered = [0.0f64; 4];
    let mut steer = scenario.driver.steer.at(0.0);
    let mut omega_meas = [0.0f64; 4];
    let mut vehicle_samples = 0u64;
    let mut stopped = false;

    for k in 0..ticks {
        let t = k as f64 * dt;
        if k % u64::from(per_vehicle) == 0 {
            let st = *plant.state();
            let truth = VehicleTruth {
                ax: st.ax,
                ay: st.ay,
                yaw_rate: st.yaw_rate,
                vx: st.vx,
                steer,
                omega: st.omega,
            };
            let mut sample = sensors.sample(t, &truth, [0.0; 4]);
            let mean_speed = omega_meas.iter().sum::<f64>() / 4.0;
            let t_avail = drives[0].max_torque(mean_speed.abs());
            let cmd = driver.command(t, sample.vx, t_avail);
            steer = cmd.steer;
            sample.torque_cmd = [cmd.torque; 4];
            for (d, w) in drives.iter_mut().zip(omega_meas) {
                d.set_torque_reference(cmd.torque, w);
            }
            vehicle_samples += 1;
            let trace = VehicleTrace {
                state: st,
                steer,
                torque_delivered: delivered,
            };
            if observer.vehicle(&sample, &trace).is_break() {
                stopped = true;
                break;
            }
        }
        let omega_true = plant.state().omega;
        // All four drives first, then the observer for each: the drives do not depend on one
        // another or on the observer, so the processor can overlap their dependency chains.
        let motor: [(MotorSample, MotorTrace); 4] = core::array::from_fn(|i| {
            let drive = &mut drives[i];
            let (ia, ib) = drive.phase_currents();
            let theta_e = drive.theta_e();
            let reading = motor_sensors[i].sample(t, ia, ib, theta_e, omega_true[i]);
            if reading.omega_r.is_finite() {
                omega_meas[i] = reading.omega_r;
            }
            let meas = DriveMeasurement {
                ia: reading.ia,
                ib: reading.ib,
                theta: reading.theta,
                omega_r: reading.omega_r,
            };
            let out = drive.step(&meas, omega_true[i]);
            torque_sum[i] += out.shaft_torque;
            (
                MotorSample {
                    t,
                    ia: reading.ia,
                    ib: reading.ib,
                    theta: reading.theta,
                    omega_r: reading.omega_r,
                    vd: out.vd,
                    vq: out.vq,
                },
                MotorTrace {
                    ia,
                    ib,
                    theta_e,
                    omega_mech: omega_true[i],
                    drive: out,
                },
            )
        });
        for (w, (sample, trace)) in Wheel::ALL.iter().zip(&motor) {
            if observer.motor(MotorId::Wheel(*w), sample, trace).is_break() {
                stopped = true;
            }
        }
        if stopped {
            break;
        }
        if (k + 1) % u64::from(mech) == 0 {
            let t_mech = (k + 1 - u64::from(mech)) as f64 * dt;
            for i in 0..4 {
                let shaft = torque_sum[i] / f64::from(mech);
                torque_sum[i] = 0.0;
                let faulty = torque_faults[i].apply(t_mech, shaft);
                // A torque dropout is a drive that delivers nothing.
                delivered[i] = if faulty.is_finite() { faulty } else { 0.0 };
            }
            plant.step(mech_dt, delivered, steer);
        }
    }
    Ok(RunSummary {
        motor_ticks: ticks,
        vehicle_samples,
        duration: scenario.duration,
        stopped,
    })
}
