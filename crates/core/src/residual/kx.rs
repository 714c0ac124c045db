//! Online estimate of the tire factor `k_x` (section 2.5, eqs. 11-13).
//!
//! Eq. (12) is linear in `k_x`: `y = k_x φ` with the measured total longitudinal force
//! `y = m (v̇_x − ψ̇ v_y) = m a_x` (the accelerometer reads `v̇_x − ψ̇ v_y`) and the regressor
//! `φ = cos δ (F_zfl tanh(ε_x κ_fl) + F_zfr tanh(ε_x κ_fr)) + F_zrl tanh(ε_x κ_rl)
//!      + F_zrr tanh(ε_x κ_rr)` (N), as eq. (11) neglects the lateral forces.
//! Eq. (13) divides `y` by `φ`, which vanishes while coasting: `k_x` is observable only while
//! the driving slips are clearly non-zero (ERRATA). The estimator is therefore a recursive
//! instrumental-variable estimate with exponential forgetting for one parameter, instrument
//! `z = sign(φ)`, updated only while `|φ|` exceeds a minimum excitation (and every input is
//! usable), and held otherwise:
//!
//! `S_φ ← λ S_φ + z φ = λ S_φ + |φ|`, `S_y ← λ S_y + z y`, `k_x = clamp(S_y / S_φ, k_min, k_max)`,
//! `λ = exp(−dt / T_kx)`,
//!
//! which is eq. (13) as a ratio of the two sides averaged over the memory `T_kx`. Least squares
//! (`z = φ`) would be biased toward zero by the noise in `φ` (errors in variables: the slips
//! of a 0.1 % drive are formed from noisy speeds), since `E[φ²]` contains the noise variance;
//! with `z = sign(φ)`, uncorrelated with the noise of a clearly excited `φ`, the ratio is
//! unbiased. It also weighs samples by `|φ|` instead of `φ²`, so a fault that drove `φ` up
//! (a wheel-speed offset) is forgotten within a few `T_kx` once it ends. It starts at the nominal `k_x`. The clamp
//! acts on the memory as well (`S_yφ = k_x S_φφ`), so that after a sensor fault that drove the
//! estimate into the clamp it recovers within a few `T_kx`.

/// Settings of [`KxEstimator`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KxSettings {
    /// Memory (forgetting time constant) T_kx, s.
    pub tc: f64,
    /// Minimum `|φ|` for an update, as a fraction of the weight `m g`.
    pub min_excitation: f64,
    /// Lower clamp of the estimate.
    pub min: f64,
    /// Upper clamp of the estimate.
    pub max: f64,
    /// Time the estimate is held after a bicycle-model residual fired, s.
    pub hold_time: f64,
    /// Time constant of the calibrated `k_x` of r9-r12 ([`super::kx_calibration`]), s; 0: the
    /// nominal `k_x` (the paper's form).
    pub calibration_tc: f64,
}

/// The recursive estimator of `k_x`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KxEstimator {
    lambda: f64,
    min_phi: f64,
    min: f64,
    max: f64,
    s_pp: f64,
    s_yp: f64,
    k: f64,
    observable: bool,
}

impl KxEstimator {
    /// An estimator starting at `nominal`, for step `dt` (s) and vehicle weight `weight` (N).
    pub fn new(s: &KxSettings, nominal: f64, dt: f64, weight: f64) -> Self {
        let lambda = if s.tc > 0.0 {
            libm::exp(-dt / s.tc)
        } else {
            0.0
        };
        KxEstimator {
            lambda,
            min_phi: s.min_excitation * weight,
            min: s.min,
            max: s.max,
            s_pp: 0.0,
            s_yp: 0.0,
            k: nominal.clamp(s.min, s.max),
            observable: false,
        }
    }

