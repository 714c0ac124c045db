//! Adaptive thresholds (seed paper section 2.7, Fig. 4, after Höfling & Isermann 1996,
//! "Fault detection based on adaptive parity equations and single-parameter tracking",
//! Control Eng. Practice 4(10), and Isermann, *Fault-Diagnosis Systems*, Springer 2006, §10.4).
//!
//! A residual deviates from zero without a fault because the model is not the process, and the
//! deviation grows with the amplitude and the rate of change of the input that excites it. The
//! threshold of residual `r_j`, excited by input `u_j`, is
//!
//! ```text
//! th_j(t) = c0_j + c1_j · LP_T3{ |u_j| } + c2_j · LP_T3{ | HP_T2{ u_j } | }
//!   HP_T2(s) = T2 s / (T2 s + 1),   LP_T3(s) = 1 / (T3 s + 1)
//! ```
//!
//! - `c0` (residual unit): the constant part, noise and model error at rest;
//! - `c1` (residual unit per input unit): static relative model uncertainty, e.g. a tire-slope or
//!   rolling-resistance error that scales with the drive torque (the paper: "as the slip
//!   increases, the residual also increases, therefore the threshold can be set high");
//! - `c2` (residual unit per input unit): dynamic uncertainty. Höfling & Isermann's high-pass
//!   `T1 s / (T2 s + 1)` is `c2 · HP_T2` with `c2 = T1/T2`, the ratio that "depends on the model
//!   uncertainty of the dynamics" (section 2.7);
//! - `T2` (s): high-pass time constant; input changes faster than `T2` enlarge the threshold;
//! - `T3` (s): low-pass time constant that smooths the threshold and holds it after a transient
//!   ("selected according to the dominant time constant of the process").
//!
//! Two further terms, for what else drives the model error of the slip-based residuals
//! (r1-r4, r9-r12), are added by [`ThresholdConstants::threshold_with`]:
//!
//! ```text
//! + cv_j / max(v_x, v_gate) + cl_j · LP_T3{ | HP_T2{ v_x² δ / l } | } + cy_j · LP_T3{ |v_x δ / l| }
//! ```
//!
//! - `cv` (residual unit · m/s): a speed error `e_v` (noise, quantisation, the yaw-rate term of
//!   eq. 6) is a slip error `e_v / v_x`, which the slip stiffness turns into a force error, so
//!   this part of the residual's deviation grows as `1 / v_x`;
//! - `cy` (residual unit per rad/s, the term `cy · LP_T3{|v_x δ / l|}`): the front wheels'
//!   angle to the body, which the slips take from the steady axle balances of `ψ̇` and `a_y`,
//!   carries the gyro's noise `σ_ψ̇` as `l σ_ψ̇ / v_x`, and a wheel-angle error `e_δ` is a slip
//!   error `α_f e_δ`; with `α_f ∝ a_y = v_x ψ̇` the product grows with the yaw rate alone
//!   (`m l_r ψ̇ σ_ψ̇ / C_f`), whatever the speed, and only on the front wheels;
//! - `cl` (residual unit per m/s²): steering transients (roll and load-transfer dynamics, tire
//!   relaxation and combined slip, none of them in eqs. 4 and 8) scale with the rate of change
//!   of the kinematic lateral acceleration.
//!
//! Four more terms generalise the form to the other drivers of the residuals' model error, so
//! that a threshold fitted to fault-free data (`wheeldiag calibrate --fit`) can put its margin
//! where the model error is: the steady lateral and longitudinal excitations and the dynamic
//! part of the kinematic yaw rate, all commands or kinematic quantities (no sensor a residual
//! watches, so that a sensor fault cannot raise its own threshold):
//!
//! ```text
//! + ca_j · LP{|v_x² δ / l|} + cyd_j · LP{|HP{v_x δ / l}|} + cx_j · LP{|Σ T_m / (r_eff m)|} + cxd_j · LP{|HP{Σ T_m / (r_eff m)}|}
//! ```
//!
//! In fixed mode the threshold is the constant `fixed_j` instead.

use crate::math::filter::{HighPass, LowPass, all_finite, pole};

