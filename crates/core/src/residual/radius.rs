//! Rolling-radius calibration: a slip offset per wheel, learnt while driving straight, taken
//! out of the slips of eq. (6).
//!
//! The slip of eq. (6) is `κ = r_eff ω / v_c − 1`. A tire whose effective rolling radius
//! differs from the nominal `r_eff` by `Δr` (pressure, wear, load, another tire size: easily
//! ±1 %) reads `κ + δ` with `δ ≈ −Δr / r_eff`, and the driving slip at cruise is only 0.1-0.5 %.
//! Through the slip stiffness (`k_x F_z ε_x` ≈ 100 kN per unit slip) a 0.2 % radius error is a
//! force error of about 200 N, ~50 rad/s² on r1-r4 and r9-r12: above their thresholds. The
//! seed paper assumes `r_eff` known; production ESC units calibrate the rolling radius of each
//! wheel while driving (van Zanten, SAE 2000-01-1633: "tire tolerance compensation"), and so
//! does this.
//!
//! For wheel i, the slip the wheel's own dynamics imply is that of the tanh law (eq. 4)
//! inverted at the force eq. (9) gives, `F_i = (LP{T_m,i} − M_yrr,i − I_ω Δ LP{ω_i}/Δt) / r_eff`:
//! `κ_exp,i = atanh(u) / ε_x` with `u = F_i / (k_x F_z,i)`, taken as `(u + u³/3) / ε_x` near free
//! rolling where it is learnt (`|u| ≤ 0.03`, `FREE_ROLLING_U`).
//! The offset `δ̂_i` is the gated exponential mean of `κ_i − κ_exp,i` ([`super::yaw_offset`]'s
//! estimator without its running-mean start, time constant `radius.offset_tc`, from 0: the
//! nominal radius is trusted until the drive shows otherwise, so that a fault present when the
//! diagnosis starts, as in the paper's figure 6 at 1 s, is not learnt as a radius), learnt while the run is straight ahead (the
//! same gate as the yaw-rate offset), above the slip gate, with the wheel's speed and torque
//! channels usable, near free rolling, and `|κ_i − κ_exp,i − δ̂_i|` plausible (`radius.offset_max`), and held while wheel i's
//! residuals (`r_i`, `r_{8+i}`) are over threshold and for the `k_x` hold time after, so that a
//! fault on the wheel's speed or torque is not learnt once it is seen.
//!
//! What it cannot tell apart: a wheel-speed gain or a torque fault present from the start, or
//! one that grows slower than `radius.offset_tc` while staying below the threshold, is learnt
//! as a radius (up to `radius.offset_max`); a production unit keeps the calibration of the
//! last drive, which this diagnoser's `model.r_eff` plays the role of.
//!
//! **Calibration phase.** A car whose radii (or whose tires' force at zero slip) are not known
//! to better than the slip resolution the residuals need cannot be judged on its wheel
//! residuals until it has been calibrated: the thresholds of r_i and r_{8+i} then carry the
//! uncalibrated slip offset, `S_i σ₀ ρ_i` ([`RollingRadius::margins`]), with `σ₀` the prior
//! uncertainty of the slip offset (`radius.prior`), `S_i = r_eff k_x F_z,i ε_x,i tanh'(ε_x κ_i) /
//! I_ω` the wheel residual's sensitivity to it (17,500 rad/s² per unit of slip on the E-class
//! sedan at its static load) and `ρ_i = exp(−n_i / n_cal)` the unlearnt part after `n_i`
//! informative samples, `n_cal` those of `radius.calibration_time`. In that phase the estimate
//! is the running mean of its samples (equal weights, so it is calibrated within seconds) and
//! is not held by the wheel's residuals: what is present while the car is calibrated is its
//! calibration. A foreign plant's tire with a force at zero slip (CommonRoad's Magic Formula:
//! `S_vx = p_vx1 F_z`, −45 N at 3.8 kN, a slip offset of 4.8e-4 on the front wheels, 8 rad/s²
//! on r1, r2) raised an event at the first evaluable instant of every recording and held the
//! calibration that would have learnt it. `radius.prior = 0` gives the former behaviour (the
//! nominal trusted from the start, learnt slowly).

use super::yaw_offset::{YawOffset, YawOffsetSettings};

/// Settings of [`RollingRadius`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadiusSettings {
    /// Time constant of the estimate, s (0 disables the calibration).
    pub tc: f64,
    /// Largest plausible slip offset, `|Δr| / r_eff` (-).
    pub max: f64,
    /// Time the estimate stays held after a residual was over threshold, s: the filtered
    /// slips keep a fault's trace for a few filter time constants after it ends.
    pub hold_time: f64,
    /// Prior standard deviation of the slip offset of an uncalibrated car, `|Δr| / r_eff`
    /// (-); 0: no calibration phase.
    pub prior: f64,
    /// Informative time of the calibration phase, s.
    pub calibration_time: f64,
}

