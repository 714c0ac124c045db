//! Residual r8 (eq. 24): `v_x − v_x,GPS`.
//!
//! The GPS speed is a step signal held between fixes (10 Hz), so comparing it with the
//! continuous `v_x` would leave a hold error of `v̇_x` times up to one fix period. Both sides are
//! therefore compared at the fix instants: a fix is detected as a change of the held GPS value,
//! `v_x` is sampled and held at that instant, and
//!
//! `r8 = LP_T8{ v_x,held − v_x,GPS }`.
//!
//! A GPS value that stops changing for longer than the stale time (a stuck receiver, or a
//! repeated identical fix) no longer holds `v_x`: then `v_x` enters as it is, so that a frozen
//! GPS speed is compared with the moving vehicle.

use crate::math::filter::LowPass;

/// State of r8.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GpsResidual {
    lp: LowPass,
    last_gps: Option<u64>,
    vx_at_fix: f64,
    since_fix: f64,
    stale: f64,
}

impl GpsResidual {
    /// Low-pass `tc` (s) at step `dt`; `stale_time` (s) after which the held `v_x` is released.
    pub fn new(dt: f64, tc: f64, stale_time: f64) -> Self {
        GpsResidual {
            lp: LowPass::new(dt, tc),
            last_gps: None,
            vx_at_fix: 0.0,
            since_fix: 0.0,
            stale: stale_time,
        }
    }

    /// One step with the held (finite) values; `gps_ok` is false while the GPS speed is not
    /// usable: fixes are still tracked, so that the first usable step compares at the right
    /// instant, but the residual holds.
    #[inline]
    pub fn update(&mut self, dt: f64, vx: f64, gps: f64, gps_ok: bool) -> f64 {
        let bits = gps.to_bits();
        if self.last_gps != Some(bits) {
            self.last_gps = Some(bits);
            self.vx_at_fix = vx;
            self.since_fix = 0.0;
        } else {
            self.since_fix += dt;
        }
        if !gps_ok {
            return self.lp.value();
        }
        let v = if self.since_fix > self.stale {
            vx
        } else {
            self.vx_at_fix
        };
        self.lp.update(v - gps)
    }
}
