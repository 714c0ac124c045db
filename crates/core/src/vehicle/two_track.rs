//! The planar two-track model (section 2.1, eqs. 1-3): body accelerations from the four tire
//! forces, ISO 8855 frame, wheels FL, FR, RL, RR, front wheels steered by δ.

use super::params::VehicleModelParams;

/// Time derivatives of the planar body states.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct BodyRates {
    /// `v̇_x`, m/s².
    pub vx_dot: f64,
    /// `v̇_y`, m/s².
    pub vy_dot: f64,
    /// `ψ̈`, rad/s².
    pub yaw_acc: f64,
}

/// Eqs. (1)-(3) with the corrected sign of eq. (1) (ERRATA: the front lateral forces enter the
/// longitudinal balance as `−(F_yfl + F_yfr) sin δ`; they are the body-frame components of
/// tire forces rotated by δ):
///
/// `m (v̇_x − ψ̇ v_y) = (F_xfl + F_xfr) cos δ − (F_yfl + F_yfr) sin δ + F_xrl + F_xrr`
/// `m (v̇_y + ψ̇ v_x) = (F_xfl + F_xfr) sin δ + (F_yfl + F_yfr) cos δ + F_yrl + F_yrr`
/// `I_z ψ̈ = l_f [(F_yfl + F_yfr) cos δ + (F_xfl + F_xfr) sin δ] − l_r (F_yrl + F_yrr)
///          + b_f [(F_yfl − F_yfr) sin δ + (F_xfr − F_xfl) cos δ] + b_r (F_xrr − F_xrl)`
///
/// with the half treads `b` as moment arms. `fx`, `fy` are tire-frame forces, N.
pub fn body_rates(
    p: &VehicleModelParams,
    steer: f64,
    vx: f64,
    vy: f64,
    yaw_rate: f64,
    fx: &[f64; 4],
    fy: &[f64; 4],
) -> BodyRates {
    let (s, c) = (libm::sin(steer), libm::cos(steer));
    let [fxfl, fxfr, fxrl, fxrr] = *fx;
    let [fyfl, fyfr, fyrl, fyrr] = *fy;
    let [bf, br] = p.half_tracks();
    let long = (fxfl + fxfr) * c - (fyfl + fyfr) * s + fxrl + fxrr;
    let lat = (fxfl + fxfr) * s + (fyfl + fyfr) * c + fyrl + fyrr;
    let yaw = p.lf * ((fyfl + fyfr) * c + (fxfl + fxfr) * s) - p.lr * (fyrl + fyrr)
        + bf * ((fyfl - fyfr) * s + (fxfr - fxfl) * c)
        + br * (fxrr - fxrl);
    BodyRates {
        vx_dot: yaw_rate * vy + long / p.mass,
        vy_dot: -yaw_rate * vx + lat / p.mass,
        yaw_acc: yaw / p.i_z,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn straight_drive_accelerates_without_yaw() {
        let p = VehicleModelParams::default();
        let r = body_rates(&p, 0.0, 10.0, 0.0, 0.0, &[500.0; 4], &[0.0; 4]);
        assert_relative_eq!(r.vx_dot, 2000.0 / 1850.0, epsilon = 1e-12);
        assert_relative_eq!(r.vy_dot, 0.0, epsilon = 1e-12);
        assert_relative_eq!(r.yaw_acc, 0.0, epsilon = 1e-12);
    }

    #[test]
    fn steered_lateral_forces_brake_and_torque_vectoring_yaws() {
        let p = VehicleModelParams::default();
        // Lateral force of the steered front wheels has a rearward body component.
        let d = 0.1;
        let r = body_rates(
            &p,
            d,
            10.0,
            0.0,
            0.0,
            &[0.0; 4],
            &[1000.0, 1000.0, 0.0, 0.0],
        );
        assert_relative_eq!(r.vx_dot, -2000.0 * libm::sin(d) / 1850.0, epsilon = 1e-12);
        assert_relative_eq!(r.vy_dot, 2000.0 * libm::cos(d) / 1850.0, epsilon = 1e-12);
        assert_relative_eq!(
            r.yaw_acc,
            1.4 * 2000.0 * libm::cos(d) / 3000.0,
            epsilon = 1e-12
        );
        // More drive on the right wheels turns the car left: M = b ΔF (both axles).
        let r = body_rates(
            &p,
            0.0,
            10.0,
            0.0,
            0.0,
            &[0.0, 100.0, 0.0, 100.0],
            &[0.0; 4],
        );
        assert_relative_eq!(r.yaw_acc, 2.0 * 0.8 * 100.0 / 3000.0, epsilon = 1e-12);
    }
}