/// Largest `|u| = |F / (k_x F_z)|` at which the offset is learnt: near free rolling (cruise up
/// to about 130 km/h, coasting), where the slip the force needs (`u / ε_x`, 0.13 % at the
/// bound) is small enough that an error of the slip stiffness itself (±30 %) leaves less than
/// 0.04 % in the offset. At a steady operating point a slope error and an offset are the same
/// slip error, so the offset is learnt only where the slope hardly matters (production units
/// calibrate the radius in free rolling), and `k_x` is learnt (eq. 13) where the slope does.
const FREE_ROLLING_U: f64 = 0.03;

/// The four slip offsets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RollingRadius {
    wheels: [YawOffset; 4],
    hold: [super::hold::Hold; 4],
    /// Calibration-phase estimates (running means) and their sample counts.
    start: [Calibration; 4],
    prior: f64,
    /// `1 / n_cal`.
    inv_n_cal: f64,
}

/// The running mean of the calibration phase of one wheel and the informative samples so far.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
struct Calibration {
    n: f64,
    mean: f64,
}

/// The margin decays as `exp(−MARGIN_DECAY n / n_cal)`: to 5 % by the end of the phase.
const MARGIN_DECAY: f64 = 3.0;

impl RollingRadius {
    /// An estimator at step `dt` (s).
    pub fn new(s: &RadiusSettings, dt: f64) -> Self {
        let hold_samples = super::holdoff_samples(s.hold_time, dt);
        let e = YawOffset::new(
            &YawOffsetSettings {
                tc: s.tc,
                max: s.max,
                straight: f64::INFINITY,
            },
            dt,
        )
        .without_running_mean();
        let n_cal = libm::ceil(s.calibration_time / dt);
        let calibrating = s.prior > 0.0 && s.tc > 0.0 && n_cal.is_finite() && n_cal >= 1.0;
        RollingRadius {
            wheels: [e; 4],
            hold: [super::hold::Hold::new(hold_samples); 4],
            start: [Calibration::default(); 4],
            prior: if calibrating { s.prior } else { 0.0 },
            inv_n_cal: if calibrating { 1.0 / n_cal } else { 0.0 },
        }
    }

    /// Whether wheel i is still in its calibration phase.
    #[inline]
    fn calibrating(&self, i: usize) -> bool {
        self.prior > 0.0
            && self
                .start
                .get(i)
                .is_some_and(|c| c.n * self.inv_n_cal < 1.0)
    }

    /// The unlearnt part `ρ_i = exp(−3 n_i / n_cal)` of the prior slip-offset uncertainty
    /// (module doc), 5 % at the end of the calibration phase and falling with every learnt
    /// sample after it; 0 for every wheel without a calibration phase.
    pub fn unlearnt(&self) -> [f64; 4] {
        let mut out = [0.0; 4];
        if self.prior > 0.0 {
            for (o, c) in out.iter_mut().zip(&self.start) {
                *o = libm::exp(-MARGIN_DECAY * c.n * self.inv_n_cal);
            }
        }
        out
    }

    /// The slip offset each wheel residual's threshold must still cover, `σ₀ ρ_i` (-).
    #[inline]
    pub fn margins(&self) -> [f64; 4] {
        self.unlearnt().map(|r| self.prior * r)
    }

    /// Holds wheel i's estimate from now for the hold time where bit i of `wheels` is set and
    /// wheel i is calibrated (a wheel in its calibration phase is not held).
    #[inline]
    pub fn hold(&mut self, wheels: u8) {
        for i in 0..4 {
            if wheels & (1 << i) != 0 && !self.calibrating(i) {
                if let Some(h) = self.hold.get_mut(i) {
                    h.start();
                }
            }
        }
    }

    /// The offsets `δ̂` to subtract from the slips of eq. (6), FL..RR.
    #[inline]
    pub fn offsets(&self) -> [f64; 4] {
        let [a, b, c, d] = &self.wheels;
        [a.value(), b.value(), c.value(), d.value()]
    }

