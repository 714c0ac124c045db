//! Wheel-dynamics residuals r1-r4 (eq. 10, force from eq. 14 with the online `k_x`) and r9-r12
//! (eqs. 25-29, force from eq. 4 with the nominal `k_x`), and the input filter they share with
//! the `k_x` regression (eq. 13).
//!
//! Form implemented, for wheel i, with `LP_T(s) = 1 / (T s + 1)` on every measured input:
//!
//! `r_i = (LP{T_m,i} − r_eff F_x,i − M_yrr,i) / I_ω − Δ LP{ω_i} / Δt`,
//! `F_x,i = k_x F_z,i(LP{a_x}, LP{a_y}) tanh(ε_x κ_i(LP{ω_i}, LP{v_x}, LP{ψ̇}))`.
//!
//! Eq. (10) needs `ω̇_w` of a measured signal, so it is differentiated through the filter: the
//! backward difference of `LP{ω}` is exactly the discrete filtered derivative `s / (T s + 1)`
//! (the filter's state is shared), and every model input carries the same lag `LP_T` (ERRATA),
//! so the residual stays at zero wherever eq. (9) holds. The slips are formed from filtered
//! speeds rather than filtering a slip formed from raw ones: at 20 km/h the driving slip is
//! ~0.1 %, while one sample of wheel-speed noise (0.02 rad/s) or of `v_x` quantisation
//! (0.01 m/s) is a slip error of the same size. The ratio of two equally lagged speeds is the
//! lagged ratio to first order, and the force law is linear in that range, so both sides of the
//! residual keep one lag; in the non-linear range the difference is a model error like any
//! other. `T_m,i` is the torque command (ERRATA), `M_yrr = (f_roll + f_roll,v |v_x|) F_z r_eff`.
//!
//! r1-r4 take `F_x,i = k̂_x F_z,i tanh(ε_x κ_i)` with `k̂_x` from [`super::kx`]: through `k̂_x`
//! they see every wheel speed and `a_x` (Table 2). r9-r12 take the nominal `k_x` ("assuming k_x
//! is a known value", eq. 25), so wheel i's r_{8+i} sees only its own wheel speed. A drive-torque
//! fault of wheel i moves `T_m,i` against the delivered torque and so `r_i` and `r_{8+i}` only
//! (the slips stay true, so `k̂_x` stays right); a wheel-speed offset moves `κ_i`, hence `r_i`,
//! `r_{8+i}` and, through `k̂_x`, the other r1-r4: Table 2's columns.

use super::inputs::ConditionedInputs;
use crate::math::filter::LowPassBank;

/// Lanes of the input filter: ω FL..RR, T FL..RR, v_x, ψ̇, a_x, a_y, δ.
const LANES: usize = 13;

/// The measured inputs of the wheel residuals and of the `k_x` regression, all through one
/// low-pass `LP_T`, and the filtered wheel accelerations.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FilteredInputs {
    /// `LP{ω}` FL..RR, rad/s.
    pub omega: [f64; 4],
    /// `LP{T_m}` FL..RR, N·m.
    pub torque: [f64; 4],
    /// `LP{v_x}`, m/s.
    pub vx: f64,
    /// `LP{ψ̇}`, rad/s.
    pub yaw_rate: f64,
    /// `LP{a_x}`, m/s².
    pub ax: f64,
    /// `LP{a_y}`, m/s².
    pub ay: f64,
    /// `LP{δ}`, rad.
    pub steer: f64,
    /// `Δ LP{ω} / Δt` FL..RR: the filtered derivative `s / (T s + 1)` of ω, rad/s².
    pub omega_dot: [f64; 4],
}

/// The input filter of the wheel residuals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelFilter {
    lp: LowPassBank<LANES>,
    prev_omega: Option<[f64; 4]>,
    inv_dt: f64,
}

impl WheelFilter {
    /// A filter of time constant `tc` (s) at step `dt` (s).
    pub fn new(dt: f64, tc: f64) -> Self {
        WheelFilter {
            lp: LowPassBank::new(dt, tc),
            prev_omega: None,
            inv_dt: 1.0 / dt,
        }
    }

    /// Filters one conditioned (finite) sample.
    #[inline]
    pub fn update(&mut self, x: &ConditionedInputs) -> FilteredInputs {
        let [o0, o1, o2, o3] = x.omega;
        let [t0, t1, t2, t3] = x.torque;
        let y = self.lp.update(&[
            o0, o1, o2, o3, t0, t1, t2, t3, x.vx, x.yaw_rate, x.ax, x.ay, x.steer,
        ]);
        let [w0, w1, w2, w3, q0, q1, q2, q3, vx, yaw_rate, ax, ay, steer] = y;
        let omega = [w0, w1, w2, w3];
        let prev = self.prev_omega.unwrap_or(omega);
        self.prev_omega = Some(omega);
        let k = self.inv_dt;
        let [p0, p1, p2, p3] = prev;
        FilteredInputs {
            omega,
            torque: [q0, q1, q2, q3],
            vx,
            yaw_rate,
            ax,
            ay,
            steer,
            omega_dot: [(w0 - p0) * k, (w1 - p1) * k, (w2 - p2) * k, (w3 - p3) * k],
        }
    }
}