/// The constants of one residual's threshold (see the module formula).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThresholdConstants {
    /// Constant part c0, residual unit.
    pub c0: f64,
    /// Static gain c1 on the smoothed input magnitude, residual unit per input unit.
    pub c1: f64,
    /// Dynamic gain c2 = T1/T2 on the smoothed high-passed input magnitude.
    pub c2: f64,
    /// Threshold of the fixed mode, residual unit.
    pub fixed: f64,
    /// Speed term cv, residual unit · m/s (divided by the speed).
    pub cv: f64,
    /// Gain cl on the lateral excitation's dynamic part, residual unit per m/s².
    pub cl: f64,
    /// Gain cy on the smoothed kinematic yaw rate `LP{|v_x δ / l|}`, residual unit per rad/s.
    pub cy: f64,
    /// Gain ca on the smoothed kinematic lateral acceleration `LP{|v_x² δ / l|}`, residual unit
    /// per m/s².
    pub ca: f64,
    /// Gain cyd on the dynamic part of the kinematic yaw rate, residual unit per rad/s.
    pub cyd: f64,
    /// Gain cx on the smoothed commanded acceleration `LP{|Σ T_m / (r_eff m)|}`, residual unit
    /// per m/s².
    pub cx: f64,
    /// Gain cxd on its dynamic part, residual unit per m/s².
    pub cxd: f64,
}

/// What drives the model error of the residuals in one step: the filtered exciting inputs
/// ([`crate::residual::excitation`]) and the inverse speed.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Drivers {
    /// The residual's own exciting input.
    pub own: Excitation,
    /// Kinematic lateral acceleration `v_x² δ / l`, m/s².
    pub lateral: Excitation,
    /// Kinematic yaw rate `v_x δ / l`, rad/s.
    pub yaw: Excitation,
    /// Commanded acceleration `Σ T_m / (r_eff m)`, m/s².
    pub longitudinal: Excitation,
    /// `1 / max(v_x, v_gate)`, 1/(m/s).
    pub inv_speed: f64,
}

/// The two filtered magnitudes of one exciting input.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Excitation {
    /// `LP_T3{|u|}`.
    pub level: f64,
    /// `LP_T3{|HP_T2{u}|}`.
    pub dynamic: f64,
}

/// Filters one exciting input into an [`Excitation`]. Non-finite inputs hold the state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExcitationFilter {
    hp: HighPass,
    lp_level: LowPass,
    lp_dynamic: LowPass,
    last: Excitation,
}

impl ExcitationFilter {
    /// A filter with high-pass `t_hp` (T2, s) and smoothing `t_lp` (T3, s) at step `dt` (s).
    pub fn new(dt: f64, t_hp: f64, t_lp: f64) -> Self {
        ExcitationFilter {
            hp: HighPass::new(dt, t_hp),
            lp_level: LowPass::new(dt, t_lp),
            lp_dynamic: LowPass::new(dt, t_lp),
            last: Excitation::default(),
        }
    }

    /// Feeds one input sample.
    #[inline]
    pub fn update(&mut self, u: f64) -> Excitation {
        if u.is_finite() {
            let h = self.hp.update(u);
            self.last = Excitation {
                level: self.lp_level.update(libm::fabs(u)),
                dynamic: self.lp_dynamic.update(libm::fabs(h)),
            };
        }
        self.last
    }
}

/// The filters of `N` exciting inputs with common `T2`, `T3`, updated together: lane `i`
/// behaves exactly as an [`ExcitationFilter`] fed with `u[i]` (the first finite input
/// initialises its three filters, a non-finite input holds them), in one branch-free pass over
/// the lanes once all are initialised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExcitationBank<const N: usize> {
    a_hp: f64,
    a_lp: f64,
    /// State of the low-pass inside each high-pass.
    hp_state: [f64; N],
    level: [f64; N],
    dynamic: [f64; N],
    primed: [bool; N],
    all_primed: bool,
}

impl<const N: usize> ExcitationBank<N> {
    /// Filters with high-pass `t_hp` (T2, s) and smoothing `t_lp` (T3, s) at step `dt` (s).
    pub fn new(dt: f64, t_hp: f64, t_lp: f64) -> Self {
        ExcitationBank {
            a_hp: pole(dt, t_hp),
            a_lp: pole(dt, t_lp),
            hp_state: [0.0; N],
            level: [0.0; N],
            dynamic: [0.0; N],
            primed: [false; N],
            all_primed: false,
        }
    }

