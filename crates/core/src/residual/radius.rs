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
//! rolling where it is learnt (`|u| ≤ 0.03`, [`FREE_ROLLING_U`]).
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
}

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
        RollingRadius {
            wheels: [e; 4],
            hold: [super::hold::Hold::new(hold_samples); 4],
        }
    }

    /// Holds wheel i's estimate from now for the hold time where bit i of `wheels` is set.
    #[inline]
    pub fn hold(&mut self, wheels: u8) {
        for (i, h) in self.hold.iter_mut().enumerate() {
            if wheels & (1 << i) != 0 {
                h.start();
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
    #[inline]
    pub fn update(&mut self, kappa: &[f64; 4], u: &[f64; 4], inv_eps_x: f64, ok: u8) {
        let wheels = self.wheels.iter_mut().zip(&mut self.hold).zip(kappa).zip(u);
        for (i, (((e, h), k), u)) in wheels.enumerate() {
            let held = h.tick();
            let learn = ok & (1 << i) != 0 && !held && libm::fabs(*u) <= FREE_ROLLING_U;
            if learn {
                let expected = (u + u * u * u * (1.0 / 3.0)) * inv_eps_x;
                e.update(*k, expected, true);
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
}
