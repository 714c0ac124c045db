//! d-q current controllers: PI with active resistance and decoupling, discrete internal-model
//! design, anti-windup and voltage limitation to the linear modulation circle.
//!
//! Per axis the nominal plant over one step (voltage held) is `i⁺ = a i + b v` with
//! `a = e^{−R h/L}`, `b = (1 − a)/R`. An inner "active resistance" feedback `v = v' − R_a i`
//! with `R_a = (a − p)/b`, `p = e^{−ω_bw h}`, moves the slow electrical pole (AC6 motor:
//! `L_q/R = 35 ms`) to `p`, so that voltage disturbances (the plant's resistance and flux
//! deviations) are rejected at the loop bandwidth instead of at `R/L` (Harnefors & Nee, IEEE
//! Trans. Ind. Appl. 34(1), 1998). If the plant pole is already faster (`a < p`, lab motor),
//! `R_a = 0`. The PI `C(z) = K_p (z − c)/(z − 1)`, `c = min(a, p)`, cancels the resulting pole
//! and gives the closed loop `(1 − p)/(z − p)`: an exact first-order response of bandwidth
//! `ω_bw` at the samples, no overshoot. `K_p = (1 − p)/b`, integral gain per step
//! `K_p (1 − c)`; as `h → 0` these tend to `K_p = L ω_bw`, `R_a = L ω_bw − R`,
//! `K_i = L ω_bw²` (and to the classic IMC `K_i = R ω_bw` when `R_a = 0`).
//!
//! Decoupling (state feedback, Briz, Degner & Lorenz, IEEE Trans. Ind. Appl. 36(3), 2000): the
//! cross-coupling and back-EMF of eq. (30) are fed forward from the measured currents and speed
//! with the nominal parameters, `v_d += −ω_e L_q i_q`, `v_q += ω_e (L_d i_d + φ_m)`.
//!
//! Voltage limit: the command is kept inside `|v| ≤ v_dc/√3` with d-axis priority (flux control
//! keeps working in field weakening); a saturated axis's integrator is set so that the
//! controller output equals the applied voltage (back-calculation; no windup).

use wheeldiag_core::math::park::Dq;

/// One axis: gains and integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Axis {
    kp: f64,
    ki: f64,
    ra: f64,
    x: f64,
}

impl Axis {
    fn new(r: f64, l: f64, bandwidth: f64, h: f64) -> Self {
        let one_minus_a = -libm::expm1(-r * h / l);
        let b = one_minus_a / r;
        let one_minus_p = -libm::expm1(-bandwidth * h);
        let kp = one_minus_p / b;
        // a − p = (1 − p) − (1 − a), without cancellation for small steps.
        let ra = ((one_minus_p - one_minus_a) / b).max(0.0);
        let one_minus_c = one_minus_p.max(one_minus_a);
        Axis {
            kp,
            ki: kp * one_minus_c,
            ra,
            x: 0.0,
        }
    }
}

/// The two current loops.
#[derive(Clone, Debug, PartialEq)]
pub struct CurrentController {
    d: Axis,
    q: Axis,
    ld: f64,
    lq: f64,
    phi_m: f64,
    v_max: f64,
}

impl CurrentController {
    /// Loops for the nominal motor `(r, ld, lq, phi_m)` with closed-loop `bandwidth` (rad/s),
    /// step `h` (s) and voltage limit `v_max` (V).
    pub fn new(r: f64, ld: f64, lq: f64, phi_m: f64, bandwidth: f64, h: f64, v_max: f64) -> Self {
        CurrentController {
            d: Axis::new(r, ld, bandwidth, h),
            q: Axis::new(r, lq, bandwidth, h),
            ld,
            lq,
            phi_m,
            v_max,
        }
    }

    /// Proportional gains `(K_p,d, K_p,q)`, V/A.
    pub fn proportional_gains(&self) -> (f64, f64) {
        (self.d.kp, self.q.kp)
    }