    /// Feeds one sample per input.
    #[inline]
    pub fn update(&mut self, u: &[f64; N]) {
        if !(self.all_primed && all_finite(u)) {
            self.prime(u);
            return;
        }
        let (a_hp, a_lp) = (self.a_hp, self.a_lp);
        let lanes = self
            .hp_state
            .iter_mut()
            .zip(self.level.iter_mut())
            .zip(self.dynamic.iter_mut());
        for (((s, l), d), u) in lanes.zip(u) {
            let h = libm::fabs(u - *s);
            let m = libm::fabs(*u);
            *s = u + a_hp * (*s - u);
            *l = m + a_lp * (*l - m);
            *d = h + a_lp * (*d - h);
        }
    }

    /// The update lane by lane ([`ExcitationFilter::update`]): while some lane has not seen a
    /// finite input yet, or when an input is not finite.
    #[cold]
    fn prime(&mut self, u: &[f64; N]) {
        let lanes = self
            .hp_state
            .iter_mut()
            .zip(self.level.iter_mut())
            .zip(self.dynamic.iter_mut().zip(self.primed.iter_mut()));
        for (((s, l), (d, p)), u) in lanes.zip(u) {
            if !u.is_finite() {
                continue;
            }
            let m = libm::fabs(*u);
            if *p {
                let hm = libm::fabs(u - *s);
                *s = u + self.a_hp * (*s - u);
                *l = m + self.a_lp * (*l - m);
                *d = hm + self.a_lp * (*d - hm);
            } else {
                *s = *u;
                *l = m;
                *d = 0.0;
                *p = true;
            }
        }
        self.all_primed = self.primed.iter().all(|p| *p);
    }

    /// The excitation of input `i` (default for an out-of-range `i`).
    #[inline]
    pub fn get(&self, i: usize) -> Excitation {
        match (self.level.get(i), self.dynamic.get(i)) {
            (Some(level), Some(dynamic)) => Excitation {
                level: *level,
                dynamic: *dynamic,
            },
            _ => Excitation::default(),
        }
    }
}

impl ThresholdConstants {
    /// The threshold for excitation `e`: the module formula, or `fixed` in fixed mode.
    #[inline]
    pub fn threshold(&self, e: Excitation, fixed_mode: bool) -> f64 {
        if fixed_mode {
            self.fixed
        } else {
            self.c0 + self.c1 * e.level + self.c2 * e.dynamic
        }
    }

    /// The threshold of the whole module formula for drivers `d`.
    #[inline]
    pub fn threshold_with(&self, d: &Drivers) -> f64 {
        (self.c0 + self.c1 * d.own.level + self.c2 * d.own.dynamic + self.cv * d.inv_speed)
            + (self.cl * d.lateral.dynamic + self.cy * d.yaw.level + self.ca * d.lateral.level)
            + (self.cyd * d.yaw.dynamic
                + self.cx * d.longitudinal.level
                + self.cxd * d.longitudinal.dynamic)
    }

    /// The threshold's terms for drivers `d`, in the order of [`Self::TERMS`] (the fit of
    /// `wheeldiag calibrate`): each the driver a coefficient multiplies.
    pub fn terms(d: &Drivers) -> [f64; 10] {
        [
            1.0,
            d.own.level,
            d.own.dynamic,
            d.inv_speed,
            d.lateral.dynamic,
            d.yaw.level,
            d.lateral.level,
            d.yaw.dynamic,
            d.longitudinal.level,
            d.longitudinal.dynamic,
        ]
    }

