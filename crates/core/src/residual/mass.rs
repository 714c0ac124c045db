//! Online vehicle mass for the wheel loads of r1-r4, r9-r12 and the `k_x` regression.
//!
//! Eq. (8) takes the loads from the model's mass, and eq. (11) balances `k_x` against
//! `m a_x`. A payload (or a lighter car than the datasheet's) moves every `F_z` by the same
//! share, hence the rolling-resistance moment and the force split of eq. (9), and it puts the
//! total tire force of eq. (11) off by `Δm a_x`: on the broad campaign a ±10 % mass alone gave
//! more than half the false alarms (207 against 86 per 1,000 runs with the mass exact), the
//! wheel residuals of all four wheels sitting at their thresholds in long accelerations.
//!
//! The mass is observable from the wheels' own torque balance, without any tire model: summed
//! over the wheels, eq. (9) gives the total contact force `Σ (T_i − F ω_i − I_ω ω̇_i) / r`
//! minus the rolling resistance `f_r(v) m g`, and eq. (1) balances it against
//! `m a_x + F_aero + F_yf sin δ_w`. So
//!
//! ```text
//! y = Σ (T_i − F ω_i − I_ω ω̇_i) / r_eff − c_aero v_x |v_x| − F_yf sin δ_w = m (a_x + g f_r(v_x)) = m φ
//! ```
//!
//! and `m̂` is the weighted least-squares fit of `y = m φ` with a prior (Vahidi, Stefanopoulou
//! & Peng, "Recursive least squares with forgetting for online estimation of vehicle mass and
//! road grade", Vehicle System Dynamics 43(1), 2005; here without grade, which this model
//! does not have):
//!
//! ```text
//! m̂ = (w0 m_nom + Σ λ^(k−j) φ_j y_j dt) / (w0 + Σ λ^(k−j) φ_j² dt),   w0 = mass.prior · (1 m/s²)²
//! ```
//!
//! updated only while `|φ| ≥ mass.min_excitation` (at a cruise `φ ≈ g f_r` and a 20 % error
//! of the rolling-resistance coefficient would be a 20 % mass error), with the forgetting
//! time constant `mass.tc` counted in updated time, clamped to `±mass.max` of the nominal, and
//! held while any residual is over threshold (and for `radius.hold_time` after, like the
//! calibrated `k_x`): a torque fault on one wheel is a quarter of `y`'s torque, which the
//! debounce sees long before the slow fit would move. The one pattern that does not hold it
//! is the mass error's own ([`common_mode`]): the four wheels' residuals alike and the
//! vehicle-level r5-r8 quiet; a 12 % payload at 1 m/s² is 1.3 times the threshold of
//! r1-r4, and a fit held by it would never learn. The commanded torque stands in for the
//! delivered one, so `m̂` absorbs a torque-constant error common to the four drives as well
//! (an effective mass), which is what the wheel residuals need. `mass.tc = 0` gives the
//! paper's fixed model mass.

/// Share of its threshold by which one wheel's residual may differ from the mean of the four
/// (in r1-r4 and in r9-r12) for the residuals to count as alike ([`common_mode`]).
pub const ALIKE: f64 = 0.75;

/// Whether the residuals (values `r`, thresholds `th`, bit `n−1` of `over` set for `r_n` over
/// its threshold) are the pattern a mass error leaves: none of the vehicle-level r5-r8 over,
/// and the four wheels alike, each wheel's r1-r4 and r9-r12 within [`ALIKE`] of its threshold
/// of the four wheels' mean, however many of them are over. The fit keeps learning then (it is
/// what removes the pattern); any other pattern holds it. A fault of one wheel (torque, or
/// its speed sensor in r9-r12) that is over its threshold differs from the mean by 3/4 of it
/// or more; an accelerometer or speed-sensor fault raises r6 or r8. Alike rather than over:
/// a common bias near the threshold leaves the wheels crossing it one by one, and each
/// partial pattern would restart the hold.
pub fn common_mode(over: u16, r: &[f64; super::COUNT], th: &[f64; super::COUNT]) -> bool {
    if over == 0 || over & !(super::R1_R4 | super::R9_R12) != 0 {
        return false;
    }
    [0, 8].iter().all(|&base| {
        let bank = &r[base..base + 4];
        let mean = 0.25 * bank.iter().sum::<f64>();
        bank.iter()
            .zip(&th[base..base + 4])
            .all(|(x, t)| libm::fabs(x - mean) < ALIKE * t)
    })
}

