//! Sequential test on normalised residuals: a one-sided CUSUM (Page 1954, "Continuous
//! inspection schemes", Biometrika 41; Basseville & Nikiforov, *Detection of Abrupt Changes*,
//! Prentice Hall 1993, §2.2), run beside the threshold test of each residual.
//!
//! A threshold test sees a fault only while one sample of the residual is over its threshold
//! (for the debounce time). A small persistent fault (an offset under the threshold, a drift
//! before it gets there, a noise fault that a residual filter averages down) leaves the
//! residual in the band under the threshold for as long as it lasts, which fault-free driving
//! does not: the test accumulates that evidence. With the residual normalised by its threshold,
//! `z = |r| / th` (the threshold being the residual's fault-free envelope, see
//! [`crate::threshold`]),
//!
//! ```text
//! g_k = clamp(g_{k−1} + dt · (min(z_k, 1) − ν), 0, 2 h),   over while g_k > h
//! ```
//!
//! - `ν` (drift, -): the reference value between the fault-free level of `z` and the smallest
//!   level to be caught; Page's choice for a mean shift `μ0 → μ1` is `(μ0 + μ1) / 2`;
//! - `h` (s): the decision threshold, time-integrated excess over `ν`. A fault holding `z` at
//!   `ν + ε` is flagged after `h / ε` seconds. `h` comes from the target false-alarm rate
//!   (`wheeldiag calibrate`: the fault-free runs' peaks of `g`, as the thresholds' scale comes
//!   from their peaks of `z`), not from hand tuning; `h = 0` switches the test off;
//! - `min(z, 1)`: above its threshold a residual is the threshold test's; the cap keeps one
//!   large transient from filling the sum;
//! - the clamp at `2 h`: after a fault the sum falls back under `h` within `h / ν` seconds, so
//!   the test releases as the threshold test does;
//! - a residual that is not evaluable (a gate, a missing input, a non-finite value) restarts
//!   its sum from zero.

/// Settings of the test of `N` residuals (`wheeldiag calibrate --sequential` chooses each
/// residual's drift as the smallest of a grid whose fault-free sums stay small, then `h` from
/// their peaks).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SequentialSettings<const N: usize> {
    /// Drift (reference value) ν per residual, as a share of its threshold, -.
    pub drift: [f64; N],
    /// Decision threshold h per residual, s; 0: no test.
    pub h: [f64; N],
}

impl<const N: usize> SequentialSettings<N> {
    /// No test on any residual (drift 0.5).
    pub const OFF: Self = SequentialSettings {
        drift: [0.5; N],
        h: [0.0; N],
    };

    /// Whether any residual is tested.
    pub fn any(&self) -> bool {
        self.h.iter().any(|h| *h > 0.0)
    }
}

/// The CUSUM sums of `N` residuals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cusum<const N: usize> {
    settings: SequentialSettings<N>,
    dt: f64,
    g: [f64; N],
}

impl<const N: usize> Cusum<N> {
    /// Sums at zero for step `dt` (s).
    pub fn new(settings: SequentialSettings<N>, dt: f64) -> Self {
        Cusum {
            settings,
            dt: if dt.is_finite() && dt > 0.0 { dt } else { 0.0 },
            g: [0.0; N],
        }
    }

    /// Feeds the normalised residuals `z` (bit `j` of `evaluable`: `z[j]` may be judged);
    /// returns the residuals whose sum is over its decision threshold (bit `j`).
    #[inline]
    pub fn update(&mut self, z: &[f64; N], evaluable: u32) -> u32 {
        let mut over = 0;
        let dt = self.dt;
        let set = self.settings.h.iter().zip(&self.settings.drift);
        for (j, ((g, z), (h, nu))) in self.g.iter_mut().zip(z).zip(set).enumerate() {
            let ok = evaluable & (1 << j) != 0 && z.is_finite();
            if !ok || *h <= 0.0 {
                *g = 0.0;
                continue;
            }
            let zc = if *z < 1.0 { *z } else { 1.0 };
            *g = (*g + dt * (zc - nu)).clamp(0.0, 2.0 * h);
            if *g > *h {
                over |= 1 << j;
            }
        }
        over
    }