    /// The names of the coefficients of [`Self::terms`] (`threshold.rN.NAME`).
    pub const TERMS: [&'static str; 10] =
        ["c0", "c1", "c2", "cv", "cl", "cy", "ca", "cyd", "cx", "cxd"];

    /// The coefficients in the order of [`Self::TERMS`].
    pub fn coefficients(&self) -> [f64; 10] {
        [
            self.c0, self.c1, self.c2, self.cv, self.cl, self.cy, self.ca, self.cyd, self.cx,
            self.cxd,
        ]
    }

    /// Sets the coefficients in the order of [`Self::TERMS`] (`fixed` is kept).
    pub fn set_coefficients(&mut self, c: [f64; 10]) {
        [
            self.c0, self.c1, self.c2, self.cv, self.cl, self.cy, self.ca, self.cyd, self.cx,
            self.cxd,
        ] = c;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const C: ThresholdConstants = ThresholdConstants {
        c0: 2.0,
        c1: 0.1,
        c2: 0.5,
        fixed: 7.0,
        cv: 0.0,
        cl: 0.0,
        cy: 0.0,
        ca: 0.0,
        cyd: 0.0,
        cx: 0.0,
        cxd: 0.0,
    };

    #[test]
    fn yaw_term_adds_cy_per_rad_s_of_smoothed_kinematic_yaw_rate() {
        // A steady turn at 0.4 rad/s: the term is cy times the level, the dynamic part of a
        // constant input is zero, and without steering it adds nothing.
        let front = ThresholdConstants { cy: 15.0, ..C };
        let mut f = ExcitationFilter::new(1e-3, 0.1, 0.2);
        let mut yaw = Excitation::default();
        for _ in 0..5000 {
            yaw = f.update(0.4);
        }
        let none = Excitation::default();
        let drivers = |yaw| Drivers {
            yaw,
            ..Drivers::default()
        };
        let base = front.threshold_with(&drivers(none));
        assert_eq!(base, 2.0);
        let turning = front.threshold_with(&drivers(yaw));
        assert_relative_eq!(turning - base, 15.0 * 0.4, epsilon = 1e-6);
        assert_relative_eq!(C.threshold_with(&drivers(yaw)), 2.0);
    }

    #[test]
    fn constant_part_at_rest_and_fixed_mode() {
        let mut f = ExcitationFilter::new(1e-3, 0.1, 0.2);
        let mut th = 0.0;
        for _ in 0..100 {
            th = C.threshold(f.update(0.0), false);
        }
        assert_eq!(th, 2.0);
        assert_eq!(C.threshold(f.update(100.0), true), 7.0);
    }

    #[test]
    fn grows_with_excitation_and_decays_to_the_static_part() {
        let (dt, t_hp, t_lp) = (1e-3, 0.1, 0.2);
        let mut f = ExcitationFilter::new(dt, t_hp, t_lp);
        f.update(0.0);
        // A step of 50 input units at t = 0.
        let mut peak: f64 = 0.0;
        let mut th = 0.0;
        for _ in 0..3000 {
            th = C.threshold(f.update(50.0), false);
            peak = peak.max(th);
        }
        // After 3 s (15 T3, 30 T2) the dynamic part is gone, the static one is c1 |u|.
        assert_relative_eq!(th, 2.0 + 0.1 * 50.0, epsilon = 1e-4);
        // The dynamic part: |HP| = 50 e^{-t/T2} low-passed by T3 peaks at
        // 50 T2/(T3 − T2) [(T2/T3)^{T2/(T3−T2)} − (T2/T3)^{T3/(T3−T2)}] = 50 · 0.25 at T2/T3 = 1/2,
        // so the threshold passes c0 + c2 · 12.5 plus the static part rising meanwhile.
        assert!(peak > 2.0 + 0.5 * 12.5, "{peak}");
        assert!(peak < 2.0 + 0.5 * 12.5 + 0.1 * 50.0, "{peak}");
        // Removing the input lets it decay back to c0 with T3.
        for _ in 0..3000 {
            th = C.threshold(f.update(0.0), false);
        }
        assert_relative_eq!(th, 2.0, epsilon = 1e-3);
    }

    #[test]
    fn non_finite_input_holds() {
        let mut f = ExcitationFilter::new(1e-3, 0.1, 0.2);
        f.update(3.0);
        let e = f.update(3.0);
        assert_eq!(f.update(f64::NAN), e);
    }

    #[test]
    fn the_bank_equals_single_filters_bit_for_bit() {
        let mut bank = ExcitationBank::<3>::new(1e-3, 0.1, 0.3);
        let mut one = [ExcitationFilter::new(1e-3, 0.1, 0.3); 3];
        let mut seed = 11u64;
        for k in 0..5000 {
            let mut u = [0.0; 3];
            for (i, v) in u.iter_mut().enumerate() {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                *v = ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 40.0 * (i + 1) as f64;
                // Lane 1 starts missing; random dropouts later.
                if (i == 1 && k < 7) || (seed >> 59) == 0 {
                    *v = f64::NAN;
                }
            }
            bank.update(&u);
            for (i, (f, x)) in one.iter_mut().zip(u).enumerate() {
                let e = f.update(x);
                let b = bank.get(i);
                assert_eq!(
                    (b.level.to_bits(), b.dynamic.to_bits()),
                    (e.level.to_bits(), e.dynamic.to_bits()),
                    "{k} {i}"
                );
            }
        }
        assert_eq!(bank.get(3), Excitation::default());
    }
}
