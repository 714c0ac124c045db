//! sin and cos of the measured electrical angle for the Park transforms of one step.
//!
//! The angle is reduced to `|r| ≤ π/4` by quarter turns (`r = θ − k π/2`, π/2 split in two
//! parts, Cody & Waite, *Software Manual for the Elementary Functions*, 1980) and sin, cos of
//! `r` are their Taylor polynomials to degree 13 and 14 (Estrin's scheme): truncation error below
//! `(π/4)^15/15! = 2.5·10⁻¹⁴`. That is far below the resolver's 1.5 mrad step and the sensor
//! noise, and avoids libm's general argument reduction (the measured angle lies in
//! [0, 2π)); beyond ±10⁶ rad, libm is used.

use crate::math::park::SinCos;

const FRAC_2_PI: f64 = core::f64::consts::FRAC_2_PI;
/// π/2 = PIO2_HI + PIO2_LO (PIO2_HI has 33 significant bits, so `k · PIO2_HI` is exact).
const PIO2_HI: f64 = 1.570_796_326_734_125_6;
const PIO2_LO: f64 = 6.077_100_506_506_192e-11;

/// sin and cos of `theta` (rad).
#[inline]
pub fn sincos(theta: f64) -> SinCos {
    // Also NaN: libm propagates it.
    if libm::fabs(theta) >= 1e6 || theta.is_nan() {
        return SinCos::of(theta);
    }
    let k = libm::round(theta * FRAC_2_PI);
    let r = (theta - k * PIO2_HI) - k * PIO2_LO;
    // Degree 13 / 14 polynomials in Estrin form (short dependency chains).
    let z = r * r;
    let z2 = z * z;
    let z4 = z2 * z2;
    let s01 = 1.0 - z * (1.0 / 6.0);
    let s23 = 1.0 / 120.0 - z * (1.0 / 5040.0);
    let s45 = 1.0 / 362_880.0 - z * (1.0 / 39_916_800.0);
    let s6 = 1.0 / 6_227_020_800.0;
    let s = r * ((s01 + z2 * s23) + z4 * (s45 + z2 * s6));
    let c01 = 1.0 - z * 0.5;
    let c23 = 1.0 / 24.0 - z * (1.0 / 720.0);
    let c45 = 1.0 / 40_320.0 - z * (1.0 / 3_628_800.0);
    let c67 = 1.0 / 479_001_600.0 - z * (1.0 / 87_178_291_200.0);
    let c = (c01 + z2 * c23) + z4 * (c45 + z2 * c67);
    // Quadrant k mod 4 (k is an integer below 10⁶ in magnitude).
    match (k as i64) & 3 {
        0 => SinCos { sin: s, cos: c },
        1 => SinCos { sin: c, cos: -s },
        2 => SinCos { sin: -s, cos: -c },
        _ => SinCos { sin: -c, cos: s },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_libm_over_many_turns() {
        let mut worst = 0.0f64;
        for k in -200_000..200_000 {
            let th = k as f64 * 1.3e-4 * 7.0;
            let a = sincos(th);
            let b = SinCos::of(th);
            worst = worst.max((a.sin - b.sin).abs()).max((a.cos - b.cos).abs());
        }
        assert!(worst < 1e-13, "{worst}");
        let big = sincos(3e7);
        assert_eq!(big, SinCos::of(3e7));
        assert!(sincos(f64::NAN).sin.is_nan());
    }
}
