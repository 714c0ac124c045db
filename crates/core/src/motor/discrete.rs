//! Eq. (30) as the state-space model of eq. (37) and its one-step discretisation.
//!
//! ```text
//! ẋ = A x + B u,  x = [i_d, i_q],  u = [v_d, v_q − ω_e φ_m]          (eq. 37, ω_e = n_p ω_r)
//! A = [[−R/L_d, ω_e L_q/L_d], [−ω_e L_d/L_q, −R/L_q]],  B = diag(1/L_d, 1/L_q)
//! ```
//!
//! With `ω_e` and `u` held over a step `h` ("ω_r pseudo constant", section 3.2) the exact
//! zero-order-hold solution is `x⁺ = e^{Ah} x + h φ₁(Ah) B u` with `φ₁(M) = (e^M − I) M⁻¹`,
//! which can be written `x⁺ = x + h φ₁(Ah) (A x + B u)`. `φ₁` is evaluated by its Taylor series
//! `I + M/2! + M²/3! + M³/4! + M⁴/5!` in Horner form applied to the vector `A x + B u`, so a
//! step costs four 2×2 matrix-vector products and no division. The first omitted term is
//! `M⁵/6!`: with `‖Ah‖ ≤ 0.3` (lab motor at 4000 rad/s electrical, 50 µs) its relative size is
//! 3·10⁻⁶, far below sensor noise.

use crate::math::park::Dq;

use super::MotorModel;

/// The discretised d-q model of one motor at step `h`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DqModel {
    h: f64,
    r_ld: f64,
    r_lq: f64,
    lq_ld: f64,
    ld_lq: f64,
    inv_ld: f64,
    inv_lq: f64,
    phi_m: f64,
}

impl DqModel {
    /// The model of `m` for steps of `h` seconds (parameters assumed validated).
    pub fn new(m: &MotorModel, h: f64) -> Self {
        DqModel {
            h,
            r_ld: m.r / m.ld,
            r_lq: m.r / m.lq,
            lq_ld: m.lq / m.ld,
            ld_lq: m.ld / m.lq,
            inv_ld: 1.0 / m.ld,
            inv_lq: 1.0 / m.lq,
            phi_m: m.phi_m,
        }
    }

    /// The step, s.
    pub fn h(&self) -> f64 {
        self.h
    }

    /// Current after one step from `x` (A) under the d-q voltage `v` (V) at electrical speed
    /// `omega_e` (rad/s), both held over the step.
    #[inline]
    pub fn predict(&self, x: Dq, v: Dq, omega_e: f64) -> Dq {
        let h = self.h;
        // M = A h, entries m00..m11.
        let m00 = -self.r_ld * h;
        let m01 = omega_e * self.lq_ld * h;
        let m10 = -omega_e * self.ld_lq * h;
        let m11 = -self.r_lq * h;
        // f = A x + B u.
        let fd = -self.r_ld * x.d + omega_e * self.lq_ld * x.q + self.inv_ld * v.d;
        let fq = -omega_e * self.ld_lq * x.d - self.r_lq * x.q
            + self.inv_lq * (v.q - omega_e * self.phi_m);
        // w = φ₁(M) f by Horner: w ← f + M w / k for k = 5, 4, 3, 2.
        let mut wd = fd;
        let mut wq = fq;
        for inv_k in [0.2, 0.25, 1.0 / 3.0, 0.5] {
            let md = m00 * wd + m01 * wq;
            let mq = m10 * wd + m11 * wq;
            wd = fd + md * inv_k;
            wq = fq + mq * inv_k;
        }
        Dq {
            d: x.d + h * wd,
            q: x.q + h * wq,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ac6() -> MotorModel {
        MotorModel {
            r: 8.296e-3,
            ld: 0.174e-3,
            lq: 0.293e-3,
            phi_m: 71.115e-3,
            np: 4.0,
            i_max: 500.0,
            dead_time_voltage: 0.0,
            dead_time_band: 5.0,
        }
    }

    #[test]
    fn steady_state_of_eq_30_is_a_fixed_point() {
        // At a steady state of eq. (30), v = R i + ω_e (−L_q i_q, L_d i_d + φ_m): no change.
        let m = ac6();
        let model = DqModel::new(&m, 50e-6);
        let (w, i) = (
            600.0,
            Dq {
                d: -120.0,
                q: 300.0,
            },
        );
        let v = Dq {
            d: m.r * i.d - w * m.lq * i.q,
            q: m.r * i.q + w * (m.ld * i.d + m.phi_m),
        };
        let x = model.predict(i, v, w);
        assert!(
            (x.d - i.d).abs() < 1e-9 && (x.q - i.q).abs() < 1e-9,
            "{x:?}"
        );
    }

    #[test]
    fn standstill_step_matches_the_first_order_solution() {
        // ω = 0: each axis is i⁺ = a i + (1 − a) v / R with a = e^{−R h/L}.
        let m = ac6();
        let h = 50e-6;
        let model = DqModel::new(&m, h);
        let x = model.predict(Dq { d: 10.0, q: -20.0 }, Dq { d: 1.0, q: 2.0 }, 0.0);
        let ad = libm::exp(-m.r * h / m.ld);
        let aq = libm::exp(-m.r * h / m.lq);
        assert!((x.d - (ad * 10.0 + (1.0 - ad) * 1.0 / m.r)).abs() < 1e-9);
        assert!((x.q - (aq * -20.0 + (1.0 - aq) * 2.0 / m.r)).abs() < 1e-9);
    }

    #[test]
    fn unforced_rotation_matches_a_fine_integration() {
        // R = 0, L_d = L_q, no flux: the current vector rotates at −ω_e without decay, so its
        // magnitude is kept and its angle turns by ω_e h.
        let mut m = ac6();
        m.r = 1e-12;
        m.lq = m.ld;
        m.phi_m = 0.0;
        let model = DqModel::new(&m, 50e-6);
        let w = 4000.0;
        let x = model.predict(Dq { d: 1.0, q: 0.0 }, Dq::default(), w);
        let ang = w * 50e-6;
        assert!((x.d - libm::cos(ang)).abs() < 1e-7, "{x:?}");
        assert!((x.q + libm::sin(ang)).abs() < 1e-7, "{x:?}");
    }
}
