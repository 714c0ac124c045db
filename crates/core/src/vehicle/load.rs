//! Vertical wheel loads from static weight transfer (eq. 8).

use super::params::VehicleModelParams;

/// Eq. (8): wheel loads FL, FR, RL, RR, N, from the accelerometer readings `ax`, `ay` (m/s²).
///
/// Form implemented (full treads `t`, ERRATA; `l = l_f + l_r`):
/// `F_z,fl/fr = m g l_r/(2l) − m_s a_x h_s/(2l) ∓ k_f m_s a_y h_s / t_f`,
/// `F_z,rl/rr = m g l_f/(2l) + m_s a_x h_s/(2l) ∓ k_r m_s a_y h_s / t_r`.
/// The static part uses the total mass `m` (the paper's `m_s` there drops the unsprung weight,
/// ERRATA); the transfer uses the sprung mass only, i.e. the unsprung masses' own transfer
/// (their centre of gravity lies near the wheel centre, low) is neglected. With `a_y > 0` (a
/// left turn) load moves to the right wheels. A wheel lifting off would need a negative load:
/// loads are floored at 0.
#[inline]
pub fn wheel_loads(p: &VehicleModelParams, ax: f64, ay: f64) -> [f64; 4] {
    LoadTransfer::new(p).loads(ax, ay)
}

/// The factors of eq. (8) for one parameter set, computed once ([`wheel_loads`] at the cost of
/// four multiply-adds per call).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadTransfer {
    /// Static loads of a front and a rear wheel, `m g l_r/(2l)`, `m g l_f/(2l)`, N.
    static_load: [f64; 2],
    /// Longitudinal transfer per wheel per m/s², `m_s h_s/(2l)`, kg.
    longitudinal: f64,
    /// Lateral transfer per front and per rear wheel per m/s², `k m_s h_s/t`, kg.
    lateral: [f64; 2],
}

impl LoadTransfer {
    /// The factors of eq. (8) for `p`.
    pub fn new(p: &VehicleModelParams) -> Self {
        let l = p.wheelbase();
        let roll = p.sprung_mass * p.h_s;
        LoadTransfer {
            static_load: [
                p.mass * p.g * p.lr / (2.0 * l),
                p.mass * p.g * p.lf / (2.0 * l),
            ],
            longitudinal: roll / (2.0 * l),
            lateral: [p.k_f * roll / p.track_f, p.k_r * roll / p.track_r],
        }
    }

    /// Eq. (8): loads FL, FR, RL, RR, N, for accelerometer readings `ax`, `ay` (m/s²).
    #[inline]
    pub fn loads(&self, ax: f64, ay: f64) -> [f64; 4] {
        let [front, rear] = self.static_load;
        let [k_f, k_r] = self.lateral;
        let long = self.longitudinal * ax;
        let (lat_f, lat_r) = (k_f * ay, k_r * ay);
        let floor = |f: f64| if f > 0.0 { f } else { 0.0 };
        [
            floor(front - long - lat_f),
            floor(front - long + lat_f),
            floor(rear + long - lat_r),
            floor(rear + long + lat_r),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn loads_match_hand_calculation_and_balance() {
        let p = VehicleModelParams::default();
        let fz = wheel_loads(&p, 2.0, 3.0);
        // m g l_r / (2 l) = 1850 * 9.80665 * 1.5 / 5.8; m_s a_x h_s / (2l) = 1610*2*0.55/5.8;
        // k_f m_s a_y h_s / t_f = 0.55 * 1610 * 3 * 0.55 / 1.6.
        let st_f = 1850.0 * 9.80665 * 1.5 / 5.8;
        let lon = 1610.0 * 2.0 * 0.55 / 5.8;
        let lat_f = 0.55 * 1610.0 * 3.0 * 0.55 / 1.6;
        assert_relative_eq!(fz[0], st_f - lon - lat_f, epsilon = 1e-9);
        assert_relative_eq!(fz[1], st_f - lon + lat_f, epsilon = 1e-9);
        // The sum is the weight whatever the accelerations.
        assert_relative_eq!(
            fz.iter().sum::<f64>(),
            1850.0 * 9.80665,
            max_relative = 1e-12
        );
        // Pitch moment balance: rear gain x l = m_s a_x h_s.
        let rear_gain = fz[2] + fz[3] - 2.0 * 1850.0 * 9.80665 * 1.4 / 5.8;
        assert_relative_eq!(rear_gain * 2.9, 1610.0 * 2.0 * 0.55, max_relative = 1e-9);
    }

    #[test]
    fn loads_never_go_negative() {
        let fz = wheel_loads(&VehicleModelParams::default(), 0.0, 40.0);
        assert!(fz.iter().all(|f| *f >= 0.0));
        assert_eq!(fz[0], 0.0);
    }
}
