//! A fast hyperbolic tangent for the tanh tire of eqs. (4)-(5), with the accuracy of `libm`'s.
//!
//! For `|x| < 0.625` (every slip below 3.7 % at `ε_x` = 17) it is the rational approximation of
//! Cephes' `tanh.c` (S. L. Moshier, *Methods and Programs for Mathematical Functions*, 1989):
//! `tanh x = x + x z P(z) / Q(z)`, `z = x²`, `P` of degree 2, `Q` of degree 3: ten flops and one
//! division, no branch on the data, no table. Above, `tanh |x| = 1 − 2 / (e^{2|x|} + 1)` with
//! [`libm::exp`], and ±1 beyond `|x| > 22` (where `1 − tanh |x| < 2⁻⁶³`).
//!
//! Error bound: relative error below `2.5e-16` (1.1 ulp) on the whole line; measured against a
//! 120-bit reference (mpmath) on 10⁵ random points, at most 1.4 · 2⁻⁵³ in the rational part and
//! 2.0 · 2⁻⁵³ in the exponential part, where `libm::tanh` reaches 2.7 · 2⁻⁵³. The unit test
//! checks `|tanh − libm::tanh| ≤ 4.5e-16 |libm::tanh|` (the sum of both bounds) on a dense grid.

/// `P` of the rational part, highest power first (Cephes `tanh.c`, digits as published).
#[allow(clippy::excessive_precision)]
const P: [f64; 3] = [
    -9.643_991_794_250_522_386_28e-1,
    -9.928_772_310_019_185_865_64e1,
    -1.614_687_684_417_084_479_52e3,
];

/// `Q` of the rational part without its leading 1, highest power first (Cephes `tanh.c`,
/// digits as published).
#[allow(clippy::excessive_precision)]
const Q: [f64; 3] = [
    1.128_116_784_916_329_314_02e2,
    2.235_488_390_601_004_485_83e3,
    4.844_063_053_251_254_860_48e3,
];

/// Below this `|x|` the rational approximation is used.
pub const RATIONAL_LIMIT: f64 = 0.625;

/// The rational part, valid (to the stated bound) for `|x| < RATIONAL_LIMIT`.
#[inline(always)]
fn rational(x: f64) -> f64 {
    let [p0, p1, p2] = P;
    let [q0, q1, q2] = Q;
    let z = x * x;
    let p = (p0 * z + p1) * z + p2;
    let q = ((z + q0) * z + q1) * z + q2;
    // With the sign bit of x, so that −0 stays −0 (tanh keeps the sign everywhere).
    const SIGN: u64 = 1 << 63;
    let t = x + x * (z * p / q);
    f64::from_bits((t.to_bits() & !SIGN) | (x.to_bits() & SIGN))
}

/// The exponential part for `|x| >= RATIONAL_LIMIT` (and non-finite `x`).
#[inline(never)]
fn exponential(x: f64) -> f64 {
    let a = libm::fabs(x);
    let t = if a > 22.0 {
        1.0
    } else {
        1.0 - 2.0 / (libm::exp(2.0 * a) + 1.0)
    };
    if x.is_nan() {
        x
    } else if x < 0.0 {
        -t
    } else {
        t
    }
}

/// `tanh x`, within 2.5e-16 relative of the exact value (module doc). `±∞` give `±1`, `NaN`
/// gives `NaN`, `±0` gives `±0`.
#[inline]
pub fn tanh(x: f64) -> f64 {
    if libm::fabs(x) < RATIONAL_LIMIT {
        rational(x)
    } else {
        exponential(x)
    }
}

/// `tanh` of four values: the rational part of all four at once when they all lie below
/// [`RATIONAL_LIMIT`] (the common case of the tire slips), else [`tanh`] of each.
#[inline]
pub fn tanh4(x: [f64; 4]) -> [f64; 4] {
    let [a, b, c, d] = x;
    let small = |v: f64| libm::fabs(v) < RATIONAL_LIMIT;
    if small(a) & small(b) & small(c) & small(d) {
        [rational(a), rational(b), rational(c), rational(d)]
    } else {
        [tanh(a), tanh(b), tanh(c), tanh(d)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sum of this function's and `libm::tanh`'s error bounds (module doc).
    const TOL: f64 = 4.5e-16;

    fn check(x: f64) {
        let want = libm::tanh(x);
        let got = tanh(x);
        assert!(
            libm::fabs(got - want) <= TOL * libm::fabs(want),
            "tanh({x:e}) = {got:e}, libm {want:e}"
        );
    }

    #[test]
    fn agrees_with_libm_to_rounding_on_a_dense_grid() {
        // Both parts, the switch at 0.625 and the saturation: 2·10⁵ points on [-25, 25].
        for k in -100_000..=100_000 {
            check(k as f64 * 2.5e-4);
        }
        // Tiny and subnormal arguments: tanh x = x.
        for e in -1074..-20 {
            let x = libm::ldexp(1.0, e);
            check(x);
            check(-x);
        }
        for x in [
            RATIONAL_LIMIT,
            -RATIONAL_LIMIT,
            0.624_999_999_999_999_9,
            22.0,
            22.000_000_001,
            1e300,
        ] {
            check(x);
        }
    }

    #[test]
    fn special_values_and_symmetry() {
        assert_eq!(tanh(f64::INFINITY), 1.0);
        assert_eq!(tanh(f64::NEG_INFINITY), -1.0);
        assert!(tanh(f64::NAN).is_nan());
        assert!(tanh(-0.0).is_sign_negative() && tanh(-0.0) == 0.0);
        assert!(tanh(0.0).is_sign_positive() && tanh(0.0) == 0.0);
        for k in 1..2000 {
            let x = k as f64 * 0.013;
            assert_eq!(tanh(-x), -tanh(x));
        }
    }

    #[test]
    fn the_four_lane_form_equals_the_scalar_one() {
        for x in [
            [0.1, -0.2, 0.3, 0.6],
            [0.1, -0.2, 0.3, 0.7],
            [-3.0, f64::NAN, 0.0, 30.0],
        ] {
            let got = tanh4(x);
            for (g, v) in got.iter().zip(x) {
                let want = tanh(v);
                assert!(g.to_bits() == want.to_bits(), "{v}: {g} vs {want}");
            }
        }
    }
}
