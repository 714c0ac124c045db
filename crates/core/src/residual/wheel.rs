//! Wheel-dynamics residuals r1-r4 (eq. 10, force from eq. 14 with the online `k_x`) and r9-r12
//! (eqs. 25-29, force from eq. 4 with the nominal `k_x`).
//!
//! Form implemented, for wheel i:
//!
//! `r_i = LP_T{ (T_m,i − r_eff F_x,i − M_yrr,i) / I_ω } − D_T{ ω_i }`
//!
//! with `D_T(s) = s / (T s + 1)` and `LP_T(s) = 1 / (T s + 1)` of the same `T`: eq. (10) needs
//! `ω̇_w` of a measured signal, so it is differentiated through a filter and the model side is
//! given the same lag (ERRATA), which keeps the residual at zero wherever eq. (9) holds.
//! `T_m,i` is the torque command (ERRATA), `M_yrr = f_roll F_z r_eff` (0 gives the paper's
//! form, which leaves rolling resistance to the threshold).
//!
//! r1-r4 take `F_x,i = k̂_x F_z,i tanh(ε_x κ_i)` with `k̂_x` from [`super::kx`]: through `k̂_x`
//! they see every wheel speed and `a_x` (Table 2). r9-r12 take the nominal `k_x` ("assuming k_x
//! is a known value", eq. 25), so wheel i's r_{8+i} sees only its own wheel speed. A drive-torque
//! fault of wheel i moves `T_m,i` against the delivered torque and so `r_i` and `r_{8+i}` only
//! (the slips stay true, so `k̂_x` stays right); a wheel-speed offset moves `κ_i`, hence `r_i`,
//! `r_{8+i}` and, through `k̂_x`, the other r1-r4: Table 2's columns.

use crate::math::filter::{DerivativeBank, LowPassBank};

/// Filters of the eight wheel residuals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelResiduals {
    /// Model sides: online force FL..RR, then nominal force FL..RR.
    model: LowPassBank<8>,
    accel: DerivativeBank<4>,
}

impl WheelResiduals {
    /// Filters of time constant `tc` (s) at step `dt` (s).
    pub fn new(dt: f64, tc: f64) -> Self {
        WheelResiduals {
            model: LowPassBank::new(dt, tc),
            accel: DerivativeBank::new(dt, tc),
        }
    }

    /// One step. `online`, `nominal`: model wheel accelerations `(T − r F_x − M_yrr)/I_ω` with
    /// the two force estimates (rad/s²); `omega`: measured wheel speeds (rad/s). Writes r1-r4
    /// into `r_online` and r9-r12 into `r_nominal`.
    #[inline]
    pub fn update(
        &mut self,
        online: &[f64; 4],
        nominal: &[f64; 4],
        omega: &[f64; 4],
        r_online: &mut [f64; 4],
        r_nominal: &mut [f64; 4],
    ) {
        let [a0, a1, a2, a3] = *online;
        let [b0, b1, b2, b3] = *nominal;
        let [m0, m1, m2, m3, n0, n1, n2, n3] = self.model.update(&[a0, a1, a2, a3, b0, b1, b2, b3]);
        let [d0, d1, d2, d3] = self.accel.update(omega);
        *r_online = [m0 - d0, m1 - d1, m2 - d2, m3 - d3];
        *r_nominal = [n0 - d0, n1 - d1, n2 - d2, n3 - d3];
    }
}
