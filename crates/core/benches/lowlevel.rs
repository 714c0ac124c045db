//! Speed of one `LowLevelDiagnoser::step` (one motor: parity residuals r13/r14, the position
//! residual, thresholds, flags, debounce) on a prepared 20 kHz sample stream of the AC6 motor
//! (Table 4) at 598 rad/s electrical and 300 A, with measurement noise, so that only `step` is
//! timed: fault-free (`step_one_motor`, the usual case: no flag, every debounce slot passed)
//! and with the paper's phase-a +100 A offset (`step_one_motor_fault`: flag L1 and an event in
//! progress every step, the decision and debounce path). Also one millisecond of the whole
//! integrated diagnoser of a vehicle (`integrated_vehicle_1ms`: one 1 kHz vehicle step plus
//! 4 × 20 motor steps; divided by 80 it is the cost per motor step including the high level's
//! share; 1 % of a core is 10 µs per millisecond).
//!
//! The stream is a steady state of eq. (30) whose logged voltage is the command a
//! dead-time-compensating drive sends (the winding voltage minus the inverter's dead-time
//! error, evaluated as the diagnoser models it), so that the fault-free stream raises nothing;
//! 8192 samples hold exactly 39 electrical periods, so the stream repeats without a jump.
//!
//! `cargo bench -p wheeldiag-core --bench lowlevel`

use divan::{Bencher, black_box};
use wheeldiag_core::integrated::{Diagnoser, DiagnoserConfig};
use wheeldiag_core::lowlevel::{LowLevelConfig, LowLevelDiagnoser};
use wheeldiag_core::math::park::{Dq, SinCos, dq_to_ab, park};
use wheeldiag_core::motor::{DeadTime, MotorModel};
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
        v_dc: 288.0,
        dead_time_declared: true,
    }
}

/// Electrical speed: 39 periods in `N` samples, rad/s (598 rad/s, 150 rad/s mechanical).
const OMEGA_E: f64 = 39.0 * core::f64::consts::TAU / (N as f64 * DT);

/// Steady state of eq. (30) with ±0.5 A pseudo-random current noise and `offset_a` (A) added
/// to the measured phase-a current.
fn stream(offset_a: f64) -> Vec<MotorSample> {
    let m = model();
    let (we, i) = (
        OMEGA_E,
        Dq {
            d: -150.0,
            q: 260.0,
        },
    );
    let winding = Dq {
        d: m.r * i.d - we * m.lq * i.q,
        q: m.r * i.q + we * (m.ld * i.d + m.phi_m),
    };
    let dead = DeadTime::new(m.dead_time_voltage, m.dead_time_band);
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
            // The drive compensates its dead-time error (applied with the half-step advance).
            let e = park(dead.error(a, b), SinCos::of(theta + 0.5 * we * DT));
            MotorSample {
                t,
                ia: a + noise() + offset_a,
                ib: b + noise(),
                theta,
                omega_r: we / m.np,
                vd: winding.d - e.d,
                vq: winding.q - e.q,
            }
        })
        .collect()
}

/// A diagnoser that has run over the stream twice (settled; an event of a fault confirmed).
fn warmed_up(samples: &[MotorSample]) -> LowLevelDiagnoser {
    warmed_up_with(samples, LowLevelConfig::default())
}

fn warmed_up_with(samples: &[MotorSample], config: LowLevelConfig) -> LowLevelDiagnoser {
    let mut d = LowLevelDiagnoser::new(MotorId::Bench, model(), config, DT).unwrap();
    for s in samples.iter().chain(samples) {
        d.step(s);
    }
    d
}

/// Steps a diagnoser with settings `config`, warmed up on the fault-free stream.
fn fault_free(bencher: Bencher, config: LowLevelConfig) {
    let samples = stream(0.0);
    let mut d = warmed_up_with(&samples, config);
    assert!(
        d.output().flags == 0 && d.confirmed().is_none(),
        "fault-free stream flags"
    );
    let mut k = 0usize;
    bencher.bench_local(|| {
        let s = &samples[k % N];
        k += 1;
        black_box(d.step(black_box(s)).flags)
    });
}

#[divan::bench]
fn step_one_motor(bencher: Bencher) {
    fault_free(bencher, LowLevelConfig::default());
}

/// Fault-free, with the sequential test as the default `sequential` threshold scheme runs it:
/// a CUSUM on the r13, r14 envelopes over their threshold (the position one is off there).
#[divan::bench]
fn step_one_motor_sequential(bencher: Bencher) {
    let mut c = LowLevelConfig::default();
    c.set("lowlevel.sequential.phase_drift", 0.7).unwrap();
    c.set("lowlevel.sequential.phase_h", 1.3).unwrap();
    fault_free(bencher, c);
}

/// Phase-a sensor +100 A (Table 4's first fault), confirmed: flags and debounce every step.
#[divan::bench]
fn step_one_motor_fault(bencher: Bencher) {
    let samples = stream(100.0);
    let mut d = warmed_up(&samples);
    assert_eq!(
        d.confirmed(),
        Some(wheeldiag_core::FaultTarget::CurrentA(MotorId::Bench))
    );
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
    let samples = stream(0.0);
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
    let samples = stream(0.0);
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
    let active_high = d.high_level().map_or(0, |h| h.active_events().count());
    let active_low = Wheel::ALL
        .iter()
        .filter(|w| d.low_level(MotorId::Wheel(**w)).confirmed().is_some())
        .count();
    assert_eq!(
        (active_high, active_low),
        (0, 0),
        "fault-free vehicle raised events"
    );
    bencher.bench_local(|| black_box(one_ms(&mut d)));
}