    /// One update: `kappa` the uncorrected slips of eq. (6), `u` the force ratios
    /// `F_i / (k_x F_z,i)` of the wheels' own dynamics, `1 / ε_x` of eq. (4), `ok` bit i: wheel
    /// i passes the straight, speed and channel gates.
    ///
    /// Both phases learn near free rolling only: at a steady operating point a common slip
    /// offset and the tire's slope are one unknown (the wheels' torque balances carry the force
    /// the body's does), and with the online `k_x` in the calibration phase an accelerating
    /// test drive learnt `k_x` 1 % wrong and the offsets with it.
    #[inline]
    pub fn update(&mut self, kappa: &[f64; 4], u: &[f64; 4], inv_eps_x: f64, ok: u8) {
        let inv_n_cal = self.inv_n_cal;
        let prior = self.prior;
        let wheels = self
            .wheels
            .iter_mut()
            .zip(&mut self.hold)
            .zip(&mut self.start)
            .zip(kappa.iter().zip(u));
        for (i, (((e, h), c), (k, u))) in wheels.enumerate() {
            let held = h.tick();
            let gated = ok & (1 << i) != 0 && libm::fabs(*u) <= FREE_ROLLING_U;
            let expected = (u + u * u * u * (1.0 / 3.0)) * inv_eps_x;
            if prior > 0.0 && c.n * inv_n_cal < 1.0 {
                // The calibration phase: a running mean, not held by the residuals.
                if gated {
                    let x = k - expected;
                    if libm::fabs(x) < e.max() {
                        c.n += 1.0;
                        c.mean += (x - c.mean) / c.n;
                        e.set(c.mean);
                    }
                }
            } else if gated && !held {
                e.update(*k, expected, true);
                if c.n < 1e9 {
                    c.n += 1.0;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: RadiusSettings = RadiusSettings {
        tc: 0.5,
        max: 0.02,
        hold_time: 0.1,
        prior: 0.0,
        calibration_time: 1.0,
    };

    #[test]
    fn learns_a_radius_error_per_wheel_and_not_a_fault() {
        let mut r = RollingRadius::new(&S, 1e-3);
        let eps = 23.45;
        // True slips from forces u (tanh law), wheels 0 and 3 with a 0.5 % / -1 % radius error.
        let u = [0.01, 0.025, 0.0, -0.02];
        let true_kappa = u.map(|u: f64| libm::atanh(u) / eps);
        let offset = [0.005, 0.0, 0.0, -0.01];
        let kappa = [0, 1, 2, 3].map(|i| true_kappa[i] + offset[i]);
        // 0.1 s: 1 - exp(-0.2) of the way.
        for _ in 0..100 {
            r.update(&kappa, &u, 1.0 / eps, 0b1111);
        }
        let early = r.offsets()[3] / offset[3];
        assert!((early - (1.0 - (-0.2f64).exp())).abs() < 2e-3, "{early}");
        for _ in 0..10_000 {
            r.update(&kappa, &u, 1.0 / eps, 0b1111);
        }
        for (i, (got, want)) in r.offsets().iter().zip(offset).enumerate() {
            // After 20 time constants; atanh's cubic: error u^5/5/eps, 1e-10 of slip.
            assert!((got - want).abs() < 1e-8, "wheel {i}: {got} vs {want}");
        }
        // A held wheel does not learn; a 5 % offset (a fault) is not plausible.
        let before = r.offsets();
        r.hold(0b0001);
        let faulty = [kappa[0] + 0.01, kappa[1] + 0.05, kappa[2], kappa[3]];
        for _ in 0..50 {
            r.update(&faulty, &u, 1.0 / eps, 0b1111);
        }
        assert_eq!(r.offsets()[0], before[0]);
        assert!((r.offsets()[1] - before[1]).abs() < 1e-12);
        // Driving or braking harder than near free rolling, or gated: held.
        for _ in 0..1000 {
            r.update(&faulty, &[0.04, -0.04, 0.2, 0.9], 1.0 / eps, 0b1111);
            r.update(&faulty, &u, 1.0 / eps, 0);
        }
        assert!((r.offsets()[2] - before[2]).abs() < 1e-12);
    }

    #[test]
    fn an_uncalibrated_car_is_calibrated_by_a_running_mean_and_its_margin_decays() {
        let s = RadiusSettings {
            prior: 1e-3,
            calibration_time: 0.5,
            ..S
        };
        let mut r = RollingRadius::new(&s, 1e-3);
        assert_eq!(r.margins(), [1e-3; 4]);
        let eps = 23.45;
        let u = [0.0; 4];
        // A front-wheel slip offset of 4.8e-4 (a tire's force at zero slip), present from the
        // start and above what the thresholds cover: learnt in the calibration phase, which
        // the residuals' hold does not stop.
        let kappa = [4.8e-4, 4.8e-4, -1.6e-4, -1.6e-4];
        for _ in 0..100 {
            r.hold(0b1111);
            r.update(&kappa, &u, 1.0 / eps, 0b1111);
        }
        for (got, want) in r.offsets().iter().zip(kappa) {
            assert!((got - want).abs() < 1e-12, "{got} {want}");
        }
        let m = r.margins();
        assert!((m[0] - 1e-3 * (-0.6f64).exp()).abs() < 1e-12, "{m:?}");
        // After the phase: the margin is small and the hold applies again.
        for _ in 0..2000 {
            r.update(&kappa, &u, 1.0 / eps, 0b1111);
        }
        assert!(r.margins()[0] < 1e-3 * (-3.0f64).exp());
        let before = r.offsets();
        r.hold(0b0001);
        let faulty = [kappa[0] + 0.005, kappa[1], kappa[2], kappa[3]];
        for _ in 0..50 {
            r.update(&faulty, &u, 1.0 / eps, 0b1111);
        }
        assert_eq!(r.offsets()[0], before[0]);
        // Without a prior there is no calibration phase and no margin.
        assert_eq!(RollingRadius::new(&S, 1e-3).margins(), [0.0; 4]);
    }
}