/// Settings of [`MassEstimator`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassSettings {
    /// Forgetting time constant of the fit, in updated time, s; 0: the model mass (off).
    pub tc: f64,
    /// Smallest `|φ| = |a_x + g f_r|` that updates the fit, m/s².
    pub min_excitation: f64,
    /// Weight of the nominal mass, as seconds of excitation at 1 m/s², s.
    pub prior: f64,
    /// Largest relative deviation of the estimate from the nominal mass, -.
    pub max: f64,
}

/// The online mass estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassEstimator {
    nominal: f64,
    value: f64,
    /// `Σ λ φ y dt`, N·m/s² · s.
    s_py: f64,
    /// `Σ λ φ² dt`, (m/s²)² · s.
    s_pp: f64,
    /// Prior weight `w0`, (m/s²)² · s.
    w0: f64,
    /// Forgetting factor per update `λ = e^(−dt/tc)`.
    lambda: f64,
    dt: f64,
    min_phi: f64,
    lo: f64,
    hi: f64,
    enabled: bool,
    hold: super::hold::Hold,
}

impl MassEstimator {
    /// An estimator starting at the model mass `nominal` (kg), at step `dt` (s), held for
    /// `hold_samples` steps after each [`MassEstimator::hold`].
    pub fn new(s: &MassSettings, nominal: f64, dt: f64, hold_samples: u32) -> Self {
        let enabled = s.tc > 0.0 && dt > 0.0 && nominal > 0.0;
        let max = s.max.clamp(0.0, 0.9);
        MassEstimator {
            nominal,
            value: nominal,
            s_py: 0.0,
            s_pp: 0.0,
            w0: s.prior.max(1e-6),
            lambda: if enabled { libm::exp(-dt / s.tc) } else { 1.0 },
            dt,
            min_phi: s.min_excitation,
            lo: nominal * (1.0 - max),
            hi: nominal * (1.0 + max),
            enabled,
            hold: super::hold::Hold::new(hold_samples),
        }
    }

    /// The mass the loads use now, kg.
    #[inline]
    pub fn value(&self) -> f64 {
        self.value
    }

    /// The estimate over the model mass, -.
    #[inline]
    pub fn ratio(&self) -> f64 {
        self.value / self.nominal
    }

    /// Learns `y = m φ` (`y` in N, `φ` in m/s²) when `ok` (inputs usable, above the slip gate).
    #[inline]
    pub fn update(&mut self, y: f64, phi: f64, ok: bool) {
        if self.hold.tick() {
            return;
        }
        let usable = self.enabled
            && ok
            && y.is_finite()
            && phi.is_finite()
            && libm::fabs(phi) >= self.min_phi;
        if !usable {
            return;
        }
        self.s_py = self.lambda * self.s_py + self.dt * phi * y;
        self.s_pp = self.lambda * self.s_pp + self.dt * phi * phi;
        let m = (self.w0 * self.nominal + self.s_py) / (self.w0 + self.s_pp);
        self.value = m.clamp(self.lo, self.hi);
    }

