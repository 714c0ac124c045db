//! Adaptive threshold of r13 and r14 (eqs. 45-46, `th_ia = th_ib`).
//!
//! The residual generator ([`super::residual`]) turns a voltage error `Δv` of its model (in the
//! rotor frame, constant at a steady operating point) into a phase-current residual of
//! amplitude `|Δv| |Y(ω_e)|`, with the model's admittance bounded by
//! `|Y| ≤ 1 / (R + R_c + |ω_e| L_d)` (within √2 of `1/|R + R_c + jω_e L|`; `R_c` is the
//! virtual resistance of the output injection, 0 by default). The threshold is that bound
//! for the voltage uncertainty of the model plus a noise floor:
//!
//! ```text
//! th = c0 i_max + (c_R R (|î_d| + |î_q|) + c_φ φ_m |ω_e| + U_dt + v0) / (R + R_c + |ω_e| L_d)
//! ```
//!
//! `U_dt` is what is not known of the dead-time voltage: `c_dt Δv_dt` of a declared or learnt
//! value, more before the learning has converged; likewise `c_φ φ_m` falls to
//! `c_φ,learned φ_m` as the flux error is learnt ([`super::voltage_error`]).
//!
//! (`|î_d| + |î_q|` bounds `|î|` without a square root.) The resistance uncertainty `c_R`
//! falls from `c_r` to `c_r_learned` as the generator learns `R` (`learned` → 1). `c_φ φ_m |ω_e|` also covers an angle
//! offset of `c_φ` rad (it moves the back-EMF by `φ_m ω_e δ`). The threshold rises with the
//! operating point at once and falls with the envelope's decay (peak hold), because the
//! residual of a model error decays with the electrical time constant after a load drop.

use crate::motor::MotorModel;

use super::LowLevelConfig;

/// What the model does not know in a step, for the thresholds.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Uncertainty {
    /// Fraction of the resistance error learnt by the residual generator's own learning
    /// (`lowlevel.observer.resistance_tc`), 0..1.
    pub learned_r: f64,
    /// Resistance uncertainty of the joint fit ([`super::voltage_error`]), Ω; the smaller of it
    /// and the generator's own counts.
    pub resistance: f64,
    /// Dead-time voltage uncertainty, V.
    pub dead_time: f64,
    /// Flux-linkage uncertainty, V·s.
    pub flux: f64,
    /// Virtual resistance of an output injection beyond the configured one, Ω.
    pub injection: f64,
}

/// The constants of the threshold of one motor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Threshold {
    floor: f64,
    /// `v_r − v_r_learned`, V/A.
    v_r_unlearned: f64,
    v_r_learned: f64,
    v0: f64,
    r_total: f64,
    ld: f64,
    fixed: Option<f64>,
    decay: f64,
    held: f64,
}

impl Threshold {
    /// The threshold of motor `m` with settings `c`, virtual resistance `r_c` (Ω) and step `h`.
    pub fn new(m: &MotorModel, c: &LowLevelConfig, r_c: f64, h: f64) -> Self {
        Threshold {
            floor: c.c0 * m.i_max,
            v_r_unlearned: c.c_r * m.r - c.c_r_learned * m.r,
            v_r_learned: c.c_r_learned * m.r,
            v0: c.v0,
            r_total: m.r + r_c,
            ld: m.ld,
            fixed: c.fixed_threshold.then_some(c.fixed * m.i_max),
            decay: libm::exp(-h / c.envelope_tc),
            held: 0.0,
        }
    }

    /// The threshold (A) at model current `(id, iq)` (A) and electrical speed `omega_e`
    /// (rad/s) with the model's uncertainty `u`; call once per step.
    #[inline]
    pub fn update(&mut self, id: f64, iq: f64, omega_e: f64, u: &Uncertainty) -> f64 {
        if let Some(f) = self.fixed {
            return f;
        }
        let w = libm::fabs(omega_e);
        let v_r = (self.v_r_learned + self.v_r_unlearned * (1.0 - u.learned_r)).min(u.resistance);
        let dv = v_r * (libm::fabs(id) + libm::fabs(iq)) + u.flux * w + (self.v0 + u.dead_time);
        let th = self.floor + dv / ((self.r_total + u.injection) + w * self.ld);
        let decayed = self.held * self.decay;
        self.held = if th > decayed { th } else { decayed };
        self.held
    }
}
