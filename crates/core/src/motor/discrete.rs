//! Eq. (30) as the state-space model of eq. (37) and its one-step discretisation.
//!
//! ```text
//! ẋ = A x + B u,  x = [i_d, i_q],  u = [v_d, v_q − ω_e φ_m]          (eq. 37, ω_e = n_p ω_r)
//! A = [[−R/L_d, ω_e L_q/L_d], [−ω_e L_d/L_q, −R/L_q]],  B = diag(1/L_d, 1/L_q)
//! ```
//!
//! With `ω_e` and `u` held over a step `h` ("ω_r pseudo constant", section 3.2) the exact
//! zero-order-hold solution is `x⁺ = e^{Ah} x + h φ₁(Ah) B u` with `φ₁(M) = (e^M − I) M⁻¹`,
//! which can be written `x⁺ = x + h φ₁(Ah) (A x + B u)`. `φ₁` is its Taylor series
//! `I + M/2! + M²/3! + M³/4! + M⁴/5!`. The first omitted term is `M⁵/6!`: with `‖Ah‖ ≤ 0.3`
//! (lab motor at 4000 rad/s electrical, 50 µs) its relative size is 3·10⁻⁶, far below sensor
//! noise.
//!
//! Evaluation (Cayley–Hamilton): a 2×2 matrix satisfies `M² = τ M − Δ I` with `τ = tr M`,
//! `Δ = det M`, so every power is `Mⁿ = pₙ M + qₙ I` and the series is `c₀ I + c₁ M` with
//!
//! ```text
//! c₁ = 1/2 + τ/6 + τ²/24 + τ³/120 − Δ (1/24 + τ/60)
//! c₀ = 1 − Δ (1/6 + τ/24 + τ²/120) + Δ²/120
//! ```
//!
//! Here `τ = −h (R/L_d + R/L_q)` does not depend on the speed and
//! `Δ = h² (R²/(L_d L_q) + ω_e²)`, so the constants are computed once and a step costs
//! `c₀`, `c₁` (a few products in `ω_e²`), `f = A x + B u`, `A f` and
//! `x⁺ = x + h c₀ f + h² c₁ A f`: about 36 floating-point operations, no division, and a short
//! dependency chain from `x` to `x⁺` (the same polynomial as the nested Horner form, evaluated
//! in another order).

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
    /// `Δ = delta0 + delta2 ω_e²`.
    delta0: f64,
    delta2: f64,
    /// `h c₀ = g0 − Δ (g1 − g2 Δ)`.
    g0: f64,
    g1: f64,
    g2: f64,
    /// `h² c₁ = e0 − e1 Δ`.
    e0: f64,
    e1: f64,
}

impl DqModel {
    /// The model of `m` for steps of `h` seconds (parameters assumed validated).
    pub fn new(m: &MotorModel, h: f64) -> Self {
        let (r_ld, r_lq) = (m.r / m.ld, m.r / m.lq);
        let (lq_ld, ld_lq) = (m.lq / m.ld, m.ld / m.lq);
        let tau = -h * (r_ld + r_lq);
        let h2 = h * h;
        DqModel {
            h,
            r_ld,
            r_lq,
            lq_ld,
            ld_lq,
            inv_ld: 1.0 / m.ld,
            inv_lq: 1.0 / m.lq,
            phi_m: m.phi_m,
            delta0: h2 * r_ld * r_lq,
            delta2: h2 * lq_ld * ld_lq,
            g0: h,
            g1: h * (1.0 / 6.0 + tau / 24.0 + tau * tau / 120.0),
            g2: h / 120.0,
            e0: h2 * (0.5 + tau / 6.0 + tau * tau / 24.0 + tau * tau * tau / 120.0),
            e1: h2 * (1.0 / 24.0 + tau / 60.0),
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
        let delta = self.delta0 + self.delta2 * (omega_e * omega_e);
        let hc0 = self.g0 - delta * (self.g1 - self.g2 * delta);
        let h2c1 = self.e0 - self.e1 * delta;
        // A's speed-dependent entries.
        let a01 = omega_e * self.lq_ld;
        let a10 = -omega_e * self.ld_lq;
        // f = A x + B u.
        let fd = a01 * x.q - self.r_ld * x.d + self.inv_ld * v.d;
        let fq = a10 * x.d - self.r_lq * x.q + self.inv_lq * (v.q - omega_e * self.phi_m);
        // A f.
        let gd = a01 * fq - self.r_ld * fd;
        let gq = a10 * fd - self.r_lq * fq;
        Dq {
            d: x.d + (hc0 * fd + h2c1 * gd),
            q: x.q + (hc0 * fq + h2c1 * gq),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ac6() -> MotorModel {
        crate::motor::params::table4(0.0)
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

    /// The series `x + h Σ Mⁿ f / (n+1)!` by nested Horner products (the direct form).
    fn horner(m: &MotorModel, h: f64, x: Dq, v: Dq, w: f64) -> Dq {
        let (a00, a01, a10, a11) = (-m.r / m.ld, w * m.lq / m.ld, -w * m.ld / m.lq, -m.r / m.lq);
        let fd = a00 * x.d + a01 * x.q + v.d / m.ld;
        let fq = a10 * x.d + a11 * x.q + (v.q - w * m.phi_m) / m.lq;
        let (mut wd, mut wq) = (fd, fq);
        for k in [5.0, 4.0, 3.0, 2.0] {
            let md = h * (a00 * wd + a01 * wq);
            let mq = h * (a10 * wd + a11 * wq);
            wd = fd + md / k;
            wq = fq + mq / k;
        }
        Dq {
            d: x.d + h * wd,
            q: x.q + h * wq,
        }
    }

    #[test]
    fn cayley_hamilton_form_equals_the_nested_series() {
        // Same polynomial, other evaluation order: equal to rounding, over speeds from
        // standstill to 4000 rad/s and currents with both signs, for both paper motors.
        let lab = MotorModel {
            r: 2.0 / 3.0,
            ld: 0.17e-3,
            lq: 0.17e-3,
            phi_m: 1.25e-3,
            np: 4.0,
            i_max: 10.0,
            dead_time_voltage: 0.0,
            dead_time_band: 0.2,
            v_dc: 24.0,
            dead_time_declared: true,
        };
        for m in [ac6(), lab] {
            let h = 50e-6;
            let model = DqModel::new(&m, h);
            for k in 0..200 {
                let w = -4000.0 + 40.0 * k as f64;
                let x = Dq {
                    d: -0.3 * m.i_max * libm::sin(0.7 * k as f64),
                    q: m.i_max * libm::cos(0.3 * k as f64),
                };
                let v = Dq {
                    d: 3.0 * libm::cos(1.1 * k as f64),
                    q: w * m.phi_m + 2.0 * libm::sin(0.9 * k as f64),
                };
                let a = model.predict(x, v, w);
                let b = horner(&m, h, x, v, w);
                let tol = 1e-13 * m.i_max;
                assert!(
                    (a.d - b.d).abs() < tol && (a.q - b.q).abs() < tol,
                    "{a:?} {b:?}"
                );
            }
        }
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
