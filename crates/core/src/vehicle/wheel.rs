//! Wheel spin dynamics (section 2.3, eq. 9).

/// Eq. (9): `ω̇_w = (T_m − r_eff F_x − M_yrr) / I_ω`, rad/s², for drive torque `t_m` (N·m at the
/// wheel), tire force `fx` (N), rolling-resistance moment `m_rr` (N·m), radius `r_eff` (m) and
/// spin inertia `i_w` (kg·m²).
#[inline]
pub fn wheel_acceleration(t_m: f64, fx: f64, m_rr: f64, r_eff: f64, i_w: f64) -> f64 {
    (t_m - r_eff * fx - m_rr) / i_w
}

/// Speed below which the rolling-resistance moment fades out linearly, rad/s.
pub const ROLLING_FADE_SPEED: f64 = 1.0;

/// The rolling-resistance moment of eq. (9), N·m: `f_roll F_z r_eff`, opposing the rotation and
/// fading linearly to zero below [`ROLLING_FADE_SPEED`] so that it has no jump at standstill.
#[inline]
pub fn rolling_resistance(f_roll: f64, fz: f64, r_eff: f64, omega: f64) -> f64 {
    let s = (omega / ROLLING_FADE_SPEED).clamp(-1.0, 1.0);
    f_roll * fz * r_eff * s
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn wheel_balance_matches_hand_calculation() {
        // (100 - 0.32 * 250 - 10) / 1.3 = 10 / 1.3.
        assert_relative_eq!(
            wheel_acceleration(100.0, 250.0, 10.0, 0.32, 1.3),
            10.0 / 1.3
        );
        assert_relative_eq!(rolling_resistance(0.01, 4000.0, 0.3, 20.0), 12.0);
        assert_relative_eq!(rolling_resistance(0.01, 4000.0, 0.3, -20.0), -12.0);
        assert_relative_eq!(rolling_resistance(0.01, 4000.0, 0.3, 0.5), 6.0);
    }
}
