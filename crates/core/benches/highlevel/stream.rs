//! A synthetic vehicle-sample stream for the high-level diagnoser benchmark: fault-free driving
//! that is consistent with the diagnoser's own models (so that no residual crosses its
//! threshold), with sensor noise, plus optional injected faults.
//!
//! Manoeuvre: all four wheels run the same longitudinal slip `κ(t) = κ0 sin(2π t / P_κ)`
//! (accelerating and braking, `a_x = ±k_x g tanh(ε_x κ0)`), the steering angle is a sine
//! `δ(t) = δ0 sin(2π t / P_δ)`. Lateral states come from the bicycle model (eq. 20) driven by
//! `δ`; the wheel loads are eq. (8) at the produced `a_x`, `a_y`; the torque commands are eq.
//! (9) solved for `T_m` with the exact `ω̇`. GPS is a 10 Hz fix, held.

use wheeldiag_core::VehicleSample;
use wheeldiag_core::vehicle::load::wheel_loads;
use wheeldiag_core::vehicle::slip::wheel_centre_speeds;
use wheeldiag_core::vehicle::wheel::rolling_resistance;
use wheeldiag_core::vehicle::{Bicycle, VehicleModelParams};

/// Sample period, s.
pub const DT: f64 = 1e-3;

/// A fault injected on the measured stream.
#[derive(Clone, Copy, Debug)]
pub enum Injected {
    /// No fault.
    None,
    /// Offset of wheel speed `wheel` (0..4), rad/s.
    WheelSpeedOffset(usize, f64),
}

/// Small deterministic Gaussian-like noise: sum of four uniforms (variance 1/3 each, scaled to
/// unit variance), from a 64-bit LCG.
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
    }

    fn gauss(&mut self, sigma: f64) -> f64 {
        let s = self.uniform() + self.uniform() + self.uniform() + self.uniform();
        // Var of a uniform(-1/2, 1/2) is 1/12; four of them: 1/3.
        sigma * s * 1.732_050_807_568_877_2
    }
}

/// `n` samples from t = 0, fault active from `fault_from` (s) on.
pub fn generate(n: usize, fault: Injected, fault_from: f64) -> Vec<VehicleSample> {
    let p = VehicleModelParams::default();
    let (kappa0, p_kappa) = (0.008, 4.0);
    let (delta0, p_delta) = (0.03, 3.0);
    let w_k = 2.0 * core::f64::consts::PI / p_kappa;
    let w_d = 2.0 * core::f64::consts::PI / p_delta;
    let half = p.half_tracks();
    let mut noise = Noise(0x5eed);
    let mut bike = Bicycle::default();
    let mut v = 15.0;
    let mut delta_prev = 0.0;
    let mut gps = f64::NAN;
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * DT;
        let delta = delta0 * libm::sin(w_d * t);
        let [vy_dot, yaw_acc] = bike.step(&p, v, delta_prev, delta, DT);
        delta_prev = delta;
        let (vy, yaw) = (bike.vy, bike.yaw_rate);
        let ay = vy_dot + yaw * v;
        let kappa = kappa0 * libm::sin(w_k * t);
        let kappa_dot = kappa0 * w_k * libm::cos(w_k * t);
        let th = libm::tanh(p.eps_x * kappa);
        // a_x = k_x tanh(ε κ) (cos δ (F_zfl + F_zfr) + F_zrl + F_zrr) / m, with F_z(a_x):
        // a fixed point, contracting fast (the load transfer changes Σ F_z only through cos δ).
        let mut ax = p.k_x * p.g * th;
        let mut fz = wheel_loads(&p, ax, ay);
        for _ in 0..4 {
            fz = wheel_loads(&p, ax, ay);
            let phi = libm::cos(delta) * (fz[0] + fz[1]) + fz[2] + fz[3];
            ax = p.k_x * th * phi / p.mass;
        }
        // The accelerometer reads v̇_x − ψ̇ v_y.
        let v_dot = ax + yaw * vy;
        let vc = wheel_centre_speeds(v, yaw, half);
        let vc_dot = wheel_centre_speeds(v_dot, yaw_acc, half);
        let mut omega = [0.0; 4];
        let mut torque = [0.0; 4];
        for i in 0..4 {
            omega[i] = (1.0 + kappa) * vc[i] / p.r_eff;
            let omega_dot = (kappa_dot * vc[i] + (1.0 + kappa) * vc_dot[i]) / p.r_eff;
            let fx = p.k_x * fz[i] * th;
            let m_rr = rolling_resistance(p.f_roll, fz[i], p.r_eff, omega[i]);
            torque[i] = p.i_w * omega_dot + p.r_eff * fx + m_rr;
        }
        if k % 100 == 0 {
            gps = v + noise.gauss(0.02);
        }
        let mut s = VehicleSample {
            t,
            ax: ax + noise.gauss(0.02),
            ay: ay + noise.gauss(0.02),
            yaw_rate: yaw + noise.gauss(2e-4),
            vx: v + noise.gauss(1e-3),
            vx_gps: gps,
            steer: delta + noise.gauss(1e-4),
            omega: omega.map(|w| w + noise.gauss(2e-3)),
            torque_cmd: torque,
        };
        if t >= fault_from {
            match fault {
                Injected::None => {}
                Injected::WheelSpeedOffset(w, d) => {
                    if let Some(x) = s.omega.get_mut(w) {
                        *x += d;
                    }
                }
            }
        }
        out.push(s);
        // Explicit Euler on the smooth v̇: the filtered derivative of r6 sees v̇ half a step
        // late, an error of dt/2 · v̈ (< 2e-3 m/s² here).
        v += DT * v_dot;
    }
    out
}
