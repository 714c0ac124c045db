//! Angle helpers.

use core::f64::consts::{PI, TAU};

/// Wraps an angle to [0, 2π) rad. Non-finite input is returned unchanged (a flagged sample stays
/// flagged).
#[inline]
pub fn wrap_2pi(a: f64) -> f64 {
    // Fast paths for angles that are at most a turn outside the range (every step of a drive).
    if (0.0..TAU).contains(&a) {
        return a;
    }
    if (-TAU..0.0).contains(&a) {
        let w = a + TAU;
        return if w >= TAU { 0.0 } else { w };
    }
    if (TAU..2.0 * TAU).contains(&a) {
        return a - TAU;
    }
    if !a.is_finite() {
        return a;
    }
    let w = a - TAU * libm::floor(a / TAU);
    // floor can round so that w == TAU exactly for tiny negative a.
    if w >= TAU { 0.0 } else { w }
}

/// Wraps an angle difference to [-π, π) rad.
#[inline]
pub fn wrap_pi(a: f64) -> f64 {
    wrap_2pi(a + PI) - PI
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_2pi_stays_in_range() {
        for a in [-1e-18, -7.0, -TAU, 0.0, 1.0, TAU, 13.0, 1e6] {
            let w = wrap_2pi(a);
            assert!((0.0..TAU).contains(&w), "{a} -> {w}");
            assert!(libm::fabs(libm::sin(w) - libm::sin(a)) < 1e-9);
        }
        assert!(wrap_2pi(f64::NAN).is_nan());
    }

    #[test]
    fn wrap_pi_is_symmetric() {
        assert!((wrap_pi(PI + 0.1) - (-PI + 0.1)).abs() < 1e-12);
        assert!((wrap_pi(-0.1) + 0.1).abs() < 1e-12);
    }
}