    /// Voltage command for reference `i_ref` and measured `i_meas` (A) at measured electrical
    /// speed `omega_e` (rad/s), in the controller's d-q frame, V.
    #[inline]
    pub fn step(&mut self, i_ref: Dq, i_meas: Dq, omega_e: f64) -> Dq {
        let ed = i_ref.d - i_meas.d;
        let eq = i_ref.q - i_meas.q;
        let ffd = -omega_e * self.lq * i_meas.q - self.d.ra * i_meas.d;
        let ffq = omega_e * (self.ld * i_meas.d + self.phi_m) - self.q.ra * i_meas.q;
        let ud = ffd + self.d.kp * ed + self.d.x;
        let uq = ffq + self.q.kp * eq + self.q.x;
        let vd = ud.clamp(-self.v_max, self.v_max);
        // q takes what the circle leaves; the root is only needed when it limits.
        let vq_max2 = (self.v_max * self.v_max - vd * vd).max(0.0);
        let vq = if uq * uq <= vq_max2 {
            uq
        } else {
            let vq_max = libm::sqrt(vq_max2);
            uq.clamp(-vq_max, vq_max)
        };
        // NaN-safe: a comparison with NaN is false, so NaN would count as unsaturated; the
        // drive never passes NaN (it holds the last valid measurement).
        self.d.x = if vd == ud {
            self.d.x + self.d.ki * ed
        } else {
            vd - ffd - self.d.kp * ed
        };
        self.q.x = if vq == uq {
            self.q.x + self.q.ki * eq
        } else {
            vq - ffq - self.q.kp * eq
        };
        Dq { d: vd, q: vq }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gains_tend_to_the_continuous_design() {
        // Slow plant (AC6): active resistance L ω − R, K_i = L ω².
        let (r, l, w, h) = (8.296e-3, 0.174e-3, 2500.0, 1e-7);
        let a = Axis::new(r, l, w, h);
        assert!((a.kp - l * w).abs() < 1e-3 * l * w);
        assert!((a.ra - (l * w - r)).abs() < 1e-3 * l * w);
        assert!((a.ki / h - l * w * w).abs() < 1e-3 * l * w * w);
        // Fast plant (lab motor, R/L = 3922 rad/s > ω): plain IMC, K_i = R ω.
        let (r, l) = (2.0 / 3.0, 0.17e-3);
        let a = Axis::new(r, l, w, h);
        assert!(a.ra == 0.0 && (a.ki / h - r * w).abs() < 1e-3 * r * w);
    }

    #[test]
    fn closed_loop_on_the_nominal_axis_is_exactly_first_order() {
        // Standstill, nominal plant i⁺ = a i + b v: i[k] = 1 − p^k for a unit step, with and
        // without active resistance.
        for (r, l) in [(2.0 / 3.0, 0.17e-3), (8.296e-3, 0.293e-3)] {
            let (w, h) = (2500.0, 50e-6);
            let mut c = CurrentController::new(r, l, l, 0.0, w, h, 1e9);
            let a = libm::exp(-r * h / l);
            let b = (1.0 - a) / r;
            let p = libm::exp(-w * h);
            let mut i = 0.0;
            for k in 0..50 {
                assert!(
                    (i - (1.0 - libm::pow(p, k as f64))).abs() < 1e-12,
                    "k={k}: {i}"
                );
                let v = c.step(Dq { d: 0.0, q: 1.0 }, Dq { d: 0.0, q: i }, 0.0);
                i = a * i + b * v.q;
            }
        }
    }

    #[test]
    fn resistance_error_is_rejected_at_the_loop_bandwidth() {
        // Plant resistance 10 % above nominal (slow AC6 q axis): the error from the extra
        // resistive drop decays with the loop, i.e. within ~10/ω_bw = 4 ms, not L/R = 35 ms.
        let (r, l, w, h) = (8.296e-3, 0.293e-3, 2500.0, 50e-6);
        let mut c = CurrentController::new(r, l, l, 0.0, w, h, 1e9);
        let a = libm::exp(-1.1 * r * h / l);
        let b = (1.0 - a) / (1.1 * r);
        let mut i = 0.0;
        for _ in 0..80 {
            let v = c.step(Dq { d: 0.0, q: 400.0 }, Dq { d: 0.0, q: i }, 0.0);
            i = a * i + b * v.q;
        }
        // Without R_a the error would still be 0.1 R i / K_p · e^{-4 ms/35 ms} ≈ 0.4 A.
        assert!((i - 400.0).abs() < 0.05, "{i}");
    }

    #[test]
    fn voltage_stays_in_the_circle_without_windup() {
        let mut c =
            CurrentController::new(8.296e-3, 0.174e-3, 0.293e-3, 0.071, 2500.0, 50e-6, 100.0);
        for _ in 0..1000 {
            let v = c.step(
                Dq {
                    d: -400.0,
                    q: 400.0,
                },
                Dq::default(),
                1000.0,
            );
            assert!(v.d.hypot(v.q) <= 100.0 * (1.0 + 1e-12));
            assert_eq!(v.d, -100.0); // d priority
        }
        // Integrators track the applied voltage: once the error vanishes, output = feed-forward
        // + integrator, still inside the circle, not a wound-up value.
        let v = c.step(Dq::default(), Dq::default(), 0.0);
        assert!(v.d.abs() <= 100.0 && v.q.abs() <= 100.0);
        assert!(
            c.d.x.abs() <= 200.0 && c.q.x.abs() <= 200.0,
            "{:?}",
            (c.d.x, c.q.x)
        );
    }
}