    /// Stops learning for the hold time from now (a residual is over threshold).
    #[inline]
    pub fn hold(&mut self) {
        self.hold.start();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> MassSettings {
        MassSettings {
            tc: 20.0,
            min_excitation: 0.3,
            prior: 1.0,
            max: 0.25,
        }
    }

    #[test]
    fn accelerations_teach_the_mass_a_cruise_does_not() {
        let dt = 1e-3;
        let mut m = MassEstimator::new(&settings(), 1850.0, dt, 1000);
        // A cruise: φ = g f_r ≈ 0.1 m/s² is below the excitation gate, whatever y says.
        for _ in 0..10_000 {
            m.update(2020.0 * 0.1 + 40.0, 0.1, true);
        }
        assert_eq!(m.value(), 1850.0);
        // 1 m/s² for 3 s: the data's weight is the forgotten sum 20 s (1 − e^(−3/20)) = 2.79 s
        // against the prior's 1 s, so the estimate is 74 % of the way to 2020 kg.
        for _ in 0..3000 {
            m.update(2020.0 * 1.0, 1.0, true);
        }
        let w = 20.0 * (1.0 - (-0.15f64).exp());
        let expected = (1850.0 + w * 2020.0) / (1.0 + w);
        assert!(
            (m.value() - expected).abs() < 0.5,
            "{} {expected}",
            m.value()
        );
        // Braking teaches alike (φ and y negative). After three time constants the data
        // weigh about 20 s · 0.64 (m/s²)² = 12.8 s against the prior's 1 s, which keeps the
        // estimate that share short of the plant's mass (by design: it never forgets the
        // nominal).
        for _ in 0..60_000 {
            m.update(2020.0 * -0.8, -0.8, true);
        }
        let s = 12.8 * (1.0 - (-3.0f64).exp()) + w * (-3.0f64).exp();
        let expected = (1850.0 + s * 2020.0) / (1.0 + s);
        assert!(
            (m.value() - expected).abs() < 1.0,
            "{} {expected}",
            m.value()
        );
        assert!((m.ratio() - expected / 1850.0).abs() < 1e-3);
    }

    #[test]
    fn only_the_four_wheels_alike_keep_the_fit_learning() {
        use crate::residual::{R1_R4, R9_R12, bit};
        let th = [8.0; crate::residual::COUNT];
        let mut r = [0.0; crate::residual::COUNT];
        r[..4].copy_from_slice(&[9.0, 7.5, 10.0, 8.5]);
        r[8..].copy_from_slice(&[9.5, 7.0, 10.0, 9.0]);
        assert!(common_mode(R1_R4 | R9_R12, &r, &th));
        // A common bias at the threshold: some wheels over, some just under, still alike.
        assert!(common_mode(bit(1) | bit(3) | bit(9) | bit(11), &r, &th));
        assert!(!common_mode(0, &r, &th), "nothing over: no pattern");
        assert!(
            !common_mode(R1_R4 | bit(6), &r, &th),
            "r6 over: an accelerometer fault"
        );
        // One wheel's torque fault: r1 and r9 at 1.2 thresholds, the others quiet.
        let mut one = [0.0; crate::residual::COUNT];
        one[0] = 9.6;
        one[8] = 9.6;
        assert!(
            !common_mode(bit(1) | bit(9), &one, &th),
            "one wheel: a wheel fault"
        );
        // A wheel-speed fault: r1-r4 moved alike through the online k_x, r9 alone.
        let mut speed = r;
        speed[8..].copy_from_slice(&[12.0, 0.5, -0.3, 0.2]);
        assert!(
            !common_mode(R1_R4 | bit(9), &speed, &th),
            "r9-r12 not alike"
        );
    }

    #[test]
    fn holds_clamps_and_can_be_switched_off() {
        let dt = 1e-3;
        let mut m = MassEstimator::new(&settings(), 2000.0, dt, 500);
        m.hold();
        for _ in 0..500 {
            m.update(3000.0, 1.0, true);
        }
        assert_eq!(m.value(), 2000.0, "held");
        for _ in 0..50_000 {
            m.update(4000.0, 1.0, true);
        }
        assert_eq!(m.value(), 2500.0, "clamped to +25 %");
        m.update(f64::NAN, 1.0, true);
        assert_eq!(m.value(), 2500.0, "non-finite input ignored");
        let off = MassSettings {
            tc: 0.0,
            ..settings()
        };
        let mut m = MassEstimator::new(&off, 2000.0, dt, 0);
        for _ in 0..5000 {
            m.update(2400.0, 1.0, true);
        }
        assert_eq!(m.value(), 2000.0);
    }
}
