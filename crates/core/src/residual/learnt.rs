//! What the residual generator has learnt so far, read-only: the online and the calibrated
//! `k_x`, the online mass, the yaw-rate and accelerometer offsets, the rolling-radius slip
//! offsets, with the nominal values they started from. For long-run checks (the soak) and
//! tools; nothing here changes the generator.

use super::ResidualGenerator;

/// A snapshot of the learnt quantities of [`ResidualGenerator`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Learnt {
    /// Online `k_x` (eq. 13), -.
    pub kx: f64,
    /// Calibrated "known" `k_x` of r9-r12 ([`super::kx_calibration`]), -.
    pub kx_calibrated: f64,
    /// The nominal `k_x` both start from, -.
    pub kx_nominal: f64,
    /// Online vehicle mass ([`super::mass`]), kg.
    pub mass: f64,
    /// The nominal mass, kg.
    pub mass_nominal: f64,
    /// Yaw-rate sensor offset, rad/s.
    pub yaw_offset: f64,
    /// Its plausibility bound, rad/s.
    pub yaw_offset_max: f64,
    /// Longitudinal accelerometer offset, m/s².
    pub ax_offset: f64,
    /// Its plausibility bound, m/s².
    pub ax_offset_max: f64,
    /// Rolling-radius slip offsets FL, FR, RL, RR ([`super::radius`]), -.
    pub radius_offset: [f64; 4],
}

impl ResidualGenerator {
    /// The learnt quantities now.
    pub fn learnt(&self) -> Learnt {
        Learnt {
            kx: self.kx.value(),
            kx_calibrated: self.kx_cal.value(),
            kx_nominal: self.p.k_x,
            mass: self.mass.value(),
            mass_nominal: self.p.mass,
            yaw_offset: self.yaw_offset.value(),
            yaw_offset_max: self.yaw_offset.max(),
            ax_offset: self.ax_offset.value(),
            ax_offset_max: self.ax_offset.max(),
            radius_offset: self.radius.offsets(),
        }
    }
}
