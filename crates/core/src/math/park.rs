//! Clarke and Park transforms in the seed paper's convention (eqs. 31-32).
//!
//! Amplitude-invariant Clarke: `i_α = i_a`, `i_β = (i_a + 2 i_b)/√3` (with `i_a + i_b + i_c = 0`).
//! Park, eq. (31): `[i_d; i_q] = [[sin θ, −cos θ], [cos θ, sin θ]] [i_α; i_β]`, so that at
//! θ = 0 the q axis lies on phase a ("q-on-a", MATLAB's default). Its inverse is the transpose.
//! The same functions transform voltages.
//!
//! The textbook "d-on-a" convention used by most drive firmware has `θ_q-on-a = θ_d-on-a + π/2`
//! (`spec/channels.md`).

use core::f64::consts::FRAC_PI_2;

const SQRT3: f64 = 1.732_050_807_568_877_2;
/// 1/√3 (a product instead of a division in every transform).
const FRAC_1_SQRT3: f64 = 0.577_350_269_189_625_8;

/// A pair in the stationary α-β frame.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct AlphaBeta {
    /// α component (along phase a).
    pub alpha: f64,
    /// β component.
    pub beta: f64,
}

/// A pair in the rotating d-q frame.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Dq {
    /// d (direct, magnet) axis component.
    pub d: f64,
    /// q (quadrature) axis component.
    pub q: f64,
}

/// sin and cos of the electrical angle, computed once and used by several transforms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SinCos {
    /// sin θ.
    pub sin: f64,
    /// cos θ.
    pub cos: f64,
}

impl SinCos {
    /// sin and cos of `theta` (rad).
    #[inline]
    pub fn of(theta: f64) -> Self {
        let (sin, cos) = libm::sincos(theta);
        SinCos { sin, cos }
    }
}

/// Clarke transform of two measured phase currents (eq. 32's right factor).
#[inline]
pub fn clarke(a: f64, b: f64) -> AlphaBeta {
    AlphaBeta {
        alpha: a,
        beta: (a + 2.0 * b) * FRAC_1_SQRT3,
    }
}

/// Inverse Clarke: phases a and b of an α-β pair (c = −a − b).
#[inline]
pub fn inverse_clarke(x: AlphaBeta) -> (f64, f64) {
    (x.alpha, -0.5 * x.alpha + 0.5 * SQRT3 * x.beta)
}

/// Park transform, eq. (31), q-on-a.
#[inline]
pub fn park(x: AlphaBeta, sc: SinCos) -> Dq {
    Dq {
        d: sc.sin * x.alpha - sc.cos * x.beta,
        q: sc.cos * x.alpha + sc.sin * x.beta,
    }
}

/// Inverse Park transform (the transpose of eq. 31's rotation).
#[inline]
pub fn inverse_park(x: Dq, sc: SinCos) -> AlphaBeta {
    AlphaBeta {
        alpha: sc.sin * x.d + sc.cos * x.q,
        beta: -sc.cos * x.d + sc.sin * x.q,
    }
}

/// Phase currents a, b to d-q, eq. (32).
#[inline]
pub fn ab_to_dq(a: f64, b: f64, sc: SinCos) -> Dq {
    park(clarke(a, b), sc)
}

/// d-q to phase currents a, b: the `C` matrix that eq. (37) needs (the inverse of eq. 32).
#[inline]
pub fn dq_to_ab(x: Dq, sc: SinCos) -> (f64, f64) {
    inverse_clarke(inverse_park(x, sc))
}

/// Converts an angle of the d-on-a convention to this crate's q-on-a convention, rad.
#[inline]
pub fn q_on_a_from_d_on_a(theta_d_on_a: f64) -> f64 {
    theta_d_on_a + FRAC_PI_2
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use core::f64::consts::PI;

    #[test]
    fn q_axis_lies_on_phase_a_at_zero_angle() {
        // A current of 1 A in phase a only (b = c = -0.5) at θ = 0 is pure q current.
        let dq = ab_to_dq(1.0, -0.5, SinCos::of(0.0));
        assert_relative_eq!(dq.q, 1.0, epsilon = 1e-12);
        assert_relative_eq!(dq.d, 0.0, epsilon = 1e-12);
    }

    #[test]
    fn balanced_currents_give_constant_dq() {
        // i_a = I cos(θ + φ) etc. with the q-on-a convention gives i_q = I cos φ, i_d = -I sin φ.
        let (amp, phi) = (10.0, 0.3);
        for k in 0..20 {
            let th = k as f64 * 0.37;
            let a = amp * libm::cos(th + phi);
            let b = amp * libm::cos(th + phi - 2.0 * PI / 3.0);
            let dq = ab_to_dq(a, b, SinCos::of(th));
            assert_relative_eq!(dq.q, amp * libm::cos(phi), epsilon = 1e-9);
            assert_relative_eq!(dq.d, -amp * libm::sin(phi), epsilon = 1e-9);
        }
    }

    #[test]
    fn dq_to_ab_inverts_ab_to_dq() {
        let sc = SinCos::of(1.234);
        let (a, b) = dq_to_ab(Dq { d: -3.0, q: 7.5 }, sc);
        let dq = ab_to_dq(a, b, sc);
        assert_relative_eq!(dq.d, -3.0, epsilon = 1e-12);
        assert_relative_eq!(dq.q, 7.5, epsilon = 1e-12);
    }

    #[test]
    fn d_on_a_convention_is_a_quarter_turn_behind() {
        // In d-on-a, phase-a current at θ_d = 0 is pure d current; in q-on-a that angle is π/2.
        let dq = ab_to_dq(1.0, -0.5, SinCos::of(q_on_a_from_d_on_a(0.0)));
        assert_relative_eq!(dq.d, 1.0, epsilon = 1e-12);
        assert_relative_eq!(dq.q, 0.0, epsilon = 1e-12);
    }
}
