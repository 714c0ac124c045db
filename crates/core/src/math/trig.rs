//! Fast sin and cos for the Park transforms of one motor step (diagnoser and drive plant alike).
//!
//! Table and short polynomial (the method of Tang, "Table-driven implementation of the
//! exponential function", and of most vendor libms for sin/cos): the angle is split as
//! `θ = k h + r` with `h = 2π/256` and `|r| ≤ h/2 = π/256`, where `k` is rounded to the nearest
//! integer by adding and subtracting `1.5 · 2⁵²` (the sum's last mantissa bits are `k mod 256`,
//! the table index; no call, no branch) and `k h` is taken off in two parts (Cody & Waite,
//! *Software Manual for the Elementary Functions*, 1980; the first part has 26 significant
//! bits, so `k · H_HI` is exact for `|k| < 2²⁷`, i.e. `|θ| < 3·10⁶` rad). Then
//!
//! ```text
//! sin θ = S_k + (S_k (cos r − 1) + C_k sin r),   cos θ = C_k + (C_k (cos r − 1) − S_k sin r)
//! ```
//!
//! with `(C_k, S_k) = (cos, sin)(k h)` from [`TABLE`] and the Taylor polynomials
//! `sin r ≈ r − r³/6 + r⁵/120` (next term `r⁷/5040 < 5·10⁻¹⁸`) and
//! `cos r − 1 ≈ −r²/2 + r⁴/24 − r⁶/720` (next term `r⁸/40320 < 2·10⁻²⁰`). The result is within
//! a few units in the last place of libm's (the table entries are within one). About half the
//! operations of a degree-13/14 minimax kernel on `|r| ≤ π/4`, and no quadrant logic: this runs
//! twice per motor step (drive and diagnoser), eight times per 50 µs for a vehicle. Beyond
//! ±10⁶ rad, and for NaN, libm is used.

use crate::math::park::SinCos;

/// Table entries per turn.
const STEPS: usize = 256;
/// `STEPS / 2π`, 1/rad.
const STEPS_PER_RAD: f64 = STEPS as f64 / core::f64::consts::TAU;
/// `h = 2π / STEPS` (rad), rounded to 26 significant bits.
const H_HI: f64 =
    f64::from_bits((core::f64::consts::TAU / STEPS as f64).to_bits() & !((1 << 27) - 1));
/// 2π − `TAU` (fdlibm's `pio2_1t`-style tail of 2π): `TAU` is 2π rounded to 53 bits.
const TAU_TAIL: f64 = 2.449_293_598_294_706_4e-16;
/// `h − H_HI` (rad), with the tail of 2π that `TAU` leaves out (else `k h` would be off by
/// `k · 10⁻¹⁸` rad, 4·10⁻¹⁴ at 1,000 rad).
const H_LO: f64 = ((core::f64::consts::TAU - STEPS as f64 * H_HI) + TAU_TAIL) / STEPS as f64;
/// 1.5 · 2⁵²: adding it rounds a number below 2⁵¹ in magnitude to an integer.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// `[cos, sin]` of `k · 2π/256`, `k = 0..256`, built at compile time from fdlibm's kernels
/// on the first octant and the symmetries of the circle (each entry within one unit in the
/// last place).
pub const TABLE: [[f64; 2]; STEPS] = {
    let quarter = STEPS / 4;
    let mut t = [[0.0; 2]; STEPS];
    let mut k = 0;
    while k < STEPS {
        let m = k % quarter;
        // [cos, sin] of m h, 0 ≤ m h < π/2, from the octant kernel.
        let [c, s] = if 2 * m <= quarter {
            octant(m)
        } else {
            let [c, s] = octant(quarter - m);
            [s, c]
        };
        // Rotate by the quadrant k / quarter (exact).
        t[k] = match k / quarter {
            0 => [c, s],
            1 => [-s, c],
            2 => [-c, -s],
            _ => [s, -c],
        };
        k += 1;
    }
    t
};

/// `[cos, sin]` of `m h` for `m ≤ STEPS/8` (`m h ≤ π/4`). The angle is `a + e` with
/// `a = m · H_HI` exact and `e` the rest of `m h` (below 10⁻⁹ rad), taken to first order.
const fn octant(m: usize) -> [f64; 2] {
    let mf = m as f64;
    let a = mf * H_HI;
    let e = mf * H_LO;
    let [c, s] = kernel(a);
    [c - e * s, s + e * c]
}

