//! Speed of one `LowLevelDiagnoser::step` (one motor: parity residuals r13/r14, the position
//! residual, thresholds, flags, debounce) on a prepared 20 kHz sample stream of the AC6 motor
//! (Table 4) at 150 rad/s and 300 A, with measurement noise, so that only `step` is timed; and
//! of one millisecond of the whole integrated diagnoser of a vehicle (`integrated_vehicle_1ms`:
//! one 1 kHz vehicle step plus 4 × 20 motor steps; divided by 80 it is the cost per motor step
//! including the high level's share; 1 % of a core is 10 µs per millisecond).
//!
//! `cargo bench -p wheeldiag-core --bench lowlevel`

use divan::{Bencher, black_box};
use wheeldiag_core::integrated::{Diagnoser, DiagnoserConfig};
use wheeldiag_core::lowlevel::{LowLevelConfig, LowLevelDiagnoser};
use wheeldiag_core::math::park::{Dq, SinCos, dq_to_ab};
use wheeldiag_core::motor::MotorModel;
use wheeldiag_core::vehicle::VehicleModelParams;
use wheeldiag_core::{MotorId, MotorSample, VehicleSample, Wheel};

fn main() {
    divan::main();
}

const DT: f64 = 50e-6;
const N: usize = 8192;

fn model() -> MotorModel {
    MotorModel {
        r: 8.296e-3,
        ld: 0.174e-3,
        lq: 0.293e-3,
        phi_m: 71.115e-3,
        np: 4.0,
        i_max: 500.0,
        dead_time_voltage: 5.76,
        dead_time_band: 5.0,
    }
}

/// Steady state of eq. (30) with ±0.5 A pseudo-random current noise.
fn stream() -> Vec<MotorSample> {
    let m = model();
    let (we, i) = (
        600.0,
        Dq {
            d: -150.0,
            q: 260.0,
        },
    );
    let v = Dq {
        d: m.r * i.d - we * m.lq * i.q,
        q: m.r * i.q + we * (m.ld * i.d + m.phi_m),
    };
    let mut seed = 0x1234_5678_u64;
    let mut noise = || {
        seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
        ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 1.0
    };
    (0..N)
        .map(|k| {
            let t = k as f64 * DT;
            let theta = (we * t).rem_euclid(core::f64::consts::TAU);
            let (a, b) = dq_to_ab(i, SinCos::of(theta));
            MotorSample {
                t,
                ia: a + noise(),
                ib: b + noise(),
                theta,
                omega_r: we / m.np,
                vd: v.d,
                vq: v.q,
            }
        })
        .collect()
}

#[divan::bench]
fn step_one_motor(bencher: Bencher) {
    let samples = stream();
    let mut d =
        LowLevelDiagnoser::new(MotorId::Bench, model(), LowLevelConfig::default(), DT).unwrap();
    for s in &samples {
        d.step(s);
    }
    let mut k = 0usize;
    bencher.bench_local(|| {
        let s = &samples[k % N];
        k += 1;
        black_box(d.step(black_box(s)).flags)
    });
}

/// Reference: the one `sincos` a step needs.
#[divan::bench]
fn libm_sincos(bencher: Bencher) {
    let samples = stream();
    let mut k = 0usize;
    bencher.bench_local(|| {
        let s = &samples[k % N];
        k += 1;
        black_box(libm::sincos(black_box(s.theta)))
    });
}

/// One millisecond of a vehicle cruising at about 60 km/h: a vehicle sample and 20 samples of
/// each of the four motors (the AC6 stream above, each wheel a quarter period apart).
#[divan::bench]
fn integrated_vehicle_1ms(bencher: Bencher) {
    let samples = stream();
    let mut d = Diagnoser::new_vehicle(
        VehicleModelParams::default(),
        model(),
        DiagnoserConfig::default(),
        1e-3,
        DT,
    )
    .unwrap();
    let wheel_speed = 150.0;
    let vehicle = |t: f64| VehicleSample {
        t,
        ax: 0.0,
        ay: 0.0,
        yaw_rate: 0.0,
        vx: wheel_speed * 0.32,
        vx_gps: wheel_speed * 0.32,
        steer: 0.0,
        omega: [wheel_speed; 4],
        torque_cmd: [140.0; 4],
    };
    let mut k = 0usize;
    let mut one_ms = |d: &mut Diagnoser| {
        for _ in 0..20 {
            for (w, wheel) in Wheel::ALL.iter().enumerate() {
                let s = &samples[(k + w * 2048) % N];
                d.step_motor(MotorId::Wheel(*wheel), black_box(s));
            }
            k += 1;
        }
        let t = samples[k % N].t;
        d.step_vehicle(black_box(&vehicle(t))).changes.len()
    };
    for _ in 0..400 {
        one_ms(&mut d);
    }
    bencher.bench_local(|| black_box(one_ms(&mut d)));
}