    /// One update with measurement `y` (N) and regressor `phi` (N); `inputs_ok` is false when
    /// any channel behind them is missing or the speed gate is closed. Returns the estimate.
    #[inline]
    pub fn update(&mut self, y: f64, phi: f64, inputs_ok: bool) -> f64 {
        self.observable =
            inputs_ok && y.is_finite() && phi.is_finite() && libm::fabs(phi) >= self.min_phi;
        if self.observable {
            let z = if phi < 0.0 { -1.0 } else { 1.0 };
            self.s_pp = self.lambda * self.s_pp + z * phi;
            self.s_yp = self.lambda * self.s_yp + z * y;
            // s_pp >= |phi| >= min_phi > 0 here unless min_phi is 0 and phi is 0.
            if self.s_pp > 0.0 {
                let k = self.s_yp / self.s_pp;
                if k.is_finite() {
                    self.k = k.clamp(self.min, self.max);
                    // Clamp the memory too, so that leaving the clamp takes no longer than
                    // reaching it.
                    self.s_yp = self.k * self.s_pp;
                }
            }
        }
        self.k
    }

    /// The current estimate.
    #[inline]
    pub fn value(&self) -> f64 {
        self.k
    }

    /// Restarts the estimate from `k` (clamped), keeping the memory's weight: the memory
    /// then holds `k` as if it had been observed all along. For a memory that a fault may have
    /// reached (see [`super::ResidualGenerator::freeze_learning`]).
    pub fn restart(&mut self, k: f64) {
        if k.is_finite() {
            self.k = k.clamp(self.min, self.max);
            self.s_yp = self.k * self.s_pp;
        }
    }

    /// Whether the last update changed the estimate (k_x observable).
    #[inline]
    pub fn observable(&self) -> bool {
        self.observable
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const S: KxSettings = KxSettings {
        tc: 0.05,
        min_excitation: 0.02,
        min: 0.1,
        max: 3.0,
        hold_time: 1.0,
        calibration_tc: 0.0,
    };

    #[test]
    fn converges_on_consistent_data_and_holds_when_unobservable() {
        let w = 18_000.0;
        let mut e = KxEstimator::new(&S, 1.0, 1e-3, w);
        // True k_x = 0.8; regressor varying around 1500 N with a deterministic ripple.
        for n in 0..500 {
            let phi = 1500.0 + 300.0 * libm::sin(n as f64 * 0.05);
            e.update(0.8 * phi, phi, true);
        }
        assert_relative_eq!(e.value(), 0.8, epsilon = 1e-12);
        assert!(e.observable());
        // Coasting: phi below 2 % of the weight (360 N). The estimate holds whatever y says.
        for _ in 0..500 {
            e.update(5000.0, 100.0, true);
        }
        assert_relative_eq!(e.value(), 0.8, epsilon = 1e-12);
        assert!(!e.observable());
        // Missing inputs hold as well.
        e.update(5000.0, 2000.0, false);
        assert_relative_eq!(e.value(), 0.8, epsilon = 1e-12);
        // Noisy measurements still average to the truth within the noise / sqrt(samples).
        let mut e = KxEstimator::new(&S, 1.0, 1e-3, w);
        let mut seed = 12345u64;
        for _ in 0..2000 {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
            let u = (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            e.update(1.2 * 2000.0 + 200.0 * u, 2000.0, true);
        }
        // Noise std 200/sqrt(12) N over ~2T/dt = 100 effective samples: 6 N / 2000 N = 0.003.
        assert!((e.value() - 1.2).abs() < 0.02, "{}", e.value());
    }

    #[test]
    fn clamps_to_the_plausible_range() {
        let mut e = KxEstimator::new(&S, 1.0, 1e-3, 18_000.0);
        for _ in 0..100 {
            e.update(-20_000.0, 1000.0, true);
        }
        assert_eq!(e.value(), 0.1);
        // The memory was clamped too: the clamped weight w0 = λ^150 (1 − λ^100) of the first
        // 100 samples against w1 = 1 − λ^150 of 150 consistent ones at k = 1 gives exactly
        // (0.1 w0 + w1) / (w0 + w1); without the memory clamp the estimate would still be < 0.
        for _ in 0..150 {
            e.update(1000.0, 1000.0, true);
        }
        let l = libm::exp(-1e-3 / 0.05);
        let (w0, w1) = (
            libm::pow(l, 150.0) * (1.0 - libm::pow(l, 100.0)),
            1.0 - libm::pow(l, 150.0),
        );
        assert_relative_eq!(e.value(), (0.1 * w0 + w1) / (w0 + w1), epsilon = 1e-9);
    }
}
