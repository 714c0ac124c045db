//! Residuals r5-r7 (eqs. 21-23) from the linear bicycle model of eq. (20), which the drive
//! torques do not enter, so that motor faults cannot move them.
//!
//! Forms implemented (`v_y,est`, `ψ̇_est`, `v̇_y,est` from eq. 20 driven by the measured `δ` and
//! `v_x`):
//!
//! - r5 = `LP_T5{ ψ̇ − ψ̇_est }` (eq. 21);
//! - r6 = `LP_T{ a_x + ψ̇ v_y,est } − D_T{ v_x }` (eq. 22: `a_x − (v̇_x − ψ̇ v_y,est)`, with
//!   `v̇_x` through the filtered derivative and the same lag on the other terms);
//! - r7 = `LP_T5{ a_y − v̇_y,est − ψ̇ v_x }` (eq. 23).
//!
//! The products in eqs. (22)-(23) use the *measured* yaw rate: the paper writes
//! `r6(a_x, ψ̇, δ_f, v_x)`, `r7(a_y, ψ̇, δ_f, v_x)` and Table 2 marks ψ̇ for both, which with
//! `ψ̇_est` there would not hold (ψ̇_est depends on δ and v_x only). Below the speed gate eq.
//! (20) is singular (1/v_x); it then runs at the gate speed, so its states stay finite, and the
//! caller marks r5-r7 not evaluable.

use crate::math::filter::{Derivative, LowPass, LowPassBank};
use crate::vehicle::{Bicycle, BicycleCoefficients, VehicleModelParams};

/// Estimator and filters of r5-r7.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LateralResiduals {
    model: BicycleCoefficients,
    bicycle: Bicycle,
    steer_prev: Option<f64>,
    /// The low-passes of r5 and r7 (one time constant).
    r5_r7: LowPassBank<2>,
    r6_model: LowPass,
    r6_accel: Derivative,
}

/// What [`LateralResiduals::update`] returns.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LateralOutput {
    /// r5, rad/s.
    pub r5: f64,
    /// r6, m/s².
    pub r6: f64,
    /// r7, m/s².
    pub r7: f64,
    /// `v_y,est`, m/s.
    pub vy_est: f64,
    /// `ψ̇_est`, rad/s.
    pub yaw_rate_est: f64,
}

impl LateralResiduals {
    /// Eq. (20) with the nominal parameters `p`; filters: `tc` (s) for r6's derivative pair,
    /// `lateral_tc` (s) for r5 and r7.
    pub fn new(p: &VehicleModelParams, dt: f64, tc: f64, lateral_tc: f64) -> Self {
        LateralResiduals {
            model: BicycleCoefficients::new(p),
            bicycle: Bicycle::default(),
            steer_prev: None,
            r5_r7: LowPassBank::new(dt, lateral_tc),
            r6_model: LowPass::new(dt, tc),
            r6_accel: Derivative::new(dt, tc),
        }
    }

    /// One step with the (held, finite) measurements and `v_model = max(v_x, v_gate)` (> 0).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn update(
        &mut self,
        dt: f64,
        v_model: f64,
        ax: f64,
        ay: f64,
        yaw_rate: f64,
        vx: f64,
        steer: f64,
    ) -> LateralOutput {
        let prev = self.steer_prev.unwrap_or(steer);
        self.steer_prev = Some(steer);
        let [vy_dot, _] = self
            .bicycle
            .step_with(&self.model, v_model, prev, steer, dt);
        let (vy, yaw_est) = (self.bicycle.vy, self.bicycle.yaw_rate);
        let [r5, r7] = self
            .r5_r7
            .update(&[yaw_rate - yaw_est, ay - vy_dot - yaw_rate * vx]);
        LateralOutput {
            r5,
            r6: self.r6_model.update(ax + yaw_rate * vy) - self.r6_accel.update(vx),
            r7,
            vy_est: vy,
            yaw_rate_est: yaw_est,
        }
    }
}
