//! The paper's non-linear simple tire model (section 2.2, eqs. 4-5): forces are a hyperbolic
//! tangent of the slip, scaled by the vertical load.

/// Tanh tire model with factors `k_x`, `ε_x`, `k_y`, `ε_y`.
///
/// In the linear interval the longitudinal slip stiffness is `k_x ε_x F_z` (N per unit slip)
/// and the cornering stiffness `k_y ε_y F_z` (N/rad); `k_x F_z`, `k_y F_z` are the saturation
/// forces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TanhTire {
    /// Longitudinal factor k_x (eq. 4).
    pub k_x: f64,
    /// Longitudinal slip factor ε_x (eq. 4).
    pub eps_x: f64,
    /// Lateral factor k_y (eq. 5).
    pub k_y: f64,
    /// Lateral slip factor ε_y (eq. 5), 1/rad.
    pub eps_y: f64,
}

impl TanhTire {
    /// Eq. (4): `F_x = k_x F_z tanh(ε_x κ)`, N, for vertical load `fz` (N) and slip `kappa`.
    #[inline]
    pub fn fx(&self, fz: f64, kappa: f64) -> f64 {
        self.k_x * fz * libm::tanh(self.eps_x * kappa)
    }

    /// Eq. (5): `F_y = k_y F_z tanh(ε_y α)`, N, for vertical load `fz` (N) and slip angle
    /// `alpha` (rad).
    #[inline]
    pub fn fy(&self, fz: f64, alpha: f64) -> f64 {
        self.k_y * fz * libm::tanh(self.eps_y * alpha)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const TIRE: TanhTire = TanhTire {
        k_x: 1.0,
        eps_x: 17.0,
        k_y: 0.9,
        eps_y: 10.0,
    };

    #[test]
    fn forces_match_hand_calculations() {
        // tanh(17 * 0.02) = tanh(0.34) = 0.327477...; x 1.0 x 4000 N.
        assert_relative_eq!(TIRE.fx(4000.0, 0.02), 1309.9097, epsilon = 1e-3);
        // tanh(10 * -0.05) = -0.462117...; x 0.9 x 5000 N.
        assert_relative_eq!(TIRE.fy(5000.0, -0.05), -2079.5267, epsilon = 1e-3);
        // Linear interval: slope k_x eps_x F_z.
        assert_relative_eq!(
            TIRE.fx(4000.0, 1e-6) / 1e-6,
            17.0 * 4000.0,
            max_relative = 1e-9
        );
        // Saturation at k F_z.
        assert_relative_eq!(TIRE.fx(4000.0, 1.0), 4000.0, max_relative = 1e-12);
        assert_relative_eq!(TIRE.fy(4000.0, -3.0), -3600.0, max_relative = 1e-12);
    }
}