/// `[cos r, sin r]` for `|r| ≤ π/4`: fdlibm's `__kernel_cos` (degree 14, with its
/// compensated `1 − r²/2`) and `__kernel_sin` (degree 13) (Sun Microsystems 1993, FreeBSD
/// `msun/src/k_cos.c`, `k_sin.c`; both polynomials within 2⁻⁵⁸, the results within one unit in
/// the last place).
const fn kernel(r: f64) -> [f64; 2] {
    const S: [f64; 6] = [
        -1.666_666_666_666_663_2e-1,
        8.333_333_333_322_49e-3,
        -1.984_126_982_985_795e-4,
        2.755_731_370_707_006_8e-6,
        -2.505_076_025_340_686_3e-8,
        1.589_690_995_211_55e-10,
    ];
    const C: [f64; 6] = [
        4.166_666_666_666_66e-2,
        -1.388_888_888_887_411e-3,
        2.480_158_728_947_673e-5,
        -2.755_731_435_139_066_3e-7,
        2.087_572_321_298_175e-9,
        -1.135_964_755_778_819_5e-11,
    ];
    let z = r * r;
    let sin_tail = S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5])));
    let sin = r + (z * r) * (S[0] + z * sin_tail);
    let cos_tail = z * (C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5])))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let cos = w + (((1.0 - w) - hz) + z * cos_tail);
    [cos, sin]
}

/// sin and cos of `theta` (rad).
#[inline]
pub fn sincos(theta: f64) -> SinCos {
    // One comparison, false for NaN too (libm propagates it).
    let in_range = libm::fabs(theta) < 1e6;
    if !in_range {
        return SinCos::of(theta);
    }
    let t = theta * STEPS_PER_RAD + ROUNDER;
    let k = t - ROUNDER;
    let index = (t.to_bits() as usize) & (STEPS - 1);
    let r = (theta - k * H_HI) - k * H_LO;
    let z = r * r;
    let sin_r = r + (r * z) * (-1.0 / 6.0 + z * (1.0 / 120.0));
    let cos_r_m1 = z * (-0.5 + z * (1.0 / 24.0 - z * (1.0 / 720.0)));
    let [c, s] = TABLE[index];
    SinCos {
        sin: s + (s * cos_r_m1 + c * sin_r),
        cos: c + (c * cos_r_m1 - s * sin_r),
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

    /// One unit in the last place of `x`.
    fn ulp(x: f64) -> f64 {
        let bits = x.abs().to_bits() & 0x7ff0_0000_0000_0000;
        f64::from_bits(bits) * f64::EPSILON
    }

    #[test]
    fn table_entries_are_within_one_unit_in_the_last_place() {
        // Reference: libm at the rounded angle a, corrected by the rounding error e of a to
        // first order (e < 10⁻¹⁵ rad; the second-order term is below 10⁻³⁰).
        let h = core::f64::consts::TAU / STEPS as f64;
        for (k, [c, s]) in TABLE.iter().enumerate() {
            let kf = k as f64;
            let a = kf * h;
            let e = libm::fma(kf, h, -a) + kf * TAU_TAIL / STEPS as f64;
            let (ls, lc) = libm::sincos(a);
            let (rs, rc) = (ls + e * lc, lc - e * ls);
            assert!(
                (c - rc).abs() <= ulp(rc).max(1e-300),
                "cos {k}: {c} vs {rc}"
            );
            assert!(
                (s - rs).abs() <= ulp(rs).max(1e-300),
                "sin {k}: {s} vs {rs}"
            );
        }
        assert_eq!(TABLE[0], [1.0, 0.0]);
        assert_eq!(TABLE[64], [0.0, 1.0]);
        assert_eq!(TABLE[128], [-1.0, 0.0]);
    }

    #[test]
    fn table_boundaries_and_ties() {
        // At, and next to, the table points k h and the midpoints between them (ties of the
        // rounding, where either neighbour may be chosen) the result must agree with libm.
        let h = core::f64::consts::TAU / STEPS as f64;
        for k in -600..600 {
            for base in [k as f64 * h, (k as f64 + 0.5) * h] {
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

    #[test]
    fn large_angles_keep_their_accuracy_up_to_the_libm_fallback() {
        for th in [1e3 + 0.1, 12_345.678, -98_765.432_1, 999_999.9] {
            let (a, b) = (sincos(th), SinCos::of(th));
            assert!((a.sin - b.sin).abs() < 1e-14, "{th}");
            assert!((a.cos - b.cos).abs() < 1e-14, "{th}");
        }
    }
}
