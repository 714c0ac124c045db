//! Test-bench speed (BENCHMARKS.md): the whole figure-5 scenario (vehicle + four drives at
//! 20 kHz, sensors, faults) and its parts, so that it is clear where the time goes.
//!
//! `cargo bench -p wheeldiag-sim --bench simulate`

use divan::{Bencher, black_box};
use wheeldiag_core::{MotorId, Wheel};
use wheeldiag_sim::drive::{Drive, DriveMeasurement};
use wheeldiag_sim::run::{Discard, run};
use wheeldiag_sim::scenario::parse;
use wheeldiag_sim::sensor::{MotorSensors, VehicleSensors, VehicleTruth};
use wheeldiag_sim::setup::Setup;
use wheeldiag_sim::vehicle::VehiclePlant;

const FIG5: &str = include_str!("../../../scenarios/paper/fig5-throttle-0.2.toml");

fn main() {
    divan::main();
}

/// The paper's figure-5 scenario, 10 s simulated, nothing written.
#[divan::bench(sample_count = 10, sample_size = 1)]
fn fig5_ten_seconds(b: Bencher) {
    let scenario = parse(FIG5).unwrap();
    let setup = Setup::of(&scenario).unwrap();
    b.bench(|| run(black_box(&scenario), &setup, &mut Discard).unwrap());
}

/// Building one drive after one with the same limits was built on this thread (as in a
/// campaign; the first build computes the torque-limit table, 257 bisections, ~4.7 ms).
#[divan::bench(sample_count = 10, sample_size = 10)]
fn drive_new(b: Bencher) {
    let setup = Setup::of(&parse(FIG5).unwrap()).unwrap();
    b.bench(|| Drive::new(black_box(&setup.motor), 5e-5).unwrap());
}

/// One drive step (controller, inverter, motor) at a speed that changes every 4 ticks, as in
/// the vehicle loop.
#[divan::bench(sample_count = 20, sample_size = 10_000)]
fn drive_step(b: Bencher) {
    let setup = Setup::of(&parse(FIG5).unwrap()).unwrap();
    let mut d = Drive::new(&setup.motor, 5e-5).unwrap();
    d.set_torque_reference(100.0, 30.0);
    let mut k = 0u64;
    b.bench_local(|| {
        k += 1;
        let omega = 30.0 + 0.001 * (k / 4) as f64;
        let (ia, ib) = d.phase_currents();
        let meas = DriveMeasurement {
            ia,
            ib,
            theta: d.theta_e(),
            omega_r: omega,
        };
        black_box(d.step(&meas, omega))
    });
}

/// One sample of one drive's sensors (two currents, angle, speed: four noise draws).
#[divan::bench(sample_count = 20, sample_size = 10_000)]
fn motor_sensors_sample(b: Bencher) {
    let scenario = parse(FIG5).unwrap();
    let setup = Setup::of(&scenario).unwrap();
    let mut s = MotorSensors::new(
        &setup.sensors,
        &scenario.faults,
        1,
        true,
        MotorId::Wheel(Wheel::Fl),
        500.0,
    );
    let mut t = 0.0;
    b.bench_local(|| {
        t += 5e-5;
        black_box(s.sample(t, 100.0, -50.0, 1.0, 30.0))
    });
}

/// One mechanical step of the vehicle plant (0.25 ms).
#[divan::bench(sample_count = 20, sample_size = 2_000)]
fn vehicle_plant_step(b: Bencher) {
    let setup = Setup::of(&parse(FIG5).unwrap()).unwrap();
    let mut p = VehiclePlant::new(&setup.vehicle, 1.0, 10.0, setup.motor.j).unwrap();
    b.bench_local(|| {
        p.step(2.5e-4, [60.0; 4], 0.01);
        black_box(p.state().vx)
    });
}

/// One vehicle sample of the vehicle sensors.
#[divan::bench(sample_count = 20, sample_size = 2_000)]
fn vehicle_sensors_sample(b: Bencher) {
    let scenario = parse(FIG5).unwrap();
    let setup = Setup::of(&scenario).unwrap();
    let mut s = VehicleSensors::new(&setup.sensors, &scenario.faults, 1, true, 1000.0, 10.0);
    let truth = VehicleTruth {
        vx: 10.0,
        omega: [31.0; 4],
        ..Default::default()
    };
    let mut t = 0.0;
    b.bench_local(|| {
        t += 1e-3;
        black_box(s.sample(t, &truth, [50.0; 4]))
    });
}
