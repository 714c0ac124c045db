//! Fast sin and cos for the Park transforms of one motor step (diagnoser and drive plant alike).
//!
//! The angle is reduced to `|r| ≤ π/4` by quarter turns, `r = θ − k π/2` with π/2 split in
//! two parts (Cody & Waite, *Software Manual for the Elementary Functions*, 1980; the first
//! part has 33 significant bits, so `k · PIO2_HI` is exact for `|k| < 2²⁰`). `k` is rounded
//! to the nearest integer by adding and subtracting `1.5 · 2⁵²` (the sum's last mantissa bits
//! are `k mod 4`, the quadrant; no call, no branch); a tie (`r = ±π/4`) may round either way,
//! and both quadrants then give the same values within the polynomial's error.
//!
//! sin and cos of `r` are the minimax polynomials of fdlibm's `__kernel_sin` (degree 13) and
//! `__kernel_cos` (degree 14) (Sun Microsystems 1993, FreeBSD `msun/src/k_sin.c`,
//! `k_cos.c`): `|sin r / r − S(r)| < 2⁻⁵⁸` and `|cos r − C(r)| < 2⁻⁵⁸` on `|r| ≤ π/4`,
//! evaluated in Estrin form (short dependency chains); with rounding the result is within a
//! few units in the last place of libm's. The quadrant is applied as a rotation by a multiple
//! of π/2 (products by 0 and ±1, exact; no branch). This avoids libm's general argument
//! reduction and its branches (a measured angle lies in [0, 2π)); beyond ±10⁶ rad, and for
//! NaN, libm is used.

use crate::math::park::SinCos;

const FRAC_2_PI: f64 = core::f64::consts::FRAC_2_PI;
/// π/2 = PIO2_HI + PIO2_LO (fdlibm `pio2_1`, `pio2_1t`).
const PIO2_HI: f64 = 1.570_796_326_734_125_6;
const PIO2_LO: f64 = 6.077_100_506_506_192e-11;
/// 1.5 · 2⁵²: adding it rounds a number below 2⁵¹ in magnitude to an integer.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

const S1: f64 = -1.666_666_666_666_663_2e-1;
const S2: f64 = 8.333_333_333_322_49e-3;
const S3: f64 = -1.984_126_982_985_795e-4;
const S4: f64 = 2.755_731_370_707_006_8e-6;
const S5: f64 = -2.505_076_025_340_686_3e-8;
const S6: f64 = 1.589_690_995_211_55e-10;

const C1: f64 = 4.166_666_666_666_66e-2;
const C2: f64 = -1.388_888_888_887_411e-3;
const C3: f64 = 2.480_158_728_947_673e-5;
const C4: f64 = -2.755_731_435_139_066_3e-7;
const C5: f64 = 2.087_572_321_298_175e-9;
const C6: f64 = -1.135_964_755_778_819_5e-11;

/// `[cos, sin]` of `q π/2`, `q = 0..4`.
const QUARTER_TURNS: [[f64; 2]; 4] = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]];

/// sin and cos of `theta` (rad).
#[inline]
pub fn sincos(theta: f64) -> SinCos {
    // One comparison, false for NaN too (libm propagates it).
    let in_range = libm::fabs(theta) < 1e6;
    if !in_range {
        return SinCos::of(theta);
    }
    let t = theta * FRAC_2_PI + ROUNDER;
    let k = t - ROUNDER;
    let quadrant = t.to_bits();
    let r = (theta - k * PIO2_HI) - k * PIO2_LO;
    let z = r * r;
    let z2 = z * z;
    let z4 = z2 * z2;
    let ps = (S1 + z * S2) + z2 * (S3 + z * S4) + z4 * (S5 + z * S6);
    let s = r + (r * z) * ps;
    let pc = (C1 + z * C2) + z2 * (C3 + z * C4) + z4 * (C5 + z * C6);
    let c = (1.0 - 0.5 * z) + z2 * pc;
    // Quadrant q = k mod 4: rotate (c, s) by q quarter turns, (a, b) = (cos, sin)(q π/2);
    // the products by 0 and ±1 are exact.
    let [a, b] = QUARTER_TURNS[(quadrant & 3) as usize];
    SinCos {
        sin: a * s + b * c,
        cos: a * c - b * s,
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
        assert!(worst < 1e-15, "{worst}");
        let big = sincos(3e7);
        assert_eq!(big, SinCos::of(3e7));
        assert!(sincos(f64::NAN).sin.is_nan());
        assert!(sincos(f64::INFINITY).cos.is_nan());
    }

    #[test]
    fn quadrant_boundaries_and_ties() {
        // At and next to k π/4 (ties of the rounding) both branches must agree with libm.
        for k in -16..16 {
            let base = k as f64 * core::f64::consts::FRAC_PI_4;
            for th in [
                base,
                base * (1.0 + f64::EPSILON) + 1e-300,
                base * (1.0 - f64::EPSILON) - 1e-300,
            ] {
                let (a, b) = (sincos(th), SinCos::of(th));
                assert!((a.sin - b.sin).abs() < 1e-15, "{th}");
                assert!((a.cos - b.cos).abs() < 1e-15, "{th}");
            }
        }
    }
}
