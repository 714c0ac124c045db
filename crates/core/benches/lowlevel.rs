//! Speed of one `LowLevelDiagnoser::step` (one motor: parity residuals r13/r14, threshold,
//! flags, debounce) on a prepared 20 kHz sample stream of the AC6 motor (Table 4) at
//! 150 rad/s and 300 A, with measurement noise, so that only `step` is timed.
//!
//! `cargo bench -p wheeldiag-core --bench lowlevel`

use divan::{Bencher, black_box};
use wheeldiag_core::MotorId;
use wheeldiag_core::MotorSample;
use wheeldiag_core::lowlevel::{LowLevelConfig, LowLevelDiagnoser};
use wheeldiag_core::math::park::{Dq, SinCos, dq_to_ab};
use wheeldiag_core::motor::MotorModel;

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
