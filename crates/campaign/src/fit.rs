//! Quantile regression of a threshold's shape (`wheeldiag calibrate --fit Q`): the coefficients
//! `c ≥ 0` of `th = cᵀ x` (the terms of [`wheeldiag_core::threshold::ThresholdConstants::terms`]:
//! a constant, the residual's own excitation, the inverse speed, the lateral, yaw and
//! longitudinal excitations) that put the fraction `q` of a residual's fault-free values below
//! the threshold with the least threshold on average (Koenker & Bassett, "Regression
//! quantiles", Econometrica 46(1), 1978):
//!
//! ```text
//! min_c  Σ_k ρ_q(y_k − cᵀ x_k),   ρ_q(e) = q e (e ≥ 0), (q − 1) e (e < 0),   c ≥ 0
//! ```
//!
//! `y_k` is the residual's *sustained* magnitude (the smallest `|r|` over the debounce window
//! ending at sample k: what an event needs), `x_k` the threshold's drivers then. The problem is
//! convex and piecewise linear; it is solved as a sequence of smooth ones: the pinball loss
//! with its kink rounded over `±δ` (a quadratic there, exact outside), minimised by projected
//! Newton steps with a backtracking line search under the bound `c ≥ 0`, for `δ` halving from
//! the mean `y` down to a thousandth of it (a continuation, as in smoothed quantile regression,
//! He et al., "Smoothed quantile regression with large-scale inference", J. Econometrics
//! 2023). With ten coefficients a Newton step costs one pass over the data. The fit gives the
//! threshold's *shape*; its level comes after, from the false-alarm budget
//! ([`crate::calibrate`]).

/// The data of one residual: drivers and sustained magnitudes, one row per kept sample.
#[derive(Clone, Debug, Default)]
pub struct Samples<const K: usize> {
    /// Drivers of each sample.
    pub x: Vec<[f32; K]>,
    /// Sustained `|r|` of each sample.
    pub y: Vec<f32>,
}

impl<const K: usize> Samples<K> {
    /// Appends `other`.
    pub fn extend(&mut self, other: Samples<K>) {
        self.x.extend(other.x);
        self.y.extend(other.y);
    }
}

/// A fitted shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fit<const K: usize> {
    /// The coefficients, `≥ 0`.
    pub c: [f64; K],
    /// Fraction of the samples above the fitted threshold (the target is `1 − q`).
    pub above: f64,
    /// Mean pinball loss at the optimum, residual unit.
    pub loss: f64,
    /// Samples used.
    pub samples: usize,
}

/// The smoothed pinball loss of residual `e` at quantile `q`, kink rounded over `±d`, and its
/// first and second derivatives.
fn smooth_pinball(e: f64, q: f64, d: f64) -> (f64, f64, f64) {
    if e >= d {
        (q * e, q, 0.0)
    } else if e <= -d {
        ((q - 1.0) * e, q - 1.0, 0.0)
    } else {
        (
            e * e / (4.0 * d) + (q - 0.5) * e + d / 4.0,
            e / (2.0 * d) + q - 0.5,
            1.0 / (2.0 * d),
        )
    }
}