    /// Feeds the normalised residuals without a decision threshold (for calibration: the
    /// sums then run unclamped above, so that their peaks over a run give `h`).
    #[inline]
    pub fn accumulate(&mut self, z: &[f64; N], evaluable: u32) {
        let dt = self.dt;
        let drifts = self.settings.drift;
        for (j, ((g, z), nu)) in self.g.iter_mut().zip(z).zip(drifts).enumerate() {
            let ok = evaluable & (1 << j) != 0 && z.is_finite();
            *g = if ok {
                let zc = if *z < 1.0 { *z } else { 1.0 };
                (*g + dt * (zc - nu)).max(0.0)
            } else {
                0.0
            };
        }
    }

    /// The sums, s.
    #[inline]
    pub fn sums(&self) -> &[f64; N] {
        &self.g
    }
}

/// `|r| / th` for a positive finite threshold, NaN otherwise (not evaluable).
#[inline]
pub fn normalised(r: f64, th: f64) -> f64 {
    if th > 0.0 && th.is_finite() {
        libm::fabs(r) / th
    } else {
        f64::NAN
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cusum(h: f64) -> Cusum<2> {
        Cusum::new(
            SequentialSettings {
                drift: [0.5; 2],
                h: [h, 0.0],
            },
            1e-3,
        )
    }

    #[test]
    fn a_level_under_the_threshold_is_flagged_after_h_over_its_excess() {
        // z = 0.8 held: excess 0.3 per second, h = 0.15 s → flagged after 0.5 s.
        let mut c = cusum(0.15);
        let mut first = None;
        for k in 0..1000 {
            if c.update(&[0.8, 0.8], 0b11) & 1 != 0 && first.is_none() {
                first = Some(k);
            }
        }
        let k = first.unwrap();
        assert!((499..=502).contains(&k), "{k}");
        // The residual with h = 0 is never tested.
        assert_eq!(c.update(&[0.8, 0.8], 0b11) & 2, 0);
        assert_eq!(c.sums()[1], 0.0);
    }

    #[test]
    fn fault_free_levels_under_the_drift_never_accumulate() {
        let mut c = cusum(0.01);
        let mut seed = 5u64;
        for _ in 0..100_000 {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let z = (seed >> 11) as f64 / (1u64 << 53) as f64 * 0.49;
            assert_eq!(c.update(&[z, z], 0b11), 0);
        }
        assert_eq!(c.sums()[0], 0.0);
    }

    #[test]
    fn releases_within_h_over_drift_after_a_long_fault() {
        let mut c = cusum(0.2);
        for _ in 0..20_000 {
            c.update(&[5.0, 0.0], 0b11);
        }
        // Clamped at 2 h; z = 0 after: under h within h / ν = 0.4 s.
        assert!((c.sums()[0] - 0.4).abs() < 1e-9);
        let mut released = None;
        for k in 0..1000 {
            if c.update(&[0.0, 0.0], 0b11) & 1 == 0 {
                released = Some(k);
                break;
            }
        }
        assert!(released.unwrap() <= 401, "{released:?}");
    }

    #[test]
    fn a_gap_or_a_non_finite_value_restarts_the_sum() {
        let mut c = cusum(0.2);
        for _ in 0..500 {
            c.update(&[0.9, 0.0], 0b11);
        }
        assert!(c.sums()[0] > 0.1);
        c.update(&[0.9, 0.0], 0b10);
        assert_eq!(c.sums()[0], 0.0);
        for _ in 0..500 {
            c.update(&[0.9, 0.0], 0b11);
        }
        c.update(&[f64::NAN, 0.0], 0b11);
        assert_eq!(c.sums()[0], 0.0);
        assert!(normalised(1.0, 0.0).is_nan());
        assert_eq!(normalised(-2.0, 4.0), 0.5);
    }

    #[test]
    fn accumulate_runs_unclamped_for_calibration() {
        let mut c = cusum(0.0);
        for _ in 0..2000 {
            c.accumulate(&[1.0, 0.25], 0b11);
        }
        assert!((c.sums()[0] - 1.0).abs() < 1e-9);
        assert_eq!(c.sums()[1], 0.0);
    }
}