/// Solves `a x = b` for a symmetric positive definite `a` (Cholesky, with a small ridge);
/// `None` if it is not.
#[allow(
    clippy::needless_range_loop,
    reason = "index loops are the clearest form of a small dense factorisation"
)]
fn solve_spd<const K: usize>(mut a: [[f64; K]; K], b: [f64; K]) -> Option<[f64; K]> {
    let tr: f64 = (0..K).map(|i| a[i][i].abs()).sum::<f64>() / K as f64;
    for (i, row) in a.iter_mut().enumerate() {
        row[i] += 1e-9 * tr.max(1e-300);
    }
    let mut l = [[0.0f64; K]; K];
    for i in 0..K {
        for j in 0..=i {
            let mut sum = a[i][j];
            for k in 0..j {
                sum -= l[i][k] * l[j][k];
            }
            if i == j {
                if sum <= 0.0 || sum.is_nan() {
                    return None;
                }
                l[i][i] = sum.sqrt();
            } else {
                l[i][j] = sum / l[j][j];
            }
        }
    }
    let mut y = [0.0f64; K];
    for i in 0..K {
        let mut sum = b[i];
        for k in 0..i {
            sum -= l[i][k] * y[k];
        }
        y[i] = sum / l[i][i];
    }
    let mut x = [0.0f64; K];
    for i in (0..K).rev() {
        let mut sum = y[i];
        for k in i + 1..K {
            sum -= l[k][i] * x[k];
        }
        x[i] = sum / l[i][i];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Fits the `q`-quantile shape of `s` with the coefficients in `allowed` (others 0), starting
/// from `start` (e.g. the default threshold's coefficients). `None` if there are no samples.
#[allow(
    clippy::needless_range_loop,
    reason = "the coefficient index ties c, g, h and the active set together"
)]
pub fn fit_quantile<const K: usize>(
    s: &Samples<K>,
    q: f64,
    allowed: [bool; K],
    start: [f64; K],
) -> Option<Fit<K>> {
    let n = s.y.len();
    if n == 0 || s.x.len() != n || !(q > 0.0 && q < 1.0) {
        return None;
    }
    let mut free = allowed;
    // A driver that is always 0 carries no information: left out.
    for (i, f) in free.iter_mut().enumerate() {
        if s.x.iter().all(|row| row[i] == 0.0) {
            *f = false;
        }
    }
    let y_mean = s.y.iter().map(|v| f64::from(*v)).sum::<f64>() / n as f64;
    let y_mean = if y_mean > 0.0 { y_mean } else { 1.0 };
    let mut c = [0.0f64; K];
    for i in 0..K {
        if free[i] {
            c[i] = start[i].max(0.0);
        }
    }
    let objective = |c: &[f64; K], d: f64| -> f64 {
        s.x.iter()
            .zip(&s.y)
            .map(|(row, y)| {
                let p: f64 = (0..K).map(|i| c[i] * f64::from(row[i])).sum();
                smooth_pinball(f64::from(*y) - p, q, d).0
            })
            .sum::<f64>()
    };
    let mut d = y_mean;
    while d > 1e-3 * y_mean {
        for _ in 0..8 {
            let mut g = [0.0f64; K];
            let mut h = [[0.0f64; K]; K];
            for (row, y) in s.x.iter().zip(&s.y) {
                let x: [f64; K] = core::array::from_fn(|i| f64::from(row[i]));
                let p: f64 = (0..K).map(|i| c[i] * x[i]).sum();
                let (_, d1, d2) = smooth_pinball(f64::from(*y) - p, q, d);
                for i in 0..K {
                    g[i] -= d1 * x[i];
                    if d2 > 0.0 {
                        for j in 0..K {
                            h[i][j] += d2 * x[i] * x[j];
                        }
                    }
                }
            }
            // Active set: coefficients at their bound that the gradient pushes below it.
            let mut active = free;
            for i in 0..K {
                if c[i] <= 0.0 && g[i] > 0.0 {
                    active[i] = false;
                }
            }
            let mut a = [[0.0f64; K]; K];
            let mut b = [0.0f64; K];
            for i in 0..K {
                if !active[i] {
                    a[i][i] = 1.0;
                    continue;
                }
                b[i] = -g[i];
                for j in 0..K {
                    if active[j] {
                        a[i][j] = h[i][j];
                    }
                }
                // Where no sample is inside the band the curvature is 0: a gradient step.
                if a[i][i] <= 0.0 {
                    a[i][i] = g[i].abs().max(1e-12) / y_mean.max(1e-12) * n as f64;
                }
            }
            let Some(step) = solve_spd(a, b) else {
                break;
            };
            let f0 = objective(&c, d);
            let mut t = 1.0;
            let mut moved = false;
            for _ in 0..30 {
                let trial: [f64; K] = core::array::from_fn(|i| {
                    if active[i] {
                        (c[i] + t * step[i]).max(0.0)
                    } else {
                        c[i]
                    }
                });
                if objective(&trial, d) < f0 {
                    c = trial;
                    moved = true;
                    break;
                }
                t *= 0.5;
            }
            if !moved {
                break;
            }
        }
        d *= 0.5;
    }
    let (mut above, mut loss) = (0usize, 0.0);
    for (row, y) in s.x.iter().zip(&s.y) {
        let p: f64 = (0..K).map(|i| c[i] * f64::from(row[i])).sum();
        let e = f64::from(*y) - p;
        if e > 0.0 {
            above += 1;
            loss += q * e;
        } else {
            loss += (q - 1.0) * e;
        }
    }
    Some(Fit {
        c,
        above: above as f64 / n as f64,
        loss: loss / n as f64,
        samples: n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic uniform numbers in [0, 1): SplitMix64 of `k` (independent for
    /// neighbouring `k`, unlike a Weyl sequence).
    fn uniform(k: u64) -> f64 {
        let mut z = k.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn recovers_the_quantile_line_of_a_heteroscedastic_cloud() {
        // y = (1 + 2 x1) u with u uniform on [0, 1): the q-quantile is (1 + 2 x1) q, i.e.
        // c0 = q, c1 = 2 q; a second driver that does not matter gets no weight.
        let q = 0.95;
        let mut s = Samples::<3>::default();
        for k in 0..20_000u64 {
            let x1 = 3.0 * uniform(3 * k);
            let x2 = uniform(3 * k + 1);
            let u = uniform(3 * k + 2);
            s.x.push([1.0, x1 as f32, x2 as f32]);
            s.y.push(((1.0 + 2.0 * x1) * u) as f32);
        }
        let f = fit_quantile(&s, q, [true; 3], [1.0, 1.0, 1.0]).unwrap();
        assert!((f.c[0] - q).abs() < 0.05, "{:?}", f.c);
        assert!((f.c[1] - 2.0 * q).abs() < 0.05, "{:?}", f.c);
        assert!(f.c[2] < 0.05, "{:?}", f.c);
        assert!((f.above - (1.0 - q)).abs() < 0.01, "{}", f.above);
    }

    #[test]
    fn coefficients_stay_non_negative_and_disallowed_ones_zero() {
        // y falls with x1: the best non-negative coefficient of x1 is 0.
        let mut s = Samples::<2>::default();
        for k in 0..5_000u64 {
            let x1 = uniform(2 * k);
            s.x.push([1.0, x1 as f32]);
            s.y.push(((2.0 - x1) * uniform(2 * k + 1)) as f32);
        }
        let f = fit_quantile(&s, 0.9, [true, true], [1.0, 1.0]).unwrap();
        assert!(f.c.iter().all(|c| *c >= 0.0));
        assert!(f.c[1] < 1e-3, "{:?}", f.c);
        let g = fit_quantile(&s, 0.9, [true, false], [1.0, 1.0]).unwrap();
        assert_eq!(g.c[1], 0.0);
        assert!(fit_quantile(&Samples::<2>::default(), 0.9, [true; 2], [1.0; 2]).is_none());
    }
}
